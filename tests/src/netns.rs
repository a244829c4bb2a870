//! A network that misbehaves, made by the test itself: two network namespaces of its own (the
//! world's and the agents'), joined by a veth pair whose two addresses ([`WORLD_ADDR`],
//! [`AGENTS_ADDR`], a private /30) exist only inside those namespaces, `lo` up in each, and
//! a delay on the way: `tc netem delay 2ms 1ms` on both veth ends when the kernel has
//! `sch_netem`, otherwise a test-only TCP [`relay`](Delay::Relay) in the agents' namespace
//! that forwards each chunk after a seeded delay of 1-3 ms, in order. Which one is used is
//! printed.
//!
//! [`NetPair::new`] says why it cannot make them (not root, no `CAP_NET_ADMIN`, no `ip`), so
//! that a test prints it and passes as skipped. Everything it made is deleted when it is
//! dropped, also while a failing test unwinds. No address outside loopback and these two
//! namespaces is ever used.
//!
//! A command runs inside a namespace by [`NetPair::command`]: the child joins the namespace
//! (`setns`) between fork and exec, as `ip netns exec` does, so its pid is the program's own
//! and its environment and working directory are the command's.

use crate::rng::Rng;
use crate::run::TempRun;
use std::fs::File;
use std::io::{Read, Write};
use std::net::{Ipv4Addr, Shutdown, SocketAddr, TcpListener, TcpStream};
use std::os::fd::AsRawFd;
use std::os::unix::process::CommandExt;
use std::process::{Command, Output, Stdio};
use std::sync::atomic::{AtomicBool, AtomicU32, AtomicU64, Ordering};
use std::sync::mpsc;
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// The world's end of the veth pair, inside the world's namespace only.
pub const WORLD_ADDR: Ipv4Addr = Ipv4Addr::new(10, 199, 0, 1);
/// The agents' end of the veth pair, inside the agents' namespace only.
pub const AGENTS_ADDR: Ipv4Addr = Ipv4Addr::new(10, 199, 0, 2);
/// The prefix length of the pair's subnet (a /30: the two addresses above).
pub const PREFIX: u8 = 30;
/// The relay's delay of one chunk, drawn uniformly in this range (ms), each direction.
pub const RELAY_DELAY_MS: [f64; 2] = [1.0, 3.0];
/// The netem delay of each veth end: mean and jitter (ms).
pub const NETEM_DELAY_MS: [u32; 2] = [2, 1];

/// What a failure over Zenoh TLS adds to its message when `text` (a process's stderr, a run's
/// summary) shows a link lost by liveliness: zenoh-link-tls 1.10 reads and writes one rustls
/// stream at once, and when the two meet, a good link closes (eclipse-zenoh/zenoh#2557,
/// docs/guide/security.md, "What it does not defend"). Empty otherwise. The failure stands:
/// this only says where to look.
pub fn tls_race_hint(text: &str) -> &'static str {
    if text.contains("liveliness") {
        "\n(a link lost by liveliness: if the world's log, with RUST_LOG=zenoh_transport=debug, \
         shows `handshake not complete`, this is the upstream race eclipse-zenoh/zenoh#2557, \
         see docs/guide/security.md)"
    } else {
        ""
    }
}

/// The `RUST_LOG` of a process in a test over Zenoh TLS: tether's default filter, and Zenoh's
/// transport at debug, which logs why a link closed (what [`again_after_the_tls_race`]
/// looks for).
pub const TLS_RACE_LOG: &str = "warn,zenoh=error,zenoh_transport=debug";

/// What rustls reports, in a log of [`TLS_RACE_LOG`], when the upstream race closed a link.
const TLS_RACE: &str = "handshake not complete";

/// How many times [`again_after_the_tls_race`] runs an attempt at most. Under the full
/// suite's load the attack test's first run hit the race in two CI runs of two.
pub const TLS_RACE_ATTEMPTS: usize = 5;

