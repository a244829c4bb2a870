//! The seam between the lockstep protocol and what carries it. The world's engine talks to
//! a [`WorldEnd`], the agent runtime to an [`AgentEnd`]; iceoryx2 (one host, shared memory)
//! is one implementation of each ([`super::Iceoryx2World`], [`super::Iceoryx2Agent`]), and another
//! transport is another implementation, with nothing above the seam changed.
//!
//! Liveness is part of the seam: the world asks its end whether an agent it did not start
//! is alive, and gets the answer with what told it ([`Liveness::detected_by`]).

use super::error::{ServeError, StepError};
use crate::plan::Detection;
use crate::view::{AgentId, Answer, Decision, View};
use crate::wire::{InputKind, InputMsg, WireError};
use std::time::Duration;

/// Monotonic clock (`CLOCK_MONOTONIC`, shared by every process of the machine), in ns: the
/// hop timestamps of every message.
pub fn monotonic_ns() -> u64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes into the timespec we own; CLOCK_MONOTONIC always exists.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

/// An input as the world received it: the message, copied out of the transport after
/// validation, and when it arrived.
#[derive(Debug, Clone)]
pub struct Received {
    /// The decision, or why it does not decode.
    pub decision: Result<Decision, WireError>,
    /// The message's timestamps: agent received, solve start, solve end, agent sent (ns).
    pub agent_ns: [u64; 4],
    /// When the world took it (ns).
    pub received_ns: u64,
}

/// The most sessions an [`Inbox`] names for its forged inputs.
pub const MAX_NAMED: usize = 8;

/// What the world gets back for one agent in one wait.
#[derive(Debug, Clone, Default)]
pub struct Inbox {
    /// The input for the step asked, if it came.
    pub input: Option<Received>,
    /// Messages that were not an input for the step asked (another step, a wrong id, a
    /// hello): never applied, only counted.
    pub rejected: u64,
    /// Inputs under this agent's key that did not carry its ticket (over Zenoh): forged,
    /// never applied.
    pub forged: u64,
    /// The sessions they named (each once, the first [`MAX_NAMED`] of them).
    pub forged_by: Vec<String>,
    /// Views this agent said it refused (not its ticket, or undecodable) since its last
    /// input (over Zenoh).
    pub refused_views: u64,
}

impl Inbox {
    /// Takes message `m`, received for agent `id` while the world waits for `awaited`: the
    /// input if it is the one asked for (its kind, step and id) and the first, else counted
    /// as rejected. Every transport's world end judges its messages here.
    pub fn take(&mut self, id: AgentId, awaited: Awaited, m: &InputMsg) {
        let wanted = match awaited {
            Awaited::Hello => m.kind == InputKind::Hello as u32,
            Awaited::Input(step) => {
                let answer = [InputKind::Decision as u32, InputKind::Failure as u32];
                answer.contains(&m.kind) && m.step == step
            }
        };
        if m.agent != id || !wanted || self.input.is_some() {
            self.rejected += 1;
            return;
        }
        self.input = Some(Received {
            decision: m.to_decision(),
            agent_ns: [m.received_ns, m.solve_start_ns, m.solve_end_ns, m.sent_ns],
            received_ns: monotonic_ns(),
        });
    }
}

/// Whether a world end's wait goes on: some agent of `wanted` has not answered in `got` (one
/// inbox per id, in order) and is still `alive` (no use waiting for the dead).
pub fn still_waiting(
    got: &[Inbox],
    wanted: &[AgentId],
    alive: &mut dyn FnMut(AgentId) -> bool,
) -> bool {
    got.iter()
        .zip(wanted)
        .any(|(g, &id)| g.input.is_none() && alive(id))
}

/// What the world waits for from its agents.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Awaited {
    /// The hello an agent sends once connected.
    Hello,
    /// The decision for this step.
    Input(u64),
}

/// What a transport knows of whether an agent is alive.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Liveness {
    /// Whether it may be alive (an agent the transport knows nothing of counts as alive:
    /// the deadline decides).
    pub alive: bool,
    /// Its process id on this machine, if it is alive there (what a kill is sent to).
    pub pid: Option<u32>,
    /// What told, as a fault's `detected_by`.
    pub detected_by: Detection,
}

/// The world's end of a run, whatever the transport.
pub trait WorldEnd {
    /// N.
    fn agents(&self) -> usize;

    /// Sends `view` to its agent (`view.agent`) and wakes it; returns the send time (ns).
    fn send_view(&self, view: &View) -> Result<u64, StepError>;

    /// Tells agent `id` to exit.
    fn send_stop(&self, id: AgentId) -> Result<(), StepError>;

    /// Waits until each agent of `ids` has sent what is `awaited`, or `deadline` has
    /// passed, or every one still missing is dead by `alive`. Sleeps between arrivals (no
    /// spinning); one [`Inbox`] per id, in the order of `ids`. `alive` need not be asked at
    /// every wake-up: once at the start and whenever a sleep runs out is enough (a death
    /// wakes nobody).
    fn collect(
        &self,
        ids: &[AgentId],
        awaited: Awaited,
        deadline: Duration,
        alive: &mut dyn FnMut(AgentId) -> bool,
    ) -> Result<Vec<Inbox>, StepError>;

    /// Whether agent `id` (one the world did not start) is alive, by the transport.
    fn liveness(&self, id: AgentId) -> Liveness;

    /// Messages so far on the keys of ids the run does not take over this transport (a
    /// peer's flood on ids not in the run), counted and dropped; 0 for a transport no one
    /// else can reach.
    fn stray(&self) -> u64 {
        0
    }

    /// Ends the run: closes the transport and removes whatever it left on the machine.
    fn close(self: Box<Self>);
}

/// What the world asked an agent.
#[derive(Debug, Clone, PartialEq)]
pub enum Order {
    /// Decide this view; it arrived at `received_ns`.
    Decide {
        /// The view.
        view: View,
        /// When the agent took it (ns).
        received_ns: u64,
    },
    /// Exit.
    Stop,
}

/// The timestamps an agent adds to its answer (ns).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Stamps {
    /// When it took the view.
    pub received_ns: u64,
    /// When its controller started.
    pub solve_start_ns: u64,
    /// When its controller ended.
    pub solve_end_ns: u64,
}

/// An agent's end of a run, whatever the transport.
pub trait AgentEnd {
    /// This agent's id.
    fn id(&self) -> AgentId;

    /// Waits (sleeping) for the world's next order. Fails when the world is gone (the
    /// transport checks while waiting; iceoryx2's end every [`super::WORLD_CHECK`]) or a
    /// view is malformed.
    fn next_order(&mut self) -> Result<Order, ServeError>;

    /// Sends `answer` (a decision, or the controller's failure) for `step`, with `stamps` and
    /// the send time, and wakes the world.
    fn answer(&mut self, step: u64, answer: &Answer, stamps: Stamps) -> Result<(), ServeError>;
}
