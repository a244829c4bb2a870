//! The simulation: the world loop over the ground truth ([`engine`], (3.1)), and, read from
//! its records, the diagnosis of a disconnection ([`diagnosis`]) and the class of a failed
//! run ([`failure`]). What each agent senses is [`crate::sensing`], the ground truth
//! [`crate::truth`], how a run ends [`crate::outcome`], and what the loop reports
//! [`crate::report`].

pub mod diagnosis;
pub mod engine;
pub mod failure;

pub use engine::World;
