//! `sweep` and `plot-sweep` on the reduced thesis sweep, resumption, a custom sweep over a
//! scenario file of one's own (kept run folders, `validate`'s dry run, any-axis plots), and
//! bad sweep files.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use tether_tests::{describe, stderr, stdout, TempRun, WorldCmd};

fn ci_sweep() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("sweeps/ci.toml")
}

/// `tether-world sweep sweeps/ci.toml --out OUT`.
fn ci(out: &Path) -> WorldCmd {
    WorldCmd::new(["sweep"]).arg(ci_sweep()).out(out)
}

#[test]
fn the_ci_sweep_runs_resumes_and_plots() {
    let t = TempRun::new("ci");
    let out = t.dir().to_path_buf();
    let o = ci(&out).succeeds();
    assert!(stdout(&o).contains("8 cases: 8 run now, 0 already"));
    let results = out.join("results.csv");
    let text = std::fs::read_to_string(&results).unwrap();
    assert_eq!(
        text.lines().next(),
        Some(
            "case,angle,width,speed,controller,seed,outcome,steps,min_fiedler,collisions,\
             solve_p50_us,solve_p99_us,fail_where,fail_link,fail_limit,fail_held,half_width,\
             path_width,formation.kind,scenario,\
             corridor.half_width,params.leader_speed,corridor.first_length,mean_input_1,\
             mean_input_2,mean_input_3,mean_input_4,mean_input_5,run"
        )
    );
    let table = table(&results);
    let rows: Vec<Vec<String>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    assert_eq!(rows.len(), 8);
    let mut ids: Vec<&str> = rows.iter().map(|r| r[0].as_str()).collect();
    ids.sort_unstable();
    ids.dedup();
    assert_eq!(ids.len(), 8, "one row per case");
    for r in &rows {
        assert!(
            [
                "reached",
                "collision",
                "disconnected",
                "deadlock",
                "timeout"
            ]
            .contains(&r[6].as_str()),
            "{r:?}"
        );
        assert_eq!(r[9], "0", "no collision: {r:?}");
    }
    for r in &table {
        for i in 1..=5 {
            let m: f64 = r[&format!("mean_input_{i}")].parse().expect("a mean input");
            assert!(m > 0.0 && m < 0.2, "agent {i}: {r:?}");
        }
        assert_eq!(
            (r["half_width"].as_str(), r["path_width"].as_str()),
            ("0.25", "0.5")
        );
        assert_eq!(r["formation.kind"], "random");
        let base = if r["angle"] == "0" {
            "fig3-12"
        } else {
            "fig3-13"
        };
        assert_eq!(r["scenario"], base, "{r:?}");
        let l: f64 = r["corridor.first_length"].parse().expect("a drawn length");
        assert!((1.0..=2.0).contains(&l), "{r:?}");
        assert_eq!(r["run"], "", "no run folder kept");
    }
    // The same seed draws the same l_o whatever else the case sets.
    let l_o = |seed: &str| -> Vec<&str> {
        let mut v: Vec<&str> = table
            .iter()
            .filter(|r| r["seed"] == seed)
            .map(|r| r["corridor.first_length"].as_str())
            .collect();
        v.dedup();
        v
    };
    assert_eq!((l_o("1").len(), l_o("2").len()), (1, 1));
    assert_ne!(l_o("1"), l_o("2"));
    assert!(rows.iter().any(|r| r[4] == "gradient") && rows.iter().any(|r| r[4] == "mpc"));

    // Rerunning skips every case; a lost row is run again.
    let o = ci(&out).output();
    assert!(stdout(&o).contains("0 run now, 8 already"));
    let cut: String = text.lines().take(8).map(|l| format!("{l}\n")).collect();
    std::fs::write(&results, cut).unwrap();
    let o = ci(&out).output();
    assert!(
        stdout(&o).contains("1 run now, 7 already"),
        "{}",
        stdout(&o)
    );
    let again = std::fs::read_to_string(&results).unwrap();
    assert_eq!(again.lines().count(), 9);

    WorldCmd::new(["plot-sweep"]).arg(&out).succeeds();
    for f in ["reached.svg", "steps.svg"] {
        let svg = std::fs::read_to_string(out.join(f)).unwrap();
        assert!(
            svg.contains("<svg") && svg.contains("φ = 0°") && svg.contains("φ = 30°"),
            "{f}"
        );
    }
    let table = std::fs::read_to_string(out.join("table31.md")).unwrap();
    assert!(table.starts_with("| φ | 2η | u_N | reached cases | agent 1 |"));
    assert!(
        std::fs::read_to_string(out.join("reached.svg"))
            .unwrap()
            .contains("path width 2η (m)"),
        "the width axis is 2η"
    );
}

