//! The `tether-world` command line from the outside: `--set` overrides and their errors,
//! clap's own errors, and help for every subcommand.
//!
//! Runs here are in-process and cut to a few steps (`tests/fixtures/good/short.toml`); the
//! full preset runs are in `presets.rs`.

use tether_tests::{
    assert_no_panic, assert_one_line_failure, describe, fixture, lines, stderr, stdout, summary,
    TempRun, WorldCmd,
};

/// `run short.toml --set ARG...` into a fresh folder that must not appear; returns the line.
fn failing_set(sets: &[&str]) -> String {
    let t = TempRun::new("set");
    let short = fixture("good/short.toml");
    let out = t.join("run");
    let o = sets
        .iter()
        .fold(WorldCmd::run(&short).out(&out).quiet(), |cmd, set| {
            cmd.set(set)
        })
        .cwd(t.dir())
        .output();
    let line = assert_one_line_failure(&o, &format!("--set {sets:?}"));
    assert!(!out.exists(), "--set {sets:?} left a run folder");
    assert!(line.contains("short.toml"), "names the file: {line}");
    line
}

#[test]
fn set_without_equals_or_with_an_empty_key_is_a_usage_error() {
    let t = TempRun::new("set-usage");
    for (arg, needle) in [
        ("corridor.half_width", "KEY=VALUE"),
        ("=3", "dotted path"),
        ("corridor..half_width=0.2", "dotted path"),
    ] {
        let o = WorldCmd::run("fig3-12")
            .quiet()
            .set(arg)
            .cwd(t.dir())
            .output();
        assert_eq!(o.status.code(), Some(2), "--set {arg}\n{}", describe(&o));
        let err = stderr(&o);
        assert_no_panic(&err, arg);
        let first = lines(&err)[0];
        assert!(first.contains(needle), "--set {arg}: {first}");
        assert!(first.contains("--set"), "--set {arg}: {first}");
        assert!(!t.join("runs").exists());
    }
    // `draw` parses --set the same way
    let o = WorldCmd::draw("fig3-12")
        .set("corridor.half_width")
        .cwd(t.dir())
        .output();
    assert_eq!(o.status.code(), Some(2), "{}", describe(&o));
    assert!(!t.join("initial.svg").exists());
}

#[test]
fn set_with_an_unknown_key_names_it() {
    let line = failing_set(&["corridor.bogus=1"]);
    assert!(line.contains("--set corridor.bogus"), "{line}");
    let line = failing_set(&["bogus=1"]);
    assert!(line.contains("--set bogus"), "{line}");
    let line = failing_set(&["params.d_cc=0.3"]);
    assert!(line.contains("--set params.d_cc"), "{line}");
}

#[test]
fn set_with_a_wrong_type_or_value_names_the_field() {
    let line = failing_set(&["params.d_c=x"]);
    assert!(line.contains("--set params.d_c"), "{line}");
    let line = failing_set(&["params.agents=2.5"]);
    assert!(line.contains("params.agents"), "{line}");
    let line = failing_set(&["params.los_margin=minimal"]);
    assert!(line.contains("params.los_margin"), "{line}");
    assert!(line.contains("minimal"), "{line}");
    let line = failing_set(&["corridor.half_width.x=1"]);
    assert!(line.contains("half_width"), "{line}");
    // values that parse but break an assumption are validated like the file
    let line = failing_set(&["corridor.half_width=-1"]);
    assert!(line.contains("corridor.half_width"), "{line}");
    let line = failing_set(&["params.d_c=1.5"]);
    assert!(line.contains("params.d_c"), "{line}");
    let line = failing_set(&["params.d_n=nan"]);
    assert!(line.contains("params.d_n"), "{line}");
}

#[test]
fn set_errors_blame_the_override_at_fault_not_the_last_one() {
    for sets in [
        ["params.d_c=x", "corridor.half_width=0.3"],
        ["corridor.half_width=0.3", "params.d_c=x"],
    ] {
        let line = failing_set(&sets);
        assert!(line.contains("--set params.d_c"), "{sets:?}: {line}");
        assert!(!line.contains("--set corridor"), "{sets:?}: {line}");
    }
    for sets in [
        ["corridor.bogus=1", "corridor.half_width=0.3"],
        ["corridor.half_width=0.3", "corridor.bogus=1"],
    ] {
        let line = failing_set(&sets);
        assert!(line.contains("--set corridor.bogus"), "{sets:?}: {line}");
    }
}

