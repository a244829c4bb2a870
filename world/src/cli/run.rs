//! `tether-world run` and `replay` at the command line: the run plan and the hosting built
//! from the flags, the run folder named, and what comes back printed. The run itself is
//! [`crate::run`].

use super::flags::fault_schedule;
use super::{load, RunArgs};
use crate::flock::processes::Launch;
use crate::record::run_folder;
use crate::record::summary::Summary;
use crate::run::{execute, Output, RunError};
use crate::scenario::Scenario;
use std::path::{Path, PathBuf};
use std::time::Duration;
use tether_common::ipc::zenoh::bundle::{Bundle, Role};
use tether_common::ipc::zenoh::ZenohSettings;
use tether_common::ipc::Remote;
use tether_common::plan::{Pace, Slow};
use tether_common::{Mode, RunPlan, SolverSettings};

/// Runs `args`, writes the run folder and returns the summary and the folder. Without
/// `--out` the folder is a new `runs/<name>/<counter>/` and `runs/<name>/latest` points at
/// it once the run is written; a run that fails before writing anything leaves no empty
/// numbered folder behind.
pub fn run(args: &RunArgs) -> Result<(Summary, PathBuf), Failed> {
    let scenario = load(&args.scenario, &args.overrides)?;
    let plan = args.plan(&scenario);
    if let Some(path) = &args.mcap {
        // before the first step: a file that cannot be written is found now, not after the run
        crate::output::writable_file("--mcap", path).map_err(|e| e.to_string())?;
    }
    let numbered = args.out.is_none();
    let dir = match &args.out {
        Some(out) => out.clone(),
        None => {
            run_folder::fresh(&Path::new("runs").join(&scenario.name)).map_err(|e| e.to_string())?
        }
    };
    if let Some(path) = &args.mcap {
        if let Err(e) = crate::output::refuse_inside("--mcap", path, &dir) {
            if numbered {
                let _ = std::fs::remove_dir(&dir);
            }
            return Err(e.to_string().into());
        }
    }
    let output = Output {
        dir: dir.clone(),
        force: args.force,
        quiet: args.quiet,
        profile: args.profile,
        trace: args.trace.clone(),
        threads: args.threads,
    };
    let summary = match execute(&scenario, &plan, &args.launch()?, &output) {
        Ok(summary) => summary,
        Err(e) => {
            if numbered {
                // removes the folder only if the run wrote nothing into it
                let _ = std::fs::remove_dir(&dir);
            }
            return Err(match e {
                RunError::Interrupted { signal } => Failed::Interrupted(signal),
                e => Failed::Error(e.to_string()),
            });
        }
    };
    if !args.quiet {
        print_summary(&scenario, &summary, &dir);
    }
    if numbered {
        run_folder::link_latest(&dir).map_err(|e| e.to_string())?;
    }
    if let Some(path) = &args.mcap {
        // from the run folder alone, as `export` reads it
        if args.quiet {
            crate::export::mcap(&dir, path).map_err(|e| e.to_string())?;
        } else {
            super::export(&dir, path)?;
        }
    }
    Ok((summary, dir))
}

/// Why `run` made no run.
#[derive(Debug)]
pub enum Failed {
    /// A stopping signal (its number) came before the first step: nothing was written.
    Interrupted(i32),
    /// Anything else, in one line.
    Error(String),
}

impl From<String> for Failed {
    fn from(e: String) -> Self {
        Self::Error(e)
    }
}

