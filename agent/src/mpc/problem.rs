//! One MPC step's data in the follower's local frame and the true cost `J` (3.27).

use super::model::Motion;
use crate::potential::{self, input, Link, Surroundings, Terms};
use tether_common::{Circle, Params, UpdateMode, Vec2};

/// What the follower predicts at one stage `t` of the horizon (stage 0 is the next step):
/// every agent at its current position at stage 0 (decision 1 in docs/decisions.md: no
/// prediction), then moved on by its last displacement per stage.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Stage {
    /// `N_i^sigma` with weights.
    pub links: Vec<Link>,
    /// Sensed non-neighbours (the domain of `f4`).
    pub others: Vec<Vec2>,
    /// Every sensed agent (collision limits).
    pub agents: Vec<Vec2>,
    /// Which of `agents` this follower yields to (option `abreast_yield`; empty: none).
    pub yields: Vec<bool>,
    /// Each link's last displacement (its velocity, m per step), in the order of `links`,
    /// for a double integrator's momentum limits (empty: at rest).
    pub link_velocities: Vec<Vec2>,
    /// Under a body (`double`, `unicycle`): how far each link, in the order of `links`, is
    /// expected to move before the follower's step lands, its last displacement when it moves
    /// with the follower or after it (simultaneous: all; sequential: higher ids), else zero;
    /// the link limit (3.4) is kept about the neighbour moved on by it (decision 14). Empty
    /// under the point mass: the thesis's limit about where the neighbour is.
    pub link_moves: Vec<Vec2>,
}

/// One MPC step (3.27)-(3.28) over `stages.len()` steps, `x_i^{k+t+1} = x_i^k + sum u`, the
/// stage displacements `u` made by the follower's motion model.
#[derive(Debug, Clone)]
pub struct Problem<'a> {
    /// The parameters in force (thesis 3.3).
    pub params: &'a Params,
    /// How the flock applies inputs: chooses the collision limit (decision 1 in
    /// docs/decisions.md).
    pub update: UpdateMode,
    /// The sensed obstacle circles, local frame.
    pub obstacles: &'a [Circle],
    /// One entry per stage: `params.horizon` of them.
    pub stages: Vec<Stage>,
    /// The factor of `f4` (3.26).
    pub cohesion: f64,
    /// The follower's body: how its controls make its displacements ([`Motion`]).
    pub motion: Motion,
}

impl Problem<'_> {
    /// The potential's data at stage `t`.
    pub fn surroundings(&self, t: usize) -> Surroundings<'_> {
        let s = &self.stages[t];
        Surroundings {
            links: &s.links,
            others: &s.others,
            obstacles: self.obstacles,
            cohesion: self.cohesion,
        }
    }

    /// Positions `y_t = sum_{s <= t} u_s` of an input sequence (3.28).
    pub fn positions(inputs: &[Vec2]) -> Vec<Vec2> {
        inputs
            .iter()
            .scan(Vec2::zeros(), |y, u| {
                *y += u;
                Some(*y)
            })
            .collect()
    }

    /// The true cost `J = sum_t U(y_t) + u_t^T R u_t` (3.27) and its potential terms summed
    /// over the stages.
    pub fn cost(&self, inputs: &[Vec2]) -> (f64, Terms) {
        let mut total = 0.0;
        let mut terms = Terms::default();
        for (t, (y, u)) in Self::positions(inputs).iter().zip(inputs).enumerate() {
            let tt = potential::field(*y, &self.surroundings(t), self.params);
            total += tt.total(self.params) + input::value(*u, self.params);
            terms = terms.add(&tt);
        }
        (total, terms)
    }
}
