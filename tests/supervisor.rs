//! The supervisor of `tether-world run` over real processes: an engine killed with SIGKILL or
//! SIGSEGV mid-run, shared memory overwritten by a peer, and Ctrl-C through the supervisor.
//! Each run must end with a record that `check` accepts and leave no agent process and no
//! iceoryx2 file behind (the [`TempRun`] checks that when dropped).

use serde_json::Value;
use std::os::unix::process::CommandExt;
use std::path::Path;
use std::process::Child;
use std::time::Duration;
use tether_tests::{
    assert_checks, engine_of, parent_of, shm_prefix, summary, trajectory, wait_for_exit,
    wait_for_lines, RowStatus, TempRun, WorldCmd,
};

/// The exit code of a run whose world engine crashed (README, "Exit codes").
const CRASHED: i32 = 4;

/// Whether process `pid` still runs (a zombie does not).
fn alive(pid: u32) -> bool {
    // a zombie has exited: whether it is reaped is its (new) parent's business
    std::fs::read_to_string(format!("/proc/{pid}/stat")).is_ok_and(|stat| {
        stat.rfind(')')
            .and_then(|i| stat[i + 2..].split_whitespace().next().map(|st| st != "Z"))
            .unwrap_or(false)
    })
}

/// A run of fig3-13 as processes that stops at step 30 for 3 s (agent 2 stalls within the
/// 5 s deadline), quiet, writing into `out`.
fn stalled(t: &TempRun, out: &Path) -> WorldCmd {
    t.world("fig3-13")
        .out(out)
        .quiet()
        .args(["--stall", "2@30:3000"])
}

/// [`stalled`], started, with at least 25 whole steps recorded.
fn stalled_run(t: &TempRun, out: &Path) -> Child {
    let w = stalled(t, out).spawn();
    wait_for_lines(out, 1 + 5 * 25);
    w
}

/// The supervisor exits with [`CRASHED`], and the folder says `crashed` with `cause`, a last
/// step and the trajectory cut to it, passes `check` and has its `viewer.html`.
fn assert_crashed(w: &mut Child, out: &Path, signal: Option<i32>, cause: &str) -> Value {
    let status = wait_for_exit(w, Duration::from_secs(20)).expect("the supervisor exits");
    assert_eq!(status.code(), Some(CRASHED), "{status:?}");
    let s = summary(out);
    assert_eq!(s["outcome"], "crashed", "{s}");
    assert_eq!(s["crash"]["cause"], cause, "{s}");
    assert_eq!(s["crash"]["signal"].as_i64(), signal.map(i64::from), "{s}");
    let last = s["crash"]["last_step"].as_u64().expect("a last step");
    assert!(last >= 20, "the run got under way: last step {last}");
    assert_eq!(s["steps"].as_u64(), Some(last), "{s}");
    let rows = trajectory(out);
    assert_eq!(rows.last().map(|r| r.step), Some(last));
    assert!(rows.iter().all(|r| r.status != RowStatus::End));
    let events = std::fs::read_to_string(out.join("events.jsonl")).expect("events.jsonl");
    let end: Value = serde_json::from_str(events.lines().last().expect("an event")).unwrap();
    assert_eq!(end["kind"], "end");
    assert_eq!(end["outcome"], "crashed");
    assert_eq!(end["step"].as_u64(), Some(last));
    assert_checks(out);
    assert!(
        out.join("viewer.html").exists(),
        "a crashed run has its viewer"
    );
    s
}

/// Kills the engine of a stalled run with `signal`, sent up to `tries` times 200 ms apart
/// while the engine lives, and checks the `crashed` record named `cause`.
fn kill_engine(tag: &str, signal: libc::c_int, tries: usize, cause: &str) {
    let t = TempRun::new(tag);
    let out = t.join("run");
    let mut w = stalled_run(&t, &out);
    let engine = engine_of(w.id());
    for _ in 0..tries {
        // SAFETY: a signal to our own grandchild, the world engine.
        unsafe { libc::kill(engine as libc::pid_t, signal) };
        std::thread::sleep(Duration::from_millis(200));
        if parent_of(engine) != Some(w.id()) || !alive(engine) {
            break;
        }
    }
    assert_crashed(&mut w, &out, Some(signal), cause);
}

