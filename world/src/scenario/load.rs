//! Reading, overriding, resolving and validating scenario files.

use super::corridor;
use super::error::ScenarioError;
use super::file::{Preset, ScenarioFile};
use super::formation::{self, FormationError};
use super::initial::{self, InitialFault};
use super::lines::field_line;
use super::{walls, ExitLine, Scenario};
use std::path::{Path, PathBuf};
use tether_common::{Params, Vec2};

/// The scenarios shipped in `world/scenarios/`, by name.
pub fn presets() -> &'static [(&'static str, &'static str)] {
    &[
        ("default", include_str!("../../scenarios/default.toml")),
        ("fig3-12", include_str!("../../scenarios/fig3-12.toml")),
        ("fig3-13", include_str!("../../scenarios/fig3-13.toml")),
        ("fig3-14", include_str!("../../scenarios/fig3-14.toml")),
        ("ch2-open", include_str!("../../scenarios/ch2-open.toml")),
        ("open-wide", include_str!("../../scenarios/open-wide.toml")),
    ]
}

/// Where a scenario comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum Source {
    /// A scenario file (TOML) at this path.
    File(PathBuf),
    /// A shipped preset, by name (see [`presets`]).
    Preset(String),
}

impl Source {
    /// A file if `arg` names an existing path or ends in `.toml`, else a preset name.
    pub fn from_arg(arg: &str) -> Self {
        if arg.ends_with(".toml") || Path::new(arg).exists() {
            Self::File(PathBuf::from(arg))
        } else {
            Self::Preset(arg.to_string())
        }
    }

    fn label(&self) -> String {
        match self {
            Self::File(p) => p.display().to_string(),
            Self::Preset(n) => format!("preset:{n}"),
        }
    }
}

/// One `--set KEY=VALUE`: a dotted key into the scenario file and a TOML value.
#[derive(Debug, Clone, PartialEq)]
pub struct Override {
    /// The dotted key, e.g. `corridor.half_width`.
    pub key: String,
    /// The value, parsed as TOML (a bare word that is not TOML is taken as a string).
    pub value: toml::Value,
}

/// Parses `KEY=VALUE` of `--set`.
pub fn parse_override(arg: &str) -> Result<Override, String> {
    let (key, raw) = arg
        .split_once('=')
        .ok_or_else(|| format!("--set {arg:?}: expected KEY=VALUE"))?;
    let key = key.trim();
    if key.is_empty() || key.split('.').any(|part| part.is_empty()) {
        return Err(format!(
            "--set {arg:?}: the key must be a dotted path such as corridor.half_width"
        ));
    }
    let raw = raw.trim();
    let value = match toml::from_str::<toml::Table>(&format!("v = {raw}")) {
        Ok(mut t) => t.remove("v").expect("parsed"),
        Err(_)
            if !raw.is_empty()
                && raw
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || "_-".contains(c)) =>
        {
            toml::Value::String(raw.into())
        }
        Err(_) => return Err(format!("--set {key}: {raw:?} is not a TOML value")),
    };
    Ok(Override {
        key: key.to_string(),
        value,
    })
}

/// Reads, overrides, resolves and validates a scenario.
pub fn load(source: &Source, overrides: &[Override]) -> Result<Scenario, ScenarioError> {
    let label = source.label();
    let (text, stem) = match source {
        Source::File(path) => (
            std::fs::read_to_string(path).map_err(|e| ScenarioError::Io {
                file: label.clone(),
                message: e.to_string(),
            })?,
            path.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default(),
        ),
        Source::Preset(name) => (
            presets()
                .iter()
                .find(|p| p.0 == name)
                .ok_or_else(|| ScenarioError::UnknownPreset(name.clone()))?
                .1
                .to_string(),
            name.clone(),
        ),
    };
    load_str(&text, &label, &stem, overrides)
}

