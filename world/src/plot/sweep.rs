//! `tether-world plot-sweep DIR`: the thesis's comparison figures from a sweep's
//! `results.csv` (its axes must include `angle`, `width`, `speed` and `controller`):
//!
//! - `reached.svg` (Fig. 3.15): the share of cases that reached the target, the complement of
//!   the thesis's "deadlock" share (which counts every failed run), against the path width,
//!   one panel per angle, one line per controller and leader speed;
//! - `steps.svg` (Fig. 3.16): the mean steps to reach the target over the cases that did;
//! - `table31.md` (Table 3.1): the followers' mean input magnitudes per condition, averaged
//!   over the reached MPC cases.

use super::{panels, Line, Panel};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

struct Case {
    axes: BTreeMap<String, String>,
    outcome: String,
    steps: f64,
    means: Vec<f64>,
}

fn num(s: &str) -> f64 {
    s.parse().unwrap_or(f64::NAN)
}

fn read(dir: &Path) -> Result<Vec<Case>, String> {
    let path = dir.join("results.csv");
    let mut rdr = csv::Reader::from_path(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let headers = rdr
        .headers()
        .map_err(|e| format!("{}: {e}", path.display()))?
        .clone();
    let col = |name: &str| {
        headers
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| format!("{}: no column {name:?}", path.display()))
    };
    let (outcome, steps, means) = (col("outcome")?, col("steps")?, col("mean_inputs")?);
    let axis_cols: Vec<(usize, String)> = headers
        .iter()
        .enumerate()
        .skip(1)
        .take_while(|(_, h)| *h != "outcome")
        .map(|(i, h)| (i, h.to_string()))
        .collect();
    for needed in ["angle", "width", "speed", "controller"] {
        if !axis_cols.iter().any(|(_, h)| h == needed) {
            return Err(format!("{}: the sweep has no {needed:?} axis (plot-sweep needs angle, width, speed and controller)", path.display()));
        }
    }
    let mut out = Vec::new();
    for rec in rdr.records() {
        let rec = rec.map_err(|e| format!("{}: {e}", path.display()))?;
        out.push(Case {
            axes: axis_cols
                .iter()
                .map(|(i, h)| (h.clone(), rec[*i].to_string()))
                .collect(),
            outcome: rec[outcome].to_string(),
            steps: num(&rec[steps]),
            means: rec[means].split(';').map(num).collect(),
        });
    }
    Ok(out)
}

/// `(angle, controller + speed) -> width -> cases`.
type Groups<'a> = BTreeMap<String, BTreeMap<String, BTreeMap<String, Vec<&'a Case>>>>;

fn groups(cases: &[Case]) -> Groups<'_> {
    let mut g: Groups = BTreeMap::new();
    for c in cases {
        let line = format!("{} u_N={}", c.axes["controller"], c.axes["speed"]);
        g.entry(c.axes["angle"].clone())
            .or_default()
            .entry(line)
            .or_default()
            .entry(c.axes["width"].clone())
            .or_default()
            .push(c);
    }
    g
}

fn by_angle(keys: impl Iterator<Item = String>) -> Vec<String> {
    let mut v: Vec<String> = keys.collect();
    v.sort_by(|a, b| num(a).total_cmp(&num(b)).then(a.cmp(b)));
    v
}

fn figure(g: &Groups, value: impl Fn(&[&Case]) -> f64) -> Vec<Panel> {
    by_angle(g.keys().cloned())
        .into_iter()
        .map(|angle| Panel {
            title: format!("φ = {angle}°"),
            lines: g[&angle]
                .iter()
                .map(|(label, widths)| {
                    let mut points: Vec<(f64, f64)> = widths
                        .iter()
                        .map(|(w, cs)| (2.0 * num(w), value(cs)))
                        .collect();
                    points.sort_by(|a, b| a.0.total_cmp(&b.0));
                    Line {
                        label: label.clone(),
                        points,
                    }
                })
                .collect(),
        })
        .collect()
}

/// Writes the figures and the table into `dir`; returns their paths.
pub fn plot_sweep(dir: &Path) -> Result<Vec<PathBuf>, String> {
    let cases = read(dir)?;
    let g = groups(&cases);
    let reached = |cs: &[&Case]| {
        cs.iter().filter(|c| c.outcome == "reached").count() as f64 / cs.len().max(1) as f64 * 100.0
    };
    let steps = |cs: &[&Case]| {
        let r: Vec<f64> = cs
            .iter()
            .filter(|c| c.outcome == "reached")
            .map(|c| c.steps)
            .collect();
        if r.is_empty() {
            f64::NAN
        } else {
            r.iter().sum::<f64>() / r.len() as f64
        }
    };
    let a = dir.join("reached.svg");
    panels(
        &a,
        "cases that reached the target (thesis Fig. 3.15 shows the complement, the deadlock share)",
        "path width 2η (m)",
        "reached (%)",
        Some((0.0, 100.0)),
        &figure(&g, reached),
    )
    .map_err(|e| e.to_string())?;
    let b = dir.join("steps.svg");
    panels(
        &b,
        "time steps to reach the target (thesis Fig. 3.16)",
        "path width 2η (m)",
        "steps (mean over reached cases)",
        None,
        &figure(&g, steps),
    )
    .map_err(|e| e.to_string())?;
    let c = dir.join("table31.md");
    std::fs::write(&c, table31(&cases)).map_err(|e| format!("{}: {e}", c.display()))?;
    Ok(vec![a, b, c])
}

/// Table 3.1: mean follower inputs per condition over the reached MPC cases.
fn table31(cases: &[Case]) -> String {
    let mut rows: BTreeMap<(String, String, String), Vec<&Case>> = BTreeMap::new();
    for c in cases
        .iter()
        .filter(|c| c.axes["controller"] == "mpc" && c.outcome == "reached")
    {
        rows.entry((
            c.axes["angle"].clone(),
            c.axes["width"].clone(),
            c.axes["speed"].clone(),
        ))
        .or_default()
        .push(c);
    }
    let mut keys: Vec<_> = rows.keys().cloned().collect();
    keys.sort_by(|a, b| {
        num(&a.0)
            .total_cmp(&num(&b.0))
            .then(num(&a.1).total_cmp(&num(&b.1)))
            .then(num(&a.2).total_cmp(&num(&b.2)))
    });
    let mut out = String::from("| φ | 2η | u_N | reached cases | agent 1 | agent 2 | agent 3 | agent 4 |\n|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    for k in keys {
        let cs = &rows[&k];
        let n = cs
            .iter()
            .map(|c| c.means.len())
            .min()
            .unwrap_or(0)
            .saturating_sub(1)
            .min(4);
        let mean = |i: usize| cs.iter().map(|c| c.means[i]).sum::<f64>() / cs.len() as f64;
        let cells: Vec<String> = (0..4)
            .map(|i| {
                if i < n {
                    format!("{:.4}", mean(i))
                } else {
                    "-".into()
                }
            })
            .collect();
        out += &format!(
            "| {} | {} | {} | {} | {} |\n",
            k.0,
            2.0 * num(&k.1),
            k.2,
            cs.len(),
            cells.join(" | ")
        );
    }
    out
}
