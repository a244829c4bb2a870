//! `tether-world sweep SWEEP.toml --out DIR`: the Cartesian product of a sweep file's
//! `[[axis]]` overrides, run in-process in parallel on all cores, resumable, one row per case
//! in `results.csv` ([`results`] holds its columns). The README's "Sweep files" section
//! documents the format; [`plan`] builds every case's scenario, for `sweep` and for
//! `validate`'s dry run alike.

mod cases;
mod error;
mod results;

pub use cases::{cases, Case};
pub use error::{
    CaseError, CaseScenarioError, ColumnsError, PlanError, ReadSweepError, RunCaseError,
    SweepError, ValueError,
};
pub use results::Columns;

use crate::flock::processes::{Launch, Processes};
use crate::flock::{Flock, InProcess};
use crate::record::summary::{Summary, SummaryBuilder};
use crate::record::{self, world_file::WorldFile, RunFolder};
use crate::scenario::{self, Override, Scenario, Source};
use crate::simulation::World;
use rayon::prelude::*;
use serde::Deserialize;
use std::collections::BTreeSet;
use std::io::Write;
use std::path::Path;
use std::sync::Mutex;
use tether_common::{Mode, RunPlan};

/// A sweep file as written (TOML; the README's "Sweep files" documents every key).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepFile {
    /// A short name for the sweep; informational, like `description`.
    #[serde(default)]
    pub name: Option<String>,
    /// What it is for.
    #[serde(default)]
    pub description: Option<String>,
    /// The scenario every case starts from, unless an axis sets `scenario`.
    #[serde(default = "default_base")]
    pub base: String,
    /// Overrides of every case, as `--set` takes them.
    #[serde(default)]
    pub set: Vec<String>,
    /// When given, each case's first straight `l_o` is drawn uniformly from this range with
    /// the case's seed.
    #[serde(default)]
    pub first_length: Option<[f64; 2]>,
    /// The axes; the cases are their Cartesian product.
    #[serde(default)]
    pub axis: Vec<Axis>,
}

fn default_base() -> String {
    "default".into()
}

/// One axis of a sweep.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Axis {
    /// Its name (a column of `results.csv`).
    pub name: String,
    /// The key its values set; without one, each value is a labelled table.
    #[serde(default)]
    pub key: Option<String>,
    /// Its values: each a value of `key`, or, without a key, a table of a `label` and the
    /// keys it sets.
    pub values: Vec<toml::Value>,
}

/// The overrides of a case as its scenario gets them: its own, then the drawn
/// `corridor.first_length` when the sweep has `first_length`.
pub fn overrides_of(case: &Case, file: &SweepFile) -> Vec<Override> {
    let mut overrides = case.overrides.clone();
    if let Some([lo, hi]) = file.first_length {
        let seed = overrides
            .iter()
            .rev()
            .find(|o| o.key == "seed")
            .and_then(|o| o.value.as_integer())
            .unwrap_or(0) as u64;
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x6c5f_6f00);
        let l: f64 = rng.random_range(lo..=hi);
        overrides.push(Override {
            key: FIRST_LENGTH.into(),
            value: toml::Value::Float(l),
        });
    }
    overrides
}

/// The key `first_length` draws.
pub const FIRST_LENGTH: &str = "corridor.first_length";

/// The scenario of a case (with its drawn `l_o`).
pub fn scenario_of(case: &Case, file: &SweepFile) -> Result<Scenario, CaseScenarioError> {
    scenario::load(&Source::from_arg(&case.base), &overrides_of(case, file)).map_err(|source| {
        CaseScenarioError {
            case: case.id.clone(),
            source,
        }
    })
}

/// A sweep ready to run: its file, its cases in order, each case's scenario (built as the
/// run will build it) and the columns of its `results.csv`.
#[derive(Debug)]
pub struct Plan {
    /// The sweep file as read.
    pub file: SweepFile,
    /// Its cases, in the order of [`cases`].
    pub cases: Vec<Case>,
    /// The scenario of each case, in the same order.
    pub scenarios: Vec<Scenario>,
    /// The columns of its `results.csv`.
    pub columns: Columns,
}

/// The size of a sweep from which building its cases shows its progress.
pub const SHOWN_PLAN: u64 = 1000;

