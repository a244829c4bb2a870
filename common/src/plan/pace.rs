//! Real time: a world that advances on the clock (`--pace-ms`, `--late`) and agents on
//! slower onboard computers (`--slow`). Both are off by default, and then the world waits
//! for every answer (Assumption 2.3's instant computation, the lockstep of every other run).

use super::{Mode, RunPlan, UpdateMode};
use crate::AgentId;
use serde::{Deserialize, Serialize};
use std::time::Duration;
use thiserror::Error;

/// The shortest pace (ms): below it the world's own work of a step would not fit.
pub const MIN_PACE_MS: u64 = 1;
/// The longest pace (ms): an hour, as every other wait of a run.
pub const MAX_PACE_MS: u64 = 3_600_000;
/// The largest slowdown `--slow` takes.
pub const MAX_SLOW: f64 = 1000.0;

/// The world advances every `ms` of wall-clock time whether or not every agent answered.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pace {
    /// The period of a step (ms, `--pace-ms`).
    pub ms: u64,
    /// What an agent that has not answered by the tick gets (`--late`).
    pub late: Late,
}

impl Pace {
    /// The period of a step.
    pub fn period(&self) -> Duration {
        Duration::from_millis(self.ms)
    }
}

/// What a late agent's body does at a tick (`--late`): recorded as its step's status,
/// `late_hold` or `late_stop`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Late {
    /// It applies its last applied input again (none before its first answer). The default.
    #[default]
    Hold,
    /// It applies no input.
    Stop,
}

impl Late {
    /// The name used in records and on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Hold => "hold",
            Self::Stop => "stop",
        }
    }
}

/// Agent `agent` takes `factor` times its own decision time before it answers
/// (`--slow ID:FACTOR`): its process really waits, as a weaker computer would.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Slow {
    /// The agent slowed.
    pub agent: AgentId,
    /// Its slowdown, 1 (none) to [`MAX_SLOW`].
    pub factor: f64,
}

/// A pace or a slowdown that cannot be run.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PaceError {
    /// A pace out of its range.
    #[error("--pace-ms {0}: a pace is {MIN_PACE_MS} to {MAX_PACE_MS} ms")]
    Range(u64),
    /// Pacing is a property of agents that answer in their own time.
    #[error("--pace-ms paces agent processes on the clock: it needs --mode processes (a paced run's replay runs in-process from its pacing.csv)")]
    NeedsProcesses,
    /// A sequential step is a chain of answers: it has no tick to pace.
    #[error(
        "--pace-ms needs --update simultaneous: a sequential step waits for each answer in turn"
    )]
    NeedsSimultaneous,
    /// The restart hold waits, which is what pacing does not.
    #[error("--pace-ms and --restart-hold-ms exclude each other: a paced step waits for no one")]
    WithHold,
    /// A slowdown out of its range.
    #[error("--slow {agent}:{factor}: the factor is 1 to {MAX_SLOW}")]
    Factor {
        /// The agent named.
        agent: AgentId,
        /// The factor given.
        factor: f64,
    },
    /// A slowdown of an agent the run does not have.
    #[error("--slow {agent}:...: no agent {agent} in this run (ids 1..={agents})")]
    NoSuchAgent {
        /// The agent named.
        agent: AgentId,
        /// Number of agents N in the run, the leader included.
        agents: usize,
    },
    /// Slowdowns act on agent processes.
    #[error("--slow slows agent processes: it needs --mode processes")]
    SlowNeedsProcesses,
    /// A slowdown named twice.
    #[error("--slow {0}:...: agent {0} is slowed twice")]
    Twice(AgentId),
}

impl RunPlan {
    /// Agent `id`'s slowdown (1: none).
    pub fn slowdown(&self, id: AgentId) -> f64 {
        self.slow
            .iter()
            .find(|s| s.agent == id)
            .map_or(1.0, |s| s.factor)
    }

