//! The flags of `tether-world run` (and what `replay` and the Python package reuse).

use super::flags::{
    outcome_parser, parse_agent, parse_at, parse_chaos, parse_slow, parse_stall, parse_threads,
};
use crate::outcome::Outcome;
use crate::scenario::{self, Override};
use std::path::PathBuf;
use tether_common::args;
use tether_common::plan::{FaultPolicy, Late};
use tether_common::{ControllerKind, Mode, UpdateMode};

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
    /// Real time: advance the world every MS ms of wall-clock time whether or not every
    /// agent has answered (1 to an hour; simultaneous updates, processes mode). Each agent's
    /// answer that came by the tick is applied, whatever view it answers; `pacing.csv`
    /// records which, and `replay` reproduces the run from it. Default: none, the world
    /// waits for every answer.
    #[arg(long, value_name = "MS", value_parser = args::millis)]
    pub pace_ms: Option<u64>,
    /// With `--pace-ms`: what an agent that has not answered by the tick applies: its last
    /// applied input again (`hold`) or none (`stop`); its status is `late_hold` or
    /// `late_stop`.
    #[arg(long, value_enum, default_value_t = Late::Hold, requires = "pace_ms")]
    pub late: Late,
    /// Agent ID takes FACTOR (1 to 1000) times its own decision time before it answers, as
    /// a weaker onboard computer would (processes mode; repeatable). Recorded in
    /// `world.json` and as an `injected` event.
    #[arg(long, value_name = "ID:FACTOR", value_parser = parse_slow)]
    pub slow: Vec<(u32, f64)>,
    /// How long the world waits for an agent's input in one step (ms, 1 to an hour).
    #[arg(long, default_value_t = 5000, value_parser = args::millis)]
    pub deadline_ms: u64,
    /// How long the world waits for every agent to connect (s, above 0, at most a day): once
    /// per 64 agents at the start, and again from each agent that connects.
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
