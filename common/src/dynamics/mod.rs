//! The agents' motion models (thesis 4.1, future work: "agents with more complex
//! dynamics"): which model a scenario's agents have ([`Model`]), their bounds ([`Body`]),
//! the state a body carries between steps ([`BodyState`], what an agent senses of itself),
//! and the world's exact step of each model ([`step`]), the one place the world, the leader
//! and the follower's predictions take it from (decision 14 in docs/decisions.md).
//!
//! - `single` (the thesis, (3.1)): `x(k+1) = x(k) + u(k)`, no state besides the position;
//! - `double`: a double integrator, state position and velocity, input an acceleration,
//!   `|a| <= max_accel`, `|v| <= max_speed`;
//! - `unicycle`: a differential drive, state position and heading, inputs a linear speed
//!   and a turn rate, `|v| <= max_speed`, `|omega| <= max_turn_rate`.
//!
//! Time is counted in steps, as the thesis does: speeds in m per step, accelerations in m
//! per step², turn rates in rad per step.

pub mod step;

pub use step::{chord, halt, sinc, sinc_derivative, step, wrap, Motion, TOLERANCE};

use crate::Vec2;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// How near its target the leader has arrived (m) under `double` and `unicycle`: a body
/// lands on a point through its own rounded steps, so it is at the target within this
/// (under `single` the leader lands on it exactly, and the world asks 1e-9 as before).
pub const ARRIVAL: f64 = 1e-6;

/// The motion model of every agent of a scenario (scenario key `dynamics`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default, Hash)]
#[serde(rename_all = "snake_case")]
pub enum Model {
    /// The thesis's point mass (3.1): the input is the step's displacement. The default.
    #[default]
    Single,
    /// A double integrator: the input is an acceleration held over the step.
    Double,
    /// A unicycle (differential drive): the inputs are a linear speed and a turn rate held
    /// over the step.
    Unicycle,
}

impl Model {
    /// The name used in scenario files and records.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Single => "single",
            Self::Double => "double",
            Self::Unicycle => "unicycle",
        }
    }
}

/// The bounds of the agents' bodies under `double` and `unicycle` (scenario table `[body]`;
/// `single` has none, as in the thesis).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Body {
    /// `|v| <= max_speed` (m per step): the double integrator's velocity, the unicycle's
    /// linear speed. Default 0.15.
    pub max_speed: f64,
    /// `|a| <= max_accel` (m per step²): the double integrator's acceleration. Default 0.05.
    pub max_accel: f64,
    /// `|omega| <= max_turn_rate` (rad per step): the unicycle's turn rate. Default 0.5.
    pub max_turn_rate: f64,
    /// The unicycle's turn cost: its MPC adds `turn_cost omega^2` per stage to `J`
    /// (decision 14), so that its heading does not swing. Default 0 (off).
    pub turn_cost: f64,
}

impl Default for Body {
    fn default() -> Self {
        Self {
            max_speed: 0.15,
            max_accel: 0.05,
            max_turn_rate: 0.5,
            turn_cost: 0.0,
        }
    }
}

/// The agents' motion: the model and its bounds. Every agent of a run has the same, the
/// leader included.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct Dynamics {
    /// The model.
    pub model: Model,
    /// Its bounds (unused under `single`).
    pub body: Body,
}

/// What a body carries between steps besides its position, and what an agent senses of
/// itself (proprioception: never its absolute position). Zero under `single`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct BodyState {
    /// Its velocity (m per step): the double integrator's state `v(k)`; for the unicycle,
    /// the speed it last moved at along its heading, `v(k-1) (cos theta(k), sin theta(k))`.
    pub velocity: Vec2,
    /// Its heading `theta(k)` (rad, in `(-pi, pi]`, from the x axis): the unicycle's state;
    /// for the double integrator, the direction of its velocity (kept while it is at rest).
    pub heading: f64,
}

impl BodyState {
    /// A body at rest facing `heading` (rad).
    pub fn at_rest(heading: f64) -> Self {
        Self {
            velocity: Vec2::zeros(),
            heading: wrap(heading),
        }
    }

    /// The unit vector of its heading.
    pub fn facing(&self) -> Vec2 {
        Vec2::new(self.heading.cos(), self.heading.sin())
    }

    /// Its signed speed along its heading (m per step): the unicycle's last `v`.
    pub fn speed(&self) -> f64 {
        self.velocity.dot(&self.facing())
    }
}

