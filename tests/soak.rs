//! The soak test (ignored by default: `cargo test --release -p tether-tests --test soak --
//! --ignored --nocapture`): 200 runs back to back, each with a seeded `--chaos` storm of kills
//! and stalls under `--on-fault restart` (every other run with `--restart-hold-ms`), most of
//! them stopped by a SIGINT at a random
//! moment. Afterwards no process and no iceoryx2 file of any of them is left (in /dev/shm
//! or under the user's root path), every run folder passes `tether-world check`, and no
//! interrupted run recorded a fault the interrupt caused. It prints its figures.

use std::collections::BTreeMap;
use std::process::Stdio;
use std::time::{Duration, Instant};
use tether_tests::{json, wait_for_exit, wait_for_lines, Rng, TempRun, WorldCmd};

/// How many runs (`TETHER_SOAK_RUNS`, default 200).
fn runs() -> u64 {
    std::env::var("TETHER_SOAK_RUNS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(200)
}

#[test]
#[ignore = "a soak of 200 runs: minutes; run it with --ignored"]
fn two_hundred_chaotic_interrupted_runs_leave_nothing_behind_and_all_check() {
    let started = Instant::now();
    let nodes = std::path::PathBuf::from(format!("/tmp/tether-{}/nodes", tether_tests::uid()));
    let folders = || std::fs::read_dir(&nodes).map_or(0, |d| d.count());
    let folders_before = folders();
    let mut rng = Rng::seeded(200);
    let mut outcomes: BTreeMap<String, u64> = BTreeMap::new();
    let (mut faults, mut injected, mut interrupts) = (0, 0, 0);
    let mut names = Vec::new();
    for k in 0..runs() {
        let t = TempRun::new(&format!("soak{k}"));
        names.push(t.name().to_string());
        let out = t.join("run");
        let mut world = t
            .world("ch2-open")
            .out(&out)
            .quiet()
            .deadline_ms(300)
            .args(["--chaos", &format!("{k}:0.01"), "--on-fault", "restart"]);
        if k % 2 == 1 {
            world = world.args(["--restart-hold-ms", "5000"]);
        }
        let mut w = world.stderr(Stdio::null()).spawn();
        // 3 runs in 4 get a SIGINT at a random moment of their first 1.5 s
        if rng.chance(0.75) {
            wait_for_lines(&out, 2);
            std::thread::sleep(Duration::from_micros(rng.below(1_500_000) as u64));
            // SAFETY: sending SIGINT to our own child.
            unsafe { libc::kill(w.id() as libc::pid_t, libc::SIGINT) };
            interrupts += 1;
        }
        let status = wait_for_exit(&mut w, Duration::from_secs(120)).expect("the world stops");
        WorldCmd::new(["check"]).arg(&out).succeeds();
        let summary = json(&out.join("summary.json"));
        let outcome = summary["outcome"].as_str().unwrap().to_string();
        // an interrupted run exits 128 + SIGINT, any other as it ended
        let code = if outcome == "interrupted" { 130 } else { 0 };
        assert_eq!(status.code(), Some(code), "run {k} ({outcome}): {status:?}");
        let events = std::fs::read_to_string(out.join("events.jsonl")).unwrap();
        assert!(!events.contains("Interrupt"), "run {k}: {events}");
        faults += summary["faults"].as_array().map_or(0, Vec::len);
        injected += events.matches("\"injected\"").count();
        *outcomes.entry(outcome).or_default() += 1;
        drop(t); // asserts that the run left no process and no iceoryx2 file
    }
    let left: Vec<String> = names
        .iter()
        .flat_map(|n| tether_tests::iceoryx_files(n))
        .map(|p| p.display().to_string())
        .collect();
    assert!(left.is_empty(), "files left: {left:?}");
    assert!(
        folders() <= folders_before,
        "node folders left in {}: {} before, {} after",
        nodes.display(),
        folders_before,
        folders()
    );
    eprintln!(
        "soak: {} runs in {:.0} s, {interrupts} SIGINTs, {injected} injections, {faults} faults, outcomes {outcomes:?}",
        runs(),
        started.elapsed().as_secs_f64()
    );
}
