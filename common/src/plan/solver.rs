//! The numerical settings of the follower's MPC: nothing here is a thesis symbol (those are in
//! [`crate::Params`]); these choose how the MPC step is solved.

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// How the MPC step (3.27)-(3.28) is solved: sequential convex programming with a trust
/// region, each convex subproblem solved by Clarabel. Every field has a default; in a file,
/// unknown keys are rejected and missing ones take their default.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SolverSettings {
    /// Largest input per step and axis, `|u_x|, |u_y| <= max_step` (m). A bound on the
    /// follower's speed that the thesis does not have: it is set well above every leader
    /// speed of the thesis (0.025-0.1 m per step) so that it never binds in practice, and it
    /// is the *reach* of one step: constraints and terms that cannot matter within it are
    /// left out of the problem (exactly, not approximately). Default 0.25.
    pub max_step: f64,
    /// Half-width of the initial trust-region box on the input (m). Small, because the step
    /// starts from the last plan, usually close, and a small box leaves more rows out of the
    /// subproblem (`prune_to_trust_region`); it doubles on an accepted step that used
    /// `trust_growth_share` of it. Default 0.025.
    pub trust_radius: f64,
    /// The trust region doubles on an accepted step that moved the input by at least this
    /// share of its radius, and does not grow after a shorter one (it fits it, `trust_fit`):
    /// a step well inside the box was not held back by it, and a larger box only brings back
    /// rows the pruning left out, a new sparsity pattern (a Clarabel setup) and, near the
    /// optimum, a zigzag of rejected steps. 0 doubles it on every accepted step (before
    /// issue 34). From 0 to 1. The point mass only: under a body (double integrator,
    /// unicycle) the trust region doubles on every accepted step, as before, because there
    /// the rule lost up to 1.5e-4 of J on a fig3-14 dump and fig3-14's outcome flipped.
    /// Default 0.5.
    pub trust_growth_share: f64,
    /// After an accepted step shorter than `trust_growth_share` of the box, the box shrinks to
    /// this many times that step (never below `trust_radius`): near the optimum the steps get
    /// short, and a box fitted to them leaves the rows of a large one out of the next
    /// subproblems (the same solution, as the box does not bind; about ten Clarabel
    /// iterations each). 0 keeps the box as it is (before). The point mass only, as
    /// `trust_growth_share`. Default 2.
    pub trust_fit: f64,
    /// The trust region stops shrinking here: the SCP ends (m). Default 1e-7.
    pub min_trust_radius: f64,
    /// Largest number of SCP iterations (convex subproblems) per solve; reaching it gives
    /// status `IterationLimit` with the best safe iterate. Default 20.
    pub max_iterations: u32,
    /// The SCP has converged when a subproblem moves the input by less than this, in the
    /// largest component (m). Default 1e-6.
    pub step_tolerance: f64,
    /// The SCP has converged when an accepted step lowers the true cost by less than this
    /// fraction of it. Default 1e-6.
    pub decrease_tolerance: f64,
    /// The SCP has also converged when an accepted step lowers the merit by less than this,
    /// whatever the merit, or a safe step is rejected for raising it by less than this: near
    /// `J = 0` a fraction of it asks for decreases no trust region reaches, and at a kink of
    /// a hinge the model promises decreases that `J` does not give at this scale; either way
    /// the SCP would zigzag to its iteration limit. Below 1e-8 in all (the oracle's
    /// `resolve` bound). 0 turns it off. The point mass only, as `trust_growth_share`.
    /// Default 1e-9 (1e-10 before the extrapolation; the tail's last rejected subproblems
    /// raised the merit by 1e-10 to 2e-9 at moves of 1e-5 m).
    pub decrease_floor: f64,
    /// The SCP has also converged when the decrease still to come, forecast from the last
    /// two accepted steps as a geometric series, is below this: after an accepted step that
    /// the box did not hold back (shorter than `trust_growth_share` of it), lowering the
    /// merit by `d` after `d'`, with `q = d / d' < 1`, the rest is `d q / (1 - q)`. Near the
    /// optimum the SCP converges linearly, and its last two or three subproblems, each about
    /// ten Clarabel iterations, lower `J` by less than this or are rejected. Below 1e-8 in
    /// all (the oracle's `resolve` bound). 0 turns it off (before). The point mass only, as
    /// `trust_growth_share`. Default 1e-9.
    pub forecast_floor: f64,
    /// After an accepted step that goes on in the direction of the one before (cosine at
    /// least 0.99 over the whole plan) and is shorter by a ratio `r` of at most this, the SCP
    /// also tries, for the cost of one merit, the end of the geometric series the two begin,
    /// `r / (1 - r)` times the step further, and takes it when it is inside the input box,
    /// safe in the limits of the accepted iterate and of lower merit. Near an active `f2` or
    /// `f3` the SCP converges linearly along a line, and each subproblem it spares is about
    /// ten Clarabel iterations. 0 turns it off (before). From 0 to 1. The point mass only, as
    /// `trust_growth_share`. Default 0.8.
    pub extrapolation_ratio: f64,
    /// Every hard limit is tightened by this much in the solver (m), so that Clarabel's own
    /// tolerance never shows up as a violation on the ground truth. Default 1e-6.
    pub constraint_backoff: f64,
    /// Constraints and obstacle terms are kept when they come within the step's reach plus
    /// this margin (m). Default 0.01.
    pub relevance_margin: f64,
    /// Weight of the L1 penalty on constraint violation in the soft solve that runs when
    /// staying put is already unsafe (per metre of violation). Default 1e4.
    pub soft_penalty: f64,
    /// Clarabel's gap and feasibility tolerances (`tol_gap_abs`, `tol_gap_rel`, `tol_feas`).
    /// Default 1e-7.
    pub clarabel_tolerance: f64,
    /// Clarabel's interior-point iteration limit per subproblem. Default 50.
    pub clarabel_max_iterations: u32,
    /// Clarabel's iterative refinement of each KKT solve. Costs about 40 % of the time on
    /// these tiny problems for no accuracy that matters here. Default false.
    pub iterative_refinement: bool,
    /// Clarabel's Ruiz equilibration. Off by default: the data are already well scaled (unit
    /// normals, metres), and a reused solver would keep the scaling of its first problem.
    /// Default false.
    pub equilibrate: bool,
    /// Reuse Clarabel solvers (data updates, no new setup), one per recent sparsity pattern,
    /// when a subproblem's pattern is one of theirs. Default true.
    pub reuse_solver: bool,
    /// Re-linearise the keep-out half-planes at each SCP iterate instead of fixing them at
    /// the current configuration: the obstacle limits, and in sequential mode the collision
    /// and line-of-sight limits (`Limits::at` in the agent crate). Default true.
    pub relinearise: bool,
    /// Leave out of each convex subproblem the rows and cones that cannot bind inside its
    /// trust-region box (exact: the box implies them). Default true.
    pub prune_to_trust_region: bool,
}

