//! The follower's motion model in the MPC (decision 14 in docs/decisions.md): how the
//! controls it plans over the horizon move it, stage by stage. The terms of `J` and the hard
//! limits see only the stage displacements `u_t = y_{t+1} - y_t` (the subproblem's first
//! `2H` columns, as under the thesis's point mass); the model ties them to its controls:
//!
//! - `single` (3.1): the controls are the displacements; nothing is added;
//! - `double`: with `v_0` the sensed velocity, `v_{t+1} = 2 u_t - v_t` and
//!   `a_t = v_{t+1} - v_t` are affine in the displacements (D.1), so the bounds
//!   `|a_t| <= max_accel` and `|v_{t+1}| <= max_speed` are exact second-order cones on them;
//! - `unicycle`: `u_t = v_t sinc(omega_t/2) (cos, sin)(theta_t + omega_t/2)` with
//!   `theta_t = theta_0 + sum_{s<t} omega_s` (D.2) is not affine: the controls `(v_t,
//!   omega_t)` are columns of their own, tied to the displacements by the model linearised
//!   at the SCP iterate (equality rows), within their bounds and a trust region; every
//!   candidate is then moved by the exact model before the SCP judges it.
//!
//! The stage displacements of a plan are always those of the exact model
//! ([`tether_common::dynamics::step()`], the world's own), so the SCP accepts a step only when
//! the true predicted positions keep every hard limit.

use crate::qp::{Columns, Qp, Row};
use tether_common::dynamics::{self, chord, sinc, sinc_derivative, BodyState, Dynamics, Model};
use tether_common::Vec2;

/// The follower's body in one MPC step: its model, its bounds and its sensed state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motion {
    /// The model and its bounds.
    pub dynamics: Dynamics,
    /// Its velocity and heading now (from its view).
    pub state: BodyState,
}

/// The columns the unicycle's controls take in a subproblem: `(v_t, omega_t)` at
/// `first + 2t`, `first + 2t + 1`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlColumns {
    first: usize,
}

impl Motion {
    /// The thesis's point mass.
    pub fn single() -> Self {
        Self {
            dynamics: Dynamics::default(),
            state: BodyState::default(),
        }
    }

    /// Whether it carries momentum the hard limits cannot see (`double`: the momentum limits
    /// of [`super::momentum`]).
    pub fn has_momentum(&self) -> bool {
        self.dynamics.model == Model::Double
    }

    /// Whether it is the point mass (its controls are its displacements).
    pub fn is_single(&self) -> bool {
        self.dynamics.is_single()
    }

    /// The stage displacements of a plan of controls, by the exact model (for `single`,
    /// the controls themselves).
    pub fn displacements(&self, controls: &[Vec2]) -> Vec<Vec2> {
        if self.is_single() {
            return controls.to_vec();
        }
        let mut state = self.state;
        controls
            .iter()
            .map(|&c| {
                let m = dynamics::step(&self.dynamics, &state, c);
                state = m.state;
                m.displacement
            })
            .collect()
    }

    /// A plan cut to the body's bounds stage by stage (as the world's step cuts an input):
    /// what the plan's stages apply.
    pub fn admissible(&self, controls: &[Vec2]) -> Vec<Vec2> {
        if self.is_single() {
            return controls.to_vec();
        }
        let mut state = self.state;
        controls
            .iter()
            .map(|&c| {
                let m = dynamics::step(&self.dynamics, &state, c);
                state = m.state;
                m.applied
            })
            .collect()
    }

    /// Where the SCP starts: staying put (`single`, `unicycle`: all zero), or, for
    /// `double`, braking as hard as the body allows (it cannot stop at once).
    pub fn rest(&self, horizon: usize) -> Vec<Vec2> {
        if self.dynamics.model != Model::Double {
            return vec![Vec2::zeros(); horizon];
        }
        let mut v = self.state.velocity;
        (0..horizon)
            .map(|_| {
                let n = v.norm();
                let a = if n > self.dynamics.body.max_accel {
                    -v * (self.dynamics.body.max_accel / n)
                } else {
                    -v
                };
                v += a;
                a
            })
            .collect()
    }

