//! Profiling a run of processes: the latency table, `latency.csv`, whose stages add up to
//! each round trip, and the Chrome trace with one track per process.

use tether_tests::{json, stdout, summary, TempRun};

#[test]
fn the_profile_adds_up_and_the_trace_has_one_track_per_process() {
    let t = TempRun::new("prof");
    let out = t.join("r");
    let trace = t.join("trace.json");
    let o = t
        .world("fig3-12")
        .out(&out)
        .arg("--profile")
        .arg("--trace")
        .arg(&trace)
        .succeeds();
    let table = stdout(&o);
    for stage in [
        "downlink",
        "agent",
        "solve",
        "uplink",
        "round_trip",
        "world",
        "step",
    ] {
        assert!(
            table.lines().any(|l| l.starts_with(stage)),
            "terminal table lacks {stage}:\n{table}"
        );
    }
    let summary = summary(&out);
    let steps = summary["steps"].as_u64().unwrap();
    let n = summary["agents"].as_u64().unwrap();
    let latency = &summary["latency"];
    assert_eq!(
        latency["all"]["round_trip"]["count"].as_u64(),
        Some(steps * n)
    );
    assert_eq!(latency["per_agent"].as_object().unwrap().len() as u64, n);
    assert_eq!(latency["world"]["step"]["count"].as_u64(), Some(steps));

    let csv = std::fs::read_to_string(out.join("latency.csv")).expect("latency.csv");
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some("step,id,downlink_us,agent_us,solve_us,uplink_us,round_trip_us,world_us,step_us")
    );
    let mut rows = 0;
    for line in lines {
        let v: Vec<f64> = line
            .split(',')
            .map(|x| x.parse().expect("latency.csv holds numbers"))
            .collect();
        assert!(v.iter().all(|&x| x >= 0.0), "negative stage time: {line}");
        let (down, agent, solve, up, rtt, _world, step) =
            (v[2], v[3], v[4], v[5], v[6], v[7], v[8]);
        assert!(
            (down + agent + up - rtt).abs() <= 0.003,
            "stages do not add up to the round trip: {line}"
        );
        assert!(
            solve <= agent + 0.001,
            "the solve lies inside the agent's time: {line}"
        );
        assert!(
            rtt <= step + 0.001,
            "a round trip lies inside its step: {line}"
        );
        rows += 1;
    }
    assert_eq!(rows as u64, steps * n, "one row per step and agent");

    let trace = json(&trace);
    let events = trace["traceEvents"].as_array().expect("traceEvents");
    let mut tracks: Vec<u64> = events
        .iter()
        .filter(|e| e["name"] == "process_name")
        .map(|e| e["pid"].as_u64().unwrap())
        .collect();
    tracks.sort_unstable();
    assert_eq!(
        tracks,
        (0..=n).collect::<Vec<_>>(),
        "one track for the world and one per agent"
    );
    let count = |pid: u64, name: &str| {
        events
            .iter()
            .filter(|e| {
                e["ph"] == "X" && e["pid"] == pid && e["name"].as_str().unwrap().starts_with(name)
            })
            .count() as u64
    };
    assert_eq!(count(0, "step "), steps);
    for pid in 1..=n {
        for stage in ["downlink", "agent", "solve", "uplink"] {
            assert_eq!(count(pid, stage), steps, "agent {pid}, {stage}");
        }
    }
    assert!(events
        .iter()
        .filter(|e| e["ph"] == "X")
        .all(|e| e["dur"].as_f64().unwrap() >= 0.0 && e["ts"].as_f64().unwrap() >= 0.0));
}
