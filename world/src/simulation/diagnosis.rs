//! The diagnosis of a disconnection (issue 14): when the ground-truth `G_n` (3.9) first
//! loses connectivity between the states `x(k-1)` and `x(k)`, which components it split
//! into, which link broke and past which limit, and what the link's two agents did at step
//! `k-1`: the status of their decision and the hard limit of the MPC's safe set that bound
//! them.
//!
//! Everything here is a pure function of the two step records (positions, decisions,
//! ground truth), the parameters, the obstacles and the solver settings: it reads the run,
//! never steers it, so no trajectory changes.
//!
//! **Binding.** A follower's safe set at step `k-1` ([`Limits`] of `tether_agent::mpc`) is
//! rebuilt from what it sensed then: in `simultaneous` mode every agent at `x(k-1)`, in
//! `sequential` mode the lower ids already at `x(k)` (decision 1 in docs/decisions.md), the
//! view made by the world's own sensors (3.4)-(3.7), and its active links `N_i^sigma` read
//! from its decision's weights. Each kind of limit (collision `D_c` (3.2), obstacle `D_o`
//! (3.3), line of sight `D_l` (3.5), link `D_n` (2.6)) is then evaluated at the follower's
//! new position. A limit *binds* when the new position lies within [`BINDING_TOLERANCE`] of
//! its boundary, the boundary already tightened by the solver's constraint back-off (or
//! past it); of several, the one with the largest violation is reported. The leader has no
//! hard limits: its binding is `none`.

use crate::report::StepRecord;
use crate::sensing::Sensors;
use serde::Serialize;
use tether_agent::mpc::{Limits, Motion, Problem, Stage};
use tether_agent::potential::Link;
use tether_common::geometry::min_clearance;
use tether_common::graph::{self, Edge};
use tether_common::{AgentId, Circle, Decision, Params, SolveStatus, SolverSettings};
use tether_common::{UpdateMode, Vec2, View};

/// How close to its (backed-off) boundary a hard limit must be to count as binding (m).
/// Clarabel's interior-point iterates stop about 1e-8 m inside an active constraint, so
/// 1e-6 m separates an active limit from an inactive one with room to spare.
pub const BINDING_TOLERANCE: f64 = 1e-6;

/// Which hard limit of a follower's safe set bound it, if any.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Binding {
    /// No hard limit was within [`BINDING_TOLERANCE`]: only the soft terms of J held it.
    #[serde(rename = "none")]
    None,
    /// The collision limit `D_c` against a sensed agent (3.2).
    #[serde(rename = "d_c")]
    Dc,
    /// The link limit `D_n` of an active link (2.6).
    #[serde(rename = "d_n")]
    Dn,
    /// The line-of-sight limit `D_l` of an active link past an obstacle (3.5).
    #[serde(rename = "d_l")]
    Dl,
    /// The obstacle limit `D_o` (3.3).
    #[serde(rename = "d_o")]
    Do,
}

impl Binding {
    /// The name used in records (`none`, `d_c`, `d_n`, `d_l`, `d_o`).
    pub fn as_str(self) -> &'static str {
        match self {
            Self::None => "none",
            Self::Dc => "d_c",
            Self::Dn => "d_n",
            Self::Dl => "d_l",
            Self::Do => "d_o",
        }
    }
}

/// Which limit of `G_n` a broken link crossed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Crossed {
    /// The two agents ended farther apart than `D_n`.
    #[serde(rename = "d_n")]
    Dn,
    /// Their line of sight came closer than `D_l` to an obstacle (3.5).
    LineOfSight,
}

impl Crossed {
    /// The name used in records (`d_n`, `line_of_sight`).
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Dn => "d_n",
            Self::LineOfSight => "line_of_sight",
        }
    }
}

/// The `G_n` edge whose loss split the graph, measured at `x(k)`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BrokenLink {
    /// Its two agents, lower id first.
    pub agents: [AgentId; 2],
    /// Their distance at `x(k)` (m).
    pub distance: f64,
    /// The clearance of their line of sight to the nearest obstacle surface at `x(k)` (m);
    /// `null` without obstacles.
    pub los_clearance: Option<f64>,
    /// The limit it crossed (the one crossed farther, when both were).
    pub crossed: Crossed,
}

/// What one of the broken link's agents did at step `k-1`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LinkAgent {
    /// The agent's id.
    pub id: AgentId,
    /// How its step `k-1` decision ended.
    pub status: SolveStatus,
    /// The hard limit that bound it at `x(k)`.
    pub binding: Binding,
}

