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
            Self::Signal(s) => signal_name(s),
            Self::Panic => "panic".to_string(),
        }
    }
}

/// The name of a signal, e.g. `SIGSEGV` for 11.
fn signal_name(signal: i32) -> String {
    let known = [
        (libc::SIGHUP, "SIGHUP"),
        (libc::SIGINT, "SIGINT"),
        (libc::SIGQUIT, "SIGQUIT"),
        (libc::SIGILL, "SIGILL"),
        (libc::SIGTRAP, "SIGTRAP"),
        (libc::SIGABRT, "SIGABRT"),
        (libc::SIGBUS, "SIGBUS"),
        (libc::SIGFPE, "SIGFPE"),
        (libc::SIGKILL, "SIGKILL"),
        (libc::SIGSEGV, "SIGSEGV"),
        (libc::SIGPIPE, "SIGPIPE"),
        (libc::SIGALRM, "SIGALRM"),
        (libc::SIGTERM, "SIGTERM"),
        (libc::SIGXCPU, "SIGXCPU"),
        (libc::SIGXFSZ, "SIGXFSZ"),
        (libc::SIGSYS, "SIGSYS"),
    ];
    known
        .iter()
        .find(|(s, _)| *s == signal)
        .map_or_else(|| format!("signal {signal}"), |(_, n)| (*n).to_string())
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
        std::fs::write(path, &out).map_err(io)?;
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
    faults: Vec<FaultRecord>,
    rejoined: Vec<Rejoin>,
}

impl Tally {
    fn add(&mut self, e: &Value) {
        let number = |key: &str| e[key].as_u64().unwrap_or(0);
        match e["kind"].as_str() {
            Some("fallback") => self.fallback_steps += 1,
            Some("link_deactivated") => self.link_deactivations += 1,
            Some("rejected") => self.rejected_messages += number("count"),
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
/// it, appends the `end` event and writes `summary.json`.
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
    let end = Event::End {
        step: last.unwrap_or(0),
        outcome: Outcome::Crashed,
    };
    text.push_str(&serde_json::to_string(&end).expect("events serialise"));
    text.push('\n');
    std::fs::write(&events, text).map_err(|source| CrashError::Io {
        path: events.clone(),
        source,
    })?;
    let r = crate::record::check::recompute(dir)?;
    let plan = &r.world.run;
    let summary = Summary {
        scenario: r.world.name.clone(),
        outcome: Outcome::Crashed,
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
        faults: tally.faults,
        rejoined: tally.rejoined,
        disconnection: None,
        failure: None,
        latency: None,
        crash: Some(Crash {
            signal: match death {
                Death::Signal(s) => Some(s),
                Death::Panic => None,
            },
            cause: death.name(),
            last_step: last,
        }),
    };
    let path = dir.join("summary.json");
    let json = serde_json::to_string_pretty(&summary).expect("the summary serialises");
    std::fs::write(&path, json + "\n").map_err(|source| CrashError::Io { path, source })?;
    // the viewer of the run as completed, as a run that ends by its rules writes
    crate::viewer::write(dir)?;
    Ok(())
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
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn signals_have_names() {
        assert_eq!(Death::Signal(libc::SIGKILL).name(), "SIGKILL");
        assert_eq!(Death::Signal(64).name(), "signal 64");
        assert_eq!(Death::Panic.name(), "panic");
    }
}
