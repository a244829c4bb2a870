//! The simulation: the world loop over the ground truth ([`engine`]), what each agent senses
//! ([`sensing`], (3.4)-(3.7)), the ground truth's graphs and margins ([`metrics`]), how a run
//! ends ([`outcome`]), what the loop reports as it runs ([`events`]), and, read from those
//! records, the diagnosis of a disconnection ([`diagnosis`]) and the class of a failed run
//! ([`failure`]).

pub mod diagnosis;
pub mod engine;
pub mod events;
pub mod failure;
pub mod index;
pub mod metrics;
pub mod outcome;
pub mod sensing;

pub use engine::World;
pub use events::{AgentStep, Event, Memory, RunEnd, Sink, StepRecord, StepTiming};
