//! `--dump-problems`: every MPC problem a follower solves, as one JSON line, enough to
//! rebuild the same optimisation in another tool without reading tether's code.
//!
//! One line per step: `step`, `agent`, `frame` (always `odometry`: the follower's own frame,
//! origin where it started, axes of the world), its `position` in that frame, every sensed
//! agent (`id`, `position`, whether it is a neighbour (within `D_n`), whether its link is
//! active, its `weight`), the sensed `obstacles` (`x`, `y`, `r`), the `params` in force (and
//! `c1`, the gain's number and the rule that gave it, when the scenario wrote `"rule"`) and
//! the `update` mode (which sets the collision limit), `max_step` (the solver's per-axis
//! input box, m), the chosen `input`, the cost `J` it
//! reached (`cost`) with each term (`f1`..`f4` before their gains, `input_cost = u^T R u`),
//! and the `status`, `scp_iterations`, `solver_iterations`, `solve_us`. Under `double` and
//! `unicycle` (decision 14 in docs/decisions.md) also the `dynamics` (model and bounds),
//! the `body` it sensed (`velocity`, `heading`) and the stage's `displacement`; `input` is
//! then the model's control (an acceleration, or a speed and a turn rate).

use crate::mpc::{Problem, Solution};
use crate::potential::input;
use serde::{Deserialize, Serialize};
use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::Path;
use tether_common::params::C1InForce;
use tether_common::{AgentId, BodyState, Decision, Dynamics, Params, UpdateMode, Vec2, View};

/// A sensed agent in a problem record (also read back by [`crate::resolve`]).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SensedRecord {
    /// The sensed agent's id `j`.
    pub id: AgentId,
    /// Its position in the follower's frame (m).
    pub position: [f64; 2],
    /// Within `D_n` (in `N_i`).
    pub neighbour: bool,
    /// Its link is active (in `N_i^sigma`).
    pub active: bool,
    /// Its link weight `w_ij` (0 unless active).
    pub weight: f64,
    /// Under a body, an active link's last displacement (m per step, the follower's
    /// estimate of its velocity); absent otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity: Option<[f64; 2]>,
}

/// An obstacle circle in a problem record (also read back by [`crate::resolve`]).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct CircleRecord {
    /// Centre x in the follower's frame (m).
    pub x: f64,
    /// Centre y (m).
    pub y: f64,
    /// Radius (m).
    pub r: f64,
}

/// The cost reached, term by term.
#[derive(Debug, Serialize)]
pub struct CostRecord {
    /// `J` (3.27).
    pub total: f64,
    /// `f1` (3.12), before `c1`.
    pub f1: f64,
    /// `f2` (3.14), before `c2`.
    pub f2: f64,
    /// `f3` (3.21), before `c3`.
    pub f3: f64,
    /// `f4` (3.26), before `c4`, its 0.1 or 1 included.
    pub f4: f64,
    /// `u^T R u`.
    pub input_cost: f64,
}

/// One MPC problem a follower solved: one line of its dump file.
#[derive(Debug, Serialize)]
pub struct ProblemRecord<'a> {
    /// The step k at which it was solved.
    pub step: u64,
    /// The id of the follower that solved it.
    pub agent: AgentId,
    /// The frame of every position: `odometry`.
    pub frame: &'static str,
    /// The follower's position in it.
    pub position: [f64; 2],
    /// Every agent the follower sensed, in the order of its view.
    pub sensed: Vec<SensedRecord>,
    /// The obstacle circles it sensed.
    pub obstacles: Vec<CircleRecord>,
    /// The parameters in force.
    pub params: &'a Params,
    /// `c1` in force: its number, and the rule that gave it when `params.c1` is `"rule"`.
    pub c1: C1InForce,
    /// The update mode, which sets the collision limit.
    pub update: UpdateMode,
    /// The solver's input box, `|u_x|, |u_y| <= max_step` (m; `SolverSettings::max_step`).
    pub max_step: f64,
    /// The chosen input (first stage): the model's control.
    pub input: [f64; 2],
    /// The motion model and its bounds (absent under `single`).
    #[serde(skip_serializing_if = "Dynamics::is_single")]
    pub dynamics: Dynamics,
    /// The body's state the follower sensed (absent under `single`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub body: Option<BodyState>,
    /// The first stage's displacement the input makes (absent under `single`, where it is
    /// the input).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub displacement: Option<[f64; 2]>,
    /// The cost it reached.
    pub cost: CostRecord,
    /// `solved`, `iteration_limit`, `fallback`.
    pub status: &'static str,
    /// Sequential-convex-programming iterations.
    pub scp_iterations: u32,
    /// Interior-point iterations of Clarabel, summed over the SCP iterations.
    pub solver_iterations: u32,
    /// Wall time of the decision (µs).
    pub solve_us: f64,
}

