//! Logging for every tether process.

/// Logging for every tether process: `tracing` to stderr, filtered by `RUST_LOG` (default
/// `warn`, and `error` for Zenoh, whose every session open warns that its scouting delay
/// elapsed); iceoryx2's own log goes through the same subscriber, at the level of
/// `IOX2_LOG_LEVEL` (default `error`, so its notices stay quiet).
pub fn init_logging() {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn,zenoh=error"));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .try_init();
    iceoryx2::prelude::set_log_level_from_env_or(iceoryx2::prelude::LogLevel::Error);
}
