//! The restart hold (`--restart-hold-ms`): simulated time waits for an agent restarted in a
//! step to answer that same step, so the step is computed with every agent's input.
//!
//! Without a hold a restarted agent loses the step it died in, as a real robot would: the
//! world waits for the new process's hello, and the step goes on without the agent, which
//! answers again from the next step with fresh controller state. With one, simulated time
//! stops at that step while the world, up to the hold counted from the restart:
//!
//! 1. brings the new process up to its predecessor's state: sends it, in order, every view
//!    its predecessor was sent before this step and throws the answers away. The
//!    controllers are deterministic, so the new process then holds the same history
//!    (Assumption 2.3), link weights (2.18)-(2.20) and warm start as the dead one did;
//! 2. sends it this step's view once more and applies its answer like any other.
//!
//! A kill then costs nothing: the trajectory is the fault-free run's. The fault is
//! still recorded, as one of the flock's events, in causal order: the injected kill, the
//! fault, then the rejoin, all at that step. A new process that does not answer within the
//! hold is today's restart: the step goes on without it, the fault's detail says why the
//! hold ran out, and the agent rejoins at the first later step it answers.

use super::{liveness, Processes};
use crate::report::Event;
use crate::report::{AgentFault, Reply};
use std::time::Instant;
use tether_common::ipc::{Awaited, Inbox, StepError};
use tether_common::wire::WireError;
use tether_common::{Decision, View};

impl Processes {
    /// Asks the agent restarted for `view` to answer it, waiting until `until` at most.
    /// Returns its decision, with its fault `restart(...)` recorded before its rejoin; or,
    /// when the hold runs out, that fault, its detail saying why.
    pub(super) fn hold(
        &mut self,
        view: &View,
        until: Instant,
        restart: impl Fn(&str) -> AgentFault,
    ) -> Reply {
        let (id, step) = (view.agent, view.step);
        // the fault goes before whatever the hold itself records (messages thrown away)
        let mark = self.events.len();
        match self.ask_again(view, until) {
            Ok(d) => {
                let fault = restart(", which it answered within the restart hold");
                self.events.insert(
                    mark,
                    Event::Fault {
                        step,
                        agent: id,
                        fault,
                    },
                );
                self.events.push(Event::Rejoined { step, agent: id });
                Ok(d)
            }
            Err(why) => {
                tracing::warn!(agent = id, step, reason = %why, "restart hold ran out");
                self.rejoining.insert(id);
                Err(restart(&format!("; {why}: the step went on without it")))
            }
        }
    }

    /// Brings the new process of `view`'s agent up to date, then sends it `view` again, and
    /// waits until `until` in all for its answer; or why there is none.
    fn ask_again(&mut self, view: &View, until: Instant) -> Result<Decision, HoldError> {
        let (id, step) = (view.agent, view.step);
        let ms = self.briefing.plan.restart_hold_ms.unwrap_or(0);
        let past: Vec<View> = self
            .told
            .get(&id)
            .map(|views| views.iter().filter(|v| v.step < step).cloned().collect())
            .unwrap_or_default();
        for old in &past {
            // the predecessor's answers are in the records already: these are thrown away
            let (_, inbox) = self.ask(old, until)?;
            if inbox.input.is_none() {
                return Err(HoldError::NoCatchUp { step: old.step, ms });
            }
        }
        let (sent, inbox) = self.ask(view, until)?;
        match self.take_input(id, step, Some(sent), inbox) {
            Some(Ok(d)) => Ok(d),
            Some(Err(e)) => Err(HoldError::Invalid(e)),
            None if !self.liveness(id).alive => Err(HoldError::Died),
            None => Err(HoldError::NoAnswer { ms }),
        }
    }

    /// Sends `view` to its agent and waits until `until` for its input of that step: when
    /// the view was sent, and what came.
    fn ask(&mut self, view: &View, until: Instant) -> Result<(u64, Inbox), HoldError> {
        let ms = self.briefing.plan.restart_hold_ms.unwrap_or(0);
        let within = until.saturating_duration_since(Instant::now());
        if within.is_zero() {
            return Err(HoldError::RanOut { ms });
        }
        let sent = self
            .link()
            .send_view(view)
            .map_err(|source| HoldError::Send {
                step: view.step,
                source,
            })?;
        let (link, children) = (
            self.link.as_deref().expect("the link lives until shutdown"),
            &mut self.children,
        );
        let mut alive = |i| liveness(children, link, i).alive;
        let got = link
            .collect(&[view.agent], Awaited::Input(view.step), within, &mut alive)
            .map_err(HoldError::Wait)?;
        Ok((sent, got.into_iter().next().unwrap_or_default()))
    }
}

/// Why a restarted agent gave no answer within its restart hold (said in its fault's
/// detail).
#[derive(Debug, thiserror::Error)]
enum HoldError {
    /// The new process did not answer one of its predecessor's views.
    #[error("no answer to the view of step {step} within the restart hold of {ms} ms, while the new process caught up")]
    NoCatchUp {
        /// The step of the view.
        step: u64,
        /// The hold.
        ms: u64,
    },
    /// Its answer was not a valid input.
    #[error("its answer failed the input check ({0})")]
    Invalid(WireError),
    /// It died.
    #[error("the new process died during the restart hold")]
    Died,
    /// It did not answer this step's view.
    #[error("no answer within the restart hold of {ms} ms")]
    NoAnswer {
        /// The hold.
        ms: u64,
    },
    /// The hold ran out before a view could be sent.
    #[error("the restart hold of {ms} ms ran out")]
    RanOut {
        /// The hold.
        ms: u64,
    },
    /// A view could not be sent.
    #[error("the view of step {step} could not be sent ({source})")]
    Send {
        /// The step of the view.
        step: u64,
        /// Why.
        source: StepError,
    },
    /// Waiting for the answer failed.
    #[error("waiting for its answer failed ({0})")]
    Wait(StepError),
}
