//! The run plan: everything besides the scenario that decides how a run goes, as one typed
//! value. The command line builds it once ([`RunPlan`]); the world writes it to
//! `world.json` as it is, `replay` reads it back from there, and every agent receives it in
//! its [`Briefing`]. With the `clap` feature its enums are also the command line's values,
//! so the CLI mirrors nothing.
//!
//! - [`faults`]: planned faults, the policy for dead agents, and how faults are named in the
//!   records;
//! - [`solver`]: [`SolverSettings`], the numerical knobs of the follower's MPC;
//! - [`pace`]: real time, a world on the clock ([`Pace`]) and slower agents ([`Slow`]);
//! - [`briefing`]: what an agent is told before its first step.

pub mod briefing;
pub mod faults;
pub mod pace;
pub mod solver;

pub use briefing::Briefing;
pub use faults::{Detection, FaultKind, FaultPlan, FaultPolicy, Injection, Kill, PlannedFault};
pub use pace::{Late, Pace, PaceError, Slow};
pub use solver::{SettingsError, SolverSettings, MAX_SOLVER_ITERATIONS};

use crate::AgentId;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::time::Duration;
use thiserror::Error;

/// Where the agents run (`--mode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// Each agent its own process (`tether-agent`, `tether-leader`) over iceoryx2. The default.
    #[default]
    Processes,
    /// Every controller called directly inside the world process.
    Inprocess,
}

impl Mode {
    /// The name used in records and on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Processes => "processes",
            Self::Inprocess => "inprocess",
        }
    }
}

/// In what order the inputs of one step are computed and applied (decision 1 in
/// docs/decisions.md). A run option (`--update`), not a scenario parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default, Hash)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "snake_case")]
pub enum UpdateMode {
    /// All inputs of a step computed from the step-k positions and applied at once, as
    /// onboard computers acting together would. Collision limits are then buffered-Voronoi
    /// half-planes. The default.
    #[default]
    Simultaneous,
    /// Followers in id order, each seeing the new positions of lower ids, then the leader:
    /// the order of a simple MATLAB loop.
    Sequential,
}

impl UpdateMode {
    /// The name used in records and on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Simultaneous => "simultaneous",
            Self::Sequential => "sequential",
        }
    }
}

/// Which controller the agents run (`--controller`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "snake_case")]
pub enum ControllerKind {
    /// The thesis's weighted-potential MPC; the leader moves at u_N regardless.
    #[default]
    Mpc,
    /// The gradient controller of the thesis's reference 2, with its input bounds; the
    /// leader obeys the same bounds.
    Gradient,
}

impl ControllerKind {
    /// The name used in records and on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Mpc => "mpc",
            Self::Gradient => "gradient",
        }
    }
}

/// How one run goes, besides its scenario: written to `world.json` under `run` and sent to
/// every agent. The field names are those of the command line's flags.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunPlan {
    /// Update order of one step (`--update`).
    pub update: UpdateMode,
    /// Where the agents run (`--mode`).
    pub mode: Mode,
    /// How long the world waits for an agent's input in one step, processes mode (ms).
    pub deadline_ms: u64,
    /// SIGKILLs of agent processes (`--kill`, `--chaos`).
    #[serde(default)]
    pub kills: Vec<Kill>,
    /// Stalls and corrupt inputs the agents inject into themselves (`--stall`, `--corrupt`,
    /// `--chaos`).
    #[serde(default)]
    pub faults: Vec<FaultPlan>,
    /// What happens to an agent whose process died (`--on-fault`).
    pub on_fault: FaultPolicy,
    /// With `--on-fault restart`: how long simulated time waits for a restarted agent to
    /// answer the step it died in (`--restart-hold-ms`, ms from the restart); `None`, the
    /// default, lets that step go on without it. Absent from older `world.json` files.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub restart_hold_ms: Option<u64>,
    /// Whether followers write every MPC problem they solve (`--dump-problems`).
    #[serde(default)]
    pub dump_problems: bool,
    /// The controller (`--controller`).
    #[serde(default)]
    pub controller: ControllerKind,
    /// The follower's MPC settings (not on the command line: the defaults unless a tool sets
    /// them).
    #[serde(default)]
    pub solver: SolverSettings,
    /// The commands started in place of `tether-agent` (`tether-leader`) for their ids
    /// (`--agent ID=COMMAND`), each as its words; absent when none.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub commands: BTreeMap<AgentId, Vec<String>>,
    /// The world on the clock (`--pace-ms`, `--late`); `None`, the default: it waits for
    /// every answer.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pace: Option<Pace>,
    /// Agents slowed (`--slow`); absent when none.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub slow: Vec<Slow>,
}

