//! The messages between the world and its agents, as fixed-size `#[repr(C)]` types that
//! iceoryx2 hands over in shared memory without copying: the sender loans a sample, writes
//! the message in place ([`Zeroed`] makes a loaned sample a valid empty message) and sends
//! it; the receiver reads it where it lies and decodes it ([`ViewMsg::to_view`],
//! [`InputMsg::to_decision`]), which checks every count against its capacity and rejects
//! non-finite numbers, so a corrupt message is an error, never a panic.

use crate::geometry::{Circle, Vec2};
use crate::view::{AgentId, Answer, ControllerFailure, Decision, SensedAgent, SolveStatus, View};
use iceoryx2::prelude::ZeroCopySend;
use thiserror::Error;

/// Most agents one view can hold: the per-view cap. A view is sized by what its agent
/// senses, which the density of the flock bounds (agents at least `D_c` apart within `D_s`),
/// not by N: the flock itself may be far larger, and agent ids run to `u32::MAX`. A view
/// that would hold more fails to be written ([`WireError::TooMany`], naming the count).
pub const MAX_SENSED: usize = 64;
/// Most obstacle circles one view can hold (the per-view cap of circles, likewise).
pub const MAX_CIRCLES: usize = 512;
/// Bytes of a failed controller's reason (UTF-8) in an [`InputMsg`]; a longer one is cut.
pub const REASON_BYTES: usize = 256;
/// Bytes of the run configuration (JSON) in [`ConfigMsg`].
pub const CONFIG_BYTES: usize = 64 * 1024;

/// Types whose all-zero bit pattern is a valid value (only integers and floats inside), so a
/// loaned, zero-filled sample can be used as the message before it is filled in.
///
/// # Safety
/// Implement only for `#[repr(C)]` types made of integers, floats and arrays of them.
pub unsafe trait Zeroed: Sized {}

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

/// A link weight on the wire.
#[repr(C)]
#[derive(Debug, Clone, Copy, ZeroCopySend)]
pub struct WireWeight {
    /// The id of the neighbour `j` the weight is for.
    pub id: u32,
    /// Padding, zero.
    pub pad: u32,
    /// `w_ij`.
    pub weight: f64,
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

/// What an [`InputMsg`] carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum InputKind {
    /// The agent is connected and ready (step and decision unused).
    Hello = 0,
    /// A decision for `step`.
    Decision = 1,
    /// No decision for `step`: the controller failed, for the reason in `reason`.
    Failure = 2,
}

/// Agent to world: a [`Decision`] with the agent's timestamps of the step.
#[repr(C)]
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[type_name("tether::InputMsg")]
pub struct InputMsg {
    /// The step it answers.
    pub step: u64,
    /// The sender's id.
    pub agent: u32,
    /// An [`InputKind`] code.
    pub kind: u32,
    /// A [`SolveStatus`] code.
    pub status: u32,
    /// Sequential-convex-programming iterations of the decision.
    pub scp_iterations: u32,
    /// The input (m).
    pub input: [f64; 2],
    /// Interior-point iterations of Clarabel, summed over the SCP iterations.
    pub solver_iterations: u32,
    /// Entries used in `inactive`.
    pub n_inactive: u32,
    /// Wall time of the decision (µs).
    pub solve_us: f64,
    /// `CLOCK_MONOTONIC` when the agent took the view (ns).
    pub received_ns: u64,
    /// When its controller started (ns).
    pub solve_start_ns: u64,
    /// When its controller returned (ns).
    pub solve_end_ns: u64,
    /// When it published this message (ns).
    pub sent_ns: u64,
    /// Entries used in `weights`.
    pub n_weights: u32,
    /// Padding, zero.
    pub pad: u32,
    /// Ids of the neighbours whose link the agent deactivated at this step; the first
    /// `n_inactive` are used.
    pub inactive: [u32; MAX_SENSED],
    /// The active neighbours with their link weights `w_ij`; the first `n_weights` are used.
    pub weights: [WireWeight; MAX_SENSED],
    /// Bytes used in `reason` (a [`InputKind::Failure`] only).
    pub n_reason: u32,
    /// Padding, zero.
    pub pad_reason: u32,
    /// Why the controller failed, UTF-8; the first `n_reason` bytes are used.
    pub reason: [u8; REASON_BYTES],
}

