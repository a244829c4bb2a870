//! `f3` (3.21)-(3.25): the line-of-sight margin of each active link against the sensed
//! circles, on the clamped segment from `y` to the neighbour. Two readings (decision 10 in
//! docs/decisions.md): [`LosMargin::Weighted`], `sum_j w_ij hinge(D_lr - clearance_j)^2`,
//! and [`LosMargin::Min`], `hinge(D_lr - min_j clearance_j)^2`.
//!
//! Its SCP model at the iterate `ybar`: an epigraph slack per stage and link (weighted) or
//! per stage (minimum), `s >= D_lr - (c(ybar) + g . (y - ybar))` for every (link, circle)
//! pair it covers and `s >= 0`, cost `c3 w s^2` (`w = 1` for the minimum). A pair is covered
//! when its clearance now is within `D_lr + reach` (a clearance changes by at most the
//! distance `y` moves). The model equals `c3 f3` at `ybar` and has its gradient there where
//! no hinge is at its kink; it bounds `f3` neither way, as a clearance is not convex in `y`
//! (along some directions it is concave).

use super::{hinge, hinge_row, Link, Planned, StageModel, Surroundings, Term, Value};
use crate::qp::{Columns, Qp};
use tether_common::geometry::{closest_point_on_segment, unit_or_x, Segment, SegmentPoint};
use tether_common::{Circle, LosMargin, Params, Vec2};

/// Clearance of the line of sight from `y` to `x_j` against a circle, `||l_ij - o_ij||` of
/// (3.21)-(3.23) on the clamped segment (negative when the segment cuts the circle), and its
/// gradient in `y`: `(1 - t) n`, `t` the segment parameter of `l_ij` and `n` the unit normal
/// from the centre to `l_ij` (the envelope theorem).
pub fn clearance(y: Vec2, x_j: Vec2, c: &Circle) -> Value {
    with_slope(c, closest_point_on_segment(c.center, y, x_j))
}

/// The clearance of a circle from the segment's point `sp` nearest its centre, and its slope.
fn with_slope(c: &Circle, sp: SegmentPoint) -> Value {
    Value {
        value: sp.distance - c.radius,
        gradient: (1.0 - sp.t) * unit_or_x(c.center, sp.point),
    }
}

/// The smallest clearance of the link `y`-`x_j` over the sensed circles, the first circle
/// in order on a tie (found by distance alone; only that circle's slope is computed). A
/// circle whose clearance surely exceeds the smallest so far is skipped before its closest
/// point ([`Segment::surely_beyond`]): it could not have been the minimum.
pub fn link_clearance(y: Vec2, x_j: Vec2, obstacles: &[Circle]) -> Option<Value> {
    let sight = Segment::new(y, x_j);
    let mut nearest: Option<(&Circle, SegmentPoint, f64)> = None;
    for c in obstacles {
        if let Some((_, _, least)) = nearest {
            if sight.surely_beyond(c.center, least + c.radius) {
                continue;
            }
        }
        let sp = sight.closest(c.center);
        let clearance = sp.distance - c.radius;
        if nearest.is_none_or(|(_, _, least)| clearance.total_cmp(&least).is_lt()) {
            nearest = Some((c, sp, clearance));
        }
    }
    nearest.map(|(c, sp, _)| with_slope(c, sp))
}

/// `f3` (3.21): with [`LosMargin::Weighted`], `sum_j w_ij hinge(D_lr - clearance_j)^2`; with
/// [`LosMargin::Min`], `hinge(D_lr - min_j clearance_j)^2`.
pub fn value(y: Vec2, links: &[Link], obstacles: &[Circle], params: &Params) -> Value {
    let hinge_sq = |c: Value, w: f64| {
        let h = hinge(params.d_lr - c.value);
        Value {
            value: w * h * h,
            gradient: -2.0 * w * h * c.gradient,
        }
    };
    let per_link = links
        .iter()
        .filter_map(|l| Some((l, link_clearance(y, l.position, obstacles)?)));
    match params.los_margin {
        LosMargin::Weighted => per_link.fold(Value::default(), |acc, (l, c)| {
            let v = hinge_sq(c, l.weight);
            Value {
                value: acc.value + v.value,
                gradient: acc.gradient + v.gradient,
            }
        }),
        LosMargin::Min => per_link
            .map(|(_, c)| c)
            .min_by(|a, b| a.value.total_cmp(&b.value))
            .map_or(Value::default(), |c| hinge_sq(c, 1.0)),
    }
}

