//! Plane geometry of agents, lines of sight and circular obstacles.
//!
//! Every routine works on segments given by their end points, never on slopes, so vertical
//! and degenerate (zero-length) lines of sight need no special case. This is where the
//! closest obstacle point (3.15) and the line of sight's closest obstacle point (3.21)-(3.25)
//! live.

use serde::{Deserialize, Serialize};

/// A point or vector of the plane, in metres.
pub type Vec2 = nalgebra::Vector2<f64>;

/// A static circular obstacle (thesis 3.1.1): centre and radius, in metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Circle {
    /// Centre of the circle.
    pub center: Vec2,
    /// Radius of the circle (m), positive.
    pub radius: f64,
}

impl Circle {
    /// A circle of radius `radius` at `(x, y)`.
    pub fn new(x: f64, y: f64, radius: f64) -> Self {
        Self {
            center: Vec2::new(x, y),
            radius,
        }
    }

    /// The same circle moved by `offset` (for views relative to an agent).
    pub fn translated(&self, offset: Vec2) -> Self {
        Self {
            center: self.center + offset,
            radius: self.radius,
        }
    }
}

/// The point of a segment closest to some point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SegmentPoint {
    /// The closest point itself.
    pub point: Vec2,
    /// Its parameter along the segment, `point = (1 - t) a + t b`, in `[0, 1]`
    /// (the `lambda` of L(p, q) in (3.5)).
    pub t: f64,
    /// Its distance to the query point.
    pub distance: f64,
}

/// Closest point of the segment `a`-`b` to `p`. A zero-length segment is the point `a`.
#[inline]
pub fn closest_point_on_segment(p: Vec2, a: Vec2, b: Vec2) -> SegmentPoint {
    let ab = b - a;
    let len2 = ab.norm_squared();
    let t = if len2 > 0.0 {
        ((p - a).dot(&ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let point = a + ab * t;
    SegmentPoint {
        point,
        t,
        distance: (p - point).norm(),
    }
}

/// A segment `a`-`b` with the ball that holds it, for skipping far points cheaply: every
/// point of the segment lies within `half` (half its length) of its midpoint `mid`, so
/// `||p - mid|| - half` bounds the distance from `p` to it from below.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    a: Vec2,
    b: Vec2,
    mid: Vec2,
    half: f64,
}

impl Segment {
    /// The segment from `a` to `b`.
    #[inline]
    pub fn new(a: Vec2, b: Vec2) -> Self {
        Self {
            a,
            b,
            mid: 0.5 * (a + b),
            half: 0.5 * (b - a).norm(),
        }
    }

    /// Its point closest to `p`: [`closest_point_on_segment`], the same arithmetic.
    #[inline]
    pub fn closest(&self, p: Vec2) -> SegmentPoint {
        closest_point_on_segment(p, self.a, self.b)
    }

    /// Whether the whole segment lies more than `d` from `p`, judged from the ball alone
    /// (no closest point, no square root): `||p - mid||^2 >= (d + half)^2`, with a relative
    /// margin of 1e-6 on the squared distance so that rounding never says yes at the edge.
    /// `false` for `d + half <= 0` and for a NaN anywhere, so a caller that skips on `true`
    /// skips only what it would have discarded.
    #[inline]
    pub fn surely_beyond(&self, p: Vec2, d: f64) -> bool {
        let k = d + self.half;
        k > 0.0 && (p - self.mid).norm_squared() >= k * k * (1.0 + 1e-6)
    }
}

/// Distance from `p` to the segment `a`-`b`.
pub fn point_segment_distance(p: Vec2, a: Vec2, b: Vec2) -> f64 {
    closest_point_on_segment(p, a, b).distance
}

/// Unit vector from `from` to `to`; the x axis when the two coincide, so that callers
/// never divide by zero.
#[inline]
pub fn unit_or_x(from: Vec2, to: Vec2) -> Vec2 {
    let d = to - from;
    let n = d.norm();
    if n > 0.0 {
        d / n
    } else {
        Vec2::x()
    }
}

/// Distance from `p` to the surface of `circle`: negative inside it.
#[inline]
pub fn surface_distance(p: Vec2, circle: &Circle) -> f64 {
    (p - circle.center).norm() - circle.radius
}

/// The closest obstacle point `o_i` of a circle to `p` (3.15): the point of the circle's
/// outline on the ray from its centre towards `p`. A `p` at the very centre gets the
/// point on the +x side.
pub fn closest_obstacle_point(p: Vec2, circle: &Circle) -> Vec2 {
    circle.center + unit_or_x(circle.center, p) * circle.radius
}

/// The closest obstacle point over a set of circles: the circle whose surface is nearest
/// to `p`, with that distance. `None` for an empty set.
pub fn nearest_circle<'a>(
    p: Vec2,
    circles: impl IntoIterator<Item = &'a Circle>,
) -> Option<(usize, f64)> {
    circles
        .into_iter()
        .enumerate()
        .map(|(k, c)| (k, surface_distance(p, c)))
        .min_by(|x, y| x.1.total_cmp(&y.1))
}

/// How close a line of sight passes to a circle (3.21)-(3.25).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineOfSight {
    /// The point of the line of sight closest to the circle, `l_ij` of (3.22).
    pub on_segment: Vec2,
    /// Its parameter along the segment, in `[0, 1]`.
    pub t: f64,
    /// The obstacle point closest to the line of sight, `o_ij` of (3.23).
    pub on_obstacle: Vec2,
    /// `||l_ij - o_ij||`: distance from the segment to the circle's surface, negative when
    /// the segment cuts the circle.
    pub clearance: f64,
}

