//! Full in-process runs of the shipped presets through the binary (issue 3's acceptance):
//! fig3-12, fig3-13, fig3-14 and ch2-open reach under both update orders (the chapter-3
//! figures also under the balanced set `preset = "chapter3-balanced"`); every preset is
//! collision-free under both update orders and the literal readings `los_margin = min` and
//! `cohesion_scale = thesis`, whatever the outcome. Every run folder is checked for its
//! format and for its consistency with itself (trajectory, summary, events), and runs are
//! deterministic.
//!
//! One test per preset, so that the test harness runs them in parallel.

use serde_json::Value;
use std::path::Path;
use tether_tests::{
    assert_no_panic, describe, stderr, summary, trajectory, RowStatus, TempRun, TrajectoryRow,
    WorldCmd, OUTCOMES,
};

/// Chapter 3's (and chapter 2's) D_c and D_o.
const D_C: f64 = 0.3;
const D_O: f64 = 0.1;

/// The statuses of `trajectory.csv`: the followers', the leader's, and `end` on the final
/// state.
const FOLLOWER_STATUSES: [&str; 5] = ["solved", "iteration_limit", "fallback", "frozen", "end"];
const LEADER_STATUSES: [&str; 4] = ["path", "arrived", "frozen", "end"];

/// The balanced parameter set (issue 18): `D_r = 0.5`, `c1 = "rule"`.
const BALANCED: &str = "preset=\"chapter3-balanced\"";

/// The options of a run besides the preset.
const UPDATES: [&str; 2] = ["simultaneous", "sequential"];
const LITERAL: [&str; 2] = [
    "params.los_margin=\"min\"",
    "params.cohesion_scale=\"thesis\"",
];

/// A finished run: its folder (removed on drop), summary and trajectory rows.
struct Run {
    dir: TempRun,
    summary: Value,
    rows: Vec<TrajectoryRow>,
}

fn f(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("summary.{key} is not a number: {v}"))
}

fn u(v: &Value, key: &str) -> u64 {
    v[key]
        .as_u64()
        .unwrap_or_else(|| panic!("summary.{key} is not an integer: {v}"))
}

/// `tether-world run PRESET --update UPDATE [--set SET] --quiet` into a fresh folder, then
/// every check that holds for any run.
fn run(preset: &str, update: &str, sets: &[&str]) -> Run {
    let dir = TempRun::new(&format!("{preset}-{update}"));
    let out = dir.join("run");
    let cmd = WorldCmd::run(preset)
        .inprocess()
        .update(update)
        .out(&out)
        .quiet()
        .cwd(dir.dir());
    let cmd = sets.iter().fold(cmd, |cmd, set| cmd.set(set));
    let context = cmd.line();
    let o = cmd.output();
    assert_eq!(o.status.code(), Some(0), "{context}\n{}", describe(&o));
    assert_no_panic(&stderr(&o), &context);
    let summary = summary(&out);
    let rows = trajectory(&out);
    let r = Run { dir, summary, rows };
    check(&r, &out, update, &context);
    r
}

