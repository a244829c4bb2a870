//! Issue 16's traps, closed: a replay never writes into the run it reads; run names that
//! look like flags, numbers that are not numbers and sizes that are absurd are refused up
//! front by all three binaries; an unwritable `--trace` fails before the first step; the
//! events of a step come in causal order; and Ctrl-C at any moment stops the run at a step
//! boundary with outcome `interrupted`, never recording a false fault.

use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};
use tether_tests::{
    agent_cmd, assert_checks, assert_no_panic, assert_one_line_failure, bin, describe, json,
    leader_cmd, outcome, stderr, stdout, trajectory_bytes, wait_for_exit, wait_for_lines, Rng,
    TempRun, WorldCmd,
};

/// A command refused at parse time: exit code 2, no panic, and the reason in one `error:`
/// line that names `value`.
fn assert_refused(o: &Output, value: &str, context: &str) {
    assert_eq!(o.status.code(), Some(2), "{context}\n{}", describe(o));
    let err = stderr(o);
    assert_no_panic(&err, context);
    let first = err.lines().next().unwrap_or_default();
    assert!(
        first.starts_with("error: ") && first.contains(value),
        "{context}: the first line names {value:?}\n{err}"
    );
}

#[test]
fn a_replay_never_writes_into_the_run_it_replays() {
    let t = TempRun::new("selfreplay");
    // a numbered run, so that runs/ch2-open/latest points at it
    t.world("ch2-open").inprocess().quiet().succeeds();
    let runs = t.join("runs/ch2-open");
    let d = runs.join("001");
    let before = trajectory_bytes(&d);
    let spellings = [
        d.clone(),
        runs.join("latest"),
        runs.join("001/../001"),
        runs.join("./001/"),
        d.join("inner"),
        runs.clone(),
    ];
    for out in &spellings {
        for force in [false, true] {
            let mut cmd = WorldCmd::new(["replay".as_ref(), d.as_os_str()])
                .arg("--out")
                .arg(out);
            if force {
                cmd = cmd.force();
            }
            let context = format!(
                "replay {} --out {} (force {force})",
                d.display(),
                out.display()
            );
            let o = cmd.output();
            assert_eq!(o.status.code(), Some(2), "{context}\n{}", describe(&o));
            let line = assert_one_line_failure(&o, &context);
            assert!(line.contains("the run being replayed"), "{context}: {line}");
            assert!(
                !stdout(&o).contains("identical"),
                "{context}\n{}",
                describe(&o)
            );
        }
    }
    assert_eq!(
        trajectory_bytes(&d),
        before,
        "the replayed run is untouched"
    );
    assert!(!d.join("inner").exists(), "nothing was created inside it");
    // replaying through `latest` into a fresh folder still works and says identical
    let o = WorldCmd::new(["replay".as_ref(), runs.join("latest").as_os_str()])
        .arg("--out")
        .arg(t.join("again"))
        .succeeds();
    assert!(stdout(&o).starts_with("identical"), "{}", describe(&o));
}

#[test]
fn run_names_that_would_be_read_as_flags_are_refused_by_all_three_binaries() {
    for name in ["-rb", "--x"] {
        let flag = format!("--run={name}");
        let o = WorldCmd::run("ch2-open").inprocess().arg(&flag).output();
        assert_refused(&o, name, &format!("tether-world run {flag}"));
        assert!(
            stderr(&o).contains("not starting with -"),
            "{}",
            describe(&o)
        );
        let o = Command::new(bin("tether-agent"))
            .args([flag.as_str(), "--id", "1"])
            .output()
            .unwrap();
        assert_refused(&o, name, &format!("tether-agent {flag}"));
        let o = Command::new(bin("tether-leader"))
            .arg(&flag)
            .output()
            .unwrap();
        assert_refused(&o, name, &format!("tether-leader {flag}"));
    }
}

