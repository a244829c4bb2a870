//! World to agent: [`ViewMsg`], a view (or the order to stop) as it lies in shared memory.

use super::{count, vec2, WireError, Zeroed, MAX_CIRCLES, MAX_SENSED};
use crate::dynamics::BodyState;
use crate::geometry::Circle;
use crate::view::{SensedAgent, View};
use iceoryx2::prelude::ZeroCopySend;

/// What a [`ViewMsg`] asks of the agent.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum ViewKind {
    /// Decide an input for this view.
    Decide = 0,
    /// The run is over: exit.
    Stop = 1,
}

/// One sensed agent on the wire.
#[repr(C)]
#[derive(Debug, Clone, Copy, ZeroCopySend)]
pub struct WireAgent {
    /// The sensed agent's id `j`.
    pub id: u32,
    /// Padding, zero.
    pub pad: u32,
    /// `x_j - x_i` (m).
    pub offset: [f64; 2],
}

/// One obstacle circle on the wire (centre relative to the agent).
#[repr(C)]
#[derive(Debug, Clone, Copy, ZeroCopySend)]
pub struct WireCircle {
    /// Centre (m).
    pub center: [f64; 2],
    /// Radius (m).
    pub radius: f64,
}

/// World to agent: a [`View`] (or the order to stop), with the world's send time.
#[repr(C)]
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[type_name("tether::ViewMsg")]
pub struct ViewMsg {
    /// Time step k.
    pub step: u64,
    /// The id of the agent the view is for.
    pub agent: u32,
    /// A [`ViewKind`] code.
    pub kind: u32,
    /// `CLOCK_MONOTONIC` when the world published it (ns).
    pub sent_ns: u64,
    /// Odometry (m).
    pub odometry: [f64; 2],
    /// The leader's own position (m), when `has_own_position` is 1.
    pub own_position: [f64; 2],
    /// Proprioception: the agent's own velocity (m per step, `BodyState::velocity`).
    pub velocity: [f64; 2],
    /// Proprioception: the agent's own heading (rad, `BodyState::heading`).
    pub heading: f64,
    /// 1 when `own_position` is set.
    pub has_own_position: u32,
    /// Entries used in `agents`.
    pub n_agents: u32,
    /// Entries used in `obstacles`.
    pub n_obstacles: u32,
    /// Padding, zero.
    pub pad: u32,
    /// The sensed agents; the first `n_agents` are used.
    pub agents: [WireAgent; MAX_SENSED],
    /// The sensed circles; the first `n_obstacles` are used.
    pub obstacles: [WireCircle; MAX_CIRCLES],
}

// SAFETY: `#[repr(C)]` and made only of integers, floats and arrays of them.
unsafe impl Zeroed for ViewMsg {}

impl ViewMsg {
    /// Writes `view` into this (zeroed) message.
    pub fn fill(&mut self, view: &View, kind: ViewKind) -> Result<(), WireError> {
        if view.agents.len() > MAX_SENSED {
            return Err(WireError::TooMany {
                what: "sensed agents",
                count: view.agents.len(),
                capacity: MAX_SENSED,
            });
        }
        if view.obstacles.len() > MAX_CIRCLES {
            return Err(WireError::TooMany {
                what: "sensed circles",
                count: view.obstacles.len(),
                capacity: MAX_CIRCLES,
            });
        }
        self.step = view.step;
        self.agent = view.agent;
        self.kind = kind as u32;
        self.odometry = [view.odometry.x, view.odometry.y];
        self.velocity = [view.body.velocity.x, view.body.velocity.y];
        self.heading = view.body.heading;
        if let Some(p) = view.own_position {
            self.own_position = [p.x, p.y];
            self.has_own_position = 1;
        }
        self.n_agents = view.agents.len() as u32;
        for (w, a) in self.agents.iter_mut().zip(&view.agents) {
            *w = WireAgent {
                id: a.id,
                pad: 0,
                offset: [a.offset.x, a.offset.y],
            };
        }
        self.n_obstacles = view.obstacles.len() as u32;
        for (w, c) in self.obstacles.iter_mut().zip(&view.obstacles) {
            *w = WireCircle {
                center: [c.center.x, c.center.y],
                radius: c.radius,
            };
        }
        Ok(())
    }

    /// What the world asks.
    pub fn kind(&self) -> Result<ViewKind, WireError> {
        match self.kind {
            0 => Ok(ViewKind::Decide),
            1 => Ok(ViewKind::Stop),
            code => Err(WireError::Code {
                field: "view kind",
                code,
            }),
        }
    }