/// Whether circle `c` can come within `D_lr` of the line of sight `sight` (from the agent
/// to a neighbour) from a position within `reach` of the agent: its clearance now within
/// `D_lr + reach` (a clearance changes by at most the distance `y` moves). Elsewhere in
/// reach its hinge is zero. A circle surely beyond is judged without its closest point.
fn covers(sight: &Segment, c: &Circle, p: &Params, reach: f64) -> bool {
    let within = p.d_lr + reach;
    !sight.surely_beyond(c.center, within + c.radius)
        && sight.closest(c.center).distance - c.radius <= within
}

/// `f3` as a term of `J`.
pub struct F3;

impl Term for F3 {
    fn plan(&self, stage: &Surroundings, p: &Params, reach: f64, columns: &mut Columns) -> Planned {
        let mut slacks = Vec::new();
        let pairs_of = |li: usize| -> Vec<(usize, usize)> {
            let sight = Segment::new(Vec2::zeros(), stage.links[li].position);
            (0..stage.obstacles.len())
                .filter(|&k| covers(&sight, &stage.obstacles[k], p, reach))
                .map(|k| (li, k))
                .collect()
        };
        if p.c3 != 0.0 {
            match p.los_margin {
                LosMargin::Weighted => {
                    for (li, l) in stage.links.iter().enumerate() {
                        let pairs = pairs_of(li);
                        if !pairs.is_empty() && l.weight > 0.0 {
                            slacks.push(Slack {
                                col: columns.take(),
                                weight: l.weight,
                                pairs,
                            });
                        }
                    }
                }
                LosMargin::Min => {
                    let pairs: Vec<_> = (0..stage.links.len()).flat_map(pairs_of).collect();
                    if !pairs.is_empty() {
                        slacks.push(Slack {
                            col: columns.take(),
                            weight: 1.0,
                            pairs,
                        });
                    }
                }
            }
        }
        Box::new(Hinges(slacks))
    }
}

/// One epigraph slack: its column, weight, and the (link, circle) pairs it covers.
struct Slack {
    col: usize,
    weight: f64,
    pairs: Vec<(usize, usize)>,
}

/// The slacks of one stage.
struct Hinges(Vec<Slack>);

