//! The Fiedler value of `L_n` (3.9)-(3.10) past the dense cap: `1 / mu`, `mu` the largest
//! eigenvalue of `P L^+ P` (`P` the projection off the constant vector, `L^+` the
//! pseudo-inverse), found by faer's Krylov-Schur (restarted Lanczos) solver. A product with
//! `L^+` is a solve with the grounded Laplacian (the last vertex's row and column dropped,
//! positive definite for a connected graph) by faer's sparse Cholesky factorisation, so the
//! solver converges at the rate of `lambda_3 / lambda_2` whatever the flock's size: a line
//! of 10,000 agents, whose `lambda_2` is 1e-7, takes 0.14 s from a cold start (25 s on
//! `c P - L`, whose rate is the gap over `c`). It starts from the last call's Fiedler vector
//! when the flock has the same size, else from a fixed pseudo-random vector, and scales the
//! operator by a power step's estimate of `mu`.
//!
//! Tolerance: the solver stops when the Ritz residual of the scaled operator is at most
//! [`RESIDUAL`], which bounds the relative error of `mu`, so of `lambda_2`, by about
//! `RESIDUAL` (plus the factorisation's rounding, about `1e-16 lambda_max / lambda_2`); the
//! value is then within `RESIDUAL x 2 d_max` (absolute) of the dense one, and in practice far
//! closer. Should the factorisation fail, the value comes from the largest eigenvalue of
//! `c P - L` (`c = 2 d_max`) to the same absolute bound, without the inverse (slow when
//! `lambda_2` is small). A disconnected graph has 0, as densely.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::solvers::Solve;
use faer::matrix_free::eigen::{
    partial_self_adjoint_eigen, partial_self_adjoint_eigen_scratch, PartialEigenParams,
};
use faer::matrix_free::LinOp;
use faer::sparse::linalg::solvers::Llt;
use faer::sparse::{SparseColMat, Triplet};
use faer::{Col, Mat, MatMut, MatRef, Par, Side};
use std::cell::RefCell;
use tether_common::graph::Edge;

/// The solver's stopping residual, relative to the value it finds.
pub const RESIDUAL: f64 = 1e-10;

/// Power steps with `L^+` before the solver, whose last norm scales the operator.
const POWER_STEPS: usize = 3;

/// Graphs of at most this many vertices are solved densely: the Krylov subspace is 64 (the
/// world's cap, [`super::FIEDLER_MAX_AGENTS`]).
pub(super) const SMALL: usize = 64;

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

/// `s P L^+ P` of a connected graph: `L^+ b` for `b` off the constant vector is the solution
/// of `L x = b` with the last vertex grounded (`x_last = 0`, the other rows solved with the
/// grounded Laplacian's Cholesky factor), projected off the constant vector.
#[derive(Debug)]
struct Inverse {
    llt: Llt<usize, f64>,
    n: usize,
    /// The scale `s`: one over the estimate of `mu`.
    scale: f64,
}

impl Inverse {
    /// The grounded Laplacian of the lists in `op` (`n >= 2` vertices), factorised; `None`
    /// if the factorisation fails.
    fn new(op: &Shifted) -> Option<Self> {
        let n = op.nrows();
        let m = n - 1;
        let mut entries = Vec::with_capacity(m + op.nbr.len() / 2);
        for i in 0..m {
            let (lo, hi) = (op.start[i], op.start[i + 1]);
            entries.push(Triplet::new(i, i, (hi - lo) as f64));
            // the lower side: neighbours of smaller index, the grounded vertex left out
            for &j in op.nbr[lo..hi].iter().filter(|&&j| j < i) {
                entries.push(Triplet::new(i, j, -1.0));
            }
        }
        let grounded = SparseColMat::<usize, f64>::try_new_from_triplets(m, m, &entries).ok()?;
        let llt = grounded.sp_cholesky(Side::Lower).ok()?;
        Some(Self { llt, n, scale: 1.0 })
    }

