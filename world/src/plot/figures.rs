//! What a figure draws: the static [`Scene`] and one [`Frame`] per recorded step, made from a
//! scenario and the records of a run; and [`run_plots`], the figures every run writes.

use super::{fiedler, inputs, snapshots, PlotError};
use crate::scenario::Scenario;
use crate::simulation::StepRecord;
use std::path::Path;
use tether_common::{Circle, Vec2};

/// One agent in a [`Frame`].
#[derive(Debug, Clone, PartialEq)]
pub struct AgentAt {
    /// The agent's id.
    pub id: u32,
    /// Its position (m).
    pub position: Vec2,
    /// Its input `u_i(k)` (m per step).
    pub input: Vec2,
}

/// What the plots need of one step of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// The step `k`.
    pub step: u64,
    /// The agents at that step.
    pub agents: Vec<AgentAt>,
    /// The active links, as pairs of agent ids.
    pub links: Vec<(u32, u32)>,
    /// The Fiedler value (algebraic connectivity) of the communication graph.
    pub fiedler: f64,
}

/// The static part of a map: title, obstacles, corridor centre line, target and leader.
#[derive(Debug, Clone)]
pub struct Scene<'a> {
    /// The title (usually the scenario's name).
    pub title: String,
    /// Circular obstacles, drawn at true scale.
    pub obstacles: &'a [Circle],
    /// The corridor's centre line (a polyline; may be empty).
    pub centre_line: &'a [Vec2],
    /// The leader's target, if any.
    pub target: Option<Vec2>,
    /// The leader's id.
    pub leader: u32,
}

/// The static part of a scenario's pictures.
pub fn scene(s: &Scenario) -> Scene<'_> {
    Scene {
        title: s.name.clone(),
        obstacles: &s.obstacles,
        centre_line: &s.centre_line,
        target: Some(s.target),
        leader: s.leader(),
    }
}

/// One frame per recorded step: positions, inputs, the links the agents keep active
/// (`N_i^sigma`, as each agent reported it) and the Fiedler value.
pub fn frames(steps: &[StepRecord]) -> Vec<Frame> {
    steps
        .iter()
        .map(|r| {
            let mut links: Vec<(u32, u32)> = r
                .agents
                .iter()
                .filter_map(|a| a.decision.as_ref().map(|d| (a.id, d)))
                .flat_map(|(i, d)| d.weights.iter().map(move |&(j, _)| (i.min(j), i.max(j))))
                .collect();
            links.sort_unstable();
            links.dedup();
            Frame {
                step: r.step,
                agents: r
                    .agents
                    .iter()
                    .map(|a| AgentAt {
                        id: a.id,
                        position: a.position,
                        input: a.input,
                    })
                    .collect(),
                links,
                fiedler: r.truth.fiedler,
            }
        })
        .collect()
}

/// Writes `snapshots.svg`, `fiedler.svg` and `inputs.svg` into `dir`.
pub fn run_plots(dir: &Path, s: &Scenario, steps: &[StepRecord]) -> Result<(), PlotError> {
    let frames = frames(steps);
    snapshots(&dir.join("snapshots.svg"), &scene(s), &frames)?;
    fiedler(&dir.join("fiedler.svg"), &s.name, &frames)?;
    inputs(&dir.join("inputs.svg"), &s.name, s.leader(), &frames)
}
