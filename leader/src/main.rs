//! `tether-leader`: the leader as its own process. It is agent N of its run, takes its path
//! and speed from the run, and moves along the path whatever the followers do.

use clap::Parser;
use std::process::ExitCode;
use std::time::Duration;
use tether_common::ipc;

/// The tether leader process.
#[derive(Debug, Parser)]
#[command(name = "tether-leader", version, about)]
struct Args {
    /// The run to join (the world's `--run`).
    #[arg(long)]
    run: String,
    /// How long to wait for the world's services (s).
    #[arg(long, default_value_t = 10.0)]
    connect_timeout: f64,
}

fn main() -> ExitCode {
    ipc::init_logging();
    let args = Args::parse();
    let timeout = Duration::from_secs_f64(args.connect_timeout);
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
