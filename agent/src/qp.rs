//! The convex subproblem of one SCP iterate, `minimise 1/2 z^T P z + q^T z` subject to linear
//! rows `a . z <= b` and three-dimensional second-order cones, and the Clarabel solver that
//! solves it. A few solvers are kept, one per recent sparsity pattern (and cones), and a
//! subproblem of a kept pattern updates its solver's data in place instead of a new setup.
//!
//! The variables start with the inputs `u_0, .., u_{H-1}` (`u_s` in columns `2s`, `2s + 1`);
//! [`Columns`] hands out the ones after them, and [`position`], [`dot`], [`ball`] and
//! [`Qp::add_position_quadratic`] write a stage's position `y_t = sum_{s <= t} u_s` (3.28) in
//! terms of them.

mod csc;

use crate::SolverSettings;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DataUpdateError, DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverError,
    SolverStatus, SupportedConeT,
};
use nalgebra::{DMatrix, Matrix2};
use tether_common::Vec2;
use thiserror::Error;

/// A sparse row `sum_k a_k z_k` with its right-hand side.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Row {
    /// `(column, coefficient)` pairs; explicit zeros are kept so the pattern is stable.
    pub entries: Vec<(usize, f64)>,
    /// The right-hand side.
    pub b: f64,
}

/// A convex QP with linear and second-order-cone constraints over `n` variables.
#[derive(Debug, Clone)]
pub struct Qp {
    /// Number of variables.
    pub n: usize,
    /// The leading variables whose block of `P` may be dense (the inputs); beyond them `P`
    /// is diagonal, as every epigraph slack's curvature is (`n` for a dense `P`).
    pub dense: usize,
    /// The quadratic cost `P` (symmetric, positive semidefinite), dense: these are tiny.
    pub p: DMatrix<f64>,
    /// The linear cost `q`, one coefficient per variable.
    pub q: Vec<f64>,
    /// `a . z <= b`.
    pub rows: Vec<Row>,
    /// `b0 - a0 . z >= ||(b1 - a1 . z, b2 - a2 . z)||`.
    pub cones: Vec<[Row; 3]>,
    /// `a . z = b`: a motion model's linearisation (none under the point mass).
    pub eqs: Vec<Row>,
    /// While set ([`Qp::prune_from_now`] to [`Qp::end_pruning`]), a row added that holds
    /// everywhere in this box is left out at once.
    pruning: Option<Vec<(f64, f64)>>,
}

impl Qp {
    /// An empty problem over `n` variables.
    pub fn new(n: usize) -> Self {
        Self::with_dense(n, n)
    }

    /// An empty problem over `n` variables whose `P` is diagonal beyond the first `dense`.
    pub fn with_dense(n: usize, dense: usize) -> Self {
        Self {
            n,
            dense: dense.min(n),
            p: DMatrix::zeros(n, n),
            q: vec![0.0; n],
            rows: Vec::new(),
            cones: Vec::new(),
            eqs: Vec::new(),
            pruning: None,
        }
    }

    /// Adds the row `a . z <= b` (unless [`Qp::prune_from_now`] leaves it out).
    pub fn le(&mut self, entries: Vec<(usize, f64)>, b: f64) {
        if !self.implied(entries.iter().copied(), b) {
            self.rows.push(Row { entries, b });
        }
    }

    /// [`Qp::le`] from the entries' iterator, which is only collected for a row kept.
    pub fn le_from(&mut self, entries: impl Iterator<Item = (usize, f64)> + Clone, b: f64) {
        if !self.implied(entries.clone(), b) {
            self.rows.push(Row {
                entries: entries.collect(),
                b,
            });
        }
    }

    /// Whether the row is left out by the box of [`Qp::prune_from_now`], if one is set.
    fn implied(&self, entries: impl Iterator<Item = (usize, f64)>, b: f64) -> bool {
        self.pruning.as_deref().is_some_and(|boxes| {
            let (_, hi, inputs) = range(entries, boxes);
            inputs && hi <= b
        })
    }

    /// Adds `curvature/2 s^2` to the cost and the row `s >= 0` for the epigraph slack in
    /// column `col`.
    pub fn epigraph(&mut self, col: usize, curvature: f64) {
        self.p[(col, col)] += curvature;
        self.le(vec![(col, -1.0)], 0.0);
    }

