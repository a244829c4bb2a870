//! Faults an agent injects into itself (`--stall`, `--corrupt`, `--chaos`, `--slow`): planned in the
//! run plan ([`crate::plan::FaultPlan`]), carried in the run configuration, and played by
//! [`FaultInjector`], a controller that wraps the agent's own. The link knows nothing of them.

use crate::plan::{FaultPlan, PlannedFault};
use crate::view::{AgentId, Answer, Controller, Decision, View};
use std::time::Duration;

/// Agent `id`'s controller with its planned faults played: at a planned stall it sleeps
/// before deciding, at a planned corrupt input it answers (NaN, +inf); slowed
/// (`--slow ID:FACTOR`), it waits `FACTOR - 1` times its decision's own time after each
/// decision. Every decision is the wrapped controller's own, untouched.
pub struct FaultInjector {
    id: AgentId,
    plans: Vec<FaultPlan>,
    inner: Box<dyn Controller>,
    slow: f64,
}

impl FaultInjector {
    /// Wraps `inner`, the controller of agent `id`, with `id`'s planned faults (see
    /// `RunPlan::faults_of`).
    pub fn new(id: AgentId, plans: Vec<FaultPlan>, inner: Box<dyn Controller>) -> Self {
        Self {
            id,
            plans,
            inner,
            slow: 1.0,
        }
    }

    /// The same, taking `factor` (at least 1) times its decision time before it answers.
    pub fn slowed(mut self, factor: f64) -> Self {
        self.slow = factor;
        self
    }
}

impl Controller for FaultInjector {
    fn decide(&mut self, view: &View) -> Decision {
        self.try_decide(view).unwrap_or_default()
    }

    fn try_decide(&mut self, view: &View) -> Answer {
        let id = self.id;
        let planned = self
            .plans
            .iter()
            .find(|f| f.step == view.step)
            .map(|f| f.kind);
        if let Some(PlannedFault::Stall { ms }) = planned {
            tracing::info!(id, step = view.step, ms, "injected stall");
            std::thread::sleep(Duration::from_millis(ms));
        }
        let started = std::time::Instant::now();
        let mut answer = self.inner.try_decide(view);
        if self.slow > 1.0 {
            // a weaker computer: the decision took `slow` times as long (a real wait)
            std::thread::sleep(started.elapsed().mul_f64(self.slow - 1.0));
        }
        if planned == Some(PlannedFault::Corrupt) {
            tracing::info!(id, step = view.step, "injected corrupt input");
            let mut decision = answer.unwrap_or_default();
            decision.input = crate::Vec2::new(f64::NAN, f64::INFINITY);
            answer = Ok(decision);
        }
        answer
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::view::SolveStatus;
    use crate::Vec2;
    use std::time::Instant;

    /// Answers (step, 0) and counts its calls.
    struct Echo(u32);

    impl Controller for Echo {
        fn decide(&mut self, view: &View) -> Decision {
            self.0 += 1;
            Decision {
                input: Vec2::new(view.step as f64, 0.0),
                status: SolveStatus::Solved,
                ..Decision::default()
            }
        }
    }

    fn view(agent: AgentId, step: u64) -> View {
        View {
            agent,
            step,
            ..View::default()
        }
    }

    #[test]
    fn the_plans_are_played_at_their_steps_and_only_there() {
        let plans = [
            FaultPlan {
                agent: 2,
                step: 3,
                kind: PlannedFault::Corrupt,
            },
            FaultPlan {
                agent: 2,
                step: 5,
                kind: PlannedFault::Stall { ms: 60 },
            },
        ];
        let mut c = FaultInjector::new(2, plans.to_vec(), Box::new(Echo(0)));
        assert_eq!(c.decide(&view(2, 4)).input, Vec2::new(4.0, 0.0));
        let d = c.decide(&view(2, 3));
        assert!(d.input.x.is_nan() && d.input.y == f64::INFINITY);
        assert_eq!(
            d.status,
            SolveStatus::Solved,
            "the controller's own status stays"
        );
        let t = Instant::now();
        assert_eq!(c.decide(&view(2, 5)).input, Vec2::new(5.0, 0.0));
        assert!(
            t.elapsed() >= Duration::from_millis(60),
            "{:?}",
            t.elapsed()
        );
        let t = Instant::now();
        c.decide(&view(2, 6));
        assert!(
            t.elapsed() < Duration::from_millis(60),
            "no stall at step 6"
        );
    }

    /// Takes 20 ms to answer (step, 1).
    struct Slowpoke;

    impl Controller for Slowpoke {
        fn decide(&mut self, view: &View) -> Decision {
            std::thread::sleep(Duration::from_millis(20));
            Decision {
                input: Vec2::new(view.step as f64, 1.0),
                ..Decision::default()
            }
        }
    }

    #[test]
    fn a_slowed_agent_takes_its_factor_of_its_own_time_and_answers_the_same() {
        let mut c = FaultInjector::new(2, Vec::new(), Box::new(Slowpoke)).slowed(3.0);
        let t = Instant::now();
        assert_eq!(c.decide(&view(2, 4)).input, Vec2::new(4.0, 1.0));
        assert!(
            t.elapsed() >= Duration::from_millis(60),
            "{:?}",
            t.elapsed()
        );
    }
}
