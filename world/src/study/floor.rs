//! The floor of the multi-process runtime's latency: a bare iceoryx2 ping-pong between two
//! processes, with the wake-up mechanism the runtime uses (a publish-subscribe sample plus an
//! event notification, the receiver asleep on a listener). `tether-world bench` measures it
//! beside the flock; the child side is the hidden subcommand `tether-world pong`.

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use tether_common::ipc as run_ipc;
use tether_common::ipc::iceoryx2::channel::{self, Channel, ChannelError, Ipc, Receiver, Sender};
use tether_common::run_name::RunNameError;
use thiserror::Error;

/// The end of the exchange.
const STOP: u64 = u64::MAX;

/// Why the iceoryx2 ping-pong (either side of it) could not be measured.
#[derive(Debug, Error)]
pub enum PingPongError {
    /// The run name gives no iceoryx2 configuration.
    #[error(transparent)]
    RunName(#[from] RunNameError),
    /// iceoryx2 refused (a node, a channel, a port, a send, a receive, a sleep).
    #[error("ping-pong: {0}")]
    Channel(#[from] ChannelError),
    /// The pong process could not be started.
    #[error("ping-pong: {0}")]
    Spawn(#[source] std::io::Error),
    /// The pong process did not say it was ready within 10 s.
    #[error("ping-pong: the pong process never came")]
    NoPong,
    /// A round trip had no answer within 5 s.
    #[error("ping-pong: no answer")]
    NoAnswer {
        /// The round (from 1) that had none.
        round: u64,
    },
}

/// One side of the exchange: sends on one channel, receives on the other. Its channels are
/// kept so that they live as long as their ports.
struct End {
    out: Sender<u64>,
    inp: Receiver<u64>,
    _channels: (Channel<u64>, Channel<u64>),
    _node: iceoryx2::prelude::Node<Ipc>,
}

/// One side: publishes on `out`, listens on `inp`; `create` makes both channels (with
/// iceoryx2's default limits), else they are opened.
fn end(run: &str, out: &str, inp: &str, create: bool) -> Result<End, PingPongError> {
    let cfg = run_ipc::config(run)?;
    let node = channel::node(&cfg, None)?;
    let make = |name: &str| {
        if create {
            Channel::create(&node, name, |b| b, |b| b)
        } else {
            Channel::open(&node, name)
        }
    };
    let (out_ch, in_ch) = (make(out)?, make(inp)?);
    Ok(End {
        out: out_ch.sender()?,
        inp: in_ch.receiver()?,
        _channels: (out_ch, in_ch),
        _node: node,
    })
}

impl End {
    fn send(&self, v: u64) -> Result<(), PingPongError> {
        Ok(self.out.send_copy(v)?)
    }

    /// Sleeps on the listener until a sample arrives (or `timeout`).
    fn receive(&self, timeout: Duration) -> Result<Option<u64>, PingPongError> {
        let until = Instant::now() + timeout;
        loop {
            if let Some(s) = self.inp.receive()? {
                return Ok(Some(*s.payload()));
            }
            let now = Instant::now();
            if now >= until {
                return Ok(None);
            }
            self.inp.sleep(until - now)?;
        }
    }
}

/// The child side: echoes every ping until told to stop.
pub fn pong(run: &str) -> Result<(), PingPongError> {
    let me = end(run, "bench/pong", "bench/ping", false)?;
    me.send(0)?; // ready
    loop {
        match me.receive(Duration::from_secs(10))? {
            Some(STOP) | None => return Ok(()),
            Some(v) => me.send(v)?,
        }
    }
}

/// The timing loop of both floors: `rounds` round trips, each the value `i` sent with `send`
/// and waited for with `receive` (5 s at most, earlier values skipped), on this host's
/// monotonic clock (ns). `no_answer` is the floor's error for a round without one.
pub(crate) fn round_trips<E>(
    rounds: usize,
    mut send: impl FnMut(u64) -> Result<(), E>,
    mut receive: impl FnMut(Duration) -> Result<Option<u64>, E>,
    no_answer: impl Fn(u64) -> E,
) -> Result<Vec<u64>, E> {
    let mut rtt = Vec::with_capacity(rounds);
    for i in 1..=rounds as u64 {
        let t = run_ipc::monotonic_ns();
        send(i)?;
        while receive(Duration::from_secs(5))?.ok_or_else(|| no_answer(i))? != i {}
        rtt.push(run_ipc::monotonic_ns() - t);
    }
    Ok(rtt)
}

/// Round-trip times (ns) of `rounds` ping-pongs with a child process.
pub fn ping(rounds: usize) -> Result<Vec<u64>, PingPongError> {
    let run = format!("f{}", std::process::id());
    let me = end(&run, "bench/ping", "bench/pong", true)?;
    let exe = std::env::current_exe().map_err(PingPongError::Spawn)?;
    let mut child = Command::new(exe)
        .args(["pong", "--run", &run])
        .stdin(Stdio::null())
        .spawn()
        .map_err(PingPongError::Spawn)?;
    let result = (|| {
        if me.receive(Duration::from_secs(10))?.is_none() {
            return Err(PingPongError::NoPong);
        }
        let rtt = round_trips(
            rounds,
            |v| me.send(v),
            |within| me.receive(within),
            |round| PingPongError::NoAnswer { round },
        )?;
        me.send(STOP)?;
        Ok(rtt)
    })();
    let _ = child.wait();
    drop(me);
    let _ = run_ipc::remove_run_files(&run);
    result
}
