//! A view as imperfect sensors give it: the exact view of [`crate::sensing`], then misses
//! and noise from the view's own stream ([`Purpose::Sensing`]).

use super::draw::{happens, noise, stream, Purpose};
use super::SensingNoise;
use tether_common::View;

/// `view` with the misses and noise of `s`, drawn from the stream of (`seed`, its agent,
/// its step). In a fixed order: for each sensed agent in the view's order, whether it is
/// missed, then its offset's noise; for each circle, whether it is missed, then its
/// centre's and its radius's noise; then the odometry's. A draw of a key that is 0 is not
/// made. The leader's `own_position` stays exact (it is how the leader follows its path,
/// not a sensor of the flock).
pub fn corrupt(s: &SensingNoise, seed: u64, view: &mut View) {
    if !s.corrupts_views() {
        return;
    }
    let mut rng = stream(seed, view.agent, view.step, Purpose::Sensing);
    view.agents.retain_mut(|a| {
        if happens(&mut rng, s.miss_agent) {
            return false;
        }
        a.offset += noise(&mut rng, s.offset_sigma);
        true
    });
    view.obstacles.retain_mut(|c| {
        if happens(&mut rng, s.miss_circle) {
            return false;
        }
        c.center += noise(&mut rng, s.circle_sigma);
        if s.radius_sigma > 0.0 {
            c.radius = (c.radius + s.radius_sigma * super::draw::normal(&mut rng)).max(0.0);
        }
        true
    });
    view.odometry += noise(&mut rng, s.odometry_sigma);
}

#[cfg(test)]
mod tests {
    use super::*;
    use tether_common::{Circle, SensedAgent, Vec2};

    fn view() -> View {
        View {
            step: 7,
            agent: 2,
            odometry: Vec2::new(0.01, 0.0),
            agents: (1..=20)
                .map(|id| SensedAgent {
                    id,
                    offset: Vec2::new(id as f64 * 0.1, 0.0),
                })
                .collect(),
            obstacles: vec![Circle::new(1.0, 1.0, 0.1); 20],
            own_position: None,
            body: Default::default(),
        }
    }

    #[test]
    fn perfect_sensors_change_nothing_and_noisy_ones_repeat_exactly() {
        let mut v = view();
        corrupt(
            &SensingNoise {
                delay: 3,
                ..Default::default()
            },
            5,
            &mut v,
        );
        assert_eq!(v, view());
        let s = SensingNoise {
            offset_sigma: 0.01,
            radius_sigma: 0.5,
            miss_agent: 0.5,
            miss_circle: 0.5,
            ..Default::default()
        };
        let (mut a, mut b) = (view(), view());
        corrupt(&s, 5, &mut a);
        corrupt(&s, 5, &mut b);
        assert_eq!(a, b);
        assert!(a.agents.len() < 20 && a.obstacles.len() < 20);
        assert!(a.obstacles.iter().all(|c| c.radius >= 0.0));
        assert_ne!(
            a.agents[0].offset,
            view().agents[a.agents[0].id as usize - 1].offset
        );
        assert_eq!(a.odometry, view().odometry, "odometry_sigma is 0");
    }
}