/// Runs `attempt` on a fresh [`TempRun`] tagged `tag`. If it fails, and one of its logs
/// (`logs(&t)`, written with [`TLS_RACE_LOG`]) shows rustls' `handshake not complete`, it runs
/// again on another, up to [`TLS_RACE_ATTEMPTS`] in all. That line is the upstream race of
/// zenoh-link-tls 1.10, which reads and writes one rustls stream at once and so closes a
/// good link (eclipse-zenoh/zenoh#2557, docs/guide/security.md). Each failed attempt's
/// folder is kept, and what happened is printed past the harness's capture (it shows when
/// the test passes too). Any other failure fails the test at once,
/// and so does the last attempt's.
pub fn again_after_the_tls_race(
    tag: &str,
    logs: impl Fn(&TempRun) -> Vec<std::path::PathBuf>,
    attempt: impl Fn(&TempRun),
) {
    for k in 1..TLS_RACE_ATTEMPTS {
        let t = TempRun::new(tag);
        let failed = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| attempt(&t)));
        let Err(panic) = failed else {
            return;
        };
        let raced = logs(&t)
            .into_iter()
            .find(|log| std::fs::read_to_string(log).is_ok_and(|text| text.contains(TLS_RACE)));
        let Some(log) = raced else {
            std::panic::resume_unwind(panic)
        };
        // straight to the process's stderr, past the test harness's capture: a passing
        // test's retry shows in CI's log too
        let said = format!(
            "{tag}: attempt {k} of {TLS_RACE_ATTEMPTS} lost a TLS link to the upstream race \
             eclipse-zenoh/zenoh#2557 (`{TLS_RACE}` in {}): again\n",
            log.display()
        );
        let _ = std::io::Write::write_all(&mut std::io::stderr(), said.as_bytes());
        t.keep();
    }
    attempt(&TempRun::new(tag));
}

static COUNTER: AtomicU32 = AtomicU32::new(0);

/// One of the pair's two namespaces.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// Where the world runs, with [`WORLD_ADDR`].
    World,
    /// Where the remote agents run, with [`AGENTS_ADDR`].
    Agents,
}

/// How the pair delays its traffic.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Delay {
    /// `tc netem delay 2ms 1ms` on both veth ends.
    Netem,
    /// No `sch_netem` in this kernel: a TCP relay in the agents' namespace, 1-3 ms per chunk
    /// each way; agents connect to the relay on the agents' loopback.
    Relay,
}

/// Two network namespaces joined by a veth pair, with a delay; deleted when dropped.
pub struct NetPair {
    names: [String; 2],
    links: [String; 2],
    files: [File; 2],
    delay: Delay,
    relays: Mutex<Vec<Relay>>,
    seed: AtomicU64,
}

/// Runs `ip ARGS`, returning its stderr as the error.
fn ip(args: &[&str]) -> Result<(), String> {
    let o = Command::new("ip")
        .args(args)
        .stdin(Stdio::null())
        .output()
        .map_err(|e| format!("`ip` cannot run: {e}"))?;
    if o.status.success() {
        Ok(())
    } else {
        Err(format!(
            "`ip {}` failed: {}",
            args.join(" "),
            String::from_utf8_lossy(&o.stderr).trim()
        ))
    }
}

/// Moves the calling thread into the network namespace of `file` (a `/run/netns/` entry).
fn enter(file: &File) -> std::io::Result<()> {
    // SAFETY: setns with a valid fd; it changes only this thread's network namespace.
    if unsafe { libc::setns(file.as_raw_fd(), libc::CLONE_NEWNET) } == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error())
    }
}

impl NetPair {
    /// The pair, or `None` after printing why the test is skipped (no network namespaces
    /// here: not root, or no `ip`).
    pub fn or_skip(seed: u64) -> Option<Self> {
        Self::new(seed)
            .map_err(|why| eprintln!("skipped: {why}"))
            .ok()
    }

    /// A free port on the world's end of the pair (bound, then released for the world).
    pub fn world_port(&self) -> u16 {
        self.within(Side::World, || {
            TcpListener::bind((WORLD_ADDR, 0))
                .and_then(|l| l.local_addr())
                .expect("a free port on the world's address")
                .port()
        })
    }

