//! The multi-process runtime gives the in-process trajectory: real `tether-world`,
//! `tether-agent` and `tether-leader` processes over real iceoryx2, started by the world or
//! by hand, with an intruder or without.

use std::process::Stdio;
use std::time::Duration;
use tether_tests::{
    agent_cmd, outcome, stderr, summary, trajectory_bytes, wait_for_exit, wait_for_lines, TempRun,
    WorldCmd,
};

/// The trajectory of `preset` run in-process into `dir`.
fn inprocess_trajectory(preset: &str, dir: &std::path::Path) -> Vec<u8> {
    WorldCmd::run(preset)
        .inprocess()
        .out(dir)
        .quiet()
        .succeeds();
    trajectory_bytes(dir)
}

#[test]
fn processes_and_inprocess_write_the_same_trajectory_for_every_preset_and_update() {
    for preset in ["default", "fig3-12", "fig3-13", "fig3-14", "ch2-open"] {
        for update in ["simultaneous", "sequential"] {
            let t = TempRun::new("same");
            let (p, i) = (t.join("p"), t.join("i"));
            let o = t.world(preset).update(update).out(&p).quiet().succeeds();
            assert!(
                o.stderr.is_empty(),
                "a quiet run prints nothing: {}",
                stderr(&o)
            );
            WorldCmd::run(preset)
                .update(update)
                .inprocess()
                .out(&i)
                .quiet()
                .succeeds();
            assert!(
                trajectory_bytes(&p) == trajectory_bytes(&i),
                "{preset} {update}: trajectories differ"
            );
            assert_eq!(outcome(&p), "reached", "{preset} {update}");
            t.assert_clean();
        }
    }
}

#[test]
fn attached_agents_started_by_hand_run_the_same_flock() {
    let t = TempRun::new("attach");
    let out = t.join("attached");
    let mut w = t.attached_world("ch2-open", &out);
    let mut agents = t.start_agents(5);
    let status = wait_for_exit(&mut w, Duration::from_secs(120)).expect("the world finishes");
    assert!(status.success());
    for a in &mut agents {
        let st = wait_for_exit(a, Duration::from_secs(10)).expect("agents stop when told");
        assert!(
            st.success(),
            "an attached agent exits 0 when the world stops it"
        );
    }
    assert!(trajectory_bytes(&out) == inprocess_trajectory("ch2-open", &t.join("inprocess")));
}

#[test]
fn an_intruder_cannot_publish_for_an_agent_and_the_run_goes_on() {
    let t = TempRun::new("intr");
    let out = t.join("r");
    let mut w = t
        .world("open-wide")
        .attach()
        .out(&out)
        .quiet()
        .stderr(Stdio::null())
        .spawn();
    let mut agents = t.start_agents(5);
    // Once the run is under way (every agent connected) ...
    wait_for_lines(&out, 10);
    // ... a second agent 2: its claim on the input service is refused.
    let o = agent_cmd(t.name(), 2)
        .args(["--connect-timeout", "5"])
        .output()
        .expect("the intruder starts");
    assert_eq!(o.status.code(), Some(1));
    let err = stderr(&o);
    assert!(err.contains("already running"), "{err}");
    assert!(w.wait().expect("the world").success());
    for a in &mut agents {
        assert!(wait_for_exit(a, Duration::from_secs(10))
            .expect("stops")
            .success());
    }
    assert!(
        trajectory_bytes(&out) == inprocess_trajectory("open-wide", &t.join("i")),
        "the intruder changed nothing"
    );
    assert_eq!(summary(&out)["rejected_messages"], 0);
}
