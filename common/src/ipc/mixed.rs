//! The world's end of a run whose agents come some over iceoryx2 (this host), some over
//! Zenoh (its remote ids): [`Mixed`] sends each view by its agent's transport and collects
//! from both.
//!
//! Collecting waits on iceoryx2 for the local ids first, then on Zenoh for the remote ones,
//! with the same deadline. Both sides queue what arrives while the world sleeps on the
//! other (iceoryx2 in its subscriber's buffer, Zenoh in its callback's queue), so nothing is
//! lost and the wait ends when the last input of either side is in: each wait sleeps
//! ([`WorldEnd::collect`] of each end), and one run never spins.

use super::iceoryx2::Iceoryx2World;
use super::zenoh::world_end::ZenohWorld;
use super::zenoh::ZenohSettings;
use crate::ipc::error::{CreateError, StepError};
use crate::ipc::run_config::RunConfig;
use crate::ipc::transport::{Awaited, Inbox, Liveness, WorldEnd};
use crate::view::{AgentId, View};
use std::collections::BTreeSet;
use std::time::{Duration, Instant};

/// The agents of a run that come over Zenoh, and where the world listens for them.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Remote {
    /// The world's endpoint and Zenoh configuration file.
    pub settings: ZenohSettings,
    /// Their ids (`None`: every agent).
    pub ids: Option<BTreeSet<AgentId>>,
}

impl Remote {
    /// The remote ids of a run of `n` agents; an id outside 1..=n is an error.
    pub fn ids(&self, n: usize) -> Result<BTreeSet<AgentId>, CreateError> {
        match &self.ids {
            None => Ok((1..=n as AgentId).collect()),
            Some(ids) => match ids.iter().find(|&&id| id == 0 || id as usize > n) {
                Some(&id) => Err(CreateError::NoSuchRemote { id, agents: n }),
                None => Ok(ids.clone()),
            },
        }
    }
}

/// Prepares the machine for run `run_config` and creates its world's end: over iceoryx2
/// only ([`Iceoryx2World::open`]) without `remote`, else [`Mixed`].
pub fn open_world(
    run_config: &RunConfig,
    remote: Option<&Remote>,
) -> Result<Box<dyn WorldEnd>, CreateError> {
    let local = Iceoryx2World::open(run_config)?;
    let Some(remote) = remote else {
        return Ok(local);
    };
    let ids = remote.ids(run_config.briefing.agents)?;
    let zenoh = ZenohWorld::create(run_config, &remote.settings, &ids)?;
    Ok(Box::new(Mixed {
        local,
        zenoh: Box::new(zenoh),
        remote: ids,
    }))
}

/// The world's end of a run with remote agents.
pub struct Mixed {
    local: Box<dyn WorldEnd>,
    zenoh: Box<ZenohWorld>,
    remote: BTreeSet<AgentId>,
}

impl Mixed {
    fn end(&self, id: AgentId) -> &dyn WorldEnd {
        if self.remote.contains(&id) {
            &*self.zenoh
        } else {
            &*self.local
        }
    }
}

impl WorldEnd for Mixed {
    fn agents(&self) -> usize {
        self.local.agents()
    }

    fn send_view(&self, view: &View) -> Result<u64, StepError> {
        self.end(view.agent).send_view(view)
    }

    fn send_stop(&self, id: AgentId) -> Result<(), StepError> {
        self.end(id).send_stop(id)
    }

    fn collect(
        &self,
        wanted: &[AgentId],
        awaited: Awaited,
        within: Duration,
        alive: &mut dyn FnMut(AgentId) -> bool,
    ) -> Result<Vec<Inbox>, StepError> {
        let until = Instant::now() + within;
        let (remote, local): (Vec<AgentId>, Vec<AgentId>) = wanted
            .iter()
            .copied()
            .partition(|&id| self.remote.contains(&id));
        let mut near = self
            .local
            .collect(&local, awaited, within, alive)?
            .into_iter();
        let left = until.saturating_duration_since(Instant::now());
        let mut far = self
            .zenoh
            .collect(&remote, awaited, left, alive)?
            .into_iter();
        Ok(wanted
            .iter()
            .map(|id| {
                let side = if self.remote.contains(id) {
                    &mut far
                } else {
                    &mut near
                };
                side.next().expect("one inbox per id")
            })
            .collect())
    }

    fn stray(&self) -> u64 {
        self.zenoh.stray()
    }

    fn liveness(&self, id: AgentId) -> Liveness {
        self.end(id).liveness(id)
    }

    fn close(self: Box<Self>) {
        let Self { local, zenoh, .. } = *self;
        zenoh.close();
        local.close();
    }
}
