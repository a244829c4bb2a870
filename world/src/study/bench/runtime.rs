//! The runtime bench: the flock in-process against the flock as processes (and over Zenoh),
//! in turns, beside the ping-pong floors.

use super::{
    bench_scenario, median_of, open_wide, p50_p99_us, BenchScenarioError, Percentiles, StepTimes,
    RUNTIME_STEPS, TURN_FLOOR_ROUNDS,
};
use crate::flock::processes::{Launch, Processes, StartError};
use crate::flock::{Flock, InProcess};
use crate::progress::Progress;
use crate::scenario;
use crate::simulation::World;
use crate::study::floor::PingPongError;
use crate::study::zenoh_floor::{free_port, ZenohPingPongError};
use serde::Serialize;
use std::time::Instant;
use tether_agent::BuildError;
use tether_common::ipc::zenoh::ZenohSettings;
use tether_common::ipc::Remote;
use tether_common::{Briefing, RunPlan, SolverSettings, UpdateMode};
use thiserror::Error;

/// Why the runtime bench could not run.
#[derive(Debug, Error)]
pub enum RuntimeBenchError {
    /// `open-wide` with a size asked for, or a `--scenario`, does not load.
    #[error(transparent)]
    Scenario(#[from] BenchScenarioError),
    /// The iceoryx2 floor could not be measured.
    #[error(transparent)]
    Floor(#[from] PingPongError),
    /// The Zenoh floor could not be measured (or no port was free for it).
    #[error(transparent)]
    ZenohFloor(#[from] ZenohPingPongError),
    /// The in-process flock's controllers could not be built.
    #[error(transparent)]
    Build(#[from] BuildError),
    /// The agent processes could not be started.
    #[error(transparent)]
    Start(#[from] StartError),
    /// Two turns of a row ended differently.
    #[error(
        "{scenario} {update}: one turn ended {first_outcome} at step {first_steps}, another \
         {other_outcome} at step {other_steps} (the runs are not deterministic)"
    )]
    NotDeterministic {
        /// The scenario's name.
        scenario: String,
        /// The update mode.
        update: &'static str,
        /// How the first turn ended.
        first_outcome: &'static str,
        /// Its last step.
        first_steps: u64,
        /// How the turn that differs ended.
        other_outcome: &'static str,
        /// Its last step.
        other_steps: u64,
    },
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
    /// The iceoryx2 floor's round-trip p50 (µs) of this row: the median of its turns'
    /// floors, each measured right before the turn's processes ran.
    pub floor_rtt_p50_us: f64,
    /// IPC overhead p50 / the floor's round-trip p50 (the median of the turns' ratios, each
    /// over its own turn's floor).
    pub floor_ratio: f64,
    /// The same measure of the in-process engine, p50 / p99 (µs): its step less the
    /// agents' own work, taken the same way. No message passes there, so this is what
    /// the measure holds beyond IPC: the world's own work and, when the agents outnumber
    /// the cores, their wait for one.
    pub inprocess_overhead_us: [f64; 2],
    /// [`RuntimeRow::inprocess_overhead_us`] p50 / the floor's round-trip p50 (the median
    /// of the turns', each over its own turn's floor).
    pub inprocess_floor_ratio: f64,
    /// (processes step p50 - in-process step p50) / the floor's round-trip p50 (the median
    /// of the turns', each over its own turn's floor): the time the processes add to a
    /// step beyond the same solves on the same cores in one process (the in-process engine
    /// of a simultaneous step solves on every core too). The overhead above also holds the
    /// agents' wait for a core, which no transport avoids when the agents outnumber the
    /// cores.
    pub extra_floor_ratio: f64,
    /// Each turn's own figures, in order (one per `--repeat`); the row's ratios are their
    /// medians.
    pub turns: Vec<TurnRatios>,
    /// The processes again with every agent over Zenoh on loopback TCP (`run --listen
    /// tcp/127.0.0.1:PORT --remote all`), for the flock sizes of `--zenoh-agents`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub zenoh: Option<ZenohRow>,
}

/// One turn of a runtime row: its in-process run and the processes run right after it.
#[derive(Debug, Clone, Serialize)]
pub struct TurnRatios {
    /// Step p50 in-process (µs).
    pub inprocess_step_p50_us: f64,
    /// Step p50 as processes (µs).
    pub processes_step_p50_us: f64,
    /// processes / in-process, step p50.
    pub step_ratio: f64,
    /// The iceoryx2 floor's round-trip p50 (µs), measured right before the processes ran
    /// ([`TURN_FLOOR_ROUNDS`] round trips): the VM's speed drifts within minutes, so each
    /// turn is held against a floor of its own moment.
    pub floor_rtt_p50_us: f64,
    /// IPC overhead p50 / this turn's floor.
    pub floor_ratio: f64,
    /// The in-process engine's overhead p50, taken the same way, / this turn's floor.
    pub inprocess_floor_ratio: f64,
    /// (processes step p50 - in-process step p50) / this turn's floor.
    pub extra_floor_ratio: f64,
}

/// A scenario's processes flock updating simultaneously against its in-process engine
/// updating sequentially (one agent after another): issue 17's processes-mode yardstick.
#[derive(Debug, Clone, Serialize)]
pub struct VersusSequential {
    /// The scenario.
    pub scenario: String,
    /// N.
    pub agents: usize,
    /// The simultaneous row's processes steps/s.
    pub processes_simultaneous_steps_per_s: f64,
    /// The sequential row's in-process steps/s.
    pub inprocess_sequential_steps_per_s: f64,
    /// The first over the second.
    pub ratio: f64,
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
    /// The Zenoh floor's round-trip p50 (µs): the median of the turns', each measured right
    /// before the turn's run over Zenoh.
    pub floor_rtt_p50_us: f64,
    /// IPC overhead p50 / the Zenoh floor's round-trip p50 (the median of the turns', each
    /// over its own turn's floor).
    pub floor_ratio: f64,
}

/// The whole runtime bench: the rows and the floor.
#[derive(Debug, Clone, Serialize)]
pub struct RuntimeBench {
    /// Steps per `open-wide` run.
    pub steps: u64,
    /// Turns per row (`--repeat`).
    pub repeat: usize,
    /// The bare iceoryx2 ping-pong round trip p50 / p99 (µs), measured once before the
    /// rows (the rows' ratios use each turn's own floor, [`TurnRatios::floor_rtt_p50_us`]).
    pub floor_rtt_us: [f64; 2],
    /// The bare Zenoh ping-pong round trip over loopback TCP p50 / p99 (µs), measured once
    /// before the rows.
    pub zenoh_floor_rtt_us: [f64; 2],
    /// One row per flock size and update mode.
    pub rows: Vec<RuntimeRow>,
    /// Per scenario and N: the processes flock (simultaneous) against the in-process
    /// sequential engine.
    pub versus_sequential: Vec<VersusSequential>,
}

/// What the runtime bench runs ([`runtime`]).
#[derive(Debug, Clone, Copy)]
pub struct RuntimeOptions<'a> {
    /// Flock sizes of `open-wide`.
    pub sizes: &'a [usize],
    /// Steps per run: `open-wide` runs this many ([`RUNTIME_STEPS`] if none), a scenario
    /// to its own end unless this caps it.
    pub steps: Option<u64>,
    /// Scenarios (presets or files) whose rows follow `open-wide`'s.
    pub scenarios: &'a [String],
    /// The follower's solver settings.
    pub settings: &'a SolverSettings,
    /// Pin every process of a processes run to one CPU (`run --pin`).
    pub pin: bool,
    /// Flock sizes whose rows also run as processes over Zenoh.
    pub zenoh_sizes: &'a [usize],
    /// Turns per row: each turn runs the row in-process and then as processes, one right
    /// after the other; the row gives the medians of its turns (default 1).
    pub repeat: usize,
    /// No progress on stderr.
    pub quiet: bool,
}

/// Runs the obstacle-free `open-wide` preset with each of `o.sizes` agents, then each of
/// `o.scenarios`, in both update modes, in-process and as processes (and, for a flock
/// whose N is in `o.zenoh_sizes`, as processes over Zenoh), `o.repeat` turns each, beside
/// the bare ping-pong floors, showing the cases done on stderr unless `o.quiet`.
pub fn runtime(o: &RuntimeOptions) -> Result<RuntimeBench, RuntimeBenchError> {
    let open_steps = o.steps.unwrap_or(RUNTIME_STEPS);
    let mut cases = Vec::new();
    for &n in o.sizes {
        cases.push((format!("n{n}"), open_wide(n, open_steps)?));
    }
    let sets: Vec<String> = o
        .steps
        .map(|k| format!("run.max_steps={k}"))
        .into_iter()
        .collect();
    for (i, name) in o.scenarios.iter().enumerate() {
        cases.push((format!("c{i}"), bench_scenario(name, &sets)?));
    }
    let over_zenoh = |s: &scenario::Scenario| o.zenoh_sizes.contains(&s.agents());
    let modes: usize = cases
        .iter()
        .map(|(_, s)| 2 + usize::from(over_zenoh(s)))
        .sum();
    let repeat = o.repeat.max(1);
    let progress = Progress::new("case", (modes * 2 * repeat) as u64, o.quiet);
    let floor = crate::study::floor::ping(2000)?;
    let floor_rtt_us = p50_p99_us(&floor);
    let zenoh_floor_rtt_us = p50_p99_us(&crate::study::zenoh_floor::ping(2000)?);
    let mut rows = Vec::new();
    for (tag, scenario) in &cases {
        for update in [UpdateMode::Simultaneous, UpdateMode::Sequential] {
            let bench = Pair {
                scenario,
                update,
                settings: o.settings,
                tag,
                pin: o.pin,
                zenoh: over_zenoh(scenario),
                progress: &progress,
            };
            let turns = (0..repeat)
                .map(|_| bench.turn())
                .collect::<Result<Vec<_>, _>>()?;
            rows.push(bench.row(&turns)?);
        }
    }
    progress.finish("done");
    let versus_sequential = versus_sequential(&rows);
    Ok(RuntimeBench {
        steps: open_steps,
        repeat,
        floor_rtt_us,
        zenoh_floor_rtt_us,
        rows,
        versus_sequential,
    })
}

/// Each scenario's processes flock updating simultaneously against its in-process engine
/// updating sequentially (both rows' medians).
fn versus_sequential(rows: &[RuntimeRow]) -> Vec<VersusSequential> {
    rows.iter()
        .filter(|r| r.update == UpdateMode::Simultaneous.as_str())
        .filter_map(|sim| {
            let seq = rows.iter().find(|r| {
                r.update == UpdateMode::Sequential.as_str()
                    && r.scenario == sim.scenario
                    && r.agents == sim.agents
            })?;
            Some(VersusSequential {
                scenario: sim.scenario.clone(),
                agents: sim.agents,
                processes_simultaneous_steps_per_s: sim.processes_steps_per_s,
                inprocess_sequential_steps_per_s: seq.inprocess_steps_per_s,
                ratio: sim.processes_steps_per_s / seq.inprocess_steps_per_s.max(1e-9),
            })
        })
        .collect()
}

/// The p50 and the p99 of `f` over `turns`, each the median of the turns'.
fn median_pair<T>(turns: &[T], f: impl Fn(&T) -> [f64; 2]) -> [f64; 2] {
    [0, 1].map(|i| median_of(turns, |t| f(t)[i]))
}

/// One row of the runtime bench: a scenario in one update mode, run in-process and then as
/// processes, in turns.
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

/// One turn of a row: the in-process run and the processes runs right after it, each as
/// its steps/s and its step-time percentiles.
struct Turn {
    steps: u64,
    outcome: &'static str,
    in_rate: f64,
    inprocess: Percentiles,
    pr_rate: f64,
    processes: Percentiles,
    /// The iceoryx2 floor's round-trip p50 (µs), measured right before the processes ran.
    floor_p50: f64,
    /// The run over Zenoh, against the Zenoh floor measured right before it.
    zenoh: Option<ZenohRow>,
}

/// One run of a row's flock: where it ended, its steps/s and its step times.
struct Measured {
    steps: u64,
    outcome: &'static str,
    rate: f64,
    times: StepTimes,
}

impl Pair<'_> {
    /// Runs the row's scenario on `flock`, timing every step.
    fn measure(&self, flock: &mut dyn Flock) -> Measured {
        let mut times = StepTimes {
            sequential: self.update == UpdateMode::Sequential,
            ..StepTimes::default()
        };
        let started = Instant::now();
        let end = World::new(self.scenario, self.update).run(flock, &mut times, &|| false);
        Measured {
            steps: end.steps,
            outcome: end.outcome.as_str(),
            rate: end.steps as f64 / started.elapsed().as_secs_f64().max(1e-9),
            times,
        }
    }

    /// Counts a run in `mode` as done on the progress line.
    fn done(&self, mode: &str) {
        let (n, name) = (self.scenario.agents(), &self.scenario.name);
        self.progress.inc(format_args!(
            "last {name} N={n} {} {mode}",
            self.update.as_str()
        ));
    }

    /// The launch of a processes run: this row's own run name (`transport` tells the runs
    /// over Zenoh apart), pinned if asked, with the agents of `remote` over Zenoh.
    fn launch(&self, transport: &str, remote: Option<Remote>) -> Launch {
        let order = if self.update == UpdateMode::Sequential {
            "q"
        } else {
            "s"
        };
        Launch {
            pin: self.pin,
            remote,
            ..Launch::new(format!(
                "b{}{}{order}{transport}",
                std::process::id(),
                self.tag
            ))
        }
    }

    /// The processes run again with every agent over Zenoh on loopback TCP, after a Zenoh
    /// floor of its own; `processes` is the same turn's run over iceoryx2.
    fn over_zenoh(
        &self,
        briefing: &Briefing,
        processes: &Percentiles,
    ) -> Result<ZenohRow, RuntimeBenchError> {
        let remote = Remote {
            settings: ZenohSettings::plain(format!("tcp/127.0.0.1:{}", free_port()?)),
            ids: None,
        };
        let floor_p50 = p50_p99_us(&crate::study::zenoh_floor::ping(TURN_FLOOR_ROUNDS)?)[0];
        let mut flock = Processes::start(briefing, &self.launch("z", Some(remote)))?;
        let run = self.measure(&mut flock);
        drop(flock);
        self.done("processes over zenoh");
        let times = run.times.percentiles();
        Ok(ZenohRow {
            steps_per_s: run.rate,
            step_us: times.step,
            overhead_us: times.overhead,
            step_ratio: times.step[0] / processes.step[0].max(1e-9),
            floor_rtt_p50_us: floor_p50,
            floor_ratio: times.overhead[0] / floor_p50.max(1e-9),
        })
    }

    /// Runs the row's scenario in-process, then as processes (and over Zenoh if asked).
    fn turn(&self) -> Result<Turn, RuntimeBenchError> {
        let plan = RunPlan {
            update: self.update,
            solver: self.settings.clone(),
            ..RunPlan::default()
        };
        let briefing = self.scenario.briefing(&plan, None);
        let mut in_process = InProcess::new(&briefing)?;
        let inprocess = self.measure(&mut in_process);
        self.done("inprocess");
        let floor_p50 = p50_p99_us(&crate::study::floor::ping(TURN_FLOOR_ROUNDS)?)[0];
        let mut flock = Processes::start(&briefing, &self.launch("", None))?;
        let processes = self.measure(&mut flock);
        drop(flock);
        self.done("processes");
        let pr = processes.times.percentiles();
        let zenoh = if self.zenoh {
            Some(self.over_zenoh(&briefing, &pr)?)
        } else {
            None
        };
        Ok(Turn {
            steps: inprocess.steps,
            outcome: inprocess.outcome,
            in_rate: inprocess.rate,
            inprocess: inprocess.times.percentiles(),
            pr_rate: processes.rate,
            processes: pr,
            floor_p50,
            zenoh,
        })
    }

    /// The row of `turns` (at least one). Every figure is the median of the turns', every
    /// ratio the median of the turns' ratios (each turn's runs and its floors ran one right
    /// after the other, so its ratio is the fair one on a machine whose speed drifts).
    fn row(&self, turns: &[Turn]) -> Result<RuntimeRow, RuntimeBenchError> {
        let first = &turns[0];
        if let Some(t) = turns
            .iter()
            .find(|t| (t.steps, t.outcome) != (first.steps, first.outcome))
        {
            return Err(RuntimeBenchError::NotDeterministic {
                scenario: self.scenario.name.clone(),
                update: self.update.as_str(),
                first_outcome: first.outcome,
                first_steps: first.steps,
                other_outcome: t.outcome,
                other_steps: t.steps,
            });
        }
        let ratios: Vec<TurnRatios> = turns
            .iter()
            .map(|t| {
                let floor = t.floor_p50.max(1e-9);
                TurnRatios {
                    inprocess_step_p50_us: t.inprocess.step[0],
                    processes_step_p50_us: t.processes.step[0],
                    step_ratio: t.processes.step[0] / t.inprocess.step[0].max(1e-9),
                    floor_rtt_p50_us: t.floor_p50,
                    floor_ratio: t.processes.overhead[0] / floor,
                    inprocess_floor_ratio: t.inprocess.overhead[0] / floor,
                    extra_floor_ratio: (t.processes.step[0] - t.inprocess.step[0]) / floor,
                }
            })
            .collect();
        let zenoh: Vec<&ZenohRow> = turns.iter().filter_map(|t| t.zenoh.as_ref()).collect();
        let zenoh = (!zenoh.is_empty()).then(|| ZenohRow {
            steps_per_s: median_of(&zenoh, |z| z.steps_per_s),
            step_us: median_pair(&zenoh, |z| z.step_us),
            overhead_us: median_pair(&zenoh, |z| z.overhead_us),
            step_ratio: median_of(&zenoh, |z| z.step_ratio),
            floor_rtt_p50_us: median_of(&zenoh, |z| z.floor_rtt_p50_us),
            floor_ratio: median_of(&zenoh, |z| z.floor_ratio),
        });
        Ok(RuntimeRow {
            scenario: self.scenario.name.clone(),
            agents: self.scenario.agents(),
            steps: first.steps,
            outcome: first.outcome,
            update: self.update.as_str(),
            inprocess_steps_per_s: median_of(turns, |t| t.in_rate),
            processes_steps_per_s: median_of(turns, |t| t.pr_rate),
            inprocess_step_us: median_pair(turns, |t| t.inprocess.step),
            processes_step_us: median_pair(turns, |t| t.processes.step),
            overhead_us: median_pair(turns, |t| t.processes.overhead),
            world_us: median_pair(turns, |t| t.processes.world),
            step_ratio: median_of(&ratios, |r| r.step_ratio),
            floor_rtt_p50_us: median_of(&ratios, |r| r.floor_rtt_p50_us),
            floor_ratio: median_of(&ratios, |r| r.floor_ratio),
            inprocess_overhead_us: median_pair(turns, |t| t.inprocess.overhead),
            inprocess_floor_ratio: median_of(&ratios, |r| r.inprocess_floor_ratio),
            extra_floor_ratio: median_of(&ratios, |r| r.extra_floor_ratio),
            turns: ratios,
            zenoh,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::super::median_f64;
    use super::*;

    #[test]
    fn the_median_of_the_turns_is_the_middle_one_or_the_mean_of_the_middle_two() {
        assert_eq!(median_f64(vec![]), 0.0);
        assert_eq!(median_f64(vec![3.0]), 3.0);
        assert_eq!(median_f64(vec![9.0, 1.0, 4.0]), 4.0);
        assert_eq!(median_f64(vec![9.0, 1.0, 4.0, 2.0]), 3.0);
        // a pair of figures: each the median of its own
        let turns = [[1.0, 10.0], [5.0, 2.0], [3.0, 6.0]];
        assert_eq!(median_pair(&turns, |t| *t), [3.0, 6.0]);
    }
}
