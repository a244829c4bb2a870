//! Run folders: every file a run writes, the default folder, and the protection of a folder
//! that already holds a run (refused without `--force`, left untouched) or cannot be written.

use std::path::Path;
use tether_tests::{
    assert_one_line_failure, describe, fixture, s, stdout, summary, TempRun, WorldCmd,
};

const RUN_FILES: [&str; 9] = [
    "world.json",
    "trajectory.csv",
    "timing.csv",
    "events.jsonl",
    "summary.json",
    "snapshots.svg",
    "fiedler.svg",
    "inputs.svg",
    "viewer.html",
];

/// `run short.toml --mode inprocess --out OUT --quiet`, started in the folder of `t`.
fn short_run(t: &TempRun, out: &Path) -> WorldCmd {
    WorldCmd::run(fixture("good/short.toml"))
        .inprocess()
        .out(out)
        .quiet()
        .cwd(t.dir())
}

/// Name and contents of every file in `dir`.
fn snapshot(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut files: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let p = e.unwrap().path();
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read(&p).unwrap(),
            )
        })
        .collect();
    files.sort();
    files
}

#[test]
fn a_run_writes_every_file_of_its_folder() {
    let t = TempRun::new("folder");
    let out = t.join("nested/deeper/run");
    short_run(&t, &out).succeeds();
    let mut names: Vec<String> = snapshot(&out).into_iter().map(|f| f.0).collect();
    names.sort();
    let mut expected: Vec<String> = RUN_FILES.iter().map(|f| f.to_string()).collect();
    expected.sort();
    assert_eq!(
        names, expected,
        "no stray files (e.g. the write probe) either"
    );
    let sum = summary(&out);
    assert_eq!(sum["outcome"], "timeout");
    assert_eq!(sum["steps"], 3);
}

#[test]
fn a_run_without_out_goes_to_a_new_numbered_folder_of_runs_name() {
    let t = TempRun::new("default-out");
    let short = fixture("good/short.toml");
    // an old run folder at `runs/short` itself is left alone: runs go into new folders in it
    let base = t.join("runs/short");
    std::fs::create_dir_all(&base).unwrap();
    std::fs::write(base.join("summary.json"), "{\"marker\": true}\n").unwrap();
    let o = WorldCmd::run(&short).inprocess().cwd(t.dir()).output();
    assert!(o.status.success(), "{}", describe(&o));
    let dir = base.join("001");
    assert_eq!(summary(&dir)["scenario"], "short");
    assert_eq!(
        std::fs::read_to_string(base.join("summary.json")).unwrap(),
        "{\"marker\": true}\n"
    );
    // without --quiet the closing line names the folder
    assert!(stdout(&o).contains("runs/short/001"), "{}", describe(&o));
}

#[test]
fn a_default_folder_that_cannot_be_made_is_named_in_one_line() {
    let t = TempRun::new("default-blocked");
    // `runs` is a file, so `runs/short` cannot be made
    std::fs::write(t.join("runs"), "not a folder\n").unwrap();
    let o = WorldCmd::run(fixture("good/short.toml"))
        .inprocess()
        .quiet()
        .cwd(t.dir())
        .output();
    let line = assert_one_line_failure(&o, "run with runs/ a file");
    assert_eq!(o.status.code(), Some(2), "{}", describe(&o));
    assert!(line.contains("runs/short"), "names the folder: {line}");
}

#[test]
fn an_occupied_run_folder_is_refused_without_force_and_left_untouched() {
    let t = TempRun::new("occupied");
    let out = t.join("run");
    short_run(&t, &out).succeeds();
    std::fs::write(out.join("summary.json"), "{\"marker\": true}\n").unwrap();
    let before = snapshot(&out);

    // a run that would differ, so that any write would show
    let o = short_run(&t, &out).set("run.max_steps=1").output();
    let line = assert_one_line_failure(&o, "run into an occupied folder");
    assert!(line.contains("--force"), "{line}");
    assert!(line.contains(s(&out)), "names the folder: {line}");
    assert_eq!(snapshot(&out), before, "the folder was touched");

    short_run(&t, &out)
        .set("run.max_steps=1")
        .force()
        .succeeds();
    let sum = summary(&out);
    assert_eq!(sum["steps"], 1);
    assert_eq!(sum["outcome"], "timeout");
}

