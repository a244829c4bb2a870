//! `tether-leader`: the leader as its own process. It is agent N of its run, takes its path
//! and speed from the run, and moves along the path whatever the followers do.

use clap::Parser;
use std::process::ExitCode;
use tether_common::ipc;

/// The tether leader process.
#[derive(Debug, Parser)]
#[command(name = "tether-leader", version, about)]
struct Args {
    #[command(flatten)]
    join: ipc::JoinArgs,
}

fn main() -> ExitCode {
    ipc::init_logging();
    let Args { join } = Args::parse();
    let ended = ipc::run_leader(&join.run, join.timeout(), join.zenoh().as_ref(), |c| {
        Ok(tether_leader::build(&c.briefing))
    });
    ipc::exit_code("tether-leader", ended)
}

/// mimalloc, as in the world and the agents (whose solves and views allocate many small
/// vectors per step).
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;
