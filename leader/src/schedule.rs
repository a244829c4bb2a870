//! [`Schedule`]: the leader's speed profile ([`tether_common::profile`]) on its path: the
//! path distance of a position, the profile's caps ahead of it for [`crate::speed`], and its
//! stops, held for their steps.
//!
//! Path distance is measured along the path from its first waypoint (the corridor's
//! entrance; the leader starts before it, at a negative distance), from the position alone,
//! so a leader restarted mid-run finds its place again (it holds again a stop it stands on).

use crate::speed::Cap;
use tether_common::profile::Profile;
use tether_common::Vec2;

/// Within this of a stop's path distance, at rest, the leader is at the stop (m).
pub const AT_STOP: f64 = 1e-6;

/// The profile on one path, and which of its stops are behind the leader.
#[derive(Debug, Clone)]
pub struct Schedule {
    profile: Profile,
    /// Path distance of every waypoint from the first (m).
    along: Vec<f64>,
    /// Stops already held (or passed).
    served: usize,
    /// Steps still to hold at the stop being held.
    holding: Option<u64>,
}

impl Schedule {
    /// `profile` on `path`.
    pub fn new(profile: Profile, path: &[Vec2]) -> Self {
        let mut along = Vec::with_capacity(path.len());
        let mut total = 0.0;
        for (k, p) in path.iter().enumerate() {
            if k > 0 {
                total += (p - path[k - 1]).norm();
            }
            along.push(total);
        }
        Self {
            profile,
            along,
            served: 0,
            holding: None,
        }
    }

    /// Whether there is a profile at all.
    pub fn is_empty(&self) -> bool {
        self.profile == Profile::default()
    }

    /// The profile's acceleration limit (m per step², infinite without one).
    pub fn accel(&self) -> f64 {
        self.profile.accel.unwrap_or(f64::INFINITY)
    }

    /// The path distance of `position`, heading for waypoint `next` of `path`.
    pub fn distance(&self, path: &[Vec2], position: Vec2, next: usize) -> f64 {
        match (path.get(next), self.along.get(next)) {
            (Some(w), Some(&s)) => s - (w - position).norm(),
            _ => self.along.last().copied().unwrap_or(0.0),
        }
    }

    /// The speed the profile asks for at path distance `s` (m per step; `base` is `u_N`).
    pub fn speed_at(&self, s: f64, base: f64) -> f64 {
        self.profile.speed_at(s, base)
    }

    /// The profile's caps ahead of path distance `s`: each slower piece where it begins and
    /// each stop not yet held, at their distance ahead.
    pub fn caps(&self, s: f64, base: f64) -> Vec<Cap> {
        let now = self.speed_at(s, base);
        let pieces = self
            .profile
            .speeds
            .iter()
            .filter(|p| p.from > s && p.speed < now)
            .map(|p| Cap {
                at: p.from - s,
                speed: p.speed,
            });
        let stops = self.profile.stops[self.served.min(self.profile.stops.len())..]
            .iter()
            .map(|t| Cap {
                at: (t.at - s).max(0.0),
                speed: 0.0,
            });
        pieces.chain(stops).collect()
    }

    /// Whether the leader at path distance `s` (`at_rest`: its speed is 0) holds this step:
    /// it stands at the next stop, or is holding one. A stop it has passed is served.
    pub fn hold(&mut self, s: f64, at_rest: bool) -> bool {
        if self.holding.is_none() {
            while let Some(stop) = self.profile.stops.get(self.served) {
                if s > stop.at + AT_STOP {
                    self.served += 1;
                    continue;
                }
                if at_rest && (stop.at - s).abs() <= AT_STOP {
                    self.holding = Some(stop.steps);
                }
                break;
            }
        }
        match self.holding {
            Some(0) | None => {
                if self.holding.take().is_some() {
                    self.served += 1;
                }
                false
            }
            Some(left) => {
                self.holding = Some(left - 1);
                true
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tether_common::profile::{Piece, Stop};

    #[test]
    fn distances_caps_and_holds() {
        let path = vec![
            Vec2::new(0.0, 0.0),
            Vec2::new(2.0, 0.0),
            Vec2::new(2.0, 3.0),
        ];
        let profile = Profile {
            accel: None,
            speeds: vec![Piece {
                from: 3.0,
                speed: 0.01,
            }],
            stops: vec![Stop { at: 2.5, steps: 3 }],
        };
        let mut s = Schedule::new(profile, &path);
        assert!(!s.is_empty() && s.accel().is_infinite());
        assert_eq!(s.distance(&path, Vec2::new(-0.1, 0.0), 0), -0.1);
        assert_eq!(s.distance(&path, Vec2::new(2.0, 0.5), 2), 2.5);
        let caps = s.caps(1.0, 0.05);
        assert_eq!(caps.len(), 2);
        assert_eq!((caps[0].at, caps[0].speed), (2.0, 0.01));
        assert_eq!((caps[1].at, caps[1].speed), (1.5, 0.0));
        // at the stop at rest: three steps held, then on
        assert!(!s.hold(2.0, true));
        let held: Vec<bool> = (0..5).map(|_| s.hold(2.5, true)).collect();
        assert_eq!(held, [true, true, true, false, false]);
        assert_eq!(s.caps(2.5, 0.05).len(), 1, "the stop is behind it");
    }
}
