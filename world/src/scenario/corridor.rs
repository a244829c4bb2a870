//! The corridor of decision 8 in docs/decisions.md: a centre line of straight legs, walls
//! offset from it by `+-(eta + r)` with mitred corners, each wall lined with circles of
//! radius `r` at a centre spacing of at most `s` (overlapping, so no gap).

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

#[cfg(test)]
mod tests {
    use super::*;
    use tether_common::geometry::{point_segment_distance, surface_distance};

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
}
