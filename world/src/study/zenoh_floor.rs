//! The floor of the Zenoh transport's latency: a bare Zenoh ping-pong between two processes
//! over loopback TCP, with the synchronous API the transport uses (every builder ends in
//! `.wait()`, the receiver asleep in its subscriber's `recv_timeout`). `tether-world bench`
//! measures it beside the iceoryx2 floor ([`crate::study::floor`]); the child side is the
//! hidden `tether-world pong --zenoh ENDPOINT`.

use std::net::{Ipv4Addr, TcpListener};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use tether_common::ipc::zenoh::{config, ZenohSettings};
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::sample::Sample;
use zenoh::{handlers::FifoChannelHandler, Session, Wait};

/// The end of the exchange.
const STOP: u64 = u64::MAX;
/// How often the bench repeats its first ping until the child's answer shows the routes up.
const HELLO_EVERY: Duration = Duration::from_millis(50);

fn err(e: impl std::fmt::Display) -> String {
    format!("zenoh ping-pong: {e}")
}

/// The session of one side, configured as the transport's are ([`config`]): explicit
/// endpoints, peer mode, multicast scouting off, the run's lease. The bench listens as the
/// world does; the child connects as an agent does.
fn session(endpoint: &str, listen: bool) -> Result<Session, String> {
    let settings = ZenohSettings {
        endpoint: endpoint.to_string(),
        file: None,
    };
    let c = if listen {
        config::world(&settings)
    } else {
        config::agent(&settings, Duration::from_secs(2))
    }
    .map_err(err)?;
    zenoh::open(c).wait().map_err(err)
}

/// One side of the exchange: publishes on `tether/<run>/bench/<out>`, subscribes to
/// `tether/<run>/bench/<inp>`. The session is kept so that it outlives its ports.
struct End {
    out: Publisher<'static>,
    inp: Subscriber<FifoChannelHandler<Sample>>,
    session: Session,
}

impl End {
    fn new(session: Session, run: &str, out: &str, inp: &str) -> Result<Self, String> {
        let inp = session
            .declare_subscriber(format!("tether/{run}/bench/{inp}"))
            .wait()
            .map_err(err)?;
        let out = session
            .declare_publisher(format!("tether/{run}/bench/{out}"))
            .wait()
            .map_err(err)?;
        Ok(Self { out, inp, session })
    }

    fn send(&self, v: u64) -> Result<(), String> {
        self.out.put(v.to_le_bytes().to_vec()).wait().map_err(err)
    }

    /// Sleeps in the subscriber until a value arrives (or `timeout`).
    fn receive(&self, timeout: Duration) -> Result<Option<u64>, String> {
        let Some(s) = self.inp.recv_timeout(timeout).map_err(err)? else {
            return Ok(None);
        };
        let bytes = s.payload().to_bytes();
        let v: [u8; 8] = bytes[..]
            .try_into()
            .map_err(|_| err(format!("a payload of {} bytes, not 8", bytes.len())))?;
        Ok(Some(u64::from_le_bytes(v)))
    }

    fn close(self) {
        let End { out, inp, session } = self;
        drop((out, inp));
        let _ = session.close().wait();
    }
}

/// The child side: connects to `endpoint` and echoes every ping until told to stop (or 10 s
/// of silence).
pub fn pong(run: &str, endpoint: &str) -> Result<(), String> {
    let me = End::new(session(endpoint, false)?, run, "pong", "ping")?;
    let r = (|| loop {
        match me.receive(Duration::from_secs(10))? {
            Some(STOP) | None => return Ok(()),
            Some(v) => me.send(v)?,
        }
    })();
    me.close();
    r
}

/// A free TCP port on 127.0.0.1 (bound, then released for the session to take).
pub fn free_port() -> Result<u16, String> {
    let l = TcpListener::bind((Ipv4Addr::LOCALHOST, 0)).map_err(err)?;
    Ok(l.local_addr().map_err(err)?.port())
}

/// Round-trip times (ns) of `rounds` ping-pongs over loopback TCP with a child process.
pub fn ping(rounds: usize) -> Result<Vec<u64>, String> {
    let run = format!("z{}", std::process::id());
    let endpoint = format!("tcp/127.0.0.1:{}", free_port()?);
    let me = End::new(session(&endpoint, true)?, &run, "ping", "pong")?;
    let exe = std::env::current_exe().map_err(err)?;
    let mut child = Command::new(exe)
        .args(["pong", "--run", &run, "--zenoh", &endpoint])
        .stdin(Stdio::null())
        .spawn()
        .map_err(err)?;
    let result = (|| {
        // A put before the child's subscription has reached this session is lost: repeat
        // the hello until it is echoed.
        let until = Instant::now() + Duration::from_secs(10);
        loop {
            me.send(0)?;
            if me.receive(HELLO_EVERY)? == Some(0) {
                break;
            }
            if Instant::now() >= until {
                return Err(err("the pong process never answered"));
            }
        }
        crate::study::floor::round_trips(
            rounds,
            |v| me.send(v),
            |within| me.receive(within),
            "zenoh ping-pong",
        )
    })();
    let _ = me.send(STOP);
    let _ = child.wait();
    me.close();
    result
}