    /// Under `double`, the controls (accelerations) that make these displacements:
    /// `a_t = 2 (u_t - v_t)`, cut to the bounds.
    fn accelerations(&self, displacements: &[Vec2]) -> Vec<Vec2> {
        let mut v = self.state.velocity;
        let raw: Vec<Vec2> = displacements
            .iter()
            .map(|u| {
                let v1 = 2.0 * u - v;
                let a = v1 - v;
                v = v1;
                a
            })
            .collect();
        self.admissible(&raw)
    }

    /// The cost of a plan's controls beyond `J`: under `unicycle`, `turn_cost sum_t
    /// omega_t^2` (decision 14: a chord turned through `omega` heads `omega/2` past its own
    /// direction, so without it the heading swings from side to side); 0 otherwise.
    pub fn control_cost(&self, controls: &[Vec2]) -> f64 {
        if self.dynamics.model != Model::Unicycle {
            return 0.0;
        }
        let c = self.dynamics.body.turn_cost;
        controls.iter().map(|u| c * u.y * u.y).sum()
    }

    /// The unicycle's control columns, taken after the others.
    pub fn columns(&self, horizon: usize, columns: &mut Columns) -> Option<ControlColumns> {
        (self.dynamics.model == Model::Unicycle).then(|| {
            let first = columns.take();
            for _ in 1..2 * horizon {
                columns.take();
            }
            ControlColumns { first }
        })
    }

    /// The candidate plan of controls in a subproblem's solution `z`, cut to the bounds.
    pub fn candidate(&self, z: &[f64], horizon: usize, cols: Option<ControlColumns>) -> Vec<Vec2> {
        let at = |c: usize, t: usize| Vec2::new(z[c + 2 * t], z[c + 2 * t + 1]);
        match (self.dynamics.model, cols) {
            (Model::Unicycle, Some(cols)) => {
                let raw: Vec<Vec2> = (0..horizon).map(|t| at(cols.first, t)).collect();
                self.admissible(&raw)
            }
            (Model::Double, _) => {
                let u: Vec<Vec2> = (0..horizon).map(|t| at(0, t)).collect();
                self.accelerations(&u)
            }
            _ => (0..horizon).map(|t| at(0, t)).collect(),
        }
    }

    /// Writes the model's rows into `qp` around the plan `controls` with trust radius `rho`
    /// (m; the turn rate's is `rho max_turn_rate / max_speed`): nothing for `single`, the
    /// bounds' cones for `double`, the linearised model, the bounds and the trust region for
    /// `unicycle`.
    pub fn write(&self, qp: &mut Qp, controls: &[Vec2], cols: Option<ControlColumns>, rho: f64) {
        match (self.dynamics.model, cols) {
            (Model::Double, _) => self.write_double(qp, controls.len()),
            (Model::Unicycle, Some(cols)) => self.write_unicycle(qp, controls, cols, rho),
            _ => {}
        }
    }

    /// The double integrator's velocities `v_0 .. v_H` as affine functions of the
    /// displacements (D.1): `v_t = sum_{s<t} c_ts u_s + k_t`, `v_{t+1} = 2 u_t - v_t`, as
    /// (coefficients on `u_0 .. u_{t-1}`, constant).
    fn velocities(&self, horizon: usize) -> Vec<(Vec<f64>, Vec2)> {
        let mut out = vec![(Vec::new(), self.state.velocity)];
        for _ in 0..horizon {
            let (c, k) = out.last().expect("v_0 is there");
            let mut c1: Vec<f64> = c.iter().map(|x| -x).collect();
            c1.push(2.0);
            out.push((c1, -k));
        }
        out
    }

