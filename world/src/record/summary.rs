//! `summary.json`: the run in a few numbers, accumulated step by step.

use crate::outcome::RunEnd;
use crate::outcome::{Outcome, COLLISION_TOLERANCE};
use crate::report::{Event, Sink, StepRecord};
use crate::scenario::Scenario;
use crate::simulation::diagnosis::{self, Context, Disconnection, DisconnectionEvent};
use crate::simulation::failure::{self, Failure};
use crate::truth::GroundTruth;
use hdrhistogram::Histogram;
use serde::Serialize;
use std::collections::BTreeMap;
use tether_common::{Mode, SolveStatus, SolverSettings, UpdateMode};

/// Percentiles of the followers' solve times (µs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct SolveTimes {
    /// Median solve time (µs).
    pub p50: f64,
    /// 99th percentile.
    pub p99: f64,
    /// Longest solve time (µs).
    pub max: f64,
    /// Number of solves.
    pub count: u64,
}

/// The contents of `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// The scenario's name: its `name`, or its file's stem.
    pub scenario: String,
    /// How the run ended.
    pub outcome: Outcome,
    /// The step of the final state (steps to reach, for `reached`).
    pub steps: u64,
    /// Number of agents N, the leader included.
    pub agents: usize,
    /// The leader's id, N.
    pub leader: u32,
    /// The update order of the run (`simultaneous` or `sequential`).
    pub update: UpdateMode,
    /// Where the agents ran.
    pub mode: Mode,
    /// Number of agent pairs closer than `D_c` plus agents closer than `D_o` to an obstacle,
    /// counted over every recorded state.
    pub collisions: u64,
    /// Smallest distance between two agents over the run (m).
    pub min_agent_distance: f64,
    /// Smallest agent-obstacle surface distance over the run (m); `null` without obstacles.
    pub min_obstacle_distance: Option<f64>,
    /// Smallest Fiedler value of `L_n` over the run.
    pub min_fiedler: f64,
    /// Mean input magnitude per agent id (m/step) over every step up to the end (Table 3.1).
    pub mean_input: BTreeMap<String, f64>,
    /// Followers' solve times.
    pub solve_us: SolveTimes,
    /// Deadlock (`fallback`) steps, all followers together.
    pub fallback_steps: u64,
    /// Number of `link_deactivated` events.
    pub link_deactivations: u64,
    /// Faults, all agents together.
    pub fault_count: u64,
    /// Messages thrown away: inputs for another step or from another id, second answers.
    pub rejected_messages: u64,
    /// Inputs over Zenoh without their agent's ticket: forged, never applied.
    pub forged_messages: u64,
    /// Views the remote agents refused (a wrong ticket, or undecodable).
    pub refused_views: u64,
    /// Messages over Zenoh on the keys of ids the run does not take there.
    pub stray_messages: u64,
    /// Every fault: agent, step, kind, how it was detected, what the world did.
    pub faults: Vec<FaultRecord>,
    /// Restarted agents: when each answered again.
    pub rejoined: Vec<Rejoin>,
    /// The first loss of connectivity of `G_n`: its components, the link that broke, what
    /// its agents did (see [`crate::simulation::diagnosis`]); `null` when it never split.
    pub disconnection: Option<Disconnection>,
    /// The class of a failed run (`disconnected`, `deadlock`, `collision`, `timeout`): where,
    /// which link, which limit, what held the stranded agent (see
    /// [`crate::simulation::failure`]); `null` otherwise.
    pub failure: Option<Failure>,
    /// Stage times (µs), with `--profile`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub latency: Option<crate::record::latency::Latency>,
    /// A paced run's late ticks and view ages (`--pace-ms`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pacing: Option<crate::record::pacing::Pacing>,
    /// How the world engine died, for the outcome `crashed` only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub crash: Option<Crash>,
}

/// The death of a run's world engine, as its supervisor saw it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Crash {
    /// The signal that killed the engine (e.g. 11); `None` when it panicked.
    pub signal: Option<i32>,
    /// What killed it: the signal's name (e.g. `SIGSEGV`), or `panic` (a Rust panic, exit
    /// code 101, its message on stderr).
    pub cause: String,
    /// The last step the engine recorded whole (`None`: it died before its first state was
    /// written); `steps` and every figure of the summary stop there.
    pub last_step: Option<u64>,
}

/// One fault as `summary.json` lists it.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct FaultRecord {
    /// The faulty agent's id.
    pub agent: u32,
    /// The step k at which the fault occurred.
    pub step: u64,
    /// The kind of fault.
    pub kind: tether_common::plan::FaultKind,
    /// How it was found out.
    pub detected_by: tether_common::plan::Detection,
    /// What the world did.
    pub action: crate::flock::FaultAction,
    /// The fault in words, e.g. the error that revealed it.
    pub detail: String,
}