/// [`load`] from text; `label` names it in errors, `stem` is the default name.
pub fn load_str(
    text: &str,
    label: &str,
    stem: &str,
    overrides: &[Override],
) -> Result<Scenario, ScenarioError> {
    // First pass, typed, on the text itself: errors carry the line.
    toml::from_str::<ScenarioFile>(text).map_err(|e| parse_error(label, text, &e))?;
    // Second pass on the table: presets and overrides, then the same typed read.
    let mut table: toml::Table = text.parse().map_err(|e| parse_error(label, text, &e))?;
    for o in overrides {
        set(&mut table, &o.key, o.value.clone()).map_err(|message| ScenarioError::Override {
            file: label.into(),
            key: o.key.clone(),
            message,
        })?;
    }
    let preset: Preset = match table.get("preset") {
        Some(v) => v
            .clone()
            .try_into()
            .map_err(|e: toml::de::Error| ScenarioError::Override {
                file: label.into(),
                key: "preset".into(),
                message: one_line(e.message()),
            })?,
        None => Preset::Chapter3,
    };
    let preset_params = match preset {
        Preset::Chapter3 => None,
        Preset::Chapter2 => Some(Params::chapter2()),
        Preset::Chapter3Balanced => Some(Params::chapter3_balanced()),
    };
    if let Some(params) = preset_params {
        let mut base = toml::Table::try_from(params).expect("params serialise");
        if let Some(toml::Value::Table(user)) = table.remove("params") {
            base.extend(user);
        }
        table.insert("params".into(), toml::Value::Table(base));
    }
    let file: ScenarioFile =
        toml::Value::Table(table)
            .try_into()
            .map_err(|e: toml::de::Error| {
                // The file itself passed the first pass: the fault is in an override. Blame
                // the one whose key leads to the field the error is about.
                let path = error_path(&e);
                let key = path
                    .as_deref()
                    .and_then(|p| {
                        overrides.iter().rev().find(|o| {
                            p == o.key
                                || p.starts_with(&format!("{}.", o.key))
                                || (o.key.starts_with(&format!("{p}."))
                                    && e.message().starts_with(&format!(
                                        "unknown field `{}`",
                                        o.key.rsplit('.').next().unwrap_or_default()
                                    )))
                        })
                    })
                    .or_else(|| overrides.last())
                    .map(|o| o.key.clone())
                    .unwrap_or_default();
                ScenarioError::Override {
                    file: label.into(),
                    key,
                    message: one_line(e.message()),
                }
            })?;
    let mut scenario = resolve(file, label, stem).map_err(|e| with_line(e, text, overrides))?;
    let shown = |o: &Override| match o.value.as_str() {
        Some(v) => format!("{}={v}", o.key),
        None => format!("{}={}", o.key, o.value),
    };
    scenario.overrides = overrides.iter().map(shown).collect();
    Ok(scenario)
}

/// An [`ScenarioError::Invalid`] with the line of its field in `text`, unless a `--set`
/// gave the value. An ordering of parameters (`params.d_c = 1.5 must be below params.d_r
/// = 0.7`) takes the line of the first of its fields the file writes.
fn with_line(e: ScenarioError, text: &str, overrides: &[Override]) -> ScenarioError {
    let ScenarioError::Invalid {
        file,
        line: None,
        field,
        message,
    } = e
    else {
        return e;
    };
    let mut fields: Vec<&str> = message
        .split_whitespace()
        .filter(|w| w.starts_with("params."))
        .map(|w| w.trim_end_matches([':', ',']))
        .collect();
    if fields.is_empty() {
        fields.push(&field);
    }
    // `a.b` lies under `a` and under itself; `a.b[1]` under `a.b`
    let under = |inner: &str, outer: &str| {
        inner
            .strip_prefix(outer)
            .is_some_and(|rest| rest.is_empty() || rest.starts_with('.') || rest.starts_with('['))
    };
    let overridden = fields.iter().any(|f| {
        overrides
            .iter()
            .any(|o| under(f, &o.key) || under(&o.key, f))
    });
    let line = if overridden {
        None
    } else {
        field_line(text, &fields)
    };
    ScenarioError::Invalid {
        file,
        line,
        field,
        message,
    }
}

fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// The dotted path of the field (or, for an unknown or missing field, of its table) that a
/// deserialisation error is about, e.g. `corridor.first_length`, when toml knows it. toml
/// prints it only when it has no input to quote, so ask it without the input.
fn error_path(e: &toml::de::Error) -> Option<String> {
    let mut bare = e.clone();
    bare.set_input(None);
    let text = bare.to_string();
    let lines: Vec<&str> = text.trim_end().lines().collect();
    if lines.len() < 2 {
        return None;
    }
    let path = lines[lines.len() - 1]
        .strip_prefix("in `")?
        .strip_suffix('`')?;
    (!path.is_empty()).then(|| path.to_string())
}

fn parse_error(label: &str, text: &str, e: &toml::de::Error) -> ScenarioError {
    let line = e
        .span()
        .map(|span| text[..span.start.min(text.len())].matches('\n').count() + 1);
    let message = one_line(e.message());
    ScenarioError::Parse {
        file: label.into(),
        line,
        message: match error_path(e) {
            Some(path) => format!("{path}: {message}"),
            None => message,
        },
    }
}