/// World to every agent, once: the run's configuration as JSON (see `ipc::RunConfig`).
#[repr(C)]
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[type_name("tether::ConfigMsg")]
pub struct ConfigMsg {
    /// Bytes used in `json`.
    pub len: u32,
    /// Padding, zero.
    pub pad: u32,
    /// The configuration as UTF-8 JSON; the first `len` bytes are used.
    pub json: [u8; CONFIG_BYTES],
}

// SAFETY: each is `#[repr(C)]` and made only of integers, floats and arrays of them.
unsafe impl Zeroed for ViewMsg {}
unsafe impl Zeroed for InputMsg {}
unsafe impl Zeroed for ConfigMsg {}

/// A message that does not decode.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum WireError {
    /// A count beyond its array.
    #[error("{field} = {count} exceeds its capacity {capacity}")]
    Count {
        /// The count's name.
        field: &'static str,
        /// The count the message holds.
        count: usize,
        /// The array's length.
        capacity: usize,
    },
    /// A non-finite number.
    #[error("{field} is not finite")]
    NotFinite {
        /// The message field holding the number (`odometry`, `circle radius`, ...).
        field: &'static str,
    },
    /// A kind or status code that names no variant.
    #[error("unknown {field} code {code}")]
    Code {
        /// What the code encodes (`view kind`, `input kind`, `status`).
        field: &'static str,
        /// The code received.
        code: u32,
    },
    /// More entries than a message holds.
    #[error("{what}: {count} entries, at most {capacity} fit in a message")]
    TooMany {
        /// What the entries are (`sensed agents`, `sensed circles`, ...).
        what: &'static str,
        /// How many entries there are.
        count: usize,
        /// How many a message holds.
        capacity: usize,
    },
    /// The agent's controller gave no decision (a failure message).
    #[error(transparent)]
    Failed(ControllerFailure),
    /// The configuration is not valid UTF-8 JSON of the right shape.
    #[error("run configuration: {0}")]
    Config(String),
    /// An agent id that no agent can have (ids are 1 to `u32::MAX`: 0 is none).
    #[error("{field} names agent {id}, not an agent id (1 to {max})", max = u32::MAX)]
    AgentId {
        /// Where the id stands (`inactive link`, `weight`).
        field: &'static str,
        /// The id received.
        id: AgentId,
    },
}

/// `id` if an agent can have it.
fn agent_id(field: &'static str, id: AgentId) -> Result<AgentId, WireError> {
    if id == 0 {
        return Err(WireError::AgentId { field, id });
    }
    Ok(id)
}

fn count(field: &'static str, n: u32, capacity: usize) -> Result<usize, WireError> {
    let count = n as usize;
    if count > capacity {
        return Err(WireError::Count {
            field,
            count,
            capacity,
        });
    }
    Ok(count)
}

fn vec2(field: &'static str, v: [f64; 2]) -> Result<Vec2, WireError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(Vec2::new(v[0], v[1]))
    } else {
        Err(WireError::NotFinite { field })
    }
}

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
        Ok(View {
            step: self.step,
            agent: self.agent,
            odometry: vec2("odometry", self.odometry)?,
            agents,
            obstacles,
            own_position,
        })
    }
}

impl InputMsg {
    /// Writes a controller's answer into this (zeroed) message: its decision, or its failure
    /// with the reason (cut to [`REASON_BYTES`] at a character boundary).
    pub fn fill_answer(&mut self, step: u64, agent: AgentId, answer: &Answer) {
        let failure = match answer {
            Ok(d) => return self.fill(step, agent, d),
            Err(ControllerFailure(reason)) => reason,
        };
        self.step = step;
        self.agent = agent;
        self.kind = InputKind::Failure as u32;
        let mut n = failure.len().min(REASON_BYTES);
        while !failure.is_char_boundary(n) {
            n -= 1;
        }
        self.reason[..n].copy_from_slice(&failure.as_bytes()[..n]);
        self.n_reason = n as u32;
    }

