//! A run from Python: the scenario loaded and the run plan read as `tether-world run`
//! would, then [`tether_world::run::execute_with`], Python controllers in place of the
//! built ones in-process (processes take theirs as `--agent` commands, in the plan).

use crate::controller::{briefing_json, PyController};
use crate::error::Error;
use pyo3::prelude::*;
use std::collections::BTreeMap;
use std::path::PathBuf;
use tether_common::{AgentId, Controller, RunPlan};
use tether_world::flock::processes::Launch;
use tether_world::run::{execute_with, Output};
use tether_world::scenario::{self, Scenario, Source};

/// The default run plan as JSON (`tether-world run`'s defaults), for Python to change.
#[pyfunction]
pub fn default_plan() -> String {
    serde_json::to_string(&RunPlan::default()).expect("a run plan encodes")
}

/// Scenario `name` (a preset or a file) with `overrides` (`key=value`), as `run` loads it.
fn load(name: &str, overrides: &[String]) -> Result<Scenario, Error> {
    let overrides = overrides
        .iter()
        .map(|o| scenario::parse_override(o))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(scenario::load(&Source::from_arg(name), &overrides)?)
}

/// The briefing (JSON) of `scenario` with `overrides` and the default plan: what its
/// agents would be told (`agents` is N).
#[pyfunction]
pub fn briefing(scenario: &str, overrides: Vec<String>) -> PyResult<String> {
    let s = load(scenario, &overrides)?;
    Ok(briefing_json(&s.briefing(&RunPlan::default(), None)).map_err(Error::Plan)?)
}

/// Runs `scenario` (a preset or a file) with `overrides` (`key=value`) as `plan` (JSON of
/// a run plan) says into the folder `out`, the callables of `controllers` deciding for
/// their ids in-process, `setup` of each called first with the briefing as JSON. Returns
/// the briefing's JSON; the records are in `out`.
#[pyfunction]
#[pyo3(signature = (scenario, overrides, plan, out, controllers, threads=1, profile=false, trace=None, force=false, quiet=true))]
#[allow(clippy::too_many_arguments)]
pub fn run(
    py: Python<'_>,
    scenario: &str,
    overrides: Vec<String>,
    plan: &str,
    out: PathBuf,
    controllers: BTreeMap<AgentId, (Py<PyAny>, Option<Py<PyAny>>)>,
    threads: usize,
    profile: bool,
    trace: Option<PathBuf>,
    force: bool,
    quiet: bool,
) -> PyResult<()> {
    let scenario = load(scenario, &overrides)?;
    let plan: RunPlan = serde_json::from_str(plan).map_err(Error::Plan)?;
    let briefing = briefing_json(&scenario.briefing(&plan, None)).map_err(Error::Plan)?;
    let mut custom: BTreeMap<AgentId, Box<dyn Controller>> = BTreeMap::new();
    for (id, (decide, setup)) in controllers {
        if let Some(setup) = setup {
            setup.call1(py, (briefing.clone(),))?;
        }
        custom.insert(id, Box::new(PyController::new(decide)));
    }
    let output = Output {
        dir: out,
        force,
        quiet,
        profile,
        trace,
        threads: Some(threads),
    };
    let launch = Launch::new(tether_common::run_name::fresh());
    py.allow_threads(|| execute_with(&scenario, &plan, &launch, &output, custom))
        .map_err(Error::from)?;
    Ok(())
}