impl Default for RunPlan {
    /// The command line's defaults: processes, simultaneous, the MPC, a 5 s deadline, no
    /// faults, dead agents frozen.
    fn default() -> Self {
        Self {
            update: UpdateMode::default(),
            mode: Mode::default(),
            deadline_ms: 5000,
            kills: Vec::new(),
            faults: Vec::new(),
            on_fault: FaultPolicy::default(),
            restart_hold_ms: None,
            dump_problems: false,
            controller: ControllerKind::default(),
            solver: SolverSettings::default(),
            commands: BTreeMap::new(),
            pace: None,
            slow: Vec::new(),
        }
    }
}

/// A plan that cannot be run.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PlanError {
    /// Faults are injected into processes; the in-process engine has none.
    #[error("--kill, --stall, --corrupt and --chaos need --mode processes")]
    FaultsNeedProcesses,
    /// Only a restarted agent can be waited for.
    #[error(
        "--restart-hold-ms {0} needs --on-fault restart (only a restarted agent can be waited for)"
    )]
    HoldNeedsRestart(u64),
    /// Only the MPC solves problems to dump.
    #[error("--dump-problems dumps MPC problems: the gradient controller solves none")]
    DumpNeedsMpc,
    /// The \[2\] baseline moves point masses: it has no adaptation to a body (decision 14).
    #[error("--controller gradient (the [2] baseline) moves point masses only: it has no adaptation to dynamics = \"{model}\"; use dynamics = \"single\" or --controller mpc")]
    BaselineNeedsPointMass {
        /// The scenario's model (`dynamics`).
        model: &'static str,
    },
    /// Commands start processes; the in-process engine has none.
    #[error("--agent {0}=... (or the scenario's [agents] table): commands start agent processes, so they need --mode processes")]
    CommandsNeedProcesses(AgentId),
    /// A command for an agent the run does not have.
    #[error("--agent {agent}=...: no agent {agent} in this run (ids 1..={agents})")]
    NoCommandAgent {
        /// The id given.
        agent: AgentId,
        /// Number of agents N in the run, the leader included.
        agents: usize,
    },
    /// An agent's command without a program.
    #[error("--agent {0}=: the command is empty")]
    EmptyCommand(AgentId),
    /// A solver setting out of its range.
    #[error(transparent)]
    Solver(#[from] SettingsError),
    /// A pace or a slowdown that cannot be run.
    #[error(transparent)]
    Pace(#[from] PaceError),
    /// A fault names an agent the run does not have.
    #[error("--{flag} {agent}@{step}: no agent {agent} in this run (ids 1..={agents})")]
    NoSuchAgent {
        /// The flag that asked for it (`kill`, `stall`, `corrupt`).
        flag: &'static str,
        /// The agent id the flag named.
        agent: AgentId,
        /// The step the flag named.
        step: u64,
        /// Number of agents N in the run, the leader included.
        agents: usize,
    },
}

impl RunPlan {
    /// The per-step deadline of processes mode.
    pub fn deadline(&self) -> Duration {
        Duration::from_millis(self.deadline_ms)
    }

    /// How long a step waits for an agent restarted in it (`--restart-hold-ms`), if it does.
    pub fn restart_hold(&self) -> Option<Duration> {
        self.restart_hold_ms.map(Duration::from_millis)
    }

    /// Whether any fault is planned.
    pub fn has_faults(&self) -> bool {
        !self.kills.is_empty() || !self.faults.is_empty()
    }

    /// The faults agent `id` injects into itself.
    pub fn faults_of(&self, id: AgentId) -> Vec<FaultPlan> {
        self.faults
            .iter()
            .filter(|f| f.agent == id)
            .copied()
            .collect()
    }

    /// Checks that the plan's controller can drive bodies of `dynamics`: the \[2\] baseline
    /// (`--controller gradient`) only the thesis's point mass (decision 14: its inputs are
    /// displacements bounded per step, with no reading for an acceleration or a heading).
    pub fn check_dynamics(&self, dynamics: &crate::Dynamics) -> Result<(), PlanError> {
        if self.controller == ControllerKind::Gradient && !dynamics.is_single() {
            return Err(PlanError::BaselineNeedsPointMass {
                model: dynamics.model.as_str(),
            });
        }
        Ok(())
    }

    /// Checks that the plan can run a flock of `agents`: faults only in processes mode and
    /// on agents that exist, a restart hold only with restarts, problem dumps only from the
    /// MPC.
    pub fn validate(&self, agents: usize) -> Result<(), PlanError> {
        self.solver.validate()?;
        if self.mode == Mode::Inprocess && self.has_faults() {
            return Err(PlanError::FaultsNeedProcesses);
        }
        if let Some(ms) = self.restart_hold_ms {
            if self.on_fault != FaultPolicy::Restart {
                return Err(PlanError::HoldNeedsRestart(ms));
            }
        }
        if self.dump_problems && self.controller == ControllerKind::Gradient {
            return Err(PlanError::DumpNeedsMpc);
        }
        self.validate_commands(agents)?;
        self.validate_pace(agents, false)?;
        let named = self
            .kills
            .iter()
            .map(|k| ("kill", k.agent, k.step))
            .chain(self.faults.iter().map(|f| (f.kind.flag(), f.agent, f.step)));
        for (flag, agent, step) in named {
            if agent == 0 || agent as usize > agents {
                return Err(PlanError::NoSuchAgent {
                    flag,
                    agent,
                    step,
                    agents,
                });
            }
        }
        Ok(())
    }

    /// Checks the commands of `--agent`: in processes mode, non-empty, for agents that exist.
    fn validate_commands(&self, agents: usize) -> Result<(), PlanError> {
        for (&id, words) in &self.commands {
            if self.mode == Mode::Inprocess {
                return Err(PlanError::CommandsNeedProcesses(id));
            }
            if words.is_empty() {
                return Err(PlanError::EmptyCommand(id));
            }
            if id == 0 || id as usize > agents {
                return Err(PlanError::NoCommandAgent { agent: id, agents });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_recorded_plan_round_trips_and_old_records_still_read() {
        let mut plan = RunPlan {
            mode: Mode::Inprocess,
            update: UpdateMode::Sequential,
            controller: ControllerKind::Gradient,
            ..RunPlan::default()
        };
        plan.kills.push(Kill { agent: 2, step: 20 });
        plan.faults.push(FaultPlan {
            agent: 3,
            step: 30,
            kind: PlannedFault::Stall { ms: 800 },
        });
        let json = serde_json::to_string(&plan).unwrap();
        assert!(json.contains(r#""kills":[[2,20]]"#), "{json}");
        assert_eq!(serde_json::from_str::<RunPlan>(&json).unwrap(), plan);
        // a world.json written before the plan had a type: no solver, strings everywhere
        let old = r#"{"update":"simultaneous","mode":"processes","deadline_ms":300,
            "kills":[[2,20]],"faults":[],"on_fault":"restart","dump_problems":false,
            "controller":"mpc"}"#;
        let read: RunPlan = serde_json::from_str(old).unwrap();
        assert_eq!(read.on_fault, FaultPolicy::Restart);
        assert_eq!(read.restart_hold(), None, "no hold before there was one");
        assert_eq!(read.solver, SolverSettings::default());
        assert!(
            !json.contains("restart_hold_ms"),
            "a plan without a hold writes none"
        );
        let held = RunPlan {
            on_fault: FaultPolicy::Restart,
            restart_hold_ms: Some(2500),
            ..RunPlan::default()
        };
        let json = serde_json::to_string(&held).unwrap();
        assert!(json.contains(r#""restart_hold_ms":2500"#), "{json}");
        let back: RunPlan = serde_json::from_str(&json).unwrap();
        assert_eq!(back.restart_hold(), Some(Duration::from_millis(2500)));
        assert!(serde_json::from_str::<RunPlan>(&old.replace("mpc", "pid")).is_err());
    }

    #[test]
    fn validation_names_the_flag_and_the_agent() {
        let mut plan = RunPlan::default();
        plan.faults.push(FaultPlan {
            agent: 6,
            step: 40,
            kind: PlannedFault::Corrupt,
        });
        assert_eq!(
            plan.validate(5).unwrap_err().to_string(),
            "--corrupt 6@40: no agent 6 in this run (ids 1..=5)"
        );
        plan.faults[0].agent = 5;
        assert_eq!(plan.validate(5), Ok(()));
        plan.mode = Mode::Inprocess;
        assert_eq!(plan.validate(5), Err(PlanError::FaultsNeedProcesses));
        let dump = RunPlan {
            dump_problems: true,
            controller: ControllerKind::Gradient,
            ..RunPlan::default()
        };
        assert_eq!(dump.validate(5), Err(PlanError::DumpNeedsMpc));
        let body = crate::Dynamics {
            model: crate::Model::Unicycle,
            ..Default::default()
        };
        let e = dump.check_dynamics(&body).unwrap_err().to_string();
        assert!(e.contains("dynamics = \"unicycle\""), "{e}");
        assert_eq!(dump.check_dynamics(&Default::default()), Ok(()));
        assert_eq!(RunPlan::default().check_dynamics(&body), Ok(()));
        let mut hold = RunPlan {
            restart_hold_ms: Some(400),
            ..RunPlan::default()
        };
        assert_eq!(
            hold.validate(5).unwrap_err().to_string(),
            "--restart-hold-ms 400 needs --on-fault restart (only a restarted agent can be waited for)"
        );
        hold.on_fault = FaultPolicy::Restart;
        assert_eq!(hold.validate(5), Ok(()));
    }
}