    /// Makes the pair (names `tz<pid>n<k>w` and `...a`, so that parallel tests and
    /// processes never share one), or says why it cannot. `seed` seeds the relay's delays.
    pub fn new(seed: u64) -> Result<Self, String> {
        if unsafe { libc::geteuid() } != 0 {
            return Err("not root: network namespaces need CAP_NET_ADMIN".into());
        }
        Command::new("ip")
            .arg("-V")
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .map_err(|e| format!("no `ip` (iproute2): {e}"))?;
        let k = COUNTER.fetch_add(1, Ordering::Relaxed);
        let base = format!("tz{}n{k}", std::process::id());
        let names = [format!("{base}w"), format!("{base}a")];
        // Interface names hold at most 15 bytes.
        let links = [format!("{base}w"), format!("{base}a")].map(|l| {
            let skip = l.len().saturating_sub(15);
            l[skip..].to_string()
        });
        let made = Made(names.clone());
        for n in &names {
            let _ = ip(&["netns", "del", n]);
            ip(&["netns", "add", n])?;
        }
        let (w, a) = (names[0].as_str(), names[1].as_str());
        let (lw, la) = (links[0].as_str(), links[1].as_str());
        // The veth pair is made inside the world's namespace, its peer put straight into the
        // agents': neither end ever exists in this machine's own namespace.
        ip(&[
            "-n", w, "link", "add", lw, "type", "veth", "peer", "name", la, "netns", a,
        ])?;
        for (ns, link, addr) in [(w, lw, WORLD_ADDR), (a, la, AGENTS_ADDR)] {
            ip(&["-n", ns, "link", "set", "lo", "up"])?;
            ip(&[
                "-n",
                ns,
                "addr",
                "add",
                &format!("{addr}/{PREFIX}"),
                "dev",
                link,
            ])?;
            ip(&["-n", ns, "link", "set", link, "up"])?;
        }
        let open = |n: &str| {
            File::open(format!("/run/netns/{n}")).map_err(|e| format!("/run/netns/{n}: {e}"))
        };
        let files = [open(w)?, open(a)?];
        let delay = match netem(&names, &links) {
            Ok(()) => {
                eprintln!(
                    "netns: delay by tc netem {}ms {}ms on both veth ends",
                    NETEM_DELAY_MS[0], NETEM_DELAY_MS[1]
                );
                Delay::Netem
            }
            Err(why) => {
                eprintln!(
                    "netns: no netem ({why}): delay by a TCP relay in the agents' namespace, {}-{} ms per chunk each way",
                    RELAY_DELAY_MS[0], RELAY_DELAY_MS[1]
                );
                Delay::Relay
            }
        };
        std::mem::forget(made);
        Ok(Self {
            names,
            links,
            files,
            delay,
            relays: Mutex::new(Vec::new()),
            seed: AtomicU64::new(seed),
        })
    }

    /// How this pair delays its traffic.
    pub fn delay(&self) -> Delay {
        self.delay
    }

    /// The namespace's name (as `ip netns` lists it).
    pub fn name(&self, side: Side) -> &str {
        &self.names[side as usize]
    }

    /// The namespace's end of the veth pair.
    pub fn link(&self, side: Side) -> &str {
        &self.links[side as usize]
    }

    /// `cmd` made to run inside `side`'s namespace: its child joins it before exec.
    pub fn command(&self, side: Side, mut cmd: Command) -> Command {
        let fd = self.files[side as usize].as_raw_fd();
        // SAFETY: between fork and exec the hook only makes the setns system call, which is
        // async-signal-safe; the fd stays open in the parent for the pair's life.
        unsafe {
            cmd.pre_exec(move || {
                if libc::setns(fd, libc::CLONE_NEWNET) == 0 {
                    Ok(())
                } else {
                    Err(std::io::Error::last_os_error())
                }
            });
        }
        cmd
    }

    /// Runs `f` on a thread inside `side`'s namespace (sockets it makes belong there) and
    /// returns what it returns.
    pub fn within<T: Send>(&self, side: Side, f: impl FnOnce() -> T + Send) -> T {
        let file = &self.files[side as usize];
        std::thread::scope(|s| {
            s.spawn(|| {
                enter(file).unwrap_or_else(|e| panic!("setns into {}: {e}", self.name(side)));
                f()
            })
            .join()
            .unwrap_or_else(|p| std::panic::resume_unwind(p))
        })
    }

    /// Takes the agents' end of the veth pair down: nothing crosses between the namespaces
    /// until [`NetPair::link_up`].
    pub fn link_down(&self) {
        self.set_link("down");
    }

    /// Brings the agents' end of the veth pair back up.
    pub fn link_up(&self) {
        self.set_link("up");
    }

    fn set_link(&self, state: &str) {
        ip(&[
            "-n",
            self.name(Side::Agents),
            "link",
            "set",
            self.link(Side::Agents),
            state,
        ])
        .unwrap_or_else(|e| panic!("{e}"));
    }

    /// The address agents in the agents' namespace connect to for a world listening on
    /// `WORLD_ADDR:port`: the world itself when netem delays the link, else a new relay on
    /// the agents' loopback that forwards to it with its delay.
    pub fn agents_endpoint(&self, port: u16) -> SocketAddr {
        let world = SocketAddr::from((WORLD_ADDR, port));
        match self.delay {
            Delay::Netem => world,
            Delay::Relay => {
                let seed = self.seed.fetch_add(1, Ordering::Relaxed);
                let file = self.files[Side::Agents as usize]
                    .try_clone()
                    .expect("the agents' namespace fd");
                let relay = Relay::start(file, world, seed)
                    .unwrap_or_else(|e| panic!("the relay to {world}: {e}"));
                let at = relay.at;
                self.relays.lock().expect("relays").push(relay);
                at
            }
        }
    }

