//! What a follower remembers between steps (Assumption 2.3): its own position in an internal
//! frame of its own (the sum of its odometry) and where each agent it sensed was at the
//! previous step, in that frame. A window of one step (decision 2 in docs/decisions.md,
//! reading-note ambiguity 10).

use std::collections::BTreeMap;
use tether_common::{AgentId, SensedAgent, Vec2};

/// The follower's memory. The internal frame's origin is where the follower first saw the
/// world; nothing in it is ground truth.
#[derive(Debug, Clone, Default)]
pub struct History {
    position: Vec2,
    previous: Option<Snapshot>,
}

#[derive(Debug, Clone)]
struct Snapshot {
    own: Vec2,
    agents: BTreeMap<AgentId, Vec2>,
}

impl History {
    /// Moves the follower's own position by this step's odometry, `x_i(k) - x_i(k-1)`.
    pub fn advance(&mut self, odometry: Vec2) {
        if odometry.iter().all(|c| c.is_finite()) {
            self.position += odometry;
        }
    }

    /// The follower's position in its internal frame.
    pub fn position(&self) -> Vec2 {
        self.position
    }

    /// Where agent `id` was at the previous step, in the internal frame, if it was sensed.
    pub fn previous(&self, id: AgentId) -> Option<Vec2> {
        self.previous.as_ref()?.agents.get(&id).copied()
    }

    /// Agent `id`'s own displacement over the last step, `x_j(k) - x_j(k-1)`, from its offset
    /// now; `None` if it was not sensed at the previous step.
    pub fn displacement(&self, id: AgentId, offset: Vec2) -> Option<Vec2> {
        Some(self.position + offset - self.previous(id)?)
    }

    /// The weight trigger of (2.18) as decision 2 in docs/decisions.md reads it: agent `j`
    /// moved away from this follower when its own last displacement points away from where
    /// the follower was, `(x_j(k) - x_j(k-1)) . (x_j(k-1) - x_i(k-1)) > 0`.
    pub fn moved_away(&self, id: AgentId, offset: Vec2) -> bool {
        let Some(snapshot) = &self.previous else {
            return false;
        };
        let Some(before) = snapshot.agents.get(&id) else {
            return false;
        };
        let moved = self.position + offset - before;
        moved.dot(&(before - snapshot.own)) > 0.0
    }

    /// Stores this step's sensed agents as the previous step of the next one.
    pub fn remember(&mut self, agents: &[SensedAgent]) {
        let agents = agents
            .iter()
            .map(|a| (a.id, self.position + a.offset))
            .collect();
        self.previous = Some(Snapshot {
            own: self.position,
            agents,
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sensed(id: AgentId, x: f64, y: f64) -> SensedAgent {
        SensedAgent {
            id,
            offset: Vec2::new(x, y),
        }
    }

    #[test]
    fn trigger_is_the_neighbours_own_motion_not_the_distance() {
        let mut h = History::default();
        h.remember(&[sensed(2, 1.0, 0.0)]);
        // The follower moved towards agent 2 by 0.3 while agent 2 moved away by 0.1: the
        // distance shrank, yet agent 2 moved away (decision 2).
        h.advance(Vec2::new(0.3, 0.0));
        assert!(h.moved_away(2, Vec2::new(0.8, 0.0)));
        let d = h.displacement(2, Vec2::new(0.8, 0.0)).unwrap();
        assert!((d - Vec2::new(0.1, 0.0)).norm() < 1e-12);
        // Agent 2 stepped sideways only: not away.
        assert!(!h.moved_away(2, Vec2::new(0.7, 0.1)));
        // Agent 2 came back towards where the follower was.
        assert!(!h.moved_away(2, Vec2::new(0.6, 0.0)));
        // An agent not seen before has no history.
        assert!(!h.moved_away(3, Vec2::new(0.5, 0.0)));
        assert_eq!(h.displacement(3, Vec2::new(0.5, 0.0)), None);
    }
}
