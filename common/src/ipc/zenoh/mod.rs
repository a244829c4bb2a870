//! The link layer over Zenoh, for agents on other hosts: the same lockstep protocol as over
//! iceoryx2, behind the same seam ([`super::WorldEnd`], [`super::AgentEnd`]).
//!
//! - [`keys`]: the key expressions of a run, all under `tether/<run>/`;
//! - [`config`]: the Zenoh configuration of both ends (explicit endpoints, no multicast, a
//!   short lease), over an optional `--zenoh-config` file;
//! - [`envelope`]: the protocol version and kind in front of every message, whose body is
//!   the iceoryx2 wire message ([`crate::wire`]);
//! - [`world_end`] ([`ZenohWorld`]) and [`agent_end`] ([`ZenohAgent`]): the two ends.
//!
//! An agent joins by a query on `tether/<run>/config` that carries its id and its session
//! ([`Join`]); the world answers with the run configuration, or refuses (another protocol
//! version, an id it does not take over Zenoh, an id another session holds). Each agent
//! holds a liveliness token, and so does the world: each side sees the other's death.

pub mod agent_end;
pub mod config;
pub mod envelope;
pub mod keys;
pub mod world_end;

pub use agent_end::ZenohAgent;
pub use config::{ZenohSettings, LEASE_MS};
pub use world_end::ZenohWorld;

use crate::view::AgentId;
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

/// What an agent asks when it joins (the payload of its configuration query, JSON).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Join {
    /// The id it claims; `None` only reads the configuration (the leader learning N).
    pub id: Option<AgentId>,
    /// Its Zenoh session (the last chunk of its liveliness token).
    pub zid: String,
}
