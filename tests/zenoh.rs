//! Agents over Zenoh, over real processes and real TCP on loopback (127.0.0.1, a free port
//! found by binding port 0): the trajectory of fig3-13 with every agent, or agents 2 and 4,
//! over Zenoh is the in-process one byte for byte; attach mode prints commands that connect
//! and run as printed; a remote agent's SIGKILL is found by liveliness within 1 s; a killed
//! world's remote agents exit within 1 s; a client of another run, of another protocol
//! version, or claiming a taken id is refused and the run goes on unaffected; a keystore of
//! `keys init` runs mutual TLS over `tls/127.0.0.1`; the
//! fault flags work for remote agents the world started; `--profile` and `--trace` cover
//! the remote agents' hops.

use std::io::{BufRead, BufReader, Read};
use std::net::TcpListener;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};
use tether_common::ipc::zenoh::envelope;
use tether_tests::{
    agent_cmd, engine_of, leader_cmd, processes_with, stderr, summary, trajectory_bytes,
    wait_for_exit, wait_for_lines, TempRun,
};

/// The protocol version override the agent reads (for tests only).
const VERSION_OVERRIDE: &str = "TETHER_ZENOH_TEST_PROTOCOL";

/// The runs of this file go one at a time. Each is a world and five or six agents with
/// Zenoh's threads; with eight of them at once on 2 cores, one TLS run lost an agent at step
/// 0 (it exited with status 1; most likely its link starved past the lease, then 1 s, which is
/// what the lease is for, not what these tests test).
fn one_at_a_time() -> std::sync::MutexGuard<'static, ()> {
    static RUNS: std::sync::Mutex<()> = std::sync::Mutex::new(());
    RUNS.lock().unwrap_or_else(|p| p.into_inner())
}

/// A loopback port free a moment ago.
fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .expect("a free loopback port")
        .port()
}

/// A loopback TCP endpoint on a port free a moment ago.
fn endpoint() -> String {
    format!("tcp/127.0.0.1:{}", free_port())
}

/// The in-process trajectory of `scenario`, as bytes.
fn in_process(t: &TempRun, scenario: &str) -> Vec<u8> {
    let out = t.join(format!("{scenario}-inprocess"));
    t.world(scenario).inprocess().out(&out).quiet().succeeds();
    trajectory_bytes(&out)
}

/// Agent `id` of `t`'s run (the leader when `id` is `n`), connecting over Zenoh to `ep`.
fn remote(t: &TempRun, ep: &str, id: u32, n: u32) -> Command {
    let mut cmd = if id == n {
        leader_cmd(t.name())
    } else {
        agent_cmd(t.name(), id)
    };
    cmd.args(["--connect", ep, "--connect-timeout", "30"]);
    cmd
}

/// The `n` agents of `t`'s run started by the test over Zenoh to `ep`.
fn remote_agents(t: &TempRun, ep: &str, n: u32) -> Vec<Child> {
    (1..=n)
        .map(|id| remote(t, ep, id, n).spawn().expect("an agent starts"))
        .collect()
}

/// An attach-mode world of `scenario` whose agents all come over Zenoh at `ep`, writing
/// into `out`, its stderr piped.
fn attached(t: &TempRun, scenario: &str, out: &Path, ep: &str) -> Child {
    t.world(scenario)
        .attach()
        .out(out)
        .quiet()
        .connect_timeout(30.0)
        .args(["--listen", ep, "--remote", "all"])
        .stderr(Stdio::piped())
        .spawn()
}

