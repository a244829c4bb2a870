//! The figures of the results page (`docs/results.md`, and the initial states the scenarios
//! guide shows) and what makes each: the table behind `tether-world figures`. A [`Source`]
//! is a tether-world command (a run, a drawing, or a sweep and its plot) writing into a
//! folder of its own; a [`Figure`] is one SVG of a source's folder, named after its file in
//! `docs/figures/`. [`place`] copies a figure, replacing only a file tether wrote.

use crate::output::OutputError;
use crate::study::sweep::{CaseError, ReadSweepError};
use std::collections::BTreeSet;
use std::ffi::OsString;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// How a source makes its figures.
#[derive(Debug, Clone, Copy)]
pub enum Make {
    /// `tether-world run ARGS --out DIR --force`, about `seconds` on the project's VM.
    Run {
        /// The scenario and its flags.
        args: &'static [&'static str],
        /// Its rough cost.
        seconds: u32,
    },
    /// `tether-world draw PRESET --out DIR/initial.svg`.
    Draw(&'static str),
    /// `tether-world sweep FILE --out DIR`, then `tether-world plot-sweep DIR PLOT`.
    Sweep {
        /// The sweep file, from the workspace's top folder.
        file: &'static str,
        /// The flags of `plot-sweep`.
        plot: &'static [&'static str],
    },
}

/// What makes one or more figures, into a folder of its own.
#[derive(Debug, Clone, Copy)]
pub struct Source {
    /// Its folder under `figures --out`, and its name in messages.
    pub name: &'static str,
    /// Its command.
    pub make: Make,
}

/// One figure of the docs.
#[derive(Debug, Clone, Copy)]
pub struct Figure {
    /// Its name: the stem of its file in `docs/figures/`.
    pub name: &'static str,
    /// The [`Source`] that makes it.
    pub source: &'static str,
    /// Its file in the source's folder.
    pub file: &'static str,
}

const fn run(name: &'static str, args: &'static [&'static str], seconds: u32) -> Source {
    Source {
        name,
        make: Make::Run { args, seconds },
    }
}

const fn draw(name: &'static str, preset: &'static str) -> Source {
    Source {
        name,
        make: Make::Draw(preset),
    }
}

const fn sweep(name: &'static str, file: &'static str, plot: &'static [&'static str]) -> Source {
    Source {
        name,
        make: Make::Sweep { file, plot },
    }
}

/// Every source, in the order `figures` makes them (the cheap ones first).
pub const SOURCES: &[Source] = &[
    run("fig3-14", &["fig3-14"], 2),
    run("fig3-13", &["fig3-13"], 1),
    run(
        "fig3-14-los-min",
        &["fig3-14", "--set", "params.los_margin=\"min\""],
        2,
    ),
    run(
        "fig3-13-unicycle",
        &["fig3-13", "--set", "dynamics=unicycle"],
        2,
    ),
    draw("initial-fig3-12", "fig3-12"),
    draw("initial-fig3-13", "fig3-13"),
    draw("initial-fig3-14", "fig3-14"),
    draw("initial-ch2-open", "ch2-open"),
    sweep(
        "leader-profile",
        "world/sweeps/leader-profile.toml",
        &["--x", "profile", "--group", "past_flock,update"],
    ),
    sweep(
        "pacing",
        "world/sweeps/pacing.toml",
        &["--x", "pace", "--group", "controller,slow"],
    ),
    sweep(
        "long-flocks",
        "world/sweeps/long-flocks.toml",
        &["--x", "agents", "--group", "past_flock,update"],
    ),
    sweep(
        "dynamics",
        "world/sweeps/dynamics.toml",
        &["--x", "speed", "--group", "params,model"],
    ),
    sweep(
        "robustness",
        "world/sweeps/robustness.toml",
        &["--x", "disturbance", "--group", "controller"],
    ),
    sweep("thesis", "world/sweeps/thesis.toml", &[]),
    sweep("thesis-balanced", "world/sweeps/thesis-balanced.toml", &[]),
];

const fn fig(name: &'static str, source: &'static str, file: &'static str) -> Figure {
    Figure { name, source, file }
}

/// Every figure of the docs, by source.
pub const FIGURES: &[Figure] = &[
    fig("fig3-14-snapshots", "fig3-14", "snapshots.svg"),
    fig("fig3-14-fiedler", "fig3-14", "fiedler.svg"),
    fig("fig3-14-inputs", "fig3-14", "inputs.svg"),
    fig("fig3-13-snapshots", "fig3-13", "snapshots.svg"),
    fig(
        "fig3-14-los-min-snapshots",
        "fig3-14-los-min",
        "snapshots.svg",
    ),
    fig(
        "fig3-13-unicycle-snapshots",
        "fig3-13-unicycle",
        "snapshots.svg",
    ),
    fig("initial-fig3-12", "initial-fig3-12", "initial.svg"),
    fig("initial-fig3-13", "initial-fig3-13", "initial.svg"),
    fig("initial-fig3-14", "initial-fig3-14", "initial.svg"),
    fig("initial-ch2-open", "initial-ch2-open", "initial.svg"),
    fig("leader-profile-steps", "leader-profile", "steps.svg"),
    fig("pacing-reached", "pacing", "reached.svg"),
    fig("pacing-failures", "pacing", "failures.svg"),
    fig("long-flocks-reached", "long-flocks", "reached.svg"),
    fig("long-flocks-failures", "long-flocks", "failures.svg"),
    fig("dynamics-reached", "dynamics", "reached.svg"),
    fig("dynamics-failures", "dynamics", "failures.svg"),
    fig("robustness-reached", "robustness", "reached.svg"),
    fig("robustness-failures", "robustness", "failures.svg"),
    fig("sweep-reached", "thesis", "reached.svg"),
    fig("sweep-steps", "thesis", "steps.svg"),
    fig("sweep-failures", "thesis", "failures.svg"),
    fig("sweep-balanced-reached", "thesis-balanced", "reached.svg"),
    fig("sweep-balanced-failures", "thesis-balanced", "failures.svg"),
];