    /// Checks `--pace-ms` and `--slow` on a flock of `agents`. `replayed`: the plan is a
    /// paced run's, replayed in-process from its record (the clock and the slowdowns are
    /// then the record's, not this sitting's).
    pub fn validate_pace(&self, agents: usize, replayed: bool) -> Result<(), PaceError> {
        let in_process = self.mode == Mode::Inprocess && !replayed;
        if let Some(pace) = &self.pace {
            if !(MIN_PACE_MS..=MAX_PACE_MS).contains(&pace.ms) {
                return Err(PaceError::Range(pace.ms));
            }
            if in_process {
                return Err(PaceError::NeedsProcesses);
            }
            if self.update != UpdateMode::Simultaneous {
                return Err(PaceError::NeedsSimultaneous);
            }
            if self.restart_hold_ms.is_some() {
                return Err(PaceError::WithHold);
            }
        }
        for (k, s) in self.slow.iter().enumerate() {
            if !(1.0..=MAX_SLOW).contains(&s.factor) {
                return Err(PaceError::Factor {
                    agent: s.agent,
                    factor: s.factor,
                });
            }
            if s.agent == 0 || s.agent as usize > agents {
                return Err(PaceError::NoSuchAgent {
                    agent: s.agent,
                    agents,
                });
            }
            if self.slow[..k].iter().any(|t| t.agent == s.agent) {
                return Err(PaceError::Twice(s.agent));
            }
            if in_process {
                return Err(PaceError::SlowNeedsProcesses);
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paced(ms: u64) -> RunPlan {
        RunPlan {
            pace: Some(Pace {
                ms,
                late: Late::Stop,
            }),
            slow: vec![Slow {
                agent: 2,
                factor: 3.0,
            }],
            ..RunPlan::default()
        }
    }

    #[test]
    fn a_paced_plan_round_trips_and_an_unpaced_one_records_nothing_new() {
        let plan = paced(20);
        let json = serde_json::to_string(&plan).unwrap();
        assert!(json.contains(r#""pace":{"ms":20,"late":"stop"}"#), "{json}");
        assert_eq!(serde_json::from_str::<RunPlan>(&json).unwrap(), plan);
        let json = serde_json::to_string(&RunPlan::default()).unwrap();
        assert!(!json.contains("pace") && !json.contains("slow"), "{json}");
        assert_eq!(plan.slowdown(2), 3.0);
        assert_eq!(plan.slowdown(3), 1.0);
    }

    #[test]
    fn bad_paces_and_slowdowns_are_named() {
        assert_eq!(paced(20).validate_pace(5, false), Ok(()));
        assert_eq!(paced(0).validate_pace(5, false), Err(PaceError::Range(0)));
        let mut p = paced(20);
        p.mode = Mode::Inprocess;
        assert_eq!(p.validate_pace(5, false), Err(PaceError::NeedsProcesses));
        assert_eq!(p.validate_pace(5, true), Ok(()), "a replay runs in-process");
        let mut p = paced(20);
        p.update = UpdateMode::Sequential;
        assert_eq!(p.validate_pace(5, false), Err(PaceError::NeedsSimultaneous));
        let mut p = paced(20);
        p.restart_hold_ms = Some(100);
        assert_eq!(p.validate_pace(5, false), Err(PaceError::WithHold));
        let mut p = paced(20);
        p.slow[0].factor = 0.5;
        assert!(p
            .validate_pace(5, false)
            .unwrap_err()
            .to_string()
            .contains("--slow 2:0.5"));
        p.slow[0].factor = f64::NAN;
        assert!(matches!(
            p.validate_pace(5, false),
            Err(PaceError::Factor { .. })
        ));
        let p = paced(20);
        assert_eq!(
            p.validate_pace(1, false),
            Err(PaceError::NoSuchAgent {
                agent: 2,
                agents: 1
            })
        );
        let mut p = paced(20);
        p.slow.push(p.slow[0]);
        assert_eq!(p.validate_pace(5, false), Err(PaceError::Twice(2)));
        let mut p = RunPlan {
            mode: Mode::Inprocess,
            ..paced(20)
        };
        p.pace = None;
        assert_eq!(
            p.validate_pace(5, false),
            Err(PaceError::SlowNeedsProcesses)
        );
    }
}
