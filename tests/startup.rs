//! Start-up that scales (issue 34): an agent the world started goes on waiting for the run's
//! services past its `--connect-timeout` while that world lives, and a flock of 64 agent
//! processes starts while a second, busy bench holds the cores. Nothing here times a start:
//! only that it completes, and that a wait ends once its world is gone.

use std::process::{Command, Stdio};
use std::time::Duration;
use tether_tests::{agent_cmd, stderr, wait_for_exit, TempRun, WorldCmd};

/// An agent told (by `TETHER_WORLD_PID`) that a live process is its world outlasts its
/// 0.3 s timeout, and gives up once that process is gone; without it, it gives up alone.
#[test]
fn an_agent_waits_while_its_world_lives_and_not_after() {
    let t = TempRun::new("wpid");
    let mut world = Command::new("sleep")
        .arg("2")
        .spawn()
        .expect("sleep starts");
    let mut agent = agent_cmd(t.name(), 1)
        .args(["--connect-timeout", "0.3"])
        .env("TETHER_WORLD_PID", world.id().to_string())
        .stderr(Stdio::piped())
        .spawn()
        .expect("an agent starts");
    std::thread::sleep(Duration::from_millis(1200));
    assert!(
        agent.try_wait().expect("waitpid").is_none(),
        "the agent gave up while its world lived"
    );
    world.wait().expect("the stand-in world exits");
    let status = wait_for_exit(&mut agent, Duration::from_secs(30)).expect("the agent exits");
    let o = agent.wait_with_output().expect("agent output");
    assert!(!status.success());
    assert!(stderr(&o).contains("no world serves run"), "{}", stderr(&o));
    // no world named: the timeout alone
    let mut alone = agent_cmd(t.name(), 1)
        .args(["--connect-timeout", "0.3"])
        .env_remove("TETHER_WORLD_PID")
        .stderr(Stdio::null())
        .spawn()
        .expect("an agent starts");
    let status = wait_for_exit(&mut alone, Duration::from_secs(30)).expect("the agent exits");
    assert!(!status.success());
}

/// 64 agents as processes (`open-wide`, 3 steps, a 2 s `--connect-timeout`) start and the
/// run ends well while `bench --scaling 2000` (in-process, every core) runs beside them.
#[test]
fn sixty_four_agent_processes_start_beside_a_busy_bench() {
    let t = TempRun::new("busy");
    let mut hog = WorldCmd::new(["bench", "--scaling", "2000", "--steps", "100000", "-q"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn();
    // let it build its flock and hold the cores
    std::thread::sleep(Duration::from_secs(2));
    let o = t
        .world("open-wide")
        .set("params.agents=64")
        .set("run.max_steps=3")
        .connect_timeout(2.0)
        .out(t.join("run"))
        .quiet()
        .output();
    let _ = hog.kill();
    let _ = hog.wait();
    assert!(o.status.success(), "{}", stderr(&o));
}
