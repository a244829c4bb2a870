//! The sensing model (thesis 3.1.2): what each agent's sensors give it at step k.
//!
//! An agent senses another within `D_s` whose line of sight keeps `D_l` clear of every
//! obstacle (3.4)-(3.5); agents do not occlude each other (decision 4 in docs/decisions.md).
//! It sees an obstacle circle when some point of its outline within `D_s` is the first
//! obstacle point on the ray from the agent (3.6)-(3.7), see [`Sensors::visible_obstacles`].

use tether_common::geometry::{line_of_sight, surface_distance, unit_or_x};
use tether_common::{AgentId, Circle, Params, SensedAgent, Vec2, View};

/// Points tested on each side of a circle's closest point when deciding whether it is seen.
pub const ARC_SAMPLES: usize = 6;

/// How much a circle's cone is widened (m of radius) when culling the circles that may hide
/// another: far above the rounding of a clearance, far below any distance that matters.
pub const CONE_MARGIN: f64 = 1e-6;

/// The points of circle `c`'s outline tested from `x`, in order: the closest point (twice,
/// as angle 0 and -0), then [`ARC_SAMPLES`] pairs at growing angles on either side, short of
/// the tangent points (3.15).
fn arc_samples(x: Vec2, c: &Circle) -> impl Iterator<Item = Vec2> + '_ {
    let towards = unit_or_x(c.center, x);
    let distance = (x - c.center).norm();
    // half-angle of the arc facing x, from the closest point to a tangent point
    let half = if distance > c.radius {
        (c.radius / distance).acos()
    } else {
        0.0
    };
    (0..=ARC_SAMPLES).flat_map(move |s| {
        let angle = half * s as f64 / (ARC_SAMPLES as f64 + 1.0);
        [angle, -angle].into_iter().map(move |a| {
            let (sin, cos) = a.sin_cos();
            let dir = Vec2::new(
                cos * towards.x - sin * towards.y,
                sin * towards.x + cos * towards.y,
            );
            c.center + dir * c.radius
        })
    })
}

/// The directions from a point `x` in which a circle lies: within `half` of `angle`, or
/// every direction when `x` is in (or next to) it.
#[derive(Debug, Clone, Copy)]
struct Cone {
    angle: f64,
    half: f64,
}

impl Cone {
    /// The cone of `c` from `x`, widened by [`CONE_MARGIN`].
    fn of(x: Vec2, c: &Circle) -> Self {
        let to = c.center - x;
        let d = to.norm();
        let r = c.radius + CONE_MARGIN;
        let half = if d > r {
            (r / d).asin()
        } else {
            std::f64::consts::PI
        };
        Self {
            angle: to.y.atan2(to.x),
            half,
        }
    }

    /// Whether a direction may lie in both cones (with a slack for the angles' rounding).
    fn overlaps(&self, other: &Cone) -> bool {
        let gap = (self.angle - other.angle).abs();
        let gap = gap.min(std::f64::consts::TAU - gap);
        gap <= self.half + other.half + 1e-9
    }
}

/// The sensors of every agent over one static set of obstacles.
#[derive(Debug, Clone, Copy)]
pub struct Sensors<'a> {
    params: &'a Params,
    obstacles: &'a [Circle],
}

impl<'a> Sensors<'a> {
    /// Sensors with the ranges of `params` among `obstacles`.
    pub fn new(params: &'a Params, obstacles: &'a [Circle]) -> Self {
        Self { params, obstacles }
    }

    /// Indices of the circles whose surface is within `range` of `x`.
    pub fn circles_near(&self, x: Vec2, range: f64) -> Vec<usize> {
        (0..self.obstacles.len())
            .filter(|&k| surface_distance(x, &self.obstacles[k]) <= range)
            .collect()
    }

    /// Whether an agent at `a` senses one at `b` (3.4)-(3.5), checking only the circles
    /// `near` (those within `D_s` of `a`; any circle close to the segment is among them).
    pub fn sees_agent_among(&self, a: Vec2, b: Vec2, near: &[usize]) -> bool {
        (b - a).norm() <= self.params.d_s
            && near
                .iter()
                .all(|&k| line_of_sight(a, b, &self.obstacles[k]).clearance >= self.params.d_l)
    }

    /// Whether an agent at `a` senses one at `b` (3.4)-(3.5).
    pub fn sees_agent(&self, a: Vec2, b: Vec2) -> bool {
        self.sees_agent_among(a, b, &self.circles_near(a, self.params.d_s))
    }

