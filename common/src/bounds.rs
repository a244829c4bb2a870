//! The step-length bounds of the gradient controller (thesis 3.2.2 and Theorems 2-3 of \[2\],
//! (3.34)-(3.37)), reconstructed: every formula below is derived here from the condition it
//! must keep, not copied from \[2\], which tether does not have.
//!
//! # Setting
//!
//! Everything is in the moving agent's local frame: it is at the origin and moves along the
//! unit direction `d` by a length `s >= 0`, straight, so during the step it is at `t s d`,
//! `t in [0, 1]` (the thesis's "convexity": safe on the whole segment from `x_i(k)` to
//! `x_i(k+1)`, not only at its end). Each bound is the largest `s` (m) for which its
//! condition holds on the whole step, `f64::INFINITY` when the condition cannot bind along
//! `d`. Every limit is tightened by [`BACKOFF`] so that rounding in another agent's frame
//! (simultaneous update) cannot turn an equality into a violation.
//!
//! What the other end of a constraint does during the step depends on the update mode
//! (decision 1 in docs/decisions.md):
//!
//! - [`UpdateMode::Sequential`]: the other agent does not move while this one does. Agents
//!   of lower id have already moved (their position is final); agents of higher id, and the
//!   leader, move later, from a view that shows this agent's new position, and keep their
//!   own bounds against it. So each bound takes the other end as fixed and is *exact*: the
//!   first contact along `d`.
//! - [`UpdateMode::Simultaneous`]: both ends move at once. Each pairwise bound is then a
//!   *share*: this agent keeps to a convex set, the other end keeps to the mirror set that
//!   it computes from its own view of the same pair, and any two points of the two sets
//!   satisfy the condition. The assumption is that every agent, the leader included
//!   (`tether_leader::BoundedLeader`), obeys the same bounds, and that both ends of an active link
//!   see it active (Assumption 3.2: no measurement error) and sense the same circles near it
//!   (range guaranteed by (3.35), see [`u_max`]).
//!
//! A condition already violated now (which the view can show after a triplet-rule change
//! or a fault) cannot be proved after the step; its bound then only lets the agent move
//! in directions that do not make the violation worse.

use crate::geometry::cross;
use crate::geometry::{closest_point_on_segment, point_segment_distance, unit_or_x};
use crate::{Circle, Params, UpdateMode, Vec2};

/// Margin (m) by which every limit of this module is tightened: the limits hold with this
/// much to spare, so that the rounding of two agents computing the same shared limit in their
/// own frames (about 1e-16 m) cannot break them.
pub const BACKOFF: f64 = 1e-9;

/// The largest step any agent takes per time step (m), from Theorems 2-3 of \[2\] as
/// reconstructed here: `min(D_o - D_l, D_s - D_o, (D_s - D_c)/2)`, never negative.
///
/// - `D_o - D_l`, the first inequality of (3.35): every point of the line of sight after the
///   step lies within `u_max` of the line of sight before it (its ends each move at most
///   `u_max`). A circle that could come within `D_l` of the new line of sight is therefore
///   within `D_l + u_max <= D_o` of the old one, while both ends are at least `D_o` from it
///   (3.3); its nearest point then projects inside the segment (onto an end only in the
///   limit case `u_max = D_o - D_l`, distance exactly `D_o`), so it lies within
///   `(D_n^2 + D_o^2)^(1/2) <= D_s` of both ends (the second inequality of (3.35), checked by
///   [`Params::validate`]). Both ends have it in range, so both apply the same shared
///   line-of-sight limit ([`line_of_sight`], simultaneous update).
/// - `D_s - D_o`, (3.37): a circle with no point within `D_s` is not sensed; after a step of
///   at most `u_max` it is still at least `D_s - u_max >= D_o` away.
/// - `(D_s - D_c)/2`, the first term of (3.36): two agents more than `D_s` apart do not sense
///   each other; after both move at most `u_max` they are still `D_s - 2 u_max >= D_c` apart.
///
/// The second term of (3.36), `(D_o^2 - D_l^2)^(1/2) - D_c/2`, would protect two agents that
/// an obstacle hides from each other: their line of sight passes within `D_l` of an obstacle
/// point that both are `D_o` from, so they are at least the chord `2 (D_o^2 - D_l^2)^(1/2)`
/// apart, and steps of `u_max` each keep them `D_c` apart. With the thesis's values the term
/// is negative: `0.087 - 0.15` for point obstacles, and for circles of radius `r = 0.05`
/// (chord `2 ((r + D_o)^2 - (r + D_l)^2)^(1/2)`) `0.112 - 0.15`. Two hidden agents can be
/// `D_c` apart, and no positive step is then safe for both. The term is left out: collisions
/// between agents within `D_s` that an obstacle hides from each other are not excluded.
pub fn u_max(params: &Params) -> f64 {
    (params.d_o - params.d_l)
        .min(params.d_s - params.d_o)
        .min(0.5 * (params.d_s - params.d_c))
        .max(0.0)
}

