//! The `tether-world` command line.

/// `println!` through [`stdout::write`]: a closed standard output ends the printing, not the
/// command.
macro_rules! outln {
    ($($t:tt)*) => {
        $crate::cli::stdout::write(format_args!("{}\n", format_args!($($t)*)))
    };
}

/// `print!` through [`stdout::write`].
macro_rules! out {
    ($($t:tt)*) => {
        $crate::cli::stdout::write(format_args!($($t)*))
    };
}

mod bench;
mod figures;
mod flags;
mod reference;
mod run;
mod run_args;
mod stdout;

pub use bench::BenchArgs;
pub use figures::FiguresArgs;
pub use run::run;
pub use run_args::RunArgs;

use crate::outcome::Outcome;
use crate::scenario::{self, Override, Scenario, Source};
use crate::truth::GroundTruth;
use clap::{Parser, Subcommand};
use std::path::{Path, PathBuf};
use tether_common::args;
use tether_common::{Mode, SolverSettings};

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
    /// Regenerate the figures of the results page (docs/figures/): each by the `run`,
    /// `draw` or `sweep` and `plot-sweep` command that makes it (`--list` prints them), into
    /// `DIR/<source>/`, gathered as `DIR/figures/<name>.svg`. Run from the workspace's top
    /// folder (the sweeps are world/sweeps/*.toml).
    Figures(FiguresArgs),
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
            out!("{}", reference::markdown());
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
            outln!("{}", page.display());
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
                outln!("{}", f.display());
            }
            Ok(0)
        }
        Command::Figures(args) => figures::figures(&args),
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
        outln!(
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
    out!("{text}");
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
        outln!("{}", b.display());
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
        outln!("{name:<22} recomputed {mine:<24} summary {theirs}");
    }
    if report.disagreements.is_empty() {
        outln!(
            "ok: {} states of {} agree with summary.json",
            report.states,
            dir.display()
        );
        return Ok(0);
    }
    for d in &report.disagreements {
        outln!("DISAGREES {d}");
    }
    Ok(1)
}

/// `tether-world export`: the run folder `dir` as MCAP in `file`; prints what it wrote.
pub(crate) fn export(dir: &Path, file: &Path) -> Result<(), String> {
    let e = crate::export::mcap(dir, file).map_err(|e| e.to_string())?;
    outln!(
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
            outln!("ok {f}: a sweep of {n} cases, every scenario builds");
            for c in plan.cases.iter().take(SHOWN_CASES) {
                outln!("  case {}: {}", c.number, c.id);
            }
            if n > SHOWN_CASES {
                outln!("  ... and {} more", n - SHOWN_CASES);
            }
            true
        }
        Err(e) => {
            outln!("error {e}");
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
            Ok(s) => outln!(
                "ok {f}: {} agents, {} obstacles, {} steps at most",
                s.agents(),
                s.obstacles.len(),
                s.max_steps
            ),
            Err(e) => {
                outln!("error {e}");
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
    outln!("{}", out.display());
    Ok(())
}
