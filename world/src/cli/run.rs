//! `tether-world run` and `replay`: the run plan built from the flags, the flock started as
//! the plan says, the world loop run into the run folder.

use super::flags::fault_schedule;
use super::{load, RunArgs};
use crate::flock::processes::{Launch, Processes};
use crate::flock::{Flock, InProcess};
use crate::progress::Progress;
use crate::record::{self, run_folder, RunFolder};
use crate::scenario::Scenario;
use crate::simulation::{Event, Sink, StepRecord, World};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;
use tether_common::ipc::zenoh::{Remote, ZenohSettings};
use tether_common::{trajectory, Mode, RunPlan, SolverSettings};

/// Runs `args`, writes the run folder and returns the summary and the folder. Ctrl-C stops
/// the run between two steps; what was recorded is kept and the outcome is `interrupted`.
/// Without `--out` the folder is a new `runs/<name>/<counter>/` and `runs/<name>/latest`
/// points at it once the run is written; a run that fails before writing anything leaves no
/// empty numbered folder behind.
pub fn run(args: &RunArgs) -> Result<(crate::record::summary::Summary, PathBuf), String> {
    let scenario = load(&args.scenario, &args.overrides)?;
    let plan = args.plan(&scenario);
    let numbered = args.out.is_none();
    let dir = match &args.out {
        Some(out) => out.clone(),
        None => {
            run_folder::fresh(&Path::new("runs").join(&scenario.name)).map_err(|e| e.to_string())?
        }
    };
    if let Some(path) = &args.mcap {
        // before the first step: a file that cannot be written is found now, not after the run
        super::guard::writable_file("--mcap", path)?;
    }
    let output = Output {
        dir: dir.clone(),
        force: args.force,
        quiet: args.quiet,
        profile: args.profile,
        trace: args.trace.clone(),
        threads: args.threads,
    };
    match execute(&scenario, &plan, &args.launch(), &output) {
        Ok(summary) => {
            if numbered {
                run_folder::link_latest(&dir).map_err(|e| e.to_string())?;
            }
            if let Some(path) = &args.mcap {
                // from the run folder alone, as `export` reads it
                if args.quiet {
                    crate::export::mcap(&dir, path)?;
                } else {
                    super::export(&dir, path)?;
                }
            }
            Ok((summary, dir))
        }
        Err(e) => {
            if numbered {
                // removes the folder only if the run wrote nothing into it
                let _ = std::fs::remove_dir(&dir);
            }
            Err(e)
        }
    }
}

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

impl RunArgs {
    /// The run plan these flags ask for on `scenario` (whose agents and step limit `--chaos`
    /// draws over); [`execute`] validates it.
    pub fn plan(&self, scenario: &Scenario) -> RunPlan {
        let (kills, faults) = fault_schedule(self, scenario);
        RunPlan {
            update: self.update,
            mode: self.mode,
            deadline_ms: self.deadline_ms,
            kills,
            faults,
            on_fault: self.on_fault,
            restart_hold_ms: self.restart_hold_ms,
            dump_problems: self.dump_problems,
            controller: self.controller,
            solver: SolverSettings::default(),
        }
    }

    /// How this sitting hosts the agent processes.
    pub fn launch(&self) -> Launch {
        Launch {
            run: self
                .run
                .clone()
                .unwrap_or_else(|| format!("w{}", std::process::id())),
            attach: self.attach,
            connect_timeout: Duration::from_secs_f64(self.connect_timeout),
            bin_dir: None,
            pin: self.pin,
            remote: self.listen.as_ref().map(|endpoint| Remote {
                settings: ZenohSettings {
                    endpoint: endpoint.clone(),
                    file: self.zenoh_config.clone(),
                },
                ids: self.remote.clone().and_then(|r| r.0),
            }),
        }
    }
}