    /// `ip netns list`, to check that the pair is gone.
    pub fn listed() -> String {
        Command::new("ip")
            .args(["netns", "list"])
            .output()
            .map(|o: Output| String::from_utf8_lossy(&o.stdout).into_owned())
            .unwrap_or_default()
    }
}

/// Puts netem on both veth ends, or says why it cannot.
fn netem(names: &[String; 2], links: &[String; 2]) -> Result<(), String> {
    let [mean, jitter] = NETEM_DELAY_MS.map(|ms| format!("{ms}ms"));
    for (ns, link) in names.iter().zip(links) {
        let o = Command::new("ip")
            .args([
                "netns", "exec", ns, "tc", "qdisc", "add", "dev", link, "root",
            ])
            .args(["netem", "delay", &mean, &jitter])
            .stdin(Stdio::null())
            .output()
            .map_err(|e| format!("`tc` cannot run: {e}"))?;
        if !o.status.success() {
            return Err(format!(
                "`tc qdisc add dev {link} root netem delay {mean} {jitter}` failed: {}",
                String::from_utf8_lossy(&o.stderr).trim()
            ));
        }
    }
    Ok(())
}

/// Deletes the namespaces of a pair being made if making it fails half-way.
struct Made([String; 2]);

impl Drop for Made {
    fn drop(&mut self) {
        for n in &self.0 {
            let _ = ip(&["netns", "del", n]);
        }
    }
}

impl Drop for NetPair {
    fn drop(&mut self) {
        // The relays first: their sockets keep the agents' namespace alive.
        let relays = std::mem::take(&mut *self.relays.lock().unwrap_or_else(|p| p.into_inner()));
        for r in relays {
            r.stop(&self.files[Side::Agents as usize]);
        }
        // Deleting a namespace deletes the veth end inside it (and so its peer).
        for n in &self.names {
            if let Err(e) = ip(&["netns", "del", n]) {
                eprintln!("netns: {e}");
            }
        }
    }
}

/// A test-only TCP relay in the agents' namespace: it listens on the agents' loopback and
/// forwards every connection to the world across the veth pair, each chunk after a seeded
/// delay in [`RELAY_DELAY_MS`], in order, in both directions. Its threads sleep in
/// `accept`, `read` and until a chunk is due: none spins.
struct Relay {
    /// Where agents connect (the agents' loopback).
    at: SocketAddr,
    stopping: Arc<AtomicBool>,
    /// Every socket it holds, to shut them down when it stops.
    sockets: Arc<Mutex<Vec<TcpStream>>>,
    accept: Option<JoinHandle<()>>,
}

impl Relay {
    fn start(ns: File, world: SocketAddr, seed: u64) -> std::io::Result<Self> {
        let (tx, rx) = mpsc::channel();
        let stopping = Arc::new(AtomicBool::new(false));
        let sockets: Arc<Mutex<Vec<TcpStream>>> = Arc::default();
        let (stop, socks) = (stopping.clone(), sockets.clone());
        let accept = std::thread::spawn(move || {
            let listener = enter(&ns).and_then(|()| TcpListener::bind((Ipv4Addr::LOCALHOST, 0)));
            let listener = match listener {
                Ok(l) => {
                    let _ = tx.send(l.local_addr());
                    l
                }
                Err(e) => {
                    let _ = tx.send(Err(e));
                    return;
                }
            };
            let mut rng = Rng::seeded(seed);
            let mut pumps = Vec::new();
            for agent in listener.incoming() {
                if stop.load(Ordering::SeqCst) {
                    break;
                }
                let Ok(agent) = agent else { continue };
                // Threads spawned here inherit this thread's namespace: the upstream socket
                // is made in the agents' namespace and crosses the veth pair.
                let Ok(upstream) = TcpStream::connect(world) else {
                    let _ = agent.shutdown(Shutdown::Both);
                    continue;
                };
                let _ = agent.set_nodelay(true);
                let _ = upstream.set_nodelay(true);
                let clones = (agent.try_clone(), upstream.try_clone());
                let (Ok(agent2), Ok(upstream2)) = clones else {
                    continue;
                };
                {
                    let mut s = socks.lock().expect("relay sockets");
                    s.extend(agent.try_clone());
                    s.extend(upstream.try_clone());
                }
                pumps.extend(pump(agent, upstream2, Rng::seeded(rng.bits())));
                pumps.extend(pump(upstream, agent2, Rng::seeded(rng.bits())));
            }
            for p in pumps {
                let _ = p.join();
            }
        });
        let at = rx
            .recv()
            .map_err(|_| std::io::Error::other("the relay thread ended"))??;
        Ok(Self {
            at,
            stopping,
            sockets,
            accept: Some(accept),
        })
    }

