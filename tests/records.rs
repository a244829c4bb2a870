//! Reproducible runs: `world.json`, `replay`, `check` and `--dump-problems`.

use serde_json::Value;
use tether_tests::{json, stdout, summary, trajectory, write_trajectory, TempRun, WorldCmd};

#[test]
fn every_preset_replays_byte_identically_and_checks_out_in_both_modes() {
    for preset in ["fig3-12", "fig3-13", "fig3-14", "ch2-open"] {
        for mode in ["processes", "inprocess"] {
            let t = TempRun::new("rp");
            let dir = t.join(format!("{preset}-{mode}"));
            t.world(preset).mode(mode).out(&dir).quiet().succeeds();
            let w = json(&dir.join("world.json"));
            for key in [
                "params",
                "obstacles",
                "path",
                "target",
                "goal_radius",
                "agents",
                "leader",
                "initial",
                "seed",
                "tether",
            ] {
                assert!(!w[key].is_null(), "{preset}: world.json lacks {key}");
            }
            assert_eq!(w["run"]["mode"], mode);
            assert_eq!(w["initial"][0]["id"], 1);
            assert!(w["tether"]["command"].as_array().unwrap().len() > 1);
            let again = t.join(format!("{preset}-{mode}-again"));
            let o = WorldCmd::new(["replay"]).arg(&dir).out(&again).succeeds();
            assert!(stdout(&o).starts_with("identical"));
            assert_eq!(
                json(&again.join("world.json"))["run"]["mode"],
                mode,
                "same mode unless told"
            );
            WorldCmd::new(["check"]).arg(&dir).succeeds();
            t.assert_clean();
        }
    }
}

#[test]
fn check_catches_a_tampered_trajectory_and_replay_a_changed_one() {
    let t = TempRun::new("tamper");
    let dir = t.join("r");
    WorldCmd::run("fig3-12")
        .inprocess()
        .out(&dir)
        .quiet()
        .succeeds();
    // Move agent 2 at step 40 onto agent 3: a collision the summary does not have.
    let mut rows = trajectory(&dir);
    let at = |rows: &[tether_tests::TrajectoryRow], id: u32| {
        rows.iter()
            .position(|r| (r.step, r.id) == (40, id))
            .expect("a row of step 40")
    };
    let (two, three) = (at(&rows, 2), at(&rows, 3));
    (rows[two].x, rows[two].y) = (rows[three].x, rows[three].y);
    write_trajectory(&dir, &rows);
    let o = WorldCmd::new(["check"]).arg(&dir).output();
    assert_eq!(o.status.code(), Some(1));
    let out = stdout(&o);
    assert!(
        out.contains("DISAGREES collisions") && out.contains("DISAGREES min_agent_distance"),
        "{out}"
    );
    assert!(
        out.contains("DISAGREES outcome"),
        "a collision ends the run at step 40: {out}"
    );
    // The replay of the tampered run differs from it, and says where.
    let o = WorldCmd::new(["replay"])
        .arg(&dir)
        .out(t.join("again"))
        .output();
    assert_eq!(o.status.code(), Some(1));
    let out = stdout(&o);
    assert!(
        out.contains("DIFFERENT") && out.contains(&format!("line {}", 1 + 40 * 5 + 2)),
        "{out}"
    );
    // Bad input to check and replay: a clear error, exit 2.
    let o = WorldCmd::new(["check"])
        .arg(t.join("nothing-here"))
        .output();
    assert_eq!(o.status.code(), Some(2));
    assert!(tether_tests::stderr(&o).contains("world.json"));
}

#[test]
fn problems_jsonl_has_one_line_per_follower_step_with_what_the_format_names() {
    let t = TempRun::new("dump");
    for mode in ["processes", "inprocess"] {
        let dir = t.join(mode);
        t.world("fig3-13")
            .mode(mode)
            .out(&dir)
            .arg("--dump-problems")
            .quiet()
            .succeeds();
        let summary = summary(&dir);
        let steps = summary["steps"].as_u64().unwrap();
        let text = std::fs::read_to_string(dir.join("problems.jsonl")).unwrap();
        let lines: Vec<Value> = text
            .lines()
            .map(|l| serde_json::from_str(l).expect("each line is JSON"))
            .collect();
        assert_eq!(
            lines.len() as u64,
            steps * 4,
            "{mode}: one line per follower and step"
        );
        let mut last = (0, 0);
        for l in &lines {
            for key in [
                "step",
                "agent",
                "frame",
                "position",
                "sensed",
                "obstacles",
                "params",
                "update",
                "input",
                "cost",
                "status",
                "scp_iterations",
                "solver_iterations",
                "solve_us",
            ] {
                assert!(!l[key].is_null(), "{mode}: a line lacks {key}");
            }
            for key in ["total", "f1", "f2", "f3", "f4", "input_cost"] {
                assert!(l["cost"][key].is_f64(), "cost.{key}");
            }
            let p = &l["params"];
            let c = &l["cost"];
            let total = p["c1"].as_f64().unwrap() * c["f1"].as_f64().unwrap()
                + p["c2"].as_f64().unwrap() * c["f2"].as_f64().unwrap()
                + p["c3"].as_f64().unwrap() * c["f3"].as_f64().unwrap()
                + p["c4"].as_f64().unwrap() * c["f4"].as_f64().unwrap()
                + c["input_cost"].as_f64().unwrap();
            assert!(
                (total - c["total"].as_f64().unwrap()).abs() < 1e-12,
                "J is the sum of its terms"
            );
            let key = (l["step"].as_u64().unwrap(), l["agent"].as_u64().unwrap());
            assert!(key > last || key == (0, 1), "ordered by step, then agent");
            last = key;
        }
        let parts = std::fs::read_dir(&dir)
            .unwrap()
            .flatten()
            .filter(|e| e.file_name().to_string_lossy().starts_with("problems-"))
            .count();
        assert_eq!(parts, 0, "the agents' own files are merged away");
        t.assert_clean();
    }
    // The dump is the same whichever mode made it, timings aside.
    let strip = |mode: &str| -> Vec<Value> {
        std::fs::read_to_string(t.join(mode).join("problems.jsonl"))
            .unwrap()
            .lines()
            .map(|l| {
                let mut v: Value = serde_json::from_str(l).unwrap();
                v.as_object_mut().unwrap().remove("solve_us");
                v
            })
            .collect()
    };
    assert!(strip("processes") == strip("inprocess"));
}
