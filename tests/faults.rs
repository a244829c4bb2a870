//! Fault injection over real processes: kills, stalls and corrupt inputs, each policy, the
//! restart hold, an external SIGKILL, a seeded chaos run. Every test checks the records are whole: one row
//! per step for every agent in the world at that step, and the fault listed at its step.

use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use tether_tests::{
    json, processes_with, stderr, summary, trajectory, trajectory_bytes, wait_for_lines, TempRun,
    WorldCmd,
};

/// A finished run with faults; its [`TempRun`] checks, when dropped, that nothing is left.
struct Run {
    dir: PathBuf,
    summary: Value,
    /// step -> ids with a row at that step, in file order
    rows: BTreeMap<u64, Vec<u32>>,
    /// (step, id) -> status
    status: BTreeMap<(u64, u32), String>,
    _run: TempRun,
}

/// Reads the run folder `dir` of `run` and checks that its records are whole and that the
/// run left nothing behind.
fn load(dir: &Path, run: TempRun) -> Run {
    let summary = summary(dir);
    let mut rows: BTreeMap<u64, Vec<u32>> = BTreeMap::new();
    let mut status = BTreeMap::new();
    for row in trajectory(dir) {
        let (step, id) = (row.step, row.id);
        rows.entry(step).or_default().push(id);
        assert!(
            status
                .insert((step, id), row.status.as_str().to_string())
                .is_none(),
            "duplicated row step {step} id {id}"
        );
    }
    let steps = summary["steps"].as_u64().unwrap();
    assert_eq!(
        rows.keys().copied().collect::<Vec<_>>(),
        (0..=steps).collect::<Vec<_>>(),
        "a step is missing"
    );
    for (step, ids) in &rows {
        let mut sorted = ids.clone();
        sorted.sort_unstable();
        assert_eq!(&sorted, ids, "rows of step {step} out of order");
    }
    run.assert_clean();
    Run {
        dir: dir.to_path_buf(),
        summary,
        rows,
        status,
        _run: run,
    }
}

/// `tether-world run PRESET ARGS... --deadline-ms 300` as processes, loaded.
fn faulty(args: &[&str], tag: &str) -> Run {
    let t = TempRun::new(tag);
    let dir = t.join("r");
    let (preset, rest) = args.split_first().expect("a preset");
    t.world(preset)
        .out(&dir)
        .quiet()
        .deadline_ms(300)
        .args(rest)
        .succeeds();
    load(&dir, t)
}

impl Run {
    fn faults(&self) -> Vec<&Value> {
        self.summary["faults"].as_array().unwrap().iter().collect()
    }

    fn fault(&self, agent: u64, step: u64) -> &Value {
        self.faults()
            .into_iter()
            .find(|f| f["agent"].as_u64() == Some(agent) && f["step"].as_u64() == Some(step))
            .unwrap_or_else(|| {
                panic!(
                    "no fault of agent {agent} at step {step}: {:?}",
                    self.faults()
                )
            })
    }

    fn agents_at(&self, step: u64) -> Vec<u32> {
        self.rows[&step].clone()
    }

    fn events(&self) -> Vec<Value> {
        std::fs::read_to_string(self.dir.join("events.jsonl"))
            .unwrap()
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect()
    }

    /// The line of `events.jsonl` of the first event of `kind` for `agent` at `step`.
    fn event_at(&self, kind: &str, agent: u64, step: u64) -> usize {
        self.events()
            .iter()
            .position(|e| e["kind"] == kind && e["agent"] == agent && e["step"] == step)
            .unwrap_or_else(|| panic!("no {kind} event of agent {agent} at step {step}"))
    }

    /// Checks that agent `agent`'s injected kill at `step`, its fault there and its rejoin at
    /// `rejoin` come in that order in `events.jsonl`, and that `summary.json` lists the rejoin.
    fn assert_kill_fault_rejoin(&self, agent: u64, step: u64, rejoin: u64) {
        let kill = self.event_at("injected", agent, step);
        let fault = self.event_at("fault", agent, step);
        let back = self.event_at("rejoined", agent, rejoin);
        assert!(
            kill < fault && fault < back,
            "lines {kill}, {fault}, {back}"
        );
        let rejoined = self.summary["rejoined"].as_array().unwrap();
        assert_eq!(
            rejoined
                .iter()
                .map(|r| (r["agent"].as_u64(), r["step"].as_u64()))
                .collect::<Vec<_>>(),
            vec![(Some(agent), Some(rejoin))]
        );
    }
}