/// What holds for every run: the summary's fields, the trajectory's shape and dynamics, and
/// their agreement with each other and with the events.
fn check(r: &Run, dir: &Path, update: &str, context: &str) {
    let s = &r.summary;
    let outcome = s["outcome"].as_str().expect("outcome");
    assert!(OUTCOMES.contains(&outcome), "{context}: outcome {outcome}");
    assert_ne!(outcome, "interrupted", "{context}");
    let steps = u(s, "steps");
    let n = u(s, "agents") as usize;
    assert!(steps > 0, "{context}");
    assert_eq!(n, 5, "{context}: the presets have 5 agents");
    assert_eq!(
        u(s, "leader") as usize,
        n,
        "{context}: the leader is agent N"
    );
    assert_eq!(s["update"], update, "{context}");
    assert_eq!(s["mode"], "inprocess", "{context}");

    // the hard limits hold whatever the outcome
    assert_eq!(u(s, "collisions"), 0, "{context}: {s}");
    assert_ne!(outcome, "collision", "{context}");
    let min_pair = f(s, "min_agent_distance");
    assert!(
        min_pair >= D_C - 1e-9,
        "{context}: min_agent_distance {min_pair}"
    );
    match &s["min_obstacle_distance"] {
        Value::Null => {}
        v => {
            let d = v.as_f64().expect("min_obstacle_distance");
            assert!(d >= D_O - 1e-9, "{context}: min_obstacle_distance {d}");
        }
    }
    let fiedler = f(s, "min_fiedler");
    match outcome {
        "reached" => assert!(fiedler > 1e-6, "{context}: min_fiedler {fiedler}"),
        "disconnected" => assert!(fiedler < 1e-6, "{context}: min_fiedler {fiedler}"),
        _ => {}
    }
    let mean = s["mean_input"].as_object().expect("mean_input");
    assert_eq!(mean.len(), n, "{context}: mean_input per agent");
    for id in 1..=n {
        let m = mean[&id.to_string()].as_f64().expect("mean input");
        assert!(
            m.is_finite() && m >= 0.0,
            "{context}: mean_input {id} = {m}"
        );
    }
    let solve = &s["solve_us"];
    assert!(
        f(solve, "p50") > 0.0 && f(solve, "p50") <= f(solve, "p99"),
        "{context}: {solve}"
    );
    assert!(f(solve, "max") > 0.0, "{context}: {solve}");
    assert_eq!(
        u(solve, "count"),
        (n as u64 - 1) * steps,
        "{context}: one solve per follower and step"
    );
    assert_eq!(u(s, "fault_count"), 0, "{context}");

    // trajectory.csv: steps 0..=steps, agents 1..=N in order at each
    let rows = &r.rows;
    assert_eq!(rows.len(), (steps as usize + 1) * n, "{context}: rows");
    for (k, row) in rows.iter().enumerate() {
        assert_eq!(row.step, (k / n) as u64, "{context}: row {k}");
        assert_eq!(row.id as usize, k % n + 1, "{context}: row {k}");
        let last = row.step == steps;
        let allowed: &[&str] = if row.id as usize == n {
            &LEADER_STATUSES
        } else {
            &FOLLOWER_STATUSES
        };
        assert!(allowed.contains(&row.status.as_str()), "{context}: {row:?}");
        assert_eq!(row.status == RowStatus::End, last, "{context}: {row:?}");
        if last {
            assert_eq!((row.ux, row.uy), (0.0, 0.0), "{context}: {row:?}");
        }
        assert!(
            [row.x, row.y, row.ux, row.uy].iter().all(|v| v.is_finite()),
            "{context}: {row:?}"
        );
    }
    // x(k+1) = x(k) + u(k) (3.1), exactly: the CSV holds round-trip decimal floats
    for k in 0..rows.len() - n {
        let (a, b) = (&rows[k], &rows[k + n]);
        assert_eq!(
            (a.x + a.ux, a.y + a.uy),
            (b.x, b.y),
            "{context}: agent {} from step {} to {}",
            a.id,
            a.step,
            b.step
        );
    }
    // the leader moves at most u_N per step; nobody jumps
    let leader_max = rows
        .iter()
        .filter(|r| r.id as usize == n)
        .map(|r| r.ux.hypot(r.uy))
        .fold(0.0, f64::max);
    assert!(
        leader_max > 0.0 && leader_max <= 0.1 + 1e-12,
        "{context}: {leader_max}"
    );
    // the summary's closest pair is the trajectory's
    let mut closest = f64::INFINITY;
    for state in rows.chunks(n) {
        for i in 0..n {
            for j in i + 1..n {
                let d = (state[i].x - state[j].x).hypot(state[i].y - state[j].y);
                closest = closest.min(d);
            }
        }
    }
    assert!(
        (closest - min_pair).abs() <= 1e-9,
        "{context}: trajectory closest pair {closest}, summary {min_pair}"
    );

    // events.jsonl: JSON lines, counted in the summary, closed by the end
    let events = std::fs::read_to_string(dir.join("events.jsonl")).unwrap();
    let events: Vec<Value> = events
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{context}: {l:?}: {e}")))
        .collect();
    let count = |kind: &str| events.iter().filter(|e| e["kind"] == kind).count() as u64;
    assert_eq!(count("fallback"), u(s, "fallback_steps"), "{context}");
    assert_eq!(
        count("link_deactivated"),
        u(s, "link_deactivations"),
        "{context}"
    );
    assert_eq!(count("end"), 1, "{context}");
    let end = events.last().expect("events");
    assert_eq!(end["kind"], "end", "{context}");
    assert_eq!(end["outcome"], outcome, "{context}");
    assert_eq!(end["step"], steps, "{context}");

    // timing.csv: one row per decision
    let timing = std::fs::read_to_string(dir.join("timing.csv")).unwrap();
    let mut t = timing.lines();
    assert_eq!(
        t.next(),
        Some("step,id,solve_us,scp_iterations,solver_iterations"),
        "{context}"
    );
    let decisions = t.count() as u64;
    assert!(
        decisions >= (n as u64 - 1) * steps && decisions <= n as u64 * steps,
        "{context}: {decisions} timing rows for {steps} steps"
    );

    for plot in ["snapshots.svg", "fiedler.svg", "inputs.svg"] {
        let svg = std::fs::read_to_string(dir.join(plot)).unwrap();
        assert!(
            svg.contains("<svg") && svg.trim_end().ends_with("</svg>"),
            "{context}: {plot}"
        );
    }
}