    /// Writes a decision into this (zeroed) message.
    pub fn fill(&mut self, step: u64, agent: AgentId, d: &Decision) {
        self.step = step;
        self.agent = agent;
        self.kind = InputKind::Decision as u32;
        self.status = d.status as u32;
        self.input = [d.input.x, d.input.y];
        self.scp_iterations = d.scp_iterations;
        self.solver_iterations = d.solver_iterations;
        self.solve_us = d.solve_us;
        self.n_inactive = d.inactive_links.len().min(MAX_SENSED) as u32;
        for (w, &id) in self.inactive.iter_mut().zip(&d.inactive_links) {
            *w = id;
        }
        self.n_weights = d.weights.len().min(MAX_SENSED) as u32;
        for (w, &(id, weight)) in self.weights.iter_mut().zip(&d.weights) {
            *w = WireWeight { id, pad: 0, weight };
        }
    }

    /// What it carries.
    pub fn kind(&self) -> Result<InputKind, WireError> {
        match self.kind {
            0 => Ok(InputKind::Hello),
            1 => Ok(InputKind::Decision),
            2 => Ok(InputKind::Failure),
            code => Err(WireError::Code {
                field: "input kind",
                code,
            }),
        }
    }

    /// Decodes the decision. The input itself may be non-finite (the world rejects it as an
    /// invalid input, a fault of the agent); everything else must be well formed: known
    /// status, counts within their arrays, agent ids that an agent can have, finite weights
    /// (2.18)-(2.20). Garbage written over the message by a peer fails here, and the world
    /// records it as an invalid input.
    pub fn to_decision(&self) -> Result<Decision, WireError> {
        if self.kind == InputKind::Failure as u32 {
            let n = count("n_reason", self.n_reason, REASON_BYTES)?;
            let reason = String::from_utf8_lossy(&self.reason[..n]).into_owned();
            return Err(WireError::Failed(ControllerFailure(reason)));
        }
        let status = u8::try_from(self.status)
            .ok()
            .and_then(SolveStatus::from_code)
            .ok_or(WireError::Code {
                field: "status",
                code: self.status,
            })?;
        let n_inactive = count("n_inactive", self.n_inactive, MAX_SENSED)?;
        let n_weights = count("n_weights", self.n_weights, MAX_SENSED)?;
        let inactive_links = self.inactive[..n_inactive]
            .iter()
            .map(|&id| agent_id("inactive link", id))
            .collect::<Result<_, _>>()?;
        let weights = self.weights[..n_weights]
            .iter()
            .map(|w| {
                if !w.weight.is_finite() {
                    return Err(WireError::NotFinite { field: "weight" });
                }
                Ok((agent_id("weight", w.id)?, w.weight))
            })
            .collect::<Result<_, _>>()?;
        Ok(Decision {
            input: Vec2::new(self.input[0], self.input[1]),
            status,
            scp_iterations: self.scp_iterations,
            solver_iterations: self.solver_iterations,
            solve_us: self.solve_us,
            inactive_links,
            weights,
        })
    }
}

impl ConfigMsg {
    /// Writes `json` into this (zeroed) message.
    pub fn fill(&mut self, json: &str) -> Result<(), WireError> {
        let bytes = json.as_bytes();
        if bytes.len() > CONFIG_BYTES {
            return Err(WireError::TooMany {
                what: "run configuration bytes",
                count: bytes.len(),
                capacity: CONFIG_BYTES,
            });
        }
        self.json[..bytes.len()].copy_from_slice(bytes);
        self.len = bytes.len() as u32;
        Ok(())
    }

