//! The cases of a sweep: the Cartesian product of its axes, each a base, a controller, an
//! update order and its overrides in the order they apply.

use super::{results, SweepFile};
use crate::scenario::{self, Override};
use std::collections::BTreeSet;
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
    /// Every key it sets (`scenario`, `controller` and `update` included), in the order set.
    pub keys: Vec<String>,
}

pub(super) fn label_of(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// The cases of `file` (`path` names it in errors), in a fixed order.
pub fn cases(file: &SweepFile, path: &str) -> Result<Vec<Case>, String> {
    let mut all = vec![Case {
        number: 0,
        id: String::new(),
        labels: Vec::new(),
        base: file.base.clone(),
        overrides: Vec::new(),
        controller: ControllerKind::Mpc,
        update: UpdateMode::Simultaneous,
        keys: Vec::new(),
    }];
    for s in &file.set {
        let o = scenario::parse_override(s).map_err(|e| format!("{path}: set: {e}"))?;
        all[0].keys.push(o.key.clone());
        all[0].overrides.push(o);
    }
    let mut names = BTreeSet::new();
    for (a, axis) in file.axis.iter().enumerate() {
        if axis.values.is_empty() {
            return Err(format!("{path}: axis[{a}] ({}) has no values", axis.name));
        }
        if !names.insert(axis.name.clone()) || results::reserved(&axis.name) {
            return Err(format!(
                "{path}: axis[{a}]: name {:?} is taken (another axis or a column of results.csv)",
                axis.name
            ));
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
                                        let o = scenario::parse_override(s)
                                            .map_err(|e| format!("{field}: {e}"))?;
                                        c.keys.push(o.key.clone());
                                        c.overrides.push(o);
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
    for (k, c) in all.iter_mut().enumerate() {
        c.number = k + 1;
    }
    Ok(all)
}

/// Applies `key = v` to a case.
fn apply(c: &mut Case, key: &str, v: &toml::Value) -> Result<(), String> {
    c.keys.push(key.to_string());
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