/// The z component of the cross product of two plane vectors, `a.x b.y - a.y b.x`: positive
/// when `b` lies counter-clockwise of `a`.
pub fn cross(a: Vec2, b: Vec2) -> f64 {
    a.x * b.y - a.y * b.x
}

/// The line of sight `a`-`b` against one circle (3.21)-(3.25), computed on the clamped
/// segment (not the infinite line of (3.24)-(3.25)), so circles beyond the end points do
/// not count and vertical lines need no slope.
pub fn line_of_sight(a: Vec2, b: Vec2, circle: &Circle) -> LineOfSight {
    let sp = closest_point_on_segment(circle.center, a, b);
    let on_obstacle = circle.center + unit_or_x(circle.center, sp.point) * circle.radius;
    LineOfSight {
        on_segment: sp.point,
        t: sp.t,
        on_obstacle,
        clearance: sp.distance - circle.radius,
    }
}

/// Smallest clearance of the line of sight `a`-`b` over `circles` (the minimum of (3.21)
/// for one link), with the index of the circle that attains it. `None` for no circles.
pub fn min_clearance<'a>(
    a: Vec2,
    b: Vec2,
    circles: impl IntoIterator<Item = &'a Circle>,
) -> Option<(usize, f64)> {
    circles
        .into_iter()
        .enumerate()
        .map(|(k, c)| (k, line_of_sight(a, b, c).clearance))
        .min_by(|x, y| x.1.total_cmp(&y.1))
}

