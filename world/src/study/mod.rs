//! Studies over many runs: parameter sweeps in-process on all cores ([`sweep`]), the
//! solver and runtime benchmarks ([`bench`](mod@bench)), and the bare iceoryx2 ping-pong
//! that is the runtime's latency floor ([`floor`]).

pub mod bench;
pub mod floor;
pub mod sweep;
