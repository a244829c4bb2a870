//! The shape of `bench --json` on tiny benches: the floors (iceoryx2, Zenoh, Clarabel) and
//! the `floor_ratio` of every row (the solver rows' `p99_floor_ratio` too)
//! (present, finite, positive), the rows of a `--scenario` beside `open-wide`'s, and the
//! Zenoh runs of the sizes of `--zenoh-agents` only, and the rows of `--scaling`. No
//! speed is asserted: the numbers depend on the machine.

use serde_json::Value;
use tether_tests::{stdout, TempRun, WorldCmd};

/// The JSON `bench` printed for `args` (quiet).
fn bench_json(t: &TempRun, args: &[&str]) -> Value {
    let o = WorldCmd::new(["bench", "--json"])
        .args(args)
        .cwd(t.dir())
        .quiet()
        .succeeds();
    serde_json::from_str(&stdout(&o)).expect("bench --json prints JSON")
}

/// `v[key]` as a number, finite and above 0.
fn positive(v: &Value, key: &str) -> f64 {
    let x = v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} is a number in {v}"));
    assert!(x.is_finite() && x > 0.0, "{key} = {x} in {v}");
    x
}

#[test]
fn the_solver_bench_carries_its_floor_and_a_ratio_on_every_row() {
    let t = TempRun::new("bench-solver-json");
    let b = bench_json(&t, &["--solver", "ch2-open"]);
    let floor = &b["floor"];
    let p50 = positive(floor, "p50_us");
    assert!(positive(floor, "p99_us") >= p50, "{floor}");
    assert!(floor["repeats"].as_u64().unwrap() >= 1000, "{floor}");
    assert!(floor["iterations"].as_u64().unwrap() > 0, "{floor}");
    let rows = b["rows"].as_array().expect("rows");
    assert_eq!(rows.len(), 2, "one preset, both update orders: {b}");
    for r in rows {
        let ratio = positive(r, "floor_ratio");
        let want = positive(r, "p50_us") / p50;
        assert!((ratio - want).abs() <= 1e-9 * want, "{r}");
        // the tail in floors beside the median's
        let tail = positive(r, "p99_floor_ratio");
        let want = positive(r, "p99_us") / p50;
        assert!((tail - want).abs() <= 1e-9 * want, "{r}");
    }
}

/// In turns (`--repeat`), the solver bench says how many, and each row's p99 in floors lies
/// within the range of its turns'.
#[test]
fn the_solver_bench_in_turns_gives_the_range_of_its_tail() {
    let t = TempRun::new("bench-solver-turns");
    let b = bench_json(&t, &["--solver", "ch2-open", "--repeat", "3"]);
    assert_eq!(b["turns"], 3, "{b}");
    positive(&b["floor"], "p50_us");
    for r in b["rows"].as_array().expect("rows") {
        let tail = positive(r, "p99_floor_ratio");
        let range = &r["p99_floor_ratio_range"];
        let [low, high] = [0, 1].map(|i| range[i].as_f64().unwrap_or(f64::NAN));
        assert!(0.0 < low && low <= tail && tail <= high, "{r}");
    }
    let one = bench_json(&t, &["--solver", "ch2-open"]);
    assert_eq!(one["turns"], 1, "{one}");
    for r in one["rows"].as_array().expect("rows") {
        let tail = positive(r, "p99_floor_ratio");
        assert_eq!(
            r["p99_floor_ratio_range"],
            serde_json::json!([tail, tail]),
            "{r}"
        );
    }
}

