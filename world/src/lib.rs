//! # tether-world
//!
//! The world process: the only one that knows where everything is. Its folders follow the
//! architecture:
//!
//! - [`scenario`]: the scenario files, the corridor and the formations, resolved into the
//!   [`scenario::Scenario`] a run uses;
//! - [`simulation`]: the world loop over the ground truth, sensing (3.4)-(3.7), the graphs
//!   and margins of the ground truth, the outcome, and the events the loop reports;
//! - [`imperfection`]: noisy and missed sensing, late views, noisy actuation, seeded;
//! - [`flock`]: the agents as the loop sees them, called in-process or run as processes over
//!   iceoryx2;
//! - [`record`]: the run folder, `summary.json`, `world.json`, the profile, the trace, and
//!   `check`;
//! - [`export`]: a run folder as MCAP for Foxglove;
//! - [`study`]: sweeps, benchmarks and the runtime's latency floor;
//! - [`plot`]: the figures, one file each;
//! - [`progress`]: the progress of long jobs on stderr (a bar, plain lines, or nothing);
//! - [`run`]: one run from start to end, and its replay;
//! - [`input`]: the scenario and sweep files a person hands it, bounded;
//! - [`keys`]: the keystore of runs over Zenoh with mutual TLS (`tether-world keys`);
//! - [`output`]: the checks on every file a run is told to write;
//! - [`cli`]: the `tether-world` command line;
//! - [`signals`]: SIGINT, SIGTERM and SIGHUP, which stop a run at a step boundary;
//! - [`supervisor`]: the parent of `tether-world run` that records a world engine's death;
//! - [`viewer`]: `viewer.html`, the page that animates a run folder.
#![warn(missing_docs)]

pub mod cli;
pub mod export;
pub mod flock;
pub mod imperfection;
pub mod input;
pub mod keys;
pub mod outcome;
pub mod output;
pub mod plot;
pub mod progress;
pub mod record;
pub mod report;
pub mod run;
pub mod scenario;
pub mod sensing;
pub mod signals;
pub mod simulation;
pub mod study;
pub mod supervisor;
pub mod truth;
pub mod viewer;