/// Appends problem records to a JSON-lines file.
pub struct ProblemDump {
    out: BufWriter<File>,
    failed: bool,
}

impl ProblemDump {
    /// Appends to `path` (created if missing: a restarted follower continues its file); a
    /// path that is a symlink or anything but a regular file is refused (never opened for
    /// writing, so a FIFO cannot block the agent).
    pub fn open(path: &Path) -> std::io::Result<Self> {
        use std::os::unix::fs::OpenOptionsExt;
        let file = OpenOptions::new()
            .create(true)
            .append(true)
            .custom_flags(libc::O_NOFOLLOW | libc::O_NONBLOCK)
            .open(path)?;
        if !file.metadata()?.is_file() {
            return Err(std::io::Error::other(format!(
                "{}: not a regular file",
                path.display()
            )));
        }
        Ok(Self {
            out: BufWriter::new(file),
            failed: false,
        })
    }

    /// Writes one record. A write error is logged once and stops the dump, never the agent.
    #[allow(clippy::too_many_arguments)]
    pub fn write(
        &mut self,
        view: &View,
        own: Vec2,
        neighbours: &[(AgentId, bool, f64)],
        params: &Params,
        update: UpdateMode,
        max_step: f64,
        problem: &Problem,
        s: &Solution,
        d: &Decision,
    ) {
        if self.failed {
            return;
        }
        let at = |v: Vec2| [own.x + v.x, own.y + v.y];
        let sensed = view
            .agents
            .iter()
            .map(|a| {
                let (neighbour, active, weight) = neighbours
                    .iter()
                    .find(|n| n.0 == a.id)
                    .map_or((false, false, 0.0), |n| (true, n.1, n.2));
                SensedRecord {
                    id: a.id,
                    position: at(a.offset),
                    neighbour,
                    active,
                    weight,
                    velocity: link_velocity(problem, a.id),
                }
            })
            .collect();
        let obstacles = view
            .obstacles
            .iter()
            .map(|c| CircleRecord {
                x: own.x + c.center.x,
                y: own.y + c.center.y,
                r: c.radius,
            })
            .collect();
        let input_cost = input::value(s.inputs[0], params);
        let record = ProblemRecord {
            step: view.step,
            agent: view.agent,
            frame: "odometry",
            position: [own.x, own.y],
            sensed,
            obstacles,
            params,
            c1: params.c1_in_force(),
            update,
            max_step,
            input: [d.input.x, d.input.y],
            dynamics: problem.motion.dynamics,
            body: (!problem.motion.is_single()).then_some(problem.motion.state),
            displacement: (!problem.motion.is_single()).then(|| [s.inputs[0].x, s.inputs[0].y]),
            cost: CostRecord {
                total: s.cost,
                f1: s.terms.f1,
                f2: s.terms.f2,
                f3: s.terms.f3,
                f4: s.terms.f4,
                input_cost,
            },
            status: d.status.as_str(),
            scp_iterations: d.scp_iterations,
            solver_iterations: d.solver_iterations,
            solve_us: d.solve_us,
        };
        let line = serde_json::to_string(&record).expect("a problem record serialises");
        if let Err(e) = writeln!(self.out, "{line}").and_then(|_| self.out.flush()) {
            tracing::warn!(error = %e, "problem dump stopped");
            self.failed = true;
        }
    }
}

/// Under a body, the last displacement of the active link `id` in `problem` (stage 0).
fn link_velocity(problem: &Problem, id: AgentId) -> Option<[f64; 2]> {
    if problem.motion.is_single() && !problem.params.predict_links {
        return None;
    }
    let stage = problem.stages.first()?;
    let k = stage.links.iter().position(|l| l.id == id)?;
    let v = stage.link_velocities.get(k)?;
    Some([v.x, v.y])
}
