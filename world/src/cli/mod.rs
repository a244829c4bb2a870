//! The `tether-world` command line.

mod bench;
mod flags;
mod reference;
mod run;

pub use bench::BenchArgs;
pub use run::run;

use crate::outcome::Outcome;
use crate::scenario::{self, Override, Scenario, Source};
use crate::truth::GroundTruth;
use clap::{Parser, Subcommand};
use flags::{outcome_parser, parse_agent, parse_at, parse_chaos, parse_stall, parse_threads};
use std::path::{Path, PathBuf};
use tether_common::args;
use tether_common::plan::FaultPolicy;
use tether_common::{ControllerKind, Mode, SolverSettings, UpdateMode};

/// tether: a leader-follower flock keeping its sensing network connected through a corridor
/// of obstacles, each follower solving its own MPC (thesis chapters 2-3).
#[derive(Debug, Parser)]
#[command(name = "tether-world", version, about)]
pub struct Cli {
    /// The subcommand to run.
    #[command(subcommand)]
    pub command: Command,
}

/// What `tether-world` can do: one variant per subcommand, with its arguments.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Check scenario files and print each problem. A sweep file (one with `[[axis]]` or
    /// `base` at its top level) is a dry run: every case's scenario is built as `sweep`
    /// builds it, and the number of cases and the first few are printed.
    Validate {
        /// Scenario files (TOML), preset names or sweep files.
        #[arg(required = true)]
        files: Vec<String>,
    },
    /// Run a scenario and write its run folder.
    Run(Box<RunArgs>),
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
    /// Measure the runtime (in-process against processes, several flock sizes and any
    /// `--scenario`, beside the bare iceoryx2 and Zenoh floors), or with `--solver` the follower's solve
    /// time on presets beside a bare Clarabel floor; prints a markdown table.
    Bench(BenchArgs),
    /// Solve every problem of a `--dump-problems` file again with this build's solver and
    /// compare each cost J with the one recorded in its line (or with a re-solve under
    /// `--baseline` settings): the fraction not worse by more than 1e-8, the worst loss, the
    /// gains. Horizon 1 only.
    Resolve {
        /// The dump, a run folder's `problems.jsonl`.
        file: PathBuf,
        /// The solver settings of the re-solve, as JSON (`SolverSettings`'s fields; missing
        /// ones take their default), e.g. `'{"clarabel_tolerance":1e-6}'`. Default: the
        /// defaults.
        #[arg(long, value_name = "JSON", value_parser = parse_solver_settings)]
        settings: Option<SolverSettings>,
        /// Compare with a re-solve under these settings (JSON, as `--settings`) instead of
        /// the recorded J.
        #[arg(long, value_name = "JSON", value_parser = parse_solver_settings)]
        baseline: Option<SolverSettings>,
        /// Print JSON instead of markdown.
        #[arg(long)]
        json: bool,
    },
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
        /// The run folder to check.
        dir: PathBuf,
    },
    /// Write a run folder as an MCAP file for Foxglove: a `foxglove.SceneUpdate` per step on
    /// `/scene` (obstacles, agents, links, the leader's path, frame `world`), each agent's
    /// state on `/agents/<id>/state` and the events on `/events`, step k at k * 0.1 s.
    Export {
        /// The run folder to export.
        dir: PathBuf,
        /// The MCAP file to write (created or replaced).
        #[arg(long, value_name = "FILE")]
        mcap: PathBuf,
    },
    /// Write (or refresh) a run folder's `viewer.html` from its files alone and print its
    /// path: open it in a browser to watch the run (no server, no network).
    View {
        /// The run folder.
        dir: PathBuf,
    },
    /// Run the Cartesian product of a sweep file's overrides in-process on all cores into
    /// `DIR/results.csv` (resumable: cases already there are skipped).
    Sweep {
        /// The sweep file (TOML), e.g. world/sweeps/thesis.toml.
        file: PathBuf,
        /// The folder of `results.csv`, created or resumed.
        #[arg(long, short)]
        out: PathBuf,
        /// No progress on stderr (a bar on a terminal, plain lines otherwise) and no
        /// closing line.
        #[arg(long, short)]
        quiet: bool,
        /// Keep every case's run folder as `DIR/runs/<case number>/` (world.json,
        /// trajectory.csv, events.jsonl, summary.json, as `run` writes them), named in the
        /// `run` column of results.csv.
        #[arg(long)]
        keep_runs: bool,
    },
    /// Draw a sweep's figures from its `results.csv`: the share of cases that reached the
    /// target and the mean steps of those that did, against one axis, one curve per
    /// combination of the `--group` axes, every other axis pooled. A sweep with the axes
    /// angle, width, speed and controller gets the thesis's figures by default (Figs
    /// 3.15-3.16 against the path width 2η) and its Table 3.1.
    PlotSweep {
        /// The results folder of `sweep`.
        dir: PathBuf,
        /// The x axis. Default: the first axis outside `--group` with more than one value
        /// (or, for a thesis-shaped sweep with neither flag, the thesis's figures).
        #[arg(long, value_name = "AXIS")]
        x: Option<String>,
        /// Comma-separated axes: one curve per combination of their values. Default: none
        /// (one curve).
        #[arg(long, value_name = "AXES", value_delimiter = ',')]
        group: Option<Vec<String>>,
    },
    /// Make or grow the keystore of runs over Zenoh with mutual TLS: a certificate authority,
    /// the world's certificate and one per agent id, each in a bundle folder an end takes
    /// with --keys.
    #[command(subcommand)]
    Keys(KeysCommand),
    /// Print the command-line reference of tether-world, tether-agent and tether-leader as
    /// markdown (what docs/reference/cli.md holds).
    #[command(hide = true)]
    CliReference,
    /// The far end of the bench's ping-pong (started by `bench`).
    #[command(hide = true)]
    Pong {
        /// The ping-pong's run name.
        #[arg(long, value_parser = args::run_name)]
        run: String,
        /// Connect to the bench over Zenoh at this endpoint instead of iceoryx2 (the Zenoh
        /// floor).
        #[arg(long, value_name = "ENDPOINT")]
        zenoh: Option<String>,
    },
}