#[test]
fn any_one_record_file_marks_a_folder_as_occupied() {
    let t = TempRun::new("one-file");
    for file in ["trajectory.csv", "summary.json", "events.jsonl"] {
        let out = t.join(format!("holds-{file}"));
        std::fs::create_dir_all(&out).unwrap();
        std::fs::write(out.join(file), "keep me\n").unwrap();
        let o = short_run(&t, &out).output();
        let line = assert_one_line_failure(&o, file);
        assert!(line.contains("--force"), "{line}");
        assert_eq!(
            snapshot(&out),
            vec![(file.to_string(), b"keep me\n".to_vec())]
        );
    }
}

#[test]
fn an_existing_folder_without_a_run_is_used_and_other_files_are_kept() {
    let t = TempRun::new("empty-folder");
    let out = t.join("run");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("notes.txt"), "mine\n").unwrap();
    short_run(&t, &out).succeeds();
    assert_eq!(std::fs::read(out.join("notes.txt")).unwrap(), b"mine\n");
    assert_eq!(summary(&out)["steps"], 3);
}

#[test]
fn an_unwritable_run_folder_fails_cleanly() {
    let t = TempRun::new("unwritable");
    let blocker = t.join("blocker");
    std::fs::write(&blocker, "a regular file\n").unwrap();
    for out in [blocker.join("run"), blocker.clone()] {
        for force in [false, true] {
            let cmd = short_run(&t, &out);
            let o = if force { cmd.force() } else { cmd }.output();
            let context = format!("run --out {} (force {force})", out.display());
            let line = assert_one_line_failure(&o, &context);
            assert!(line.contains("blocker"), "{context}: {line}");
        }
    }
    assert_eq!(std::fs::read(&blocker).unwrap(), b"a regular file\n");
    assert_eq!(snapshot(t.dir()).len(), 1);
}

#[test]
fn a_preset_name_wins_over_a_folder_of_that_name_and_dot_slash_picks_the_folder() {
    let t = TempRun::new("shadow");
    std::fs::create_dir_all(t.join("fig3-14")).unwrap();
    let o = WorldCmd::validate(["fig3-14"]).cwd(t.dir()).succeeds();
    assert!(
        stdout(&o).starts_with("ok fig3-14: 5 agents"),
        "the preset, not the folder: {}",
        describe(&o)
    );
    let o = WorldCmd::validate(["./fig3-14"]).cwd(t.dir()).output();
    assert_eq!(o.status.code(), Some(1), "{}", describe(&o));
    assert!(
        stdout(&o).starts_with("error ./fig3-14: cannot read"),
        "the folder, named as given: {}",
        describe(&o)
    );
}

#[test]
fn world_json_and_problems_jsonl_hold_the_c1_in_force_and_its_rule() {
    let t = TempRun::new("c1");
    let out = t.join("r");
    WorldCmd::run("fig3-12")
        .inprocess()
        .set("preset=\"chapter3-balanced\"")
        .set("run.max_steps=2")
        .arg("--dump-problems")
        .out(&out)
        .quiet()
        .succeeds();
    let world = tether_tests::json(&out.join("world.json"));
    assert_eq!(
        world["params"]["c1"], "rule",
        "the scenario's own word stays"
    );
    let value = world["c1"]["value"].as_f64().unwrap();
    assert!((value - 156.25).abs() < 1e-9, "{}", world["c1"]);
    assert_eq!(
        world["c1"]["rule"],
        "1/((N-1)(D_r - D_c)^n) = 1/((5-1)(0.5-0.3)^4)"
    );
    let problems = std::fs::read_to_string(out.join("problems.jsonl")).unwrap();
    let lines: Vec<serde_json::Value> = problems
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert!(!lines.is_empty());
    for l in &lines {
        assert_eq!(l["c1"], world["c1"], "every problem states the same gain");
    }
    // a number is stated as it is, with no rule
    let out = t.join("n");
    short_run(&t, &out).succeeds();
    let world = tether_tests::json(&out.join("world.json"));
    assert_eq!(world["c1"]["value"], world["params"]["c1"]);
    assert!(world["c1"].get("rule").is_none());
}

