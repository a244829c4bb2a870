//! The exact step of each motion model over one time step with its input held constant
//! (zero-order hold, decision 14 in docs/decisions.md). Time is in steps (`dt = 1`).
//!
//! - `single` (3.1): `x(k+1) = x(k) + u(k)`.
//! - `double`, input `a(k)` (D.1): `v(k+1) = v(k) + a(k)`,
//!   `x(k+1) = x(k) + (v(k) + v(k+1)) / 2` (the exact integral of a constant acceleration).
//! - `unicycle`, inputs `(v(k), omega(k))` (D.2): `theta(k+1) = theta(k) + omega(k)`,
//!   `x(k+1) = x(k) + v(k) sinc(omega(k)/2) (cos(theta(k) + omega(k)/2), sin(..))`, the
//!   chord of the arc of length `v` turned through `omega` (a straight step when
//!   `omega = 0`).
//!
//! A body saturates: an input beyond its bounds by more than [`TOLERANCE`] (relative) is
//! cut to them, as an actuator would, and the motion is that of the input as applied
//! ([`Motion::applied`]). The double integrator's speed limit acts the same way: `v(k+1)`
//! beyond `max_speed` is cut to it, and the acceleration applied is what remains
//! (`|v(k+1) - v(k)| <= max_accel` still, since `v(k)` is within the limit).

use super::{BodyState, Dynamics, Model};
use crate::Vec2;

/// Inputs within their bound times `1 + TOLERANCE` are applied as they are: a solver's
/// rounding is not saturation.
pub const TOLERANCE: f64 = 1e-9;

/// One step of one body.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motion {
    /// `x(k+1) - x(k)` (m).
    pub displacement: Vec2,
    /// The body's state at `k+1`.
    pub state: BodyState,
    /// The input as applied after saturation, in the model's units (m per step for
    /// `single`, m per step² for `double`, `(m per step, rad per step)` for `unicycle`).
    pub applied: Vec2,
}

/// `sin(x) / x`, 1 at 0 (by its series near 0, so that it is smooth and exact there).
pub fn sinc(x: f64) -> f64 {
    if x.abs() < 1e-4 {
        let x2 = x * x;
        1.0 - x2 / 6.0 + x2 * x2 / 120.0
    } else {
        x.sin() / x
    }
}

/// The derivative of [`sinc`].
pub fn sinc_derivative(x: f64) -> f64 {
    if x.abs() < 1e-4 {
        -x / 3.0 + x * x * x / 30.0
    } else {
        (x * x.cos() - x.sin()) / (x * x)
    }
}

/// An angle in `(-pi, pi]` (rad).
pub fn wrap(angle: f64) -> f64 {
    use std::f64::consts::PI;
    let t = angle.rem_euclid(2.0 * PI);
    if t > PI {
        t - 2.0 * PI
    } else {
        t
    }
}

/// `x` cut to the disc of radius `r` when it lies beyond it by more than [`TOLERANCE`].
fn disc(x: Vec2, r: f64) -> Vec2 {
    let n = x.norm();
    if n > r * (1.0 + TOLERANCE) {
        x * (r / n)
    } else {
        x
    }
}

/// `x` cut to `[-r, r]` when it lies beyond by more than [`TOLERANCE`].
fn interval(x: f64, r: f64) -> f64 {
    if x.abs() > r * (1.0 + TOLERANCE) {
        r.copysign(x)
    } else {
        x
    }
}

/// The unicycle's displacement over one step from heading `theta` at speed `v` turning
/// through `omega` (D.2).
pub fn chord(theta: f64, v: f64, omega: f64) -> Vec2 {
    let mid = theta + 0.5 * omega;
    v * sinc(0.5 * omega) * Vec2::new(mid.cos(), mid.sin())
}

/// One exact step of a body of `dynamics` in `state` under `input` (module doc).
pub fn step(dynamics: &Dynamics, state: &BodyState, input: Vec2) -> Motion {
    let b = &dynamics.body;
    match dynamics.model {
        Model::Single => Motion {
            displacement: input,
            state: *state,
            applied: input,
        },
        Model::Double => {
            let a = disc(input, b.max_accel);
            let v1 = disc(state.velocity + a, b.max_speed);
            let heading = if v1.norm() > 0.0 {
                v1.y.atan2(v1.x)
            } else {
                state.heading
            };
            Motion {
                displacement: (state.velocity + v1) * 0.5,
                state: BodyState {
                    velocity: v1,
                    heading,
                },
                applied: v1 - state.velocity,
            }
        }
        Model::Unicycle => {
            let v = interval(input.x, b.max_speed);
            let omega = interval(input.y, b.max_turn_rate);
            let heading = wrap(state.heading + omega);
            Motion {
                displacement: chord(state.heading, v, omega),
                state: BodyState {
                    velocity: v * Vec2::new(heading.cos(), heading.sin()),
                    heading,
                },
                applied: Vec2::new(v, omega),
            }
        }
    }
}

