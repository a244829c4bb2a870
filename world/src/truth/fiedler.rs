//! The Fiedler value of `L_n` (3.9)-(3.10) past the dense cap: the largest eigenvalue of
//! `c P - L` (`P` the projection off the constant vector, `c = 2 d_max >= lambda_max(L)`,
//! Gershgorin), whose eigenvalues on the complement of `1` are `c - lambda_k`, so the largest
//! is `c - lambda_2`. It is found by faer's Krylov-Schur (restarted Lanczos) solver over the
//! graph's adjacency lists (O(E) a product, nothing dense), started from the last call's
//! Fiedler vector when the flock has the same size (the vector moves little from one step to
//! the next), else from a fixed pseudo-random vector.
//!
//! Tolerance: the solver stops when the Ritz residual `||A v - mu v||` is at most
//! [`RESIDUAL`] x `c`; for a symmetric operator that bounds `|mu - (c - lambda_2)|`, so the
//! value is within `RESIDUAL x 2 d_max` (absolute) of the dense one, and in practice far
//! closer (the error is quadratic in the residual). A disconnected graph has 0, as densely.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::matrix_free::eigen::{
    partial_self_adjoint_eigen, partial_self_adjoint_eigen_scratch, PartialEigenParams,
};
use faer::matrix_free::LinOp;
use faer::{Col, Mat, MatMut, MatRef, Par};
use std::cell::RefCell;
use tether_common::graph::Edge;

/// The solver's stopping residual, relative to `c = 2 d_max`.
pub const RESIDUAL: f64 = 1e-10;

/// Graphs of at most this many vertices are solved densely: the Krylov subspace is 64.
const SMALL: usize = 64;

/// `c P - L` of a graph, by adjacency lists (CSR: `nbr[start[i]..start[i + 1]]`).
#[derive(Debug, Default)]
struct Shifted {
    start: Vec<usize>,
    nbr: Vec<usize>,
    c: f64,
}

impl Shifted {
    /// Refills the lists for `n` vertices and `edges` (duplicates counted once, as
    /// [`tether_common::graph::laplacian`] does), keeping the buffers.
    fn fill(&mut self, n: usize, edges: &[Edge]) {
        let mut degree = vec![0usize; n + 1];
        for &(i, j) in edges.iter().filter(|(i, j)| i != j) {
            degree[i] += 1;
            degree[j] += 1;
        }
        self.start.clear();
        self.start.push(0);
        for d in &degree[..n] {
            self.start.push(self.start.last().copied().unwrap_or(0) + d);
        }
        self.nbr.clear();
        self.nbr.resize(self.start[n], usize::MAX);
        let mut at = self.start[..n].to_vec();
        for &(i, j) in edges.iter().filter(|(i, j)| i != j) {
            self.nbr[at[i]] = j;
            at[i] += 1;
            self.nbr[at[j]] = i;
            at[j] += 1;
        }
        // duplicates once: sort each list and drop repeats in place
        let mut kept = 0;
        for i in 0..n {
            let (lo, hi) = (self.start[i], self.start[i + 1]);
            self.nbr[lo..hi].sort_unstable();
            self.start[i] = kept;
            let mut last = usize::MAX;
            for k in lo..hi {
                let v = self.nbr[k];
                if v != last {
                    self.nbr[kept] = v;
                    kept += 1;
                    last = v;
                }
            }
        }
        self.start[n] = kept;
        self.nbr.truncate(kept);
        let d_max = (0..n).map(|i| self.start[i + 1] - self.start[i]).max();
        self.c = 2.0 * d_max.unwrap_or(0).max(1) as f64;
    }
}

impl LinOp<f64> for Shifted {
    fn apply_scratch(&self, _rhs_ncols: usize, _par: Par) -> StackReq {
        StackReq::EMPTY
    }

    fn nrows(&self) -> usize {
        self.start.len().saturating_sub(1)
    }

    fn ncols(&self) -> usize {
        self.nrows()
    }

    fn apply(&self, out: MatMut<'_, f64>, rhs: MatRef<'_, f64>, _par: Par, _: &mut MemStack) {
        let mut out = out;
        let n = self.nrows();
        for k in 0..rhs.ncols() {
            let x = rhs.col(k);
            let mean = (0..n).map(|i| x[i]).sum::<f64>() / n as f64;
            for i in 0..n {
                let (lo, hi) = (self.start[i], self.start[i + 1]);
                let lx =
                    (hi - lo) as f64 * x[i] - self.nbr[lo..hi].iter().map(|&j| x[j]).sum::<f64>();
                out[(i, k)] = self.c * (x[i] - mean) - lx;
            }
        }
    }

    fn conj_apply(&self, out: MatMut<'_, f64>, rhs: MatRef<'_, f64>, par: Par, s: &mut MemStack) {
        self.apply(out, rhs, par, s)
    }
}

/// The solver's buffers, kept from call to call: the operator's lists and the last Fiedler
/// vector (the next call's start).
#[derive(Default)]
struct Solver {
    op: Shifted,
    last: Vec<f64>,
}

thread_local! {
    static SOLVER: RefCell<Solver> = RefCell::new(Solver::default());
    /// The last graph whose value was computed on this thread, and the value.
    static LAST: RefCell<(usize, Vec<Edge>, f64)> = const { RefCell::new((0, Vec::new(), 0.0)) };
}

