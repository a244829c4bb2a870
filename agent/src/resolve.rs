//! A `--dump-problems` line read back as the MPC problem it records, to solve it again with
//! this build's solver (`tether-world resolve`): the follower's neighbourhood, link weights
//! and obstacles in its local frame, rebuilt as [`crate::Follower`] builds them.
//!
//! Only horizon 1 is rebuilt exactly: the predicted stages of longer horizons rest on the
//! neighbours' last displacements, which a dump line does not hold. A line of a follower
//! with a body (decision 14 in docs/decisions.md) is rebuilt with its model and the state
//! it sensed.

use crate::dump::{CircleRecord, SensedRecord};
use crate::follower::{stages, Moves};
use crate::mpc::{Motion, Mpc, Problem, Solution};
use crate::neighbours::Neighbourhood;
use crate::potential;
use serde::Deserialize;
use tether_common::{AgentId, BodyState, Circle, Dynamics, Params, SensedAgent, UpdateMode, Vec2};
use thiserror::Error;

/// The recorded cost of a dump line (its total; the terms are not needed).
#[derive(Debug, Clone, Deserialize)]
pub struct CostLine {
    /// `J` (3.27) the recorded solve reached.
    pub total: f64,
}

/// One line of `problems.jsonl`, the fields a re-solve needs (others are ignored).
#[derive(Debug, Clone, Deserialize)]
pub struct ProblemLine {
    /// The step k.
    pub step: u64,
    /// The follower's id.
    pub agent: AgentId,
    /// The follower's position in its odometry frame.
    pub position: [f64; 2],
    /// Every sensed agent.
    pub sensed: Vec<SensedRecord>,
    /// The sensed obstacle circles.
    pub obstacles: Vec<CircleRecord>,
    /// The parameters in force.
    pub params: Params,
    /// The update mode.
    pub update: UpdateMode,
    /// The input the recorded solve chose (the model's control).
    pub input: [f64; 2],
    /// The motion model (absent: `single`).
    #[serde(default)]
    pub dynamics: Dynamics,
    /// The body's sensed state (absent: `single`).
    #[serde(default)]
    pub body: Option<BodyState>,
    /// The cost it reached.
    pub cost: CostLine,
    /// The SCP iterations it took.
    pub scp_iterations: u32,
}

/// Why a dump line cannot be solved again.
#[derive(Debug, Error)]
pub enum ResolveError {
    /// The line's horizon is not 1.
    #[error("params.horizon = {0}: only horizon 1 can be rebuilt from a dump line")]
    Horizon(usize),
}

impl ProblemLine {
    /// Solves the line's problem with `mpc`, starting (as the follower does) from `previous`,
    /// the control of this agent's step before when known.
    pub fn solve(&self, mpc: &mut Mpc, previous: Option<Vec2>) -> Result<Solution, ResolveError> {
        let problem_obstacles = self.circles();
        let problem = self.problem(&problem_obstacles)?;
        mpc.start_from(previous.map(|u| vec![u]));
        Ok(mpc.solve(&problem))
    }

    /// The follower's motion in the line: its model and sensed state.
    pub fn motion(&self) -> Motion {
        Motion {
            dynamics: self.dynamics,
            state: self.body.unwrap_or_default(),
        }
    }

    /// The sensed circles in the follower's local frame.
    pub fn circles(&self) -> Vec<Circle> {
        let own = Vec2::new(self.position[0], self.position[1]);
        self.obstacles
            .iter()
            .map(|c| {
                let centre = Vec2::new(c.x, c.y) - own;
                Circle::new(centre.x, centre.y, c.r)
            })
            .collect() // JSON holds no NaN or infinity: every circle is finite
    }

    /// The MPC problem the line records, over the circles `obstacles` ([`Self::circles`]).
    pub fn problem<'a>(&'a self, obstacles: &'a [Circle]) -> Result<Problem<'a>, ResolveError> {
        if self.params.horizon != 1 {
            return Err(ResolveError::Horizon(self.params.horizon));
        }
        let own = Vec2::new(self.position[0], self.position[1]);
        let local = |x: f64, y: f64| Vec2::new(x, y) - own;
        let agents: Vec<SensedAgent> = self
            .sensed
            .iter()
            .map(|s| SensedAgent {
                id: s.id,
                offset: local(s.position[0], s.position[1]),
            })
            .collect();
        let mut hood = Neighbourhood::classify(&agents, &self.params);
        // the links as recorded (the triplet rules ran on the follower's own view)
        let recorded = |id: AgentId| self.sensed.iter().find(|s| s.id == id);
        let is = |id: AgentId, f: fn(&SensedRecord) -> bool| recorded(id).is_some_and(f);
        hood.active = hood
            .sensed
            .iter()
            .filter(|a| is(a.id, |s| s.active))
            .copied()
            .collect();
        hood.others = hood
            .sensed
            .iter()
            .filter(|a| !is(a.id, |s| s.neighbour))
            .copied()
            .collect();
        let weight = |id| recorded(id).map_or(0.0, |s| s.weight);
        Ok(Problem {
            params: &self.params,
            update: self.update,
            obstacles,
            stages: stages(
                self.agent,
                &hood,
                &self.params,
                Moves::of(&self.dynamics, self.update, self.params.predict_links),
                weight,
                |id, _| {
                    recorded(id)
                        .and_then(|s| s.velocity)
                        .map_or(Vec2::zeros(), |v| Vec2::new(v[0], v[1]))
                },
            ),
            cohesion: potential::f4::cohesion_scale(&self.params, !obstacles.is_empty()),
            motion: self.motion(),
        })
    }
}
