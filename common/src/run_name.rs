//! The name of a run: what every process of one run is told (`--run NAME`), and what
//! names its files (the iceoryx2 prefix) and its Zenoh keys (`tether/<run>/...`).

use thiserror::Error;

/// A run name iceoryx2 cannot use as a prefix.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("run name {0:?}: use 1-32 characters out of A-Z a-z 0-9 -, not starting with -")]
pub struct RunNameError(pub String);

/// The one rule of run names: 1-32 characters out of A-Z a-z 0-9 `-`, not starting with
/// `-`. No `_`: it ends the run's name inside the prefix, so a dead run's files can be told
/// apart. No leading `-`: the world passes the name to its agents as `--run NAME`, where it
/// would be read as a flag.
pub fn check_run_name(run: &str) -> Result<(), RunNameError> {
    let ok = !run.is_empty()
        && run.len() <= 32
        && !run.starts_with('-')
        && run.chars().all(|c| c.is_ascii_alphanumeric() || c == '-');
    if ok {
        Ok(())
    } else {
        Err(RunNameError(run.to_string()))
    }
}
