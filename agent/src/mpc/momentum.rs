//! The momentum limits of a double integrator (decision 14 in docs/decisions.md). A body
//! that cannot stop at once must keep room to stop, and one that cannot speed up at once
//! must keep room to catch up; the hard limits of chapter 3 at the next position cannot see
//! either. At the plan's last stage `T`, with position `y_T` and velocity `v_T` (both affine
//! in the stage displacements, [`super::model`]) and `a = max_accel`:
//!
//! - **braking** (M.1): braking at `a` against `v_T` moves it straight from `y_T` to at most
//!   `S = y_T + v_T |v_T| / (2a) + (a/8) v_T/|v_T|` (the discrete-time braking distance is
//!   at most `|v|^2/(2a) + a/8`). `S` keeps the collision half-plane of every sensed agent
//!   ([`super::limits::collision_plane`]), and for every sensed circle both `y_T` and `S`
//!   keep the tangent to the grown circle at the point of the braking path nearest to it,
//!   so the whole path does;
//! - **catching up** (M.2): for each active link `j` moving at `w_j` (its last
//!   displacement), once the follower has matched `w_j` at `a` the neighbour is at
//!   `r = x_j(T) - y_T + w |w|/(2a) + (a/8) w/|w|`, `w = w_j - v_T`, `x_j(T)` its position
//!   at stage `T` moved on by `w_j`; `||r|| <= D_n`.
//!
//! Both rest on predictions (a neighbour's motion, the braking path), so they are soft, as
//! the predicted stages' limits are: penalised by `soft_penalty` per metre, never blocking.
//! In a subproblem the lengths `|v_T|`, `|w|` and the tangents are those of the SCP iterate
//! ([`Momentum::at`]); the merit takes the candidate's own ([`Momentum::violation`]: the
//! limits built at a plan and evaluated there are exact).

use super::limits::collision_plane;
use super::problem::Problem;
use crate::qp::{Qp, Row};
use tether_common::dynamics::Model;
use tether_common::geometry::{closest_point_on_segment, unit_or_x};
use tether_common::Vec2;

/// A point affine in the stage displacements: `sum_s alpha_s u_s + beta`.
#[derive(Debug, Clone, PartialEq)]
struct Affine {
    alpha: Vec<f64>,
    beta: Vec2,
}

impl Affine {
    fn at(&self, u: &[Vec2]) -> Vec2 {
        self.alpha
            .iter()
            .zip(u)
            .fold(self.beta, |p, (a, u)| p + *a * u)
    }

    /// `alpha + c * other.alpha`, `beta + c * other.beta`.
    fn plus(&self, c: f64, other: &Affine) -> Affine {
        let n = self.alpha.len().max(other.alpha.len());
        let get = |v: &[f64], s: usize| v.get(s).copied().unwrap_or(0.0);
        Affine {
            alpha: (0..n)
                .map(|s| get(&self.alpha, s) + c * get(&other.alpha, s))
                .collect(),
            beta: self.beta + c * other.beta,
        }
    }
}

/// The momentum limits built at one plan.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Momentum {
    /// `n . P >= bound`.
    planes: Vec<(Affine, Vec2, f64)>,
    /// `||P|| <= radius`.
    balls: Vec<(Affine, f64)>,
}

impl Momentum {
    /// The limits of `problem` built at the plan `u` (stage displacements): none unless the
    /// follower is a double integrator.
    pub fn at(problem: &Problem, u: &[Vec2], backoff: f64) -> Self {
        let motion = &problem.motion;
        let mut out = Self::default();
        let horizon = u.len();
        if motion.dynamics.model != Model::Double || horizon == 0 {
            return out;
        }
        let p = problem.params;
        let a = motion.dynamics.body.max_accel;
        // (|v|/(2a), (a/8)/|v|): the braking time's factor and the discrete extra's
        let reach = |v: Vec2| {
            let n = v.norm();
            if n > 0.0 {
                (n / (2.0 * a), 0.125 * a / n)
            } else {
                (0.0, 0.0)
            }
        };
        let y = Affine {
            alpha: vec![1.0; horizon],
            beta: Vec2::zeros(),
        };
        let (c, k) = motion.velocity_affine(horizon);
        let v = Affine { alpha: c, beta: k };
        let (vt, yt) = (v.at(u), y.at(u));
        // M.1: the braking end S and the obstacles' tangents along the braking path
        let (tau, extra) = reach(vt);
        let mut stop = y.plus(tau, &v);
        stop.beta += extra * vt;
        let st = stop.at(u);
        let last = &problem.stages[horizon - 1];
        for (k, &x) in last.agents.iter().enumerate() {
            let yields = last.yields.get(k).copied().unwrap_or(false);
            let (n, bound) = collision_plane(problem, x, yields, st, backoff);
            out.planes.push((stop.clone(), n, bound));
        }
        for circle in problem.obstacles {
            let q = closest_point_on_segment(circle.center, yt, st).point;
            let n = unit_or_x(circle.center, q);
            let bound = n.dot(&circle.center) + circle.radius + p.d_o + backoff;
            out.planes.push((y.clone(), n, bound));
            out.planes.push((stop.clone(), n, bound));
        }
        // M.2: catching up with every active link
        let minus_y = Affine {
            alpha: vec![-1.0; horizon],
            beta: Vec2::zeros(),
        };
        for (k, l) in last.links.iter().enumerate() {
            let wj = last.link_velocities.get(k).copied().unwrap_or_default();
            let w = wj - vt;
            let (tau, extra) = reach(w);
            let mut r = minus_y.plus(-tau, &v);
            r.beta += l.position + wj + tau * wj + extra * w;
            out.balls.push((r, p.d_n - backoff));
        }
        out
    }

    /// Whether there is any limit.
    pub fn is_empty(&self) -> bool {
        self.planes.is_empty() && self.balls.is_empty()
    }

    /// The largest violation of these limits by the plan `u` (m; `NEG_INFINITY` when
    /// there are none).
    pub fn violation_of(&self, u: &[Vec2]) -> f64 {
        let planes = self.planes.iter().map(|(p, n, b)| b - n.dot(&p.at(u)));
        let balls = self.balls.iter().map(|(p, r)| p.at(u).norm() - r);
        planes.chain(balls).fold(f64::NEG_INFINITY, f64::max)
    }

    /// The exact violation of the momentum limits by the plan `u`: the limits built at `u`
    /// itself, where every length and tangent is `u`'s own.
    pub fn violation(problem: &Problem, u: &[Vec2], backoff: f64) -> f64 {
        Self::at(problem, u, backoff).violation_of(u)
    }

    /// Writes the limits into `qp`, each relaxed by the violation column `w`.
    pub fn write(&self, qp: &mut Qp, w: usize) {
        for (p, n, b) in &self.planes {
            let mut e: Vec<(usize, f64)> = p
                .alpha
                .iter()
                .enumerate()
                .flat_map(|(s, a)| [(2 * s, -a * n.x), (2 * s + 1, -a * n.y)])
                .collect();
            e.push((w, -1.0));
            qp.le(e, -(b - n.dot(&p.beta)));
        }
        for (p, r) in &self.balls {
            let axis = |i: usize| Row {
                entries: p
                    .alpha
                    .iter()
                    .enumerate()
                    .map(|(s, a)| (2 * s + i, -a))
                    .collect(),
                b: p.beta[i],
            };
            let head = Row {
                entries: vec![(w, -1.0)],
                b: *r,
            };
            qp.cones.push([head, axis(0), axis(1)]);
        }
    }
}