#[test]
fn set_overrides_the_file() {
    let t = TempRun::new("set-ok");
    let short = fixture("good/short.toml");
    let out = t.join("run");
    let o = WorldCmd::run(&short)
        .inprocess()
        .out(&out)
        .quiet()
        .set("run.max_steps=2")
        .set("params.agents=3")
        .set("params.los_margin=min")
        .set("name=\"renamed\"")
        .cwd(t.dir())
        .output();
    assert!(o.status.success(), "{}", describe(&o));
    assert!(
        stdout(&o).is_empty(),
        "--quiet prints nothing: {}",
        stdout(&o)
    );
    let sum = summary(&out);
    assert_eq!(sum["steps"], 2);
    assert_eq!(sum["outcome"], "timeout");
    assert_eq!(sum["agents"], 3);
    assert_eq!(sum["leader"], 3);
    assert_eq!(sum["scenario"], "renamed");
}

#[test]
fn clap_rejects_unknown_flags_subcommands_and_values() {
    let t = TempRun::new("clap");
    for args in [
        &["run", "fig3-12", "--bogus"][..],
        &["validate", "fig3-12", "--bogus"],
        &["draw", "fig3-12", "--bogus"],
        &["frobnicate"],
        &[],
        &["validate"],
        &["run", "fig3-12", "--update", "sideways"],
        &["run", "fig3-12", "--mode", "telepathy"],
    ] {
        let o = WorldCmd::new(args).cwd(t.dir()).output();
        assert_eq!(o.status.code(), Some(2), "{args:?}\n{}", describe(&o));
        let err = stderr(&o);
        assert_no_panic(&err, &format!("{args:?}"));
        assert!(
            err.contains("error") || err.contains("Usage"),
            "{args:?}: {err}"
        );
    }
    let o = WorldCmd::run("fig3-12")
        .arg("--bogus")
        .cwd(t.dir())
        .output();
    assert!(stderr(&o).contains("--bogus"));
    let o = WorldCmd::run("fig3-12")
        .update("sideways")
        .cwd(t.dir())
        .output();
    assert!(stderr(&o).contains("sequential"), "lists the values");
    assert!(!t.join("runs").exists());
}

#[test]
fn every_subcommand_has_help() {
    let t = TempRun::new("help");
    for args in [
        &["--help"][..],
        &["validate", "--help"],
        &["run", "--help"],
        &["draw", "--help"],
    ] {
        let o = WorldCmd::new(args).cwd(t.dir()).output();
        assert_eq!(o.status.code(), Some(0), "{args:?}\n{}", describe(&o));
        assert!(stdout(&o).contains("Usage"), "{args:?}");
    }
    let o = WorldCmd::new(["run", "--help"]).cwd(t.dir()).output();
    for flag in ["--out", "--set", "--mode", "--update", "--force", "--quiet"] {
        assert!(stdout(&o).contains(flag), "run --help lists {flag}");
    }
}

/// Output piped into a reader that is gone (`tether-world cli-reference | head -1`): the
/// command ends as it would, without a panic on the closed pipe.
#[test]
fn a_closed_standard_output_is_not_a_panic() {
    use std::io::Read;
    for args in [
        vec!["cli-reference"],
        vec!["figures", "--list"],
        vec!["validate", "fig3-13", "fig3-14"],
    ] {
        let mut cmd = WorldCmd::new(&args).command();
        cmd.stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped());
        let mut child = cmd.spawn().expect("tether-world starts");
        // the reader goes before the command can write: every write meets a closed pipe
        drop(child.stdout.take());
        let mut err = String::new();
        child
            .stderr
            .take()
            .expect("stderr")
            .read_to_string(&mut err)
            .expect("stderr read");
        let status = child.wait().expect("tether-world ends");
        assert_no_panic(&err, &format!("{args:?} into a closed pipe"));
        assert_eq!(status.code(), Some(0), "{args:?}: {err}");
    }
}
