//! The replay of a paced run (`--pace-ms`): its agents decide in-process, on the views and
//! at the ticks its `pacing.csv` records, so the run comes out again without a clock. The
//! same [`Ledger`] as the paced processes decides what each tick applies.

use super::pace::Ledger;
use super::Flock;
use crate::report::{AgentFault, FaultAction, Hops, PaceRow, Reply};
use std::collections::BTreeMap;
use tether_common::plan::{Detection, FaultKind, Late};
use tether_common::{AgentId, View};

/// A flock (in-process) played to a paced run's record.
pub struct Scripted {
    inner: Box<dyn Flock>,
    /// The record's rows, by step, then by agent.
    rows: BTreeMap<u64, BTreeMap<AgentId, PaceRow>>,
    ledger: Ledger,
    /// Answers decided and not yet applied, by agent.
    pending: BTreeMap<AgentId, Reply>,
}

impl Scripted {
    /// `inner` playing the record `rows` (`pacing.csv`, as `(step, row)`) of a run of
    /// `agents` agents under `late`.
    pub fn new(
        inner: Box<dyn Flock>,
        rows: Vec<(u64, PaceRow)>,
        agents: usize,
        late: Late,
    ) -> Self {
        let mut by_step: BTreeMap<u64, BTreeMap<AgentId, PaceRow>> = BTreeMap::new();
        for (step, row) in rows {
            by_step.entry(step).or_default().insert(row.agent, row);
        }
        Self {
            inner,
            rows: by_step,
            ledger: Ledger::new(agents, late),
            pending: BTreeMap::new(),
        }
    }

    fn row(&self, step: u64, id: AgentId) -> Option<PaceRow> {
        self.rows.get(&step).and_then(|r| r.get(&id)).copied()
    }
}

impl Flock for Scripted {
    fn decide(&mut self, views: &[View]) -> Vec<Reply> {
        let step = views.first().map_or(0, |v| v.step);
        let sent: Vec<View> = views
            .iter()
            .filter(|v| self.row(step, v.agent).is_some_and(|r| r.sent))
            .cloned()
            .collect();
        for v in &sent {
            self.ledger.send(v.agent, step);
        }
        for (v, reply) in sent.iter().zip(self.inner.decide(&sent)) {
            self.pending.insert(v.agent, reply);
        }
        views
            .iter()
            .map(|v| {
                let answered = self
                    .row(step, v.agent)
                    .filter(|r| r.late.is_none() && r.view.is_some())
                    .map(|_| {
                        self.pending.remove(&v.agent).unwrap_or_else(|| {
                            Err(AgentFault::new(
                                FaultKind::NoReply,
                                format!("pacing.csv applies an answer of agent {} at step {step} to a view it was never sent", v.agent),
                                Detection::Flock,
                                FaultAction::Skip,
                            ))
                        })
                    });
                self.ledger.settle(v.agent, answered)
            })
            .collect()
    }

    fn take_hops(&mut self) -> Vec<Hops> {
        self.inner.take_hops()
    }

    fn take_pacing(&mut self) -> Vec<PaceRow> {
        self.ledger.take_rows()
    }
}