#[test]
fn a_killed_follower_is_frozen_removed_or_restarted() {
    let freeze = faulty(&["fig3-13", "--kill", "2@20", "--on-fault", "freeze"], "kf");
    let f = freeze.fault(2, 20);
    assert_eq!(
        (
            f["kind"].as_str(),
            f["detected_by"].as_str(),
            f["action"].as_str()
        ),
        (Some("dead"), Some("waitpid"), Some("freeze"))
    );
    assert_eq!(
        freeze.faults().len(),
        1,
        "the frozen agent's later steps are not new faults"
    );
    for step in 20..freeze.summary["steps"].as_u64().unwrap() {
        assert_eq!(
            freeze.agents_at(step),
            vec![1, 2, 3, 4, 5],
            "a frozen body stays in the world"
        );
        assert_eq!(freeze.status[&(step, 2)], "frozen");
    }

    let remove = faulty(&["fig3-13", "--kill", "2@20", "--on-fault", "remove"], "kr");
    assert_eq!(remove.fault(2, 20)["action"], "remove");
    assert_eq!(remove.agents_at(20), vec![1, 2, 3, 4, 5]);
    for step in 21..=remove.summary["steps"].as_u64().unwrap() {
        assert_eq!(
            remove.agents_at(step),
            vec![1, 3, 4, 5],
            "a removed agent leaves the world"
        );
    }

    let restart = faulty(
        &["fig3-13", "--kill", "2@20", "--on-fault", "restart"],
        "kx",
    );
    assert_eq!(restart.fault(2, 20)["action"], "restart");
    // rejoins at the next step, after its kill and its fault
    restart.assert_kill_fault_rejoin(2, 20, 21);
    assert_eq!(
        restart.status[&(21, 2)],
        "solved",
        "the new process answers with fresh state"
    );
    assert_eq!(
        restart.summary["outcome"], "reached",
        "the flock carries on"
    );
}

#[test]
fn a_restart_hold_costs_the_killed_agent_no_step() {
    let free = faulty(&["ch2-open"], "hfree");
    assert_eq!(
        (
            free.summary["outcome"].as_str(),
            free.summary["steps"].as_u64()
        ),
        (Some("reached"), Some(91))
    );
    // Without the hold agent 4 loses step 8 and the leader opens the link past D_n.
    let lost = faulty(
        &["ch2-open", "--kill", "4@8", "--on-fault", "restart"],
        "hlost",
    );
    assert_eq!(
        (
            lost.summary["outcome"].as_str(),
            lost.summary["steps"].as_u64()
        ),
        (Some("disconnected"), Some(9))
    );
    assert_eq!(lost.status[&(8, 4)], "frozen");

    let args = [
        "ch2-open",
        "--kill",
        "4@8",
        "--on-fault",
        "restart",
        "--restart-hold-ms",
        "20000",
    ];
    let held = faulty(&args, "hheld");
    assert_eq!(held.summary["outcome"], "reached");
    assert_eq!(held.status[&(8, 4)], "solved", "step 8 has agent 4's input");
    let f = held.fault(4, 8);
    assert_eq!(
        (f["kind"].as_str(), f["action"].as_str()),
        (Some("dead"), Some("restart")),
        "the kill is still a fault"
    );
    held.assert_kill_fault_rejoin(4, 8, 8);
    assert!(
        trajectory_bytes(&held.dir) == trajectory_bytes(&free.dir),
        "caught up on its predecessor's views, the new process decides as the dead one would"
    );
    assert_eq!(
        json(&held.dir.join("world.json"))["run"]["restart_hold_ms"],
        20000
    );
    WorldCmd::new(["check"]).arg(&held.dir).succeeds();
    // replay reads the hold from world.json: without it, the replay would end at step 9
    let again = held._run.join("again");
    WorldCmd::new(["replay"])
        .arg(&held.dir)
        .out(&again)
        .succeeds();
}

