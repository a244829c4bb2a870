//! One run from start to end: the flock started as the plan says, the world loop run into
//! the run folder, then what is drawn from the folder (the plots, `viewer.html`); and the
//! replay of a run from its `world.json`. The command line ([`crate::cli`]) turns its flags
//! into the [`Output`] and the plan and prints what comes back.

mod error;

pub use error::RunError;

use crate::flock::in_process::Custom;
use crate::flock::processes::{Launch, Processes, StartError};
use crate::flock::script::Scripted;
use crate::flock::{Flock, InProcess};
use crate::progress::Progress;
use crate::record::summary::Summary;
use crate::record::world_file::WorldFile;
use crate::record::{self, Finished, RunFolder};
use crate::report::{Event, PaceRow, Sink, StepRecord};
use crate::scenario::Scenario;
use crate::simulation::World;
use std::path::{Path, PathBuf};
use tether_common::plan::PlannedFault;
use tether_common::{trajectory, Briefing, Mode, RunPlan};

/// Where a run writes and what it shows: nothing of it is recorded in `world.json`, since
/// none of it changes the run.
#[derive(Debug, Clone)]
pub struct Output {
    /// The run folder the records are written into.
    pub dir: PathBuf,
    /// Overwrite a folder that holds another run.
    pub force: bool,
    /// No progress and no closing summary on the terminal.
    pub quiet: bool,
    /// Profile every hop (`latency.csv`, `summary.latency`).
    pub profile: bool,
    /// Also write a Chrome trace here.
    pub trace: Option<PathBuf>,
    /// The in-process engine's threads (`None`: every core); the same trajectory whatever.
    pub threads: Option<usize>,
}

impl Output {
    /// Into `dir`, quietly, with nothing else written.
    pub fn quiet(dir: impl Into<PathBuf>) -> Self {
        Self {
            dir: dir.into(),
            force: false,
            quiet: true,
            profile: false,
            trace: None,
            threads: None,
        }
    }
}

/// Runs `scenario` as `plan` says, hosting processes as `launch` says, into `output`;
/// returns the summary. SIGINT, SIGTERM or SIGHUP ([`crate::signals`], once the engine took
/// them) stops the run between two steps: what was recorded is kept and the outcome is
/// `interrupted`; one that comes before the run folder is made stops the run with nothing
/// written ([`RunError::Interrupted`]).
pub fn execute(
    scenario: &Scenario,
    plan: &RunPlan,
    launch: &Launch,
    output: &Output,
) -> Result<Summary, RunError> {
    execute_with(scenario, plan, launch, output, Custom::new())
}

/// [`execute`] with the controllers of `custom` in place of the built ones for their ids:
/// in-process only ([`RunError::CustomNeedsInprocess`]).
pub fn execute_with(
    scenario: &Scenario,
    plan: &RunPlan,
    launch: &Launch,
    output: &Output,
    custom: Custom,
) -> Result<Summary, RunError> {
    execute_scripted(scenario, plan, launch, output, custom, None)
}

/// [`execute_with`], the flock played to `script`, a paced run's record (`pacing.csv`),
/// when given: the replay of a paced run, in-process and without a clock.
fn execute_scripted(
    scenario: &Scenario,
    plan: &RunPlan,
    launch: &Launch,
    output: &Output,
    custom: Custom,
    script: Option<Vec<(u64, PaceRow)>>,
) -> Result<Summary, RunError> {
    let dir = &output.dir;
    if script.is_some() {
        // the record's clock and slowdowns, played in-process
        plan.validate_pace(scenario.agents(), true)
            .map_err(tether_common::plan::PlanError::from)?;
        RunPlan {
            mode: Mode::Processes,
            ..plan.clone()
        }
        .validate(scenario.agents())?;
    } else {
        plan.validate(scenario.agents())?;
    }
    plan.check_dynamics(&scenario.dynamics)?;
    // Start the flock before touching the run folder, so a flock that cannot start leaves
    // nothing half-written.
    record::refuse_occupied(dir, output.force)?;
    if launch.remote.is_some() && plan.mode != Mode::Processes {
        return Err(RunError::RemoteNeedsProcesses);
    }
    if !custom.is_empty() && plan.mode != Mode::Inprocess {
        return Err(RunError::CustomNeedsInprocess);
    }
    let briefing = scenario.briefing(plan, dump_dir(plan, output)?);
    if plan.mode == Mode::Processes {
        tether_common::ipc::RunConfig::check_fits(&briefing)?;
    }
    let mut flock = start_flock(&briefing, plan.mode, launch, output, custom)?;
    if let (Some(rows), Some(pace)) = (script, plan.pace) {
        flock = Box::new(Scripted::new(flock, rows, scenario.agents(), pace.late));
    }
    if let Some(signal) = crate::signals::received() {
        return Err(RunError::Interrupted { signal });
    }
    record::prepare(dir, output.force)?;
    let mut folder = open_folder(scenario, plan, launch, output)?;
    let end = {
        let mut sink = Shown {
            inner: &mut folder,
            progress: Progress::new("step", expected_steps(scenario), output.quiet),
        };
        // a second signal while the first is being handled changes nothing: the run stops
        // once
        World::new(scenario, plan.update).run(flock.as_mut(), &mut sink, &|| {
            crate::signals::received().is_some()
        })
    };
    drop(flock);
    if briefing.dump_dir.is_some() {
        record::merge_problems(dir)?;
    }
    let finished = folder.finish(scenario, &end)?;
    draw(dir, scenario, &finished)?;
    Ok(finished.summary)
}