#[test]
fn every_number_flag_refuses_nan_infinities_negatives_and_absurd_sizes() {
    let started = Instant::now();
    for bad in ["NaN", "inf", "-inf", "-1", "0", "1e300"] {
        // `=`: a value with a leading `-` is otherwise read as a flag (and refused as one)
        let flag = format!("--connect-timeout={bad}");
        let o = WorldCmd::run("ch2-open").arg(&flag).output();
        assert_refused(
            &o,
            bad,
            &format!("tether-world run --connect-timeout {bad}"),
        );
        for who in ["tether-agent", "tether-leader"] {
            let mut cmd = if who == "tether-agent" {
                agent_cmd("placeholder", 1)
            } else {
                leader_cmd("placeholder")
            };
            let o = cmd.arg(&flag).output().unwrap();
            assert_refused(&o, bad, &format!("{who} --connect-timeout {bad}"));
        }
    }
    let world_cases: &[(&[&str], &str)] = &[
        (&["run", "--deadline-ms", "0"], "0"),
        (&["run", "--deadline-ms=-5"], "-5"),
        (&["run", "--deadline-ms", "99999999999"], "99999999999"),
        (&["run", "--stall", "2@5:NaN"], "NaN"),
        (&["run", "--stall", "2@5:1e9"], "1e9"),
        (&["run", "--kill", "2@-1"], "-1"),
        (&["run", "--kill", "2@1000000000000"], "1000000000000"),
        (&["run", "--chaos", "7:NaN"], "NaN"),
        (&["run", "--chaos", "7:inf"], "inf"),
        (&["run", "--chaos=7:-0.5"], "-0.5"),
        (&["bench", "--agents", "5,100000"], "100000"),
        (&["bench", "--steps", "0"], "0"),
        (&["bench", "--steps", "1e12"], "1e12"),
    ];
    for (args, value) in world_cases {
        let o = WorldCmd::new(*args).output();
        assert_refused(&o, value, &format!("tether-world {}", args.join(" ")));
    }
    assert!(
        started.elapsed() < Duration::from_secs(30),
        "refused at once"
    );
}

#[test]
fn absurd_sizes_are_refused_at_once_naming_the_cap() {
    for (set, cap) in [
        ("params.agents=1000000", "10000"),
        ("run.max_steps=1000000000000", "100000000"),
    ] {
        let started = Instant::now();
        let o = WorldCmd::run("ch2-open").inprocess().set(set).output();
        let line = assert_one_line_failure(&o, set);
        assert!(line.contains(cap) && line.contains("cap"), "{set}: {line}");
        assert!(
            started.elapsed() < Duration::from_secs(10),
            "{set}: refused at once"
        );
    }
}

