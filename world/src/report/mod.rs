//! What the world loop reports as it runs, below both the loop and the flock: each step's
//! record ([`step`]), the events worth noting in `events.jsonl` ([`event`]), each agent's
//! reply and fault ([`fault`]), a paced tick ([`pace`]), and the [`Sink`] that receives
//! them ([`sink`]).

pub mod event;
pub mod fault;
pub mod pace;
pub mod sink;
pub mod step;

pub use event::Event;
pub use fault::{AgentFault, FaultAction, Reply};
pub use pace::PaceRow;
pub use sink::{Memory, Sink};
pub use step::{AgentStep, BodyStep, Hops, StepRecord, StepTiming};
