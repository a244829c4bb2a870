//! The convex safe set of one MPC step: the thesis's hard limits ("the potential goes to
//! infinity", decision 4 in docs/decisions.md) as half-planes and balls fixed for the step,
//! and how far the agent can get by each stage.

use super::problem::{Problem, Stage};
use crate::qp::{self, Qp};
use crate::SolverSettings;
use std::f64::consts::SQRT_2;
use tether_common::geometry::{unit_or_x, Segment};
use tether_common::{Circle, UpdateMode, Vec2};

/// `normal . y_t >= bound`: a keep-out limit as a half-plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HalfPlane {
    /// The stage it constrains.
    pub stage: usize,
    /// Its unit normal, pointing into the safe side.
    pub normal: Vec2,
    /// Its offset (m), already tightened by the constraint back-off.
    pub bound: f64,
}

/// `||y_t - centre|| <= radius`: the link limit `D_n` as an exact second-order cone.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ball {
    /// The stage it constrains.
    pub stage: usize,
    /// The neighbour's position.
    pub centre: Vec2,
    /// `D_n` less the back-off (m).
    pub radius: f64,
}

/// The convex safe set of one step: an inner approximation of the thesis's limits, built at
/// the current configuration ([`Limits::new`]) or with its keep-out half-planes
/// re-linearised at an SCP iterate ([`Limits::at`]). Only limits that can
/// bind within the step's reach (`max_step` per axis and stage) are kept, which is exact: the
/// others hold for every admissible input.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Limits {
    /// Collision, obstacle and line-of-sight limits.
    pub half_planes: Vec<HalfPlane>,
    /// The link limits `||y - x_j|| <= D_n` (2.6) of the active links, per stage.
    pub balls: Vec<Ball>,
}

impl Limits {
    /// Builds the safe set of `problem` at the current configuration (`y = 0`):
    /// - collision (3.2) against every sensed agent: in [`UpdateMode::Simultaneous`], the
    ///   buffered-Voronoi half-plane `n . (y - x_j/2) >= D_c/2` (safe whatever `j` does if `j`
    ///   keeps its own); in [`UpdateMode::Sequential`], the tangent `n . (y - x_j) >= D_c`;
    ///   `n` the unit vector from `x_j` to the agent;
    /// - obstacles (3.3), the tangent to the circle grown by `D_o`: `n . (y - c) >= r + D_o`;
    /// - line of sight (3.5) for each active link and circle, with `l` the point of the
    ///   current segment closest to the centre and `a = (l - c)/||l - c||`:
    ///   `a . y >= a . c + r + D_l` (the neighbour's end already satisfies it, and a neighbour
    ///   that computes the same limit keeps its end there too);
    /// - the link limit `||y - x_j|| <= D_n` for each active link (2.6).
    pub fn new(problem: &Problem, settings: &SolverSettings) -> Self {
        Self::at(
            problem,
            settings,
            &vec![Vec2::zeros(); problem.stages.len()],
        )
    }

    /// The safe set of `problem` with its keep-out half-planes linearised at the positions
    /// `ys` (one per stage, each safe) instead of at the current configuration: the tangents
    /// at the points nearest `ys[t]`, so `ys[t]` stays feasible and each half-plane still
    /// lies inside the thesis's limit (an inner approximation, as at `y = 0`). Re-linearised:
    /// the obstacle limits, and in [`UpdateMode::Sequential`] the collision and line-of-sight
    /// limits too (the others stand still). In [`UpdateMode::Simultaneous`] the collision
    /// half-plane stays the buffered-Voronoi one and the line-of-sight one stays on the
    /// current segment: their safety rests on the other agent building the same one. A
    /// yielded-to agent keeps its half-plane at `y = 0`. `ys` all zero gives [`Limits::new`].
    pub fn at(problem: &Problem, settings: &SolverSettings, ys: &[Vec2]) -> Self {
        Self::at_with(problem, settings, ys, None)
    }

