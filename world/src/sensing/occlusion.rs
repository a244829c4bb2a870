//! The directions from one agent, binned, for the visibility test of (3.6)-(3.7): which near
//! circles a ray in a direction may pass through (their cones), and how far each direction
//! is certainly blocked (a circle whose cone, narrowed, holds the whole bin). Both only prune
//! the exact per-sample tests of [`super::Sensors::visible_among`]; they never decide a
//! sample the exact test would decide otherwise.

use super::CONE_MARGIN;
use tether_common::{Circle, Vec2};

/// Directions binned by [`pseudo_angle`] to find a ray's candidate occluders: 128 bins of
/// at least 1.4 degrees.
const BINS: usize = 128;

/// Directions binned by [`pseudo_angle`] for the certain blocking depth: finer, so that a
/// circle's cone holds whole bins.
const DEPTH_BINS: usize = 512;

/// Slack on bin edges (in bins): far above the rounding of a pseudo-angle (1e-13 bins), far
/// below the angle [`CONE_MARGIN`] turns a cone by.
const EDGE: f64 = 1e-7;

/// A stand-in for the angle of `v` in `[0, 4]`, increasing with it counter-clockwise from
/// +x: cheaper than `atan2`, and only compared with itself.
fn pseudo_angle(v: Vec2) -> f64 {
    let s = v.x.abs() + v.y.abs();
    let p = if s > 0.0 { v.x / s } else { 1.0 };
    if v.y >= 0.0 {
        1.0 - p
    } else {
        3.0 + p
    }
}

/// The bin of direction `v` among `bins`.
fn bin_of(v: Vec2, bins: usize) -> usize {
    ((pseudo_angle(v) * (bins as f64 / 4.0)) as usize).min(bins - 1)
}

/// `v.floor() as i64` without the call to `floor` (this target has no rounding
/// instruction): the same integer for every `v`, NaN and infinities included.
fn floor_i64(v: f64) -> i64 {
    let t = v as i64;
    if (t as f64) > v {
        t.saturating_sub(1)
    } else {
        t
    }
}

/// `v.ceil() as i64`, likewise.
fn ceil_i64(v: f64) -> i64 {
    let t = v as i64;
    if (t as f64) < v {
        t.saturating_add(1)
    } else {
        t
    }
}

/// The tangent directions from `x` of the circle at `c` of radius `r`, clockwise side first,
/// as pseudo-angles; `None` when `x` is within `r` of the centre.
fn tangents(x: Vec2, c: Vec2, r: f64) -> Option<Cone> {
    let to = c - x;
    let d = to.norm();
    if !(r > 0.0 && d > r) {
        return None;
    }
    // `to` turned by -+ asin(r / d)
    let (sin, cos) = (r / d, (1.0 - (r / d) * (r / d)).sqrt());
    let lo = Vec2::new(cos * to.x + sin * to.y, cos * to.y - sin * to.x);
    let hi = Vec2::new(cos * to.x - sin * to.y, cos * to.y + sin * to.x);
    Some((pseudo_angle(lo), pseudo_angle(hi)))
}

/// Tangent pseudo-angles as positions among `bins` (continuous, the second one past the
/// first, `+ bins` when the cone holds direction +x).
fn scaled((lo, hi): (f64, f64), bins: usize) -> (f64, f64) {
    let scale = bins as f64 / 4.0;
    let (lo, mut hi) = (lo * scale, hi * scale);
    if hi < lo {
        hi += bins as f64;
    }
    (lo, hi)
}

/// The bins (among `bins`, counter-clockwise, unwrapped: reduce them modulo `bins`) that a
/// cone of tangent pseudo-angles `widened` (of a circle widened by [`CONE_MARGIN`]) may
/// touch, every bin when there is no cone (`x` is in, or next to, the circle).
fn touched(widened: Option<(f64, f64)>, bins: usize) -> (i64, i64) {
    let n = bins as i64;
    match widened.map(|t| scaled(t, bins)) {
        Some((lo, hi)) => {
            let first = floor_i64(lo - EDGE);
            (first, floor_i64(hi + EDGE).min(first + n - 1))
        }
        None => (0, n - 1),
    }
}

