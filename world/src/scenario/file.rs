//! The scenario file format (TOML), as written by people. Every table rejects unknown
//! keys; every field not given takes the documented default.

use crate::imperfection::{ActuationNoise, SensingNoise};
use serde::{Deserialize, Serialize};
use tether_common::dynamics::{Body, Model};
use tether_common::Params;

/// How far past the flock's length `(N - 1) D_r` the target lies with
/// `leader.target_past_flock` (m).
pub const PAST_FLOCK: f64 = 1.0;

/// A scenario file as written, before presets, defaults and overrides are resolved.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// A short name, used in records. Default: the file's stem.
    #[serde(default)]
    pub name: Option<String>,
    /// A sentence on what the scenario shows.
    #[serde(default)]
    pub description: Option<String>,
    /// Parameter preset the `[params]` table overrides: `chapter3` (default),
    /// `chapter3-balanced` or `chapter2`.
    #[serde(default)]
    pub preset: Preset,
    /// Seed of everything random in the scenario (generated formations).
    #[serde(default)]
    pub seed: u64,
    /// The controller parameters (thesis 3.3); missing keys take the preset's values.
    #[serde(default)]
    pub params: Params,
    /// The agents' motion model: `single` (the thesis's point mass, the default), `double`
    /// or `unicycle` (decision 14 in docs/decisions.md).
    #[serde(default)]
    pub dynamics: Model,
    /// The bounds of the agents' bodies under `double` and `unicycle`.
    #[serde(default)]
    pub body: Body,
    /// The followers' initial positions.
    #[serde(default)]
    pub formation: FormationSpec,
    /// The centre line and its walls.
    pub corridor: CorridorSpec,
    /// Where the leader starts and where its target is.
    #[serde(default)]
    pub leader: LeaderSpec,
    /// What counts as arrival.
    #[serde(default)]
    pub goal: GoalSpec,
    /// When a run stops.
    #[serde(default)]
    pub run: RunSpec,
    /// What the sensors get wrong (all off by default).
    #[serde(default)]
    pub sensing: SensingNoise,
    /// What the motors get wrong (all off by default).
    #[serde(default)]
    pub actuation: ActuationNoise,
    /// Commands started instead of `tether-agent` (`tether-leader`) for their ids in
    /// processes mode, as `--agent ID=COMMAND` does (`2 = "python3 my_agent.py"`).
    #[serde(default)]
    pub agents: std::collections::BTreeMap<String, String>,
}

/// A named parameter set (see `tether_common::Params`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Preset {
    /// Chapter 3's parameters.
    #[default]
    Chapter3,
    /// Chapter 2's obstacle-free parameters (decision 13 in docs/decisions.md).
    Chapter2,
    /// Chapter 3's with `D_r = 0.5` and `c1 = "rule"` (`Params::chapter3_balanced`).
    #[serde(rename = "chapter3-balanced")]
    Chapter3Balanced,
}

/// How the initial positions are made (Assumption 3.1 asks only that `G_n` be connected).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "snake_case", tag = "kind")]
pub enum FormationSpec {
    /// Single file behind the leader along the first leg, `spacing` apart (default `D_r`):
    /// follower N-1 right behind the leader, follower 1 last (decision 8 in
    /// docs/decisions.md).
    Line {
        /// Distance between consecutive agents (m). Default `D_r`.
        #[serde(default)]
        spacing: Option<f64>,
    },
    /// The two-column zig-zag of the reference run (offsets from the leader, in the
    /// leader's heading frame): 4(-0.65, 0.25), 3(-1.0, -0.35), 2(-1.55, 0.15), 1(-2.0, -0.4),
    /// extended by the same pattern for more agents.
    Staggered,
    /// A random connected formation behind the leader, drawn from the scenario's seed:
    /// each follower within `[D_c + margin, D_n - margin]` of an agent already placed, behind it.
    Random {
        /// Clearance kept from `D_c` and `D_n` when drawing (m). Default 0.05.
        #[serde(default)]
        margin: Option<f64>,
    },
    /// Positions given by hand, one `[x, y]` per agent in id order (the leader last).
    Given {
        /// The positions (m).
        positions: Vec<[f64; 2]>,
    },
}

impl Default for FormationSpec {
    fn default() -> Self {
        Self::Line { spacing: None }
    }
}

/// One turn of the centre line.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Turn {
    /// Heading change at the turn (degrees, positive = counter-clockwise), `phi_i`.
    pub angle: f64,
    /// Length of the leg after the turn (m). Default 2.5.
    #[serde(default = "default_leg")]
    pub length: f64,
}

fn default_leg() -> f64 {
    2.5
}

