//! [`Driven`]: the leader on its path when its speed cannot change at will (decision 14 in
//! docs/decisions.md): a body (`double`: an acceleration limit and no turn at speed;
//! `unicycle`: a heading to turn in place), or a speed profile (`leader.profile`,
//! [`crate::schedule`]: its pieces cap the speed, its stops are held for their steps). Its speed along the
//! path comes from [`crate::speed`], its body's input from the model:
//!
//! - `single`: the displacement along the path, as [`crate::Leader`]'s;
//! - `double`: the acceleration `a = s' d - v(k)` that carries its velocity to the end
//!   speed `s'` along the path's direction `d`, so that it moves `(s + s') / 2` along it;
//! - `unicycle`: at rest, a turn in place onto the next leg (at most `max_turn_rate` a
//!   step), then `(v, omega) = (s', 0)` straight along it.
//!
//! Under `double` and `unicycle` it stops at every turn of its path, where its body could
//! not follow the corner, and so stays on the path exactly; both stop at the target.

use crate::schedule::Schedule;
use crate::speed::{Cap, Planner, Rule, AT};
use crate::Wait;
use tether_common::dynamics::{wrap, Dynamics, Model, ARRIVAL};
use tether_common::profile::Profile;
use tether_common::{Controller, Decision, SolveStatus, Vec2, View};

/// A turn of the path sharper than this (rad) is one the body stops at.
const TURN: f64 = 1e-9;

/// The share of the body's acceleration limit the leader speeds up and brakes at under
/// `double`: its followers, who see it move a step late, need room to match it.
pub const LEADER_ACCEL_SHARE: f64 = 0.5;

/// The leader with a body or a profile.
#[derive(Debug, Clone)]
pub struct Driven {
    path: Vec<Vec2>,
    speed: f64,
    dynamics: Dynamics,
    planner: Planner,
    /// Index of the waypoint being headed for; `None` until the first view.
    next: Option<usize>,
    /// Under `single`, the speed of its last step (its body holds none).
    last_speed: f64,
    wait: Option<Wait>,
    /// Its speed profile on the path.
    schedule: Schedule,
}

impl Driven {
    /// A leader with `dynamics` on `path` (its target last) at `speed` m per step, or as
    /// `profile` says; it changes speed at the profile's `accel` at most, and under
    /// `double` at [`LEADER_ACCEL_SHARE`] of the body's at most.
    pub fn new(path: Vec<Vec2>, speed: f64, dynamics: Dynamics, profile: Profile) -> Self {
        let schedule = Schedule::new(profile, &path);
        let planner = match dynamics.model {
            Model::Double => Planner {
                rule: Rule::Ramp,
                accel: (LEADER_ACCEL_SHARE * dynamics.body.max_accel).min(schedule.accel()),
            },
            Model::Single | Model::Unicycle => Planner {
                rule: Rule::Held,
                accel: schedule.accel(),
            },
        };
        Self {
            schedule,
            path,
            speed,
            dynamics,
            planner,
            next: None,
            last_speed: 0.0,
            wait: None,
        }
    }

    /// The same leader, holding its step as the option `leader_wait` of `params` says;
    /// under `unicycle` always (decision 14): its followers, like it, turn in place before
    /// they can follow it round a corner, and a leader that goes on meanwhile splits the
    /// flock (fig3-14 in simultaneous order: disconnected at step 90 without the wait,
    /// reached with it).
    pub fn waiting_for(mut self, params: &tether_common::Params) -> Self {
        self.wait = match self.dynamics.model {
            Model::Unicycle => Some(Wait::always(params)),
            Model::Single | Model::Double => Wait::of(params),
        };
        self
    }

    /// Whether its body stops at waypoint `k` (a turn, or the target).
    fn stops_at(&self, k: usize) -> bool {
        if k + 1 >= self.path.len() {
            return true;
        }
        if self.dynamics.is_single() || k == 0 {
            return false;
        }
        let (a, b) = (
            self.path[k] - self.path[k - 1],
            self.path[k + 1] - self.path[k],
        );
        a.perp(&b).atan2(a.dot(&b)).abs() > TURN
    }

    /// The caps ahead of `position` heading for waypoint `next`: each stop at its path
    /// distance.
    fn caps(&self, position: Vec2, next: usize) -> Vec<Cap> {
        let mut caps = Vec::new();
        let (mut at, mut from) = (0.0, position);
        for k in next..self.path.len() {
            at += (self.path[k] - from).norm();
            from = self.path[k];
            if self.stops_at(k) {
                caps.push(Cap { at, speed: 0.0 });
                break;
            }
        }
        caps
    }

