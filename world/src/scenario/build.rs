//! A scenario file, its presets and overrides applied, built into the [`Scenario`] a run
//! uses and checked, in this order: the sizes (before anything is built from them), the
//! parameters, the corridor (decision 8), the leader's start, path and target, the
//! formation, the goal and the run's settings, the step limit, and the initial state
//! (Assumption 3.1).

use super::corridor;
use super::error::ScenarioError;
use super::file::{CorridorSpec, LeaderSpec, RunSpec, ScenarioFile};
use super::formation::{self, FormationError};
use super::initial::{self, InitialFault};
use super::{walls, ExitLine, Scenario};
use crate::imperfection::Imperfection;
use std::collections::BTreeMap;
use tether_common::{Dynamics, Params, Vec2};

/// Most circles a corridor's walls may have (the obstacles' cap).
pub const MAX_WALL_CIRCLES: f64 = 200_000.0;
/// Most agents a scenario may have (processes mode has its own, lower cap,
/// `tether_common::ipc::MAX_PROCESS_AGENTS`).
pub const MAX_SCENARIO_AGENTS: usize = 10_000;
/// Most turns a corridor may have.
pub const MAX_TURNS: usize = 10_000;
/// Most steps a run may last (`run.max_steps`, or the default from the path's length).
pub const MAX_STEPS: u64 = 100_000_000;
/// Longest leader path a scenario may have (m).
const MAX_PATH: f64 = 100_000.0;

/// A value of `file` that breaks an assumption: [`ScenarioError::Invalid`] without a line
/// (the caller finds it).
pub(super) fn invalid(file: &str, field: &str, message: impl Into<String>) -> ScenarioError {
    ScenarioError::Invalid {
        file: file.into(),
        line: None,
        field: field.into(),
        message: message.into(),
    }
}

/// `value` of `field` must be a positive finite number.
pub(super) fn positive(file: &str, field: &str, value: f64) -> Result<(), ScenarioError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(invalid(
            file,
            field,
            format!("{value} must be a positive finite number"),
        ))
    }
}

/// `value` of `field` must be a non-negative finite number.
fn non_negative(file: &str, field: &str, value: f64) -> Result<(), ScenarioError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(invalid(
            file,
            field,
            format!("{value} must be a non-negative finite number"),
        ))
    }
}

/// Builds the scenario of `file` (named `label` in errors, `stem` by default) and checks it.
pub(super) fn build(
    file: ScenarioFile,
    label: &str,
    stem: &str,
) -> Result<Scenario, ScenarioError> {
    let name = file.name.clone().unwrap_or_else(|| stem.to_string());
    check_name(&name, file.name.is_some(), label)?;
    check_sizes(&file, label)?;
    let params = file.params.clone();
    check_params(&params, label)?;
    let dynamics = Dynamics {
        model: file.dynamics,
        body: file.body,
    };
    check_dynamics(&dynamics, &params, label)?;
    let profile = check_profile(file.leader.profile.as_ref(), &dynamics, &params, label)?;
    let c = &file.corridor;
    let (centre, turns) = centre_line(c, label)?;
    let obstacles = if c.walls {
        walls::walls(c, &centre, &turns, &params, label)?
    } else {
        Vec::new()
    };
    let past_flock = file
        .leader
        .target_past_flock
        .unwrap_or(file.preset == super::file::Preset::Chapter3Balanced);
    let flock = past_flock.then_some((params.agents - 1) as f64 * params.d_r);
    let route = Route::along(&file.leader, &centre, flock, label)?;
    let initial = starts(&file, &params, &route, label)?;
    let goal_radius = file
        .goal
        .radius
        .unwrap_or((params.agents - 1) as f64 * params.d_n);
    positive(label, "goal.radius", goal_radius)?;
    let r = &file.run;
    check_run(r, label)?;
    let n = centre.len();
    let mut scenario = Scenario {
        name,
        source: label.to_string(),
        seed: file.seed,
        params,
        obstacles,
        centre_line: centre.clone(),
        path: route.path,
        target: route.target,
        exit: c.walls.then_some(ExitLine {
            point: centre[n - 1],
            direction: route.heading_end,
        }),
        goal_radius,
        initial,
        dynamics,
        profile,
        initial_heading: route.heading0.y.atan2(route.heading0.x),
        max_steps: 0,
        deadlock_steps: r.deadlock_steps,
        stall_steps: r.stall_steps,
        stall_fraction: r.stall_fraction,
        overrides: Vec::new(),
        imperfection: Imperfection {
            sensing: file.sensing,
            actuation: file.actuation,
        },
        commands: commands(&file, label)?,
    };
    check_imperfection(&scenario.imperfection, label)?;
    scenario.max_steps = step_limit(&scenario, r, label)?;
    check_initial_state(&scenario, label)?;
    Ok(scenario)
}

