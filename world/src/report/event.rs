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
    /// Inputs under an agent's key (over Zenoh) that did not carry the ticket it was given
    /// when it joined: another session's, forged; never applied.
    Forged {
        /// The step k during which they arrived.
        step: u64,
        /// The agent whose key they came on.
        agent: AgentId,
        /// How many.
        count: u64,
        /// The sessions they said they came from (their word only; each once, at most 8).
        sessions: Vec<String>,
    },
    /// Views an agent refused (not its ticket, or undecodable), as its next input said.
    RefusedViews {
        /// The step of that input.
        step: u64,
        /// The agent.
        agent: AgentId,
        /// How many since its last input.
        count: u64,
    },
    /// Messages on the input keys of ids that do not come over Zenoh in this run (a flood on
    /// ids not in it): counted and dropped as they came.
    Stray {
        /// The step k during which they were counted.
        step: u64,
        /// How many since the last count.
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