    /// The configuration's JSON text: the first `len` bytes, checked to be UTF-8.
    pub fn text(&self) -> Result<&str, WireError> {
        let len = count("config len", self.len, CONFIG_BYTES)?;
        std::str::from_utf8(&self.json[..len]).map_err(|e| WireError::Config(e.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn zeroed<T: Zeroed>() -> Box<T> {
        // SAFETY: `Zeroed` types are valid when all-zero.
        unsafe { Box::new(std::mem::zeroed()) }
    }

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
    fn a_decision_survives_the_wire_and_bad_codes_are_caught() {
        let d = Decision {
            input: Vec2::new(0.05, -0.01),
            status: SolveStatus::Fallback,
            scp_iterations: 4,
            solver_iterations: 37,
            solve_us: 412.5,
            inactive_links: vec![4],
            weights: vec![(2, 1.25), (5, 0.75)],
        };
        let mut m = zeroed::<InputMsg>();
        m.fill(9, 3, &d);
        assert_eq!((m.step, m.agent, m.kind()), (9, 3, Ok(InputKind::Decision)));
        assert_eq!(m.to_decision().unwrap(), d);
        m.status = 77;
        assert!(m.to_decision().is_err());
        m.status = 0;
        m.n_weights = 1000;
        assert!(m.to_decision().is_err());
        m.n_weights = 2;
        m.weights[1].weight = f64::NAN;
        assert_eq!(
            m.to_decision(),
            Err(WireError::NotFinite { field: "weight" })
        );
        m.weights[1].weight = 0.75;
        {
            let bad = 0;
            m.weights[0].id = bad;
            let e = m.to_decision().unwrap_err();
            assert_eq!(
                e,
                WireError::AgentId {
                    field: "weight",
                    id: bad
                }
            );
            assert!(e.to_string().contains(&format!("agent {bad}")), "{e}");
        }
        // ids past the per-view cap are ids of a large flock
        for good in [MAX_SENSED as u32 + 1, 10_000, u32::MAX] {
            m.weights[0].id = good;
            assert_eq!(m.to_decision().unwrap().weights[0].0, good);
        }
        m.weights[0].id = 2;
        m.inactive[0] = 0;
        assert!(matches!(
            m.to_decision(),
            Err(WireError::AgentId {
                field: "inactive link",
                id: 0
            })
        ));
        m.inactive[0] = 4;
        m.status = d.status as u32;
        assert_eq!(m.to_decision().unwrap(), d);
    }

    #[test]
    fn the_configuration_fits_or_says_why() {
        let mut m = zeroed::<ConfigMsg>();
        m.fill("{\"a\":1}").unwrap();
        assert_eq!(m.text().unwrap(), "{\"a\":1}");
        assert!(zeroed::<ConfigMsg>()
            .fill(&"x".repeat(CONFIG_BYTES + 1))
            .is_err());
        m.len = u32::MAX;
        assert!(m.text().is_err());
    }

    #[test]
    fn the_layout_is_the_one_docs_protocol_md_gives() {
        use std::mem::{offset_of, size_of};
        assert_eq!(size_of::<ViewMsg>(), 13_896);
        assert_eq!(offset_of!(ViewMsg, agents), 72);
        assert_eq!(offset_of!(ViewMsg, obstacles), 1608);
        assert_eq!(size_of::<InputMsg>(), 1640);
        assert_eq!(offset_of!(InputMsg, input), 24);
        assert_eq!(offset_of!(InputMsg, inactive), 96);
        assert_eq!(offset_of!(InputMsg, weights), 352);
        assert_eq!(offset_of!(InputMsg, n_reason), 1376);
        assert_eq!(offset_of!(InputMsg, reason), 1384);
    }

    #[test]
    fn a_failure_carries_its_reason_cut_at_a_character() {
        let mut m = zeroed::<InputMsg>();
        let failure = ControllerFailure("ZeroDivisionError: division by zero".into());
        m.fill_answer(7, 2, &Err(failure.clone()));
        assert_eq!(
            (m.kind().unwrap(), m.step, m.agent),
            (InputKind::Failure, 7, 2)
        );
        assert_eq!(m.to_decision().unwrap_err(), WireError::Failed(failure));
        let long = ControllerFailure("é".repeat(200));
        let mut m = zeroed::<InputMsg>();
        m.fill_answer(1, 2, &Err(long));
        let Err(WireError::Failed(ControllerFailure(cut))) = m.to_decision() else {
            panic!("a failure");
        };
        assert_eq!(cut, "é".repeat(REASON_BYTES / 2));
        let mut m = zeroed::<InputMsg>();
        m.fill_answer(1, 2, &Ok(Decision::default()));
        assert!(m.to_decision().is_ok());
    }
}