/// The closing lines of a run: its outcome and figures, and its profile if it has one.
fn print_summary(scenario: &Scenario, summary: &Summary, dir: &Path) {
    outln!(
        "{}: {} at step {} (min Fiedler {:.3}, min pair distance {:.3} m, solve p50 {:.0} us) -> {}",
        scenario.name,
        summary.outcome.as_str(),
        summary.steps,
        summary.min_fiedler,
        summary.min_agent_distance,
        summary.solve_us.p50,
        dir.display()
    );
    if let Some(p) = &summary.pacing {
        let late: Vec<String> = p
            .agents
            .iter()
            .filter(|a| a.late > 0)
            .map(|a| format!("{} {:.0}%", a.id, 100.0 * a.late_share))
            .collect();
        outln!(
            "paced at {} ms (--late {}): {:.1}% of ticks late{}; oldest applied view {} steps",
            p.pace_ms,
            p.late,
            100.0 * p.late_share,
            if late.is_empty() {
                String::new()
            } else {
                format!(" (agent {})", late.join(", "))
            },
            p.max_age
        );
    }
    if let Some(l) = &summary.latency {
        out!("{}", crate::record::latency::table(l));
    }
}

impl RunArgs {
    /// The run plan these flags ask for on `scenario` (whose agents and step limit `--chaos`
    /// draws over); [`execute`] validates it.
    pub fn plan(&self, scenario: &Scenario) -> RunPlan {
        let (kills, faults) = fault_schedule(self, scenario);
        RunPlan {
            update: self.update,
            mode: self.mode,
            deadline_ms: self.deadline_ms,
            kills,
            faults,
            on_fault: self.on_fault,
            restart_hold_ms: self.restart_hold_ms,
            dump_problems: self.dump_problems,
            controller: self.controller,
            solver: SolverSettings::default(),
            commands: scenario
                .commands
                .clone()
                .into_iter()
                .chain(self.agents.iter().cloned())
                .collect(),
            pace: self.pace_ms.map(|ms| Pace {
                ms,
                late: self.late,
            }),
            slow: self
                .slow
                .iter()
                .map(|&(agent, factor)| Slow { agent, factor })
                .collect(),
        }
    }

    /// The run's name: `--run`, or a fresh one no one can guess (`w<pid>-<random>`).
    pub fn run_name(&self) -> String {
        self.run
            .clone()
            .unwrap_or_else(|| tether_common::run_name::fresh().to_string())
    }

    /// How this sitting hosts the agent processes (the world's bundle of `--keys` read).
    pub fn launch(&self) -> Result<Launch, String> {
        let keys = match &self.keys {
            Some(dir) => Some(
                Bundle::load_for(&dir.join("world"), Role::World)
                    .map_err(|e| format!("--keys {}: {e}", dir.display()))?,
            ),
            None => None,
        };
        Ok(Launch {
            run: self.run_name(),
            attach: self.attach,
            connect_timeout: Duration::from_secs_f64(self.connect_timeout),
            bin_dir: None,
            pin: self.pin,
            remote: self.listen.as_ref().map(|endpoint| Remote {
                settings: ZenohSettings {
                    endpoint: endpoint.clone(),
                    file: self.zenoh_config.clone(),
                    keys,
                },
                ids: self.remote.clone().and_then(|r| r.0),
            }),
            keystore: self.keys.clone(),
            insecure: self.insecure,
        })
    }
}

/// `tether-world replay`: reruns the run in `dir` and says whether its trajectory came out
/// byte-identical.
pub(super) fn replay(
    dir: &Path,
    out: Option<PathBuf>,
    mode: Option<Mode>,
    force: bool,
) -> Result<bool, String> {
    let r = crate::run::replay(dir, out, mode, force).map_err(|e| e.to_string())?;
    if r.paced {
        outln!(
            "paced run: replayed in-process from {}, the answers applied at the ticks it records (no clock)",
            dir.join(crate::record::pacing::FILE).display()
        );
    }
    match r.differs_at {
        None => outln!(
            "identical: {} and {} have the same trajectory.csv ({} bytes)",
            dir.display(),
            r.out.display(),
            r.bytes
        ),
        Some(line) => outln!(
            "DIFFERENT: {} and {} first differ at line {line} of trajectory.csv",
            dir.display(),
            r.out.display()
        ),
    }
    Ok(r.differs_at.is_none())
}