/// The `[agents]` table as commands by id: each key an agent id of the flock, each
/// command split into words as `--agent` splits it.
fn commands(
    file: &ScenarioFile,
    label: &str,
) -> Result<BTreeMap<tether_common::AgentId, Vec<String>>, ScenarioError> {
    let n = file.params.agents;
    file.agents
        .iter()
        .map(|(key, command)| {
            let field = format!("agents.{key}");
            let id = key
                .parse::<tether_common::AgentId>()
                .ok()
                .filter(|&id| id >= 1 && id as usize <= n)
                .ok_or_else(|| {
                    invalid(label, &field, format!("{key:?} is not an agent id 1..={n}"))
                })?;
            let words = shlex::split(command)
                .filter(|w| !w.is_empty())
                .ok_or_else(|| {
                    invalid(
                        label,
                        &field,
                        format!("{command:?}: an empty command or unbalanced quotes"),
                    )
                })?;
            Ok((id, words))
        })
        .collect()
}

/// Most characters of a scenario's name.
pub const MAX_NAME: usize = 64;

/// A scenario's name names its runs' folder (`runs/<name>/`): 1 to [`MAX_NAME`] letters,
/// digits, `-` and `_`, so that it can never lead out of `runs/` (no `/`, no `..`). One the
/// file does not write comes from the file's name (`written` is false).
fn check_name(name: &str, written: bool, label: &str) -> Result<(), ScenarioError> {
    let ok = !name.is_empty()
        && name.len() <= MAX_NAME
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
    if ok {
        return Ok(());
    }
    let whence = if written {
        ""
    } else {
        " (taken from the file's name: write a `name` in the file)"
    };
    Err(invalid(
        label,
        "name",
        format!("{name:?}{whence} must be 1-{MAX_NAME} letters, digits, - and _: it names the runs' folder runs/<name>/"),
    ))
}

/// The caps on N, the turns and the steps, checked before anything is built from them.
fn check_sizes(file: &ScenarioFile, label: &str) -> Result<(), ScenarioError> {
    if file.params.agents > MAX_SCENARIO_AGENTS {
        return Err(invalid(
            label,
            "params.agents",
            format!(
                "{} is more than the cap of {MAX_SCENARIO_AGENTS} agents",
                file.params.agents
            ),
        ));
    }
    if file.corridor.turns.len() > MAX_TURNS {
        return Err(invalid(
            label,
            "corridor.turns",
            format!(
                "{} turns is more than the cap of {MAX_TURNS}",
                file.corridor.turns.len()
            ),
        ));
    }
    if let Some(m) = file.run.max_steps.filter(|&m| m > MAX_STEPS) {
        return Err(invalid(
            label,
            "run.max_steps",
            format!("{m} is more than the cap of {MAX_STEPS} steps"),
        ));
    }
    Ok(())
}

/// The `[sensing]` and `[actuation]` keys' own validation.
fn check_imperfection(i: &Imperfection, label: &str) -> Result<(), ScenarioError> {
    i.validate()
        .map_err(|e| invalid(label, e.key, e.to_string()))
}

/// The parameters' own validation, its error blamed on the field it names.
fn check_params(params: &Params, label: &str) -> Result<(), ScenarioError> {
    params.validate().map_err(|e| {
        let text = e.to_string();
        let field = text
            .split_whitespace()
            .next()
            .unwrap_or("params")
            .trim_end_matches(':')
            .to_string();
        invalid(label, &field, text)
    })
}

