//! Faults an agent injects into itself (`--stall`, `--corrupt`, `--chaos`): planned in the
//! run plan ([`crate::plan::FaultPlan`]), carried in the run configuration, and played by
//! [`FaultInjector`], a controller that wraps the agent's own. The link knows nothing of them.

use crate::plan::{FaultPlan, PlannedFault};
use crate::view::{AgentId, Answer, Controller, Decision, View};
use std::time::Duration;

/// Agent `id`'s controller with its planned faults played: at a planned stall it sleeps
/// before deciding, at a planned corrupt input it answers (NaN, +inf). Every other step is
/// the wrapped controller's own decision, untouched.
pub struct FaultInjector {
    id: AgentId,
    plans: Vec<FaultPlan>,
    inner: Box<dyn Controller>,
}

impl FaultInjector {
    /// Wraps `inner`, the controller of agent `id`, with `id`'s planned faults (see
    /// `RunPlan::faults_of`).
    pub fn new(id: AgentId, plans: Vec<FaultPlan>, inner: Box<dyn Controller>) -> Self {
        Self { id, plans, inner }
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
        let mut answer = self.inner.try_decide(view);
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
}
