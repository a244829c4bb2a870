//! Inputs as imperfect motors apply them: each agent's gain error, drawn once, and noise on
//! every applied input ([`Purpose::Gain`], [`Purpose::Actuation`]).

use super::draw::{noise, normal, stream, Purpose};
use super::ActuationNoise;
use tether_common::{AgentId, Vec2};

/// The motors of a flock: the gain of each agent (index = id - 1) and the noise to add.
#[derive(Debug, Clone, PartialEq)]
pub struct Motors {
    noise: ActuationNoise,
    seed: u64,
    gains: Vec<f64>,
}

impl Motors {
    /// The motors of `agents` agents under `noise`, their gains drawn from `seed`.
    pub fn new(noise: ActuationNoise, seed: u64, agents: usize) -> Self {
        let gains = (1..=agents as AgentId)
            .map(|id| {
                if noise.gain_sigma == 0.0 {
                    return 1.0;
                }
                1.0 + noise.gain_sigma * normal(&mut stream(seed, id, 0, Purpose::Gain))
            })
            .collect();
        Self { noise, seed, gains }
    }

    /// What agent `id`'s motors apply at `step` when it commanded `u` (a displacement under
    /// `single`, a body's control otherwise): `g_i u + n`, `u` exactly when they are perfect.
    pub fn applied(&self, id: AgentId, step: u64, u: Vec2) -> Vec2 {
        if self.noise.is_perfect() {
            return u;
        }
        let mut rng = stream(self.seed, id, step, Purpose::Actuation);
        u * self.gains[id as usize - 1] + noise(&mut rng, self.noise.input_sigma)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn perfect_motors_apply_the_input_bit_for_bit() {
        let u = Vec2::new(-0.0, 0.1);
        let m = Motors::new(ActuationNoise::default(), 3, 5);
        assert_eq!(m.applied(2, 9, u).x.to_bits(), (-0.0f64).to_bits());
        let noisy = ActuationNoise {
            input_sigma: 0.01,
            gain_sigma: 0.1,
        };
        let m = Motors::new(noisy, 3, 5);
        assert_ne!(m.applied(2, 9, u), u);
        assert_eq!(
            m.applied(2, 9, u),
            Motors::new(noisy, 3, 5).applied(2, 9, u)
        );
    }
}