    /// [`Limits::at`] with the line-of-sight half-planes `sight` of [`sight_planes`] when
    /// they do not depend on `ys` (simultaneous updates): the same limits, in the same order.
    pub fn at_with(
        problem: &Problem,
        settings: &SolverSettings,
        ys: &[Vec2],
        sight: Option<&SightPlanes>,
    ) -> Self {
        let p = problem.params;
        let backoff = settings.constraint_backoff;
        let mut limits = Self::default();
        let origin = Vec2::zeros();
        let sequential = problem.update == UpdateMode::Sequential;
        for (t, stage) in problem.stages.iter().enumerate() {
            let reach = reach(settings, t) + settings.relevance_margin;
            let y = ys[t];
            // Within the input box the smallest `n . y` is `-(t+1) max_step ||n||_1`: a
            // half-plane whose bound lies below that (less the margin) can never bind.
            let corner = (t + 1) as f64 * settings.max_step;
            let mut push = |normal: Vec2, bound: f64| {
                if bound > -corner * normal.lp_norm(1) - settings.relevance_margin {
                    limits.half_planes.push(HalfPlane {
                        stage: t,
                        normal,
                        bound,
                    });
                }
            };
            for (k, &x) in stage.agents.iter().enumerate() {
                let yields = stage.yields.get(k).copied().unwrap_or(false);
                let (n, bound) = collision_plane(problem, x, yields, y, backoff);
                push(n, bound);
            }
            // circles too far to give a plane `push` keeps are skipped unbuilt (3.3)
            let far = obstacle_reach(y, corner, settings, p.d_o);
            let here = Segment::new(y, y);
            for c in problem.obstacles {
                if !here.surely_beyond(c.center, far + c.radius) {
                    let (n, bound) = obstacle_plane(problem, c, y, backoff);
                    push(n, bound);
                }
            }
            let end = if sequential { y } else { origin };
            match sight {
                Some(planes) => planes[t].iter().for_each(|&(a, bound)| push(a, bound)),
                None => {
                    let far = sight_reach(end, corner, settings, p.d_l);
                    sight_stage(problem, stage, end, backoff, far, &mut push)
                }
            }
            for (k, l) in stage.links.iter().enumerate() {
                // (3.4) about where the neighbour will be (a body: moved on, decision 14)
                let centre = l.position + stage.link_moves.get(k).copied().unwrap_or_default();
                if centre.norm() + reach >= p.d_n - backoff {
                    limits.balls.push(Ball {
                        stage: t,
                        centre,
                        radius: p.d_n - backoff,
                    });
                }
            }
        }
        limits
    }

    /// Writes the limits into `qp`: the half-planes as rows, then the balls as cones, those of
    /// stage 0 relaxed by the violation column `v` (the soft solve) and those of the
    /// predicted stages by `w`, where present.
    pub fn write(&self, qp: &mut Qp, v: Option<usize>, w: Option<usize>) {
        let relax = |stage: usize| if stage == 0 { v } else { w };
        for hp in &self.half_planes {
            let relaxed = relax(hp.stage).map(|v| (v, -1.0));
            qp.le_from(qp::dot(hp.stage, -hp.normal).chain(relaxed), -hp.bound);
        }
        for b in &self.balls {
            qp.cones
                .push(qp::ball(b.stage, b.centre, b.radius, relax(b.stage)));
        }
    }

    /// The largest violation of a limit on stage 0, the step actually taken, by the positions
    /// `ys` (m; 0 or less when safe).
    pub fn violation(&self, ys: &[Vec2]) -> f64 {
        self.violation_where(ys, |t| t == 0)
    }

    /// The largest violation of a limit on the predicted stages `t >= 1` (m). These rest on
    /// extrapolated neighbours, so the MPC treats them as soft: penalised, never blocking.
    pub fn predicted_violation(&self, ys: &[Vec2]) -> f64 {
        self.violation_where(ys, |t| t > 0)
    }

    fn violation_where(&self, ys: &[Vec2], stage: impl Fn(usize) -> bool) -> f64 {
        let planes = self
            .half_planes
            .iter()
            .filter(|h| stage(h.stage))
            .map(|h| h.bound - h.normal.dot(&ys[h.stage]));
        let balls = self
            .balls
            .iter()
            .filter(|b| stage(b.stage))
            .map(|b| (ys[b.stage] - b.centre).norm() - b.radius);
        planes.chain(balls).fold(f64::NEG_INFINITY, f64::max)
    }
}

/// The collision limit (3.2) against the agent sensed at `x` (`yields`: the follower yields
/// to it, option `abreast_yield`) for a point linearised at `at`, as `n . y >= bound`: in
/// [`UpdateMode::Simultaneous`] the buffered-Voronoi half-plane `n . (y - x/2) >= D_c/2` of
/// the current configuration (whatever `at`), in [`UpdateMode::Sequential`] the tangent
/// `n . (y - x) >= D_c` with `n` from `x` to `at` (to the origin when yielding); the
/// back-off added. A yielding follower keeps `eps_c` more, but never past where it stands.
pub fn collision_plane(
    problem: &Problem,
    x: Vec2,
    yields: bool,
    at: Vec2,
    backoff: f64,
) -> (Vec2, f64) {
    let p = problem.params;
    let origin = Vec2::zeros();
    let (offset, gap, from) = match problem.update {
        UpdateMode::Simultaneous => (0.5 * x, 0.5 * p.d_c, origin),
        UpdateMode::Sequential if yields => (x, p.d_c, origin),
        UpdateMode::Sequential => (x, p.d_c, at),
    };
    let n = unit_or_x(x, from);
    let bound = n.dot(&offset) + gap + backoff;
    if yields {
        // yielding: eps_c more, but never past where the agent stands (y = 0)
        (n, (bound + p.eps_c).min(bound.max(0.0)))
    } else {
        (n, bound)
    }
}

