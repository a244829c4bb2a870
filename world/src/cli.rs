//! The `tether-world` command line.

use crate::engine::{Event, Flock, InProcess, Sink, StepRecord, World};
use crate::metrics::GroundTruth;
use crate::processes::{Launch, Processes};
use crate::record::{self, RunFolder};
use crate::scenario::{self, Override, Scenario, Source};
use clap::{Parser, Subcommand};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;
use tether_common::plan::{FaultPlan, FaultPolicy, Kill, PlannedFault};
use tether_common::{trajectory, ControllerKind, Mode, RunPlan, SolverSettings, UpdateMode};

/// tether: a leader-follower flock keeping its sensing network connected through a corridor
/// of obstacles, each follower solving its own MPC (thesis chapters 2-3).
#[derive(Debug, Parser)]
#[command(name = "tether-world", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Check scenario files and print each problem.
    Validate {
        /// Scenario files (TOML) or preset names.
        #[arg(required = true)]
        files: Vec<String>,
    },
    /// Run a scenario and write its run folder.
    Run(RunArgs),
    /// Draw a scenario's initial state (obstacles, agents, sensing links) as SVG.
    Draw {
        /// Scenario file or preset name.
        #[arg(default_value = "default")]
        scenario: String,
        /// Output SVG file.
        #[arg(long, short, default_value = "initial.svg")]
        out: PathBuf,
        /// Override a scenario field, e.g. `--set corridor.half_width=0.2`.
        #[arg(long = "set", value_name = "KEY=VALUE", value_parser = scenario::parse_override)]
        overrides: Vec<Override>,
    },
    /// Measure the runtime (in-process against processes, several flock sizes, and the bare
    /// iceoryx2 floor), or with `--solver` the follower's solve time on presets; prints a
    /// markdown table.
    Bench(BenchArgs),
    /// Rerun a run from its `world.json` into a new folder and say whether the trajectory is
    /// byte-identical (exit 1 if not).
    Replay {
        /// The run folder to replay.
        dir: PathBuf,
        /// The new run folder. Default: `<dir>-replay`.
        #[arg(long, short)]
        out: Option<PathBuf>,
        /// Where the agents run this time. Default: as the run did.
        #[arg(long, value_enum)]
        mode: Option<Mode>,
        /// Overwrite a run folder that holds another run.
        #[arg(long)]
        force: bool,
    },
    /// Recompute a run's safety facts and outcome from `world.json` and `trajectory.csv` and
    /// report every disagreement with `summary.json` (exit 1 if any).
    Check {
        /// The run folder.
        dir: PathBuf,
    },
    /// Run the Cartesian product of a sweep file's overrides in-process on all cores into
    /// `DIR/results.csv` (resumable: cases already there are skipped).
    Sweep {
        /// The sweep file (TOML), e.g. world/sweeps/thesis.toml.
        file: PathBuf,
        /// The results folder.
        #[arg(long, short)]
        out: PathBuf,
        /// No progress bar.
        #[arg(long, short)]
        quiet: bool,
    },
    /// Draw a sweep's figures from its `results.csv`: the share of cases without deadlock and
    /// the steps to reach the target against the path width (thesis Figs 3.15-3.16), and the
    /// mean follower inputs as a markdown table (Table 3.1).
    PlotSweep {
        /// The results folder of `sweep`.
        dir: PathBuf,
    },
    /// The far end of the bench's ping-pong (started by `bench`).
    #[command(hide = true)]
    Pong {
        /// The ping-pong's run name.
        #[arg(long)]
        run: String,
    },
}