/// Reads the sweep file at `path` and builds every case's scenario; the first error names
/// the file, the case and the field. A sweep of [`SHOWN_PLAN`] cases or more shows its
/// progress on stderr while its scenarios are built.
pub fn plan(path: &Path) -> Result<Plan, PlanError> {
    let file = read(path)?;
    let shown = path.display().to_string();
    let cases = cases(&file, &shown)?;
    let n = cases.len() as u64;
    let progress = crate::progress::Progress::new("case", n, n < SHOWN_PLAN);
    let scenarios = cases
        .iter()
        .enumerate()
        .map(|(k, c)| {
            progress.set(k as u64 + 1, format_args!("building {}", c.id));
            scenario_of(c, &file).map_err(|source| PlanError::Scenario {
                path: shown.clone(),
                source: Box::new(source),
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    progress.finish("built");
    let columns = Columns::new(&file, &cases, &scenarios, &shown)?;
    Ok(Plan {
        file,
        cases,
        scenarios,
        columns,
    })
}

/// Whether `text` is a sweep file rather than a scenario: its top level has an `[[axis]]`
/// array or a `base` key. No scenario file has either (a scenario refuses unknown keys), so
/// the rule cannot misread one.
pub fn is_sweep(text: &str) -> bool {
    text.parse::<toml::Table>().is_ok_and(|t| {
        t.contains_key("base") || matches!(t.get("axis"), Some(toml::Value::Array(_)))
    })
}

/// One finished case.
#[derive(Debug, Clone)]
pub struct Row {
    /// The case that was run.
    pub case: Case,
    /// How the case's run ended (`reached`, `deadlock`, ...).
    pub outcome: String,
    /// The step of the final state (steps to reach, for `reached`).
    pub steps: u64,
    /// Smallest Fiedler value.
    pub min_fiedler: f64,
    /// Collisions counted over every recorded state, as in `summary.json`.
    pub collisions: u64,
    /// Solve time p50 (µs).
    pub solve_p50_us: f64,
    /// Solve time p99 (µs).
    pub solve_p99_us: f64,
    /// Mean input magnitude per agent id (Table 3.1).
    pub mean_inputs: Vec<f64>,
    /// The class of a failed run (`None` for one that reached).
    pub failure: Option<crate::simulation::failure::Failure>,
}

/// Runs case `k` (from 0) of `plan` in-process. With `keep`, the run is written into that
/// folder by the run-folder writer, as `tether-world run` writes one; the results are the
/// same.
pub fn run_case(plan: &Plan, k: usize, keep: Option<&Path>) -> Result<Row, RunCaseError> {
    let (case, scenario) = match (plan.cases.get(k), plan.scenarios.get(k)) {
        (Some(c), Some(s)) => (c, s),
        _ => {
            return Err(RunCaseError::NoCase {
                k,
                cases: plan.cases.len(),
            })
        }
    };
    let mode = if case.needs_processes() {
        Mode::Processes
    } else {
        Mode::Inprocess
    };
    let run = RunPlan {
        update: case.update,
        mode,
        controller: case.controller,
        pace: case.pace,
        slow: case.slow.clone(),
        ..RunPlan::default()
    };
    let id = || case.id.clone();
    let folder = |source| RunCaseError::RunFolder { case: id(), source };
    run.validate(scenario.agents())
        .map_err(|source| RunCaseError::Plan { case: id(), source })?;
    let mut flock = case_flock(&scenario.briefing(&run, None), mode, id)?;
    let flock = flock.as_mut();
    let mut world = World::new(scenario, case.update);
    let s: Summary = match keep {
        None => {
            let mut sink = SummaryBuilder::new(scenario, case.update, mode);
            let end = world.run(flock, &mut sink, &|| false);
            sink.finish(&end, !scenario.obstacles.is_empty())
        }
        Some(dir) => {
            // A folder left by an interrupted sweep holds no row yet: it is rerun.
            record::prepare(dir, true).map_err(folder)?;
            let mut record = RunFolder::create(dir, scenario, case.update, mode).map_err(folder)?;
            if let Some(pace) = run.pace {
                record = record.with_pacing(pace).map_err(folder)?;
            }
            record
                .write_world(&WorldFile::new(scenario, run.clone()))
                .map_err(folder)?;
            let end = world.run(flock, &mut record, &|| false);
            let finished = record.finish(scenario, &end).map_err(folder)?;
            crate::run::draw(dir, scenario, &finished).map_err(|source| RunCaseError::Draw {
                case: id(),
                source: Box::new(source),
            })?;
            finished.summary
        }
    };
    Ok(Row {
        case: case.clone(),
        outcome: s.outcome.as_str().to_string(),
        steps: s.steps,
        min_fiedler: s.min_fiedler,
        collisions: s.collisions,
        solve_p50_us: s.solve_us.p50,
        solve_p99_us: s.solve_us.p99,
        mean_inputs: (1..=scenario.agents())
            .map(|i| s.mean_input.get(&i.to_string()).copied().unwrap_or(0.0))
            .collect(),
        failure: s.failure.clone(),
    })
}

/// The flock of a case's `briefing`: in-process, or, for a paced or slowed case, as
/// processes under a fresh run name.
fn case_flock(
    briefing: &tether_common::Briefing,
    mode: Mode,
    id: impl Fn() -> String,
) -> Result<Box<dyn Flock>, RunCaseError> {
    Ok(match mode {
        Mode::Inprocess => Box::new(
            InProcess::new(briefing)
                .map_err(|source| RunCaseError::Build { case: id(), source })?,
        ),
        Mode::Processes => {
            let launch = Launch::new(tether_common::run_name::fresh());
            Box::new(
                Processes::start(briefing, &launch).map_err(|source| RunCaseError::Start {
                    case: id(),
                    source: Box::new(source),
                })?,
            )
        }
    })
}

/// Reads a sweep file.
pub fn read(path: &Path) -> Result<SweepFile, ReadSweepError> {
    let text = crate::input::read_text(path)?;
    toml::from_str(&text).map_err(|source| ReadSweepError::Toml {
        path: path.to_path_buf(),
        source,
    })
}

/// What a sweep did.
#[derive(Debug, Clone, Copy)]
pub struct Done {
    /// Cases in the sweep.
    pub cases: usize,
    /// Cases already in `results.csv`, skipped.
    pub skipped: usize,
    /// Cases run now.
    pub ran: usize,
}

/// The ids of the cases already in `results` (a `results.csv` of this sweep, whose header
/// must be `plan`'s), or, when there is none yet, none: the file is made with its header.
fn cases_done(plan: &Plan, results: &Path) -> Result<BTreeSet<String>, SweepError> {
    let header = plan.columns.header();
    let mut done = BTreeSet::new();
    crate::output::check_file("--out", results)?;
    if !results.exists() {
        crate::output::write_file("--out", results, format!("{header}\n").as_bytes())?;
        return Ok(done);
    }
    let text = std::fs::read_to_string(results).map_err(SweepError::io(results))?;
    let mut lines = text.lines();
    if lines.next() != Some(header.as_str()) {
        return Err(SweepError::OtherSweep {
            path: results.to_path_buf(),
        });
    }
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(false)
        .from_reader(text.as_bytes());
    for rec in rdr.records().skip(1).flatten() {
        if rec.len() == plan.columns.count() {
            done.insert(rec[0].to_string());
        }
    }
    Ok(done)
}

/// Runs every case of `sweep` not yet in `out/results.csv`, in parallel. With `keep_runs`,
/// each case's run folder is kept as `out/runs/<case number>/` and its `run` column points
/// at it.
pub fn sweep(
    sweep_path: &Path,
    out: &Path,
    progress: bool,
    keep_runs: bool,
) -> Result<Done, SweepError> {
    // Every case must load before anything runs: a bad value is an error up front.
    let plan = plan(sweep_path)?;
    let all = &plan.cases;
    std::fs::create_dir_all(out).map_err(SweepError::io(out))?;
    let results = out.join("results.csv");
    let done = cases_done(&plan, &results)?;
    // read whole before it is written: the sweep may be resumed from its own copy
    let text = std::fs::read(sweep_path).map_err(SweepError::io(sweep_path))?;
    crate::output::write_file("--out", &out.join("sweep.toml"), &text)?;
    let todo: Vec<&Case> = all.iter().filter(|c| !done.contains(&c.id)).collect();
    let keep = |case: &Case| keep_runs.then(|| out.join(plan.columns.run_of(case)));
    let bar = crate::progress::Progress::new("case", todo.len() as u64, !progress);
    let writer = Mutex::new(
        std::fs::OpenOptions::new()
            .append(true)
            .open(&results)
            .map_err(SweepError::io(&results))?,
    );
    let failure: Mutex<Option<SweepError>> = Mutex::new(None);
    // in-process cases on every core; then those of agent processes, one at a time (their
    // clock is the point: they must not share the cores with other cases)
    let (procs, inproc): (Vec<&Case>, Vec<&Case>) = todo.iter().partition(|c| c.needs_processes());
    let one = |case: &&Case| {
        let last = match run_case(&plan, case.number - 1, keep(case).as_deref()) {
            Ok(row) => {
                let line = plan.columns.line(&row, keep_runs);
                let mut w = writer.lock().expect("the results file lock");
                if let Err(e) = writeln!(w, "{line}").and_then(|_| w.flush()) {
                    failure
                        .lock()
                        .expect("lock")
                        .get_or_insert(SweepError::io(&results)(e));
                }
                format!("{} ({})", row.outcome, case.id)
            }
            Err(e) => {
                failure.lock().expect("lock").get_or_insert(e.into());
                format!("failed ({})", case.id)
            }
        };
        bar.inc(format_args!("last {last}"));
    };
    inproc.par_iter().for_each(one);
    procs.iter().for_each(one);
    let failure = failure.into_inner().expect("lock");
    bar.finish(if failure.is_some() { "failed" } else { "done" });
    if let Some(e) = failure {
        return Err(e);
    }
    Ok(Done {
        cases: all.len(),
        skipped: all.len() - todo.len(),
        ran: todo.len(),
    })
}
