//! The agents as the world loop sees them: a [`Flock`] turns the views of one step into
//! replies, whatever runs the controllers. [`InProcess`] calls them directly; [`processes`]
//! runs each agent as its own process. A reply is a decision or an [`AgentFault`]. A paced
//! run's bookkeeping is [`pace`]; its replay, [`script`].

pub mod in_process;
pub mod pace;
pub mod processes;
pub mod script;

pub use in_process::InProcess;

pub use crate::report::{AgentFault, FaultAction, Hops, Reply};
use crate::report::{Event, PaceRow};
use tether_common::{AgentId, View};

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

    /// Each agent's tick of the step just decided, in a paced run (`--pace-ms`); empty
    /// otherwise.
    fn take_pacing(&mut self) -> Vec<PaceRow> {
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