    /// `x <- P L^+ P x` (unscaled), in place.
    fn apply_to(&self, x: &mut Col<f64>) {
        let n = self.n;
        let mean = x.iter().sum::<f64>() / n as f64;
        let mut b = Col::<f64>::from_fn(n - 1, |i| x[i] - mean);
        self.llt.solve_in_place(b.as_mat_mut());
        let mean = b.iter().sum::<f64>() / n as f64;
        for i in 0..n - 1 {
            x[i] = b[i] - mean;
        }
        x[n - 1] = -mean;
    }
}

impl LinOp<f64> for Inverse {
    fn apply_scratch(&self, _rhs_ncols: usize, _par: Par) -> StackReq {
        StackReq::EMPTY
    }

    fn nrows(&self) -> usize {
        self.n
    }

    fn ncols(&self) -> usize {
        self.n
    }

    fn apply(&self, out: MatMut<'_, f64>, rhs: MatRef<'_, f64>, _par: Par, _: &mut MemStack) {
        let mut out = out;
        for k in 0..rhs.ncols() {
            let mut x = Col::<f64>::from_fn(self.n, |i| rhs[(i, k)]);
            self.apply_to(&mut x);
            for i in 0..self.n {
                out[(i, k)] = self.scale * x[i];
            }
        }
    }

    fn conj_apply(&self, out: MatMut<'_, f64>, rhs: MatRef<'_, f64>, par: Par, s: &mut MemStack) {
        self.apply(out, rhs, par, s)
    }
}

/// The largest eigenvalue of `op` and its vector, by faer's Krylov-Schur from `v0`, to the
/// Ritz residual `tol`.
fn largest(op: &dyn LinOp<f64>, v0: &Col<f64>, tol: f64) -> (f64, Mat<f64>) {
    let params = PartialEigenParams {
        max_restarts: 10_000,
        ..Default::default()
    };
    let mut vecs = Mat::<f64>::zeros(op.nrows(), 1);
    let mut vals = [0.0f64];
    let need = partial_self_adjoint_eigen_scratch(op, 1, Par::Seq, params);
    let mut buf = MemBuffer::new(need);
    partial_self_adjoint_eigen(
        vecs.as_mut(),
        &mut vals,
        op,
        v0.as_ref(),
        tol,
        Par::Seq,
        MemStack::new(&mut buf),
        params,
    );
    (vals[0], vecs)
}

/// The Fiedler value and vector of the graph of `op` by `L^+` from `v0` (see the module);
/// `None` if the grounded Laplacian does not factorise.
fn by_inverse(op: &Shifted, v0: &Col<f64>) -> Option<(f64, Mat<f64>)> {
    let mut inverse = Inverse::new(op)?;
    // power steps estimate mu from below: the scaled top eigenvalue is then at least 1, so
    // the absolute residual RESIDUAL is relative to the value
    let mut x = v0.clone();
    let mut norm = 1.0;
    for _ in 0..POWER_STEPS {
        let len = x.norm_l2();
        x.iter_mut().for_each(|v| *v /= len);
        inverse.apply_to(&mut x);
        norm = x.norm_l2();
    }
    inverse.scale = 1.0 / norm;
    let (theta, vecs) = largest(&inverse, v0, RESIDUAL);
    Some((1.0 / (theta * norm), vecs))
}

/// The Fiedler value and vector of the graph of `op` as `c - ` the largest eigenvalue of
/// `c P - L`, from `v0`, to the absolute residual `RESIDUAL x c`: the fallback, slow when
/// `lambda_2` is small against `c`.
fn by_shift(op: &Shifted, v0: &Col<f64>) -> (f64, Mat<f64>) {
    let (top, vecs) = largest(op, v0, RESIDUAL * op.c);
    (op.c - top, vecs)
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
        true => dense(n, edges),
        false if connected => fiedler_iterative(n, edges),
        false => 0.0,
    })
}