/// The bodies' bounds (decision 14), the error blamed on the field it names.
fn check_dynamics(d: &Dynamics, params: &Params, label: &str) -> Result<(), ScenarioError> {
    d.validate(params.leader_speed, params.d_s).map_err(|e| {
        let text = e.to_string();
        let field = text.split_whitespace().next().unwrap_or("body").to_string();
        invalid(label, &field, text)
    })
}

/// The leader's speed profile, checked, with its speeds within the body's `max_speed`
/// (`D_s` under `single`): the error names the field.
fn check_profile(
    profile: Option<&tether_common::profile::Profile>,
    d: &Dynamics,
    params: &Params,
    label: &str,
) -> Result<Option<tether_common::profile::Profile>, ScenarioError> {
    let Some(profile) = profile else {
        return Ok(None);
    };
    let max = if d.is_single() {
        params.d_s
    } else {
        d.body.max_speed
    };
    profile.validate(max).map_err(|e| {
        let text = e.to_string();
        let field = text
            .split_whitespace()
            .next()
            .unwrap_or("leader.profile")
            .to_string();
        invalid(label, &field, text)
    })?;
    Ok(Some(profile.clone()))
}

/// A corridor's centre line: its points, and its turns as `(angle, length)`.
type CentreLine = (Vec<Vec2>, Vec<(f64, f64)>);

/// The corridor's centre line (decision 8) and its turns as `(angle, length)`.
fn centre_line(c: &CorridorSpec, label: &str) -> Result<CentreLine, ScenarioError> {
    non_negative(label, "corridor.first_length", c.first_length)?;
    for (k, t) in c.turns.iter().enumerate() {
        if !(t.angle.is_finite() && t.angle.abs() < 180.0) {
            return Err(invalid(
                label,
                &format!("corridor.turns[{k}].angle"),
                format!("{} must lie strictly between -180 and 180 degrees", t.angle),
            ));
        }
        positive(label, &format!("corridor.turns[{k}].length"), t.length)?;
    }
    let turns: Vec<(f64, f64)> = c.turns.iter().map(|t| (t.angle, t.length)).collect();
    if c.first_length == 0.0 && turns.is_empty() {
        return Err(invalid(
            label,
            "corridor.first_length",
            "0 with no turns leaves no centre line",
        ));
    }
    let centre = corridor::centre_line(c.first_length.max(1e-9), &turns);
    Ok((centre, turns))
}

/// Where the leader starts and what it follows: `start_before` ahead of the centre line's
/// start, along the line, to `target_beyond` past its end.
struct Route {
    /// The leader's start.
    start: Vec2,
    /// The centre line's direction at its start.
    heading0: Vec2,
    /// The centre line's direction at its end (the exit line's normal).
    heading_end: Vec2,
    /// The target.
    target: Vec2,
    /// The leader's waypoints.
    path: Vec<Vec2>,
}

impl Route {
    /// The route of `l` along `centre`, with the target past a flock `flock` m long
    /// (`(N - 1) D_r`) when given (`leader.target_past_flock`).
    fn along(
        l: &LeaderSpec,
        centre: &[Vec2],
        flock: Option<f64>,
        label: &str,
    ) -> Result<Self, ScenarioError> {
        non_negative(label, "leader.start_before", l.start_before)?;
        non_negative(label, "leader.target_beyond", l.target_beyond)?;
        let beyond = flock.map_or(l.target_beyond, |f| {
            l.target_beyond.max(f + super::file::PAST_FLOCK)
        });
        let heading0 = (centre[1] - centre[0]).normalize();
        let n = centre.len();
        let heading_end = (centre[n - 1] - centre[n - 2]).normalize();
        let start = centre[0] - heading0 * l.start_before;
        let target = centre[n - 1] + heading_end * beyond;
        let mut path: Vec<Vec2> = centre.to_vec();
        if beyond > 0.0 {
            path.push(target);
        }
        if l.start_before == 0.0 {
            path.remove(0);
        }
        Ok(Self {
            start,
            heading0,
            heading_end,
            target,
            path,
        })
    }
}

