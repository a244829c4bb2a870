//! What one agent's sensors give it at one step ([`View`]) and what its controller answers
//! ([`Decision`]). A view holds only what that agent senses (thesis 3.1.2): no leader flag,
//! no target, nothing beyond range or occluded.

use crate::dynamics::BodyState;
use crate::geometry::{Circle, Vec2};
use serde::{Deserialize, Serialize};

/// An agent's id: 1..=N, the leader is N.
pub type AgentId = u32;

/// Another agent as sensed: its identity and its position relative to the sensing agent
/// (`x_j - x_i`), (3.4)-(3.5).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SensedAgent {
    /// The sensed agent's id `j`.
    pub id: AgentId,
    /// `x_j - x_i` (m).
    pub offset: Vec2,
}

/// Everything agent `agent` senses at step `step`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct View {
    /// The time step k.
    pub step: u64,
    /// Whose view this is.
    pub agent: AgentId,
    /// Odometry: the agent's own displacement since its previous view, `x_i(k) - x_i(k-1)`
    /// (zero at the first view). With it a follower keeps its neighbours' history in a frame
    /// of its own (Assumption 2.3) without knowing where it is.
    pub odometry: Vec2,
    /// The agents within `D_s` whose line of sight keeps `D_l` clear of every obstacle
    /// (3.4)-(3.5), by increasing id.
    pub agents: Vec<SensedAgent>,
    /// The obstacle circles it sees (3.6)-(3.7), centres relative to the agent.
    pub obstacles: Vec<Circle>,
    /// The agent's absolute position: only in the leader's view (it navigates by it).
    pub own_position: Option<Vec2>,
    /// Proprioception: the agent's own velocity and heading (its body's state,
    /// [`BodyState`]); zero under the thesis's point mass, which has none.
    pub body: BodyState,
}

impl View {
    /// The sensed circles with a finite centre and a finite, non-negative radius: a corrupt
    /// circle is quarantined, never propagated into a controller.
    pub fn finite_obstacles(&self) -> Vec<Circle> {
        self.obstacles
            .iter()
            .filter(|c| {
                c.center.iter().all(|v| v.is_finite()) && c.radius.is_finite() && c.radius >= 0.0
            })
            .copied()
            .collect()
    }
}

/// How a controller's step ended. Shown in `trajectory.csv` under `status`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default, Hash)]
#[serde(rename_all = "snake_case")]
#[repr(u8)]
pub enum SolveStatus {
    /// The MPC converged to a safe input.
    #[default]
    Solved = 0,
    /// The MPC stopped at its iteration limit; the best safe iterate is applied
    /// (decision 6 in docs/decisions.md: solver trouble is not deadlock).
    IterationLimit = 1,
    /// No safe input existed (a deadlock step): the least-violating input of a
    /// soft-constrained solve is applied.
    Fallback = 2,
    /// The leader moved along its path.
    Path = 3,
    /// The leader is at its target and stays.
    Arrived = 4,
    /// No input was applied: the agent is frozen by a fault policy, or its input was
    /// rejected.
    Frozen = 5,
    /// The leader held its step so as not to stretch a link past `D_n` minus its margin
    /// (option `leader_wait`).
    Waiting = 6,
    /// The leader holds a stop of its speed profile (`leader.profile.stops`).
    Stopped = 7,
    /// Late at a paced tick (`--pace-ms`, `--late hold`): its last applied input applied
    /// again. Set by the world, never sent by an agent.
    LateHold = 8,
    /// Late at a paced tick (`--late stop`): no input applied. Set by the world, never sent
    /// by an agent.
    LateStop = 9,
}

impl SolveStatus {
    /// The name used in records.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Solved => "solved",
            Self::IterationLimit => "iteration_limit",
            Self::Fallback => "fallback",
            Self::Path => "path",
            Self::Arrived => "arrived",
            Self::Frozen => "frozen",
            Self::Waiting => "waiting",
            Self::Stopped => "stopped",
            Self::LateHold => "late_hold",
            Self::LateStop => "late_stop",
        }
    }

    /// The status of this record name, if any (the inverse of [`SolveStatus::as_str`]).
    pub fn from_name(name: &str) -> Option<Self> {
        (0u8..)
            .map_while(Self::from_code)
            .find(|s| s.as_str() == name)
    }

    /// The status with this wire code, if any.
    pub fn from_code(code: u8) -> Option<Self> {
        Some(match code {
            0 => Self::Solved,
            1 => Self::IterationLimit,
            2 => Self::Fallback,
            3 => Self::Path,
            4 => Self::Arrived,
            5 => Self::Frozen,
            6 => Self::Waiting,
            7 => Self::Stopped,
            8 => Self::LateHold,
            9 => Self::LateStop,
            _ => return None,
        })
    }

    /// Whether only the world gives this status (an agent's answer never carries it).
    pub fn is_world_only(self) -> bool {
        matches!(self, Self::LateHold | Self::LateStop)
    }
}

/// A controller's answer to one view.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct Decision {
    /// The input `u_i(k)` to apply (m).
    pub input: Vec2,
    /// How the step ended.
    pub status: SolveStatus,
    /// Sequential-convex-programming iterations.
    pub scp_iterations: u32,
    /// Interior-point iterations of Clarabel, summed over the SCP iterations.
    pub solver_iterations: u32,
    /// Wall time of the decision (µs). Never part of the trajectory: it is not deterministic.
    pub solve_us: f64,
    /// Neighbours in `N_i` whose link this agent deactivated at this step (`sigma_ij = 0`,
    /// the triplet rules (2.8)-(2.15)), by increasing id.
    pub inactive_links: Vec<AgentId>,
    /// The active neighbours `N_i^sigma` with their link weights `w_ij`, by increasing id.
    pub weights: Vec<(AgentId, f64)>,
}

/// Anything that turns a view into an input: the follower's MPC, the gradient controller,
/// the leader. Controllers are deterministic functions of their state and the view, so the
/// same run gives the same trajectory in one process or in many.
pub trait Controller: Send {
    /// Decide the input for this view.
    fn decide(&mut self, view: &View) -> Decision;

    /// Decide, or say why this controller could not (a Python controller that raised): the
    /// world records the failure as the agent's fault of that step and the run goes on.
    fn try_decide(&mut self, view: &View) -> Answer {
        Ok(self.decide(view))
    }
}

/// A controller's answer to one view: its decision, or why it gave none.
pub type Answer = Result<Decision, ControllerFailure>;

/// Why a controller gave no decision, in words (`ZeroDivisionError: division by zero`).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("the controller failed: {0}")]
pub struct ControllerFailure(pub String);
