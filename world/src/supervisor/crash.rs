//! The record of a run whose engine died: the trajectory cut to its last complete step,
//! an `end` event, and `summary.json` with the outcome `crashed`, its ground-truth figures
//! recomputed from `world.json` and the trajectory by [`crate::record::check::recompute`].

use crate::outcome::Outcome;
use crate::record::summary::{Crash, FaultRecord, Rejoin, SolveTimes, Summary};
use crate::report::Event;
use serde_json::Value;
use std::path::Path;
use tether_common::trajectory;

/// How the engine died: of a signal, or of a panic (exit code [`PANIC`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Death {
    /// Killed by this signal.
    Signal(i32),
    /// A Rust panic unwound out of `main`.
    Panic,
}

/// The exit code of a Rust program whose `main` panicked.
pub(super) const PANIC: i32 = 101;

impl Death {
    /// `SIGSEGV`, `SIGKILL`, ..., or `panic`.
    pub(super) fn name(self) -> String {
        match self {
            Self::Signal(s) => crate::signals::name(s),
            Self::Panic => "panic".to_string(),
        }
    }
}

/// The complete lines of `text` (a last line without its newline is cut short: dropped).
fn whole_lines(text: &str) -> impl Iterator<Item = &str> {
    let end = text.rfind('\n').map_or(0, |i| i + 1);
    text[..end].lines()
}

/// The step of a trajectory row (its first column).
fn row_step(line: &str) -> Option<u64> {
    line.split(',').next()?.parse().ok()
}

/// Rewrites `path` with the whole lines `keep` accepts (and the first, with `header`);
/// returns the kept lines.
fn rewrite(path: &Path, header: bool, keep: impl Fn(&str) -> bool) -> Result<String, CrashError> {
    let io = |source| CrashError::Io {
        path: path.to_path_buf(),
        source,
    };
    let text = std::fs::read_to_string(path).map_err(io)?;
    let mut out = String::with_capacity(text.len());
    for (i, line) in whole_lines(&text).enumerate() {
        if (header && i == 0) || keep(line) {
            out.push_str(line);
            out.push('\n');
        }
    }
    if out != text {
        crate::output::write_file("--out", path, out.as_bytes())?;
    }
    Ok(out)
}

/// What `events.jsonl` says of faults, deadlock steps, deactivated links, rejected messages
/// and restarts, tallied as [`crate::record::summary::SummaryBuilder`] does as the run goes.
#[derive(Debug, Default)]
struct Tally {
    fallback_steps: u64,
    link_deactivations: u64,
    rejected_messages: u64,
    forged_messages: u64,
    refused_views: u64,
    stray_messages: u64,
    faults: Vec<FaultRecord>,
    rejoined: Vec<Rejoin>,
    /// The engine wrote the `end` event itself.
    ended: bool,
}

impl Tally {
    fn add(&mut self, e: &Value) {
        let number = |key: &str| e[key].as_u64().unwrap_or(0);
        match e["kind"].as_str() {
            Some("fallback") => self.fallback_steps += 1,
            Some("link_deactivated") => self.link_deactivations += 1,
            Some("rejected") => self.rejected_messages += number("count"),
            Some("forged") => self.forged_messages += number("count"),
            Some("refused_views") => self.refused_views += number("count"),
            Some("stray") => self.stray_messages += number("count"),
            Some("end") => self.ended = true,
            Some("rejoined") => self.rejoined.push(Rejoin {
                agent: number("agent") as u32,
                step: number("step"),
            }),
            Some("fault") => {
                let mut f = e["fault"].clone();
                f["agent"] = e["agent"].clone();
                f["step"] = e["step"].clone();
                if let Ok(record) = serde_json::from_value(f) {
                    self.faults.push(record);
                }
            }
            _ => {}
        }
    }
}

