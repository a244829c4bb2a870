//! `tether-world bench`: measurements, not tests; the numbers go in the README.
//!
//! - [`runtime`]: the flock in-process against the flock as processes, for several flock
//!   sizes and both update modes, beside the bare iceoryx2 round trip ([`crate::study::floor`]),
//!   and for the sizes asked, the processes again with every agent over Zenoh on loopback TCP,
//!   beside the bare Zenoh round trip ([`crate::study::zenoh_floor`]); each row in turns
//!   (`--repeat`), its figures the medians of the turns';
//! - [`solver`] (`--solver`): how long the follower's MPC takes per step on each preset,
//!   beside a bare Clarabel solve of a fixed small SOCP ([`crate::study::solver_floor`]);
//!   in turns (`--repeat`), its figures the medians of the turns';
//! - [`paced`] (`--pace-ms`): the flock as processes on the clock, its late ticks and the
//!   age of the views its inputs came from;
//! - [`markdown`]: both as the README's tables.

pub mod markdown;
pub mod paced;
pub mod runtime;
pub mod solver;

pub use markdown::{runtime_markdown, solver_markdown};
pub use paced::{paced, paced_markdown, PacedBenchError, PacedRow};
pub use runtime::{runtime, RuntimeBench, RuntimeBenchError, RuntimeOptions, RuntimeRow};
pub use solver::{solver, SolverBench, SolverBenchError, SolverRow};

use crate::report::{Event, Sink, StepRecord};
use crate::scenario::{self, ScenarioError, Source};
use thiserror::Error;

/// The median of `v` (the mean of the middle two when their count is even; 0 if empty).
pub(crate) fn median_f64(mut v: Vec<f64>) -> f64 {
    v.sort_unstable_by(f64::total_cmp);
    match v.len() {
        0 => 0.0,
        n if n % 2 == 1 => v[n / 2],
        n => (v[n / 2 - 1] + v[n / 2]) / 2.0,
    }
}

/// The median of `f` over `turns`.
pub(crate) fn median_of<T>(turns: &[T], f: impl Fn(&T) -> f64) -> f64 {
    median_f64(turns.iter().map(f).collect())
}

/// A run's step times, as the runtime and scaling benches take them.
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
    /// What the agents did over the run.
    pub(crate) work: AgentWork,
}

/// What the agents did over a run's timed steps: how many moved and how much their
/// controllers worked, so that a step time per agent can be read against the work behind it.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct AgentWork {
    /// Agent-steps (one agent in one timed step).
    pub(crate) agent_steps: u64,
    /// Agent-steps whose input was not zero.
    pub(crate) moving: u64,
    /// Agent-steps with a decision.
    pub(crate) decided: u64,
    /// The decisions' SCP subproblems, summed.
    pub(crate) subproblems: u64,
    /// The decisions' controller times, summed (µs).
    pub(crate) solve_us: f64,
    /// The whole steps, summed (µs).
    pub(crate) step_us: f64,
}

impl AgentWork {
    /// The share of agent-steps in motion (0 to 1).
    pub(crate) fn moving_share(&self) -> f64 {
        self.moving as f64 / self.agent_steps.max(1) as f64
    }

    /// SCP subproblems per decision.
    pub(crate) fn subproblems_per_decision(&self) -> f64 {
        self.subproblems as f64 / self.decided.max(1) as f64
    }

    /// The controllers' time per agent-step (µs): the agents' own work.
    pub(crate) fn solve_us_per_agent_step(&self) -> f64 {
        self.solve_us / self.agent_steps.max(1) as f64
    }

    /// The whole steps over the agents' own work, both summed: flat across N when the step
    /// is O(N) in that work (at best `1 / threads` in-process).
    pub(crate) fn step_per_work(&self) -> f64 {
        self.step_us / self.solve_us.max(1e-9)
    }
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
        let w = &mut self.work;
        w.step_us += step as f64 / 1e3;
        for a in &r.agents {
            w.agent_steps += 1;
            w.moving += u64::from(a.input != tether_common::Vec2::zeros());
            if let Some(d) = &a.decision {
                w.decided += 1;
                w.subproblems += u64::from(d.scp_iterations);
                w.solve_us += d.solve_us;
            }
        }
    }
    fn event(&mut self, _: &Event) {}
}

/// A run's step times as p50 / p99 pairs (µs), from its [`StepTimes`].
#[derive(Debug, Clone, Copy)]
pub(crate) struct Percentiles {
    /// Whole steps.
    pub(crate) step: [f64; 2],
    /// The step less the agents' own work.
    pub(crate) overhead: [f64; 2],
    /// The world's own work.
    pub(crate) world: [f64; 2],
}

impl StepTimes {
    /// The p50 and p99 of each kind of time.
    pub(crate) fn percentiles(&self) -> Percentiles {
        Percentiles {
            step: p50_p99_us(&self.step),
            overhead: p50_p99_us(&self.overhead),
            world: p50_p99_us(&self.world),
        }
    }
}

/// Why a bench's scenario could not be built.
#[derive(Debug, Error)]
pub enum BenchScenarioError {
    /// An override the bench makes does not parse.
    #[error("{source}")]
    Override {
        /// The override, as `--set` takes it.
        set: String,
        /// Why it does not parse.
        source: scenario::OverrideError,
    },
    /// The scenario does not load with the bench's overrides.
    #[error(transparent)]
    Load(#[from] ScenarioError),
}

/// The scenario `name` (a preset or a file) with the overrides `sets` (as `--set` takes
/// them).
pub(crate) fn bench_scenario(
    name: &str,
    sets: &[String],
) -> Result<scenario::Scenario, BenchScenarioError> {
    let overrides = sets
        .iter()
        .map(|set| {
            scenario::parse_override(set).map_err(|source| BenchScenarioError::Override {
                set: set.clone(),
                source,
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(scenario::load(&Source::from_arg(name), &overrides)?)
}

/// The obstacle-free `open-wide` preset with `n` agents and a step limit of `steps`.
pub(crate) fn open_wide(n: usize, steps: u64) -> Result<scenario::Scenario, BenchScenarioError> {
    open_wide_with(n, steps, &[])
}

/// `open-wide` as [`open_wide`], then the overrides `extra` (as `--set` takes them).
pub(crate) fn open_wide_with(
    n: usize,
    steps: u64,
    extra: &[String],
) -> Result<scenario::Scenario, BenchScenarioError> {
    let mut sets = vec![
        format!("params.agents={n}"),
        format!("run.max_steps={steps}"),
    ];
    sets.extend_from_slice(extra);
    bench_scenario("open-wide", &sets)
}

/// The p50 and the p99 of `v` (ns), in µs.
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

/// Round trips of the ping-pong floor each turn of a runtime row measures right before its
/// processes run (the bench's own floor, before the rows, takes 2,000).
pub const TURN_FLOOR_ROUNDS: usize = 500;

/// Flock sizes whose runtime rows also run over Zenoh when `--zenoh-agents` is not given.
pub const ZENOH_AGENTS: [usize; 3] = [5, 10, 20];