#[test]
fn a_restarted_agent_that_misses_the_hold_loses_the_step_as_without_it() {
    // The new process stalls 1.5 s on the step it is asked again: the 300 ms hold runs out.
    let args = [
        "fig3-13",
        "--kill",
        "2@20",
        "--stall",
        "2@20:1500",
        "--on-fault",
        "restart",
        "--restart-hold-ms",
        "300",
    ];
    let r = faulty(&args, "hmiss");
    let f = r.fault(2, 20);
    assert_eq!(
        (f["kind"].as_str(), f["action"].as_str()),
        (Some("dead"), Some("restart"))
    );
    let detail = f["detail"].as_str().unwrap();
    assert!(
        detail.contains("restart hold of 300 ms") && detail.contains("went on without it"),
        "{detail}"
    );
    assert_eq!(r.status[&(20, 2)], "frozen", "step 20 went on without it");
    let rejoin = r.summary["rejoined"][0]["step"]
        .as_u64()
        .expect("it came back");
    assert!(rejoin > 20, "rejoined at step {rejoin}");
    assert_eq!(r.status[&(rejoin, 2)], "solved");
    r.assert_kill_fault_rejoin(2, 20, rejoin);
    assert_eq!(r.summary["outcome"], "reached", "the flock carries on");
}

#[test]
fn a_killed_leader_is_a_fault_like_any_other() {
    let r = faulty(&["fig3-12", "--kill", "5@30"], "kl");
    let f = r.fault(5, 30);
    assert_eq!(
        (f["kind"].as_str(), f["action"].as_str()),
        (Some("dead"), Some("freeze"))
    );
    assert_eq!(r.status[&(31, 5)], "frozen");
    let restarted = faulty(
        &["fig3-12", "--kill", "5@30", "--on-fault", "restart"],
        "klr",
    );
    assert_eq!(
        restarted.status[&(31, 5)],
        "path",
        "a restarted leader carries on along its path"
    );
    assert_eq!(restarted.summary["outcome"], "reached");
}

#[test]
fn a_stalled_agent_misses_its_deadline_and_comes_back() {
    let r = faulty(&["fig3-13", "--stall", "3@25:500"], "st");
    let f = r.fault(3, 25);
    assert_eq!(
        (
            f["kind"].as_str(),
            f["detected_by"].as_str(),
            f["action"].as_str()
        ),
        (Some("missed_deadline"), Some("deadline"), Some("skip"))
    );
    assert_eq!(
        r.status[&(25, 3)],
        "frozen",
        "nothing applied at the missed step"
    );
    // 500 ms of stall against a 300 ms deadline: at most the next step is lost as well.
    let back = (26..30)
        .find(|&k| r.status[&(k, 3)] == "solved")
        .expect("the agent answers again");
    assert!(back <= 27, "back at step {back}");
    assert!(
        r.faults().iter().all(|f| f["agent"] == 3),
        "no one else is affected"
    );
    let late = r.summary["rejected_messages"].as_u64().unwrap();
    assert!(
        late >= 1,
        "the late answer arrived, was thrown away and counted ({late})"
    );
}

#[test]
fn a_corrupt_input_is_never_applied() {
    let r = faulty(&["fig3-13", "--corrupt", "4@40"], "co");
    let f = r.fault(4, 40);
    assert_eq!(
        (f["kind"].as_str(), f["detected_by"].as_str()),
        (Some("invalid_input"), Some("input check"))
    );
    let rows = trajectory(&r.dir);
    let row = rows.iter().find(|r| (r.step, r.id) == (40, 4)).unwrap();
    assert!(
        (row.ux, row.uy, row.status.as_str()) == (0.0, 0.0, "frozen"),
        "zero input, not applied: {row:?}"
    );
    assert!(
        rows.iter()
            .all(|r| [r.x, r.y, r.ux, r.uy].iter().all(|v| v.is_finite())),
        "no non-finite number reached the records"
    );
    assert_eq!(r.status[&(41, 4)], "solved");
}

#[test]
fn a_sigkill_from_outside_is_detected_the_same_way() {
    let t = TempRun::new("ext");
    let dir = t.join("r");
    let mut w = t
        .world("fig3-13")
        .out(&dir)
        .quiet()
        .deadline_ms(300)
        .spawn();
    wait_for_lines(&dir, 5 * 30);
    let pids = processes_with(&["--run", t.name(), "--id", "3"]);
    assert_eq!(pids.len(), 1, "agent 3's process");
    // SAFETY: SIGKILL to agent 3 of our own run, as a person would with kill -9.
    unsafe { libc::kill(pids[0] as libc::pid_t, libc::SIGKILL) };
    assert!(w.wait().unwrap().success());
    let r = load(&dir, t);
    let dead: Vec<&Value> = r.faults().into_iter().filter(|f| f["agent"] == 3).collect();
    assert_eq!(dead.len(), 1);
    assert_eq!(
        (dead[0]["kind"].as_str(), dead[0]["detected_by"].as_str()),
        (Some("dead"), Some("waitpid"))
    );
    let step = dead[0]["step"].as_u64().unwrap();
    assert!(step >= 29, "detected at the step it died ({step})");
    assert_eq!(r.status[&(step, 3)], "frozen");
}

