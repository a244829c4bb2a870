//! The disconnection diagnosis and the failure class of a real run (issues 14 and 18):
//! fig3-14 with `params.los_margin = "min"` splits at step 91, the leader walking away from
//! agent 4 past `D_n`.

use serde_json::Value;
use tether_tests::{summary, TempRun, WorldCmd};

/// Runs `preset` in-process into `t`'s `run` folder, with `--set set` when given; returns
/// its summary.
fn run(t: &TempRun, preset: &str, set: Option<&str>) -> Value {
    let out = t.join("run");
    let cmd = WorldCmd::run(preset).inprocess();
    let cmd = match set {
        Some(kv) => cmd.set(kv),
        None => cmd,
    };
    cmd.out(&out).quiet().succeeds();
    summary(&out)
}

#[test]
fn fig3_14_with_the_min_margin_names_the_link_4_5_at_step_91_past_d_n() {
    let t = TempRun::new("diagnosis");
    let s = run(&t, "fig3-14", Some(r#"params.los_margin="min""#));
    let out = t.join("run");
    assert_eq!(s["outcome"], "disconnected");
    let d = &s["disconnection"];
    assert_eq!(d["step"], 91, "{d}");
    assert_eq!(d["components"], serde_json::json!([[1, 2, 3, 4], [5]]));
    assert_eq!(d["link"]["agents"], serde_json::json!([4, 5]));
    assert_eq!(d["link"]["crossed"], "d_n");
    let distance = d["link"]["distance"].as_f64().unwrap();
    assert!(distance > 1.0 && distance < 1.02, "{distance}");
    assert!(d["link"]["los_clearance"].as_f64().unwrap() > 0.05);
    assert_eq!(d["agents"][0]["id"], 4);
    assert_eq!(d["agents"][0]["status"], "solved");
    assert_eq!(d["agents"][1]["id"], 5);
    assert_eq!(d["agents"][1]["status"], "path");
    // the event: the same object with its kind first, before the run's end
    let events = std::fs::read_to_string(out.join("events.jsonl")).unwrap();
    let lines: Vec<&str> = events.lines().collect();
    let n = lines.len();
    assert!(
        lines[n - 2].starts_with(r#"{"kind":"disconnection","step":91,"#),
        "{}",
        lines[n - 2]
    );
    let mut event: Value = serde_json::from_str(lines[n - 2]).unwrap();
    event.as_object_mut().unwrap().remove("kind");
    assert_eq!(&event, d);
    // the failure class: the leader's link, at the first corner, agent 4 held by soft terms
    assert_eq!(
        s["failure"],
        serde_json::json!({"agent": 4, "where": "corner", "link": "leader", "limit": "d_n", "held": "soft"})
    );
}

#[test]
fn a_run_that_reaches_has_no_disconnection_and_no_failure() {
    let t = TempRun::new("diagnosis-reached");
    let s = run(&t, "fig3-12", None);
    let out = t.join("run");
    assert_eq!(s["outcome"], "reached");
    assert_eq!(s["disconnection"], Value::Null);
    assert_eq!(s["failure"], Value::Null);
    let events = std::fs::read_to_string(out.join("events.jsonl")).unwrap();
    assert!(!events.contains("disconnection"));
}
