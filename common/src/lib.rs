//! # tether-common
//!
//! What every tether process shares:
//!
//! - [`params`]: every symbol of thesis section 3.3, with its meaning, unit, default and validation;
//! - [`dynamics`]: the agents' motion models (`single`, `double`, `unicycle`), their bounds,
//!   the state a body carries, and each model's exact step;
//! - [`geometry`]: the distance routines behind sensing and the potential field (3.15), (3.21)-(3.25);
//! - [`graph`]: Laplacians of the sensing and neighbour graphs (3.9)-(3.10) and their Fiedler value;
//! - [`plan`]: the run plan, one typed value from the command line to world.json and the agents;
//! - [`profile`]: the leader's speed profile along its path (`leader.profile`);
//! - [`random`]: bytes no one can guess (run names, tickets);
//! - [`run_name`]: the one rule of run names;
//! - [`trajectory`]: the rows of `trajectory.csv`, the one type that writes and reads them;
//! - [`body_record`]: the rows of `body.csv`, the bodies' states and applied inputs under
//!   `double` and `unicycle`;
//! - [`vector_state`]: the upper halves of the vector registers, cleared after SIMD code;
//! - [`view`]: what one agent's sensors give it at one step, and what a controller answers;
//! - [`wire`]: the same, as fixed-size `#[repr(C)]` messages written in place in shared memory;
//! - `args` (feature `clap`): the value parsers of every number and name on the command lines;
//! - [`ipc`]: the link layer between the world and its agent processes (iceoryx2 today).
//!
//! Agent ids run from 1 to N; the leader is agent N, as in the thesis.
#![warn(missing_docs)]

#[cfg(feature = "clap")]
pub mod args;
pub mod body_record;
pub mod bounds;
pub mod dynamics;
pub mod geometry;
pub mod graph;
pub mod ipc;
pub mod params;
pub mod plan;
pub mod profile;
pub mod random;
pub mod run_name;
pub mod trajectory;
pub mod vector_state;
pub mod view;
pub mod wire;

pub use dynamics::{BodyState, Dynamics, Model};
pub use geometry::{Circle, Vec2};
pub use params::{CohesionScale, LosMargin, Params, ParamsError};
pub use plan::{Briefing, ControllerKind, Mode, RunPlan, SolverSettings, UpdateMode};
pub use view::{
    AgentId, Answer, Controller, ControllerFailure, Decision, SensedAgent, SolveStatus, View,
};
