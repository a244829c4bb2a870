//! Progress of a long job on stderr: a run's steps, a sweep's or a bench's cases.
//!
//! On a terminal it is an indicatif bar. When stderr is not a terminal it is a plain line
//! every [`EVERY`] or at each tenth of the expected count, whichever comes first, and a last
//! line at the end; `--quiet` silences both. The lines (documented in the README,
//! "Progress"):
//!
//! ```text
//! progress: step 120/182 (65%), 24.0/s, eta 2.6s; Fiedler 0.512
//! progress: step 200 (past the expected 182), 24.0/s; Fiedler 0.431
//! finished: step 364 (past the expected 182), 24.0/s, in 15s; reached
//! progress: case 4/8 (50%), 0.50/s, eta 8.0s; last reached
//! ```
//!
//! Lines are written from the job's own calls ([`Progress::set`], [`Progress::inc`]); no
//! thread watches the clock.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::fmt::Display;
use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// The longest time between two plain lines while the job makes progress.
pub const EVERY: Duration = Duration::from_secs(5);

/// Where progress goes: a bar, plain lines or nowhere. Shared by the threads of a sweep
/// (every method takes `&self`).
#[derive(Debug)]
pub struct Progress {
    show: Show,
}

#[derive(Debug)]
enum Show {
    Off,
    Bar {
        bar: ProgressBar,
        unit: &'static str,
        expected: u64,
    },
    Lines {
        pace: Mutex<Pace>,
        started: Instant,
    },
}

impl Progress {
    /// Progress of `expected` units named `unit` (`step`, `case`): a bar when stderr is a
    /// terminal, plain lines when it is not, nothing when `quiet`.
    pub fn new(unit: &'static str, expected: u64, quiet: bool) -> Self {
        let show = if quiet {
            Show::Off
        } else if std::io::stderr().is_terminal() {
            Show::bar(unit, expected, ProgressDrawTarget::stderr())
        } else {
            Show::Lines {
                pace: Mutex::new(Pace::new(unit, expected)),
                started: Instant::now(),
            }
        };
        Self { show }
    }

    /// `done` units are done; `note` is shown beside the count (a run's Fiedler value).
    pub fn set(&self, done: u64, note: impl Display) {
        self.advance(|_| done, note);
    }

    /// One more unit is done; `note` says how it ended.
    pub fn inc(&self, note: impl Display) {
        self.advance(|before| before + 1, note);
    }

    /// The job ended as `end` says (an outcome, or `done`): the bar stops with it, or the
    /// last plain line is written.
    pub fn finish(&self, end: impl Display) {
        match &self.show {
            Show::Off => {}
            Show::Bar { bar, .. } => bar.finish_with_message(end.to_string()),
            Show::Lines { pace, started } => {
                let pace = pace.lock().unwrap_or_else(|e| e.into_inner());
                eprintln!("{}", pace.finished(started.elapsed(), &end));
            }
        }
    }

    fn advance(&self, next: impl FnOnce(u64) -> u64, note: impl Display) {
        match &self.show {
            Show::Off => {}
            Show::Bar {
                bar,
                unit,
                expected,
            } => {
                let done = next(bar.position());
                if done > *expected && bar.length().is_some() {
                    // Past the expected count the bar becomes a plain count.
                    bar.set_style(style(&format!(
                        "{{elapsed_precise}} {unit} {{pos}} (past the expected {expected}) {{spinner}} {{msg}}"
                    )));
                    bar.unset_length();
                }
                bar.set_message(note.to_string());
                bar.set_position(done);
            }
            Show::Lines { pace, started } => {
                let mut pace = pace.lock().unwrap_or_else(|e| e.into_inner());
                let done = next(pace.done);
                if let Some(line) = pace.at(done, started.elapsed(), &note) {
                    eprintln!("{line}");
                }
            }
        }
    }
}

impl Show {
    /// A bar of `expected` units drawn on `target`.
    fn bar(unit: &'static str, expected: u64, target: ProgressDrawTarget) -> Self {
        let bar = ProgressBar::with_draw_target(Some(expected), target);
        bar.set_style(style(&format!(
            "{{elapsed_precise}} {unit} {{pos}}/{{len}} {{wide_bar}} {{msg}}"
        )));
        Show::Bar {
            bar,
            unit,
            expected,
        }
    }
}

