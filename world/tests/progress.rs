//! Progress on stderr when it is not a terminal (the tests pipe it): plain lines in the
//! format the README documents, for `run` and `sweep`, and none with `--quiet`.
//!
//! The decision of when a line is due is unit-tested with an injected clock in
//! `src/progress.rs`; here the lines are read as a user piping stderr would see them.

use std::path::Path;
use std::process::Output;
use tether_tests::{describe, fixture, lines, stderr, stdout, TempRun, WorldCmd};

/// The lines of `err` that progress wrote.
fn progress_lines(err: &str) -> Vec<&str> {
    lines(err)
        .into_iter()
        .filter(|l| l.starts_with("progress: ") || l.starts_with("finished: "))
        .collect()
}

/// The progress lines of a command whose stderr was piped, after checking that they are all
/// it printed there and that they hold no escape codes.
fn plain_progress(o: &Output) -> Vec<String> {
    let err = stderr(o);
    assert!(!err.contains('\u{1b}'), "no escape codes: {err:?}");
    let shown = progress_lines(&err);
    assert_eq!(shown.len(), lines(&err).len(), "only progress: {err}");
    shown.into_iter().map(str::to_string).collect()
}

/// Whether `text` has a markdown table row whose first cells are `first` (the cells
/// trimmed: the table pads them to their column's width).
fn has_row_starting(text: &str, first: &[&str]) -> bool {
    text.lines().any(|l| {
        let Some(inner) = l.strip_prefix('|').and_then(|l| l.strip_suffix('|')) else {
            return false;
        };
        let cells: Vec<&str> = inner.split('|').map(str::trim).collect();
        cells.starts_with(first)
    })
}

/// `UNIT DONE/TOTAL (P%)` or `UNIT DONE (past the expected TOTAL)` at the start of a line's
/// status, then the rate: the count done, the total, and whether it was past it.
fn parse_count(status: &str, unit: &str) -> (u64, u64, bool) {
    let rest = status
        .strip_prefix(&format!("{unit} "))
        .unwrap_or_else(|| panic!("starts with the unit {unit}: {status}"));
    let (count, rest) = rest.split_once(' ').expect("a count, then more");
    let rate = |rest: &str| {
        let (_, after) = rest.split_once(", ").expect("the rate after a comma");
        let (rate, _) = after.split_once("/s").expect("a rate per second");
        assert!(rate.parse::<f64>().is_ok(), "a number per second: {status}");
    };
    if let Some((done, total)) = count.split_once('/') {
        let (done, total) = (done.parse().unwrap(), total.parse().unwrap());
        let percent = rest.split_once("%)").expect("a percentage").0;
        assert_eq!(
            percent.trim_start_matches('(').parse::<u64>().unwrap(),
            done * 100 / total,
            "{status}"
        );
        rate(rest);
        (done, total, false)
    } else {
        let past = rest
            .strip_prefix("(past the expected ")
            .expect("past the expected count");
        let total = past.split_once(')').expect("closes").0.parse().unwrap();
        rate(past);
        (count.parse().unwrap(), total, true)
    }
}

#[test]
fn a_piped_run_prints_step_lines_against_the_expected_steps_and_ends_with_the_outcome() {
    let t = TempRun::new("progress-run");
    let out = t.join("run");
    // fig3-12 reaches at step 84, past the 81 steps of its leader's path at u_N
    let o = WorldCmd::run("fig3-12")
        .inprocess()
        .out(&out)
        .cwd(t.dir())
        .succeeds();
    let shown = plain_progress(&o);
    let err = shown.join("\n");
    let (last, ongoing) = shown.split_last().expect("a last line");
    assert!(ongoing.len() >= 10, "a line at each tenth at least: {err}");
    let mut before = 0;
    for l in ongoing {
        let status = l.strip_prefix("progress: ").expect("progress lines first");
        let (done, total, past) = parse_count(status, "step");
        assert_eq!(total, 81, "the path's expected steps: {l}");
        assert_eq!(past, done > 81, "{l}");
        assert!(done > before, "counts go up: {l}");
        before = done;
        if done < total {
            assert!(status.contains(", eta "), "an ETA while under: {l}");
        }
        assert!(status.contains("; Fiedler "), "{l}");
    }
    assert!(
        ongoing
            .iter()
            .any(|l| l.contains("step 82 (past the expected 81)")),
        "a line when it passes the expected steps: {err}"
    );
    let status = last.strip_prefix("finished: ").expect("a finished line");
    assert_eq!(parse_count(status, "step"), (84, 81, true), "{last}");
    assert!(status.contains(", in "), "the time taken: {last}");
    assert!(
        status.ends_with("; reached"),
        "ends with the outcome: {last}"
    );
    assert!(stdout(&o).starts_with("fig3-12: reached at step 84"));
}

