//! `tether-world bench`: its options, and the bench asked for printed as a table or JSON.

use super::flags::{
    parse_bench_steps, parse_flock_size, parse_repeat, parse_scaling_override, parse_scaling_size,
    parse_threads,
};
use super::{parse_solver_settings, pretty};
use tether_common::plan::Late;
use tether_common::{SolverSettings, UpdateMode};

/// Options of `tether-world bench`.
#[derive(Debug, clap::Args)]
pub struct BenchArgs {
    /// Time the follower's MPC on presets instead of the runtime, beside a bare Clarabel
    /// solve of a fixed small SOCP (the floor).
    #[arg(long)]
    pub solver: bool,
    /// Time the whole step against N instead (`open-wide`, simultaneous, `--steps` steps):
    /// each N in-process, and as processes too up to 256, with t(N)/N and the work behind it
    /// (the share of agents in motion, their own work per agent-step, the steps over it).
    #[arg(long, value_delimiter = ',', value_name = "N,...", value_parser = parse_scaling_size)]
    pub scaling: Vec<usize>,
    /// Overrides of `--scaling`'s `open-wide`, as `run --set` takes them (repeatable), e.g.
    /// `--set formation.kind=staggered`: a flock every agent of which moves from the start.
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = parse_scaling_override)]
    pub set: Vec<String>,
    /// The in-process engine's threads in `--scaling` (default: every core).
    #[arg(long, value_parser = parse_threads)]
    pub threads: Option<usize>,
    /// Run the flock as processes on the clock instead, at each pace (ms) given, in turns
    /// (`--repeat`), on each `--scenario` (default `fig3-13`): the share of late ticks per
    /// agent and the oldest view an applied input came from.
    #[arg(long, value_delimiter = ',', value_name = "MS,...", value_parser = tether_common::args::millis)]
    pub pace_ms: Vec<u64>,
    /// With `--pace-ms`: what a late agent applies (as `run --late`).
    #[arg(long, value_enum, default_value_t = Late::Hold)]
    pub late: Late,
    /// Flock sizes of the runtime bench (2 to the processes mode's cap each).
    #[arg(long, value_delimiter = ',', default_values_t = [5usize, 10, 20, 50], value_parser = parse_flock_size)]
    pub agents: Vec<usize>,
    /// Steps per run of the runtime and scaling benches. Default: 100 on `open-wide`; a
    /// `--scenario` runs to its own end unless this is given.
    #[arg(long, value_parser = parse_bench_steps)]
    pub steps: Option<u64>,
    /// A scenario (preset or file) whose runtime rows, both update modes in-process and as
    /// processes, follow `open-wide`'s (repeatable), e.g. `--scenario fig3-13`.
    #[arg(long, value_name = "NAME")]
    pub scenario: Vec<String>,
    /// Presets (or scenario files) of the solver bench.
    #[arg(default_values_t = ["fig3-12".to_string(), "fig3-13".to_string(), "fig3-14".to_string(), "ch2-open".to_string()])]
    pub presets: Vec<String>,
    /// The follower's solver settings, as JSON (`SolverSettings`'s fields; missing ones take
    /// their default), e.g. `'{"clarabel_tolerance":1e-6}'`. Default: the defaults.
    #[arg(long, value_name = "JSON", value_parser = parse_solver_settings)]
    pub settings: Option<SolverSettings>,
    /// The runtime bench's processes runs with `run --pin`: the world and each agent on
    /// one CPU (default: off).
    #[arg(long)]
    pub pin: bool,
    /// Flock sizes whose runtime rows also run over Zenoh on loopback TCP; `0` for none.
    #[arg(long, value_delimiter = ',', value_name = "N,...", default_values_t = crate::study::bench::ZENOH_AGENTS)]
    pub zenoh_agents: Vec<usize>,
    /// Turns per runtime row, 1 to 100: each turn runs the row in-process, then as
    /// processes, one right after the other; the row gives the medians of its turns and
    /// each ratio the median of the turns' (on a machine whose speed drifts, pairs measured
    /// together compare fairly). With `--solver`: turns of the whole solver bench (the
    /// floor, then every row), each figure the median of the turns' and p99 / floor with
    /// its range.
    #[arg(long, default_value_t = 1, value_parser = parse_repeat)]
    pub repeat: usize,
    /// Print JSON instead of a markdown table.
    #[arg(long)]
    pub json: bool,
    /// No progress on stderr (a bar on a terminal, plain lines otherwise).
    #[arg(long, short)]
    pub quiet: bool,
}

/// `tether-world bench`: the runtime bench, or with `--solver` the solver bench, as a
/// markdown table or JSON.
pub(super) fn bench(args: &BenchArgs) -> Result<(), String> {
    use crate::study::{bench, scaling};
    let settings = args.settings.clone().unwrap_or_default();
    let text = if args.solver {
        let updates = [UpdateMode::Simultaneous, UpdateMode::Sequential];
        let b = bench::solver(&args.presets, &updates, &settings, args.repeat, args.quiet)
            .map_err(|e| e.to_string())?;
        if args.json {
            pretty(&b)?
        } else {
            bench::solver_markdown(&b)
        }
    } else if !args.pace_ms.is_empty() {
        let rows = bench::paced(&args.scenario, &args.pace_ms, args.late, args.repeat)
            .map_err(|e| e.to_string())?;
        if args.json {
            pretty(&rows)?
        } else {
            bench::paced_markdown(&rows)
        }
    } else if !args.scaling.is_empty() {
        let threads = args.threads.unwrap_or_else(|| {
            std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
        });
        let steps = args.steps.unwrap_or(bench::RUNTIME_STEPS);
        let rows = scaling::scaling(
            &args.scaling,
            steps,
            threads,
            &settings,
            &args.set,
            args.quiet,
        )
        .map_err(|e| e.to_string())?;
        if args.json {
            pretty(&rows)?
        } else {
            scaling::scaling_markdown(&rows)
        }
    } else {
        let b = bench::runtime(&bench::RuntimeOptions {
            sizes: &args.agents,
            steps: args.steps,
            scenarios: &args.scenario,
            settings: &settings,
            pin: args.pin,
            zenoh_sizes: &args.zenoh_agents,
            repeat: args.repeat,
            quiet: args.quiet,
        })
        .map_err(|e| e.to_string())?;
        if args.json {
            pretty(&b)?
        } else {
            bench::runtime_markdown(&b)
        }
    };
    out!("{text}");
    Ok(())
}
