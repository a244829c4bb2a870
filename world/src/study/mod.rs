//! Studies over many runs: parameter sweeps in-process on all cores ([`sweep`]), the
//! solver and runtime benchmarks ([`bench`](mod@bench)) and the scaling one ([`scaling`]), the bare iceoryx2 ping-pong
//! that is the runtime's latency floor ([`floor`]), the bare Zenoh ping-pong over loopback
//! TCP that is the Zenoh transport's ([`zenoh_floor`]), the bare Clarabel solve that is the
//! solver's ([`solver_floor`]), and the re-solve of dumped problems that compares `J` on the
//! same problems ([`resolve`](mod@resolve)); and the table of the results page's figures and
//! what makes each ([`figures`]).

pub mod bench;
pub mod figures;
pub mod floor;
pub mod resolve;
pub mod scaling;
pub mod solver_floor;
pub mod sweep;
pub mod zenoh_floor;
