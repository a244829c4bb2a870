//! `tether-world resolve`: a dump made by this build and solved again by it is not worse on
//! any problem, the other settings of `--baseline` are compared on the same problems, and a
//! bad line is a clear error naming the file and the line.

use tether_tests::{assert_one_line_failure, describe, stderr, stdout, TempRun, WorldCmd};

/// A fig3-13 run of `steps` steps in `update` mode with its problems dumped; the dump's path.
fn dump(t: &TempRun, update: &str, steps: u64) -> std::path::PathBuf {
    let out = t.join(update);
    WorldCmd::run("fig3-13")
        .set(&format!("run.max_steps={steps}"))
        .arg("--dump-problems")
        .update(update)
        .inprocess()
        .quiet()
        .out(&out)
        .succeeds();
    out.join("problems.jsonl")
}

fn resolve(args: &[&str]) -> serde_json::Value {
    let o = WorldCmd::new(["resolve"])
        .args(args)
        .arg("--json")
        .succeeds();
    serde_json::from_str(&stdout(&o)).unwrap_or_else(|e| panic!("{e}: {}", describe(&o)))
}

#[test]
fn the_same_build_loses_nothing_on_its_own_dump() {
    let t = TempRun::new("resolve-same");
    for update in ["sequential", "simultaneous"] {
        let file = dump(&t, update, 40);
        let lines = std::fs::read_to_string(&file).unwrap().lines().count();
        let line: serde_json::Value = serde_json::from_str(
            std::fs::read_to_string(&file)
                .unwrap()
                .lines()
                .next()
                .unwrap(),
        )
        .unwrap();
        assert_eq!(line["max_step"], 0.25, "the input box is in the dump");
        let c = resolve(&[file.to_str().unwrap()]);
        assert_eq!(c["problems"], lines as u64, "{update}: {c}");
        assert_eq!(c["not_worse"], 1.0, "{update}: {c}");
        assert!(c["worst_loss"].as_f64().unwrap() <= 1e-8, "{update}: {c}");
        assert!(c["best_gain_rel"].as_f64().unwrap() < 1e-6, "{update}: {c}");
        // a crippled baseline (one SCP iteration, a tiny trust region) is worse somewhere
        let base = resolve(&[
            file.to_str().unwrap(),
            "--baseline",
            r#"{"max_iterations":1,"trust_radius":0.001}"#,
        ]);
        assert!(base["gains"].as_f64().unwrap() > 0.0, "{update}: {base}");
        assert_eq!(base["scp_mean"][0], 1.0, "{update}: {base}");
    }
}

#[test]
fn a_bad_line_names_the_file_and_the_line() {
    let t = TempRun::new("resolve-bad");
    let file = t.join("problems.jsonl");
    std::fs::write(&file, "{\"step\":0}\n").unwrap();
    let o = WorldCmd::new(["resolve"]).arg(&file).output();
    let message = assert_one_line_failure(&o, "bad line");
    assert!(
        message.contains("problems.jsonl, line 1") && message.contains("missing field"),
        "{message}"
    );
    let o = WorldCmd::new(["resolve", "--settings", "{\"max_stepp\":1}"])
        .arg(&file)
        .output();
    // clap's own error: the value named, exit 2, no panic
    assert_eq!(o.status.code(), Some(2), "{}", describe(&o));
    let err = stderr(&o);
    assert!(
        err.contains("max_stepp") && !err.contains("panicked"),
        "{err}"
    );
}
