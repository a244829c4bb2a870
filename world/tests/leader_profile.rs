//! The leader's speed profile (issue 32, `leader.profile`): a leader that stops for 50 steps
//! mid-corridor and goes on. Under the balanced set the flock stays connected and reaches on
//! fig3-13 and fig3-14 in both update orders; the leader stands exactly still for the 50
//! steps (status `stopped`), and processes give the same bytes as the in-process engine. A
//! bad profile is refused naming its field.

use std::path::Path;
use tether_tests::{describe, file_sha256, stderr, TempRun, WorldCmd};

const STOP: &str = "leader.profile.stops=[{ at = 2.5, steps = 50 }]";

fn run(out: &Path, preset: &str, update: &str, mode: &str) {
    let o = WorldCmd::run(preset)
        .mode(mode)
        .update(update)
        .set("preset=chapter3-balanced")
        .set(STOP)
        .out(out)
        .quiet()
        .output();
    assert_eq!(o.status.code(), Some(0), "{}", describe(&o));
}

/// The leader's rows of `trajectory.csv` whose status is `stopped`: (x, y) of each.
fn stopped(dir: &Path, leader: &str) -> Vec<(String, String)> {
    let text = std::fs::read_to_string(dir.join("trajectory.csv")).expect("trajectory.csv");
    text.lines()
        .map(|l| l.split(',').collect::<Vec<_>>())
        .filter(|c| c.len() == 7 && c[1] == leader && c[6] == "stopped")
        .map(|c| (c[2].to_string(), c[3].to_string()))
        .collect()
}

#[test]
fn a_leader_that_stops_fifty_steps_keeps_the_balanced_flock_together() {
    let t = TempRun::new("leader-profile");
    for preset in ["fig3-13", "fig3-14"] {
        for update in ["simultaneous", "sequential"] {
            let out = t.join(format!("{preset}-{update}"));
            run(&out, preset, update, "inprocess");
            let summary: serde_json::Value =
                serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
            let what = format!("{preset} {update}");
            assert_eq!(summary["outcome"], "reached", "{what}: {summary}");
            assert_eq!(summary["collisions"], 0, "{what}");
            assert!(summary["min_fiedler"].as_f64().unwrap() > 0.0, "{what}");
            let rows = stopped(&out, &summary["leader"].to_string());
            assert_eq!(rows.len(), 50, "{what}: the leader holds 50 steps");
            assert!(
                rows.windows(2).all(|w| w[0] == w[1]),
                "{what}: it stands still"
            );
        }
    }
    let procs = t.join("fig3-13-sequential-processes");
    run(&procs, "fig3-13", "sequential", "processes");
    assert_eq!(
        file_sha256(&procs, "trajectory.csv"),
        file_sha256(&t.join("fig3-13-sequential"), "trajectory.csv"),
        "processes and in-process differ"
    );
}

#[test]
fn a_bad_profile_is_refused_naming_its_field() {
    let t = TempRun::new("leader-profile-bad");
    for (set, field) in [
        (
            "leader.profile.stops=[{ at = 2.5, steps = 0 }]",
            "leader.profile.stops[0].steps",
        ),
        (
            "leader.profile.speeds=[{ from = 1.0, speed = -1 }]",
            "leader.profile.speeds[0].speed",
        ),
        (
            "leader.profile.speeds=[{ from = 2.0, speed = 0.1 }, { from = 1.0, speed = 0.1 }]",
            "leader.profile.speeds[1].from",
        ),
        ("leader.profile.accel=0", "leader.profile.accel"),
        ("leader.profile.bogus=1", "leader.profile.bogus"),
    ] {
        let o = WorldCmd::run("fig3-13")
            .inprocess()
            .set(set)
            .out(t.join("run"))
            .quiet()
            .output();
        assert_eq!(o.status.code(), Some(2), "{set}: {}", describe(&o));
        let err = stderr(&o);
        assert!(
            err.contains(field) && !err.contains("panicked"),
            "{set}: {err}"
        );
    }
}
