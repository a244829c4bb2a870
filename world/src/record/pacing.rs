//! `pacing.csv`, the record of a paced run (`--pace-ms`): one row per step and agent,
//! `step,id,sent,view,late`: whether the step's view was sent to the agent (1) or it was
//! still deciding on an older one (0), the step of the view whose answer was applied
//! (empty: none), and `hold` or `stop` when the agent was late at the tick (empty: its
//! answer came). `replay` plays a paced run again from it; the summary's `pacing` holds its
//! figures: the share of late ticks and the age of the applied views, per agent.

use super::read::ReadError;
use crate::report::PaceRow;
use serde::Serialize;
use std::collections::BTreeMap;
use std::io::{self, Write};
use std::path::Path;
use tether_common::plan::{Late, Pace};
use tether_common::AgentId;
use thiserror::Error;

/// The record's name in a run folder.
pub const FILE: &str = "pacing.csv";
/// Its header line.
pub const HEADER: &str = "step,id,sent,view,late";

/// Writes `pacing.csv` row by row.
pub struct PacingWriter<W: Write> {
    out: W,
}

impl<W: Write> PacingWriter<W> {
    /// A writer that has written the header.
    pub fn new(mut out: W) -> io::Result<Self> {
        writeln!(out, "{HEADER}")?;
        Ok(Self { out })
    }

    /// The rows of step `step`.
    pub fn write(&mut self, step: u64, rows: &[PaceRow]) -> io::Result<()> {
        for r in rows {
            let view = r.view.map_or(String::new(), |v| v.to_string());
            let late = r.late.map_or("", Late::as_str);
            writeln!(
                self.out,
                "{step},{},{},{view},{late}",
                r.agent,
                u8::from(r.sent)
            )?;
        }
        self.out.flush()
    }
}

/// The rows of `dir`'s `pacing.csv`, as `(step, row)`.
pub fn read(dir: &Path) -> Result<Vec<(u64, PaceRow)>, ReadError> {
    let path = dir.join(FILE);
    let text = std::fs::read_to_string(&path).map_err(|source| ReadError::Io {
        path: path.clone(),
        source,
    })?;
    let bad = |line: usize, what: String| ReadError::Malformed {
        path: path.clone(),
        at: format!("line {line}"),
        what,
    };
    let mut lines = text.lines();
    if lines.next() != Some(HEADER) {
        return Err(bad(1, format!("the header is not {HEADER:?}")));
    }
    lines
        .enumerate()
        .map(|(k, line)| parse(line).map_err(|e| bad(k + 2, e.to_string())))
        .collect()
}

/// Why a row of `pacing.csv` does not parse.
#[derive(Debug, Error, PartialEq)]
enum RowError {
    /// Not five fields.
    #[error("{0} fields, not 5 ({HEADER})")]
    Fields(usize),
    /// A number that is not one (or too large for its column).
    #[error("{column} {value:?} is not a number")]
    Number {
        /// The column.
        column: &'static str,
        /// What it holds.
        value: String,
    },
    /// A `sent` other than 0 or 1.
    #[error("sent {0:?} is neither 0 nor 1")]
    Sent(String),
    /// A `late` other than empty, `hold` or `stop`.
    #[error("late {0:?} is none of hold, stop")]
    Late(String),
}

/// One row of `pacing.csv`.
fn parse(line: &str) -> Result<(u64, PaceRow), RowError> {
    let f: Vec<&str> = line.split(',').collect();
    let [step, id, sent, view, late] = f[..] else {
        return Err(RowError::Fields(f.len()));
    };
    let number = |column: &'static str, v: &str| {
        v.parse::<u64>().map_err(|_| RowError::Number {
            column,
            value: v.to_string(),
        })
    };
    let agent = id.parse::<AgentId>().map_err(|_| RowError::Number {
        column: "id",
        value: id.to_string(),
    })?;
    let row = PaceRow {
        agent,
        sent: match sent {
            "0" => false,
            "1" => true,
            _ => return Err(RowError::Sent(sent.to_string())),
        },
        view: (!view.is_empty())
            .then(|| number("view", view))
            .transpose()?,
        late: match late {
            "" => None,
            "hold" => Some(Late::Hold),
            "stop" => Some(Late::Stop),
            _ => return Err(RowError::Late(late.to_string())),
        },
    };
    Ok((number("step", step)?, row))
}

