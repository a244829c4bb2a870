//! Reading and overriding scenario files: the text, the presets' parameters, the `--set`
//! overrides, and errors with the line of the field at fault; the scenario itself is built
//! and checked by [`super::build`].

use super::error::ScenarioError;
use super::file::{Preset, ScenarioFile};
use super::lines::field_line;
use super::Scenario;
use std::path::{Path, PathBuf};
use tether_common::Params;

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
    /// A preset when `arg` is a preset's name, even beside a file or folder of that name
    /// (write `./NAME` for the file); a file when `arg` is a path (it holds a `/` or ends in
    /// `.toml`) or names an existing file; else a preset name (unknown, refused by
    /// [`load`]).
    pub fn from_arg(arg: &str) -> Self {
        let path_like = arg.contains('/') || arg.ends_with(".toml");
        let preset = presets().iter().any(|p| p.0 == arg);
        if path_like || (!preset && Path::new(arg).exists()) {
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
pub fn parse_override(arg: &str) -> Result<Override, OverrideError> {
    let (key, raw) = arg
        .split_once('=')
        .ok_or_else(|| OverrideError::NoEquals(arg.to_string()))?;
    let key = key.trim();
    if key.is_empty() || key.split('.').any(|part| part.is_empty()) {
        return Err(OverrideError::BadKey(arg.to_string()));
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
        Err(_) => {
            return Err(OverrideError::NotToml {
                key: key.to_string(),
                raw: raw.to_string(),
            })
        }
    };
    Ok(Override {
        key: key.to_string(),
        value,
    })
}

/// A `--set` that does not parse.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum OverrideError {
    /// No `=`.
    #[error("--set {0:?}: expected KEY=VALUE")]
    NoEquals(String),
    /// A key that is not a dotted path.
    #[error("--set {0:?}: the key must be a dotted path such as corridor.half_width")]
    BadKey(String),
    /// A value that is not TOML (nor a bare word).
    #[error("--set {key}: {raw:?} is not a TOML value")]
    NotToml {
        /// The key.
        key: String,
        /// The value as given.
        raw: String,
    },
}

/// Reads, overrides, builds and validates a scenario.
pub fn load(source: &Source, overrides: &[Override]) -> Result<Scenario, ScenarioError> {
    let label = source.label();
    let (text, stem) = match source {
        Source::File(path) => (
            crate::input::read_text(path).map_err(|e| ScenarioError::Io {
                file: label.clone(),
                message: match e {
                    crate::input::InputError::Io { source, .. } => source.to_string(),
                    e => e
                        .to_string()
                        .split_once(": ")
                        .map_or_else(String::new, |(_, why)| why.to_string()),
                },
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
        set(&mut table, &o.key, o.value.clone()).map_err(|part| ScenarioError::Override {
            file: label.into(),
            key: o.key.clone(),
            message: format!("{part} is not a table"),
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
    let mut scenario =
        super::build::build(file, label, stem).map_err(|e| with_line(e, text, overrides))?;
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

/// Sets a dotted key in a table, creating tables on the way; the error is the part of the
/// key that names something other than a table.
fn set<'k>(table: &mut toml::Table, key: &'k str, value: toml::Value) -> Result<(), &'k str> {
    let mut parts: Vec<&str> = key.split('.').collect();
    let last = parts.pop().expect("non-empty key");
    let mut here = table;
    for part in parts {
        let entry = here
            .entry(part.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        here = entry.as_table_mut().ok_or(part)?;
    }
    here.insert(last.to_string(), value);
    Ok(())
}
