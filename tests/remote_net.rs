//! Agents on "another computer" over a network that misbehaves: the world in one network
//! namespace of the test's own, remote agents in another, joined by a veth pair with a delay
//! (netem 2 ms +- 1 ms where the kernel has it, else the kit's TCP relay, 1-3 ms per chunk
//! each way; see `tests/src/netns.rs`). The run stays deterministic and reaches; an agent
//! whose link is taken down mid-run is detected and the fault policy applied. Where
//! namespaces cannot be made, each test prints why and passes as skipped.

use serde_json::Value;
use std::process::{Child, Command, Stdio};
use std::time::Duration;
use tether_tests::netns::{NetPair, Side, WORLD_ADDR};
use tether_tests::{
    agent_cmd, leader_cmd, outcome, summary, trajectory, trajectory_bytes, wait_for_exit,
    wait_for_lines, TempRun,
};

/// Starts agent `id` of `n` (the leader when `id == n`) inside the agents' namespace,
/// connecting over Zenoh to `endpoint`.
fn remote_agent(p: &NetPair, t: &TempRun, id: u32, n: u32, endpoint: &str) -> Child {
    let mut cmd = if id == n {
        leader_cmd(t.name())
    } else {
        agent_cmd(t.name(), id)
    };
    cmd.args(["--connect", endpoint, "--connect-timeout", "30"]);
    p.command(Side::Agents, cmd)
        .spawn()
        .unwrap_or_else(|e| panic!("agent {id} in {}: {e}", p.name(Side::Agents)))
}

/// Starts local agent `id` (iceoryx2), in this machine's namespace: shared memory does not
/// care about network namespaces.
fn local_agent(t: &TempRun, id: u32) -> Child {
    let mut cmd: Command = agent_cmd(t.name(), id);
    cmd.args(["--connect-timeout", "30"]);
    cmd.spawn()
        .unwrap_or_else(|e| panic!("local agent {id}: {e}"))
}

#[test]
fn remote_agents_behind_a_delayed_link_reach_with_the_in_process_trajectory() {
    let Some(p) = NetPair::or_skip(13) else {
        return;
    };
    let t = TempRun::new("netdelay");
    let (preset, n) = ("ch2-open", 5);
    let port = p.world_port();
    let out = t.join("zenoh");
    let world = t
        .world(preset)
        .attach()
        .out(&out)
        .quiet()
        .connect_timeout(30.0)
        .args([
            "--listen",
            &format!("tcp/{WORLD_ADDR}:{port}"),
            // (plain TCP beyond loopback: this tests the network, not its security)
            "--insecure",
            "--remote",
            "all",
        ])
        .stderr(Stdio::piped())
        .command();
    let w = p
        .command(Side::World, world)
        .spawn()
        .expect("the world starts in its namespace");
    let endpoint = format!("tcp/{}", p.agents_endpoint(port));
    let mut agents: Vec<Child> = (1..=n)
        .map(|id| remote_agent(&p, &t, id, n, &endpoint))
        .collect();
    let o = w.wait_with_output().expect("the world");
    assert!(
        o.status.success(),
        "the world over {endpoint} ({:?}): {}",
        p.delay(),
        String::from_utf8_lossy(&o.stderr)
    );
    for (i, a) in agents.iter_mut().enumerate() {
        assert!(
            a.wait().expect("an agent").success(),
            "remote agent {}",
            i + 1
        );
    }
    assert_eq!(outcome(&out), "reached", "{}", summary(&out));
    let inproc = t.join("inprocess");
    t.world(preset).inprocess().out(&inproc).quiet().succeeds();
    assert!(
        trajectory_bytes(&out) == trajectory_bytes(&inproc),
        "trajectory.csv over the delayed link differs from --mode inprocess"
    );
    eprintln!(
        "netns: {preset} reached in {} steps over {endpoint} ({:?}), byte-identical",
        summary(&out)["steps"],
        p.delay()
    );
}

#[test]
fn an_agent_whose_link_goes_down_mid_run_is_detected_and_removed() {
    let Some(p) = NetPair::or_skip(14) else {
        return;
    };
    let t = TempRun::new("netdown");
    let (preset, n, lost) = ("fig3-13", 5u32, 2u32);
    let port = p.world_port();
    let out = t.join("r");
    let world = t
        .world(preset)
        .attach()
        .out(&out)
        .quiet()
        .connect_timeout(30.0)
        // (a skipped step waits out the deadline: at 1 s, the 3 s lease ends long before the
        // flock, which goes on without the stuck agent, tears; at 300 ms fig3-13 tore 13-15
        // steps after the cut, and a loaded machine saw the lease end too late)
        .deadline_ms(1000)
        .args([
            "--listen",
            &format!("tcp/{WORLD_ADDR}:{port}"),
            // (plain TCP beyond loopback: this tests the network, not its security)
            "--insecure",
            "--remote",
            &lost.to_string(),
            "--on-fault",
            "remove",
        ])
        .command();
    let mut w = p
        .command(Side::World, world)
        .spawn()
        .expect("the world starts in its namespace");
    let endpoint = format!("tcp/{}", p.agents_endpoint(port));
    let mut remote = remote_agent(&p, &t, lost, n, &endpoint);
    let mut local: Vec<Child> = (1..n)
        .filter(|&id| id != lost)
        .map(|id| local_agent(&t, id))
        .collect();
    local.push({
        let mut c = leader_cmd(t.name());
        c.args(["--connect-timeout", "30"]);
        c.spawn().expect("the leader starts")
    });
    // 20 steps in, the remote agent's link goes down and stays down.
    wait_for_lines(&out, n as usize * 20);
    p.link_down();
    assert!(
        w.wait().expect("the world").success(),
        "the run goes on without the lost agent and ends"
    );
    for a in &mut local {
        assert!(a.wait().expect("a local agent").success(), "a local agent");
    }
    // The remote agent loses its world (lease) and exits by itself; its exit code is not
    // the point.
    assert!(
        wait_for_exit(&mut remote, Duration::from_secs(30)).is_some(),
        "the cut-off remote agent exits by itself"
    );
    let s = summary(&out);
    let faults: Vec<&Value> = s["faults"]
        .as_array()
        .expect("faults")
        .iter()
        .filter(|f| f["agent"] == lost)
        .collect();
    let dead = faults
        .iter()
        .find(|f| f["kind"] == "dead")
        .unwrap_or_else(|| panic!("agent {lost} recorded dead: {s}"));
    let by = dead["detected_by"].as_str().unwrap_or_default();
    assert!(
        ["liveliness", "deadline"].contains(&by),
        "detected by the lease or the deadline, not {by}: {dead}"
    );
    assert_eq!(dead["action"], "remove", "{dead}");
    let step = dead["step"].as_u64().expect("the fault's step");
    assert!(step >= 20, "not before the link went down: {dead}");
    let rows = trajectory(&out);
    let last = rows.iter().map(|r| r.step).max().expect("rows");
    assert!(last > step, "the run went on after the fault");
    assert!(
        rows.iter().all(|r| r.id != lost || r.step <= step),
        "agent {lost} has no row after it was removed"
    );
    eprintln!(
        "netns: agent {lost} cut off at about step 20 ({:?}): faults {faults:?}",
        p.delay()
    );
}
