//! A run folder read back as a sequence of frames, for the tools that are functions of the
//! folder alone (`tether-world view`, the MCAP export): the scenario from `world.json`, every
//! state of `trajectory.csv` with its ground truth recomputed (the neighbour graph `G_n` and
//! the Fiedler value of `L_n`, (3.9)-(3.10)), the links the followers deactivated (triplet
//! rules (2.8)-(2.15), from `events.jsonl`), the events, `summary.json`, and the link weights
//! (2.18)-(2.20) of `problems.jsonl` when the run was made with `--dump-problems`; under
//! `double` and `unicycle` each agent's body (velocity and heading) from `body.csv`.

use crate::record::check::{for_each_state, RecordedState};
use crate::record::read::{json_lines, optional_json, ReadError};
use crate::record::world_file::WorldFile;
use crate::scenario::Scenario;
use serde_json::Value;
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use tether_common::dynamics::Model;
use tether_common::trajectory::RowStatus;
use tether_common::{body_record, BodyState, SolveStatus, Vec2};

/// The weights of one run: `(step, agent) -> [(j, w_ij)]` over the agent's active links.
pub type Weights = BTreeMap<(u64, u32), Vec<(u32, f64)>>;

/// A run folder read back whole.
#[derive(Debug, Clone, PartialEq)]
pub struct Playback {
    /// The scenario exactly as the run used it (`world.json`).
    pub scenario: Scenario,
    /// The leader's id (N).
    pub leader: u32,
    /// One frame per state of `trajectory.csv`, in step order.
    pub steps: Vec<Frame>,
    /// Every line of `events.jsonl` as JSON, in order.
    pub events: Vec<Value>,
    /// `summary.json`, when the folder has one.
    pub summary: Option<Value>,
    /// The link weights `w_ij` of every follower's MPC problem, when the folder has a
    /// `problems.jsonl` (`--dump-problems`).
    pub weights: Option<Weights>,
    /// The command line that made the run, program name first (`world.json`).
    pub command: Vec<String>,
}

/// One state x(k) of the run.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// The step k.
    pub step: u64,
    /// The agents with a row at this step, by id.
    pub agents: Vec<AgentState>,
    /// The edges of `G_n` at x(k) that are active (in `G_sigma`): pairs `(lo, hi)` of ids.
    pub links: Vec<(u32, u32)>,
    /// The edges of `G_n` at x(k) that a follower at one of their ends has deactivated by
    /// the triplet rules at or before step k: pairs `(lo, hi)` of ids.
    pub inactive: Vec<(u32, u32)>,
    /// The edges of `G_s` at x(k) (3.8), in `G_n` or not: the clear lines of sight within
    /// `D_s`, pairs `(lo, hi)` of ids.
    pub sensing: Vec<(u32, u32)>,
    /// The Fiedler value of `L_n` at x(k) over the agents present (3.10).
    pub fiedler: f64,
    /// Whether this is the run's final state (its rows say `end`: no input follows it).
    pub last: bool,
}

/// One agent at one state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AgentState {
    /// The agent's id (the leader is N).
    pub id: u32,
    /// Its position x_i(k) (m).
    pub position: Vec2,
    /// Its input u_i(k) (m), with x_i(k+1) = x_i(k) + u_i(k) (3.1).
    pub input: Vec2,
    /// How its step ended; `frozen` at the final state, where no input is applied.
    pub status: SolveStatus,
    /// Its body at k (velocity and heading), under `double` and `unicycle` (`body.csv`).
    pub body: Option<BodyState>,
}

/// Reads the run folder `dir`: `world.json` and `trajectory.csv` must be there,
/// `events.jsonl`, `summary.json` and `problems.jsonl` are read when present. Errors name the
/// file, and the line for line-based files.
pub fn read(dir: &Path) -> Result<Playback, ReadError> {
    let (world, scenario) = WorldFile::read_scenario(dir)?;
    let events = read_events(dir)?;
    let bodies = read_bodies(dir, scenario.dynamics.model)?;
    let mut deactivated = Deactivated::new(&events);
    let mut steps = Vec::new();
    for_each_state(dir, &scenario, |state| {
        let RecordedState {
            step, rows, truth, ..
        } = state;
        let off = deactivated.until(step);
        let (mut links, mut inactive) = (Vec::new(), Vec::new());
        for pair in ids(&truth.neighbours) {
            if off.contains(&pair) {
                inactive.push(pair);
            } else {
                links.push(pair);
            }
        }
        let last = rows.values().any(|r| r.status == RowStatus::End);
        let agents = rows
            .values()
            .map(|r| AgentState {
                id: r.id,
                position: r.position(),
                input: r.input(),
                status: match r.status {
                    RowStatus::Step(s) => s,
                    RowStatus::End => SolveStatus::Frozen,
                },
                body: bodies.get(&(step, r.id)).copied(),
            })
            .collect();
        steps.push(Frame {
            step,
            agents,
            links,
            inactive,
            sensing: ids(&truth.sensing),
            fiedler: truth.fiedler,
            last,
        });
    })?;
    Ok(Playback {
        leader: scenario.leader(),
        scenario,
        steps,
        events,
        summary: read_summary(dir)?,
        weights: read_weights(dir)?,
        command: world.tether.command,
    })
}

