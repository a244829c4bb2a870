//! The floor of the follower's solve time: a bare Clarabel solve of one fixed small SOCP,
//! setup included, with the follower's Clarabel settings. `tether-world bench --solver` times
//! it in the same run as the presets and gives each preset's p50 as a ratio to it.
//!
//! The problem has the size of a horizon-1 SCP subproblem of (3.27)-(3.28): the input
//! `u = (z0, z1)` and two epigraph slacks `s = z2`, `t = z3` (4 variables), 8 linear rows and
//! one 3-dimensional second-order cone:
//!
//! ```text
//! minimise   z0^2 + z1^2 + z2^2 + z3^2 - 2.2 z0 - 1.6 z1 + 0.6 z2 + z3
//! subject to |z0| <= 0.45, |z1| <= 0.45        the trust-region box (4 rows)
//!            z2 >= 0, z3 >= 0                  the slacks (2 rows)
//!            z2 >= z0 - 0.1, z3 >= z1 - 0.5    two hinges, as of f2/f3 (3.14) (2 rows)
//!            ||(z0, z1)|| <= 0.5               a ball, as the link cone of D_n (3.26)
//! ```
//!
//! Its optimum is `z* = (0.3, 0.4, 0.2, 0)` with cost -0.89: the KKT conditions hold there
//! with multiplier 1 on the ball, on the first hinge and on `z3 >= 0`, every other row slack,
//! and the cost is strictly convex, so the optimum is unique and strictly complementary.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSolver, IPSolver, SolverError, SolverStatus, SupportedConeT,
};
use serde::Serialize;
use std::time::Instant;
use tether_common::SolverSettings;
use thiserror::Error;

/// The known optimum of the floor's problem.
pub const OPTIMUM: [f64; 4] = [0.3, 0.4, 0.2, 0.0];

/// The floor's cost at [`OPTIMUM`] (`1/2 z^T P z + q^T z`).
pub const OPTIMAL_COST: f64 = -0.89;

/// Repeats of the floor's solve in `bench --solver`.
pub const REPEATS: usize = 2000;

/// What the floor measured.
#[derive(Debug, Clone, Serialize)]
pub struct SolverFloor {
    /// Solves timed.
    pub repeats: usize,
    /// Wall time of one solve, setup included, p50 (µs).
    pub p50_us: f64,
    /// 99th percentile (µs).
    pub p99_us: f64,
    /// Clarabel's interior-point iterations per solve (the same every time).
    pub iterations: u32,
}

