//! The input cost `u_t^T R u_t` of `J` (3.27), per stage. `R` is symmetric positive definite
//! (`Params::validate`), so the cost is convex and its SCP model is the cost itself.

use super::{Planned, StageModel, Surroundings, Term};
use crate::qp::{Columns, Qp};
use tether_common::{Params, Vec2};

/// `u^T R u` (3.27), evaluated as `u_x (R u)_x + u_y (R u)_y`.
pub fn value(u: Vec2, params: &Params) -> f64 {
    let r = &params.r;
    u.x * (r[0][0] * u.x + r[0][1] * u.y) + u.y * (r[1][0] * u.x + r[1][1] * u.y)
}

/// The gradient of `u^T R u` in `u`: `(R + R^T) u`.
pub fn gradient(u: Vec2, params: &Params) -> Vec2 {
    let r = &params.r;
    Vec2::new(
        (r[0][0] + r[0][0]) * u.x + (r[0][1] + r[1][0]) * u.y,
        (r[1][0] + r[0][1]) * u.x + (r[1][1] + r[1][1]) * u.y,
    )
}

/// The input cost as a term of `J`: no slack; its model is exact.
pub struct InputCost;

impl Term for InputCost {
    fn plan(&self, _: &Surroundings, _: &Params, _: f64, _: &mut Columns) -> Planned {
        Box::new(Exact)
    }
}

/// `u_t^T R u_t = 1/2 u_t^T (R + R^T) u_t`, written into `P` exactly.
struct Exact;

impl StageModel for Exact {
    fn write(&self, qp: &mut Qp, t: usize, _: Vec2, _: &Surroundings, p: &Params) {
        for (i, j) in [(0, 0), (0, 1), (1, 0), (1, 1)] {
            qp.p[(2 * t + i, 2 * t + j)] += p.r[i][j] + p.r[j][i];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::{v, Modelled};
    use super::*;

    #[test]
    fn value_gradient_and_model_are_exact() {
        let p = Params {
            r: [[0.3, 0.07], [0.07, 0.2]],
            ..Params::default()
        };
        let s = Surroundings {
            links: &[],
            others: &[],
            obstacles: &[],
            cohesion: 0.1,
        };
        let m = Modelled::new(&InputCost, &s, &p, 0.4, v(0.0, 0.0));
        assert_eq!(m.slacks, 0);
        for u in [v(0.1, -0.2), v(-0.25, 0.03), v(0.0, 0.0)] {
            let expect = 0.3 * u.x * u.x + 2.0 * 0.07 * u.x * u.y + 0.2 * u.y * u.y;
            assert!((value(u, &p) - expect).abs() < 1e-15);
            assert!((m.at(u) - expect).abs() < 1e-15, "the model is the cost");
            let h = 1e-6;
            let fd = |e: Vec2| (value(u + e, &p) - value(u - e, &p)) / (2.0 * h);
            let g = gradient(u, &p);
            assert!((fd(v(h, 0.0)) - g.x).abs() < 1e-9 && (fd(v(0.0, h)) - g.y).abs() < 1e-9);
        }
    }

    #[test]
    fn value_matches_the_matrix_product_to_the_bit_for_a_symmetric_r() {
        // `(u^T R) u` as nalgebra evaluates it, the form the MPC's cost used before.
        let p = Params {
            r: [[0.1, 0.013], [0.013, 0.17]],
            ..Params::default()
        };
        let r = nalgebra::Matrix2::new(0.1, 0.013, 0.013, 0.17);
        let mut x = 0.123_f64;
        for _ in 0..1000 {
            x = (x * 7919.0 + 0.377).fract();
            let y = (x * 104_729.0 + 0.5).fract();
            let u = v(x - 0.5, 0.5 - y);
            assert_eq!(value(u, &p).to_bits(), (u.transpose() * r * u)[0].to_bits());
        }
    }
}
