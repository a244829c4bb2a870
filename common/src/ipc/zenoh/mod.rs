//! The link layer over Zenoh, for agents on other hosts: the same lockstep protocol as over
//! iceoryx2, behind the same seam ([`super::WorldEnd`], [`super::AgentEnd`]).
//!
//! - [`key_exprs`]: the key expressions of a run, all under `tether/<run>/`;
//! - [`config`]: the Zenoh configuration of both ends (explicit endpoints, no multicast, a
//!   short lease), over an optional `--zenoh-config` file;
//! - [`envelope`]: the protocol version and kind in front of every message, whose body is
//!   the iceoryx2 wire message ([`crate::wire`]);
//! - [`world_end`] ([`ZenohWorld`]) and [`agent_end`] ([`ZenohAgent`]): the two ends;
//! - [`bundle`]: the keystore bundle an end proves who it is with (mutual TLS), and
//!   [`access`]: the world's access control, generated from the run.
//!
//! An agent joins by a query on `tether/<run>/join/<id>` that carries its session ([`Join`]);
//! the world answers with the run configuration and a [`envelope::Ticket`] that every view
//! and input of that agent then carries ([`Admission`]), or refuses (another protocol
//! version, an id it does not take over Zenoh, an id another session holds). A query on
//! `tether/<run>/config` reads the configuration without joining. Each agent holds a
//! liveliness token, and so does the world: each side sees the other's death.

pub mod access;
pub mod agent_end;
pub mod bundle;
pub mod config;
pub mod envelope;
pub mod key_exprs;
pub mod world_end;

pub use agent_end::ZenohAgent;
pub use config::{ZenohSettings, LEASE_MS};
pub use world_end::ZenohWorld;

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// A Zenoh call that failed, with what it was for.
#[derive(Debug, Error)]
#[error("zenoh: {op} {what}: {message}")]
pub struct ZenohError {
    /// The operation (`open session`, `declare subscriber`, `put`, ...).
    pub op: &'static str,
    /// On what (an endpoint, a key expression).
    pub what: String,
    /// Zenoh's error.
    pub message: String,
}

impl ZenohError {
    /// A closure that turns Zenoh's error of `op` on `what` into this.
    pub(crate) fn of<E: std::fmt::Display>(op: &'static str, what: &str) -> impl FnOnce(E) -> Self {
        let what = what.to_string();
        move |e| Self {
            op,
            what,
            message: e.to_string(),
        }
    }
}

/// What an agent asks when it joins (the payload of its join query, JSON; the id it
/// claims is its key's).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Join {
    /// Its Zenoh session (the last chunk of its liveliness token).
    pub zid: String,
}

/// The world's answer to a join (JSON): the run configuration and the agent's ticket (hex).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Admission {
    /// The ticket every view and input of this agent carries, as 32 hex digits.
    pub ticket: String,
    /// The run configuration.
    pub config: crate::ipc::RunConfig,
}

/// A ticket as its hex, and back.
pub fn ticket_hex(t: &envelope::Ticket) -> String {
    crate::random::hex(t)
}

/// The ticket of its hex, if it is 32 hex digits.
pub fn ticket_of(hex: &str) -> Option<envelope::Ticket> {
    if hex.len() != 32 {
        return None;
    }
    let mut t = [0u8; 16];
    for (k, b) in t.iter_mut().enumerate() {
        *b = u8::from_str_radix(hex.get(2 * k..2 * k + 2)?, 16).ok()?;
    }
    Some(t)
}
