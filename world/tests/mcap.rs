//! The MCAP export for Foxglove: `run --mcap FILE` and `export RUN_DIR --mcap FILE` write the
//! same file, read back here with the `mcap` crate's own reader: its channels (topics,
//! schemas, encodings), its message counts (steps x topics, plus the events) and the scene
//! of one step against `trajectory.csv`. Bad folders and unwritable files fail with one
//! line naming them.

use serde_json::Value;
use std::collections::BTreeMap;
use std::path::Path;
use tether_tests::{
    assert_one_line_failure, describe, fixture, s, stdout, trajectory, TempRun, TrajectoryRow,
    WorldCmd,
};

/// Log time of one step (ns), as the export documents it.
const STEP_NS: u64 = 100_000_000;

/// `tether-world export DIR --mcap FILE`.
fn export(dir: &Path, file: &Path) -> WorldCmd {
    WorldCmd::new(["export", s(dir), "--mcap", s(file)])
}

/// The rows of a run's trajectory by step, then agent.
fn by_step(dir: &Path) -> BTreeMap<u64, BTreeMap<u32, TrajectoryRow>> {
    let mut out: BTreeMap<u64, BTreeMap<u32, TrajectoryRow>> = BTreeMap::new();
    for r in trajectory(dir) {
        out.entry(r.step).or_default().insert(r.id, r);
    }
    out
}

