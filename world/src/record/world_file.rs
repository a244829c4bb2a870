//! `world.json`: the scenario exactly as a run used it (after presets, defaults and `--set`
//! overrides) and how the run was made, written into the run folder before the first step.
//! `tether-world replay` and `tether-world check` read it back; other tools can too.

use crate::imperfection::Imperfection;
use crate::scenario::{ExitLine, Scenario};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use tether_common::params::C1InForce;
use tether_common::{Circle, Dynamics, Params, ParamsError, RunPlan, Vec2};
use thiserror::Error;

/// One obstacle circle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Obstacle {
    /// Centre x (m).
    pub x: f64,
    /// Centre y (m).
    pub y: f64,
    /// Radius (m).
    pub r: f64,
}

/// One agent's start.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Start {
    /// The agent's id (the leader is N).
    pub id: u32,
    /// Its initial x coordinate (m).
    pub x: f64,
    /// Its initial y coordinate (m).
    pub y: f64,
}

/// The corridor's exit line.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Exit {
    /// A point of the line.
    pub point: [f64; 2],
    /// Its unit normal, out of the corridor.
    pub direction: [f64; 2],
}

/// Which tether made the run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Provenance {
    /// The version of `tether-world` (`CARGO_PKG_VERSION`).
    pub version: String,
    /// The git commit it was built from, when known.
    pub commit: Option<String>,
    /// The command line, program name first.
    pub command: Vec<String>,
}

/// The contents of `world.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WorldFile {
    /// The scenario's name.
    pub name: String,
    /// Where the scenario came from.
    pub source: String,
    /// Every parameter, under its scenario-file name.
    pub params: Params,
    /// `c1` in force: its number, and the rule that gave it when `params.c1` is `"rule"`
    /// (absent from folders written before it was recorded).
    #[serde(default)]
    pub c1: Option<C1InForce>,
    /// Every obstacle circle.
    pub obstacles: Vec<Obstacle>,
    /// The corridor's centre line.
    pub centre_line: Vec<[f64; 2]>,
    /// The leader's waypoints (its target last).
    pub path: Vec<[f64; 2]>,
    /// The leader's target (m): the last point of `path`.
    pub target: [f64; 2],
    /// The exit line of a walled corridor.
    pub exit: Option<Exit>,
    /// Arrival radius of obstacle-free runs (m).
    pub goal_radius: f64,
    /// Number of agents N, the leader included.
    pub agents: usize,
    /// The leader's id (N).
    pub leader: u32,
    /// Every agent's start.
    pub initial: Vec<Start>,
    /// The agents' motion model and bounds; absent for the thesis's point mass (`single`),
    /// so that its runs' `world.json` are as before.
    #[serde(default, skip_serializing_if = "Dynamics::is_single")]
    pub dynamics: Dynamics,
    /// The leader's speed profile (`leader.profile`), absent without one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub profile: Option<tether_common::profile::Profile>,
    /// Every agent's initial heading (rad), absent under `single`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial_heading: Option<f64>,
    /// Seed of the generated formation.
    pub seed: u64,
    /// Step limit: a run still going at this step ends as `timeout`.
    pub max_steps: u64,
    /// K of the deadlock outcome.
    pub deadlock_steps: u64,
    /// W of the deadlock outcome.
    pub stall_steps: u64,
    /// Stall threshold as a fraction of u_N.
    pub stall_fraction: f64,
    /// The `--set` overrides the scenario was loaded with (`key=value`), for the figures'
    /// titles; absent when none.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub overrides: Vec<String>,
    /// How the run was made: the run plan as the command line built it.
    pub run: RunPlan,
    /// Where the world listened for agents over Zenoh, and how it let them in (absent for a
    /// run without `--listen`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub remote: Option<RemoteRecord>,
    /// The sensors' and motors' imperfections (absent when there are none).
    #[serde(default, skip_serializing_if = "Imperfection::is_perfect")]
    pub imperfection: Imperfection,
    /// Which tether made it.
    pub tether: Provenance,
}

