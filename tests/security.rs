//! Nobody but a run's own agents: a world over Zenoh in a network namespace of the test's
//! own, its agents and an outsider (`tether-outsider`, a Zenoh peer that tries every attack
//! of issue 30) in another, joined by a veth pair.
//!
//! - With mutual TLS and the access control generated from the run (`--keys`): a peer without
//!   a certificate cannot connect; one holding a certificate of the keystore for an id not
//!   in the run gets nothing (no view, no token, no join); one holding agent 2's own
//!   certificate cannot read, forge or join anything but agent 2's keys, and what it puts
//!   there is recorded as `forged`, never applied. The run's trajectory is the in-process
//!   one, byte for byte.
//! - Without mutual TLS (`--insecure`), what the world and agents check themselves still
//!   holds: forged inputs are recorded and never applied, garbage and forged stops are
//!   refused by the agent (which goes on), a flood on an id not in the run is counted and
//!   costs bounded memory.
//! - A world that would listen beyond loopback without mutual TLS refuses to start unless
//!   `--insecure` is given.
//!
//! The mutual-TLS test runs again, five runs at most, when a log of a failed run shows the
//! upstream race that closes a good TLS link (eclipse-zenoh/zenoh#2557; what it prints says
//! so, and the failed run's folder is kept).
//!
//! Where network namespaces cannot be made (no CAP_NET_ADMIN, or no `ip`), each test says
//! why and passes as skipped; CI runs as root.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use tether_tests::netns::{
    again_after_the_tls_race, tls_race_hint, NetPair, Side, TLS_RACE_LOG, WORLD_ADDR,
};
use tether_tests::{
    agent_cmd, bin, json, leader_cmd, stderr, summary, trajectory_bytes, wait_for_lines, TempRun,
    WorldCmd,
};

/// fig3-13 in attach mode with every agent over Zenoh at `endpoint`, agent 1 stalling 3 s
/// at step 40 (within the deadline: the trajectory is the fault-free one) so that the
/// outsiders have the run to themselves for a while; `extra` flags on top.
fn world(p: &NetPair, t: &TempRun, out: &Path, endpoint: &str, extra: &[&str]) -> Child {
    let mut cmd = t
        .world("fig3-13")
        .attach()
        .out(out)
        .quiet()
        .connect_timeout(30.0)
        .args([
            "--listen",
            endpoint,
            "--remote",
            "all",
            "--stall",
            "1@40:3000",
        ])
        .args(extra)
        .command();
    cmd.env("RUST_LOG", TLS_RACE_LOG);
    // (to a file: a pipe nobody reads while it runs would stop it)
    let log = std::fs::File::create(t.join("world.err")).unwrap();
    p.command(Side::World, cmd)
        .stderr(log)
        .spawn()
        .expect("the world starts in its namespace")
}

/// The run's five agents in the agents' namespace, each with its bundle of `keys` if given.
fn agents(p: &NetPair, t: &TempRun, endpoint: &str, keys: Option<&Path>) -> Vec<Child> {
    (1..=5u32)
        .map(|id| {
            let mut cmd = if id == 5 {
                leader_cmd(t.name())
            } else {
                agent_cmd(t.name(), id)
            };
            cmd.args(["--connect", endpoint, "--connect-timeout", "30"])
                .env("RUST_LOG", TLS_RACE_LOG);
            if let Some(k) = keys {
                cmd.arg("--keys").arg(k.join(format!("agent-{id}")));
            }
            // (to a file: an agent's pipe nobody reads while it runs would stop it)
            let log = std::fs::File::create(t.join(format!("agent-{id}.err"))).unwrap();
            p.command(Side::Agents, cmd)
                .stderr(log)
                .spawn()
                .expect("an agent starts")
        })
        .collect()
}

/// An outsider in the agents' namespace against run `run` at `endpoint`, for `ms`, with
/// `tls` flags (`--ca FILE` or `--bundle DIR`), started.
fn outsider(p: &NetPair, run: &str, endpoint: &str, ms: u64, tls: &[&str]) -> Child {
    let mut cmd = Command::new(bin("tether-outsider"));
    cmd.args(["--connect", endpoint, "--run", run, "--agents", "5"])
        .args(["--for-ms", &ms.to_string()])
        .args(tls)
        .stdout(Stdio::piped())
        .stderr(Stdio::null());
    p.command(Side::Agents, cmd)
        .spawn()
        .expect("the outsider starts")
}

/// What an outsider printed.
fn report(o: Child) -> Value {
    let out = o.wait_with_output().expect("the outsider ends");
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
        panic!(
            "the outsider's report: {e}: {}",
            String::from_utf8_lossy(&out.stdout)
        )
    })
}

/// Waits for the world and its agents; asserts they all succeeded; returns the world's
/// stderr.
fn finish(t: &TempRun, mut w: Child, agents: Vec<Child>) -> String {
    let status = w.wait().expect("the world");
    let err = std::fs::read_to_string(t.join("world.err")).unwrap_or_default();
    assert!(status.success(), "the world: {err}");
    for (i, mut a) in agents.into_iter().enumerate() {
        let st = a.wait().expect("an agent");
        let log = std::fs::read_to_string(t.join(format!("agent-{}.err", i + 1)));
        let log = log.unwrap_or_default();
        assert!(
            st.success(),
            "agent {}: {log}{}",
            i + 1,
            tls_race_hint(&log)
        );
    }
    err
}

