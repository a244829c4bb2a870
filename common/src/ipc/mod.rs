//! The link layer: how the world and its agent processes talk, one step at a time.
//!
//! - [`transport`]: the seam, transport-agnostic: the world's end ([`WorldEnd`]), an
//!   agent's end ([`AgentEnd`]), what crosses it and how liveness is told;
//! - [`names`]: a run's iceoryx2 prefix and configuration, its service and node names;
//! - [`channel`]: the iceoryx2 building block, a publish-subscribe service whose reader
//!   sleeps on an event service, written once;
//! - [`world_link`] and [`agent_link`]: both ends over iceoryx2 ([`WorldLink`],
//!   [`AgentLink`]);
//! - [`runtime`]: an agent process's life, whatever the transport, with [`faults`] injected
//!   as a wrapper around its controller;
//! - [`cleanup`]: the iceoryx2 files of finished and dead runs;
//! - [`private`]: a run's files private to its user (the root path, the 0666 segment);
//! - [`zenoh`]: both ends over Zenoh, for agents on other hosts, and the world's end of a
//!   run that mixes both transports;
//! - [`error`]: one error per operation.
//!
//! Every run has its own iceoryx2 prefix (`tether_<uid>_<run>_`), so two runs never see
//! each other's services. Nothing here spins: every wait is a blocking wait with a timeout.

pub mod agent_link;
pub mod channel;
pub mod cleanup;
pub mod error;
pub mod faults;
mod limits;
mod logging;
pub mod names;
pub mod private;
mod run_config;
pub mod runtime;
pub mod transport;
pub mod world_link;
pub mod zenoh;

pub use agent_link::{read_config, AgentLink, WORLD_CHECK};
pub use channel::ChannelError;
pub use cleanup::{clean_dead_runs, remove_run_files};
pub use error::{AgentError, ConnectError, CreateError, ServeError, StepError};
pub use faults::FaultInjector;
pub use limits::{check_limits, MAX_AGENTS};
pub use logging::init_logging;
pub use names::{
    check_run_name, config, input_service, prefix, view_service, RunNameError, CONFIG, INBOX,
};
pub use run_config::{ConfigSizeError, RunConfig};
#[cfg(feature = "clap")]
pub use runtime::JoinArgs;
pub use runtime::{exit_code, run_agent, run_leader, serve, Ending};
pub use transport::{
    monotonic_ns, AgentEnd, Awaited, Inbox, Liveness, Order, Received, Stamps, WorldEnd,
};
pub use world_link::{open_world, WorldLink};
