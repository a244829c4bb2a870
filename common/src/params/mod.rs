//! The parameters of thesis section 3.3 (and 2.3), with their meaning, unit and default.
//!
//! Defaults are chapter 3's. [`Params::chapter2`] is the obstacle-free preset of chapter 2
//! written in chapter-3 terms (decision 13 in docs/decisions.md): quadratic `f1` with
//! `c1 = 1.04`, the cohesion term as `f4` with gain `c4 = 0.16`, no obstacle terms, `R = I`.
//!
//! In a scenario file these are the keys of the `[params]` table, under the same names as
//! the fields here.

use serde::{Deserialize, Serialize};
use thiserror::Error;

mod c1;

pub use c1::{C1InForce, C1};

/// How the soft line-of-sight margin `f3` (3.21) combines the active links
/// (decision 10 in docs/decisions.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum LosMargin {
    /// `c3 * sum_j w_ij * hinge(D_lr - clearance_ij)^2`: each active link weighted by its
    /// link weight, as `f1` is in (3.11). The default.
    #[default]
    Weighted,
    /// The literal (3.21): one hinge on the smallest clearance over all active links.
    Min,
}

/// How the cohesion term `f4` (3.26) is scaled (decision 11 in docs/decisions.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum CohesionScale {
    /// `f4 x 0.1` always. The default.
    #[default]
    Tenth,
    /// The literal (3.26): `x 1` when the agent senses no obstacle, `x 0.1` otherwise.
    Thesis,
}

/// Every parameter of the controller and the flock (thesis 3.3). Distances in metres,
/// speeds in metres per time step, gains dimensionless.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Params {
    /// `D_s`: sensing range (m), (3.4). Default 2.
    pub d_s: f64,
    /// `D_c`: inter-agent collision distance (m), (3.2). Default 0.3.
    pub d_c: f64,
    /// `D_o`: agent-obstacle collision distance, to the obstacle surface (m), (3.3). Default 0.1.
    pub d_o: f64,
    /// `D_l`: least clearance between a line of sight and an obstacle before the view is
    /// obstructed (m), (3.5). Default 0.05.
    pub d_l: f64,
    /// `D_n`: neighbourhood distance, the longest link of `G_n` (m), (3.9). Default 1.
    pub d_n: f64,
    /// `D_r`: desired inter-agent distance, the minimiser of `f1` (m), (3.12). Default 0.7.
    pub d_r: f64,
    /// `D_or`: obstacle distance beyond which `f2` is zero (m), (3.14). Default 0.2.
    pub d_or: f64,
    /// `D_lr`: line-of-sight clearance beyond which `f3` is zero (m), (3.21). Default 0.1.
    pub d_lr: f64,
    /// `eps_n`: tolerance on `D_n` of the second triplet rule (m), (2.13)-(2.14). Default 0.1.
    pub eps_n: f64,
    /// `eps_c`: tolerance on `D_c` of the second triplet rule (m), (2.15). Default 0.1.
    pub eps_c: f64,
    /// `c1`: gain of the link term `f1` (3.11), a number or `"rule"`, the thesis's
    /// normalisation `1/((N-1)(D_r - D_c)^n)` (see [`C1`]; read it with [`Params::c1`]).
    /// Default 9.77, the thesis's value (which the rule gives at its `N`, `D_r`, `D_c`).
    pub c1: C1,
    /// `c2`: gain of the obstacle term `f2` (3.11). Default 100.
    pub c2: f64,
    /// `c3`: gain of the line-of-sight term `f3` (3.11). Default 400.
    pub c3: f64,
    /// `c4`: gain of the cohesion term `f4` (3.11). Default 0.25.
    pub c4: f64,
    /// `R`: input weight of the cost `J = U + u'Ru` (3.27), symmetric positive definite,
    /// row by row. Default `0.1 * I`.
    pub r: [[f64; 2]; 2],
    /// Power `n` of `f1 = w (d - D_r)^n`: 4 in chapter 3 (3.12), 2 in chapter 2 (2.17).
    /// Even, at least 2. Default 4.
    pub f1_power: u32,
    /// MPC horizon in steps (3.27): 1 reproduces the thesis; longer horizons predict
    /// neighbours at their last observed velocity. Default 1.
    pub horizon: usize,
    /// `N`: number of agents, leader included (the leader is agent N). Default 5.
    pub agents: usize,
    /// `u_N`: the leader's speed (m per step). Default 0.05.
    pub leader_speed: f64,
    /// How `f3` combines the active links (decision 10 in docs/decisions.md). Default
    /// `weighted`.
    pub los_margin: LosMargin,
    /// How `f4` is scaled (decision 11 in docs/decisions.md). Default `tenth`.
    pub cohesion_scale: CohesionScale,
    /// The leader that waits (not in the thesis, whose leader ignores its followers): the
    /// leader holds its step while that step would carry one of its links, a sensed agent
    /// within `D_n`, farther than `D_n - leader_wait_margin`, or bring the link's line of
    /// sight within `D_l + leader_wait_margin` of an obstacle. Default `false`.
    pub leader_wait: bool,
    /// The margin of `leader_wait` (m), at least 0 and below `D_n`. Default 0.02.
    pub leader_wait_margin: f64,
    /// Yielding two abreast (not in the thesis): a follower keeps an extra `eps_c` from a
    /// sensed agent of higher id within `D_c + eps_c`, never past where it stands, so that of
    /// two followers side by side the lower id falls back and the other goes first. Default
    /// `false`.
    pub abreast_yield: bool,
    /// Links kept about where the neighbour will be (not in the thesis; issue 32): the link
    /// limit (3.4) about each active neighbour moved on by its last displacement when it
    /// moves with or after the follower, as it always is under a body (decision 14 in
    /// docs/decisions.md), so that two followers that both keep a link at `D_n` while moving
    /// apart no longer break it. Default `false` (absent from records when off).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub predict_links: bool,
}

