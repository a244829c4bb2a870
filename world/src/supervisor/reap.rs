//! Stopping and reaping the agents a dead engine left to its supervisor (their subreaper):
//! SIGTERM, then SIGKILL after a grace, every wait a blocking one.

use std::time::{Duration, Instant};

/// Blocks SIGCHLD in the calling thread (and the threads it starts), so that
/// [`stop_children`] can sleep in `sigtimedwait` until a child exits. Call before starting
/// any other thread; the engine unblocks it before its `exec`.
pub(super) fn block_sigchld() -> Result<(), super::SuperviseError> {
    // SAFETY: a sigset built with sigemptyset/sigaddset, passed to pthread_sigmask.
    let rc = unsafe {
        let mut set: libc::sigset_t = std::mem::zeroed();
        libc::sigemptyset(&mut set);
        libc::sigaddset(&mut set, libc::SIGCHLD);
        libc::pthread_sigmask(libc::SIG_BLOCK, &set, std::ptr::null_mut())
    };
    if rc != 0 {
        return Err(super::SuperviseError::Os(
            "cannot block SIGCHLD",
            std::io::Error::from_raw_os_error(rc),
        ));
    }
    Ok(())
}

/// The pids of this process's living children, from `/proc/*/stat` (field 4, the parent,
/// after the command name in parentheses, which may hold spaces).
fn children() -> Vec<libc::pid_t> {
    // SAFETY: getpid takes nothing and cannot fail.
    let me = unsafe { libc::getpid() };
    let Ok(entries) = std::fs::read_dir("/proc") else {
        return Vec::new();
    };
    entries
        .flatten()
        .filter_map(|e| {
            let pid: libc::pid_t = e.file_name().to_str()?.parse().ok()?;
            let stat = std::fs::read_to_string(e.path().join("stat")).ok()?;
            let rest = &stat[stat.rfind(')')? + 1..];
            let mut fields = rest.split_whitespace();
            let state = fields.next()?;
            let ppid: libc::pid_t = fields.next()?.parse().ok()?;
            (ppid == me && state != "Z").then_some(pid)
        })
        .collect()
}

/// Reaps every child that has exited; `false` once there is no child left at all.
fn reap_exited() -> bool {
    loop {
        let mut status = 0;
        // SAFETY: waitpid on any child, without blocking.
        match unsafe { libc::waitpid(-1, &mut status, libc::WNOHANG) } {
            0 => return true,
            pid if pid > 0 => continue,
            _ => return std::io::Error::last_os_error().raw_os_error() != Some(libc::ECHILD),
        }
    }
}

/// Sends `signal` to every living child; returns how many there were.
fn signal_children(signal: libc::c_int) -> usize {
    let pids = children();
    for &pid in &pids {
        // SAFETY: a signal to our own child.
        unsafe { libc::kill(pid, signal) };
    }
    pids.len()
}

/// Sleeps until a child changes state or `timeout` passes (SIGCHLD is blocked, see
/// [`block_sigchld`]).
fn wait_sigchld(timeout: Duration) {
    // SAFETY: a sigset of SIGCHLD and a timespec, both on the stack.
    unsafe {
        let mut set: libc::sigset_t = std::mem::zeroed();
        libc::sigemptyset(&mut set);
        libc::sigaddset(&mut set, libc::SIGCHLD);
        let ts = libc::timespec {
            tv_sec: timeout.as_secs() as libc::time_t,
            tv_nsec: timeout.subsec_nanos() as libc::c_long,
        };
        libc::sigtimedwait(&set, std::ptr::null_mut(), &ts);
    }
}

/// Stops every child of this process (the agents a dead engine left): SIGTERM, then after
/// `grace` SIGKILL to those still there, and reaps them all. Returns how many were running.
pub(super) fn stop_children(grace: Duration) -> usize {
    let running = signal_children(libc::SIGTERM);
    let until = Instant::now() + grace;
    while reap_exited() {
        let now = Instant::now();
        if now >= until {
            signal_children(libc::SIGKILL);
            // SIGKILL cannot be caught: every child exits; wait for each in turn
            let mut status = 0;
            // SAFETY: a blocking waitpid on any child, until none is left (ECHILD).
            while unsafe { libc::waitpid(-1, &mut status, 0) } > 0 {}
            break;
        }
        wait_sigchld(until - now);
    }
    running
}
