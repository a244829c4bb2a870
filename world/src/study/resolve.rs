//! `tether-world resolve`: every problem of a `--dump-problems` file solved again, and its
//! cost `J` (3.27) compared with a reference on the same problem: the `J` recorded in the
//! line (the build that wrote the dump), or a re-solve with other solver settings.
//!
//! Each agent's lines are solved in order by one solver of their own, each starting from the
//! recorded input of the agent's step before (the follower's warm start, decision in
//! [`tether_agent::mpc::Mpc::solve`]), so that both sides start from the same place.

use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;
use tether_agent::mpc::Mpc;
use tether_agent::resolve::ProblemLine;
use tether_common::{AgentId, SolverSettings, Vec2};

/// A re-solve counts as not worse when `J_after <= J_before + NOT_WORSE`.
pub const NOT_WORSE: f64 = 1e-8;

/// A re-solve gains when `J_before - J_after > GAIN`.
pub const GAIN: f64 = 1e-4;

/// The comparison over one dump file. A gain is `J_before - J_after` (positive: the
/// re-solve found a lower cost).
#[derive(Debug, Clone, Serialize)]
pub struct Comparison {
    /// Problems compared (every line of the file).
    pub problems: usize,
    /// Fraction with `J_after <= J_before + 1e-8` ([`NOT_WORSE`]).
    pub not_worse: f64,
    /// The largest loss `J_after - J_before` (0 if none is worse).
    pub worst_loss: f64,
    /// That loss as a fraction of its `J_before`.
    pub worst_loss_rel: f64,
    /// Mean gain.
    pub gain_mean: f64,
    /// Gain percentiles: 1st, 50th, 99th.
    pub gain_p: [f64; 3],
    /// Fraction of problems gaining more than 1e-4 ([`GAIN`]).
    pub gains: f64,
    /// The largest gain as a fraction of its `J_before`.
    pub best_gain_rel: f64,
    /// Mean SCP iterations, before (from the lines, or the baseline's) and after.
    pub scp_mean: [f64; 2],
}

/// Why a dump could not be compared.
#[derive(Debug, thiserror::Error)]
pub enum ResolveError {
    /// The file could not be read.
    #[error("{path}: {source}")]
    Read {
        /// The dump file.
        path: String,
        /// The error.
        source: std::io::Error,
    },
    /// A line is not a problem record or cannot be rebuilt.
    #[error("{path}, line {line}: {message}")]
    Line {
        /// The dump file.
        path: String,
        /// Its line number (from 1).
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// The file holds no problem.
    #[error("{0}: no problem records")]
    Empty(String),
}

/// One agent's re-solve: its solver, the baseline's, and its last recorded step and input.
struct AgentSolve {
    mpc: Mpc,
    base: Option<Mpc>,
    last: Option<(u64, Vec2)>,
}

/// Solves every line of the dump at `path` with `settings` and compares each `J` with the
/// recorded one, or with a re-solve with `baseline` when given.
pub fn compare(
    path: &Path,
    settings: &SolverSettings,
    baseline: Option<&SolverSettings>,
) -> Result<Comparison, ResolveError> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| ResolveError::Read {
        path: name.clone(),
        source,
    })?;
    let mut solvers: BTreeMap<AgentId, AgentSolve> = BTreeMap::new();
    let (mut pairs, mut scp) = (Vec::new(), [0.0, 0.0]);
    for (i, raw) in text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
    {
        let bad = |message: String| ResolveError::Line {
            path: name.clone(),
            line: i + 1,
            message,
        };
        let line: ProblemLine = serde_json::from_str(raw).map_err(|e| bad(e.to_string()))?;
        let AgentSolve { mpc, base, last } =
            solvers.entry(line.agent).or_insert_with(|| AgentSolve {
                mpc: Mpc::new(settings.clone()),
                base: baseline.map(|b| Mpc::new(b.clone())),
                last: None,
            });
        let previous = last.filter(|(k, _)| k + 1 == line.step).map(|(_, u)| u);
        let after = line.solve(mpc, previous).map_err(|e| bad(e.to_string()))?;
        let (before, before_scp) = match base {
            Some(b) => {
                let s = line.solve(b, previous).map_err(|e| bad(e.to_string()))?;
                (s.cost, f64::from(s.scp_iterations))
            }
            None => (line.cost.total, f64::from(line.scp_iterations)),
        };
        scp[0] += before_scp;
        scp[1] += f64::from(after.scp_iterations);
        pairs.push((before, after.cost));
        *last = Some((line.step, Vec2::new(line.input[0], line.input[1])));
    }
    if pairs.is_empty() {
        return Err(ResolveError::Empty(name));
    }
    Ok(summarise(&pairs, scp))
}

