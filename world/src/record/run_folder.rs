//! The run folder: `trajectory.csv`, `timing.csv` and `events.jsonl` written step by step
//! and flushed, so a crash loses at most the step in flight; `summary.json` (and the Chrome
//! trace) at the end. What is drawn from the folder (the plots, `viewer.html`) is the run's
//! caller's to write, once the folder is complete ([`crate::run`]).

use crate::outcome::RunEnd;
use crate::output::{check_file, write_file, AtomicFile};
use crate::record::latency::Profile;
use crate::record::pacing::{self, PacingWriter};
use crate::record::summary::{Summary, SummaryBuilder};
use crate::record::world_file::{self, WorldFile};
use crate::report::{Event, Memory, PaceRow, Sink, StepRecord};
use crate::scenario::Scenario;
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use tether_common::body_record::{self, BodyRow, BodyWriter};
use tether_common::dynamics::Model;
use tether_common::plan::Pace;
use tether_common::trajectory::{self, RowStatus, TrajectoryRow, TrajectoryWriter};
use tether_common::{Mode, UpdateMode};

/// Files that mark a folder as holding a run.
const RUN_FILES: [&str; 4] = [
    trajectory::FILE,
    "summary.json",
    "events.jsonl",
    "world.json",
];

/// Why a run folder cannot be used.
#[derive(Debug)]
pub enum RunFolderError {
    /// The folder holds another run and `--force` was not given.
    Occupied(PathBuf),
    /// The folder or a file in it cannot be written.
    Io(PathBuf, io::Error),
    /// The run folder's path is something else than a folder.
    NotAFolder(PathBuf, &'static str),
    /// A file of the folder is refused (it is not a regular file).
    Output(crate::output::OutputError),
}

impl From<crate::output::OutputError> for RunFolderError {
    fn from(e: crate::output::OutputError) -> Self {
        Self::Output(e)
    }
}

impl std::fmt::Display for RunFolderError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Occupied(p) => write!(
                f,
                "{}: holds another run (use --force to overwrite it)",
                p.display()
            ),
            Self::Io(p, e) => write!(f, "{}: cannot write: {e}", p.display()),
            Self::NotAFolder(p, kind) => write!(
                f,
                "{}: is {kind}, not a folder: give a folder for the run (--out)",
                p.display()
            ),
            Self::Output(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for RunFolderError {}

/// Refuses a folder that holds another run, unless `force`; touches nothing.
pub fn refuse_occupied(dir: &Path, force: bool) -> Result<(), RunFolderError> {
    if !force && RUN_FILES.iter().any(|f| dir.join(f).exists()) {
        return Err(RunFolderError::Occupied(dir.to_path_buf()));
    }
    Ok(())
}

/// Checks that `dir` can take a run: creates it, refuses one that holds another run unless
/// `force`, and proves it writable.
pub fn prepare(dir: &Path, force: bool) -> Result<(), RunFolderError> {
    if let Ok(meta) = std::fs::metadata(dir) {
        if !meta.is_dir() {
            let kind = crate::output::kind_of(&meta);
            return Err(RunFolderError::NotAFolder(dir.to_path_buf(), kind));
        }
    }
    refuse_occupied(dir, force)?;
    std::fs::create_dir_all(dir).map_err(|e| RunFolderError::Io(dir.to_path_buf(), e))?;
    let probe = dir.join(".tether-write-test");
    File::create(&probe).map_err(|e| RunFolderError::Io(dir.to_path_buf(), e))?;
    let _ = std::fs::remove_file(probe);
    Ok(())
}

/// The link in a scenario's folder of numbered runs that points at the newest.
pub const LATEST: &str = "latest";

/// Creates the next numbered run folder in `base` (`001`, `002`, ...: one more than the
/// highest number there) and returns it. `base` is created if missing; the new folder is
/// created exclusively, so a run never writes into a folder it did not make, even beside
/// another run starting at the same time.
pub fn fresh(base: &Path) -> Result<PathBuf, RunFolderError> {
    let io = |p: &Path| {
        let p = p.to_path_buf();
        move |e| RunFolderError::Io(p, e)
    };
    std::fs::create_dir_all(base).map_err(io(base))?;
    let highest = std::fs::read_dir(base)
        .map_err(io(base))?
        .flatten()
        .filter_map(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            let digits = !name.is_empty() && name.bytes().all(|b| b.is_ascii_digit());
            digits.then(|| name.parse::<u64>().ok()).flatten()
        })
        .max()
        .unwrap_or(0);
    let mut n = highest + 1;
    loop {
        let dir = base.join(format!("{n:03}"));
        match std::fs::create_dir(&dir) {
            Ok(()) => return Ok(dir),
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => n += 1,
            Err(e) => return Err(RunFolderError::Io(dir, e)),
        }
    }
}

/// Points `<dir's parent>/latest` at `dir` (a relative symlink), replacing the link there
/// in one rename so that it never dangles.
pub fn link_latest(dir: &Path) -> Result<(), RunFolderError> {
    let (Some(base), Some(name)) = (dir.parent(), dir.file_name()) else {
        return Err(RunFolderError::Io(
            dir.to_path_buf(),
            io::Error::other("a numbered run folder has a parent"),
        ));
    };
    let link = base.join(LATEST);
    let temp = base.join(format!(".{LATEST}-{}", std::process::id()));
    let _ = std::fs::remove_file(&temp);
    std::os::unix::fs::symlink(name, &temp).map_err(|e| RunFolderError::Io(temp.clone(), e))?;
    std::fs::rename(&temp, &link).map_err(|e| {
        let _ = std::fs::remove_file(&temp);
        RunFolderError::Io(link, e)
    })
}

/// Merges the followers' own problem dumps (`problems-<id>.jsonl`) into `problems.jsonl`,
/// ordered by step, then agent, and removes them.
pub fn merge_problems(dir: &Path) -> Result<(), RunFolderError> {
    let io = |p: &Path| {
        let p = p.to_path_buf();
        move |e| RunFolderError::Io(p, e)
    };
    let mut lines: Vec<(u64, u64, String)> = Vec::new();
    let mut parts = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(io(dir))?.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        if name.starts_with("problems-") && name.ends_with(".jsonl") {
            let text = std::fs::read_to_string(entry.path()).map_err(io(&entry.path()))?;
            for line in text.lines() {
                // a line cut short by a killed agent is dropped, not propagated
                let Ok(v) = serde_json::from_str::<serde_json::Value>(line) else {
                    continue;
                };
                let key = (
                    v["step"].as_u64().unwrap_or(u64::MAX),
                    v["agent"].as_u64().unwrap_or(u64::MAX),
                );
                lines.push((key.0, key.1, line.to_string()));
            }
            parts.push(entry.path());
        }
    }
    lines.sort_by_key(|l| (l.0, l.1));
    let path = dir.join("problems.jsonl");
    let mut out = AtomicFile::create("--dump-problems", &path)?;
    for (_, _, line) in &lines {
        writeln!(out.writer(), "{line}").map_err(io(&path))?;
    }
    out.commit()?;
    for p in parts {
        let _ = std::fs::remove_file(p);
    }
    Ok(())
}

