//! What a follower carries from one step to the next, whatever its controller: the history
//! of its view (Assumption 2.3) and its link weights (2.18)-(2.20).

use crate::history::History;
use crate::neighbours::Neighbourhood;
use crate::weights::Weights;
use tether_common::{AgentId, Params, View};

/// A follower's memory between steps.
#[derive(Debug, Clone, Default)]
pub struct FollowerState {
    /// Its own position (odometry) and where it saw the others.
    pub history: History,
    /// The weights `w_ij` of its active links (2.18)-(2.20).
    pub weights: Weights,
}

impl FollowerState {
    /// Takes one view in: the odometry into the history, the neighbour sets and the triplet
    /// rules (2.8)-(2.15), then the weights of the active links (2.18)-(2.20) from who moved
    /// away (decision 2 in docs/decisions.md). Returns the view's neighbourhood; call
    /// [`Self::remember`] once the step is decided.
    pub fn observe(&mut self, view: &View, params: &Params) -> Neighbourhood {
        self.history.advance(view.odometry);
        let hood = Neighbourhood::classify(&view.agents, params);
        let active: Vec<AgentId> = hood.active.iter().map(|a| a.id).collect();
        let movers: Vec<AgentId> = hood
            .active
            .iter()
            .filter(|a| self.history.moved_away(a.id, a.offset))
            .map(|a| a.id)
            .collect();
        self.weights.update(&active, &movers);
        hood
    }

    /// Stores this step's sensed agents as the next step's history.
    pub fn remember(&mut self, hood: &Neighbourhood) {
        self.history.remember(&hood.sensed);
    }
}
