//! The solver bench (`bench --solver`): the follower's MPC per step on each preset, beside
//! the bare Clarabel floor.

use crate::flock::InProcess;
use crate::progress::Progress;
use crate::report::{Event, Sink, StepRecord};
use crate::scenario::{self, ScenarioError, Source};
use crate::simulation::World;
use crate::study::solver_floor::{self, SolverFloor, SolverFloorError};
use serde::Serialize;
use std::time::Instant;
use tether_agent::BuildError;
use tether_common::{Mode, RunPlan, SolveStatus, SolverSettings, UpdateMode};
use thiserror::Error;

/// One preset in one update mode.
#[derive(Debug, Clone, Serialize)]
pub struct SolverRow {
    /// Preset name.
    pub preset: String,
    /// `simultaneous` or `sequential`.
    pub update: &'static str,
    /// Outcome of the run.
    pub outcome: &'static str,
    /// Steps of the run.
    pub steps: u64,
    /// Follower decisions timed.
    pub solves: u64,
    /// Per-decision wall time percentiles (µs).
    pub p50_us: f64,
    /// 90th percentile (µs).
    pub p90_us: f64,
    /// 99th percentile (µs).
    pub p99_us: f64,
    /// Maximum (µs).
    pub max_us: f64,
    /// Median SCP iterations per decision.
    pub scp_p50: u64,
    /// Median Clarabel iterations per decision.
    pub ipm_p50: u64,
    /// Whole run, world included (steps per second).
    pub steps_per_s: f64,
    /// Solve p50 / the solver floor's p50.
    pub floor_ratio: f64,
    /// Solve p99 / the solver floor's p50: the tail in floors.
    pub p99_floor_ratio: f64,
}

/// The whole solver bench: the floor and one row per preset and update mode.
#[derive(Debug, Clone, Serialize)]
pub struct SolverBench {
    /// The bare Clarabel solve of the fixed SOCP, timed in the same run.
    pub floor: SolverFloor,
    /// One row per preset and update mode.
    pub rows: Vec<SolverRow>,
}

/// Why the solver bench could not run.
#[derive(Debug, Error)]
pub enum SolverBenchError {
    /// The solver floor could not be solved.
    #[error(transparent)]
    Floor(#[from] SolverFloorError),
    /// A preset does not load.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A preset's controllers could not be built.
    #[error(transparent)]
    Build(#[from] BuildError),
}

#[derive(Default)]
struct Timings {
    us: Vec<f64>,
    scp: Vec<u64>,
    ipm: Vec<u64>,
}

impl Sink for Timings {
    fn step(&mut self, r: &StepRecord) {
        for d in r.agents.iter().filter_map(|a| a.decision.as_ref()) {
            if !matches!(
                d.status,
                SolveStatus::Path
                    | SolveStatus::Arrived
                    | SolveStatus::Waiting
                    | SolveStatus::Stopped
            ) {
                self.us.push(d.solve_us);
                self.scp.push(u64::from(d.scp_iterations));
                self.ipm.push(u64::from(d.solver_iterations));
            }
        }
    }
    fn event(&mut self, _: &Event) {}
}

fn median(v: &mut [u64]) -> u64 {
    v.sort_unstable();
    v.get(v.len() / 2).copied().unwrap_or(0)
}

/// Times the solver floor ([`solver_floor::REPEATS`] solves), then runs each preset in each
/// update mode and times every follower decision, showing the cases done on stderr unless
/// `quiet`.
pub fn solver(
    presets: &[String],
    updates: &[UpdateMode],
    settings: &SolverSettings,
    quiet: bool,
) -> Result<SolverBench, SolverBenchError> {
    let floor = solver_floor::measure(settings, solver_floor::REPEATS)?;
    let progress = Progress::new("case", (presets.len() * updates.len()) as u64, quiet);
    let mut rows = Vec::new();
    for name in presets {
        let scenario = scenario::load(&Source::from_arg(name), &[])?;
        for &update in updates {
            let mut timings = Timings::default();
            let plan = RunPlan {
                update,
                mode: Mode::Inprocess,
                solver: settings.clone(),
                ..RunPlan::default()
            };
            let mut flock = InProcess::new(&scenario.briefing(&plan, None))?;
            let mut world = World::new(&scenario, update);
            let started = Instant::now();
            let end = world.run(&mut flock, &mut timings, &|| false);
            let wall = started.elapsed().as_secs_f64();
            let mut h = crate::record::latency::histogram();
            for &us in &timings.us {
                h.saturating_record(us.round().max(1.0) as u64);
            }
            let p50_us = h.value_at_quantile(0.5) as f64;
            let p99_us = h.value_at_quantile(0.99) as f64;
            rows.push(SolverRow {
                preset: scenario.name.clone(),
                update: update.as_str(),
                outcome: end.outcome.as_str(),
                steps: end.steps,
                solves: timings.us.len() as u64,
                p50_us,
                p90_us: h.value_at_quantile(0.9) as f64,
                p99_us,
                max_us: timings.us.iter().copied().fold(0.0, f64::max),
                scp_p50: median(&mut timings.scp),
                ipm_p50: median(&mut timings.ipm),
                steps_per_s: end.steps as f64 / wall.max(1e-9),
                floor_ratio: p50_us / floor.p50_us.max(1e-9),
                p99_floor_ratio: p99_us / floor.p50_us.max(1e-9),
            });
            progress.inc(format_args!(
                "last {} {}: {}",
                scenario.name,
                update.as_str(),
                end.outcome.as_str()
            ));
        }
    }
    progress.finish("done");
    Ok(SolverBench { floor, rows })
}