/// Runs `scenario` as `plan` says, hosting processes as `launch` says, into `output`;
/// returns the summary.
pub fn execute(
    scenario: &Scenario,
    plan: &RunPlan,
    launch: &Launch,
    output: &Output,
) -> Result<crate::record::summary::Summary, String> {
    let dir = &output.dir;
    plan.validate(scenario.agents())
        .map_err(|e| e.to_string())?;
    // Start the flock before touching the run folder, so a flock that cannot start leaves
    // nothing half-written.
    record::refuse_occupied(dir, output.force).map_err(|e| e.to_string())?;
    // Dumping problems needs the folder before the agents start (they write into it).
    let dump_dir = if plan.dump_problems {
        record::prepare(dir, output.force).map_err(|e| e.to_string())?;
        Some(std::fs::canonicalize(dir).map_err(|e| format!("{}: {e}", dir.display()))?)
    } else {
        None
    };
    if launch.remote.is_some() && plan.mode != Mode::Processes {
        return Err("--listen and --remote need --mode processes".into());
    }
    let briefing = scenario.briefing(plan, dump_dir);
    if plan.mode == Mode::Processes {
        tether_common::ipc::RunConfig::check_fits(&briefing)?;
    }
    let mut flock: Box<dyn Flock> = match plan.mode {
        Mode::Inprocess => {
            let threads = output.threads.unwrap_or_else(|| {
                std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
            });
            let engine =
                InProcess::new(&briefing).map_err(|e| format!("{}: {e}", dir.display()))?;
            Box::new(engine.with_threads(threads).map_err(|e| e.to_string())?)
        }
        Mode::Processes => {
            Box::new(Processes::start(&briefing, launch).map_err(|e| e.to_string())?)
        }
    };
    record::prepare(dir, output.force).map_err(|e| e.to_string())?;
    if let Some(path) = &output.trace {
        // before the first step: a trace that cannot be written is found now, not after the run
        super::guard::writable_file("--trace", path)?;
    }
    let mut folder =
        RunFolder::create(dir, scenario, plan.update, plan.mode).map_err(|e| e.to_string())?;
    if output.profile {
        folder = folder.with_profile().map_err(|e| e.to_string())?;
    }
    folder
        .write_world(&crate::record::world_file::WorldFile::new(
            scenario,
            plan.clone(),
        ))
        .map_err(|e| e.to_string())?;
    if let Some(path) = &output.trace {
        folder = folder.with_trace(path.clone());
    }
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    // A second Ctrl-C while the first is being handled is ignored: the run stops once.
    let _ = ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst));
    let mut world = World::new(scenario, plan.update);
    let end = {
        let mut sink = Shown {
            inner: &mut folder,
            progress: Progress::new("step", expected_steps(scenario), output.quiet),
        };
        world.run(flock.as_mut(), &mut sink, &|| stop.load(Ordering::Relaxed))
    };
    drop(flock);
    if briefing.dump_dir.is_some() {
        record::merge_problems(dir).map_err(|e| e.to_string())?;
    }
    let summary = folder.finish(scenario, &end).map_err(|e| e.to_string())?;
    if !output.quiet {
        println!(
            "{}: {} at step {} (min Fiedler {:.3}, min pair distance {:.3} m, solve p50 {:.0} us) -> {}",
            scenario.name,
            summary.outcome.as_str(),
            summary.steps,
            summary.min_fiedler,
            summary.min_agent_distance,
            summary.solve_us.p50,
            dir.display()
        );
        if let Some(l) = &summary.latency {
            print!("{}", crate::record::latency::table(l));
        }
    }
    Ok(summary)
}

/// Replays the run in `dir` from its `world.json` alone (its scenario and its run plan, the
/// mode replaced by `mode` when given); returns whether the trajectory came out
/// byte-identical.
pub(super) fn replay(
    dir: &Path,
    out: Option<PathBuf>,
    mode: Option<Mode>,
    force: bool,
) -> Result<bool, String> {
    let world = crate::record::world_file::WorldFile::read(dir)?;
    let scenario = world
        .scenario()
        .map_err(|e| format!("{}: {e}", dir.join("world.json").display()))?;
    let mut plan = world.run.clone();
    if let Some(m) = mode {
        plan.mode = m;
    }
    let output = Output {
        dir: out.unwrap_or_else(|| PathBuf::from(format!("{}-replay", dir.display()))),
        force,
        quiet: true,
        profile: false,
        trace: None,
        threads: None,
    };
    super::guard::refuse_replay_into(dir, &output.dir)?;
    let launch = Launch::new(format!("w{}", std::process::id()));
    execute(&scenario, &plan, &launch, &output)?;
    let read = |d: &Path| {
        let path = d.join(trajectory::FILE);
        std::fs::read(&path).map_err(|e| format!("{}: {e}", path.display()))
    };
    let out = &output.dir;
    let (a, b) = (read(dir)?, read(out)?);
    if a == b {
        println!(
            "identical: {} and {} have the same trajectory.csv ({} bytes)",
            dir.display(),
            out.display(),
            a.len()
        );
        Ok(true)
    } else {
        let line = a
            .split(|&c| c == b'\n')
            .zip(b.split(|&c| c == b'\n'))
            .position(|(x, y)| x != y)
            .map_or(0, |k| k + 1);
        println!(
            "DIFFERENT: {} and {} first differ at line {line} of trajectory.csv",
            dir.display(),
            out.display()
        );
        Ok(false)
    }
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
