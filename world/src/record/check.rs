//! `tether-world check RUN_DIR`: recomputes a run's safety facts and outcome from its
//! `world.json` and `trajectory.csv` alone, with the world's own ground-truth code, and
//! reports every disagreement with its `summary.json`.

use crate::outcome::{Outcome, Referee};
use crate::record::read::ReadError;
use crate::record::summary::count_collisions;
use crate::record::world_file::WorldFile;
use crate::scenario::Scenario;
use crate::truth::GroundTruth;
use std::collections::BTreeMap;
use std::path::Path;
use tether_common::trajectory::{self, RowStatus, TrajectoryRow};
use tether_common::{SolveStatus, Vec2};

/// What the check found.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    /// Steps checked (states, the final one included).
    pub states: usize,
    /// The recomputed facts, by name, as `(recomputed, summary)`.
    pub facts: Vec<(String, String, String)>,
    /// The facts that disagree.
    pub disagreements: Vec<String>,
}

/// The rows of `dir`'s trajectory by step, then agent; every id checked against N and
/// every (step, agent) pair once.
pub(crate) fn rows(
    dir: &Path,
    n: usize,
) -> Result<BTreeMap<u64, BTreeMap<u32, TrajectoryRow>>, ReadError> {
    let path = dir.join(trajectory::FILE);
    let mut out: BTreeMap<u64, BTreeMap<u32, TrajectoryRow>> = BTreeMap::new();
    for row in trajectory::read(&path)? {
        let bad = |what: &str| ReadError::Malformed {
            path: path.clone(),
            at: format!("step {} agent {}", row.step, row.id),
            what: what.to_string(),
        };
        if row.id == 0 || row.id as usize > n {
            return Err(bad("no such agent"));
        }
        if out
            .entry(row.step)
            .or_default()
            .insert(row.id, row)
            .is_some()
        {
            return Err(bad("a second row for this step and agent"));
        }
    }
    Ok(out)
}

/// One recorded state, carried forward: the rows of step `step`, every agent's last recorded
/// position (its initial one before its first row), who has a row, and the ground truth over
/// those present.
pub(crate) struct RecordedState<'a> {
    /// The step k.
    pub step: u64,
    /// Its rows, by agent id.
    pub rows: &'a BTreeMap<u32, TrajectoryRow>,
    /// x_i(k) for every agent, in id order.
    pub positions: &'a [Vec2],
    /// Whether agent i+1 has a row at this step.
    pub present: &'a [bool],
    /// The ground truth over the present agents.
    pub truth: GroundTruth,
}

