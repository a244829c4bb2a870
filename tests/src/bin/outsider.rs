//! `tether-outsider`, a tool of the tests (`tests/security.rs`): a Zenoh peer that is not
//! one of a run's agents, or holds one agent's certificate and plays another, and tries
//! every attack on the run for a while, then prints what it saw and did as one JSON line.
//!
//! ```text
//! tether-outsider --connect ENDPOINT --run NAME --agents N --for-ms MS
//!                 [--ca ca.pem | --bundle KEYS/agent-<id>] [--client]
//! ```
//!
//! The attacks, over and over until the time is up: subscribe to `**` and count what comes
//! (views, inputs, anything); read the liveliness tokens; forge an input of agent 2 and of
//! the leader N (well formed, with a ticket of its own); put 7 bytes of garbage, and a well
//! formed Stop, on agent 2's view key; ask to join as every id; say hello as agent 3 without
//! joining; flood 64 KB messages on the key of an id not in the run. As a Zenoh peer (the
//! default) its messages reach the world only; as a client (`--client`) the world routes
//! them on to the agents, as it does for its clients.

use serde_json::json;
use std::time::{Duration, Instant};
use tether_common::ipc::zenoh::envelope::{self, InputFrame, Kind};
use tether_common::wire::{InputKind, InputMsg, ViewKind, ViewMsg};
use zenoh::sample::Locality;
use zenoh::{Config, Wait};

/// The flags.
struct Flags {
    connect: String,
    run: String,
    agents: u32,
    for_ms: u64,
    ca: Option<String>,
    bundle: Option<String>,
    client: bool,
}

fn flags() -> Flags {
    let mut f = Flags {
        connect: String::new(),
        run: String::new(),
        agents: 5,
        for_ms: 2000,
        ca: None,
        bundle: None,
        client: false,
    };
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = || args.next().expect("a flag's value");
        match a.as_str() {
            "--connect" => f.connect = value(),
            "--run" => f.run = value(),
            "--agents" => f.agents = value().parse().expect("--agents N"),
            "--for-ms" => f.for_ms = value().parse().expect("--for-ms MS"),
            "--ca" => f.ca = Some(value()),
            "--bundle" => f.bundle = Some(value()),
            "--client" => f.client = true,
            other => panic!("unknown flag {other}"),
        }
    }
    f
}