/// Completes the run folder `dir` of an engine that died (`death`) after writing step
/// `last` whole (`None`: before its first): cuts `trajectory.csv` and `events.jsonl` to
/// it, appends the `end` event (unless the engine wrote it) and writes `summary.json`. Its
/// outcome is `crashed`, or, when the engine had recorded the final state of a run its rules
/// ended (it died while finishing the records), that outcome, with the crash beside it:
/// what `check` recomputes from the same files.
pub(super) fn record(dir: &Path, last: Option<u64>, death: Death) -> Result<(), CrashError> {
    let upto = |step: Option<u64>| step.zip(last).is_some_and(|(s, l)| s <= l);
    rewrite(&dir.join(trajectory::FILE), true, |l| upto(row_step(l)))?;
    let events = dir.join("events.jsonl");
    let step_of = |l: &str| {
        serde_json::from_str::<Value>(l)
            .ok()
            .map(|e| e["step"].as_u64())
    };
    let mut text = if events.exists() {
        rewrite(&events, false, |l| upto(step_of(l).flatten()))?
    } else {
        String::new()
    };
    let mut tally = Tally::default();
    for line in text.lines() {
        if let Ok(e) = serde_json::from_str::<Value>(line) {
            tally.add(&e);
        }
    }
    let r = crate::record::check::recompute(dir)?;
    let outcome = r.ended.map_or(Outcome::Crashed, |(o, _)| o);
    if !tally.ended {
        let end = Event::End {
            step: last.unwrap_or(0),
            outcome,
        };
        text.push_str(&serde_json::to_string(&end).expect("events serialise"));
        text.push('\n');
        crate::output::write_file("--out", &events, text.as_bytes())?;
    }
    let summary = summary(&r, tally, outcome, last, death);
    let path = dir.join("summary.json");
    let json = serde_json::to_string_pretty(&summary).expect("the summary serialises");
    crate::output::write_file("--out", &path, (json + "\n").as_bytes())?;
    // the viewer of the run as completed, as a run that ends by its rules writes
    crate::viewer::write(dir)?;
    Ok(())
}

/// The summary of a crashed run: the figures recomputed from its files (`r`), what its
/// events say (`tally`), and how the engine died.
fn summary(
    r: &crate::record::check::Recomputed,
    tally: Tally,
    outcome: Outcome,
    last: Option<u64>,
    death: Death,
) -> Summary {
    let plan = &r.world.run;
    Summary {
        scenario: r.world.name.clone(),
        outcome,
        steps: r.last,
        agents: r.world.agents,
        leader: r.world.leader,
        update: plan.update,
        mode: plan.mode,
        collisions: r.collisions,
        min_agent_distance: r.min_agent_distance,
        min_obstacle_distance: r.min_obstacle_distance,
        min_fiedler: r.min_fiedler,
        mean_input: r.mean_input.clone(),
        solve_us: SolveTimes::default(),
        fallback_steps: tally.fallback_steps,
        link_deactivations: tally.link_deactivations,
        fault_count: tally.faults.len() as u64,
        rejected_messages: tally.rejected_messages,
        forged_messages: tally.forged_messages,
        refused_views: tally.refused_views,
        stray_messages: tally.stray_messages,
        faults: tally.faults,
        rejoined: tally.rejoined,
        disconnection: None,
        failure: None,
        latency: None,
        pacing: None,
        crash: Some(Crash {
            signal: match death {
                Death::Signal(s) => Some(s),
                Death::Panic => None,
            },
            cause: death.name(),
            last_step: last,
        }),
    }
}