/// `path`, once `text` is written into it.
fn written(path: PathBuf, text: &str) -> PathBuf {
    std::fs::write(&path, text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    path
}

/// `results.csv` as one map from column to cell per row.
fn table(path: &Path) -> Vec<BTreeMap<String, String>> {
    let mut rdr = csv::Reader::from_path(path).expect("results.csv");
    let headers = rdr.headers().expect("a header").clone();
    rdr.records()
        .map(|r| {
            let r = r.expect("a row");
            assert_eq!(r.len(), headers.len(), "a complete row: {r:?}");
            headers
                .iter()
                .zip(r.iter())
                .map(|(h, c)| (h.to_string(), c.to_string()))
                .collect()
        })
        .collect()
}

/// A scenario file of one's own (3 steps of a straight corridor, from the README's
/// example) and a one-axis sweep over its flock size, in `dir`.
fn custom(dir: &Path) -> PathBuf {
    std::fs::write(
        dir.join("mine.toml"),
        "name = \"mine\"\n[params]\nleader_speed = 0.1\n\
         [corridor]\nfirst_length = 5.0\nhalf_width = 0.3\n[run]\nmax_steps = 3\n",
    )
    .unwrap();
    written(
        dir.join("flock-size.toml"),
        "name = \"flock-size\"\nbase = \"mine.toml\"\n\n\
         [[axis]]\nname = \"n\"\nkey = \"params.agents\"\nvalues = [3, 5]\n",
    )
}

#[test]
fn a_custom_sweep_validates_keeps_its_runs_and_plots_against_its_one_axis() {
    let t = TempRun::new("custom");
    let sweep = custom(t.dir());
    // validate: a dry run that builds both cases
    let o = WorldCmd::validate([&sweep]).cwd(t.dir()).output();
    assert_eq!(o.status.code(), Some(0), "{}", describe(&o));
    let text = stdout(&o);
    assert!(text.contains("a sweep of 2 cases"), "{text}");
    assert!(
        text.contains("case 1: n=3") && text.contains("case 2: n=5"),
        "{text}"
    );
    assert!(!text.contains("more"), "{text}");

    let out = t.dir().join("out");
    WorldCmd::new(["sweep"])
        .arg(&sweep)
        .out(&out)
        .arg("--keep-runs")
        .quiet()
        .cwd(t.dir())
        .succeeds();
    let rows = table(&out.join("results.csv"));
    assert_eq!(rows.len(), 2);
    let (three, five) = if rows[0]["n"] == "3" {
        (&rows[0], &rows[1])
    } else {
        (&rows[1], &rows[0])
    };
    assert_eq!(three["params.agents"], "3");
    assert_eq!(
        (three["half_width"].as_str(), three["path_width"].as_str()),
        ("0.3", "0.6")
    );
    // a column per key some case sets: the base alone is not one
    assert!(!three.contains_key("scenario") && !three.contains_key("seed"));
    assert!(!three["mean_input_3"].is_empty() && three["mean_input_4"].is_empty());
    assert!(!five["mean_input_5"].is_empty());
    for (r, folder) in [(three, "runs/001"), (five, "runs/002")] {
        assert_eq!(r["run"], folder);
        let kept = out.join(folder);
        for f in [
            "world.json",
            "trajectory.csv",
            "events.jsonl",
            "summary.json",
        ] {
            assert!(kept.join(f).is_file(), "{folder}/{f}");
        }
        let summary = std::fs::read_to_string(kept.join("summary.json")).unwrap();
        assert!(
            summary.contains(&format!("\"steps\": {}", r["steps"])),
            "{summary}"
        );
    }
    let o = WorldCmd::new(["check"]).arg(out.join("runs/002")).output();
    assert_eq!(o.status.code(), Some(0), "{}", describe(&o));
    assert!(stdout(&o).contains("agree with summary.json"));

    // plot-sweep: the one axis is x; a name the sweep lacks is refused, naming its axes
    let o = WorldCmd::new(["plot-sweep"]).arg(&out).succeeds();
    assert!(stdout(&o).contains("reached.svg") && !stdout(&o).contains("table31"));
    let svg = std::fs::read_to_string(out.join("steps.svg")).unwrap();
    assert!(svg.contains("<svg") && svg.contains("against n") && svg.contains("all cases"));
    for flags in [["--x", "seed"], ["--group", "angle"]] {
        let o = WorldCmd::new(["plot-sweep"]).arg(&out).args(flags).output();
        assert_eq!(o.status.code(), Some(2), "{flags:?}: {}", describe(&o));
        let err = stderr(&o);
        assert!(
            err.contains(flags[1]) && err.contains("its axes: n"),
            "{flags:?}: {err}"
        );
    }
}

#[test]
fn validate_refuses_a_bad_sweep_file_naming_the_file_and_field() {
    let t = TempRun::new("validate-bad");
    let bad = written(
        t.dir().join("narrow.toml"),
        "base = \"fig3-13\"\n[[axis]]\nname = \"w\"\nkey = \"corridor.half_width\"\nvalues = [0.2, -0.1]\n",
    );
    let o = WorldCmd::validate([&bad]).output();
    assert_eq!(o.status.code(), Some(1), "{}", describe(&o));
    let text = stdout(&o);
    assert!(
        text.starts_with("error ")
            && text.contains("narrow.toml")
            && text.contains("w=-0.1")
            && text.contains("corridor.half_width"),
        "{text}"
    );
}

#[test]
fn a_results_file_with_the_old_header_is_not_resumed() {
    let t = TempRun::new("old-header");
    let sweep = custom(t.dir());
    let out = t.dir().join("out");
    std::fs::create_dir_all(&out).unwrap();
    let old = "case,n,outcome,steps,min_fiedler,collisions,solve_p50_us,solve_p99_us,mean_inputs\n";
    std::fs::write(out.join("results.csv"), old).unwrap();
    let o = WorldCmd::new(["sweep"])
        .arg(&sweep)
        .out(&out)
        .quiet()
        .cwd(t.dir())
        .output();
    assert_eq!(o.status.code(), Some(2), "{}", describe(&o));
    assert!(
        stderr(&o).contains("made by another sweep"),
        "{}",
        stderr(&o)
    );
    assert_eq!(
        std::fs::read_to_string(out.join("results.csv")).unwrap(),
        old
    );
}

#[test]
fn bad_sweep_files_are_refused_with_the_file_and_field() {
    let t = TempRun::new("bad");
    let dir = t.dir();
    let cases = [
        ("unknown-key.toml", "name = \"x\"\nbogus = 1\n", "bogus"),
        (
            "empty-axis.toml",
            "[[axis]]\nname = \"w\"\nkey = \"corridor.half_width\"\nvalues = []\n",
            "has no values",
        ),
        (
            "bad-controller.toml",
            "[[axis]]\nname = \"c\"\nkey = \"controller\"\nvalues = [\"pid\"]\n",
            "mpc or gradient",
        ),
        (
            "bad-value.toml",
            "[[axis]]\nname = \"w\"\nkey = \"corridor.half_width\"\nvalues = [-0.2]\n",
            "corridor.half_width",
        ),
        (
            "bad-key.toml",
            "[[axis]]\nname = \"w\"\nkey = \"corridor.nonsense\"\nvalues = [1]\n",
            "nonsense",
        ),
        (
            "no-label.toml",
            "[[axis]]\nname = \"a\"\nvalues = [{ scenario = \"fig3-12\" }]\n",
            "label",
        ),
        (
            "taken-name.toml",
            "[[axis]]\nname = \"outcome\"\nkey = \"seed\"\nvalues = [1]\n",
            "taken",
        ),
        (
            "key-column.toml",
            "[[axis]]\nname = \"seed\"\nkey = \"params.agents\"\nvalues = [5]\n\
             [[axis]]\nname = \"s\"\nkey = \"seed\"\nvalues = [1]\n",
            "the column of the key \"seed\"",
        ),
        ("malformed.toml", "[[axis]\nname = \n", "malformed"),
    ];
    for (name, text, needle) in cases {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        let out = dir.join(format!("out-{name}"));
        let o = WorldCmd::new(["sweep"])
            .arg(&path)
            .out(&out)
            .quiet()
            .output();
        assert_eq!(o.status.code(), Some(2), "{name}");
        let err = stderr(&o);
        assert_eq!(err.trim().lines().count(), 1, "{name}: one line: {err}");
        assert!(
            err.contains(name) && (err.contains(needle) || needle == "malformed"),
            "{name}: {err}"
        );
        assert!(!err.contains("panicked"));
        assert!(!out.exists(), "{name}: nothing written");
    }
}

#[test]
fn a_labelled_axis_shares_the_column_of_the_key_each_value_sets() {
    use tether_world::study::sweep;
    let t = TempRun::new("labelled");
    let path = written(
        t.dir().join("labelled.toml"),
        "base = \"fig3-12\"\n[[axis]]\nname = \"controller\"\nvalues = [\
         { label = \"mpc\", controller = \"mpc\" }, \
         { label = \"gradient-seq\", controller = \"gradient\", update = \"sequential\" }]\n\
         [[axis]]\nname = \"narrow\"\nvalues = [{ label = \"yes\", set = [\"corridor.half_width=0.2\"] }, \
         { label = \"no\", \"params.leader_speed\" = 0.05 }]\n",
    );
    let plan = sweep::plan(&path).unwrap_or_else(|e| panic!("{e}"));
    let ids: Vec<&str> = plan.cases.iter().map(|c| c.id.as_str()).collect();
    assert_eq!(
        ids,
        [
            "controller=mpc;narrow=yes",
            "controller=mpc;narrow=no",
            "controller=gradient-seq;narrow=yes",
            "controller=gradient-seq;narrow=no"
        ]
    );
    assert_eq!(
        plan.columns.header(),
        "case,controller,narrow,outcome,steps,min_fiedler,collisions,solve_p50_us,\
         solve_p99_us,fail_where,fail_link,fail_limit,fail_held,half_width,path_width,\
         corridor.half_width,params.leader_speed,update,\
         mean_input_1,mean_input_2,mean_input_3,mean_input_4,mean_input_5,run"
    );
    // each case's scenario has what its labels set, and only that
    let speed: Vec<f64> = plan
        .scenarios
        .iter()
        .map(|s| s.params.leader_speed)
        .collect();
    assert_eq!(speed, [0.1, 0.05, 0.1, 0.05], "fig3-12 runs at 0.1");
}

#[test]
fn a_thesis_shaped_sweep_plots_against_any_axis_when_asked() {
    let t = TempRun::new("thesis-any");
    let out = t.dir().to_path_buf();
    ci(&out).quiet().succeeds();
    let o = WorldCmd::new(["plot-sweep"])
        .arg(&out)
        .args(["--x", "seed", "--group", "controller,angle"])
        .succeeds();
    assert!(!stdout(&o).contains("table31"), "{}", stdout(&o));
    let svg = std::fs::read_to_string(out.join("reached.svg")).unwrap();
    assert!(
        svg.contains("against seed, pooled over width, speed")
            && svg.contains("controller=mpc, angle=30"),
        "{svg}"
    );
    assert!(!out.join("table31.md").exists());
}

#[test]
fn paced_and_slowed_cases_run_as_processes_and_say_their_pace() {
    let t = TempRun::new("sweep-paced");
    let file = written(
        t.join("paced.toml"),
        r#"name = "paced"
base = "fig3-12"
set = ["run.max_steps=20"]

[[axis]]
name = "pace"
values = [{ label = "lockstep" }, { label = "5", pace_ms = 5, late = "stop" }]

[[axis]]
name = "slow"
key = "slow"
values = ["none", "2:3"]
"#,
    );
    let out = t.join("out");
    let o = WorldCmd::new(["sweep"]).arg(&file).out(&out).succeeds();
    assert!(
        stdout(&o).contains("4 cases: 4 run now"),
        "{}",
        describe(&o)
    );
    let rows = table(&out.join("results.csv"));
    assert_eq!(rows.len(), 4);
    for r in &rows {
        let paced = r["pace"] == "5";
        assert_eq!(r["pace_ms"], if paced { "5" } else { "" }, "{r:?}");
        assert_eq!(r["late"], if paced { "stop" } else { "" }, "{r:?}");
        assert!(!r["outcome"].is_empty(), "{r:?}");
    }
    // lockstep, a slow agent changes nothing: the same row but for its solve times
    let same = |a: &BTreeMap<String, String>, b: &BTreeMap<String, String>| {
        (
            a["outcome"].clone(),
            a["steps"].clone(),
            a["min_fiedler"].clone(),
        ) == (
            b["outcome"].clone(),
            b["steps"].clone(),
            b["min_fiedler"].clone(),
        )
    };
    assert!(same(&rows[0], &rows[1]), "{rows:?}");
    t.assert_clean();
    let bad = written(
        t.join("bad.toml"),
        "name = \"bad\"\n[[axis]]\nname = \"pace\"\nkey = \"pace_ms\"\nvalues = [\"fast\"]\n",
    );
    let o = WorldCmd::new(["validate"]).arg(&bad).output();
    assert_eq!(o.status.code(), Some(1), "validate finds the file bad");
    let said = format!("{}{}", stdout(&o), stderr(&o));
    assert!(said.contains("pace_ms \"fast\""), "{said}");
}
