//! The motion models of issue 32 (decision 14 in docs/decisions.md) on the corridor presets:
//! under `double` and `unicycle`, fig3-12, fig3-13 and fig3-14 reach with no collision in
//! both update orders, and every agent its own process gives the same bytes as the
//! in-process engine (`trajectory.csv` and `body.csv`). The \[2\] baseline is refused for a
//! body, by name.

use std::path::Path;
use tether_tests::{describe, file_sha256, stderr, TempRun, WorldCmd};

const PRESETS: [&str; 3] = ["fig3-12", "fig3-13", "fig3-14"];
const MODELS: [&str; 2] = ["double", "unicycle"];
const UPDATES: [&str; 2] = ["simultaneous", "sequential"];

/// Runs one case in `mode` into `out`; the error says the command line and its output.
fn run(out: &Path, preset: &str, model: &str, update: &str, mode: &str) -> Result<(), String> {
    let cmd = WorldCmd::run(preset)
        .mode(mode)
        .update(update)
        .set(&format!("dynamics={model}"))
        .out(out)
        .quiet();
    let line = cmd.line();
    let o = cmd.output();
    if o.status.code() == Some(0) {
        Ok(())
    } else {
        Err(format!("{line}\n{}", describe(&o)))
    }
}

/// One case: its outcome, collisions and steps in-process, and whether processes match.
fn case(dir: &TempRun, preset: &str, model: &str, update: &str) -> Result<String, String> {
    let inproc = dir.join(format!("{preset}-{model}-{update}-inprocess"));
    let procs = dir.join(format!("{preset}-{model}-{update}-processes"));
    run(&inproc, preset, model, update, "inprocess")?;
    run(&procs, preset, model, update, "processes")?;
    let summary: serde_json::Value = serde_json::from_slice(
        &std::fs::read(inproc.join("summary.json")).map_err(|e| e.to_string())?,
    )
    .map_err(|e| e.to_string())?;
    let (outcome, collisions) = (&summary["outcome"], &summary["collisions"]);
    let mut wrong = Vec::new();
    if outcome != "reached" || collisions != 0 {
        wrong.push(format!("outcome {outcome}, {collisions} collisions"));
    }
    for file in ["trajectory.csv", "body.csv"] {
        if file_sha256(&inproc, file) != file_sha256(&procs, file) {
            wrong.push(format!("{file} differs between processes and in-process"));
        }
    }
    let steps = &summary["steps"];
    match wrong.is_empty() {
        true => Ok(format!(
            "{preset} {model} {update}: reached at step {steps}"
        )),
        false => Err(format!("{preset} {model} {update}: {}", wrong.join("; "))),
    }
}

#[test]
fn bodies_reach_the_corridor_presets_in_both_orders_as_processes_too() {
    let dir = TempRun::new("dynamics-reach");
    let mut wrong = Vec::new();
    for preset in PRESETS {
        for model in MODELS {
            for update in UPDATES {
                match case(&dir, preset, model, update) {
                    Ok(line) => eprintln!("{line}"),
                    Err(e) => wrong.push(e),
                }
            }
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

#[test]
fn the_baseline_is_refused_for_a_body_by_name() {
    let dir = TempRun::new("dynamics-baseline");
    for model in MODELS {
        let o = WorldCmd::run("fig3-12")
            .inprocess()
            .controller("gradient")
            .set(&format!("dynamics={model}"))
            .out(dir.join(model))
            .quiet()
            .output();
        assert_eq!(o.status.code(), Some(2), "{}", describe(&o));
        let err = stderr(&o);
        assert!(
            err.contains(&format!("dynamics = \"{model}\"")) && err.contains("gradient"),
            "{err}"
        );
        assert!(!dir.join(model).exists(), "nothing written");
    }
}

#[test]
fn bad_bodies_are_refused_naming_the_field() {
    let dir = TempRun::new("dynamics-bad");
    for (set, field) in [
        ("dynamics=bogus", "dynamics"),
        ("body.max_accel=-1", "body.max_accel"),
        ("body.max_speed=0.05", "body.max_speed"),
        ("body.turn_cost=-1", "body.turn_cost"),
        ("body.bogus=1", "body.bogus"),
    ] {
        let model = if set.starts_with("body.turn") {
            "unicycle"
        } else {
            "double"
        };
        let o = WorldCmd::run("fig3-12")
            .inprocess()
            .set(&format!("dynamics={model}"))
            .set(set)
            .out(dir.join("run"))
            .quiet()
            .output();
        assert_eq!(o.status.code(), Some(2), "{set}: {}", describe(&o));
        let err = stderr(&o);
        assert!(err.contains(field), "{set}: {err}");
        assert!(!err.contains("panicked"), "{set}: {err}");
    }
}