    /// Decodes the view, checking counts and numbers.
    pub fn to_view(&self) -> Result<View, WireError> {
        let n_agents = count("n_agents", self.n_agents, MAX_SENSED)?;
        let n_obstacles = count("n_obstacles", self.n_obstacles, MAX_CIRCLES)?;
        let agents = self.agents[..n_agents]
            .iter()
            .map(|a| {
                Ok(SensedAgent {
                    id: a.id,
                    offset: vec2("sensed agent offset", a.offset)?,
                })
            })
            .collect::<Result<_, WireError>>()?;
        let obstacles = self.obstacles[..n_obstacles]
            .iter()
            .map(|c| {
                let center = vec2("circle centre", c.center)?;
                if !(c.radius.is_finite() && c.radius >= 0.0) {
                    return Err(WireError::NotFinite {
                        field: "circle radius",
                    });
                }
                Ok(Circle {
                    center,
                    radius: c.radius,
                })
            })
            .collect::<Result<_, WireError>>()?;
        let own_position = match self.has_own_position {
            0 => None,
            _ => Some(vec2("own position", self.own_position)?),
        };
        if !self.heading.is_finite() {
            return Err(WireError::NotFinite { field: "heading" });
        }
        Ok(View {
            step: self.step,
            agent: self.agent,
            odometry: vec2("odometry", self.odometry)?,
            agents,
            obstacles,
            own_position,
            body: BodyState {
                velocity: vec2("velocity", self.velocity)?,
                heading: self.heading,
            },
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Vec2;
    use crate::wire::zeroed;

    #[test]
    fn a_view_survives_the_wire_bit_for_bit() {
        let view = View {
            step: 7,
            agent: 3,
            odometry: Vec2::new(0.1, -1e-17),
            agents: vec![SensedAgent {
                id: 2,
                offset: Vec2::new(0.3, 0.1 + 0.2),
            }],
            obstacles: vec![Circle::new(1.0 / 3.0, -2.0, 0.05)],
            own_position: Some(Vec2::new(5.0, 6.0)),
            body: BodyState {
                velocity: Vec2::new(0.07, -0.01),
                heading: -2.5,
            },
        };
        let mut m = zeroed::<ViewMsg>();
        m.fill(&view, ViewKind::Decide).unwrap();
        assert_eq!(m.kind(), Ok(ViewKind::Decide));
        assert_eq!(m.to_view().unwrap(), view);
        let none = View {
            own_position: None,
            ..view
        };
        let mut m = zeroed::<ViewMsg>();
        m.fill(&none, ViewKind::Stop).unwrap();
        assert_eq!(m.to_view().unwrap(), none);
        assert_eq!(m.kind(), Ok(ViewKind::Stop));
    }

    #[test]
    fn corrupt_views_are_errors_not_panics() {
        let mut m = zeroed::<ViewMsg>();
        m.n_agents = MAX_SENSED as u32 + 1;
        assert!(matches!(
            m.to_view(),
            Err(WireError::Count {
                field: "n_agents",
                ..
            })
        ));
        let mut m = zeroed::<ViewMsg>();
        m.n_obstacles = 1;
        m.obstacles[0].radius = f64::NAN;
        assert!(matches!(m.to_view(), Err(WireError::NotFinite { .. })));
        let mut m = zeroed::<ViewMsg>();
        m.odometry = [f64::INFINITY, 0.0];
        assert!(m.to_view().is_err());
        m.odometry = [0.0, 0.0];
        m.heading = f64::NAN;
        assert_eq!(m.to_view(), Err(WireError::NotFinite { field: "heading" }));
        m.heading = 0.0;
        m.velocity = [0.0, f64::NEG_INFINITY];
        assert_eq!(m.to_view(), Err(WireError::NotFinite { field: "velocity" }));
        m.kind = 9;
        assert!(m.kind().is_err());
        let big = View {
            agents: vec![
                SensedAgent {
                    id: 1,
                    offset: Vec2::zeros()
                };
                MAX_SENSED + 1
            ],
            ..View::default()
        };
        assert!(matches!(
            zeroed::<ViewMsg>().fill(&big, ViewKind::Decide),
            Err(WireError::TooMany { .. })
        ));
    }

    #[test]
    fn the_layout_is_the_one_docs_protocol_md_gives() {
        use std::mem::{offset_of, size_of};
        assert_eq!(size_of::<ViewMsg>(), 13_920);
        assert_eq!(offset_of!(ViewMsg, velocity), 56);
        assert_eq!(offset_of!(ViewMsg, heading), 72);
        assert_eq!(offset_of!(ViewMsg, agents), 96);
        assert_eq!(offset_of!(ViewMsg, obstacles), 1632);
    }
}
