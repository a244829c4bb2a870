//! Where a linearly converging SCP is going: the end of the geometric series of its last two
//! accepted steps (`SolverSettings::extrapolation_ratio`).
//!
//! Near an active `f2` (3.14) or `f3` (3.21) the hinge models leave out the distance's
//! negative tangential curvature, and the SCP's accepted steps shrink by a roughly constant
//! ratio along a line. Their sum is then `r / (1 - r)` times the last step further on, which
//! costs one merit to try instead of a subproblem for each term of the series.

use tether_common::Vec2;

/// The least cosine between the last two steps, over the whole plan, for their series to be
/// extrapolated: the steps go on along one line.
pub const COSINE: f64 = 0.99;

/// The end of the geometric series that `last` and then `now` (stage displacements of two
/// consecutive accepted steps) begin, from `at` (where `now` arrived): `at + now r / (1 - r)`
/// with `r = |now| / |last|`. `None` when either step is zero, their directions differ
/// ([`COSINE`]), or the ratio is above `ratio` (or 1).
pub fn series_end(last: &[Vec2], now: &[Vec2], at: &[Vec2], ratio: f64) -> Option<Vec<Vec2>> {
    let dot: f64 = last.iter().zip(now).map(|(a, b)| a.dot(b)).sum();
    let length = |v: &[Vec2]| v.iter().map(|d| d.norm_squared()).sum::<f64>().sqrt();
    let (l, n) = (length(last), length(now));
    if !(l > 0.0 && n > 0.0) {
        return None;
    }
    let r = n / l;
    if dot / (l * n) < COSINE || r > ratio || r >= 1.0 {
        return None;
    }
    let further = r / (1.0 - r);
    Some(at.iter().zip(now).map(|(a, d)| a + d * further).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_steps_along_a_line_extrapolate_to_the_sum_of_their_series() {
        let at = [Vec2::new(1.0, 1.0)];
        // 0.4 then 0.2 along x: r = 1/2, the rest of the series is one more step of 0.2
        let end = series_end(&[Vec2::new(0.4, 0.0)], &[Vec2::new(0.2, 0.0)], &at, 0.8).unwrap();
        assert!((end[0] - Vec2::new(1.2, 1.0)).norm() < 1e-15, "{end:?}");
        // over two stages the ratio and the cosine are the whole plan's
        let end = series_end(
            &[Vec2::new(0.3, 0.0), Vec2::new(0.0, 0.4)],
            &[Vec2::new(0.03, 0.0), Vec2::new(0.0, 0.04)],
            &[Vec2::zeros(), Vec2::zeros()],
            0.8,
        )
        .unwrap();
        assert!(
            (end[1] - Vec2::new(0.0, 0.04 / 9.0)).norm() < 1e-15,
            "{end:?}"
        );
    }

    #[test]
    fn steps_that_turn_do_not_shrink_enough_or_vanish_are_not_extrapolated() {
        let at = [Vec2::zeros()];
        let last = [Vec2::new(1.0, 0.0)];
        // a turn of 10 degrees: cosine 0.985, below 0.99
        let turned = [Vec2::new(
            0.5 * 10f64.to_radians().cos(),
            0.5 * 10f64.to_radians().sin(),
        )];
        assert_eq!(series_end(&last, &turned, &at, 0.8), None);
        // 5 degrees (0.996) goes
        let near = [Vec2::new(
            0.5 * 5f64.to_radians().cos(),
            0.5 * 5f64.to_radians().sin(),
        )];
        assert!(series_end(&last, &near, &at, 0.8).is_some());
        // a ratio of 0.9 above 0.8; a growing step; the setting at 0 (off); a zero step
        assert_eq!(series_end(&last, &[Vec2::new(0.9, 0.0)], &at, 0.8), None);
        assert_eq!(series_end(&last, &[Vec2::new(1.5, 0.0)], &at, 1.0), None);
        assert_eq!(series_end(&last, &[Vec2::new(0.5, 0.0)], &at, 0.0), None);
        assert_eq!(series_end(&last, &[Vec2::zeros()], &at, 0.8), None);
        // the same length is no series (r = 1), whatever the setting
        assert_eq!(series_end(&last, &last, &at, 1.0), None);
    }
}
