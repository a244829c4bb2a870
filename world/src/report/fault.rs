//! An agent's answer to a view: a decision, or the fault that stopped it ([`AgentFault`])
//! and what the world did about it ([`FaultAction`]).

use serde::Serialize;
use tether_common::plan::{Detection, FaultKind};
use tether_common::Decision;

/// What the world did about a fault.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FaultAction {
    /// Nothing applied at this step; the agent goes on (a missed deadline, an invalid input).
    Skip,
    /// The agent is frozen where it is for the rest of the run; others still sense it.
    Freeze,
    /// The agent is taken out of the world.
    Remove,
    /// A new process was started for the agent, with fresh controller state (or, with a
    /// restart hold, caught up on its predecessor's views: see `processes`).
    Restart,
}

/// Why an agent gave no usable decision at a step.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AgentFault {
    /// The kind of fault (a missed deadline, a dead process, an invalid input, ...).
    pub kind: FaultKind,
    /// The fault in words, e.g. the error that revealed it.
    pub detail: String,
    /// How it was found out.
    pub detected_by: Detection,
    /// What the world did.
    pub action: FaultAction,
    /// The continuation of a fault already recorded (a frozen agent's later steps): not
    /// recorded again.
    #[serde(skip)]
    pub ongoing: bool,
}

impl AgentFault {
    /// A fault first seen at this step (not `ongoing`).
    pub fn new(
        kind: FaultKind,
        detail: impl Into<String>,
        detected_by: Detection,
        action: FaultAction,
    ) -> Self {
        Self {
            kind,
            detail: detail.into(),
            detected_by,
            action,
            ongoing: false,
        }
    }

    /// A frozen agent's later steps.
    pub fn frozen() -> Self {
        Self {
            ongoing: true,
            ..Self::new(
                FaultKind::Frozen,
                "frozen by an earlier fault",
                Detection::EarlierFault,
                FaultAction::Freeze,
            )
        }
    }
}

/// One agent's answer to a view.
pub type Reply = Result<Decision, AgentFault>;
