//! `f1` (3.12) / (2.17): `sum_{j in N_i^sigma} w_ij (||y - x_j|| - D_r)^n`, `n =
//! params.f1_power`: attraction beyond `D_r`, repulsion inside it.
//!
//! Its SCP model is the positive semidefinite second-order model of [`model`] around the
//! iterate: it matches `f1`'s gradient there (and its value, up to the constant the QP leaves
//! out), and its Hessian is `f1`'s on the attraction side (every link beyond `D_r`); inside
//! `D_r` the negative tangential curvature is dropped, so the model is convex everywhere. It
//! bounds `f1` neither way. Every link counts at every stage: no relevance filter, no slack.

use super::{Link, Planned, StageModel, Surroundings, Term, Value};
use crate::qp::{Columns, Qp};
use nalgebra::Matrix2;
use tether_common::geometry::unit_or_x;
use tether_common::{Params, Vec2};

/// `f1` (3.12) at `y` with its gradient.
pub fn value(y: Vec2, links: &[Link], params: &Params) -> Value {
    model(y, links, params).0
}

/// `f1` with a positive semidefinite second-order model: per link, with `d = ||y - x_j||`,
/// unit normal `n`, `f' = n w e^(n-1)`, `f'' = n (n-1) w e^(n-2)`, `e = d - D_r`, the Hessian
/// `f'' n n^T + max(f'/d, 0)(I - n n^T)` (the tangential curvature, negative on the repulsion
/// side `d < D_r`, is dropped there: its PSD projection).
pub fn model(y: Vec2, links: &[Link], params: &Params) -> (Value, Matrix2<f64>) {
    let n = params.f1_power as i32;
    let nf = n as f64;
    let mut out = Value::default();
    let mut hess = Matrix2::zeros();
    for l in links {
        let d = (y - l.position).norm();
        let u = unit_or_x(l.position, y);
        let e = d - params.d_r;
        out.value += l.weight * e.powi(n);
        let d1 = nf * l.weight * e.powi(n - 1);
        let d2 = nf * (nf - 1.0) * l.weight * e.powi(n - 2);
        out.gradient += d1 * u;
        let nn = u * u.transpose();
        let tangential = if d > 0.0 { (d1 / d).max(0.0) } else { 0.0 };
        hess += d2 * nn + tangential * (Matrix2::identity() - nn);
    }
    (out, hess)
}

/// `f1` as a term of `J`.
pub struct F1;

impl Term for F1 {
    fn plan(&self, _: &Surroundings, _: &Params, _: f64, _: &mut Columns) -> Planned {
        Box::new(SecondOrder)
    }
}

/// `c1 [f + g . d + 1/2 d^T H d]`, `d = y_t - ybar`, from [`model`] at `ybar`.
struct SecondOrder;

impl StageModel for SecondOrder {
    fn write(&self, qp: &mut Qp, t: usize, y: Vec2, stage: &Surroundings, p: &Params) {
        let (v, hess) = model(y, stage.links, p);
        let lin = p.c1() * (v.gradient - hess * y);
        qp.add_position_quadratic(t, p.c1() * hess, lin);
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::{check_gradient, links, v, Modelled};
    use super::*;

    #[test]
    fn value_and_gradient() {
        let p = Params::default();
        let y = v(0.05, -0.02);
        let d = (y - v(0.9, 0.1)).norm();
        let d3 = (y - v(-0.4, 0.3)).norm();
        let expect = 1.5 * (d - 0.7).powi(4) + 0.5 * (d3 - 0.7).powi(4);
        assert!((value(y, &links(), &p).value - expect).abs() < 1e-14);
        check_gradient(|y| value(y, &links(), &p), y);
        let mut p2 = Params::chapter2();
        p2.f1_power = 2;
        check_gradient(|y| value(y, &links(), &p2), v(0.2, 0.1));
    }

    #[test]
    fn the_model_is_convex_and_matches_value_and_gradient_at_the_point() {
        let p = Params::default();
        let links = links();
        let s = Surroundings {
            links: &links,
            others: &[],
            obstacles: &[],
            cohesion: 0.1,
        };
        for ybar in [v(0.0, 0.0), v(0.5, 0.1), v(-0.3, 0.25)] {
            let (_, h) = model(ybar, &links, &p);
            let eig = h.symmetric_eigen().eigenvalues;
            assert!(
                eig.iter().all(|&e| e >= -1e-12),
                "model Hessian not PSD: {eig:?}"
            );
            let m = Modelled::new(&F1, &s, &p, 0.4, ybar);
            assert_eq!(m.slacks, 0);
            let g = p.c1() * value(ybar, &links, &p).gradient;
            assert!(
                (m.slope(ybar) - g).norm() < 1e-6 * (1.0 + g.norm()),
                "slope at ybar"
            );
            // The model is quadratic: its value differences are those of the second-order
            // expansion, whose constant `c1 f1(ybar)` the QP leaves out.
            let d = v(0.03, -0.02);
            let taylor = g.dot(&d) + 0.5 * p.c1() * (d.transpose() * h * d)[0];
            assert!((m.at(ybar + d) - m.at(ybar) - taylor).abs() < 1e-12);
        }
    }

    #[test]
    fn beyond_d_r_the_model_hessian_is_f1s() {
        let p = Params::default();
        let far = [Link {
            id: 2,
            position: v(0.95, 0.2),
            weight: 1.2,
        }];
        let y = v(-0.05, 0.0);
        let (_, h) = model(y, &far, &p);
        let eps = 1e-5;
        for k in 0..2 {
            let mut e = Vec2::zeros();
            e[k] = eps;
            let fd =
                (value(y + e, &far, &p).gradient - value(y - e, &far, &p).gradient) / (2.0 * eps);
            for i in 0..2 {
                assert!(
                    (fd[i] - h[(i, k)]).abs() < 1e-6,
                    "H[{i}{k}] {} vs {}",
                    h[(i, k)],
                    fd[i]
                );
            }
        }
    }
}