/// A bar style from one of this module's own templates.
fn style(template: &str) -> ProgressStyle {
    ProgressStyle::with_template(template).unwrap_or_else(|_| ProgressStyle::default_bar())
}

/// When to write a plain line and what it says: the decision alone, on a clock the caller
/// gives (the time since the job started).
#[derive(Debug, Clone)]
pub struct Pace {
    unit: &'static str,
    expected: u64,
    done: u64,
    last_line: Duration,
    /// The tenth of `expected` reached at the last line (11 once past it).
    last_tenth: u64,
}

impl Pace {
    /// Nothing done yet, of `expected` units named `unit`.
    pub fn new(unit: &'static str, expected: u64) -> Self {
        Self {
            unit,
            expected,
            done: 0,
            last_line: Duration::ZERO,
            last_tenth: 0,
        }
    }

    /// `done` units are done `now` after the start: the line to write, if one is due ([`EVERY`]
    /// after the last one, or a new tenth of the expected count, or the first unit past it).
    pub fn at(&mut self, done: u64, now: Duration, note: &dyn Display) -> Option<String> {
        self.done = done;
        let tenth = self.tenth(done);
        let due = tenth > self.last_tenth || now.saturating_sub(self.last_line) >= EVERY;
        if !due || done == 0 {
            return None;
        }
        self.last_line = now;
        self.last_tenth = tenth;
        Some(format!("progress: {}", self.status(now, true, note)))
    }

    /// The last line, `now` after the start, the job ended as `end` says.
    pub fn finished(&self, now: Duration, end: &dyn Display) -> String {
        format!("finished: {}", self.status(now, false, end))
    }

    fn tenth(&self, done: u64) -> u64 {
        if done > self.expected {
            11
        } else {
            (done * 10).checked_div(self.expected).unwrap_or(10)
        }
    }

    /// `step 120/182 (65%), 24.0/s, eta 2.6s; NOTE` (with the time left while `running`,
    /// else the time taken).
    fn status(&self, now: Duration, running: bool, note: &dyn Display) -> String {
        let (done, expected) = (self.done, self.expected);
        let secs = now.as_secs_f64();
        let rate = if secs > 0.0 { done as f64 / secs } else { 0.0 };
        let mut s = if done <= expected {
            let percent = (done * 100).checked_div(expected).unwrap_or(100);
            format!("{} {done}/{expected} ({percent}%)", self.unit)
        } else {
            format!("{} {done} (past the expected {expected})", self.unit)
        };
        s.push_str(&format!(", {}/s", per_second(rate)));
        if !running {
            s.push_str(&format!(", in {}", seconds(secs)));
        } else if done < expected && rate > 0.0 {
            s.push_str(&format!(
                ", eta {}",
                seconds((expected - done) as f64 / rate)
            ));
        }
        let note = note.to_string();
        if !note.is_empty() {
            s.push_str("; ");
            s.push_str(&note);
        }
        s
    }
}

/// A rate with two significant digits below 10, whole above.
fn per_second(rate: f64) -> String {
    if rate >= 10.0 {
        format!("{rate:.0}")
    } else if rate >= 1.0 {
        format!("{rate:.1}")
    } else {
        format!("{rate:.2}")
    }
}