/// The run reached with the in-process trajectory of fig3-13, byte for byte.
fn assert_untouched(t: &TempRun, out: &Path) -> Value {
    let s = summary(out);
    assert_eq!(s["outcome"], "reached", "{s}");
    assert_eq!(
        s["fault_count"], 0,
        "the planned stall is within the deadline: {s}"
    );
    let inproc = t.join("inprocess");
    t.world("fig3-13")
        .inprocess()
        .out(&inproc)
        .quiet()
        .succeeds();
    assert!(
        trajectory_bytes(out) == trajectory_bytes(&inproc),
        "the attacks changed the trajectory"
    );
    s
}

/// The logs of a run of [`world`] and [`agents`], where the upstream TLS race shows.
fn logs(t: &TempRun) -> Vec<PathBuf> {
    let agents = (1..=5).map(|id| t.join(format!("agent-{id}.err")));
    std::iter::once(t.join("world.err")).chain(agents).collect()
}

/// Again only after the upstream TLS race ([`again_after_the_tls_race`]).
#[test]
fn every_attack_of_an_outsider_on_an_mtls_world_is_refused() {
    again_after_the_tls_race("mtls", logs, every_attack_on_an_mtls_world);
}

fn every_attack_on_an_mtls_world(t: &TempRun) {
    let Some(p) = NetPair::or_skip(30) else {
        return;
    };
    let keys = t.join("keys");
    // six agents' bundles: agent-6 is the keystore's, but not the run's
    WorldCmd::new(["keys", "init"])
        .arg(&keys)
        .args(["--agents", "6", "--host", &WORLD_ADDR.to_string()])
        .succeeds();
    let endpoint = format!("tls/{WORLD_ADDR}:{}", p.world_port());
    let out = t.join("run");
    let keys_flag = keys.display().to_string();
    let w = world(&p, t, &out, &endpoint, &["--keys", &keys_flag]);
    let ca = keys.join("ca.pem").display().to_string();
    let bundle = |id: u32| keys.join(format!("agent-{id}")).display().to_string();
    // before the agents: a peer with the CA but no certificate, and agent 6 of the keystore.
    // The agents start once they are done: 128 MB of flood through TLS while five agents
    // join kept the world's Zenoh threads from the leader's link for over its lease (then 1 s)
    // twice in about ten runs on 2 busy cores (the leader recorded `dead` by liveliness at
    // step 0), a load no access control removes (see docs/guide/security.md).
    let nobody = outsider(&p, t.name(), &endpoint, 3000, &["--ca", &ca]);
    let six = outsider(
        &p,
        t.name(),
        &endpoint,
        3000,
        &["--bundle", &bundle(6), "--client"],
    );
    let (nobody, six) = (report(nobody), report(six));
    let a = agents(&p, t, &endpoint, Some(&keys));
    // once the run is under way (agent 2 joined): one holding agent 2's own certificate
    wait_for_lines(&out, 5 * 10);
    let two = outsider(
        &p,
        t.name(),
        &endpoint,
        4000,
        &["--bundle", &bundle(2), "--client"],
    );
    let two = report(two);
    let world_err = finish(t, w, a);
    let s = assert_untouched(t, &out);
    eprintln!("no certificate: {nobody}\nagent-6: {six}\nagent-2: {two}");
    eprintln!(
        "forged {} refused_views {} stray {}",
        s["forged_messages"], s["refused_views"], s["stray_messages"]
    );

    assert_eq!(
        nobody["connected"], false,
        "no certificate, no link: {nobody}"
    );
    for (who, r) in [("agent-6", &six), ("agent-2", &two)] {
        assert_eq!(
            r["connected"], true,
            "{who}: its certificate is the keystore's: {r}"
        );
        assert_eq!(r["samples"], 0, "{who} read nothing, not even `**`: {r}");
        assert!(r["sent"].as_u64() > Some(100), "{who} kept trying: {r}");
        assert_eq!(r["flooded"], 2000, "{who} flooded: {r}");
    }
    assert_eq!(
        six["tokens"],
        serde_json::json!([]),
        "agent-6 saw no token: {six}"
    );
    for (k, j) in six["joins"].as_array().unwrap().iter().enumerate() {
        assert_eq!(j, "no answer", "agent-6 joining as {}: {six}", k + 1);
    }
    let joins = two["joins"].as_array().unwrap();
    assert!(
        joins[1]
            .as_str()
            .unwrap()
            .contains("taken by another live session"),
        "{two}"
    );
    for k in [0, 2, 3, 4] {
        assert_eq!(
            joins[k],
            "no answer",
            "agent-2's certificate joining as {}: {two}",
            k + 1
        );
    }
    // and the world's own code saw one join of theirs only, agent 2's (the access policy
    // kept every other from it, whatever the time the outsider waited for an answer)
    let refused: Vec<&str> = world_err
        .lines()
        .filter(|l| l.contains("refused a join"))
        .collect();
    assert!(
        refused.len() == 1 && refused[0].contains("agent 2 of run"),
        "the joins the world refused: {refused:?}"
    );
    // what agent 2's certificate could put, on agent 2's input, was forged: recorded, never
    // applied; nothing reached any agent's view, nothing strayed onto another id
    assert!(s["forged_messages"].as_u64() > Some(0), "{s}");
    assert_eq!(s["refused_views"], 0, "{s}");
    assert_eq!(s["stray_messages"], 0, "{s}");
    let events = std::fs::read_to_string(out.join("events.jsonl")).unwrap();
    let forged: Vec<Value> = events
        .lines()
        .map(|l| serde_json::from_str::<Value>(l).unwrap())
        .filter(|e| e["kind"] == "forged")
        .collect();
    assert!(
        !forged.is_empty()
            && forged
                .iter()
                .all(|e| e["agent"] == 2 && e["sessions"][0] == "outsider")
    );
    assert_eq!(json(&out.join("world.json"))["remote"]["mutual_tls"], true);
}

