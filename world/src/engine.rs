//! The world loop: sense, decide, apply `x(k+1) = x(k) + u(k)` (3.1), measure, judge.
//!
//! The loop is the same whether the agents run in this process ([`InProcess`]) or as
//! processes (the runtime's flock): it only sees a [`Flock`], which turns views into
//! decisions. Under `UpdateMode::Simultaneous` every agent gets its step-k view and all
//! inputs are applied at once; under `Sequential` the followers go in id order, each seeing
//! the new positions of lower ids, then the leader (DESIGN decision 1).

use crate::metrics::GroundTruth;
use crate::outcome::{Outcome, Referee};
use crate::scenario::Scenario;
use crate::sensing::Sensors;
use serde::Serialize;
use tether_agent::BuildError;
use tether_common::ipc::monotonic_ns;
use tether_common::plan::{Detection, FaultKind, Injection};
use tether_common::{AgentId, Briefing, Controller, Decision, SolveStatus, UpdateMode, Vec2, View};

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
    /// A new process was started for the agent, with fresh controller state.
    Restart,
}

/// Why an agent gave no usable decision at a step.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AgentFault {
    /// What happened.
    pub kind: FaultKind,
    /// The particulars.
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
    /// A new fault.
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

/// The timestamps of one agent's step, every one from `CLOCK_MONOTONIC` (ns, shared by every
/// process of the machine), in order: the world sent the view, the agent received it, its
/// solve started, its solve ended, it sent the input, the world received it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Hops {
    /// Agent id.
    pub agent: AgentId,
    /// Step.
    pub step: u64,
    /// The six stamps in order.
    pub ns: [u64; 6],
}

/// The agents, wherever they run.
pub trait Flock {
    /// Hands each view to its agent (`view.agent`) and returns their replies in the same
    /// order. All views are of the same step.
    fn decide(&mut self, views: &[View]) -> Vec<Reply>;

    /// The timestamps of the replies given since the last call.
    fn take_hops(&mut self) -> Vec<Hops> {
        Vec::new()
    }

    /// Events of the flock's own since the last call (an agent that rejoined).
    fn take_events(&mut self) -> Vec<Event> {
        Vec::new()
    }
}

/// The controllers of a run, called directly: the in-process engine.
pub struct InProcess {
    controllers: Vec<Box<dyn Controller>>,
    hops: Vec<Hops>,
}

impl InProcess {
    /// Every agent of `briefing`, built as the agent processes build theirs: followers
    /// 1..N-1 by [`tether_agent::build`], the leader N by [`tether_leader::build`].
    pub fn new(briefing: &Briefing) -> Result<Self, BuildError> {
        let controllers = (1..=briefing.agents as AgentId)
            .map(|id| {
                if id == briefing.leader() {
                    Ok(tether_leader::build(briefing))
                } else {
                    tether_agent::build(id, briefing)
                }
            })
            .collect::<Result<_, _>>()?;
        Ok(Self {
            controllers,
            hops: Vec::new(),
        })
    }
}

impl Flock for InProcess {
    fn decide(&mut self, views: &[View]) -> Vec<Reply> {
        views
            .iter()
            .map(|v| {
                // No transport: sent = received = solve start, solve end = sent back = received.
                let start = monotonic_ns();
                let d = self.controllers[v.agent as usize - 1].decide(v);
                let end = monotonic_ns();
                self.hops.push(Hops {
                    agent: v.agent,
                    step: v.step,
                    ns: [start, start, start, end, end, end],
                });
                Ok(d)
            })
            .collect()
    }

    fn take_hops(&mut self) -> Vec<Hops> {
        std::mem::take(&mut self.hops)
    }
}

/// What one agent did at one step.
#[derive(Debug, Clone, PartialEq)]
pub struct AgentStep {
    /// Its id.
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
    /// k.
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
    /// Each agent's hops.
    pub hops: Vec<Hops>,
}

/// Something worth noting in `events.jsonl`.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Event {
    /// An agent deactivated its link to `other` (triplet rules).
    LinkDeactivated {
        /// Step.
        step: u64,
        /// The agent.
        agent: AgentId,
        /// The neighbour.
        other: AgentId,
    },
    /// An agent reactivated a link it had deactivated.
    LinkReactivated {
        /// Step.
        step: u64,
        /// The agent.
        agent: AgentId,
        /// The neighbour.
        other: AgentId,
    },
    /// A deadlock step of one agent: no safe input existed.
    Fallback {
        /// Step.
        step: u64,
        /// The agent.
        agent: AgentId,
    },
    /// A fault of one agent.
    Fault {
        /// Step.
        step: u64,
        /// The agent.
        agent: AgentId,
        /// The fault (its own `kind`, `detail`, `detected_by`, `action`).
        fault: AgentFault,
    },
    /// A fault was injected (`--kill`, `--stall`, `--corrupt`, `--chaos`).
    Injected {
        /// Step.
        step: u64,
        /// The agent.
        agent: AgentId,
        /// What was injected.
        fault: Injection,
    },
    /// Messages from an agent that were not the input asked for (another step, another id, a
    /// second answer): thrown away, never applied.
    Rejected {
        /// Step.
        step: u64,
        /// The agent whose input service carried them.
        agent: AgentId,
        /// How many.
        count: u64,
    },
    /// A restarted agent answered again.
    Rejoined {
        /// The step it answered.
        step: u64,
        /// The agent.
        agent: AgentId,
    },
    /// The run ended.
    End {
        /// Step.
        step: u64,
        /// How.
        outcome: Outcome,
    },
}

