//! The leader's speed profile along its path (issue 32; thesis 4.1, future work: "a leader
//! with varying speed during the operation"), scenario table `[leader.profile]`: speeds
//! piecewise by path distance, stops held for a number of steps, and an acceleration limit.
//! Path distance is measured along the leader's path from where it starts (m).
//!
//! ```toml
//! [leader.profile]
//! accel = 0.005                                            # m per step², optional
//! speeds = [{ from = 2.0, speed = 0.025 }, { from = 4.0, speed = 0.05 }]
//! stops = [{ at = 3.0, steps = 50 }]
//! ```
//!
//! Before the first piece the leader goes at `params.leader_speed`; from a piece's `from` on,
//! at its `speed`, until the next piece. At a stop it comes to rest exactly at `at`, holds
//! `steps` steps, and goes on. Without `accel` its speed changes at once (as the thesis's
//! leader's does); a body's own limit applies besides (decision 14 in docs/decisions.md).

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Most steps one stop may hold.
pub const MAX_HOLD: u64 = 1_000_000;

/// From path distance `from` on, the leader goes at `speed`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Piece {
    /// Path distance where the piece begins (m).
    pub from: f64,
    /// Its speed (m per step).
    pub speed: f64,
}

/// At path distance `at` the leader stops for `steps` steps.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Stop {
    /// Path distance of the stop (m).
    pub at: f64,
    /// Steps it holds there, at rest.
    pub steps: u64,
}

/// The leader's speed profile.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct Profile {
    /// The largest change of its speed in one step (m per step²); none: at once.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub accel: Option<f64>,
    /// The speed pieces, by increasing `from`.
    pub speeds: Vec<Piece>,
    /// The stops, by increasing `at`.
    pub stops: Vec<Stop>,
}

/// A profile that cannot be driven, naming its field.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ProfileError {
    /// A number that is not finite or out of its range.
    #[error("leader.profile.{field} = {value} {rule}")]
    Out {
        /// The field, e.g. `speeds[1].speed`.
        field: String,
        /// Its value.
        value: f64,
        /// What it must be.
        rule: &'static str,
    },
    /// Pieces or stops out of order.
    #[error("leader.profile.{field} = {value} must be above the one before it ({before})")]
    Order {
        /// The field, e.g. `stops[1].at`.
        field: String,
        /// Its value.
        value: f64,
        /// The one before it.
        before: f64,
    },
}

impl Profile {
    /// The speed it asks for at path distance `s`, given the base speed `u_N`.
    pub fn speed_at(&self, s: f64, base: f64) -> f64 {
        self.speeds
            .iter()
            .rev()
            .find(|p| p.from <= s)
            .map_or(base, |p| p.speed)
    }

    /// The slowest speed it ever asks for, given the base speed `u_N`.
    pub fn slowest(&self, base: f64) -> f64 {
        self.speeds.iter().map(|p| p.speed).fold(base, f64::min)
    }

    /// The steps its stops hold, in all.
    pub fn held_steps(&self) -> u64 {
        self.stops.iter().map(|s| s.steps).sum()
    }

    /// Checks every field: `accel` positive, each `from` and `at` at least 0 and above the
    /// one before, each speed positive and at most `max_speed`, each hold 1 to
    /// [`MAX_HOLD`] steps.
    pub fn validate(&self, max_speed: f64) -> Result<(), ProfileError> {
        let out = |field: String, value: f64, rule| Err(ProfileError::Out { field, value, rule });
        if let Some(a) = self.accel {
            if !(a.is_finite() && a > 0.0) {
                return out("accel".into(), a, "must be a positive finite number");
            }
        }
        let mut before = f64::NEG_INFINITY;
        for (k, p) in self.speeds.iter().enumerate() {
            let field = |f: &str| format!("speeds[{k}].{f}");
            if !(p.from.is_finite() && p.from >= 0.0) {
                return out(field("from"), p.from, "must be a finite number, at least 0");
            }
            if p.from <= before {
                return order(field("from"), p.from, before);
            }
            before = p.from;
            if !(p.speed.is_finite() && p.speed > 0.0 && p.speed <= max_speed) {
                return out(
                    field("speed"),
                    p.speed,
                    "must be positive and at most the body's max_speed (or D_s)",
                );
            }
        }
        let mut before = f64::NEG_INFINITY;
        for (k, s) in self.stops.iter().enumerate() {
            let field = |f: &str| format!("stops[{k}].{f}");
            if !(s.at.is_finite() && s.at >= 0.0) {
                return out(field("at"), s.at, "must be a finite number, at least 0");
            }
            if s.at <= before {
                return order(field("at"), s.at, before);
            }
            before = s.at;
            if s.steps == 0 || s.steps > MAX_HOLD {
                return out(
                    field("steps"),
                    s.steps as f64,
                    "must be 1 to 1,000,000 steps",
                );
            }
        }
        Ok(())
    }
}

fn order(field: String, value: f64, before: f64) -> Result<(), ProfileError> {
    Err(ProfileError::Order {
        field,
        value,
        before,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pieces_give_the_speed_and_bad_fields_are_named() {
        let p = Profile {
            accel: Some(0.01),
            speeds: vec![
                Piece {
                    from: 2.0,
                    speed: 0.02,
                },
                Piece {
                    from: 4.0,
                    speed: 0.08,
                },
            ],
            stops: vec![Stop { at: 3.0, steps: 50 }],
        };
        assert_eq!(p.validate(0.15), Ok(()));
        assert_eq!(p.speed_at(1.0, 0.05), 0.05);
        assert_eq!(p.speed_at(2.0, 0.05), 0.02);
        assert_eq!(p.speed_at(9.0, 0.05), 0.08);
        assert_eq!(p.slowest(0.05), 0.02);
        assert_eq!(p.held_steps(), 50);
        let mut bad = p.clone();
        bad.speeds[1].from = 1.0;
        assert_eq!(
            bad.validate(0.15).unwrap_err().to_string(),
            "leader.profile.speeds[1].from = 1 must be above the one before it (2)"
        );
        let mut bad = p.clone();
        bad.stops[0].steps = 0;
        assert!(bad
            .validate(0.15)
            .unwrap_err()
            .to_string()
            .starts_with("leader.profile.stops[0].steps = 0"));
        let mut bad = p.clone();
        bad.accel = Some(f64::NAN);
        assert!(bad
            .validate(0.15)
            .unwrap_err()
            .to_string()
            .starts_with("leader.profile.accel = NaN"));
        let mut bad = p;
        bad.speeds[0].speed = 0.2;
        assert!(bad.validate(0.15).is_err());
    }
}
