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
    let Args { join: args } = Args::parse();
    let timeout = args.timeout();
    // The leader's id is N, known only once the run configuration arrives: read it first.
    let result = ipc::read_config(&args.run, timeout)
        .map_err(ipc::AgentError::from)
        .and_then(|config| {
            let n = config.briefing.leader();
            ipc::run_agent(&args.run, n, timeout, |c| {
                Ok(tether_leader::build(&c.briefing))
            })
        });
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("tether-leader: {e}");
            ExitCode::FAILURE
        }
    }
}
