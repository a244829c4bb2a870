//! `tether-world validate` on the shipped scenarios and on every bad fixture, and `run` and
//! `draw` refusing the same bad files with a one-line error that names the file and field.

use std::path::PathBuf;
use tether_tests::{
    assert_no_panic, assert_one_line_failure, counts, describe, fixture, lines, s, stderr, stdout,
    workspace_root, TempRun, WorldCmd, PRESETS,
};

/// Every bad fixture under `tests/fixtures/bad/`, with what its one-line error must contain
/// (besides the file name): the offending field, and the value or the line where useful.
const BAD: &[(&str, &[&str])] = &[
    (
        "unknown-key.toml",
        &["bad/unknown-key.toml:5:", "corridor", "bogus"],
    ),
    ("unknown-param.toml", &["bad/unknown-param.toml:7:", "d_cc"]),
    ("unknown-top-level.toml", &["colour"]),
    ("unknown-table.toml", &["obstacles"]),
    (
        "wrong-type.toml",
        &["bad/wrong-type.toml:3:", "first_length", "one"],
    ),
    ("wrong-type-param.toml", &["agents", "2.5"]),
    ("wrong-type-turn.toml", &["turns", "angle", "steep"]),
    ("unknown-preset.toml", &["preset", "chapter9"]),
    ("unknown-formation.toml", &["kind", "circle"]),
    ("negative-width.toml", &["half_width", "-0.2"]),
    ("zero-width.toml", &["half_width", "d_o"]),
    // an ordering error, with the line of the field the file writes
    (
        "dc-above-dn.toml",
        &["bad/dc-above-dn.toml:7:", "d_c", "1.5"],
    ),
    ("nan-width.toml", &["half_width", "nan"]),
    ("inf-length.toml", &["first_length", "inf"]),
    ("inf-speed.toml", &["leader_speed", "inf"]),
    ("nan-param.toml", &["d_n", "nan"]),
    ("nan-position.toml", &["positions[1]"]),
    ("malformed.toml", &["bad/malformed.toml:2:"]),
    ("malformed-value.toml", &["bad/malformed-value.toml:3:"]),
    ("missing-corridor.toml", &["corridor", "missing"]),
    ("missing-first-length.toml", &["first_length", "missing"]),
    ("missing-half-width.toml", &["half_width", "missing"]),
    ("missing-positions.toml", &["positions", "missing"]),
    ("too-few-agents.toml", &["agents", "1"]),
    ("position-count.toml", &["positions", "2", "3"]),
    (
        "formation-collision.toml",
        &["formation", "agents 1 and 2", "d_c"],
    ),
    ("formation-obstacle.toml", &["formation", "agent 2", "d_o"]),
    ("formation-disconnected.toml", &["formation", "connected"]),
    ("spacing-gaps.toml", &["obstacle_spacing", "0.2"]),
    (
        "turn-angle.toml",
        &["bad/turn-angle.toml:5:", "turns[0].angle", "200"],
    ),
    (
        "turn-170.toml",
        &[
            "bad/turn-170.toml:10:",
            "corridor.turns[1]:",
            "angle = 170",
            "cross the path",
        ],
    ),
    (
        "turn-spiral.toml",
        &[
            "bad/turn-spiral.toml:9:",
            "corridor.turns[2]:",
            "cross the path",
        ],
    ),
    ("max-steps-zero.toml", &["max_steps"]),
    ("line-spacing.toml", &["formation.spacing", "1.5"]),
];

fn bad(name: &str) -> PathBuf {
    fixture(&format!("bad/{name}"))
}

fn assert_mentions(line: &str, needles: &[&str], context: &str) {
    let lower = line.to_lowercase();
    for n in needles {
        assert!(
            lower.contains(&n.to_lowercase()),
            "{context}: the message should mention {n:?}: {line}"
        );
    }
}

/// The files of `world/scenarios/`, sorted.
fn shipped() -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> =
        std::fs::read_dir(workspace_root().join("world").join("scenarios"))
            .expect("world/scenarios")
            .map(|e| e.expect("dir entry").path())
            .filter(|p| p.extension().is_some_and(|e| e == "toml"))
            .collect();
    files.sort();
    files
}

