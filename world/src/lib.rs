//! # tether-world
//!
//! The world process: the only one that knows where everything is. It resolves a scenario
//! ([`scenario`]), computes what each agent senses ([`sensing`]), runs the lockstep loop
//! ([`engine`]), measures the ground truth ([`metrics`]), judges the outcome ([`outcome`]),
//! records the run ([`record`], [`summary`]) and draws it ([`plot`]). [`cli`] is the
//! `tether-world` command line.
#![warn(missing_docs)]

pub mod bench;
pub mod check;
pub mod cli;
pub mod engine;
pub mod floor;
pub mod latency;
pub mod metrics;
pub mod outcome;
pub mod plot;
pub mod processes;
pub mod record;
pub mod scenario;
pub mod sensing;
pub mod summary;
pub mod sweep;
pub mod trace;
pub mod world_file;
