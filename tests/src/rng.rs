//! One seeded random generator for the random trials of every crate's tests: ChaCha8 from
//! `rand_chacha`, so a seed gives the same trials on every machine and every run.

use rand::{Rng as _, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A seeded generator with the draws the trials use. Points come as `[x, y]`, which
/// `tether_common::Vec2::from` takes.
#[derive(Debug, Clone)]
pub struct Rng(ChaCha8Rng);

impl Rng {
    /// The generator of `seed`.
    pub fn seeded(seed: u64) -> Self {
        Self(ChaCha8Rng::seed_from_u64(seed))
    }

    /// 64 uniform random bits (as `f64::from_bits` they cover NaN, infinities and subnormals).
    pub fn bits(&mut self) -> u64 {
        self.0.random::<u64>()
    }

    /// A uniform byte.
    pub fn byte(&mut self) -> u8 {
        self.0.random::<u8>()
    }

    /// Uniform in `[0, 1)`.
    pub fn f64(&mut self) -> f64 {
        self.0.random::<f64>()
    }

    /// Uniform in `[lo, hi)` (`lo` itself when `lo == hi`).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.f64()
    }

    /// Uniform in `0..n`; `n` must be positive.
    pub fn below(&mut self, n: usize) -> usize {
        assert!(n > 0, "Rng::below(0): nothing to draw from");
        self.0.random_range(0..n)
    }

    /// True with probability `p`.
    pub fn chance(&mut self, p: f64) -> bool {
        self.f64() < p
    }

    /// A direction: a point on the unit circle, uniform in angle.
    pub fn unit(&mut self) -> [f64; 2] {
        let a = self.uniform(0.0, std::f64::consts::TAU);
        [a.cos(), a.sin()]
    }

    /// A point at a distance uniform in `[r_lo, r_hi)` from the origin, in a uniform
    /// direction (the distance is drawn first).
    pub fn polar(&mut self, r_lo: f64, r_hi: f64) -> [f64; 2] {
        let r = self.uniform(r_lo, r_hi);
        let [x, y] = self.unit();
        [r * x, r * y]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_seed_gives_the_same_draws_and_another_seed_others() {
        let draw = |seed| {
            let mut r = Rng::seeded(seed);
            (0..8).map(|_| r.f64()).collect::<Vec<_>>()
        };
        assert_eq!(draw(7), draw(7));
        assert_ne!(draw(7), draw(8));
    }

    #[test]
    fn draws_stay_in_their_ranges() {
        let mut r = Rng::seeded(1);
        for _ in 0..1000 {
            let u = r.uniform(-2.0, 3.0);
            assert!((-2.0..3.0).contains(&u), "{u}");
            assert!(r.below(5) < 5);
            let [x, y] = r.unit();
            assert!((x.hypot(y) - 1.0).abs() < 1e-12);
            let [x, y] = r.polar(0.5, 0.7);
            assert!((0.5..0.7 + 1e-12).contains(&x.hypot(y)), "{x} {y}");
        }
        assert_eq!(r.uniform(0.25, 0.25), 0.25);
        let heads = (0..1000).filter(|_| r.chance(0.3)).count();
        assert!((200..400).contains(&heads), "{heads} of 1000 at p = 0.3");
    }
}
