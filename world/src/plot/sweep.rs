//! `tether-world plot-sweep DIR`: figures from a sweep's `results.csv`. Any sweep plots
//! against one axis ([`any_sweep`](super::any_sweep)); a sweep with the axes `angle`,
//! `width`, `speed` and `controller` gets, by default, the thesis's comparison:
//!
//! - `reached.svg` (Fig. 3.15): the share of cases that reached the target, the complement of
//!   the thesis's "deadlock" share (which counts every failed run), against the path width
//!   2η (the `path_width` column), one panel per angle, one line per controller and speed;
//! - `steps.svg` (Fig. 3.16): the mean steps to reach the target over the cases that did;
//! - `table31.md` (Table 3.1): the followers' mean input magnitudes per condition, averaged
//!   over the reached MPC cases.
//!
//! Every sweep also gets `failures.svg` ([`failures`](super::failures)): its failed cases
//! per path width, stacked by failure class.

use super::{panels, Line, Panel, PlotError};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// The axes that make a sweep thesis-shaped.
const THESIS: [&str; 4] = ["angle", "width", "speed", "controller"];

/// Which axis `plot-sweep` draws against and which it draws one curve per value of.
#[derive(Debug, Clone, Default)]
pub struct SweepAxes {
    /// The x axis; `None`: the thesis figures for a thesis-shaped sweep, else the first axis
    /// with more than one value.
    pub x: Option<String>,
    /// The axes whose combinations get a curve each; `None`: the thesis figures for a
    /// thesis-shaped sweep, else one curve.
    pub group: Option<Vec<String>>,
}

/// Why a sweep's figures could not be made ([`plot_sweep`]).
#[derive(Debug, Error)]
pub enum PlotSweepError {
    /// `results.csv` cannot be read or parsed.
    #[error("{}: {source}", path.display())]
    Csv {
        /// The `results.csv`.
        path: PathBuf,
        /// Why.
        source: csv::Error,
    },
    /// `results.csv` lacks a column every sweep writes.
    #[error("{}: no column {name:?}", path.display())]
    NoColumn {
        /// The `results.csv`.
        path: PathBuf,
        /// The column.
        name: &'static str,
    },
    /// The sweep has no axis (outside `--group`) to plot against.
    #[error("{}: the sweep has no axis to plot against", path.display())]
    NoAxis {
        /// The `results.csv`.
        path: PathBuf,
    },
    /// `--x` or `--group` names an axis the sweep does not have.
    #[error(
        "{}: {flag} {name:?}: the sweep has no such axis (its axes: {})",
        path.display(),
        axes.join(", ")
    )]
    NoSuchAxis {
        /// The `results.csv`.
        path: PathBuf,
        /// `--x` or `--group`.
        flag: &'static str,
        /// The axis asked for.
        name: String,
        /// The sweep's axes.
        axes: Vec<String>,
    },
    /// An axis both in `--group` and the x axis.
    #[error("{}: --group {name:?} is also the x axis", path.display())]
    GroupIsX {
        /// The `results.csv`.
        path: PathBuf,
        /// The axis.
        name: String,
    },
    /// A figure could not be drawn or written.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// `table31.md` could not be written.
    #[error(transparent)]
    Write(#[from] crate::output::OutputError),
}

/// One row of `results.csv`.
pub(super) struct Case {
    /// The label of each axis.
    pub axes: BTreeMap<String, String>,
    pub outcome: String,
    pub steps: f64,
    /// The mean input of each agent the case has, by id.
    pub means: Vec<f64>,
    /// 2η, when the case has a corridor.
    pub path_width: Option<f64>,
    /// The failure class, one per [`super::failures::CLASSES`] column (empty for a run that
    /// reached, and in a results.csv of before the classes).
    pub failure: [String; 4],
}

/// A sweep's `results.csv`, read.
pub(super) struct Results {
    /// The file, for errors.
    pub path: PathBuf,
    /// Its axes, in the sweep's order.
    pub axes: Vec<String>,
    pub cases: Vec<Case>,
}

pub(super) fn num(s: &str) -> f64 {
    s.parse().unwrap_or(f64::NAN)
}