/// Whether `circle` occludes the segment `a`-`b` by the margin `margin`: the segment comes
/// closer than `margin` to its surface. With `margin = D_l` this is the negation of (3.5)
/// for one circle; with `margin = 0` it is plain intersection.
pub fn occludes(a: Vec2, b: Vec2, circle: &Circle, margin: f64) -> bool {
    line_of_sight(a, b, circle).clearance < margin
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64) -> Vec2 {
        Vec2::new(x, y)
    }

    #[test]
    fn point_segment_interior_end_and_degenerate() {
        let (a, b) = (v(0.0, 0.0), v(2.0, 0.0));
        let sp = closest_point_on_segment(v(1.0, 1.0), a, b);
        assert_eq!(sp.point, v(1.0, 0.0));
        assert!((sp.t - 0.5).abs() < 1e-15 && (sp.distance - 1.0).abs() < 1e-15);
        // beyond an end point the end point is closest
        assert!((point_segment_distance(v(3.0, 4.0), a, b) - 17f64.sqrt()).abs() < 1e-12);
        assert!((point_segment_distance(v(-3.0, 4.0), a, b) - 5.0).abs() < 1e-12);
        // zero-length segment
        let sp = closest_point_on_segment(v(3.0, 4.0), a, a);
        assert_eq!((sp.t, sp.distance), (0.0, 5.0));
    }

    /// `surely_beyond` says yes only when the segment's closest point is farther than `d`,
    /// and says yes to most points well beyond (its ball is at most `half` too generous).
    #[test]
    fn surely_beyond_is_never_wrong() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0x00be_700d);
        let mut u = |lo: f64, hi: f64| rng.random_range(lo..hi);
        let (mut yes, mut far) = (0, 0);
        for _ in 0..20_000 {
            let (a, b) = (v(u(-1.0, 1.0), u(-1.0, 1.0)), v(u(-1.0, 1.0), u(-1.0, 1.0)));
            let seg = Segment::new(a, b);
            let (p, d) = (v(u(-3.0, 3.0), u(-3.0, 3.0)), u(0.0, 2.0));
            let distance = point_segment_distance(p, a, b);
            assert_eq!(seg.closest(p), closest_point_on_segment(p, a, b));
            if seg.surely_beyond(p, d) {
                yes += 1;
                assert!(
                    distance > d,
                    "{p:?} is {distance} from {a:?}-{b:?}, not beyond {d}"
                );
            }
            far += usize::from(distance > d + (b - a).norm());
        }
        assert!(
            yes > 5_000 && yes >= far,
            "{yes} said beyond of {far} surely beyond"
        );
        let zero = Segment::new(v(1.0, 1.0), v(1.0, 1.0));
        assert!(
            !zero.surely_beyond(v(1.0, 1.0), 0.0) && !zero.surely_beyond(v(9.0, 9.0), f64::NAN)
        );
        assert!(zero.surely_beyond(v(4.0, 5.0), 4.99) && !zero.surely_beyond(v(4.0, 5.0), 5.0));
    }

    #[test]
    fn point_segment_vertical_line() {
        let (a, b) = (v(1.0, -1.0), v(1.0, 3.0));
        let sp = closest_point_on_segment(v(-1.0, 2.0), a, b);
        assert_eq!(sp.point, v(1.0, 2.0));
        assert!((sp.distance - 2.0).abs() < 1e-15);
    }

    #[test]
    fn closest_obstacle_point_lies_on_the_outline_towards_the_agent() {
        let c = Circle::new(1.0, 1.0, 0.5);
        let o = closest_obstacle_point(v(4.0, 5.0), &c);
        assert!((o - v(1.3, 1.4)).norm() < 1e-12);
        assert!((surface_distance(v(4.0, 5.0), &c) - 4.5).abs() < 1e-12);
        // an agent at the centre gets a point on the outline, not NaN
        let o = closest_obstacle_point(c.center, &c);
        assert!(((o - c.center).norm() - 0.5).abs() < 1e-15);
    }

    #[test]
    fn nearest_circle_picks_smallest_surface_distance() {
        let cs = [
            Circle::new(0.0, 3.0, 0.1),
            Circle::new(2.0, 0.0, 1.5),
            Circle::new(-1.0, 0.0, 0.2),
        ];
        let (k, d) = nearest_circle(v(0.0, 0.0), &cs).unwrap();
        assert_eq!(k, 1);
        assert!((d - 0.5).abs() < 1e-12);
        assert!(nearest_circle(v(0.0, 0.0), &[]).is_none());
    }

    #[test]
    fn line_of_sight_horizontal_vertical_and_clamped() {
        let c = Circle::new(1.0, 0.5, 0.1);
        let los = line_of_sight(v(0.0, 0.0), v(2.0, 0.0), &c);
        assert!((los.on_segment - v(1.0, 0.0)).norm() < 1e-15);
        assert!((los.on_obstacle - v(1.0, 0.4)).norm() < 1e-12);
        assert!((los.clearance - 0.4).abs() < 1e-12);
        // vertical line of sight: infinite slope in (3.24), no trouble here
        let los = line_of_sight(v(0.0, -1.0), v(0.0, 1.0), &Circle::new(0.3, 0.2, 0.1));
        assert!((los.on_segment - v(0.0, 0.2)).norm() < 1e-15);
        assert!((los.clearance - 0.2).abs() < 1e-12);
        // a circle beyond the end point: the segment, not the infinite line, counts
        let los = line_of_sight(v(0.0, 0.0), v(1.0, 0.0), &Circle::new(3.0, 0.0, 0.5));
        assert_eq!(los.t, 1.0);
        assert!((los.clearance - 1.5).abs() < 1e-12);
        // degenerate segment (both agents at one point)
        let los = line_of_sight(v(0.0, 0.0), v(0.0, 0.0), &Circle::new(0.0, 2.0, 0.5));
        assert!((los.clearance - 1.5).abs() < 1e-12);
    }

    #[test]
    fn occlusion_behind_an_obstacle() {
        let c = Circle::new(1.0, 0.02, 0.1);
        // agent behind the obstacle: segment cuts it
        assert!(occludes(v(0.0, 0.0), v(2.0, 0.0), &c, 0.0));
        assert!(line_of_sight(v(0.0, 0.0), v(2.0, 0.0), &c).clearance < 0.0);
        // agent in front of the obstacle is not occluded
        assert!(!occludes(v(0.0, 0.0), v(0.5, 0.0), &c, 0.05));
        // grazing: clear of the surface but within the margin D_l
        let c = Circle::new(1.0, 0.13, 0.1);
        assert!(!occludes(v(0.0, 0.0), v(2.0, 0.0), &c, 0.0));
        assert!(occludes(v(0.0, 0.0), v(2.0, 0.0), &c, 0.05));
        let (k, d) =
            min_clearance(v(0.0, 0.0), v(2.0, 0.0), &[Circle::new(1.0, 1.0, 0.1), c]).unwrap();
        assert_eq!(k, 1);
        assert!((d - 0.03).abs() < 1e-12);
    }
}
