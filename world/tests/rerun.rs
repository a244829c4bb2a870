//! The demo reruns: without `--out` every run gets a new `runs/<name>/<counter>/` and
//! `runs/<name>/latest` points at the newest; `--expect OUTCOME` and exit code 3; `--help`
//! without stray backslashes; `check` on a run without obstacles.

use std::path::Path;
use tether_tests::{describe, stderr, stdout, summary, TempRun, WorldCmd};

/// Where `runs/<name>/latest` points (its target as written, relative to `runs/<name>`).
fn latest(base: &Path) -> String {
    let link = base.join("latest");
    let target = std::fs::read_link(&link)
        .unwrap_or_else(|e| panic!("{}: not a symlink: {e}", link.display()));
    target.to_string_lossy().into_owned()
}

#[test]
fn the_demo_command_twice_gives_two_folders_and_latest_points_at_the_second() {
    let t = TempRun::new("demo-twice");
    for _ in 0..2 {
        // the demo command of the README, in-process for speed
        WorldCmd::new(["run"]).inprocess().cwd(t.dir()).succeeds();
    }
    let base = t.join("runs/default");
    for n in ["001", "002"] {
        assert_eq!(summary(&base.join(n))["outcome"], "reached", "{n}");
    }
    assert!(!base.join("003").exists());
    assert_eq!(latest(&base), "002");
    // the link resolves: the newest run is readable through it
    assert_eq!(summary(&base.join("latest"))["scenario"], "default");
}

#[test]
fn numbered_runs_in_processes_mode_and_with_problem_dumps() {
    let t = TempRun::new("demo-processes");
    let first = t.world("default").set("run.max_steps=3").quiet();
    first.succeeds();
    t.assert_clean();
    t.world("default")
        .set("run.max_steps=3")
        .arg("--dump-problems")
        .inprocess()
        .quiet()
        .succeeds();
    let base = t.join("runs/default");
    assert_eq!(summary(&base.join("001"))["mode"], "processes");
    assert_eq!(summary(&base.join("001"))["steps"], 3);
    let problems = std::fs::read_to_string(base.join("002/problems.jsonl")).unwrap();
    assert!(problems.lines().count() > 0, "problems.jsonl is empty");
    assert_eq!(latest(&base), "002");
}

#[test]
fn the_next_number_follows_the_highest_and_skips_other_names() {
    let t = TempRun::new("demo-next");
    let base = t.join("runs/default");
    std::fs::create_dir_all(base.join("007")).unwrap();
    std::fs::create_dir_all(base.join("notes")).unwrap();
    std::fs::write(base.join("007/keep.txt"), "mine\n").unwrap();
    WorldCmd::run("default")
        .set("run.max_steps=2")
        .inprocess()
        .quiet()
        .cwd(t.dir())
        .succeeds();
    assert_eq!(summary(&base.join("008"))["steps"], 2);
    assert_eq!(latest(&base), "008");
    let kept: Vec<_> = std::fs::read_dir(base.join("007")).unwrap().collect();
    assert_eq!(kept.len(), 1, "007 was written into");
}

#[test]
fn expect_exits_3_on_another_outcome_after_writing_the_run() {
    let t = TempRun::new("expect");
    let out = t.join("short-run");
    let o = WorldCmd::run("fig3-14")
        .set("run.max_steps=4")
        .arg("--expect")
        .arg("reached")
        .inprocess()
        .quiet()
        .out(&out)
        .cwd(t.dir())
        .output();
    assert_eq!(o.status.code(), Some(3), "{}", describe(&o));
    let sum = summary(&out);
    assert_eq!(sum["outcome"], "timeout");
    assert!(out.join("trajectory.csv").exists());
    let err = stderr(&o);
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 1, "{}", describe(&o));
    assert!(
        lines[0].contains("reached") && lines[0].contains("timeout"),
        "{}",
        lines[0]
    );
    // the outcome it ended with is expected: exit 0
    WorldCmd::run("fig3-14")
        .set("run.max_steps=4")
        .arg("--expect")
        .arg("timeout")
        .inprocess()
        .quiet()
        .out(t.join("as-expected"))
        .cwd(t.dir())
        .succeeds();
    // a name that is no outcome is a usage error, listing the outcomes
    let o = WorldCmd::run("fig3-14")
        .arg("--expect")
        .arg("arrived")
        .cwd(t.dir())
        .output();
    assert_eq!(o.status.code(), Some(2), "{}", describe(&o));
    assert!(stderr(&o).contains("disconnected"), "{}", describe(&o));
    assert!(!t.join("runs").exists());
}

#[test]
fn help_shows_no_backslash() {
    for args in [&["--help"][..], &["run", "--help"], &["check", "--help"]] {
        let o = WorldCmd::new(args).succeeds();
        let text = stdout(&o);
        assert!(!text.contains('\\'), "{args:?}:\n{text}");
    }
    let o = WorldCmd::new(["run", "--help"]).succeeds();
    assert!(stdout(&o).contains("--expect"));
}

#[test]
fn check_of_a_run_without_obstacles_prints_none() {
    let t = TempRun::new("check-none");
    let out = t.join("open");
    WorldCmd::run("ch2-open")
        .set("run.max_steps=3")
        .inprocess()
        .quiet()
        .out(&out)
        .cwd(t.dir())
        .succeeds();
    let o = WorldCmd::new(["check"]).arg(&out).succeeds();
    let text = stdout(&o);
    let line = text
        .lines()
        .find(|l| l.starts_with("min_obstacle_distance"))
        .unwrap_or_else(|| panic!("no obstacle line:\n{text}"));
    let words: Vec<&str> = line.split_whitespace().collect();
    assert_eq!(
        words,
        [
            "min_obstacle_distance",
            "recomputed",
            "none",
            "summary",
            "none"
        ],
        "{line}"
    );
    assert!(!text.contains("inf") && !text.contains("null"), "{text}");
}