impl StageModel for Hinges {
    fn write(&self, qp: &mut Qp, t: usize, y: Vec2, stage: &Surroundings, p: &Params) {
        for s in &self.0 {
            qp.epigraph(s.col, 2.0 * p.c3 * s.weight);
            for &(li, k) in &s.pairs {
                let c = clearance(y, stage.links[li].position, &stage.obstacles[k]);
                hinge_row(qp, t, s.col, c, y, p.d_lr);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::{check_gradient, links, v, Modelled};
    use super::*;

    /// The skipping minimum is the plain one, bit for bit: the same circle (the first on a
    /// tie) and so the same value and slope, over corridors of near circles, with ties
    /// (duplicated circles) and lines of sight through circles.
    #[test]
    fn link_clearance_skips_only_circles_that_could_not_be_the_minimum() {
        let plain = |y: Vec2, x_j: Vec2, obstacles: &[Circle]| {
            let clearance = |(c, sp): &(&Circle, SegmentPoint)| sp.distance - c.radius;
            let all = obstacles.iter();
            all.map(|c| (c, closest_point_on_segment(c.center, y, x_j)))
                .min_by(|a, b| clearance(a).total_cmp(&clearance(b)))
                .map(|(c, sp)| with_slope(c, sp))
        };
        let bits =
            |v: Option<Value>| v.map(|v| [v.value, v.gradient.x, v.gradient.y].map(f64::to_bits));
        let mut rng = tether_tests::Rng::seeded(0xc1ea_7a9e);
        for _ in 0..2_000 {
            let mut obstacles: Vec<Circle> = (0..40)
                .map(|k| {
                    let side = if k % 2 == 0 { 0.25 } else { -0.25 };
                    Circle::new(rng.uniform(-2.0, 2.0), side + rng.uniform(-0.1, 0.1), 0.05)
                })
                .collect();
            obstacles.push(obstacles[rng.below(40)]);
            obstacles.push(Circle::new(
                rng.uniform(-1.0, 1.0),
                rng.uniform(-0.3, 0.3),
                0.1,
            ));
            let y = v(rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3));
            let x_j = v(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0));
            assert_eq!(
                bits(link_clearance(y, x_j, &obstacles)),
                bits(plain(y, x_j, &obstacles)),
                "{y:?} to {x_j:?}"
            );
        }
        assert_eq!(link_clearance(v(0.0, 0.0), v(1.0, 0.0), &[]), None);
    }

    #[test]
    fn weighted_and_min_with_gradients() {
        let mut p = Params::default();
        let obs = [Circle::new(0.45, 0.14, 0.05), Circle::new(-0.2, 0.05, 0.05)];
        let y = v(0.02, 0.01);
        for mode in [LosMargin::Weighted, LosMargin::Min] {
            p.los_margin = mode;
            let val = value(y, &links(), &obs, &p);
            assert!(val.value > 0.0, "{mode:?}: a circle within D_lr of a link");
            check_gradient(|y| value(y, &links(), &obs, &p), y);
        }
        // Weighted is the sum of per-link weighted hinges; min is one hinge.
        p.los_margin = LosMargin::Weighted;
        let c2 = link_clearance(y, v(0.9, 0.1), &obs).unwrap().value;
        let c3 = link_clearance(y, v(-0.4, 0.3), &obs).unwrap().value;
        let w = 1.5 * (0.1 - c2).max(0.0).powi(2) + 0.5 * (0.1 - c3).max(0.0).powi(2);
        assert!((value(y, &links(), &obs, &p).value - w).abs() < 1e-14);
        p.los_margin = LosMargin::Min;
        let m = (0.1 - c2.min(c3)).max(0.0).powi(2);
        assert!((value(y, &links(), &obs, &p).value - m).abs() < 1e-14);
        // A vertical line of sight needs no slope.
        let up = [Link {
            id: 2,
            position: v(0.0, 0.9),
            weight: 1.0,
        }];
        let side = [Circle::new(0.1, 0.45, 0.05)];
        assert!(
            (link_clearance(Vec2::zeros(), v(0.0, 0.9), &side)
                .unwrap()
                .value
                - 0.05)
                .abs()
                < 1e-12
        );
        check_gradient(|y| value(y, &up, &side, &p), v(0.01, 0.0));
    }

    #[test]
    fn the_model_matches_value_and_slope_at_the_point() {
        let mut p = Params::default();
        // The third circle is far from both lines of sight: no pair covers it.
        let obs = [
            Circle::new(0.45, 0.14, 0.05),
            Circle::new(-0.2, 0.05, 0.05),
            Circle::new(0.0, -1.5, 0.05),
        ];
        let links = links();
        let s = Surroundings {
            links: &links,
            others: &[],
            obstacles: &obs,
            cohesion: 0.1,
        };
        for (mode, slacks) in [(LosMargin::Weighted, 2), (LosMargin::Min, 1)] {
            p.los_margin = mode;
            for ybar in [v(0.02, 0.01), v(-0.05, 0.04)] {
                let m = Modelled::new(&F3, &s, &p, 0.36, ybar);
                assert_eq!(m.slacks, slacks, "{mode:?}");
                assert_eq!(
                    m.qp.rows.len(),
                    slacks + 4,
                    "{mode:?}: s >= 0 and 2x2 pairs"
                );
                let f = value(ybar, &links, &obs, &p);
                assert!(
                    (m.at(ybar) - p.c3 * f.value).abs() < 1e-12,
                    "{mode:?}: value"
                );
                let g = p.c3 * f.gradient;
                assert!(
                    (m.slope(ybar) - g).norm() < 1e-5 * (1.0 + g.norm()),
                    "{mode:?}: slope {:?} vs {g:?}",
                    m.slope(ybar)
                );
            }
        }
        p.los_margin = LosMargin::Weighted;
        let mut zero = links.clone();
        zero[1].weight = 0.0;
        let s0 = Surroundings { links: &zero, ..s };
        assert_eq!(
            Modelled::new(&F3, &s0, &p, 0.36, v(0.0, 0.0)).slacks,
            1,
            "w = 0: none"
        );
        p.c3 = 0.0;
        assert_eq!(Modelled::new(&F3, &s, &p, 0.36, v(0.0, 0.0)).slacks, 0);
    }

    #[test]
    fn a_clearance_is_not_convex_so_the_model_bounds_nothing() {
        // c = origin, x_j = (0, 1), y = (a, -1): the clearance is a / sqrt(a^2 + 4) - r for
        // a >= 0, concave there; its tangent lies above it.
        let circle = Circle::new(0.0, 0.0, 0.0);
        let x = v(0.0, 1.0);
        let at = |a: f64| clearance(v(a, -1.0), x, &circle);
        let c1 = at(1.0);
        assert!((c1.value - 1.0 / 5f64.sqrt()).abs() < 1e-12);
        let tangent = c1.value + c1.gradient.x * 1.0;
        assert!(at(2.0).value < tangent - 1e-3, "below its tangent");
    }
}
