//! `f4` (3.26) / (2.21): `scale * sum_m hinge(||y - x_m|| - D_n)^2` over the sensed
//! non-neighbours `m`, pulling the agent towards agents it senses beyond `D_n`; `scale` from
//! [`cohesion_scale`] (decision 11 in docs/decisions.md).
//!
//! Its SCP model: one epigraph slack per stage and non-neighbour, `||y_t - x_m|| <= D_n + s`
//! as an exact second-order cone and `s >= 0`, cost `c4 scale s^2`. Every sensed
//! non-neighbour counts (its pull does not vanish with distance). The model is exact: it
//! equals `c4 f4` at every `y`, convex as `f4` is.

use super::{hinge, Planned, StageModel, Surroundings, Term, Value};
use crate::qp::{self, Columns, Qp};
use tether_common::geometry::unit_or_x;
use tether_common::{CohesionScale, Params, Vec2};

/// The factor of `f4` (3.26): 0.1 when obstacles are sensed; when none is, 1 as the thesis
/// writes it ([`CohesionScale::Thesis`]) or 0.1 still ([`CohesionScale::Tenth`], the default).
pub fn cohesion_scale(params: &Params, sees_obstacles: bool) -> f64 {
    match (params.cohesion_scale, sees_obstacles) {
        (CohesionScale::Thesis, false) => 1.0,
        _ => 0.1,
    }
}

/// `f4` (3.26): `scale * sum_m hinge(||y - x_m|| - D_n)^2` over the sensed non-neighbours.
pub fn value(y: Vec2, others: &[Vec2], scale: f64, params: &Params) -> Value {
    others.iter().fold(Value::default(), |acc, &x| {
        let h = hinge((y - x).norm() - params.d_n);
        Value {
            value: acc.value + scale * h * h,
            gradient: acc.gradient + 2.0 * scale * h * unit_or_x(x, y),
        }
    })
}

/// `f4` as a term of `J`.
pub struct F4;

impl Term for F4 {
    fn plan(&self, stage: &Surroundings, p: &Params, _: f64, columns: &mut Columns) -> Planned {
        let mut slacks = Vec::new();
        if p.c4 != 0.0 && stage.cohesion != 0.0 {
            for k in 0..stage.others.len() {
                slacks.push((columns.take(), k));
            }
        }
        Box::new(Cones(slacks))
    }
}

/// The slacks of one stage: column and non-neighbour index.
struct Cones(Vec<(usize, usize)>);

impl StageModel for Cones {
    fn write(&self, qp: &mut Qp, t: usize, _: Vec2, stage: &Surroundings, p: &Params) {
        for &(col, k) in &self.0 {
            qp.epigraph(col, 2.0 * p.c4 * stage.cohesion);
            let x = stage.others[k];
            qp.cones.push(qp::ball(t, x, p.d_n, Some(col)));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::{check_gradient, v, Modelled};
    use super::*;

    #[test]
    fn pulls_towards_non_neighbours_beyond_d_n_only() {
        let p = Params::default();
        let others = [v(1.4, 0.0), v(0.0, -0.5)];
        let y = v(0.1, 0.1);
        let d = (y - others[0]).norm();
        let val = value(y, &others, 0.1, &p);
        assert!((val.value - 0.1 * (d - 1.0).powi(2)).abs() < 1e-14);
        check_gradient(|y| value(y, &others, 0.1, &p), y);
        assert!(val.gradient.x < 0.0, "moving towards it lowers f4");
        let mut q = p.clone();
        q.cohesion_scale = CohesionScale::Thesis;
        assert_eq!(cohesion_scale(&q, false), 1.0);
        assert_eq!(cohesion_scale(&q, true), 0.1);
        assert_eq!(cohesion_scale(&p, false), 0.1);
    }

    #[test]
    fn the_model_is_exact_everywhere() {
        let p = Params::default();
        let others = [v(1.4, 0.0), v(-0.3, -1.2), v(0.0, 0.6)];
        let s = Surroundings {
            links: &[],
            others: &others,
            obstacles: &[],
            cohesion: 0.1,
        };
        let m = Modelled::new(&F4, &s, &p, 0.36, v(0.2, 0.0));
        assert_eq!((m.slacks, m.qp.cones.len()), (3, 3));
        for k in 0..40 {
            let a = k as f64 * 0.61;
            let y = 0.05 * k as f64 * v(a.cos(), a.sin());
            let f = p.c4 * value(y, &others, 0.1, &p).value;
            assert!(
                (m.at(y) - f).abs() < 1e-12 * (1.0 + f),
                "at {y:?}: {} vs {f}",
                m.at(y)
            );
        }
        let none = Surroundings { cohesion: 0.0, ..s };
        assert_eq!(Modelled::new(&F4, &none, &p, 0.36, v(0.0, 0.0)).slacks, 0);
    }
}