/// The first loss of connectivity of `G_n`, as `summary.json` (`disconnection`) and
/// `events.jsonl` (kind `disconnection`) record it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Disconnection {
    /// The step k of the first disconnected state `x(k)`.
    pub step: u64,
    /// The components of `G_n` at `x(k)`, each by increasing id, ordered by their lowest id.
    pub components: Vec<Vec<AgentId>>,
    /// The link that broke; `null` when no edge of `x(k-1)` separates the components (an
    /// agent was removed, or the first state is already split).
    pub link: Option<BrokenLink>,
    /// The link's two agents, in the order of `link.agents`.
    pub agents: Vec<LinkAgent>,
}

/// The disconnection as a line of `events.jsonl`: `{"kind": "disconnection", ...}`, then the
/// fields of [`Disconnection`] in their order.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DisconnectionEvent {
    kind: &'static str,
    #[serde(flatten)]
    disconnection: Disconnection,
}

impl DisconnectionEvent {
    /// The event of `disconnection`.
    pub fn new(disconnection: Disconnection) -> Self {
        Self {
            kind: "disconnection",
            disconnection,
        }
    }
}

/// What a diagnosis needs besides the two records: the scenario's world and the solver's
/// settings (those the followers' safe sets were built with).
#[derive(Debug, Clone, Copy)]
pub struct Context<'a> {
    /// The parameters in force.
    pub params: &'a Params,
    /// Every obstacle circle.
    pub obstacles: &'a [Circle],
    /// The update order of the run.
    pub update: UpdateMode,
    /// The followers' solver settings (back-off, step box).
    pub solver: &'a SolverSettings,
}

/// A record's configuration as arrays over every id (index = id - 1): positions and
/// whether the agent is in the world.
pub fn configuration(n: usize, record: &StepRecord) -> (Vec<Vec2>, Vec<bool>) {
    let mut positions = vec![Vec2::zeros(); n];
    let mut present = vec![false; n];
    for a in &record.agents {
        let i = a.id as usize - 1;
        if i < n {
            positions[i] = a.position;
            present[i] = true;
        }
    }
    (positions, present)
}

/// The connected components of the graph on the `present` vertices with `edges` (0-based),
/// as ids (index + 1), each by increasing id, ordered by their lowest id.
pub fn components(present: &[bool], edges: &[Edge]) -> Vec<Vec<AgentId>> {
    graph::components(present, edges)
        .into_iter()
        .map(|part| part.into_iter().map(|i| i as AgentId + 1).collect())
        .collect()
}

/// Diagnoses the split between `before` (the record of `x(k-1)` with the step's decisions)
/// and `after` (the record of `x(k)`), for a run whose leader is `leader`. `None` when
/// `after`'s `G_n` is connected.
pub fn diagnose(
    ctx: &Context,
    leader: AgentId,
    before: Option<&StepRecord>,
    after: &StepRecord,
) -> Option<Disconnection> {
    if after.truth.connected {
        return None;
    }
    let n = ctx.params.agents;
    let (x_after, present) = configuration(n, after);
    let components = components(&present, &after.truth.neighbours);
    let part = |i: usize| {
        components
            .iter()
            .position(|c| c.contains(&(i as AgentId + 1)))
    };
    let mut out = Disconnection {
        step: after.step,
        components: components.clone(),
        link: None,
        agents: Vec::new(),
    };
    let Some(before) = before else {
        return Some(out);
    };
    let (x_before, present_before) = configuration(n, before);
    let best = broken_link(ctx, &before.truth.neighbours, after, &x_after, &part);
    // no edge of x(k-1) separates the components (an agent between them was removed):
    // the record stands without a link
    let Some((_, link)) = best else {
        return Some(out);
    };
    let moved = Moved {
        before: &x_before,
        present: &present_before,
        after: &x_after,
    };
    out.agents = link
        .agents
        .iter()
        .map(|&id| link_agent(ctx, leader, before, &moved, id))
        .collect();
    out.link = Some(link);
    Some(out)
}

/// Of the links of `x(k-1)` (`neighbours`) that `after` lost between two of its
/// components (`part` of an agent index), the one past its limit by most at `x(k)`: `D_n`
/// or the line of sight, whichever it crossed further.
fn broken_link(
    ctx: &Context,
    neighbours: &[Edge],
    after: &StepRecord,
    x_after: &[Vec2],
    part: &dyn Fn(usize) -> Option<usize>,
) -> Option<(f64, BrokenLink)> {
    let mut best: Option<(f64, BrokenLink)> = None;
    for &(i, j) in neighbours {
        let separated = part(i).is_some() && part(j).is_some() && part(i) != part(j);
        if !separated || after.truth.neighbours.contains(&(i, j)) {
            continue;
        }
        let (a, b) = (x_after[i], x_after[j]);
        let distance = (a - b).norm();
        let los_clearance = min_clearance(a, b, ctx.obstacles).map(|c| c.1);
        let past_dn = distance - ctx.params.d_n;
        let past_los = los_clearance.map_or(f64::NEG_INFINITY, |c| ctx.params.d_l - c);
        let (excess, crossed) = if past_dn >= past_los {
            (past_dn, Crossed::Dn)
        } else {
            (past_los, Crossed::LineOfSight)
        };
        if best.as_ref().is_none_or(|b| excess > b.0) {
            let link = BrokenLink {
                agents: [i as AgentId + 1, j as AgentId + 1],
                distance,
                los_clearance,
                crossed,
            };
            best = Some((excess, link));
        }
    }
    best
}

