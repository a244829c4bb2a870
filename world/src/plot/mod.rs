//! SVG figures, drawn with `plotters` (SVG backend only).
//!
//! The pictures of a run, in the manner of the thesis's figures 3.12–3.14 (written by
//! [`run_plots`] from the [`Scene`] and [`Frame`]s of [`scene`] and [`frames`]):
//! - [`snapshots()`]: the scene (obstacles at true scale, corridor centre line, target), every
//!   agent's trajectory and a handful of snapshots of the flock with its active links (and,
//!   under `double` and `unicycle`, each body's heading and velocity);
//! - [`fiedler()`]: the Fiedler value (algebraic connectivity) against the step `k`;
//! - [`inputs()`]: each agent's input magnitude `|u|` against the step `k`;
//! - [`initial_state`]: the scene with the agents at their initial positions and the sensing
//!   links, to check a scenario before running it.
//!
//! And the figures of a sweep, written by [`plot_sweep`] with [`panels()`]: against any axis,
//! or for a thesis-shaped sweep the comparison of Figs. 3.15, 3.16 and Table 3.1; and for
//! every sweep the failure classes per path width (`failures.svg`).
//!
//! Maps keep an equal scale on both axes: the picture's pixel size follows the data's extent.
//! Long runs are decimated (at most 2000 points per line) so that files stay small.
//! Non-finite values are skipped; empty inputs give a picture that says so. Every SVG carries
//! [`MARKER`] as its second line ([`marked`]).

mod any_sweep;
mod bodies;
mod data;
mod draw;
mod failures;
mod fiedler;
mod figures;
mod initial;
mod inputs;
mod legend;
mod panels;
#[cfg(test)]
mod readable_tests;
mod snapshots;
mod sweep;
#[cfg(test)]
mod tests;

pub use draw::{marked, PlotError, MARKER};
pub use fiedler::fiedler;
pub use figures::{frames, run_plots, scene, AgentAt, Broken, Frame, Scene};
pub use initial::initial_state;
pub use inputs::inputs;
pub use panels::{panels, Line, Panel};
pub use snapshots::snapshots;
pub use sweep::{plot_sweep, PlotSweepError, SweepAxes};
