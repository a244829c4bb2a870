//! The `tether-leader` command line: the leader as its own process. It is agent N of its
//! run, takes its path and speed from the run, and moves along the path whatever the
//! followers do.

use clap::Parser;
use std::process::ExitCode;
use tether_common::ipc;

/// The tether leader process.
#[derive(Debug, Parser)]
#[command(name = "tether-leader", version, about)]
pub struct Cli {
    /// How it joins its run.
    #[command(flatten)]
    pub join: ipc::JoinArgs,
}

/// Runs `tether-leader` with the process's arguments; its exit code.
pub fn main() -> ExitCode {
    ipc::init_logging();
    let Cli { join } = Cli::parse();
    let zenoh = match join.zenoh() {
        Ok(z) => z,
        Err(e) => {
            eprintln!("tether-leader: --keys {e}");
            return ExitCode::FAILURE;
        }
    };
    let ended = ipc::run_leader(&join.run, join.timeout(), zenoh.as_ref(), |c| {
        Ok(crate::build(&c.briefing))
    });
    ipc::exit_code("tether-leader", ended)
}
