//! `bench --pace-ms P,...`: the flock as processes on the clock, each scenario at each pace,
//! in turns (`--repeat`): how often the agents miss a tick and how old the views their
//! applied inputs came from are. Latency that matters: at a pace, the solve's tail decides
//! (docs/guide/profiling.md).

use super::{bench_scenario, BenchScenarioError};
use crate::flock::processes::Processes;
use crate::flock::processes::{Launch, StartError};
use crate::record::pacing::{self, Pacing};
use crate::report::{Event, PaceRow, Sink, StepRecord};
use crate::simulation::World;
use serde::Serialize;
use tether_common::plan::{Late, Pace};
use tether_common::{Mode, RunPlan, UpdateMode};
use thiserror::Error;

/// One paced run of the bench.
#[derive(Debug, Clone, Serialize)]
pub struct PacedRow {
    /// The scenario's name.
    pub scenario: String,
    /// The turn, from 1.
    pub turn: usize,
    /// How it ended.
    pub outcome: &'static str,
    /// Its steps.
    pub steps: u64,
    /// Its ticks' figures: the pace, the late share per agent, the ages of applied views.
    pub pacing: Pacing,
}

/// Why the paced bench could not run.
#[derive(Debug, Error)]
pub enum PacedBenchError {
    /// A `--scenario` does not load.
    #[error(transparent)]
    Scenario(#[from] BenchScenarioError),
    /// The pace cannot be run on the scenario.
    #[error(transparent)]
    Plan(#[from] tether_common::plan::PlanError),
    /// The agent processes could not be started.
    #[error(transparent)]
    Start(#[from] StartError),
}

/// The ticks of a run, as its steps come.
#[derive(Default)]
struct Ticks(Vec<(u64, PaceRow)>);

impl Sink for Ticks {
    fn step(&mut self, r: &StepRecord) {
        self.0.extend(r.pacing.iter().map(|row| (r.step, *row)));
    }
    fn event(&mut self, _: &Event) {}
}

/// Each of `scenarios` (default `fig3-13`) as processes at each pace of `paces` (ms) under
/// `late`, `repeat` times.
pub fn paced(
    scenarios: &[String],
    paces: &[u64],
    late: Late,
    repeat: usize,
) -> Result<Vec<PacedRow>, PacedBenchError> {
    let default = ["fig3-13".to_string()];
    let names = if scenarios.is_empty() {
        &default[..]
    } else {
        scenarios
    };
    let mut rows = Vec::new();
    for name in names {
        let scenario = bench_scenario(name, &[])?;
        for &ms in paces {
            let plan = RunPlan {
                mode: Mode::Processes,
                update: UpdateMode::Simultaneous,
                pace: Some(Pace { ms, late }),
                ..RunPlan::default()
            };
            plan.validate(scenario.agents())?;
            for turn in 1..=repeat {
                let launch = Launch::new(format!("bp{}-{ms}-{turn}", std::process::id()));
                let mut flock = Processes::start(&scenario.briefing(&plan, None), &launch)?;
                let mut ticks = Ticks::default();
                let end = World::new(&scenario, plan.update).run(&mut flock, &mut ticks, &|| false);
                drop(flock);
                rows.push(PacedRow {
                    scenario: scenario.name.clone(),
                    turn,
                    outcome: end.outcome.as_str(),
                    steps: end.steps,
                    pacing: pacing::figures(&Pace { ms, late }, &ticks.0),
                });
            }
        }
    }
    Ok(rows)
}

/// The rows as a markdown table: one line per run, the agents' late shares in one cell.
pub fn paced_markdown(rows: &[PacedRow]) -> String {
    use super::markdown::{table, Align};
    let columns = [
        ("scenario", Align::Left),
        ("pace ms", Align::Right),
        ("turn", Align::Right),
        ("outcome", Align::Left),
        ("steps", Align::Right),
        ("late ticks", Align::Right),
        ("late per agent", Align::Left),
        ("oldest view", Align::Right),
    ];
    table(
        &columns,
        rows.iter().map(|r| {
            let per: Vec<String> = r
                .pacing
                .agents
                .iter()
                .map(|a| format!("{}: {:.1}%", a.id, 100.0 * a.late_share))
                .collect();
            vec![
                r.scenario.clone(),
                r.pacing.pace_ms.to_string(),
                r.turn.to_string(),
                r.outcome.to_string(),
                r.steps.to_string(),
                format!("{:.1}%", 100.0 * r.pacing.late_share),
                per.join(", "),
                r.pacing.max_age.to_string(),
            ]
        }),
    )
}
