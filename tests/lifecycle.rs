//! The life of a run as processes: agents that never come, a killed world, Ctrl-C, two runs
//! at once, wrong names and ids, waiting without spinning, and the limits checked up front.

use std::io::Read;
use std::process::{Child, Stdio};
use std::time::{Duration, Instant};
use tether_tests::{
    agent_cmd, assert_all_exit, iceoryx_files, outcome, run_name, stderr, trajectory,
    trajectory_bytes, wait_for_exit, wait_for_lines, RowStatus, TempRun, WorldCmd,
};

/// A `ch2-open` world of `t` waiting (silently, up to `seconds`) for agents started by hand,
/// writing into `out` of its folder.
fn waiting_world(t: &TempRun, out: &str, seconds: f64) -> Child {
    t.world("ch2-open")
        .attach()
        .out(t.join(out))
        .connect_timeout(seconds)
        .stderr(Stdio::null())
        .spawn()
}

#[test]
fn a_world_waiting_for_agents_names_the_ones_that_never_came() {
    let t = TempRun::new("late");
    let out = t.join("run");
    let started = Instant::now();
    let w = t
        .world("ch2-open")
        .attach()
        .out(&out)
        .connect_timeout(3.0)
        .stderr(Stdio::piped())
        .spawn();
    // Only agents 1 and 2 come.
    std::thread::sleep(Duration::from_millis(300));
    let mut a: Vec<Child> = (1..=2)
        .map(|id| agent_cmd(t.name(), id).spawn().expect("an agent starts"))
        .collect();
    let o = w.wait_with_output().expect("world output");
    assert_eq!(o.status.code(), Some(2));
    let err = stderr(&o);
    assert!(err.contains("agents [3, 4, 5] did not connect"), "{err}");
    eprintln!(
        "a 3 s connect timeout ended the run after {:.1} s",
        started.elapsed().as_secs_f64()
    );
    assert!(!out.exists(), "no run folder for a run that never started");
    assert_all_exit(&mut a, Duration::from_secs(5), "the agents of a failed run");
}

#[test]
fn agents_exit_by_themselves_when_their_world_is_killed_and_the_name_is_reusable() {
    let t = TempRun::new("orphan");
    let killed = t.join("killed");
    let mut w = t.world("open-wide").out(&killed).quiet().attach().spawn();
    let mut agents = t.start_agents(5);
    // Let it run a few steps, then SIGKILL the world.
    wait_for_lines(&killed, 20);
    w.kill().expect("SIGKILL the world");
    w.wait().expect("the killed world is reaped");
    let since = Instant::now();
    for a in &mut agents {
        // Each agent checks its world every 250 ms: 5 s is generous.
        let st = wait_for_exit(a, Duration::from_secs(5)).expect("an orphaned agent exits");
        assert!(
            !st.success(),
            "an agent whose world vanished exits non-zero"
        );
    }
    eprintln!(
        "orphaned agents exited {:?} after the world's SIGKILL",
        since.elapsed()
    );
    let mut err = String::new();
    agents[0]
        .stderr
        .take()
        .expect("agent 1's stderr is piped")
        .read_to_string(&mut err)
        .expect("agent 1's stderr");
    assert!(err.contains("is gone"), "{err}");
    // What was recorded before the kill is readable, step by step: whole steps only, every
    // row complete.
    let rows = trajectory(&killed);
    assert!(rows.len() >= 19, "{} rows", rows.len());
    assert_eq!(rows.len() % 5, 0, "a step is cut short");
    assert!(trajectory_bytes(&killed).ends_with(b"\n"));
    for (k, step) in rows.chunks(5).enumerate() {
        let ids: Vec<(u64, u32)> = step.iter().map(|r| (r.step, r.id)).collect();
        let whole: Vec<(u64, u32)> = (1..=5).map(|id| (k as u64, id)).collect();
        assert_eq!(ids, whole, "step {k} is not whole");
    }
    // The dead world's files (unless another world of this user, a run beside this test,
    // removed them first): a run under another name removes them ...
    if iceoryx_files(t.name()).is_empty() {
        eprintln!("the killed world's files were already removed (another run of this user)");
    }
    std::thread::sleep(Duration::from_millis(1100)); // files younger than 1 s may be a run starting
    let other = TempRun::new("other");
    other
        .world("ch2-open")
        .out(other.join("r"))
        .quiet()
        .succeeds();
    assert!(
        iceoryx_files(t.name()).is_empty(),
        "the dead run was cleaned: {:?}",
        iceoryx_files(t.name())
    );
    other.assert_clean();
    // ... and do not stop a new run under the same name either.
    t.world("ch2-open").out(t.join("again")).quiet().succeeds();
}

#[test]
fn ctrl_c_stops_the_whole_flock_and_keeps_what_was_recorded() {
    let t = TempRun::new("sigint");
    let out = t.join("run");
    let mut w = t.world("open-wide").out(&out).quiet().spawn();
    wait_for_lines(&out, 30);
    // SAFETY: sending SIGINT to our own child.
    unsafe { libc::kill(w.id() as libc::pid_t, libc::SIGINT) };
    let status = wait_for_exit(&mut w, Duration::from_secs(10)).expect("the world stops on Ctrl-C");
    assert_eq!(status.code(), Some(130), "128 + SIGINT: {status:?}");
    assert_eq!(outcome(&out), "interrupted");
    let rows = trajectory(&out);
    let last = rows.last().expect("rows");
    assert_eq!(
        last.status,
        RowStatus::End,
        "the final state is recorded: {last:?}"
    );
    assert!(out.join("snapshots.svg").exists());
    assert!(
        out.join("viewer.html").exists(),
        "an interrupted run has its viewer"
    );
}

