//! # tether-agent
//!
//! The follower controller of thesis chapters 2-3: each follower, from its own view history
//! alone, keeps its link weights (2.18)-(2.20), deactivates links by the two triplet rules
//! (2.8)-(2.15), and picks its input by model predictive control over the potential field
//! (3.11)-(3.27), solved by sequential convex programming on Clarabel.
//!
//! - [`history`]: what the follower remembers of the previous step (Assumption 2.3, window 1);
//! - [`neighbours`]: `N_i`, `N_i^sigma` and the other sensed agents of one view;
//! - [`triplet`]: the two link-deactivation rules;
//! - [`weights`]: the link weights;
//! - [`potential`]: the cost `J` term by term (`U`'s four terms, `u^T R u`), with their SCP models;
//! - [`qp`]: the convex subproblem one SCP iteration solves, and the Clarabel solver reused
//!   across subproblems;
//! - [`mpc`]: the MPC step (the step's data, the keep-out set, the SCP loop);
//! - [`state`]: what a follower carries between steps, whatever its controller;
//! - [`follower`]: [`Follower`], the [`tether_common::Controller`] that ties them together;
//! - [`build`]: the follower controller a run plan asks for (the MPC's or \[2\]'s);
//! - [`cli`]: the `tether-agent` command line;
//! - [`dump`] and [`resolve`]: `--dump-problems` lines written, and read back to solve again.
//!
//! The MPC's numerical settings, [`SolverSettings`], live in `tether_common::plan` with the
//! rest of the run plan.
//!
//! Every computation of one step happens in a *local frame* centred on the follower's current
//! position: the view's offsets are used as they come, and the follower's own position is
//! the origin. Only the history is kept in the follower's internal frame, whose origin is
//! where the follower first saw the world (its position `p` there is the sum of odometry).
#![warn(missing_docs)]

mod build;
pub mod cli;
pub mod dump;
pub mod follower;
pub mod gradient;
pub mod history;
pub mod mpc;
pub mod neighbours;
pub mod potential;
pub mod qp;
pub mod resolve;
pub mod state;
pub mod triplet;
pub mod weights;

pub use build::{build, BuildError};
pub use follower::Follower;
pub use gradient::Gradient;
pub use tether_common::geometry::cross;
pub use tether_common::SolverSettings;
