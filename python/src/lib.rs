//! The extension module `tether._native` of the Python package `tether` (python/tether/):
//! the Rust side of a Python controller, with no protocol of its own. A Python agent joins
//! its run through [`tether_common::ipc::run_agent`], the life of `tether-agent`
//! ([`serve`]); a Python run is [`tether_world::run::execute_with`], the world of
//! `tether-world run` ([`run`]). Python controllers become [`tether_common::Controller`]s
//! ([`controller`]).
//!
//! - [`controller`]: a Python callable as a controller, views as Python tuples;
//! - [`serve`]: an agent process (`tether.serve`, `python -m tether.agent`);
//! - [`run`]: a run from Python (`tether.run`);
//! - [`error`]: what fails, as a Python exception.

mod controller;
mod error;
mod run;
mod serve;

use pyo3::prelude::*;

/// The module: its functions and the protocol's constants.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(serve::serve, m)?)?;
    m.add_function(wrap_pyfunction!(run::run, m)?)?;
    m.add_function(wrap_pyfunction!(run::default_plan, m)?)?;
    m.add_function(wrap_pyfunction!(run::briefing, m)?)?;
    m.add(
        "ZENOH_PROTOCOL",
        tether_common::ipc::zenoh::envelope::PROTOCOL,
    )?;
    m.add("MAX_SENSED", tether_common::wire::MAX_SENSED)?;
    m.add("MAX_CIRCLES", tether_common::wire::MAX_CIRCLES)?;
    m.add("VERSION", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
