//! The messages between the world and its agents, as fixed-size `#[repr(C)]` types that
//! iceoryx2 hands over in shared memory without copying: the sender loans a sample, writes
//! the message in place ([`Zeroed`] makes a loaned sample a valid empty message) and sends
//! it; the receiver reads it where it lies and decodes it ([`ViewMsg::to_view`],
//! [`InputMsg::to_decision`]), which checks every count against its capacity and rejects
//! non-finite numbers, so a corrupt message is an error, never a panic.
//!
//! [`view`] holds the world's message to an agent, [`input`] an agent's answer, [`config`]
//! the run's configuration; docs/protocol.md gives their layouts byte by byte.

mod config;
mod input;
mod view;

pub use config::ConfigMsg;
pub use input::{InputKind, InputMsg, WireWeight};
pub use view::{ViewKind, ViewMsg, WireAgent, WireCircle};

use crate::geometry::Vec2;
use crate::view::{AgentId, ControllerFailure};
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
pub(crate) fn agent_id(field: &'static str, id: AgentId) -> Result<AgentId, WireError> {
    if id == 0 {
        return Err(WireError::AgentId { field, id });
    }
    Ok(id)
}

/// `n` as a count if it fits an array of `capacity`.
pub(crate) fn count(field: &'static str, n: u32, capacity: usize) -> Result<usize, WireError> {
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

/// `v` as a vector if both its numbers are finite.
pub(crate) fn vec2(field: &'static str, v: [f64; 2]) -> Result<Vec2, WireError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(Vec2::new(v[0], v[1]))
    } else {
        Err(WireError::NotFinite { field })
    }
}

#[cfg(test)]
fn zeroed<T: Zeroed>() -> Box<T> {
    // SAFETY: `Zeroed` types are valid when all-zero.
    unsafe { Box::new(std::mem::zeroed()) }
}