/// Options of `tether-world bench`.
#[derive(Debug, clap::Args)]
pub struct BenchArgs {
    /// Time the follower's MPC on presets instead of the runtime.
    #[arg(long)]
    pub solver: bool,
    /// Flock sizes of the runtime bench.
    #[arg(long, value_delimiter = ',', default_values_t = [5usize, 10, 20, 50])]
    pub agents: Vec<usize>,
    /// Steps per run of the runtime bench.
    #[arg(long, default_value_t = 100)]
    pub steps: u64,
    /// Presets (or scenario files) of the solver bench.
    #[arg(default_values_t = ["fig3-12".to_string(), "fig3-13".to_string(), "fig3-14".to_string(), "ch2-open".to_string()])]
    pub presets: Vec<String>,
    /// Print JSON instead of a markdown table.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `tether-world run`.
#[derive(Debug, Clone, clap::Args)]
pub struct RunArgs {
    /// Scenario file or preset name (default, fig3-12, fig3-13, fig3-14, ch2-open, open-wide).
    #[arg(default_value = "default")]
    pub scenario: String,
    /// Run folder. Default: `runs/<scenario name>`.
    #[arg(long, short)]
    pub out: Option<PathBuf>,
    /// Override a scenario field, e.g. `--set corridor.half_width=0.2` (validated like the file).
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = scenario::parse_override)]
    pub overrides: Vec<Override>,
    /// Where the agents run.
    #[arg(long, value_enum, default_value_t = Mode::Processes)]
    pub mode: Mode,
    /// The run's name: its iceoryx2 prefix, which agents started by hand give as `--run`.
    /// Default: `w<pid>`, unique on the machine.
    #[arg(long)]
    pub run: Option<String>,
    /// Create the services and wait for agents started by hand (`tether-agent --run RUN
    /// --id I`, `tether-leader --run RUN`) instead of starting them.
    #[arg(long)]
    pub attach: bool,
    /// How long the world waits for an agent's input in one step (ms).
    #[arg(long, default_value_t = 5000)]
    pub deadline_ms: u64,
    /// How long the world waits for every agent to connect (s).
    #[arg(long, default_value_t = 20.0)]
    pub connect_timeout: f64,
    /// Profile every hop: `latency.csv` per step and agent, percentiles per stage in
    /// `summary.json` under `latency` and as a table at the end.
    #[arg(long)]
    pub profile: bool,
    /// Write the run as a Chrome trace (Perfetto, chrome://tracing) to this file.
    #[arg(long, value_name = "FILE")]
    pub trace: Option<PathBuf>,
    /// SIGKILL agent ID's process at step STEP (processes mode; repeatable).
    #[arg(long, value_name = "ID@STEP", value_parser = parse_at)]
    pub kill: Vec<(u32, u64)>,
    /// Agent ID stops answering for MS milliseconds at step STEP (repeatable).
    #[arg(long, value_name = "ID@STEP:MS", value_parser = parse_stall)]
    pub stall: Vec<(u32, u64, u64)>,
    /// Agent ID sends a non-finite input at step STEP (repeatable).
    #[arg(long, value_name = "ID@STEP", value_parser = parse_at)]
    pub corrupt: Vec<(u32, u64)>,
    /// Random kills and stalls: each agent, at each step, with probability RATE, half kills
    /// and half stalls of 1.5 deadlines; reproducible from SEED.
    #[arg(long, value_name = "SEED:RATE", value_parser = parse_chaos)]
    pub chaos: Option<(u64, f64)>,
    /// What happens to an agent whose process died.
    #[arg(long, value_enum, default_value_t = FaultPolicy::Freeze)]
    pub on_fault: FaultPolicy,
    /// The controller: the thesis's MPC, or the gradient controller of its reference \[2\]
    /// (whose leader obeys the same input bounds).
    #[arg(long, value_enum, default_value_t = ControllerKind::Mpc)]
    pub controller: ControllerKind,
    /// Every follower writes each MPC problem it solves to `problems.jsonl` in the run
    /// folder (one file, merged from the agents' own at the end).
    #[arg(long)]
    pub dump_problems: bool,
    /// Update order of one step.
    #[arg(long, value_enum, default_value_t = UpdateMode::Simultaneous)]
    pub update: UpdateMode,
    /// Overwrite a run folder that holds another run.
    #[arg(long)]
    pub force: bool,
    /// No progress and no closing summary on the terminal.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Runs the command line; returns the exit code.
