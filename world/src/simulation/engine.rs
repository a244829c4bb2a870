//! The world loop: sense, decide, apply `x(k+1) = x(k) + u(k)` (3.1) (or the exact step of
//! the scenario's motion model, [`tether_common::dynamics::step`]), measure, judge.
//!
//! The loop is the same whether the agents run in this process
//! ([`InProcess`](crate::flock::InProcess)) or as processes (the runtime's flock): it only
//! sees a [`Flock`], which turns views into decisions. Under `UpdateMode::Simultaneous`
//! every agent gets its step-k view and all inputs are applied at once; under `Sequential`
//! the followers go in id order, each seeing the new positions of lower ids, then the leader
//! (decision 1 in docs/decisions.md).

use crate::flock::{Flock, Pipelined};
use crate::imperfection::actuation::Motors;
use crate::imperfection::delay::ViewDelay;
use crate::imperfection::sensing;
use crate::outcome::RunEnd;
use crate::outcome::{Outcome, Referee};
use crate::report::{AgentFault, BodyStep, FaultAction, Reply};
use crate::report::{AgentStep, Event, Sink, StepRecord, StepTiming};
use crate::scenario::Scenario;
use crate::sensing::index::AgentIndex;
use crate::sensing::Sensors;
use crate::truth::GroundTruth;
use tether_common::dynamics::{self, BodyState};
use tether_common::ipc::monotonic_ns;
use tether_common::plan::{Detection, FaultKind};
use tether_common::{AgentId, Decision, SolveStatus, UpdateMode, Vec2, View};

/// A flock whose decide calls are timed.
struct Timed<'f> {
    flock: &'f mut dyn Flock,
    ns: u64,
}

/// `flock` as the [`Pipelined`] flock it was found to be.
fn pipe(flock: &mut dyn Flock) -> &mut dyn Pipelined {
    flock.pipelined().expect("a flock found pipelined stays so")
}

impl Timed<'_> {
    /// Runs `f` on the flock, adding its time to the flock's.
    fn timed<R>(&mut self, f: impl FnOnce(&mut dyn Flock) -> R) -> R {
        let start = monotonic_ns();
        let r = f(&mut *self.flock);
        self.ns += monotonic_ns() - start;
        r
    }

    /// Decides the views of `ids` that `view` computes: as a whole step, or, when the flock
    /// is [`Pipelined`], each view sent as soon as it is computed. Only the flock's calls
    /// are timed, not the views' sensing.
    fn decide_each(
        &mut self,
        step: u64,
        ids: &[AgentId],
        mut view: impl FnMut(AgentId) -> View,
    ) -> Vec<Reply> {
        let _span = tracing::debug_span!("decide", agents = ids.len()).entered();
        if self.flock.pipelined().is_none() {
            let views: Vec<View> = ids.iter().map(|&id| view(id)).collect();
            return self.timed(|f| f.decide(&views));
        }
        self.timed(|f| pipe(f).begin(step, ids));
        for &id in ids {
            let v = view(id);
            self.timed(|f| pipe(f).post(&v));
        }
        self.timed(|f| pipe(f).gather())
    }
}

impl Flock for Timed<'_> {
    fn decide(&mut self, views: &[View]) -> Vec<Reply> {
        let _span = tracing::debug_span!("decide", agents = views.len()).entered();
        self.timed(|f| f.decide(views))
    }
}