    /// Indices of the obstacle circles an agent at `x` sees (3.6)-(3.7): some point of the
    /// circle's outline within `D_s` is the first obstacle point on the ray from `x` to it.
    /// The outline is tested at the closest point (3.15) and at [`ARC_SAMPLES`] points on
    /// each side of it up to the tangent points, so a circle seen only at a grazing angle
    /// (a corridor's inner corner seen from down the corridor) still counts: an agent must
    /// know the circles that cut its lines of sight.
    pub fn visible_obstacles(&self, x: Vec2) -> Vec<usize> {
        self.visible_among(x, &self.circles_near(x, self.params.d_s))
    }

    /// [`Self::visible_obstacles`] among the circles `near` (those within `D_s` of `x`).
    ///
    /// A sample point of circle `k` is tested against the circles nearer than it, as (3.7)
    /// says, but only against those whose cone from `x` overlaps `k`'s: every point of a
    /// disc lies inside its cone, and a circle outside the cone of a ray keeps at least
    /// [`CONE_MARGIN`] of clearance from it, so leaving it out never changes the answer.
    pub fn visible_among(&self, x: Vec2, near: &[usize]) -> Vec<usize> {
        let mut near: Vec<(usize, f64)> = near
            .iter()
            .copied()
            .map(|k| (k, surface_distance(x, &self.obstacles[k])))
            .collect();
        near.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
        let cones: Vec<Cone> = near
            .iter()
            .map(|&(k, _)| Cone::of(x, &self.obstacles[k]))
            .collect();
        let mut seen = Vec::with_capacity(near.len());
        let mut blockers: Vec<(usize, f64)> = Vec::with_capacity(near.len());
        for (i, &(k, _)) in near.iter().enumerate() {
            let c = &self.obstacles[k];
            // the circles that may hide a point of k, in the order of `near`: within its cone,
            // and nearer than its farthest point
            let farthest = (c.center - x).norm() + c.radius;
            blockers.clear();
            blockers.extend(
                near.iter()
                    .zip(&cones)
                    .take_while(|&(&(_, d), _)| d < farthest)
                    .filter(|&(&(m, _), cone)| m != k && cone.overlaps(&cones[i]))
                    .map(|(&entry, _)| entry),
            );
            // the circle that hid the last point tested: likely to hide the next one too
            let last = std::cell::Cell::new(None::<usize>);
            let hides = |m: usize, point: Vec2, ray: Vec2, reach: f64| {
                let c = &self.obstacles[m];
                // a centre farther than r + CONE_MARGIN from the ray's line is clear of the
                // segment too: the exact test is needed only within
                ray.perp(&(c.center - x)).abs() <= (c.radius + CONE_MARGIN) * reach
                    && line_of_sight(x, point, c).clearance < -1e-9
            };
            let visible = |point: Vec2| {
                let ray = point - x;
                let reach = ray.norm();
                if reach > self.params.d_s {
                    return false;
                }
                // only circles nearer than the point can hide it; a tiny tolerance lets the
                // ray graze a neighbouring circle that touches this one at the very point
                let within = |&&(_, d): &&(usize, f64)| d < reach;
                if let Some(b) = last.get() {
                    let (m, d) = blockers[b];
                    if d < reach && hides(m, point, ray, reach) {
                        return false;
                    }
                }
                match blockers
                    .iter()
                    .take_while(within)
                    .position(|&(m, _)| hides(m, point, ray, reach))
                {
                    Some(b) => {
                        last.set(Some(b));
                        false
                    }
                    None => true,
                }
            };
            if arc_samples(x, c).any(visible) {
                seen.push(k);
            }
        }
        seen.sort_unstable();
        seen
    }