/// A node of `kind` made at `path` by the test itself: a FIFO, or (as root only) a
/// character device like /dev/null; `None` (with the reason printed) when it cannot be made.
fn node(path: &Path, char_device: bool) -> Option<()> {
    let c = std::ffi::CString::new(path.as_os_str().as_encoded_bytes()).unwrap();
    // SAFETY: mkfifo/mknod on a NUL-terminated path of the test's own folder.
    let rc = unsafe {
        if char_device {
            libc::mknod(c.as_ptr(), libc::S_IFCHR | 0o666, libc::makedev(1, 3))
        } else {
            libc::mkfifo(c.as_ptr(), 0o644)
        }
    };
    if rc != 0 {
        eprintln!(
            "skipped a {}: cannot make one here ({}; a character device needs root)",
            if char_device {
                "character device"
            } else {
                "FIFO"
            },
            std::io::Error::last_os_error()
        );
        return None;
    }
    Some(())
}

#[test]
fn an_output_that_is_a_device_or_a_fifo_is_refused_and_never_touched() {
    use std::os::unix::fs::FileTypeExt;
    let t = TempRun::new("nodes");
    for (name, char_device, kind) in [
        ("fifo", false, "a FIFO"),
        ("null", true, "a character device"),
    ] {
        let path = t.join(name);
        if node(&path, char_device).is_none() {
            continue;
        }
        let still = || {
            let ft = std::fs::symlink_metadata(&path)
                .expect("the node stays")
                .file_type();
            if char_device {
                ft.is_char_device()
            } else {
                ft.is_fifo()
            }
        };
        // --mcap: refused before the first step, nothing written
        let out = t.join(format!("run-{name}"));
        let o = short_run(&t, &out).args(["--mcap"]).arg(&path).output();
        let e = assert_one_line_failure(&o, "--mcap onto a node");
        assert!(e.contains(&format!("is {kind}, not a regular file")), "{e}");
        assert!(!out.exists(), "no run folder");
        assert!(still(), "--mcap: {kind} stays");
        // --trace, the same
        let o = short_run(&t, &out).args(["--trace"]).arg(&path).output();
        let e = assert_one_line_failure(&o, "--trace onto a node");
        assert!(e.contains(kind), "{e}");
        assert!(still(), "--trace: {kind} stays");
        // export onto it
        let done = t.join("done");
        if !done.exists() {
            short_run(&t, &done).succeeds();
        }
        let o = WorldCmd::new(["export"])
            .arg(&done)
            .arg("--mcap")
            .arg(&path)
            .output();
        let e = assert_one_line_failure(&o, "export onto a node");
        assert!(e.contains(kind), "{e}");
        assert!(still(), "export: {kind} stays");
        // --out a node: not a folder
        let o = short_run(&t, &path).output();
        let e = assert_one_line_failure(&o, "--out a node");
        assert!(e.contains(&format!("is {kind}, not a folder")), "{e}");
        assert!(still(), "--out: {kind} stays");
    }
}

#[test]
fn trace_and_mcap_may_not_name_a_file_of_the_run_folder() {
    let t = TempRun::new("inside");
    let out = t.join("run");
    short_run(&t, &out).succeeds();
    let before = std::fs::read(out.join("trajectory.csv")).unwrap();
    for flag in ["--trace", "--mcap"] {
        let o = short_run(&t, &out)
            .force()
            .arg(flag)
            .arg(out.join("trajectory.csv"))
            .output();
        let e = assert_one_line_failure(&o, flag);
        assert!(e.contains("inside the run folder"), "{e}");
        assert_eq!(
            std::fs::read(out.join("trajectory.csv")).unwrap(),
            before,
            "{flag}"
        );
    }
    let o = WorldCmd::new(["check"]).arg(&out).succeeds();
    assert!(stdout(&o).contains("ok:"), "{}", describe(&o));
}

#[test]
fn a_scenario_name_that_would_lead_out_of_runs_is_refused() {
    let t = TempRun::new("names");
    for bad in ["../escape", "/tmp/abs", "a b", "..", ""] {
        let o = WorldCmd::run(fixture("good/short.toml"))
            .inprocess()
            .quiet()
            .set(&format!("name={bad:?}"))
            .cwd(t.dir())
            .output();
        let e = assert_one_line_failure(&o, bad);
        assert!(
            e.contains("name: ") && e.contains("letters, digits, - and _"),
            "{bad}: {e}"
        );
    }
    assert!(!t.join("runs").exists() && !t.dir().parent().unwrap().join("escape").exists());
}