/// A scenario file of ch2-open's kind whose path has `turns` turns.
fn many_turns(dir: &Path, turns: usize) -> std::path::PathBuf {
    let list: Vec<String> = (0..turns)
        .map(|k| {
            format!(
                "{{ angle = {}, length = 0.5 }}",
                if k % 2 == 0 { 30 } else { -30 }
            )
        })
        .collect();
    let text = format!(
        "preset = \"chapter2\"\n[params]\nleader_speed = 0.1\n[formation]\nkind = \"line\"\n\
         [corridor]\nwalls = false\nfirst_length = 3.0\nturns = [{}]\n",
        list.join(", ")
    );
    let path = dir.join(format!("turns-{turns}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn a_scenario_too_long_for_the_configuration_message_is_refused_before_it_starts() {
    let t = TempRun::new("longpath");
    let long = many_turns(t.dir(), 2000);
    let o = WorldCmd::validate([&long]).output();
    assert_eq!(o.status.code(), Some(1), "{}", describe(&o));
    let out = stdout(&o);
    assert!(
        out.starts_with("error ")
            && out.contains("at most 65536")
            && out.contains("processes mode"),
        "{out}"
    );
    let started = Instant::now();
    let o = t
        .world(long.to_str().unwrap())
        .out(t.join("run"))
        .quiet()
        .output();
    let line = assert_one_line_failure(&o, "run of 2000 turns");
    assert!(line.contains("at most 65536"), "{line}");
    assert!(
        started.elapsed() < Duration::from_secs(5),
        "refused before it starts"
    );
    assert!(!t.join("run/trajectory.csv").exists());
    // in-process the same scenario is fine: the message is processes mode's limit alone
    let short = many_turns(t.dir(), 20);
    WorldCmd::validate([&short]).succeeds();
}

#[test]
fn an_unwritable_trace_fails_before_the_first_step_and_a_rerun_is_not_refused() {
    let t = TempRun::new("badtrace");
    let out = t.join("run");
    let o = t
        .world("ch2-open")
        .inprocess()
        .out(&out)
        .quiet()
        .args(["--trace", "/nonexistent-tether-dir/trace.json"])
        .output();
    assert_eq!(o.status.code(), Some(2), "{}", describe(&o));
    let line = assert_one_line_failure(&o, "unwritable --trace");
    assert!(
        line.contains("--trace /nonexistent-tether-dir/trace.json"),
        "{line}"
    );
    assert!(!out.join("trajectory.csv").exists(), "no step was run");
    assert!(!out.join("world.json").exists(), "nothing half-written");
    let trace = t.join("trace.json");
    t.world("ch2-open")
        .inprocess()
        .out(&out)
        .quiet()
        .arg("--trace")
        .arg(&trace)
        .succeeds();
    assert!(trace.exists());
}

#[test]
fn the_injected_kill_comes_before_the_fault_it_causes() {
    let t = TempRun::new("causal");
    let out = t.join("run");
    t.world("ch2-open")
        .out(&out)
        .deadline_ms(300)
        .quiet()
        .args(["--kill", "2@5"])
        .succeeds();
    let text = std::fs::read_to_string(out.join("events.jsonl")).unwrap();
    let events: Vec<serde_json::Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let at = |kind: &str| {
        events
            .iter()
            .position(|e| e["kind"] == kind && e["step"] == 5 && e["agent"] == 2)
            .unwrap_or_else(|| panic!("no {kind} of agent 2 at step 5 in\n{text}"))
    };
    assert!(
        at("injected") < at("fault"),
        "injected, then fault:\n{text}"
    );
    assert_checks(&out);
}

#[test]
fn ctrl_c_at_random_moments_never_records_a_fault_and_always_ends_interrupted() {
    // ch2-open with a slow leader: some 2,300 steps (then a collision) of well under 1 ms as processes, so that a
    // signal at a random moment of its first 0.3 s (some 750 steps) lands inside a step, in any of its stages
    let mut rng = Rng::seeded(16);
    for k in 0..20 {
        let t = TempRun::new(&format!("sigint{k}"));
        let out = t.join("run");
        let mut w = t
            .world("ch2-open")
            .set("params.leader_speed=0.002")
            .out(&out)
            .quiet()
            .stderr(Stdio::piped())
            .spawn();
        wait_for_lines(&out, 2);
        std::thread::sleep(Duration::from_micros(rng.below(300_000) as u64));
        // SAFETY: sending SIGINT to our own child.
        unsafe { libc::kill(w.id() as libc::pid_t, libc::SIGINT) };
        let status = wait_for_exit(&mut w, Duration::from_secs(15)).expect("the world stops");
        let err = {
            use std::io::Read;
            let mut s = String::new();
            w.stderr.take().unwrap().read_to_string(&mut s).unwrap();
            s
        };
        assert_eq!(status.code(), Some(130), "moment {k}: {status:?}\n{err}");
        assert_eq!(outcome(&out), "interrupted", "moment {k}");
        let summary = json(&out.join("summary.json"));
        assert_eq!(
            summary["faults"].as_array().map(Vec::len),
            Some(0),
            "moment {k}: no fault recorded: {summary}"
        );
        let events = std::fs::read_to_string(out.join("events.jsonl")).unwrap();
        assert!(!events.contains("\"fault\""), "moment {k}:\n{events}");
        assert!(!events.contains("Interrupt"), "moment {k}:\n{events}");
        assert_checks(&out);
        drop(t);
    }
}