/// Who is told as a run folder fills: the supervisor of a supervised engine, which records
/// the run should the engine die.
pub trait Watcher {
    /// `world.json` is written into `dir`.
    fn folder(&mut self, dir: &Path);
    /// Step `step` is written whole and flushed.
    fn step(&mut self, step: u64);
}

/// What a finished run folder hands back: the summary it wrote, and every step record, for
/// what is drawn from them.
#[derive(Debug)]
pub struct Finished {
    /// `summary.json`, as written.
    pub summary: Summary,
    /// Every step record of the run, in order.
    pub steps: Vec<StepRecord>,
}

/// A record file `name` of the run folder `dir`, created (or emptied) for writing step by
/// step; refused when its path is something else than a regular file.
fn record_file(dir: &Path, name: &str) -> Result<File, RunFolderError> {
    let path = dir.join(name);
    check_file("--out", &path)?;
    File::create(&path).map_err(|e| RunFolderError::Io(path, e))
}

/// A paced run's record as it fills.
struct Paced {
    writer: PacingWriter<BufWriter<File>>,
    pace: Pace,
    rows: Vec<(u64, PaceRow)>,
}

/// Writes a run into its folder as it happens.
pub struct RunFolder {
    dir: PathBuf,
    trajectory: TrajectoryWriter<BufWriter<File>>,
    /// `body.csv` and the model, under `double` and `unicycle`.
    body: Option<(BodyWriter<BufWriter<File>>, Model)>,
    timing: BufWriter<File>,
    events: BufWriter<File>,
    summary: SummaryBuilder,
    memory: Memory,
    profile: Option<Profile<BufWriter<File>>>,
    /// A paced run's `pacing.csv`, its pace and its rows so far.
    pacing: Option<Paced>,
    trace: Option<PathBuf>,
    watcher: Option<Box<dyn Watcher>>,
    error: Option<RunFolderError>,
}

