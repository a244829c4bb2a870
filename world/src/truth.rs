//! Ground-truth metrics of one configuration: the sensing graph `G_s` (3.8), the neighbour
//! graph `G_n` and its Laplacian `L_n` (3.9)-(3.10), the Fiedler value, the closest pair and
//! the closest agent-obstacle distance.

use crate::sensing::index::AgentIndex;
use crate::sensing::Sensors;
use tether_common::geometry::surface_distance;
use tether_common::graph::{is_connected, Edge};
use tether_common::{Circle, Params, Vec2};

mod fiedler;

pub use fiedler::RESIDUAL as FIEDLER_RESIDUAL;

/// The most present agents whose Fiedler value is computed densely (every eigenvalue of
/// `L_n`, O(N^3): 256 agents take 4 ms a step, 10,000 would take minutes; the iterative value
/// at 256 costs the world 2.8 ms a step less, `bench --scaling 256 --steps 100 --set
/// formation.kind=staggered`). As many as the iterative solver's subspace. Past it
/// the value is found iteratively ([`fiedler`]: Krylov-Schur over the grounded Laplacian's
/// inverse, within [`FIEDLER_RESIDUAL`] of the value relatively, so within
/// [`FIEDLER_RESIDUAL`] x 2 d_max of the dense value); a disconnected `G_n` has 0 either way.
pub const FIEDLER_MAX_AGENTS: usize = fiedler::SMALL;

/// What the world knows of one configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct GroundTruth {
    /// Edges of `G_s` (0-based indices, `i < j`).
    pub sensing: Vec<Edge>,
    /// Edges of `G_n`: sensing edges no longer than `D_n`.
    pub neighbours: Vec<Edge>,
    /// Fiedler value of `L_n` over the present agents (iterative past [`FIEDLER_MAX_AGENTS`]).
    pub fiedler: f64,
    /// Whether `G_n` over the present agents is connected.
    pub connected: bool,
    /// The closest pair of agents and their distance.
    pub closest_pair: Option<(usize, usize, f64)>,
    /// The agent closest to an obstacle surface and that distance.
    pub closest_obstacle: Option<(usize, f64)>,
}

impl GroundTruth {
    /// Measures a configuration where every agent is present.
    pub fn measure(params: &Params, obstacles: &[Circle], positions: &[Vec2]) -> Self {
        Self::measure_present(params, obstacles, positions, &vec![true; positions.len()])
    }

    /// Measures a configuration over the agents marked `present` (removed agents are out of
    /// the graph and the distances).
    pub fn measure_present(
        params: &Params,
        obstacles: &[Circle],
        positions: &[Vec2],
        present: &[bool],
    ) -> Self {
        let sensors = Sensors::new(params, obstacles);
        let index = AgentIndex::new(positions, params.d_s);
        Self::sense(&sensors, &index, positions, present)
    }

    /// [`Self::measure_present`] with the obstacles' grid of `sensors` and the agents filed
    /// in `index` (kept at `positions`): the pairs are those of the cells around each agent,
    /// in the same (i, j) order as over every pair, so that every field is the same.
    pub fn sense(
        sensors: &Sensors,
        index: &AgentIndex,
        positions: &[Vec2],
        present: &[bool],
    ) -> Self {
        let near = Self::circles_near(sensors, positions, present);
        Self::sense_among(sensors, index, positions, present, &near)
    }

    /// The circles within `D_s` of each agent (index = id - 1), as
    /// [`Sensors::circles_near`] gives them; none for an agent not `present`.
    pub fn circles_near(
        sensors: &Sensors,
        positions: &[Vec2],
        present: &[bool],
    ) -> Vec<Vec<usize>> {
        let d_s = sensors.params().d_s;
        positions
            .iter()
            .zip(present)
            .map(|(&p, &here)| {
                if here {
                    sensors.circles_near(p, d_s)
                } else {
                    Vec::new()
                }
            })
            .collect()
    }