/// A restarted agent's return.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct Rejoin {
    /// The restarted agent's id.
    pub agent: u32,
    /// The step it answered again.
    pub step: u64,
}

/// Accumulates a [`Summary`] as the run goes.
pub struct SummaryBuilder {
    summary: Summary,
    input_sum: Vec<f64>,
    input_steps: Vec<u64>,
    solve: Histogram<u64>,
    solve_max: f64,
    min_obstacle: f64,
    scenario: Scenario,
    /// The followers' solver settings, for the safe sets the diagnosis rebuilds: every run
    /// and sweep case solves with [`SolverSettings::default`].
    solver: SolverSettings,
    /// The last two records: the final state and the decisions that led to it.
    previous: Option<StepRecord>,
    last: Option<StepRecord>,
    /// Whether the disconnection was handed out as an event already.
    reported: bool,
}

impl SummaryBuilder {
    /// A builder for a run of `scenario`.
    pub fn new(scenario: &Scenario, update: UpdateMode, mode: Mode) -> Self {
        let n = scenario.agents();
        Self {
            summary: Summary {
                scenario: scenario.name.clone(),
                outcome: Outcome::Interrupted,
                steps: 0,
                agents: n,
                leader: scenario.leader(),
                update,
                mode,
                collisions: 0,
                min_agent_distance: f64::INFINITY,
                min_obstacle_distance: None,
                min_fiedler: f64::INFINITY,
                mean_input: BTreeMap::new(),
                solve_us: SolveTimes::default(),
                fallback_steps: 0,
                link_deactivations: 0,
                fault_count: 0,
                rejected_messages: 0,
                forged_messages: 0,
                refused_views: 0,
                stray_messages: 0,
                faults: Vec::new(),
                rejoined: Vec::new(),
                disconnection: None,
                failure: None,
                latency: None,
                pacing: None,
                crash: None,
            },
            input_sum: vec![0.0; n],
            input_steps: vec![0; n],
            solve: crate::record::latency::histogram(),
            solve_max: 0.0,
            min_obstacle: f64::INFINITY,
            scenario: scenario.clone(),
            solver: SolverSettings::default(),
            previous: None,
            last: None,
            reported: false,
        }
    }

    fn context(&self) -> Context<'_> {
        Context {
            params: &self.scenario.params,
            obstacles: &self.scenario.obstacles,
            update: self.summary.update,
            solver: &self.solver,
        }
    }

    /// The `disconnection` event for `events.jsonl`, once, as soon as `G_n` has split.
    pub fn disconnection_event(&mut self) -> Option<DisconnectionEvent> {
        let d = self
            .summary
            .disconnection
            .as_ref()
            .filter(|_| !self.reported)?;
        self.reported = true;
        Some(DisconnectionEvent::new(d.clone()))
    }

    /// The summary of the finished run.
    pub fn finish(mut self, end: &RunEnd, has_obstacles: bool) -> Summary {
        let failure = self.last.as_ref().and_then(|last| {
            failure::classify(
                &self.scenario,
                &self.context(),
                end.outcome,
                self.summary.disconnection.as_ref(),
                self.previous.as_ref(),
                last,
            )
        });
        let s = &mut self.summary;
        s.outcome = end.outcome;
        s.steps = end.steps;
        s.min_obstacle_distance = has_obstacles.then_some(self.min_obstacle);
        s.failure = failure;
        for (i, (sum, count)) in self.input_sum.iter().zip(&self.input_steps).enumerate() {
            s.mean_input.insert(
                (i + 1).to_string(),
                if *count > 0 { sum / *count as f64 } else { 0.0 },
            );
        }
        if !self.solve.is_empty() {
            s.solve_us = SolveTimes {
                p50: self.solve.value_at_quantile(0.5) as f64,
                p99: self.solve.value_at_quantile(0.99) as f64,
                max: self.solve_max,
                count: self.solve.len(),
            };
        }
        self.summary
    }
}

