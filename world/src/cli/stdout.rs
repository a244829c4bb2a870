//! Standard output for the commands' results. Once its reader is gone (`tether-world
//! figures --list | head -3`), what is left is dropped and the command goes on to its end,
//! where `println!` would panic on the closed pipe.

use std::io::Write;
use std::sync::atomic::{AtomicBool, Ordering};

/// Set once a write to standard output failed: nothing more is tried.
static GONE: AtomicBool = AtomicBool::new(false);

/// Writes `args` to standard output and flushes it, unless an earlier write failed.
pub(crate) fn write(args: std::fmt::Arguments) {
    if GONE.load(Ordering::Relaxed) {
        return;
    }
    let mut out = std::io::stdout().lock();
    if out.write_fmt(args).and_then(|()| out.flush()).is_err() {
        GONE.store(true, Ordering::Relaxed);
    }
}