/// The corridor (decision 8 in docs/decisions.md): a centre line from the entrance at the
/// origin heading along +x, walls at `+-(half_width + obstacle_radius)` from it with mitred
/// corners, lined with overlapping circles.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CorridorSpec {
    /// `l_o`: length of the first straight, from the entrance (m).
    pub first_length: f64,
    /// The turns after the first straight, in order.
    #[serde(default)]
    pub turns: Vec<Turn>,
    /// `eta`: distance from the centre line to the obstacle surface on either side (m);
    /// the path is `2 eta` wide. Required when `walls` is true.
    #[serde(default)]
    pub half_width: Option<f64>,
    /// What `half_width` is measured to: `surface` (the obstacle surface, the default),
    /// `centres` (the wall circles' centres: the surface is `obstacle_radius` nearer) or
    /// `clearance` (the edge of the room an agent's centre may use: the surface is `D_o`
    /// farther). The thesis says only "the distance between the leader agent and the
    /// obstacles on one side of the path".
    #[serde(default)]
    pub half_width_to: WidthTo,
    /// Whether the centre line is lined with walls. `false` gives an obstacle-free scenario
    /// whose centre line is only the leader's path. Default true.
    #[serde(default = "yes")]
    pub walls: bool,
    /// Radius of the wall circles (m). Default 0.05.
    #[serde(default = "default_radius")]
    pub obstacle_radius: f64,
    /// Largest distance between the centres of neighbouring wall circles (m); at most twice
    /// the radius, so the wall has no gap. Default 0.08.
    #[serde(default = "default_spacing")]
    pub obstacle_spacing: f64,
}

/// The conventions of `corridor.half_width_to`: where the half width `eta` ends.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum WidthTo {
    /// At the obstacle surface (decision 8). The default.
    #[default]
    Surface,
    /// At the wall circles' centres.
    Centres,
    /// At `D_o` from the surface: `2 eta` is the width left to the agents' centres.
    Clearance,
}

impl WidthTo {
    /// The distance from the centre line to the obstacle surface for a half width `eta`.
    pub fn surface(self, eta: f64, radius: f64, d_o: f64) -> f64 {
        match self {
            WidthTo::Surface => eta,
            WidthTo::Centres => eta - radius,
            WidthTo::Clearance => eta + d_o,
        }
    }
}

fn yes() -> bool {
    true
}
fn default_radius() -> f64 {
    0.05
}
fn default_spacing() -> f64 {
    0.08
}

/// Where the leader starts and stops.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LeaderSpec {
    /// The leader starts this far before the entrance, on the centre line (m). Default 0.1.
    pub start_before: f64,
    /// The target lies this far past the end of the centre line, straight on (m). Default 3.
    pub target_beyond: f64,
    /// The target at least the flock's length `(N - 1) D_r` plus [`PAST_FLOCK`] m past the
    /// end of the centre line (issue 32): a leader that stops while its tail is still in the
    /// corridor splits a long flock. Default: on under the balanced set (`preset =
    /// "chapter3-balanced"`, where it changes nothing at N = 5: 4 x 0.5 + 1 = 3 m), off
    /// otherwise.
    pub target_past_flock: Option<bool>,
    /// The leader's speed profile along its path (issue 32); none: `u_N` throughout.
    pub profile: Option<tether_common::profile::Profile>,
}

impl Default for LeaderSpec {
    fn default() -> Self {
        Self {
            start_before: 0.1,
            target_beyond: 3.0,
            target_past_flock: None,
            profile: None,
        }
    }
}

/// What counts as arrival (decision 7 in docs/decisions.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct GoalSpec {
    /// Obstacle-free scenarios: every agent within this distance of the target (m).
    /// Default `(N - 1) * D_n`.
    pub radius: Option<f64>,
}

/// When a run stops (decision 6 in docs/decisions.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RunSpec {
    /// Step limit (outcome `timeout`). Default `ceil(1.3 * path length / u_N) + 200`.
    pub max_steps: Option<u64>,
    /// K: consecutive deadlock (`fallback`) steps of one agent that make a `deadlock`.
    /// Default 5.
    pub deadlock_steps: u64,
    /// W: consecutive steps in which every follower moves less than
    /// `stall_fraction * u_N` that make a `deadlock`. Default 40.
    pub stall_steps: u64,
    /// The stall threshold as a fraction of `u_N`. Default 0.1.
    pub stall_fraction: f64,
}

impl Default for RunSpec {
    fn default() -> Self {
        Self {
            max_steps: None,
            deadlock_steps: 5,
            stall_steps: 40,
            stall_fraction: 0.1,
        }
    }
}