/// Receives the run as it happens (the run folder, a test).
pub trait Sink {
    /// One step (called before the next one starts).
    fn step(&mut self, record: &StepRecord);
    /// One event.
    fn event(&mut self, event: &Event);
}

/// A sink that keeps everything in memory.
#[derive(Debug, Default, Clone)]
pub struct Memory {
    /// Every step.
    pub steps: Vec<StepRecord>,
    /// Every event.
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
    /// The outcome.
    pub outcome: Outcome,
    /// The step of the final state (steps to reach, for `reached`).
    pub steps: u64,
}

/// A flock whose decide calls are timed.
struct Timed<'f> {
    flock: &'f mut dyn Flock,
    ns: u64,
}

impl Flock for Timed<'_> {
    fn decide(&mut self, views: &[View]) -> Vec<Reply> {
        let start = monotonic_ns();
        let _span = tracing::debug_span!("decide", agents = views.len()).entered();
        let replies = self.flock.decide(views);
        self.ns += monotonic_ns() - start;
        replies
    }
}

/// The world: ground truth and the lockstep loop.
pub struct World<'s> {
    scenario: &'s Scenario,
    update: UpdateMode,
    positions: Vec<Vec2>,
    /// Each agent's displacement since its previous view (its odometry).
    moved: Vec<Vec2>,
    present: Vec<bool>,
    inactive: Vec<Vec<AgentId>>,
    referee: Referee,
    step: u64,
}

impl<'s> World<'s> {
    /// The world of `scenario` at its initial state.
    pub fn new(scenario: &'s Scenario, update: UpdateMode) -> Self {
        let n = scenario.agents();
        Self {
            scenario,
            update,
            positions: scenario.initial.clone(),
            moved: vec![Vec2::zeros(); n],
            present: vec![true; n],
            inactive: vec![Vec::new(); n],
            referee: Referee::new(n),
            step: 0,
        }
    }

    /// Current positions, index = id - 1.
    pub fn positions(&self) -> &[Vec2] {
        &self.positions
    }

    fn truth(&self) -> GroundTruth {
        GroundTruth::measure_present(
            &self.scenario.params,
            &self.scenario.obstacles,
            &self.positions,
            &self.present,
        )
    }

    fn view(&self, id: AgentId) -> View {
        let i = id as usize - 1;
        Sensors::new(&self.scenario.params, &self.scenario.obstacles).view(
            self.step,
            id,
            &self.positions,
            &self.present,
            self.moved[i],
            id == self.scenario.leader(),
        )
    }

    fn leader_arrived(&self) -> bool {
        let leader = self.scenario.agents() - 1;
        (self.positions[leader] - self.scenario.target).norm() < 1e-9
    }

    /// Runs to the end, or until `stop` says so (checked between steps).
    pub fn run(
        &mut self,
        flock: &mut dyn Flock,
        sink: &mut dyn Sink,
        stop: &dyn Fn() -> bool,
    ) -> RunEnd {
        loop {
            // The step's clock includes the ground truth and the referee's verdict.
            let started_ns = monotonic_ns();
            let _step = tracing::debug_span!("step", k = self.step).entered();
            let truth = self.truth();
            let verdict = self.referee.judge(
                self.scenario,
                self.step,
                &self.positions,
                &self.present,
                &truth,
                self.leader_arrived(),
            );
            let verdict = verdict.or_else(|| stop().then_some(Outcome::Interrupted));
            if let Some(outcome) = verdict {
                let agents = self
                    .ids()
                    .map(|id| self.idle(id, SolveStatus::Frozen))
                    .collect();
                sink.step(&StepRecord {
                    step: self.step,
                    agents,
                    truth,
                    last: true,
                    timing: None,
                });
                sink.event(&Event::End {
                    step: self.step,
                    outcome,
                });
                return RunEnd {
                    outcome,
                    steps: self.step,
                };
            }
            let mut timed = Timed { flock, ns: 0 };
            let agents = match self.update {
                UpdateMode::Simultaneous => self.step_simultaneous(&mut timed),
                UpdateMode::Sequential => self.step_sequential(&mut timed),
            };
            let timing = StepTiming {
                started_ns,
                applied_ns: monotonic_ns(),
                flock_ns: timed.ns,
                hops: timed.flock.take_hops(),
            };
            self.note(&agents, sink);
            let inputs: Vec<Option<(Vec2, SolveStatus)>> = (1..=self.scenario.agents() as AgentId)
                .map(|id| {
                    agents
                        .iter()
                        .find(|a| a.id == id)
                        .map(|a| (a.input, a.status))
                })
                .collect();
            self.referee.observe(self.scenario, &inputs);
            let removed: Vec<AgentId> = agents
                .iter()
                .filter(|a| {
                    a.fault
                        .as_ref()
                        .is_some_and(|f| f.action == FaultAction::Remove)
                })
                .map(|a| a.id)
                .collect();
            sink.step(&StepRecord {
                step: self.step,
                agents,
                truth,
                last: false,
                timing: Some(timing),
            });
            for e in timed.flock.take_events() {
                sink.event(&e);
            }
            for id in removed {
                self.present[id as usize - 1] = false;
            }
            self.step += 1;
        }
    }

