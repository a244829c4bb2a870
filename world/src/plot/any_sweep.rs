//! `plot-sweep` on any sweep: the reached share and the mean steps (over reached cases)
//! against one axis, one curve per combination of the `--group` axes, every other axis
//! pooled. Numeric labels are placed at their value; an axis with any other label is placed
//! at 0, 1, 2, ... in the order its values first appear, and the x description says which is
//! which.

use super::sweep::{num, reached, steps, Case, PlotSweepError, Results, SweepAxes};
use super::{panels, Line, Panel};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The x axis: the one asked for, else the first axis outside `group` with more than one
/// value, else the first axis outside `group`.
fn x_axis(r: &Results, asked: Option<&String>, group: &[String]) -> Result<String, PlotSweepError> {
    if let Some(x) = asked {
        return Ok(x.clone());
    }
    let values = |a: &String| {
        let mut v: Vec<&str> = r.cases.iter().map(|c| c.axes[a].as_str()).collect();
        v.sort_unstable();
        v.dedup();
        v.len()
    };
    let free = || r.axes.iter().filter(|a| !group.contains(a));
    free()
        .find(|a| values(a) > 1)
        .or(free().next())
        .cloned()
        .ok_or_else(|| PlotSweepError::NoAxis {
            path: r.path.clone(),
        })
}

/// Refuses an axis the sweep does not have, listing the ones it has.
fn known(r: &Results, name: &str, flag: &'static str) -> Result<(), PlotSweepError> {
    if r.axes.iter().any(|a| a == name) {
        Ok(())
    } else {
        Err(PlotSweepError::NoSuchAxis {
            path: r.path.clone(),
            flag,
            name: name.to_string(),
            axes: r.axes.clone(),
        })
    }
}

/// Where each label of axis `x` goes on the x axis, and the axis's description.
fn positions(r: &Results, x: &str) -> (BTreeMap<String, f64>, String) {
    let mut labels: Vec<&str> = Vec::new();
    for c in &r.cases {
        if !labels.contains(&c.axes[x].as_str()) {
            labels.push(&c.axes[x]);
        }
    }
    if labels.iter().all(|l| num(l).is_finite()) {
        let at = labels.iter().map(|l| (l.to_string(), num(l))).collect();
        return (at, x.to_string());
    }
    let key: Vec<String> = labels
        .iter()
        .enumerate()
        .map(|(k, l)| format!("{k} = {l}"))
        .collect();
    let at = labels
        .iter()
        .enumerate()
        .map(|(k, l)| (l.to_string(), k as f64))
        .collect();
    (at, format!("{x} ({})", key.join(", ")))
}

/// The x axis and the `--group` axes of `choice`, each an axis of `r`, none both.
fn axes(r: &Results, choice: &SweepAxes) -> Result<(String, Vec<String>), PlotSweepError> {
    let group = choice.group.clone().unwrap_or_default();
    let x = x_axis(r, choice.x.as_ref(), &group)?;
    known(r, &x, "--x")?;
    for g in &group {
        known(r, g, "--group")?;
        if *g == x {
            return Err(PlotSweepError::GroupIsX {
                path: r.path.clone(),
                name: g.clone(),
            });
        }
    }
    Ok((x, group))
}

/// A curve's cases by its label (its `group` labels, or `all cases`), then by their label of
/// axis `x`.
type Curves<'a> = BTreeMap<String, BTreeMap<String, Vec<&'a Case>>>;

/// The cases of `r` as one curve per combination of the `group` axes' labels.
fn curves<'a>(r: &'a Results, x: &str, group: &[String]) -> Curves<'a> {
    let mut curves: Curves = BTreeMap::new();
    for c in &r.cases {
        let label: Vec<String> = group.iter().map(|g| format!("{g}={}", c.axes[g])).collect();
        let label = if label.is_empty() {
            "all cases".to_string()
        } else {
            label.join(", ")
        };
        curves
            .entry(label)
            .or_default()
            .entry(c.axes[x].clone())
            .or_default()
            .push(c);
    }
    curves
}

/// Writes `reached.svg` and `steps.svg` of `r` into `dir` as `choice` says.
pub(super) fn plot(
    dir: &Path,
    r: &Results,
    choice: &SweepAxes,
) -> Result<Vec<PathBuf>, PlotSweepError> {
    let (x, group) = axes(r, choice)?;
    let pooled: Vec<&str> = r
        .axes
        .iter()
        .filter(|a| **a != x && !group.contains(a))
        .map(String::as_str)
        .collect();
    let (at, x_desc) = positions(r, &x);
    let curves = curves(r, &x, &group);
    let title = if pooled.is_empty() {
        format!("against {x}")
    } else {
        format!("against {x}, pooled over {}", pooled.join(", "))
    };
    let figure = |value: &dyn Fn(&[&Case]) -> f64| {
        vec![Panel {
            title: title.clone(),
            lines: curves
                .iter()
                .map(|(label, xs)| {
                    let mut points: Vec<(f64, f64)> =
                        xs.iter().map(|(l, cs)| (at[l], value(cs))).collect();
                    points.sort_by(|a, b| a.0.total_cmp(&b.0));
                    Line {
                        label: label.clone(),
                        points,
                    }
                })
                .collect(),
        }]
    };
    let a = dir.join("reached.svg");
    panels(
        &a,
        "cases that reached the target",
        &x_desc,
        "reached (%)",
        Some((0.0, 100.0)),
        &figure(&reached),
    )?;
    let b = dir.join("steps.svg");
    panels(
        &b,
        "time steps to reach the target",
        &x_desc,
        "steps (mean over reached cases)",
        None,
        &figure(&steps),
    )?;
    Ok(vec![a, b])
}
