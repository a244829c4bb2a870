//! Flocks past the per-view cap of 64 sensed agents: the view is sized by what its agent
//! senses, not by N, so a thousand agents run in-process, and ten thousand.
//! As processes, `tests/lifecycle.rs` runs 128 (ignored: it starts 128 processes).

use tether_tests::{describe, summary, trajectory_bytes, TempRun, WorldCmd};

/// Runs `open-wide` with `n` agents for `steps` steps in `mode`; returns the rows of its
/// trajectory (one per agent and step) and its summary.
fn run(n: usize, steps: u64, mode: &str) -> (usize, serde_json::Value) {
    let dir = TempRun::new(&format!("big-{n}-{mode}"));
    let out = dir.join("run");
    let cmd = WorldCmd::run("open-wide")
        .mode(mode)
        .set(&format!("params.agents={n}"))
        .set(&format!("run.max_steps={steps}"))
        .out(&out)
        .quiet()
        .cwd(dir.dir());
    let o = cmd.output();
    assert_eq!(o.status.code(), Some(0), "{}", describe(&o));
    let text = String::from_utf8(trajectory_bytes(&out)).expect("UTF-8");
    let rows = text.lines().count() - 1;
    // every agent has its row at every step, ids past 64 included
    assert!(
        text.lines().any(|l| l.starts_with(&format!("0,{n},"))),
        "agent {n} at step 0"
    );
    (rows, summary(&out))
}

#[test]
fn a_thousand_agents_run_in_process() {
    // steps 0..=3 recorded, the last one frozen
    assert_eq!(run(1000, 3, "inprocess").0, 4 * 1000);
}

#[test]
fn ten_thousand_agents_run_in_process() {
    let (rows, s) = run(10_000, 2, "inprocess");
    assert_eq!(rows, 3 * 10_000);
    // a line whose agents link only to the next ones: the path's 4 sin^2(pi / 2N), 1e-7, to
    // eight digits (past 64 agents the value is iterative)
    let path = 4.0 * (std::f64::consts::PI / 20_000.0).sin().powi(2);
    let fiedler = s["min_fiedler"].as_f64().expect("min_fiedler");
    assert!(
        ((fiedler - path) / path).abs() < 1e-8,
        "{fiedler} vs {path}"
    );
}
