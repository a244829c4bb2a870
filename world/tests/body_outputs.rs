//! A body's heading and velocity in what a run writes besides its records (issue 32): under
//! `double` and `unicycle` the map `snapshots.svg` draws each snapshot's heading ticks and
//! velocity lines, the MCAP export carries each agent's velocity, speed and heading and the
//! scene's `headings` and `velocities` line lists, `viewer.html` embeds the bodies, and
//! `draw` ticks the initial heading; all of it checked against `body.csv`. A point mass's
//! outputs have none of it.

use serde_json::Value;
use std::collections::BTreeMap;
use std::path::Path;
use tether_common::body_record::{self, BodyRow};
use tether_tests::{describe, s, trajectory, TempRun, WorldCmd};

/// The stroke colours of the map's heading ticks and velocity lines (world/src/plot/bodies.rs).
const HEADING: &str = "stroke=\"#143C3C\"";
const VELOCITY: &str = "stroke=\"#9A1AB3\"";
/// Snapshots on a map of a run that reached, and the velocity's drawn steps.
const SNAPSHOTS: usize = 5;
const VELOCITY_STEPS: f64 = 10.0;
/// D_c of the presets (m): the length of a heading in the MCAP scene.
const D_C: f64 = 0.3;
const N: usize = 5;

/// Runs fig3-12 in-process under `model` into `dir`, with its MCAP export beside it.
fn run(dir: &Path, model: &str) -> std::path::PathBuf {
    let mcap = dir.join("run.mcap");
    let o = WorldCmd::run("fig3-12")
        .inprocess()
        .set(&format!("dynamics={model}"))
        .out(dir.join("run"))
        .arg("--mcap")
        .arg(&mcap)
        .quiet()
        .output();
    assert!(o.status.success(), "{model}: {}", describe(&o));
    mcap
}

/// `body.csv` by step, then agent.
fn bodies(dir: &Path) -> BTreeMap<u64, BTreeMap<u32, BodyRow>> {
    let mut out: BTreeMap<u64, BTreeMap<u32, BodyRow>> = BTreeMap::new();
    for r in body_record::read(&dir.join(body_record::FILE)).unwrap() {
        out.entry(r.step).or_default().insert(r.id, r);
    }
    out
}

/// The snapshots' frame indices, as the map picks them: first, last and evenly between.
fn picks(n: usize) -> Vec<usize> {
    (0..SNAPSHOTS)
        .map(|i| ((i * (n - 1)) as f64 / (SNAPSHOTS - 1) as f64).round() as usize)
        .collect()
}

fn check_map(dir: &Path, model: &str) {
    let svg = std::fs::read_to_string(dir.join("snapshots.svg")).unwrap();
    let by_step = bodies(dir);
    let steps: Vec<&BTreeMap<u32, BodyRow>> = by_step.values().collect();
    let moving: usize = picks(steps.len())
        .iter()
        .map(|&i| {
            steps[i]
                .values()
                .filter(|r| r.vx != 0.0 || r.vy != 0.0)
                .count()
        })
        .sum();
    // one tick per agent and snapshot, one line per moving body, one of each in the legend
    assert_eq!(svg.matches(HEADING).count(), SNAPSHOTS * N + 1, "{model}");
    assert_eq!(svg.matches(VELOCITY).count(), moving + 1, "{model}");
    assert!(moving >= N, "{model}: the middle snapshots move ({moving})");
    assert!(
        svg.contains("\nheading\n") && svg.contains("\nvelocity x 10 steps\n"),
        "{model}"
    );
}

/// Every message of an MCAP file as (topic, JSON).
fn messages(file: &Path) -> Vec<(String, Value)> {
    let bytes = std::fs::read(file).unwrap();
    mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| {
            let m = m.unwrap();
            let v = serde_json::from_slice(&m.data).unwrap();
            (m.channel.topic.clone(), v)
        })
        .collect()
}

fn close(a: &Value, b: f64, what: &str) {
    let a = a
        .as_f64()
        .unwrap_or_else(|| panic!("{what}: {a} is no number"));
    assert!((a - b).abs() < 1e-12, "{what}: {a} against {b}");
}

/// The `lines` points of the scene entity `id`, as (x, y) pairs.
fn entity_points(scene: &Value, id: &str) -> Vec<(f64, f64)> {
    let e = scene["entities"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["id"] == id);
    let points = e.unwrap_or_else(|| panic!("no entity {id}"))["lines"][0]["points"]
        .as_array()
        .unwrap();
    points
        .iter()
        .map(|p| (p["x"].as_f64().unwrap(), p["y"].as_f64().unwrap()))
        .collect()
}

