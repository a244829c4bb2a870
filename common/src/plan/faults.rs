//! Faults: the ones a run plans (`--kill`, `--stall`, `--corrupt`, `--chaos`), what the world
//! does with an agent that died (`--on-fault`), and the names the records give to what
//! happened and how it was found out.

use crate::AgentId;
use serde::{Deserialize, Serialize};

/// A SIGKILL of agent `agent`'s process at the start of step `step` (`--kill ID@STEP`).
/// Recorded as `[agent, step]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(from = "(AgentId, u64)", into = "(AgentId, u64)")]
pub struct Kill {
    /// The agent whose process is killed.
    pub agent: AgentId,
    /// The step at whose start it is killed.
    pub step: u64,
}

impl From<(AgentId, u64)> for Kill {
    fn from((agent, step): (AgentId, u64)) -> Self {
        Self { agent, step }
    }
}

impl From<Kill> for (AgentId, u64) {
    fn from(k: Kill) -> Self {
        (k.agent, k.step)
    }
}

/// A fault an agent injects into itself at one step (`--stall`, `--corrupt`, `--chaos`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct FaultPlan {
    /// The agent that misbehaves.
    pub agent: AgentId,
    /// The step whose view it misbehaves on.
    pub step: u64,
    /// What it does at that step: stall, or answer with a non-finite input.
    pub kind: PlannedFault,
}

/// What a planned fault does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum PlannedFault {
    /// Stop answering for `ms` milliseconds before answering this step's view.
    Stall {
        /// How long the agent sleeps before it answers (ms).
        ms: u64,
    },
    /// Answer this step with a non-finite input.
    Corrupt,
}

impl PlannedFault {
    /// The flag that plans it, without its dashes.
    pub fn flag(self) -> &'static str {
        match self {
            Self::Stall { .. } => "stall",
            Self::Corrupt => "corrupt",
        }
    }

    /// What the records call it once injected.
    pub fn injection(self) -> Injection {
        match self {
            Self::Stall { .. } => Injection::Stall,
            Self::Corrupt => Injection::Corrupt,
        }
    }
}

/// An injected fault as `events.jsonl` names it (event `injected`, field `fault`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Injection {
    /// The world sent SIGKILL to the agent's process.
    Kill,
    /// The agent stalled on purpose.
    Stall,
    /// The agent answered with a non-finite input on purpose.
    Corrupt,
    /// The agent takes a multiple of its decision time before it answers, all run long
    /// (`--slow`; recorded at step 0).
    Slow,
}

/// What happens to an agent whose process died (`--on-fault`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum FaultPolicy {
    /// Its body stays where it is, sensed by the others, with no input (the default).
    #[default]
    Freeze,
    /// It is taken out of the world.
    Remove,
    /// A new process is started for its id, with fresh controller state. By default the
    /// step it died in goes on without it, as a real robot's would, and it answers again
    /// from the next step; with a hold (`RunPlan::restart_hold_ms`) simulated time waits,
    /// up to the hold, for the new process to answer that same step.
    Restart,
}

impl FaultPolicy {
    /// The name used in records and on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Freeze => "freeze",
            Self::Remove => "remove",
            Self::Restart => "restart",
        }
    }
}

/// Why an agent gave no usable decision at a step (field `kind` of a fault record).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FaultKind {
    /// No input arrived before the step's deadline; the agent is still alive.
    MissedDeadline,
    /// The agent's process is gone.
    Dead,
    /// The input arrived but failed the checks (non-finite, wrong counts).
    InvalidInput,
    /// The transport itself failed while serving the agent.
    Ipc,
    /// The agent stays frozen by an earlier fault (never recorded again).
    Frozen,
    /// The flock gave no reply for the agent at all.
    NoReply,
}

/// How a fault was found out (field `detected_by` of a fault record).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Detection {
    /// The step's deadline passed.
    #[serde(rename = "deadline")]
    Deadline,
    /// `waitpid` on a child process of the world.
    #[serde(rename = "waitpid")]
    Waitpid,
    /// iceoryx2's list of dead nodes, for agents the world did not start.
    #[serde(rename = "iceoryx2 dead-node list")]
    DeadNodeList,
    /// Zenoh's liveliness: the token of an agent connected over Zenoh went (its process
    /// died, or its link was cut or frozen past the lease).
    #[serde(rename = "liveliness")]
    Liveliness,
    /// A Zenoh call that failed.
    #[serde(rename = "zenoh")]
    Zenoh,
    /// The world's checks of a received input.
    #[serde(rename = "input check")]
    InputCheck,
    /// An iceoryx2 call that failed.
    #[serde(rename = "iceoryx2")]
    Iceoryx2,
    /// The flock's own bookkeeping.
    #[serde(rename = "flock")]
    Flock,
    /// A fault recorded at an earlier step.
    #[serde(rename = "earlier fault")]
    EarlierFault,
}
