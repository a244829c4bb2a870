//! The checks of a scenario's initial state (Assumption 3.1: `G_n` connected at k = 0; no
//! collision), in O(N) expected time over a grid of cells, so that building a scenario of
//! thousands of agents takes milliseconds. They give the answers the ground truth
//! ([`crate::truth::GroundTruth`], O(N^2) pairs and an eigenvalue problem)
//! gives on the same state: the same closest pair below `D_c`, the same agent nearest an
//! obstacle below `D_o`, the same connectivity of `G_n`.

use crate::sensing::Sensors;
use rustc_hash::FxHashMap;
use tether_common::geometry::surface_distance;
use tether_common::{Circle, Params, Vec2};

/// Points hashed into square cells of one size: every point within `cell` of a point lies in
/// its cell or one of the eight around it.
pub(crate) struct Grid {
    cell: f64,
    cells: FxHashMap<(i64, i64), Vec<usize>>,
}

impl Grid {
    /// An empty grid of cells `cell` wide (m, positive).
    pub(crate) fn new(cell: f64) -> Self {
        Self {
            cell,
            cells: FxHashMap::default(),
        }
    }

    fn key(&self, p: Vec2) -> (i64, i64) {
        // `as` saturates: absurd coordinates share the edge cells, which only costs time
        (
            (p.x / self.cell).floor() as i64,
            (p.y / self.cell).floor() as i64,
        )
    }

    /// Files point number `index` at `p`.
    pub(crate) fn insert(&mut self, index: usize, p: Vec2) {
        self.cells.entry(self.key(p)).or_default().push(index);
    }

    /// The indices filed in `p`'s cell and the eight around it (a superset of those within
    /// `cell` of `p`), in no particular order.
    pub(crate) fn around(&self, p: Vec2) -> impl Iterator<Item = usize> + '_ {
        let (cx, cy) = self.key(p);
        (-1..=1)
            .flat_map(move |dx| {
                (-1..=1).map(move |dy| (cx.saturating_add(dx), cy.saturating_add(dy)))
            })
            .filter_map(|k| self.cells.get(&k))
            .flatten()
            .copied()
    }
}

/// What is wrong with an initial state, first found in the order of the ground truth's
/// checks: a collision, then an obstacle, then a disconnected `G_n`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum InitialFault {
    /// Agents (0-based) `i < j` start `d < D_c` apart: the closest such pair, the first in
    /// (i, j) order among equals.
    Collision(usize, usize, f64),
    /// Agent (0-based) `i` starts `d < D_o` from an obstacle surface: the closest, the first
    /// in agent order among equals.
    Obstacle(usize, f64),
    /// `G_n` (3.9), sensing links (3.4)-(3.5) no longer than `D_n`, is not connected.
    Disconnected,
}

/// Checks the initial state `positions` among `obstacles`.
pub(crate) fn check(
    params: &Params,
    obstacles: &[Circle],
    positions: &[Vec2],
) -> Result<(), InitialFault> {
    let pairs = close_pairs(params, positions);
    let collision = pairs.iter().filter(|p| p.2 < params.d_c).fold(
        None,
        |best: Option<(usize, usize, f64)>, &p| match best {
            Some(b) if b.2 <= p.2 => Some(b),
            _ => Some(p),
        },
    );
    if let Some((i, j, d)) = collision {
        return Err(InitialFault::Collision(i, j, d));
    }
    let near = near_circles(params, obstacles, positions);
    let closest = near
        .iter()
        .enumerate()
        .flat_map(|(i, ks)| {
            ks.iter()
                .map(move |&k| (i, surface_distance(positions[i], &obstacles[k])))
        })
        .filter(|&(_, d)| d < params.d_o)
        .fold(None, |best: Option<(usize, f64)>, p| match best {
            Some(b) if b.1 <= p.1 => Some(b),
            _ => Some(p),
        });
    if let Some((i, d)) = closest {
        return Err(InitialFault::Obstacle(i, d));
    }
    if components(params, obstacles, positions, &pairs, near) > 1 {
        return Err(InitialFault::Disconnected);
    }
    Ok(())
}

/// Every pair `i < j` of agents at most `D_n` (>= `D_c`) apart, with its distance, in
/// `(i, j)` order: found through a grid of cells `D_n` wide.
fn close_pairs(params: &Params, positions: &[Vec2]) -> Vec<(usize, usize, f64)> {
    let mut agents = Grid::new(params.d_n);
    for (i, &p) in positions.iter().enumerate() {
        agents.insert(i, p);
    }
    let mut pairs: Vec<(usize, usize, f64)> = Vec::new();
    for (i, &p) in positions.iter().enumerate() {
        for j in agents.around(p).filter(|&j| j > i) {
            let d = (p - positions[j]).norm();
            if d <= params.d_n {
                pairs.push((i, j, d));
            }
        }
    }
    pairs.sort_by_key(|&(i, j, _)| (i, j));
    pairs
}