#[test]
fn validate_accepts_every_shipped_scenario() {
    let t = TempRun::new("validate-shipped");
    let files = shipped();
    let mut stems: Vec<String> = files
        .iter()
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    stems.sort();
    let mut presets: Vec<String> = PRESETS.iter().map(|p| p.to_string()).collect();
    presets.sort();
    assert_eq!(stems, presets, "world/scenarios/*.toml and the preset list");
    let o = WorldCmd::validate(&files).cwd(t.dir()).output();
    assert_eq!(o.status.code(), Some(0), "{}", describe(&o));
    let out = stdout(&o);
    let l = lines(&out);
    assert_eq!(l.len(), files.len(), "one line per file\n{}", describe(&o));
    for (line, file) in l.iter().zip(&files) {
        assert!(
            line.starts_with(&format!("ok {}", file.display())),
            "{line}"
        );
    }
    assert_no_panic(&stderr(&o), "validate");
}

#[test]
fn validate_accepts_preset_names_and_good_fixtures() {
    let t = TempRun::new("validate-names");
    let given = fixture("good/given-ok.toml");
    let short = fixture("good/short.toml");
    let o = WorldCmd::validate(PRESETS)
        .args([&given, &short])
        .cwd(t.dir())
        .output();
    assert_eq!(o.status.code(), Some(0), "{}", describe(&o));
    assert_eq!(lines(&stdout(&o)).len(), PRESETS.len() + 2);
    assert_eq!(counts(s(&given)).0, 3);
}

#[test]
fn every_bad_fixture_has_an_expectation() {
    let mut on_disk: Vec<String> = std::fs::read_dir(fixture("bad"))
        .expect("tests/fixtures/bad")
        .map(|e| {
            e.expect("dir entry")
                .file_name()
                .to_string_lossy()
                .into_owned()
        })
        .collect();
    on_disk.sort();
    let mut listed: Vec<String> = BAD.iter().map(|b| b.0.to_string()).collect();
    listed.sort();
    assert_eq!(on_disk, listed);
}

#[test]
fn validate_rejects_each_bad_file_with_one_line_naming_file_and_field() {
    let t = TempRun::new("validate-bad");
    for (name, needles) in BAD {
        let path = bad(name);
        let o = WorldCmd::validate([&path]).cwd(t.dir()).output();
        let context = format!("validate {name}");
        assert_eq!(o.status.code(), Some(1), "{context}\n{}", describe(&o));
        // validate reports on stdout, one line per file; nothing else may be printed
        let all = format!("{}{}", stdout(&o), stderr(&o));
        assert_no_panic(&all, &context);
        let l = lines(&all);
        assert_eq!(l.len(), 1, "{context}: one line\n{}", describe(&o));
        assert!(l[0].starts_with("error "), "{context}: {}", l[0]);
        assert_mentions(l[0], &[name], &context);
        assert_mentions(l[0], needles, &context);
    }
}

#[test]
fn run_and_draw_reject_each_bad_file_and_leave_nothing_behind() {
    let t = TempRun::new("run-bad");
    for (name, needles) in BAD {
        let path = bad(name);
        let out = t.join(format!("run-{name}"));
        let o = WorldCmd::run(&path).out(&out).quiet().cwd(t.dir()).output();
        let context = format!("run {name}");
        let line = assert_one_line_failure(&o, &context);
        assert_mentions(&line, &[name], &context);
        assert_mentions(&line, needles, &context);
        assert!(!out.exists(), "{context}: left {} behind", out.display());

        let svg = t.join(format!("draw-{name}.svg"));
        let o = WorldCmd::draw(&path).out(&svg).cwd(t.dir()).output();
        let context = format!("draw {name}");
        let line = assert_one_line_failure(&o, &context);
        assert_mentions(&line, &[name], &context);
        assert!(!svg.exists(), "{context}: wrote {}", svg.display());
    }
    // nothing else appeared either (no default `runs/` folder, no `initial.svg`)
    let left: Vec<_> = std::fs::read_dir(t.dir()).unwrap().collect();
    assert!(left.is_empty(), "{left:?}");
}

#[test]
fn validate_reports_every_file_and_fails_if_any_is_bad() {
    let t = TempRun::new("validate-mixed");
    let good = fixture("good/given-ok.toml");
    let (b1, b2) = (bad("negative-width.toml"), bad("unknown-key.toml"));
    let o = WorldCmd::validate([&b1, &good, &b2]).cwd(t.dir()).output();
    assert_eq!(o.status.code(), Some(1), "{}", describe(&o));
    let out = stdout(&o);
    let l = lines(&out);
    assert_eq!(l.len(), 3, "{}", describe(&o));
    assert!(l[0].starts_with("error ") && l[0].contains("negative-width.toml"));
    assert!(l[1].starts_with("ok ") && l[1].contains("given-ok.toml"));
    assert!(l[2].starts_with("error ") && l[2].contains("unknown-key.toml"));
}

