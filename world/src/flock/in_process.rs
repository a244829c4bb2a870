//! [`InProcess`]: every controller called directly inside the world process, the reference
//! the processes runtime must match byte for byte. With more than one thread, the views of
//! one simultaneous step are decided in parallel (rayon), each by its own agent's
//! controller, and the replies come back in the views' order: the same decisions, the same
//! trajectory, whatever the number of threads.

use super::Flock;
use crate::report::{AgentFault, FaultAction, Hops, Reply};
use rayon::prelude::*;
use tether_agent::BuildError;
use tether_common::ipc::monotonic_ns;
use tether_common::plan::{Detection, FaultKind};
use tether_common::{AgentId, Answer, Briefing, Controller, View};

/// Controllers given in place of the built ones, by agent id.
pub type Custom = std::collections::BTreeMap<AgentId, Box<dyn Controller>>;

/// The controllers of a run, called directly: the in-process engine.
pub struct InProcess {
    controllers: Vec<Box<dyn Controller>>,
    hops: Vec<Hops>,
    /// The threads a step's views are decided on; `None`: the calling thread alone.
    pool: Option<rayon::ThreadPool>,
}

/// Why the engine's threads could not be started.
#[derive(Debug, thiserror::Error)]
#[error("--threads {threads}: could not start the in-process engine's threads: {message}")]
pub struct ThreadsError {
    /// The number of threads asked for.
    pub threads: usize,
    /// What rayon said.
    pub message: String,
}

impl InProcess {
    /// Every agent of `briefing`, built as the agent processes build theirs: followers
    /// 1..N-1 by [`tether_agent::build`], the leader N by [`tether_leader::build`]. They
    /// decide on the calling thread (see [`Self::with_threads`]).
    pub fn new(briefing: &Briefing) -> Result<Self, BuildError> {
        Self::with_controllers(briefing, Custom::new())
    }

    /// The same, with the controllers of `custom` in place of the built ones for their ids
    /// (a Python controller, say); ids beyond the flock are ignored.
    pub fn with_controllers(briefing: &Briefing, mut custom: Custom) -> Result<Self, BuildError> {
        let controllers = (1..=briefing.agents as AgentId)
            .map(|id| {
                if let Some(c) = custom.remove(&id) {
                    Ok(c)
                } else if id == briefing.leader() {
                    Ok(tether_leader::build(briefing))
                } else {
                    tether_agent::build(id, briefing)
                }
            })
            .collect::<Result<_, _>>()?;
        Ok(Self {
            controllers,
            hops: Vec::new(),
            pool: None,
        })
    }

    /// The same engine deciding a step's views on `threads` threads of its own (1 or 0:
    /// the calling thread alone, as [`Self::new`]).
    pub fn with_threads(mut self, threads: usize) -> Result<Self, ThreadsError> {
        self.pool = if threads > 1 {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .thread_name(|k| format!("tether-inprocess-{k}"))
                .build()
                .map_err(|e| ThreadsError {
                    threads,
                    message: e.to_string(),
                })?;
            Some(pool)
        } else {
            None
        };
        Ok(self)
    }

    /// The number of threads a step's views are decided on.
    pub fn threads(&self) -> usize {
        self.pool.as_ref().map_or(1, |p| p.current_num_threads())
    }
}

/// One controller's decision on `view`, with its stamps. No transport: sent = received =
/// solve start, solve end = sent back = received.
fn decide_one(controller: &mut dyn Controller, view: &View) -> (Answer, Hops) {
    let start = monotonic_ns();
    let d = controller.try_decide(view);
    let end = monotonic_ns();
    let hops = Hops {
        agent: view.agent,
        step: view.step,
        ns: [start, start, start, end, end, end],
    };
    (d, hops)
}

impl Flock for InProcess {
    fn decide(&mut self, views: &[View]) -> Vec<Reply> {
        let done: Vec<(Answer, Hops)> = match &self.pool {
            Some(pool) if views.len() > 1 => {
                // each view's own controller, borrowed once: a view naming an agent twice
                // or none is decided on this thread, in order, afterwards
                let mut slots: Vec<Option<&mut Box<dyn Controller>>> =
                    self.controllers.iter_mut().map(Some).collect();
                let work: Vec<Option<(&View, &mut Box<dyn Controller>)>> = views
                    .iter()
                    .map(|v| {
                        let slot = slots.get_mut((v.agent as usize).wrapping_sub(1))?;
                        slot.take().map(|c| (v, c))
                    })
                    .collect();
                let parallel: Vec<Option<(Answer, Hops)>> = pool.install(|| {
                    work.into_par_iter()
                        .map(|w| w.map(|(v, c)| decide_one(c.as_mut(), v)))
                        .collect()
                });
                parallel
                    .into_iter()
                    .zip(views)
                    .map(|(d, v)| {
                        d.unwrap_or_else(|| {
                            decide_one(self.controllers[v.agent as usize - 1].as_mut(), v)
                        })
                    })
                    .collect()
            }
            _ => views
                .iter()
                .map(|v| decide_one(self.controllers[v.agent as usize - 1].as_mut(), v))
                .collect(),
        };
        done.into_iter()
            .map(|(d, hops)| {
                self.hops.push(hops);
                d.map_err(|failure| {
                    AgentFault::new(
                        FaultKind::InvalidInput,
                        failure.to_string(),
                        Detection::InputCheck,
                        FaultAction::Skip,
                    )
                })
            })
            .collect()
    }

    fn take_hops(&mut self) -> Vec<Hops> {
        std::mem::take(&mut self.hops)
    }
}
