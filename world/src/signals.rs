//! The signals that end a run from outside, as the world engine takes them: SIGINT
//! (Ctrl-C), SIGTERM (`kill`, `timeout`, a service manager) and SIGHUP (a closed terminal).
//! Each stops the run at the next step boundary, like Ctrl-C always did: the step in
//! flight is finished and recorded, the run ends `interrupted`, its summary is written, and
//! the engine exits with 128 + the signal's number (130, 143, 129). One that comes before
//! the first step stops the run before its folder is made.
//!
//! [`install`] is called first thing in the engine, so that no moment of its start is left
//! to the default action (which would kill it and make its supervisor record a crash).

use std::sync::atomic::{AtomicI32, Ordering};

/// The first stopping signal received (0: none).
static RECEIVED: AtomicI32 = AtomicI32::new(0);

/// The signals that stop a run.
pub const STOPPING: [libc::c_int; 3] = [libc::SIGINT, libc::SIGTERM, libc::SIGHUP];

extern "C" fn on_signal(signal: libc::c_int) {
    // async-signal-safe: one atomic store, the first signal wins
    let _ = RECEIVED.compare_exchange(0, signal, Ordering::SeqCst, Ordering::SeqCst);
}

/// Takes SIGINT, SIGTERM and SIGHUP for the rest of the process's life: each is noted,
/// nothing else happens. Without `SA_RESTART`, so that a wait in `ppoll` or a condition
/// variable returns early and looks.
pub fn install() -> std::io::Result<()> {
    for signal in STOPPING {
        // SAFETY: a zeroed sigaction with a handler of the plain signature, empty mask.
        let rc = unsafe {
            let mut sa: libc::sigaction = std::mem::zeroed();
            sa.sa_sigaction = on_signal as *const () as usize;
            libc::sigemptyset(&mut sa.sa_mask);
            libc::sigaction(signal, &sa, std::ptr::null_mut())
        };
        if rc != 0 {
            return Err(std::io::Error::last_os_error());
        }
    }
    Ok(())
}

/// [`install`], then lets the stopping signals through: the supervisor starts its engine
/// with them held, so one that came while it started is taken now, not lost.
pub fn take() -> std::io::Result<()> {
    install()?;
    // SAFETY: a sigset of the stopping signals, unblocked in this thread (the engine's
    // first, before it starts any other).
    let rc = unsafe {
        let mut set: libc::sigset_t = std::mem::zeroed();
        libc::sigemptyset(&mut set);
        for signal in STOPPING {
            libc::sigaddset(&mut set, signal);
        }
        libc::pthread_sigmask(libc::SIG_UNBLOCK, &set, std::ptr::null_mut())
    };
    if rc != 0 {
        return Err(std::io::Error::from_raw_os_error(rc));
    }
    Ok(())
}

/// The stopping signal received so far, if any.
pub fn received() -> Option<i32> {
    match RECEIVED.load(Ordering::SeqCst) {
        0 => None,
        s => Some(s),
    }
}

/// The exit code of a process that stopped on `signal`: 128 + its number.
pub fn exit_code(signal: i32) -> i32 {
    128 + signal
}

/// A signal's name, e.g. `SIGSEGV` for 11 (`signal 64` for one without a name here).
pub fn name(signal: i32) -> String {
    let known = [
        (libc::SIGHUP, "SIGHUP"),
        (libc::SIGINT, "SIGINT"),
        (libc::SIGQUIT, "SIGQUIT"),
        (libc::SIGILL, "SIGILL"),
        (libc::SIGTRAP, "SIGTRAP"),
        (libc::SIGABRT, "SIGABRT"),
        (libc::SIGBUS, "SIGBUS"),
        (libc::SIGFPE, "SIGFPE"),
        (libc::SIGKILL, "SIGKILL"),
        (libc::SIGSEGV, "SIGSEGV"),
        (libc::SIGPIPE, "SIGPIPE"),
        (libc::SIGALRM, "SIGALRM"),
        (libc::SIGTERM, "SIGTERM"),
        (libc::SIGXCPU, "SIGXCPU"),
        (libc::SIGXFSZ, "SIGXFSZ"),
        (libc::SIGSYS, "SIGSYS"),
    ];
    known
        .iter()
        .find(|(s, _)| *s == signal)
        .map_or_else(|| format!("signal {signal}"), |(_, n)| (*n).to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_and_names() {
        assert_eq!(exit_code(libc::SIGINT), 130);
        assert_eq!(exit_code(libc::SIGTERM), 143);
        assert_eq!(exit_code(libc::SIGHUP), 129);
        assert_eq!(name(libc::SIGTERM), "SIGTERM");
        assert_eq!(name(64), "signal 64");
    }
}