pub fn main() -> i32 {
    tether_common::ipc::init_logging();
    let cli = Cli::parse();
    match cli.command {
        Command::Validate { files } => validate(&files),
        Command::Run(args) => match run(&args) {
            Ok(_) => 0,
            Err(e) => {
                eprintln!("tether-world: {e}");
                2
            }
        },
        Command::Draw {
            scenario,
            out,
            overrides,
        } => match draw(&scenario, &out, &overrides) {
            Ok(()) => 0,
            Err(e) => {
                eprintln!("tether-world: {e}");
                2
            }
        },
        Command::Replay {
            dir,
            out,
            mode,
            force,
        } => match replay(&dir, out, mode, force) {
            Ok(true) => 0,
            Ok(false) => 1,
            Err(e) => {
                eprintln!("tether-world: {e}");
                2
            }
        },
        Command::Check { dir } => match crate::check::check(&dir) {
            Ok(report) => {
                for (name, mine, theirs) in &report.facts {
                    println!("{name:<22} recomputed {mine:<24} summary {theirs}");
                }
                if report.disagreements.is_empty() {
                    println!(
                        "ok: {} states of {} agree with summary.json",
                        report.states,
                        dir.display()
                    );
                    0
                } else {
                    for d in &report.disagreements {
                        println!("DISAGREES {d}");
                    }
                    1
                }
            }
            Err(e) => {
                eprintln!("tether-world: {e}");
                2
            }
        },
        Command::Sweep { file, out, quiet } => match crate::sweep::sweep(&file, &out, !quiet) {
            Ok(d) => {
                if !quiet {
                    println!(
                        "{} cases: {} run now, {} already in {}",
                        d.cases,
                        d.ran,
                        d.skipped,
                        out.join("results.csv").display()
                    );
                }
                0
            }
            Err(e) => {
                eprintln!("tether-world: {e}");
                2
            }
        },
        Command::PlotSweep { dir } => match crate::plot::plot_sweep(&dir) {
            Ok(files) => {
                for f in files {
                    println!("{}", f.display());
                }
                0
            }
            Err(e) => {
                eprintln!("tether-world: {e}");
                2
            }
        },
        Command::Pong { run } => match crate::floor::pong(&run) {
            Ok(()) => 0,
            Err(e) => {
                eprintln!("tether-world: {e}");
                2
            }
        },
        Command::Bench(args) if !args.solver => {
            match crate::bench::runtime(&args.agents, args.steps, &SolverSettings::default()) {
                Ok(b) if args.json => {
                    println!(
                        "{}",
                        serde_json::to_string_pretty(&b).expect("the bench serialises")
                    );
                    0
                }
                Ok(b) => {
                    print!("{}", crate::bench::runtime_markdown(&b));
                    0
                }
                Err(e) => {
                    eprintln!("tether-world: {e}");
                    2
                }
            }
        }
        Command::Bench(args) => {
            let updates = [UpdateMode::Simultaneous, UpdateMode::Sequential];
            match crate::bench::solver(&args.presets, &updates, &SolverSettings::default()) {
                Ok(rows) if args.json => {
                    println!(
                        "{}",
                        serde_json::to_string_pretty(&rows).expect("rows serialise")
                    );
                    0
                }
                Ok(rows) => {
                    print!("{}", crate::bench::solver_markdown(&rows));
                    0
                }
                Err(e) => {
                    eprintln!("tether-world: {e}");
                    2
                }
            }
        }
    }
}

fn validate(files: &[String]) -> i32 {
    let mut failed = 0;
    for f in files {
        match scenario::load(&Source::from_arg(f), &[]) {
            Ok(s) => println!(
                "ok {f}: {} agents, {} obstacles, {} steps at most",
                s.agents(),
                s.obstacles.len(),
                s.max_steps
            ),
            Err(e) => {
                println!("error {e}");
                failed += 1;
            }
        }
    }
    i32::from(failed > 0)
}

/// Loads a scenario, or a one-line error.
pub fn load(arg: &str, overrides: &[Override]) -> Result<Scenario, String> {
    scenario::load(&Source::from_arg(arg), overrides).map_err(|e| e.to_string())
}

/// Runs `args`, writes the run folder and returns the summary. Ctrl-C stops the run
/// between two steps; what was recorded is kept and the outcome is `interrupted`.
pub fn run(args: &RunArgs) -> Result<crate::summary::Summary, String> {
    let scenario = load(&args.scenario, &args.overrides)?;
    let plan = args.plan(&scenario)?;
    let output = Output {
        dir: args
            .out
            .clone()
            .unwrap_or_else(|| PathBuf::from("runs").join(&scenario.name)),
        force: args.force,
        quiet: args.quiet,
        profile: args.profile,
        trace: args.trace.clone(),
    };
    execute(&scenario, &plan, &args.launch(), &output)
}

