//! A step of the agent processes, as the world loop asks for it: the [`Flock`] and
//! [`Pipelined`] faces of [`Processes`] (the step's planned faults, each view sent, the
//! replies gathered by the deadline) and the reply of one agent from what came for it.

use super::{liveness, Processes};
use crate::flock::{Flock, Pipelined};
use crate::report::{AgentFault, Event, FaultAction, Hops, PaceRow, Reply};
use tether_common::ipc::{Awaited, Inbox, Liveness};
use tether_common::plan::{Detection, FaultKind, Injection};
use tether_common::{AgentId, View};

impl Flock for Processes {
    fn take_hops(&mut self) -> Vec<Hops> {
        std::mem::take(&mut self.hops)
    }

    fn take_events(&mut self) -> Vec<Event> {
        std::mem::take(&mut self.events)
    }

    fn take_pacing(&mut self) -> Vec<PaceRow> {
        self.paced
            .as_mut()
            .map_or_else(Vec::new, |p| p.ledger.take_rows())
    }

    fn decide(&mut self, views: &[View]) -> Vec<Reply> {
        let ids: Vec<AgentId> = views.iter().map(|v| v.agent).collect();
        self.begin(views.first().map_or(0, |v| v.step), &ids);
        for v in views {
            self.post(v);
        }
        self.gather()
    }

    fn pipelined(&mut self) -> Option<&mut dyn Pipelined> {
        Some(self)
    }
}

impl Pipelined for Processes {
    fn begin(&mut self, step: u64, ids: &[AgentId]) {
        self.step = step;
        if let Some(p) = &mut self.paced {
            p.begin();
        }
        if step == 0 {
            for s in &self.briefing.plan.slow {
                self.events.push(Event::Injected {
                    step,
                    agent: s.agent,
                    fault: Injection::Slow,
                });
            }
        }
        self.asked.clear();
        self.ids.clear();
        self.ids.extend_from_slice(ids);
        let kills: Vec<AgentId> = self
            .briefing
            .plan
            .kills
            .iter()
            .filter(|k| k.step == step && !self.dead.contains(&k.agent) && ids.contains(&k.agent))
            .map(|k| k.agent)
            .collect();
        for id in kills {
            self.events.push(Event::Injected {
                step,
                agent: id,
                fault: Injection::Kill,
            });
            self.kill(id);
        }
        for plan in self
            .briefing
            .plan
            .faults
            .iter()
            .filter(|p| p.step == step && ids.contains(&p.agent))
        {
            if !self.dead.contains(&plan.agent) {
                self.events.push(Event::Injected {
                    step,
                    agent: plan.agent,
                    fault: plan.kind.injection(),
                });
            }
        }
    }

    fn post(&mut self, v: &View) {
        if self.dead.contains(&v.agent) {
            return;
        }
        // paced, an agent still deciding on an older view is not sent this one
        if let Some(p) = &mut self.paced {
            if !p.ledger.send(v.agent, v.step) {
                return;
            }
        }
        if self.briefing.plan.restart_hold().is_some() {
            self.told.entry(v.agent).or_default().push(v.clone());
        }
        let sent = {
            let _publish = tracing::trace_span!("publish_view", agent = v.agent).entered();
            self.link()
                .send_view(v)
                .map_err(|e| tracing::warn!(agent = v.agent, error = %e, "view not sent"))
                .ok()
        };
        if let Some(p) = &mut self.paced {
            p.ledger.sent_at(v.agent, sent);
        }
        self.asked.push((v.agent, sent));
    }

    fn gather(&mut self) -> Vec<Reply> {
        if self.paced.is_some() {
            return self.gather_paced();
        }
        let step = self.step;
        let asked = std::mem::take(&mut self.asked);
        let wanted: Vec<AgentId> = asked.iter().map(|&(id, _)| id).collect();
        let got = {
            let _collect = tracing::trace_span!("collect_inputs", step).entered();
            let (link, children) = (
                self.link.as_deref().expect("the link lives until shutdown"),
                &mut self.children,
            );
            let mut alive = |id: AgentId| liveness(children, link, id).alive;
            let deadline = self.briefing.plan.deadline();
            link.collect(&wanted, Awaited::Input(step), deadline, &mut alive)
        };
        let ids = std::mem::take(&mut self.ids);
        let got = match got {
            Ok(g) => g,
            Err(e) => {
                let fault = super::ipc_fault(&e);
                self.asked = asked;
                self.ids = ids;
                return self.ids.iter().map(|_| Err(fault.clone())).collect();
            }
        };
        let mut answers = std::collections::BTreeMap::new();
        for (&(id, sent), inbox) in asked.iter().zip(got) {
            answers.insert(id, self.reply(id, step, sent, inbox));
        }
        let replies = ids
            .iter()
            .map(|id| {
                answers
                    .remove(id)
                    .unwrap_or_else(|| Err(AgentFault::frozen()))
            })
            .collect();
        self.note_stray(step);
        // (the buffers go back for the next step)
        self.asked = asked;
        self.ids = ids;
        replies
    }
}

impl Processes {
    /// Agent `id`'s reply at step `step` from what came for it (`inbox`; its view sent at
    /// `sent`): its decision, or the fault of an invalid input, a dead process or a missed
    /// deadline.
    pub(super) fn reply(
        &mut self,
        id: AgentId,
        step: u64,
        sent: Option<u64>,
        inbox: Inbox,
    ) -> Reply {
        match self.take_input(id, step, sent, inbox) {
            Some(Ok(d)) => {
                if self.rejoining.remove(&id) {
                    self.events.push(Event::Rejoined { step, agent: id });
                }
                Ok(d)
            }
            Some(Err(e)) => Err(AgentFault::new(
                FaultKind::InvalidInput,
                e.to_string(),
                Detection::InputCheck,
                FaultAction::Skip,
            )),
            None => match self.liveness(id) {
                Liveness {
                    alive: false,
                    detected_by,
                    ..
                } => self.bury(id, step, detected_by),
                Liveness { alive: true, .. } => Err(AgentFault::new(
                    FaultKind::MissedDeadline,
                    format!(
                        "no input within {} ms",
                        self.briefing.plan.deadline().as_millis()
                    ),
                    Detection::Deadline,
                    FaultAction::Skip,
                )),
            },
        }
    }
}