/// Edges of 0-based indices as pairs of ids.
fn ids(edges: &[tether_common::graph::Edge]) -> Vec<(u32, u32)> {
    edges
        .iter()
        .map(|&(i, j)| (i as u32 + 1, j as u32 + 1))
        .collect()
}

/// The bodies of `body.csv` by `(step, id)`; none under `single`, which has no such file.
fn read_bodies(dir: &Path, model: Model) -> Result<BTreeMap<(u64, u32), BodyState>, ReadError> {
    if model == Model::Single {
        return Ok(BTreeMap::new());
    }
    let rows = body_record::read(&dir.join(body_record::FILE))?;
    Ok(rows.iter().map(|r| ((r.step, r.id), r.state())).collect())
}

fn read_events(dir: &Path) -> Result<Vec<Value>, ReadError> {
    Ok(json_lines(&dir.join("events.jsonl"))?.unwrap_or_default())
}

fn read_summary(dir: &Path) -> Result<Option<Value>, ReadError> {
    optional_json(&dir.join("summary.json"))
}

/// The weights of `problems.jsonl`: for each line, its `step`, its `agent` and the `weight`
/// of every sensed agent whose link is `active`, in the order of the line.
fn read_weights(dir: &Path) -> Result<Option<Weights>, ReadError> {
    let path = dir.join("problems.jsonl");
    let Some(lines) = json_lines(&path)? else {
        return Ok(None);
    };
    let mut out = Weights::new();
    for (k, v) in lines.iter().enumerate() {
        let bad = |what: &str| ReadError::Malformed {
            path: path.clone(),
            at: format!("line {}", k + 1),
            what: what.to_string(),
        };
        let number = |key: &str| v[key].as_u64().ok_or_else(|| bad(&format!("no {key}")));
        let (step, agent) = (number("step")?, number("agent")?);
        let agent = u32::try_from(agent).map_err(|_| bad("agent out of range"))?;
        let sensed = v["sensed"].as_array().ok_or_else(|| bad("no sensed"))?;
        let mut w = Vec::new();
        for s in sensed
            .iter()
            .filter(|s| s["active"].as_bool() == Some(true))
        {
            let id = s["id"].as_u64().and_then(|id| u32::try_from(id).ok());
            match (id, s["weight"].as_f64()) {
                (Some(id), Some(weight)) => w.push((id, weight)),
                _ => return Err(bad("a sensed agent without id or weight")),
            }
        }
        out.insert((step, agent), w);
    }
    Ok(Some(out))
}

/// The links deactivated by the followers, replayed from the `link_deactivated` and
/// `link_reactivated` events in their order (the world writes them step by step).
struct Deactivated<'a> {
    /// The link events, in file order.
    links: Vec<&'a Value>,
    /// How many of them are replayed.
    done: usize,
    /// `(agent, other)` links agent has deactivated.
    by: BTreeSet<(u32, u32)>,
}

impl<'a> Deactivated<'a> {
    fn new(events: &'a [Value]) -> Self {
        let link = |e: &&Value| {
            matches!(
                e["kind"].as_str(),
                Some("link_deactivated" | "link_reactivated")
            )
        };
        Self {
            links: events.iter().filter(link).collect(),
            done: 0,
            by: BTreeSet::new(),
        }
    }

