//! The link weights `w_ij` of (2.18)-(2.20) and Theorem 2.2.

use std::collections::BTreeMap;
use tether_common::AgentId;

/// The weight a neighbour gets when it enters `N_i^sigma`, or comes back into it after its
/// link was deactivated (reading-note ambiguities 11-12). The weights are then renormalised.
pub const INITIAL_WEIGHT: f64 = 1.0;

/// A follower's weights over its active neighbours `N_i^sigma`. Invariants after every
/// [`Weights::update`]: one weight per active neighbour, each in `[0, |N_i^sigma|]`
/// (Theorem 2.2), summing to `|N_i^sigma|` (2.20).
#[derive(Debug, Clone, Default)]
pub struct Weights {
    w: BTreeMap<AgentId, f64>,
}

impl Weights {
    /// One step of (2.18)-(2.19) for the active neighbours `active` (by increasing id), of
    /// which `movers` moved away at the last step. A neighbour that left is dropped, a new one
    /// enters at [`INITIAL_WEIGHT`]. Each mover `j` gets `(w_ii - 1)/w_ii` (2.18) and every
    /// other neighbour loses `1/w_ii` (2.19), with `w_ii = |N_i^sigma|`; several movers' increments
    /// are summed, then the weights are clamped to `[0, |N_i^sigma|]` and renormalised to sum
    /// `|N_i^sigma|` (decision 2 in docs/decisions.md).
    pub fn update(&mut self, active: &[AgentId], movers: &[AgentId]) {
        let n = active.len() as f64;
        self.w = active
            .iter()
            .map(|&id| (id, self.w.get(&id).copied().unwrap_or(INITIAL_WEIGHT)))
            .collect();
        self.renormalise(n);
        if active.len() < 2 || movers.is_empty() {
            return;
        }
        let w_ii = n; // (2.20)
        let moving = movers.iter().filter(|id| self.w.contains_key(id)).count() as f64;
        for (id, w) in self.w.iter_mut() {
            let own = if movers.contains(id) {
                (w_ii - 1.0) / w_ii + 1.0 / w_ii
            } else {
                0.0
            };
            // (2.18) for itself when it moved, (2.19) for every other mover.
            *w = (*w + own - moving / w_ii).clamp(0.0, n);
        }
        self.renormalise(n);
    }

    fn renormalise(&mut self, n: f64) {
        let sum: f64 = self.w.values().sum();
        if sum > 0.0 && sum.is_finite() {
            self.w.values_mut().for_each(|w| *w *= n / sum);
        } else {
            self.w.values_mut().for_each(|w| *w = INITIAL_WEIGHT);
        }
    }

    /// The weight of an active neighbour (0 for any other agent).
    pub fn get(&self, id: AgentId) -> f64 {
        self.w.get(&id).copied().unwrap_or(0.0)
    }

    /// The weights by increasing id.
    pub fn iter(&self) -> impl Iterator<Item = (AgentId, f64)> + '_ {
        self.w.iter().map(|(&id, &w)| (id, w))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sum(w: &Weights) -> f64 {
        w.iter().map(|(_, w)| w).sum()
    }

    #[test]
    fn one_mover_takes_weight_from_the_others_and_the_sum_stays() {
        let mut w = Weights::default();
        w.update(&[1, 2, 3], &[]);
        assert_eq!(
            w.iter().collect::<Vec<_>>(),
            vec![(1, 1.0), (2, 1.0), (3, 1.0)]
        );
        w.update(&[1, 2, 3], &[3]);
        // (2.18): 1 + 2/3, (2.19): 1 - 1/3.
        assert!((w.get(3) - 5.0 / 3.0).abs() < 1e-12);
        assert!((w.get(1) - 2.0 / 3.0).abs() < 1e-12);
        assert!((sum(&w) - 3.0).abs() < 1e-12);
        // Keeps moving: saturates at |N| with the others at 0 (Theorem 2.2 bounds).
        for _ in 0..5 {
            w.update(&[1, 2, 3], &[3]);
        }
        assert!((w.get(3) - 3.0).abs() < 1e-12);
        assert_eq!(w.get(1), 0.0);
        assert!(w.iter().all(|(_, x)| (0.0..=3.0).contains(&x)));
    }

    #[test]
    fn movers_cancel_entering_and_leaving_neighbours_renormalise() {
        let mut w = Weights::default();
        w.update(&[1, 2], &[]);
        w.update(&[1, 2], &[1, 2]);
        assert_eq!(w.iter().collect::<Vec<_>>(), vec![(1, 1.0), (2, 1.0)]);
        w.update(&[1, 2], &[2]);
        assert!((w.get(2) - 1.5).abs() < 1e-12);
        // Agent 1 leaves, agent 4 enters at 1: {2: 1.5, 4: 1} renormalised to sum 2.
        w.update(&[2, 4], &[]);
        assert!((w.get(2) - 1.2).abs() < 1e-12 && (w.get(4) - 0.8).abs() < 1e-12);
        assert_eq!(w.get(1), 0.0);
        // A lone neighbour always has weight 1.
        w.update(&[4], &[4]);
        assert_eq!(w.iter().collect::<Vec<_>>(), vec![(4, 1.0)]);
        w.update(&[], &[]);
        assert_eq!(w.iter().count(), 0);
    }
}
