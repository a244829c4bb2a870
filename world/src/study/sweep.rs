//! `tether-world sweep SWEEP.toml --out DIR`: the Cartesian product of scenario overrides,
//! run in-process in parallel on all cores, resumable, one row per case in `results.csv`.
//!
//! A sweep file:
//!
//! ```toml
//! name = "thesis"
//! base = "fig3-13"                  # a preset or a scenario file (default "default")
//! set = ['formation.kind="random"'] # overrides of every case
//! first_length = [1.0, 5.0]         # optional: l_o drawn per case from its seed
//!
//! [[axis]]                          # one axis: a key and its values ...
//! name = "speed"
//! key = "params.leader_speed"
//! values = [0.025, 0.05, 0.1]
//!
//! [[axis]]                          # ... or labelled override sets
//! name = "angle"
//! values = [{ label = "0", scenario = "fig3-12" }, { label = "90", set = ["corridor.turns=[...]"] }]
//! ```
//!
//! Keys with a meaning of their own: `scenario` (the base of the case), `controller` (`mpc` or
//! `gradient`), `seed` (the scenario's seed: random formations and l_o), `update`.

use crate::flock::InProcess;
use crate::record::summary::SummaryBuilder;
use crate::scenario::{self, Override, Scenario, Source};
use crate::simulation::World;
use rayon::prelude::*;
use serde::Deserialize;
use std::collections::BTreeSet;
use std::io::Write;
use std::path::Path;
use std::sync::Mutex;
use tether_common::{ControllerKind, Mode, RunPlan, UpdateMode};

/// A sweep file as written (TOML; the module docs show the format).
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

/// One case of a sweep.
#[derive(Debug, Clone)]
pub struct Case {
    /// `axis=label` joined by `;`: its key in `results.csv`.
    pub id: String,
    /// The label of each axis, in axis order.
    pub labels: Vec<String>,
    /// The scenario it starts from: a preset name or a scenario file.
    pub base: String,
    /// Its `--set` overrides: the sweep's `set`, then those of each axis, in axis order.
    pub overrides: Vec<Override>,
    /// The controller it runs: `mpc` unless an axis sets `controller`.
    pub controller: ControllerKind,
    /// Its update order: `simultaneous` unless an axis sets `update`.
    pub update: UpdateMode,
}

fn label_of(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// The cases of `file` (`path` names it in errors), in a fixed order.
pub fn cases(file: &SweepFile, path: &str) -> Result<Vec<Case>, String> {
    let mut all = vec![Case {
        id: String::new(),
        labels: Vec::new(),
        base: file.base.clone(),
        overrides: Vec::new(),
        controller: ControllerKind::Mpc,
        update: UpdateMode::Simultaneous,
    }];
    for s in &file.set {
        let o = scenario::parse_override(s).map_err(|e| format!("{path}: set: {e}"))?;
        all[0].overrides.push(o);
    }
    let mut names = BTreeSet::new();
    for (a, axis) in file.axis.iter().enumerate() {
        if axis.values.is_empty() {
            return Err(format!("{path}: axis[{a}] ({}) has no values", axis.name));
        }
        if !names.insert(axis.name.clone())
            || ["case", "outcome", "steps"].contains(&axis.name.as_str())
        {
            return Err(format!("{path}: axis[{a}]: name {:?} is taken", axis.name));
        }
        let mut next = Vec::with_capacity(all.len() * axis.values.len());
        for case in &all {
            for (k, v) in axis.values.iter().enumerate() {
                let field = format!("{path}: axis[{a}] ({}) values[{k}]", axis.name);
                let mut c = case.clone();
                let label = match (&axis.key, v) {
                    (Some(key), v) => {
                        apply(&mut c, key, v).map_err(|e| format!("{field}: {e}"))?;
                        label_of(v)
                    }
                    (None, toml::Value::Table(t)) => {
                        let label = t
                            .get("label")
                            .map(label_of)
                            .ok_or_else(|| format!("{field}: a table value needs a label"))?;
                        for (key, v) in t.iter().filter(|(k, _)| k.as_str() != "label") {
                            match (key.as_str(), v) {
                                ("set", toml::Value::Array(sets)) => {
                                    for s in sets {
                                        let s = s.as_str().ok_or_else(|| {
                                            format!("{field}: set must hold strings")
                                        })?;
                                        c.overrides.push(
                                            scenario::parse_override(s)
                                                .map_err(|e| format!("{field}: {e}"))?,
                                        );
                                    }
                                }
                                (key, v) => {
                                    apply(&mut c, key, v).map_err(|e| format!("{field}: {e}"))?
                                }
                            }
                        }
                        label
                    }
                    (None, _) => {
                        return Err(format!(
                            "{field}: an axis without a key takes tables with a label"
                        ))
                    }
                };
                c.id = if c.id.is_empty() {
                    format!("{}={label}", axis.name)
                } else {
                    format!("{};{}={label}", c.id, axis.name)
                };
                c.labels.push(label);
                next.push(c);
            }
        }
        all = next;
    }
    Ok(all)
}

/// Applies `key = v` to a case.
fn apply(c: &mut Case, key: &str, v: &toml::Value) -> Result<(), String> {
    match key {
        "scenario" => {
            c.base = v
                .as_str()
                .ok_or("scenario must be a preset name or a path")?
                .to_string()
        }
        "controller" => {
            c.controller = v
                .clone()
                .try_into()
                .map_err(|_| format!("controller {v}: mpc or gradient"))?
        }
        "update" => {
            c.update = v
                .clone()
                .try_into()
                .map_err(|_| format!("update {v}: simultaneous or sequential"))?
        }
        key => c.overrides.push(Override {
            key: key.to_string(),
            value: v.clone(),
        }),
    }
    Ok(())
}

/// The scenario of a case (with its drawn `l_o`).
pub fn scenario_of(case: &Case, file: &SweepFile) -> Result<Scenario, String> {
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
            key: "corridor.first_length".into(),
            value: toml::Value::Float(l),
        });
    }
    scenario::load(&Source::from_arg(&case.base), &overrides)
        .map_err(|e| format!("case {}: {e}", case.id))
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
}

