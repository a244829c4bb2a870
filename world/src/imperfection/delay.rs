//! Late views: each agent decides on the view of `delay` steps ago.

use std::collections::VecDeque;
use tether_common::View;

/// The last `delay + 1` views of every agent (index = id - 1).
#[derive(Debug, Clone)]
pub struct ViewDelay {
    delay: usize,
    views: Vec<VecDeque<View>>,
}

impl ViewDelay {
    /// No views yet, for `agents` agents, `delay` steps late.
    pub fn new(delay: u64, agents: usize) -> Self {
        Self {
            delay: delay as usize,
            views: vec![VecDeque::new(); agents],
        }
    }

    /// Files `fresh`, the view of its agent at its step, and returns the one the agent
    /// decides on: that of `delay` steps before (the oldest kept while fewer are), marked
    /// with the fresh view's step, which is the step the input will answer.
    pub fn late(&mut self, fresh: View) -> View {
        if self.delay == 0 {
            return fresh;
        }
        let step = fresh.step;
        let kept = &mut self.views[fresh.agent as usize - 1];
        kept.push_back(fresh);
        if kept.len() > self.delay + 1 {
            kept.pop_front();
        }
        let mut view = kept.front().expect("one was just filed").clone();
        view.step = step;
        view
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tether_common::Vec2;

    fn at(step: u64) -> View {
        View {
            step,
            agent: 1,
            odometry: Vec2::new(step as f64, 0.0),
            agents: Vec::new(),
            obstacles: Vec::new(),
            own_position: None,
            body: Default::default(),
        }
    }

    #[test]
    fn a_view_comes_delay_steps_late_with_the_current_step() {
        let mut d = ViewDelay::new(2, 1);
        let got: Vec<(u64, f64)> = (0..5)
            .map(|k| {
                let v = d.late(at(k));
                (v.step, v.odometry.x)
            })
            .collect();
        assert_eq!(got, [(0, 0.0), (1, 0.0), (2, 0.0), (3, 1.0), (4, 2.0)]);
        assert_eq!(ViewDelay::new(0, 1).late(at(3)), at(3));
    }
}