/// A paced run's figures (`summary.json`, `pacing`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Pacing {
    /// The pace (ms).
    pub pace_ms: u64,
    /// What a late agent applied (`hold`, `stop`).
    pub late: &'static str,
    /// The share of all agents' ticks at which the agent was late.
    pub late_share: f64,
    /// The largest age of an applied view, in steps (the tick's step minus the view's).
    pub max_age: u64,
    /// The figures of each agent, by id.
    pub agents: Vec<AgentPacing>,
}

/// One agent's figures of a paced run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AgentPacing {
    /// The agent.
    pub id: AgentId,
    /// Its ticks.
    pub ticks: u64,
    /// The ticks at which it was late.
    pub late: u64,
    /// `late / ticks`.
    pub late_share: f64,
    /// The median age of its applied views (steps).
    pub age_p50: u64,
    /// The largest.
    pub max_age: u64,
}

/// The figures of the rows `rows` of a run paced by `pace`.
pub fn figures(pace: &Pace, rows: &[(u64, PaceRow)]) -> Pacing {
    let mut by_agent: BTreeMap<AgentId, (u64, u64, Vec<u64>)> = BTreeMap::new();
    for (step, r) in rows {
        let e = by_agent.entry(r.agent).or_default();
        e.0 += 1;
        e.1 += u64::from(r.late.is_some());
        if let Some(v) = r.view {
            e.2.push(step.saturating_sub(v));
        }
    }
    let agents: Vec<AgentPacing> = by_agent
        .into_iter()
        .map(|(id, (ticks, late, mut ages))| {
            ages.sort_unstable();
            AgentPacing {
                id,
                ticks,
                late,
                late_share: late as f64 / ticks.max(1) as f64,
                age_p50: ages.get(ages.len() / 2).copied().unwrap_or(0),
                max_age: ages.last().copied().unwrap_or(0),
            }
        })
        .collect();
    let (ticks, late) = agents
        .iter()
        .fold((0, 0), |(t, l), a| (t + a.ticks, l + a.late));
    Pacing {
        pace_ms: pace.ms,
        late: pace.late.as_str(),
        late_share: late as f64 / ticks.max(1) as f64,
        max_age: agents.iter().map(|a| a.max_age).max().unwrap_or(0),
        agents,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_survive_the_file_and_bad_lines_are_named() {
        let rows = [
            PaceRow {
                agent: 2,
                sent: true,
                view: Some(0),
                late: None,
            },
            PaceRow {
                agent: 3,
                sent: false,
                view: None,
                late: Some(Late::Stop),
            },
        ];
        let mut w = PacingWriter::new(Vec::new()).unwrap();
        w.write(4, &rows).unwrap();
        let text = String::from_utf8(w.out).unwrap();
        assert_eq!(text, "step,id,sent,view,late\n4,2,1,0,\n4,3,0,,stop\n");
        let parsed: Vec<_> = text.lines().skip(1).map(|l| parse(l).unwrap()).collect();
        assert_eq!(parsed, [(4, rows[0]), (4, rows[1])]);
        assert_eq!(parse("4,2,2,0,"), Err(RowError::Sent("2".into())));
        let late = parse("4,2,1,0,late").unwrap_err().to_string();
        assert!(late.contains("late \"late\""), "{late}");
        assert!(parse("4,2,1").unwrap_err().to_string().contains("3 fields"));
        assert!(parse("4,x,1,0,")
            .unwrap_err()
            .to_string()
            .contains("id \"x\""));
    }

    #[test]
    fn the_figures_count_late_ticks_and_view_ages() {
        let row = |agent, view, late| PaceRow {
            agent,
            sent: true,
            view,
            late,
        };
        let rows = [
            (0, row(1, Some(0), None)),
            (1, row(1, Some(0), Some(Late::Hold))),
            (2, row(1, Some(1), None)),
            (0, row(2, Some(0), None)),
        ];
        let pace = Pace {
            ms: 10,
            late: Late::Hold,
        };
        let f = figures(&pace, &rows);
        assert_eq!((f.late_share, f.max_age), (0.25, 1));
        assert_eq!((f.agents[0].late, f.agents[0].ticks), (1, 3));
        assert_eq!(f.agents[1].late_share, 0.0);
    }
}
