//! # tether-leader
//!
//! The leader (agent N) knows its path and its target; it moves along the path at the
//! constant speed `u_N` per step and stops at the target, bound by none of the followers'
//! rules (thesis 2.1.3 and 3.1.3). It navigates by the absolute position its view carries.
#![warn(missing_docs)]

mod bounded;

pub use bounded::BoundedLeader;

use tether_common::{Briefing, Controller, ControllerKind, Decision, SolveStatus, Vec2, View};

/// The leader's controller for `briefing`, the one place that chooses it (the in-process
/// engine and `tether-leader` both call it): along its path at `u_N` whatever the followers
/// do, or, in \[2\]'s comparison, bound by the followers' input bounds.
pub fn build(briefing: &Briefing) -> Box<dyn Controller> {
    let (path, p) = (briefing.waypoints(), &briefing.params);
    match briefing.plan.controller {
        ControllerKind::Mpc => Box::new(Leader::new(path, p.leader_speed)),
        ControllerKind::Gradient => Box::new(BoundedLeader::new(
            path,
            p.leader_speed,
            p.clone(),
            briefing.plan.update,
        )),
    }
}

/// Follows a polyline at constant speed and stops at its last point.
#[derive(Debug, Clone)]
pub struct Leader {
    path: Vec<Vec2>,
    speed: f64,
    /// Index of the waypoint being headed for; `None` until the first view places the
    /// leader on its path.
    next: Option<usize>,
}

impl Leader {
    /// A leader that follows `path` (its last point is the target) at `speed` m per step.
    /// It starts from wherever its first view says it is: on the path's nearest segment, so
    /// a leader restarted mid-run (fresh state) carries on instead of walking back.
    pub fn new(path: Vec<Vec2>, speed: f64) -> Self {
        Self {
            path,
            speed,
            next: None,
        }
    }

    /// The index of the waypoint ending the path segment nearest to `position` (the first
    /// of equally near ones).
    fn locate(&self, position: Vec2) -> usize {
        let mut best = (f64::INFINITY, 0);
        for (k, w) in self.path.windows(2).enumerate() {
            let d = tether_common::geometry::point_segment_distance(position, w[0], w[1]);
            if d < best.0 {
                best = (d, k + 1);
            }
        }
        best.1
    }

    /// The target: the path's last point.
    pub fn target(&self) -> Option<Vec2> {
        self.path.last().copied()
    }

    /// The input that carries the leader `speed` along the path from `position`: through
    /// as many waypoints as one step reaches, ending at the target.
    pub fn input_from(&mut self, position: Vec2) -> (Vec2, SolveStatus) {
        let mut next = self.next.unwrap_or_else(|| self.locate(position));
        let mut here = position;
        let mut budget = self.speed;
        while next < self.path.len() {
            let to = self.path[next] - here;
            let len = to.norm();
            if len > budget {
                here += to * (budget / len);
                budget = 0.0;
                break;
            }
            here = self.path[next];
            budget -= len;
            next += 1;
        }
        self.next = Some(next);
        let input = here - position;
        let status = if next >= self.path.len() && budget > 0.0 && input.norm() == 0.0 {
            SolveStatus::Arrived
        } else {
            SolveStatus::Path
        };
        (input, status)
    }
}

impl Controller for Leader {
    fn decide(&mut self, view: &View) -> Decision {
        let Some(position) = view.own_position else {
            // without its position the leader cannot navigate: it stays
            return Decision {
                status: SolveStatus::Frozen,
                ..Decision::default()
            };
        };
        let (input, status) = self.input_from(position);
        Decision {
            input,
            status,
            ..Decision::default()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moves_at_constant_speed_round_corners_and_stops_at_the_target() {
        let path = vec![
            Vec2::new(0.0, 0.0),
            Vec2::new(1.0, 0.0),
            Vec2::new(1.0, 1.0),
        ];
        let mut leader = Leader::new(path, 0.3);
        let mut x = Vec2::new(-0.1, 0.0);
        let mut steps = Vec::new();
        for _ in 0..20 {
            let (u, status) = leader.input_from(x);
            x += u;
            steps.push((u.norm(), status));
        }
        // 2.1 m of path at 0.3 m per step: 7 full steps, then arrived
        for (norm, status) in &steps[..7] {
            assert!((norm - 0.3).abs() < 1e-12 || *status == SolveStatus::Path);
        }
        assert!((x - Vec2::new(1.0, 1.0)).norm() < 1e-12);
        assert_eq!(steps.last().unwrap(), &(0.0, SolveStatus::Arrived));
        // the step round the corner keeps the full speed along the path, cutting the corner
        let (n3, _) = steps[3];
        assert!(n3 < 0.3 && n3 > 0.2);
    }

    #[test]
    fn without_its_position_the_leader_stays() {
        let mut leader = Leader::new(vec![Vec2::new(1.0, 0.0)], 0.1);
        let d = leader.decide(&View::default());
        assert_eq!((d.input, d.status), (Vec2::zeros(), SolveStatus::Frozen));
    }
}