    /// Adds `1/2 y_t^T H y_t + g . y_t` in terms of the inputs (`y_t = sum_{s <= t} u_s`).
    pub fn add_position_quadratic(&mut self, t: usize, hess: Matrix2<f64>, g: Vec2) {
        for a in 0..=t {
            for i in 0..2 {
                self.q[2 * a + i] += g[i];
                for b in 0..=t {
                    for j in 0..2 {
                        self.p[(2 * a + i, 2 * b + j)] += hess[(i, j)];
                    }
                }
            }
        }
    }
}

impl Qp {
    /// Pruning, first of two steps: leaves out the rows that hold everywhere in the box
    /// `boxes[c] = (lo, hi)` of the input columns `c < boxes.len()`, every other column being
    /// nonnegative (the epigraph slacks and violation variables): exact, the box and `z >= 0`
    /// imply them. A row without an input column (such as `s >= 0`) is kept. From now until
    /// [`Qp::end_pruning`] each row added is judged the same way before its entries are
    /// collected: the same rows kept, in the same order, as pruning them all at the end.
    pub fn prune_from_now(&mut self, boxes: &[(f64, f64)]) {
        self.rows.retain(|r| {
            let (_, hi, inputs) = range(r.entries.iter().copied(), boxes);
            !inputs || hi > r.b
        });
        self.pruning = Some(boxes.to_vec());
    }

    /// Pruning, second step: leaves out the cones that hold everywhere in the box of
    /// [`Qp::prune_from_now`]; rows added from now on are kept whatever they are. Nothing
    /// without a box.
    pub fn end_pruning(&mut self) {
        let Some(boxes) = self.pruning.take() else {
            return;
        };
        let range = |r: &Row| range(r.entries.iter().copied(), &boxes);
        self.cones.retain(|[head, r1, r2]| {
            // largest |b - a . z| of an axis row, smallest b - a . z of the head
            let reach = |r: &Row| {
                let (lo, hi, _) = range(r);
                (r.b - lo).abs().max((r.b - hi).abs())
            };
            let norm = reach(r1).hypot(reach(r2));
            let head_min = head.b - range(head).1;
            // kept unless surely implied (a NaN keeps it)
            !matches!(
                norm.partial_cmp(&head_min),
                Some(std::cmp::Ordering::Less | std::cmp::Ordering::Equal)
            )
        });
    }
}

/// The range of `a . z` over the box `boxes` of the input columns and `z >= 0` beyond them,
/// and whether the row has an input column.
fn range(entries: impl Iterator<Item = (usize, f64)>, boxes: &[(f64, f64)]) -> (f64, f64, bool) {
    let (mut lo, mut hi, mut inputs) = (0.0, 0.0, false);
    for (c, a) in entries {
        if let Some(&(l, h)) = boxes.get(c) {
            inputs = true;
            lo += (a * l).min(a * h);
            hi += (a * l).max(a * h);
        } else if a < 0.0 {
            lo = f64::NEG_INFINITY;
        } else if a > 0.0 {
            hi = f64::INFINITY;
        }
    }
    (lo, hi, inputs)
}

/// Hands out the columns after the inputs, in order, while a subproblem's layout is planned.
#[derive(Debug, Clone)]
pub struct Columns {
    n: usize,
}

impl Columns {
    /// The columns of a subproblem over `horizon` inputs: the next one is `2 * horizon`.
    pub fn after_inputs(horizon: usize) -> Self {
        Self { n: 2 * horizon }
    }

    /// Reserves the next column and returns it.
    pub fn take(&mut self) -> usize {
        self.n += 1;
        self.n - 1
    }

    /// The number of columns so far, inputs included: the subproblem's `n`.
    pub fn count(&self) -> usize {
        self.n
    }
}

/// The columns of `u_s` for `s <= t`, paired with the coefficient `c` on axis `axis`: the
/// entries of `c * y_t[axis]`.
pub fn position(t: usize, axis: usize, c: f64) -> impl Iterator<Item = (usize, f64)> + Clone {
    (0..=t).map(move |s| (2 * s + axis, c))
}

/// The entries of `a . y_t` ([`Qp::le_from`] collects them only for a row it keeps).
pub fn dot(t: usize, a: Vec2) -> impl Iterator<Item = (usize, f64)> + Clone {
    position(t, 0, a.x).chain(position(t, 1, a.y))
}

/// `||y_t - centre|| <= radius (+ extra)` as the rows of one cone:
/// `s = [radius + extra; y_t - centre]`.
pub fn ball(t: usize, centre: Vec2, radius: f64, extra: Option<usize>) -> [Row; 3] {
    let head = Row {
        entries: extra.map(|c| (c, -1.0)).into_iter().collect(),
        b: radius,
    };
    let axis = |a: usize| Row {
        entries: position(t, a, -1.0).collect(),
        b: -centre[a],
    };
    [head, axis(0), axis(1)]
}

