//! An agent process in Python: [`serve`] joins a run as `tether-agent` (or `tether-leader`)
//! does, with [`tether_common::ipc::run_agent`], and hands each view to a Python
//! controller, or runs the Rust controller there (what `tether.run` starts for the agents
//! it has no Python controller for). The GIL is released while the
//! agent waits for views; it is taken for each decision only.

use crate::controller::{briefing_json, failure, PyController};
use crate::error::Error;
use pyo3::prelude::*;
use std::path::PathBuf;
use tether_common::ipc::{self, JoinArgs, RunConfig};
use tether_common::{AgentId, Controller};

/// How to join: the flags of `tether-agent` as arguments.
fn join_args(
    run: String,
    connect: Option<String>,
    zenoh_config: Option<String>,
    keys: Option<String>,
    connect_timeout: f64,
) -> JoinArgs {
    JoinArgs {
        run,
        connect_timeout,
        connect,
        zenoh_config: zenoh_config.map(PathBuf::from),
        keys: keys.map(PathBuf::from),
    }
}

/// Lives agent `id` of run `join.run` (the leader when `id` is `None`), its controller
/// made by `make` from the run configuration, with the GIL released.
fn live(
    py: Python<'_>,
    join: &JoinArgs,
    id: Option<AgentId>,
    make: impl FnOnce(&RunConfig) -> Result<Box<dyn Controller>, String> + Send,
) -> Result<(), Error> {
    let zenoh = join.zenoh()?;
    py.allow_threads(|| match id {
        Some(id) => ipc::run_agent(&join.run, id, join.timeout(), zenoh.as_ref(), make),
        None => ipc::run_leader(&join.run, join.timeout(), zenoh.as_ref(), make),
    })?;
    Ok(())
}

/// Serves run `run` as agent `id` (`None`: the leader, whose id the configuration tells)
/// with the Python callable `decide` (`setup`, if given, called first with the briefing as
/// JSON), or, without `decide`, with the Rust controller the briefing names, exactly as
/// `tether-agent` (`tether-leader`) would. Returns when the world says stop.
#[pyfunction]
#[pyo3(signature = (decide, setup, run, id, connect=None, zenoh_config=None, keys=None, connect_timeout=10.0))]
#[allow(clippy::too_many_arguments)]
pub fn serve(
    py: Python<'_>,
    decide: Option<Py<PyAny>>,
    setup: Option<Py<PyAny>>,
    run: String,
    id: Option<AgentId>,
    connect: Option<String>,
    zenoh_config: Option<String>,
    keys: Option<String>,
    connect_timeout: f64,
) -> PyResult<()> {
    let join = join_args(run, connect, zenoh_config, keys, connect_timeout);
    let make = move |config: &RunConfig| -> Result<Box<dyn Controller>, String> {
        let b = &config.briefing;
        let Some(decide) = decide else {
            return match id {
                Some(id) if id != b.leader() => {
                    tether_agent::build(id, b).map_err(|e| e.to_string())
                }
                _ => Ok(tether_leader::build(b)),
            };
        };
        if let Some(setup) = setup {
            let json = briefing_json(b).map_err(|e| e.to_string())?;
            Python::with_gil(|py| setup.call1(py, (json,)).map(drop))
                .map_err(|e| Python::with_gil(|py| failure(py, &e).to_string()))?;
        }
        Ok(Box::new(PyController::new(decide)))
    };
    Ok(live(py, &join, id, make)?)
}