/// Why the floor's problem could not be solved.
#[derive(Debug, Error)]
pub enum SolverFloorError {
    /// Clarabel refused the problem or the settings.
    #[error("solver floor: clarabel setup failed: {0}")]
    Setup(#[from] SolverError),
    /// Clarabel ended without a solution.
    #[error("solver floor: clarabel ended {status:?}")]
    Unsolved {
        /// How it ended.
        status: SolverStatus,
    },
}

/// The floor's problem in Clarabel's form: `P`, `q`, `A`, `b` and the cones
/// (`b - A z` in the nonnegative cone for the 8 rows, then in one SOC(3)).
struct Data {
    p: CscMatrix<f64>,
    q: [f64; 4],
    a: CscMatrix<f64>,
    b: [f64; 11],
    cones: [SupportedConeT<f64>; 2],
}

fn data() -> Data {
    // P = 2 I, upper triangle
    let p = CscMatrix::new_from_triplets(4, 4, vec![0, 1, 2, 3], vec![0, 1, 2, 3], vec![2.0; 4]);
    // (row, column, coefficient); rows 8-10 are the cone (0.5 - 0, 0 + z0, 0 + z1)
    let entries: [(usize, usize, f64); 12] = [
        (0, 0, 1.0),
        (1, 0, -1.0),
        (2, 1, 1.0),
        (3, 1, -1.0),
        (4, 2, -1.0),
        (5, 3, -1.0),
        (6, 0, 1.0),
        (6, 2, -1.0),
        (7, 1, 1.0),
        (7, 3, -1.0),
        (9, 0, -1.0),
        (10, 1, -1.0),
    ];
    let a = CscMatrix::new_from_triplets(
        11,
        4,
        entries.iter().map(|e| e.0).collect(),
        entries.iter().map(|e| e.1).collect(),
        entries.iter().map(|e| e.2).collect(),
    );
    Data {
        p,
        q: [-2.2, -1.6, 0.6, 1.0],
        a,
        b: [0.45, 0.45, 0.45, 0.45, 0.0, 0.0, 0.1, 0.5, 0.5, 0.0, 0.0],
        cones: [
            SupportedConeT::NonnegativeConeT(8),
            SupportedConeT::SecondOrderConeT(3),
        ],
    }
}

/// One solve of the floor's problem, setup included: the solution, its cost and Clarabel's
/// iterations, or why Clarabel refused or failed it.
pub fn solve(settings: DefaultSettings<f64>) -> Result<(Vec<f64>, f64, u32), SolverFloorError> {
    let d = data();
    solve_data(&d, settings)
}

fn solve_data(
    d: &Data,
    settings: DefaultSettings<f64>,
) -> Result<(Vec<f64>, f64, u32), SolverFloorError> {
    let mut solver = DefaultSolver::new(&d.p, &d.q, &d.a, &d.b, &d.cones, settings)?;
    solver.solve();
    let s = &solver.solution;
    if !matches!(s.status, SolverStatus::Solved | SolverStatus::AlmostSolved) {
        return Err(SolverFloorError::Unsolved { status: s.status });
    }
    Ok((s.x.clone(), s.obj_val, s.iterations))
}

/// Times `repeats` (at least 1) solves of the floor's problem with the follower's Clarabel
/// settings ([`tether_agent::qp::clarabel_settings`]), each with its own setup.
pub fn measure(settings: &SolverSettings, repeats: usize) -> Result<SolverFloor, SolverFloorError> {
    let clarabel = tether_agent::qp::clarabel_settings(settings);
    let d = data();
    let mut h = crate::record::latency::histogram();
    let mut iterations = 0;
    for _ in 0..repeats.max(1) {
        let settings = clarabel.clone();
        let started = Instant::now();
        let (_, _, it) = std::hint::black_box(solve_data(&d, settings)?);
        h.saturating_record((started.elapsed().as_nanos() as u64).max(1));
        iterations = it;
    }
    Ok(SolverFloor {
        repeats: repeats.max(1),
        p50_us: h.value_at_quantile(0.5) as f64 / 1e3,
        p99_us: h.value_at_quantile(0.99) as f64 / 1e3,
        iterations,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The floor's solution with Clarabel's tolerances at `tol`.
    fn solved_at(tol: f64) -> (Vec<f64>, f64, u32) {
        let settings = SolverSettings {
            clarabel_tolerance: tol,
            ..SolverSettings::default()
        };
        solve(tether_agent::qp::clarabel_settings(&settings)).unwrap()
    }

    #[test]
    fn the_floor_finds_its_known_optimum() {
        // tight tolerances: the point itself to 1e-6
        let (z, cost, _) = solved_at(1e-10);
        for (got, want) in z.iter().zip(OPTIMUM) {
            assert!((got - want).abs() < 1e-6, "{z:?} against {OPTIMUM:?}");
        }
        assert!((cost - OPTIMAL_COST).abs() < 1e-8, "cost {cost}");
        // the follower's tolerances, as the bench times it: the cost to 1e-6, the point to
        // about the square root of the tolerance
        let (z, cost, iterations) = solved_at(SolverSettings::default().clarabel_tolerance);
        assert!((cost - OPTIMAL_COST).abs() < 1e-6, "cost {cost}");
        for (got, want) in z.iter().zip(OPTIMUM) {
            assert!((got - want).abs() < 1e-4, "{z:?} against {OPTIMUM:?}");
        }
        assert!(iterations > 0);
        // the solution binds the ball of radius 0.5
        let (z, _, _) = solved_at(1e-10);
        assert!((z[0].hypot(z[1]) - 0.5).abs() < 1e-6, "{z:?}");
    }

    #[test]
    fn the_floor_is_timed_with_positive_finite_percentiles() {
        let f = measure(&SolverSettings::default(), 20).unwrap();
        assert_eq!(f.repeats, 20);
        assert!(f.p50_us.is_finite() && f.p50_us > 0.0, "{f:?}");
        assert!(f.p99_us >= f.p50_us, "{f:?}");
        assert!(f.iterations > 0, "{f:?}");
        assert_eq!(measure(&SolverSettings::default(), 0).unwrap().repeats, 1);
    }
}
