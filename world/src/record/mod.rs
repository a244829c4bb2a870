//! What a run leaves behind and what reads it back: the run folder written step by step
//! ([`run_folder`]), `summary.json` ([`summary`]), `world.json` ([`world_file`]), the
//! profile ([`latency`]), a paced run's `pacing.csv` ([`pacing`]) and the Chrome trace
//! ([`trace`]), `tether-world check`
//! ([`check`]), which recomputes a run's facts from its files, and [`playback`], the folder
//! read back frame by frame for the viewer and the MCAP export, and [`read`], the error
//! and the readers every one of them shares.

pub mod check;
pub mod latency;
pub mod pacing;
pub mod playback;
pub mod read;
pub mod run_folder;
pub mod summary;
pub mod trace;
pub mod world_file;

pub use read::ReadError;
pub use run_folder::{
    merge_problems, prepare, refuse_occupied, Finished, RunFolder, RunFolderError, Watcher,
};
