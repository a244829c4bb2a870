//! One step of a run as the world loop records it: the state with its ground truth, what
//! each agent did ([`AgentStep`]), and when the step's parts happened ([`StepTiming`],
//! [`Hops`]).

use super::fault::AgentFault;
use crate::truth::GroundTruth;
use tether_common::{AgentId, BodyState, Decision, SolveStatus, Vec2};

/// What one agent did at one step.
#[derive(Debug, Clone, PartialEq)]
pub struct AgentStep {
    /// The agent's id (the leader is N).
    pub id: AgentId,
    /// Its position at the start of the step, `x(k)`.
    pub position: Vec2,
    /// The step's displacement `x(k+1) - x(k)`: the input applied, `u(k)` of (3.1), under
    /// the thesis's point mass (zero when none was).
    pub input: Vec2,
    /// Under `double` and `unicycle`: the body's state at `x(k)` and the input it applied
    /// (decision 14 in docs/decisions.md); `None` under `single`.
    pub body: Option<BodyStep>,
    /// How its decision ended (`frozen` when none was applied).
    pub status: SolveStatus,
    /// Its decision, if it gave one.
    pub decision: Option<Decision>,
    /// Its fault at this step, if any.
    pub fault: Option<AgentFault>,
}

/// A body's part of one agent's step under `double` or `unicycle`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyStep {
    /// Its velocity and heading at step k.
    pub state: BodyState,
    /// The input as applied after saturation (acceleration, or speed and turn rate; zero
    /// when none was applied: the body then halts).
    pub applied: Vec2,
}

/// One step of a run: the state `x(k)` with its ground truth, and what every agent in the
/// world did. The last record of a run holds the final state and no decisions.
#[derive(Debug, Clone, PartialEq)]
pub struct StepRecord {
    /// The step k whose state `x(k)` this is.
    pub step: u64,
    /// One entry per agent in the world, by id.
    pub agents: Vec<AgentStep>,
    /// Ground truth of `x(k)`.
    pub truth: GroundTruth,
    /// Whether this is the final state (no decisions were taken at it).
    pub last: bool,
    /// When the step's parts happened (none for the final state).
    pub timing: Option<StepTiming>,
    /// Each agent's tick in a paced run (`--pace-ms`); empty otherwise.
    pub pacing: Vec<super::PaceRow>,
}

/// The world's own timestamps of one step (`CLOCK_MONOTONIC`, ns) and the agents' hops.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StepTiming {
    /// The step started (before sensing).
    pub started_ns: u64,
    /// Every input of the step was applied.
    pub applied_ns: u64,
    /// Time spent waiting for the flock's decisions (ns).
    pub flock_ns: u64,
    /// The timestamps of each agent that answered, from view sent to input received.
    pub hops: Vec<Hops>,
}

/// The timestamps of one agent's step, every one from `CLOCK_MONOTONIC` (ns, shared by every
/// process of the machine), in order: the world sent the view, the agent received it, its
/// solve started, its solve ended, it sent the input, the world received it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Hops {
    /// The agent whose step they time.
    pub agent: AgentId,
    /// The step k they belong to.
    pub step: u64,
    /// The six stamps in order.
    pub ns: [u64; 6],
}
