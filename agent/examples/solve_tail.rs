//! What makes a dump's slowest solves slow: every problem of a `--dump-problems` file solved
//! again `REPEATS` times (default 5), each time by fresh solvers in each agent's order as
//! `tether-world resolve` does; a problem's time is the fastest of its repeats, which strips
//! most of a loaded machine's noise. Prints the percentiles, then the mean SCP subproblems,
//! Clarabel iterations, new Clarabel setups and time of the middle 20 %, the slowest 5 %
//! and 1 %, and the slowest problems one by one.
//!
//! `cargo build --release --workspace --examples`, then
//! `./target/release/examples/solve_tail FILE [REPEATS] [SETTINGS]`, with SETTINGS the
//! solver settings as JSON (`SolverSettings`; missing fields take their default), e.g.
//! `'{"trust_growth_share":0,"decrease_floor":0}'` for the SCP before issue 34.

use std::collections::BTreeMap;
use std::time::Instant;
use tether_agent::mpc::Mpc;
use tether_agent::resolve::ProblemLine;
use tether_common::{AgentId, SolverSettings, Vec2};

#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// One problem's counts: SCP subproblems, Clarabel iterations, new setups, J - J recorded.
#[derive(Clone, Copy, Default)]
struct Counts {
    scp: u32,
    ipm: u32,
    setups: u64,
    dj: f64,
}

/// Each line's fastest time (µs) over `repeats` and its counts.
fn measure(
    lines: &[ProblemLine],
    repeats: usize,
    settings: &SolverSettings,
) -> Result<(Vec<f64>, Vec<Counts>), String> {
    let mut best = vec![f64::INFINITY; lines.len()];
    let mut counts = vec![Counts::default(); lines.len()];
    for _ in 0..repeats {
        let mut solvers: BTreeMap<AgentId, (Mpc, Option<(u64, Vec2)>)> = BTreeMap::new();
        for (i, line) in lines.iter().enumerate() {
            let (mpc, last) = solvers
                .entry(line.agent)
                .or_insert_with(|| (Mpc::new(settings.clone()), None));
            let previous = last.filter(|(k, _)| k + 1 == line.step).map(|(_, u)| u);
            let setups = mpc.solver_reuse().0;
            let started = Instant::now();
            let s = line
                .solve(mpc, previous)
                .map_err(|e| format!("step {} agent {}: {e}", line.step, line.agent))?;
            best[i] = best[i].min(started.elapsed().as_secs_f64() * 1e6);
            counts[i] = Counts {
                scp: s.scp_iterations,
                ipm: s.solver_iterations,
                setups: mpc.solver_reuse().0 - setups,
                dj: s.cost - line.cost.total,
            };
            *last = Some((line.step, Vec2::new(line.input[0], line.input[1])));
        }
    }
    Ok((best, counts))
}

/// The dump's problems, the repeats and the settings from the command line, or what is wrong
/// with them.
fn arguments() -> Result<(String, Vec<ProblemLine>, usize, SolverSettings), String> {
    let mut args = std::env::args().skip(1);
    let path = args
        .next()
        .ok_or("usage: solve_tail FILE [REPEATS] [SETTINGS]")?;
    let repeats: usize = match args.next() {
        None => 5,
        Some(r) => r
            .parse()
            .ok()
            .filter(|&n| n > 0)
            .ok_or(format!("REPEATS = {r:?}: a whole number, 1 or more"))?,
    };
    let settings: SolverSettings = match args.next() {
        None => SolverSettings::default(),
        Some(j) => serde_json::from_str(&j).map_err(|e| format!("SETTINGS: {e}"))?,
    };
    settings.validate().map_err(|e| format!("SETTINGS: {e}"))?;
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{path}: {e}"))?;
    let lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(k, l)| serde_json::from_str(l).map_err(|e| format!("{path}:{}: {e}", k + 1)))
        .collect::<Result<_, _>>()?;
    Ok((path, lines, repeats, settings))
}

fn main() {
    let (path, lines, repeats, settings) = arguments().unwrap_or_else(|e| {
        eprintln!("solve_tail: {e}");
        std::process::exit(2)
    });
    let (best, counts) = measure(&lines, repeats, &settings).unwrap_or_else(|e| {
        eprintln!("solve_tail: {path}: {e}");
        std::process::exit(1)
    });
    let mut order: Vec<usize> = (0..lines.len()).collect();
    order.sort_by(|&a, &b| best[a].total_cmp(&best[b]));
    let n = order.len();
    let at = |q: f64| best[order[((n - 1) as f64 * q) as usize]];
    let setups: u64 = counts.iter().map(|c| c.setups).sum();
    let scp: u32 = counts.iter().map(|c| c.scp).sum();
    let dj = counts.iter().map(|c| c.dj.abs()).fold(0.0, f64::max);
    let loss = counts.iter().map(|c| c.dj).fold(0.0, f64::max);
    println!(
        "{path}: {n} problems, µs p50 {:.1} p90 {:.1} p99 {:.1} max {:.1}; setups {setups} of {scp} subproblems; max |J - J recorded| {dj:.3e}, worst loss {loss:.3e}",
        at(0.5), at(0.9), at(0.99), at(1.0)
    );
    let mean = |share: &[usize], f: &dyn Fn(usize) -> f64| {
        share.iter().map(|&i| f(i)).sum::<f64>() / share.len().max(1) as f64
    };
    for (name, share) in [
        ("middle 20 %", &order[n * 2 / 5..n * 3 / 5]),
        ("slowest 5 %", &order[n * 95 / 100..]),
        ("slowest 1 %", &order[n * 99 / 100..]),
    ] {
        println!(
            "  {name}: SCP {:.2}, Clarabel {:.1}, setups {:.2}, {:.0} µs",
            mean(share, &|i| f64::from(counts[i].scp)),
            mean(share, &|i| f64::from(counts[i].ipm)),
            mean(share, &|i| counts[i].setups as f64),
            mean(share, &|i| best[i]),
        );
    }
    for &i in &order[n * 99 / 100..] {
        let c = counts[i];
        println!(
            "    {:>7.1} µs  SCP {:>2}  Clarabel {:>3}  setups {:>2}  step {} agent {}",
            best[i], c.scp, c.ipm, c.setups, lines[i].step, lines[i].agent
        );
    }
}
