//! The MPC step (3.27)-(3.28): minimise `J = U(x_i + u) + u^T R u` over the input, subject to
//! the hard limits that the thesis writes as "the potential goes to infinity" (decision 4
//! in docs/decisions.md).
//!
//! `J` is nonconvex (the repulsion side of `f1`, the minima inside `f2` and `f3`) and the
//! keep-out limits are reverse-convex, so the step is solved by sequential convex
//! programming: at each iterate a convex model of `J` (PSD second-order model of `f1`, exact
//! convex hinges of the linearised `f2`/`f3` distances, an exact cone for `f4`) is minimised by
//! Clarabel inside a trust region, over a fixed convex inner approximation of the safe set
//! (half-planes at the current configuration, an exact cone for `D_n`), and a step is
//! accepted only when the true `J` decreases. Every accepted iterate is safe.
//!
//! The terms' values, gradients and convex models live with the terms, in
//! [`crate::potential`], the convex subproblem and its Clarabel solver in [`crate::qp`]; here:
//! - [`problem`]: the step's data ([`Problem`], [`Stage`]) and the true cost;
//! - [`limits`]: the convex safe set ([`Limits`]) and the step's reach ([`reach`]);
//! - [`model`]: the follower's motion model ([`Motion`]), which ties its controls to the
//!   stage displacements (decision 14 in docs/decisions.md);
//! - [`momentum`]: a double integrator's soft limits to stop and to catch up;
//! - [`scp`]: the SCP loop ([`Mpc`]) and its result ([`Solution`]);
//! - `trust`: the SCP's trust region and when it has converged;
//! - [`extrapolation`]: the end of a linearly converging SCP's geometric series of steps.

pub mod extrapolation;
pub mod limits;
pub mod model;
pub mod momentum;
pub mod problem;
pub mod scp;
mod trust;

pub use limits::{reach, Ball, HalfPlane, Limits};
pub use model::Motion;
pub use problem::{Problem, Stage};
pub use scp::{Mpc, Solution};