/// What `tether-world keys` can do.
#[derive(Debug, Subcommand)]
pub enum KeysCommand {
    /// Make a new keystore in DIR (which must not exist): KEYS/ca.pem and ca-key.pem,
    /// KEYS/world/ (for run --keys KEYS) and KEYS/agent-1/ .. agent-N/ (each for
    /// tether-agent --keys, or tether-leader --keys for the leader N).
    Init {
        /// The keystore's folder (made 0700).
        dir: PathBuf,
        /// Make the bundles of agents 1..=N.
        #[arg(long, value_name = "N", value_parser = flags::parse_keys_agents)]
        agents: u32,
        /// An address or host name the agents reach the world at, named in its certificate
        /// (repeatable). Default: 127.0.0.1 and localhost.
        #[arg(long = "host", value_name = "HOST")]
        hosts: Vec<String>,
    },
    /// Add the bundles of more agent ids to the keystore in DIR, signed by its authority.
    Add {
        /// The keystore's folder.
        dir: PathBuf,
        /// The new ids.
        #[arg(required = true, value_parser = flags::parse_keys_agents)]
        ids: Vec<u32>,
    },
}

/// `--settings` and `--baseline`: solver settings as JSON.
fn parse_solver_settings(s: &str) -> Result<SolverSettings, String> {
    let settings: SolverSettings =
        serde_json::from_str(s).map_err(|e| format!("solver settings {s:?}: {e}"))?;
    settings.validate().map_err(|e| e.to_string())?;
    Ok(settings)
}

