//! The comparison algorithm of thesis 3.2.2, its reference \[2\]: a negative-gradient
//! controller whose step length is cut by input bounds, applied to the leader as well.
//!
//! **This is a reconstruction of \[2\] from the thesis's description, not the paper's own
//! equations.** The thesis gives the direction `v_i = -grad Psi_i`, the rule (3.34) that
//! cuts its length to a bound, the names of the bounds (`u^con1`, `u^con2`, `u^col`,
//! `u^obs`, `u^los`, `u_max`) and the conditions on `u_max` of Theorems 2-3, (3.35)-(3.37);
//! every formula of [`bounds`] is derived here so that its condition provably holds for one
//! step, and documented where it is implemented.
//!
//! - Direction: `v = -grad U` at the agent's position, with `U` the follower's potential
//!   (3.11), not \[2\]'s `Psi`: the same neighbour sets `N_i`, `N_i^sigma` (triplet rules
//!   (2.8)-(2.15), [`crate::neighbours::Neighbourhood`]), link weights (2.18)-(2.20) ([`crate::weights::Weights`]) and terms
//!   `f1`..`f4` with their gradients ([`potential`]), hinges as in decision 4 of
//!   docs/decisions.md, `f3` per decision 10, `f4`'s scale per decision 11.
//! - Length (3.34): `s = min(k |v|, u_max, u^con, u^col, u^obs, u^los)`, `u = s v/|v|`, with
//!   the gain `k = 1` by default as in (3.34) (`u = v` when `|v|` is within the bound).
//!   (3.34) as printed reads "`||v_i(k)||_2` otherwise", a length where an input is meant;
//!   it is read as `v_i(k)`.
//! - Each bound is along the chosen direction and covers the whole straight step. In the
//!   simultaneous update the pairwise bounds are shares that hold when the other end obeys
//!   its own (see [`bounds`]); the leader then has to obey them too, which is
//!   `tether_leader::BoundedLeader`. A plain `tether_leader::Leader` beside these followers voids the
//!   simultaneous guarantees for its links.
//! - Status: [`SolveStatus::Solved`]; [`SolveStatus::Fallback`] with zero input when the
//!   bounds leave no step along `v` (a deadlock step, decision 6 in docs/decisions.md) or
//!   `v` is not finite.
//!   `scp_iterations` and `solver_iterations` are 0.
//!
//! What it does not guarantee: collisions with agents it does not sense although they are
//! within `D_s` (hidden behind an obstacle), see [`bounds::u_max`]; and, in the simultaneous
//! update, a shared line-of-sight limit whose circle the other end does not sense.

pub use tether_common::bounds;
use tether_common::bounds::bounded_step;
pub use tether_common::bounds::{Scene, StepBounds};

use crate::potential::{self, Link, Surroundings};
use crate::state::FollowerState;
use std::time::Instant;
use tether_common::{AgentId, Controller, Decision, Params, SolveStatus, UpdateMode, Vec2, View};

/// A follower driven by the bounded negative gradient of \[2\] (thesis 3.2.2). It keeps the
/// same state as [`crate::Follower`]: its view history (Assumption 2.3) and link weights.
pub struct Gradient {
    id: AgentId,
    params: Params,
    update: UpdateMode,
    u_max: f64,
    gain: f64,
    state: FollowerState,
    last: Option<StepBounds>,
}

impl Gradient {
    /// A gradient follower with fresh state, `u_max` from [`bounds::u_max`] and gain 1.
    pub fn new(id: AgentId, params: Params, update: UpdateMode) -> Self {
        Self {
            id,
            u_max: bounds::u_max(&params),
            gain: 1.0,
            params,
            update,
            state: FollowerState::default(),
            last: None,
        }
    }

    /// The same with another speed limit `u_max` (m per step, finite, not negative). The
    /// simultaneous guarantees of [`bounds::u_max`] need every agent to use one that meets
    /// (3.35)-(3.37).
    pub fn with_u_max(mut self, u_max: f64) -> Self {
        assert!(u_max.is_finite() && u_max >= 0.0, "u_max = {u_max}");
        self.u_max = u_max;
        self
    }

    /// The same with the gain `k` of `s = min(k |v|, ...)` (finite, not negative).
    pub fn with_gain(mut self, gain: f64) -> Self {
        assert!(gain.is_finite() && gain >= 0.0, "gain = {gain}");
        self.gain = gain;
        self
    }

    /// This follower's id `i`, below the leader's N.
    pub fn id(&self) -> AgentId {
        self.id
    }

    /// Its speed limit `u_max` (m per step).
    pub fn u_max(&self) -> f64 {
        self.u_max
    }

    /// The bounds of the last decision, if it had a direction to bound.
    pub fn last_bounds(&self) -> Option<&StepBounds> {
        self.last.as_ref()
    }

    /// One step: odometry into the history, the neighbour sets and triplet rules, the weights
    /// (2.18)-(2.20), the direction `-grad U` (3.11), its length cut by the bounds (3.34).
    pub fn step(&mut self, view: &View) -> Decision {
        let started = Instant::now();
        let hood = self.state.observe(view, &self.params);
        let obstacles = view.finite_obstacles();
        let links: Vec<Link> = hood
            .active
            .iter()
            .map(|a| Link {
                id: a.id,
                position: a.offset,
                weight: self.state.weights.get(a.id),
            })
            .collect();
        let others: Vec<Vec2> = hood.others.iter().map(|a| a.offset).collect();
        let surroundings = Surroundings {
            links: &links,
            others: &others,
            obstacles: &obstacles,
            cohesion: potential::f4::cohesion_scale(&self.params, !obstacles.is_empty()),
        };
        let v = descent(&surroundings, &self.params);
        let link_offsets: Vec<Vec2> = links.iter().map(|l| l.position).collect();
        let agents: Vec<Vec2> = hood.sensed.iter().map(|a| a.offset).collect();
        let scene = Scene {
            links: &link_offsets,
            agents: &agents,
            obstacles: &obstacles,
        };
        let step = bounded_step(
            v,
            self.gain * v.norm(),
            &scene,
            &self.params,
            self.update,
            self.u_max,
        );
        self.state.remember(&hood);
        self.last = step.bounds;
        Decision {
            input: step.input,
            status: if step.blocked {
                SolveStatus::Fallback
            } else {
                SolveStatus::Solved
            },
            scp_iterations: 0,
            solver_iterations: 0,
            solve_us: started.elapsed().as_secs_f64() * 1e6,
            inactive_links: hood.inactive,
            weights: self.state.weights.iter().collect(),
        }
    }
}

impl Controller for Gradient {
    fn decide(&mut self, view: &View) -> Decision {
        self.step(view)
    }
}

/// The descent direction `v = -grad U` at the agent (the origin of its local frame), `U` of
/// (3.11): `-(c1 grad f1 + c2 grad f2 + c3 grad f3 + c4 grad f4)`, from
/// [`potential::gradient`].
pub fn descent(s: &Surroundings, params: &Params) -> Vec2 {
    -potential::gradient(Vec2::zeros(), s, params)
}
