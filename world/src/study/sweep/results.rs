//! The columns of a sweep's `results.csv`: the case, its axis labels, what the run measured,
//! η and 2η, the effective value of every key some case sets, one mean input per agent and
//! the kept run folder. The README's "results.csv" table documents each column.

use super::cases::label_of;
use super::error::ColumnsError;
use super::{overrides_of, Case, Row, SweepFile, FIRST_LENGTH};
use crate::scenario::{presets, Override, Scenario, Source};
use std::collections::BTreeMap;
use std::path::PathBuf;

/// The measured columns, between the axes and the key columns: the run's figures, then the
/// class of a failed run (`summary.failure`: where, which link, which limit, what held the
/// stranded agent), empty for a run that reached.
const MEASURED: [&str; 10] = [
    "outcome",
    "steps",
    "min_fiedler",
    "collisions",
    "solve_p50_us",
    "solve_p99_us",
    "fail_where",
    "fail_link",
    "fail_limit",
    "fail_held",
];

/// The prefix of the per-agent mean input columns (`mean_input_1`, ...).
const INPUT: &str = "mean_input_";

/// Whether `name` is a column of its own, which no axis may take.
pub(super) fn reserved(name: &str) -> bool {
    ["case", "half_width", "path_width", "run"].contains(&name)
        || MEASURED.contains(&name)
        || name.starts_with(INPUT)
}

/// The columns of one sweep's `results.csv`, with the per-case cells known before any run.
#[derive(Debug, Clone)]
pub struct Columns {
    axes: Vec<String>,
    keys: Vec<String>,
    inputs: usize,
    digits: usize,
    half_widths: Vec<Option<f64>>,
    cells: Vec<Vec<String>>,
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// The value at the dotted `key` inside `v`.
fn lookup(v: &toml::Value, key: &str) -> Option<toml::Value> {
    key.split('.').try_fold(v, |v, part| v.get(part)).cloned()
}

/// The text of a case's base scenario as a table (empty if it cannot be read: the scenario
/// load has refused it already).
fn base_table(base: &str) -> toml::Value {
    let text = match Source::from_arg(base) {
        Source::Preset(name) => presets()
            .iter()
            .find(|p| p.0 == name)
            .map(|p| p.1.to_string()),
        Source::File(path) => std::fs::read_to_string(path).ok(),
    };
    toml::Value::Table(text.and_then(|t| t.parse().ok()).unwrap_or_default())
}

/// The value `key` has in a case: the last override that sets it (or the table holding it),
/// else its base file's value; `None` when it is left at its default.
fn effective(
    case: &Case,
    overrides: &[Override],
    base: &toml::Value,
    key: &str,
) -> Option<toml::Value> {
    let named = |v: Result<toml::Value, toml::ser::Error>| v.ok();
    match key {
        "scenario" => return Some(toml::Value::String(case.base.clone())),
        "controller" => return named(toml::Value::try_from(case.controller)),
        "update" => return named(toml::Value::try_from(case.update)),
        "pace_ms" => return case.pace.map(|p| toml::Value::Integer(p.ms as i64)),
        "late" => {
            return case
                .pace
                .map(|p| toml::Value::String(p.late.as_str().into()))
        }
        "slow" => {
            let all: Vec<String> = case
                .slow
                .iter()
                .map(|s| format!("{}:{}", s.agent, s.factor))
                .collect();
            return Some(toml::Value::String(if all.is_empty() {
                "none".into()
            } else {
                all.join(" ")
            }));
        }
        _ => {}
    }
    for o in overrides.iter().rev() {
        if o.key == key {
            return Some(o.value.clone());
        }
        if let Some(rest) = key.strip_prefix(&format!("{}.", o.key)) {
            return lookup(&o.value, rest);
        }
    }
    lookup(base, key)
}

impl Columns {
    /// The columns of the sweep `file` (named `path` in errors) over its `cases` and their
    /// `scenarios`. An axis named after a key that each of its values sets (`seed`,
    /// `controller`) shares that key's column, which holds the axis's labels; any other axis
    /// named like a key column is refused.
    pub fn new(
        file: &SweepFile,
        cases: &[Case],
        scenarios: &[Scenario],
        path: &str,
    ) -> Result<Self, ColumnsError> {
        let mut keys: Vec<String> = Vec::new();
        let drawn = file.first_length.map(|_| FIRST_LENGTH.to_string());
        for k in cases.iter().flat_map(|c| &c.keys).chain(&drawn) {
            if !keys.contains(k) {
                keys.push(k.clone());
            }
        }
        for (a, axis) in file.axis.iter().enumerate() {
            let sets_it =
                |v: &toml::Value| v.as_table().is_some_and(|t| t.contains_key(&axis.name));
            let shares = match &axis.key {
                Some(key) => *key == axis.name,
                None => axis.values.iter().all(sets_it),
            };
            if shares {
                keys.retain(|k| *k != axis.name);
            } else if keys.contains(&axis.name) {
                return Err(ColumnsError::NameTaken {
                    path: path.to_string(),
                    axis: a,
                    name: axis.name.clone(),
                });
            }
        }
        let mut bases = BTreeMap::new();
        let mut cells = Vec::with_capacity(cases.len());
        let mut half_widths = Vec::with_capacity(cases.len());
        for case in cases {
            let base = bases
                .entry(case.base.clone())
                .or_insert_with(|| base_table(&case.base));
            let overrides = overrides_of(case, file);
            let value = |key: &str| effective(case, &overrides, base, key);
            half_widths.push(value("corridor.half_width").and_then(|v| match v {
                toml::Value::Float(f) => Some(f),
                toml::Value::Integer(i) => Some(i as f64),
                _ => None,
            }));
            cells.push(
                keys.iter()
                    .map(|k| {
                        value(k)
                            .map(|v| csv_field(&label_of(&v)))
                            .unwrap_or_default()
                    })
                    .collect(),
            );
        }
        Ok(Self {
            axes: file.axis.iter().map(|a| a.name.clone()).collect(),
            keys,
            inputs: scenarios.iter().map(Scenario::agents).max().unwrap_or(0),
            digits: cases.len().to_string().len().max(3),
            half_widths,
            cells,
        })
    }

