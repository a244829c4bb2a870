//! The SCP's trust region ([`TrustRegion`]): the box each subproblem is solved in, how it
//! grows, fits and shrinks, and when the SCP has converged; with the rules beyond a plain
//! trust region ([`TrustRules`], the point mass's).

use crate::SolverSettings;

/// The SCP's rules beyond a plain trust region (all 0: off): `trust_growth_share`,
/// `trust_fit`, `decrease_floor`, `forecast_floor` and `extrapolation_ratio` of
/// [`SolverSettings`].
#[derive(Default)]
pub(super) struct TrustRules {
    growth: f64,
    fit: f64,
    floor: f64,
    forecast: f64,
    /// `extrapolation_ratio` (used by the SCP loop, not the region).
    pub(super) extrapolation: f64,
}

impl TrustRules {
    /// The settings' rules (the point mass's).
    pub(super) fn of(s: &SolverSettings) -> Self {
        Self {
            growth: s.trust_growth_share,
            fit: s.trust_fit,
            floor: s.decrease_floor,
            forecast: s.forecast_floor,
            extrapolation: s.extrapolation_ratio,
        }
    }
}

/// The SCP's trust region: the box's half-width `rho` and the rules that grow, fit and
/// shrink it and that end the SCP (`SolverSettings`: `trust_radius`, `trust_growth_share`,
/// `trust_fit`, `min_trust_radius`, `decrease_tolerance`, `decrease_floor`,
/// `forecast_floor`; the rules beyond a plain trust region are the point mass's,
/// `Step::trust_rules` in [`super::scp`]).
pub(super) struct TrustRegion<'s> {
    s: &'s SolverSettings,
    /// The rules in force.
    pub(super) rules: TrustRules,
    /// The box's half-width (m).
    pub(super) rho: f64,
    /// The merit's decrease at the last accepted step.
    last_decrease: f64,
}

impl<'s> TrustRegion<'s> {
    /// The box at `trust_radius`, no step accepted yet.
    pub(super) fn with_rules(s: &'s SolverSettings, rules: TrustRules) -> Self {
        Self {
            s,
            rules,
            rho: s.trust_radius,
            last_decrease: f64::INFINITY,
        }
    }

    /// After a step that moved `moved` and was accepted, the merit going from `before` to
    /// `after`: the box doubles if the step used `trust_growth_share` of it and fits it
    /// otherwise (`trust_fit`). Converged when the decrease is below `decrease_tolerance` of
    /// the merit or `decrease_floor`, or the decrease still to come, forecast from this one
    /// and the last as a geometric series, is below `forecast_floor`.
    pub(super) fn accepted(&mut self, moved: f64, before: f64, after: f64) -> bool {
        let (s, rules) = (self.s, &self.rules);
        let decrease = before - after;
        let relative = decrease / before.abs().max(1e-12);
        let held_back = moved >= rules.growth * self.rho;
        if held_back {
            self.rho = (2.0 * self.rho).min(2.0 * s.max_step);
        } else if rules.fit > 0.0 {
            self.rho = self.rho.min((rules.fit * moved).max(s.trust_radius));
        }
        let q = decrease / self.last_decrease;
        let forecast = if held_back || !(q < 1.0 && self.last_decrease.is_finite()) {
            f64::INFINITY
        } else {
            decrease * q / (1.0 - q)
        };
        self.last_decrease = decrease;
        relative < s.decrease_tolerance || decrease < rules.floor || forecast < rules.forecast
    }

    /// After the iterate jumped to the end of a series of steps ([`super::extrapolation`]):
    /// the next step's decrease is not the next term of the series, so nothing is forecast
    /// from it.
    pub(super) fn jumped(&mut self) {
        self.last_decrease = f64::INFINITY;
    }

    /// After a step that moved `moved` and was rejected, `worse` by how much a safe one
    /// raised the merit (`None`: unsafe). Converged when a safe one is within
    /// `decrease_floor` of the best (what the model still promises is not there at this
    /// scale); otherwise the box halves, and the SCP ends below `min_trust_radius`.
    pub(super) fn rejected(&mut self, moved: f64, worse: Option<f64>) -> bool {
        if worse.is_some_and(|w| w < self.rules.floor) {
            return true;
        }
        self.rho = 0.5 * self.rho.min(moved);
        self.rho < self.s.min_trust_radius
    }

    /// After a subproblem Clarabel did not solve: the box halves, and the SCP ends below
    /// `min_trust_radius`.
    pub(super) fn unsolved(&mut self) -> bool {
        self.rho *= 0.5;
        self.rho < self.s.min_trust_radius
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The point mass's trust region under the default settings.
    fn region(s: &SolverSettings) -> TrustRegion<'_> {
        TrustRegion::with_rules(s, TrustRules::of(s))
    }

    /// An accepted step that moved `moved` and lowered a merit of 1e-3 by `d` (relative
    /// decreases of 1e-5 or more, so that `decrease_tolerance` does not end it).
    fn accept(r: &mut TrustRegion, moved: f64, d: f64) -> bool {
        r.accepted(moved, 1e-3, 1e-3 - d)
    }

    #[test]
    fn the_forecast_ends_a_shrinking_series_of_steps_inside_the_box() {
        let s = SolverSettings::default();
        let mut r = region(&s);
        // a short step (inside the box) with no step before it: nothing to forecast from
        assert!(!accept(&mut r, 1e-3, 1e-4));
        // 1e-4 then 1e-6: q = 0.01, forecast 1e-8, above the floor of 1e-9
        assert!(!accept(&mut r, 1e-4, 1e-6));
        // then 1e-8: q = 0.01, forecast about 1e-10, below it
        assert!(accept(&mut r, 1e-5, 1e-8));
        // the same series with the forecast off runs on
        let off = SolverSettings {
            forecast_floor: 0.0,
            ..s.clone()
        };
        let mut r = region(&off);
        assert!(!accept(&mut r, 1e-3, 1e-4));
        assert!(!accept(&mut r, 1e-4, 1e-6));
        assert!(!accept(&mut r, 1e-5, 1e-8));
    }

    #[test]
    fn a_step_the_box_held_back_is_not_forecast_and_grows_the_box() {
        let s = SolverSettings::default();
        let mut r = region(&s);
        assert!(!accept(&mut r, 1e-3, 1e-4));
        // a step that used the whole box: its small decrease says nothing of what follows
        // (inside the box, q = 1e-4 would forecast 1e-12)
        let rho = r.rho;
        assert!(!accept(&mut r, rho, 1e-8));
        assert_eq!(r.rho, 2.0 * rho);
    }

    #[test]
    fn a_rejection_within_the_floor_ends_the_scp_and_others_halve_the_box() {
        let s = SolverSettings::default();
        let mut r = region(&s);
        let rho = r.rho;
        assert!(!r.rejected(1.0, Some(1e-6)), "worse by more than the floor");
        assert_eq!(r.rho, 0.5 * rho);
        assert!(!r.rejected(1.0, None), "unsafe");
        assert_eq!(r.rho, 0.25 * rho);
        assert!(r.rejected(1.0, Some(1e-13)), "worse by less than the floor");
        // a body's region (no floors) never stops on a rejection
        let mut body = TrustRegion::with_rules(&s, TrustRules::default());
        assert!(!body.rejected(1.0, Some(0.0)));
    }
}
