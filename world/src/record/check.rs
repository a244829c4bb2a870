//! `tether-world check RUN_DIR`: recomputes a run's safety facts and outcome from its
//! `world.json` and `trajectory.csv` alone, with the world's own ground-truth code, and
//! reports every disagreement with its `summary.json`.

use crate::record::summary::count_collisions;
use crate::record::world_file::WorldFile;
use crate::simulation::metrics::GroundTruth;
use crate::simulation::outcome::{Outcome, Referee};
use std::collections::BTreeMap;
use std::path::Path;
use tether_common::trajectory::{self, RowStatus, TrajectoryRow};
use tether_common::{SolveStatus, Vec2};

/// What the check found.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    /// Steps checked (states, the final one included).
    pub states: usize,
    /// The recomputed facts, by name, as `(recomputed, summary)`.
    pub facts: Vec<(String, String, String)>,
    /// The facts that disagree.
    pub disagreements: Vec<String>,
}

/// The rows of `dir`'s trajectory by step, then agent; every id checked against N and
/// every (step, agent) pair once.
fn rows(dir: &Path, n: usize) -> Result<BTreeMap<u64, BTreeMap<u32, TrajectoryRow>>, String> {
    let path = dir.join(trajectory::FILE);
    let mut out: BTreeMap<u64, BTreeMap<u32, TrajectoryRow>> = BTreeMap::new();
    for row in trajectory::read(&path).map_err(|e| e.to_string())? {
        let bad = |what: &str| {
            format!(
                "{}: step {} agent {}: {what}",
                path.display(),
                row.step,
                row.id
            )
        };
        if row.id == 0 || row.id as usize > n {
            return Err(bad("no such agent"));
        }
        if out
            .entry(row.step)
            .or_default()
            .insert(row.id, row)
            .is_some()
        {
            return Err(bad("a second row for this step and agent"));
        }
    }
    Ok(out)
}

/// Checks the run in `dir`.
pub fn check(dir: &Path) -> Result<Report, String> {
    let world = WorldFile::read(dir)?;
    let scenario = world
        .scenario()
        .map_err(|e| format!("{}: {e}", dir.join("world.json").display()))?;
    let path = dir.join("summary.json");
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?,
    )
    .map_err(|e| format!("{}: {e}", path.display()))?;
    let n = scenario.agents();
    let steps = rows(dir, n)?;
    let p = &scenario.params;
    let mut referee = Referee::new(n);
    let (mut min_pair, mut min_obstacle, mut min_fiedler) =
        (f64::INFINITY, f64::INFINITY, f64::INFINITY);
    let mut collisions = 0;
    let mut outcome = None;
    let mut last = 0;
    let mut ended = None;
    let mut positions = scenario.initial.clone();
    for (&step, agents) in &steps {
        last = step;
        let present: Vec<bool> = (1..=n as u32).map(|id| agents.contains_key(&id)).collect();
        for (&id, r) in agents {
            positions[id as usize - 1] = r.position();
        }
        let truth = GroundTruth::measure_present(p, &scenario.obstacles, &positions, &present);
        if let Some((_, _, d)) = truth.closest_pair {
            min_pair = min_pair.min(d);
        }
        if let Some((_, d)) = truth.closest_obstacle {
            min_obstacle = min_obstacle.min(d);
        }
        min_fiedler = min_fiedler.min(truth.fiedler);
        let here: Vec<Vec2> = agents.values().map(|r| r.position()).collect();
        collisions += count_collisions(&scenario, &here);
        let arrived = (positions[n - 1] - scenario.target).norm() < 1e-9;
        if outcome.is_none() {
            outcome = referee.judge(&scenario, step, &positions, &present, &truth, arrived);
            if outcome.is_some() {
                // the step the rules end the run at; rows beyond it are a disagreement
                ended = Some(step);
            }
        }
        let inputs: Vec<Option<(Vec2, SolveStatus)>> = (1..=n as u32)
            .map(|id| {
                agents.get(&id).and_then(|r| match r.status {
                    RowStatus::Step(s) => Some((r.input(), s)),
                    RowStatus::End => None,
                })
            })
            .collect();
        referee.observe(&scenario, &inputs);
    }
    let outcome = match (outcome, summary["outcome"].as_str()) {
        (Some(o), _) => o.as_str().to_string(),
        // a run stopped from outside ends at a state its rules did not end
        (None, Some("interrupted")) => Outcome::Interrupted.as_str().to_string(),
        (None, _) => "(none: the run did not end by its rules)".to_string(),
    };
    let number = |key: &str| summary[key].as_f64();
    let close =
        |a: f64, b: Option<f64>| b.is_some_and(|b| (a - b).abs() <= 1e-12 * (1.0 + a.abs()));
    let mut facts = Vec::new();
    let mut disagreements = Vec::new();
    let mut fact = |name: &str, mine: String, theirs: String, agree: bool| {
        if !agree {
            disagreements.push(format!(
                "{name}: recomputed {mine}, summary.json says {theirs}"
            ));
        }
        facts.push((name.to_string(), mine, theirs));
    };
    fact(
        "outcome",
        outcome.clone(),
        summary["outcome"].to_string(),
        summary["outcome"].as_str() == Some(outcome.as_str()),
    );
    let end = ended.unwrap_or(last);
    fact(
        "steps",
        end.to_string(),
        summary["steps"].to_string(),
        summary["steps"].as_u64() == Some(end),
    );
    fact("last state", last.to_string(), end.to_string(), last == end);
    fact(
        "collisions",
        collisions.to_string(),
        summary["collisions"].to_string(),
        summary["collisions"].as_u64() == Some(collisions),
    );
    fact(
        "min_agent_distance",
        min_pair.to_string(),
        summary["min_agent_distance"].to_string(),
        close(min_pair, number("min_agent_distance")),
    );
    let obstacle_ok = if scenario.obstacles.is_empty() {
        summary["min_obstacle_distance"].is_null()
    } else {
        close(min_obstacle, number("min_obstacle_distance"))
    };
    // a run without obstacles has no obstacle distance: `none` on both sides, not `inf`
    // recomputed beside `null` in the summary
    let recomputed_obstacle = if scenario.obstacles.is_empty() {
        "none".to_string()
    } else {
        min_obstacle.to_string()
    };
    let summary_obstacle = match &summary["min_obstacle_distance"] {
        serde_json::Value::Null => "none".to_string(),
        v => v.to_string(),
    };
    fact(
        "min_obstacle_distance",
        recomputed_obstacle,
        summary_obstacle,
        obstacle_ok,
    );
    fact(
        "min_fiedler",
        min_fiedler.to_string(),
        summary["min_fiedler"].to_string(),
        close(min_fiedler, number("min_fiedler")),
    );
    Ok(Report {
        states: steps.len(),
        facts,
        disagreements,
    })
}
