//! The solver bench (`bench --solver`): the follower's MPC per step on each preset, beside
//! the bare Clarabel floor, in turns (`--repeat`): each turn times the floor, then every
//! row; each figure is the median of the turns', each ratio the median of the turns' ratios.

use super::median_of;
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
    /// The smallest and the largest `p99_floor_ratio` of the turns.
    pub p99_floor_ratio_range: [f64; 2],
}

/// The whole solver bench: the floor and one row per preset and update mode.
#[derive(Debug, Clone, Serialize)]
pub struct SolverBench {
    /// Turns: the bench ran this many times, one right after the other.
    pub turns: usize,
    /// The bare Clarabel solve of the fixed SOCP, timed in each turn (the medians).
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

/// `turns` times, one right after the other: times the solver floor
/// ([`solver_floor::REPEATS`] solves), then runs each preset in each update mode and times
/// every follower decision; the medians of the turns ([`median_of_turns`]). Shows the
/// cases done on stderr unless `quiet`.
pub fn solver(
    presets: &[String],
    updates: &[UpdateMode],
    settings: &SolverSettings,
    turns: usize,
    quiet: bool,
) -> Result<SolverBench, SolverBenchError> {
    let cases = (presets.len() * updates.len() * turns) as u64;
    let progress = Progress::new("case", cases, quiet);
    let runs = (0..turns.max(1))
        .map(|_| turn(presets, updates, settings, &progress))
        .collect::<Result<Vec<_>, _>>()?;
    progress.finish("done");
    Ok(median_of_turns(runs))
}

/// One turn: the floor, then every row.
fn turn(
    presets: &[String],
    updates: &[UpdateMode],
    settings: &SolverSettings,
    progress: &Progress,
) -> Result<SolverBench, SolverBenchError> {
    let floor = solver_floor::measure(settings, solver_floor::REPEATS)?;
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
                p99_floor_ratio_range: [p99_us / floor.p50_us.max(1e-9); 2],
            });
            progress.inc(format_args!(
                "last {} {}: {}",
                scenario.name,
                update.as_str(),
                end.outcome.as_str()
            ));
        }
    }
    Ok(SolverBench {
        turns: 1,
        floor,
        rows,
    })
}

/// The turns as one bench: per row (the same presets in the same order every turn) the
/// median of each time and ratio, the range of `p99_floor_ratio`, and the first turn's
/// outcome and counts (a run in-process is the same every turn); the floor's medians.
fn median_of_turns(turns: Vec<SolverBench>) -> SolverBench {
    let first = &turns[0]; // (`solver` runs at least one)
    let floor = SolverFloor {
        p50_us: median_of(&turns, |t| t.floor.p50_us),
        p99_us: median_of(&turns, |t| t.floor.p99_us),
        ..first.floor.clone()
    };
    let rows = (0..first.rows.len())
        .map(|i| {
            let row = |f: fn(&SolverRow) -> f64| median_of(&turns, |t| f(&t.rows[i]));
            let tails = turns.iter().map(|t| t.rows[i].p99_floor_ratio);
            let low = tails.clone().fold(f64::INFINITY, f64::min);
            SolverRow {
                p50_us: row(|r| r.p50_us),
                p90_us: row(|r| r.p90_us),
                p99_us: row(|r| r.p99_us),
                max_us: row(|r| r.max_us),
                steps_per_s: row(|r| r.steps_per_s),
                floor_ratio: row(|r| r.floor_ratio),
                p99_floor_ratio: row(|r| r.p99_floor_ratio),
                p99_floor_ratio_range: [low, tails.fold(f64::NEG_INFINITY, f64::max)],
                ..first.rows[i].clone()
            }
        })
        .collect();
    SolverBench {
        turns: turns.len(),
        floor,
        rows,
    }
}