    /// The names of every column, in order.
    fn names(&self) -> Vec<String> {
        let mut names = vec!["case".to_string()];
        names.extend(self.axes.iter().cloned());
        names.extend(MEASURED.iter().map(|m| m.to_string()));
        names.extend(["half_width".to_string(), "path_width".to_string()]);
        names.extend(self.keys.iter().cloned());
        names.extend((1..=self.inputs).map(|i| format!("{INPUT}{i}")));
        names.push("run".into());
        names
    }

    /// The header line of `results.csv`.
    pub fn header(&self) -> String {
        let names: Vec<String> = self.names().iter().map(|n| csv_field(n)).collect();
        names.join(",")
    }

    /// How many columns a complete row has.
    pub fn count(&self) -> usize {
        self.names().len()
    }

    /// The kept run folder of `case`, relative to the sweep's folder: `runs/<case number>`,
    /// zero-padded to at least three digits so that the folders sort in case order.
    pub fn run_of(&self, case: &Case) -> PathBuf {
        PathBuf::from("runs").join(format!("{:0w$}", case.number, w = self.digits))
    }

    /// The row of one finished case; `kept` fills its `run` column.
    pub fn line(&self, r: &Row, kept: bool) -> String {
        let k = r.case.number - 1;
        let mut cells = vec![csv_field(&r.case.id)];
        cells.extend(r.case.labels.iter().map(|l| csv_field(l)));
        cells.extend([
            r.outcome.clone(),
            r.steps.to_string(),
            format!("{:.6}", r.min_fiedler),
            r.collisions.to_string(),
            format!("{:.1}", r.solve_p50_us),
            format!("{:.1}", r.solve_p99_us),
        ]);
        let f = r.failure.as_ref();
        cells.extend(
            [
                f.and_then(|f| f.place).map(|p| p.as_str()),
                f.and_then(|f| f.link).map(|l| l.as_str()),
                f.and_then(|f| f.limit).map(|l| l.as_str()),
                f.and_then(|f| f.held).map(|h| h.as_str()),
            ]
            .map(|c| c.unwrap_or_default().to_string()),
        );
        match self.half_widths[k] {
            Some(eta) => cells.extend([eta.to_string(), (2.0 * eta).to_string()]),
            None => cells.extend([String::new(), String::new()]),
        }
        cells.extend(self.cells[k].iter().cloned());
        cells.extend((0..self.inputs).map(|i| {
            r.mean_inputs
                .get(i)
                .map(|m| format!("{m:.6}"))
                .unwrap_or_default()
        }));
        cells.push(if kept {
            self.run_of(&r.case).display().to_string()
        } else {
            String::new()
        });
        cells.join(",")
    }
}
