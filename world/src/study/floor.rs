//! The floor of the multi-process runtime's latency: a bare iceoryx2 ping-pong between two
//! processes, with the wake-up mechanism the runtime uses (a publish-subscribe sample plus an
//! event notification, the receiver asleep on a listener). `tether-world bench` measures it
//! beside the flock; the child side is the hidden subcommand `tether-world pong`.

use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use tether_common::ipc as run_ipc;

/// The end of the exchange.
const STOP: u64 = u64::MAX;

struct End {
    publisher: Publisher<ipc::Service, u64, ()>,
    notifier: Notifier<ipc::Service>,
    subscriber: Subscriber<ipc::Service, u64, ()>,
    listener: Listener<ipc::Service>,
    _services: Vec<Box<dyn std::any::Any>>,
    _node: Node<ipc::Service>,
}

fn err<E: std::fmt::Debug>(what: &'static str) -> impl FnOnce(E) -> String {
    move |e| format!("ping-pong: {what}: {e:?}")
}

/// One side: publishes on `out`, listens on `inp`.
fn end(run: &str, out: &str, inp: &str, create: bool) -> Result<End, String> {
    let cfg = run_ipc::config(run).map_err(|e| e.to_string())?;
    let node = NodeBuilder::new()
        .config(&cfg)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(err("node"))?;
    let name = |n: &str| ServiceName::new(n).map_err(err("service name"));
    let pubsub = |n: &str| -> Result<_, String> {
        let b = node.service_builder(&name(n)?).publish_subscribe::<u64>();
        if create {
            b.create().map_err(err("create pub-sub"))
        } else {
            b.open().map_err(err("open pub-sub"))
        }
    };
    let event = |n: &str| -> Result<_, String> {
        let b = node.service_builder(&name(n)?).event();
        if create {
            b.create().map_err(err("create event"))
        } else {
            b.open().map_err(err("open event"))
        }
    };
    let (out_ps, out_ev, in_ps, in_ev) = (pubsub(out)?, event(out)?, pubsub(inp)?, event(inp)?);
    Ok(End {
        publisher: out_ps
            .publisher_builder()
            .create()
            .map_err(err("publisher"))?,
        notifier: out_ev
            .notifier_builder()
            .create()
            .map_err(err("notifier"))?,
        subscriber: in_ps
            .subscriber_builder()
            .create()
            .map_err(err("subscriber"))?,
        listener: in_ev.listener_builder().create().map_err(err("listener"))?,
        _services: vec![
            Box::new(out_ps),
            Box::new(out_ev),
            Box::new(in_ps),
            Box::new(in_ev),
        ],
        _node: node,
    })
}

impl End {
    fn send(&self, v: u64) -> Result<(), String> {
        self.publisher.send_copy(v).map_err(err("send"))?;
        self.notifier.notify().map_err(err("notify"))?;
        Ok(())
    }

    /// Sleeps on the listener until a sample arrives (or `timeout`).
    fn receive(&self, timeout: Duration) -> Result<Option<u64>, String> {
        let until = Instant::now() + timeout;
        loop {
            if let Some(s) = self.subscriber.receive().map_err(err("receive"))? {
                return Ok(Some(*s.payload()));
            }
            let now = Instant::now();
            if now >= until {
                return Ok(None);
            }
            self.listener
                .timed_wait(|_| {}, until - now)
                .map_err(err("wait"))?;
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
        let mut rtt = Vec::with_capacity(rounds);
        for i in 1..=rounds as u64 {
            let t = run_ipc::monotonic_ns();
            me.send(i)?;
            while me
                .receive(Duration::from_secs(5))?
                .ok_or("ping-pong: no answer")?
                != i
            {}
            rtt.push(run_ipc::monotonic_ns() - t);
        }
        me.send(STOP)?;
        Ok(rtt)
    })();
    let _ = child.wait();
    drop(me);
    let _ = run_ipc::remove_run_files(&run);
    result
}