/// Lines of the run's `events.jsonl`.
fn events(dir: &Path) -> Vec<Value> {
    std::fs::read_to_string(dir.join("events.jsonl"))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

/// Every message of an MCAP file as (topic, log time, JSON), in file order.
fn messages(bytes: &[u8]) -> Vec<(String, u64, Value)> {
    mcap::MessageStream::new(bytes)
        .unwrap()
        .map(|m| {
            let m = m.unwrap();
            let v = serde_json::from_slice(&m.data).unwrap();
            (m.channel.topic.clone(), m.log_time, v)
        })
        .collect()
}

/// Checks the channels and the message counts of the export of the run in `dir` with
/// `agents` agents; returns the messages.
fn check_file(dir: &Path, bytes: &[u8], agents: u32) -> Vec<(String, u64, Value)> {
    let steps = by_step(dir);
    let events = events(dir);
    let summary = mcap::Summary::read(bytes)
        .unwrap()
        .expect("a summary section");
    let mut channels: BTreeMap<String, (String, String, String, u16)> = BTreeMap::new();
    for c in summary.channels.values() {
        let schema = c.schema.as_ref().expect("every channel has a schema");
        let row = (
            c.message_encoding.clone(),
            schema.name.clone(),
            schema.encoding.clone(),
            c.id,
        );
        assert!(
            channels.insert(c.topic.clone(), row).is_none(),
            "{}",
            c.topic
        );
    }
    let mut expected = vec![
        ("/scene".to_string(), "foxglove.SceneUpdate"),
        ("/events".to_string(), "tether.Event"),
    ];
    expected.extend((1..=agents).map(|id| (format!("/agents/{id}/state"), "tether.AgentState")));
    assert_eq!(channels.len(), expected.len(), "{channels:?}");
    let stats = summary.stats.expect("statistics");
    for (topic, schema) in &expected {
        let (encoding, name, schema_encoding, id) = &channels[topic];
        assert_eq!(
            (encoding.as_str(), name.as_str(), schema_encoding.as_str()),
            ("json", *schema, "jsonschema"),
            "{topic}"
        );
        let count = stats.channel_message_counts.get(id).copied().unwrap_or(0);
        let want = if topic == "/events" {
            events.len()
        } else {
            steps.len()
        };
        assert_eq!(count, want as u64, "messages on {topic}");
    }
    let all = messages(bytes);
    let total = steps.len() * (agents as usize + 1) + events.len();
    assert_eq!(all.len(), total, "steps x topics plus the events");
    assert_eq!(stats.message_count, total as u64);
    let times: Vec<u64> = all.iter().map(|m| m.1).collect();
    assert!(times.windows(2).all(|w| w[0] <= w[1]), "log times in order");
    let last = *steps.keys().last().unwrap();
    assert_eq!(
        (stats.message_start_time, stats.message_end_time),
        (0, last * STEP_NS)
    );
    all
}

/// The scene and the agent states at step `k` match `trajectory.csv` and `world.json`.
fn check_step(dir: &Path, all: &[(String, u64, Value)], k: u64) {
    let rows = &by_step(dir)[&k];
    let world: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("world.json")).unwrap()).unwrap();
    let leader = world["leader"].as_u64().unwrap() as u32;
    let scenes: Vec<&Value> = all
        .iter()
        .filter(|m| m.0 == "/scene" && m.1 == k * STEP_NS)
        .map(|m| &m.2)
        .collect();
    assert_eq!(scenes.len(), 1, "one scene at step {k}");
    let entities = scenes[0]["entities"].as_array().unwrap();
    let entity = |id: &str| {
        entities
            .iter()
            .find(|e| e["id"] == id)
            .unwrap_or_else(|| panic!("no entity {id}"))
    };
    for e in entities {
        assert_eq!(e["frame_id"], "world");
        assert_eq!(e["timestamp"]["sec"], k / 10);
        assert_eq!(e["timestamp"]["nsec"], (k % 10) * STEP_NS);
    }
    let obstacles = world["obstacles"].as_array().unwrap();
    let cylinders = entity("obstacles")["cylinders"].as_array().unwrap();
    assert_eq!(cylinders.len(), obstacles.len());
    assert_eq!(cylinders[0]["pose"]["position"]["x"], obstacles[0]["x"]);
    assert_eq!(
        cylinders[0]["size"]["x"].as_f64(),
        Some(2.0 * obstacles[0]["r"].as_f64().unwrap())
    );
    let spheres = entity("agents")["spheres"].as_array().unwrap();
    assert_eq!(
        spheres.len(),
        rows.len(),
        "one sphere per agent at step {k}"
    );
    let leader_color = &spheres[rows.len() - 1]["color"];
    for (sphere, (id, r)) in spheres.iter().zip(rows) {
        let at = &sphere["pose"]["position"];
        assert_eq!(
            (at["x"].as_f64(), at["y"].as_f64()),
            (Some(r.x), Some(r.y)),
            "agent {id}"
        );
        if *id != leader {
            assert_ne!(
                &sphere["color"], leader_color,
                "the leader has its own colour"
            );
        }
    }
    let texts: Vec<&str> = entity("agents")["texts"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t["text"].as_str().unwrap())
        .collect();
    let ids: Vec<String> = rows.keys().map(u32::to_string).collect();
    assert_eq!(texts, ids);
    let links = &entity("links")["lines"][0];
    assert_eq!(links["type"], 2, "a LINE_LIST");
    assert_eq!(links["points"].as_array().unwrap().len() % 2, 0);
    assert!(
        !links["points"].as_array().unwrap().is_empty(),
        "a connected flock has links"
    );
    assert_eq!(entity("inactive_links")["lines"][0]["type"], 2);
    let path = &entity("leader_path")["lines"][0];
    assert_eq!(path["type"], 0, "a LINE_STRIP");
    assert_eq!(
        path["points"].as_array().unwrap().len(),
        world["path"].as_array().unwrap().len() + 1,
        "the leader's start, then its waypoints"
    );
    for (id, r) in rows {
        let topic = format!("/agents/{id}/state");
        let states: Vec<&Value> = all
            .iter()
            .filter(|m| m.0 == topic && m.1 == k * STEP_NS)
            .map(|m| &m.2)
            .collect();
        assert_eq!(states.len(), 1, "{topic} at step {k}");
        let st = states[0];
        assert_eq!(
            (st["step"].as_u64(), st["leader"].as_bool()),
            (Some(k), Some(*id == leader))
        );
        assert_eq!(
            (st["position"]["x"].as_f64(), st["position"]["y"].as_f64()),
            (Some(r.x), Some(r.y))
        );
        assert_eq!(
            (st["input"]["x"].as_f64(), st["input"]["y"].as_f64()),
            (Some(r.ux), Some(r.uy))
        );
        assert_eq!(st["status"], r.status.as_str());
    }
}

