//! `body.csv`: one row per agent and step of a run whose agents have a body (`dynamics =
//! "double"` or `"unicycle"`, decision 14 in docs/decisions.md): the body's state at step k
//! and the input it applied. A `single` run has no such file, and its `trajectory.csv` is as
//! it always was; under every model `trajectory.csv`'s `ux, uy` are the step's displacement
//! `x(k+1) - x(k)`. The world writes it ([`BodyWriter`]); the viewer, the MCAP export and
//! the tests read it ([`read`]); this module is the only place that knows its columns.
//!
//! Numbers are written as `trajectory.csv`'s are (shortest round-trip form); a cell that the
//! model has not is empty.

use crate::dynamics::Model;
use crate::{AgentId, BodyState, Vec2};
use serde::{Deserialize, Serialize, Serializer};
use std::io::Write;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// The file's name inside a run folder.
pub const FILE: &str = "body.csv";

/// The header line: the field names of [`BodyRow`] in order.
pub const HEADER: [&str; 9] = [
    "step", "id", "vx", "vy", "heading", "ax", "ay", "v", "omega",
];

/// One row: agent `id`'s body at step `step` and the input it applied then.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodyRow {
    /// The step k.
    pub step: u64,
    /// The agent's id (the leader is N).
    pub id: AgentId,
    /// Its velocity at k, first coordinate (m per step): the double integrator's `v(k)`,
    /// the unicycle's last speed along its heading.
    #[serde(serialize_with = "display")]
    pub vx: f64,
    /// Its velocity at k, second coordinate (m per step).
    #[serde(serialize_with = "display")]
    pub vy: f64,
    /// Its heading `theta(k)` (rad): the unicycle's state, the double integrator's direction
    /// of motion.
    #[serde(serialize_with = "display")]
    pub heading: f64,
    /// `double`: the acceleration applied over the step, first coordinate (m per step²).
    #[serde(serialize_with = "display_opt")]
    pub ax: Option<f64>,
    /// `double`: the acceleration's second coordinate (m per step²).
    #[serde(serialize_with = "display_opt")]
    pub ay: Option<f64>,
    /// `unicycle`: the linear speed applied over the step (m per step).
    #[serde(serialize_with = "display_opt")]
    pub v: Option<f64>,
    /// `unicycle`: the turn rate applied over the step (rad per step).
    #[serde(serialize_with = "display_opt")]
    pub omega: Option<f64>,
}

impl BodyRow {
    /// The row of agent `id` at step `step` of a `model` body in `state` that applied
    /// `applied` (zero on the final state's rows).
    pub fn new(step: u64, id: AgentId, model: Model, state: &BodyState, applied: Vec2) -> Self {
        let double = model == Model::Double;
        let unicycle = model == Model::Unicycle;
        Self {
            step,
            id,
            vx: state.velocity.x,
            vy: state.velocity.y,
            heading: state.heading,
            ax: double.then_some(applied.x),
            ay: double.then_some(applied.y),
            v: unicycle.then_some(applied.x),
            omega: unicycle.then_some(applied.y),
        }
    }

    /// The body's state at the row's step.
    pub fn state(&self) -> BodyState {
        BodyState {
            velocity: Vec2::new(self.vx, self.vy),
            heading: self.heading,
        }
    }
}

fn display<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
    s.collect_str(v)
}

fn display_opt<S: Serializer>(v: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
    match v {
        Some(v) => s.collect_str(v),
        None => s.serialize_str(""),
    }
}

/// Why `body.csv` could not be written or read, with the file.
#[derive(Debug, Error)]
pub enum BodyRecordError {
    /// The file could not be opened.
    #[error("{0}: {1}")]
    Io(PathBuf, #[source] std::io::Error),
    /// A row does not parse (the message names the line and the field).
    #[error("{0}: {1}")]
    Row(PathBuf, #[source] csv::Error),
}

/// Writes `body.csv` row by row, as [`crate::trajectory::TrajectoryWriter`] does.
pub struct BodyWriter<W: Write> {
    csv: csv::Writer<W>,
}

impl<W: Write> BodyWriter<W> {
    /// A writer whose header line is written at once.
    pub fn new(out: W) -> std::io::Result<Self> {
        let mut csv = csv::WriterBuilder::new()
            .has_headers(false)
            .from_writer(out);
        csv.write_record(HEADER).map_err(into_io)?;
        Ok(Self { csv })
    }

    /// Writes one row.
    pub fn write(&mut self, row: &BodyRow) -> std::io::Result<()> {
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

/// Reads a whole `body.csv`.
pub fn read(path: &Path) -> Result<Vec<BodyRow>, BodyRecordError> {
    let mut reader = csv::Reader::from_path(path).map_err(|e| match e.into_kind() {
        csv::ErrorKind::Io(io) => BodyRecordError::Io(path.to_path_buf(), io),
        other => BodyRecordError::Io(
            path.to_path_buf(),
            std::io::Error::other(format!("{other:?}")),
        ),
    })?;
    reader
        .deserialize()
        .map(|row| row.map_err(|e| BodyRecordError::Row(path.to_path_buf(), e)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_carry_the_models_cells_only_and_read_back_to_the_same_bits() {
        let state = BodyState {
            velocity: Vec2::new(0.1, -0.0),
            heading: 0.1 + 0.2,
        };
        let rows = [
            BodyRow::new(3, 2, Model::Double, &state, Vec2::new(0.05, 1e-7)),
            BodyRow::new(4, 5, Model::Unicycle, &state, Vec2::new(-0.1, 0.5)),
        ];
        let mut w = BodyWriter::new(Vec::new()).unwrap();
        for r in &rows {
            w.write(r).unwrap();
        }
        w.flush().unwrap();
        let text = String::from_utf8(w.csv.into_inner().unwrap()).unwrap();
        assert_eq!(
            text,
            "step,id,vx,vy,heading,ax,ay,v,omega\n\
             3,2,0.1,-0,0.30000000000000004,0.05,0.0000001,,\n\
             4,5,0.1,-0,0.30000000000000004,,,-0.1,0.5\n"
        );
        let dir = std::env::temp_dir().join(format!("tether-body-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(FILE);
        std::fs::write(&path, &text).unwrap();
        let back = read(&path).unwrap();
        assert_eq!(back, rows);
        assert_eq!(back[0].state().heading.to_bits(), state.heading.to_bits());
        std::fs::write(&path, text.replace("0.05", "x")).unwrap();
        let e = read(&path).unwrap_err().to_string();
        assert!(e.contains("body.csv"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
