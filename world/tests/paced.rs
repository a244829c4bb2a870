//! Real time (`--pace-ms`, `--late`, `--slow`) over real processes: a paced run with a slow
//! agent records its late ticks and the views its inputs came from, `replay` plays it again
//! byte for byte from that record, `check` agrees; unpaced, a slow agent changes nothing
//! but time; bad values are refused by name.

use std::collections::BTreeMap;
use std::path::Path;
use tether_tests::{json, stderr, stdout, trajectory, trajectory_bytes, TempRun, WorldCmd};

/// `pacing.csv` of `dir`: (step, id) -> (sent, view, late).
fn pacing(dir: &Path) -> BTreeMap<(u64, u32), (bool, Option<u64>, String)> {
    let text = std::fs::read_to_string(dir.join("pacing.csv")).expect("pacing.csv");
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("step,id,sent,view,late"));
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let key = (f[0].parse().unwrap(), f[1].parse().unwrap());
            let view = (!f[3].is_empty()).then(|| f[3].parse().unwrap());
            (key, (f[2] == "1", view, f[4].to_string()))
        })
        .collect()
}

#[test]
fn a_paced_run_with_a_slow_agent_is_late_and_replays_from_its_record() {
    let t = TempRun::new("paced");
    let (run, again) = (t.join("p"), t.join("p-replay"));
    // agent 2 on a computer 5 times slower, and stalled 45 ms at step 5: late at the
    // 10 ms ticks that follow, its answer to view 5 applied when it comes
    t.world("fig3-13")
        .out(&run)
        .quiet()
        .set("run.max_steps=60")
        .args(["--pace-ms", "10", "--slow", "2:5", "--stall", "2@5:45"])
        .succeeds();
    t.assert_clean();
    let ticks = pacing(&run);
    let rows = trajectory(&run);
    let steps: Vec<u64> = rows
        .iter()
        .filter(|r| r.status.as_str() != "end")
        .map(|r| r.step)
        .collect();
    assert_eq!(ticks.len(), steps.len(), "one tick per step and agent");
    let late2 = ticks
        .iter()
        .filter(|((_, id), v)| *id == 2 && v.2 == "hold")
        .count();
    assert!(
        late2 >= 3,
        "the stalled agent was late {late2} times: {ticks:?}"
    );
    assert_eq!(ticks[&(5, 2)].2, "hold", "late at the tick of its stall");
    let old = ticks.iter().any(|((step, id), (_, view, late))| {
        *id == 2 && late.is_empty() && view.is_some_and(|v| v < *step)
    });
    assert!(old, "no input of the slow agent came from an older view");
    let unsent = ticks.iter().any(|((_, id), v)| *id == 2 && !v.0);
    assert!(
        unsent,
        "the slow agent was sent every view while it was busy"
    );
    // every late tick is a late_hold row of the trajectory, and only those
    for r in rows.iter().filter(|r| r.status.as_str() != "end") {
        let (_, _, late) = &ticks[&(r.step, r.id)];
        assert_eq!(
            late == "hold",
            r.status.as_str() == "late_hold",
            "step {} id {}",
            r.step,
            r.id
        );
    }
    let summary = json(&run.join("summary.json"));
    assert!(
        summary["pacing"]["agents"][1]["late"].as_u64().unwrap() > 0,
        "{}",
        summary["pacing"]
    );
    let world = json(&run.join("world.json"));
    assert_eq!(world["run"]["pace"]["ms"], 10);
    assert_eq!(world["run"]["slow"][0]["factor"], 5.0);
    let events = std::fs::read_to_string(run.join("events.jsonl")).unwrap();
    assert!(
        events.contains(r#""kind":"injected","step":0,"agent":2,"fault":"slow""#),
        "{events}"
    );
    let replay = WorldCmd::new(["replay"])
        .arg(&run)
        .arg("--out")
        .arg(&again)
        .succeeds();
    let said = stdout(&replay);
    assert!(
        said.contains("paced run: replayed in-process") && said.contains("identical"),
        "{said}"
    );
    assert_eq!(trajectory_bytes(&run), trajectory_bytes(&again));
    assert_eq!(
        std::fs::read(run.join("pacing.csv")).unwrap(),
        std::fs::read(again.join("pacing.csv")).unwrap()
    );
    tether_tests::assert_checks(&run);
}

#[test]
fn a_late_agent_under_stop_applies_nothing() {
    let t = TempRun::new("paced-stop");
    let run = t.join("s");
    t.world("fig3-12")
        .out(&run)
        .quiet()
        .set("run.max_steps=30")
        .args(["--pace-ms", "2", "--slow", "3:50", "--late", "stop"])
        .succeeds();
    t.assert_clean();
    let stopped: Vec<_> = trajectory(&run)
        .into_iter()
        .filter(|r| r.status.as_str() == "late_stop")
        .collect();
    assert!(!stopped.is_empty(), "agent 3 was never late");
    assert!(stopped.iter().all(|r| r.ux == 0.0 && r.uy == 0.0));
    tether_tests::assert_checks(&run);
}

#[test]
fn unpaced_a_slow_agent_changes_nothing_but_time() {
    let t = TempRun::new("slow");
    let (slow, inproc) = (t.join("s"), t.join("i"));
    t.world("fig3-12")
        .out(&slow)
        .quiet()
        .args(["--slow", "2:3"])
        .succeeds();
    t.assert_clean();
    t.world("fig3-12")
        .inprocess()
        .out(&inproc)
        .quiet()
        .succeeds();
    assert!(
        trajectory_bytes(&slow) == trajectory_bytes(&inproc),
        "the world waits for every answer: a slow agent must not change the trajectory"
    );
    assert!(!slow.join("pacing.csv").exists());
}

#[test]
fn bad_paces_and_slowdowns_are_refused_by_name() {
    let t = TempRun::new("paced-bad");
    for (args, says) in [
        (&["--pace-ms", "0"][..], "--pace-ms"),
        (
            &["--pace-ms", "5", "--update", "sequential"][..],
            "--update simultaneous",
        ),
        (
            &["--pace-ms", "5", "--mode", "inprocess"][..],
            "--mode processes",
        ),
        (&["--slow", "2:0.5"][..], "--slow 2:0.5"),
        (&["--slow", "9:2"][..], "no agent 9"),
        (&["--slow", "2"][..], "ID:FACTOR"),
        (&["--late", "stop"][..], "--pace-ms"),
    ] {
        let o = t
            .world("fig3-12")
            .out(t.join("never"))
            .quiet()
            .args(args)
            .output();
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert!(stderr(&o).contains(says), "{args:?}: {}", stderr(&o));
        assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
        assert!(!t.join("never").join("trajectory.csv").exists());
    }
}