/// The agents' starts: the formation behind the leader's start, every position finite.
fn starts(
    file: &ScenarioFile,
    params: &Params,
    route: &Route,
    label: &str,
) -> Result<Vec<Vec2>, ScenarioError> {
    let initial = formation::positions(
        &file.formation,
        params,
        route.start,
        route.heading0,
        file.seed,
    )
    .map_err(|e| match e {
        FormationError::Count { given, expected } => invalid(
            label,
            "formation.positions",
            format!("{given} positions given for params.agents = {expected} agents"),
        ),
        FormationError::Value {
            field,
            value,
            reason,
        } => invalid(label, field, format!("{value}: {reason}")),
        FormationError::NoRoom { id } => invalid(
            label,
            "formation",
            format!("seed {}: found no free place for agent {id}", file.seed),
        ),
    })?;
    for (k, p) in initial.iter().enumerate() {
        if !(p.x.is_finite() && p.y.is_finite()) {
            return Err(invalid(
                label,
                &format!("formation.positions[{k}]"),
                "is not finite",
            ));
        }
    }
    Ok(initial)
}

/// The run's stall and deadlock settings (decision 6).
fn check_run(r: &RunSpec, label: &str) -> Result<(), ScenarioError> {
    non_negative(label, "run.stall_fraction", r.stall_fraction)?;
    for (field, v) in [
        ("run.deadlock_steps", r.deadlock_steps),
        ("run.stall_steps", r.stall_steps),
    ] {
        if v == 0 {
            return Err(invalid(label, field, "0 must be at least 1"));
        }
    }
    Ok(())
}

/// The run's step limit: `run.max_steps`, or 1.3 times the steps of the leader's path plus
/// 200; within [`MAX_STEPS`] and for a path within [`MAX_PATH`].
fn step_limit(scenario: &Scenario, r: &RunSpec, label: &str) -> Result<u64, ScenarioError> {
    let length = scenario.path_length();
    if length.is_nan() || length > MAX_PATH {
        return Err(invalid(
            label,
            "corridor",
            format!("the leader's path is {length:.3e} m long, at most {MAX_PATH:.0} m"),
        ));
    }
    let max_steps = match r.max_steps {
        Some(0) => return Err(invalid(label, "run.max_steps", "0 must be at least 1")),
        Some(m) => m,
        None => {
            let (slowest, held) = scenario
                .profile
                .as_ref()
                .map_or((scenario.params.leader_speed, 0), |p| {
                    (p.slowest(scenario.params.leader_speed), p.held_steps())
                });
            (1.3 * length / slowest).ceil().min(1e12) as u64 + 200 + held
        }
    };
    if max_steps > MAX_STEPS {
        return Err(invalid(
            label,
            "params.leader_speed",
            format!(
                "{}: the path of {length:.3e} m takes {max_steps} steps, more than the cap of {MAX_STEPS} steps",
                scenario.params.leader_speed
            ),
        ));
    }
    Ok(max_steps)
}

/// Assumption 3.1 (G_n connected) and no collision at k = 0, checked in O(N) expected time
/// ([`initial::check`]).
fn check_initial_state(s: &Scenario, label: &str) -> Result<(), ScenarioError> {
    let fault = match initial::check(&s.params, &s.obstacles, &s.initial) {
        Ok(()) => return Ok(()),
        Err(f) => f,
    };
    let message = match fault {
        InitialFault::Collision(i, j, d) => format!(
            "agents {} and {} start {d:.3} m apart, closer than d_c = {}",
            i + 1,
            j + 1,
            s.params.d_c
        ),
        InitialFault::Obstacle(i, d) => format!(
            "agent {} starts {d:.3} m from an obstacle, closer than d_o = {}",
            i + 1,
            s.params.d_o
        ),
        InitialFault::Disconnected => {
            "the initial neighbour graph G_n is not connected (Assumption 3.1)".into()
        }
    };
    Err(invalid(label, "formation", message))
}
