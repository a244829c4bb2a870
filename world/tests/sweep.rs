//! `sweep` and `plot-sweep` on the reduced thesis sweep, resumption, and bad sweep files.

use std::path::{Path, PathBuf};
use tether_tests::{stderr, stdout, TempRun, WorldCmd};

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
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("case,angle,width,speed,controller,seed,outcome,steps,min_fiedler,collisions,solve_p50_us,solve_p99_us,mean_inputs")
    );
    let rows: Vec<Vec<String>> = lines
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
        assert_eq!(r[12].split(';').count(), 5, "a mean input per agent");
    }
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
