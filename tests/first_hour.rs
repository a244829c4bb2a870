//! "The first hour" (issue 15's acceptance): what a new user does with the README in hand,
//! end to end over the real binaries, in one folder of their own:
//!
//! 1. the demo command twice: two run folders, both exit 0, `latest` at the second;
//! 2. their own scenario and a one-axis sweep over it: `validate` on the sweep file (a dry
//!    run), the sweep with stderr piped (progress lines), and `plot-sweep` on it;
//! 3. attach mode with the followers only: the world never starts and names the leader;
//! 4. a corridor whose walls cross its path: refused, naming the turn;
//! 5. `--expect reached` on a run that does not reach: exit 3.

use std::path::Path;
use std::process::Stdio;
use tether_tests::{s, stderr, stdout, summary, TempRun, WorldCmd};

/// The user's own scenario: the obstacle-free chapter-2 run on a shorter path.
const MY_SCENARIO: &str = r#"
name = "mine"
preset = "chapter2"

[params]
leader_speed = 0.1

[formation]
kind = "line"

[corridor]
walls = false
first_length = 2.0
turns = [{ angle = 45.0, length = 1.5 }]

[leader]
target_beyond = 0.0
"#;

/// A one-axis sweep over it: the leader's speed, three values.
const MY_SWEEP: &str = r#"
name = "speeds"
base = "mine.toml"

[[axis]]
name = "speed"
key = "params.leader_speed"
values = [0.05, 0.075, 0.1]
"#;

#[test]
fn first_hour() {
    let t = TempRun::new("firsthour");
    demo_twice(&t);
    own_sweep(&t);
    attach_without_leader(&t);
    crossing_corridor(&t);
    expect_reached(&t);
}

fn demo_twice(t: &TempRun) {
    for n in 1..=2 {
        let o = WorldCmd::new(["run"])
            .run_name(t.name())
            .cwd(t.dir())
            .stderr(Stdio::piped())
            .output();
        assert!(o.status.success(), "demo run {n}: {}", stderr(&o));
    }
    let runs = t.join("runs/default");
    for n in ["001", "002"] {
        let s = summary(&runs.join(n));
        assert_eq!(s["outcome"], "reached", "runs/default/{n}");
    }
    let latest = std::fs::read_link(runs.join("latest")).expect("runs/default/latest");
    assert_eq!(latest, Path::new("002"), "latest points at the newest run");
}

fn own_sweep(t: &TempRun) {
    std::fs::write(t.join("mine.toml"), MY_SCENARIO).expect("write mine.toml");
    std::fs::write(t.join("speeds.toml"), MY_SWEEP).expect("write speeds.toml");

    let o = WorldCmd::validate(["speeds.toml"]).cwd(t.dir()).output();
    let out = stdout(&o);
    assert!(
        o.status.success(),
        "validate speeds.toml: {out}{}",
        stderr(&o)
    );
    assert!(
        out.contains("3 cases"),
        "the dry run counts the cases: {out}"
    );
    assert!(out.contains("speed=0.075"), "and lists them: {out}");

    let o = WorldCmd::new(["sweep", "speeds.toml", "--out", "sweep"])
        .cwd(t.dir())
        .stderr(Stdio::piped())
        .output();
    let err = stderr(&o);
    assert!(o.status.success(), "sweep: {err}");
    let progress: Vec<&str> = err.lines().filter(|l| l.contains("case ")).collect();
    assert!(
        progress.iter().any(|l| l.contains("3/3")),
        "a piped sweep prints plain progress lines up to 3/3: {err}"
    );
    assert!(!err.contains('\x1b'), "no escape codes when piped: {err:?}");

    let o = WorldCmd::new(["plot-sweep", "sweep", "--x", "speed"])
        .cwd(t.dir())
        .stderr(Stdio::piped())
        .output();
    assert!(o.status.success(), "plot-sweep --x speed: {}", stderr(&o));
    let svgs: Vec<_> = std::fs::read_dir(t.join("sweep"))
        .expect("the sweep folder")
        .filter_map(|e| e.ok())
        .filter(|e| e.path().extension().is_some_and(|x| x == "svg"))
        .collect();
    assert!(
        !svgs.is_empty(),
        "plot-sweep drew figures of the custom sweep"
    );
}

fn attach_without_leader(t: &TempRun) {
    let out = t.join("attached");
    let w = t
        .world("ch2-open")
        .attach()
        .out(&out)
        .connect_timeout(4.0)
        .quiet()
        .stderr(Stdio::piped())
        .spawn();
    t.assert_never_starts_without_leader(w, &out);
}

fn crossing_corridor(t: &TempRun) {
    let file = t.join("uturn.toml");
    std::fs::write(
        &file,
        "name = \"uturn\"\n\n[corridor]\nhalf_width = 0.25\nfirst_length = 2.0\nturns = [{ angle = 170.0, length = 2.0 }]\n",
    )
    .expect("write uturn.toml");
    for cmd in [
        WorldCmd::validate([s(&file)]),
        WorldCmd::run(s(&file)).inprocess(),
    ] {
        let o = cmd.cwd(t.dir()).stderr(Stdio::piped()).output();
        let said = format!("{}{}", stdout(&o), stderr(&o));
        assert!(
            !o.status.success(),
            "a crossing corridor is refused: {said}"
        );
        assert!(
            said.contains("turns[0]"),
            "the refusal names the turn: {said}"
        );
    }
}

fn expect_reached(t: &TempRun) {
    let o = t
        .world("fig3-13")
        .inprocess()
        .quiet()
        .out(t.join("short"))
        .set("run.max_steps=20")
        .args(["--expect", "reached"])
        .stderr(Stdio::piped())
        .output();
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert!(stderr(&o).contains("timeout"), "{}", stderr(&o));
    assert_eq!(
        summary(&t.join("short"))["outcome"],
        "timeout",
        "the folder is written"
    );
}