/// The obstacle limit (3.3) of circle `c` for a point linearised at `at`: the tangent to the
/// circle grown by `D_o` at the point nearest `at`, `n . y >= n . c + r + D_o` (back-off
/// added).
pub fn obstacle_plane(problem: &Problem, c: &Circle, at: Vec2, backoff: f64) -> (Vec2, f64) {
    let n = unit_or_x(c.center, at);
    (
        n,
        n.dot(&c.center) + c.radius + problem.params.d_o + backoff,
    )
}

/// How far from `y` (less the radius) a circle's centre must lie for its obstacle plane
/// (3.3) at `y` to fail `push`'s test in [`Limits::at_with`], `corner` being the stage's
/// `(t+1) max_step`: the plane is `n . y' >= n . c + r + D_o + backoff` with `n` the unit
/// vector from `c` to `y`, and `n . c <= |y| - |y - c|`, so from `|y - c| >= far + r` on its
/// bound is at most `-corner sqrt 2 - margin`, below the test's `-corner ||n||_1 - margin`.
fn obstacle_reach(y: Vec2, corner: f64, settings: &SolverSettings, d_o: f64) -> f64 {
    y.norm() + corner * SQRT_2 + settings.relevance_margin + d_o + settings.constraint_backoff
}

/// How far from the line of sight `end`-`x_j` (less the radius) a circle's centre must lie
/// for its line-of-sight plane (3.5) to fail `push`'s test in [`Limits::at_with`], `corner`
/// being the stage's `(t+1) max_step`: the plane is `a . y >= a . c + r + D_l + backoff`
/// with `a` the unit vector from `c` to the segment's point `l` nearest it, so
/// `a . c = a . l - |l - c|`, and `a . l <= a . end <= |end|` (`l` is the projection of `c`
/// onto the segment); from `|l - c| >= far + r` on its bound is at most
/// `-corner sqrt 2 - margin`, below the test's `-corner ||a||_1 - margin`.
fn sight_reach(end: Vec2, corner: f64, settings: &SolverSettings, d_l: f64) -> f64 {
    end.norm() + corner * SQRT_2 + settings.relevance_margin + d_l + settings.constraint_backoff
}

/// How far the agent can get by stage `t` under the input box: `(t+1) max_step sqrt(2)`.
pub fn reach(settings: &SolverSettings, t: usize) -> f64 {
    (t + 1) as f64 * settings.max_step * SQRT_2
}

/// Per stage, the line-of-sight half-planes `(a, bound)` (3.5) before the reach filter,
/// in [`Limits::at`]'s order.
pub type SightPlanes = Vec<Vec<(Vec2, f64)>>;

/// The line-of-sight half-planes of every stage when they are fixed for the step (in
/// [`UpdateMode::Simultaneous`] they stay on the current segment whatever the iterate);
/// `None` in sequential updates, where they follow the iterate.
pub fn sight_planes(problem: &Problem, settings: &SolverSettings) -> Option<SightPlanes> {
    (problem.update != UpdateMode::Sequential).then(|| {
        let backoff = settings.constraint_backoff;
        let stages = problem.stages.iter();
        stages
            .map(|stage| {
                let mut planes = Vec::new();
                let mut keep = |a: Vec2, bound: f64| planes.push((a, bound));
                let every = f64::INFINITY;
                sight_stage(problem, stage, Vec2::zeros(), backoff, every, &mut keep);
                planes
            })
            .collect()
    })
}