/// The comparison of `(J_before, J_after)` pairs; `scp` the SCP iterations summed.
fn summarise(pairs: &[(f64, f64)], scp: [f64; 2]) -> Comparison {
    let n = pairs.len() as f64;
    let rel = |x: f64, j: f64| x / j.abs().max(1e-300);
    let mut gains: Vec<f64> = pairs.iter().map(|(b, a)| b - a).collect();
    let (worst, worst_at) = pairs
        .iter()
        .map(|(b, a)| (a - b, *b))
        .fold((0.0, 0.0), |m, x| if x.0 > m.0 { x } else { m });
    let (best, best_at) = pairs
        .iter()
        .map(|(b, a)| (b - a, *b))
        .fold((0.0, 0.0), |m, x| if x.0 > m.0 { x } else { m });
    gains.sort_by(f64::total_cmp);
    let at = |q: f64| gains[((gains.len() - 1) as f64 * q).round() as usize];
    Comparison {
        problems: pairs.len(),
        not_worse: pairs.iter().filter(|(b, a)| *a <= b + NOT_WORSE).count() as f64 / n,
        worst_loss: worst,
        worst_loss_rel: rel(worst, worst_at),
        gain_mean: gains.iter().sum::<f64>() / n,
        gain_p: [at(0.01), at(0.5), at(0.99)],
        gains: gains.iter().filter(|&&g| g > GAIN).count() as f64 / n,
        best_gain_rel: rel(best, best_at),
        scp_mean: [scp[0] / n, scp[1] / n],
    }
}

/// The comparison as markdown lines.
pub fn markdown(path: &Path, c: &Comparison) -> String {
    format!(
        "{}: {} problems\n\
         - J_after <= J_before + 1e-8 on {:.2} % of them; worst loss {:.3e} ({:.2e} of its J)\n\
         - gain J_before - J_after: mean {:.3e}, p1 {:.3e}, p50 {:.3e}, p99 {:.3e}\n\
         - gain > 1e-4 on {:.2} %; largest gain {:.2} % of its J\n\
         - SCP iterations per problem, mean: before {:.2}, after {:.2}\n",
        path.display(),
        c.problems,
        100.0 * c.not_worse,
        c.worst_loss,
        c.worst_loss_rel,
        c.gain_mean,
        c.gain_p[0],
        c.gain_p[1],
        c.gain_p[2],
        100.0 * c.gains,
        100.0 * c.best_gain_rel,
        c.scp_mean[0],
        c.scp_mean[1]
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_summary_counts_losses_and_gains() {
        let pairs = [(1.0, 1.0), (1.0, 0.5), (2.0, 2.0 + 1e-6), (1.0, 1.0 + 1e-9)];
        let c = summarise(&pairs, [4.0, 8.0]);
        assert_eq!(c.problems, 4);
        assert!((c.not_worse - 0.75).abs() < 1e-12, "{c:?}");
        assert!((c.worst_loss - 1e-6).abs() < 1e-15 && (c.worst_loss_rel - 5e-7).abs() < 1e-12);
        assert!((c.gains - 0.25).abs() < 1e-12 && (c.best_gain_rel - 0.5).abs() < 1e-12);
        assert_eq!(c.scp_mean, [1.0, 2.0]);
        assert!((c.gain_p[2] - 0.5).abs() < 1e-12);
    }
}
