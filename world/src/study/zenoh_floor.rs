//! The floor of the Zenoh transport's latency: a bare Zenoh ping-pong between two processes
//! over loopback TCP, with the synchronous API the transport uses (every builder ends in
//! `.wait()`, the receiver asleep in its subscriber's `recv_timeout`). `tether-world bench`
//! measures it beside the iceoryx2 floor ([`crate::study::floor`]); the child side is the
//! hidden `tether-world pong --zenoh ENDPOINT`.

use std::net::{Ipv4Addr, TcpListener};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use tether_common::ipc::zenoh::config::ConfigError;
use tether_common::ipc::zenoh::{config, ZenohSettings};
use thiserror::Error;
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::sample::Sample;
use zenoh::{handlers::FifoChannelHandler, Session, Wait};

/// The end of the exchange.
const STOP: u64 = u64::MAX;
/// How often the bench repeats its first ping until the child's answer shows the routes up.
const HELLO_EVERY: Duration = Duration::from_millis(50);

/// Why the Zenoh ping-pong (either side of it) could not be measured.
#[derive(Debug, Error)]
pub enum ZenohPingPongError {
    /// The session's configuration could not be built.
    #[error("zenoh ping-pong: {0}")]
    Config(#[from] ConfigError),
    /// The session could not be opened (nothing listens at the endpoint, say).
    #[error("zenoh ping-pong: {source}")]
    Session {
        /// The endpoint listened on or connected to.
        endpoint: String,
        /// Zenoh's error.
        source: zenoh::Error,
    },
    /// A publisher or subscriber could not be declared.
    #[error("zenoh ping-pong: {source}")]
    Declare {
        /// Its key expression.
        key: String,
        /// Zenoh's error.
        source: zenoh::Error,
    },
    /// A value could not be sent or received.
    #[error("zenoh ping-pong: {0}")]
    Exchange(#[source] zenoh::Error),
    /// A value that is not a `u64`.
    #[error("zenoh ping-pong: a payload of {bytes} bytes, not 8")]
    Payload {
        /// The payload's size.
        bytes: usize,
    },
    /// No free TCP port on 127.0.0.1.
    #[error("zenoh ping-pong: {0}")]
    Port(#[source] std::io::Error),
    /// The pong process could not be started.
    #[error("zenoh ping-pong: {0}")]
    Spawn(#[source] std::io::Error),
    /// The pong process did not answer the hello within 10 s.
    #[error("zenoh ping-pong: the pong process never answered")]
    NoPong,
    /// A round trip had no answer within 5 s.
    #[error("zenoh ping-pong: no answer")]
    NoAnswer {
        /// The round (from 1) that had none.
        round: u64,
    },
}

/// The session of one side, configured as the transport's are ([`config`]): explicit
/// endpoints, peer mode, multicast scouting off, the run's lease. The bench listens as the
/// world does; the child connects as an agent does.
fn session(endpoint: &str, listen: bool) -> Result<Session, ZenohPingPongError> {
    let settings = ZenohSettings::plain(endpoint);
    let c = if listen {
        config::world(&settings, "floor", [])
    } else {
        config::agent(&settings, Duration::from_secs(2))
    }?;
    zenoh::open(c)
        .wait()
        .map_err(|source| ZenohPingPongError::Session {
            endpoint: endpoint.to_string(),
            source,
        })
}

/// One side of the exchange: publishes on `tether/<run>/bench/<out>`, subscribes to
/// `tether/<run>/bench/<inp>`. The session is kept so that it outlives its ports.
struct End {
    out: Publisher<'static>,
    inp: Subscriber<FifoChannelHandler<Sample>>,
    session: Session,
}

impl End {
    fn new(session: Session, run: &str, out: &str, inp: &str) -> Result<Self, ZenohPingPongError> {
        let declared = |key: String| move |source| ZenohPingPongError::Declare { key, source };
        let key = format!("tether/{run}/bench/{inp}");
        let inp = session
            .declare_subscriber(key.clone())
            .wait()
            .map_err(declared(key))?;
        let key = format!("tether/{run}/bench/{out}");
        let out = session
            .declare_publisher(key.clone())
            .wait()
            .map_err(declared(key))?;
        Ok(Self { out, inp, session })
    }

    fn send(&self, v: u64) -> Result<(), ZenohPingPongError> {
        self.out
            .put(v.to_le_bytes().to_vec())
            .wait()
            .map_err(ZenohPingPongError::Exchange)
    }

    /// Sleeps in the subscriber until a value arrives (or `timeout`).
    fn receive(&self, timeout: Duration) -> Result<Option<u64>, ZenohPingPongError> {
        let Some(s) = self
            .inp
            .recv_timeout(timeout)
            .map_err(ZenohPingPongError::Exchange)?
        else {
            return Ok(None);
        };
        let bytes = s.payload().to_bytes();
        let v: [u8; 8] = bytes[..]
            .try_into()
            .map_err(|_| ZenohPingPongError::Payload { bytes: bytes.len() })?;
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
pub fn pong(run: &str, endpoint: &str) -> Result<(), ZenohPingPongError> {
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
pub fn free_port() -> Result<u16, ZenohPingPongError> {
    let l = TcpListener::bind((Ipv4Addr::LOCALHOST, 0)).map_err(ZenohPingPongError::Port)?;
    Ok(l.local_addr().map_err(ZenohPingPongError::Port)?.port())
}

/// Round-trip times (ns) of `rounds` ping-pongs over loopback TCP with a child process.
pub fn ping(rounds: usize) -> Result<Vec<u64>, ZenohPingPongError> {
    let run = format!("z{}", std::process::id());
    let endpoint = format!("tcp/127.0.0.1:{}", free_port()?);
    let me = End::new(session(&endpoint, true)?, &run, "ping", "pong")?;
    let exe = std::env::current_exe().map_err(ZenohPingPongError::Spawn)?;
    let mut child = Command::new(exe)
        .args(["pong", "--run", &run, "--zenoh", &endpoint])
        .stdin(Stdio::null())
        .spawn()
        .map_err(ZenohPingPongError::Spawn)?;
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
                return Err(ZenohPingPongError::NoPong);
            }
        }
        crate::study::floor::round_trips(
            rounds,
            |v| me.send(v),
            |within| me.receive(within),
            |round| ZenohPingPongError::NoAnswer { round },
        )
    })();
    let _ = me.send(STOP);
    let _ = child.wait();
    me.close();
    result
}
