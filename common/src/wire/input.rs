//! Agent to world: [`InputMsg`], a decision or a controller's failure, with the agent's
//! timestamps of the step.

use super::{agent_id, count, WireError, Zeroed, MAX_SENSED, REASON_BYTES};
use crate::geometry::Vec2;
use crate::view::{AgentId, Answer, ControllerFailure, Decision, SolveStatus};
use iceoryx2::prelude::ZeroCopySend;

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

// SAFETY: `#[repr(C)]` and made only of integers, floats and arrays of them.
unsafe impl Zeroed for InputMsg {}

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
            .filter(|s| !s.is_world_only())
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wire::zeroed;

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
    fn the_layout_is_the_one_docs_protocol_md_gives() {
        use std::mem::{offset_of, size_of};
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