impl Default for Params {
    fn default() -> Self {
        Self::chapter3()
    }
}

/// A parameter set that breaks one of the thesis's assumptions. Each variant names the
/// field (under its scenario-file name) and the value.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ParamsError {
    /// A number is NaN or infinite.
    #[error("params.{field} = {value} is not a finite number")]
    NotFinite {
        /// The parameter, by its scenario-file name.
        field: &'static str,
        /// The value it was given.
        value: f64,
    },
    /// A distance, gain or speed that must be positive is not.
    #[error("params.{field} = {value} must be positive")]
    NotPositive {
        /// The parameter, by its scenario-file name.
        field: &'static str,
        /// The value it was given.
        value: f64,
    },
    /// A gain that may be zero (a term switched off) is negative.
    #[error("params.{field} = {value} must not be negative")]
    Negative {
        /// The parameter, by its scenario-file name.
        field: &'static str,
        /// The value it was given.
        value: f64,
    },
    /// Two distances break the order `D_c < D_r < D_n <= D_s`, `D_l < D_lr`, `D_o < D_or`.
    #[error("params.{lower} = {lower_value} must be {relation} params.{upper} = {upper_value}")]
    Ordering {
        /// The field that must be the smaller.
        lower: &'static str,
        /// The value of `lower`.
        lower_value: f64,
        /// `"below"` or `"at most"`.
        relation: &'static str,
        /// The field that must be the larger.
        upper: &'static str,
        /// The value of `upper`.
        upper_value: f64,
    },
    /// `(D_o^2 + D_n^2)^(1/2) <= D_s` (thesis 3.1.3, from \[2\]) does not hold.
    #[error("params: (d_o^2 + d_n^2)^(1/2) = {value} exceeds d_s = {d_s}")]
    SensingRange {
        /// `(D_o^2 + D_n^2)^(1/2)`.
        value: f64,
        /// `D_s`.
        d_s: f64,
    },
    /// `R` is not symmetric positive definite.
    #[error("params.r = {r:?} is not symmetric positive definite")]
    RNotPositiveDefinite {
        /// The rejected `R`, row by row.
        r: [[f64; 2]; 2],
    },
    /// `f1_power` is not an even number of at least 2.
    #[error("params.f1_power = {0} must be an even number of at least 2")]
    F1Power(u32),
    /// The horizon is zero or longer than [`MAX_HORIZON`].
    #[error("params.horizon = {0} must be from 1 to {MAX_HORIZON} stages")]
    Horizon(usize),
    /// Fewer than two agents.
    #[error("params.agents = {0} must be at least 2 (one follower and the leader)")]
    TooFewAgents(usize),
}

impl Params {
    /// Chapter 3's parameters (thesis 3.3), the default.
    pub fn chapter3() -> Self {
        Self {
            d_s: 2.0,
            d_c: 0.3,
            d_o: 0.1,
            d_l: 0.05,
            d_n: 1.0,
            d_r: 0.7,
            d_or: 0.2,
            d_lr: 0.1,
            eps_n: 0.1,
            eps_c: 0.1,
            c1: C1::Value(9.77),
            c2: 100.0,
            c3: 400.0,
            c4: 0.25,
            r: [[0.1, 0.0], [0.0, 0.1]],
            f1_power: 4,
            horizon: 1,
            agents: 5,
            leader_speed: 0.05,
            los_margin: LosMargin::Weighted,
            cohesion_scale: CohesionScale::Tenth,
            leader_wait: false,
            leader_wait_margin: 0.02,
            abreast_yield: false,
            predict_links: false,
        }
    }

