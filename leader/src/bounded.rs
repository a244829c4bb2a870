//! [`BoundedLeader`]: the leader of \[2\], which obeys the same input bounds as its followers
//! (thesis 2.1.3 and after (3.37)).

use crate::Leader;
use std::time::Instant;
use tether_common::bounds::{self, bounded_step, Scene, StepBounds};
use tether_common::{Controller, Decision, Params, SolveStatus, UpdateMode, Vec2, View};

/// A [`Leader`] whose path input is cut, in length only, by the bounds of
/// [`tether_common::bounds`] computed from its own view: "this constraint ... is applied on all the
/// followers as well as the leader in the algorithm of \[2\]" (after (3.37)). Its links are
/// every sensed agent within `D_n` (in \[2\] the leader preserves connectivity with its
/// followers; it forms no triplets), its collision limits every sensed agent. Its step is
/// also at most `u_max`, so the simultaneous followers' assumption that every agent moves at
/// most `u_max` holds for it; with a path speed above `u_max` it moves at `u_max`.
///
/// It never moves more than the path speed: the path input is at most that long and is only
/// shortened.
pub struct BoundedLeader {
    leader: Leader,
    params: Params,
    update: UpdateMode,
    u_max: f64,
    last: Option<StepBounds>,
}

impl BoundedLeader {
    /// A bounded leader that follows `path` (its last point is the target) at `speed` m per
    /// step, with `u_max` from [`bounds::u_max`]; it waits as the option `leader_wait` of
    /// `params` says.
    pub fn new(path: Vec<Vec2>, speed: f64, params: Params, update: UpdateMode) -> Self {
        Self {
            leader: Leader::new(path, speed).waiting_for(&params),
            u_max: bounds::u_max(&params),
            params,
            update,
            last: None,
        }
    }

    /// The same with another speed limit `u_max` (m per step, finite, not negative).
    pub fn with_u_max(mut self, u_max: f64) -> Self {
        assert!(u_max.is_finite() && u_max >= 0.0, "u_max = {u_max}");
        self.u_max = u_max;
        self
    }

    /// Its speed limit `u_max` (m per step).
    pub fn u_max(&self) -> f64 {
        self.u_max
    }

    /// The bounds of the last decision, if the path asked for a move.
    pub fn last_bounds(&self) -> Option<&StepBounds> {
        self.last.as_ref()
    }
}

impl Controller for BoundedLeader {
    fn decide(&mut self, view: &View) -> Decision {
        let started = Instant::now();
        // The path leader advances its waypoint as if the whole input were applied; when
        // the input is cut, its state from before this step is kept, so that the next step
        // heads for the waypoint it has not reached instead of cutting the corner.
        let before = self.leader.clone();
        let wanted = self.leader.decide(view);
        self.last = None;
        if wanted.status != SolveStatus::Path {
            return Decision {
                solve_us: started.elapsed().as_secs_f64() * 1e6,
                ..wanted
            };
        }
        // every sensed agent with a finite offset (a corrupt entry is left out)
        let agents: Vec<Vec2> = view
            .agents
            .iter()
            .map(|a| a.offset)
            .filter(|x| x.iter().all(|c| c.is_finite()))
            .collect();
        let links: Vec<Vec2> = agents
            .iter()
            .copied()
            .filter(|x| x.norm() <= self.params.d_n)
            .collect();
        let obstacles = view.finite_obstacles();
        let scene = Scene {
            links: &links,
            agents: &agents,
            obstacles: &obstacles,
        };
        let length = wanted.input.norm();
        let step = bounded_step(
            wanted.input,
            length,
            &scene,
            &self.params,
            self.update,
            self.u_max,
        );
        self.last = step.bounds;
        if step.cut {
            self.leader = before;
        }
        Decision {
            input: step.input,
            status: if step.blocked {
                SolveStatus::Fallback
            } else {
                SolveStatus::Path
            },
            solve_us: started.elapsed().as_secs_f64() * 1e6,
            ..Decision::default()
        }
    }
}