/// Agent `id` at one end of the broken link: how its step ended and which hard limit
/// bound its decision (none for the leader, or for an agent that made none).
fn link_agent(
    ctx: &Context,
    leader: AgentId,
    before: &StepRecord,
    moved: &Moved,
    id: AgentId,
) -> LinkAgent {
    let step = before.agents.iter().find(|a| a.id == id);
    let binding = match step.and_then(|a| a.decision.as_ref()) {
        Some(d) if id != leader => binding(ctx, moved, id, d),
        _ => Binding::None,
    };
    LinkAgent {
        id,
        status: step.map_or(SolveStatus::Frozen, |a| a.status),
        binding,
    }
}

/// One step's configurations: `x(k-1)` with the agents then in the world, and `x(k)`.
#[derive(Debug, Clone, Copy)]
pub struct Moved<'a> {
    /// Positions at `x(k-1)`, index = id - 1.
    pub before: &'a [Vec2],
    /// Whether each agent was in the world at step `k-1`.
    pub present: &'a [bool],
    /// Positions at `x(k)`, index = id - 1.
    pub after: &'a [Vec2],
}

/// The view follower `id` decided on at step `k-1`, as its sensors gave it (without the
/// scenario's noise): in sequential mode the lower ids had already moved.
fn sensed_view(ctx: &Context, moved: &Moved, id: AgentId) -> View {
    let i = id as usize - 1;
    let sensed: Vec<Vec2> = (0..moved.before.len())
        .map(|j| match ctx.update {
            UpdateMode::Sequential if j < i => moved.after[j],
            _ => moved.before[j],
        })
        .collect();
    Sensors::new(ctx.params, ctx.obstacles).view(
        None,
        None,
        0,
        id,
        &sensed,
        moved.present,
        Vec2::zeros(),
        false,
    )
}

/// The hard limit that bound follower `id` at its new position `x_i(k)`, its safe set
/// rebuilt from the view it decided on at step `k-1` (see the module's doc) and its
/// decision `decision` (whose weights name its active links).
pub fn binding(ctx: &Context, moved: &Moved, id: AgentId, decision: &Decision) -> Binding {
    let i = id as usize - 1;
    let view = sensed_view(ctx, moved, id);
    let y = moved.after[i] - moved.before[i];
    let circles = view.finite_obstacles();
    let agents: Vec<Vec2> = view.agents.iter().map(|a| a.offset).collect();
    let links: Vec<Link> = view
        .agents
        .iter()
        .filter(|a| decision.weights.iter().any(|w| w.0 == a.id))
        .map(|a| Link {
            id: a.id,
            position: a.offset,
            weight: 0.0,
        })
        .collect();
    let limits = |agents: &[Vec2], links: &[Link], obstacles: &[Circle]| {
        let problem = Problem {
            params: ctx.params,
            update: ctx.update,
            obstacles,
            stages: vec![Stage {
                links: links.to_vec(),
                others: Vec::new(),
                agents: agents.to_vec(),
                yields: Vec::new(),
                link_velocities: Vec::new(),
                link_moves: Vec::new(),
            }],
            cohesion: 0.0,
            // the limits are on positions, whatever the body
            motion: Motion::single(),
        };
        Limits::new(&problem, ctx.solver)
    };
    let collision = limits(&agents, &[], &[]);
    let obstacle = limits(&[], &[], &circles);
    // links and obstacles: the obstacle half-planes first, then the line-of-sight ones,
    // then the link balls, as `Limits::new` writes them
    let linked = limits(&[], &links, &circles);
    let sight = Limits {
        half_planes: linked.half_planes[obstacle.half_planes.len()..].to_vec(),
        balls: Vec::new(),
    };
    let link = Limits {
        half_planes: Vec::new(),
        balls: linked.balls,
    };
    [
        (Binding::Dc, collision.violation(&[y])),
        (Binding::Dn, link.violation(&[y])),
        (Binding::Dl, sight.violation(&[y])),
        (Binding::Do, obstacle.violation(&[y])),
    ]
    .into_iter()
    .filter(|k| k.1 >= -BINDING_TOLERANCE)
    .fold((Binding::None, f64::NEG_INFINITY), |best, k| {
        if k.1 > best.1 {
            k
        } else {
            best
        }
    })
    .0
}

#[cfg(test)]
#[path = "diagnosis_tests.rs"]
pub(crate) mod tests;