/// The world: ground truth and the lockstep loop.
pub struct World<'s> {
    scenario: &'s Scenario,
    update: UpdateMode,
    positions: Vec<Vec2>,
    /// Each agent's displacement since its previous view (its odometry).
    moved: Vec<Vec2>,
    /// Each body's velocity and heading (all at rest and zero under `single`).
    bodies: Vec<BodyState>,
    present: Vec<bool>,
    inactive: Vec<Vec<AgentId>>,
    referee: Referee,
    step: u64,
    /// The obstacles' grid, built once, and the agents by cell, kept at `positions`.
    sensors: Sensors<'s>,
    index: AgentIndex,
    /// The circles within `D_s` of each agent at the step's start, found once for the
    /// ground truth and the views: an agent's own position does not change before its view
    /// is taken, in either update mode.
    near: Vec<Vec<usize>>,
    /// The views the agents decide on, `[sensing] delay` steps late.
    late: ViewDelay,
    /// How inputs move the agents (`[actuation]`).
    motors: Motors,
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
            bodies: vec![
                if scenario.dynamics.is_single() {
                    BodyState::default()
                } else {
                    BodyState::at_rest(scenario.initial_heading)
                };
                n
            ],
            present: vec![true; n],
            inactive: vec![Vec::new(); n],
            referee: Referee::new(n),
            step: 0,
            sensors: Sensors::new(&scenario.params, &scenario.obstacles),
            index: AgentIndex::new(&scenario.initial, scenario.params.d_s),
            near: vec![Vec::new(); n],
            late: ViewDelay::new(scenario.imperfection.sensing.delay, n),
            motors: Motors::new(scenario.imperfection.actuation, scenario.seed, n),
        }
    }

    /// Current positions, index = id - 1.
    pub fn positions(&self) -> &[Vec2] {
        &self.positions
    }

    fn truth(&mut self) -> GroundTruth {
        self.near = GroundTruth::circles_near(&self.sensors, &self.positions, &self.present);
        GroundTruth::sense_among(
            &self.sensors,
            &self.index,
            &self.positions,
            &self.present,
            &self.near,
        )
    }

    /// The view agent `id` decides on at this step: what its sensors give it (3.4)-(3.7),
    /// with the scenario's misses and noise, as late as its `[sensing] delay` says.
    fn view(&mut self, id: AgentId) -> View {
        let i = id as usize - 1;
        let mut view = self.sensors.view(
            Some(&self.index),
            Some(&self.near[i]),
            self.step,
            id,
            &self.positions,
            &self.present,
            self.moved[i],
            id == self.scenario.leader(),
        );
        view.body = self.bodies[i];
        let noise = &self.scenario.imperfection.sensing;
        sensing::corrupt(noise, self.scenario.seed, &mut view);
        self.late.late(view)
    }

    fn leader_arrived(&self) -> bool {
        let leader = self.scenario.agents() - 1;
        (self.positions[leader] - self.scenario.target).norm() < self.scenario.dynamics.arrival()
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
                return self.end(outcome, truth, sink);
            }
            self.advance(flock, sink, truth, started_ns);
        }
    }

    /// Records the final state, whose ground truth is `truth`, and the end of the run.
    fn end(&self, outcome: Outcome, truth: GroundTruth, sink: &mut dyn Sink) -> RunEnd {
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
            pacing: Vec::new(),
        });
        sink.event(&Event::End {
            step: self.step,
            outcome,
        });
        RunEnd {
            outcome,
            steps: self.step,
        }
    }

    /// One step from the state whose ground truth is `truth`: the flock decides, the inputs
    /// are applied (3.1), and the step is recorded with what happened in it.
    fn advance(
        &mut self,
        flock: &mut dyn Flock,
        sink: &mut dyn Sink,
        truth: GroundTruth,
        started_ns: u64,
    ) {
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
        // Causal order within the step: what the flock saw happen (an injected kill, a
        // rejected message, a rejoin) comes before the faults and links it led to.
        for e in timed.flock.take_events() {
            sink.event(&e);
        }
        let pacing = timed.flock.take_pacing();
        self.note(&agents, sink);
        // by id, in one pass (a search per id was O(N^2): 0.3 s a step at 10,000)
        let mut inputs: Vec<Option<(Vec2, SolveStatus)>> = vec![None; self.scenario.agents()];
        for a in &agents {
            inputs[a.id as usize - 1] = Some((a.input, a.status));
        }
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
            pacing,
        });
        for id in removed {
            self.present[id as usize - 1] = false;
        }
        self.step += 1;
    }

    fn ids(&self) -> impl Iterator<Item = AgentId> + '_ {
        (1..=self.scenario.agents() as AgentId).filter(|&id| self.present[id as usize - 1])
    }

    fn idle(&self, id: AgentId, status: SolveStatus) -> AgentStep {
        let i = id as usize - 1;
        AgentStep {
            id,
            position: self.positions[i],
            input: Vec2::zeros(),
            body: self.body_step(i, Vec2::zeros()),
            status,
            decision: None,
            fault: None,
        }
    }

    /// Agent `i`'s body at this step with the input it applied, under `double` and
    /// `unicycle`.
    fn body_step(&self, i: usize, applied: Vec2) -> Option<BodyStep> {
        (!self.scenario.dynamics.is_single()).then(|| BodyStep {
            state: self.bodies[i],
            applied,
        })
    }

    /// Which input of a reply is applied: a finite one, and under `single` one within the
    /// sensing range (no agent moves further than it sees in one step; the other models'
    /// bounds saturate it, [`dynamics::step`]). Anything else is quarantined: no input.
    fn admit(
        &self,
        reply: Reply,
    ) -> (
        Option<Vec2>,
        SolveStatus,
        Option<Decision>,
        Option<AgentFault>,
    ) {
        let limit = self.scenario.params.d_s;
        let single = self.scenario.dynamics.is_single();
        match reply {
            Ok(d)
                if d.input.iter().all(|c| c.is_finite())
                    && (!single || d.input.norm() <= limit) =>
            {
                (Some(d.input), d.status, Some(d), None)
            }
            Ok(d) => {
                let detail = if single {
                    format!(
                        "input ({}, {}) is not finite or longer than D_s = {limit}",
                        d.input.x, d.input.y
                    )
                } else {
                    format!("input ({}, {}) is not finite", d.input.x, d.input.y)
                };
                let fault = AgentFault::new(
                    FaultKind::InvalidInput,
                    detail,
                    Detection::InputCheck,
                    FaultAction::Skip,
                );
                (None, SolveStatus::Frozen, Some(d), Some(fault))
            }
            Err(fault) => (None, SolveStatus::Frozen, None, Some(fault)),
        }
    }

    /// Applies one reply to agent `id`; returns its record. Under `single` the input is the
    /// displacement (3.1); under the other models it drives the body's exact step, and a
    /// body whose input is not applied halts.
    fn apply(&mut self, id: AgentId, position: Vec2, reply: Reply) -> AgentStep {
        let i = id as usize - 1;
        let (command, status, decision, fault) = self.admit(reply);
        // the command through the agent's motors ([actuation]); one not applied is not noisy
        let command = command.map(|c| self.motors.applied(id, self.step, c));
        let (input, body) = if self.scenario.dynamics.is_single() {
            (command.unwrap_or_else(Vec2::zeros), None)
        } else {
            let state = self.bodies[i];
            let (displacement, after, applied) = match command {
                Some(c) => {
                    let m = dynamics::step(&self.scenario.dynamics, &state, c);
                    (m.displacement, m.state, m.applied)
                }
                None => (Vec2::zeros(), dynamics::halt(&state), Vec2::zeros()),
            };
            self.bodies[i] = after;
            (displacement, Some(BodyStep { state, applied }))
        };
        self.positions[i] += input;
        self.index.moved(i, self.positions[i]);
        self.moved[i] = input;
        AgentStep {
            id,
            position,
            input,
            body,
            status,
            decision,
            fault,
        }
    }

    fn step_simultaneous(&mut self, flock: &mut Timed) -> Vec<AgentStep> {
        let ids: Vec<AgentId> = self.ids().collect();
        // every view is of the step-k positions: each can go as soon as it is computed
        let replies = flock.decide_each(self.step, &ids, |id| self.view(id));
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
