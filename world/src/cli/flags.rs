//! The values of the fault flags (`--kill ID@STEP`, `--stall ID@STEP:MS`, `--corrupt
//! ID@STEP`, `--chaos SEED:RATE`) and the fault schedule they make, and the counts of the
//! other flags (flock sizes, steps, threads, `bench --repeat`) with their ranges.

use super::RunArgs;
use crate::outcome::Outcome;
use crate::scenario::Scenario;
use clap::builder::{PossibleValuesParser, TypedValueParser};
use tether_common::args;
use tether_common::plan::{FaultPlan, Kill, PlannedFault};

/// The kills and the agents' own faults that the flags ask for (ids are checked by
/// [`RunPlan::validate`]); `--chaos` draws its kills and stalls over `scenario`'s agents
/// and steps.
pub(super) fn fault_schedule(args: &RunArgs, scenario: &Scenario) -> (Vec<Kill>, Vec<FaultPlan>) {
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

pub(super) fn parse_at(arg: &str) -> Result<(u32, u64), String> {
    let (id, step) = arg
        .split_once('@')
        .ok_or_else(|| format!("{arg:?}: expected ID@STEP, e.g. 3@40"))?;
    let id = id
        .parse()
        .map_err(|_| format!("{arg:?}: agent id {id:?} is not a number"))?;
    let step = args::step(step).map_err(|e| format!("{arg:?}: step {e}"))?;
    Ok((id, step))
}

/// `--agent ID=COMMAND`: the id and the command's words, split as a POSIX shell would
/// (quotes, backslashes), with no shell run.
pub(super) fn parse_agent(arg: &str) -> Result<(u32, Vec<String>), String> {
    let (id, command) = arg.split_once('=').ok_or_else(|| {
        format!(
            "{arg:?}: expected ID=COMMAND, e.g. 3='python3 -m tether.agent --controller my:Ctl'"
        )
    })?;
    let id = id
        .trim()
        .parse()
        .map_err(|_| format!("{arg:?}: agent id {id:?} is not a number"))?;
    let words = shlex::split(command)
        .ok_or_else(|| format!("{arg:?}: unbalanced quotes in {command:?}"))?;
    if words.is_empty() {
        return Err(format!("{arg:?}: the command is empty"));
    }
    Ok((id, words))
}

pub(super) fn parse_stall(arg: &str) -> Result<(u32, u64, u64), String> {
    let (at, ms) = arg
        .split_once(':')
        .ok_or_else(|| format!("{arg:?}: expected ID@STEP:MS, e.g. 3@40:800"))?;
    let (id, step) = parse_at(at)?;
    let ms = args::millis(ms).map_err(|e| format!("{arg:?}: {e}"))?;
    Ok((id, step, ms))
}

/// `--slow ID:FACTOR`: an agent id and its slowdown (the range is checked with the plan).
pub(super) fn parse_slow(arg: &str) -> Result<(u32, f64), String> {
    let (id, factor) = arg
        .split_once(':')
        .ok_or_else(|| format!("{arg:?}: expected ID:FACTOR, e.g. 3:4"))?;
    let id = id
        .parse()
        .map_err(|_| format!("{arg:?}: agent id {id:?} is not a number"))?;
    let factor: f64 = factor
        .parse()
        .map_err(|_| format!("{arg:?}: factor {factor:?} is not a number"))?;
    Ok((id, factor))
}

pub(super) fn parse_chaos(arg: &str) -> Result<(u64, f64), String> {
    let (seed, rate) = arg
        .split_once(':')
        .ok_or_else(|| format!("{arg:?}: expected SEED:RATE, e.g. 7:0.01"))?;
    let seed = seed
        .parse()
        .map_err(|_| format!("{arg:?}: seed {seed:?} is not a number"))?;
    let rate = args::rate(rate).map_err(|e| format!("{arg:?}: rate {e}"))?;
    Ok((seed, rate))
}

/// The threads of `run --threads`: 1 to 1024.
pub(super) fn parse_threads(arg: &str) -> Result<usize, String> {
    args::count(arg, "threads", 1, 1024).map(|n| n as usize)
}

/// A flock size of `bench --scaling`: 2 to the scenario cap (10,000).
pub(super) fn parse_scaling_size(arg: &str) -> Result<usize, String> {
    args::count(
        arg,
        "agents",
        2,
        crate::scenario::MAX_SCENARIO_AGENTS as u64,
    )
    .map(|n| n as usize)
}

/// An override of `bench --scaling`'s scenario, as `run --set` takes it; not of the flock's
/// size or its steps, which `--scaling` and `--steps` give.
pub(super) fn parse_scaling_override(arg: &str) -> Result<String, String> {
    let o = crate::scenario::parse_override(arg).map_err(|e| e.to_string())?;
    match o.key.as_str() {
        "params.agents" => Err(format!("--set {arg:?}: the sizes are --scaling's")),
        "run.max_steps" => Err(format!("--set {arg:?}: the steps are --steps'")),
        _ => Ok(arg.to_string()),
    }
}

/// A flock size of `bench --agents`: 2 to the processes mode's cap.
pub(super) fn parse_flock_size(arg: &str) -> Result<usize, String> {
    args::count(
        arg,
        "agents",
        2,
        tether_common::ipc::MAX_PROCESS_AGENTS as u64,
    )
    .map(|n| n as usize)
}

/// The steps per run of `bench --steps`: 1 to [`args::MAX_STEPS`].
pub(super) fn parse_bench_steps(arg: &str) -> Result<u64, String> {
    args::count(arg, "steps", 1, args::MAX_STEPS)
}

/// `bench --repeat K`: 1 to 100 turns per row.
pub(super) fn parse_repeat(arg: &str) -> Result<usize, String> {
    args::count(arg, "turns", 1, 100).map(|k| k as usize)
}

/// Every outcome a run can end with, in the order `--help` lists them.
const OUTCOMES: [Outcome; 6] = [
    Outcome::Reached,
    Outcome::Collision,
    Outcome::Disconnected,
    Outcome::Deadlock,
    Outcome::Timeout,
    Outcome::Interrupted,
];

/// The parser of `--expect OUTCOME`: one of the outcome names of the records.
pub(super) fn outcome_parser() -> impl TypedValueParser<Value = Outcome> {
    PossibleValuesParser::new(OUTCOMES.map(Outcome::as_str)).try_map(|name: String| {
        OUTCOMES
            .into_iter()
            .find(|o| o.as_str() == name)
            .ok_or_else(|| format!("{name:?} is not an outcome"))
    })
}

/// An agent id or count of `tether-world keys`: 1 to [`crate::keys::MAX_KEYS`].
pub(super) fn parse_keys_agents(arg: &str) -> Result<u32, String> {
    args::count(arg, "agents", 1, u64::from(crate::keys::MAX_KEYS)).map(|n| n as u32)
}
