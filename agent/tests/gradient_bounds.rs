//! The input bounds of the gradient controller of [2] as reconstructed in
//! `tether_agent::gradient::bounds`, each against random one-step trials of its condition in
//! both update modes, then all together and through the controller's own decisions on
//! random local worlds.

use tether_agent::gradient::bounds::{self, Scene, StepBounds};
use tether_agent::Gradient;
use tether_common::geometry::{min_clearance, point_segment_distance};
use tether_common::{
    AgentId, Circle, Controller, Decision, Params, SensedAgent, UpdateMode, Vec2, View,
};
use tether_tests::Rng;

const TRIALS: usize = 4000;
const MODES: [UpdateMode; 2] = [UpdateMode::Sequential, UpdateMode::Simultaneous];

/// The draws of the trials: directions and points as `Vec2`, and distances and step lengths
/// that land on their limits often, since the limits are where the bounds matter.
trait Draw {
    /// A direction, uniform in angle.
    fn direction(&mut self) -> Vec2;
    /// A point at a distance uniform in `[r_lo, r_hi)`, in a uniform direction.
    fn point(&mut self, r_lo: f64, r_hi: f64) -> Vec2;
    /// A distance in `[lo, hi]`, right at `lo` (within 1e-3) three times in ten.
    fn margin(&mut self, lo: f64, hi: f64) -> f64;
    /// A step length allowed by `bound`: the bound itself three times in ten, otherwise
    /// anywhere below it (an infinite bound is taken as 3 m).
    fn length(&mut self, bound: f64) -> f64;
}

impl Draw for Rng {
    fn direction(&mut self) -> Vec2 {
        Vec2::from(self.unit())
    }

    fn point(&mut self, r_lo: f64, r_hi: f64) -> Vec2 {
        Vec2::from(self.polar(r_lo, r_hi))
    }

    fn margin(&mut self, lo: f64, hi: f64) -> f64 {
        if self.chance(0.3) {
            lo + self.uniform(0.0, 1e-3)
        } else {
            self.uniform(lo, hi)
        }
    }

    fn length(&mut self, bound: f64) -> f64 {
        assert!(bound >= 0.0, "negative bound {bound}");
        let b = bound.min(3.0);
        if self.chance(0.3) {
            b
        } else {
            self.uniform(0.0, b)
        }
    }
}

fn clearance(a: Vec2, b: Vec2, c: &Circle) -> f64 {
    point_segment_distance(c.center, a, b) - c.radius
}

/// Distance from `p` to the filled triangle `a, b, q` (0 inside).
fn triangle_distance(p: Vec2, a: Vec2, b: Vec2, q: Vec2) -> f64 {
    let side = |u: Vec2, v: Vec2| tether_agent::cross(v - u, p - u);
    let (s1, s2, s3) = (side(a, b), side(b, q), side(q, a));
    let inside = (s1 >= 0.0 && s2 >= 0.0 && s3 >= 0.0) || (s1 <= 0.0 && s2 <= 0.0 && s3 <= 0.0);
    if inside {
        return 0.0;
    }
    point_segment_distance(p, a, b)
        .min(point_segment_distance(p, b, q))
        .min(point_segment_distance(p, q, a))
}

fn translated(c: &Circle, by: Vec2) -> Circle {
    c.translated(by)
}

#[test]
fn u_max_of_the_thesis_parameters_is_d_o_minus_d_l() {
    let p = Params::default();
    assert!((bounds::u_max(&p) - 0.05).abs() < 1e-15);
    let mut q = p.clone();
    q.d_l = 0.2;
    assert_eq!(bounds::u_max(&q), 0.0, "never negative");
}

