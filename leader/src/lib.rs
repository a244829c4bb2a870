//! # tether-leader
//!
//! The leader (agent N) knows its path and its target; it moves along the path at the
//! constant speed `u_N` per step and stops at the target, bound by none of the followers'
//! rules (thesis 2.1.3 and 3.1.3). It navigates by the absolute position its view carries.
#![warn(missing_docs)]

mod bounded;
pub mod cli;
mod driven;
pub mod schedule;
pub mod speed;

pub use bounded::BoundedLeader;
pub use driven::Driven;

use tether_common::geometry::min_clearance;
use tether_common::{Briefing, Controller, ControllerKind, Decision, SolveStatus, Vec2, View};

/// The leader's controller for `briefing`, the one place that chooses it (the in-process
/// engine and `tether-leader` both call it): along its path at `u_N` whatever the followers
/// do (with a body or a speed profile, [`Driven`]: as fast as its body and profile let it,
/// stopping where it must), or, in
/// \[2\]'s comparison (point masses only), bound by the followers' input bounds.
pub fn build(briefing: &Briefing) -> Box<dyn Controller> {
    let (path, p) = (briefing.waypoints(), &briefing.params);
    match briefing.plan.controller {
        ControllerKind::Mpc if !briefing.dynamics.is_single() || briefing.profile.is_some() => {
            let profile = briefing.profile.clone().unwrap_or_default();
            Box::new(Driven::new(path, p.leader_speed, briefing.dynamics, profile).waiting_for(p))
        }
        ControllerKind::Mpc => Box::new(Leader::new(path, p.leader_speed).waiting_for(p)),
        ControllerKind::Gradient => Box::new(BoundedLeader::new(
            path,
            p.leader_speed,
            p.clone(),
            briefing.plan.update,
        )),
    }
}

/// The option `leader_wait`: hold the step while it would carry a link past
/// `D_n - margin`, or bring its line of sight within `D_l + margin` of an obstacle.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Wait {
    /// `D_n` (m): the sensed agents within it are the leader's links.
    d_n: f64,
    /// `D_l` (m): the least clearance of a line of sight (3.5).
    d_l: f64,
    /// `leader_wait_margin` (m).
    margin: f64,
}

impl Wait {
    /// The option `leader_wait` of `params`, when on.
    fn of(params: &tether_common::Params) -> Option<Self> {
        params.leader_wait.then(|| Self::always(params))
    }

    /// The wait of `params` whatever `leader_wait` says.
    fn always(params: &tether_common::Params) -> Self {
        Wait {
            d_n: params.d_n,
            d_l: params.d_l,
            margin: params.leader_wait_margin,
        }
    }

    /// Whether `input` would carry one of the leader's links (a sensed agent within `D_n`)
    /// farther than `D_n - margin` while lengthening it, or its line of sight nearer than
    /// `D_l + margin` to a sensed obstacle while narrowing it. A link already past a limit
    /// may recover; the leader's step never makes it worse.
    fn holds(&self, view: &View, input: Vec2) -> bool {
        let obstacles = view.finite_obstacles();
        let clearance = |from: Vec2, to: Vec2| {
            min_clearance(from, to, &obstacles).map_or(f64::INFINITY, |(_, c)| c)
        };
        view.agents
            .iter()
            .map(|a| a.offset)
            .filter(|o| o.iter().all(|c| c.is_finite()) && o.norm() <= self.d_n)
            .any(|o| {
                let after = (o - input).norm();
                let stretches = after > self.d_n - self.margin && after > o.norm();
                stretches || {
                    let seen = clearance(input, o);
                    seen < self.d_l + self.margin && seen < clearance(Vec2::zeros(), o)
                }
            })
    }
}

/// The index of the waypoint ending the segment of `path` nearest to `position` (the first
/// of equally near ones): where a leader that has just seen its position heads for.
fn locate(path: &[Vec2], position: Vec2) -> usize {
    let mut best = (f64::INFINITY, 0);
    for (k, w) in path.windows(2).enumerate() {
        let d = tether_common::geometry::point_segment_distance(position, w[0], w[1]);
        if d < best.0 {
            best = (d, k + 1);
        }
    }
    best.1
}

/// Follows a polyline at constant speed and stops at its last point.
#[derive(Debug, Clone)]
pub struct Leader {
    path: Vec<Vec2>,
    speed: f64,
    /// Index of the waypoint being headed for; `None` until the first view places the
    /// leader on its path.
    next: Option<usize>,
    /// The option `leader_wait`, when on.
    wait: Option<Wait>,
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
            wait: None,
        }
    }

    /// The same leader, holding its step as the option `leader_wait` of `params` says (no
    /// change when it is off).
    pub fn waiting_for(mut self, params: &tether_common::Params) -> Self {
        self.wait = Wait::of(params);
        self
    }

    /// The target: the path's last point.
    pub fn target(&self) -> Option<Vec2> {
        self.path.last().copied()
    }

    /// The input that carries the leader `speed` along the path from `position`: through
    /// as many waypoints as one step reaches, ending at the target.
    pub fn input_from(&mut self, position: Vec2) -> (Vec2, SolveStatus) {
        let mut next = self.next.unwrap_or_else(|| locate(&self.path, position));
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
        let before = self.next;
        let (input, status) = self.input_from(position);
        if self.wait.is_some_and(|w| w.holds(view, input)) {
            // the waypoint it did not move towards stays the one it heads for
            self.next = before;
            return Decision {
                status: SolveStatus::Waiting,
                ..Decision::default()
            };
        }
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