    fn ids(&self) -> impl Iterator<Item = AgentId> + '_ {
        (1..=self.scenario.agents() as AgentId).filter(|&id| self.present[id as usize - 1])
    }

    fn idle(&self, id: AgentId, status: SolveStatus) -> AgentStep {
        AgentStep {
            id,
            position: self.positions[id as usize - 1],
            input: Vec2::zeros(),
            status,
            decision: None,
            fault: None,
        }
    }

    /// Applies one reply to agent `id`; returns its record.
    fn apply(&mut self, id: AgentId, position: Vec2, reply: Reply) -> AgentStep {
        let i = id as usize - 1;
        // An input is applied only when finite and within the sensing range: no agent can
        // move further than it sees in one step. Anything else is quarantined.
        let limit = self.scenario.params.d_s;
        let (input, status, decision, fault) = match reply {
            Ok(d) if d.input.iter().all(|c| c.is_finite()) && d.input.norm() <= limit => {
                (d.input, d.status, Some(d), None)
            }
            Ok(d) => {
                let detail = format!(
                    "input ({}, {}) is not finite or longer than D_s = {limit}",
                    d.input.x, d.input.y
                );
                let fault = AgentFault::new(
                    FaultKind::InvalidInput,
                    detail,
                    Detection::InputCheck,
                    FaultAction::Skip,
                );
                (Vec2::zeros(), SolveStatus::Frozen, Some(d), Some(fault))
            }
            Err(fault) => (Vec2::zeros(), SolveStatus::Frozen, None, Some(fault)),
        };
        self.positions[i] += input;
        self.moved[i] = input;
        AgentStep {
            id,
            position,
            input,
            status,
            decision,
            fault,
        }
    }

    fn step_simultaneous(&mut self, flock: &mut dyn Flock) -> Vec<AgentStep> {
        let ids: Vec<AgentId> = self.ids().collect();
        let views: Vec<View> = ids.iter().map(|&id| self.view(id)).collect();
        let replies = flock.decide(&views);
        let start = self.positions.clone();
        ids.into_iter()
            .zip(replies)
            .map(|(id, r)| self.apply(id, start[id as usize - 1], r))
            .collect()
    }

    fn step_sequential(&mut self, flock: &mut dyn Flock) -> Vec<AgentStep> {
        // followers in id order, then the leader (the leader is N, the highest id)
        let ids: Vec<AgentId> = self.ids().collect();
        let start = self.positions.clone();
        let mut out = Vec::with_capacity(ids.len());
        for id in ids {
            let view = self.view(id);
            let reply = flock
                .decide(std::slice::from_ref(&view))
                .pop()
                .unwrap_or_else(|| {
                    Err(AgentFault::new(
                        FaultKind::NoReply,
                        "the flock returned nothing",
                        Detection::Flock,
                        FaultAction::Skip,
                    ))
                });
            out.push(self.apply(id, start[id as usize - 1], reply));
        }
        out
    }

    fn note(&mut self, agents: &[AgentStep], sink: &mut dyn Sink) {
        for a in agents {
            let i = a.id as usize - 1;
            if let Some(fault) = a.fault.as_ref().filter(|f| !f.ongoing) {
                sink.event(&Event::Fault {
                    step: self.step,
                    agent: a.id,
                    fault: fault.clone(),
                });
            }
            let Some(d) = &a.decision else { continue };
            if d.status == SolveStatus::Fallback {
                sink.event(&Event::Fallback {
                    step: self.step,
                    agent: a.id,
                });
            }
            for &other in d
                .inactive_links
                .iter()
                .filter(|o| !self.inactive[i].contains(o))
            {
                sink.event(&Event::LinkDeactivated {
                    step: self.step,
                    agent: a.id,
                    other,
                });
            }
            for &other in self.inactive[i]
                .iter()
                .filter(|o| !d.inactive_links.contains(o))
            {
                sink.event(&Event::LinkReactivated {
                    step: self.step,
                    agent: a.id,
                    other,
                });
            }
            self.inactive[i] = d.inactive_links.clone();
        }
    }
}