/// Where a run writes and what it shows: nothing of it is recorded in `world.json`, since
/// none of it changes the run.
#[derive(Debug, Clone)]
pub struct Output {
    /// The run folder.
    pub dir: PathBuf,
    /// Overwrite a folder that holds another run.
    pub force: bool,
    /// No progress and no closing summary on the terminal.
    pub quiet: bool,
    /// Profile every hop (`latency.csv`, `summary.latency`).
    pub profile: bool,
    /// Also write a Chrome trace here.
    pub trace: Option<PathBuf>,
}

impl RunArgs {
    /// The run plan these flags ask for on `scenario` (whose size and step limit the fault
    /// flags are checked against and `--chaos` draws over), validated.
    pub fn plan(&self, scenario: &Scenario) -> Result<RunPlan, String> {
        let (kills, faults) = fault_schedule(self, scenario);
        let plan = RunPlan {
            update: self.update,
            mode: self.mode,
            deadline_ms: self.deadline_ms,
            kills,
            faults,
            on_fault: self.on_fault,
            dump_problems: self.dump_problems,
            controller: self.controller,
            solver: SolverSettings::default(),
        };
        plan.validate(scenario.agents())
            .map_err(|e| e.to_string())?;
        Ok(plan)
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
) -> Result<crate::summary::Summary, String> {
    let dir = &output.dir;
    plan.validate(scenario.agents())
        .map_err(|e| e.to_string())?;
    // Start the flock before touching the run folder, so a flock that cannot start leaves
    // nothing half-written.
    record::check(dir, output.force).map_err(|e| e.to_string())?;
    // Dumping problems needs the folder before the agents start (they write into it).
    let dump_dir = if plan.dump_problems {
        record::prepare(dir, output.force).map_err(|e| e.to_string())?;
        Some(std::fs::canonicalize(dir).map_err(|e| format!("{}: {e}", dir.display()))?)
    } else {
        None
    };
    let briefing = scenario.briefing(plan, dump_dir);
    let mut flock: Box<dyn Flock> = match plan.mode {
        Mode::Inprocess => {
            Box::new(InProcess::new(&briefing).map_err(|e| format!("{}: {e}", dir.display()))?)
        }
        Mode::Processes => {
            Box::new(Processes::start(&briefing, launch).map_err(|e| e.to_string())?)
        }
    };
    record::prepare(dir, output.force).map_err(|e| e.to_string())?;
    let mut folder =
        RunFolder::create(dir, scenario, plan.update, plan.mode).map_err(|e| e.to_string())?;
    if output.profile {
        folder = folder.with_profile().map_err(|e| e.to_string())?;
    }
    folder
        .write_world(&crate::world_file::WorldFile::new(scenario, plan.clone()))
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
        let mut sink = Progress::new(&mut folder, scenario.max_steps, !output.quiet);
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
            print!("{}", crate::latency::table(l));
        }
    }
    Ok(summary)
}

/// Replays the run in `dir` from its `world.json` alone (its scenario and its run plan, the
/// mode replaced by `mode` when given); returns whether the trajectory came out
/// byte-identical.
fn replay(
    dir: &Path,
    out: Option<PathBuf>,
    mode: Option<Mode>,
    force: bool,
) -> Result<bool, String> {
    let world = crate::world_file::WorldFile::read(dir)?;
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
    };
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

/// The kills and the agents' own faults that the flags ask for (ids are checked by
/// [`RunPlan::validate`]); `--chaos` draws its kills and stalls over `scenario`'s agents
/// and steps.
fn fault_schedule(args: &RunArgs, scenario: &Scenario) -> (Vec<Kill>, Vec<FaultPlan>) {
    let mut kills: Vec<Kill> = args.kill.iter().map(|&k| k.into()).collect();
    let at = |(agent, step): (u32, u64), kind| FaultPlan { agent, step, kind };
    let mut plans: Vec<FaultPlan> = args
        .stall
        .iter()
        .map(|&(id, step, ms)| at((id, step), PlannedFault::Stall { ms }))
        .chain(args.corrupt.iter().map(|&k| at(k, PlannedFault::Corrupt)))
        .collect();
    if let Some((seed, rate)) = args.chaos {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let stall = args.deadline_ms * 3 / 2;
        for step in 1..scenario.max_steps {
            for agent in 1..=scenario.agents() as u32 {
                if rng.random::<f64>() < rate {
                    if rng.random::<bool>() {
                        kills.push(Kill { agent, step });
                    } else {
                        plans.push(at((agent, step), PlannedFault::Stall { ms: stall }));
                    }
                }
            }
        }
    }
    (kills, plans)
}