    /// The pairs `(lo, hi)` deactivated at one of their ends after every event up to step
    /// `k` (a decision at x(k) deactivates its links at x(k)).
    fn until(&mut self, k: u64) -> BTreeSet<(u32, u32)> {
        while let Some(e) = self
            .links
            .get(self.done)
            .filter(|e| e["step"].as_u64().unwrap_or(0) <= k)
        {
            self.done += 1;
            let ends = (e["agent"].as_u64(), e["other"].as_u64());
            let (Some(a), Some(o)) = ends else { continue };
            let link = (a as u32, o as u32);
            match e["kind"].as_str() {
                Some("link_deactivated") => {
                    self.by.insert(link);
                }
                Some("link_reactivated") => {
                    self.by.remove(&link);
                }
                _ => {}
            }
        }
        self.by.iter().map(|&(a, o)| (a.min(o), a.max(o))).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::Memory;

    /// A fresh run folder of `preset` run in-process, for one test.
    fn run(preset: &str, tag: &str) -> std::path::PathBuf {
        let dir =
            std::env::temp_dir().join(format!("tether-playback-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let args = crate::cli::RunArgs {
            scenario: preset.to_string(),
            ..test_args(&dir)
        };
        crate::cli::run(&args).unwrap();
        dir
    }

    fn test_args(dir: &Path) -> crate::cli::RunArgs {
        use clap::Parser;
        #[derive(Parser)]
        struct Wrap {
            #[command(flatten)]
            args: crate::cli::RunArgs,
        }
        let out = dir.to_string_lossy().into_owned();
        Wrap::parse_from([
            "x",
            "--mode",
            "inprocess",
            "-q",
            "--dump-problems",
            "-o",
            &out,
        ])
        .args
    }

    #[test]
    fn a_run_reads_back_as_the_engine_recorded_it() {
        let dir = run("fig3-14", "whole");
        let p = read(&dir).unwrap();
        let s = crate::scenario::load(&crate::scenario::Source::from_arg("fig3-14"), &[]).unwrap();
        let plan = tether_common::RunPlan {
            mode: tether_common::Mode::Inprocess,
            ..Default::default()
        };
        let mut flock = crate::flock::InProcess::new(&s.briefing(&plan, None)).unwrap();
        let mut memory = Memory::default();
        crate::simulation::World::new(&s, plan.update).run(&mut flock, &mut memory, &|| false);
        assert_eq!(p.leader, 5);
        assert_eq!(p.steps.len(), memory.steps.len());
        for (f, r) in p.steps.iter().zip(&memory.steps) {
            assert_eq!(f.step, r.step);
            assert_eq!(f.last, r.last);
            assert_eq!(
                f.fiedler.to_bits(),
                r.truth.fiedler.to_bits(),
                "step {}",
                f.step
            );
            let mut all: Vec<(u32, u32)> = f.links.iter().chain(&f.inactive).copied().collect();
            all.sort();
            let want = ids(&r.truth.neighbours);
            assert!(want.iter().all(|e| f.sensing.contains(e)), "G_n within G_s");
            assert_eq!(all, want, "step {}", f.step);
            assert_eq!(f.sensing, ids(&r.truth.sensing), "step {}", f.step);
            assert_eq!(f.agents.len(), r.agents.len(), "step {}", f.step);
            for (a, b) in f.agents.iter().zip(&r.agents) {
                assert_eq!((a.id, a.position, a.input), (b.id, b.position, b.input));
            }
        }
        assert_eq!(p.events.last().unwrap()["kind"], "end");
        assert_eq!(p.summary.as_ref().unwrap()["outcome"], "reached");
        let w = p.weights.as_ref().unwrap();
        // follower 1 at step 0 has one active link, to agent 2, of weight 1 (2.18)
        assert_eq!(w[&(0, 1)], vec![(2, 1.0)]);
        assert!(!w.contains_key(&(0, 5)), "the leader solves no MPC");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn deactivated_links_are_inactive_until_reactivated() {
        let events: Vec<Value> = [
            r#"{"kind":"link_deactivated","step":3,"agent":2,"other":1}"#,
            r#"{"kind":"fallback","step":4,"agent":2}"#,
            // a record out of step order does not hold the links back
            r#"{"kind":"disconnection","step":9}"#,
            r#"{"kind":"link_reactivated","step":6,"agent":2,"other":1}"#,
        ]
        .iter()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
        let mut d = Deactivated::new(&events);
        assert!(d.until(2).is_empty());
        assert_eq!(d.until(3), BTreeSet::from([(1, 2)]));
        assert_eq!(d.until(5), BTreeSet::from([(1, 2)]));
        assert!(d.until(6).is_empty());
    }

    #[test]
    fn bad_files_are_named_with_their_line() {
        let dir = run("fig3-14", "bad");
        std::fs::write(dir.join("events.jsonl"), "{\"kind\":\"end\"}\n{oops\n").unwrap();
        let e = read(&dir).unwrap_err().to_string();
        assert!(e.contains("events.jsonl: line 2"), "{e}");
        std::fs::write(dir.join("events.jsonl"), "").unwrap();
        std::fs::write(dir.join("problems.jsonl"), "{\"step\":0}\n").unwrap();
        let e = read(&dir).unwrap_err().to_string();
        assert!(e.contains("problems.jsonl: line 1: no agent"), "{e}");
        std::fs::remove_file(dir.join("problems.jsonl")).unwrap();
        assert!(read(&dir).unwrap().weights.is_none());
        std::fs::remove_file(dir.join("world.json")).unwrap();
        let e = read(&dir).unwrap_err().to_string();
        assert!(e.contains("world.json"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