/// For one agent, what may block each direction. Its buffers are kept from one agent's
/// test to the next ([`Occluders::fill`]).
#[derive(Default)]
pub(super) struct Occluders {
    /// `starts[b]..starts[b + 1]` of `entries` is bin `b`'s list: the near circles (by
    /// position in the nearest-first order) whose cone may hold a direction of the bin,
    /// nearest first.
    starts: Vec<usize>,
    entries: Vec<u32>,
    /// Per bin of [`DEPTH_BINS`]: the least centre distance of a circle whose cone, narrowed
    /// by [`CONE_MARGIN`], holds the whole bin. A ray of the bin longer than that passes
    /// through the circle at least `CONE_MARGIN` deep: it is hidden.
    depth: Vec<f64>,
    /// Per near circle: the first and last depth bins its widened cone touches, or `None`.
    spans: Vec<Option<(i64, i64)>>,
    /// Scratch of [`Occluders::fill`]: each near circle's cones, its bins, the fill cursors.
    cones: Vec<(Option<Cone>, Option<Cone>)>,
    ranges: Vec<(i64, i64)>,
    fill: Vec<usize>,
}

/// A circle's two tangent directions from a point, clockwise side first, as pseudo-angles
/// (what [`tangents`] gives).
type Cone = (f64, f64);

impl Occluders {
    /// Bins the circles `near` (index and surface distance, nearest first) as seen from `x`,
    /// in place of what was binned before.
    pub(super) fn fill(&mut self, x: Vec2, near: &[(usize, f64)], obstacles: &[Circle]) {
        // each circle's cones once: widened (for the candidate lists and the spans) and
        // narrowed (for the depth)
        self.cones.clear();
        self.cones.extend(near.iter().map(|&(k, _)| {
            let c = &obstacles[k];
            (
                tangents(x, c.center, c.radius + CONE_MARGIN),
                tangents(x, c.center, c.radius - CONE_MARGIN),
            )
        }));
        self.ranges.clear();
        self.ranges
            .extend(self.cones.iter().map(|c| touched(c.0, BINS)));
        self.bin_candidates();
        self.bin_depths(x, near, obstacles);
    }

    /// The candidate lists from `ranges`: a counting sort, so each bin's list keeps the
    /// nearest-first order.
    fn bin_candidates(&mut self) {
        let n = BINS as i64;
        self.starts.clear();
        self.starts.resize(BINS + 1, 0);
        for &(first, last) in &self.ranges {
            for b in first..=last {
                self.starts[b.rem_euclid(n) as usize + 1] += 1;
            }
        }
        for b in 0..BINS {
            self.starts[b + 1] += self.starts[b];
        }
        self.fill.clear();
        self.fill.extend_from_slice(&self.starts);
        self.entries.clear();
        self.entries.resize(self.starts[BINS], 0);
        for (p, &(first, last)) in self.ranges.iter().enumerate() {
            for b in first..=last {
                let b = b.rem_euclid(n) as usize;
                self.entries[self.fill[b]] = p as u32;
                self.fill[b] += 1;
            }
        }
    }

    /// The certain blocking depth per bin and each circle's span, from `cones`.
    fn bin_depths(&mut self, x: Vec2, near: &[(usize, f64)], obstacles: &[Circle]) {
        self.depth.clear();
        self.depth.resize(DEPTH_BINS, f64::INFINITY);
        self.spans.clear();
        let n = DEPTH_BINS as i64;
        for (&(k, _), &(widened, narrowed)) in near.iter().zip(&self.cones) {
            let c = &obstacles[k];
            if let Some((lo, hi)) = narrowed.map(|t| scaled(t, DEPTH_BINS)) {
                let distance = (c.center - x).norm();
                let (first, last) = (ceil_i64(lo + EDGE), floor_i64(hi - EDGE) - 1);
                for b in first..=last.min(first + n - 1) {
                    let slot = &mut self.depth[b.rem_euclid(n) as usize];
                    *slot = slot.min(distance);
                }
            }
            self.spans
                .push(widened.map(|_| touched(widened, DEPTH_BINS)));
        }
    }

    /// The circles (positions in the nearest-first order) that may hide a point in
    /// direction `ray`, nearest first: a ray can only pass through a circle whose cone
    /// holds its direction.
    pub(super) fn towards(&self, ray: Vec2) -> &[u32] {
        let b = bin_of(ray, BINS);
        &self.entries[self.starts[b]..self.starts[b + 1]]
    }

    /// Whether every point of near circle `p` (its surface `distance` away) is certainly
    /// hidden: each direction of its cone is blocked, by a circle centred nearer than it,
    /// passed through `CONE_MARGIN` deep. Every sample would fail the exact test then.
    pub(super) fn hidden(&self, p: usize, distance: f64) -> bool {
        let n = DEPTH_BINS as i64;
        self.spans[p].is_some_and(|(first, last)| {
            (first..=last).all(|b| self.depth[b.rem_euclid(n) as usize] < distance - 1e-9)
        })
    }
}