#[test]
fn missing_file_and_unknown_preset_fail_cleanly() {
    let t = TempRun::new("missing");
    let missing = t.join("no-such-file.toml");
    let o = WorldCmd::validate([&missing]).cwd(t.dir()).output();
    assert_eq!(o.status.code(), Some(1), "{}", describe(&o));
    let out = stdout(&o);
    assert_eq!(lines(&out).len(), 1, "{}", describe(&o));
    assert!(out.contains("no-such-file.toml"), "{out}");

    let o = WorldCmd::run(&missing).quiet().cwd(t.dir()).output();
    let line = assert_one_line_failure(&o, "run of a missing file");
    assert!(line.contains("no-such-file.toml"), "{line}");

    let o = WorldCmd::run("fig3-99").quiet().cwd(t.dir()).output();
    let line = assert_one_line_failure(&o, "run of an unknown preset");
    assert!(line.contains("fig3-99"), "{line}");
    assert!(line.contains("fig3-12"), "the presets are listed: {line}");
    assert!(!t.join("runs").exists());
}

#[test]
fn a_90_degree_turn_validates_and_a_170_degree_one_is_refused_by_run_too() {
    let t = TempRun::new("validate-turns");
    let good = fixture("good/turn-90.toml");
    let o = WorldCmd::validate([&good]).cwd(t.dir()).output();
    assert_eq!(o.status.code(), Some(0), "{}", describe(&o));
    assert!(stdout(&o).starts_with("ok "), "{}", describe(&o));
    // the same corridor turned further: refused, naming the turn, the angle and the line
    let out = t.join("run-170");
    let o = WorldCmd::run(bad("turn-170.toml"))
        .out(&out)
        .quiet()
        .cwd(t.dir())
        .output();
    assert_eq!(o.status.code(), Some(2), "{}", describe(&o));
    let line = assert_one_line_failure(&o, "run turn-170");
    assert_mentions(
        &line,
        &["turn-170.toml:10:", "corridor.turns[1]", "170"],
        "run",
    );
    assert!(!out.exists());
}

#[test]
fn every_case_of_the_shipped_sweeps_validates() {
    use tether_world::study::sweep;
    let dir = workspace_root().join("world").join("sweeps");
    let mut total = 0;
    for entry in std::fs::read_dir(&dir).expect("world/sweeps") {
        let path = entry.expect("dir entry").path();
        let file = sweep::read(&path).unwrap_or_else(|e| panic!("{e}"));
        let cases =
            sweep::cases(&file, &path.display().to_string()).unwrap_or_else(|e| panic!("{e}"));
        assert!(!cases.is_empty(), "{}", path.display());
        for case in &cases {
            let scenario = sweep::scenario_of(case, &file).unwrap_or_else(|e| panic!("{e}"));
            assert!(!scenario.obstacles.is_empty(), "{}", scenario.name);
        }
        total += cases.len();
    }
    assert!(total >= 900, "{total} cases");
}

#[test]
fn a_field_error_has_the_line_the_file_writes_and_none_for_a_set_value() {
    use tether_world::scenario::{load_str, parse_override};
    let text = std::fs::read_to_string(fixture("good/turn-90.toml")).expect("fixture");
    let sharp = text.replace("angle = 90", "angle = 170");
    let e = load_str(&sharp, "t.toml", "t", &[])
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("t.toml:6: corridor.turns[0]: angle = 170"),
        "{e}"
    );
    // the same turn from --set: the file's line 6 does not hold it
    let o = parse_override("corridor.turns=[{angle=170}]").expect("override");
    let e = load_str(&text, "t.toml", "t", &[o])
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("t.toml: corridor.turns[0]: angle = 170"),
        "{e}"
    );
    // an ordering error written as a dotted key at the top level
    let order = format!("params.d_r = 0.2\n{text}");
    let e = load_str(&order, "t.toml", "t", &[])
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("t.toml:1: params.d_c:"), "{e}");
}