    /// [`Self::sense`] with the circles `near` each agent ([`Self::circles_near`]) already
    /// known: the world finds them once per step for the ground truth and the views.
    pub fn sense_among(
        sensors: &Sensors,
        index: &AgentIndex,
        positions: &[Vec2],
        present: &[bool],
        near: &[Vec<usize>],
    ) -> Self {
        let params = sensors.params();
        let obstacles = sensors.obstacles();
        let idx: Vec<usize> = (0..positions.len()).filter(|&i| present[i]).collect();
        let mut sensing = Vec::new();
        let mut neighbours = Vec::new();
        let mut closest_pair: Option<(usize, usize, f64)> = None;
        for &i in &idx {
            for j in index.around(positions[i]) {
                if j <= i || !present[j] {
                    continue;
                }
                let d = (positions[i] - positions[j]).norm();
                if closest_pair.is_none_or(|c| d < c.2) {
                    closest_pair = Some((i, j, d));
                }
                if sensors.sees_agent_among(positions[i], positions[j], &near[i]) {
                    sensing.push((i, j));
                    if d <= params.d_n {
                        neighbours.push((i, j));
                    }
                }
            }
        }
        // every pair within D_s was seen above; the closest one is farther only in a flock
        // where no two agents are that close, and then every pair is looked at
        if closest_pair.is_none_or(|c| c.2 > params.d_s) {
            closest_pair = None;
            for (a, &i) in idx.iter().enumerate() {
                for &j in &idx[a + 1..] {
                    let d = (positions[i] - positions[j]).norm();
                    if closest_pair.is_none_or(|c| d < c.2) {
                        closest_pair = Some((i, j, d));
                    }
                }
            }
        }
        // likewise the circle nearest to some agent is among its circles within D_s unless
        // no circle is that close to any agent
        let distance = |i: usize, c: &Circle| (i, surface_distance(positions[i], c));
        let closest_obstacle = idx
            .iter()
            .flat_map(|&i| near[i].iter().map(move |&k| distance(i, &obstacles[k])))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .or_else(|| {
                idx.iter()
                    .flat_map(|&i| obstacles.iter().map(move |c| distance(i, c)))
                    .min_by(|a, b| a.1.total_cmp(&b.1))
            });
        // the graph over present agents only: renumber
        let mut pos_of = vec![usize::MAX; positions.len()];
        for (a, &i) in idx.iter().enumerate() {
            pos_of[i] = a;
        }
        let renumbered: Vec<Edge> = neighbours
            .iter()
            .map(|&(i, j)| (pos_of[i], pos_of[j]))
            .collect();
        // a dense eigenvalue problem, O(N^3), up to the cap; past it an iterative one
        let connected = is_connected(idx.len(), &renumbered);
        let fiedler = fiedler::value(idx.len(), &renumbered, connected);
        Self {
            sensing,
            neighbours,
            fiedler,
            connected,
            closest_pair,
            closest_obstacle,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tether_common::graph::{fiedler_value, laplacian};

    /// The ground truth as first written: every pair, every circle.
    fn brute(
        params: &Params,
        obstacles: &[Circle],
        positions: &[Vec2],
        present: &[bool],
    ) -> GroundTruth {
        let sensors = Sensors::new(params, obstacles);
        let idx: Vec<usize> = (0..positions.len()).filter(|&i| present[i]).collect();
        let (mut sensing, mut neighbours, mut closest_pair) = (Vec::new(), Vec::new(), None);
        for (a, &i) in idx.iter().enumerate() {
            let near = sensors.circles_near(positions[i], params.d_s);
            for &j in &idx[a + 1..] {
                let d = (positions[i] - positions[j]).norm();
                if closest_pair.is_none_or(|c: (usize, usize, f64)| d < c.2) {
                    closest_pair = Some((i, j, d));
                }
                if sensors.sees_agent_among(positions[i], positions[j], &near) {
                    sensing.push((i, j));
                    if d <= params.d_n {
                        neighbours.push((i, j));
                    }
                }
            }
        }
        let closest_obstacle = idx
            .iter()
            .flat_map(|&i| {
                obstacles
                    .iter()
                    .map(move |c| (i, surface_distance(positions[i], c)))
            })
            .min_by(|a, b| a.1.total_cmp(&b.1));
        let pos_of = |i: usize| idx.iter().position(|&k| k == i).expect("present");
        let renumbered: Vec<Edge> = neighbours
            .iter()
            .map(|&(i, j)| (pos_of(i), pos_of(j)))
            .collect();
        GroundTruth {
            fiedler: fiedler_value(&laplacian(idx.len(), &renumbered)),
            connected: is_connected(idx.len(), &renumbered),
            sensing,
            neighbours,
            closest_pair,
            closest_obstacle,
        }
    }

    #[test]
    fn the_indexed_ground_truth_is_the_one_over_every_pair() {
        use rand::{Rng, SeedableRng};
        let p = Params::default();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(119);
        let (mut far, mut edges) = (0, 0);
        for _ in 0..300 {
            let n = rng.random_range(1..40);
            let side = rng.random_range(0.5..15.0);
            let positions: Vec<Vec2> = (0..n)
                .map(|_| Vec2::new(rng.random_range(-side..side), rng.random_range(-side..side)))
                .collect();
            let present: Vec<bool> = (0..n).map(|_| rng.random_bool(0.85)).collect();
            let obstacles: Vec<Circle> = (0..rng.random_range(0..12))
                .map(|_| {
                    Circle::new(
                        rng.random_range(-side..side),
                        rng.random_range(-side..side),
                        rng.random_range(0.02..0.5),
                    )
                })
                .collect();
            let want = brute(&p, &obstacles, &positions, &present);
            let got = GroundTruth::measure_present(&p, &obstacles, &positions, &present);
            assert_eq!(format!("{got:?}"), format!("{want:?}"));
            far += usize::from(want.closest_pair.is_some_and(|c| c.2 > p.d_s));
            edges += want.sensing.len();
        }
        assert!(
            far > 10 && edges > 500,
            "{far} sparse flocks, {edges} edges"
        );
    }

    #[test]
    fn a_chain_is_connected_and_an_occluded_link_breaks_it() {
        let p = Params::default();
        let chain: Vec<Vec2> = (0..5).map(|k| Vec2::new(0.7 * k as f64, 0.0)).collect();
        let t = GroundTruth::measure(&p, &[], &chain);
        assert!(t.connected);
        assert!((t.fiedler - 0.381966).abs() < 1e-5);
        assert_eq!(t.neighbours.len(), 4);
        assert_eq!(t.sensing.len(), 7); // pairs within 2 m
        let (_, _, d) = t.closest_pair.unwrap();
        assert!((d - 0.7).abs() < 1e-12);
        // an obstacle on the line of sight between agents 2 and 3 (indices 1 and 2)
        let t = GroundTruth::measure(&p, &[Circle::new(1.05, 0.0, 0.05)], &chain);
        assert!(!t.connected);
        assert_eq!(t.fiedler, 0.0);
        let (i, d) = t.closest_obstacle.unwrap();
        assert!(i == 1 || i == 2);
        assert!((d - 0.3).abs() < 1e-9);
    }

    #[test]
    fn a_flock_past_the_cap_is_measured_with_its_fiedler_value() {
        let p = Params::default();
        // a 40 x 50 grid 0.8 m apart: G_n is the grid graph, lambda_2 = 2 - 2 cos(pi / 50)
        let grid: Vec<Vec2> = (0..2000)
            .map(|k| Vec2::new(0.8 * (k % 50) as f64, 0.8 * (k / 50) as f64))
            .collect();
        let t = GroundTruth::measure(&p, &[], &grid);
        let expect = 2.0 - 2.0 * (std::f64::consts::PI / 50.0).cos();
        assert!(
            t.connected && (t.fiedler - expect).abs() < 1e-9,
            "{}",
            t.fiedler
        );
        // a second grid 50 m up: disconnected, 0 as densely
        let far: Vec<Vec2> = grid.iter().map(|&q| q + Vec2::new(0.0, 50.0)).collect();
        let t = GroundTruth::measure(&p, &[], &[grid.clone(), far].concat());
        assert!(!t.connected && t.fiedler == 0.0);
        let small = GroundTruth::measure(&p, &[], &grid[..FIEDLER_MAX_AGENTS]);
        assert!(small.fiedler > 0.0);
    }

    #[test]
    fn removed_agents_leave_the_graph() {
        let p = Params::default();
        let chain: Vec<Vec2> = (0..3).map(|k| Vec2::new(0.7 * k as f64, 0.0)).collect();
        let t = GroundTruth::measure_present(&p, &[], &chain, &[true, false, true]);
        // 0 and 2 are 1.4 apart: sensed, not neighbours
        assert!(!t.connected);
        assert_eq!(t.sensing, vec![(0, 2)]);
    }
}