#[test]
fn a_short_run_under_its_expected_steps_still_ends_with_a_line() {
    let t = TempRun::new("progress-short");
    let o = WorldCmd::run(fixture("good/short.toml"))
        .inprocess()
        .out(t.join("run"))
        .cwd(t.dir())
        .succeeds();
    let err = stderr(&o);
    let shown = progress_lines(&err);
    let last = shown.last().expect("a finished line");
    let status = last.strip_prefix("finished: ").expect("last is finished");
    let (done, total, past) = parse_count(status, "step");
    assert_eq!((done, past), (3, false), "{last}");
    assert!(total > 3, "the path's steps, not max_steps: {last}");
    assert!(status.ends_with("; timeout"), "{last}");
}

#[test]
fn quiet_runs_and_sweeps_print_no_progress() {
    let t = TempRun::new("progress-quiet");
    let o = WorldCmd::run("fig3-12")
        .inprocess()
        .out(t.join("run"))
        .quiet()
        .cwd(t.dir())
        .succeeds();
    assert_eq!(stderr(&o), "", "{}", describe(&o));
    assert_eq!(stdout(&o), "", "no closing line either");
    let file = small_sweep(t.dir());
    let o = WorldCmd::new(["sweep"])
        .arg(&file)
        .out(t.join("sweep"))
        .quiet()
        .succeeds();
    assert_eq!(stderr(&o), "", "{}", describe(&o));
    assert!(t.join("sweep/results.csv").exists());
}

/// A sweep of three 3-step cases of `short.toml`, written into `dir`.
fn small_sweep(dir: &Path) -> std::path::PathBuf {
    let file = dir.join("small.toml");
    let base = fixture("good/short.toml");
    std::fs::write(
        &file,
        format!(
            "name = \"small\"\nbase = {:?}\n\n[[axis]]\nname = \"width\"\nkey = \"corridor.half_width\"\nvalues = [0.25, 0.3, 0.35]\n",
            base.display().to_string()
        ),
    )
    .unwrap();
    file
}

#[test]
fn a_piped_sweep_prints_case_lines_with_the_last_outcome() {
    let t = TempRun::new("progress-sweep");
    let file = small_sweep(t.dir());
    let o = WorldCmd::new(["sweep"])
        .arg(&file)
        .out(t.join("sweep"))
        .succeeds();
    let shown = plain_progress(&o);
    let err = shown.join("\n");
    let (last, ongoing) = shown.split_last().expect("a last line");
    // three cases: each is a new tenth
    assert_eq!(ongoing.len(), 3, "{err}");
    for (k, l) in ongoing.iter().enumerate() {
        let status = l.strip_prefix("progress: ").expect("progress lines first");
        assert_eq!(parse_count(status, "case"), (k as u64 + 1, 3, false), "{l}");
        assert!(status.contains("; last timeout (width="), "{l}");
    }
    let status = last.strip_prefix("finished: ").expect("a finished line");
    assert_eq!(parse_count(status, "case"), (3, 3, false), "{last}");
    assert!(status.ends_with("; done"), "{last}");
    assert!(stdout(&o).contains("3 cases: 3 run now, 0 already"));
}

#[test]
fn a_piped_bench_counts_its_cases_and_quiet_silences_it() {
    let t = TempRun::new("progress-bench");
    let bench = || WorldCmd::new(["bench", "--solver", "ch2-open"]).cwd(t.dir());
    let o = bench().succeeds();
    let shown = plain_progress(&o);
    let err = shown.join("\n");
    // one preset in both update orders: two cases, each a new tenth, then the last line
    assert_eq!(shown.len(), 3, "{err}");
    assert!(
        shown[0].starts_with("progress: case 1/2 (50%), ")
            && shown[0].ends_with("; last ch2-open simultaneous: reached"),
        "{err}"
    );
    assert!(shown[1].starts_with("progress: case 2/2 (100%), "), "{err}");
    assert!(
        shown[2].starts_with("finished: case 2/2 (100%), ") && shown[2].ends_with("; done"),
        "{err}"
    );
    assert!(
        has_row_starting(&stdout(&o), &["ch2-open", "sequential", "reached"]),
        "{}",
        stdout(&o)
    );
    let o = bench().quiet().succeeds();
    assert_eq!(stderr(&o), "", "{}", describe(&o));
    assert!(
        has_row_starting(&stdout(&o), &["ch2-open", "simultaneous"]),
        "the table stays"
    );
}
