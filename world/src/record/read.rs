//! Reading a run folder back: the error every reader of a run's files shares, naming the
//! file (and the line, for line-based files), and the JSON readers they use.

use super::world_file::WorldFileError;
use serde_json::Value;
use std::path::{Path, PathBuf};
use tether_common::trajectory::TrajectoryError;
use thiserror::Error;

/// Why a run folder cannot be read back.
#[derive(Debug, Error)]
pub enum ReadError {
    /// `world.json` is missing, malformed or inconsistent.
    #[error(transparent)]
    World(#[from] WorldFileError),
    /// `trajectory.csv` cannot be read or parsed.
    #[error(transparent)]
    Trajectory(#[from] TrajectoryError),
    /// `body.csv` cannot be read or parsed.
    #[error(transparent)]
    Body(#[from] tether_common::body_record::BodyRecordError),
    /// A file cannot be read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A JSON file does not parse.
    #[error("{}: {source}", path.display())]
    Json {
        /// The file.
        path: PathBuf,
        /// Why.
        source: serde_json::Error,
    },
    /// A line of a JSON-lines file does not parse.
    #[error("{}: line {line}: {source}", path.display())]
    JsonLine {
        /// The file.
        path: PathBuf,
        /// The line, from 1.
        line: usize,
        /// Why.
        source: serde_json::Error,
    },
    /// A record that parses but does not make sense (`line k`, or `step k agent i`).
    #[error("{}: {at}: {what}", path.display())]
    Malformed {
        /// The file.
        path: PathBuf,
        /// Where in it.
        at: String,
        /// What is wrong.
        what: String,
    },
}

/// The file's text; `None` when it is absent.
pub(crate) fn optional_text(path: &Path) -> Result<Option<String>, ReadError> {
    match std::fs::read_to_string(path) {
        Ok(t) => Ok(Some(t)),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(source) => Err(ReadError::Io {
            path: path.to_path_buf(),
            source,
        }),
    }
}

/// A JSON file parsed; `None` when it is absent.
pub(crate) fn optional_json(path: &Path) -> Result<Option<Value>, ReadError> {
    optional_text(path)?
        .map(|t| {
            serde_json::from_str(&t).map_err(|source| ReadError::Json {
                path: path.to_path_buf(),
                source,
            })
        })
        .transpose()
}

/// A JSON file that must be there, parsed.
pub(crate) fn json(path: &Path) -> Result<Value, ReadError> {
    let text = std::fs::read_to_string(path).map_err(|source| ReadError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    serde_json::from_str(&text).map_err(|source| ReadError::Json {
        path: path.to_path_buf(),
        source,
    })
}

/// The lines of a JSON-lines file, each parsed (blank lines skipped); `None` when the file
/// is absent.
pub(crate) fn json_lines(path: &Path) -> Result<Option<Vec<Value>>, ReadError> {
    let Some(text) = optional_text(path)? else {
        return Ok(None);
    };
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(k, l)| {
            serde_json::from_str(l).map_err(|source| ReadError::JsonLine {
                path: path.to_path_buf(),
                line: k + 1,
                source,
            })
        })
        .collect::<Result<Vec<_>, _>>()
        .map(Some)
}
