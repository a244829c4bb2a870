//! Why a run, or a replay, could not be made.

use crate::flock::in_process::ThreadsError;
use crate::flock::processes::StartError;
use crate::output::OutputError;
use crate::plot::PlotError;
use crate::record::world_file::WorldFileError;
use crate::record::RunFolderError;
use crate::viewer::ViewerError;
use std::path::PathBuf;
use tether_agent::BuildError;
use tether_common::ipc::ConfigSizeError;
use tether_common::plan::PlanError;
use thiserror::Error;

/// Why a run, or a replay, could not be made.
#[derive(Debug, Error)]
pub enum RunError {
    /// SIGINT, SIGTERM or SIGHUP came before the first step: nothing was written.
    #[error("interrupted before the first step ({})", crate::signals::name(*signal))]
    Interrupted {
        /// The signal.
        signal: i32,
    },
    /// The run plan does not fit the scenario (an id out of range, faults in-process).
    #[error(transparent)]
    Plan(#[from] PlanError),
    /// Agents over Zenoh asked of an in-process run.
    #[error("--listen and --remote need --mode processes")]
    RemoteNeedsProcesses,
    /// Controllers given as objects (from Python) asked of a run in processes mode.
    #[error(
        "controllers given as objects run in-process only: give processes an --agent ID=COMMAND"
    )]
    CustomNeedsInprocess,
    /// A paced run that cannot be replayed as asked.
    #[error("replay: {0}")]
    PacedReplay(String),
    /// A record of the run folder replayed from cannot be read (`pacing.csv`).
    #[error(transparent)]
    Record(#[from] crate::record::ReadError),
    /// The configuration does not fit the message that carries it to the agents.
    #[error(transparent)]
    ConfigSize(#[from] ConfigSizeError),
    /// The run folder cannot be used or written.
    #[error(transparent)]
    RunFolder(#[from] RunFolderError),
    /// The run folder cannot be resolved.
    #[error("{}: {source}", dir.display())]
    Folder {
        /// The folder.
        dir: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// An output file is refused.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// A controller of the in-process flock could not be built.
    #[error("{}: {source}", dir.display())]
    Build {
        /// The run folder.
        dir: PathBuf,
        /// Why.
        source: BuildError,
    },
    /// The in-process engine's threads could not be made.
    #[error(transparent)]
    Threads(#[from] ThreadsError),
    /// The agent processes could not be started.
    #[error(transparent)]
    Start(#[from] StartError),
    /// The run's plots could not be drawn.
    #[error("{}: {source}", dir.display())]
    Plot {
        /// The run folder.
        dir: PathBuf,
        /// Why.
        source: PlotError,
    },
    /// `viewer.html` could not be written.
    #[error(transparent)]
    Viewer(#[from] ViewerError),
    /// The run to replay has no usable `world.json`.
    #[error(transparent)]
    Recorded(#[from] WorldFileError),
    /// A trajectory to compare cannot be read.
    #[error("{}: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
}
