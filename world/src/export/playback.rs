//! A stand-in for the run-folder reader `crate::record::playback` (owned by the viewer's
//! work), with its agreed API, until that reader is merged: the export is written against
//! these names and switches to the real reader by its `use` alone.

use crate::record::world_file::WorldFile;
use crate::scenario::Scenario;
use crate::simulation::metrics::GroundTruth;
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use tether_common::trajectory::{self, RowStatus};
use tether_common::{SolveStatus, Vec2};

/// A run folder read back: the scenario, every recorded state and the events.
#[derive(Debug, Clone)]
pub struct Playback {
    /// The scenario from `world.json`.
    pub scenario: Scenario,
    /// The leader's id (N).
    pub leader: u32,
    /// One frame per step of `trajectory.csv`, in order.
    pub steps: Vec<Frame>,
    /// Every line of `events.jsonl`, in order.
    pub events: Vec<serde_json::Value>,
    /// `summary.json`, when present.
    pub summary: Option<serde_json::Value>,
}

/// One recorded state x(k).
#[derive(Debug, Clone)]
pub struct Frame {
    /// The step k.
    pub step: u64,
    /// The agents present at x(k), in id order.
    pub agents: Vec<AgentState>,
    /// Active edges of `G_n` at x(k), as `(lo, hi)` ids.
    pub links: Vec<(u32, u32)>,
    /// Edges of `G_n` some follower has deactivated, as `(lo, hi)` ids.
    pub inactive: Vec<(u32, u32)>,
    /// The Fiedler value of `L_n` (3.10) at x(k).
    pub fiedler: f64,
}

/// One agent at one step.
#[derive(Debug, Clone, Copy)]
pub struct AgentState {
    /// Its id.
    pub id: u32,
    /// Its position x_i(k) (m).
    pub position: Vec2,
    /// Its input u_i(k) (m per step); zero at the final state.
    pub input: Vec2,
    /// The status of its decision (`frozen` at the final state, which has none).
    pub status: SolveStatus,
}

fn json_lines(path: &Path) -> Result<Vec<serde_json::Value>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| {
            serde_json::from_str(l).map_err(|e| format!("{} line {}: {e}", path.display(), i + 1))
        })
        .collect()
}

/// Reads the run folder `dir`; errors name the file.
pub fn read(dir: &Path) -> Result<Playback, String> {
    let world = WorldFile::read(dir)?;
    let scenario = world
        .scenario()
        .map_err(|e| format!("{}: {e}", dir.join("world.json").display()))?;
    let n = scenario.agents();
    let path = dir.join(trajectory::FILE);
    let mut rows: BTreeMap<u64, BTreeMap<u32, AgentState>> = BTreeMap::new();
    for r in trajectory::read(&path).map_err(|e| e.to_string())? {
        if r.id == 0 || r.id as usize > n {
            return Err(format!("{}: step {}: no agent {}", path.display(), r.step, r.id));
        }
        let status = match r.status {
            RowStatus::Step(s) => s,
            RowStatus::End => SolveStatus::Frozen,
        };
        let state = AgentState { id: r.id, position: r.position(), input: r.input(), status };
        rows.entry(r.step).or_default().insert(r.id, state);
    }
    let events = json_lines(&dir.join("events.jsonl"))?;
    let summary_path = dir.join("summary.json");
    let summary = match std::fs::read_to_string(&summary_path) {
        Ok(t) => Some(
            serde_json::from_str(&t).map_err(|e| format!("{}: {e}", summary_path.display()))?,
        ),
        Err(_) => None,
    };
    let mut off: BTreeSet<(u32, u32)> = BTreeSet::new();
    let mut next_event = 0;
    let mut positions = scenario.initial.clone();
    let mut steps = Vec::new();
    for (step, agents) in rows {
        while let Some(e) = events.get(next_event) {
            if e["step"].as_u64().is_none_or(|s| s > step) {
                break;
            }
            let (a, b) = (e["agent"].as_u64(), e["other"].as_u64());
            if let (Some(a), Some(b)) = (a, b) {
                let pair = ((a.min(b)) as u32, (a.max(b)) as u32);
                match e["kind"].as_str() {
                    Some("link_deactivated") => {
                        off.insert(pair);
                    }
                    Some("link_reactivated") => {
                        off.remove(&pair);
                    }
                    _ => {}
                }
            }
            next_event += 1;
        }
        let present: Vec<bool> = (1..=n as u32).map(|id| agents.contains_key(&id)).collect();
        for a in agents.values() {
            positions[a.id as usize - 1] = a.position;
        }
        let truth =
            GroundTruth::measure_present(&scenario.params, &scenario.obstacles, &positions, &present);
        let edges = truth.neighbours.iter().map(|&(i, j)| (i as u32 + 1, j as u32 + 1));
        let (inactive, links) = edges.partition(|e| off.contains(e));
        steps.push(Frame {
            step,
            agents: agents.into_values().collect(),
            links,
            inactive,
            fiedler: truth.fiedler,
        });
    }
    Ok(Playback { leader: scenario.leader(), scenario, steps, events, summary })
}
