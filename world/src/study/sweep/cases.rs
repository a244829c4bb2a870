//! The cases of a sweep: the Cartesian product of its axes, each a base, a controller, an
//! update order and its overrides in the order they apply.

use super::error::{CaseError, ValueError};
use super::{results, Axis, SweepFile};
use crate::scenario::{self, Override};
use std::collections::BTreeSet;
use tether_common::plan::{Late, Pace, Slow};
use tether_common::{ControllerKind, UpdateMode};

/// One case of a sweep.
#[derive(Debug, Clone)]
pub struct Case {
    /// Its place in the sweep, from 1: the name of its kept run folder.
    pub number: usize,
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
    /// Its pace (`pace_ms`, `late`): such a case runs its agents as processes, one case at a
    /// time, after the in-process ones.
    pub pace: Option<Pace>,
    /// Its slowed agents (`slow = "ID:FACTOR"`, or a list of them): as processes too.
    pub slow: Vec<Slow>,
    /// Every key it sets (`scenario`, `controller` and `update` included), in the order set.
    pub keys: Vec<String>,
}

pub(super) fn label_of(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// The most cases a sweep may have (the product of its axes' lengths): 100,000, some 14
/// hours of the thesis's grid on 2 cores. `validate` and `sweep` refuse a bigger one before
/// making any case.
pub const MAX_CASES: usize = 100_000;

/// The cases of `file` (`path` names it in errors), in a fixed order.
pub fn cases(file: &SweepFile, path: &str) -> Result<Vec<Case>, CaseError> {
    // the size first, before any case is made
    let count = file
        .axis
        .iter()
        .try_fold(1usize, |n, a| n.checked_mul(a.values.len()))
        .filter(|&n| n <= MAX_CASES);
    if count.is_none() {
        return Err(CaseError::TooMany {
            path: path.to_string(),
        });
    }
    let mut all = vec![first(file, path)?];
    let mut names = BTreeSet::new();
    for (a, axis) in file.axis.iter().enumerate() {
        let (path, name) = (path.to_string(), axis.name.clone());
        if axis.values.is_empty() {
            return Err(CaseError::NoValues {
                path,
                axis: a,
                name,
            });
        }
        if !names.insert(axis.name.clone()) || results::reserved(&axis.name) {
            return Err(CaseError::NameTaken {
                path,
                axis: a,
                name,
            });
        }
        let mut next = Vec::with_capacity(all.len() * axis.values.len());
        for case in &all {
            for (k, v) in axis.values.iter().enumerate() {
                let c = with_value(case, axis, v).map_err(|source| CaseError::Value {
                    path: path.clone(),
                    axis: a,
                    name: name.clone(),
                    index: k,
                    source,
                })?;
                next.push(c);
            }
        }
        all = next;
    }
    for (k, c) in all.iter_mut().enumerate() {
        c.number = k + 1;
    }
    Ok(all)
}

/// The case every case starts from: the sweep's base with its `set` overrides.
fn first(file: &SweepFile, path: &str) -> Result<Case, CaseError> {
    let mut c = Case {
        number: 0,
        id: String::new(),
        labels: Vec::new(),
        base: file.base.clone(),
        overrides: Vec::new(),
        controller: ControllerKind::Mpc,
        update: UpdateMode::Simultaneous,
        pace: None,
        slow: Vec::new(),
        keys: Vec::new(),
    };
    for s in &file.set {
        let o = scenario::parse_override(s).map_err(|source| CaseError::Set {
            path: path.to_string(),
            source,
        })?;
        c.keys.push(o.key.clone());
        c.overrides.push(o);
    }
    Ok(c)
}

/// `case` with the value `v` of `axis` applied, labelled and named after it.
fn with_value(case: &Case, axis: &Axis, v: &toml::Value) -> Result<Case, ValueError> {
    let mut c = case.clone();
    let label = match (&axis.key, v) {
        (Some(key), v) => {
            apply(&mut c, key, v)?;
            label_of(v)
        }
        (None, toml::Value::Table(t)) => apply_table(&mut c, t)?,
        (None, _) => return Err(ValueError::NotATable),
    };
    c.id = if c.id.is_empty() {
        format!("{}={label}", axis.name)
    } else {
        format!("{};{}={label}", c.id, axis.name)
    };
    c.labels.push(label);
    Ok(c)
}

/// Applies a labelled table value (its `set` overrides and its keys) to a case; returns
/// its label.
fn apply_table(c: &mut Case, t: &toml::Table) -> Result<String, ValueError> {
    let label = t.get("label").map(label_of).ok_or(ValueError::NoLabel)?;
    for (key, v) in t.iter().filter(|(k, _)| k.as_str() != "label") {
        match (key.as_str(), v) {
            ("set", toml::Value::Array(sets)) => {
                for s in sets {
                    let s = s.as_str().ok_or(ValueError::SetNotStrings)?;
                    let o = scenario::parse_override(s).map_err(ValueError::Override)?;
                    c.keys.push(o.key.clone());
                    c.overrides.push(o);
                }
            }
            (key, v) => apply(c, key, v)?,
        }
    }
    Ok(label)
}

/// The slowdowns of `slow = "ID:FACTOR"` (or a list of them; `"none"` or `[]`: none).
fn slowdowns(v: &toml::Value) -> Result<Vec<Slow>, ValueError> {
    let bad = || ValueError::Slow { value: v.clone() };
    let one = |s: &toml::Value| -> Result<Option<Slow>, ValueError> {
        let s = s.as_str().ok_or_else(bad)?;
        if s == "none" {
            return Ok(None);
        }
        let (agent, factor) = s.split_once(':').ok_or_else(bad)?;
        Ok(Some(Slow {
            agent: agent.parse().map_err(|_| bad())?,
            factor: factor.parse().map_err(|_| bad())?,
        }))
    };
    match v {
        toml::Value::Array(all) => all.iter().filter_map(|s| one(s).transpose()).collect(),
        s => Ok(one(s)?.into_iter().collect()),
    }
}

impl Case {
    /// Whether the case runs its agents as processes (it is paced or slows an agent).
    pub fn needs_processes(&self) -> bool {
        self.pace.is_some() || !self.slow.is_empty()
    }
}

/// Applies `key = v` to a case.
fn apply(c: &mut Case, key: &str, v: &toml::Value) -> Result<(), ValueError> {
    c.keys.push(key.to_string());
    match key {
        "scenario" => c.base = v.as_str().ok_or(ValueError::Scenario)?.to_string(),
        "controller" => {
            c.controller = v
                .clone()
                .try_into()
                .map_err(|_| ValueError::Controller { value: v.clone() })?
        }
        "update" => {
            c.update = v
                .clone()
                .try_into()
                .map_err(|_| ValueError::Update { value: v.clone() })?
        }
        "pace_ms" => {
            let ms = v
                .as_integer()
                .and_then(|ms| u64::try_from(ms).ok())
                .ok_or(ValueError::Pace { value: v.clone() })?;
            let late = c.pace.map_or(Late::Hold, |p| p.late);
            c.pace = Some(Pace { ms, late });
        }
        "late" => {
            let late: Late = v
                .clone()
                .try_into()
                .map_err(|_| ValueError::Late { value: v.clone() })?;
            // (a late before its pace waits for it: the default pace is none)
            c.pace = Some(Pace {
                ms: c.pace.map_or(0, |p| p.ms),
                late,
            });
        }
        "slow" => c.slow = slowdowns(v)?,
        key => c.overrides.push(Override {
            key: key.to_string(),
            value: v.clone(),
        }),
    }
    Ok(())
}