/// The Fiedler value from every eigenvalue of `L_n` (O(N^3)).
fn dense(n: usize, edges: &[Edge]) -> f64 {
    tether_common::graph::fiedler_value(&tether_common::graph::laplacian(n, edges))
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
    let value = SOLVER.with_borrow_mut(|s| s.solve(n, edges));
    // faer returns with the vector registers' upper halves in use, which slows this thread's
    // SSE code, and every thread spawned from it, by 1.7x on AMD Zen 5 (see the module)
    tether_common::vector_state::clear_upper();
    value
}

/// The start vector of a flock of `n` without a last one: a fixed vector with no symmetry, the
/// sines of the golden-ratio sequence.
fn start(n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| ((i as f64 + 1.0) * 0.618_033_988_749_895).sin())
        .collect()
}

impl Solver {
    fn solve(&mut self, n: usize, edges: &[Edge]) -> f64 {
        // faer's solver needs more vertices than its subspace (64); so few are cheap densely
        if n <= SMALL {
            return dense(n, edges);
        }
        self.op.fill(n, edges);
        if self.last.len() != n {
            self.last = start(n);
        }
        let v0 = Col::<f64>::from_fn(n, |i| self.last[i]);
        let (value, vecs) = by_inverse(&self.op, &v0).unwrap_or_else(|| {
            tracing::warn!(
                n,
                "the grounded Laplacian did not factorise: Fiedler value by the shift"
            );
            by_shift(&self.op, &v0)
        });
        for i in 0..n {
            self.last[i] = vecs[(i, 0)];
        }
        value.max(0.0)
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
    fn the_iterative_fiedler_value_and_its_fallback_are_the_dense_one_up_to_256_agents() {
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
            let mut op = Shifted::default();
            op.fill(n, &edges);
            let s0 = start(n);
            let v0 = Col::from_fn(n, |i| s0[i]);
            // the inverse to about RESIDUAL relatively, the shift to RESIDUAL x 2 d_max
            assert!(
                by_inverse(&op, &v0).is_some(),
                "a connected graph factorises"
            );
            let it = fiedler_iterative(n, &edges);
            let shift = by_shift(&op, &v0).0;
            let bound = RESIDUAL * op.c;
            assert!(
                (it - dense).abs() <= (10.0 * RESIDUAL * dense + 1e-13).min(bound),
                "trial {trial} n={n}: {it} vs {dense}"
            );
            assert!(
                (shift - dense).abs() <= bound,
                "trial {trial} n={n}: {shift} vs {dense}"
            );
            checked += 1;
        }
        assert!(checked >= 10, "{checked} connected graphs");
    }

    #[test]
    fn a_line_of_ten_thousand_has_its_tiny_value_to_nine_digits() {
        // lambda_2 = 4 sin^2(pi / 2n) ~ 1e-7 (as 2 - 2 cos(pi / n) it would lose 7 digits):
        // less than three decades above the shift's absolute bound of 4e-10, but to nine
        // digits by the inverse
        let n = 10_000;
        let edges: Vec<Edge> = (0..n - 1).map(|i| (i, i + 1)).collect();
        let expect = 4.0 * (std::f64::consts::PI / (2 * n) as f64).sin().powi(2);
        let got = fiedler_iterative(n, &edges);
        assert!(((got - expect) / expect).abs() < 1e-9, "{got} vs {expect}");
    }

    #[test]
    fn the_iterative_value_leaves_the_vector_registers_upper_halves_unused() {
        let edges: Vec<Edge> = (0..999).map(|i| (i, i + 1)).collect();
        assert!(fiedler_iterative(1000, &edges) > 0.0);
        match tether_common::vector_state::upper_in_use() {
            Some(in_use) => assert!(!in_use, "faer's upper halves left in use"),
            None => eprintln!("skipped: this CPU does not report XINUSE (xgetbv with ecx = 1)"),
        }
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
