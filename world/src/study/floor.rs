//! The floor of the multi-process runtime's latency: a bare iceoryx2 ping-pong between two
//! processes, with the wake-up mechanism the runtime uses (a publish-subscribe sample plus an
//! event notification, the receiver asleep on a listener). `tether-world bench` measures it
//! beside the flock; the child side is the hidden subcommand `tether-world pong`.

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use tether_common::ipc as run_ipc;
use tether_common::ipc::iceoryx2::channel::{self, Channel, ChannelError, Ipc, Receiver, Sender};

/// The end of the exchange.
const STOP: u64 = u64::MAX;

/// One side of the exchange: sends on one channel, receives on the other. Its channels are
/// kept so that they live as long as their ports.
struct End {
    out: Sender<u64>,
    inp: Receiver<u64>,
    _channels: (Channel<u64>, Channel<u64>),
    _node: iceoryx2::prelude::Node<Ipc>,
}

fn err(e: ChannelError) -> String {
    format!("ping-pong: {e}")
}

/// One side: publishes on `out`, listens on `inp`; `create` makes both channels (with
/// iceoryx2's default limits), else they are opened.
fn end(run: &str, out: &str, inp: &str, create: bool) -> Result<End, String> {
    let cfg = run_ipc::config(run).map_err(|e| e.to_string())?;
    let node = channel::node(&cfg, None).map_err(err)?;
    let make = |name: &str| {
        if create {
            Channel::create(&node, name, |b| b, |b| b)
        } else {
            Channel::open(&node, name)
        }
    };
    let (out_ch, in_ch) = (make(out).map_err(err)?, make(inp).map_err(err)?);
    Ok(End {
        out: out_ch.sender().map_err(err)?,
        inp: in_ch.receiver().map_err(err)?,
        _channels: (out_ch, in_ch),
        _node: node,
    })
}

impl End {
    fn send(&self, v: u64) -> Result<(), String> {
        self.out.send_copy(v).map_err(err)
    }

    /// Sleeps on the listener until a sample arrives (or `timeout`).
    fn receive(&self, timeout: Duration) -> Result<Option<u64>, String> {
        let until = Instant::now() + timeout;
        loop {
            if let Some(s) = self.inp.receive().map_err(err)? {
                return Ok(Some(*s.payload()));
            }
            let now = Instant::now();
            if now >= until {
                return Ok(None);
            }
            self.inp.sleep(until - now).map_err(err)?;
        }
    }
}

/// The child side: echoes every ping until told to stop.
pub fn pong(run: &str) -> Result<(), String> {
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
/// monotonic clock (ns). `what` names the floor in an error.
pub(crate) fn round_trips(
    rounds: usize,
    mut send: impl FnMut(u64) -> Result<(), String>,
    mut receive: impl FnMut(Duration) -> Result<Option<u64>, String>,
    what: &str,
) -> Result<Vec<u64>, String> {
    let mut rtt = Vec::with_capacity(rounds);
    for i in 1..=rounds as u64 {
        let t = run_ipc::monotonic_ns();
        send(i)?;
        while receive(Duration::from_secs(5))?.ok_or_else(|| format!("{what}: no answer"))? != i {}
        rtt.push(run_ipc::monotonic_ns() - t);
    }
    Ok(rtt)
}

/// Round-trip times (ns) of `rounds` ping-pongs with a child process.
pub fn ping(rounds: usize) -> Result<Vec<u64>, String> {
    let run = format!("f{}", std::process::id());
    let me = end(&run, "bench/ping", "bench/pong", true)?;
    let exe = std::env::current_exe().map_err(|e| format!("ping-pong: {e}"))?;
    let mut child = Command::new(exe)
        .args(["pong", "--run", &run])
        .stdin(Stdio::null())
        .spawn()
        .map_err(|e| format!("ping-pong: {e}"))?;
    let result = (|| {
        if me.receive(Duration::from_secs(10))?.is_none() {
            return Err("ping-pong: the pong process never came".to_string());
        }
        let rtt = round_trips(
            rounds,
            |v| me.send(v),
            |within| me.receive(within),
            "ping-pong",
        )?;
        me.send(STOP)?;
        Ok(rtt)
    })();
    let _ = child.wait();
    drop(me);
    let _ = run_ipc::remove_run_files(&run);
    result
}
