//! What an agent is told before its first step, whatever carries it: the in-process engine
//! hands it to the controllers directly, the processes runtime sends it inside the run
//! configuration.

use super::RunPlan;
use crate::{AgentId, Dynamics, Params, Vec2};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// Everything a controller of one run is built from (see `tether_agent::build` and
/// `tether_leader::build`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Briefing {
    /// N, the flock's size; the leader is agent N.
    pub agents: usize,
    /// The run's parameters (thesis 3.3).
    pub params: Params,
    /// The leader's waypoints, its target last (m). Only the leader uses them.
    pub path: Vec<[f64; 2]>,
    /// How the run goes.
    pub plan: RunPlan,
    /// The agents' motion model and bounds (the thesis's point mass unless a scenario says
    /// otherwise).
    #[serde(default)]
    pub dynamics: Dynamics,
    /// The leader's speed profile (`leader.profile`), if the scenario has one.
    #[serde(default)]
    pub profile: Option<crate::profile::Profile>,
    /// The folder into which followers write their problems (`--dump-problems`), each its own
    /// `problems-<id>.jsonl`, merged by the world at the end.
    #[serde(default)]
    pub dump_dir: Option<PathBuf>,
}

impl Briefing {
    /// The leader's id, N.
    pub fn leader(&self) -> AgentId {
        self.agents as AgentId
    }

    /// The leader's waypoints as vectors.
    pub fn waypoints(&self) -> Vec<Vec2> {
        self.path.iter().map(|p| Vec2::new(p[0], p[1])).collect()
    }

    /// Where follower `id` writes its problems, when they are dumped.
    pub fn dump_file(&self, id: AgentId) -> Option<PathBuf> {
        self.dump_dir
            .as_ref()
            .map(|dir| dir.join(format!("problems-{id}.jsonl")))
    }
}