/// The Fiedler value of `G_n` with `n` vertices, `edges` and whether it is `connected`:
/// dense up to [`super::FIEDLER_MAX_AGENTS`], iterative past it, 0 if disconnected there,
/// and the last value on this thread if the graph is the last one's ([`cached`]).
pub fn value(n: usize, edges: &[Edge], connected: bool) -> f64 {
    cached(n, edges, || match n <= super::FIEDLER_MAX_AGENTS {
        true => tether_common::graph::fiedler_value(&tether_common::graph::laplacian(n, edges)),
        false if connected => fiedler_iterative(n, edges),
        false => 0.0,
    })
}

/// `compute(n, edges)`, or the value it gave the last time on this thread if the graph is
/// the same (`n` and the edges in the same order): a flock that keeps its neighbours from
/// one step to the next has the same `L_n`, so the same value to the bit, for free.
pub fn cached(n: usize, edges: &[Edge], compute: impl FnOnce() -> f64) -> f64 {
    LAST.with_borrow_mut(|(last_n, last_edges, value)| {
        if *last_n != n || last_edges.as_slice() != edges {
            *value = compute();
            *last_n = n;
            last_edges.clear();
            last_edges.extend_from_slice(edges);
        }
        *value
    })
}

/// The Fiedler value of the connected graph with `n >= 2` vertices and `edges`, iteratively
/// (see the module); the caller gives 0 for a disconnected graph.
pub fn fiedler_iterative(n: usize, edges: &[Edge]) -> f64 {
    SOLVER.with_borrow_mut(|s| s.solve(n, edges))
}

impl Solver {
    fn solve(&mut self, n: usize, edges: &[Edge]) -> f64 {
        // faer's solver needs more vertices than its subspace (64); so few are cheap densely
        if n <= SMALL {
            let l = tether_common::graph::laplacian(n, edges);
            return tether_common::graph::fiedler_value(&l);
        }
        self.op.fill(n, edges);
        if self.last.len() != n {
            // a fixed start with no symmetry: sin of the golden-ratio sequence
            self.last = (0..n)
                .map(|i| ((i as f64 + 1.0) * 0.618_033_988_749_895).sin())
                .collect();
        }
        let v0 = Col::<f64>::from_fn(n, |i| self.last[i]);
        let params = PartialEigenParams {
            max_restarts: 10_000,
            ..Default::default()
        };
        let mut vecs = Mat::<f64>::zeros(n, 1);
        let mut vals = [0.0f64];
        let need = partial_self_adjoint_eigen_scratch(&self.op, 1, Par::Seq, params);
        let mut buf = MemBuffer::new(need);
        partial_self_adjoint_eigen(
            vecs.as_mut(),
            &mut vals,
            &self.op,
            v0.as_ref(),
            RESIDUAL * self.op.c,
            Par::Seq,
            MemStack::new(&mut buf),
            params,
        );
        for i in 0..n {
            self.last[i] = vecs[(i, 0)];
        }
        (self.op.c - vals[0]).max(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use tether_common::graph::{fiedler_value, is_connected, laplacian};

    /// A random geometric graph: `n` points in a square of side `side`, an edge within 1.
    fn geometric(rng: &mut impl Rng, n: usize, side: f64) -> Vec<Edge> {
        let p: Vec<(f64, f64)> = (0..n)
            .map(|_| (rng.random::<f64>() * side, rng.random::<f64>() * side))
            .collect();
        let mut edges = Vec::new();
        for i in 0..n {
            for j in i + 1..n {
                if (p[i].0 - p[j].0).hypot(p[i].1 - p[j].1) <= 1.0 {
                    edges.push((i, j));
                }
            }
        }
        edges
    }

    #[test]
    fn the_iterative_fiedler_value_is_the_dense_one_up_to_256_agents() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(34);
        let mut checked = 0;
        for trial in 0..40 {
            let n = rng.random_range(SMALL + 1..=256);
            // from sparse (often disconnected) to dense flocks
            let side = (n as f64).sqrt() * rng.random_range(0.25..0.9);
            let edges = geometric(&mut rng, n, side);
            if !is_connected(n, &edges) {
                continue;
            }
            let dense = fiedler_value(&laplacian(n, &edges));
            let it = fiedler_iterative(n, &edges);
            let d_max = (0..n).map(|i| edges.iter().filter(|e| e.0 == i || e.1 == i).count());
            let bound = RESIDUAL * 2.0 * d_max.max().unwrap() as f64;
            assert!(
                (it - dense).abs() <= bound.max(1e-12),
                "trial {trial} n={n}: {it} vs {dense}"
            );
            checked += 1;
        }
        assert!(checked >= 10, "{checked} connected graphs");
    }

    #[test]
    fn paths_and_duplicate_edges_match_the_closed_form() {
        let n = 300;
        let mut edges: Vec<Edge> = (0..n - 1).map(|i| (i, i + 1)).collect();
        edges.push((1, 0));
        let expect = 2.0 - 2.0 * (std::f64::consts::PI / n as f64).cos();
        assert!((fiedler_iterative(n, &edges) - expect).abs() < 1e-9);
    }
}