/// Bounds that cannot hold a body, each naming its scenario field and value.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum DynamicsError {
    /// A bound that is not a positive finite number.
    #[error("body.{field} = {value} must be a positive finite number")]
    NotPositive {
        /// The bound, by its scenario-file name.
        field: &'static str,
        /// The value it was given.
        value: f64,
    },
    /// A weight that is negative or not finite.
    #[error("body.{field} = {value} must be a finite number, not negative")]
    Negative {
        /// The weight, by its scenario-file name.
        field: &'static str,
        /// The value it was given.
        value: f64,
    },
    /// The leader is an agent of the same body: its speed must be within the body's.
    #[error("params.leader_speed = {speed} exceeds body.max_speed = {max} (the leader has the agents' body under dynamics = \"{model}\")")]
    LeaderTooFast {
        /// `u_N` (m per step).
        speed: f64,
        /// `max_speed` (m per step).
        max: f64,
        /// The model's name.
        model: &'static str,
    },
    /// A body faster than it senses: one step could carry it out of its own sensing range.
    #[error("body.max_speed = {max} exceeds params.d_s = {d_s}: no agent moves farther than it senses in one step")]
    BeyondSensing {
        /// `max_speed` (m per step).
        max: f64,
        /// `D_s` (m).
        d_s: f64,
    },
}

impl Dynamics {
    /// Whether this is the thesis's point mass (nothing recorded beyond `trajectory.csv`).
    pub fn is_single(&self) -> bool {
        self.model == Model::Single
    }

    /// How near its target the leader must be to have arrived (m): 1e-9 under `single` (it
    /// lands exactly), [`ARRIVAL`] with a body.
    pub fn arrival(&self) -> f64 {
        if self.is_single() {
            1e-9
        } else {
            ARRIVAL
        }
    }

    /// Checks the bounds the model uses (none under `single`): each positive and finite,
    /// the speed within the sensing range `d_s`, and the leader's speed `u_N` within it.
    pub fn validate(&self, leader_speed: f64, d_s: f64) -> Result<(), DynamicsError> {
        let b = &self.body;
        let used: &[(&'static str, f64)] = match self.model {
            Model::Single => return Ok(()),
            Model::Double => &[("max_speed", b.max_speed), ("max_accel", b.max_accel)],
            Model::Unicycle => &[
                ("max_speed", b.max_speed),
                ("max_turn_rate", b.max_turn_rate),
            ],
        };
        for &(field, value) in used {
            if !(value.is_finite() && value > 0.0) {
                return Err(DynamicsError::NotPositive { field, value });
            }
        }
        if self.model == Model::Unicycle && !(b.turn_cost.is_finite() && b.turn_cost >= 0.0) {
            return Err(DynamicsError::Negative {
                field: "turn_cost",
                value: b.turn_cost,
            });
        }
        if b.max_speed > d_s {
            return Err(DynamicsError::BeyondSensing {
                max: b.max_speed,
                d_s,
            });
        }
        if leader_speed > b.max_speed {
            return Err(DynamicsError::LeaderTooFast {
                speed: leader_speed,
                max: b.max_speed,
                model: self.model.as_str(),
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_are_checked_by_field_and_only_where_the_model_uses_them() {
        let d = |model, body| Dynamics { model, body };
        let b = Body::default();
        assert!(d(
            Model::Single,
            Body {
                max_speed: -1.0,
                ..b
            }
        )
        .validate(0.5, 2.0)
        .is_ok());
        let e = d(
            Model::Double,
            Body {
                max_accel: 0.0,
                ..b
            },
        )
        .validate(0.05, 2.0)
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "body.max_accel = 0 must be a positive finite number"
        );
        // the unicycle has no acceleration bound
        assert!(d(
            Model::Unicycle,
            Body {
                max_accel: f64::NAN,
                ..b
            }
        )
        .validate(0.05, 2.0)
        .is_ok());
        let e = d(
            Model::Unicycle,
            Body {
                max_turn_rate: f64::INFINITY,
                ..b
            },
        )
        .validate(0.05, 2.0)
        .unwrap_err();
        assert!(e.to_string().starts_with("body.max_turn_rate = inf"), "{e}");
        let e = d(Model::Double, b).validate(0.2, 2.0).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("params.leader_speed = 0.2 exceeds body.max_speed = 0.15"),
            "{e}"
        );
        let e = d(
            Model::Double,
            Body {
                max_speed: 3.0,
                ..b
            },
        )
        .validate(0.1, 2.0)
        .unwrap_err();
        assert!(matches!(e, DynamicsError::BeyondSensing { .. }), "{e}");
    }

    #[test]
    fn a_body_state_knows_its_facing_and_signed_speed() {
        let s = BodyState {
            velocity: Vec2::new(0.0, -0.1),
            heading: std::f64::consts::FRAC_PI_2,
        };
        assert!((s.speed() + 0.1).abs() < 1e-15, "backwards");
        assert!(
            (BodyState::at_rest(3.0 * std::f64::consts::PI).heading - std::f64::consts::PI).abs()
                < 1e-12
        );
        let m: Model = serde_json::from_str("\"unicycle\"").unwrap();
        assert_eq!(m.as_str(), "unicycle");
    }
}