/// Runs one case in-process.
pub fn run_case(case: &Case, file: &SweepFile) -> Result<Row, String> {
    let scenario = scenario_of(case, file)?;
    let plan = RunPlan {
        update: case.update,
        mode: Mode::Inprocess,
        controller: case.controller,
        ..RunPlan::default()
    };
    let mut flock = InProcess::new(&scenario.briefing(&plan, None))
        .map_err(|e| format!("case {}: {e}", case.id))?;
    let mut sink = SummaryBuilder::new(&scenario, case.update, Mode::Inprocess);
    let end = World::new(&scenario, case.update).run(&mut flock, &mut sink, &|| false);
    let s = sink.finish(&end, !scenario.obstacles.is_empty());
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
    })
}

/// The header of `results.csv` for these axes.
pub fn header(file: &SweepFile) -> String {
    let axes: Vec<&str> = file.axis.iter().map(|a| a.name.as_str()).collect();
    format!(
        "case,{},outcome,steps,min_fiedler,collisions,solve_p50_us,solve_p99_us,mean_inputs",
        axes.join(",")
    )
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn line(r: &Row) -> String {
    let labels: Vec<String> = r.case.labels.iter().map(|l| csv_field(l)).collect();
    let means: Vec<String> = r.mean_inputs.iter().map(|m| format!("{m:.6}")).collect();
    format!(
        "{},{},{},{},{:.6},{},{:.1},{:.1},{}",
        csv_field(&r.case.id),
        labels.join(","),
        r.outcome,
        r.steps,
        r.min_fiedler,
        r.collisions,
        r.solve_p50_us,
        r.solve_p99_us,
        means.join(";")
    )
}

/// Reads a sweep file.
pub fn read(path: &Path) -> Result<SweepFile, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    toml::from_str(&text).map_err(|e| format!("{}: {}", path.display(), e.message()))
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

/// Runs every case of `sweep` not yet in `out/results.csv`, in parallel.
pub fn sweep(sweep_path: &Path, out: &Path, progress: bool) -> Result<Done, String> {
    let file = read(sweep_path)?;
    let all = cases(&file, &sweep_path.display().to_string())?;
    // Every case must load before anything runs: a bad value is an error up front.
    for c in &all {
        scenario_of(c, &file).map_err(|e| format!("{}: {e}", sweep_path.display()))?;
    }
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let results = out.join("results.csv");
    let header = header(&file);
    let mut done = BTreeSet::new();
    if results.exists() {
        let text =
            std::fs::read_to_string(&results).map_err(|e| format!("{}: {e}", results.display()))?;
        let mut lines = text.lines();
        if lines.next() != Some(header.as_str()) {
            return Err(format!(
                "{}: made by another sweep (its header differs); use another --out",
                results.display()
            ));
        }
        let mut rdr = csv::ReaderBuilder::new()
            .has_headers(false)
            .from_reader(text.as_bytes());
        for rec in rdr.records().skip(1).flatten() {
            if rec.len() == header.split(',').count() {
                done.insert(rec[0].to_string());
            }
        }
    } else {
        std::fs::write(&results, format!("{header}\n"))
            .map_err(|e| format!("{}: {e}", results.display()))?;
    }
    std::fs::copy(sweep_path, out.join("sweep.toml"))
        .map_err(|e| format!("{}: {e}", out.join("sweep.toml").display()))?;
    let todo: Vec<&Case> = all.iter().filter(|c| !done.contains(&c.id)).collect();
    let bar = crate::progress::Progress::new("case", todo.len() as u64, !progress);
    let writer = Mutex::new(
        std::fs::OpenOptions::new()
            .append(true)
            .open(&results)
            .map_err(|e| format!("{}: {e}", results.display()))?,
    );
    let failure: Mutex<Option<String>> = Mutex::new(None);
    todo.par_iter().for_each(|case| {
        let last = match run_case(case, &file) {
            Ok(row) => {
                let mut w = writer.lock().expect("the results file lock");
                if let Err(e) = writeln!(w, "{}", line(&row)).and_then(|_| w.flush()) {
                    failure
                        .lock()
                        .expect("lock")
                        .get_or_insert(format!("{}: {e}", results.display()));
                }
                format!("{} ({})", row.outcome, case.id)
            }
            Err(e) => {
                failure.lock().expect("lock").get_or_insert(e);
                format!("failed ({})", case.id)
            }
        };
        bar.inc(format_args!("last {last}"));
    });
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
