//! Reading a run folder: `trajectory.csv` (the one place that parses it), `summary.json` and
//! other JSON files, and waiting for a run under way.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The header line of `trajectory.csv`.
pub const TRAJECTORY_HEADER: &str = "step,id,x,y,ux,uy,status";

/// One row of `trajectory.csv`: agent `id` at `step`, its position `x(k)`, the input `u(k)`
/// applied from there, and the status of its decision (`end` on the final state).
#[derive(Debug, Clone, PartialEq)]
pub struct TrajectoryRow {
    /// k.
    pub step: u64,
    /// The agent's id (1..=N, the leader N).
    pub id: u32,
    /// x coordinate of the position (m).
    pub x: f64,
    /// y coordinate of the position (m).
    pub y: f64,
    /// x component of the input (m per step).
    pub ux: f64,
    /// y component of the input (m per step).
    pub uy: f64,
    /// `solved`, `fallback`, `frozen`, `path`, `end`, ...
    pub status: String,
}

impl TrajectoryRow {
    /// The row as the world writes it: shortest round-trip decimals, comma-separated.
    pub fn to_line(&self) -> String {
        format!(
            "{},{},{},{},{},{},{}",
            self.step, self.id, self.x, self.y, self.ux, self.uy, self.status
        )
    }

    fn parse(line: &str, place: &str) -> Self {
        let c: Vec<&str> = line.split(',').collect();
        assert_eq!(c.len(), 7, "{place}: not a row of 7 fields: {line:?}");
        let num = |k: usize| -> f64 {
            c[k].parse()
                .unwrap_or_else(|_| panic!("{place}: field {k} is not a number: {line:?}"))
        };
        Self {
            step: c[0]
                .parse()
                .unwrap_or_else(|_| panic!("{place}: step is not a count: {line:?}")),
            id: c[1]
                .parse()
                .unwrap_or_else(|_| panic!("{place}: id is not an id: {line:?}")),
            x: num(2),
            y: num(3),
            ux: num(4),
            uy: num(5),
            status: c[6].to_string(),
        }
    }
}

fn trajectory_path(dir: &Path) -> PathBuf {
    dir.join("trajectory.csv")
}

/// The rows of `DIR/trajectory.csv`, in file order; panics naming the file and the line if
/// the header or a row is malformed.
pub fn trajectory(dir: &Path) -> Vec<TrajectoryRow> {
    let path = trajectory_path(dir);
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("{}: cannot read: {e}", path.display()));
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some(TRAJECTORY_HEADER),
        "{}: header",
        path.display()
    );
    lines
        .enumerate()
        .map(|(k, l)| TrajectoryRow::parse(l, &format!("{}:{}", path.display(), k + 2)))
        .collect()
}

/// `DIR/trajectory.csv` byte for byte, for comparing runs.
pub fn trajectory_bytes(dir: &Path) -> Vec<u8> {
    let path = trajectory_path(dir);
    std::fs::read(&path).unwrap_or_else(|e| panic!("{}: cannot read: {e}", path.display()))
}

/// Writes `rows` to `DIR/trajectory.csv` as the world does (header, one line per row).
pub fn write_trajectory(dir: &Path, rows: &[TrajectoryRow]) {
    let path = trajectory_path(dir);
    let mut text = format!("{TRAJECTORY_HEADER}\n");
    for r in rows {
        text.push_str(&r.to_line());
        text.push('\n');
    }
    std::fs::write(&path, text).unwrap_or_else(|e| panic!("{}: cannot write: {e}", path.display()));
}

/// Waits (looking every 10 ms, 60 s at most) until the run writing into `dir` has at least
/// `lines` lines in its `trajectory.csv`: the run is under way.
pub fn wait_for_lines(dir: &Path, lines: usize) {
    let path = trajectory_path(dir);
    let until = Instant::now() + Duration::from_secs(60);
    while std::fs::read_to_string(&path)
        .map(|t| t.lines().count())
        .unwrap_or(0)
        < lines
    {
        assert!(
            Instant::now() < until,
            "{}: the run never got going",
            path.display()
        );
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// A JSON file.
pub fn json(path: &Path) -> Value {
    let text = std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("{}: cannot read: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: not JSON: {e}", path.display()))
}

/// `summary.json` of a run folder.
pub fn summary(dir: &Path) -> Value {
    json(&dir.join("summary.json"))
}

/// The `outcome` of a run folder's summary.
pub fn outcome(dir: &Path) -> String {
    let s = summary(dir);
    s["outcome"]
        .as_str()
        .unwrap_or_else(|| panic!("{}: no outcome in {s}", dir.display()))
        .to_string()
}
