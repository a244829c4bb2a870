//! What the world loop reports as it runs, below both the loop and the flock: each step's
//! record ([`step`]), the events worth noting in `events.jsonl` ([`event`]), each agent's
//! reply and fault ([`fault`]), and the [`Sink`] that receives them ([`sink`]).

pub mod event;
pub mod fault;
pub mod sink;
pub mod step;

pub use event::Event;
pub use fault::{AgentFault, FaultAction, Reply};
pub use sink::{Memory, Sink};
pub use step::{AgentStep, BodyStep, Hops, StepRecord, StepTiming};
