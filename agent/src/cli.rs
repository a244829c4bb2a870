//! The `tether-agent` command line: one follower as its own process, as on an onboard
//! computer. The world starts it (or a person does, against `tether-world run --attach`);
//! it takes its controller from the run's briefing, then answers each view until told to
//! stop.

use clap::Parser;
use std::process::ExitCode;
use tether_common::ipc;

/// A tether follower process.
#[derive(Debug, Parser)]
#[command(name = "tether-agent", version, about)]
pub struct Cli {
    /// How it joins its run.
    #[command(flatten)]
    pub join: ipc::JoinArgs,
    /// This follower's id, 1..N-1.
    #[arg(long)]
    pub id: u32,
}

/// Runs `tether-agent` with the process's arguments; its exit code.
pub fn main() -> ExitCode {
    ipc::init_logging();
    let Cli { join, id } = Cli::parse();
    let zenoh = match join.zenoh() {
        Ok(z) => z,
        Err(e) => {
            eprintln!("tether-agent {id}: --keys {e}");
            return ExitCode::FAILURE;
        }
    };
    let ended = ipc::run_agent(&join.run, id, join.timeout(), zenoh.as_ref(), |config| {
        crate::build(id, &config.briefing).map_err(|e| format!("run {:?}: {e}", join.run))
    });
    ipc::exit_code(&format!("tether-agent {id}"), ended)
}