impl RunFolder {
    /// Creates the record files in `dir` (see [`prepare`]).
    pub fn create(
        dir: &Path,
        scenario: &Scenario,
        update: UpdateMode,
        mode: Mode,
    ) -> Result<Self, RunFolderError> {
        let open = |name: &str| record_file(dir, name).map(BufWriter::new);
        let trajectory = TrajectoryWriter::new(open(trajectory::FILE)?)
            .map_err(|e| RunFolderError::Io(dir.join(trajectory::FILE), e))?;
        let body = match scenario.dynamics.model {
            Model::Single => None,
            model => Some((
                BodyWriter::new(open(body_record::FILE)?)
                    .map_err(|e| RunFolderError::Io(dir.join(body_record::FILE), e))?,
                model,
            )),
        };
        let mut timing = open("timing.csv")?;
        let events = open("events.jsonl")?;
        writeln!(timing, "step,id,solve_us,scp_iterations,solver_iterations")
            .map_err(|e| RunFolderError::Io(dir.join("timing.csv"), e))?;
        Ok(Self {
            dir: dir.to_path_buf(),
            trajectory,
            body,
            timing,
            events,
            summary: SummaryBuilder::new(scenario, update, mode),
            memory: Memory::default(),
            profile: None,
            pacing: None,
            trace: None,
            watcher: None,
            error: None,
        })
    }

    /// Writes `world.json` (before the first step).
    pub fn write_world(&mut self, world: &WorldFile) -> Result<(), RunFolderError> {
        let path = self.dir.join(world_file::FILE);
        let text = serde_json::to_string_pretty(world).expect("world.json serialises");
        write_file("--out", &path, (text + "\n").as_bytes())?;
        if let Some(w) = &mut self.watcher {
            w.folder(&self.dir);
        }
        Ok(())
    }

    /// Tells `watcher` of the folder and of every step as it is flushed.
    pub fn with_watcher(mut self, watcher: Box<dyn Watcher>) -> Self {
        self.watcher = Some(watcher);
        self
    }

    /// Also profiles the run: `latency.csv` step by step, `latency` in the summary.
    pub fn with_profile(mut self) -> Result<Self, RunFolderError> {
        let file = record_file(&self.dir, "latency.csv")?;
        self.profile = Some(Profile::new(BufWriter::new(file)));
        Ok(self)
    }

    /// Also records a paced run's ticks: `pacing.csv`, `pacing` in the summary.
    pub fn with_pacing(mut self, pace: Pace) -> Result<Self, RunFolderError> {
        let file = record_file(&self.dir, pacing::FILE)?;
        let writer = PacingWriter::new(BufWriter::new(file))
            .map_err(|e| RunFolderError::Io(self.dir.join(pacing::FILE), e))?;
        self.pacing = Some(Paced {
            writer,
            pace,
            rows: Vec::new(),
        });
        Ok(self)
    }

