//! Why a sweep could not be read, planned or run: one error per operation, each naming the
//! sweep file (as the caller showed it), the axis, the value or the case at fault.

use crate::record::RunFolderError;
use crate::run::RunError;
use crate::scenario::ScenarioError;
use std::path::PathBuf;
use tether_agent::BuildError;
use thiserror::Error;

/// Why a sweep file could not be read ([`read`](super::read)).
#[derive(Debug, Error)]
pub enum ReadSweepError {
    /// The file cannot be read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The sweep file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// Not a regular file, or too large.
    #[error(transparent)]
    Refused(crate::input::InputError),
    /// The file is not a sweep file (malformed TOML, an unknown key, a wrong type).
    #[error("{}: {}", path.display(), source.message())]
    Toml {
        /// The sweep file.
        path: PathBuf,
        /// The TOML parser's error.
        source: toml::de::Error,
    },
}

impl From<crate::input::InputError> for ReadSweepError {
    fn from(e: crate::input::InputError) -> Self {
        match e {
            crate::input::InputError::Io { path, source } => Self::Io { path, source },
            refused => Self::Refused(refused),
        }
    }
}

/// Why the cases of a sweep could not be made ([`cases`](super::cases)).
#[derive(Debug, Error)]
pub enum CaseError {
    /// An override of the sweep's `set` does not parse.
    #[error("{path}: set: {source}")]
    Set {
        /// The sweep file.
        path: String,
        /// Why the override does not parse.
        source: crate::scenario::OverrideError,
    },
    /// More cases than a sweep may have.
    #[error(
        "{path}: the axes make more than {} cases, the most a sweep may have: split it",
        super::cases::MAX_CASES
    )]
    TooMany {
        /// The sweep file.
        path: String,
    },
    /// An axis without values.
    #[error("{path}: axis[{axis}] ({name}) has no values")]
    NoValues {
        /// The sweep file.
        path: String,
        /// The axis's place, from 0.
        axis: usize,
        /// Its name.
        name: String,
    },
    /// An axis named like another or like a column of `results.csv`.
    #[error(
        "{path}: axis[{axis}]: name {name:?} is taken (another axis or a column of results.csv)"
    )]
    NameTaken {
        /// The sweep file.
        path: String,
        /// The axis's place, from 0.
        axis: usize,
        /// Its name.
        name: String,
    },
    /// A value of an axis cannot be applied.
    #[error("{path}: axis[{axis}] ({name}) values[{index}]: {source}")]
    Value {
        /// The sweep file.
        path: String,
        /// The axis's place, from 0.
        axis: usize,
        /// Its name.
        name: String,
        /// The value's place in the axis, from 0.
        index: usize,
        /// What is wrong with it.
        source: ValueError,
    },
}

/// Why one value of an axis cannot be applied to a case.
#[derive(Debug, Error)]
pub enum ValueError {
    /// An override it sets does not parse.
    #[error("{0}")]
    Override(crate::scenario::OverrideError),
    /// A table value without a `label`.
    #[error("a table value needs a label")]
    NoLabel,
    /// A table value whose `set` is not a list of strings.
    #[error("set must hold strings")]
    SetNotStrings,
    /// A value that is not a table, on an axis without a key.
    #[error("an axis without a key takes tables with a label")]
    NotATable,
    /// A `scenario` that is not a string.
    #[error("scenario must be a preset name or a path")]
    Scenario,
    /// A `controller` that is not one.
    #[error("controller {value}: mpc or gradient")]
    Controller {
        /// The value given.
        value: toml::Value,
    },
    /// An `update` that is not one.
    #[error("update {value}: simultaneous or sequential")]
    Update {
        /// The value given.
        value: toml::Value,
    },
    /// A `pace_ms` that is not a number of milliseconds.
    #[error("pace_ms {value}: a whole number of milliseconds")]
    Pace {
        /// The value given.
        value: toml::Value,
    },
    /// A `late` that is not one.
    #[error("late {value}: hold or stop")]
    Late {
        /// The value given.
        value: toml::Value,
    },
    /// A `slow` that is not `"ID:FACTOR"`, `"none"` or a list of them.
    #[error("slow {value}: \"ID:FACTOR\" (e.g. \"2:10\"), \"none\", or a list of them")]
    Slow {
        /// The value given.
        value: toml::Value,
    },
}