/// Why a subproblem could not be handed to Clarabel.
#[derive(Debug, Error)]
pub enum QpError {
    /// Clarabel refused the problem data or settings.
    #[error("clarabel setup failed: {0}")]
    Setup(#[from] SolverError),
    /// Clarabel refused a data update of the reused solver.
    #[error("clarabel data update failed: {0}")]
    Update(#[from] DataUpdateError),
}

/// What Clarabel returned.
#[derive(Debug, Clone, PartialEq)]
pub struct QpResult {
    /// The primal solution `z`, one value per variable.
    pub z: Vec<f64>,
    /// Interior-point iterations.
    pub iterations: u32,
    /// Whether Clarabel solved it (`Solved` or `AlmostSolved`).
    pub solved: bool,
}

struct Cached {
    solver: DefaultSolver<f64>,
    pattern: Pattern,
}

/// The sparsity of a subproblem: a kept solver serves another with the same one.
struct Pattern {
    p: (Vec<usize>, Vec<usize>),
    a: (usize, Vec<usize>, Vec<usize>),
    cones: (usize, usize, usize),
}

impl Pattern {
    /// Whether `p`, `a` and the cone counts of `qp` have this pattern (no allocation).
    fn matches(&self, p: &CscMatrix<f64>, a: &CscMatrix<f64>, qp: &Qp) -> bool {
        self.p.0 == p.colptr
            && self.p.1 == p.rowval
            && self.a.0 == a.m
            && self.a.1 == a.colptr
            && self.a.2 == a.rowval
            && self.cones == (qp.rows.len(), qp.cones.len(), qp.eqs.len())
    }
}

/// How many solvers (one per sparsity pattern, the most recently used first) a
/// [`QpSolver`] keeps. The trust region and the re-linearised limits make an SCP step's
/// subproblems take turns among a few patterns; each kept one spares a setup (AMD ordering,
/// symbolic factorisation, allocation) when its pattern comes back.
pub const KEPT_SOLVERS: usize = 4;

/// Clarabel solvers kept across subproblems, one per recent sparsity pattern.
pub struct QpSolver {
    settings: DefaultSettings<f64>,
    reuse: bool,
    /// At most [`KEPT_SOLVERS`], most recently used first.
    cached: Vec<Cached>,
    /// Subproblems that needed a new solver (setup and symbolic factorisation).
    pub setups: u64,
    /// Subproblems solved by updating a kept solver.
    pub updates: u64,
}

impl QpSolver {
    /// A solver with Clarabel's settings taken from `settings` ([`clarabel_settings`]).
    pub fn new(settings: &SolverSettings) -> Self {
        Self {
            settings: clarabel_settings(settings),
            reuse: settings.reuse_solver,
            cached: Vec::new(),
            setups: 0,
            updates: 0,
        }
    }

    /// Solves `qp`, updating the kept solver of its pattern if there is one. A reused
    /// solver and a new one do the same arithmetic: the data are overwritten whole and
    /// Clarabel computes its own starting point (no warm start).
    pub fn solve(&mut self, qp: &Qp) -> Result<QpResult, QpError> {
        let (p, a, b, cones) = assemble(qp);
        let hit = self
            .reuse
            .then(|| {
                self.cached
                    .iter()
                    .position(|c| c.pattern.matches(&p, &a, qp))
            })
            .flatten();
        let cached = match hit {
            Some(i) => {
                self.cached[..=i].rotate_right(1);
                let cached = &mut self.cached[0];
                cached.solver.update_P(&p.nzval)?;
                cached.solver.update_q(&qp.q)?;
                cached.solver.update_A(&a.nzval)?;
                cached.solver.update_b(&b)?;
                self.updates += 1;
                cached
            }
            None => {
                self.cached.truncate(KEPT_SOLVERS - 1);
                let solver = DefaultSolver::new(&p, &qp.q, &a, &b, &cones, self.settings.clone())?;
                let pattern = Pattern {
                    p: (p.colptr, p.rowval),
                    a: (a.m, a.colptr, a.rowval),
                    cones: (qp.rows.len(), qp.cones.len(), qp.eqs.len()),
                };
                self.cached.insert(0, Cached { solver, pattern });
                self.setups += 1;
                &mut self.cached[0]
            }
        };
        let solver = &mut cached.solver;
        solver.solve();
        let s = &solver.solution;
        let solved = matches!(s.status, SolverStatus::Solved | SolverStatus::AlmostSolved)
            && s.x.iter().all(|v| v.is_finite());
        Ok(QpResult {
            z: s.x.clone(),
            iterations: s.iterations,
            solved,
        })
    }
}

/// Clarabel's settings of the follower's subproblems, taken from `settings`: verbose off,
/// presolve off (so that data updates are allowed), the iteration limit, one tolerance for
/// the gaps and feasibility, iterative refinement and equilibration as `settings` say. The
/// bench's solver floor uses the same ones.
pub fn clarabel_settings(settings: &SolverSettings) -> DefaultSettings<f64> {
    let tol = settings.clarabel_tolerance;
    DefaultSettingsBuilder::default()
        .verbose(false)
        .presolve_enable(false)
        .max_iter(settings.clarabel_max_iterations)
        .tol_gap_abs(tol)
        .tol_gap_rel(tol)
        .tol_feas(tol)
        .iterative_refinement_enable(settings.iterative_refinement)
        .equilibrate_enable(settings.equilibrate)
        .build()
        .expect("every Clarabel setting used here has a valid value")
}

/// Clarabel's form: `P` upper triangle (every entry of its dense block and diagonal
/// explicit, so the pattern depends on the shape alone), `A z + s = b`, `s` in the
/// nonnegative cone for the rows, then one SOC(3) per cone, then the zero cone of the
/// equalities (when there are any).
fn assemble(
    qp: &Qp,
) -> (
    CscMatrix<f64>,
    CscMatrix<f64>,
    Vec<f64>,
    Vec<SupportedConeT<f64>>,
) {
    let n = qp.n;
    debug_assert!(
        (0..n).all(|j| (0..j).all(|i| j < qp.dense || qp.p[(i, j)] == 0.0)),
        "P has an entry outside its dense block and diagonal"
    );
    let dense = qp.dense.min(n);
    let entries = dense * (dense + 1) / 2 + (n - dense);
    // already by column, then by row
    let (mut colptr, mut rowval, mut nzval) = (
        Vec::with_capacity(n + 1),
        Vec::with_capacity(entries),
        Vec::with_capacity(entries),
    );
    for j in 0..n {
        colptr.push(rowval.len());
        let top = if j < qp.dense { 0 } else { j };
        for i in top..=j {
            rowval.push(i);
            nzval.push(0.5 * (qp.p[(i, j)] + qp.p[(j, i)]));
        }
    }
    colptr.push(rowval.len());
    let p = CscMatrix::new(n, n, colptr, rowval, nzval);
    let m = qp.rows.len() + 3 * qp.cones.len() + qp.eqs.len();
    let all = || {
        let rows = qp.rows.iter().chain(qp.cones.iter().flatten());
        rows.chain(&qp.eqs)
    };
    let a = csc::from_rows(m, n, all().map(|r| r.entries.as_slice()));
    let b: Vec<f64> = all().map(|r| r.b).collect();
    let mut cones = Vec::new();
    if !qp.rows.is_empty() {
        cones.push(SupportedConeT::NonnegativeConeT(qp.rows.len()));
    }
    cones.extend(qp.cones.iter().map(|_| SupportedConeT::SecondOrderConeT(3)));
    if !qp.eqs.is_empty() {
        cones.push(SupportedConeT::ZeroConeT(qp.eqs.len()));
    }
    (p, a, b, cones)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_a_small_socp_and_reuses_the_solver() {
        // minimise (z0 - 2)^2 + (z1 - 2)^2 subject to ||z|| <= 1 and z0 <= 0.5. Along the
        // circle the cost is flat to first order, so the primal error is about the square
        // root of Clarabel's tolerance.
        let mut qp = Qp::new(2);
        qp.p[(0, 0)] = 2.0;
        qp.p[(1, 1)] = 2.0;
        qp.q = vec![-4.0, -4.0];
        qp.le(vec![(0, 1.0)], 0.5);
        qp.cones.push([
            Row {
                entries: vec![],
                b: 1.0,
            },
            Row {
                entries: vec![(0, -1.0)],
                b: 0.0,
            },
            Row {
                entries: vec![(1, -1.0)],
                b: 0.0,
            },
        ]);
        let mut s = QpSolver::new(&SolverSettings::default());
        let r = s.solve(&qp).unwrap();
        assert!(r.solved);
        assert!(
            (r.z[0] - 0.5).abs() < 1e-5 && (r.z[1] - 0.75f64.sqrt()).abs() < 1e-5,
            "{:?}",
            r.z
        );
        qp.rows[0].b = 2.0; // now only the ball binds
        let r = s.solve(&qp).unwrap();
        let h = 0.5f64.sqrt();
        assert!(
            (r.z[0] - h).abs() < 1e-3
                && (r.z[1] - h).abs() < 1e-3
                && r.z[0].hypot(r.z[1]) <= 1.0 + 1e-6,
            "{:?}",
            r.z
        );
        assert_eq!((s.setups, s.updates), (1, 1));
        qp.le(vec![(1, 1.0)], 5.0); // a new row: a new pattern
        s.solve(&qp).unwrap();
        assert_eq!((s.setups, s.updates), (2, 1));
        qp.rows.pop(); // the first pattern again: its kept solver serves it
        let again = s.solve(&qp).unwrap();
        assert_eq!((s.setups, s.updates), (2, 2));
        let fresh = QpSolver::new(&SolverSettings::default())
            .solve(&qp)
            .unwrap();
        assert_eq!(
            again, fresh,
            "a kept solver solves as a new one does, bit for bit"
        );
    }

    #[test]
    fn pruning_drops_exactly_what_the_box_implies() {
        // inputs z0, z1 in [-0.1, 0.1] x [0, 0.2], slack z2 >= 0
        let boxes = [(-0.1, 0.1), (0.0, 0.2)];
        let mut qp = Qp::new(3);
        qp.le(vec![(2, -1.0)], 0.0); // s >= 0: no input, kept
        qp.le(vec![(0, 1.0), (1, 1.0)], 0.31); // max 0.3: implied
        qp.le(vec![(0, 1.0), (1, 1.0)], 0.29); // binds at a corner: kept
        qp.le(vec![(0, -1.0), (2, -1.0)], 0.1); // max 0.1 with s = 0: implied
        qp.le(vec![(0, -1.0), (2, 1.0)], 0.5); // +s unbounded: kept
        let disc = |r: f64| ball(0, Vec2::zeros(), r, Some(2));
        qp.cones.push(disc(0.3)); // farthest corner at 0.224: implied
        qp.cones.push(disc(0.2)); // the corner (0.1, 0.2) lies outside: kept
        qp.prune_from_now(&boxes);
        qp.end_pruning();
        let bs: Vec<f64> = qp.rows.iter().map(|r| r.b).collect();
        assert_eq!(bs, vec![0.0, 0.29, 0.5]);
        assert_eq!(qp.cones.len(), 1);
        assert_eq!(qp.cones[0][0].b, 0.2);
    }

    /// Rows left out as they are added ([`Qp::prune_from_now`]) are the rows pruning leaves
    /// out at the end: the same rows kept, in the same order, on random rows.
    #[test]
    fn pruning_as_rows_come_keeps_what_pruning_at_the_end_keeps() {
        let mut rng = tether_tests::Rng::seeded(0x5eed_9e0e);
        let boxes = [(-0.1, 0.2), (-0.25, 0.05), (0.0, 0.1), (-0.2, -0.1)];
        let rows: Vec<Row> = (0..2_000)
            .map(|_| Row {
                entries: (0..1 + rng.below(4))
                    .map(|_| (rng.below(6), rng.uniform(-1.0, 1.0)))
                    .collect(),
                b: rng.uniform(-0.3, 0.3),
            })
            .collect();
        let (mut late, mut early) = (Qp::new(6), Qp::new(6));
        early.prune_from_now(&boxes);
        for (k, r) in rows.iter().enumerate() {
            late.le(r.entries.clone(), r.b);
            if k % 2 == 0 {
                early.le(r.entries.clone(), r.b);
            } else {
                early.le_from(r.entries.iter().copied(), r.b);
            }
        }
        // (some were left out as they came, before any prune)
        assert!(early.rows.len() < late.rows.len(), "{}", early.rows.len());
        late.prune_from_now(&boxes);
        late.end_pruning();
        early.end_pruning();
        assert_eq!(early.rows, late.rows);
        let kept = late.rows.len();
        assert!(
            kept > 200 && kept < 1_800,
            "{kept} of 2000 kept: both sides drawn"
        );
        // and after it, rows are no longer left out
        early.le(vec![(0, 1.0)], 1.0);
        assert_eq!(early.rows.len(), kept + 1);
    }
}
