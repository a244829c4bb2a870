//! The corridor of decision 8 in docs/decisions.md: a centre line of straight legs, walls
//! offset from it by `+-(eta + r)` with mitred corners, each wall lined with circles of
//! radius `r` at a centre spacing of at most `s` (overlapping, so no gap).

use tether_common::geometry::point_segment_distance;
use tether_common::{Circle, Vec2};

/// The centre line: the entrance at the origin heading along +x, a first straight of
/// `first_length`, then one leg per `(angle in degrees, length)` turn.
pub fn centre_line(first_length: f64, turns: &[(f64, f64)]) -> Vec<Vec2> {
    let mut points = vec![Vec2::zeros(), Vec2::new(first_length, 0.0)];
    let mut heading = 0.0_f64;
    for &(angle, length) in turns {
        heading += angle.to_radians();
        let last = *points.last().expect("two points at least");
        points.push(last + Vec2::new(heading.cos(), heading.sin()) * length);
    }
    points
}

/// The polyline offset by `offset` to the left of `line` (negative: to the right), with
/// mitred joins: each interior vertex moves along the bisector of the two legs' normals.
pub fn offset_polyline(line: &[Vec2], offset: f64) -> Vec<Vec2> {
    let normal = |a: Vec2, b: Vec2| {
        let d = (b - a).normalize();
        Vec2::new(-d.y, d.x)
    };
    let n = line.len();
    (0..n)
        .map(|k| {
            if k == 0 {
                line[0] + normal(line[0], line[1]) * offset
            } else if k == n - 1 {
                line[k] + normal(line[k - 1], line[k]) * offset
            } else {
                let (n1, n2) = (normal(line[k - 1], line[k]), normal(line[k], line[k + 1]));
                // the mitre: the point at distance `offset` from both offset legs
                line[k] + (n1 + n2) * (offset / (1.0 + n1.dot(&n2)))
            }
        })
        .collect()
}

