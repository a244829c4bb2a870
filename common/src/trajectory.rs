//! `trajectory.csv`: one row per agent and step, the run's ground truth. The world writes
//! it ([`TrajectoryWriter`]), `check`, replay and the tests read it ([`read`]); this module
//! is the only place that knows its columns.
//!
//! Numbers are written as Rust's `Display` prints an `f64` (shortest round-trip form, no
//! exponent), so a trajectory is byte-identical wherever it was made and reads back to the
//! same bits.

use crate::{AgentId, SolveStatus, Vec2};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::io::Write;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// The file's name inside a run folder.
pub const FILE: &str = "trajectory.csv";

/// The header line: the field names of [`TrajectoryRow`] in order.
pub const HEADER: [&str; 7] = ["step", "id", "x", "y", "ux", "uy", "status"];

/// One row: agent `id` at step `step`, where it is and the input it applies.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrajectoryRow {
    /// The step k.
    pub step: u64,
    /// The agent's id `i` (the leader is N).
    pub id: AgentId,
    /// `x_i(k)`, first coordinate (m).
    #[serde(serialize_with = "display")]
    pub x: f64,
    /// `x_i(k)`, second coordinate (m).
    #[serde(serialize_with = "display")]
    pub y: f64,
    /// `u_i(k)`, first coordinate (m): `x_i(k+1) = x_i(k) + u_i(k)` (3.1).
    #[serde(serialize_with = "display")]
    pub ux: f64,
    /// `u_i(k)`, second coordinate (m).
    #[serde(serialize_with = "display")]
    pub uy: f64,
    /// How the agent's step ended, or `end` on the rows of the final state.
    pub status: RowStatus,
}

impl TrajectoryRow {
    /// The position `x_i(k)`.
    pub fn position(&self) -> Vec2 {
        Vec2::new(self.x, self.y)
    }

    /// The input `u_i(k)`.
    pub fn input(&self) -> Vec2 {
        Vec2::new(self.ux, self.uy)
    }
}

/// The `status` column.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RowStatus {
    /// How the agent's controller ended the step.
    Step(SolveStatus),
    /// The final state of the run: no step follows.
    End,
}

impl RowStatus {
    /// The name written in the file.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Step(s) => s.as_str(),
            Self::End => "end",
        }
    }
}

impl Serialize for RowStatus {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.as_str())
    }
}

impl<'de> Deserialize<'de> for RowStatus {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let name = String::deserialize(d)?;
        match name.as_str() {
            "end" => Ok(Self::End),
            _ => SolveStatus::from_name(&name)
                .map(Self::Step)
                .ok_or_else(|| serde::de::Error::custom(format!("unknown status {name:?}"))),
        }
    }
}

fn display<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
    s.collect_str(v)
}

/// Why a trajectory could not be written or read, with the file.
#[derive(Debug, Error)]
pub enum TrajectoryError {
    /// The file could not be opened, written or flushed.
    #[error("{0}: {1}")]
    Io(PathBuf, #[source] std::io::Error),
    /// A row does not parse (the message names the line and the field).
    #[error("{0}: {1}")]
    Row(PathBuf, #[source] csv::Error),
}

/// Writes `trajectory.csv` row by row; [`TrajectoryWriter::flush`] after each step keeps what
/// was recorded on disk if the process dies.
pub struct TrajectoryWriter<W: Write> {
    csv: csv::Writer<W>,
}

impl<W: Write> TrajectoryWriter<W> {
    /// A writer whose header line is written at once, so that even a run that ends before
    /// its first step leaves a readable file.
    pub fn new(out: W) -> std::io::Result<Self> {
        let mut csv = csv::WriterBuilder::new()
            .has_headers(false)
            .from_writer(out);
        csv.write_record(HEADER).map_err(into_io)?;
        Ok(Self { csv })
    }

    /// Writes one row.
    pub fn write(&mut self, row: &TrajectoryRow) -> std::io::Result<()> {
        self.csv.serialize(row).map_err(into_io)
    }

    /// Pushes everything written to the file.
    pub fn flush(&mut self) -> std::io::Result<()> {
        self.csv.flush()
    }
}

fn into_io(e: csv::Error) -> std::io::Error {
    match e.into_kind() {
        csv::ErrorKind::Io(e) => e,
        other => std::io::Error::other(format!("{other:?}")),
    }
}

/// Reads a whole `trajectory.csv`.
pub fn read(path: &Path) -> Result<Vec<TrajectoryRow>, TrajectoryError> {
    let mut reader = csv::Reader::from_path(path).map_err(|e| match e.into_kind() {
        csv::ErrorKind::Io(io) => TrajectoryError::Io(path.to_path_buf(), io),
        other => TrajectoryError::Io(
            path.to_path_buf(),
            std::io::Error::other(format!("{other:?}")),
        ),
    })?;
    reader
        .deserialize()
        .map(|row| row.map_err(|e| TrajectoryError::Row(path.to_path_buf(), e)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_are_written_as_display_prints_them_and_read_back_to_the_same_bits() {
        let rows = [
            TrajectoryRow {
                step: 0,
                id: 1,
                x: -0.1,
                y: 1e-7,
                ux: 0.0,
                uy: 0.1 + 0.2,
                status: RowStatus::Step(SolveStatus::Solved),
            },
            TrajectoryRow {
                step: 1,
                id: 5,
                x: 12.5,
                y: -3.0,
                ux: 0.0,
                uy: -0.0,
                status: RowStatus::End,
            },
        ];
        let mut w = TrajectoryWriter::new(Vec::new()).unwrap();
        for r in &rows {
            w.write(r).unwrap();
        }
        w.flush().unwrap();
        let text = String::from_utf8(w.csv.into_inner().unwrap()).unwrap();
        assert_eq!(
            text,
            "step,id,x,y,ux,uy,status\n\
             0,1,-0.1,0.0000001,0,0.30000000000000004,solved\n\
             1,5,12.5,-3,0,-0,end\n"
        );
        let dir = std::env::temp_dir().join(format!("tether-trajectory-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(FILE);
        std::fs::write(&path, &text).unwrap();
        let back = read(&path).unwrap();
        assert_eq!(back.len(), 2);
        for (a, b) in back.iter().zip(&rows) {
            assert_eq!(a.status, b.status);
            for (p, q) in [(a.x, b.x), (a.y, b.y), (a.ux, b.ux), (a.uy, b.uy)] {
                assert_eq!(p.to_bits(), q.to_bits());
            }
        }
        std::fs::write(&path, text.replace("solved", "sloved")).unwrap();
        let e = read(&path).unwrap_err().to_string();
        assert!(e.contains("trajectory.csv") && e.contains("sloved"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