/// The rough cost of a source.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cost {
    /// A run or a drawing: about this many seconds.
    Seconds(u32),
    /// A sweep of this many cases (about a second each on 2 cores).
    Cases(usize),
}

impl Source {
    /// The figures it makes.
    pub fn figures(&self) -> impl Iterator<Item = &'static Figure> + '_ {
        FIGURES.iter().filter(move |f| f.source == self.name)
    }

    /// Its command lines (the arguments after `tether-world`), in order, writing into `dir`.
    pub fn commands(&self, dir: &Path) -> Vec<Vec<OsString>> {
        // the words before the folder, the folder, the words after it
        let line = |head: &[&str], dir: &Path, tail: &[&str]| {
            let mut l: Vec<OsString> = head.iter().map(OsString::from).collect();
            l.push(dir.into());
            l.extend(tail.iter().map(OsString::from));
            l
        };
        match self.make {
            Make::Run { args, .. } => {
                let head: Vec<&str> = [&["run"], args, &["--out"]].concat();
                vec![line(&head, dir, &["--force"])]
            }
            Make::Draw(preset) => vec![line(
                &["draw", preset, "--out"],
                &dir.join("initial.svg"),
                &[],
            )],
            Make::Sweep { file, plot } => vec![
                line(&["sweep", file, "--out"], dir, &[]),
                line(&["plot-sweep"], dir, plot),
            ],
        }
    }

    /// Its rough cost; a sweep's case count is read from its file.
    pub fn cost(&self) -> Result<Cost, CostError> {
        match self.make {
            Make::Run { seconds, .. } => Ok(Cost::Seconds(seconds)),
            Make::Draw(_) => Ok(Cost::Seconds(1)),
            Make::Sweep { file, .. } => {
                let read = crate::study::sweep::read(Path::new(file))?;
                let cases = crate::study::sweep::cases(&read, file).map_err(Box::new)?;
                Ok(Cost::Cases(cases.len()))
            }
        }
    }
}

/// Why a sweep's case count is not known.
#[derive(Debug, Error)]
pub enum CostError {
    /// The sweep file cannot be read.
    #[error(transparent)]
    Read(#[from] ReadSweepError),
    /// Its cases cannot be made.
    #[error(transparent)]
    Cases(#[from] Box<CaseError>),
}

/// Why `figures --only` was refused.
#[derive(Debug, Error)]
pub enum SelectError {
    /// A name that is no figure's.
    #[error("figures --only {name:?}: no such figure (`figures --list` names them)")]
    Unknown {
        /// The name given.
        name: String,
    },
}

/// The figures named (all of them when `only` is empty), in table order, and the sources
/// that make them, each once.
pub fn select(
    only: &[String],
) -> Result<(Vec<&'static Figure>, Vec<&'static Source>), SelectError> {
    if let Some(name) = only.iter().find(|n| !FIGURES.iter().any(|f| &f.name == n)) {
        return Err(SelectError::Unknown { name: name.clone() });
    }
    let figures: Vec<&Figure> = FIGURES
        .iter()
        .filter(|f| only.is_empty() || only.iter().any(|n| n == f.name))
        .collect();
    let needed: BTreeSet<&str> = figures.iter().map(|f| f.source).collect();
    let sources = SOURCES.iter().filter(|s| needed.contains(s.name)).collect();
    Ok((figures, sources))
}

/// Why a figure was not copied into place.
#[derive(Debug, Error)]
pub enum PlaceError {
    /// The target exists and is not an SVG tether wrote: refused, untouched.
    #[error("{}: exists and is not an SVG tether wrote: refused, left untouched (move it away to regenerate it)", path.display())]
    NotOurs {
        /// The target.
        path: PathBuf,
    },
    /// A file that cannot be read.
    #[error("{}: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The source's figure is not one tether wrote (or is missing).
    #[error("{}: the source did not write this figure", path.display())]
    NotMade {
        /// The file looked for.
        path: PathBuf,
    },
    /// The target is not a regular file, or cannot be written.
    #[error(transparent)]
    Output(#[from] OutputError),
}

/// Refuses `target` unless it is absent or a regular file holding an SVG tether wrote
/// ([`crate::plot::marked`]); touches nothing.
pub fn may_replace(target: &Path) -> Result<(), PlaceError> {
    crate::output::check_file("figure", target)?;
    match std::fs::read(target) {
        Ok(bytes) if crate::plot::marked(&String::from_utf8_lossy(&bytes)) => Ok(()),
        Ok(_) => Err(PlaceError::NotOurs {
            path: target.to_path_buf(),
        }),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(source) => Err(PlaceError::Read {
            path: target.to_path_buf(),
            source,
        }),
    }
}

/// Copies the figure `from` (an SVG tether wrote) to `to`, whole, if [`may_replace`] allows.
pub fn place(from: &Path, to: &Path) -> Result<(), PlaceError> {
    let bytes = std::fs::read(from).map_err(|_| PlaceError::NotMade {
        path: from.to_path_buf(),
    })?;
    if !crate::plot::marked(&String::from_utf8_lossy(&bytes)) {
        return Err(PlaceError::NotMade {
            path: from.to_path_buf(),
        });
    }
    may_replace(to)?;
    Ok(crate::output::write_file("figure", to, &bytes)?)
}