fn parse_at(arg: &str) -> Result<(u32, u64), String> {
    let (id, step) = arg
        .split_once('@')
        .ok_or_else(|| format!("{arg:?}: expected ID@STEP, e.g. 3@40"))?;
    let id = id
        .parse()
        .map_err(|_| format!("{arg:?}: agent id {id:?} is not a number"))?;
    let step = step
        .parse()
        .map_err(|_| format!("{arg:?}: step {step:?} is not a number"))?;
    Ok((id, step))
}

fn parse_stall(arg: &str) -> Result<(u32, u64, u64), String> {
    let (at, ms) = arg
        .split_once(':')
        .ok_or_else(|| format!("{arg:?}: expected ID@STEP:MS, e.g. 3@40:800"))?;
    let (id, step) = parse_at(at)?;
    let ms = ms
        .parse()
        .map_err(|_| format!("{arg:?}: milliseconds {ms:?} is not a number"))?;
    Ok((id, step, ms))
}

fn parse_chaos(arg: &str) -> Result<(u64, f64), String> {
    let (seed, rate) = arg
        .split_once(':')
        .ok_or_else(|| format!("{arg:?}: expected SEED:RATE, e.g. 7:0.01"))?;
    let seed = seed
        .parse()
        .map_err(|_| format!("{arg:?}: seed {seed:?} is not a number"))?;
    let rate: f64 = rate
        .parse()
        .map_err(|_| format!("{arg:?}: rate {rate:?} is not a number"))?;
    if !(0.0..=1.0).contains(&rate) {
        return Err(format!(
            "{arg:?}: rate {rate} is not a probability in [0, 1]"
        ));
    }
    Ok((seed, rate))
}

/// A sink that shows the run's progress on a terminal, then passes everything on.
struct Progress<'a> {
    inner: &'a mut RunFolder,
    bar: Option<indicatif::ProgressBar>,
}

impl<'a> Progress<'a> {
    fn new(inner: &'a mut RunFolder, max_steps: u64, show: bool) -> Self {
        use std::io::IsTerminal;
        let bar = (show && std::io::stderr().is_terminal()).then(|| {
            let bar = indicatif::ProgressBar::new(max_steps);
            bar.set_style(
                indicatif::ProgressStyle::with_template(
                    "{elapsed_precise} step {pos}/{len} {wide_bar} {msg}",
                )
                .expect("a valid template"),
            );
            bar
        });
        Self { inner, bar }
    }
}

impl Sink for Progress<'_> {
    fn step(&mut self, r: &StepRecord) {
        self.inner.step(r);
        if let Some(bar) = &self.bar {
            bar.set_position(r.step);
            bar.set_message(format!("Fiedler {:.3}", r.truth.fiedler));
        }
    }
    fn event(&mut self, e: &Event) {
        self.inner.event(e);
        if let (Some(bar), Event::End { outcome, .. }) = (&self.bar, e) {
            bar.finish_with_message(outcome.as_str());
        }
    }
}

fn draw(arg: &str, out: &std::path::Path, overrides: &[Override]) -> Result<(), String> {
    let s = load(arg, overrides)?;
    let truth = GroundTruth::measure(&s.params, &s.obstacles, &s.initial);
    let positions: Vec<(u32, tether_common::Vec2)> = s
        .initial
        .iter()
        .enumerate()
        .map(|(i, p)| (i as u32 + 1, *p))
        .collect();
    let links: Vec<(u32, u32)> = truth
        .sensing
        .iter()
        .map(|&(i, j)| (i as u32 + 1, j as u32 + 1))
        .collect();
    crate::plot::initial_state(out, &crate::plot::scene(&s), &positions, &links)
        .map_err(|e| e.to_string())?;
    println!("{}", out.display());
    Ok(())
}