/// Along `d` from the origin, how far the agent stays inside the closed disk
/// `|y - centre| <= radius` that contains the origin: the larger root of
/// `s^2 - 2 s (d . centre) + |centre|^2 - radius^2 = 0` (the disk is convex, so the whole
/// segment is inside when its end is). When the origin is outside, the step may not take
/// the agent farther from the centre than it is now: `|t s d - centre| <= |centre|` on the
/// whole step, i.e. `s <= 2 d . centre`.
fn stay_inside(d: Vec2, centre: Vec2, radius: f64) -> f64 {
    let b = d.dot(&centre);
    let c0 = centre.norm_squared() - radius * radius;
    if c0 > 0.0 || radius < 0.0 {
        return (2.0 * b).max(0.0);
    }
    let root = (b * b - c0).sqrt();
    // b + root without cancellation when b < 0.
    if b >= 0.0 {
        b + root
    } else {
        -c0 / (root - b)
    }
}

/// Along `d` from the origin, how far the agent stays outside the open disk
/// `|y - centre| < radius` that does not contain the origin: the smaller positive root of
/// `s^2 - 2 s (d . centre) + |centre|^2 - radius^2 = 0`, or infinity if the ray misses the
/// disk or points away from it (`d . centre <= 0`). From inside the disk the agent may only
/// move away from the centre (`d . centre <= 0`, the distance then grows all along the step).
fn stay_outside(d: Vec2, centre: Vec2, radius: f64) -> f64 {
    let b = d.dot(&centre);
    let c0 = centre.norm_squared() - radius * radius;
    if c0 < 0.0 {
        return if b <= 0.0 { f64::INFINITY } else { 0.0 };
    }
    let disc = b * b - c0;
    if b <= 0.0 || disc < 0.0 {
        return f64::INFINITY;
    }
    // b - sqrt(disc) without cancellation.
    c0 / (b + disc.sqrt())
}

/// Along `d` from the origin, how far the agent stays in the half-plane `n . y >= beta`
/// (`n` a unit vector): `-beta / (-(n . d))` when `n . d < 0`, infinity otherwise. From
/// outside (`beta > 0`), only directions with `n . d >= 0` are allowed (non-worsening).
fn stay_in_half_plane(d: Vec2, n: Vec2, beta: f64) -> f64 {
    let nd = n.dot(&d);
    if nd >= 0.0 {
        return f64::INFINITY;
    }
    (-beta).max(0.0) / -nd
}