/// Sets a dotted key in a table, creating tables on the way.
fn set(table: &mut toml::Table, key: &str, value: toml::Value) -> Result<(), String> {
    let mut parts: Vec<&str> = key.split('.').collect();
    let last = parts.pop().expect("non-empty key");
    let mut here = table;
    for part in parts {
        let entry = here
            .entry(part.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        here = entry
            .as_table_mut()
            .ok_or_else(|| format!("{part} is not a table"))?;
    }
    here.insert(last.to_string(), value);
    Ok(())
}

pub(super) fn invalid(file: &str, field: &str, message: impl Into<String>) -> ScenarioError {
    ScenarioError::Invalid {
        file: file.into(),
        line: None,
        field: field.into(),
        message: message.into(),
    }
}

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

/// Most circles a corridor's walls may have (the obstacles' cap).
pub const MAX_WALL_CIRCLES: f64 = 200_000.0;
/// Most agents a scenario may have (processes mode has its own, lower cap).
pub const MAX_AGENTS: usize = 10_000;
/// Most turns a corridor may have.
pub const MAX_TURNS: usize = 10_000;
/// Most steps a run may last (`run.max_steps`, or the default from the path's length).
pub const MAX_STEPS: u64 = 100_000_000;
/// Longest leader path a scenario may have (m).
const MAX_PATH: f64 = 100_000.0;

fn resolve(file: ScenarioFile, label: &str, stem: &str) -> Result<Scenario, ScenarioError> {
    // the sizes first, before anything is built from them
    if file.params.agents > MAX_AGENTS {
        return Err(invalid(
            label,
            "params.agents",
            format!(
                "{} is more than the cap of {MAX_AGENTS} agents",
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
    let params = file.params.clone();
    params.validate().map_err(|e| {
        let text = e.to_string();
        let field = text
            .split_whitespace()
            .next()
            .unwrap_or("params")
            .trim_end_matches(':')
            .to_string();
        invalid(label, &field, text)
    })?;
    let c = &file.corridor;
    if !(c.first_length.is_finite() && c.first_length >= 0.0) {
        return Err(invalid(
            label,
            "corridor.first_length",
            format!("{} must be a non-negative finite number", c.first_length),
        ));
    }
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
    let obstacles = if c.walls {
        walls::walls(c, &centre, &turns, &params, label)?
    } else {
        Vec::new()
    };
    let l = &file.leader;
    for (field, v) in [
        ("leader.start_before", l.start_before),
        ("leader.target_beyond", l.target_beyond),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(invalid(
                label,
                field,
                format!("{v} must be a non-negative finite number"),
            ));
        }
    }
    let heading0 = (centre[1] - centre[0]).normalize();
    let n = centre.len();
    let heading_end = (centre[n - 1] - centre[n - 2]).normalize();
    let start = centre[0] - heading0 * l.start_before;
    let target = centre[n - 1] + heading_end * l.target_beyond;
    let mut path: Vec<Vec2> = centre.clone();
    if l.target_beyond > 0.0 {
        path.push(target);
    }
    if l.start_before == 0.0 {
        path.remove(0);
    }
    let initial = formation::positions(&file.formation, &params, start, heading0, file.seed)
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
    let goal_radius = file
        .goal
        .radius
        .unwrap_or((params.agents - 1) as f64 * params.d_n);
    positive(label, "goal.radius", goal_radius)?;
    let r = &file.run;
    if !(r.stall_fraction.is_finite() && r.stall_fraction >= 0.0) {
        return Err(invalid(
            label,
            "run.stall_fraction",
            format!("{} must be a non-negative finite number", r.stall_fraction),
        ));
    }
    for (field, v) in [
        ("run.deadlock_steps", r.deadlock_steps),
        ("run.stall_steps", r.stall_steps),
    ] {
        if v == 0 {
            return Err(invalid(label, field, "0 must be at least 1"));
        }
    }
    let mut scenario = Scenario {
        name: file.name.clone().unwrap_or_else(|| stem.to_string()),
        source: label.to_string(),
        seed: file.seed,
        params,
        obstacles,
        centre_line: centre.clone(),
        path,
        target,
        exit: c.walls.then_some(ExitLine {
            point: centre[n - 1],
            direction: heading_end,
        }),
        goal_radius,
        initial,
        max_steps: 0,
        deadlock_steps: r.deadlock_steps,
        stall_steps: r.stall_steps,
        stall_fraction: r.stall_fraction,
        overrides: Vec::new(),
    };
    let length = scenario.path_length();
    if length.is_nan() || length > MAX_PATH {
        return Err(invalid(
            label,
            "corridor",
            format!("the leader's path is {length:.3e} m long, at most {MAX_PATH:.0} m"),
        ));
    }
    scenario.max_steps = match r.max_steps {
        Some(0) => return Err(invalid(label, "run.max_steps", "0 must be at least 1")),
        Some(m) => m,
        None => {
            (1.3 * length / scenario.params.leader_speed)
                .ceil()
                .min(1e12) as u64
                + 200
        }
    };
    if scenario.max_steps > MAX_STEPS {
        return Err(invalid(
            label,
            "params.leader_speed",
            format!(
                "{}: the path of {length:.3e} m takes {} steps, more than the cap of {MAX_STEPS} steps",
                scenario.params.leader_speed, scenario.max_steps
            ),
        ));
    }
    check_initial_state(&scenario, label)?;
    Ok(scenario)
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