impl Sink for SummaryBuilder {
    fn step(&mut self, r: &StepRecord) {
        if self.summary.disconnection.is_none() && !r.truth.connected {
            let leader = self.scenario.leader();
            self.summary.disconnection =
                diagnosis::diagnose(&self.context(), leader, self.last.as_ref(), r);
        }
        self.previous = self.last.replace(r.clone());
        let s = &mut self.summary;
        let t = &r.truth;
        if let Some((_, _, d)) = t.closest_pair {
            s.min_agent_distance = s.min_agent_distance.min(d);
        }
        if let Some((_, d)) = t.closest_obstacle {
            self.min_obstacle = self.min_obstacle.min(d);
        }
        s.min_fiedler = s.min_fiedler.min(t.fiedler);
        if !clear_of_collisions(&self.scenario, t) {
            let positions: Vec<_> = r.agents.iter().map(|a| a.position).collect();
            s.collisions += count_collisions(&self.scenario, &positions);
        }
        for a in &r.agents {
            if r.last {
                continue;
            }
            let i = a.id as usize - 1;
            self.input_sum[i] += a.input.norm();
            self.input_steps[i] += 1;
            if let Some(d) = &a.decision {
                if !d.status.is_world_only()
                    && !matches!(
                        d.status,
                        SolveStatus::Path
                            | SolveStatus::Arrived
                            | SolveStatus::Waiting
                            | SolveStatus::Stopped
                    )
                {
                    let us = d.solve_us.max(0.0);
                    self.solve.saturating_record(us.round() as u64);
                    self.solve_max = self.solve_max.max(us);
                }
            }
        }
    }

    fn event(&mut self, e: &Event) {
        match e {
            Event::Fallback { .. } => self.summary.fallback_steps += 1,
            Event::LinkDeactivated { .. } => self.summary.link_deactivations += 1,
            Event::Fault { step, agent, fault } => {
                self.summary.fault_count += 1;
                self.summary.faults.push(FaultRecord {
                    agent: *agent,
                    step: *step,
                    kind: fault.kind,
                    detected_by: fault.detected_by,
                    action: fault.action,
                    detail: fault.detail.clone(),
                });
            }
            Event::Rejected { count, .. } => self.summary.rejected_messages += count,
            Event::Forged { count, .. } => self.summary.forged_messages += count,
            Event::RefusedViews { count, .. } => self.summary.refused_views += count,
            Event::Stray { count, .. } => self.summary.stray_messages += count,
            Event::Rejoined { step, agent } => self.summary.rejoined.push(Rejoin {
                agent: *agent,
                step: *step,
            }),
            _ => {}
        }
    }
}

/// Whether a step whose ground truth is `truth` certainly has no collision: its exact
/// closest pair and closest circle are both at or past their limits. Only a step that is
/// not clear needs [`count_collisions`] (an O(N^2) scan, the recording's largest cost per
/// step past 1,000 agents when it ran at every step).
fn clear_of_collisions(scenario: &Scenario, truth: &GroundTruth) -> bool {
    let p = &scenario.params;
    truth
        .closest_pair
        .is_none_or(|c| c.2 >= p.d_c - COLLISION_TOLERANCE)
        && truth
            .closest_obstacle
            .is_none_or(|c| c.1 >= p.d_o - COLLISION_TOLERANCE)
}

/// Counts collisions of one state: pairs closer than `D_c` and agents closer than `D_o` to
/// an obstacle.
pub fn count_collisions(scenario: &Scenario, positions: &[tether_common::Vec2]) -> u64 {
    let p = &scenario.params;
    let mut count = 0;
    for i in 0..positions.len() {
        for j in i + 1..positions.len() {
            if (positions[i] - positions[j]).norm() < p.d_c - COLLISION_TOLERANCE {
                count += 1;
            }
        }
        if scenario.obstacles.iter().any(|c| {
            tether_common::geometry::surface_distance(positions[i], c) < p.d_o - COLLISION_TOLERANCE
        }) {
            count += 1;
        }
    }
    count
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::{self, Source};
    use rand::{Rng, SeedableRng};
    use tether_common::Vec2;

    #[test]
    fn a_step_clear_of_collisions_by_its_ground_truth_has_none() {
        let sc = scenario::load(&Source::from_arg("fig3-13"), &[]).expect("fig3-13");
        let p = &sc.params;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(305);
        let (mut hit, mut skipped) = (0, 0);
        for _ in 0..400 {
            let n = rng.random_range(2..12);
            // a patch of the corridor, from sparse to crowded, walls included
            let (cx, cy) = (rng.random_range(-1.0..6.0), rng.random_range(-1.0..1.0));
            let side = rng.random_range(0.2..4.0);
            let positions: Vec<Vec2> = (0..n)
                .map(|_| {
                    let (dx, dy) = (rng.random_range(-side..side), rng.random_range(-side..side));
                    Vec2::new(cx + dx, cy + dy)
                })
                .collect();
            let present = vec![true; n];
            let truth = GroundTruth::measure_present(p, &sc.obstacles, &positions, &present);
            let want = count_collisions(&sc, &positions);
            // a clear step is counted 0 without the scan: it must have none
            if clear_of_collisions(&sc, &truth) {
                assert_eq!(want, 0, "{positions:?}");
                skipped += 1;
            }
            hit += usize::from(want > 0);
        }
        assert!(
            hit > 50 && skipped > 50,
            "{hit} states with collisions, {skipped} cleared without the scan"
        );
    }
}
