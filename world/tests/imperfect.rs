//! The imperfect world (`[sensing]`, `[actuation]`): with noise, misses, late views and
//! noisy motors on, processes and in-process runs write the same trajectory byte for byte,
//! `replay` reproduces it, and `check` agrees with the summary; the noise changes the run;
//! a collision that noisy sensing causes is counted from the true positions; bad values are
//! refused by name.

use tether_tests::{json, stderr, stdout, summary, trajectory_bytes, TempRun, WorldCmd};

/// Every kind of imperfection at once, as `--set` flags.
const NOISY: [&str; 9] = [
    "sensing.offset_sigma=0.005",
    "sensing.circle_sigma=0.003",
    "sensing.radius_sigma=0.002",
    "sensing.odometry_sigma=0.001",
    "sensing.miss_agent=0.02",
    "sensing.miss_circle=0.05",
    "sensing.delay=1",
    "actuation.input_sigma=0.001",
    "actuation.gain_sigma=0.05",
];

fn noisy(cmd: WorldCmd) -> WorldCmd {
    NOISY.iter().fold(cmd, |c, kv| c.set(kv))
}

#[test]
fn a_noisy_run_is_the_same_in_processes_and_in_process_and_replays_exactly() {
    let t = TempRun::new("noisy");
    let (procs, inproc, clean) = (t.join("p"), t.join("i"), t.join("c"));
    noisy(t.world("fig3-13")).out(&procs).quiet().succeeds();
    t.assert_clean();
    noisy(t.world("fig3-13"))
        .inprocess()
        .out(&inproc)
        .quiet()
        .succeeds();
    t.world("fig3-13")
        .inprocess()
        .out(&clean)
        .quiet()
        .succeeds();
    assert!(
        trajectory_bytes(&procs) == trajectory_bytes(&inproc),
        "processes and in-process differ under noise"
    );
    assert!(
        trajectory_bytes(&inproc) != trajectory_bytes(&clean),
        "the noise changed nothing"
    );
    let w = json(&procs.join("world.json"));
    assert_eq!(
        w["imperfection"]["sensing"]["delay"], 1,
        "{}",
        w["imperfection"]
    );
    assert!(json(&clean.join("world.json"))
        .get("imperfection")
        .is_none());
    let replay = WorldCmd::new(["replay"])
        .arg(&procs)
        .cwd(t.dir())
        .succeeds();
    assert!(stdout(&replay).contains("identical"), "{}", stdout(&replay));
    let check = WorldCmd::new(["check"]).arg(&procs).succeeds();
    assert!(stdout(&check).contains("agree"), "{}", stdout(&check));
}

#[test]
fn a_collision_that_noisy_sensing_causes_is_counted_from_the_true_positions() {
    let t = TempRun::new("noisy-crash");
    let out = t.join("r");
    // offsets off by 0.15 m on each axis (half of D_c), and a D_n wide enough that the
    // network holds: the followers misjudge each other and two collide (seed 1); without
    // the noise the same run reaches with none
    let run = |noise: bool, out: &std::path::Path| {
        let mut w = t
            .world("ch2-open")
            .inprocess()
            .set("params.d_n=1.5")
            .set("seed=1")
            .out(out)
            .quiet();
        if noise {
            w = w.set("sensing.offset_sigma=0.15");
        }
        w.output();
        summary(out)
    };
    let clean = run(false, &t.join("c"));
    assert_eq!(
        (&clean["outcome"], &clean["collisions"]),
        (&"reached".into(), &0.into())
    );
    let s = run(true, &out);
    assert_eq!(s["outcome"], "collision", "{s}");
    assert!(s["collisions"].as_u64() > Some(0), "{s}");
    // the true distance, not the sensed one, went below D_c = 0.3
    assert!(s["min_agent_distance"].as_f64() < Some(0.3), "{s}");
    let check = WorldCmd::new(["check"]).arg(&out).succeeds();
    assert!(stdout(&check).contains("agree"), "{}", stdout(&check));
}

#[test]
fn out_of_range_imperfections_are_refused_by_name() {
    for (kv, named) in [
        (
            "sensing.miss_agent=1.5",
            "sensing.miss_agent = 1.5: a probability",
        ),
        (
            "sensing.offset_sigma=-0.1",
            "sensing.offset_sigma = -0.1: a standard deviation",
        ),
        (
            "sensing.delay=1000",
            "sensing.delay = 1000: at most 100 steps",
        ),
        ("actuation.gain_sigma=nan", "actuation.gain_sigma = NaN"),
    ] {
        let o = WorldCmd::run("fig3-13").set(kv).output();
        assert_eq!(o.status.code(), Some(2), "{kv}");
        assert!(stderr(&o).contains(named), "{kv}: {}", stderr(&o));
    }
    let o = WorldCmd::run("fig3-13").set("sensing.noise=1").output();
    assert!(stderr(&o).contains("noise"), "{}", stderr(&o));
}