impl Default for SolverSettings {
    fn default() -> Self {
        Self {
            max_step: 0.25,
            trust_radius: 0.025,
            trust_growth_share: 0.5,
            trust_fit: 2.0,
            min_trust_radius: 1e-7,
            max_iterations: 20,
            step_tolerance: 1e-6,
            decrease_tolerance: 1e-6,
            decrease_floor: 1e-9,
            forecast_floor: 1e-9,
            extrapolation_ratio: 0.8,
            constraint_backoff: 1e-6,
            relevance_margin: 0.01,
            soft_penalty: 1e4,
            clarabel_tolerance: 1e-7,
            clarabel_max_iterations: 50,
            iterative_refinement: false,
            equilibrate: false,
            reuse_solver: true,
            relinearise: true,
            prune_to_trust_region: true,
        }
    }
}

/// Most SCP iterations, or Clarabel iterations, a solve may ask for: far above what a step
/// needs (the defaults are 20 and 50), low enough that a solve always ends.
pub const MAX_SOLVER_ITERATIONS: u32 = 10_000;

/// A solver setting out of its range, named with its value, in the style of
/// [`crate::ParamsError`].
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SettingsError {
    /// A length, tolerance or weight that must be a positive finite number.
    #[error("solver.{field} = {value} must be a positive finite number")]
    NotPositive {
        /// The setting.
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// A margin that must be finite and not negative.
    #[error("solver.{field} = {value} must be a finite number, 0 or more")]
    Negative {
        /// The setting.
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// An iteration limit out of range.
    #[error("solver.{field} = {value} must be from 1 to {MAX_SOLVER_ITERATIONS}")]
    Iterations {
        /// The setting.
        field: &'static str,
        /// Its value.
        value: u32,
    },
    /// The trust region's floor above its start.
    #[error("solver.min_trust_radius = {min} must be below solver.trust_radius = {start}")]
    TrustRadii {
        /// `min_trust_radius`.
        min: f64,
        /// `trust_radius`.
        start: f64,
    },
    /// A share that must be from 0 to 1.
    #[error("solver.{field} = {value} must be from 0 to 1")]
    Share {
        /// The setting.
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// Clarabel's tolerance at 1 or more accepts anything.
    #[error("solver.clarabel_tolerance = {0} must be below 1")]
    Tolerance(f64),
}

impl SolverSettings {
    /// Checks every setting's range; the first one out of it is returned.
    pub fn validate(&self) -> Result<(), SettingsError> {
        let positive = [
            ("max_step", self.max_step),
            ("trust_radius", self.trust_radius),
            ("min_trust_radius", self.min_trust_radius),
            ("step_tolerance", self.step_tolerance),
            ("decrease_tolerance", self.decrease_tolerance),
            ("soft_penalty", self.soft_penalty),
            ("clarabel_tolerance", self.clarabel_tolerance),
        ];
        for (field, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(SettingsError::NotPositive { field, value });
            }
        }
        for (field, value) in [
            ("decrease_floor", self.decrease_floor),
            ("forecast_floor", self.forecast_floor),
            ("trust_fit", self.trust_fit),
            ("constraint_backoff", self.constraint_backoff),
            ("relevance_margin", self.relevance_margin),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(SettingsError::Negative { field, value });
            }
        }
        for (field, value) in [
            ("max_iterations", self.max_iterations),
            ("clarabel_max_iterations", self.clarabel_max_iterations),
        ] {
            if !(1..=MAX_SOLVER_ITERATIONS).contains(&value) {
                return Err(SettingsError::Iterations { field, value });
            }
        }
        for (field, value) in [
            ("trust_growth_share", self.trust_growth_share),
            ("extrapolation_ratio", self.extrapolation_ratio),
        ] {
            if !(0.0..=1.0).contains(&value) {
                return Err(SettingsError::Share { field, value });
            }
        }
        if self.min_trust_radius >= self.trust_radius {
            return Err(SettingsError::TrustRadii {
                min: self.min_trust_radius,
                start: self.trust_radius,
            });
        }
        if self.clarabel_tolerance >= 1.0 {
            return Err(SettingsError::Tolerance(self.clarabel_tolerance));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_setting_out_of_range_is_named_with_its_value() {
        assert!(SolverSettings::default().validate().is_ok());
        let bad = |f: fn(&mut SolverSettings)| {
            let mut s = SolverSettings::default();
            f(&mut s);
            s.validate().unwrap_err()
        };
        assert_eq!(
            bad(|s| s.trust_radius = -1.0).to_string(),
            "solver.trust_radius = -1 must be a positive finite number"
        );
        assert_eq!(
            bad(|s| s.trust_growth_share = 1.5).to_string(),
            "solver.trust_growth_share = 1.5 must be from 0 to 1"
        );
        assert_eq!(
            bad(|s| s.extrapolation_ratio = -0.5).to_string(),
            "solver.extrapolation_ratio = -0.5 must be from 0 to 1"
        );
        assert_eq!(
            bad(|s| s.trust_fit = -2.0).to_string(),
            "solver.trust_fit = -2 must be a finite number, 0 or more"
        );
        assert_eq!(
            bad(|s| s.forecast_floor = f64::INFINITY).to_string(),
            "solver.forecast_floor = inf must be a finite number, 0 or more"
        );
        assert_eq!(
            bad(|s| s.decrease_floor = f64::NAN).to_string(),
            "solver.decrease_floor = NaN must be a finite number, 0 or more"
        );
        assert_eq!(
            bad(|s| s.max_iterations = 0),
            SettingsError::Iterations {
                field: "max_iterations",
                value: 0
            }
        );
        assert!(matches!(
            bad(|s| s.max_step = f64::NAN),
            SettingsError::NotPositive {
                field: "max_step",
                ..
            }
        ));
        assert!(matches!(
            bad(|s| s.relevance_margin = -0.1),
            SettingsError::Negative { .. }
        ));
        assert!(matches!(
            bad(|s| s.clarabel_max_iterations = 1_000_000),
            SettingsError::Iterations { .. }
        ));
        assert!(matches!(
            bad(|s| s.min_trust_radius = 0.5),
            SettingsError::TrustRadii { .. }
        ));
        assert_eq!(
            bad(|s| s.clarabel_tolerance = 2.0),
            SettingsError::Tolerance(2.0)
        );
    }

    #[test]
    fn defaults_fill_missing_keys_and_unknown_keys_are_rejected() {
        let s: SolverSettings = serde_json::from_str(r#"{"max_step": 0.3}"#).unwrap();
        assert_eq!(s.max_step, 0.3);
        assert_eq!(s.trust_radius, SolverSettings::default().trust_radius);
        assert!(serde_json::from_str::<SolverSettings>(r#"{"max_stepp": 0.3}"#).is_err());
        let back: SolverSettings =
            serde_json::from_str(&serde_json::to_string(&s).unwrap()).unwrap();
        assert_eq!(back, s);
    }
}
