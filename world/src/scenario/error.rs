//! The one-line errors of scenario files.

use super::load::presets;
use std::fmt;

/// A scenario that cannot be used, in one line naming the file, and the line, field and
/// value where known.
#[derive(Debug, Clone, PartialEq)]
pub enum ScenarioError {
    /// The file cannot be read.
    Io {
        /// The path that could not be read.
        file: String,
        /// The OS error.
        message: String,
    },
    /// No preset of that name.
    UnknownPreset(String),
    /// Malformed TOML, an unknown key, a wrong type or a missing field.
    Parse {
        /// The file (its path, or `preset:NAME`) that does not parse.
        file: String,
        /// 1-based line, if known.
        line: Option<usize>,
        /// What is wrong (names the field).
        message: String,
    },
    /// A `--set` that does not fit the format.
    Override {
        /// The file it was applied to.
        file: String,
        /// The dotted key of the `--set`.
        key: String,
        /// What is wrong.
        message: String,
    },
    /// A value that parses but breaks an assumption.
    Invalid {
        /// The file (its path, or `preset:NAME`) the value was resolved from.
        file: String,
        /// 1-based line of the field in the file, if the file writes it (not for values
        /// from defaults or `--set`).
        line: Option<usize>,
        /// The field (dotted).
        field: String,
        /// What is wrong, with the value.
        message: String,
    },
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Io { file, message } => write!(f, "{file}: cannot read: {message}"),
            Self::UnknownPreset(name) => {
                let names: Vec<_> = presets().iter().map(|p| p.0).collect();
                write!(
                    f,
                    "{name}: no such scenario file or preset (presets: {})",
                    names.join(", ")
                )
            }
            Self::Parse {
                file,
                line: Some(line),
                message,
            } => write!(f, "{file}:{line}: {message}"),
            Self::Parse {
                file,
                line: None,
                message,
            } => write!(f, "{file}: {message}"),
            Self::Override { file, key, message } => write!(f, "{file}: --set {key}: {message}"),
            Self::Invalid {
                file,
                line: Some(line),
                field,
                message,
            } => write!(f, "{file}:{line}: {field}: {message}"),
            Self::Invalid {
                file,
                line: None,
                field,
                message,
            } => write!(f, "{file}: {field}: {message}"),
        }
    }
}

impl std::error::Error for ScenarioError {}