fn pair(v: Vec2) -> [f64; 2] {
    [v.x, v.y]
}

fn vec2(p: [f64; 2]) -> Vec2 {
    Vec2::new(p[0], p[1])
}

impl WorldFile {
    /// The record of `scenario` run with `run`.
    pub fn new(scenario: &Scenario, run: RunPlan) -> Self {
        Self {
            name: scenario.name.clone(),
            source: scenario.source.clone(),
            params: scenario.params.clone(),
            c1: Some(scenario.params.c1_in_force()),
            obstacles: scenario
                .obstacles
                .iter()
                .map(|c| Obstacle {
                    x: c.center.x,
                    y: c.center.y,
                    r: c.radius,
                })
                .collect(),
            centre_line: scenario.centre_line.iter().copied().map(pair).collect(),
            path: scenario.path.iter().copied().map(pair).collect(),
            target: pair(scenario.target),
            exit: scenario.exit.map(|e| Exit {
                point: pair(e.point),
                direction: pair(e.direction),
            }),
            goal_radius: scenario.goal_radius,
            agents: scenario.agents(),
            leader: scenario.leader(),
            initial: scenario
                .initial
                .iter()
                .enumerate()
                .map(|(i, p)| Start {
                    id: i as u32 + 1,
                    x: p.x,
                    y: p.y,
                })
                .collect(),
            dynamics: scenario.dynamics,
            profile: scenario.profile.clone(),
            initial_heading: (!scenario.dynamics.is_single()).then_some(scenario.initial_heading),
            seed: scenario.seed,
            max_steps: scenario.max_steps,
            deadlock_steps: scenario.deadlock_steps,
            stall_steps: scenario.stall_steps,
            stall_fraction: scenario.stall_fraction,
            overrides: scenario.overrides.clone(),
            imperfection: scenario.imperfection,
            run,
            remote: None,
            tether: Provenance {
                version: env!("CARGO_PKG_VERSION").to_string(),
                commit: option_env!("TETHER_GIT_COMMIT").map(str::to_string),
                command: std::env::args().collect(),
            },
        }
    }

    /// The scenario back, checked: parameters valid, one start per agent in id order.
    pub fn scenario(&self) -> Result<Scenario, RecordedError> {
        self.params.validate()?;
        if self.initial.len() != self.agents || self.params.agents != self.agents {
            return Err(RecordedError::Starts {
                starts: self.initial.len(),
                agents: self.agents,
            });
        }
        if let Some((k, s)) = self
            .initial
            .iter()
            .enumerate()
            .find(|(k, s)| s.id as usize != k + 1)
        {
            return Err(RecordedError::StartId { index: k, id: s.id });
        }
        if self.path.is_empty() {
            return Err(RecordedError::NoPath);
        }
        Ok(Scenario {
            name: self.name.clone(),
            source: self.source.clone(),
            seed: self.seed,
            params: self.params.clone(),
            obstacles: self
                .obstacles
                .iter()
                .map(|o| Circle {
                    center: Vec2::new(o.x, o.y),
                    radius: o.r,
                })
                .collect(),
            centre_line: self.centre_line.iter().copied().map(vec2).collect(),
            path: self.path.iter().copied().map(vec2).collect(),
            target: vec2(self.target),
            exit: self.exit.map(|e| ExitLine {
                point: vec2(e.point),
                direction: vec2(e.direction),
            }),
            goal_radius: self.goal_radius,
            initial: self.initial.iter().map(|s| Vec2::new(s.x, s.y)).collect(),
            dynamics: self.dynamics,
            profile: self.profile.clone(),
            initial_heading: self.initial_heading.unwrap_or(0.0),
            max_steps: self.max_steps,
            deadlock_steps: self.deadlock_steps,
            stall_steps: self.stall_steps,
            stall_fraction: self.stall_fraction,
            // the plan holds the commands the run started (`run.commands`)
            commands: Default::default(),
            overrides: self.overrides.clone(),
            imperfection: self.imperfection,
        })
    }

