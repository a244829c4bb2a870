//! Scenarios: the file format ([`file`](mod@file)), the corridor geometry ([`corridor`]), the initial
//! formations ([`formation`]), and their resolution into the [`Scenario`] a run uses,
//! after presets, defaults and `--set` overrides, validated with errors that name the file,
//! the line and the field.

mod build;
pub mod corridor;
mod error;
pub mod file;
pub mod formation;
mod initial;
mod lines;
mod load;
mod walls;

pub use build::{MAX_SCENARIO_AGENTS, MAX_STEPS, MAX_TURNS, MAX_WALL_CIRCLES};
pub use error::ScenarioError;
pub use load::{load, load_str, parse_override, presets, Override, OverrideError, Source};

use crate::imperfection::Imperfection;
use serde::Serialize;
use std::path::PathBuf;
use tether_common::{Briefing, Circle, Dynamics, Params, RunPlan, Vec2};

/// A line the whole flock must pass for a corridor run to be `reached` (decision 7 in
/// docs/decisions.md): a point is past it when `(x - point) . direction > 0`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ExitLine {
    /// A point of the line: the end of the centre line.
    pub point: Vec2,
    /// Unit normal pointing out of the corridor.
    pub direction: Vec2,
}

impl ExitLine {
    /// Whether `x` is past the line.
    pub fn passed(&self, x: Vec2) -> bool {
        (x - self.point).dot(&self.direction) > 0.0
    }
}

/// A scenario resolved for a run: everything the world needs, nothing left to default.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Scenario {
    /// Name used in records.
    pub name: String,
    /// Where it came from (a file path or `preset:NAME`).
    pub source: String,
    /// Seed of the generated formation.
    pub seed: u64,
    /// The controller parameters, validated.
    pub params: Params,
    /// Every obstacle circle.
    pub obstacles: Vec<Circle>,
    /// The corridor's centre line, entrance first.
    pub centre_line: Vec<Vec2>,
    /// The leader's waypoints after its start: the centre line, then the target (last).
    pub path: Vec<Vec2>,
    /// The target only the leader knows.
    pub target: Vec2,
    /// Exit line of a walled corridor; `None` when obstacle-free.
    pub exit: Option<ExitLine>,
    /// Arrival radius around the target for obstacle-free runs (m).
    pub goal_radius: f64,
    /// Initial positions, index = id - 1 (the leader last).
    pub initial: Vec<Vec2>,
    /// The agents' motion model and bounds (decision 14 in docs/decisions.md).
    pub dynamics: Dynamics,
    /// The leader's speed profile (`leader.profile`), if any.
    pub profile: Option<tether_common::profile::Profile>,
    /// Every agent's initial heading (rad): the first leg's direction; every body starts at
    /// rest.
    pub initial_heading: f64,
    /// Step limit: a run still going at this step ends as `timeout`.
    pub max_steps: u64,
    /// K of the deadlock outcome.
    pub deadlock_steps: u64,
    /// W of the deadlock outcome.
    pub stall_steps: u64,
    /// Stall threshold as a fraction of `u_N`.
    pub stall_fraction: f64,
    /// The `--set` overrides it was loaded with, as `key=value` in the order given.
    pub overrides: Vec<String>,
    /// Its sensors' and motors' imperfections, drawn from `seed` (none by default).
    pub imperfection: Imperfection,
    /// Its `[agents]` table: the command (as words) started for each of these ids in
    /// processes mode; `--agent` replaces an id's.
    pub commands: std::collections::BTreeMap<tether_common::AgentId, Vec<String>>,
}

impl Scenario {
    /// Length of the leader's path from its start to the target (m).
    pub fn path_length(&self) -> f64 {
        let start = self.initial[self.initial.len() - 1];
        std::iter::once(start)
            .chain(self.path.iter().copied())
            .collect::<Vec<_>>()
            .windows(2)
            .map(|w| (w[1] - w[0]).norm())
            .sum()
    }

    /// The title of its figures: the name, then the `--set` overrides in brackets when there
    /// are any, e.g. `fig3-14 (params.los_margin=min)`.
    pub fn title(&self) -> String {
        if self.overrides.is_empty() {
            self.name.clone()
        } else {
            format!("{} ({})", self.name, self.overrides.join(", "))
        }
    }

    /// The leader's id (N).
    pub fn leader(&self) -> u32 {
        self.params.leader_id()
    }

    /// Number of agents N.
    pub fn agents(&self) -> usize {
        self.params.agents
    }

    /// What the agents of this scenario are told for a run of `plan`, followers dumping their
    /// problems into `dump_dir` when given.
    pub fn briefing(&self, plan: &RunPlan, dump_dir: Option<PathBuf>) -> Briefing {
        Briefing {
            agents: self.agents(),
            params: self.params.clone(),
            path: self.path.iter().map(|p| [p.x, p.y]).collect(),
            plan: plan.clone(),
            dynamics: self.dynamics,
            profile: self.profile.clone(),
            dump_dir,
        }
    }
}