    /// Its speed along the path now, from its body (or its last step under `single`).
    fn current_speed(&self, view: &View, direction: Vec2) -> f64 {
        match self.dynamics.model {
            Model::Single => self.last_speed,
            Model::Double => view.body.velocity.dot(&direction).max(0.0),
            Model::Unicycle => view.body.speed().max(0.0),
        }
    }

    /// The point `length` along the path from `position` heading for `next`, and the
    /// waypoint headed for after it. A point within [`AT`] of a waypoint is that waypoint.
    fn walk(&self, position: Vec2, next: usize, length: f64) -> (Vec2, usize) {
        let (mut here, mut next, mut budget) = (position, next, length);
        while next < self.path.len() {
            let to = self.path[next] - here;
            let len = to.norm();
            if len > budget + AT {
                here += to * (budget / len);
                break;
            }
            here = self.path[next];
            budget = (budget - len).max(0.0);
            next += 1;
            if self.stops_at(next - 1) {
                break;
            }
        }
        (here, next)
    }
}

impl Driven {
    /// One step from `position`: the model's input and the status.
    fn drive(&mut self, view: &View, position: Vec2) -> (Vec2, SolveStatus) {
        let mut next = self
            .next
            .unwrap_or_else(|| crate::locate(&self.path, position));
        // a waypoint it stands on is behind it (the target within the world's tolerance)
        let near = |k: usize| {
            if k + 1 == self.path.len() {
                ARRIVAL
            } else {
                AT
            }
        };
        while next < self.path.len() && (self.path[next] - position).norm() < near(next) {
            next += 1;
        }
        let Some(&towards) = self.path.get(next) else {
            self.next = Some(next);
            self.last_speed = 0.0;
            return (self.stay(view), SolveStatus::Arrived);
        };
        let direction = (towards - position).normalize();
        if let Some(turn) = self.turn_first(view, direction) {
            self.next = Some(next);
            return (turn, SolveStatus::Path);
        }
        let s = self.current_speed(view, direction);
        let here = self.schedule.distance(&self.path, position, next);
        if self.schedule.hold(here, s <= AT) {
            self.next = Some(next);
            self.last_speed = 0.0;
            return (self.stay(view), SolveStatus::Stopped);
        }
        let mut caps = self.caps(position, next);
        caps.extend(self.schedule.caps(here, self.speed));
        caps.sort_by(|a, b| a.at.total_cmp(&b.at));
        let cap = self.schedule.speed_at(here, self.speed);
        let mut s2 = self.planner.next_speed(s, cap, &caps);
        let mut length = self.planner.length(s, s2);
        let (mut to, mut after) = self.walk(position, next, length);
        let mut status = SolveStatus::Path;
        if self.wait.is_some_and(|w| w.holds(view, to - position)) {
            // hold: brake as hard as the body allows
            s2 = (s - self.planner.accel).max(0.0);
            length = self.planner.length(s, s2);
            (to, after) = self.walk(position, next, length);
            status = SolveStatus::Waiting;
        }
        self.next = Some(after);
        self.last_speed = s2;
        (self.input(view, position, to, s2, direction), status)
    }

    /// Under `unicycle`, at rest and not facing the next leg: the turn in place towards it.
    fn turn_first(&self, view: &View, direction: Vec2) -> Option<Vec2> {
        if self.dynamics.model != Model::Unicycle {
            return None;
        }
        let error = wrap(direction.y.atan2(direction.x) - view.body.heading);
        let limit = self.dynamics.body.max_turn_rate;
        (error.abs() > TURN).then(|| Vec2::new(0.0, error.clamp(-limit, limit)))
    }

    /// The input that stays put: its body stopped.
    fn stay(&self, view: &View) -> Vec2 {
        match self.dynamics.model {
            Model::Double => -view.body.velocity,
            Model::Single | Model::Unicycle => Vec2::zeros(),
        }
    }

    /// The model's input that carries it from `position` to `to`, ending at speed `s2`
    /// along `direction` (the direction of the leg it is on).
    fn input(&self, view: &View, position: Vec2, to: Vec2, s2: f64, direction: Vec2) -> Vec2 {
        let d = to - position;
        match self.dynamics.model {
            Model::Single => d,
            Model::Double => s2 * direction - view.body.velocity,
            Model::Unicycle => {
                let error = wrap(direction.y.atan2(direction.x) - view.body.heading);
                Vec2::new(d.norm(), error)
            }
        }
    }
}

impl Controller for Driven {
    fn decide(&mut self, view: &View) -> Decision {
        let Some(position) = view.own_position else {
            return Decision {
                status: SolveStatus::Frozen,
                ..Decision::default()
            };
        };
        let (input, status) = self.drive(view, position);
        Decision {
            input,
            status,
            ..Decision::default()
        }
    }
}