/// Condition 1: an active link stays within `D_n` during and after the step.
#[test]
fn connectivity_bound_keeps_every_link_within_d_n() {
    let p = Params::default();
    let mut rng = Rng::seeded(0x5eed_0001);
    for mode in MODES {
        let mut positive = 0;
        for _ in 0..TRIALS {
            let xj = rng.point(p.d_c, p.d_n);
            let (di, dj) = (rng.direction(), rng.direction());
            let bi = bounds::connectivity(di, xj, &p, mode);
            assert!(bi.is_finite(), "a disk always stops the ray");
            let si = rng.length(bi);
            let ui = si * di;
            // Sequential: `j` does not move now. Simultaneous: `j` moves too, by its own bound.
            let uj = match mode {
                UpdateMode::Sequential => Vec2::zeros(),
                UpdateMode::Simultaneous => {
                    let bj = bounds::connectivity(dj, -xj, &p, mode);
                    rng.length(bj) * dj
                }
            };
            // The distance is convex in time, so the end of the step is the worst instant.
            let end = (xj + uj - ui).norm();
            assert!(
                end <= p.d_n,
                "{mode:?}: link {end} > D_n after x_j {xj:?}, u_i {ui:?}, u_j {uj:?}"
            );
            positive += (bi > 1e-6) as usize;
            // Exact: at the bound, with `j` still, the agent is on the limit of its share.
            let limit = match mode {
                UpdateMode::Sequential => (bi * di - xj).norm(),
                UpdateMode::Simultaneous => 2.0 * (bi * di - 0.5 * xj).norm(),
            };
            assert!((limit - p.d_n).abs() < 1e-8, "{mode:?}: not tight: {limit}");
        }
        assert!(positive > TRIALS * 9 / 10, "{mode:?}: {positive} positive");
    }
}

/// Condition 2: no two sensed agents come closer than `D_c`, at any instant of the step.
#[test]
fn collision_bound_keeps_agents_d_c_apart_during_the_step() {
    let p = Params::default();
    let mut rng = Rng::seeded(0x5eed_0002);
    for mode in MODES {
        for _ in 0..TRIALS {
            let xj = rng.margin(p.d_c, p.d_s) * rng.direction();
            let (di, dj) = (rng.direction(), rng.direction());
            let bi = bounds::collision(di, xj, &p, mode);
            let ui = rng.length(bi) * di;
            let uj = match mode {
                UpdateMode::Sequential => Vec2::zeros(),
                UpdateMode::Simultaneous => rng.length(bounds::collision(dj, -xj, &p, mode)) * dj,
            };
            // The relative position x_j + t (u_j - u_i) runs along a segment: its least
            // distance to the origin is the least distance over the step, exactly.
            let least = point_segment_distance(Vec2::zeros(), xj, xj + uj - ui);
            assert!(
                least >= p.d_c,
                "{mode:?}: {least} < D_c from x_j {xj:?}, u_i {ui:?}, u_j {uj:?}"
            );
            if mode == UpdateMode::Sequential && bi.is_finite() {
                let at = point_segment_distance(xj, Vec2::zeros(), bi * di);
                assert!((at - p.d_c).abs() < 1e-8, "not tight: {at}");
            }
        }
    }
}

/// Condition 3: the agent stays `D_o` from every sensed circle's surface on its whole step.
#[test]
fn obstacle_bound_keeps_d_o_from_every_circle() {
    let p = Params::default();
    let mut rng = Rng::seeded(0x5eed_0003);
    for mode in MODES {
        for _ in 0..TRIALS {
            let r = rng.uniform(0.02, 0.3);
            let c = Circle {
                center: (r + rng.margin(p.d_o, p.d_o + 0.4)) * rng.direction(),
                radius: r,
            };
            let d = rng.direction();
            // Obstacles are static: the same bound in both modes.
            let b = bounds::obstacle(d, &c, &p);
            let u = rng.length(b) * d;
            let least = clearance(Vec2::zeros(), u, &c);
            assert!(
                least >= p.d_o,
                "{mode:?}: {least} < D_o, circle {c:?}, u {u:?}"
            );
            if b.is_finite() {
                let at = clearance(Vec2::zeros(), b * d, &c);
                assert!((at - p.d_o).abs() < 1e-8, "not tight: {at}");
            }
        }
    }
}

/// A circle whose surface keeps at least `D_l` (and often just `D_l`) from the segment
/// `0`-`xj`, near it.
fn circle_near_segment(rng: &mut Rng, xj: Vec2, p: &Params) -> Circle {
    let r = rng.uniform(0.02, 0.2);
    let along = rng.uniform(-0.3, 1.3) * xj;
    let n = Vec2::new(-xj.y, xj.x).normalize() * if rng.chance(0.5) { 1.0 } else { -1.0 };
    let c = Circle {
        center: along + (r + rng.margin(p.d_l, p.d_l + 0.2)) * n,
        radius: r,
    };
    assert!(clearance(Vec2::zeros(), xj, &c) >= p.d_l);
    c
}