fn check_scene(scene: &Value, rows: &BTreeMap<u32, BodyRow>, what: &str) {
    let (heads, vels) = (
        entity_points(scene, "headings"),
        entity_points(scene, "velocities"),
    );
    assert_eq!((heads.len(), vels.len()), (2 * N, 2 * N), "{what}");
    for (k, r) in rows.values().enumerate() {
        let (p, h, v) = (heads[2 * k], heads[2 * k + 1], vels[2 * k + 1]);
        assert_eq!(p, vels[2 * k], "{what}: both from the agent");
        let near = |a: f64, b: f64| (a - b).abs() < 1e-9;
        assert!(near(h.0 - p.0, D_C * r.heading.cos()), "{what}: heading x");
        assert!(near(h.1 - p.1, D_C * r.heading.sin()), "{what}: heading y");
        assert!(near(v.0 - p.0, VELOCITY_STEPS * r.vx), "{what}: velocity x");
        assert!(near(v.1 - p.1, VELOCITY_STEPS * r.vy), "{what}: velocity y");
    }
}

fn check_mcap(dir: &Path, file: &Path, model: &str) {
    let by_step = bodies(dir);
    let mut states = 0;
    let mut scenes = by_step.values();
    for (topic, m) in messages(file) {
        if topic == "/scene" {
            let rows = scenes.next().expect("a scene per step");
            check_scene(&m, rows, &format!("{model} scene"));
            continue;
        }
        if !topic.starts_with("/agents/") {
            continue;
        }
        let (k, id) = (
            m["step"].as_u64().unwrap(),
            m["id"].as_u64().unwrap() as u32,
        );
        let r = &by_step[&k][&id];
        let what = format!("{model} step {k} agent {id}");
        close(&m["heading"], r.heading, &what);
        close(&m["velocity"]["x"], r.vx, &what);
        close(&m["velocity"]["y"], r.vy, &what);
        close(&m["speed"], r.vx.hypot(r.vy), &what);
        states += 1;
    }
    assert_eq!(
        states,
        by_step.len() * N,
        "{model}: a state per agent and step"
    );
    assert!(scenes.next().is_none(), "{model}: a scene per step");
}

fn check_viewer(dir: &Path, model: &str) {
    let html = std::fs::read_to_string(dir.join("viewer.html")).unwrap();
    let start = html.find("id=\"data\">").unwrap() + "id=\"data\">".len();
    let end = start + html[start..].find("</script>").unwrap();
    let data: Value = serde_json::from_str(&html[start..end]).unwrap();
    let body = &data["body"];
    assert_eq!(body["model"], model);
    let scale = body["heading_scale"].as_f64().unwrap();
    for (t, rows) in bodies(dir).values().enumerate() {
        for r in rows.values() {
            let i = r.id as usize - 1;
            let want = (r.heading * scale).round() as i64;
            assert_eq!(
                body["heading"][i][t].as_i64(),
                Some(want),
                "{model} frame {t}"
            );
        }
    }
}

#[test]
fn a_body_shows_its_heading_and_velocity_in_the_map_the_mcap_and_the_viewer() {
    for model in ["double", "unicycle"] {
        let t = TempRun::new(&format!("body-outputs-{model}"));
        let mcap = run(t.dir(), model);
        let dir = t.dir().join("run");
        assert_eq!(
            trajectory(&dir).len(),
            bodies(&dir).values().map(|r| r.len()).sum::<usize>()
        );
        check_map(&dir, model);
        check_mcap(&dir, &mcap, model);
        check_viewer(&dir, model);
    }
}

#[test]
fn a_point_mass_has_no_heading_or_velocity_anywhere() {
    let t = TempRun::new("body-outputs-single");
    let mcap = run(t.dir(), "single");
    let dir = t.dir().join("run");
    let svg = std::fs::read_to_string(dir.join("snapshots.svg")).unwrap();
    assert!(!svg.contains(HEADING) && !svg.contains(VELOCITY) && !svg.contains("\nheading\n"));
    for (topic, m) in messages(&mcap) {
        let text = m.to_string();
        assert!(
            !text.contains("heading") && !text.contains("velocit"),
            "{topic}: {text}"
        );
    }
    let html = std::fs::read_to_string(dir.join("viewer.html")).unwrap();
    assert!(
        !html.contains("\"body\":"),
        "no bodies in the viewer's data"
    );
}

#[test]
fn draw_ticks_the_initial_heading_of_a_body() {
    let t = TempRun::new("body-draw");
    for (model, ticks) in [("single", 0), ("unicycle", N + 1)] {
        let svg = t.join(format!("{model}.svg"));
        let o = WorldCmd::draw("fig3-14")
            .out(&svg)
            .set(&format!("dynamics={model}"))
            .output();
        assert!(o.status.success(), "{}", describe(&o));
        let text = std::fs::read_to_string(&svg).unwrap();
        assert_eq!(text.matches(HEADING).count(), ticks, "{model}: {}", s(&svg));
        assert!(!text.contains(VELOCITY), "{model}: at rest");
    }
}
