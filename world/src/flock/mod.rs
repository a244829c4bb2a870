//! The agents as the world loop sees them: a [`Flock`] turns the views of one step into
//! replies, whatever runs the controllers. [`InProcess`] calls them directly; [`processes`]
//! runs each agent as its own process. A reply is a decision or an [`AgentFault`].

mod in_process;
pub mod processes;

pub use in_process::InProcess;

use crate::simulation::Event;
use serde::Serialize;
use tether_common::plan::{Detection, FaultKind};
use tether_common::{AgentId, Decision, View};

/// What the world did about a fault.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FaultAction {
    /// Nothing applied at this step; the agent goes on (a missed deadline, an invalid input).
    Skip,
    /// The agent is frozen where it is for the rest of the run; others still sense it.
    Freeze,
    /// The agent is taken out of the world.
    Remove,
    /// A new process was started for the agent, with fresh controller state (or, with a
    /// restart hold, caught up on its predecessor's views: see `processes`).
    Restart,
}

/// Why an agent gave no usable decision at a step.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AgentFault {
    /// The kind of fault (a missed deadline, a dead process, an invalid input, ...).
    pub kind: FaultKind,
    /// The fault in words, e.g. the error that revealed it.
    pub detail: String,
    /// How it was found out.
    pub detected_by: Detection,
    /// What the world did.
    pub action: FaultAction,
    /// The continuation of a fault already recorded (a frozen agent's later steps): not
    /// recorded again.
    #[serde(skip)]
    pub ongoing: bool,
}

impl AgentFault {
    /// A fault first seen at this step (not `ongoing`).
    pub fn new(
        kind: FaultKind,
        detail: impl Into<String>,
        detected_by: Detection,
        action: FaultAction,
    ) -> Self {
        Self {
            kind,
            detail: detail.into(),
            detected_by,
            action,
            ongoing: false,
        }
    }

    /// A frozen agent's later steps.
    pub fn frozen() -> Self {
        Self {
            ongoing: true,
            ..Self::new(
                FaultKind::Frozen,
                "frozen by an earlier fault",
                Detection::EarlierFault,
                FaultAction::Freeze,
            )
        }
    }
}

/// One agent's answer to a view.
pub type Reply = Result<Decision, AgentFault>;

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

/// The agents, wherever they run.
pub trait Flock {
    /// Hands each view to its agent (`view.agent`) and returns their replies in the same
    /// order. All views are of the same step.
    fn decide(&mut self, views: &[View]) -> Vec<Reply>;

    /// The timestamps of the replies given since the last call.
    fn take_hops(&mut self) -> Vec<Hops> {
        Vec::new()
    }

    /// Events of the flock's own since the last call, in causal order (an injected kill, a
    /// rejected message, the fault of a restart held within the step, an agent that rejoined).
    fn take_events(&mut self) -> Vec<Event> {
        Vec::new()
    }

    /// This flock as a [`Pipelined`] one, if its agents work elsewhere while the world goes
    /// on (processes); `None` (the default): the world hands it whole steps.
    fn pipelined(&mut self) -> Option<&mut dyn Pipelined> {
        None
    }
}

/// A flock whose agents work elsewhere (their own processes) while the world goes on. The
/// world hands it a simultaneous step's views one by one, each as soon as it is computed,
/// so the first agents solve while the world senses for the next (the views of a
/// simultaneous step are independent: all are of the step-k positions), then asks for
/// the replies. [`Flock::decide`] is `begin`, a `post` per view and `gather`.
pub trait Pipelined {
    /// Starts step `step` for the agents `ids`, in the order their views will come (the
    /// step's planned faults happen here, as at the start of [`Flock::decide`]).
    fn begin(&mut self, step: u64, ids: &[AgentId]);

    /// Sends `view`, one of the step's, to its agent at once.
    fn post(&mut self, view: &View);

    /// Waits for the replies to the views posted since [`Self::begin`]; one per id of
    /// `begin`, in that order.
    fn gather(&mut self) -> Vec<Reply>;
}
