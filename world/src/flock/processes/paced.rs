//! A paced step of the agent processes (`--pace-ms`): the world takes what came by the
//! tick and goes on ([`Ledger`] decides what each agent gets), then waits for the tick
//! itself, asleep, if every answer came early.

use super::Processes;
use crate::flock::pace::Ledger;
use crate::report::{AgentFault, Reply};
use std::collections::BTreeMap;
use std::time::Instant;
use tether_common::ipc::{Awaited, Inbox, Liveness};
use tether_common::plan::Pace;
use tether_common::AgentId;

/// A paced run's clock and ledger.
pub(super) struct Paced {
    pace: Pace,
    /// When step 0 began: tick k is `start + (k + 1) * pace`.
    start: Option<Instant>,
    pub(super) ledger: Ledger,
}

impl Paced {
    /// The clock of `pace` for `agents` agents, started at the first step.
    pub(super) fn new(pace: Pace, agents: usize) -> Self {
        Self {
            pace,
            start: None,
            ledger: Ledger::new(agents, pace.late),
        }
    }

    /// Starts the clock, at the first step begun.
    pub(super) fn begin(&mut self) {
        self.start.get_or_insert_with(Instant::now);
    }

    /// The tick at which step `step`'s inputs are applied.
    fn tick(&self, step: u64) -> Instant {
        let start = self.start.expect("the clock starts at the first step");
        start + self.pace.period() * (step as u32).saturating_add(1)
    }
}

impl Processes {
    /// The replies of a paced step: each agent's answer that came by the tick, whatever
    /// view it answers, else what a late agent gets; then a sleep until the tick.
    pub(super) fn gather_paced(&mut self) -> Vec<Reply> {
        let step = self.step;
        let ids = std::mem::take(&mut self.ids);
        self.asked.clear();
        let paced = self.paced.as_ref().expect("a paced run");
        let tick = paced.tick(step);
        // the agents deciding, by the step of the view they decide on
        let mut by_view: BTreeMap<u64, Vec<AgentId>> = BTreeMap::new();
        for &id in ids.iter().filter(|id| !self.dead.contains(id)) {
            if let Some((view, _)) = paced.ledger.outstanding(id) {
                by_view.entry(view).or_default().push(id);
            }
        }
        let mut answers: BTreeMap<AgentId, Reply> = BTreeMap::new();
        for (view, wanted) in by_view {
            let within = tick.saturating_duration_since(Instant::now());
            let got = {
                let (link, children) = (
                    self.link.as_deref().expect("the link lives until shutdown"),
                    &mut self.children,
                );
                let mut alive = |id: AgentId| super::liveness(children, link, id).alive;
                link.collect(&wanted, Awaited::Input(view), within, &mut alive)
            };
            match got {
                Ok(got) => {
                    for (&id, inbox) in wanted.iter().zip(got) {
                        if let Some(reply) = self.paced_reply(id, view, inbox) {
                            answers.insert(id, reply);
                        }
                    }
                }
                Err(e) => {
                    let fault = super::ipc_fault(&e);
                    answers.extend(wanted.iter().map(|&id| (id, Err(fault.clone()))));
                }
            }
        }
        let replies = ids
            .iter()
            .map(|&id| {
                let answer = if self.dead.contains(&id) {
                    Some(
                        answers
                            .remove(&id)
                            .unwrap_or_else(|| Err(AgentFault::frozen())),
                    )
                } else {
                    answers.remove(&id)
                };
                let ledger = &mut self.paced.as_mut().expect("a paced run").ledger;
                ledger.settle(id, answer)
            })
            .collect();
        self.note_stray(step);
        self.ids = ids;
        // the world advances on the clock, not sooner
        if let Some(rest) = tick.checked_duration_since(Instant::now()) {
            std::thread::sleep(rest);
        }
        replies
    }

    /// Agent `id`'s answer to its view of step `view`, from `inbox`: its reply if it came
    /// or its process died (the policy's), `None` if it is alive and still deciding.
    fn paced_reply(&mut self, id: AgentId, view: u64, inbox: Inbox) -> Option<Reply> {
        if inbox.input.is_some() {
            let sent = self
                .paced
                .as_ref()
                .and_then(|p| p.ledger.outstanding(id)?.1);
            return Some(self.reply(id, view, sent, inbox));
        }
        self.note_refusals(self.step, id, &inbox);
        match self.liveness(id) {
            Liveness {
                alive: false,
                detected_by,
                ..
            } => Some(self.bury(id, self.step, detected_by)),
            Liveness { alive: true, .. } => None,
        }
    }
}