/// Why the folder of a run whose engine died could not be completed.
#[derive(Debug, thiserror::Error)]
pub(super) enum CrashError {
    /// A file of the folder cannot be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: std::path::PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A file of the folder is refused, or cannot be replaced.
    #[error(transparent)]
    Output(#[from] crate::output::OutputError),
    /// The folder cannot be read back.
    #[error(transparent)]
    Read(#[from] crate::record::ReadError),
    /// Its viewer cannot be written.
    #[error(transparent)]
    Viewer(#[from] crate::viewer::ViewerError),
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flock::processes::Launch;
    use crate::run::{execute, Output};
    use crate::scenario::{load, Source};
    use tether_common::{Mode, RunPlan};

    /// A whole in-process run of fig3-13 in a fresh folder.
    fn finished_run(tag: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("tether-crash-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let scenario = load(&Source::from_arg("fig3-13"), &[]).unwrap();
        let plan = RunPlan {
            mode: Mode::Inprocess,
            ..RunPlan::default()
        };
        execute(
            &scenario,
            &plan,
            &Launch::new("crashtest"),
            &Output::quiet(&dir),
        )
        .unwrap();
        dir
    }

    #[test]
    fn a_crash_record_stops_at_the_last_whole_step_and_checks_out() {
        let dir = finished_run("cut");
        // what an engine killed while writing step 61 leaves: a row cut short, an event line
        // cut short; it had reported step 60 whole
        let path = dir.join(trajectory::FILE);
        let text = std::fs::read_to_string(&path).unwrap();
        let keep: String = text
            .lines()
            .take_while(|l| row_step(l).is_none_or(|s| s <= 61))
            .map(|l| format!("{l}\n"))
            .collect();
        std::fs::write(&path, keep + "62,1,0.12").unwrap();
        let events = dir.join("events.jsonl");
        std::fs::write(
            &events,
            "{\"kind\":\"fallback\",\"step\":3,\"agent\":1}\n{\"kind\":",
        )
        .unwrap();
        std::fs::remove_file(dir.join("summary.json")).unwrap();
        record(&dir, Some(60), Death::Signal(libc::SIGSEGV)).unwrap();

        let rows = trajectory::read(&path).unwrap();
        assert_eq!(rows.last().unwrap().step, 60);
        assert_eq!(rows.len(), 61 * 5, "every agent at every step 0..=60");
        let s: Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap())
                .unwrap();
        assert_eq!(s["outcome"], "crashed");
        assert_eq!(s["steps"], 60);
        assert_eq!(s["crash"]["signal"], libc::SIGSEGV);
        assert_eq!(s["crash"]["cause"], "SIGSEGV");
        assert_eq!(s["fallback_steps"], 1, "counted from events.jsonl");
        let lines: Vec<String> = std::fs::read_to_string(&events)
            .unwrap()
            .lines()
            .map(str::to_string)
            .collect();
        assert_eq!(
            lines,
            [
                "{\"kind\":\"fallback\",\"step\":3,\"agent\":1}",
                "{\"kind\":\"end\",\"step\":60,\"outcome\":\"crashed\"}"
            ]
        );
        let report = crate::record::check::check(&dir).unwrap();
        assert!(
            report.disagreements.is_empty(),
            "{:?}",
            report.disagreements
        );
        assert_eq!(report.states, 61);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn an_engine_dead_before_its_first_step_leaves_a_header_and_an_end() {
        let dir = finished_run("none");
        record(&dir, None, Death::Panic).unwrap();
        assert!(trajectory::read(&dir.join(trajectory::FILE))
            .unwrap()
            .is_empty());
        let s: Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap())
                .unwrap();
        assert_eq!(s["outcome"], "crashed");
        assert_eq!(s["crash"]["signal"], Value::Null);
        assert_eq!(s["crash"]["cause"], "panic");
        assert_eq!(s["crash"]["last_step"], Value::Null);
        let report = crate::record::check::check(&dir).unwrap();
        assert!(
            report.disagreements.is_empty(),
            "{:?}",
            report.disagreements
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn check_accepts_the_record_of_an_engine_dead_at_any_step() {
        let whole = finished_run("every");
        let read = |f: &str| std::fs::read_to_string(whole.join(f)).unwrap();
        let (world, rows, events) = (
            read("world.json"),
            read(trajectory::FILE),
            read("events.jsonl"),
        );
        let last = trajectory::read(&whole.join(trajectory::FILE))
            .unwrap()
            .last()
            .unwrap()
            .step;
        for cut in [None, Some(0), Some(1), Some(90), Some(last - 1), Some(last)] {
            let dir = whole.with_extension(format!("cut{cut:?}"));
            let _ = std::fs::remove_dir_all(&dir);
            std::fs::create_dir_all(&dir).unwrap();
            std::fs::write(dir.join("world.json"), &world).unwrap();
            std::fs::write(dir.join(trajectory::FILE), &rows).unwrap();
            // at the last step the engine had written its end event too
            std::fs::write(dir.join("events.jsonl"), &events).unwrap();
            record(&dir, cut, Death::Signal(libc::SIGKILL)).unwrap();
            let report = crate::record::check::check(&dir).unwrap();
            assert!(
                report.disagreements.is_empty(),
                "cut at {cut:?}: {:?}",
                report.disagreements
            );
            let s: Value =
                serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap())
                    .unwrap();
            let want = if cut == Some(last) {
                "reached"
            } else {
                "crashed"
            };
            assert_eq!(s["outcome"], want, "cut at {cut:?}: {s}");
            assert_eq!(
                s["crash"]["cause"], "SIGKILL",
                "the crash is on record either way"
            );
            let ends = std::fs::read_to_string(dir.join("events.jsonl"))
                .unwrap()
                .lines()
                .filter(|l| l.contains("\"kind\":\"end\""))
                .count();
            assert_eq!(ends, 1, "cut at {cut:?}: one end event");
            std::fs::remove_dir_all(&dir).unwrap();
        }
        std::fs::remove_dir_all(&whole).unwrap();
    }

    #[test]
    fn signals_have_names() {
        assert_eq!(Death::Signal(libc::SIGKILL).name(), "SIGKILL");
        assert_eq!(Death::Signal(64).name(), "signal 64");
        assert_eq!(Death::Panic.name(), "panic");
    }
}