/// A body whose input is not applied (a fault, a frozen agent): it halts where it is,
/// keeping its heading (the freeze policy's "its body stays where it is").
pub fn halt(state: &BodyState) -> BodyState {
    BodyState {
        velocity: Vec2::zeros(),
        heading: state.heading,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::Body;

    fn dynamics(model: Model) -> Dynamics {
        Dynamics {
            model,
            body: Body::default(),
        }
    }

    #[test]
    fn the_double_integrator_is_the_exact_integral_of_a_held_acceleration() {
        let d = dynamics(Model::Double);
        let s = BodyState {
            velocity: Vec2::new(0.1, 0.0),
            heading: 0.0,
        };
        let m = step(&d, &s, Vec2::new(0.0, 0.04));
        // x(1) = v + a/2, v(1) = v + a
        assert!((m.displacement - Vec2::new(0.1, 0.02)).norm() < 1e-15);
        assert!((m.state.velocity - Vec2::new(0.1, 0.04)).norm() < 1e-15);
        // ten substeps of the same acceleration reach the same point
        let (mut x, mut v) = (Vec2::zeros(), s.velocity);
        for _ in 0..10 {
            x += v * 0.1 + Vec2::new(0.0, 0.04) * 0.005;
            v += Vec2::new(0.0, 0.04) * 0.1;
        }
        assert!((x - m.displacement).norm() < 1e-12);
        // saturation: acceleration to its disc, then the speed to its own
        let m = step(&d, &s, Vec2::new(1.0, 0.0));
        assert!(
            (m.applied.norm() - 0.05).abs() < 1e-15 && (m.state.velocity.x - 0.15).abs() < 1e-15
        );
        let fast = BodyState {
            velocity: Vec2::new(0.15, 0.0),
            heading: 0.0,
        };
        let m = step(&d, &fast, Vec2::new(0.04, 0.0));
        assert_eq!(m.state.velocity, Vec2::new(0.15, 0.0));
        assert_eq!(m.applied, Vec2::zeros());
        // within the tolerance, an input is applied as given
        let m = step(
            &d,
            &BodyState::default(),
            Vec2::new(0.05 * (1.0 + 1e-12), 0.0),
        );
        assert_eq!(m.applied.x, 0.05 * (1.0 + 1e-12));
    }

    #[test]
    fn the_unicycle_moves_along_the_chord_of_its_arc() {
        let d = dynamics(Model::Unicycle);
        let s = BodyState::at_rest(0.3);
        let (v, w) = (0.1, 0.4);
        let m = step(&d, &s, Vec2::new(v, w));
        // against a fine integration of x' = v cos(theta), y' = v sin(theta), theta' = w
        let (mut x, mut th) = (Vec2::zeros(), 0.3f64);
        let n = 100_000;
        for _ in 0..n {
            let mid = th + 0.5 * w / n as f64;
            x += v / n as f64 * Vec2::new(mid.cos(), mid.sin());
            th += w / n as f64;
        }
        assert!(
            (x - m.displacement).norm() < 1e-12,
            "{x:?} {:?}",
            m.displacement
        );
        assert!((m.state.heading - 0.7).abs() < 1e-15);
        assert!((m.state.speed() - v).abs() < 1e-15);
        // straight when it does not turn, and the turn rate saturates
        let m = step(&d, &s, Vec2::new(0.1, 0.0));
        assert!((m.displacement - 0.1 * Vec2::new(0.3f64.cos(), 0.3f64.sin())).norm() < 1e-16);
        let m = step(&d, &s, Vec2::new(-1.0, 2.0));
        assert_eq!(m.applied, Vec2::new(-0.15, 0.5));
        assert!(m.state.speed() < 0.0);
        assert_eq!(halt(&m.state).heading, m.state.heading);
    }

    #[test]
    fn sinc_is_smooth_through_zero_and_angles_wrap() {
        for x in [1e-5, 9.9e-5, 1.01e-4, 0.3] {
            assert!((sinc(x) - x.sin() / x).abs() < 1e-15, "{x}");
            let h = 1e-7;
            let fd = (sinc(x + h) - sinc(x - h)) / (2.0 * h);
            assert!((fd - sinc_derivative(x)).abs() < 1e-7, "{x}");
        }
        assert_eq!(sinc(0.0), 1.0);
        use std::f64::consts::PI;
        assert_eq!(wrap(PI), PI);
        assert!((wrap(-PI) - PI).abs() < 1e-15);
        assert!((wrap(2.0 * PI + 0.1) - 0.1).abs() < 1e-15);
        assert!((wrap(-0.1) + 0.1).abs() < 1e-15);
        let single = step(
            &dynamics(Model::Single),
            &BodyState::default(),
            Vec2::new(0.3, 0.4),
        );
        assert_eq!(single.displacement, Vec2::new(0.3, 0.4));
    }
}
