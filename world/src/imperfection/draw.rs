//! The seeded streams every imperfection draws from: one per scenario seed, agent, step and
//! purpose, so that no draw depends on another (the order of the views, an agent's faults,
//! another purpose being on) and a run is reproduced from its `world.json` alone.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use tether_common::{AgentId, Vec2};

/// What a stream is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u64)]
pub enum Purpose {
    /// The noise and misses of one view.
    Sensing = 1,
    /// The noise on one applied input.
    Actuation = 2,
    /// An agent's gain error, drawn once (step 0).
    Gain = 3,
}

/// The stream of `purpose` for agent `id` at `step` of a scenario seeded `seed`: the
/// ChaCha8 key is the four words themselves, so two different tuples never share a stream.
pub fn stream(seed: u64, id: AgentId, step: u64, purpose: Purpose) -> ChaCha8Rng {
    let mut key = [0u8; 32];
    for (k, word) in [seed, u64::from(id), step, purpose as u64]
        .into_iter()
        .enumerate()
    {
        key[8 * k..8 * k + 8].copy_from_slice(&word.to_le_bytes());
    }
    ChaCha8Rng::from_seed(key)
}

/// A standard normal draw.
pub fn normal(rng: &mut ChaCha8Rng) -> f64 {
    StandardNormal.sample(rng)
}

/// A vector of two independent normal draws of standard deviation `sigma`, x first; no
/// draw when `sigma` is 0.
pub fn noise(rng: &mut ChaCha8Rng, sigma: f64) -> Vec2 {
    if sigma == 0.0 {
        return Vec2::zeros();
    }
    let x = normal(rng);
    Vec2::new(x, normal(rng)) * sigma
}

/// Whether an event of probability `p` happens; no draw when `p` is 0.
pub fn happens(rng: &mut ChaCha8Rng, p: f64) -> bool {
    p > 0.0 && rand::Rng::random_bool(rng, p)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_differ_by_every_word_and_repeat_exactly() {
        let a = normal(&mut stream(1, 2, 3, Purpose::Sensing));
        assert_eq!(a, normal(&mut stream(1, 2, 3, Purpose::Sensing)));
        for other in [
            stream(0, 2, 3, Purpose::Sensing),
            stream(1, 3, 3, Purpose::Sensing),
            stream(1, 2, 4, Purpose::Sensing),
            stream(1, 2, 3, Purpose::Actuation),
        ] {
            assert_ne!(a, normal(&mut other.clone()));
        }
        let mut r = stream(1, 2, 3, Purpose::Gain);
        assert_eq!(noise(&mut r, 0.0), Vec2::zeros());
        assert!(!happens(&mut r, 0.0));
        assert!(happens(&mut r, 1.0));
    }
}
