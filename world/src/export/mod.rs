//! Exports of a run folder for other tools: `tether-world export RUN_DIR --mcap FILE` and
//! `tether-world run --mcap FILE` write an MCAP file that Foxglove opens (the 3D panel in
//! frame `world`), made from the run folder alone through the run-folder reader.
//!
//! Time: the thesis counts steps and has no time step, so one step is [`STEP_NS`] (0.1 s) of
//! log time: step k is logged at k * 0.1 s.
//!
//! Channels, all JSON with a JSON schema:
//! - `/scene` (`foxglove.SceneUpdate`, see [`scene`]): obstacles, agents, links and the
//!   leader's path at every step (and the bodies' headings and velocities);
//! - `/agents/<id>/state` (`tether.AgentState`, see [`state`]): position, input and status
//!   of agent `id` at every step it is present, and under `double` and `unicycle` its
//!   body's velocity and heading;
//! - `/events` (`tether.Event`): every line of `events.jsonl` at its step.

pub mod mcap;
pub mod scene;
pub mod state;

use std::path::{Path, PathBuf};
use thiserror::Error;

/// The log time of one step (ns): 0.1 s, the thesis giving none.
pub const STEP_NS: u64 = 100_000_000;

/// What an export wrote.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Exported {
    /// Steps written (states of `trajectory.csv`, the final one included).
    pub steps: usize,
    /// Channels: the scene, one per agent, the events.
    pub channels: usize,
    /// Messages over every channel.
    pub messages: u64,
    /// The file's size (bytes).
    pub bytes: u64,
}

/// Writes the run folder `dir` as MCAP to `file` (created or replaced). Errors name the run
/// folder's file at fault, or `file`.
pub fn mcap(dir: &Path, file: &Path) -> Result<Exported, ExportError> {
    let playback = crate::record::playback::read(dir)?;
    mcap::write(&playback, dir, file)
}

/// Why a run folder could not be exported.
#[derive(Debug, Error)]
pub enum ExportError {
    /// The run folder cannot be read back.
    #[error(transparent)]
    Read(#[from] crate::record::ReadError),
    /// The file is refused, or cannot be made beside its target.
    #[error(transparent)]
    Output(#[from] crate::output::OutputError),
    /// The file cannot be written.
    #[error("--mcap {}: cannot write: {source}", file.display())]
    Write {
        /// The file.
        file: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The MCAP writer failed.
    #[error("--mcap {}: cannot write: {source}", file.display())]
    Mcap {
        /// The file.
        file: PathBuf,
        /// Why.
        source: ::mcap::McapError,
    },
    /// A step too late for MCAP's clock.
    #[error("--mcap {}: cannot write: step {step} overflows the time", file.display())]
    Time {
        /// The file.
        file: PathBuf,
        /// The step.
        step: u64,
    },
    /// An event without a step.
    #[error("{}: line {line}: no step in {event}", path.display())]
    EventStep {
        /// `events.jsonl`.
        path: PathBuf,
        /// Its line, from 1.
        line: usize,
        /// The event.
        event: String,
    },
    /// A row of an agent the scenario does not have.
    #[error("trajectory.csv: step {step}: no agent {agent}")]
    NoAgent {
        /// The step.
        step: u64,
        /// The agent.
        agent: u32,
    },
    /// The scene's schema, built into the binary, is broken.
    #[error("scene_update.schema.json: {0}")]
    Schema(#[from] scene::SchemaError),
}
