//! The imperfect world: what the thesis assumes away (Assumptions 2.1-2.3: exact sensing,
//! views of the current step, inputs applied as decided), put back, seeded.
//!
//! Two tables of the scenario file, every key off by default, so that a scenario without
//! them runs exactly as before:
//!
//! - `[sensing]` ([`SensingNoise`]): Gaussian noise on each sensed agent's offset, each
//!   sensed circle's centre and radius, and the odometry; the probability that a neighbour
//!   or a circle within range is missed at a step; views `delay` steps old
//!   ([`delay::ViewDelay`]);
//! - `[actuation]` ([`ActuationNoise`]): Gaussian noise on the applied input and a
//!   multiplicative gain error per agent.
//!
//! Every draw comes from a stream of its own, keyed by the scenario's seed, the agent, the
//! step and the purpose ([`draw::stream`]), so a run is reproducible, the order in which
//! views are computed changes nothing, and processes and in-process runs stay
//! byte-identical. The world applies all of it: the ground truth, the referee, `check`,
//! collisions and connectivity always use the true positions.

pub mod actuation;
pub mod delay;
pub mod draw;
pub mod sensing;

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// The longest view delay (steps): the world keeps `delay + 1` views per agent.
pub const MAX_VIEW_DELAY: u64 = 100;

/// The `[sensing]` table: what the agents' sensors get wrong. Units are metres; every
/// default is 0 (perfect sensing).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensingNoise {
    /// Standard deviation (m) of the noise on each axis of a sensed agent's offset
    /// `x_j - x_i`. Default 0.
    pub offset_sigma: f64,
    /// Standard deviation (m) of the noise on each axis of a sensed circle's centre.
    /// Default 0.
    pub circle_sigma: f64,
    /// Standard deviation (m) of the noise on a sensed circle's radius (a radius that would
    /// go below 0 is 0). Default 0.
    pub radius_sigma: f64,
    /// Standard deviation (m) of the noise on each axis of the odometry (the agent's own
    /// displacement since its previous view). Default 0.
    pub odometry_sigma: f64,
    /// Probability that an agent within range and line of sight is not sensed at a step.
    /// Default 0.
    pub miss_agent: f64,
    /// Probability that a visible circle is not seen at a step. Default 0.
    pub miss_circle: f64,
    /// Views this many steps old: the agent decides at step k on the world of step
    /// k - `delay` (on that of step 0 while k < `delay`). Default 0, at most
    /// [`MAX_VIEW_DELAY`].
    pub delay: u64,
}

/// The `[actuation]` table: what the agents' motors get wrong. Every default is 0 (inputs
/// applied as decided).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ActuationNoise {
    /// Standard deviation (m) of the noise added to each axis of the applied input.
    /// Default 0.
    pub input_sigma: f64,
    /// Standard deviation of each agent's gain error, drawn once per run: agent i's input
    /// is applied times `1 + gain_sigma * n_i`, n_i standard normal. Default 0.
    pub gain_sigma: f64,
}

/// Both tables, as a scenario holds them.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Imperfection {
    /// `[sensing]`.
    pub sensing: SensingNoise,
    /// `[actuation]`.
    pub actuation: ActuationNoise,
}

/// A key of `[sensing]` or `[actuation]` out of its range.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{key} = {value}: {rule}")]
pub struct ImperfectionError {
    /// The key, with its table (`sensing.offset_sigma`).
    pub key: &'static str,
    /// The value given.
    pub value: f64,
    /// What it must be.
    pub rule: &'static str,
}

impl SensingNoise {
    /// Whether these sensors are perfect (every key at its default).
    pub fn is_perfect(&self) -> bool {
        *self == Self::default()
    }

    /// Whether a view's content is changed (a noise or a miss, the delay aside).
    pub fn corrupts_views(&self) -> bool {
        !Self { delay: 0, ..*self }.is_perfect()
    }
}

impl ActuationNoise {
    /// Whether inputs are applied as decided (every key at its default).
    pub fn is_perfect(&self) -> bool {
        *self == Self::default()
    }
}

impl Imperfection {
    /// Whether the world is the thesis's (every key at its default).
    pub fn is_perfect(&self) -> bool {
        self.sensing.is_perfect() && self.actuation.is_perfect()
    }

    /// Checks every key: standard deviations finite and at least 0, probabilities in
    /// [0, 1], the delay at most [`MAX_VIEW_DELAY`].
    pub fn validate(&self) -> Result<(), ImperfectionError> {
        let (s, a) = (&self.sensing, &self.actuation);
        let sigmas = [
            ("sensing.offset_sigma", s.offset_sigma),
            ("sensing.circle_sigma", s.circle_sigma),
            ("sensing.radius_sigma", s.radius_sigma),
            ("sensing.odometry_sigma", s.odometry_sigma),
            ("actuation.input_sigma", a.input_sigma),
            ("actuation.gain_sigma", a.gain_sigma),
        ];
        for (key, value) in sigmas {
            if !(value.is_finite() && value >= 0.0) {
                let rule = "a standard deviation: finite and at least 0";
                return Err(ImperfectionError { key, value, rule });
            }
        }
        for (key, value) in [
            ("sensing.miss_agent", s.miss_agent),
            ("sensing.miss_circle", s.miss_circle),
        ] {
            if !(0.0..=1.0).contains(&value) {
                let rule = "a probability: from 0 to 1";
                return Err(ImperfectionError { key, value, rule });
            }
        }
        if s.delay > MAX_VIEW_DELAY {
            return Err(ImperfectionError {
                key: "sensing.delay",
                value: s.delay as f64,
                rule: "at most 100 steps",
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_defaults_are_perfect_and_bad_values_are_named() {
        assert!(Imperfection::default().is_perfect());
        assert_eq!(Imperfection::default().validate(), Ok(()));
        let mut i = Imperfection::default();
        i.sensing.miss_agent = 1.5;
        let e = i.validate().unwrap_err();
        assert_eq!(
            e.to_string(),
            "sensing.miss_agent = 1.5: a probability: from 0 to 1"
        );
        let mut i = Imperfection::default();
        i.actuation.gain_sigma = f64::NAN;
        assert_eq!(i.validate().unwrap_err().key, "actuation.gain_sigma");
        i.actuation.gain_sigma = 0.0;
        i.sensing.delay = 101;
        assert_eq!(i.validate().unwrap_err().key, "sensing.delay");
    }
}