    /// Reads `world.json` from a run folder and its scenario, checked (see
    /// [`WorldFile::scenario`]), with an error naming the file.
    pub fn read_scenario(dir: &Path) -> Result<(Self, Scenario), WorldFileError> {
        let world = Self::read(dir)?;
        let scenario = world.scenario().map_err(|source| WorldFileError::Invalid {
            path: dir.join(FILE),
            source,
        })?;
        Ok((world, scenario))
    }

    /// Reads `world.json` from a run folder, with an error naming the file.
    pub fn read(dir: &Path) -> Result<Self, WorldFileError> {
        let path = dir.join(FILE);
        let text = match std::fs::read_to_string(&path) {
            Ok(text) => text,
            Err(source) => return Err(WorldFileError::Read { path, source }),
        };
        serde_json::from_str(&text).map_err(|source| WorldFileError::Parse { path, source })
    }
}

/// The file's name in a run folder.
pub const FILE: &str = "world.json";

/// How a run let its agents in over Zenoh, as `world.json` records it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct RemoteRecord {
    /// The endpoint it listened on (`--listen`).
    pub endpoint: String,
    /// The ids that came over Zenoh (`None`: every agent).
    pub ids: Option<Vec<u32>>,
    /// The link was mutual TLS: each agent proved its id with its own certificate, and the
    /// world's access control let it touch its own keys only.
    pub mutual_tls: bool,
    /// `--insecure` was given: the world listened beyond loopback without mutual TLS.
    pub insecure: bool,
}

impl WorldFile {
    /// This record with how `remote` let the agents in (`insecure`: `--insecure`).
    pub fn with_remote(
        mut self,
        remote: Option<&tether_common::ipc::Remote>,
        insecure: bool,
    ) -> Self {
        self.remote = remote.map(|r| RemoteRecord {
            endpoint: r.settings.endpoint.clone(),
            ids: r.ids.as_ref().map(|ids| ids.iter().copied().collect()),
            mutual_tls: r.settings.mutual_tls(),
            insecure,
        });
        self
    }
}

/// Why a run folder's `world.json` cannot be used.
#[derive(Debug, Error)]
pub enum WorldFileError {
    /// It cannot be read.
    #[error("{}: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// It is not the JSON of a `world.json`.
    #[error("{}: {source}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// Why.
        source: serde_json::Error,
    },
    /// Its scenario does not hold together.
    #[error("{}: {source}", path.display())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        source: RecordedError,
    },
}

/// Why the scenario a `world.json` records does not hold together.
#[derive(Debug, Error)]
pub enum RecordedError {
    /// Its parameters are invalid.
    #[error("params: {0}")]
    Params(#[from] ParamsError),
    /// Not one start per agent.
    #[error("{starts} starts for {agents} agents")]
    Starts {
        /// The starts recorded.
        starts: usize,
        /// The agents recorded.
        agents: usize,
    },
    /// A start out of id order.
    #[error("initial[{index}] has id {id}, expected {}", index + 1)]
    StartId {
        /// Its index.
        index: usize,
        /// Its id.
        id: u32,
    },
    /// The leader has no path.
    #[error("path: no waypoint")]
    NoPath,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_scenario_survives_world_json_bit_for_bit() {
        let unicycle = crate::scenario::parse_override("dynamics=unicycle").unwrap();
        for (name, set) in [
            ("fig3-14", None),
            ("ch2-open", None),
            ("fig3-13", Some(unicycle)),
        ] {
            let overrides: Vec<_> = set.into_iter().collect();
            let s = crate::scenario::load(&crate::scenario::Source::from_arg(name), &overrides)
                .unwrap();
            let run = RunPlan {
                mode: tether_common::Mode::Inprocess,
                ..RunPlan::default()
            };
            let text = serde_json::to_string(&WorldFile::new(&s, run.clone())).unwrap();
            let back: WorldFile = serde_json::from_str(&text).unwrap();
            assert_eq!(back.scenario().unwrap(), s, "{name}");
            assert_eq!(back.run, run, "{name}");
        }
    }
}