/// Condition 4: the line of sight of an active link keeps `D_l` clear of every sensed circle
/// at every instant of the step.
#[test]
fn line_of_sight_bound_keeps_every_link_clear_by_d_l() {
    let p = Params::default();
    let mut rng = Rng::seeded(0x5eed_0004);
    for mode in MODES {
        let mut positive = 0;
        for _ in 0..TRIALS {
            let xj = rng.point(p.d_c, p.d_n);
            let c = circle_near_segment(&mut rng, xj, &p);
            let (di, dj) = (rng.direction(), rng.direction());
            let bi = bounds::line_of_sight(di, xj, &c, &p, mode);
            let ui = rng.length(bi) * di;
            positive += (bi > 1e-6) as usize;
            match mode {
                UpdateMode::Sequential => {
                    // `j` still: the lines of sight of the step fill the triangle (0, u_i, x_j).
                    let least = triangle_distance(c.center, Vec2::zeros(), ui, xj) - c.radius;
                    assert!(
                        least >= p.d_l,
                        "clearance {least} < D_l: x_j {xj:?}, {c:?}, u_i {ui:?}"
                    );
                    if bi.is_finite() {
                        let at = triangle_distance(c.center, Vec2::zeros(), bi * di, xj);
                        let at = at - c.radius;
                        assert!((at - p.d_l).abs() < 1e-7, "not tight: {at}, {xj:?} {c:?}");
                    }
                }
                UpdateMode::Simultaneous => {
                    // `j` moves too, by its own bound computed from its frame.
                    let cj = translated(&c, -xj);
                    let bj = bounds::line_of_sight(dj, -xj, &cj, &p, mode);
                    let uj = rng.length(bj) * dj;
                    for k in 0..=16 {
                        let t = k as f64 / 16.0;
                        let least = clearance(t * ui, xj + t * uj, &c);
                        assert!(
                            least >= p.d_l,
                            "clearance {least} < D_l at t {t}: x_j {xj:?}, {c:?}, u_i {ui:?}, u_j {uj:?}"
                        );
                    }
                }
            }
        }
        assert!(positive > TRIALS / 2, "{mode:?}: {positive} positive");
    }
}

/// A random local world: agents at least `D_c` apart, each within `D_n` of an earlier one;
/// circles at least `D_o` from every agent. Two agents that an obstacle hides from each
/// other are outside every bound's guarantee (see `bounds::u_max` on (3.36)), so worlds where
/// such a pair is close enough to collide within one move of each (`D_c + 2 u_max`) are
/// drawn again; then every pair must stay `D_c` apart.
struct World {
    x: Vec<Vec2>,
    circles: Vec<Circle>,
}

impl World {
    fn random(rng: &mut Rng, p: &Params) -> Self {
        loop {
            let w = Self::draw(rng, p);
            let n = w.x.len();
            let hidden_close = (0..n).any(|a| {
                (a + 1..n).any(|b| {
                    !w.sense(a, b, p)
                        && (w.x[a] - w.x[b]).norm() < p.d_c + 2.0 * bounds::u_max(p) + 1e-6
                })
            });
            if !hidden_close {
                return w;
            }
        }
    }

    fn draw(rng: &mut Rng, p: &Params) -> Self {
        let n = 3 + rng.below(4);
        let mut x = vec![Vec2::zeros()];
        while x.len() < n {
            let from = x[rng.below(x.len())];
            let y = from + rng.margin(p.d_c, p.d_n) * rng.direction();
            if x.iter().all(|z| (z - y).norm() >= p.d_c) {
                x.push(y);
            }
        }
        let mut circles = Vec::new();
        let k = 2 + rng.below(5);
        let mut tries = 0;
        while circles.len() < k && tries < 200 {
            tries += 1;
            let near = x[rng.below(x.len())];
            let r = rng.uniform(0.03, 0.15);
            let c = Circle {
                center: near + (r + rng.margin(p.d_o, 0.6)) * rng.direction(),
                radius: r,
            };
            if x.iter().all(|&y| (y - c.center).norm() - c.radius >= p.d_o) {
                circles.push(c);
            }
        }
        Self { x, circles }
    }

