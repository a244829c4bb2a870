//! The README's two-host recipe (its section "Security"), followed as written: host A's
//! block in the world's network namespace, host B's in the agents', each in a checkout of
//! its own (a folder whose `target/release` holds the workspace's binaries). Only the
//! recipe's first line, which names host A's address and the run, is set to the test's own
//! (the world's end of the veth pair, and a run name no other test uses). Between the
//! keystore and the world, the test copies `keys/agent-*` to host B, as the recipe says.
//!
//! The run reaches with mutual TLS recorded, nothing forged, and the in-process trajectory
//! byte for byte. It runs again, five runs at most, when a log of a failed run shows the
//! upstream race that closes a good TLS link (eclipse-zenoh/zenoh#2557; what it prints says
//! so, and the failed run's folder is kept). Where network namespaces cannot be made, it
//! says why and passes as skipped; CI runs as root.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use tether_tests::netns::{
    again_after_the_tls_race, tls_race_hint, NetPair, Side, TLS_RACE_LOG, WORLD_ADDR,
};
use tether_tests::{bin, json, summary, trajectory_bytes, workspace_root, TempRun};

/// The line of each block that names host A's address and the run.
const SETTINGS: &str = "A=192.0.2.10 RUN=demo";

/// The fenced `sh` blocks of the README's section "Security", in order.
fn recipe() -> Vec<String> {
    let readme = std::fs::read_to_string(workspace_root().join("README.md")).expect("README.md");
    let section = readme
        .split("\n## ")
        .find(|s| s.starts_with("Security\n"))
        .expect("the README has a section \"Security\"");
    section
        .split("```sh\n")
        .skip(1)
        .map(|b| b.split("```").next().unwrap_or_default().to_string())
        .collect()
}

/// A checkout of host `name` under `t`: a folder whose `target/release` is the binaries'.
fn host(t: &TempRun, name: &str) -> PathBuf {
    let dir = t.join(name);
    let release = bin("tether-world").parent().unwrap().to_path_buf();
    std::fs::create_dir_all(dir.join("target")).unwrap();
    std::os::unix::fs::symlink(release, dir.join("target/release")).unwrap();
    dir
}

/// `script` run by bash with `-e` in `dir`, inside `side` of `p`, its output to files.
fn bash(p: &NetPair, side: Side, dir: &Path, script: &str, log: &str) -> Child {
    let mut cmd = Command::new("bash");
    cmd.args(["-e", "-c", script])
        .current_dir(dir)
        .env("RUST_LOG", TLS_RACE_LOG)
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(dir.join(format!("{log}.out"))).unwrap())
        .stderr(std::fs::File::create(dir.join(format!("{log}.err"))).unwrap());
    p.command(side, cmd).spawn().expect("bash starts")
}

/// Waits for `c`; asserts it succeeded, with its stderr.
fn succeeds(mut c: Child, dir: &Path, log: &str) {
    let status = c.wait().expect("a block of the recipe");
    let err = std::fs::read_to_string(dir.join(format!("{log}.err"))).unwrap_or_default();
    assert!(
        status.success(),
        "{log}: {status}: {err}{}",
        tls_race_hint(&err)
    );
}

/// Again only after the upstream TLS race ([`again_after_the_tls_race`]).
#[test]
fn the_readmes_two_host_recipe_runs_as_written_across_two_namespaces() {
    let logs = |t: &TempRun| {
        let world = t.join("host-a/world.err");
        vec![world, t.join("host-b/agents.err")]
    };
    again_after_the_tls_race("recipe", logs, the_recipe_as_written);
}

fn the_recipe_as_written(t: &TempRun) {
    let Some(p) = NetPair::or_skip(31) else {
        return;
    };
    let blocks = recipe();
    assert_eq!(blocks.len(), 2, "host A's block and host B's: {blocks:?}");
    let ours = format!("A={WORLD_ADDR} RUN={}", t.name());
    let [a, b] = [&blocks[0], &blocks[1]].map(|block| {
        assert!(block.contains(SETTINGS), "{block}");
        block.replacen(SETTINGS, &ours, 1)
    });
    // host A's block up to the copy, then the copy, then the rest
    let (keys, world) = a
        .split_once("\n# copy ")
        .map(|(k, w)| {
            (
                k.to_string(),
                w.split_once('\n').map_or("", |x| x.1).to_string(),
            )
        })
        .expect("host A's block says where to copy the agents' bundles");
    let (host_a, host_b) = (host(t, "host-a"), host(t, "host-b"));
    succeeds(
        bash(&p, Side::World, &host_a, &keys, "keys"),
        &host_a,
        "keys",
    );
    for id in 1..=5 {
        let copied = Command::new("cp")
            .arg("-r")
            .arg(host_a.join(format!("keys/agent-{id}")))
            .arg(&host_b)
            .status()
            .expect("cp");
        assert!(copied.success());
    }
    let settings = a.lines().find(|l| l.starts_with("A=")).unwrap();
    let w = bash(
        &p,
        Side::World,
        &host_a,
        &format!("{settings}\n{world}"),
        "world",
    );
    let agents = bash(&p, Side::Agents, &host_b, &b, "agents");
    succeeds(agents, &host_b, "agents");
    succeeds(w, &host_a, "world");
    let out = host_a.join("runs/fig3-13/latest");
    let s = summary(&out);
    let hint = tls_race_hint(&s.to_string());
    assert_eq!(s["outcome"], "reached", "{s}{hint}");
    assert_eq!(s["fault_count"], 0, "{s}{hint}");
    assert_eq!(s["forged_messages"], 0, "{s}");
    let remote = json(&out.join("world.json"))["remote"].clone();
    assert_eq!(remote["mutual_tls"], true, "{remote}");
    assert_eq!(remote["insecure"], false, "{remote}");
    let inproc = t.join("inprocess");
    t.world("fig3-13")
        .inprocess()
        .out(&inproc)
        .quiet()
        .succeeds();
    assert!(
        trajectory_bytes(&out) == trajectory_bytes(&inproc),
        "the recipe's run differs from --mode inprocess"
    );
}
