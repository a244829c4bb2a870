//! Spatial indexes of the world: the static circles by cell ([`CircleGrid`], built once per
//! scenario) and the agents by cell of side `D_s` ([`AgentIndex`], kept up to date as they
//! move), so that sensing and the ground truth look only at what lies near an agent, O(N)
//! per step for a bounded density instead of O(N^2) and O(N M).
//!
//! Both answer with supersets of "within range", sorted by index: the callers then apply
//! the exact tests of (3.4)-(3.7) unchanged, in the order they always did.

use std::collections::HashMap;
use tether_common::geometry::surface_distance;
use tether_common::{Circle, Vec2};

/// A cell key: `floor(p / cell)` per axis; `as` saturates, so absurd coordinates share the
/// edge cells (which costs time, never an answer).
fn key(p: Vec2, cell: f64) -> (i64, i64) {
    ((p.x / cell).floor() as i64, (p.y / cell).floor() as i64)
}

/// The most cells one query visits before a full scan is cheaper.
const MAX_QUERY_CELLS: i64 = 4096;

/// The obstacle circles filed by the cell of their centre.
#[derive(Debug, Clone)]
pub struct CircleGrid {
    cell: f64,
    /// The largest radius: a circle within `range` of `x` has its centre within
    /// `range + widest` of it.
    widest: f64,
    cells: HashMap<(i64, i64), Vec<u32>>,
    count: usize,
}

impl CircleGrid {
    /// A grid over `circles` whose cells are `cell` wide (m; half of `D_s` suits sensing).
    pub fn new(circles: &[Circle], cell: f64) -> Self {
        let cell = if cell.is_finite() && cell > 0.0 {
            cell
        } else {
            1.0
        };
        let mut cells: HashMap<(i64, i64), Vec<u32>> = HashMap::new();
        for (k, c) in circles.iter().enumerate() {
            cells.entry(key(c.center, cell)).or_default().push(k as u32);
        }
        Self {
            cell,
            widest: circles.iter().map(|c| c.radius).fold(0.0, f64::max),
            cells,
            count: circles.len(),
        }
    }

    /// Indices of the circles of `circles` (the ones the grid was built over) whose surface
    /// is within `range` of `x`, in increasing order: exactly those of a full scan.
    pub fn near(&self, circles: &[Circle], x: Vec2, range: f64) -> Vec<usize> {
        let within = |k: usize| surface_distance(x, &circles[k]) <= range;
        let reach = range + self.widest;
        let (lo, hi) = (
            key(x - Vec2::new(reach, reach), self.cell),
            key(x + Vec2::new(reach, reach), self.cell),
        );
        let cells = (hi.0.saturating_sub(lo.0) + 1).saturating_mul(hi.1.saturating_sub(lo.1) + 1);
        if !(reach.is_finite() && (0..=MAX_QUERY_CELLS).contains(&cells)) {
            return (0..self.count).filter(|&k| within(k)).collect();
        }
        let mut out: Vec<usize> = (lo.0..=hi.0)
            .flat_map(|cx| (lo.1..=hi.1).map(move |cy| (cx, cy)))
            .filter_map(|k| self.cells.get(&k))
            .flatten()
            .map(|&k| k as usize)
            .filter(|&k| within(k))
            .collect();
        out.sort_unstable();
        out
    }
}

/// The agents filed by the cell of side `D_s` they stand in: every agent within `D_s` of
/// another lies in its cell or one of the eight around it.
#[derive(Debug, Clone)]
pub struct AgentIndex {
    cell: f64,
    keys: Vec<(i64, i64)>,
    cells: HashMap<(i64, i64), Vec<u32>>,
}

impl AgentIndex {
    /// The agents at `positions` (index = id - 1) in cells `cell` wide (m, `D_s`).
    pub fn new(positions: &[Vec2], cell: f64) -> Self {
        let cell = if cell.is_finite() && cell > 0.0 {
            cell
        } else {
            1.0
        };
        let mut index = Self {
            cell,
            keys: Vec::with_capacity(positions.len()),
            cells: HashMap::new(),
        };
        for (i, &p) in positions.iter().enumerate() {
            let k = key(p, cell);
            index.keys.push(k);
            index.cells.entry(k).or_default().push(i as u32);
        }
        index
    }

    /// Agent `i` now stands at `p`: re-filed if it changed cells.
    pub fn moved(&mut self, i: usize, p: Vec2) {
        let k = key(p, self.cell);
        let Some(old) = self.keys.get(i).copied() else {
            return;
        };
        if old == k {
            return;
        }
        if let Some(v) = self.cells.get_mut(&old) {
            v.retain(|&j| j as usize != i);
            if v.is_empty() {
                self.cells.remove(&old);
            }
        }
        self.cells.entry(k).or_default().push(i as u32);
        self.keys[i] = k;
    }

    /// The agents filed in `p`'s cell and the eight around it (a superset of those within
    /// one cell of `p`), in increasing index order.
    pub fn around(&self, p: Vec2) -> Vec<usize> {
        let (cx, cy) = key(p, self.cell);
        let mut out: Vec<usize> = (-1..=1)
            .flat_map(|dx| (-1..=1).map(move |dy| (cx.saturating_add(dx), cy.saturating_add(dy))))
            .filter_map(|k| self.cells.get(&k))
            .flatten()
            .map(|&j| j as usize)
            .collect();
        out.sort_unstable();
        // saturated keys can name one cell twice
        out.dedup();
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn the_circle_grid_finds_exactly_what_a_full_scan_finds() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(21);
        for _ in 0..200 {
            let circles: Vec<Circle> = (0..rng.random_range(0..80))
                .map(|_| {
                    Circle::new(
                        rng.random_range(-6.0..6.0),
                        rng.random_range(-6.0..6.0),
                        rng.random_range(0.01..0.8),
                    )
                })
                .collect();
            let grid = CircleGrid::new(&circles, rng.random_range(0.2..3.0));
            for _ in 0..10 {
                let x = Vec2::new(rng.random_range(-7.0..7.0), rng.random_range(-7.0..7.0));
                let range = rng.random_range(0.0..4.0);
                let scan: Vec<usize> = (0..circles.len())
                    .filter(|&k| surface_distance(x, &circles[k]) <= range)
                    .collect();
                assert_eq!(grid.near(&circles, x, range), scan);
            }
        }
        // a range too wide for the cells falls back to the scan
        let circles = [Circle::new(1e6, 0.0, 1.0)];
        let grid = CircleGrid::new(&circles, 0.5);
        assert_eq!(grid.near(&circles, Vec2::zeros(), 2e6), vec![0]);
    }

    #[test]
    fn the_agent_index_follows_moves_and_finds_every_agent_within_a_cell() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(22);
        let mut positions: Vec<Vec2> = (0..300)
            .map(|_| Vec2::new(rng.random_range(-10.0..10.0), rng.random_range(-10.0..10.0)))
            .collect();
        let mut index = AgentIndex::new(&positions, 2.0);
        for _ in 0..20 {
            for (i, p) in positions.iter_mut().enumerate() {
                *p += Vec2::new(rng.random_range(-1.5..1.5), rng.random_range(-1.5..1.5));
                index.moved(i, *p);
            }
            for (i, &p) in positions.iter().enumerate() {
                let around = index.around(p);
                assert!(around.contains(&i));
                assert!(around.windows(2).all(|w| w[0] < w[1]));
                for (j, &q) in positions.iter().enumerate() {
                    if (q - p).norm() <= 2.0 {
                        assert!(around.contains(&j), "{j} within 2 m of {i}");
                    }
                }
            }
        }
    }
}