    /// Whether `a` and `b` sense each other: within `D_s`, line of sight clear by `D_l`.
    fn sense(&self, a: usize, b: usize, p: &Params) -> bool {
        (self.x[a] - self.x[b]).norm() <= p.d_s
            && min_clearance(self.x[a], self.x[b], &self.circles).is_none_or(|(_, c)| c >= p.d_l)
    }

    fn linked(&self, a: usize, b: usize, p: &Params) -> bool {
        self.sense(a, b, p) && (self.x[a] - self.x[b]).norm() <= p.d_n
    }

    /// Agent `a`'s scene: links to every sensed agent within `D_n`, every sensed agent,
    /// every circle (both ends of a link see the same circles), all relative to `a`.
    fn scene(&self, a: usize, p: &Params) -> (Vec<Vec2>, Vec<Vec2>, Vec<Circle>) {
        let rel = |b: usize| self.x[b] - self.x[a];
        let others = || (0..self.x.len()).filter(move |&b| b != a);
        let links = others()
            .filter(|&b| self.linked(a, b, p))
            .map(rel)
            .collect();
        let agents = others().filter(|&b| self.sense(a, b, p)).map(rel).collect();
        let circles = self
            .circles
            .iter()
            .map(|c| c.translated(-self.x[a]))
            .collect();
        (links, agents, circles)
    }

    /// Checks the four conditions over the move from `self.x` to `self.x + u`: sensed pairs
    /// (and pairs beyond `D_s`) stay `D_c` apart, the links of `links` stay within `D_n` and
    /// clear by `D_l`, every agent stays `D_o` from every circle; at every instant.
    fn check_move(&self, u: &[Vec2], links: &[(usize, usize)], p: &Params, what: &str) {
        let n = self.x.len();
        for a in 0..n {
            for c in &self.circles {
                let least = clearance(self.x[a], self.x[a] + u[a], c);
                assert!(least >= p.d_o, "{what}: agent {a} {least} < D_o from {c:?}");
            }
            for b in a + 1..n {
                let rel = self.x[b] - self.x[a];
                let least = point_segment_distance(Vec2::zeros(), rel, rel + u[b] - u[a]);
                assert!(least >= p.d_c, "{what}: agents {a}, {b} {least} < D_c");
            }
        }
        for &(a, b) in links {
            let end = (self.x[b] + u[b] - self.x[a] - u[a]).norm();
            assert!(end <= p.d_n, "{what}: link {a}-{b} {end} > D_n");
            for k in 0..=16 {
                let t = k as f64 / 16.0;
                let (ya, yb) = (self.x[a] + t * u[a], self.x[b] + t * u[b]);
                for c in &self.circles {
                    let least = clearance(ya, yb, c);
                    assert!(
                        least >= p.d_l,
                        "{what}: link {a}-{b} clearance {least} < D_l"
                    );
                }
            }
        }
    }

    /// Agent `a`'s view (id `a + 1`): every agent it senses and every circle, relative to it.
    fn view(&self, a: usize, p: &Params) -> View {
        View {
            agent: a as AgentId + 1,
            agents: (0..self.x.len())
                .filter(|&b| b != a && self.sense(a, b, p))
                .map(|b| SensedAgent {
                    id: b as AgentId + 1,
                    offset: self.x[b] - self.x[a],
                })
                .collect(),
            obstacles: self
                .circles
                .iter()
                .map(|c| c.translated(-self.x[a]))
                .collect(),
            ..View::default()
        }
    }

    /// The pairs linked now.
    fn links(&self, p: &Params) -> Vec<(usize, usize)> {
        let n = self.x.len();
        (0..n)
            .flat_map(|a| (a + 1..n).map(move |b| (a, b)))
            .filter(|&(a, b)| self.linked(a, b, p))
            .collect()
    }
}

