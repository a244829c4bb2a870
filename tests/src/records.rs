//! Reading a run folder: `trajectory.csv` (through `TrajectoryRow`), `summary.json` and
//! other JSON files, and waiting for a run under way.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use tether_common::trajectory::TrajectoryWriter;
pub use tether_common::trajectory::{RowStatus, TrajectoryRow};

fn trajectory_path(dir: &Path) -> PathBuf {
    dir.join(tether_common::trajectory::FILE)
}

/// The rows of `DIR/trajectory.csv`, in file order, read by the world's own reader; panics
/// with its error (which names the file, the line and the field) if a row is malformed.
pub fn trajectory(dir: &Path) -> Vec<TrajectoryRow> {
    let path = trajectory_path(dir);
    tether_common::trajectory::read(&path).unwrap_or_else(|e| panic!("{e}"))
}

/// `DIR/trajectory.csv` byte for byte, for comparing runs.
pub fn trajectory_bytes(dir: &Path) -> Vec<u8> {
    let path = trajectory_path(dir);
    std::fs::read(&path).unwrap_or_else(|e| panic!("{}: cannot read: {e}", path.display()))
}

/// The SHA-256 of `DIR/trajectory.csv`, in lower-case hex: a trajectory's pin.
pub fn trajectory_sha256(dir: &Path) -> String {
    use sha2::{Digest, Sha256};
    format!("{:x}", Sha256::digest(trajectory_bytes(dir)))
}

/// The SHA-256 of the file `name` of the run folder `dir` (hex).
pub fn file_sha256(dir: &Path, name: &str) -> String {
    use sha2::{Digest, Sha256};
    let path = dir.join(name);
    let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    format!("{:x}", Sha256::digest(bytes))
}

/// Writes `rows` to `DIR/trajectory.csv` with the world's own writer.
pub fn write_trajectory(dir: &Path, rows: &[TrajectoryRow]) {
    let path = trajectory_path(dir);
    let written = (|| {
        let mut w = TrajectoryWriter::new(std::fs::File::create(&path)?)?;
        for r in rows {
            w.write(r)?;
        }
        w.flush()
    })();
    written.unwrap_or_else(|e| panic!("{}: cannot write: {e}", path.display()));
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

/// Asserts that `tether-world check DIR` passes (exit code 0), showing its output if not.
pub fn assert_checks(dir: &Path) {
    let o = crate::WorldCmd::new(["check".as_ref(), dir.as_os_str()]).output();
    assert_eq!(
        o.status.code(),
        Some(0),
        "check {}\n{}",
        dir.display(),
        crate::describe(&o)
    );
}