/// The option sets a chapter-3 preset runs under: the thesis's values and the balanced set.
const CHAPTER3_SETS: &[&[&str]] = &[&[], &[BALANCED]];

/// The thesis's values alone.
const THESIS_SET: &[&[&str]] = &[&[]];

/// Every run of a preset: both update orders under each of `sets` (which must reach when
/// `must_reach`), then the literal readings under both (collision-free, checked in `run`).
fn preset(name: &str, sets: &[&[&str]], must_reach: bool) {
    for set in sets {
        for update in UPDATES {
            let r = run(name, update, set);
            if must_reach {
                assert_eq!(
                    r.summary["outcome"], "reached",
                    "{name} --update {update} --set {set:?}: {}",
                    r.summary
                );
            }
            drop(r.dir);
        }
    }
    for set in LITERAL {
        for update in UPDATES {
            let r = run(name, update, &[set]);
            eprintln!(
                "{name} --update {update} --set {set}: {} at step {}",
                r.summary["outcome"], r.summary["steps"]
            );
        }
    }
}

#[test]
fn fig3_12_reaches() {
    preset("fig3-12", CHAPTER3_SETS, true);
}

#[test]
fn fig3_13_reaches() {
    preset("fig3-13", CHAPTER3_SETS, true);
}

#[test]
fn fig3_14_reaches() {
    preset("fig3-14", CHAPTER3_SETS, true);
}

/// The fast leader round 90° turns (issue 18): fig3-14 at u_N = 0.1 disconnects under the
/// thesis's values (the line of sight to the leader is cut round the second corner) and
/// reaches under the balanced set, in both update orders.
#[test]
fn fig3_14_with_the_fast_leader_reaches_under_the_balanced_set() {
    let fast = "params.leader_speed=0.1";
    for update in UPDATES {
        let r = run("fig3-14", update, &[fast]);
        assert_eq!(r.summary["outcome"], "disconnected", "{}", r.summary);
        drop(r.dir);
        let r = run("fig3-14", update, &[BALANCED, fast]);
        assert_eq!(r.summary["outcome"], "reached", "{}", r.summary);
    }
}

#[test]
fn ch2_open_reaches() {
    preset("ch2-open", THESIS_SET, true);
}

#[test]
fn default_and_open_wide_are_collision_free() {
    preset("default", THESIS_SET, false);
    preset("open-wide", THESIS_SET, false);
}

#[test]
fn fig3_12_ends_with_everyone_past_the_exit_and_the_leader_on_its_target() {
    let r = run("fig3-12", "simultaneous", &[]);
    assert_eq!(r.summary["outcome"], "reached");
    let n = 5;
    let last = &r.rows[r.rows.len() - n..];
    // straight corridor: centre line (0,0)-(5,0), target 3 m past the exit
    for row in last {
        assert!(row.x > 5.0, "agent {} at the end: {row:?}", row.id);
    }
    let leader = &last[n - 1];
    assert!(
        (leader.x - 8.0).abs() < 1e-9 && leader.y.abs() < 1e-9,
        "leader at {leader:?}"
    );
    // the step before, the flock had not yet arrived (steps = the first step it holds)
    let before = &r.rows[r.rows.len() - 2 * n..r.rows.len() - n];
    assert!(
        before.iter().any(|row| row.x <= 5.0) || (before[n - 1].x - 8.0).abs() > 1e-9,
        "reached earlier than reported"
    );
}

#[test]
fn runs_are_deterministic_and_default_is_fig3_13() {
    let read = |r: &Run, file: &str| std::fs::read(r.dir.join("run").join(file)).unwrap();
    let a = run("fig3-13", "simultaneous", &[]);
    let b = run("fig3-13", "simultaneous", &[]);
    assert!(
        read(&a, "trajectory.csv") == read(&b, "trajectory.csv"),
        "two runs of fig3-13 differ"
    );
    assert!(read(&a, "events.jsonl") == read(&b, "events.jsonl"));
    let d = run("default", "simultaneous", &[]);
    assert!(
        read(&a, "trajectory.csv") == read(&d, "trajectory.csv"),
        "default.toml is not fig3-13"
    );
    // the update order is not ignored
    let s = run("fig3-13", "sequential", &[]);
    assert!(read(&a, "trajectory.csv") != read(&s, "trajectory.csv"));
    // nor are the literal readings
    for set in LITERAL {
        let l = run("fig3-13", "simultaneous", &[set]);
        assert!(
            read(&a, "trajectory.csv") != read(&l, "trajectory.csv"),
            "--set {set} changes nothing"
        );
    }
    // and sequential runs are deterministic too
    let s2 = run("fig3-13", "sequential", &[]);
    assert!(read(&s, "trajectory.csv") == read(&s2, "trajectory.csv"));
}
