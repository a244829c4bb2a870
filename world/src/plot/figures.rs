//! What a figure draws: the static [`Scene`] and one [`Frame`] per recorded step, made from a
//! scenario and the records of a run; and [`run_plots`], the figures every run writes.

use super::{fiedler, inputs, snapshots, PlotError};
use crate::report::StepRecord;
use crate::scenario::Scenario;
use crate::simulation::diagnosis::Disconnection;
use std::path::Path;
use tether_common::{BodyState, Circle, Vec2};

/// One agent in a [`Frame`].
#[derive(Debug, Clone, PartialEq)]
pub struct AgentAt {
    /// The agent's id.
    pub id: u32,
    /// Its position (m).
    pub position: Vec2,
    /// Its input `u_i(k)` (m per step).
    pub input: Vec2,
    /// Its body (velocity and heading), under `double` and `unicycle`.
    pub body: Option<BodyState>,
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
    /// The title: the scenario's name with its `--set` overrides ([`Scenario::title`]).
    pub title: String,
    /// Circular obstacles, drawn at true scale.
    pub obstacles: &'a [Circle],
    /// The corridor's centre line (a polyline; may be empty).
    pub centre_line: &'a [Vec2],
    /// The leader's target, if any.
    pub target: Option<Vec2>,
    /// The leader's id.
    pub leader: u32,
    /// The link whose loss split `G_n`, marked on its snapshot; `None` when it never split.
    pub broken: Option<Broken>,
}

/// The broken link of a disconnection (see [`crate::simulation::diagnosis`]), as a map
/// marks it: dashed red on the snapshot of the first disconnected step, labelled.
#[derive(Debug, Clone, PartialEq)]
pub struct Broken {
    /// The step k of the first disconnected state.
    pub step: u64,
    /// The link's two agents.
    pub agents: [u32; 2],
    /// The label beside it, e.g. `4-5 broke (d_n, 1.010 m)`.
    pub label: String,
}

impl Broken {
    /// The mark of `d`; `None` when no link broke.
    pub fn of(d: &Disconnection) -> Option<Self> {
        let l = d.link.as_ref()?;
        Some(Self {
            step: d.step,
            agents: l.agents,
            label: format!(
                "{}-{} broke at k={} ({}, {:.3} m)",
                l.agents[0],
                l.agents[1],
                d.step,
                l.crossed.as_str(),
                l.distance
            ),
        })
    }
}

/// The static part of a scenario's pictures.
pub fn scene(s: &Scenario) -> Scene<'_> {
    Scene {
        title: s.title(),
        obstacles: &s.obstacles,
        centre_line: &s.centre_line,
        target: Some(s.target),
        leader: s.leader(),
        broken: None,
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
                        body: a.body.as_ref().map(|b| b.state),
                    })
                    .collect(),
                links,
                fiedler: r.truth.fiedler,
            }
        })
        .collect()
}

/// Writes `snapshots.svg` (the broken link of `disconnection` marked), `fiedler.svg` and
/// `inputs.svg` into `dir`.
pub fn run_plots(
    dir: &Path,
    s: &Scenario,
    steps: &[StepRecord],
    disconnection: Option<&Disconnection>,
) -> Result<(), PlotError> {
    let frames = frames(steps);
    let scene = Scene {
        broken: disconnection.and_then(Broken::of),
        ..scene(s)
    };
    snapshots(&dir.join("snapshots.svg"), &scene, &frames)?;
    fiedler(&dir.join("fiedler.svg"), &scene.title, &frames)?;
    inputs(&dir.join("inputs.svg"), &scene.title, s.leader(), &frames)
}
