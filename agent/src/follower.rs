//! [`Follower`]: one follower's controller, from a view to an input.

use crate::dump::ProblemDump;
use crate::mpc::{Motion, Mpc, Problem, Solution, Stage};
use crate::neighbours::Neighbourhood;
use crate::potential::{self, Link};
use crate::state::FollowerState;
use crate::SolverSettings;
use std::time::Instant;
use tether_common::{AgentId, Controller, Decision, Dynamics, Params, UpdateMode, Vec2, View};

/// A follower (thesis 3.2): it knows its id, the parameters and the update mode of the
/// flock, and from each view only what it senses. It keeps its history and link weights.
pub struct Follower {
    id: AgentId,
    params: Params,
    update: UpdateMode,
    dynamics: Dynamics,
    state: FollowerState,
    mpc: Mpc,
    last: Option<Solution>,
    dump: Option<ProblemDump>,
}

impl Follower {
    /// A follower with fresh state.
    pub fn new(id: AgentId, params: Params, update: UpdateMode, settings: SolverSettings) -> Self {
        Self {
            id,
            params,
            update,
            dynamics: Dynamics::default(),
            state: FollowerState::default(),
            mpc: Mpc::new(settings),
            last: None,
            dump: None,
        }
    }

    /// The same follower with a body of `dynamics` (decision 14 in docs/decisions.md): its
    /// MPC predicts with that model and answers with its controls.
    pub fn with_dynamics(mut self, dynamics: Dynamics) -> Self {
        self.dynamics = dynamics;
        self
    }

    /// Also writes every problem it solves to `dump` (`--dump-problems`).
    pub fn with_dump(mut self, dump: ProblemDump) -> Self {
        self.dump = Some(dump);
        self
    }

    /// This follower's id `i`, below the leader's N.
    pub fn id(&self) -> AgentId {
        self.id
    }

    /// The MPC solution of the last decision (for problem dumps and tests).
    pub fn last_solution(&self) -> Option<&Solution> {
        self.last.as_ref()
    }

    /// The MPC solver (for its reuse counters).
    pub fn mpc(&self) -> &Mpc {
        &self.mpc
    }

    /// One step: odometry into the history, the neighbour sets and triplet rules, the weights
    /// (2.18)-(2.20), then the MPC (3.27)-(3.28) with the follower's motion model; the
    /// decision's input is the model's first control.
    pub fn step(&mut self, view: &View) -> Decision {
        let started = Instant::now();
        let hood = self.state.observe(view, &self.params);
        let obstacles = view.finite_obstacles();
        let velocity = |id, offset| {
            self.state
                .history
                .displacement(id, offset)
                .unwrap_or_default()
        };
        let stages = stages(
            self.id,
            &hood,
            &self.params,
            Moves::of(&self.dynamics, self.update, self.params.predict_links),
            |id| self.state.weights.get(id),
            velocity,
        );
        let problem = Problem {
            params: &self.params,
            update: self.update,
            obstacles: &obstacles,
            stages,
            cohesion: potential::f4::cohesion_scale(&self.params, !obstacles.is_empty()),
            motion: Motion {
                dynamics: self.dynamics,
                state: view.body,
            },
        };
        let solution = self.mpc.solve(&problem);
        self.state.remember(&hood);
        let decision = Decision {
            input: solution.controls[0],
            status: solution.status,
            scp_iterations: solution.scp_iterations,
            solver_iterations: solution.solver_iterations,
            solve_us: started.elapsed().as_secs_f64() * 1e6,
            inactive_links: hood.inactive.clone(),
            weights: self.state.weights.iter().collect(),
        };
        if let Some(dump) = &mut self.dump {
            let mut links: Vec<(AgentId, bool, f64)> = hood
                .active
                .iter()
                .map(|a| (a.id, true, self.state.weights.get(a.id)))
                .collect();
            links.extend(hood.inactive.iter().map(|&id| (id, false, 0.0)));
            dump.write(
                view,
                self.state.history.position(),
                &links,
                &self.params,
                self.update,
                self.mpc.settings().max_step,
                &problem,
                &solution,
                &decision,
            );
        }
        self.last = Some(solution);
        decision
    }
}

/// Whether the follower has a body, and its update order: which of its links move before its
/// step lands ([`Stage::link_moves`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Moves {
    /// The thesis's point mass: none is moved on.
    Single,
    /// A body (`double`, `unicycle`) in this update order.
    Body(UpdateMode),
}

impl Moves {
    /// Of a follower of `dynamics` updating in `update` order (with `predict_links`, a point
    /// mass's links are moved on as a body's are).
    pub fn of(dynamics: &Dynamics, update: UpdateMode, predict_links: bool) -> Self {
        if dynamics.is_single() && !predict_links {
            Self::Single
        } else {
            Self::Body(update)
        }
    }
}

/// The stages of one MPC step (3.28) from a neighbourhood: at stage `t` every sensed agent
/// at its offset moved on by `t` times its last displacement (`velocity`), the active links
/// with their `weight`, and which agents follower `id` yields to (option `abreast_yield`:
/// higher ids closer than `D_c + eps_c`, the same at every stage).
pub fn stages(
    id: AgentId,
    hood: &Neighbourhood,
    params: &Params,
    motion: Moves,
    weight: impl Fn(AgentId) -> f64,
    velocity: impl Fn(AgentId, Vec2) -> Vec2,
) -> Vec<Stage> {
    let yields: Vec<bool> = if params.abreast_yield {
        let near = params.d_c + params.eps_c;
        hood.sensed
            .iter()
            .map(|a| a.id > id && a.offset.norm() < near)
            .collect()
    } else {
        Vec::new()
    };
    (0..params.horizon.max(1))
        .map(|t| {
            let at = |id, offset| offset + t as f64 * velocity(id, offset);
            Stage {
                links: hood
                    .active
                    .iter()
                    .map(|a| Link {
                        id: a.id,
                        position: at(a.id, a.offset),
                        weight: weight(a.id),
                    })
                    .collect(),
                others: hood.others.iter().map(|a| at(a.id, a.offset)).collect(),
                agents: hood.sensed.iter().map(|a| at(a.id, a.offset)).collect(),
                yields: yields.clone(),
                link_velocities: hood
                    .active
                    .iter()
                    .map(|a| velocity(a.id, a.offset))
                    .collect(),
                link_moves: match motion {
                    Moves::Single => Vec::new(),
                    Moves::Body(update) => hood
                        .active
                        .iter()
                        .map(|a| match update {
                            UpdateMode::Sequential if a.id < id => Vec2::zeros(),
                            _ => velocity(a.id, a.offset),
                        })
                        .collect(),
                },
            }
        })
        .collect()
}

impl Controller for Follower {
    fn decide(&mut self, view: &View) -> Decision {
        self.step(view)
    }
}
