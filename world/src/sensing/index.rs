//! Spatial indexes of the world: the static circles by cell ([`CircleGrid`], built once per
//! scenario) and the agents by cell of side `D_s` ([`AgentIndex`], kept up to date as they
//! move), so that sensing and the ground truth look only at what lies near an agent, O(N)
//! per step for a bounded density instead of O(N^2) and O(N M).
//!
//! Both answer with supersets of "within range", sorted by index: the callers then apply
//! the exact tests of (3.4)-(3.7) unchanged, in the order they always did.

use rustc_hash::FxHashMap;
use tether_common::geometry::surface_distance;
use tether_common::{Circle, Vec2};

/// A cell key: `floor(p / cell)` per axis; `as` saturates, so absurd coordinates share the
/// edge cells (which costs time, never an answer).
fn key(p: Vec2, cell: f64) -> (i64, i64) {
    ((p.x / cell).floor() as i64, (p.y / cell).floor() as i64)
}

/// The most cells one query visits before a full scan is cheaper.
const MAX_QUERY_CELLS: i64 = 4096;

/// The most cells of a [`CircleGrid`]: a scattered field gets wider cells.
const MAX_GRID_CELLS: f64 = 1_048_576.0;

/// The obstacle circles filed by the cell of their centre, in one dense array over their
/// bounding box (a lookup is arithmetic, no hashing).
#[derive(Debug, Clone)]
pub struct CircleGrid {
    cell: f64,
    /// The largest radius: a circle within `range` of `x` has its centre within
    /// `range + widest` of it.
    widest: f64,
    /// The key of the lower-left cell and the number of cells per axis.
    origin: (i64, i64),
    size: (i64, i64),
    /// `starts[c]..starts[c + 1]` of `entries` are the circles of cell `c` (row-major),
    /// in increasing index.
    starts: Vec<u32>,
    entries: Vec<u32>,
    count: usize,
}

impl CircleGrid {
    /// A grid over `circles` whose cells are about `cell` wide (m; half of `D_s` suits
    /// sensing), wider when the circles are spread so far that the cells would exceed a
    /// million.
    pub fn new(circles: &[Circle], cell: f64) -> Self {
        let finite = || {
            circles
                .iter()
                .map(|c| c.center)
                .filter(|p| p.iter().all(|v| v.is_finite()))
        };
        let (lo, hi) = finite().fold(
            (Vec2::repeat(f64::INFINITY), Vec2::repeat(f64::NEG_INFINITY)),
            |(lo, hi), p| (lo.inf(&p), hi.sup(&p)),
        );
        let mut cell = if cell.is_finite() && cell > 0.0 {
            cell
        } else {
            1.0
        };
        if lo.x <= hi.x {
            let (w, h) = (hi.x - lo.x, hi.y - lo.y);
            let area = (w + cell) * (h + cell);
            cell = cell
                .max((area / MAX_GRID_CELLS).sqrt())
                .max(w.max(h) / MAX_GRID_CELLS);
        }
        let (mut origin, far) = if lo.x <= hi.x {
            (key(lo, cell), key(hi, cell))
        } else {
            ((0, 0), (0, 0))
        };
        let mut size = (
            far.0.saturating_sub(origin.0).saturating_add(1),
            far.1.saturating_sub(origin.1).saturating_add(1),
        );
        if size.0.saturating_mul(size.1) > 4 * MAX_GRID_CELLS as i64 {
            // a field too wide for any cell (an overflowing area): one cell holds it all
            (cell, origin, size) = (f64::INFINITY, (0, 0), (1, 1));
        }
        let mut grid = Self {
            cell,
            widest: circles.iter().map(|c| c.radius).fold(0.0, f64::max),
            origin,
            size,
            starts: Vec::new(),
            entries: Vec::new(),
            count: circles.len(),
        };
        // a counting sort of the circles by cell, each cell's list in increasing index
        let cells = (size.0 * size.1) as usize;
        let slot: Vec<Option<usize>> = circles
            .iter()
            .map(|c| grid.slot(key(c.center, cell)))
            .collect();
        let mut starts = vec![0u32; cells + 1];
        for &s in slot.iter().flatten() {
            starts[s + 1] += 1;
        }
        for c in 0..cells {
            starts[c + 1] += starts[c];
        }
        let mut fill = starts.clone();
        let mut entries = vec![0u32; starts[cells] as usize];
        for (k, s) in slot.iter().enumerate() {
            if let Some(s) = *s {
                entries[fill[s] as usize] = k as u32;
                fill[s] += 1;
            }
        }
        grid.starts = starts;
        grid.entries = entries;
        grid
    }