    /// The balanced set: chapter 3's parameters with `D_r = 0.5` and `c1` by the thesis's
    /// own rule ([`C1::Rule`], 156.25 at N = 5), so that f1's pull at `D_n` is no longer 13
    /// times weaker than f2 and f3 at their limits; and `D_lr = 0.15`, so that f3's margin
    /// over `D_l` (0.1) exceeds the clearance one step of the fastest leader takes off a line
    /// of sight round a corner (about 0.05 at `u_N = 0.1`, the thesis's whole margin).
    /// Scenario preset `chapter3-balanced`.
    pub fn chapter3_balanced() -> Self {
        Self {
            d_r: 0.5,
            c1: C1::Rule,
            d_lr: 0.15,
            ..Self::chapter3()
        }
    }

    /// Chapter 2's obstacle-free parameters (thesis 2.3) in chapter-3 terms
    /// (decision 13 in docs/decisions.md): quadratic `f1`, `c1 = 1.04`, cohesion gain
    /// `c4 = 0.16` at full scale, no obstacle terms (`c2 = c3 = 0`), `R = I`, `u_N = 0.1`.
    pub fn chapter2() -> Self {
        Self {
            c1: C1::Value(1.04),
            c2: 0.0,
            c3: 0.0,
            c4: 0.16,
            r: [[1.0, 0.0], [0.0, 1.0]],
            f1_power: 2,
            leader_speed: 0.1,
            cohesion_scale: CohesionScale::Thesis,
            ..Self::chapter3()
        }
    }

    /// The gain `c1` of `f1` (3.11): its value, or the rule's for these parameters.
    pub fn c1(&self) -> f64 {
        self.c1
            .value(self.agents, self.d_r, self.d_c, self.f1_power)
    }

    /// `c1` as a record states it: the value in force, and the rule that gave it.
    pub fn c1_in_force(&self) -> C1InForce {
        C1InForce::of(self.c1, self.agents, self.d_r, self.d_c, self.f1_power)
    }

    /// The id of the leader: N.
    pub fn leader_id(&self) -> u32 {
        self.agents as u32
    }

    /// Checks every assumption the thesis makes of its parameters; the first broken one is
    /// returned: every number finite, then their signs, their order, and the shape of the
    /// rest (the sensing range, `R`, `f1`'s power, the horizon, N).
    pub fn validate(&self) -> Result<(), ParamsError> {
        let scalars = self.scalars();
        for (field, value) in scalars {
            if !value.is_finite() {
                return Err(ParamsError::NotFinite { field, value });
            }
        }
        for value in self.r.iter().flatten() {
            if !value.is_finite() {
                return Err(ParamsError::NotFinite {
                    field: "r",
                    value: *value,
                });
            }
        }
        self.check_signs(&scalars)?;
        self.check_order()?;
        self.check_shape()
    }