/// Arguments of `tether-world run`.
#[derive(Debug, Clone, clap::Args)]
pub struct RunArgs {
    /// Scenario file or preset name (default, fig3-12, fig3-13, fig3-14, ch2-open, open-wide).
    #[arg(default_value = "default")]
    pub scenario: String,
    /// Run folder. Default: a new `runs/<scenario name>/<counter>` (001, 002, ...), with
    /// `runs/<scenario name>/latest` pointing at the newest.
    #[arg(long, short)]
    pub out: Option<PathBuf>,
    /// Override a scenario field, e.g. `--set corridor.half_width=0.2` (validated like the file).
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = scenario::parse_override)]
    pub overrides: Vec<Override>,
    /// Where the agents run.
    #[arg(long, value_enum, default_value_t = Mode::Processes)]
    pub mode: Mode,
    /// The run's name: its iceoryx2 prefix, which agents started by hand give as `--run`.
    /// Default: a fresh name no one can guess, `w<pid>-<16 random hex digits>`.
    #[arg(long, value_parser = args::run_name)]
    pub run: Option<String>,
    /// Create the services and wait for agents started by hand (`tether-agent --run RUN
    /// --id I`, `tether-leader --run RUN`) instead of starting them.
    #[arg(long)]
    pub attach: bool,
    /// Listen for agents on other hosts over Zenoh at this endpoint (`tcp/IP:PORT`,
    /// `tls/IP:PORT`); needs `--remote`. Default: none, every agent over iceoryx2.
    #[arg(long, value_parser = args::endpoint, requires = "remote")]
    pub listen: Option<String>,
    /// Which agents come over Zenoh: `all`, or ids like `2,4` (the others over iceoryx2).
    /// Without `--attach` the world starts them itself as processes that connect to
    /// `--listen`; with it, it waits for them. Needs `--listen`.
    #[arg(long, value_parser = args::remote_ids, requires = "listen")]
    pub remote: Option<args::RemoteIds>,
    /// A Zenoh configuration file as the base of the world's (TLS, authentication, access
    /// control); agents the world starts get it too. Needs `--listen`. Default: Zenoh's
    /// defaults.
    #[arg(long, value_name = "FILE", requires = "listen")]
    pub zenoh_config: Option<PathBuf>,
    /// The run's keystore (`tether-world keys init KEYS`): the world listens with mutual
    /// TLS on its certificate (`KEYS/world/`), lets each remote agent touch its own keys
    /// only (access control generated from the run), and gives agents it starts their own
    /// bundle (`KEYS/agent-<id>/`). Needs `--listen tls/...`.
    #[arg(long, value_name = "KEYS", requires = "listen")]
    pub keys: Option<PathBuf>,
    /// Listen beyond the loopback range without mutual TLS: any host that reaches the
    /// endpoint can then read this run's messages and forge them. Refused without this
    /// flag; the choice is printed and recorded in `world.json`.
    #[arg(long, requires = "listen")]
    pub insecure: bool,
    /// How long the world waits for an agent's input in one step (ms, 1 to an hour).
    #[arg(long, default_value_t = 5000, value_parser = args::millis)]
    pub deadline_ms: u64,
    /// How long the world waits for every agent to connect (s, above 0, at most a day).
    #[arg(long, default_value_t = 20.0, value_parser = args::seconds)]
    pub connect_timeout: f64,
    /// Processes mode: pin the world to the first CPU it may use and agent i to the
    /// (i mod C)-th of the C it may use (default: off, the scheduler places them). The
    /// trajectory is the same either way.
    #[arg(long)]
    pub pin: bool,
    /// Profile every hop: `latency.csv` per step and agent, percentiles per stage in
    /// `summary.json` under `latency` and as a table at the end.
    #[arg(long)]
    pub profile: bool,
    /// In-process: the threads the followers of a simultaneous step decide on (1 to 1024;
    /// default: every core). The trajectory is the same whatever the number; a sequential
    /// step is serial by definition.
    #[arg(long, value_parser = parse_threads)]
    pub threads: Option<usize>,
    /// Write the run as a Chrome trace (Perfetto, chrome://tracing) to this file.
    #[arg(long, value_name = "FILE")]
    pub trace: Option<PathBuf>,
    /// At the run's end, export the run folder as MCAP for Foxglove to this file (as
    /// `tether-world export RUN_DIR --mcap FILE` does).
    #[arg(long, value_name = "FILE")]
    pub mcap: Option<PathBuf>,
    /// Start COMMAND for agent ID instead of tether-agent (tether-leader for the leader), split
    /// into words as a shell would but with no shell; the run, the id and how to join come in
    /// its environment (TETHER_RUN, TETHER_ID, ...: docs/protocol.md). Repeatable.
    #[arg(long = "agent", value_name = "ID=COMMAND", value_parser = parse_agent)]
    pub agents: Vec<(u32, Vec<String>)>,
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
    /// With `--on-fault restart`: wait up to MS ms (1 to an hour) for a restarted agent to
    /// answer the step it died in, so that step is computed with every agent's input.
    /// Without it the step goes on without the agent, as a real robot's would.
    #[arg(long, value_name = "MS", value_parser = args::millis)]
    pub restart_hold_ms: Option<u64>,
    /// The controller: the thesis's MPC, or the gradient controller of the thesis's
    /// reference 2 (whose leader obeys the same input bounds).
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
    /// No progress on stderr (a bar on a terminal, plain lines otherwise) and no closing
    /// summary.
    #[arg(long, short)]
    pub quiet: bool,
    /// The outcome the run should end with: any other exits with code 3 (after the run
    /// folder is written as usual).
    #[arg(long, value_name = "OUTCOME", value_parser = outcome_parser())]
    pub expect: Option<Outcome>,
}