#[test]
fn the_runtime_bench_has_a_scenario_row_beside_open_wide_with_floor_ratios() {
    let t = TempRun::new("bench-runtime-json");
    let b = bench_json(
        &t,
        &[
            "--agents",
            "2",
            "--steps",
            "3",
            "--scenario",
            "fig3-13",
            "--zenoh-agents",
            "2",
            "--repeat",
            "2",
        ],
    );
    assert_eq!(b["steps"], 3);
    assert_eq!(b["repeat"], 2);
    for key in ["floor_rtt_us", "zenoh_floor_rtt_us"] {
        let floor = b[key].as_array().expect("a ping-pong floor");
        let [p50, p99] = [0, 1].map(|i| floor[i].as_f64().unwrap_or(f64::NAN));
        assert!(p50 > 0.0 && p99 >= p50, "{key}: {b}");
    }
    let rows = b["rows"].as_array().expect("rows");
    let seen: Vec<(&str, u64, &str, u64)> = rows
        .iter()
        .map(|r| {
            (
                r["scenario"].as_str().unwrap(),
                r["agents"].as_u64().unwrap(),
                r["update"].as_str().unwrap(),
                r["steps"].as_u64().unwrap(),
            )
        })
        .collect();
    assert_eq!(
        seen,
        [
            ("open-wide", 2, "simultaneous", 3),
            ("open-wide", 2, "sequential", 3),
            ("fig3-13", 5, "simultaneous", 3),
            ("fig3-13", 5, "sequential", 3),
        ],
        "{b}"
    );
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs().max(1.0);
    for r in rows {
        positive(r, "floor_ratio");
        // two turns, each an in-process run and the processes run right after it; the
        // row's ratios are the medians of the turns' (of two: their mean)
        let turns = r["turns"].as_array().expect("turns");
        assert_eq!(turns.len(), 2, "{r}");
        for key in [
            "step_ratio",
            "floor_rtt_p50_us",
            "floor_ratio",
            "inprocess_floor_ratio",
            "extra_floor_ratio",
        ] {
            let of = |t: &Value| t[key].as_f64().expect(key);
            let median = (of(&turns[0]) + of(&turns[1])) / 2.0;
            assert!(close(r[key].as_f64().expect(key), median), "{key}: {r}");
        }
        for t in turns {
            // what the processes add to the in-process step, in floors (either sign)
            let (pr, ins) = (
                positive(t, "processes_step_p50_us"),
                positive(t, "inprocess_step_p50_us"),
            );
            // held against the floor measured in this turn, right before its processes ran
            let floor = positive(t, "floor_rtt_p50_us");
            let extra = t["extra_floor_ratio"].as_f64().expect("extra_floor_ratio");
            assert!(close(extra, (pr - ins) / floor), "{t}");
            assert!(close(positive(t, "step_ratio"), pr / ins), "{t}");
            // the in-process engine taken as the IPC overhead is: a step is at least the
            // agents' own work, so the rest is under the whole step
            let inprocess = positive(t, "inprocess_floor_ratio");
            assert!(inprocess * floor <= ins * (1.0 + 1e-9), "{t}");
        }
        let overhead: Vec<f64> = r["inprocess_overhead_us"]
            .as_array()
            .expect("inprocess_overhead_us")
            .iter()
            .map(|x| x.as_f64().expect("a number"))
            .collect();
        assert!(
            overhead.len() == 2 && 0.0 < overhead[0] && overhead[0] <= overhead[1],
            "p50, p99: {r}"
        );
        positive(r, "inprocess_steps_per_s");
        positive(r, "processes_steps_per_s");
        assert!(r["outcome"].is_string(), "{r}");
        assert!(r.get("overhead_per_floor").is_none(), "renamed: {r}");
        // `--zenoh-agents 2`: the N = 2 rows ran over Zenoh too, fig3-13's (N = 5) did not.
        let zenoh = &r["zenoh"];
        if r["agents"] == 2 {
            for key in [
                "steps_per_s",
                "step_ratio",
                "floor_rtt_p50_us",
                "floor_ratio",
            ] {
                positive(zenoh, key);
            }
            let step = zenoh["step_us"].as_array().expect("step_us");
            assert!(step[0].as_f64().unwrap() > 0.0, "{r}");
        } else {
            assert!(zenoh.is_null(), "{r}");
        }
    }
    // per scenario, the processes flock (simultaneous) against the in-process sequential
    // engine, from the two rows
    let versus = b["versus_sequential"]
        .as_array()
        .expect("versus_sequential");
    assert_eq!(versus.len(), 2, "{b}");
    for v in versus {
        let row = |update: &str| {
            rows.iter()
                .find(|r| r["scenario"] == v["scenario"] && r["update"] == update)
                .expect("its rows")
        };
        let (pr, ins) = (
            positive(row("simultaneous"), "processes_steps_per_s"),
            positive(row("sequential"), "inprocess_steps_per_s"),
        );
        assert!(close(positive(v, "ratio"), pr / ins), "{v}");
    }
}

#[test]
fn a_bench_repeat_out_of_range_is_a_usage_error_naming_it() {
    let t = TempRun::new("bench-bad-repeat");
    for bad in ["0", "101", "two"] {
        let o = WorldCmd::new(["bench", "--repeat", bad])
            .cwd(t.dir())
            .quiet()
            .output();
        // clap's usage error: exit code 2, the flag and the value on its first line
        assert_eq!(o.status.code(), Some(2), "--repeat {bad}");
        let e = tether_tests::stderr(&o);
        tether_tests::assert_no_panic(&e, "bench --repeat");
        let first = e.lines().next().unwrap_or_default();
        assert!(first.contains("--repeat") && first.contains(bad), "{e}");
    }
}

