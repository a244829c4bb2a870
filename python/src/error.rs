//! Why a call of the extension failed, raised in Python as `RuntimeError` (a run or an
//! agent that failed) or `ValueError` (an argument that names nothing).

use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::PyErr;
use tether_common::ipc::zenoh::bundle::BundleError;
use tether_common::ipc::AgentError;
use tether_world::run::RunError;
use tether_world::scenario::{OverrideError, ScenarioError};
use thiserror::Error;

/// What failed.
#[derive(Debug, Error)]
pub enum Error {
    /// The agent could not join its run, or lost it.
    #[error(transparent)]
    Agent(#[from] AgentError),
    /// Its keystore bundle could not be read.
    #[error("keys: {0}")]
    Keys(#[from] BundleError),
    /// The run failed.
    #[error(transparent)]
    Run(#[from] RunError),
    /// The scenario could not be loaded.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// An override is malformed.
    #[error("set: {0}")]
    Override(#[from] OverrideError),
    /// The run plan is not one (a field of the wrong type, an unknown name).
    #[error("run plan: {0}")]
    Plan(#[source] serde_json::Error),
}

impl From<Error> for PyErr {
    fn from(e: Error) -> Self {
        match e {
            Error::Override(_) | Error::Plan(_) | Error::Scenario(_) => {
                PyValueError::new_err(e.to_string())
            }
            _ => PyRuntimeError::new_err(e.to_string()),
        }
    }
}
