//! `tether-world bench`: measurements, not tests; the numbers go in the README.
//!
//! - [`runtime`]: the flock in-process against the flock as processes, for several flock
//!   sizes and both update modes, beside the bare iceoryx2 round trip ([`crate::study::floor`]),
//!   and for the sizes asked, the processes again with every agent over Zenoh on loopback TCP,
//!   beside the bare Zenoh round trip ([`crate::study::zenoh_floor`]);
//! - [`solver`] (`--solver`): how long the follower's MPC takes per step on each preset,
//!   beside a bare Clarabel solve of a fixed small SOCP ([`crate::study::solver_floor`]).

use crate::flock::processes::{Launch, Processes};
use crate::flock::InProcess;
use crate::progress::Progress;
use crate::scenario::{self, Source};
use crate::simulation::{Event, Sink, StepRecord, World};
use crate::study::solver_floor::{self, SolverFloor};
use crate::study::zenoh_floor::free_port;
use serde::Serialize;
use std::time::Instant;
use tether_common::ipc::zenoh::{Remote, ZenohSettings};
use tether_common::{Mode, RunPlan, SolveStatus, SolverSettings, UpdateMode};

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
}

/// The whole solver bench: the floor and one row per preset and update mode.
#[derive(Debug, Clone, Serialize)]
pub struct SolverBench {
    /// The bare Clarabel solve of the fixed SOCP, timed in the same run.
    pub floor: SolverFloor,
    /// One row per preset and update mode.
    pub rows: Vec<SolverRow>,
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
                SolveStatus::Path | SolveStatus::Arrived | SolveStatus::Waiting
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
) -> Result<SolverBench, String> {
    let floor = solver_floor::measure(settings, solver_floor::REPEATS)?;
    let progress = Progress::new("case", (presets.len() * updates.len()) as u64, quiet);
    let mut rows = Vec::new();
    for name in presets {
        let scenario = scenario::load(&Source::from_arg(name), &[]).map_err(|e| e.to_string())?;
        for &update in updates {
            let mut timings = Timings::default();
            let plan = RunPlan {
                update,
                mode: Mode::Inprocess,
                solver: settings.clone(),
                ..RunPlan::default()
            };
            let mut flock =
                InProcess::new(&scenario.briefing(&plan, None)).map_err(|e| e.to_string())?;
            let mut world = World::new(&scenario, update);
            let started = Instant::now();
            let end = world.run(&mut flock, &mut timings, &|| false);
            let wall = started.elapsed().as_secs_f64();
            let mut h = crate::record::latency::histogram();
            for &us in &timings.us {
                h.saturating_record(us.round().max(1.0) as u64);
            }
            let p50_us = h.value_at_quantile(0.5) as f64;
            rows.push(SolverRow {
                preset: scenario.name.clone(),
                update: update.as_str(),
                outcome: end.outcome.as_str(),
                steps: end.steps,
                solves: timings.us.len() as u64,
                p50_us,
                p90_us: h.value_at_quantile(0.9) as f64,
                p99_us: h.value_at_quantile(0.99) as f64,
                max_us: timings.us.iter().copied().fold(0.0, f64::max),
                scp_p50: median(&mut timings.scp),
                ipm_p50: median(&mut timings.ipm),
                steps_per_s: end.steps as f64 / wall.max(1e-9),
                floor_ratio: p50_us / floor.p50_us.max(1e-9),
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

/// The solver bench as a markdown table, after a line naming the floor.
pub fn solver_markdown(b: &SolverBench) -> String {
    let f = &b.floor;
    let mut out = format!(
        "Floor (a bare Clarabel solve, setup included, of a fixed SOCP: 4 variables, 8 linear rows, one 3-cone; {} Clarabel iterations): p50 {:.1} µs, p99 {:.1} µs over {} solves.\n\n",
        f.iterations, f.p50_us, f.p99_us, f.repeats
    );
    out.push_str(
        "| preset | update | outcome | steps | solves | solve p50 (µs) | p50 / floor | p90 | p99 | max | SCP it. p50 | Clarabel it. p50 | steps/s |\n\
         |---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for r in &b.rows {
        out.push_str(&format!(
            "| {} | {} | {} | {} | {} | {:.0} | {:.1} | {:.0} | {:.0} | {:.0} | {} | {} | {:.0} |\n",
            r.preset,
            r.update,
            r.outcome,
            r.steps,
            r.solves,
            r.p50_us,
            r.floor_ratio,
            r.p90_us,
            r.p99_us,
            r.max_us,
            r.scp_p50,
            r.ipm_p50,
            r.steps_per_s
        ));
    }
    out
}

/// One scenario (`open-wide` with a flock size, or a `--scenario`) in one update mode,
/// in-process and as processes.
#[derive(Debug, Clone, Serialize)]
pub struct RuntimeRow {
    /// The scenario's name.
    pub scenario: String,
    /// N.
    pub agents: usize,
    /// Steps run (the same in both modes: the trajectories are).
    pub steps: u64,
    /// How the run ended (`reached` unless the step limit came first, or the flock failed).
    pub outcome: &'static str,
    /// `simultaneous` or `sequential`.
    pub update: &'static str,
    /// Steps per second, in-process.
    pub inprocess_steps_per_s: f64,
    /// Steps per second, as processes.
    pub processes_steps_per_s: f64,
    /// Whole step p50 / p99, in-process (µs).
    pub inprocess_step_us: [f64; 2],
    /// Whole step p50 / p99, as processes (µs).
    pub processes_step_us: [f64; 2],
    /// IPC overhead per step p50 / p99 (µs): the step time less the agents' own work (the
    /// slowest agent's receive-to-publish time when they work in parallel, their sum when
    /// they are served one after another), as processes.
    pub overhead_us: [f64; 2],
    /// The world's own work per step p50 / p99 (µs), as processes: sensing, ground truth,
    /// applying, judging (the step less the time waiting for the flock).
    pub world_us: [f64; 2],
    /// processes / in-process, step p50.
    pub step_ratio: f64,
    /// IPC overhead p50 / the floor's round-trip p50.
    pub floor_ratio: f64,
    /// (processes step p50 - in-process step p50) / the floor's round-trip p50: the time
    /// the processes add to a step beyond the same solves on the same cores in one process
    /// (the in-process engine of a simultaneous step solves on every core too). The
    /// overhead above also holds the agents' wait for a core, which no transport avoids
    /// when the agents outnumber the cores.
    pub extra_floor_ratio: f64,
    /// The processes again with every agent over Zenoh on loopback TCP (`run --listen
    /// tcp/127.0.0.1:PORT --remote all`), for the flock sizes of `--zenoh-agents`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub zenoh: Option<ZenohRow>,
}

/// A runtime row's flock as processes over Zenoh.
#[derive(Debug, Clone, Serialize)]
pub struct ZenohRow {
    /// Steps per second.
    pub steps_per_s: f64,
    /// Whole step p50 / p99 (µs).
    pub step_us: [f64; 2],
    /// IPC overhead per step p50 / p99 (µs), as [`RuntimeRow::overhead_us`].
    pub overhead_us: [f64; 2],
    /// Step p50 over Zenoh / step p50 over iceoryx2.
    pub step_ratio: f64,
    /// IPC overhead p50 / the Zenoh floor's round-trip p50.
    pub floor_ratio: f64,
}

/// The whole runtime bench: the rows and the floor.
#[derive(Debug, Clone, Serialize)]
pub struct RuntimeBench {
    /// Steps per `open-wide` run.
    pub steps: u64,
    /// The bare iceoryx2 ping-pong round trip p50 / p99 (µs).
    pub floor_rtt_us: [f64; 2],
    /// The bare Zenoh ping-pong round trip over loopback TCP p50 / p99 (µs).
    pub zenoh_floor_rtt_us: [f64; 2],
    /// One row per flock size and update mode.
    pub rows: Vec<RuntimeRow>,
}

#[derive(Default)]
pub(crate) struct StepTimes {
    /// Whole steps (ns).
    pub(crate) step: Vec<u64>,
    /// The step less the agents' own work (ns).
    pub(crate) overhead: Vec<u64>,
    /// The world's own work (ns): the step less the wait for the flock.
    pub(crate) world: Vec<u64>,
    /// The agents were served one after another.
    pub(crate) sequential: bool,
}

impl Sink for StepTimes {
    fn step(&mut self, r: &StepRecord) {
        let Some(t) = &r.timing else { return };
        let step = t.applied_ns.saturating_sub(t.started_ns);
        let work = t.hops.iter().map(|h| h.ns[4].saturating_sub(h.ns[1]));
        let work = if self.sequential {
            work.sum()
        } else {
            work.max().unwrap_or(0)
        };
        self.step.push(step);
        self.overhead.push(step.saturating_sub(work));
        self.world.push(step.saturating_sub(t.flock_ns));
    }
    fn event(&mut self, _: &Event) {}
}

/// The obstacle-free `open-wide` preset with `n` agents and a step limit of `steps`.
pub(crate) fn open_wide(n: usize, steps: u64) -> Result<scenario::Scenario, String> {
    let overrides = [
        scenario::parse_override(&format!("params.agents={n}"))?,
        scenario::parse_override(&format!("run.max_steps={steps}"))?,
    ];
    scenario::load(&Source::from_arg("open-wide"), &overrides).map_err(|e| e.to_string())
}

pub(crate) fn p50_p99_us(v: &[u64]) -> [f64; 2] {
    let mut h = crate::record::latency::histogram();
    for &x in v {
        h.saturating_record(x.max(1));
    }
    [
        h.value_at_quantile(0.5) as f64 / 1e3,
        h.value_at_quantile(0.99) as f64 / 1e3,
    ]
}

/// Steps per `open-wide` run of the runtime bench when `--steps` is not given.
pub const RUNTIME_STEPS: u64 = 100;

/// Flock sizes whose runtime rows also run over Zenoh when `--zenoh-agents` is not given.
pub const ZENOH_AGENTS: [usize; 3] = [5, 10, 20];

/// Runs the obstacle-free `open-wide` preset with `sizes` agents, then each of `scenarios` (a
/// preset or a file), in both update modes, in-process and as processes (and, for a flock
/// whose N is in `zenoh_sizes`, as processes over Zenoh), beside the bare ping-pong floors,
/// showing the cases done (scenario x update x mode) on stderr unless `quiet`. With `pin`,
/// the processes runs pin every process to one CPU (`run --pin`). `open-wide` runs `steps`
/// steps ([`RUNTIME_STEPS`] if none), a scenario to its own end unless `steps` caps it.
pub fn runtime(
    sizes: &[usize],
    steps: Option<u64>,
    scenarios: &[String],
    settings: &SolverSettings,
    pin: bool,
    zenoh_sizes: &[usize],
    quiet: bool,
) -> Result<RuntimeBench, String> {
    let open_steps = steps.unwrap_or(RUNTIME_STEPS);
    let mut cases = Vec::new();
    for &n in sizes {
        cases.push((format!("n{n}"), open_wide(n, open_steps)?));
    }
    for (i, name) in scenarios.iter().enumerate() {
        let overrides = match steps {
            Some(k) => vec![scenario::parse_override(&format!("run.max_steps={k}"))?],
            None => Vec::new(),
        };
        let s = scenario::load(&Source::from_arg(name), &overrides).map_err(|e| e.to_string())?;
        cases.push((format!("c{i}"), s));
    }
    let over_zenoh = |s: &scenario::Scenario| zenoh_sizes.contains(&s.agents());
    let modes: usize = cases
        .iter()
        .map(|(_, s)| 2 + usize::from(over_zenoh(s)))
        .sum();
    let progress = Progress::new("case", (modes * 2) as u64, quiet);
    let floor = crate::study::floor::ping(2000)?;
    let floor_rtt_us = p50_p99_us(&floor);
    let zenoh_floor_rtt_us = p50_p99_us(&crate::study::zenoh_floor::ping(2000)?);
    let mut rows = Vec::new();
    for (tag, scenario) in &cases {
        for update in [UpdateMode::Simultaneous, UpdateMode::Sequential] {
            let bench = Pair {
                scenario,
                update,
                settings,
                tag,
                pin,
                zenoh: over_zenoh(scenario),
                progress: &progress,
            };
            rows.push(bench.row(floor_rtt_us[0], zenoh_floor_rtt_us[0])?);
        }
    }
    progress.finish("done");
    Ok(RuntimeBench {
        steps: open_steps,
        floor_rtt_us,
        zenoh_floor_rtt_us,
        rows,
    })
}

/// One row of the runtime bench: a scenario in one update mode, run in-process and then as
/// processes.
struct Pair<'a> {
    scenario: &'a scenario::Scenario,
    update: UpdateMode,
    settings: &'a SolverSettings,
    /// Tells this scenario's processes runs apart from the others' in their run name.
    tag: &'a str,
    /// Pin the processes to CPUs (`run --pin`).
    pin: bool,
    /// Run the processes over Zenoh too.
    zenoh: bool,
    progress: &'a Progress,
}

impl Pair<'_> {
    /// Runs both modes (and over Zenoh if asked); `floor_p50` and `zenoh_floor_p50` are the
    /// ping-pongs' round-trip p50s (µs).
    fn row(&self, floor_p50: f64, zenoh_floor_p50: f64) -> Result<RuntimeRow, String> {
        let (scenario, update) = (self.scenario, self.update);
        let sequential = update == UpdateMode::Sequential;
        let measure = |flock: &mut dyn crate::flock::Flock| {
            let mut times = StepTimes {
                sequential,
                ..StepTimes::default()
            };
            let started = Instant::now();
            let end = World::new(scenario, update).run(flock, &mut times, &|| false);
            (
                (end.steps, end.outcome.as_str()),
                end.steps as f64 / started.elapsed().as_secs_f64().max(1e-9),
                times,
            )
        };
        let plan = RunPlan {
            update,
            solver: self.settings.clone(),
            ..RunPlan::default()
        };
        let (n, name) = (scenario.agents(), &scenario.name);
        let briefing = scenario.briefing(&plan, None);
        let mut in_process = InProcess::new(&briefing).map_err(|e| e.to_string())?;
        let ((steps, outcome), in_rate, in_times) = measure(&mut in_process);
        let done = |mode: &str| {
            self.progress
                .inc(format_args!("last {name} N={n} {} {mode}", update.as_str()))
        };
        done("inprocess");
        let launch = |transport: &str, remote: Option<Remote>| Launch {
            pin: self.pin,
            remote,
            ..Launch::new(format!(
                "b{}{}{}{transport}",
                std::process::id(),
                self.tag,
                if sequential { "q" } else { "s" }
            ))
        };
        let mut processes =
            Processes::start(&briefing, &launch("", None)).map_err(|e| e.to_string())?;
        let (_, pr_rate, pr_times) = measure(&mut processes);
        drop(processes);
        done("processes");
        let (ins, prs, over) = (
            p50_p99_us(&in_times.step),
            p50_p99_us(&pr_times.step),
            p50_p99_us(&pr_times.overhead),
        );
        let zenoh = if self.zenoh {
            let remote = Remote {
                settings: ZenohSettings {
                    endpoint: format!("tcp/127.0.0.1:{}", free_port()?),
                    file: None,
                },
                ids: None,
            };
            let mut processes = Processes::start(&briefing, &launch("z", Some(remote)))
                .map_err(|e| e.to_string())?;
            let (_, rate, times) = measure(&mut processes);
            drop(processes);
            done("processes over zenoh");
            let (step, over) = (p50_p99_us(&times.step), p50_p99_us(&times.overhead));
            Some(ZenohRow {
                steps_per_s: rate,
                step_us: step,
                overhead_us: over,
                step_ratio: step[0] / prs[0].max(1e-9),
                floor_ratio: over[0] / zenoh_floor_p50.max(1e-9),
            })
        } else {
            None
        };
        Ok(RuntimeRow {
            scenario: name.clone(),
            agents: n,
            steps,
            outcome,
            update: update.as_str(),
            inprocess_steps_per_s: in_rate,
            processes_steps_per_s: pr_rate,
            inprocess_step_us: ins,
            processes_step_us: prs,
            overhead_us: over,
            world_us: p50_p99_us(&pr_times.world),
            step_ratio: prs[0] / ins[0].max(1e-9),
            floor_ratio: over[0] / floor_p50.max(1e-9),
            extra_floor_ratio: (prs[0] - ins[0]) / floor_p50.max(1e-9),
            zenoh,
        })
    }
}

/// The runtime bench as a markdown table.
pub fn runtime_markdown(b: &RuntimeBench) -> String {
    let mut out = format!(
        "Floor (bare iceoryx2 ping-pong between two processes, pub-sub + event): round trip p50 {:.1} µs, p99 {:.1} µs. Zenoh floor (the same over loopback TCP, sync API): p50 {:.1} µs, p99 {:.1} µs ({:.1}x iceoryx2's p50). {} steps per `open-wide` run; a named scenario runs to its end unless `--steps` caps it.\n\n",
        b.floor_rtt_us[0],
        b.floor_rtt_us[1],
        b.zenoh_floor_rtt_us[0],
        b.zenoh_floor_rtt_us[1],
        b.zenoh_floor_rtt_us[0] / b.floor_rtt_us[0].max(1e-9),
        b.steps
    );
    out.push_str(
        "| scenario | N | update | steps | outcome | steps/s in-process | steps/s processes | step p50/p99 in-process (µs) | step p50/p99 processes (µs) | IPC overhead p50/p99 (µs) | of which world's own work p50/p99 (µs) | processes / in-process | overhead / floor | (processes - in-process) / floor |\n\
         |---|---:|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for r in &b.rows {
        out.push_str(&format!(
            "| {} | {} | {} | {} | {} | {:.0} | {:.0} | {:.0} / {:.0} | {:.0} / {:.0} | {:.0} / {:.0} | {:.0} / {:.0} | {:.2} | {:.1} | {:.1} |\n",
            r.scenario,
            r.agents,
            r.update,
            r.steps,
            r.outcome,
            r.inprocess_steps_per_s,
            r.processes_steps_per_s,
            r.inprocess_step_us[0],
            r.inprocess_step_us[1],
            r.processes_step_us[0],
            r.processes_step_us[1],
            r.overhead_us[0],
            r.overhead_us[1],
            r.world_us[0],
            r.world_us[1],
            r.step_ratio,
            r.floor_ratio,
            r.extra_floor_ratio
        ));
    }
    if b.rows.iter().any(|r| r.zenoh.is_some()) {
        out.push_str(
            "\nOver Zenoh (processes, every agent over loopback TCP):\n\n\
             | scenario | N | update | steps/s over Zenoh | step p50/p99 over Zenoh (µs) | IPC overhead p50/p99 (µs) | Zenoh / iceoryx2 step p50 | overhead / Zenoh floor |\n\
             |---|---:|---|---:|---:|---:|---:|---:|\n",
        );
        for r in &b.rows {
            let Some(z) = &r.zenoh else { continue };
            out.push_str(&format!(
                "| {} | {} | {} | {:.0} | {:.0} / {:.0} | {:.0} / {:.0} | {:.2} | {:.1} |\n",
                r.scenario,
                r.agents,
                r.update,
                z.steps_per_s,
                z.step_us[0],
                z.step_us[1],
                z.overhead_us[0],
                z.overhead_us[1],
                z.step_ratio,
                z.floor_ratio
            ));
        }
    }
    out
}