/// Runs the command line; returns the exit code: 0 done, 1 a replay or check that found a
/// difference, 2 an error (printed on stderr), 3 a run whose outcome is not the one
/// `--expect` named, 4 a run whose world engine died of a signal (recorded as `crashed`,
/// see [`crate::supervisor`]).
pub fn main() -> i32 {
    tether_common::ipc::init_logging();
    let cli = Cli::parse();
    if let Command::Run(args) = &cli.command {
        // the supervising parent returns here; the engine goes on below
        if let Some(code) = crate::supervisor::supervise(&args.run_name()) {
            return code;
        }
        // the engine: SIGINT, SIGTERM and SIGHUP stop the run from here on
        if let Err(e) = crate::signals::take() {
            eprintln!("tether-world: cannot take the stopping signals: {e}");
            return 2;
        }
    }
    match dispatch(cli.command) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("tether-world: {e}");
            2
        }
    }
}

/// Runs one subcommand: its exit code, or the error that stopped it.
fn dispatch(command: Command) -> Result<i32, String> {
    match command {
        Command::Validate { files } => Ok(validate(&files)),
        Command::Keys(keys) => self::keys(keys),
        Command::CliReference => {
            print!("{}", reference::markdown());
            Ok(0)
        }
        Command::Run(args) => run_expecting(&args),
        Command::Draw {
            scenario,
            out,
            overrides,
        } => draw(&scenario, &out, &overrides).map(|()| 0),
        Command::Replay {
            dir,
            out,
            mode,
            force,
        } => run::replay(&dir, out, mode, force).map(|same| i32::from(!same)),
        Command::Check { dir } => check(&dir),
        Command::Export { dir, mcap } => export(&dir, &mcap).map(|()| 0),
        Command::View { dir } => {
            let page = crate::viewer::write(&dir).map_err(|e| e.to_string())?;
            println!("{}", page.display());
            Ok(0)
        }
        Command::Sweep {
            file,
            out,
            quiet,
            keep_runs,
        } => sweep(&file, &out, quiet, keep_runs),
        Command::PlotSweep { dir, x, group } => {
            let choice = crate::plot::SweepAxes { x, group };
            for f in crate::plot::plot_sweep(&dir, &choice).map_err(|e| e.to_string())? {
                println!("{}", f.display());
            }
            Ok(0)
        }
        Command::Pong { run, zenoh } => pong(&run, zenoh.as_deref()).map(|()| 0),
        Command::Bench(args) => bench::bench(&args).map(|()| 0),
        Command::Resolve {
            file,
            settings,
            baseline,
            json,
        } => resolve(&file, settings, baseline, json),
    }
}

/// `tether-world run`: 0; 3 when the run ended other than `--expect` said; 128 + the
/// signal's number when SIGINT, SIGTERM or SIGHUP stopped it (the run folder written as
/// `interrupted`), or stopped it before its first step (nothing written).
fn run_expecting(args: &RunArgs) -> Result<i32, String> {
    let (summary, dir) = match run::run(args) {
        Ok(done) => done,
        Err(run::Failed::Interrupted(signal)) => {
            eprintln!(
                "tether-world: interrupted before the first step ({})",
                crate::signals::name(signal)
            );
            return Ok(crate::signals::exit_code(signal));
        }
        Err(run::Failed::Error(e)) => return Err(e),
    };
    if let (Outcome::Interrupted, Some(signal)) = (summary.outcome, crate::signals::received()) {
        return Ok(crate::signals::exit_code(signal));
    }
    match args.expect {
        Some(want) if want != summary.outcome => {
            eprintln!(
                "tether-world: expected outcome {}, the run ended {} at step {} ({})",
                want.as_str(),
                summary.outcome.as_str(),
                summary.steps,
                dir.display()
            );
            Ok(3)
        }
        _ => Ok(0),
    }
}

/// `tether-world sweep`: runs the cases not yet in `out`, then says how many ran.
fn sweep(file: &Path, out: &Path, quiet: bool, keep_runs: bool) -> Result<i32, String> {
    let d = crate::study::sweep::sweep(file, out, !quiet, keep_runs).map_err(|e| e.to_string())?;
    if !quiet {
        println!(
            "{} cases: {} run now, {} already in {}",
            d.cases,
            d.ran,
            d.skipped,
            out.join("results.csv").display()
        );
    }
    Ok(0)
}

/// `tether-world resolve`: a dump's problems solved again, compared as markdown or JSON.
fn resolve(
    file: &Path,
    settings: Option<SolverSettings>,
    baseline: Option<SolverSettings>,
    json: bool,
) -> Result<i32, String> {
    use crate::study::resolve;
    let c = resolve::compare(file, &settings.unwrap_or_default(), baseline.as_ref())
        .map_err(|e| e.to_string())?;
    let text = if json {
        pretty(&c)?
    } else {
        resolve::markdown(file, &c)
    };
    print!("{text}");
    Ok(0)
}

