//! The sensing model (thesis 3.1.2): what each agent's sensors give it at step k.
//!
//! An agent senses another within `D_s` whose line of sight keeps `D_l` clear of every
//! obstacle (3.4)-(3.5); agents do not occlude each other (decision 4 in docs/decisions.md).
//! It sees an obstacle circle when some point of its outline within `D_s` is the first
//! obstacle point on the ray from the agent (3.6)-(3.7), see [`Sensors::visible_obstacles`].

pub mod index;
mod occlusion;

use index::{AgentIndex, CircleGrid};
use occlusion::Occluders;
use tether_common::geometry::{closest_point_on_segment, surface_distance};
use tether_common::{AgentId, Circle, Params, SensedAgent, Vec2, View};

/// Points tested on each side of a circle's closest point when deciding whether it is seen.
pub const ARC_SAMPLES: usize = 6;

/// How much a circle's cone is widened (m of radius) when culling the circles that may hide
/// another: far above the rounding of a clearance, far below any distance that matters.
pub const CONE_MARGIN: f64 = 1e-6;

/// The buffers of [`Sensors::visible_among`], kept per thread from one view to the next:
/// the near circles nearest first, and their bins.
#[derive(Default)]
struct Scratch {
    near: Vec<(usize, f64)>,
    occluders: Occluders,
}

thread_local! {
    static SCRATCH: std::cell::RefCell<Scratch> = std::cell::RefCell::default();
}

/// The order in which the sample angles are tried: the outer ones, most often seen past the
/// circles a wall's neighbour overlaps, first. Whether a circle is seen is whether any of
/// its samples is, so the order changes only how soon the answer comes.
const SAMPLE_ORDER: [usize; ARC_SAMPLES + 1] = [5, 4, 6, 0, 3, 2, 1];

/// The points of circle `c`'s outline tested from `x`: the closest point (3.15) and
/// [`ARC_SAMPLES`] pairs at growing angles on either side of it, short of the tangent
/// points, in [`SAMPLE_ORDER`]. (The closest point was once tested twice, as angles 0 and
/// -0: the same point, the same answer.) The sample angles depend on the distance from
/// `x`, so each pair takes one `sin_cos`.
fn arc_samples(x: Vec2, c: &Circle) -> impl Iterator<Item = Vec2> + '_ {
    // `unit_or_x(c.center, x)` with its norm kept: the same bits, one square root
    let away = x - c.center;
    let distance = away.norm();
    let towards = if distance > 0.0 {
        away / distance
    } else {
        Vec2::x()
    };
    // half-angle of the arc facing x, from the closest point to a tangent point
    let half = if distance > c.radius {
        (c.radius / distance).acos()
    } else {
        0.0
    };
    SAMPLE_ORDER.into_iter().flat_map(move |s| {
        let angle = half * s as f64 / (ARC_SAMPLES as f64 + 1.0);
        let sides = if s == 0 { 1 } else { 2 };
        // one sin_cos for both sides: sin is odd and cos even, bit for bit (a test checks)
        let (sin, cos) = angle.sin_cos();
        [sin, -sin].into_iter().take(sides).map(move |sin| {
            let dir = Vec2::new(
                cos * towards.x - sin * towards.y,
                sin * towards.x + cos * towards.y,
            );
            c.center + dir * c.radius
        })
    })
}

/// The clearance of the segment `a`-`b` from `circle`: the `clearance` of
/// [`line_of_sight`](tether_common::geometry::line_of_sight) (3.21), the very same arithmetic, without its obstacle point.
fn clearance(a: Vec2, b: Vec2, circle: &Circle) -> f64 {
    closest_point_on_segment(circle.center, a, b).distance - circle.radius
}

/// The sensors of every agent over one static set of obstacles, with the obstacles' grid
/// built once.
#[derive(Debug, Clone)]
pub struct Sensors<'a> {
    params: &'a Params,
    obstacles: &'a [Circle],
    grid: CircleGrid,
}

impl<'a> Sensors<'a> {
    /// Sensors with the ranges of `params` among `obstacles` (filed in a grid: O(M)).
    pub fn new(params: &'a Params, obstacles: &'a [Circle]) -> Self {
        Self {
            params,
            obstacles,
            grid: CircleGrid::new(obstacles, params.d_s / 2.0),
        }
    }

    /// The ranges these sensors use.
    pub fn params(&self) -> &Params {
        self.params
    }

    /// The obstacle circles these sensors look at.
    pub fn obstacles(&self) -> &[Circle] {
        self.obstacles
    }

    /// Indices of the circles whose surface is within `range` of `x`, in increasing order.
    pub fn circles_near(&self, x: Vec2, range: f64) -> Vec<usize> {
        self.grid.near(self.obstacles, x, range)
    }