#[test]
fn an_engine_killed_with_sigkill_is_recorded_as_crashed_and_leaves_nothing() {
    // as the out-of-memory killer would
    kill_engine("sigkill", libc::SIGKILL, 1, "SIGKILL");
}

#[test]
fn an_engine_dying_of_sigsegv_is_recorded_as_crashed_and_leaves_nothing() {
    // Rust's runtime handles a first SIGSEGV to tell a stack overflow apart; one sent by
    // kill has no faulting address, so it resets the handler and returns: the second kills,
    // as a real fault (which recurs) does at once.
    kill_engine("sigsegv", libc::SIGSEGV, 2, "SIGSEGV");
}

/// Overwrites every shared-memory file of run `run` with `byte`-seeded garbage through plain
/// writes, as a same-user peer could; returns how many files.
fn overwrite_segments(run: &str, seed: u8) -> usize {
    use std::io::Write;
    let prefix = shm_prefix(run);
    let mut n = 0;
    for e in std::fs::read_dir("/dev/shm").expect("/dev/shm").flatten() {
        if !e.file_name().to_string_lossy().starts_with(&prefix) {
            continue;
        }
        let Ok(mut f) = std::fs::OpenOptions::new().write(true).open(e.path()) else {
            continue;
        };
        let len = f.metadata().map(|m| m.len()).unwrap_or(0) as usize;
        let garbage: Vec<u8> = (0..len)
            .map(|i| (i as u8).wrapping_mul(31).wrapping_add(seed) ^ 0xa5)
            .collect();
        if f.write_all(&garbage).is_ok() {
            n += 1;
        }
    }
    n
}

#[test]
fn shared_memory_overwritten_by_a_peer_ends_in_a_record_and_leaves_nothing() {
    for seed in [1u8, 2] {
        let t = TempRun::new("corrupt");
        let out = t.join("run");
        // the world waits at step 30 for agent 2: the garbage is read when it answers
        let mut w = stalled_run(&t, &out);
        let files = overwrite_segments(t.name(), seed);
        assert!(files > 0, "the live run has shared-memory files");
        let status = wait_for_exit(&mut w, Duration::from_secs(60)).expect("the run ends");
        let s = summary(&out);
        match status.code() {
            // detected: rejected messages or faults on record
            Some(0) => assert!(
                s["fault_count"].as_u64() > Some(0) || s["rejected_messages"].as_u64() > Some(0),
                "{files} segments overwritten went unnoticed: {s}"
            ),
            // contained: the supervisor recorded the engine's death
            Some(CRASHED) => assert_eq!(s["outcome"], "crashed", "{s}"),
            other => panic!("the run ended with {other:?}: {s}"),
        }
        assert_checks(&out);
    }
}

#[test]
fn ctrl_c_to_the_whole_group_stops_the_run_once_as_interrupted() {
    let t = TempRun::new("group");
    let out = t.join("run");
    let mut cmd = stalled(&t, &out).command();
    // its own group, as a shell's job: SIGINT goes to the supervisor and the engine
    cmd.process_group(0);
    let mut w = cmd.spawn().expect("the world starts");
    wait_for_lines(&out, 1 + 5 * 25);
    // SAFETY: SIGINT to the process group of our own child, as a terminal's Ctrl-C.
    unsafe { libc::kill(-(w.id() as libc::pid_t), libc::SIGINT) };
    let status = wait_for_exit(&mut w, Duration::from_secs(20)).expect("the run stops");
    assert_eq!(status.code(), Some(130), "128 + SIGINT: {status:?}");
    let s = summary(&out);
    assert_eq!(s["outcome"], "interrupted", "{s}");
    assert!(s.get("crash").is_none(), "{s}");
    assert_checks(&out);
}