/// Walks `dir`'s trajectory state by state, in step order, with the world's own ground-truth
/// code: what `check` recomputes and what the playback shows start from the same states.
pub(crate) fn for_each_state(
    dir: &Path,
    scenario: &Scenario,
    mut visit: impl FnMut(RecordedState<'_>),
) -> Result<(), ReadError> {
    let n = scenario.agents();
    let mut positions = scenario.initial.clone();
    let mut present = vec![false; n];
    for (step, rows) in &rows(dir, n)? {
        for (i, here) in present.iter_mut().enumerate() {
            *here = rows.contains_key(&(i as u32 + 1));
        }
        for (&id, r) in rows {
            positions[id as usize - 1] = r.position();
        }
        let truth = GroundTruth::measure_present(
            &scenario.params,
            &scenario.obstacles,
            &positions,
            &present,
        );
        visit(RecordedState {
            step: *step,
            rows,
            positions: &positions,
            present: &present,
            truth,
        });
    }
    Ok(())
}

/// The ground-truth figures of a run recomputed from its `world.json` and `trajectory.csv`
/// alone, with the world's own code: what `check` compares with `summary.json`, and what
/// the supervisor writes into the summary of a run whose engine crashed.
#[derive(Debug, Clone, PartialEq)]
pub struct Recomputed {
    /// The run's `world.json`.
    pub world: WorldFile,
    /// Steps in the trajectory (states, the final one included).
    pub states: usize,
    /// The step of the last state in the trajectory (0 when it has none).
    pub last: u64,
    /// The outcome the rules gave, and the step they gave it at; `None` when they ended
    /// nothing (an interrupted or crashed run).
    pub ended: Option<(Outcome, u64)>,
    /// Collisions over every state, as `summary.json` counts them.
    pub collisions: u64,
    /// Smallest distance between two agents (m).
    pub min_agent_distance: f64,
    /// Smallest agent-obstacle surface distance (m); `None` without obstacles.
    pub min_obstacle_distance: Option<f64>,
    /// Smallest Fiedler value of `L_n` (3.10).
    pub min_fiedler: f64,
    /// Mean input magnitude per agent id over the rows of a step (not the final state's),
    /// summed in step order as `summary.json`'s `mean_input` (Table 3.1).
    pub mean_input: BTreeMap<String, f64>,
}

/// Recomputes the figures of the run in `dir` (see [`Recomputed`]).
pub fn recompute(dir: &Path) -> Result<Recomputed, ReadError> {
    let (world, scenario) = WorldFile::read_scenario(dir)?;
    let n = scenario.agents();
    let mut referee = Referee::new(n);
    let (mut min_pair, mut min_obstacle, mut min_fiedler) =
        (f64::INFINITY, f64::INFINITY, f64::INFINITY);
    let mut collisions = 0;
    let mut ended = None;
    let (mut last, mut states) = (0, 0);
    let (mut input_sum, mut input_steps) = (vec![0.0; n], vec![0u64; n]);
    for_each_state(dir, &scenario, |state| {
        let RecordedState {
            step,
            rows: agents,
            positions,
            present,
            truth,
        } = state;
        last = step;
        states += 1;
        if let Some((_, _, d)) = truth.closest_pair {
            min_pair = min_pair.min(d);
        }
        if let Some((_, d)) = truth.closest_obstacle {
            min_obstacle = min_obstacle.min(d);
        }
        min_fiedler = min_fiedler.min(truth.fiedler);
        let here: Vec<Vec2> = agents.values().map(|r| r.position()).collect();
        collisions += count_collisions(&scenario, &here);
        let arrived = (positions[n - 1] - scenario.target).norm() < 1e-9;
        if ended.is_none() {
            // the step the rules end the run at; rows beyond it are a disagreement
            ended = referee
                .judge(&scenario, step, positions, present, &truth, arrived)
                .map(|o| (o, step));
        }
        let inputs: Vec<Option<(Vec2, SolveStatus)>> = (1..=n as u32)
            .map(|id| {
                agents.get(&id).and_then(|r| match r.status {
                    RowStatus::Step(s) => Some((r.input(), s)),
                    RowStatus::End => None,
                })
            })
            .collect();
        for (i, d) in inputs.iter().enumerate() {
            if let Some((u, _)) = d {
                input_sum[i] += u.norm();
                input_steps[i] += 1;
            }
        }
        referee.observe(&scenario, &inputs);
    })?;
    let mean_input = input_sum
        .iter()
        .zip(&input_steps)
        .enumerate()
        .map(|(i, (sum, &count))| {
            let mean = if count > 0 { sum / count as f64 } else { 0.0 };
            ((i + 1).to_string(), mean)
        })
        .collect();
    Ok(Recomputed {
        world,
        states,
        last,
        ended,
        collisions,
        min_agent_distance: min_pair,
        min_obstacle_distance: (!scenario.obstacles.is_empty()).then_some(min_obstacle),
        min_fiedler,
        mean_input,
    })
}

/// Checks the run in `dir`.
pub fn check(dir: &Path) -> Result<Report, ReadError> {
    let r = recompute(dir)?;
    let summary = super::read::json(&dir.join("summary.json"))?;
    let mut facts = Facts::default();
    let outcome = outcome_named(&r, &summary);
    facts.add(
        "outcome",
        outcome.clone(),
        summary["outcome"].to_string(),
        summary["outcome"].as_str() == Some(outcome.as_str()),
    );
    let last = r.last;
    let end = r.ended.map(|(_, step)| step).unwrap_or(last);
    facts.add(
        "steps",
        end.to_string(),
        summary["steps"].to_string(),
        summary["steps"].as_u64() == Some(end),
    );
    facts.add("last state", last.to_string(), end.to_string(), last == end);
    facts.add(
        "collisions",
        r.collisions.to_string(),
        summary["collisions"].to_string(),
        summary["collisions"].as_u64() == Some(r.collisions),
    );
    facts.margins(&r, &summary);
    Ok(Report {
        states: r.states,
        facts: facts.facts,
        disagreements: facts.disagreements,
    })
}

/// The outcome the records give: the rules' own, or, for a run that did not end by them,
/// the summary's `interrupted` or `crashed`.
fn outcome_named(r: &Recomputed, summary: &serde_json::Value) -> String {
    match (r.ended.map(|(o, _)| o), summary["outcome"].as_str()) {
        (Some(o), _) => o.as_str().to_string(),
        // a run stopped from outside ends at a state its rules did not end
        (None, Some("interrupted")) => Outcome::Interrupted.as_str().to_string(),
        // a run whose engine died ends at the last state it recorded whole
        (None, Some("crashed")) => Outcome::Crashed.as_str().to_string(),
        (None, _) => "(none: the run did not end by its rules)".to_string(),
    }
}

/// The facts of a check as they are compared, and the disagreements among them.
#[derive(Default)]
struct Facts {
    facts: Vec<(String, String, String)>,
    disagreements: Vec<String>,
}

impl Facts {
    /// One fact: its name, the recomputed value, the summary's, and whether they agree.
    fn add(&mut self, name: &str, mine: String, theirs: String, agree: bool) {
        if !agree {
            self.disagreements.push(format!(
                "{name}: recomputed {mine}, summary.json says {theirs}"
            ));
        }
        self.facts.push((name.to_string(), mine, theirs));
    }

    /// The safety margins: the closest pair, the closest obstacle, the smallest Fiedler
    /// value, each equal to the summary's within round-off.
    fn margins(&mut self, r: &Recomputed, summary: &serde_json::Value) {
        let number = |key: &str| summary[key].as_f64();
        // a figure with nothing to measure (no state yet, or a Fiedler value past its cap)
        // is not finite here and `null` in the summary, where JSON has no infinity
        let close = |a: f64, b: Option<f64>| match b {
            Some(b) => (a - b).abs() <= 1e-12 * (1.0 + a.abs()),
            None => !a.is_finite(),
        };
        self.add(
            "min_agent_distance",
            r.min_agent_distance.to_string(),
            summary["min_agent_distance"].to_string(),
            close(r.min_agent_distance, number("min_agent_distance")),
        );
        let obstacle_ok = match r.min_obstacle_distance {
            None => summary["min_obstacle_distance"].is_null(),
            Some(d) => close(d, number("min_obstacle_distance")),
        };
        // a run without obstacles has no obstacle distance: `none` on both sides, not `inf`
        // recomputed beside `null` in the summary
        let recomputed_obstacle = r
            .min_obstacle_distance
            .map_or_else(|| "none".to_string(), |d| d.to_string());
        let summary_obstacle = match &summary["min_obstacle_distance"] {
            serde_json::Value::Null => "none".to_string(),
            v => v.to_string(),
        };
        self.add(
            "min_obstacle_distance",
            recomputed_obstacle,
            summary_obstacle,
            obstacle_ok,
        );
        self.add(
            "min_fiedler",
            r.min_fiedler.to_string(),
            summary["min_fiedler"].to_string(),
            close(r.min_fiedler, number("min_fiedler")),
        );
    }
}