/// The maximum-distance condition for one active link `j in N_i^sigma` (condition 1 of
/// 3.2.2, the bounds `u^con1`, `u^con2` of (3.34)): after the step, and during it,
/// `||x_i - x_j|| <= D_n`. `neighbour` is `x_j - x_i`, `d` the unit direction.
///
/// - Sequential: `x_j` is fixed during the step, and the disk `|y - x_j| <= D_n` is convex
///   and contains the origin, so the step is safe up to where the ray leaves it:
///   `s = d.x_j + ((d.x_j)^2 + D_n^2 - |x_j|^2)^(1/2)`.
/// - Simultaneous: the link's two ends each keep to the disk of radius `D_n/2` about the
///   link's midpoint `x_j/2` (`j` computes the same disk from its view, `x_i/2` about itself).
///   Any two points of it are at most `D_n` apart, at every instant of the step since both
///   move along segments inside it. `s` is where the ray leaves that disk:
///   `s = d.m + ((d.m)^2 + D_n^2/4 - |m|^2)^(1/2)`, `m = x_j/2`. The origin is inside it
///   whenever the link is within `D_n` now. No speed assumption is needed, only that `j`
///   keeps its half: a neighbour's worst-case move of `u_max` away cannot be absorbed by a
///   bound against its old position (a link at `D_n - u_max/2` would leave no safe step).
///
/// The thesis names two connectivity bounds, `u^con1` and `u^con2`, without saying how the
/// condition splits between them; in this reconstruction one exact bound covers the whole
/// condition (what matters in (3.34) is their minimum).
pub fn connectivity(d: Vec2, neighbour: Vec2, params: &Params, update: UpdateMode) -> f64 {
    match update {
        UpdateMode::Sequential => stay_inside(d, neighbour, params.d_n - BACKOFF),
        UpdateMode::Simultaneous => stay_inside(d, 0.5 * neighbour, 0.5 * params.d_n - BACKOFF),
    }
}

/// The inter-agent collision condition for one sensed agent `j in S_i` (condition 2 of
/// 3.2.2, `u^col`, (3.2)): during and after the step, `||x_i - x_j|| >= D_c`. `other` is
/// `x_j - x_i`.
///
/// - Sequential: `x_j` is fixed; the step is safe until the ray enters the open disk
///   `|y - x_j| < D_c`: `s = d.x_j - ((d.x_j)^2 - |x_j|^2 + D_c^2)^(1/2)` when `d.x_j > 0`
///   and the ray meets the disk, infinity otherwise.
/// - Simultaneous: the buffered-Voronoi share of decision 1 in docs/decisions.md. With
///   `e = x_j/|x_j|`, the agent keeps to `e . y_i <= |x_j|/2 - D_c/2` and `j`, from its own
///   view, to the mirror half-plane `e . y_j >= |x_j|/2 + D_c/2` (both `D_c/2` from the
///   bisector); then `e . (y_j - y_i) >= D_c`, so `||y_i - y_j|| >= D_c` at every instant
///   (each moves along a segment inside its convex half-plane). Along `d`:
///   `s = (|x_j| - D_c) / (2 d.e)` when `d.e > 0`, infinity otherwise. It needs `j` to keep
///   its half, not a speed bound.
pub fn collision(d: Vec2, other: Vec2, params: &Params, update: UpdateMode) -> f64 {
    match update {
        UpdateMode::Sequential => stay_outside(d, other, params.d_c + BACKOFF),
        UpdateMode::Simultaneous => {
            let n = unit_or_x(other, Vec2::zeros());
            stay_in_half_plane(d, n, n.dot(&(0.5 * other)) + 0.5 * params.d_c + BACKOFF)
        }
    }
}

/// The obstacle condition for one sensed circle `o in O_i` (condition 3 of 3.2.2, `u^obs`,
/// (3.3) with `D_o` to the circle's surface): during and after the step the agent stays at
/// least `D_o` from the surface, i.e. outside the open disk of radius `r + D_o` about the
/// centre `c`. Obstacles are static, so in both modes the bound is the exact first contact:
/// `s = d.c - ((d.c)^2 - |c|^2 + (r + D_o)^2)^(1/2)` when `d.c > 0` and the ray meets that
/// disk, infinity otherwise.
pub fn obstacle(d: Vec2, circle: &Circle, params: &Params) -> f64 {
    stay_outside(d, circle.center, circle.radius + params.d_o + BACKOFF)
}