/// The line-of-sight half-plane (3.5) of each active link and circle of `stage`, for the
/// agent's end of the segment at `end`: `a . y >= a . c + r + D_l` (tightened by
/// `backoff`), handed to `push`; circles surely `far` (plus their radius) or more from the
/// segment are skipped unbuilt ([`sight_reach`]; infinite: none).
fn sight_stage(
    problem: &Problem,
    stage: &Stage,
    end: Vec2,
    backoff: f64,
    far: f64,
    push: &mut impl FnMut(Vec2, f64),
) {
    let d_l = problem.params.d_l;
    for l in &stage.links {
        let sight = Segment::new(end, l.position);
        for c in problem.obstacles {
            if sight.surely_beyond(c.center, far + c.radius) {
                continue;
            }
            let sp = sight.closest(c.center);
            let a = unit_or_x(c.center, sp.point);
            push(a, a.dot(&c.center) + c.radius + d_l + backoff);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tether_tests::Rng;

    /// One of three stages' `corner`, `(t+1) max_step`, and a point inside its input box.
    fn stage_point(rng: &mut Rng, s: &SolverSettings) -> (f64, Vec2) {
        let corner = (rng.below(3) + 1) as f64 * s.max_step;
        let y = Vec2::new(rng.uniform(-corner, corner), rng.uniform(-corner, corner));
        (corner, y)
    }

    /// A circle centred within 2.5 m on each axis, of radius up to 0.3 m.
    fn circle(rng: &mut Rng) -> Circle {
        let (x, y) = (rng.uniform(-2.5, 2.5), rng.uniform(-2.5, 2.5));
        Circle::new(x, y, rng.uniform(0.0, 0.3))
    }

    /// A circle [`obstacle_reach`] skips would have had its plane dropped by `push`'s test
    /// (the bound at or below `-corner ||n||_1 - margin`), whatever the iterate and the
    /// circle; the draws cover both sides (thousands skipped, thousands kept).
    #[test]
    fn a_skipped_circle_never_had_a_plane_to_keep() {
        let params = tether_common::Params::default();
        let problem = Problem {
            params: &params,
            update: UpdateMode::Simultaneous,
            obstacles: &[],
            stages: vec![Default::default()],
            cohesion: 0.1,
            motion: super::super::Motion::single(),
        };
        let s = SolverSettings::default();
        let mut rng = Rng::seeded(0x5eed_0b57);
        let (mut skipped, mut kept) = (0, 0);
        for _ in 0..20_000 {
            let (corner, y) = stage_point(&mut rng, &s);
            let c = circle(&mut rng);
            let backoff = s.constraint_backoff;
            let far = obstacle_reach(y, corner, &s, params.d_o);
            let (n, bound) = obstacle_plane(&problem, &c, y, backoff);
            let keeps = bound > -corner * n.lp_norm(1) - s.relevance_margin;
            if Segment::new(y, y).surely_beyond(c.center, far + c.radius) {
                skipped += 1;
                assert!(!keeps, "skipped a plane push keeps: {c:?} at {y:?}");
            } else if keeps {
                kept += 1;
            }
        }
        assert!(
            skipped > 5_000 && kept > 1_000,
            "{skipped} skipped, {kept} kept"
        );
    }

    /// The line-of-sight planes (3.5) [`sight_stage`] builds with [`sight_reach`]'s skip
    /// are exactly those it builds without, less planes `push`'s test drops: the same kept
    /// planes in the same order, bit for bit, whatever the iterate, link and circle.
    #[test]
    fn a_skipped_line_of_sight_never_had_a_plane_to_keep() {
        let params = tether_common::Params::default();
        let s = SolverSettings::default();
        let mut rng = Rng::seeded(0x0051_6417);
        let (mut skipped, mut kept) = (0, 0);
        for _ in 0..20_000 {
            let (corner, end) = stage_point(&mut rng, &s);
            let obstacles: [Circle; 3] = std::array::from_fn(|_| circle(&mut rng));
            let link = crate::potential::Link {
                id: 2,
                position: Vec2::new(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0)),
                weight: 1.0,
            };
            let stage = Stage {
                links: vec![link],
                ..Default::default()
            };
            let problem = Problem {
                params: &params,
                update: UpdateMode::Sequential,
                obstacles: &obstacles,
                stages: vec![stage.clone()],
                cohesion: 0.1,
                motion: super::super::Motion::single(),
            };
            let planes = |far: f64| {
                let mut planes = Vec::new();
                let mut push = |a: Vec2, bound: f64| {
                    if bound > -corner * a.lp_norm(1) - s.relevance_margin {
                        planes.push((a.x.to_bits(), a.y.to_bits(), bound.to_bits()));
                    }
                };
                let backoff = s.constraint_backoff;
                sight_stage(&problem, &stage, end, backoff, far, &mut push);
                planes
            };
            let all = planes(f64::INFINITY);
            let far = sight_reach(end, corner, &s, params.d_l);
            assert_eq!(planes(far), all, "{obstacles:?} from {end:?} to {link:?}");
            let sight = Segment::new(end, link.position);
            let skips = obstacles
                .iter()
                .filter(|c| sight.surely_beyond(c.center, far + c.radius));
            skipped += skips.count();
            kept += all.len();
        }
        assert!(
            skipped > 10_000 && kept > 5_000,
            "{skipped} skipped, {kept} kept"
        );
    }
}