    /// The double integrator's velocity at the end of the plan, `v_H`, as an affine function
    /// of the displacements (coefficients on `u_0 .. u_{H-1}`, constant).
    pub fn velocity_affine(&self, horizon: usize) -> (Vec<f64>, Vec2) {
        self.velocities(horizon).pop().expect("v_0 at least")
    }

    /// The double integrator's accelerations `a_t = v_{t+1} - v_t` as affine functions of
    /// the displacements.
    fn accelerations_affine(&self, horizon: usize) -> Vec<(Vec<f64>, Vec2)> {
        let v = self.velocities(horizon);
        v.windows(2)
            .map(|w| {
                let (c0, k0) = &w[0];
                let (c1, k1) = &w[1];
                let c = (0..c1.len())
                    .map(|s| c1[s] - c0.get(s).copied().unwrap_or(0.0))
                    .collect();
                (c, k1 - k0)
            })
            .collect()
    }

    /// `|a_t| <= max_accel` and `|v_{t+1}| <= max_speed` as cones on the displacements
    /// (D.1).
    fn write_double(&self, qp: &mut Qp, horizon: usize) {
        let b = &self.dynamics.body;
        let v = self.velocities(horizon);
        for (t, (c, k)) in self.accelerations_affine(horizon).iter().enumerate() {
            qp.cones.push(cone(c, *k, b.max_accel));
            qp.cones.push(cone(&v[t + 1].0, v[t + 1].1, b.max_speed));
        }
    }

    /// The unicycle's linearised model at `controls`, its bounds and its trust region.
    fn write_unicycle(&self, qp: &mut Qp, controls: &[Vec2], cols: ControlColumns, rho: f64) {
        let b = &self.dynamics.body;
        let rho_w = rho * b.max_turn_rate / b.max_speed;
        let col = |t: usize, k: usize| cols.first + 2 * t + k;
        let mut theta = self.state.heading;
        let thetas: Vec<f64> = controls
            .iter()
            .map(|c| {
                let th = theta;
                theta += c.y;
                th
            })
            .collect();
        for (t, c) in controls.iter().enumerate() {
            let (v, w) = (c.x, c.y);
            let phi = thetas[t] + 0.5 * w;
            let (along, across) = (
                Vec2::new(phi.cos(), phi.sin()),
                Vec2::new(-phi.sin(), phi.cos()),
            );
            let d_v = sinc(0.5 * w) * along;
            let d_w = v * (0.5 * sinc_derivative(0.5 * w) * along + 0.5 * sinc(0.5 * w) * across);
            let d_theta = v * sinc(0.5 * w) * across;
            let here = chord(thetas[t], v, w);
            for axis in 0..2 {
                // u_t - d_v v_t - d_w w_t - sum_{s<t} d_theta w_s = here - (the same at the plan)
                let mut e = vec![
                    (2 * t + axis, 1.0),
                    (col(t, 0), -d_v[axis]),
                    (col(t, 1), -d_w[axis]),
                ];
                let mut rhs = here[axis] - d_v[axis] * v - d_w[axis] * w;
                for (s, cs) in controls.iter().enumerate().take(t) {
                    e.push((col(s, 1), -d_theta[axis]));
                    rhs -= d_theta[axis] * cs.y;
                }
                qp.eqs.push(Row { entries: e, b: rhs });
            }
            // turn_cost omega_t^2 = 1/2 (2 turn_cost) omega_t^2
            qp.p[(col(t, 1), col(t, 1))] += 2.0 * b.turn_cost;
            for (k, centre, reach, bound) in
                [(0, v, rho, b.max_speed), (1, w, rho_w, b.max_turn_rate)]
            {
                qp.le(vec![(col(t, k), 1.0)], (centre + reach).min(bound));
                qp.le(vec![(col(t, k), -1.0)], -(centre - reach).max(-bound));
            }
        }
    }
}