    /// Whether an agent at `a` senses one at `b` (3.4)-(3.5), checking only the circles
    /// `near` (those within `D_s` of `a`; any circle close to the segment is among them).
    ///
    /// A circle whose centre is farther than `r + D_l +` [`CONE_MARGIN`] from the line
    /// through `a` and `b` is farther still from the segment, so it is skipped before the
    /// exact test of (3.5).
    pub fn sees_agent_among(&self, a: Vec2, b: Vec2, near: &[usize]) -> bool {
        let ab = b - a;
        let length = ab.norm();
        let d_l = self.params.d_l;
        length <= self.params.d_s
            && near.iter().all(|&k| {
                let c = &self.obstacles[k];
                ab.perp(&(c.center - a)).abs() > (c.radius + d_l + CONE_MARGIN) * length
                    || clearance(a, b, c) >= d_l
            })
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
    /// says, but only against those whose cone from `x` may hold the ray's direction (its
    /// bin of [`Occluders`]): every point of a disc lies inside its cone, and a circle
    /// outside the cone of a ray keeps at least [`CONE_MARGIN`] of clearance from it, so
    /// leaving it out never changes the answer.
    pub fn visible_among(&self, x: Vec2, near: &[usize]) -> Vec<usize> {
        SCRATCH.with(|scratch| {
            let Scratch {
                near: sorted,
                occluders,
            } = &mut *scratch.borrow_mut();
            sorted.clear();
            sorted.extend(
                near.iter()
                    .map(|&k| (k, surface_distance(x, &self.obstacles[k]))),
            );
            // no two keys are equal (the index breaks ties): unstable sorts as stable would
            sorted.sort_unstable_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
            occluders.fill(x, sorted, self.obstacles);
            self.visible_sorted(x, sorted, occluders)
        })
    }

    /// [`Self::visible_among`] over the circles `near` (index and surface distance, nearest
    /// first), binned in `occluders`.
    fn visible_sorted(&self, x: Vec2, near: &[(usize, f64)], occluders: &Occluders) -> Vec<usize> {
        let hides = |m: usize, point: Vec2, ray: Vec2, reach: f64| {
            let c = &self.obstacles[m];
            // a centre farther than r + CONE_MARGIN from the ray's line is clear of the
            // segment too: the exact test is needed only within
            ray.perp(&(c.center - x)).abs() <= (c.radius + CONE_MARGIN) * reach
                && clearance(x, point, c) < -1e-9
        };
        let mut seen = Vec::with_capacity(near.len());
        for (i, &(k, _)) in near.iter().enumerate() {
            // the circle that hid the last point tested: likely to hide the next one too
            let mut last = None::<usize>;
            let mut visible = |point: Vec2| {
                let ray = point - x;
                let reach = ray.norm();
                if reach > self.params.d_s {
                    return false;
                }
                if let Some(b) = last {
                    let (m, d) = near[b];
                    if d < reach && hides(m, point, ray, reach) {
                        return false;
                    }
                }
                // only circles nearer than the point can hide it; a tiny tolerance lets the
                // ray graze a neighbouring circle that touches this one at the very point
                match occluders
                    .towards(ray)
                    .iter()
                    .map(|&b| b as usize)
                    .take_while(|&b| near[b].1 < reach)
                    .find(|&b| b != i && hides(near[b].0, point, ray, reach))
                {
                    Some(b) => {
                        last = Some(b);
                        false
                    }
                    None => true,
                }
            };
            if !occluders.hidden(i, near[i].1)
                && arc_samples(x, &self.obstacles[k]).any(&mut visible)
            {
                seen.push(k);
            }
        }
        seen.sort_unstable();
        seen
    }

    /// The view of agent `id` (index `id - 1` of `positions`) at `step`: the agents it
    /// senses among those `present`, relative to it, and the circles it sees. The leader's
    /// view also carries its absolute position. With an `index` of the agents (kept at
    /// `positions`) only those in the cells around the agent are tested, O(1) per view for
    /// a bounded density; without, every agent is. `near`: the circles within `D_s` of the
    /// agent (as [`Self::circles_near`] gives them) when the step's ground truth already
    /// found them; `None` finds them here.
    #[allow(clippy::too_many_arguments)]
    pub fn view(
        &self,
        index: Option<&AgentIndex>,
        near: Option<&[usize]>,
        step: u64,
        id: AgentId,
        positions: &[Vec2],
        present: &[bool],
        odometry: Vec2,
        leader: bool,
    ) -> View {
        let i = id as usize - 1;
        let x = positions[i];
        let found;
        let near = match near {
            Some(near) => near,
            None => {
                found = self.circles_near(x, self.params.d_s);
                &found
            }
        };
        // increasing indices, a superset of those within D_s
        let candidates: Vec<usize> = match index {
            Some(index) => index.around(x),
            None => (0..positions.len()).collect(),
        };
        let agents = candidates
            .iter()
            .copied()
            .filter(|&j| j != i && present[j] && self.sees_agent_among(x, positions[j], near))
            .map(|j| SensedAgent {
                id: j as AgentId + 1,
                offset: positions[j] - x,
            })
            .collect();
        let obstacles = self
            .visible_among(x, near)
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
            body: Default::default(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tether_common::geometry::line_of_sight;

    fn v(x: f64, y: f64) -> Vec2 {
        Vec2::new(x, y)
    }

    #[test]
    fn one_sin_cos_serves_both_sides_of_a_sample_pair_bit_for_bit() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(170);
        // every sample angle: half * s / 7 with half in [0, pi/2]
        let angles = (0..200_000)
            .map(|_| rng.random_range(0.0..std::f64::consts::FRAC_PI_2))
            .chain((0..=1000).map(|k| k as f64 * 1e-3 * std::f64::consts::FRAC_PI_2));
        for a in angles {
            let (sin, cos) = a.sin_cos();
            let (nsin, ncos) = (-a).sin_cos();
            assert_eq!(
                (nsin.to_bits(), ncos.to_bits()),
                ((-sin).to_bits(), cos.to_bits()),
                "{a:e}"
            );
        }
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
        // no two keys are equal (the index breaks ties): unstable sorts as stable would
        near.sort_unstable_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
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

    /// Walls of overlapping circles, as a corridor's: `walls` lines of `per` circles.
    fn walls(rng: &mut impl rand::Rng, walls: usize, per: usize) -> Vec<Circle> {
        let mut out = Vec::new();
        for _ in 0..walls {
            let (x0, y0) = (rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0));
            let heading: f64 = rng.random_range(0.0..std::f64::consts::TAU);
            let radius = rng.random_range(0.05..0.25);
            let spacing = radius * rng.random_range(0.5..2.2);
            for s in 0..per {
                let t = s as f64 * spacing;
                out.push(Circle::new(
                    x0 + t * heading.cos(),
                    y0 + t * heading.sin(),
                    radius,
                ));
            }
        }
        out
    }

    #[test]
    fn binned_occluders_see_exactly_what_the_brute_force_sees_among_walls() {
        use rand::{Rng, SeedableRng};
        let p = Params::default();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(117);
        let (mut hidden, mut seen) = (0, 0);
        for trial in 0..300 {
            let (count, per) = (rng.random_range(1..5), rng.random_range(2..30));
            let obstacles = walls(&mut rng, count, per);
            let s = Sensors::new(&p, &obstacles);
            for _ in 0..10 {
                let x = v(rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0));
                let fast = s.visible_obstacles(x);
                assert_eq!(fast, visible_brute(&s, x), "trial {trial} at {x:?}");
                seen += fast.len();
                hidden += s.circles_near(x, p.d_s).len() - fast.len();
            }
        }
        assert!(hidden > 1000 && seen > 1000, "{hidden} hidden, {seen} seen");
    }

    #[test]
    fn a_view_through_the_agent_index_is_the_view_over_every_agent() {
        use rand::{Rng, SeedableRng};
        let p = Params::default();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(118);
        let mut sensed = 0;
        for _ in 0..40 {
            let obstacles = walls(&mut rng, 2, 10);
            let s = Sensors::new(&p, &obstacles);
            let n = rng.random_range(2..120);
            let side = rng.random_range(1.0..12.0);
            let positions: Vec<Vec2> = (0..n)
                .map(|_| v(rng.random_range(-side..side), rng.random_range(-side..side)))
                .collect();
            let present: Vec<bool> = (0..n).map(|_| rng.random_bool(0.9)).collect();
            let index = AgentIndex::new(&positions, p.d_s);
            for id in 1..=n as AgentId {
                let leader = id == n as AgentId;
                let odometry = v(0.1, 0.0);
                let want = s.view(None, None, 7, id, &positions, &present, odometry, leader);
                let got = s.view(
                    Some(&index),
                    None,
                    7,
                    id,
                    &positions,
                    &present,
                    odometry,
                    leader,
                );
                assert_eq!(got, want);
                sensed += got.agents.len();
            }
        }
        assert!(sensed > 1000, "{sensed}");
    }

    #[test]
    fn a_view_holds_only_what_the_agent_senses() {
        let p = Params::default();
        let obstacles = [Circle::new(1.0, 1.0, 0.1)];
        let s = Sensors::new(&p, &obstacles);
        let positions = [v(0.0, 0.0), v(0.5, 0.0), v(2.0, 2.0), v(5.0, 0.0)];
        let present = [true, true, true, false];
        let view = s.view(None, None, 3, 1, &positions, &present, v(0.1, 0.0), false);
        assert_eq!(
            view.agents,
            vec![SensedAgent {
                id: 2,
                offset: v(0.5, 0.0)
            }]
        );
        assert_eq!(view.obstacles, vec![Circle::new(1.0, 1.0, 0.1)]);
        assert_eq!((view.step, view.agent, view.own_position), (3, 1, None));
        let leader = s.view(None, None, 3, 2, &positions, &present, v(0.0, 0.0), true);
        assert_eq!(leader.own_position, Some(v(0.5, 0.0)));
        assert_eq!(leader.obstacles[0].center, v(0.5, 1.0));
    }
}
