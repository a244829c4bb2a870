//! How long the world waits for its agents' hellos ([`HelloWait`]): at the start the wait
//! grows with N (every agent process builds its controller on the same cores, so on a loaded
//! machine the last hello comes later the more there are), and every hello that comes
//! extends it, so that a flock still connecting is never cut off while a stalled one is.
//! The wait for the agents to exit at the end ([`stop_grace`]) grows with N the same way.

use std::time::{Duration, Instant};

/// Agents whose start `--connect-timeout` covers on its own; each further block of this many
/// adds one more `--connect-timeout` to the first wait.
pub(super) const AGENTS_PER_TIMEOUT: usize = 64;

/// The wait for hellos: `first` from its start, extended to `stall` past each hello.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct HelloWait {
    first: Duration,
    stall: Duration,
}

impl HelloWait {
    /// The start of a run of `agents`: `timeout` x ceil(N / [`AGENTS_PER_TIMEOUT`]) at first
    /// (20 s up to 64 agents, 80 s for 256 at the default), and `timeout` past the last hello.
    pub(super) fn start(timeout: Duration, agents: usize) -> Self {
        let blocks = blocks(agents);
        Self {
            first: timeout.saturating_mul(blocks),
            stall: timeout,
        }
    }

    /// One agent (a restarted one rejoining): `timeout`.
    pub(super) fn one(timeout: Duration) -> Self {
        Self {
            first: timeout,
            stall: timeout,
        }
    }

    /// When the wait begun at `began` ends if no hello comes.
    pub(super) fn until(&self, began: Instant) -> Instant {
        began + self.first
    }

    /// The end of the wait once a hello came at `now`: never sooner than before.
    pub(super) fn extended(&self, until: Instant, now: Instant) -> Instant {
        until.max(now + self.stall)
    }
}

/// How long the agents of a run of `agents` are given to exit once told to stop, before
/// those still running are killed: 2 s per [`AGENTS_PER_TIMEOUT`] agents (256 processes
/// leaving on 2 cores take more than the 2 s that 64 do).
pub(super) fn stop_grace(agents: usize) -> Duration {
    Duration::from_secs(2).saturating_mul(blocks(agents))
}

/// ceil(N / [`AGENTS_PER_TIMEOUT`]), at least 1: how many times a wait of one block's length
/// a run of `agents` is given.
fn blocks(agents: usize) -> u32 {
    agents.div_ceil(AGENTS_PER_TIMEOUT).max(1) as u32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_first_wait_grows_with_n_and_each_hello_extends_it() {
        let t = Duration::from_secs(20);
        assert_eq!(HelloWait::start(t, 5), HelloWait::one(t));
        assert_eq!(HelloWait::start(t, 64).first, t);
        assert_eq!(HelloWait::start(t, 65).first, 2 * t);
        assert_eq!(HelloWait::start(t, 256).first, 4 * t);
        let w = HelloWait::one(t);
        let began = Instant::now();
        let until = w.until(began);
        assert_eq!(w.extended(until, began), until);
        let later = began + Duration::from_secs(15);
        assert_eq!(w.extended(until, later), later + t);
    }

    #[test]
    fn the_stop_grace_grows_with_n() {
        assert_eq!(stop_grace(5), Duration::from_secs(2));
        assert_eq!(stop_grace(64), Duration::from_secs(2));
        assert_eq!(stop_grace(256), Duration::from_secs(8));
    }
}