/// The line-of-sight condition for one active link `j in N_i^sigma` and one sensed circle
/// (condition 4 of 3.2.2, `u^los`, (3.5)): during and after the step the segment from the
/// agent to `x_j` keeps `D_l` clear of the circle, i.e. stays out of the open disk of radius
/// `R = r + D_l` about the centre `c`. `neighbour` is `x_j - x_i`.
///
/// - Simultaneous: let `l` be the point of the current segment nearest to `c` and
///   `a = (l - c)/|l - c|`. Every point `p` of the current segment has `a.(p - c) >= |l - c|`
///   (the nearest point of a convex set), so both ends are in the half-plane
///   `H = {y : a.y >= a.c + R}` while the clearance is at least `D_l`. If both ends keep to
///   `H` (`j` computes the same `l`, `a` and `H` from its view), every segment between them,
///   at every instant, is in `H`, whose distance to `c` is `R`. Along `d`:
///   `s = (a.(0 - c) - R) / (-(a.d))` when `a.d < 0`, infinity otherwise. This relies on `j`
///   sensing the circle: in range by (3.35) (see [`u_max`]), not hidden behind another one.
/// - Sequential: `x_j` is fixed, so the segments swept by the step fill the triangle
///   `(0, s d, x_j)`, and the bound is the first `s` at which the segment `[s d, x_j]` touches
///   the disk. By continuity that happens first either (A) at its moving end, where the ray
///   `s d` enters the disk (as in [`obstacle`]), or (C) at an interior point, where the
///   segment is tangent to the circle of radius `R`: `s d` then lies on one of the two tangent
///   lines from `x_j`, beyond the tangent point. With `w = c - x_j`, `L = |w|`,
///   `sin b = R/L`, the tangent directions are `e = rot(+-b) w/L`, the tangent points lie at
///   `(L^2 - R^2)^(1/2)` along them, and `s d = x_j + mu e` gives
///   `s = cross(x_j, e)/cross(d, e)`, `mu = cross(x_j, d)/cross(d, e)`; a candidate needs
///   `s >= 0` and `mu >= (L^2 - R^2)^(1/2)` (up to 1e-12, then counted as contact at once).
///   The bound is the smallest candidate, and never less than the half-plane bound above
///   (which is also sufficient with `x_j` fixed).
pub fn line_of_sight(
    d: Vec2,
    neighbour: Vec2,
    circle: &Circle,
    params: &Params,
    update: UpdateMode,
) -> f64 {
    let radius = circle.radius + params.d_l + BACKOFF;
    let c = circle.center;
    let l = closest_point_on_segment(c, Vec2::zeros(), neighbour).point;
    let a = unit_or_x(c, l);
    let shared = stay_in_half_plane(d, a, a.dot(&c) + radius);
    match update {
        UpdateMode::Simultaneous => shared,
        UpdateMode::Sequential => shared.max(swept_line_of_sight(d, neighbour, c, radius)),
    }
}

/// Tolerance (m) on the parameters of a tangent crossing, far below [`BACKOFF`].
const ROUNDING: f64 = 1e-12;

/// The exact sequential line-of-sight bound (case (A) and (C) of [`line_of_sight`]); 0 when
/// the current segment is within `radius` of `c` already.
fn swept_line_of_sight(d: Vec2, q: Vec2, c: Vec2, radius: f64) -> f64 {
    if point_segment_distance(c, Vec2::zeros(), q) < radius {
        return 0.0;
    }
    // (A): the moving end enters the disk.
    let mut best = stay_outside(d, c, radius);
    // (C): the segment becomes tangent at an interior point.
    let w = c - q;
    let len = w.norm();
    if len <= radius {
        return 0.0;
    }
    let tangent = (len * len - radius * radius).sqrt();
    let (sin_b, cos_b) = (radius / len, tangent / len);
    let u = w / len;
    let perp = Vec2::new(-u.y, u.x);
    for sign in [1.0, -1.0] {
        let e = cos_b * u + sign * sin_b * perp;
        let den = cross(d, e);
        if den.abs() < 1e-15 {
            continue;
        }
        let s = cross(q, e) / den;
        let mu = cross(q, d) / den;
        // A link right at its limit has the origin on a tangent line: its crossing at
        // s = 0 can come out at -1e-17. Taking such a crossing as 0 is conservative, and the
        // half-plane bound still lets the agent move out of the shadow.
        if s > -ROUNDING && mu >= tangent - ROUNDING {
            best = best.min(s.max(0.0));
        }
    }
    best
}

/// What the bounds of one step look at, in the agent's local frame.
#[derive(Debug, Clone, Copy)]
pub struct Scene<'a> {
    /// Offsets `x_j - x_i` of the agents whose link is kept: `N_i^sigma` for a follower,
    /// every sensed agent within `D_n` for the leader.
    pub links: &'a [Vec2],
    /// Offsets of every sensed agent `S_i` (collision).
    pub agents: &'a [Vec2],
    /// The sensed circles `O_i`, centres relative to the agent.
    pub obstacles: &'a [Circle],
}

