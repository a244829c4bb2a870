//! The bookkeeping of a paced run (`--pace-ms`, `--late`), shared by the paced processes and
//! the replay of a paced run ([`super::script`]), so both apply the same answers at the
//! same ticks:
//!
//! - an agent is sent a step's view only once it has answered its previous one (one view
//!   outstanding at a time: a slow agent decides on the newest view when it is free);
//! - at the tick, an answer that came is applied, whatever step its view was of (its age is
//!   the tick's step minus that step);
//! - an agent that has not answered applies its last applied input again (`hold`) or none
//!   (`stop`), with the status `late_hold` or `late_stop`;
//! - each tick of each agent is a [`PaceRow`] of `pacing.csv`.

use crate::report::{PaceRow, Reply};
use tether_common::plan::Late;
use tether_common::{AgentId, Decision, SolveStatus, Vec2};

/// Each agent's outstanding view and last applied decision, and this tick's rows.
#[derive(Debug, Clone)]
pub struct Ledger {
    late: Late,
    /// The step of the view each agent is deciding on, with its send time (ns), if any.
    outstanding: Vec<Option<(u64, Option<u64>)>>,
    /// Each agent's last applied decision and the step of its view.
    applied: Vec<Option<(Decision, u64)>>,
    /// This tick's sends, by agent index.
    sent: Vec<bool>,
    rows: Vec<PaceRow>,
}

impl Ledger {
    /// A ledger for `agents` agents, none of them busy.
    pub fn new(agents: usize, late: Late) -> Self {
        Self {
            late,
            outstanding: vec![None; agents],
            applied: vec![None; agents],
            sent: vec![false; agents],
            rows: Vec::new(),
        }
    }

    /// Whether agent `id` is free for the view of `step`; if it is, that view is now its
    /// outstanding one.
    pub fn send(&mut self, id: AgentId, step: u64) -> bool {
        let i = id as usize - 1;
        let free = self.outstanding[i].is_none();
        if free {
            self.outstanding[i] = Some((step, None));
        }
        self.sent[i] = free;
        free
    }

    /// Notes when the outstanding view of `id` was sent (ns), for its hops.
    pub fn sent_at(&mut self, id: AgentId, ns: Option<u64>) {
        if let Some(o) = &mut self.outstanding[id as usize - 1] {
            o.1 = ns;
        }
    }

    /// The view agent `id` is deciding on: its step and send time.
    pub fn outstanding(&self, id: AgentId) -> Option<(u64, Option<u64>)> {
        self.outstanding[id as usize - 1]
    }

    /// Agent `id`'s reply at the tick: `answer`, the answer to its outstanding view if it
    /// came (a decision or a fault), or what a late agent gets.
    pub fn settle(&mut self, id: AgentId, answer: Option<Reply>) -> Reply {
        let i = id as usize - 1;
        let sent = std::mem::take(&mut self.sent[i]);
        let (reply, view, late) = match answer {
            Some(reply) => {
                let view = self.outstanding[i].take().map(|(step, _)| step);
                if let (Ok(d), Some(v)) = (&reply, view) {
                    self.applied[i] = Some((d.clone(), v));
                }
                (reply, view, None)
            }
            None => {
                let (decision, view) = self.late_decision(i);
                (Ok(decision), view, Some(self.late))
            }
        };
        self.rows.push(PaceRow {
            agent: id,
            sent,
            view,
            late,
        });
        reply
    }

    /// What late agent `i` applies: its last applied decision again (`hold`) or nothing.
    fn late_decision(&self, i: usize) -> (Decision, Option<u64>) {
        match (self.late, &self.applied[i]) {
            (Late::Hold, Some((d, view))) => (
                // the same input; the solve it came from was counted when it was applied
                Decision {
                    status: SolveStatus::LateHold,
                    solve_us: 0.0,
                    scp_iterations: 0,
                    solver_iterations: 0,
                    ..d.clone()
                },
                Some(*view),
            ),
            (late, _) => (
                Decision {
                    input: Vec2::zeros(),
                    status: match late {
                        Late::Hold => SolveStatus::LateHold,
                        Late::Stop => SolveStatus::LateStop,
                    },
                    ..Decision::default()
                },
                None,
            ),
        }
    }

    /// Forgets agent `id`'s outstanding view (its process died: a new one starts free).
    pub fn forget(&mut self, id: AgentId) {
        self.outstanding[id as usize - 1] = None;
    }

    /// The rows of the ticks settled since the last call.
    pub fn take_rows(&mut self) -> Vec<PaceRow> {
        std::mem::take(&mut self.rows)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn decision(x: f64) -> Decision {
        Decision {
            input: Vec2::new(x, 0.0),
            ..Decision::default()
        }
    }

    #[test]
    fn a_late_agent_holds_its_last_input_and_gets_no_view_until_it_answers() {
        let mut l = Ledger::new(2, Late::Hold);
        assert!(l.send(1, 0));
        assert_eq!(l.settle(1, Some(Ok(decision(1.0)))), Ok(decision(1.0)));
        assert!(l.send(1, 1), "answered: free for the next view");
        let held = l.settle(1, None).unwrap();
        assert_eq!((held.input.x, held.status), (1.0, SolveStatus::LateHold));
        assert!(!l.send(1, 2), "still deciding on view 1");
        assert_eq!(l.settle(1, Some(Ok(decision(2.0)))), Ok(decision(2.0)));
        let rows = l.take_rows();
        let got: Vec<_> = rows.iter().map(|r| (r.sent, r.view, r.late)).collect();
        assert_eq!(
            got,
            [
                (true, Some(0), None),
                (true, Some(0), Some(Late::Hold)),
                (false, Some(1), None)
            ]
        );
    }

    #[test]
    fn a_late_agent_under_stop_applies_nothing_and_before_any_answer_nothing_is_held() {
        let mut l = Ledger::new(1, Late::Stop);
        l.send(1, 0);
        let d = l.settle(1, None).unwrap();
        assert_eq!((d.input, d.status), (Vec2::zeros(), SolveStatus::LateStop));
        let mut l = Ledger::new(1, Late::Hold);
        l.send(1, 0);
        let d = l.settle(1, None).unwrap();
        assert_eq!((d.input, d.status), (Vec2::zeros(), SolveStatus::LateHold));
        assert_eq!(l.take_rows()[0].view, None);
    }
}