#[test]
fn a_device_a_fifo_or_a_huge_file_is_refused_at_once_as_scenario_or_sweep() {
    let t = TempRun::new("inputs");
    let fifo = t.join("scenario.toml");
    let c = std::ffi::CString::new(fifo.as_os_str().as_encoded_bytes()).unwrap();
    // SAFETY: mkfifo on a NUL-terminated path of the test's own folder.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o644) }, 0);
    let huge = t.join("huge.toml");
    std::fs::write(&huge, vec![b'#'; (4 << 20) + 1]).unwrap();
    let cases = [
        (
            "/dev/zero".to_string(),
            "is a character device, not a regular file",
        ),
        (fifo.display().to_string(), "is a FIFO, not a regular file"),
        (huge.display().to_string(), "more than 4194304 bytes"),
    ];
    for (file, why) in &cases {
        // (a FIFO would block a reader and /dev/zero never end one: each is refused unread)
        let o = WorldCmd::validate([file]).output();
        assert_eq!(o.status.code(), Some(1), "{}", describe(&o));
        let out = stdout(&o);
        assert!(
            out.starts_with("error ") && out.contains(why),
            "{file}: {out}"
        );
        let o = WorldCmd::run(file)
            .inprocess()
            .quiet()
            .cwd(t.dir())
            .output();
        let e = assert_one_line_failure(&o, file);
        assert!(e.contains(why), "run {file}: {e}");
        let o = WorldCmd::new(["sweep"])
            .arg(file)
            .args(["--out"])
            .arg(t.join("sw"))
            .output();
        let e = assert_one_line_failure(&o, file);
        assert!(e.contains(why), "sweep {file}: {e}");
    }
}

#[test]
fn a_sweep_over_the_cap_of_cases_is_refused_before_any_case_is_made() {
    let t = TempRun::new("bigsweep");
    let file = t.join("big.toml");
    // 100 x 100 x 100 = 10^6 cases
    let axis = |name: &str| {
        let values: Vec<String> = (0..100)
            .map(|k| format!("{}", 0.2 + k as f64 * 1e-4))
            .collect();
        format!(
            "[[axis]]\nname = \"{name}\"\nkey = \"corridor.half_width\"\nvalues = [{}]\n",
            values.join(", ")
        )
    };
    std::fs::write(
        &file,
        format!(
            "base = \"fig3-13\"\n{}{}{}",
            axis("a"),
            axis("b"),
            axis("c")
        ),
    )
    .unwrap();
    let started = std::time::Instant::now();
    let o = WorldCmd::validate([&file]).output();
    assert_eq!(o.status.code(), Some(1), "{}", describe(&o));
    assert!(
        stdout(&o).contains("more than 100000 cases, the most a sweep may have"),
        "{}",
        describe(&o)
    );
    eprintln!("a sweep of 10^6 cases refused in {:?}", started.elapsed());
}

#[test]
fn solver_settings_out_of_range_are_refused_naming_the_setting() {
    let t = TempRun::new("settings");
    let dump = t.join("problems.jsonl");
    std::fs::write(&dump, "").unwrap();
    for (json, field) in [
        (r#"{"trust_radius":-1}"#, "solver.trust_radius = -1"),
        (r#"{"max_iterations":0}"#, "solver.max_iterations = 0"),
        (
            r#"{"clarabel_tolerance":2}"#,
            "solver.clarabel_tolerance = 2",
        ),
    ] {
        for flag in ["--settings", "--baseline"] {
            let o = WorldCmd::new(["resolve"])
                .arg(&dump)
                .args([flag, json])
                .output();
            // a usage error, as every flag's bad value is
            assert_eq!(o.status.code(), Some(2), "{}", describe(&o));
            let e = stderr(&o);
            assert!(e.contains(field), "{flag} {json}: {e}");
            assert_no_panic(&e, json);
        }
    }
}

#[test]
fn a_horizon_past_its_cap_is_refused_before_anything_is_allocated() {
    let o = WorldCmd::validate(["fig3-13"]).output();
    assert!(o.status.success());
    let o = WorldCmd::run("fig3-13")
        .inprocess()
        .quiet()
        .set("params.horizon=4294967297")
        .output();
    let e = assert_one_line_failure(&o, "horizon");
    assert!(
        e.contains("params.horizon = 4294967297 must be from 1 to 20"),
        "{e}"
    );
}