#[test]
fn fig3_13_exports_every_step_and_export_writes_the_same_file() {
    let t = TempRun::new("mcap");
    let run = t.join("run");
    let at_end = t.join("at-end.mcap");
    WorldCmd::run("fig3-13")
        .inprocess()
        .out(&run)
        .quiet()
        .args(["--mcap", s(&at_end)])
        .succeeds();
    let bytes = std::fs::read(&at_end).unwrap();
    let all = check_file(&run, &bytes, 5);
    let steps = by_step(&run);
    let middle = *steps.keys().nth(steps.len() / 2).unwrap();
    for k in [0, middle, *steps.keys().last().unwrap()] {
        check_step(&run, &all, k);
    }
    let events = events(&run);
    let logged: Vec<&Value> = all
        .iter()
        .filter(|m| m.0 == "/events")
        .map(|m| &m.2)
        .collect();
    assert_eq!(
        logged,
        events.iter().collect::<Vec<_>>(),
        "every event, in order"
    );
    let end = all
        .iter()
        .find(|m| m.0 == "/events" && m.2["kind"] == "end")
        .unwrap();
    assert_eq!(Some(end.1), end.2["step"].as_u64().map(|k| k * STEP_NS));
    // the file a run writes at its end is the export of its folder, byte for byte
    let again = t.join("export.mcap");
    let o = export(&run, &again).succeeds();
    assert!(
        stdout(&o).contains(&format!("{} messages on 7 channels", all.len())),
        "{}",
        describe(&o)
    );
    assert_eq!(std::fs::read(&again).unwrap(), bytes);
}

#[test]
fn a_processes_run_exports_at_its_end() {
    let t = TempRun::new("mcapproc");
    let run = t.join("run");
    let file = t.join("short.mcap");
    t.world(s(&fixture("good/short.toml")))
        .out(&run)
        .quiet()
        .args(["--mcap", s(&file)])
        .succeeds();
    let bytes = std::fs::read(&file).unwrap();
    let all = check_file(
        &run,
        &bytes,
        tether_tests::counts(s(&fixture("good/short.toml"))).0 as u32,
    );
    check_step(&run, &all, 1);
}

/// `export DIR --mcap FILE` fails with one line that holds `names`, and leaves no FILE
/// behind (unless it was there before).
fn export_fails(dir: &Path, file: &Path, names: &str) {
    let existed = file.exists();
    let context = format!("export {} --mcap {}", dir.display(), file.display());
    let line = assert_one_line_failure(&export(dir, file).output(), &context);
    assert!(line.contains(names), "{context}: {line}");
    assert_eq!(file.exists(), existed, "{context}: nothing written");
}

/// `run short.toml --mode inprocess --out OUT --quiet`.
fn short_run(out: &Path) -> WorldCmd {
    WorldCmd::run(fixture("good/short.toml"))
        .inprocess()
        .out(out)
        .quiet()
}

#[test]
fn a_bad_run_folder_or_an_unwritable_file_fails_with_one_line_naming_it() {
    let t = TempRun::new("mcapbad");
    let file = t.join("out.mcap");
    export_fails(&t.join("no-such-run"), &file, "no-such-run");
    // a folder with world.json but no trajectory
    let run = t.join("run");
    short_run(&run).succeeds();
    let partial = t.join("partial");
    std::fs::create_dir(&partial).unwrap();
    std::fs::copy(run.join("world.json"), partial.join("world.json")).unwrap();
    export_fails(&partial, &file, "trajectory.csv");
    // an event without its step: the file and the line are named
    std::fs::copy(run.join("trajectory.csv"), partial.join("trajectory.csv")).unwrap();
    let events = std::fs::read_to_string(run.join("events.jsonl")).unwrap();
    let line = events.lines().count() + 1;
    std::fs::write(
        partial.join("events.jsonl"),
        events + "{\"kind\":\"odd\"}\n",
    )
    .unwrap();
    export_fails(
        &partial,
        &file,
        &format!("events.jsonl: line {line}: no step"),
    );
    let blocker = t.join("blocker");
    std::fs::write(&blocker, "a regular file\n").unwrap();
    let folder = t.dir().to_path_buf();
    for (bad, why) in [
        (blocker.join("out.mcap"), "cannot write"),
        (folder, "is a folder, not a regular file"),
    ] {
        export_fails(&run, &bad, &format!("--mcap {}: {why}", bad.display()));
    }
    // `run --mcap` to an unwritable file fails before the run: no run folder
    let never = t.join("never");
    let o = short_run(&never)
        .args(["--mcap", s(&blocker.join("x.mcap"))])
        .output();
    let line = assert_one_line_failure(&o, "run --mcap into a file under a regular file");
    assert!(
        line.contains("--mcap") && line.contains("blocker"),
        "{line}"
    );
    assert!(!never.exists(), "the run did not start");
    assert_eq!(std::fs::read(&blocker).unwrap(), b"a regular file\n");
}