/// `2.6s`, `15s`, `7m18s`, `1h02m`.
fn seconds(s: f64) -> String {
    let whole = s.round() as u64;
    if s < 10.0 {
        format!("{s:.1}s")
    } else if whole < 60 {
        format!("{whole}s")
    } else if whole < 3600 {
        format!("{}m{:02}s", whole / 60, whole % 60)
    } else {
        format!("{}h{:02}m", whole / 3600, whole % 3600 / 60)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ms(n: u64) -> Duration {
        Duration::from_millis(n)
    }

    /// Drives `pace` through `steps` (done, now in ms) and returns the steps that wrote a line.
    fn lines_at(pace: &mut Pace, steps: &[(u64, u64)]) -> Vec<u64> {
        steps
            .iter()
            .filter_map(|&(done, now)| pace.at(done, ms(now), &"").map(|_| done))
            .collect()
    }

    #[test]
    fn a_fast_job_writes_a_line_at_each_tenth_and_none_between() {
        let mut pace = Pace::new("step", 100);
        let steps: Vec<(u64, u64)> = (1..=100).map(|k| (k, k * 10)).collect();
        assert_eq!(
            lines_at(&mut pace, &steps),
            vec![10, 20, 30, 40, 50, 60, 70, 80, 90, 100]
        );
    }

    #[test]
    fn a_slow_job_writes_a_line_every_five_seconds_between_tenths() {
        let mut pace = Pace::new("case", 1000);
        // one case every 2 s: the first tenth is 200 s away
        let steps: Vec<(u64, u64)> = (1..=10).map(|k| (k, k * 2000)).collect();
        // lines at 6 s (case 3), 12 s (case 6), 18 s (case 9)
        assert_eq!(lines_at(&mut pace, &steps), vec![3, 6, 9]);
    }

    #[test]
    fn past_the_expected_count_one_line_then_only_every_five_seconds() {
        let mut pace = Pace::new("step", 10);
        let steps: Vec<(u64, u64)> = (1..=40).map(|k| (k, k * 400)).collect();
        let at = lines_at(&mut pace, &steps);
        // every step is a tenth up to 10, step 11 is the first past it, then 5 s apart
        assert_eq!(at, vec![1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 24, 37]);
        let line = pace.at(50, ms(30_000), &"Fiedler 0.400").expect("due");
        assert_eq!(
            line,
            "progress: step 50 (past the expected 10), 1.7/s; Fiedler 0.400"
        );
    }

    #[test]
    fn lines_say_the_count_the_rate_and_the_time_left() {
        let mut pace = Pace::new("case", 8);
        assert_eq!(
            pace.at(0, ms(6000), &"x"),
            None,
            "nothing done, nothing said"
        );
        let line = pace
            .at(4, ms(8000), &"last reached")
            .expect("half way is due");
        assert_eq!(
            line,
            "progress: case 4/8 (50%), 0.50/s, eta 8.0s; last reached"
        );
        assert_eq!(
            pace.finished(ms(16_000), &"done"),
            "finished: case 4/8 (50%), 0.25/s, in 16s; done"
        );
        let mut run = Pace::new("step", 182);
        run.at(120, ms(5000), &"");
        assert_eq!(
            run.finished(ms(500_000), &"reached"),
            "finished: step 120/182 (65%), 0.24/s, in 8m20s; reached"
        );
    }

    #[test]
    fn nothing_to_do_still_ends_with_a_line() {
        let pace = Pace::new("case", 0);
        assert_eq!(
            pace.finished(Duration::ZERO, &"done"),
            "finished: case 0/0 (100%), 0.00/s, in 0.0s; done"
        );
    }

    #[test]
    fn durations_read_as_seconds_minutes_or_hours() {
        assert_eq!(seconds(2.64), "2.6s");
        assert_eq!(seconds(15.2), "15s");
        assert_eq!(seconds(438.0), "7m18s");
        assert_eq!(seconds(3720.0), "1h02m");
        assert_eq!(per_second(24.04), "24");
        assert_eq!(per_second(2.44), "2.4");
    }

    #[test]
    fn the_bar_counts_against_the_expected_steps_then_becomes_a_count() {
        let p = Progress {
            show: Show::bar("step", 81, ProgressDrawTarget::hidden()),
        };
        let Show::Bar { bar, .. } = &p.show else {
            unreachable!("a bar")
        };
        p.set(81, "Fiedler 0.382");
        assert_eq!((bar.position(), bar.length()), (81, Some(81)));
        p.set(82, "Fiedler 0.382");
        assert_eq!(
            (bar.position(), bar.length()),
            (82, None),
            "no total past it"
        );
        p.inc("x");
        assert_eq!(bar.position(), 83);
        p.finish("reached");
        assert!(bar.is_finished());
        assert_eq!(bar.message(), "reached", "the end shows the outcome");
    }

    #[test]
    fn quiet_progress_takes_every_call_and_shows_nothing() {
        let p = Progress::new("step", 3, true);
        assert!(matches!(p.show, Show::Off));
        p.set(1, "a");
        p.inc("b");
        p.finish("reached");
    }
}