    /// The position of the cell `k` in the array, `None` off the grid.
    fn slot(&self, k: (i64, i64)) -> Option<usize> {
        let (x, y) = (
            k.0.checked_sub(self.origin.0)?,
            k.1.checked_sub(self.origin.1)?,
        );
        ((0..self.size.0).contains(&x) && (0..self.size.1).contains(&y))
            .then(|| (y * self.size.0 + x) as usize)
    }

    /// Indices of the circles of `circles` (the ones the grid was built over) whose surface
    /// is within `range` of `x`, in increasing order: exactly those of a full scan (a
    /// circle with a non-finite centre is found by the scan only, and is never within range
    /// of a finite point anyway).
    pub fn near(&self, circles: &[Circle], x: Vec2, range: f64) -> Vec<usize> {
        let within = |k: usize| surface_distance(x, &circles[k]) <= range;
        let reach = range + self.widest;
        let (lo, hi) = (
            key(x - Vec2::new(reach, reach), self.cell),
            key(x + Vec2::new(reach, reach), self.cell),
        );
        // the query box clipped to the grid
        let (x0, x1) = (
            lo.0.max(self.origin.0),
            hi.0.min(self.origin.0 + self.size.0 - 1),
        );
        let (y0, y1) = (
            lo.1.max(self.origin.1),
            hi.1.min(self.origin.1 + self.size.1 - 1),
        );
        let cells = (x1.saturating_sub(x0) + 1).saturating_mul(y1.saturating_sub(y0) + 1);
        let finite = x.iter().all(|v| v.is_finite()) && reach.is_finite();
        if !finite || cells > MAX_QUERY_CELLS {
            return (0..self.count).filter(|&k| within(k)).collect();
        }
        // room for a corridor's walls within D_s without regrowing
        let mut out = Vec::with_capacity(64);
        for cy in y0..=y1 {
            for cx in x0..=x1 {
                if let Some(s) = self.slot((cx, cy)) {
                    let (a, b) = (self.starts[s] as usize, self.starts[s + 1] as usize);
                    out.extend(
                        self.entries[a..b]
                            .iter()
                            .map(|&k| k as usize)
                            .filter(|&k| within(k)),
                    );
                }
            }
        }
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
    /// By cell, hashed by FxHash: the keys are the world's own, so SipHash's defence against
    /// chosen keys buys nothing and costs most of a lookup.
    cells: FxHashMap<(i64, i64), Vec<u32>>,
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
            cells: FxHashMap::default(),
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
        // fields far too wide for small cells, or for any: wider cells, the same answers
        for far in [1e7, 1e200, f64::MAX] {
            let circles = [
                Circle::new(-far, 0.0, 1.0),
                Circle::new(far, 3.0, 1.0),
                Circle::new(0.0, 0.0, 1.0),
            ];
            let grid = CircleGrid::new(&circles, 1.0);
            assert!(grid.starts.len() <= 4_200_000);
            assert_eq!(grid.near(&circles, Vec2::new(far, 2.0), 1.0), vec![1]);
            assert_eq!(grid.near(&circles, Vec2::new(0.5, 0.0), 1.0), vec![2]);
        }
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