    /// Every scalar parameter by name: the ten distances and tolerances first (which must
    /// be positive), then the gains, the leader's speed, `R`'s first entry and the wait
    /// margin.
    fn scalars(&self) -> [(&'static str, f64); 17] {
        [
            ("d_s", self.d_s),
            ("d_c", self.d_c),
            ("d_o", self.d_o),
            ("d_l", self.d_l),
            ("d_n", self.d_n),
            ("d_r", self.d_r),
            ("d_or", self.d_or),
            ("d_lr", self.d_lr),
            ("eps_n", self.eps_n),
            ("eps_c", self.eps_c),
            // the rule is finite and positive once D_c < D_r and N >= 2, checked below
            (
                "c1",
                match self.c1 {
                    C1::Value(v) => v,
                    C1::Rule => 1.0,
                },
            ),
            ("c2", self.c2),
            ("c3", self.c3),
            ("c4", self.c4),
            ("leader_speed", self.leader_speed),
            ("r", self.r[0][0]),
            ("leader_wait_margin", self.leader_wait_margin),
        ]
    }

    /// Distances, tolerances, `c1` and `u_N` positive; the other gains and the wait margin
    /// not negative.
    fn check_signs(&self, scalars: &[(&'static str, f64)]) -> Result<(), ParamsError> {
        for (field, value) in &scalars[..10] {
            if *value <= 0.0 {
                return Err(ParamsError::NotPositive {
                    field,
                    value: *value,
                });
            }
        }
        if let C1::Value(value) = self.c1 {
            if value <= 0.0 {
                return Err(ParamsError::NotPositive { field: "c1", value });
            }
        }
        for (field, value) in [("c2", self.c2), ("c3", self.c3), ("c4", self.c4)] {
            if value < 0.0 {
                return Err(ParamsError::Negative { field, value });
            }
        }
        if self.leader_wait_margin < 0.0 {
            return Err(ParamsError::Negative {
                field: "leader_wait_margin",
                value: self.leader_wait_margin,
            });
        }
        if self.leader_speed <= 0.0 {
            return Err(ParamsError::NotPositive {
                field: "leader_speed",
                value: self.leader_speed,
            });
        }
        Ok(())
    }

    /// `D_c < D_r < D_n <= D_s`, `D_o < D_or`, `D_l < D_lr`, and the wait margin below
    /// `D_n`.
    fn check_order(&self) -> Result<(), ParamsError> {
        let order = |lower: &'static str, lv: f64, strict: bool, upper: &'static str, uv: f64| {
            let ok = if strict { lv < uv } else { lv <= uv };
            if ok {
                Ok(())
            } else {
                Err(ParamsError::Ordering {
                    lower,
                    lower_value: lv,
                    relation: if strict { "below" } else { "at most" },
                    upper,
                    upper_value: uv,
                })
            }
        };
        order("d_c", self.d_c, true, "d_r", self.d_r)?;
        order("d_r", self.d_r, true, "d_n", self.d_n)?;
        order("d_n", self.d_n, false, "d_s", self.d_s)?;
        order("d_o", self.d_o, true, "d_or", self.d_or)?;
        order("d_l", self.d_l, true, "d_lr", self.d_lr)?;
        order(
            "leader_wait_margin",
            self.leader_wait_margin,
            true,
            "d_n",
            self.d_n,
        )
    }

    /// The sensing range covers a link's reach past an obstacle, `R` is symmetric positive
    /// definite, `f1`'s power even and at least 2, the horizon within 1 to
    /// [`MAX_HORIZON`], and N at least 2.
    fn check_shape(&self) -> Result<(), ParamsError> {
        let reach = (self.d_o * self.d_o + self.d_n * self.d_n).sqrt();
        if reach > self.d_s {
            return Err(ParamsError::SensingRange {
                value: reach,
                d_s: self.d_s,
            });
        }
        let [[a, b], [c, d]] = self.r;
        if b != c || a <= 0.0 || a * d - b * c <= 0.0 {
            return Err(ParamsError::RNotPositiveDefinite { r: self.r });
        }
        if self.f1_power < 2 || !self.f1_power.is_multiple_of(2) {
            return Err(ParamsError::F1Power(self.f1_power));
        }
        if self.horizon == 0 || self.horizon > MAX_HORIZON {
            return Err(ParamsError::Horizon(self.horizon));
        }
        if self.agents < 2 {
            return Err(ParamsError::TooFewAgents(self.agents));
        }
        Ok(())
    }
}

/// The longest MPC horizon a scenario may ask for (stages): each stage adds its own limits
/// and cones to every subproblem, and the thesis's horizon is 1.
pub const MAX_HORIZON: usize = 20;

#[cfg(test)]
mod tests {
    use super::*;

    fn broken(f: impl FnOnce(&mut Params)) -> ParamsError {
        let mut p = Params::default();
        f(&mut p);
        p.validate().expect_err("should be rejected")
    }

    #[test]
    fn presets_are_valid_and_match_the_thesis() {
        let p = Params::chapter3();
        p.validate().unwrap();
        assert_eq!(
            (p.d_s, p.d_c, p.d_o, p.d_l, p.d_n, p.d_r),
            (2.0, 0.3, 0.1, 0.05, 1.0, 0.7)
        );
        assert_eq!((p.d_or, p.d_lr, p.eps_n, p.eps_c), (0.2, 0.1, 0.1, 0.1));
        assert_eq!(
            (p.c1(), p.c2, p.c3, p.c4, p.f1_power),
            (9.77, 100.0, 400.0, 0.25, 4)
        );
        assert_eq!(p.r, [[0.1, 0.0], [0.0, 0.1]]);
        let p = Params::chapter2();
        p.validate().unwrap();
        assert_eq!(
            (p.c1(), p.c4, p.f1_power, p.r),
            (1.04, 0.16, 2, [[1.0, 0.0], [0.0, 1.0]])
        );
        let p = Params::chapter3_balanced();
        p.validate().unwrap();
        assert_eq!((p.d_r, p.c1, p.d_lr), (0.5, C1::Rule, 0.15));
        assert!((p.c1() - 156.25).abs() < 1e-9);
        // the rule follows N and D_r
        let p = Params {
            agents: 10,
            d_r: 0.6,
            ..p
        };
        assert!((p.c1() - 1.0 / (9.0 * 0.3f64.powi(4))).abs() < 1e-9);
        assert_eq!(Params::default().leader_id(), 5);
    }

    #[test]
    fn each_validation_error_names_its_field() {
        let e = broken(|p| p.d_c = f64::NAN);
        assert!(
            matches!(e, ParamsError::NotFinite { field: "d_c", .. }),
            "{e}"
        );
        let e = broken(|p| p.c2 = f64::INFINITY);
        assert!(e.to_string().contains("params.c2"), "{e}");
        let e = broken(|p| p.d_o = -0.1);
        assert!(
            matches!(e, ParamsError::NotPositive { field: "d_o", .. }),
            "{e}"
        );
        let e = broken(|p| p.c1 = C1::Value(0.0));
        assert!(
            matches!(e, ParamsError::NotPositive { field: "c1", .. }),
            "{e}"
        );
        let e = broken(|p| p.c3 = -1.0);
        assert!(
            matches!(e, ParamsError::Negative { field: "c3", .. }),
            "{e}"
        );
        let e = broken(|p| p.leader_speed = 0.0);
        assert!(
            matches!(
                e,
                ParamsError::NotPositive {
                    field: "leader_speed",
                    ..
                }
            ),
            "{e}"
        );
        let e = broken(|p| p.d_c = 0.8);
        assert!(
            matches!(
                e,
                ParamsError::Ordering {
                    lower: "d_c",
                    upper: "d_r",
                    ..
                }
            ),
            "{e}"
        );
        assert!(e.to_string().contains("params.d_c = 0.8"), "{e}");
        let e = broken(|p| p.d_r = 1.2);
        assert!(
            matches!(
                e,
                ParamsError::Ordering {
                    lower: "d_r",
                    upper: "d_n",
                    ..
                }
            ),
            "{e}"
        );
        let e = broken(|p| p.d_n = 2.5);
        assert!(
            matches!(
                e,
                ParamsError::Ordering {
                    lower: "d_n",
                    upper: "d_s",
                    ..
                }
            ),
            "{e}"
        );
        let e = broken(|p| p.d_or = 0.05);
        assert!(
            matches!(
                e,
                ParamsError::Ordering {
                    lower: "d_o",
                    upper: "d_or",
                    ..
                }
            ),
            "{e}"
        );
        let e = broken(|p| p.d_lr = 0.01);
        assert!(
            matches!(
                e,
                ParamsError::Ordering {
                    lower: "d_l",
                    upper: "d_lr",
                    ..
                }
            ),
            "{e}"
        );
        let e = broken(|p| {
            p.d_n = 2.0;
            p.d_o = 0.15;
            p.d_or = 0.3;
        });
        assert!(matches!(e, ParamsError::SensingRange { .. }), "{e}");
        let e = broken(|p| p.r = [[0.1, 0.2], [0.2, 0.1]]);
        assert!(matches!(e, ParamsError::RNotPositiveDefinite { .. }), "{e}");
        let e = broken(|p| p.r = [[0.1, 0.0], [0.01, 0.1]]);
        assert!(matches!(e, ParamsError::RNotPositiveDefinite { .. }), "{e}");
        assert_eq!(broken(|p| p.f1_power = 3), ParamsError::F1Power(3));
        assert_eq!(broken(|p| p.f1_power = 0), ParamsError::F1Power(0));
        assert_eq!(broken(|p| p.horizon = 0), ParamsError::Horizon(0));
        assert_eq!(
            broken(|p| p.horizon = 4_294_967_297),
            ParamsError::Horizon(4_294_967_297)
        );
        assert_eq!(
            broken(|p| p.horizon = MAX_HORIZON + 1),
            ParamsError::Horizon(MAX_HORIZON + 1)
        );
        assert!(Params {
            horizon: MAX_HORIZON,
            ..Params::default()
        }
        .validate()
        .is_ok());
        assert_eq!(broken(|p| p.agents = 1), ParamsError::TooFewAgents(1));
    }

    #[test]
    fn unknown_keys_are_rejected_and_missing_ones_default() {
        let p: Params = serde_json::from_str(r#"{"d_c": 0.25, "los_margin": "min"}"#).unwrap();
        assert_eq!((p.d_c, p.d_n, p.los_margin), (0.25, 1.0, LosMargin::Min));
        assert!(serde_json::from_str::<Params>(r#"{"d_x": 1}"#).is_err());
    }
}