/// All bounds together on random worlds: every agent picks a random direction and a length
/// within `StepBounds::min`; simultaneous moves apply at once, sequential ones in id order
/// from the positions the earlier movers left.
#[test]
fn all_bounds_together_keep_every_condition_in_random_worlds() {
    let p = Params::default();
    let u_max = bounds::u_max(&p);
    let mut rng = Rng::seeded(0x5eed_0005);
    for mode in MODES {
        let (mut moved, mut total) = (0, 0);
        for trial in 0..TRIALS / 4 {
            let mut w = World::random(&mut rng, &p);
            let links = w.links(&p);
            let n = w.x.len();
            match mode {
                UpdateMode::Simultaneous => {
                    let u: Vec<Vec2> = (0..n)
                        .map(|a| {
                            let (l, s, c) = w.scene(a, &p);
                            let scene = Scene {
                                links: &l,
                                agents: &s,
                                obstacles: &c,
                            };
                            let d = rng.direction();
                            let b = StepBounds::compute(d, &scene, &p, mode, u_max);
                            assert!(b.min() <= u_max);
                            rng.length(b.min()) * d
                        })
                        .collect();
                    w.check_move(&u, &links, &p, &format!("simultaneous trial {trial}"));
                    moved += u.iter().filter(|u| u.norm() > 1e-3).count();
                }
                UpdateMode::Sequential => {
                    for a in 0..n {
                        let (l, s, c) = w.scene(a, &p);
                        let scene = Scene {
                            links: &l,
                            agents: &s,
                            obstacles: &c,
                        };
                        let d = rng.direction();
                        let b = StepBounds::compute(d, &scene, &p, mode, u_max);
                        let mut u = vec![Vec2::zeros(); n];
                        u[a] = rng.length(b.min()) * d;
                        w.check_move(&u, &links, &p, &format!("sequential trial {trial}"));
                        moved += (u[a].norm() > 1e-3) as usize;
                        w.x[a] += u[a];
                    }
                }
            }
            total += n;
        }
        assert!(moved > total / 2, "{mode:?}: only {moved} of {total} moved");
    }
}

/// The controller's own decisions on random worlds keep the four conditions: every agent
/// runs a [`Gradient`] on its view.
#[test]
fn gradient_decisions_keep_every_condition_in_random_worlds() {
    let p = Params::default();
    let mut rng = Rng::seeded(0x5eed_0006);
    for mode in MODES {
        let mut moved = 0;
        for trial in 0..200 {
            let mut w = World::random(&mut rng, &p);
            let n = w.x.len();
            let active = |d: &Decision| -> Vec<usize> {
                d.weights.iter().map(|&(id, _)| id as usize - 1).collect()
            };
            match mode {
                UpdateMode::Simultaneous => {
                    let decisions: Vec<Decision> = (0..n)
                        .map(|a| {
                            Gradient::new(a as AgentId + 1, p.clone(), mode).decide(&w.view(a, &p))
                        })
                        .collect();
                    // Links active at both ends (Assumption 3.2).
                    let links: Vec<(usize, usize)> = (0..n)
                        .flat_map(|a| active(&decisions[a]).into_iter().map(move |b| (a, b)))
                        .filter(|&(a, b)| a < b && active(&decisions[b]).contains(&a))
                        .collect();
                    let u: Vec<Vec2> = decisions.iter().map(|d| d.input).collect();
                    w.check_move(&u, &links, &p, &format!("trial {trial}"));
                    moved += u.iter().filter(|u| u.norm() > 1e-4).count();
                }
                UpdateMode::Sequential => {
                    for a in 0..n {
                        let d =
                            Gradient::new(a as AgentId + 1, p.clone(), mode).decide(&w.view(a, &p));
                        let links: Vec<(usize, usize)> =
                            active(&d).into_iter().map(|b| (a, b)).collect();
                        let mut u = vec![Vec2::zeros(); n];
                        u[a] = d.input;
                        w.check_move(&u, &links, &p, &format!("trial {trial}, agent {a}"));
                        moved += (d.input.norm() > 1e-4) as usize;
                        w.x[a] += d.input;
                    }
                }
            }
        }
        assert!(moved > 100, "{mode:?}: only {moved} moves");
    }
}
