//! `viewer.html`: one self-contained page that animates a run, written into every run folder
//! at its end and by `tether-world view RUN_DIR`.
//!
//! The page is the asset `viewer.html` with its style `viewer.css` and script `viewer.js`
//! inlined, and the run's data embedded as JSON in a `<script type="application/json">` tag
//! (a browser does not let a `file://` page read the files beside it). The data is built
//! from a [`Playback`] and kept compact: positions as integers of 0.1 mm, inputs of 1 um,
//! one array per agent rather than one object per point, links as flat id lists per step.
//! Under `double` and `unicycle` the data also holds each body's velocity and heading
//! ([`Body`]); a point mass's data is as it always was.

use crate::record::playback::{self, Frame, Playback};
use serde::Serialize;
use serde_json::Value;
use std::path::{Path, PathBuf};
use tether_common::SolveStatus;

/// The file's name inside a run folder.
pub const FILE: &str = "viewer.html";

const PAGE: &str = include_str!("viewer.html");
const STYLE: &str = include_str!("viewer.css");
const SCRIPT: &str = include_str!("viewer.js");

/// Where the page takes its style, its data and its script, in this order.
const MARK_STYLE: &str = "/*STYLE*/";
const MARK_DATA: &str = "{\"DATA\":0}";
const MARK_SCRIPT: &str = "/*SCRIPT*/";

/// Positions are stored as integers of `1 / POSITION_SCALE` m (0.1 mm).
const POSITION_SCALE: f64 = 1e4;
/// Inputs are stored as integers of `1 / INPUT_SCALE` m (1 um).
const INPUT_SCALE: f64 = 1e6;
/// Headings are stored as integers of `1 / HEADING_SCALE` rad (0.1 mrad).
const HEADING_SCALE: f64 = 1e4;

/// The names of the status codes of the data: `SolveStatus`'s own codes, then `end` for the
/// final state.
const STATUSES: [&str; 11] = [
    "solved",
    "iteration_limit",
    "fallback",
    "path",
    "arrived",
    "frozen",
    "waiting",
    "stopped",
    "late_hold",
    "late_stop",
    "end",
];

/// The code of the final state's `end`.
const END: u8 = 10;

/// What the page is given: every array indexed by frame, per agent where it says so.
#[derive(Serialize)]
struct Data<'a> {
    name: &'a str,
    command: &'a [String],
    leader: u32,
    agents: usize,
    position_scale: f64,
    input_scale: f64,
    d_s: f64,
    d_n: f64,
    d_c: f64,
    obstacles: Vec<[f64; 3]>,
    path: Vec<[f64; 2]>,
    target: [f64; 2],
    steps: Vec<u64>,
    /// `x[i][t]`: agent `i + 1` at frame `t` (null when absent), likewise `y`, `ux`, `uy`.
    x: Vec<Vec<Option<i64>>>,
    y: Vec<Vec<Option<i64>>>,
    ux: Vec<Vec<Option<i64>>>,
    uy: Vec<Vec<Option<i64>>>,
    /// `status[i][t]`: an index into `statuses`.
    status: Vec<Vec<Option<u8>>>,
    statuses: [&'static str; 11],
    fiedler: Vec<f64>,
    /// Per frame, `[i0, j0, i1, j1, ...]`: active links, deactivated links, and lines of sight
    /// that are not `G_n` edges.
    links: Vec<Vec<u32>>,
    inactive: Vec<Vec<u32>>,
    sight: Vec<Vec<u32>>,
    events: &'a [Value],
    summary: &'a Option<Value>,
    /// `"step:agent" -> [j0, w0, j1, w1, ...]`, when the run dumped its problems.
    weights: Option<std::collections::BTreeMap<String, Vec<f64>>>,
    /// The bodies, under `double` and `unicycle` only.
    #[serde(skip_serializing_if = "Option::is_none")]
    body: Option<Body>,
}

/// The bodies' state per agent and frame, as [`Data`]'s arrays: `vx`, `vy` in units of
/// `input_scale` m per step, `heading` in units of `1 / heading_scale` rad.
#[derive(Serialize)]
struct Body {
    model: &'static str,
    heading_scale: f64,
    vx: Vec<Vec<Option<i64>>>,
    vy: Vec<Vec<Option<i64>>>,
    heading: Vec<Vec<Option<i64>>>,
}

/// The bodies of `p`'s frames; `None` for point masses.
fn body(p: &Playback) -> Option<Body> {
    let model = p.scenario.dynamics.model;
    if model == tether_common::dynamics::Model::Single {
        return None;
    }
    let (frames, n) = (&p.steps, p.scenario.agents());
    let of = |f: fn(&tether_common::BodyState) -> f64, scale: f64| {
        per_agent(frames, n, move |a, _| {
            a.body.and_then(|b| fixed(f(&b), scale))
        })
    };
    Some(Body {
        model: model.as_str(),
        heading_scale: HEADING_SCALE,
        vx: of(|b| b.velocity.x, INPUT_SCALE),
        vy: of(|b| b.velocity.y, INPUT_SCALE),
        heading: of(|b| b.heading, HEADING_SCALE),
    })
}

fn round(v: f64, scale: f64) -> f64 {
    (v * scale).round() / scale
}