#[test]
fn a_seeded_chaos_run_records_every_fault_and_leaves_nothing_behind() {
    let args = [
        "open-wide",
        "--set",
        "params.agents=10",
        "--set",
        "run.max_steps=200",
        "--chaos",
        "3:0.01",
        "--on-fault",
        "restart",
        // Without a hold a restarted agent must answer its first view within the 300 ms
        // deadline, a wall-clock race: on a loaded machine one came back a step late, the
        // trajectory diverged and the second run drew fewer faults. With it, a restarted
        // agent always answers the step it died in, and kills no longer depend on timing.
        "--restart-hold-ms",
        "20000",
    ];
    let r = faulty(&args, "chaos");
    let events = r.events();
    let injected: Vec<&Value> = events.iter().filter(|e| e["kind"] == "injected").collect();
    let kills = injected.iter().filter(|e| e["fault"] == "kill").count();
    let stalls = injected.iter().filter(|e| e["fault"] == "stall").count();
    assert!(
        kills + stalls >= 15,
        "the seed gives a real storm: {kills} kills, {stalls} stalls"
    );
    for e in &injected {
        let (agent, step) = (e["agent"].as_u64().unwrap(), e["step"].as_u64().unwrap());
        let f = r.fault(agent, step);
        let expected = if e["fault"] == "kill" {
            "dead"
        } else {
            "missed_deadline"
        };
        assert_eq!(f["kind"], expected, "agent {agent} step {step}");
    }
    let rejoined = r.summary["rejoined"].as_array().unwrap();
    assert_eq!(rejoined.len(), kills, "every killed agent came back");
    for e in injected.iter().filter(|e| e["fault"] == "kill") {
        let (agent, step) = (e["agent"].as_u64().unwrap(), e["step"].as_u64().unwrap());
        assert!(
            rejoined
                .iter()
                .any(|j| j["agent"] == agent && j["step"] == step),
            "agent {agent} answered step {step}, the one it died in"
        );
        assert_ne!(r.status[&(step, agent as u32)], "frozen");
    }
    for step in 0..=r.summary["steps"].as_u64().unwrap() {
        assert_eq!(
            r.agents_at(step),
            (1..=10).collect::<Vec<u32>>(),
            "step {step}"
        );
    }
    // The same seed gives the same storm.
    let again = faulty(&args, "chaos2");
    let same: Vec<Value> = again
        .events()
        .into_iter()
        .filter(|e| e["kind"] == "injected")
        .collect();
    assert_eq!(same.len(), injected.len());
    eprintln!(
        "chaos 3:0.01 over 10 agents: {kills} kills, {stalls} stalls, {} faults",
        r.faults().len()
    );
}

#[test]
fn fault_flags_are_checked() {
    for (args, needle) in [
        (
            vec!["run", "fig3-12", "--kill", "9@10", "--quiet"],
            "no agent 9",
        ),
        (
            vec!["run", "fig3-12", "--kill", "x@10", "--quiet"],
            "not a number",
        ),
        (
            vec!["run", "fig3-12", "--stall", "2@10", "--quiet"],
            "ID@STEP:MS",
        ),
        (
            vec!["run", "fig3-12", "--chaos", "1:2.0", "--quiet"],
            "probability",
        ),
        (
            vec![
                "run",
                "fig3-12",
                "--mode",
                "inprocess",
                "--corrupt",
                "2@3",
                "--quiet",
            ],
            "need --mode processes",
        ),
        (
            vec!["run", "fig3-12", "--restart-hold-ms", "300", "--quiet"],
            "needs --on-fault restart",
        ),
        (
            vec![
                "run",
                "fig3-12",
                "--on-fault",
                "restart",
                "--restart-hold-ms",
                "NaN",
            ],
            "not a whole number",
        ),
    ] {
        let o = WorldCmd::new(&args).output();
        assert_ne!(o.status.code(), Some(0), "{args:?}");
        let err = stderr(&o);
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!err.contains("panicked"));
    }
}
