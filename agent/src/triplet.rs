//! The two link-deactivation rules of the triplets `(i, j, m)` of mutual neighbours
//! (2.8)-(2.15), as decision 3 in docs/decisions.md reads them. Every function takes the
//! three positions in one frame, so an agent evaluates them from its own view alone; with no
//! measurement error (Assumption 2.2) both ends of a link reach the same verdict.

use crate::cross;
use tether_common::{Params, Vec2};

/// Rule 1, (2.8)-(2.9): `m` is about to block the line of sight `i`-`j`. Fires when `m` is
/// closer than `D_c sin(pi/3)` to the line through `i` and `j` (`Phi(x_mi, x_ji)`, the
/// component of `x_mi` orthogonal to `x_ji`) and projects inside the segment (the interior
/// angles `alpha_i, alpha_j < pi/2`). The condition `sin(alpha_m) > 0` of (2.9) only says
/// the triangle is not degenerate; it is not required, so that an `m` exactly on the segment
/// (the most blocking case) also fires. Symmetric in `i` and `j`.
pub fn rule1(i: Vec2, j: Vec2, m: Vec2, d_c: f64) -> bool {
    let ij = j - i;
    let len = ij.norm();
    if len == 0.0 {
        return false;
    }
    let phi = cross(ij, m - i).abs() / len; // (2.8)
    let alpha_i_acute = (m - i).dot(&ij) > 0.0; // (2.9)
    let alpha_j_acute = (m - j).dot(&(-ij)) > 0.0;
    phi < d_c * (std::f64::consts::PI / 3.0).sin() && alpha_i_acute && alpha_j_acute
}

/// Rule 2, (2.10)-(2.15): `i` and `m` are about to collide while both are at the edge of
/// `j`'s neighbourhood, so `i` drops its link to `j` and `m` keeps `j` connected. Distances
/// within the tolerance bands (2.13)-(2.15); (2.12) is read as the *signed* angle at `m`
/// from `m -> i` to `m -> j` being positive, so that of `i` and `m` exactly one drops its
/// link to `j` (with the unsigned angle both would, and `j` could be cut off).
pub fn rule2(i: Vec2, j: Vec2, m: Vec2, params: &Params) -> bool {
    let near_edge = |d: f64| params.d_n - params.eps_n <= d && d <= params.d_n; // (2.13)-(2.14)
    let d_mi = (i - m).norm();
    near_edge((j - i).norm())
        && near_edge((m - j).norm())
        && params.d_c <= d_mi
        && d_mi <= params.d_c + params.eps_c // (2.15)
        && cross(i - m, j - m) > 0.0 // (2.12), signed
}

/// Whether the link `i`-`j` is deactivated (`sigma_ij = 0`) by the third agent `m`: rule 1,
/// or rule 2 from either end (`i` drops `j`, or `j` drops `i`). Requires `(i, j, m)` to be a
/// triplet of mutual neighbours (all three pairwise within `D_n`).
pub fn deactivates(i: Vec2, j: Vec2, m: Vec2, params: &Params) -> bool {
    let mutual = [(i, j), (j, m), (m, i)]
        .iter()
        .all(|(a, b)| (a - b).norm() <= params.d_n);
    mutual && (rule1(i, j, m, params.d_c) || rule2(i, j, m, params) || rule2(j, i, m, params))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64) -> Vec2 {
        Vec2::new(x, y)
    }

    #[test]
    fn rule1_fires_for_an_agent_near_the_segment_and_not_beside_it() {
        let p = Params::default();
        let limit = p.d_c * (std::f64::consts::PI / 3.0).sin(); // 0.2598
        let (i, j) = (v(0.0, 0.0), v(0.9, 0.0));
        assert!(rule1(i, j, v(0.45, limit - 1e-3), p.d_c));
        assert!(rule1(i, j, v(0.45, 0.0), p.d_c), "on the segment");
        assert!(!rule1(i, j, v(0.45, limit + 1e-3), p.d_c), "near miss");
        assert!(
            !rule1(i, j, v(-0.1, 0.05), p.d_c),
            "behind i: alpha_i obtuse"
        );
        assert!(
            !rule1(i, j, v(1.0, 0.05), p.d_c),
            "beyond j: alpha_j obtuse"
        );
        assert_eq!(
            rule1(i, j, v(0.3, 0.1), p.d_c),
            rule1(j, i, v(0.3, 0.1), p.d_c)
        );
        assert!(deactivates(i, j, v(0.45, 0.1), &p));
        // Not a triplet of mutual neighbours: no rule applies.
        assert!(!deactivates(v(0.0, 0.0), v(1.05, 0.0), v(0.5, 0.0), &p));
    }

    #[test]
    fn rule2_fires_within_the_bands_for_exactly_one_of_i_and_m() {
        let p = Params::default();
        // j at the origin; i and m both 0.95 from j and 0.31 apart.
        let j = v(0.0, 0.0);
        let half = 0.155_f64;
        let h = (0.95_f64 * 0.95 - half * half).sqrt();
        let (a, b) = (v(h, -half), v(h, half));
        assert!(
            rule2(a, j, b, &p) != rule2(b, j, a, &p),
            "signed angle: exactly one drops j"
        );
        assert!(deactivates(a, j, b, &p) != deactivates(b, j, a, &p));
        // Both ends of a dropped link agree: j evaluates the same triplet from its side.
        let (dropper, keeper) = if rule2(a, j, b, &p) { (a, b) } else { (b, a) };
        assert!(deactivates(j, dropper, keeper, &p));
        // Outside the D_c band (i and m 0.45 apart): nothing fires.
        let h2 = (0.95_f64 * 0.95 - 0.225 * 0.225).sqrt();
        let (c, d) = (v(h2, -0.225), v(h2, 0.225));
        assert!(!rule2(c, j, d, &p) && !rule2(d, j, c, &p));
        // Outside the D_n band (0.8 from j): nothing fires.
        let (e, f) = (v(0.785, -0.155), v(0.785, 0.155));
        assert!(!rule2(e, j, f, &p) && !rule2(f, j, e, &p));
    }
}