#[test]
fn without_mutual_tls_forged_and_garbage_messages_are_refused_and_counted() {
    let Some(p) = NetPair::or_skip(31) else {
        return;
    };
    let t = TempRun::new("plain");
    let endpoint = format!("tcp/{WORLD_ADDR}:{}", p.world_port());
    let out = t.join("run");
    let w = world(&p, &t, &out, &endpoint, &["--insecure"]);
    let a = agents(&p, &t, &endpoint, None);
    // every id joined: the outsider comes during the run (the stall at step 40)
    wait_for_lines(&out, 5 * 10);
    let engine = tether_tests::engine_of(w.id());
    let rss = || tether_tests::rss_kb(engine).unwrap_or(0);
    let before = rss();
    // a client: the world routes its messages on to the agents, as for any client of its
    let o = report(outsider(&p, t.name(), &endpoint, 4000, &["--client"]));
    let after = rss();
    let err = finish(&t, w, a);
    let s = assert_untouched(&t, &out);
    eprintln!(
        "outsider sent {} and read {} samples; forged {} refused_views {} stray {}",
        o["sent"], o["samples"], s["forged_messages"], s["refused_views"], s["stray_messages"]
    );
    assert!(err.contains("without mutual TLS (--insecure)"), "{err}");
    assert_eq!(json(&out.join("world.json"))["remote"]["insecure"], true);
    assert_eq!(o["connected"], true);
    // what no check can stop without mutual TLS: reading the views
    assert!(o["samples"].as_u64() > Some(0), "{o}");
    // forged inputs (agent 2's, the leader's, a hello of agent 3's) recorded, never applied
    assert!(s["forged_messages"].as_u64() > Some(0), "{s}");
    // garbage and forged stops on agent 2's view key: refused by agent 2, which went on
    assert!(s["refused_views"].as_u64() > Some(0), "{s}");
    // the flood on id 99 (what of it crossed the link): counted, dropped as it came
    let stray = s["stray_messages"].as_u64().unwrap();
    assert!(stray > 1000 && stray <= 2000, "{s}");
    let grown_mb = (after.saturating_sub(before)) / 1024;
    eprintln!("the engine's resident memory grew {grown_mb} MB through 2,000 messages of 64 KB");
    assert!(
        grown_mb < 64,
        "125 MB of flood is not kept: grew {grown_mb} MB"
    );
}

#[test]
fn listening_beyond_loopback_without_mutual_tls_needs_insecure() {
    let Some(p) = NetPair::or_skip(32) else {
        return;
    };
    let t = TempRun::new("exposed");
    let port = p.world_port();
    for endpoint in [
        format!("tcp/{WORLD_ADDR}:{port}"),
        format!("tls/{WORLD_ADDR}:{port}"),
        format!("tcp/0.0.0.0:{port}"),
    ] {
        let cmd = t
            .world("fig3-13")
            .quiet()
            .out(t.join("run"))
            .args(["--listen", &endpoint, "--remote", "all"])
            .stderr(Stdio::piped())
            .command();
        let o = p.command(Side::World, cmd).output().expect("the world");
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{endpoint}: {e}");
        assert!(
            e.contains("--insecure") && e.contains("without mutual TLS"),
            "{endpoint}: {e}"
        );
        assert!(!t.join("run").exists(), "{endpoint}: nothing written");
    }
    // keys with a plain TCP endpoint are refused too, and loopback needs nothing
    let keys = t.join("keys");
    WorldCmd::new(["keys", "init"])
        .arg(&keys)
        .args(["--agents", "5"])
        .succeeds();
    let o = t
        .world("fig3-13")
        .quiet()
        .out(t.join("run"))
        .args([
            "--listen",
            &format!("tcp/{WORLD_ADDR}:{port}"),
            "--remote",
            "all",
            "--keys",
        ])
        .arg(&keys)
        .output();
    assert!(
        stderr(&o).contains("--keys needs a tls/ endpoint"),
        "{}",
        stderr(&o)
    );
}
