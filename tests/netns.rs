//! The network-namespace kit itself: the pair carries TCP from the agents' namespace to the
//! world's through its delay, in order; a link taken down stops it and brought up restores
//! it; nothing of it exists in this machine's own namespace, and nothing is left after drop.
//! Where namespaces cannot be made, each test prints why and passes as skipped.

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::process::Command;
use std::time::{Duration, Instant};
use tether_tests::netns::{Delay, NetPair, Side, AGENTS_ADDR, WORLD_ADDR};

/// An echo server on the world's end of the veth pair; its port.
fn echo(p: &NetPair) -> u16 {
    let listener = p.within(Side::World, || {
        TcpListener::bind((WORLD_ADDR, 0)).expect("bind on the world's address")
    });
    let port = listener.local_addr().expect("local addr").port();
    std::thread::spawn(move || {
        for s in listener.incoming() {
            let Ok(mut s) = s else { return };
            std::thread::spawn(move || {
                let mut buf = [0u8; 4096];
                while let Ok(n) = s.read(&mut buf) {
                    if n == 0 || s.write_all(&buf[..n]).is_err() {
                        return;
                    }
                }
            });
        }
    });
    port
}

#[test]
fn the_pair_carries_tcp_through_its_delay_in_order_and_is_gone_after_drop() {
    let Some(p) = NetPair::or_skip(7) else { return };
    let names = [
        p.name(Side::World).to_string(),
        p.name(Side::Agents).to_string(),
    ];
    let listed = NetPair::listed();
    assert!(
        names.iter().all(|n| listed.contains(n.as_str())),
        "{listed}"
    );
    // Neither veth end exists in this machine's own namespace.
    for side in [Side::World, Side::Agents] {
        let here = Command::new("ip")
            .args(["link", "show", p.link(side)])
            .output()
            .expect("ip runs");
        assert!(
            !here.status.success(),
            "{} is visible outside its namespace",
            p.link(side)
        );
    }
    let port = echo(&p);
    let at = p.agents_endpoint(port);
    match p.delay() {
        Delay::Relay => assert!(at.ip().is_loopback(), "the relay listens on loopback: {at}"),
        Delay::Netem => assert_eq!(at, SocketAddr::from((WORLD_ADDR, port))),
    }
    let (sent, got, least) = p.within(Side::Agents, || {
        let mut s = TcpStream::connect_timeout(&at, Duration::from_secs(5)).expect("connect");
        s.set_nodelay(true).expect("nodelay");
        s.set_read_timeout(Some(Duration::from_secs(5)))
            .expect("timeout");
        let (mut sent, mut got) = (Vec::new(), Vec::new());
        let mut least = Duration::MAX;
        for i in 0..50u32 {
            let msg: Vec<u8> = (0..(1 + i * 37 % 600)).map(|k| (k + i) as u8).collect();
            let t = Instant::now();
            s.write_all(&msg).expect("send");
            let mut back = vec![0u8; msg.len()];
            s.read_exact(&mut back).expect("the echo");
            least = least.min(t.elapsed());
            sent.extend(msg);
            got.extend(back);
        }
        (sent, got, least)
    });
    assert_eq!(sent, got, "every byte came back, in order");
    // A lower bound only: the delay can make a round trip longer, never shorter. Relay: 1 ms
    // at least each way; netem: 2 ms +- 1 ms on each end, so 1 ms at least each way.
    assert!(
        least >= Duration::from_millis(2),
        "the shortest round trip took {least:?}: the delay is missing"
    );
    eprintln!(
        "netns: shortest of 50 round trips {least:?} ({:?})",
        p.delay()
    );
    drop(p);
    let listed = NetPair::listed();
    assert!(
        names.iter().all(|n| !listed.contains(n.as_str())),
        "left behind: {listed}"
    );
}

#[test]
fn a_link_taken_down_carries_nothing_until_it_is_up_again() {
    let Some(p) = NetPair::or_skip(8) else { return };
    let port = echo(&p);
    let world = SocketAddr::from((WORLD_ADDR, port));
    let ping = |limit: Duration| {
        p.within(Side::Agents, || {
            let mut s = TcpStream::connect_timeout(&world, limit).ok()?;
            s.set_read_timeout(Some(limit)).ok()?;
            s.write_all(b"ping").ok()?;
            let mut back = [0u8; 4];
            s.read_exact(&mut back).ok()?;
            Some(back)
        })
    };
    assert_eq!(
        ping(Duration::from_secs(5)),
        Some(*b"ping"),
        "up: it answers"
    );
    p.link_down();
    assert_eq!(
        ping(Duration::from_millis(500)),
        None,
        "down: nothing crosses"
    );
    p.link_up();
    // The address stays on the link: once it is up again the same endpoint answers.
    assert_eq!(
        ping(Duration::from_secs(5)),
        Some(*b"ping"),
        "up again: it answers"
    );
    // The agents' address is its namespace's own.
    let own = p.within(Side::Agents, || TcpListener::bind((AGENTS_ADDR, 0)).is_ok());
    assert!(own, "{AGENTS_ADDR} exists in the agents' namespace");
}
