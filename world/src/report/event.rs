//! What is worth noting in `events.jsonl` ([`Event`]).

use super::fault::AgentFault;
use crate::outcome::Outcome;
use serde::Serialize;
use tether_common::plan::Injection;
use tether_common::AgentId;

/// Something worth noting in `events.jsonl`.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Event {
    /// An agent deactivated its link to `other` (triplet rules).
    LinkDeactivated {
        /// The step k at which the link was deactivated.
        step: u64,
        /// The follower that deactivated it.
        agent: AgentId,
        /// The neighbour `j` at the link's other end.
        other: AgentId,
    },
    /// An agent reactivated a link it had deactivated.
    LinkReactivated {
        /// The step k at which the link was reactivated.
        step: u64,
        /// The follower that reactivated it.
        agent: AgentId,
        /// The neighbour `j` at the link's other end.
        other: AgentId,
    },
    /// A deadlock step of one agent: no safe input existed.
    Fallback {
        /// The deadlock step k.
        step: u64,
        /// The agent that found no safe input.
        agent: AgentId,
    },
    /// A fault of one agent.
    Fault {
        /// The step k at which the fault occurred.
        step: u64,
        /// The faulty agent.
        agent: AgentId,
        /// The fault (its own `kind`, `detail`, `detected_by`, `action`).
        fault: AgentFault,
    },
    /// A fault was injected (`--kill`, `--stall`, `--corrupt`, `--chaos`).
    Injected {
        /// The step k at which it was injected.
        step: u64,
        /// The agent it was injected into.
        agent: AgentId,
        /// What was injected.
        fault: Injection,
    },
    /// Messages from an agent that were not the input asked for (another step, another id, a
    /// second answer): thrown away, never applied.
    Rejected {
        /// The step k during which the messages arrived.
        step: u64,
        /// The agent whose input service carried them.
        agent: AgentId,
        /// How many messages were thrown away.
        count: u64,
    },
    /// A restarted agent answered again.
    Rejoined {
        /// The step it answered.
        step: u64,
        /// The restarted agent.
        agent: AgentId,
    },
    /// The run ended.
    End {
        /// The step k of the final state.
        step: u64,
        /// How the run ended.
        outcome: Outcome,
    },
}
