//! How a run ends (decisions 6-7 in docs/decisions.md).
//!
//! - `reached`: the leader is at its target and every agent has passed the corridor's exit
//!   line (obstacle-free: every agent within the goal radius of the target), with `G_n`
//!   connected. Steps to reach = the first step at which it holds.
//! - `collision`: two agents closer than `D_c`, or an agent closer than `D_o` to an
//!   obstacle surface (ground truth).
//! - `disconnected`: the ground-truth `G_n` lost connectivity.
//! - `deadlock`: an agent had K consecutive deadlock (`fallback`) steps, or every follower
//!   moved less than `stall_fraction * u_N` for W consecutive steps.
//! - `timeout`: the step limit.
//! - `interrupted` (Ctrl-C) and `crashed` (the world engine died) are not the rules' ends.

use crate::scenario::Scenario;
use crate::truth::GroundTruth;
use serde::Serialize;
use tether_common::{SolveStatus, Vec2};

/// Tolerance of the collision checks, for round-off on a limit the controller holds exactly.
pub const COLLISION_TOLERANCE: f64 = 1e-9;

/// The end of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize, Hash)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// The flock arrived: the leader at its target, every agent past the exit line (or
    /// within the goal radius), `G_n` connected.
    Reached,
    /// A collision between agents or with an obstacle.
    Collision,
    /// `G_n` lost connectivity.
    Disconnected,
    /// No progress: K consecutive deadlock steps of one agent, or W consecutive steps in
    /// which every follower moved less than `stall_fraction * u_N`.
    Deadlock,
    /// The step limit came first.
    Timeout,
    /// The run was interrupted (Ctrl-C) before any of the above.
    Interrupted,
    /// The world engine died (a signal: SIGSEGV, SIGKILL, abort, out of memory); its
    /// supervisor recorded the run up to the last complete step (see `crate::supervisor`).
    Crashed,
}

impl Outcome {
    /// The name used in records.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Reached => "reached",
            Self::Collision => "collision",
            Self::Disconnected => "disconnected",
            Self::Deadlock => "deadlock",
            Self::Timeout => "timeout",
            Self::Interrupted => "interrupted",
            Self::Crashed => "crashed",
        }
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

/// Watches the run step by step and says when it ends.
#[derive(Debug, Clone)]
pub struct Referee {
    fallback_streak: Vec<u64>,
    stall_streak: u64,
}

impl Referee {
    /// A referee for `n` agents.
    pub fn new(n: usize) -> Self {
        Self {
            fallback_streak: vec![0; n],
            stall_streak: 0,
        }
    }

    /// Notes the decisions of one step (index = id - 1; the leader is last); `None` for an
    /// agent that is not in the world.
    pub fn observe(&mut self, scenario: &Scenario, inputs: &[Option<(Vec2, SolveStatus)>]) {
        let threshold = scenario.stall_fraction * scenario.params.leader_speed;
        let leader = inputs.len() - 1;
        // a flock that stands still while its leader holds a stop of its profile is not stalled
        let mut all_still = !matches!(inputs[leader], Some((_, SolveStatus::Stopped)));
        for (i, d) in inputs.iter().enumerate() {
            let Some((u, status)) = d else { continue };
            self.fallback_streak[i] = if *status == SolveStatus::Fallback {
                self.fallback_streak[i] + 1
            } else {
                0
            };
            if i != leader && u.norm() >= threshold {
                all_still = false;
            }
        }
        self.stall_streak = if all_still { self.stall_streak + 1 } else { 0 };
    }

    /// The outcome at a state, if the run ends there: `step` is the state's step number,
    /// `truth` its ground truth, `leader_arrived` whether the leader is at its target.
    pub fn judge(
        &self,
        scenario: &Scenario,
        step: u64,
        positions: &[Vec2],
        present: &[bool],
        truth: &GroundTruth,
        leader_arrived: bool,
    ) -> Option<Outcome> {
        let p = &scenario.params;
        let collided = truth
            .closest_pair
            .is_some_and(|c| c.2 < p.d_c - COLLISION_TOLERANCE)
            || truth
                .closest_obstacle
                .is_some_and(|c| c.1 < p.d_o - COLLISION_TOLERANCE);
        if collided {
            return Some(Outcome::Collision);
        }
        if !truth.connected {
            return Some(Outcome::Disconnected);
        }
        let everyone = |f: &dyn Fn(Vec2) -> bool| {
            positions
                .iter()
                .zip(present)
                .filter(|(_, &here)| here)
                .all(|(x, _)| f(*x))
        };
        let arrived = leader_arrived
            && match &scenario.exit {
                Some(exit) => everyone(&|x| exit.passed(x)),
                None => everyone(&|x| (x - scenario.target).norm() <= scenario.goal_radius),
            };
        if arrived {
            return Some(Outcome::Reached);
        }
        if self
            .fallback_streak
            .iter()
            .any(|&s| s >= scenario.deadlock_steps)
            || self.stall_streak >= scenario.stall_steps
        {
            return Some(Outcome::Deadlock);
        }
        if step >= scenario.max_steps {
            return Some(Outcome::Timeout);
        }
        None
    }
}