/// Per agent, the obstacles within reach, by index: `D_o` for the collision check, and
/// for a line of sight of at most `D_n` the circles within `D_n + D_l` (no farther circle
/// comes within `D_l` of it).
fn near_circles(params: &Params, obstacles: &[Circle], positions: &[Vec2]) -> Vec<Vec<usize>> {
    let widest = obstacles.iter().map(|c| c.radius).fold(0.0, f64::max);
    let reach = params.d_s.min(params.d_n + params.d_l).max(params.d_o);
    let mut circles = Grid::new(reach + widest);
    for (k, c) in obstacles.iter().enumerate() {
        circles.insert(k, c.center);
    }
    positions
        .iter()
        .map(|&p| {
            let mut ks: Vec<usize> = circles
                .around(p)
                .filter(|&k| surface_distance(p, &obstacles[k]) <= reach)
                .collect();
            ks.sort_unstable();
            ks
        })
        .collect()
}

/// The number of `G_n`'s components, by union-find over the `pairs` that are sensed (the
/// sensors looking at the circles within `D_s`, as they do in a run).
fn components(
    params: &Params,
    obstacles: &[Circle],
    positions: &[Vec2],
    pairs: &[(usize, usize, f64)],
    near: Vec<Vec<usize>>,
) -> usize {
    let n = positions.len();
    let near: Vec<Vec<usize>> = near
        .into_iter()
        .zip(positions)
        .map(|(ks, &p)| {
            ks.into_iter()
                .filter(|&k| surface_distance(p, &obstacles[k]) <= params.d_s)
                .collect()
        })
        .collect();
    let sensors = Sensors::new(params, obstacles);
    let mut root: Vec<usize> = (0..n).collect();
    fn find(root: &mut [usize], mut i: usize) -> usize {
        while root[i] != i {
            root[i] = root[root[i]];
            i = root[i];
        }
        i
    }
    let mut components = n;
    for &(i, j, _) in pairs {
        if sensors.sees_agent_among(positions[i], positions[j], &near[i]) {
            let (a, b) = (find(&mut root, i), find(&mut root, j));
            if a != b {
                root[a] = b;
                components -= 1;
            }
        }
    }
    components
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::truth::GroundTruth;

    /// The ground truth's verdict on the same state, in [`check`]'s terms.
    fn truth(
        params: &Params,
        obstacles: &[Circle],
        positions: &[Vec2],
    ) -> Result<(), InitialFault> {
        let t = GroundTruth::measure(params, obstacles, positions);
        if let Some((i, j, d)) = t.closest_pair.filter(|c| c.2 < params.d_c) {
            return Err(InitialFault::Collision(i, j, d));
        }
        if let Some((i, d)) = t.closest_obstacle.filter(|c| c.1 < params.d_o) {
            return Err(InitialFault::Obstacle(i, d));
        }
        if !t.connected {
            return Err(InitialFault::Disconnected);
        }
        Ok(())
    }

    #[test]
    fn the_grid_check_agrees_with_the_ground_truth_on_random_states() {
        use rand::{Rng, SeedableRng};
        let params = Params::default();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(16);
        let mut verdicts = [0usize; 4];
        for _ in 0..400 {
            let n = rng.random_range(2..14);
            let side = rng.random_range(0.5..4.0);
            let positions: Vec<Vec2> = (0..n)
                .map(|_| Vec2::new(rng.random_range(0.0..side), rng.random_range(0.0..side)))
                .collect();
            let obstacles: Vec<Circle> = (0..rng.random_range(0..4))
                .map(|_| {
                    Circle::new(
                        rng.random_range(-1.0..side + 1.0),
                        rng.random_range(-1.0..side + 1.0),
                        rng.random_range(0.02..0.4),
                    )
                })
                .collect();
            let want = truth(&params, &obstacles, &positions);
            assert_eq!(
                check(&params, &obstacles, &positions),
                want,
                "{positions:?} {obstacles:?}"
            );
            verdicts[match want {
                Ok(()) => 0,
                Err(InitialFault::Collision(..)) => 1,
                Err(InitialFault::Obstacle(..)) => 2,
                Err(InitialFault::Disconnected) => 3,
            }] += 1;
        }
        assert!(
            verdicts.iter().all(|&v| v > 0),
            "every verdict was tried: {verdicts:?}"
        );
    }

    #[test]
    fn a_line_of_ten_thousand_is_checked_in_well_under_a_second() {
        let params = Params::default();
        let line: Vec<Vec2> = (0..10_000)
            .map(|k| Vec2::new(-0.7 * k as f64, 0.0))
            .collect();
        let t = std::time::Instant::now();
        assert_eq!(check(&params, &[], &line), Ok(()));
        assert!(t.elapsed().as_secs_f64() < 0.5, "{:?}", t.elapsed());
        let mut broken = line.clone();
        broken[5000].y = 5.0;
        assert_eq!(
            check(&params, &[], &broken),
            Err(InitialFault::Disconnected)
        );
    }
}