fn fixed(v: f64, scale: f64) -> Option<i64> {
    v.is_finite().then(|| (v * scale).round() as i64)
}

fn flat(pairs: &[(u32, u32)]) -> Vec<u32> {
    pairs.iter().flat_map(|&(i, j)| [i, j]).collect()
}

/// One array per agent, one entry per frame, of `value` of the agent and whether the frame
/// is the last (null where the agent has no row, or no value).
fn per_agent<T: Copy>(
    frames: &[Frame],
    n: usize,
    value: impl Fn(&playback::AgentState, bool) -> Option<T>,
) -> Vec<Vec<Option<T>>> {
    let mut out = vec![vec![None; frames.len()]; n];
    for (t, f) in frames.iter().enumerate() {
        for a in &f.agents {
            if let Some(slot) = (a.id as usize).checked_sub(1).and_then(|i| out.get_mut(i)) {
                slot[t] = value(a, f.last);
            }
        }
    }
    out
}

fn status_code(s: SolveStatus, last: bool) -> u8 {
    if last {
        END
    } else {
        s as u8
    }
}

fn data(p: &Playback) -> Data<'_> {
    let s = &p.scenario;
    let n = s.agents();
    let frames = &p.steps;
    let pos = POSITION_SCALE;
    Data {
        name: &s.name,
        command: &p.command,
        leader: p.leader,
        agents: n,
        position_scale: pos,
        input_scale: INPUT_SCALE,
        d_s: s.params.d_s,
        d_n: s.params.d_n,
        d_c: s.params.d_c,
        obstacles: s
            .obstacles
            .iter()
            .map(|c| {
                [
                    round(c.center.x, pos),
                    round(c.center.y, pos),
                    round(c.radius, pos),
                ]
            })
            .collect(),
        path: s
            .path
            .iter()
            .map(|v| [round(v.x, pos), round(v.y, pos)])
            .collect(),
        target: [round(s.target.x, pos), round(s.target.y, pos)],
        steps: frames.iter().map(|f| f.step).collect(),
        x: per_agent(frames, n, |a, _| fixed(a.position.x, pos)),
        y: per_agent(frames, n, |a, _| fixed(a.position.y, pos)),
        ux: per_agent(frames, n, |a, _| fixed(a.input.x, INPUT_SCALE)),
        uy: per_agent(frames, n, |a, _| fixed(a.input.y, INPUT_SCALE)),
        status: per_agent(frames, n, |a, last| Some(status_code(a.status, last))),
        statuses: STATUSES,
        fiedler: frames.iter().map(|f| round(f.fiedler, 1e6)).collect(),
        links: frames.iter().map(|f| flat(&f.links)).collect(),
        inactive: frames.iter().map(|f| flat(&f.inactive)).collect(),
        sight: frames
            .iter()
            .map(|f| {
                let extra: Vec<(u32, u32)> = f
                    .sensing
                    .iter()
                    .filter(|e| !f.links.contains(e) && !f.inactive.contains(e))
                    .copied()
                    .collect();
                flat(&extra)
            })
            .collect(),
        events: &p.events,
        summary: &p.summary,
        weights: p.weights.as_ref().map(|w| {
            w.iter()
                .map(|(&(step, agent), links)| {
                    let flat = links
                        .iter()
                        .flat_map(|&(j, w)| [f64::from(j), round(w, 1e4)])
                        .collect();
                    (format!("{step}:{agent}"), flat)
                })
                .collect()
        }),
        body: body(p),
    }
}

/// The page of `p`: the asset with its style, its script and the run's data inlined.
pub fn html(p: &Playback) -> String {
    let json = serde_json::to_string(&data(p)).expect("the viewer's data serialises");
    // inside a <script> element only `</` could end it early; `<\/` is the same JSON string
    let json = json.replace("</", "<\\/");
    // the page cut at its three markers, so nothing inserted is searched again
    let mut out = String::with_capacity(PAGE.len() + STYLE.len() + SCRIPT.len() + json.len());
    let mut rest = PAGE;
    for (marker, with) in [
        (MARK_STYLE, STYLE),
        (MARK_DATA, &json),
        (MARK_SCRIPT, SCRIPT),
    ] {
        let (before, after) = rest.split_once(marker).expect("the page has its markers");
        out.push_str(before);
        out.push_str(with);
        rest = after;
    }
    out.push_str(rest);
    out
}

/// Writes (or refreshes) `viewer.html` in the run folder `dir` from the folder's files
/// alone; returns its path. Errors name the file at fault.
pub fn write(dir: &Path) -> Result<PathBuf, ViewerError> {
    let p = playback::read(dir)?;
    let path = dir.join(FILE);
    crate::output::write_file("view", &path, html(&p).as_bytes())?;
    Ok(path)
}

/// Why `viewer.html` could not be written.
#[derive(Debug, thiserror::Error)]
pub enum ViewerError {
    /// The run folder cannot be read back.
    #[error(transparent)]
    Read(#[from] crate::record::ReadError),
    /// The page cannot be written.
    #[error(transparent)]
    Write(#[from] crate::output::OutputError),
}

#[cfg(test)]
mod tests;
