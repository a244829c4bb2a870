//! `f2` (3.14)-(3.15): `hinge(D_or - min_o ||y - o||)^2`, `o` over the surfaces of the sensed
//! circles, so `o_i` is the closest obstacle point.
//!
//! Its SCP model at the iterate `ybar`: one epigraph slack per stage,
//! `s >= D_or - (d_k(ybar) + g_k . (y - ybar))` for every circle `k` that can come within
//! `D_or` during the step (its surface within `D_or + reach` of the agent now) and `s >= 0`,
//! cost `c2 s^2`. Each surface distance `d_k` is convex, so its linearisation lies below it:
//! the model equals `c2 f2` at `ybar` and bounds it from above within the step's reach.

use super::{hinge_row, Planned, StageModel, Surroundings, Term, Value};
use crate::qp::{Columns, Qp};
use tether_common::geometry::{self, unit_or_x};
use tether_common::{Circle, Params, Vec2};

/// Distance from `y` to a circle's surface and its gradient (the unit normal from the
/// centre), the closest obstacle point of (3.15).
pub fn surface_distance(y: Vec2, c: &Circle) -> Value {
    Value {
        value: geometry::surface_distance(y, c),
        gradient: unit_or_x(c.center, y),
    }
}

/// `f2` (3.14): `hinge(D_or - min_o ||y - o||)^2` on the nearest sensed circle's surface.
/// The nearest circle is found by distance alone; only its normal is computed.
pub fn value(y: Vec2, obstacles: &[Circle], params: &Params) -> Value {
    let nearest = obstacles
        .iter()
        .map(|c| (c, geometry::surface_distance(y, c)))
        .min_by(|a, b| a.1.total_cmp(&b.1));
    match nearest {
        Some((c, d)) if d < params.d_or => {
            let h = params.d_or - d;
            Value {
                value: h * h,
                gradient: -2.0 * h * unit_or_x(c.center, y),
            }
        }
        _ => Value::default(),
    }
}

/// Whether circle `c` can come within `D_or` of a position within `reach` of the agent: its
/// surface within `D_or + reach` of the agent now. Elsewhere in reach its hinge is zero.
fn within(c: &Circle, p: &Params, reach: f64) -> bool {
    geometry::surface_distance(Vec2::zeros(), c) <= p.d_or + reach
}

/// `f2` as a term of `J`.
pub struct F2;

impl Term for F2 {
    fn plan(&self, stage: &Surroundings, p: &Params, reach: f64, columns: &mut Columns) -> Planned {
        let near: Vec<usize> = (0..stage.obstacles.len())
            .filter(|&k| within(&stage.obstacles[k], p, reach))
            .collect();
        Box::new(Hinge(if near.is_empty() || p.c2 == 0.0 {
            None
        } else {
            Some((columns.take(), near))
        }))
    }
}

/// The slack's column and the circles it covers, if any can matter.
struct Hinge(Option<(usize, Vec<usize>)>);

impl StageModel for Hinge {
    fn write(&self, qp: &mut Qp, t: usize, y: Vec2, stage: &Surroundings, p: &Params) {
        let Some((col, near)) = &self.0 else { return };
        qp.epigraph(*col, 2.0 * p.c2);
        for &k in near {
            let d = surface_distance(y, &stage.obstacles[k]);
            hinge_row(qp, t, *col, d, y, p.d_or);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::{check_gradient, v, Modelled};
    use super::*;

    #[test]
    fn a_hinge_on_the_closest_obstacle_point() {
        let p = Params::default();
        let obs = [Circle::new(0.0, 0.3, 0.05), Circle::new(0.5, 0.0, 0.05)];
        // From (0, 0.02) the nearest surface is the first circle's, 0.3 - 0.05 - 0.02 away.
        let y = v(0.0, 0.02);
        let d: f64 = 0.3 - 0.05 - 0.02;
        assert!((value(y, &obs, &p).value - (0.2 - d).max(0.0).powi(2)).abs() < 1e-14);
        let y = v(0.01, 0.12);
        assert!(
            (value(y, &obs, &p).value - (0.2 - ((y - obs[0].center).norm() - 0.05)).powi(2)).abs()
                < 1e-14
        );
        check_gradient(|y| value(y, &obs, &p), y);
        assert_eq!(
            value(v(0.0, -0.5), &obs, &p).value,
            0.0,
            "beyond D_or it is zero"
        );
        assert_eq!(value(y, &[], &p), Value::default());
    }

    #[test]
    fn the_model_is_exact_at_the_point_and_above_f2_within_reach() {
        let p = Params::default();
        // The third circle is too far to matter within the reach: no row for it.
        let obs = [
            Circle::new(0.0, 0.3, 0.05),
            Circle::new(0.35, -0.1, 0.05),
            Circle::new(-2.0, 0.0, 0.05),
        ];
        let s = Surroundings {
            links: &[],
            others: &[],
            obstacles: &obs,
            cohesion: 0.1,
        };
        let reach = 0.36;
        for ybar in [v(0.0, 0.0), v(0.1, 0.05), v(-0.2, -0.1)] {
            let m = Modelled::new(&F2, &s, &p, reach, ybar);
            assert_eq!(m.slacks, 1);
            assert_eq!(m.qp.rows.len(), 3, "s >= 0 and one row per near circle");
            let f = |y| p.c2 * value(y, &obs, &p).value;
            assert!((m.at(ybar) - f(ybar)).abs() < 1e-12, "exact at ybar");
            for k in 0..60 {
                let a = k as f64 * 0.37;
                let y = ybar + 0.25 * (k % 5) as f64 / 4.0 * v(a.cos(), a.sin());
                if y.norm() <= reach {
                    assert!(m.at(y) >= f(y) - 1e-12, "below f2 at {y:?}");
                }
            }
        }
        let mut off = p.clone();
        off.c2 = 0.0;
        assert_eq!(Modelled::new(&F2, &s, &off, reach, v(0.0, 0.0)).slacks, 0);
    }
}
