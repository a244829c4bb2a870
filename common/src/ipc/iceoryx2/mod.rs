//! The link layer over iceoryx2, between the world and its agent processes on one host:
//! zero-copy shared memory, every reader asleep on an event service.
//!
//! - [`world_end`] and [`agent_end`]: both ends ([`Iceoryx2World`], [`Iceoryx2Agent`]);
//! - [`channel`]: the building block, a publish-subscribe service whose reader sleeps on an
//!   event service, written once;
//! - [`names`]: a run's iceoryx2 prefix and configuration, its service and node names;
//! - [`private`]: a run's files private to its user (the root path, planted files);
//! - [`cleanup`]: the iceoryx2 files of finished and dead runs;
//! - [`capacity`]: what the machine must hold for N agents, and the cap on N;
//! - [`service`]: tether's iceoryx2 service type, which makes no system-wide segment.
//!
//! Every run has its own prefix (`tether_<uid>_<run>_`), so two runs never see each
//! other's services.

pub mod agent_end;
pub mod capacity;
pub mod channel;
pub mod cleanup;
pub mod names;
pub mod private;
pub mod service;
pub mod world_end;

pub use agent_end::{read_config, Iceoryx2Agent, ENV_WORLD_PID, WORLD_CHECK};
pub use capacity::{check_capacity, CapacityError, MAX_PROCESS_AGENTS};
pub use world_end::Iceoryx2World;