#[test]
fn a_killed_supervisor_takes_its_engine_and_every_agent_down_at_once() {
    let t = TempRun::new("supkill");
    let out = t.join("run");
    let mut w = stalled_run(&t, &out);
    let engine = engine_of(w.id());
    wait_for_lines(&out, 10);
    let agents = tether_tests::processes_with(&["--run", t.name()])
        .into_iter()
        .filter(|&p| p != engine && p != w.id())
        .collect::<Vec<_>>();
    assert_eq!(agents.len(), 5, "the run's five agents: {agents:?}");
    w.kill().expect("SIGKILL the supervisor");
    let killed = std::time::Instant::now();
    w.wait().expect("the supervisor is reaped");
    // the engine dies with its supervisor, and every agent with the engine (both have
    // PR_SET_PDEATHSIG): no agent waits to find its world gone
    let until = killed + Duration::from_secs(5);
    while (alive(engine) || agents.iter().any(|&a| alive(a))) && std::time::Instant::now() < until {
        std::thread::sleep(Duration::from_millis(5));
    }
    let down = killed.elapsed();
    assert!(!alive(engine), "the engine outlived its supervisor");
    let left: Vec<u32> = agents.iter().copied().filter(|&a| alive(a)).collect();
    assert!(left.is_empty(), "agents {left:?} outlived their world");
    eprintln!("the engine and its 5 agents were down {down:?} after the supervisor's SIGKILL");
    assert!(
        down < Duration::from_secs(1),
        "they die with their parent, they do not wait to notice: {down:?}"
    );
    // their files stay until the next world of this user starts, in either mode (unless
    // another run of this user beside this test removed them first)
    if tether_tests::iceoryx_files(t.name()).is_empty() {
        eprintln!("the dead run's files were already removed (another run of this user)");
    }
    // files younger than 1 s are left alone, and a world of this user starting beside this
    // test may, by looking at them, make them young again: up to three next worlds
    let next = TempRun::new("supnext");
    for k in 0..3 {
        std::thread::sleep(Duration::from_millis(1100));
        next.world("ch2-open")
            .inprocess()
            .set("run.max_steps=3")
            .quiet()
            .out(next.join(format!("run{k}")))
            .succeeds();
        if tether_tests::iceoryx_files(t.name()).is_empty() {
            break;
        }
    }
    assert!(
        tether_tests::iceoryx_files(t.name()).is_empty(),
        "the next worlds, in-process, removed the dead run's files: {:?}",
        tether_tests::iceoryx_files(t.name())
    );
}

#[test]
fn sigterm_and_sighup_to_the_supervisor_end_the_run_as_interrupted() {
    for (signal, code) in [(libc::SIGTERM, 143), (libc::SIGHUP, 129)] {
        let t = TempRun::new("term");
        let out = t.join("run");
        let mut w = stalled_run(&t, &out);
        // SAFETY: a signal to our own child, the supervisor, as `kill` or `timeout` sends it
        unsafe { libc::kill(w.id() as libc::pid_t, signal) };
        let status = wait_for_exit(&mut w, Duration::from_secs(20)).expect("the run stops");
        assert_eq!(status.code(), Some(code), "signal {signal}: {status:?}");
        let s = summary(&out);
        assert_eq!(s["outcome"], "interrupted", "signal {signal}: {s}");
        assert!(s.get("crash").is_none(), "{s}");
        assert_eq!(s["fault_count"], 0, "stopping is no fault: {s}");
        assert!(out.join("viewer.html").exists(), "the folder is complete");
        assert_checks(&out);
    }
}

#[test]
fn ctrl_c_while_attach_mode_waits_for_agents_leaves_nothing() {
    let t = TempRun::new("waitint");
    let out = t.join("run");
    let mut w = t.attached_world("ch2-open", &out);
    // its stderr says it waits once every service exists
    use std::io::{BufRead, BufReader};
    let mut lines = BufReader::new(w.stderr.take().unwrap()).lines();
    for line in lines.by_ref() {
        if line.unwrap().contains("tether-leader") {
            break;
        }
    }
    assert!(
        !tether_tests::iceoryx_files(t.name()).is_empty(),
        "the world waits, its services made"
    );
    // SAFETY: SIGINT to our own child, the supervisor (as `kill -INT` does)
    unsafe { libc::kill(w.id() as libc::pid_t, libc::SIGINT) };
    let status = wait_for_exit(&mut w, Duration::from_secs(10)).expect("the world stops");
    let err: Vec<String> = lines.map_while(Result::ok).collect();
    assert_eq!(status.code(), Some(130), "{status:?}: {err:?}");
    assert!(
        err.iter()
            .any(|l| l.contains("interrupted before the first step (SIGINT)")),
        "{err:?}"
    );
    assert!(!err.iter().any(|l| l.contains("died")), "no crash: {err:?}");
    assert!(!out.exists(), "no run folder");
    assert!(
        tether_tests::iceoryx_files(t.name()).is_empty(),
        "no iceoryx2 file"
    );
}