    /// Also writes the run as a Chrome trace to `path` at the end.
    pub fn with_trace(mut self, path: PathBuf) -> Self {
        self.trace = Some(path);
        self
    }

    /// The folder the run is written into.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    fn write_step(&mut self, r: &StepRecord) -> io::Result<()> {
        for a in &r.agents {
            self.trajectory.write(&TrajectoryRow {
                step: r.step,
                id: a.id,
                x: a.position.x,
                y: a.position.y,
                ux: a.input.x,
                uy: a.input.y,
                status: if r.last {
                    RowStatus::End
                } else {
                    RowStatus::Step(a.status)
                },
            })?;
            if let (Some((out, model)), Some(b)) = (&mut self.body, &a.body) {
                out.write(&BodyRow::new(r.step, a.id, *model, &b.state, b.applied))?;
            }
            // (a late agent's tick solved nothing)
            if let Some(d) = a.decision.as_ref().filter(|d| !d.status.is_world_only()) {
                writeln!(
                    self.timing,
                    "{},{},{:.1},{},{}",
                    r.step, a.id, d.solve_us, d.scp_iterations, d.solver_iterations
                )?;
            }
        }
        self.trajectory.flush()?;
        if let Some(p) = &mut self.pacing {
            p.writer.write(r.step, &r.pacing)?;
            p.rows.extend(r.pacing.iter().map(|row| (r.step, *row)));
        }
        if let Some((out, _)) = &mut self.body {
            out.flush()?;
        }
        self.timing.flush()?;
        self.events.flush()
    }

    fn write_event(&mut self, e: &impl serde::Serialize) {
        if self.error.is_none() {
            let line = serde_json::to_string(e).expect("events serialise");
            if let Err(err) = writeln!(self.events, "{line}") {
                self.error = Some(RunFolderError::Io(self.dir.join("events.jsonl"), err));
            }
        }
    }

    /// Writes `summary.json` (and the trace, if asked), once every other record is in the
    /// folder; returns the summary and the run's step records.
    pub fn finish(mut self, scenario: &Scenario, end: &RunEnd) -> Result<Finished, RunFolderError> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        let mut summary = self.summary.finish(end, !scenario.obstacles.is_empty());
        if let Some(mut p) = self.profile.take() {
            if let Some(e) = p.error() {
                return Err(RunFolderError::Io(self.dir.join("latency.csv"), e));
            }
            summary.latency = Some(p.latency());
        }
        if let Some(p) = &self.pacing {
            summary.pacing = Some(pacing::figures(&p.pace, &p.rows));
        }
        if let Some(path) = &self.trace {
            let trace = crate::record::trace::chrome_trace(&self.memory.steps, scenario.leader());
            let text = serde_json::to_string(&trace).expect("the trace serialises");
            write_file("--trace", path, text.as_bytes())?;
        }
        let path = self.dir.join("summary.json");
        let text = serde_json::to_string_pretty(&summary).expect("summary serialises");
        write_file("--out", &path, (text + "\n").as_bytes())?;
        // readers of the folder need the end event in events.jsonl
        self.events
            .flush()
            .map_err(|e| RunFolderError::Io(self.dir.join("events.jsonl"), e))?;
        Ok(Finished {
            summary,
            steps: self.memory.steps,
        })
    }
}

impl Sink for RunFolder {
    fn step(&mut self, r: &StepRecord) {
        self.summary.step(r);
        if let Some(e) = self.summary.disconnection_event() {
            self.write_event(&e);
        }
        self.memory.step(r);
        if let Some(p) = &mut self.profile {
            p.step(r);
        }
        if self.error.is_none() {
            match self.write_step(r) {
                Ok(()) => {
                    if let Some(w) = &mut self.watcher {
                        w.step(r.step);
                    }
                }
                Err(e) => self.error = Some(RunFolderError::Io(self.dir.join(trajectory::FILE), e)),
            }
        }
    }

    fn event(&mut self, e: &Event) {
        self.summary.event(e);
        self.write_event(e);
    }
}