/// Waits up to `limit` for every process of `pids` to exit; returns the time it took.
fn all_gone(pids: &[u32], limit: Duration) -> Option<Duration> {
    let start = Instant::now();
    while pids.iter().any(|&p| alive(p)) {
        if start.elapsed() > limit {
            return None;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    Some(start.elapsed())
}

/// Whether process `pid` runs (a zombie has exited).
fn alive(pid: u32) -> bool {
    std::fs::read_to_string(format!("/proc/{pid}/stat")).is_ok_and(|stat| {
        stat.rfind(')')
            .and_then(|i| stat[i + 2..].split_whitespace().next().map(|st| st != "Z"))
            .unwrap_or(false)
    })
}

#[test]
fn fig3_13_over_zenoh_is_the_in_process_trajectory_all_remote_or_mixed() {
    let _one = one_at_a_time();
    let t = TempRun::new("zall");
    let want = in_process(&t, "fig3-13");
    for (tag, ids) in [("all", "all"), ("mixed", "2,4")] {
        let out = t.join(tag);
        t.world("fig3-13")
            .out(&out)
            .quiet()
            .args(["--listen", &endpoint(), "--remote", ids])
            .succeeds();
        let s = summary(&out);
        assert_eq!(s["outcome"], "reached", "--remote {ids}: {s}");
        assert!(
            trajectory_bytes(&out) == want,
            "--remote {ids}: trajectory.csv differs from --mode inprocess"
        );
    }
}

#[test]
fn attach_over_zenoh_prints_commands_that_connect_and_run_as_printed() {
    let _one = one_at_a_time();
    let t = TempRun::new("zattach");
    let (out, ep) = (t.join("run"), endpoint());
    let mut w = attached(&t, "ch2-open", &out, &ep);
    let mut err = BufReader::new(w.stderr.take().expect("piped stderr"));
    let mut printed = Vec::new();
    let mut line = String::new();
    while printed.len() < 5 {
        line.clear();
        assert!(
            err.read_line(&mut line).expect("world stderr") > 0,
            "no commands"
        );
        if let Some(cmd) = line.strip_prefix("  ") {
            printed.push(cmd.trim_end().to_string());
        }
    }
    for cmd in &printed {
        assert!(cmd.contains(&format!("--connect {ep}")), "{cmd}");
    }
    let mut agents: Vec<Child> = printed
        .iter()
        .map(|cmd| {
            Command::new("sh")
                .args(["-c", cmd])
                .env_remove("RUST_LOG")
                .spawn()
                .expect("sh starts")
        })
        .collect();
    let status = wait_for_exit(&mut w, Duration::from_secs(120)).expect("the world finishes");
    let mut rest = String::new();
    let _ = err.read_to_string(&mut rest);
    assert!(status.success(), "{rest}");
    for a in &mut agents {
        let st = wait_for_exit(a, Duration::from_secs(10)).expect("agents stop when told");
        assert!(st.success(), "an attached agent exits 0 at the end");
    }
    assert!(trajectory_bytes(&out) == in_process(&t, "ch2-open"));
}

#[test]
fn a_remote_agents_sigkill_is_found_by_liveliness_within_a_second() {
    let _one = one_at_a_time();
    let t = TempRun::new("zkill");
    let (out, ep) = (t.join("run"), endpoint());
    // a 10 s deadline: only liveliness can tell within 1 s
    let mut w = t
        .world("fig3-13")
        .attach()
        .out(&out)
        .quiet()
        .connect_timeout(30.0)
        .deadline_ms(10_000)
        .args(["--listen", &ep, "--remote", "all"])
        .spawn();
    let mut agents = remote_agents(&t, &ep, 5);
    wait_for_lines(&out, 1 + 5 * 20);
    agents[2].kill().expect("SIGKILL agent 3");
    let killed = Instant::now();
    let events = out.join("events.jsonl");
    let found = loop {
        let text = std::fs::read_to_string(&events).unwrap_or_default();
        if text
            .lines()
            .any(|l| l.contains(r#""fault""#) && l.contains(r#""agent":3"#))
        {
            break killed.elapsed();
        }
        assert!(killed.elapsed() < Duration::from_secs(20), "never recorded");
        std::thread::sleep(Duration::from_millis(5));
    };
    println!(
        "a remote agent's SIGKILL recorded after {} ms",
        found.as_millis()
    );
    assert!(found < Duration::from_secs(1), "recorded after {found:?}");
    assert!(w.wait().expect("the world").success());
    let faults = summary(&out)["faults"].as_array().unwrap().clone();
    assert_eq!(faults.len(), 1, "{faults:?}");
    let f = &faults[0];
    assert_eq!(
        (
            f["agent"].as_u64(),
            f["kind"].as_str(),
            f["detected_by"].as_str()
        ),
        (Some(3), Some("dead"), Some("liveliness"))
    );
    for (i, a) in agents.iter_mut().enumerate() {
        let st = a.wait().expect("an agent");
        assert_eq!(st.success(), i != 2, "agent {}: {st:?}", i + 1);
    }
}

#[test]
fn a_killed_worlds_remote_agents_exit_within_a_second() {
    let _one = one_at_a_time();
    // 1. agents the world did not start; the whole world (its supervisor) killed
    let t = TempRun::new("zwkill");
    let (out, ep) = (t.join("run"), endpoint());
    let mut w = attached(&t, "fig3-13", &out, &ep);
    let agents = remote_agents(&t, &ep, 5);
    let pids: Vec<u32> = agents.iter().map(Child::id).collect();
    wait_for_lines(&out, 1 + 5 * 10);
    let engine = engine_of(w.id());
    w.kill().expect("SIGKILL the world");
    let gone = all_gone(&pids, Duration::from_secs(10)).expect("every agent exits");
    println!(
        "attached remote agents exited {} ms after the world's SIGKILL",
        gone.as_millis()
    );
    assert!(gone < Duration::from_secs(1), "after {gone:?}");
    assert!(
        all_gone(&[engine], Duration::from_secs(5)).is_some(),
        "the engine died"
    );
    w.wait().expect("the world is reaped");
    drop(agents);
    // as after any killed world, its iceoryx2 files stay until the next world starts
    std::thread::sleep(Duration::from_millis(1100));
    let next = TempRun::new("zwnext");
    next.world("ch2-open")
        .quiet()
        .out(next.join("run"))
        .succeeds();

    // 2. agents the world started itself, connected over Zenoh; the engine killed (its
    // supervisor stops them too)
    let t2 = TempRun::new("zekill");
    let (out, ep) = (t2.join("run"), endpoint());
    let mut w = t2
        .world("fig3-13")
        .out(&out)
        .quiet()
        .args(["--listen", &ep, "--remote", "all"])
        .spawn();
    wait_for_lines(&out, 1 + 5 * 10);
    let engine = engine_of(w.id());
    let pids: Vec<u32> = processes_with(&["--connect", &ep]);
    assert_eq!(pids.len(), 5, "five agents over Zenoh: {pids:?}");
    // SAFETY: SIGKILL to our own grandchild, the world engine.
    unsafe { libc::kill(engine as libc::pid_t, libc::SIGKILL) };
    let gone = all_gone(&pids, Duration::from_secs(10)).expect("every agent exits");
    println!(
        "spawned remote agents exited {} ms after the engine's SIGKILL",
        gone.as_millis()
    );
    assert!(gone < Duration::from_secs(1), "after {gone:?}");
    let st = wait_for_exit(&mut w, Duration::from_secs(20)).expect("the supervisor exits");
    assert_eq!(st.code(), Some(4), "the run is recorded as crashed");
    assert_eq!(summary(&out)["outcome"], "crashed");
}

#[test]
fn another_run_another_version_and_a_taken_id_are_refused_and_the_run_goes_on() {
    let _one = one_at_a_time();
    let t = TempRun::new("zrefuse");
    let (out, ep) = (t.join("run"), endpoint());
    let mut w = attached(&t, "ch2-open", &out, &ep);
    let mut err = w.stderr.take().expect("piped stderr");
    std::thread::spawn(move || std::io::copy(&mut err, &mut std::io::sink()));
    // another run's name: no world answers it at this endpoint
    let mut other = agent_cmd("zno-such-run", 1);
    let other = other
        .args(["--connect", &ep, "--connect-timeout", "2"])
        .stderr(Stdio::piped())
        .spawn()
        .expect("an agent of another run");
    // another protocol version, as agent 1
    let old = remote(&t, &ep, 1, 5)
        .env(VERSION_OVERRIDE, "99")
        .stderr(Stdio::piped())
        .output()
        .expect("an agent of another version");
    assert!(!old.status.success());
    let e = stderr(&old);
    assert!(
        e.contains("protocol version mismatch")
            && e.contains("protocol 99")
            && e.contains(&format!("the world {}", envelope::PROTOCOL)),
        "{e}"
    );
    // the followers first, agent 2 logging when it has joined and said hello; the run
    // waits for the leader, so the second agent 2 below meets the first one's live claim
    // whatever the machine's speed (a short run may otherwise end before it asks)
    let mut agents: Vec<Child> = (1..5)
        .map(|id| {
            let mut cmd = remote(&t, &ep, id, 5);
            if id == 2 {
                cmd.env("RUST_LOG", "tether_common=info")
                    .stderr(Stdio::piped());
            }
            cmd.spawn().expect("an agent starts")
        })
        .collect();
    let mut first = BufReader::new(agents[1].stderr.take().expect("piped stderr"));
    let mut line = String::new();
    while !line.contains("connected") {
        line.clear();
        assert!(
            first.read_line(&mut line).expect("agent 2's stderr") > 0,
            "agent 2 ended"
        );
    }
    std::thread::spawn(move || std::io::copy(&mut first, &mut std::io::sink()));
    // a second agent 2 while the first holds the id
    let taken = remote(&t, &ep, 2, 5)
        .stderr(Stdio::piped())
        .output()
        .expect("a second agent 2");
    assert!(!taken.status.success());
    let e = stderr(&taken);
    assert!(
        e.contains("agent 2 of run") && e.contains("is taken"),
        "{e}"
    );
    agents.push(remote(&t, &ep, 5, 5).spawn().expect("the leader starts"));
    let other = other.wait_with_output().expect("the other run's agent");
    assert!(!other.status.success());
    let e = stderr(&other);
    assert!(
        e.contains(r#"no world answered for run "zno-such-run""#) && e.contains(&ep),
        "{e}"
    );
    assert!(w.wait().expect("the world").success());
    for a in &mut agents {
        assert!(a.wait().expect("an agent").success());
    }
    assert_eq!(summary(&out)["faults"].as_array().map(Vec::len), Some(0));
    assert!(trajectory_bytes(&out) == in_process(&t, "ch2-open"));
}

#[test]
fn a_keystore_runs_mutual_tls_over_loopback_with_the_in_process_trajectory() {
    let _one = one_at_a_time();
    let t = TempRun::new("ztls");
    let keys = t.join("keys");
    let made = Command::new(tether_tests::bin("tether-world"))
        .args(["keys", "init"])
        .arg(&keys)
        .args(["--agents", "5"])
        .output()
        .expect("keys init");
    assert!(made.status.success(), "keys init: {}", stderr(&made));
    let ep = format!("tls/127.0.0.1:{}", free_port());
    let want = in_process(&t, "ch2-open");
    let out = t.join("tls");
    t.world("ch2-open")
        .out(&out)
        .quiet()
        .args(["--listen", &ep, "--remote", "all", "--keys"])
        .args([keys.as_os_str()])
        .succeeds();
    // the whole summary on failure (its faults say which agent was lost, and when)
    let s = summary(&out);
    assert_eq!(s["outcome"], "reached", "over {ep}: {s}");
    assert_eq!(s["forged_messages"], 0, "{s}");
    let w: serde_json::Value = tether_tests::json(&out.join("world.json"));
    assert_eq!(w["remote"]["mutual_tls"], true, "{}", w["remote"]);
    assert!(
        trajectory_bytes(&out) == want,
        "over {ep}: trajectory.csv differs from --mode inprocess"
    );
}

/// The faults of `summary.json` in `out` as (agent, step, kind, detected_by, action).
fn faults_of(out: &Path) -> Vec<(u64, u64, String, String, String)> {
    let s = summary(out);
    let text = |f: &serde_json::Value, k: &str| f[k].as_str().unwrap_or_default().to_string();
    s["faults"]
        .as_array()
        .unwrap_or_else(|| panic!("faults in {s}"))
        .iter()
        .map(|f| {
            (
                f["agent"].as_u64().unwrap(),
                f["step"].as_u64().unwrap(),
                text(f, "kind"),
                text(f, "detected_by"),
                text(f, "action"),
            )
        })
        .collect()
}

#[test]
fn kill_stall_corrupt_and_chaos_work_for_remote_agents_the_world_started() {
    let _one = one_at_a_time();
    let t = TempRun::new("zfaults");
    // The README's fault example, every agent over Zenoh.
    let out = t.join("faults");
    t.world("fig3-13")
        .out(&out)
        .quiet()
        .deadline_ms(300)
        .args(["--listen", &endpoint(), "--remote", "all"])
        .args(["--kill", "2@20", "--kill", "5@60", "--stall", "3@30:500"])
        .args(["--corrupt", "4@40", "--on-fault", "restart"])
        .succeeds();
    let faults = faults_of(&out);
    let has = |agent: u64, step: u64, kind: &str, action: &str| {
        faults
            .iter()
            .any(|f| (f.0, f.1, f.2.as_str(), f.4.as_str()) == (agent, step, kind, action))
    };
    assert!(
        has(2, 20, "dead", "restart"),
        "the killed follower: {faults:?}"
    );
    assert!(
        has(5, 60, "dead", "restart"),
        "the killed leader: {faults:?}"
    );
    assert!(
        has(3, 30, "missed_deadline", "skip"),
        "the stall: {faults:?}"
    );
    assert!(
        has(4, 40, "invalid_input", "skip"),
        "the corrupt input: {faults:?}"
    );
    let s = summary(&out);
    let rejoined: Vec<(u64, u64)> = s["rejoined"]
        .as_array()
        .expect("rejoined")
        .iter()
        .map(|r| (r["agent"].as_u64().unwrap(), r["step"].as_u64().unwrap()))
        .collect();
    assert_eq!(rejoined, [(2, 21), (5, 61)], "restarted over Zenoh: {s}");
    assert_eq!(s["outcome"], "reached", "{s}");

    // A seeded storm over Zenoh (with a restart hold, so that a restarted agent's first
    // answer is no wall-clock race; see tests/faults.rs): every kill and every stall the
    // world injected is a recorded fault, and every killed agent came back.
    let out = t.join("chaos");
    t.world("fig3-13")
        .out(&out)
        .quiet()
        .deadline_ms(300)
        .args(["--listen", &endpoint(), "--remote", "all"])
        .args(["--chaos", "5:0.02", "--on-fault", "restart"])
        .args(["--restart-hold-ms", "20000", "--set", "run.max_steps=60"])
        .succeeds();
    let events = std::fs::read_to_string(out.join("events.jsonl")).expect("events.jsonl");
    let injected: Vec<(u64, u64, String)> = events
        .lines()
        .map(|l| serde_json::from_str::<serde_json::Value>(l).expect("an event"))
        .filter(|e| e["kind"] == "injected")
        .map(|e| {
            let fault = e["fault"].as_str().unwrap_or_default().to_string();
            (
                e["agent"].as_u64().unwrap(),
                e["step"].as_u64().unwrap(),
                fault,
            )
        })
        .collect();
    assert!(!injected.is_empty(), "the storm injected something");
    let faults = faults_of(&out);
    for (agent, step, fault) in &injected {
        let want = if fault == "kill" {
            "dead"
        } else {
            "missed_deadline"
        };
        assert!(
            faults
                .iter()
                .any(|f| (f.0, f.1, f.2.as_str()) == (*agent, *step, want)),
            "the injected {fault} of agent {agent} at step {step} is a recorded {want}: {faults:?}"
        );
    }
    let kills = injected.iter().filter(|i| i.2 == "kill").count();
    let rejoined = summary(&out)["rejoined"].as_array().map_or(0, Vec::len);
    assert_eq!(rejoined, kills, "every killed remote agent came back");
    eprintln!(
        "chaos 5:0.02 over Zenoh: {kills} kills, {} stalls, {} faults",
        injected.len() - kills,
        faults.len()
    );
}

#[test]
fn profile_and_trace_cover_the_hops_over_zenoh() {
    let _one = one_at_a_time();
    let t = TempRun::new("zprof");
    let out = t.join("run");
    let trace = t.join("trace.json");
    t.world("ch2-open")
        .out(&out)
        .quiet()
        .args([
            "--listen",
            &endpoint(),
            "--remote",
            "2,4",
            "--profile",
            "--trace",
        ])
        .args([trace.as_os_str()])
        .succeeds();
    let steps = summary(&out)["steps"].as_u64().expect("steps");
    let csv = std::fs::read_to_string(out.join("latency.csv")).expect("latency.csv");
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().expect("a header").split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).expect(name);
    let (id, rtt, down) = (col("id"), col("round_trip_us"), col("downlink_us"));
    let mut remote_rows = 0;
    for line in lines {
        let f: Vec<&str> = line.split(',').collect();
        if ["2", "4"].contains(&f[id]) {
            remote_rows += 1;
            for c in [rtt, down] {
                let v: f64 = f[c].parse().unwrap_or(f64::NAN);
                assert!(v.is_finite() && v > 0.0, "{} = {v} in {line}", head[c]);
            }
        }
    }
    assert_eq!(
        remote_rows,
        2 * steps,
        "a latency row for the remote agents 2 and 4 at every step"
    );
    let trace: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&trace).expect("the trace")).unwrap();
    let events = trace["traceEvents"].as_array().expect("traceEvents");
    for pid in [2, 4] {
        assert!(
            events
                .iter()
                .any(|e| e["name"] == "downlink" && e["pid"] == pid),
            "agent {pid}'s track has its Zenoh downlinks"
        );
    }
}