#[test]
fn two_runs_at_once_do_not_interfere_and_a_run_name_is_taken_once() {
    let (a, b) = (TempRun::new("pa"), TempRun::new("pb"));
    let spawn = |t: &TempRun| t.world("fig3-12").out(t.join("r")).quiet().spawn();
    let (mut x, mut y) = (spawn(&a), spawn(&b));
    assert!(x.wait().expect("world a").success() && y.wait().expect("world b").success());
    assert!(trajectory_bytes(&a.join("r")) == trajectory_bytes(&b.join("r")));
    a.assert_clean();
    b.assert_clean();

    // A live world holds its name: a second world with the same --run is refused.
    let t = TempRun::new("taken");
    let mut first = waiting_world(&t, "first", 5.0);
    std::thread::sleep(Duration::from_millis(500));
    let o = t.world("ch2-open").out(t.join("second")).quiet().output();
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("already in use"), "{}", stderr(&o));
    assert!(!t.join("second").exists());
    let _ = first.wait();
}

#[test]
fn an_agent_with_a_wrong_run_or_id_fails_clearly() {
    let o = agent_cmd(&run_name("nobody"), 1)
        .args(["--connect-timeout", "0.5"])
        .output()
        .expect("an agent starts");
    assert_eq!(o.status.code(), Some(1));
    let err = stderr(&o);
    assert!(err.contains("no world serves run"), "{err}");
    // a bad name is a usage error, refused as the flags are parsed
    let o = agent_cmd("bad/name", 1).output().expect("an agent starts");
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("run name \"bad/name\""),
        "{}",
        stderr(&o)
    );

    let t = TempRun::new("ids");
    let mut w = waiting_world(&t, "r", 4.0);
    for (id, needle) in [(9, "not in run"), (5, "is the leader")] {
        let o = agent_cmd(t.name(), id).output().expect("an agent starts");
        assert_eq!(o.status.code(), Some(1), "id {id}");
        let err = stderr(&o);
        assert!(err.contains(needle), "id {id}: {err}");
    }
    let _ = w.wait();
}

/// CPU time (user + system, in clock ticks) a process has used, from `/proc/<pid>/stat`.
fn cpu_ticks(pid: u32) -> u64 {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).expect("/proc/<pid>/stat");
    // fields after the command name, which is in parentheses and may hold spaces
    let rest = &stat[stat.rfind(')').expect("comm") + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    f[11].parse::<u64>().expect("utime") + f[12].parse::<u64>().expect("stime")
}

#[test]
fn a_waiting_agent_and_a_waiting_world_sleep() {
    let t = TempRun::new("idle");
    // The world waits for five agents; only agent 1 comes, then both wait.
    let mut w = waiting_world(&t, "r", 6.0);
    let mut agent = agent_cmd(t.name(), 1).spawn().expect("an agent starts");
    std::thread::sleep(Duration::from_millis(1000));
    // `tether-world run` is a supervisor; the world engine is its child
    let engine = tether_tests::engine_of(w.id());
    let ticks = || (cpu_ticks(agent.id()), cpu_ticks(w.id()), cpu_ticks(engine));
    let (a0, s0, e0) = ticks();
    std::thread::sleep(Duration::from_millis(3000));
    let (a1, s1, e1) = ticks();
    // A clock tick is 10 ms: a spinning process would use about 300 ticks in 3 s.
    assert!(
        a1 - a0 <= 5,
        "the waiting agent used {} ticks in 3 s",
        a1 - a0
    );
    assert!(
        e1 - e0 <= 10,
        "the waiting world engine used {} ticks in 3 s",
        e1 - e0
    );
    assert!(
        s1 - s0 <= 2,
        "the supervisor, asleep in waitpid, used {} ticks in 3 s",
        s1 - s0
    );
    let _ = w.wait();
    assert!(wait_for_exit(&mut agent, Duration::from_secs(5)).is_some());
}

/// A flock past the per-view cap of 64 sensed agents, as processes (the runtime's cap is
/// 256). Slow in debug builds: run it with `cargo test --release -p tether-tests -- --ignored`.
#[test]
#[ignore]
fn a_hundred_and_twenty_eight_agents_as_processes_complete_a_run() {
    let t = TempRun::new("big");
    let out = t.join("r");
    let started = Instant::now();
    t.world("open-wide")
        .set("params.agents=128")
        .set("run.max_steps=50")
        .out(&out)
        .quiet()
        .succeeds();
    eprintln!(
        "128 agents: {} in {:.1} s",
        outcome(&out),
        started.elapsed().as_secs_f64()
    );
    assert_eq!(
        trajectory(&out).len() % 128,
        0,
        "every step has every agent"
    );
    t.assert_clean();
    let o = t
        .world("open-wide")
        .set("params.agents=257")
        .out(t.join("too-many"))
        .quiet()
        .output();
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("at most 256"));
}

#[test]
fn more_agents_than_the_services_hold_or_the_limits_allow_are_refused_up_front() {
    let t = TempRun::new("limits");
    let o = WorldCmd::run("open-wide")
        .set("params.agents=257")
        .out(t.join("a"))
        .quiet()
        .output();
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("at most 256"));
    assert!(!t.join("a").exists());
    // Too few file descriptors: the error names the limit to raise.
    let o = WorldCmd::run("open-wide")
        .set("params.agents=20")
        .out(t.join("b"))
        .quiet()
        .fd_limit(100)
        .output();
    assert_eq!(o.status.code(), Some(2));
    let err = stderr(&o);
    assert!(
        err.contains("ulimit -n") && err.contains("limit is 100"),
        "{err}"
    );
    assert!(!t.join("b").exists());
}