/// Circles of radius `radius` along `wall`, the first at its start and the last at its end,
/// equally spaced along its length at a spacing of at most `spacing`.
pub fn line_with_circles(wall: &[Vec2], radius: f64, spacing: f64) -> Vec<Circle> {
    let lengths: Vec<f64> = wall.windows(2).map(|w| (w[1] - w[0]).norm()).collect();
    let total: f64 = lengths.iter().sum();
    let count = (total / spacing).ceil().max(1.0) as usize;
    let step = total / count as f64;
    let mut circles = Vec::with_capacity(count + 1);
    let (mut leg, mut leg_start) = (0, 0.0);
    for k in 0..=count {
        let s = (k as f64 * step).min(total);
        while leg + 1 < lengths.len() && s > leg_start + lengths[leg] {
            leg_start += lengths[leg];
            leg += 1;
        }
        let t = if lengths[leg] > 0.0 {
            ((s - leg_start) / lengths[leg]).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let c = wall[leg] + (wall[leg + 1] - wall[leg]) * t;
        circles.push(Circle { center: c, radius });
    }
    circles
}

/// Both walls of the corridor around `centre`, surfaces `half_width` from it.
pub fn walls(centre: &[Vec2], half_width: f64, radius: f64, spacing: f64) -> Vec<Circle> {
    let offset = half_width + radius;
    let mut circles = line_with_circles(&offset_polyline(centre, offset), radius, spacing);
    circles.extend(line_with_circles(
        &offset_polyline(centre, -offset),
        radius,
        spacing,
    ));
    circles
}

/// Why a corridor's walls cannot be built around its centre line: the turn at fault and why.
#[derive(Debug, Clone, PartialEq)]
pub struct WallFault {
    /// Index of the turn at fault in the scenario's `turns`.
    pub turn: usize,
    /// What is wrong, with the values.
    pub reason: String,
}

/// Whether the walls `circles` (from [`walls`]) around `centre` (from [`centre_line`], built
/// from `angles` in degrees) keep clear of the path and of each other. Two rules:
///
/// 1. At a turn of angle `phi` the inner wall's mitre point lies `(eta + r) tan(|phi|/2)`
///    back along both legs from the turn's vertex, and the outer one as far forward. On each
///    side a leg's wall therefore runs from its start set back (or forward) by the first
///    turn to its end set back by the next; when the two set-backs exceed the leg's length
///    the wall segment runs backwards, the mitred wall folds over itself and its circles
///    land on the path (a 170-degree turn with eta + r = 0.3 sets back 3.4 m). Refused,
///    naming the later turn that makes the set-back too long.
/// 2. Every wall circle's surface keeps at least `eta` from every leg of the centre line,
///    as it does from its own leg by construction. This catches walls that cross a leg
///    other than their own, or each other, further away (a spiral that comes back on
///    itself), which the local rule 1 cannot see. Refused, naming the later of the circle's
///    own leg and the leg it comes too close to.
///
/// The rules only read the geometry: every accepted corridor is built as before.
pub fn check_walls(
    centre: &[Vec2],
    angles: &[f64],
    half_width: f64,
    circles: &[Circle],
) -> Result<(), WallFault> {
    let Some(radius) = circles.first().map(|c| c.radius) else {
        return Ok(());
    };
    let offset = half_width + radius;
    let legs: Vec<f64> = centre.windows(2).map(|w| (w[1] - w[0]).norm()).collect();
    // signed set-back of a turn on the left wall (positive: the wall is shortened there)
    let setback = |k: usize| offset * (angles[k].to_radians().abs() / 2.0).tan();
    let side = |k: usize, left: bool| {
        if (angles[k] > 0.0) == left {
            setback(k)
        } else {
            -setback(k)
        }
    };
    for (j, &length) in legs.iter().enumerate() {
        // leg j runs from turn j-1 (none for the first straight) to turn j (none for the last)
        for left in [true, false] {
            let start = if j > 0 { side(j - 1, left) } else { 0.0 };
            let end = if j < angles.len() { side(j, left) } else { 0.0 };
            if start + end > length {
                let turn = if end > 0.0 { j } else { j - 1 };
                return Err(WallFault {
                    turn,
                    reason: format!(
                        "the turn's inner wall is set back (half_width + obstacle_radius) * tan(|angle|/2) = {:.3} m along each leg, and {} needs {:.3} m of its {:.3} m: the walls would cross the path",
                        setback(turn),
                        leg_name(j),
                        start + end,
                        length
                    ),
                });
            }
        }
    }
    let walls = [
        offset_polyline(centre, offset),
        offset_polyline(centre, -offset),
    ];
    let nearest = |line: &[Vec2], p: Vec2| {
        line.windows(2)
            .map(|w| point_segment_distance(p, w[0], w[1]))
            .enumerate()
            .fold((0, f64::MAX), |a, b| if b.1 < a.1 { b } else { a })
    };
    for c in circles {
        let (leg, d) = nearest(centre, c.center);
        let tolerance = 1e-9 * (1.0 + c.center.norm());
        if d - c.radius < half_width - tolerance {
            let own = walls
                .iter()
                .map(|w| nearest(w, c.center))
                .fold((0, f64::MAX), |a, b| if b.1 < a.1 { b } else { a })
                .0;
            return Err(WallFault {
                turn: leg.max(own).saturating_sub(1),
                reason: format!(
                    "a wall circle at ({:.3}, {:.3}) comes {:.3} m from the centre line of {}, closer than half_width = {half_width}: the walls cross the path",
                    c.center.x,
                    c.center.y,
                    d - c.radius,
                    leg_name(leg)
                ),
            });
        }
    }
    Ok(())
}

fn leg_name(j: usize) -> String {
    if j == 0 {
        "the first straight".into()
    } else {
        format!("the leg after turns[{}]", j - 1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tether_common::geometry::surface_distance;

    #[test]
    fn centre_line_turns_left_then_right() {
        let c = centre_line(1.0, &[(90.0, 2.0), (-90.0, 1.0)]);
        let expect = [
            Vec2::new(0.0, 0.0),
            Vec2::new(1.0, 0.0),
            Vec2::new(1.0, 2.0),
            Vec2::new(2.0, 2.0),
        ];
        for (a, b) in c.iter().zip(expect) {
            assert!((a - b).norm() < 1e-12, "{a} vs {b}");
        }
    }

    #[test]
    fn mitred_offset_keeps_its_distance_from_both_legs() {
        let c = centre_line(1.0, &[(90.0, 2.0)]);
        let left = offset_polyline(&c, 0.3);
        // inner corner of a left turn: (0.7, 0.3)
        assert!((left[1] - Vec2::new(0.7, 0.3)).norm() < 1e-12);
        let right = offset_polyline(&c, -0.3);
        assert!((right[1] - Vec2::new(1.3, -0.3)).norm() < 1e-12);
    }

    #[test]
    fn walls_have_no_gap_and_keep_eta_from_the_centre_line() {
        let centre = centre_line(1.0, &[(30.0, 2.5), (-30.0, 2.5)]);
        let (eta, r, s) = (0.225, 0.05, 0.08);
        let circles = walls(&centre, eta, r, s);
        for pair in circles.windows(2) {
            let d = (pair[0].center - pair[1].center).norm();
            // consecutive circles of one wall overlap; the jump between walls is the exception
            assert!(d <= s + 1e-12 || d > 2.0 * eta, "gap {d}");
        }
        // every surface is at least eta from the centre line (mitred walls bend outwards at
        // the outer corner only), and the nearest ones are at eta
        let min = circles
            .iter()
            .map(|c| {
                let d = centre
                    .windows(2)
                    .map(|w| point_segment_distance(c.center, w[0], w[1]))
                    .fold(f64::MAX, f64::min);
                d - r
            })
            .fold(f64::MAX, f64::min);
        assert!((min - eta).abs() < 1e-9, "{min}");
        // a point on the centre line sees the walls at eta, or a little more between two
        // circles (at most half a spacing along the wall)
        let nearest = circles
            .iter()
            .map(|c| surface_distance(Vec2::new(0.5, 0.0), c))
            .fold(f64::MAX, f64::min);
        let between = ((s / 2.0).powi(2) + (eta + r).powi(2)).sqrt() - r;
        assert!(
            nearest >= eta - 1e-12 && nearest <= between + 1e-12,
            "{nearest}"
        );
    }

    fn check(first: f64, turns: &[(f64, f64)], eta: f64) -> Result<(), WallFault> {
        let centre = centre_line(first, turns);
        let angles: Vec<f64> = turns.iter().map(|t| t.0).collect();
        check_walls(&centre, &angles, eta, &walls(&centre, eta, 0.05, 0.08))
    }

    #[test]
    fn sharp_turns_are_refused_at_the_turn_whose_mitre_does_not_fit() {
        // eta + r = 0.35: a 90-degree turn sets back 0.35 m, a 170-degree one 4.0 m
        assert_eq!(check(1.0, &[(90.0, 2.5), (-90.0, 2.5)], 0.3), Ok(()));
        assert_eq!(check(0.34, &[(90.0, 2.5)], 0.3).unwrap_err().turn, 0);
        assert_eq!(
            check(1.0, &[(30.0, 2.5), (170.0, 2.5)], 0.3)
                .unwrap_err()
                .turn,
            1
        );
        // a hairpin fits when both legs are longer than its 4.0 m set-back
        assert_eq!(check(5.0, &[(-170.0, 3.9)], 0.3).unwrap_err().turn, 0);
        assert_eq!(check(5.0, &[(-170.0, 4.1)], 0.3), Ok(()));
        // two left turns share the middle leg's left wall: 0.7 m needed
        assert_eq!(
            check(1.0, &[(90.0, 0.69), (90.0, 2.0)], 0.3)
                .unwrap_err()
                .turn,
            1
        );
        assert_eq!(check(1.0, &[(90.0, 0.71), (90.0, 2.0)], 0.3), Ok(()));
        // a left then a right turn set back opposite walls: a short middle leg is fine
        assert_eq!(check(1.0, &[(90.0, 0.4), (-90.0, 2.0)], 0.3), Ok(()));
        let fault = check(1.0, &[(170.0, 2.5)], 0.3).unwrap_err();
        assert!(fault.reason.contains("cross the path"), "{}", fault.reason);
    }

    #[test]
    fn a_path_that_comes_back_across_itself_is_refused_at_its_later_leg() {
        // each turn fits its legs, but the leg after the third turn crosses the first straight
        let fault = check(1.0, &[(90.0, 0.8), (90.0, 0.8), (90.0, 2.0)], 0.225).unwrap_err();
        assert_eq!(fault.turn, 2, "{}", fault.reason);
        assert!(fault.reason.contains("wall circle"), "{}", fault.reason);
        // a wider loop that stops short of the first straight's walls is fine
        assert_eq!(
            check(1.0, &[(90.0, 1.5), (90.0, 1.5), (90.0, 0.5)], 0.225),
            Ok(())
        );
    }
}