/// `tether-world keys`: makes the bundles and prints each one's folder.
fn keys(command: KeysCommand) -> Result<i32, String> {
    let made = match command {
        KeysCommand::Init { dir, agents, hosts } => {
            let hosts = if hosts.is_empty() {
                vec!["127.0.0.1".to_string(), "localhost".to_string()]
            } else {
                hosts
            };
            crate::keys::init(&dir, agents, &hosts)
        }
        KeysCommand::Add { dir, ids } => crate::keys::add(&dir, &ids),
    }
    .map_err(|e| e.to_string())?;
    for b in made.bundles {
        println!("{}", b.display());
    }
    Ok(0)
}

/// The far end of the bench's ping-pong, over iceoryx2 or (with an endpoint) Zenoh.
fn pong(run: &str, zenoh: Option<&str>) -> Result<(), String> {
    match zenoh {
        None => crate::study::floor::pong(run).map_err(|e| e.to_string()),
        Some(endpoint) => crate::study::zenoh_floor::pong(run, endpoint).map_err(|e| e.to_string()),
    }
}

/// `tether-world check`: 0 when every recomputed fact agrees with `summary.json`, else 1.
fn check(dir: &Path) -> Result<i32, String> {
    let report = crate::record::check::check(dir).map_err(|e| e.to_string())?;
    for (name, mine, theirs) in &report.facts {
        println!("{name:<22} recomputed {mine:<24} summary {theirs}");
    }
    if report.disagreements.is_empty() {
        println!(
            "ok: {} states of {} agree with summary.json",
            report.states,
            dir.display()
        );
        return Ok(0);
    }
    for d in &report.disagreements {
        println!("DISAGREES {d}");
    }
    Ok(1)
}

/// `tether-world export`: the run folder `dir` as MCAP in `file`; prints what it wrote.
pub(crate) fn export(dir: &Path, file: &Path) -> Result<(), String> {
    let e = crate::export::mcap(dir, file).map_err(|e| e.to_string())?;
    println!(
        "{}: {} steps, {} messages on {} channels, {} bytes",
        file.display(),
        e.steps,
        e.messages,
        e.channels,
        e.bytes
    );
    Ok(())
}

/// `v` as indented JSON, one line at the end.
fn pretty(v: &impl serde::Serialize) -> Result<String, String> {
    serde_json::to_string_pretty(v)
        .map(|s| s + "\n")
        .map_err(|e| e.to_string())
}

/// How many case ids `validate` prints for a sweep file.
const SHOWN_CASES: usize = 5;

/// `validate` on a sweep file: every case's scenario built as `sweep` builds it.
fn validate_sweep(f: &str) -> bool {
    match crate::study::sweep::plan(Path::new(f)) {
        Ok(plan) => {
            let n = plan.cases.len();
            println!("ok {f}: a sweep of {n} cases, every scenario builds");
            for c in plan.cases.iter().take(SHOWN_CASES) {
                println!("  case {}: {}", c.number, c.id);
            }
            if n > SHOWN_CASES {
                println!("  ... and {} more", n - SHOWN_CASES);
            }
            true
        }
        Err(e) => {
            println!("error {e}");
            false
        }
    }
}

fn validate(files: &[String]) -> i32 {
    let mut failed = 0;
    for f in files {
        // (a file that cannot be read, or a preset's name, is no sweep: `load` says why)
        let text = crate::input::read_text(Path::new(f)).unwrap_or_default();
        if crate::study::sweep::is_sweep(&text) {
            failed += usize::from(!validate_sweep(f));
            continue;
        }
        let loaded = scenario::load(&Source::from_arg(f), &[]).map_err(|e| e.to_string());
        // processes mode, the default, carries the scenario to the agents in one message
        let fits = |s: Scenario| {
            let briefing = s.briefing(&tether_common::RunPlan::default(), None);
            tether_common::ipc::RunConfig::check_fits(&briefing).map(|()| s)
        };
        match loaded.and_then(|s| fits(s).map_err(|e| format!("{f}: {e}"))) {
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
    let heading =
        (s.dynamics.model != tether_common::dynamics::Model::Single).then_some(s.initial_heading);
    crate::plot::initial_state(out, &crate::plot::scene(&s), &positions, &links, heading)
        .map_err(|e| e.to_string())?;
    println!("{}", out.display());
    Ok(())
}
