//! `tether-agent`: one follower as its own process, as on an onboard computer. The world
//! starts it (or a person does, against `tether-world run --attach`); it takes its
//! controller from the run's briefing, then answers each view until told to stop.

use clap::Parser;
use std::process::ExitCode;
use std::time::Duration;
use tether_common::ipc;

/// A tether follower process.
#[derive(Debug, Parser)]
#[command(name = "tether-agent", version, about)]
struct Args {
    /// The run to join (the world's `--run`).
    #[arg(long)]
    run: String,
    /// This follower's id, 1..N-1.
    #[arg(long)]
    id: u32,
    /// How long to wait for the world's services (s).
    #[arg(long, default_value_t = 10.0)]
    connect_timeout: f64,
}

fn main() -> ExitCode {
    ipc::init_logging();
    let args = Args::parse();
    let timeout = Duration::from_secs_f64(args.connect_timeout);
    let result = ipc::run_agent(&args.run, args.id, timeout, |config| {
        tether_agent::build(args.id, &config.briefing)
            .map_err(|e| format!("run {:?}: {e}", args.run))
    });
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("tether-agent {}: {e}", args.id);
            ExitCode::FAILURE
        }
    }
}