/// Why the columns of a sweep's `results.csv` could not be made
/// ([`Columns::new`](super::Columns::new)).
#[derive(Debug, Error)]
pub enum ColumnsError {
    /// An axis named like a key column that not every one of its values sets.
    #[error(
        "{path}: axis[{axis}]: name {name:?} is taken (the column of the key {name:?}, which not every value of this axis sets)"
    )]
    NameTaken {
        /// The sweep file.
        path: String,
        /// The axis's place, from 0.
        axis: usize,
        /// Its name.
        name: String,
    },
}

/// Why the scenario of a case does not load ([`scenario_of`](super::scenario_of)).
#[derive(Debug, Error)]
#[error("case {case}: {source}")]
pub struct CaseScenarioError {
    /// The case's id.
    pub case: String,
    /// Why its scenario does not load.
    pub source: ScenarioError,
}

/// Why a sweep could not be planned ([`plan`](super::plan)).
#[derive(Debug, Error)]
pub enum PlanError {
    /// The sweep file cannot be read.
    #[error(transparent)]
    Read(#[from] ReadSweepError),
    /// Its cases cannot be made.
    #[error(transparent)]
    Cases(#[from] CaseError),
    /// The scenario of a case does not load.
    #[error("{path}: {source}")]
    Scenario {
        /// The sweep file.
        path: String,
        /// The case and why.
        source: Box<CaseScenarioError>,
    },
    /// Its columns cannot be made.
    #[error(transparent)]
    Columns(#[from] ColumnsError),
}

/// Why a case could not be run ([`run_case`](super::run_case)).
#[derive(Debug, Error)]
pub enum RunCaseError {
    /// The plan has no such case.
    #[error("no case {k}: the sweep has {cases}")]
    NoCase {
        /// The case asked for, from 0.
        k: usize,
        /// How many the plan has.
        cases: usize,
    },
    /// The case's controllers could not be built.
    #[error("case {case}: {source}")]
    Build {
        /// The case's id.
        case: String,
        /// Why.
        source: BuildError,
    },
    /// The case's kept run folder could not be made or written.
    #[error("case {case}: {source}")]
    RunFolder {
        /// The case's id.
        case: String,
        /// Why.
        source: RunFolderError,
    },
    /// The case's plan cannot be run (a pace or a slowdown out of range).
    #[error("case {case}: {source}")]
    Plan {
        /// The case's id.
        case: String,
        /// Why.
        source: tether_common::plan::PlanError,
    },
    /// The case's agent processes could not be started.
    #[error("case {case}: {source}")]
    Start {
        /// The case's id.
        case: String,
        /// Why.
        source: Box<crate::flock::processes::StartError>,
    },
    /// The plots of the case's kept run folder could not be drawn.
    #[error("case {case}: {source}")]
    Draw {
        /// The case's id.
        case: String,
        /// Why.
        source: Box<RunError>,
    },
}

/// Why a sweep could not be run ([`sweep`](super::sweep())).
#[derive(Debug, Error)]
pub enum SweepError {
    /// The sweep cannot be planned.
    #[error(transparent)]
    Plan(#[from] PlanError),
    /// A file of the output folder is refused (it is not a regular file).
    #[error(transparent)]
    Output(#[from] crate::output::OutputError),
    /// A file of the output folder cannot be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// `results.csv` was made by another sweep.
    #[error(
        "{}: made by another sweep (its header differs); use another --out",
        path.display()
    )]
    OtherSweep {
        /// The `results.csv`.
        path: PathBuf,
    },
    /// A case could not be run.
    #[error(transparent)]
    Case(#[from] RunCaseError),
}

impl SweepError {
    /// A closure that turns the I/O error on `path` into this.
    pub(super) fn io(path: &std::path::Path) -> impl FnOnce(std::io::Error) -> Self + '_ {
        move |source| SweepError::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}
