//! The link layer: how the world and its agent processes talk, one step at a time.
//!
//! - [`transport`]: the seam, transport-agnostic: the world's end ([`WorldEnd`]), an
//!   agent's end ([`AgentEnd`]), what crosses it and how liveness is told;
//! - [`iceoryx2`]: both ends over iceoryx2 shared memory, for agents on the world's host;
//! - [`zenoh`]: both ends over Zenoh, for agents on other hosts;
//! - [`mixed`]: the world's end of a run whose agents come over both, and [`open_world`],
//!   which picks;
//! - [`run_config`]: what the world tells every agent of its run, once;
//! - [`runtime`]: an agent process's life, whatever the transport, with planned faults
//!   [`inject`]ed as a wrapper around its controller;
//! - [`error`]: one error per operation.
//!
//! Nothing here spins: every wait is a blocking wait with a timeout.

pub mod error;
pub mod iceoryx2;
pub mod inject;
mod logging;
pub mod mixed;
pub mod run_config;
pub mod runtime;
pub mod transport;
pub mod zenoh;

pub use crate::run_name::{check_run_name, RunNameError};
pub use error::{AgentError, ConnectError, CreateError, ServeError, StepError};
pub use iceoryx2::channel::ChannelError;
pub use iceoryx2::cleanup::{clean_dead_runs, remove_run_files};
pub use iceoryx2::names::{config, input_service, prefix, view_service, CONFIG, INBOX};
pub use iceoryx2::{
    check_capacity, read_config, CapacityError, Iceoryx2Agent, Iceoryx2World, MAX_PROCESS_AGENTS,
    WORLD_CHECK,
};
pub use inject::FaultInjector;
pub use logging::init_logging;
pub use mixed::{open_world, Remote};
pub use run_config::{ConfigSizeError, RunConfig};
#[cfg(feature = "clap")]
pub use runtime::JoinArgs;
pub use runtime::{exit_code, run_agent, run_leader, serve, Ending};
pub use transport::{
    monotonic_ns, AgentEnd, Awaited, Inbox, Liveness, Order, Received, Stamps, WorldEnd,
};