/// The cone `|sum_s a_s u_s + k| <= bound` over the displacement columns.
fn cone(a: &[f64], k: Vec2, bound: f64) -> [Row; 3] {
    let axis = |i: usize| Row {
        entries: a
            .iter()
            .enumerate()
            .map(|(s, &c)| (2 * s + i, -c))
            .collect(),
        b: k[i],
    };
    [
        Row {
            entries: Vec::new(),
            b: bound,
        },
        axis(0),
        axis(1),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use tether_common::dynamics::Body;

    fn motion(model: Model, state: BodyState) -> Motion {
        Motion {
            dynamics: Dynamics {
                model,
                body: Body::default(),
            },
            state,
        }
    }

    #[test]
    fn double_integrator_controls_and_displacements_are_one_another() {
        let m = motion(
            Model::Double,
            BodyState {
                velocity: Vec2::new(0.08, -0.02),
                heading: 0.0,
            },
        );
        let a = vec![
            Vec2::new(0.01, 0.03),
            Vec2::new(-0.04, 0.0),
            Vec2::new(0.0, -0.02),
        ];
        let u = m.displacements(&a);
        let back = m.accelerations(&u);
        for (x, y) in a.iter().zip(&back) {
            assert!((x - y).norm() < 1e-15, "{x:?} {y:?}");
        }
        // the cones hold the velocities and accelerations of the plan (value of each row)
        let mut qp = Qp::new(6);
        m.write_double(&mut qp, 3);
        let z: Vec<f64> = u.iter().flat_map(|v| [v.x, v.y]).collect();
        let value = |r: &Row| r.b - r.entries.iter().map(|&(c, x)| x * z[c]).sum::<f64>();
        let mut v = m.state.velocity;
        for (t, &at) in a.iter().enumerate() {
            let [_, ax, ay] = &qp.cones[2 * t];
            assert!((Vec2::new(value(ax), value(ay)) - at).norm() < 1e-15);
            v += at;
            let [_, vx, vy] = &qp.cones[2 * t + 1];
            assert!((Vec2::new(value(vx), value(vy)) - v).norm() < 1e-15);
        }
        // braking to rest: from 0.08 at 0.05 per step, then the rest
        let r = m.rest(3);
        assert!((r[0].norm() - 0.05).abs() < 1e-15);
        let d = m.displacements(&r);
        assert!(d[2].norm() < 1e-15, "at rest by the third stage");
    }

    #[test]
    fn the_unicycle_linearisation_matches_the_model_to_first_order() {
        let m = motion(Model::Unicycle, BodyState::at_rest(0.4));
        let plan = vec![Vec2::new(0.1, 0.3), Vec2::new(0.05, -0.2)];
        let mut columns = Columns::after_inputs(2);
        let cols = m.columns(2, &mut columns).unwrap();
        let mut qp = Qp::new(columns.count());
        m.write_unicycle(&mut qp, &plan, cols, 0.01);
        // a small change of the controls: the rows' displacements against the exact ones
        let h = Vec2::new(1e-5, -2e-5);
        let moved: Vec<Vec2> = plan.iter().map(|c| c + h).collect();
        let exact = m.displacements(&moved);
        for (t, row) in qp.eqs.iter().enumerate() {
            let (stage, axis) = (t / 2, t % 2);
            // solve the row for u_t given the controls
            let rest: f64 = row
                .entries
                .iter()
                .filter(|e| e.0 >= 4)
                .map(|&(c, x)| x * moved[(c - 4) / 2][(c - 4) % 2])
                .sum();
            let u = row.b - rest;
            assert!(
                (u - exact[stage][axis]).abs() < 1e-8,
                "row {t}: {u} vs {}",
                exact[stage][axis]
            );
        }
        // a plan beyond the bounds is cut
        let cut = m.admissible(&[Vec2::new(1.0, -3.0)]);
        assert_eq!(cut[0], Vec2::new(0.15, -0.5));
    }
}