#[test]
fn a_bench_scenario_that_does_not_exist_is_a_one_line_error() {
    let t = TempRun::new("bench-bad-scenario");
    let o = WorldCmd::new(["bench", "--agents", "2", "--steps", "1"])
        .args(["--scenario", "no-such-preset"])
        .cwd(t.dir())
        .quiet()
        .output();
    let e = tether_tests::assert_one_line_failure(&o, "bench --scenario no-such-preset");
    assert!(e.contains("no-such-preset"), "{e}");
}

#[test]
fn the_scaling_bench_gives_each_flock_size_in_process_and_as_processes() {
    let t = TempRun::new("bench-scaling-json");
    let b = bench_json(&t, &["--scaling", "2,3", "--steps", "2"]);
    let rows = b.as_array().expect("rows");
    let seen: Vec<(u64, &str)> = rows
        .iter()
        .map(|r| (r["agents"].as_u64().unwrap(), r["mode"].as_str().unwrap()))
        .collect();
    assert_eq!(
        seen,
        [
            (2, "inprocess"),
            (2, "processes"),
            (3, "inprocess"),
            (3, "processes")
        ],
        "{b}"
    );
    for r in rows {
        assert_eq!(r["steps"], 2, "{r}");
        // t(N)/N is the step p50 over N
        let (step, n) = (positive(r, "step_us"), r["agents"].as_f64().unwrap());
        let per_agent = positive(r, "step_us_per_agent");
        assert!((per_agent - step / n).abs() <= 1e-9 * step, "{r}");
        // the world's own work is a part of the step
        assert!(positive(r, "world_us") <= step, "{r}");
        positive(r, "steps_per_s");
        // the work behind t(N)/N: the leader moves from step 0, every agent decides
        let moving = positive(r, "moving_share");
        assert!(moving <= 1.0, "{r}");
        positive(r, "subproblems");
        positive(r, "solve_us_per_agent");
        positive(r, "step_per_work");
    }
    // the same run either way, so the same motion and the same SCP work
    for pair in rows.chunks(2) {
        for key in ["moving_share", "subproblems"] {
            assert_eq!(pair[0][key], pair[1][key], "{key}: {pair:?}");
        }
    }
}

#[test]
fn the_scaling_bench_takes_overrides_of_its_scenario_but_not_of_its_size() {
    let t = TempRun::new("bench-scaling-set");
    // open-wide's line sets off from its ends; the staggered flock moves as one from step 0
    let share = |sets: &[&str]| -> Vec<f64> {
        let args = [&["--scaling", "10", "--steps", "2"], sets].concat();
        let b = bench_json(&t, &args);
        b.as_array()
            .expect("rows")
            .iter()
            .map(|r| r["moving_share"].as_f64().unwrap())
            .collect()
    };
    assert!(share(&[]).iter().all(|&s| s < 1.0));
    assert_eq!(share(&["--set", "formation.kind=staggered"]), [1.0, 1.0]);
    for (set, says) in [
        ("params.agents=7", "--scaling"),
        ("run.max_steps=9", "--steps"),
    ] {
        let o = WorldCmd::new(["bench", "--scaling", "10", "--set", set])
            .cwd(t.dir())
            .quiet()
            .output();
        assert!(!o.status.success(), "{set}");
        let e = tether_tests::stderr(&o);
        assert!(e.contains(set) && e.contains(says), "{e}");
    }
}

#[test]
fn the_paced_bench_gives_each_run_its_late_ticks_per_agent() {
    let t = TempRun::new("bench-paced-json");
    let b = bench_json(
        &t,
        &[
            "--pace-ms",
            "5,10",
            "--scenario",
            "fig3-12",
            "--repeat",
            "2",
        ],
    );
    let rows = b.as_array().expect("rows");
    assert_eq!(rows.len(), 4, "two paces, two turns: {b}");
    for (r, pace) in rows.iter().zip([5, 5, 10, 10]) {
        assert_eq!(r["scenario"], "fig3-12");
        let p = &r["pacing"];
        assert_eq!(p["pace_ms"], pace, "{r}");
        let agents = p["agents"].as_array().unwrap();
        assert_eq!(agents.len(), 5, "every agent's ticks: {r}");
        for a in agents {
            let share = a["late_share"].as_f64().unwrap();
            assert!((0.0..=1.0).contains(&share), "{a}");
            assert_eq!(a["ticks"], r["steps"], "one tick per step: {r}");
        }
    }
    t.assert_clean();
}