/// Reads `dir/results.csv`: the axes are the columns between `case` and `outcome`.
fn read(dir: &Path) -> Result<Results, PlotSweepError> {
    let path = dir.join("results.csv");
    let unreadable = |source| PlotSweepError::Csv {
        path: path.clone(),
        source,
    };
    let mut rdr = csv::Reader::from_path(&path).map_err(unreadable)?;
    let headers = rdr.headers().map_err(unreadable)?.clone();
    let col = |name: &str| headers.iter().position(|h| h == name);
    let need = |name: &'static str| {
        col(name).ok_or_else(|| PlotSweepError::NoColumn {
            path: path.clone(),
            name,
        })
    };
    let (outcome, steps) = (need("outcome")?, need("steps")?);
    let inputs: Vec<usize> = (1..)
        .map_while(|i| col(&format!("mean_input_{i}")))
        .collect();
    let (joined, width) = (col("mean_inputs"), col("path_width"));
    let classes = super::failures::CLASSES.map(|(name, _)| col(name));
    let axis_cols: Vec<(usize, String)> = headers
        .iter()
        .enumerate()
        .skip(1)
        .take_while(|(_, h)| *h != "outcome")
        .map(|(i, h)| (i, h.to_string()))
        .collect();
    let mut cases = Vec::new();
    for rec in rdr.records() {
        let rec = rec.map_err(unreadable)?;
        let means = match joined {
            // a results.csv of before the per-agent columns
            Some(j) => rec[j].split(';').map(num).collect(),
            None => inputs
                .iter()
                .map(|&i| &rec[i])
                .filter(|m| !m.is_empty())
                .map(num)
                .collect(),
        };
        cases.push(Case {
            axes: axis_cols
                .iter()
                .map(|(i, h)| (h.clone(), rec[*i].to_string()))
                .collect(),
            outcome: rec[outcome].to_string(),
            steps: num(&rec[steps]),
            means,
            path_width: width.map(|w| num(&rec[w])).filter(|w| w.is_finite()),
            failure: classes.map(|c| c.map(|c| rec[c].to_string()).unwrap_or_default()),
        });
    }
    Ok(Results {
        path,
        axes: axis_cols.into_iter().map(|(_, h)| h).collect(),
        cases,
    })
}

/// The share of `cs` that reached the target, in %.
pub(super) fn reached(cs: &[&Case]) -> f64 {
    cs.iter().filter(|c| c.outcome == "reached").count() as f64 / cs.len().max(1) as f64 * 100.0
}

/// The mean steps of the cases of `cs` that reached the target (NaN if none did).
pub(super) fn steps(cs: &[&Case]) -> f64 {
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
}

/// Writes the figures (and for the thesis's figures the table) into `dir`; returns their
/// paths. `choice` names the axes; an axis the sweep does not have is an error that lists
/// the ones it has.
pub fn plot_sweep(dir: &Path, choice: &SweepAxes) -> Result<Vec<PathBuf>, PlotSweepError> {
    let results = read(dir)?;
    let thesis = THESIS.iter().all(|a| results.axes.iter().any(|h| h == a));
    let mut written = if thesis && choice.x.is_none() && choice.group.is_none() {
        thesis_figures(dir, &results.cases)?
    } else {
        super::any_sweep::plot(dir, &results, choice)?
    };
    let path = dir.join("failures.svg");
    super::failures::failures(&path, &results.cases)?;
    written.push(path);
    Ok(written)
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
                        .map(|(w, cs)| {
                            let eta2 = cs.first().and_then(|c| c.path_width);
                            (eta2.unwrap_or(2.0 * num(w)), value(cs))
                        })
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

/// The thesis's two figures and Table 3.1 into `dir`.
fn thesis_figures(dir: &Path, cases: &[Case]) -> Result<Vec<PathBuf>, PlotSweepError> {
    let g = groups(cases);
    let a = dir.join("reached.svg");
    panels(
        &a,
        "cases that reached the target (thesis Fig. 3.15 shows the complement, the deadlock share)",
        "path width 2η (m)",
        "reached (%)",
        Some((0.0, 100.0)),
        &figure(&g, reached),
    )?;
    let b = dir.join("steps.svg");
    panels(
        &b,
        "time steps to reach the target (thesis Fig. 3.16)",
        "path width 2η (m)",
        "steps (mean over reached cases)",
        None,
        &figure(&g, steps),
    )?;
    let c = dir.join("table31.md");
    crate::output::write_file("table", &c, table31(cases).as_bytes())?;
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