/// What is drawn from a finished run folder `dir`, once every record is in it: the run's
/// plots and `viewer.html`.
pub fn draw(dir: &Path, scenario: &Scenario, finished: &Finished) -> Result<(), RunError> {
    let split = finished.summary.disconnection.as_ref();
    crate::plot::run_plots(dir, scenario, &finished.steps, split).map_err(|source| {
        RunError::Plot {
            dir: dir.to_path_buf(),
            source,
        }
    })?;
    crate::viewer::write(dir)?;
    Ok(())
}

/// The folder the followers dump their problems into, made before they start (they write
/// into it), or none.
fn dump_dir(plan: &RunPlan, output: &Output) -> Result<Option<PathBuf>, RunError> {
    if !plan.dump_problems {
        return Ok(None);
    }
    record::prepare(&output.dir, output.force)?;
    std::fs::canonicalize(&output.dir)
        .map(Some)
        .map_err(|source| RunError::Folder {
            dir: output.dir.clone(),
            source,
        })
}

/// The flock of `briefing`, in-process or as processes.
fn start_flock(
    briefing: &Briefing,
    mode: Mode,
    launch: &Launch,
    output: &Output,
    custom: Custom,
) -> Result<Box<dyn Flock>, RunError> {
    Ok(match mode {
        Mode::Inprocess => {
            // the leftovers of dead runs go whatever the mode (processes mode cleans as it
            // opens its services)
            for dead in tether_common::ipc::clean_dead_runs() {
                tracing::info!(run = %dead, "removed the iceoryx2 files of a dead run");
            }
            let threads = output.threads.unwrap_or_else(|| {
                std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
            });
            let engine = InProcess::with_controllers(briefing, custom).map_err(|source| {
                RunError::Build {
                    dir: output.dir.clone(),
                    source,
                }
            })?;
            Box::new(engine.with_threads(threads)?)
        }
        Mode::Processes => match Processes::start(briefing, launch) {
            Ok(flock) => Box::new(flock),
            Err(StartError::Interrupted { signal }) => {
                return Err(RunError::Interrupted { signal })
            }
            Err(e) => return Err(e.into()),
        },
    })
}

/// The run folder, `world.json` written, the profile and the trace as `output` asks, and
/// the supervisor (if any) told of it as it fills.
fn open_folder(
    scenario: &Scenario,
    plan: &RunPlan,
    launch: &Launch,
    output: &Output,
) -> Result<RunFolder, RunError> {
    if let Some(path) = &output.trace {
        // before the first step: a trace that cannot be written is found now, not after the run
        crate::output::writable_file("--trace", path)?;
        crate::output::refuse_inside("--trace", path, &output.dir)?;
    }
    let mut folder = RunFolder::create(&output.dir, scenario, plan.update, plan.mode)?;
    if let Some(watcher) = crate::supervisor::watcher() {
        folder = folder.with_watcher(watcher);
    }
    if output.profile {
        folder = folder.with_profile()?;
    }
    if let Some(pace) = plan.pace {
        folder = folder.with_pacing(pace)?;
    }
    let world =
        WorldFile::new(scenario, plan.clone()).with_remote(launch.remote.as_ref(), launch.insecure);
    folder.write_world(&world)?;
    if let Some(path) = &output.trace {
        folder = folder.with_trace(path.clone());
    }
    Ok(folder)
}