    /// Stops accepting (woken by one last connection from inside `ns`), shuts every socket
    /// down and joins its threads.
    fn stop(mut self, ns: &File) {
        self.stopping.store(true, Ordering::SeqCst);
        let at = self.at;
        std::thread::scope(|s| {
            s.spawn(|| {
                if enter(ns).is_ok() {
                    let _ = TcpStream::connect_timeout(&at, Duration::from_secs(1));
                }
            });
        });
        for s in self.sockets.lock().expect("relay sockets").iter() {
            let _ = s.shutdown(Shutdown::Both);
        }
        if let Some(t) = self.accept.take() {
            let _ = t.join();
        }
    }
}

/// Forwards `from` to `to`: a reader queues each chunk with the time it is due (now plus a
/// delay drawn from `rng`), a writer sleeps until then and writes it; the queue keeps the
/// order. Either side failing shuts both down.
fn pump(mut from: TcpStream, mut to: TcpStream, mut rng: Rng) -> [JoinHandle<()>; 2] {
    let (tx, rx) = mpsc::channel::<(Instant, Vec<u8>)>();
    let reader = std::thread::spawn(move || {
        let mut buf = vec![0u8; 64 * 1024];
        loop {
            match from.read(&mut buf) {
                Ok(0) | Err(_) => break,
                Ok(n) => {
                    let ms = rng.uniform(RELAY_DELAY_MS[0], RELAY_DELAY_MS[1]);
                    let due = Instant::now() + Duration::from_secs_f64(ms / 1e3);
                    if tx.send((due, buf[..n].to_vec())).is_err() {
                        break;
                    }
                }
            }
        }
        let _ = from.shutdown(Shutdown::Read);
    });
    let writer = std::thread::spawn(move || {
        for (due, chunk) in rx {
            std::thread::sleep(due.saturating_duration_since(Instant::now()));
            if to.write_all(&chunk).is_err() {
                break;
            }
        }
        let _ = to.shutdown(Shutdown::Both);
    });
    [reader, writer]
}

#[cfg(test)]
mod hint_tests {
    use super::{again_after_the_tls_race, tls_race_hint, TempRun, TLS_RACE, TLS_RACE_ATTEMPTS};
    use std::cell::Cell;

    #[test]
    fn a_link_lost_by_liveliness_points_at_the_upstream_race_and_nothing_else_does() {
        let lost =
            "tether-agent 1: the world of run \"r\" is gone (its Zenoh liveliness token went)";
        assert!(tls_race_hint(lost).contains("zenoh#2557"));
        assert!(tls_race_hint(r#"{"detected_by":"liveliness"}"#).contains("security.md"));
        assert_eq!(tls_race_hint(r#"{"outcome":"deadlock","faults":[]}"#), "");
    }

    /// An attempt that fails with the race in its log runs again, on a folder of its own;
    /// one that fails without it, or fails every time, fails.
    #[test]
    fn only_the_upstream_race_earns_a_second_attempt() {
        let log = |t: &TempRun| vec![t.join("world.err")];
        let write = |t: &TempRun, text: &str| std::fs::write(t.join("world.err"), text).unwrap();
        let (runs, folders) = (Cell::new(0), std::cell::RefCell::new(Vec::new()));
        again_after_the_tls_race("unit-test-of-the-retry", log, |t| {
            runs.set(runs.get() + 1);
            folders.borrow_mut().push(t.dir().to_path_buf());
            if runs.get() == 1 {
                write(t, &format!("link closed: {TLS_RACE}"));
                panic!("lost a link");
            }
        });
        let folders = folders.into_inner();
        assert_eq!(runs.get(), 2);
        assert!(folders[0] != folders[1] && folders[0].join("world.err").exists());
        std::fs::remove_dir_all(&folders[0]).unwrap();
        for race in [false, true] {
            let kept = std::cell::RefCell::new(Vec::new());
            let failed = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                again_after_the_tls_race("unit-test-of-the-retry", log, |t| {
                    kept.borrow_mut().push(t.dir().to_path_buf());
                    write(t, if race { TLS_RACE } else { "deadlock" });
                    panic!("failed");
                })
            }));
            let kept = kept.into_inner();
            assert!(failed.is_err(), "race in the log: {race}");
            assert_eq!(kept.len(), if race { TLS_RACE_ATTEMPTS } else { 1 });
            for dir in kept {
                std::fs::remove_dir_all(dir).unwrap();
            }
        }
    }
}