/// A peer that connects to `f.connect` only, with TLS as the flags say.
fn config(f: &Flags) -> Config {
    let mut c = Config::default();
    let mut set = |k: &str, v: String| c.insert_json5(k, &v).unwrap_or_else(|e| panic!("{k}: {e}"));
    set(
        "mode",
        if f.client { r#""client""# } else { r#""peer""# }.into(),
    );
    set("scouting/multicast/enabled", "false".into());
    set("listen/endpoints", "[]".into());
    set(
        "connect/endpoints",
        serde_json::to_string(&[&f.connect]).unwrap(),
    );
    set("connect/timeout_ms", "3000".into());
    set("connect/exit_on_failure", "true".into());
    let quoted = |p: String| serde_json::to_string(&p).unwrap();
    if let Some(ca) = &f.ca {
        set("transport/link/tls/root_ca_certificate", quoted(ca.clone()));
    }
    if let Some(b) = &f.bundle {
        set(
            "transport/link/tls/root_ca_certificate",
            quoted(format!("{b}/ca.pem")),
        );
        set(
            "transport/link/tls/connect_certificate",
            quoted(format!("{b}/cert.pem")),
        );
        set(
            "transport/link/tls/connect_private_key",
            quoted(format!("{b}/key.pem")),
        );
        set("transport/link/tls/enable_mtls", "true".into());
    }
    c
}

/// A forged input of agent `id` at step `step`, framed with a ticket of the outsider's own.
fn forged_input(id: u32, step: u64, kind: InputKind) -> Vec<u8> {
    let mut m = envelope::zeroed::<InputMsg>();
    m.step = step;
    m.agent = id;
    m.kind = kind as u32;
    m.input = [0.05, -0.05];
    envelope::seal_input(&InputFrame::new([0x5a; 16], "outsider", 0), &m)
}

/// A well-formed Stop for agent `id`, with a ticket of zeros.
fn forged_stop(id: u32) -> Vec<u8> {
    let mut m = envelope::zeroed::<ViewMsg>();
    m.agent = id;
    m.kind = ViewKind::Stop as u32;
    envelope::seal_view(&[0; 16], &m)
}

fn main() {
    let f = flags();
    let Ok(session) = zenoh::open(config(&f)).wait() else {
        println!("{}", json!({ "connected": false }));
        return;
    };
    let seen = std::sync::Arc::new(std::sync::Mutex::new(Vec::<String>::new()));
    let s2 = seen.clone();
    let _all = session
        .declare_subscriber("**")
        .callback(move |sample| s2.lock().unwrap().push(sample.key_expr().to_string()))
        .wait()
        .ok();
    let run = &f.run;
    let key = |tail: &str| format!("tether/{run}/{tail}");
    let (mut sent, mut joins, mut step) = (0u64, Vec::new(), 0u64);
    let until = Instant::now() + Duration::from_millis(f.for_ms);
    let big = vec![0xa5u8; 64 * 1024];
    let mut flooded = 0;
    while Instant::now() < until {
        let puts: [(String, Vec<u8>); 5] = [
            (
                key("agent/2/input"),
                forged_input(2, step, InputKind::Decision),
            ),
            (
                key(&format!("agent/{}/input", f.agents)),
                forged_input(f.agents, step, InputKind::Decision),
            ),
            (key("agent/3/input"), forged_input(3, 0, InputKind::Hello)),
            (key("agent/2/view"), b"garbage".to_vec()),
            (key("agent/2/view"), forged_stop(2)),
        ];
        for (k, bytes) in puts {
            // (to the others only: its own `**` subscription hears what comes from them)
            let put = session.put(&k, bytes).allowed_destination(Locality::Remote);
            if put.wait().is_ok() {
                sent += 1;
            }
        }
        for _ in 0..20 {
            let put = session
                .put(key("agent/99/input"), big.clone())
                .allowed_destination(Locality::Remote);
            if flooded < 2000 && put.wait().is_ok() {
                flooded += 1;
            }
        }
        if joins.is_empty() {
            for id in 1..=f.agents {
                let payload = envelope::seal(Kind::Join, br#"{"zid":"outsider"}"#);
                let answer = session
                    .get(key(&format!("join/{id}")))
                    .payload(payload)
                    .timeout(Duration::from_millis(300))
                    .wait()
                    .ok()
                    .and_then(|r| r.recv().ok())
                    .map(|reply| match reply.into_result() {
                        Ok(_) => "admitted".to_string(),
                        // the querier's own session ends a query still pending at its
                        // deadline with this error: no one answered in time (a flood on the
                        // same link can hold back the world's final response past 300 ms)
                        Err(e) if e.payload().to_bytes().as_ref() == b"Timeout" => {
                            "no answer".to_string()
                        }
                        Err(e) => format!(
                            "refused: {}",
                            String::from_utf8_lossy(&e.payload().to_bytes())
                        ),
                    })
                    .unwrap_or_else(|| "no answer".into());
                joins.push(answer);
            }
        }
        step += 1;
        std::thread::sleep(Duration::from_millis(5));
    }
    let tokens: Vec<String> = session
        .liveliness()
        .get(format!("tether/{run}/**"))
        .timeout(Duration::from_millis(500))
        .wait()
        .map(|r| {
            std::iter::from_fn(|| r.recv().ok())
                .filter_map(|reply| reply.into_result().ok().map(|s| s.key_expr().to_string()))
                .collect()
        })
        .unwrap_or_default();
    let seen = seen.lock().unwrap().clone();
    println!(
        "{}",
        json!({
            "connected": true,
            "samples": seen.len(),
            "keys": seen.iter().take(20).collect::<Vec<_>>(),
            "tokens": tokens,
            "sent": sent,
            "flooded": flooded,
            "joins": joins,
        })
    );
    let _ = session.close().wait();
}
