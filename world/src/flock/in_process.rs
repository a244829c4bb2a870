//! [`InProcess`]: every controller called directly inside the world process, the reference
//! the processes runtime must match byte for byte.

use super::{Flock, Hops, Reply};
use tether_agent::BuildError;
use tether_common::ipc::monotonic_ns;
use tether_common::{AgentId, Briefing, Controller, View};

/// The controllers of a run, called directly: the in-process engine.
pub struct InProcess {
    controllers: Vec<Box<dyn Controller>>,
    hops: Vec<Hops>,
}

impl InProcess {
    /// Every agent of `briefing`, built as the agent processes build theirs: followers
    /// 1..N-1 by [`tether_agent::build`], the leader N by [`tether_leader::build`].
    pub fn new(briefing: &Briefing) -> Result<Self, BuildError> {
        let controllers = (1..=briefing.agents as AgentId)
            .map(|id| {
                if id == briefing.leader() {
                    Ok(tether_leader::build(briefing))
                } else {
                    tether_agent::build(id, briefing)
                }
            })
            .collect::<Result<_, _>>()?;
        Ok(Self {
            controllers,
            hops: Vec::new(),
        })
    }
}

impl Flock for InProcess {
    fn decide(&mut self, views: &[View]) -> Vec<Reply> {
        views
            .iter()
            .map(|v| {
                // No transport: sent = received = solve start, solve end = sent back = received.
                let start = monotonic_ns();
                let d = self.controllers[v.agent as usize - 1].decide(v);
                let end = monotonic_ns();
                self.hops.push(Hops {
                    agent: v.agent,
                    step: v.step,
                    ns: [start, start, start, end, end, end],
                });
                Ok(d)
            })
            .collect()
    }

    fn take_hops(&mut self) -> Vec<Hops> {
        std::mem::take(&mut self.hops)
    }
}