/// The bounds of one step along one direction (m), each the minimum over its agents,
/// links or circles (infinity when nothing binds): the terms of the minimum in (3.34) and
/// the unnumbered equation after (3.37).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepBounds {
    /// The unit direction they were computed for.
    pub direction: Vec2,
    /// `u_max` (Theorems 2-3, [`u_max`]).
    pub u_max: f64,
    /// `u^con` = min(`u^con1`, `u^con2`): [`connectivity`] over the links.
    pub con: f64,
    /// `u^col`: [`collision`] over the sensed agents.
    pub col: f64,
    /// `u^obs`: [`obstacle`] over the sensed circles.
    pub obs: f64,
    /// `u^los`: [`line_of_sight`] over the links and sensed circles.
    pub los: f64,
}

impl StepBounds {
    /// Every bound along the unit direction `d`, under the update mode `update`, with the
    /// speed limit `u_max`.
    pub fn compute(
        d: Vec2,
        scene: &Scene,
        params: &Params,
        update: UpdateMode,
        u_max: f64,
    ) -> Self {
        // Unlike f64::min, a NaN (which finite views cannot produce) is kept, not dropped.
        let min = |it: &mut dyn Iterator<Item = f64>| {
            it.fold(f64::INFINITY, |a, b| if b.is_nan() { b } else { a.min(b) })
        };
        Self {
            direction: d,
            u_max,
            con: min(&mut scene
                .links
                .iter()
                .map(|&x| connectivity(d, x, params, update))),
            col: min(&mut scene
                .agents
                .iter()
                .map(|&x| collision(d, x, params, update))),
            obs: min(&mut scene.obstacles.iter().map(|c| obstacle(d, c, params))),
            los: min(&mut scene.links.iter().flat_map(|&x| {
                scene
                    .obstacles
                    .iter()
                    .map(move |c| line_of_sight(d, x, c, params, update))
            })),
        }
    }

    /// The step length they allow: `min(u_max, u^con, u^col, u^obs, u^los)`; 0 if any of
    /// them is NaN.
    pub fn min(&self) -> f64 {
        let all = [self.u_max, self.con, self.col, self.obs, self.los];
        if all.iter().any(|b| b.is_nan()) {
            return 0.0;
        }
        all.into_iter().fold(f64::INFINITY, f64::min)
    }
}

/// A bounded step along a wanted input.
pub struct Step {
    /// The input to apply (m): along `wanted`, of length `min(length, bounds)`; zero when
    /// blocked.
    pub input: Vec2,
    /// The bounds along it, when it asked for a move.
    pub bounds: Option<StepBounds>,
    /// A bound cut the step short of `length`.
    pub cut: bool,
    /// A non-zero (or non-finite) wanted input and no step allowed along it.
    pub blocked: bool,
}

/// (3.34): the input along `wanted` of length `min(length, bounds)`; exactly
/// `wanted * length/|wanted|` when no bound cuts it.
pub fn bounded_step(
    wanted: Vec2,
    length: f64,
    scene: &Scene,
    params: &Params,
    update: UpdateMode,
    u_max: f64,
) -> Step {
    let norm = wanted.norm();
    if !norm.is_finite() || !length.is_finite() {
        return Step {
            input: Vec2::zeros(),
            bounds: None,
            cut: true,
            blocked: true,
        };
    }
    if norm == 0.0 || length <= 0.0 {
        return Step {
            input: Vec2::zeros(),
            bounds: None,
            cut: false,
            blocked: false,
        };
    }
    let d = wanted / norm;
    let bounds = StepBounds::compute(d, scene, params, update, u_max);
    let limit = bounds.min();
    let cut = limit < length;
    let blocked = limit.is_nan() || limit <= 0.0;
    let input = if blocked {
        Vec2::zeros()
    } else if cut {
        limit * d
    } else {
        wanted * (length / norm)
    };
    Step {
        input,
        bounds: Some(bounds),
        cut,
        blocked,
    }
}
