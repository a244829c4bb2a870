//! What the world loop reports as it runs: each step's record, the events worth noting in
//! `events.jsonl`, and the [`Sink`] that receives them (the run folder, a sweep, a test).

use super::metrics::GroundTruth;
use super::outcome::Outcome;
use crate::flock::{AgentFault, Hops};
use serde::Serialize;
use tether_common::plan::Injection;
use tether_common::{AgentId, Decision, SolveStatus, Vec2};

/// What one agent did at one step.
#[derive(Debug, Clone, PartialEq)]
pub struct AgentStep {
    /// The agent's id (the leader is N).
    pub id: AgentId,
    /// Its position at the start of the step, `x(k)`.
    pub position: Vec2,
    /// The input applied, `u(k)` (zero when none was).
    pub input: Vec2,
    /// How its decision ended (`frozen` when none was applied).
    pub status: SolveStatus,
    /// Its decision, if it gave one.
    pub decision: Option<Decision>,
    /// Its fault at this step, if any.
    pub fault: Option<AgentFault>,
}

/// One step of a run: the state `x(k)` with its ground truth, and what every agent in the
/// world did. The last record of a run holds the final state and no decisions.
#[derive(Debug, Clone, PartialEq)]
pub struct StepRecord {
    /// The step k whose state `x(k)` this is.
    pub step: u64,
    /// One entry per agent in the world, by id.
    pub agents: Vec<AgentStep>,
    /// Ground truth of `x(k)`.
    pub truth: GroundTruth,
    /// Whether this is the final state (no decisions were taken at it).
    pub last: bool,
    /// When the step's parts happened (none for the final state).
    pub timing: Option<StepTiming>,
}

/// The world's own timestamps of one step (`CLOCK_MONOTONIC`, ns) and the agents' hops.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StepTiming {
    /// The step started (before sensing).
    pub started_ns: u64,
    /// Every input of the step was applied.
    pub applied_ns: u64,
    /// Time spent waiting for the flock's decisions (ns).
    pub flock_ns: u64,
    /// The timestamps of each agent that answered, from view sent to input received.
    pub hops: Vec<Hops>,
}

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

/// Receives the run as it happens (the run folder, a test).
pub trait Sink {
    /// One step (called before the next one starts).
    fn step(&mut self, record: &StepRecord);
    /// One event, as it happens.
    fn event(&mut self, event: &Event);
}

/// A sink that keeps everything in memory.
#[derive(Debug, Default, Clone)]
pub struct Memory {
    /// Every step record, in order.
    pub steps: Vec<StepRecord>,
    /// Every event, in the order reported.
    pub events: Vec<Event>,
}

impl Sink for Memory {
    fn step(&mut self, record: &StepRecord) {
        self.steps.push(record.clone());
    }
    fn event(&mut self, event: &Event) {
        self.events.push(event.clone());
    }
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
pub struct RunEnd {
    /// Why the run stopped (`reached`, `collision`, `deadlock`, ...).
    pub outcome: Outcome,
    /// The step of the final state (steps to reach, for `reached`).
    pub steps: u64,
}
