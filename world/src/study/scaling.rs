//! `tether-world bench --scaling`: the whole step against N on `open-wide`, in-process on K
//! threads and as processes up to 256 agents, with steps/s and t(N)/N.

use crate::flock::in_process::ThreadsError;
use crate::flock::processes::{Launch, Processes, StartError};
use crate::flock::InProcess;
use crate::progress::Progress;
use crate::simulation::World;
use crate::study::bench::{open_wide_with, BenchScenarioError, StepTimes};
use serde::Serialize;
use std::time::Instant;
use tether_agent::BuildError;
use tether_common::{RunPlan, SolverSettings, UpdateMode};
use thiserror::Error;

/// Why the scaling bench could not run.
#[derive(Debug, Error)]
pub enum ScalingError {
    /// `open-wide` does not load with a size asked for.
    #[error(transparent)]
    Scenario(#[from] BenchScenarioError),
    /// The in-process flock's controllers could not be built.
    #[error(transparent)]
    Build(#[from] BuildError),
    /// The in-process engine's threads could not be made.
    #[error(transparent)]
    Threads(#[from] ThreadsError),
    /// The agent processes could not be started.
    #[error(transparent)]
    Start(#[from] StartError),
}

/// One flock size in one mode of the scaling bench (`bench --scaling`).
#[derive(Debug, Clone, Serialize)]
pub struct ScalingRow {
    /// N.
    pub agents: usize,
    /// `inprocess` or `processes`.
    pub mode: &'static str,
    /// Threads of the in-process engine (1 as processes: each agent is its own process).
    pub threads: usize,
    /// Steps run.
    pub steps: u64,
    /// Steps per second, whole run.
    pub steps_per_s: f64,
    /// Whole step p50 (µs).
    pub step_us: f64,
    /// t(N)/N: the step p50 per agent (µs), flat when the step is O(N).
    pub step_us_per_agent: f64,
    /// The world's own work per step p50 (µs): sensing, ground truth, applying, judging.
    pub world_us: f64,
    /// The share of agent-steps in motion (0 to 1). On `open-wide` the motion spreads from
    /// the leader and the line's tail an agent or so a step, so a short run of a long line
    /// is mostly agents at rest, whose solves are the cheap ones.
    pub moving_share: f64,
    /// SCP subproblems per decision.
    pub subproblems: f64,
    /// The agents' own work per agent-step (µs): the controllers' time, summed, over N and
    /// the steps.
    pub solve_us_per_agent: f64,
    /// The whole steps over the agents' own work, both summed: t(N)/N read against the work
    /// behind it, flat across N when the step is O(N) in that work.
    pub step_per_work: f64,
}

/// Runs `open-wide` with each of `sizes` agents for `steps` simultaneous steps: in-process
/// on `threads` threads, and as processes too for N up to the processes cap.
pub fn scaling(
    sizes: &[usize],
    steps: u64,
    threads: usize,
    settings: &SolverSettings,
    sets: &[String],
    quiet: bool,
) -> Result<Vec<ScalingRow>, ScalingError> {
    let cap = tether_common::ipc::MAX_PROCESS_AGENTS;
    let cases = sizes.iter().map(|&n| if n <= cap { 2 } else { 1 }).sum();
    let progress = Progress::new("case", cases, quiet);
    let mut rows = Vec::new();
    for &n in sizes {
        let scenario = open_wide_with(n, steps, sets)?;
        let update = UpdateMode::Simultaneous;
        let plan = RunPlan {
            update,
            solver: settings.clone(),
            ..RunPlan::default()
        };
        let briefing = scenario.briefing(&plan, None);
        let mut row = |mode: &'static str, threads: usize, flock: &mut dyn crate::flock::Flock| {
            let mut times = StepTimes::default();
            let started = Instant::now();
            let end = World::new(&scenario, update).run(flock, &mut times, &|| false);
            let work = times.work;
            let times = times.percentiles();
            let step_us = times.step[0];
            rows.push(ScalingRow {
                agents: n,
                mode,
                threads,
                steps: end.steps,
                steps_per_s: end.steps as f64 / started.elapsed().as_secs_f64().max(1e-9),
                step_us,
                step_us_per_agent: step_us / n as f64,
                world_us: times.world[0],
                moving_share: work.moving_share(),
                subproblems: work.subproblems_per_decision(),
                solve_us_per_agent: work.solve_us_per_agent_step(),
                step_per_work: work.step_per_work(),
            });
            progress.inc(format_args!("last N={n} {mode}"));
        };
        let mut engine = InProcess::new(&briefing)?.with_threads(threads)?;
        row("inprocess", engine.threads(), &mut engine);
        if n <= cap {
            let launch = Launch::new(format!("b{}n{n}x", std::process::id()));
            let mut processes = Processes::start(&briefing, &launch)?;
            row("processes", 1, &mut processes);
        }
    }
    progress.finish("done");
    Ok(rows)
}

/// The scaling rows as a markdown table.
pub fn scaling_markdown(rows: &[ScalingRow]) -> String {
    use crate::study::bench::markdown::{table, Align::Left as L, Align::Right as R};
    let columns = [
        ("N", R),
        ("mode", L),
        ("threads", R),
        ("steps", R),
        ("steps/s", R),
        ("step p50 (µs)", R),
        ("t(N)/N (µs)", R),
        ("world's own work p50 (µs)", R),
        ("in motion", R),
        ("SCP / decision", R),
        ("agents' work / agent-step (µs)", R),
        ("step / agents' work", R),
    ];
    table(
        &columns,
        rows.iter().map(|r| {
            vec![
                r.agents.to_string(),
                r.mode.to_string(),
                r.threads.to_string(),
                r.steps.to_string(),
                format!("{:.2}", r.steps_per_s),
                format!("{:.0}", r.step_us),
                format!("{:.1}", r.step_us_per_agent),
                format!("{:.0}", r.world_us),
                format!("{:.0} %", 100.0 * r.moving_share),
                format!("{:.2}", r.subproblems),
                format!("{:.1}", r.solve_us_per_agent),
                format!("{:.2}", r.step_per_work),
            ]
        }),
    )
}
