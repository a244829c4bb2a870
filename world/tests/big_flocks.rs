//! Flocks past the per-view cap of 64 sensed agents: the view is sized by what its agent
//! senses, not by N, so a thousand agents run in-process, and ten thousand (ignored: slow).
//! As processes, `tests/lifecycle.rs` runs 128 (ignored: it starts 128 processes).

use tether_tests::{describe, trajectory_bytes, TempRun, WorldCmd};

/// Runs `open-wide` with `n` agents for `steps` steps in `mode`; returns the rows of its
/// trajectory (one per agent and step).
fn run(n: usize, steps: u64, mode: &str) -> usize {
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
    rows
}

#[test]
fn a_thousand_agents_run_in_process() {
    // steps 0..=3 recorded, the last one frozen
    assert_eq!(run(1000, 3, "inprocess"), 4 * 1000);
}

#[test]
#[ignore = "ten thousand solves a step: about a minute on 2 cores"]
fn ten_thousand_agents_run_in_process() {
    assert_eq!(run(10_000, 2, "inprocess"), 3 * 10_000);
}