/// What a replay found.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Replayed {
    /// The new run folder.
    pub out: PathBuf,
    /// The length of the original `trajectory.csv`, in bytes.
    pub bytes: usize,
    /// The first line (from 1) at which the two trajectories differ; `None` when they are
    /// byte-identical.
    pub differs_at: Option<usize>,
    /// Whether the run was paced, and so replayed in-process from its `pacing.csv`.
    pub paced: bool,
}

/// Replays the run in `dir` from its `world.json` alone (its scenario and its run plan, the
/// mode replaced by `mode` when given) into `out` (default `<dir>-replay`), and compares
/// the two trajectories byte for byte.
pub fn replay(
    dir: &Path,
    out: Option<PathBuf>,
    mode: Option<Mode>,
    force: bool,
) -> Result<Replayed, RunError> {
    let (world, scenario) = WorldFile::read_scenario(dir)?;
    let mut plan = world.run;
    let script = match plan.pace {
        Some(_) => Some(paced_script(dir, &plan, mode)?),
        None => None,
    };
    if let Some(m) = mode {
        plan.mode = m;
    }
    if script.is_some() {
        plan.mode = Mode::Inprocess;
    }
    let output = Output {
        force,
        ..Output::quiet(out.unwrap_or_else(|| PathBuf::from(format!("{}-replay", dir.display()))))
    };
    crate::output::refuse_replay_into(dir, &output.dir)?;
    let launch = Launch::new(tether_common::run_name::fresh());
    let paced = script.is_some();
    execute_scripted(&scenario, &plan, &launch, &output, Custom::new(), script)?;
    let read = |d: &Path| {
        let path = d.join(trajectory::FILE);
        std::fs::read(&path).map_err(|source| RunError::Read { path, source })
    };
    let (a, b) = (read(dir)?, read(&output.dir)?);
    let differs_at = (a != b).then(|| {
        a.split(|&c| c == b'\n')
            .zip(b.split(|&c| c == b'\n'))
            .position(|(x, y)| x != y)
            .map_or(0, |k| k + 1)
    });
    Ok(Replayed {
        out: output.dir,
        bytes: a.len(),
        differs_at,
        paced,
    })
}

/// The record a paced run in `dir` replays from: its `pacing.csv`. A paced run replays
/// in-process only (`mode` processes would pace it again on this sitting's clock), and
/// only without kills or corrupt inputs (the in-process engine has no processes to kill or
/// to corrupt; a stall only delays an answer, which the record holds).
fn paced_script(
    dir: &Path,
    plan: &RunPlan,
    mode: Option<Mode>,
) -> Result<Vec<(u64, PaceRow)>, RunError> {
    if mode == Some(Mode::Processes) {
        return Err(RunError::PacedReplay(
            "a paced run replays in-process from its pacing.csv; --mode processes would pace it again on this machine's clock".into(),
        ));
    }
    if !plan.kills.is_empty() {
        return Err(RunError::PacedReplay(
            "a paced run with --kill or --chaos kills cannot be replayed in-process: it has no processes to kill".into(),
        ));
    }
    // (a stall only delays an answer, which the record holds; a corrupt input is made by
    // the agent's process)
    if plan.faults.iter().any(|f| f.kind == PlannedFault::Corrupt) {
        return Err(RunError::PacedReplay(
            "a paced run with --corrupt cannot be replayed in-process: its agents' processes made the corrupt inputs".into(),
        ));
    }
    Ok(crate::record::pacing::read(dir)?)
}

/// The steps the leader needs for its path at its speed u_N: what a run's progress counts
/// against (a run may end before, or go on past them).
fn expected_steps(scenario: &Scenario) -> u64 {
    (scenario.path_length() / scenario.params.leader_speed).ceil() as u64
}

/// A sink that shows the run's progress (steps against [`expected_steps`], then the
/// outcome), then passes everything on to the run folder.
struct Shown<'a> {
    inner: &'a mut RunFolder,
    progress: Progress,
}

impl Sink for Shown<'_> {
    fn step(&mut self, r: &StepRecord) {
        self.inner.step(r);
        self.progress
            .set(r.step, format_args!("Fiedler {:.3}", r.truth.fiedler));
    }
    fn event(&mut self, e: &Event) {
        self.inner.event(e);
        if let Event::End { outcome, .. } = e {
            self.progress.finish(outcome.as_str());
        }
    }
}