    /// The view of agent `id` (index `id - 1` of `positions`) at `step`: the agents it
    /// senses among those `present`, relative to it, and the circles it sees. The leader's
    /// view also carries its absolute position.
    pub fn view(
        &self,
        step: u64,
        id: AgentId,
        positions: &[Vec2],
        present: &[bool],
        odometry: Vec2,
        leader: bool,
    ) -> View {
        let i = id as usize - 1;
        let x = positions[i];
        let near = self.circles_near(x, self.params.d_s);
        let agents = (0..positions.len())
            .filter(|&j| j != i && present[j] && self.sees_agent_among(x, positions[j], &near))
            .map(|j| SensedAgent {
                id: j as AgentId + 1,
                offset: positions[j] - x,
            })
            .collect();
        let obstacles = self
            .visible_among(x, &near)
            .into_iter()
            .map(|k| self.obstacles[k].translated(-x))
            .collect();
        View {
            step,
            agent: id,
            odometry,
            agents,
            obstacles,
            own_position: leader.then_some(x),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64) -> Vec2 {
        Vec2::new(x, y)
    }

    #[test]
    fn an_agent_behind_an_obstacle_is_not_sensed() {
        let p = Params::default();
        let obstacles = [Circle::new(1.0, 0.0, 0.1)];
        let s = Sensors::new(&p, &obstacles);
        assert!(!s.sees_agent(v(0.0, 0.0), v(2.0, 0.0)));
        // grazing closer than D_l also blocks the view (3.5)
        assert!(!s.sees_agent(v(0.0, 0.14), v(2.0, 0.14)));
        assert!(s.sees_agent(v(0.0, 0.16), v(2.0, 0.16)));
        // in front of the obstacle: sensed; beyond range: not
        assert!(s.sees_agent(v(0.0, 0.0), v(0.8, 0.0)));
        assert!(!Sensors::new(&p, &[]).sees_agent(v(0.0, 0.0), v(2.01, 0.0)));
    }

    #[test]
    fn an_obstacle_hidden_behind_another_is_not_seen() {
        let p = Params::default();
        let obstacles = [
            Circle::new(0.5, 0.0, 0.1),
            Circle::new(1.0, 0.0, 0.1),
            Circle::new(1.0, 0.8, 0.1),
            Circle::new(3.0, 0.0, 0.1),
        ];
        let s = Sensors::new(&p, &obstacles);
        // 1 hides behind 0; 2 is in plain view; 3 is out of range
        assert_eq!(s.visible_obstacles(v(0.0, 0.0)), vec![0, 2]);
    }

    /// (3.6)-(3.7) as first written: every sample point against every nearer circle.
    fn visible_brute(s: &Sensors, x: Vec2) -> Vec<usize> {
        let mut near: Vec<(usize, f64)> = s
            .circles_near(x, s.params.d_s)
            .into_iter()
            .map(|k| (k, surface_distance(x, &s.obstacles[k])))
            .collect();
        near.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
        let visible = |k: usize, point: Vec2| {
            let reach = (point - x).norm();
            reach <= s.params.d_s
                && near.iter().take_while(|&&(_, d)| d < reach).all(|&(m, _)| {
                    m == k || line_of_sight(x, point, &s.obstacles[m]).clearance >= -1e-9
                })
        };
        let mut seen: Vec<usize> = near
            .iter()
            .filter(|&&(k, _)| arc_samples(x, &s.obstacles[k]).any(|point| visible(k, point)))
            .map(|&(k, _)| k)
            .collect();
        seen.sort_unstable();
        seen
    }

    #[test]
    fn culling_by_cones_sees_exactly_what_every_sample_against_every_circle_sees() {
        use rand::{Rng, SeedableRng};
        let p = Params::default();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(17);
        let mut differing = 0;
        for trial in 0..400 {
            // crowded fields, touching and overlapping circles, agents inside circles too
            let n = rng.random_range(1..60);
            let spread = rng.random_range(0.5..3.0);
            let obstacles: Vec<Circle> = (0..n)
                .map(|_| {
                    Circle::new(
                        rng.random_range(-spread..spread),
                        rng.random_range(-spread..spread),
                        rng.random_range(0.01..0.3),
                    )
                })
                .collect();
            let s = Sensors::new(&p, &obstacles);
            for _ in 0..10 {
                let x = v(rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0));
                let fast = s.visible_obstacles(x);
                assert_eq!(fast, visible_brute(&s, x), "trial {trial} at {x:?}");
                differing += usize::from(fast.len() != s.circles_near(x, p.d_s).len());
            }
        }
        assert!(
            differing > 1000,
            "the trials hide circles often: {differing}"
        );
    }

    #[test]
    fn a_view_holds_only_what_the_agent_senses() {
        let p = Params::default();
        let obstacles = [Circle::new(1.0, 1.0, 0.1)];
        let s = Sensors::new(&p, &obstacles);
        let positions = [v(0.0, 0.0), v(0.5, 0.0), v(2.0, 2.0), v(5.0, 0.0)];
        let present = [true, true, true, false];
        let view = s.view(3, 1, &positions, &present, v(0.1, 0.0), false);
        assert_eq!(
            view.agents,
            vec![SensedAgent {
                id: 2,
                offset: v(0.5, 0.0)
            }]
        );
        assert_eq!(view.obstacles, vec![Circle::new(1.0, 1.0, 0.1)]);
        assert_eq!((view.step, view.agent, view.own_position), (3, 1, None));
        let leader = s.view(3, 2, &positions, &present, v(0.0, 0.0), true);
        assert_eq!(leader.own_position, Some(v(0.5, 0.0)));
        assert_eq!(leader.obstacles[0].center, v(0.5, 1.0));
    }
}
