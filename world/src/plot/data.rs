//! The data side of the figures: bounding boxes, decimation of long series, runs of finite
//! points, axis ranges and labels. Nothing here draws.

use super::figures::{Frame, Scene};
use tether_common::Vec2;

/// At most this many points are drawn for one trajectory or one time series.
pub(super) const MAX_POINTS: usize = 2000;

/// An axis-aligned box of data coordinates, empty until a finite point is added.
#[derive(Debug, Clone, Copy)]
pub(super) struct Bounds {
    pub(super) x0: f64,
    pub(super) x1: f64,
    pub(super) y0: f64,
    pub(super) y1: f64,
}

impl Bounds {
    pub(super) fn empty() -> Self {
        Bounds {
            x0: f64::INFINITY,
            x1: f64::NEG_INFINITY,
            y0: f64::INFINITY,
            y1: f64::NEG_INFINITY,
        }
    }

    pub(super) fn add(&mut self, (x, y): (f64, f64)) {
        if x.is_finite() && y.is_finite() {
            self.x0 = self.x0.min(x);
            self.x1 = self.x1.max(x);
            self.y0 = self.y0.min(y);
            self.y1 = self.y1.max(y);
        }
    }

    /// With a margin of 5 % (at least 0.5 m) on each side; `[-1, 1]²` if empty (or unbounded).
    pub(super) fn padded(self) -> Self {
        let finite_size = (self.x1 - self.x0).is_finite() && (self.y1 - self.y0).is_finite();
        if self.x0 > self.x1 || self.y0 > self.y1 || !finite_size {
            return Bounds {
                x0: -1.0,
                x1: 1.0,
                y0: -1.0,
                y1: 1.0,
            };
        }
        let pad = (0.05 * (self.x1 - self.x0).max(self.y1 - self.y0)).max(0.5);
        Bounds {
            x0: self.x0 - pad,
            x1: self.x1 + pad,
            y0: self.y0 - pad,
            y1: self.y1 + pad,
        }
    }
}

pub(super) fn finite(p: &Vec2) -> bool {
    p.x.is_finite() && p.y.is_finite()
}

/// The extent of a scene: obstacles (with their radii), centre line and target.
pub(super) fn scene_bounds(scene: &Scene) -> Bounds {
    let mut b = Bounds::empty();
    for c in scene.obstacles.iter().filter(|c| c.radius.is_finite()) {
        let r = c.radius.abs();
        b.add((c.center.x - r, c.center.y - r));
        b.add((c.center.x + r, c.center.y + r));
    }
    scene.centre_line.iter().for_each(|p| b.add((p.x, p.y)));
    if let Some(t) = scene.target {
        b.add((t.x, t.y));
    }
    b
}

/// Every `stride`-th point so that at most `max` remain, always keeping the last.
pub(super) fn decimate<T: Copy>(points: &[T], max: usize) -> Vec<T> {
    if points.len() <= max || max < 2 {
        return points.to_vec();
    }
    let stride = points.len().div_ceil(max - 1);
    let mut out: Vec<T> = points.iter().copied().step_by(stride).collect();
    let last = points.len() - 1;
    if last / stride * stride != last {
        out.push(points[last]);
    }
    out
}

/// Drops points closer than `tol` to the last kept one (keeping the last point).
pub(super) fn thin_by_distance(points: &[(f64, f64)], tol: f64) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::with_capacity(points.len());
    for (i, &p) in points.iter().enumerate() {
        match out.last() {
            Some(&q) if i + 1 < points.len() && (p.0 - q.0).hypot(p.1 - q.1) < tol => {}
            _ => out.push(p),
        }
    }
    out
}

/// Keeps each bucket's first, lowest, highest and last point (in order) so that a time series
/// of any length keeps its spikes within about `max` points.
pub(super) fn decimate_min_max(points: &[(f64, f64)], max: usize) -> Vec<(f64, f64)> {
    if points.len() <= max || max < 8 {
        return points.to_vec();
    }
    let bucket = points.len().div_ceil(max / 4);
    let mut out = Vec::with_capacity(max + 4);
    for chunk in points.chunks(bucket) {
        let lo = (0..chunk.len())
            .min_by(|&a, &b| chunk[a].1.total_cmp(&chunk[b].1))
            .unwrap_or(0);
        let hi = (0..chunk.len())
            .max_by(|&a, &b| chunk[a].1.total_cmp(&chunk[b].1))
            .unwrap_or(0);
        let mut keep = vec![0, lo, hi, chunk.len() - 1];
        keep.sort_unstable();
        keep.dedup();
        out.extend(keep.into_iter().map(|i| chunk[i]));
    }
    out
}

/// The runs of finite points of a series (a NaN breaks the line).
pub(super) fn finite_segments(series: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut current = Vec::new();
    for &(x, y) in series {
        if x.is_finite() && y.is_finite() {
            current.push((x, y));
        } else if !current.is_empty() {
            out.push(std::mem::take(&mut current));
        }
    }
    if !current.is_empty() {
        out.push(current);
    }
    out
}

/// The runs of finite points of a polyline.
pub(super) fn finite_runs(line: &[Vec2]) -> Vec<Vec<(f64, f64)>> {
    finite_segments(&line.iter().map(|p| (p.x, p.y)).collect::<Vec<_>>())
}

/// Axis ranges of a time series: the steps of `frames` and `[min(0, lo), hi]` of the values,
/// never of zero width.
pub(super) fn series_ranges(
    frames: &[Frame],
    values: impl Iterator<Item = f64>,
) -> ((f64, f64), (f64, f64)) {
    let (k0, k1) = frames
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), f| {
            (a.min(f.step as f64), b.max(f.step as f64))
        });
    let x = if k0 > k1 {
        (0.0, 1.0)
    } else if k1 - k0 < 1.0 {
        (k0 - 1.0, k1 + 1.0)
    } else {
        (k0, k1)
    };
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((0.0_f64, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    let hi = if hi.is_finite() { hi.max(lo) } else { lo };
    let span = hi - lo;
    let y = if span <= f64::EPSILON * hi.abs().max(1.0) {
        (lo, lo + hi.abs().max(1.0))
    } else {
        (lo, hi + 0.08 * span)
    };
    (x, y)
}

/// How many labels a step axis of `span` steps gets: no more than there are whole steps.
pub(super) fn step_labels(span: f64) -> usize {
    if span >= 10.0 {
        10
    } else {
        span.max(1.0) as usize + 1
    }
}

/// A coordinate label: whole numbers without decimals, others with at most three.
pub(super) fn number_label(v: f64) -> String {
    if (v - v.round()).abs() < 1e-9 {
        format!("{:.0}", v.round() + 0.0)
    } else {
        let s = format!("{v:.3}");
        s.trim_end_matches('0').to_string()
    }
}
