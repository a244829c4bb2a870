use super::*;
use crate::record::playback::AgentState;
use tether_common::Vec2;

/// A two-frame playback of fig3-14's scenario, with a link deactivated, weights and an event
/// whose text would end a `<script>` element.
fn playback() -> Playback {
    let scenario =
        crate::scenario::load(&crate::scenario::Source::from_arg("fig3-14"), &[]).unwrap();
    let agent = |id: u32, x: f64, status| AgentState {
        id,
        position: Vec2::new(x, 0.123_456_78),
        input: Vec2::new(0.012_345_678, -0.0),
        status,
        body: None,
    };
    let frame = |step: u64, last: bool| Frame {
        step,
        agents: (1..=5)
            .map(|id| {
                agent(
                    id,
                    0.7 * f64::from(id) + step as f64 * 0.01,
                    SolveStatus::Solved,
                )
            })
            .collect(),
        links: vec![(1, 2), (3, 4), (4, 5)],
        inactive: vec![(2, 3)],
        sensing: vec![(1, 2), (1, 3), (2, 3), (3, 4), (4, 5)],
        fiedler: 0.123_456_789,
        last,
    };
    let event = serde_json::json!({"kind": "fault", "step": 1, "agent": 2,
        "fault": {"kind": "dead", "detail": "</script><b>", "detected_by": "waitpid", "action": "restart"}});
    Playback {
        scenario,
        leader: 5,
        steps: vec![frame(0, false), frame(1, true)],
        events: vec![event],
        summary: Some(serde_json::json!({"outcome": "reached", "steps": 1})),
        weights: Some(BTreeMap::from([((0, 1), vec![(2, 0.987_654)])])),
        command: vec!["tether-world".into(), "run".into(), "fig3-14".into()],
    }
}

use std::collections::BTreeMap;

/// The JSON embedded in `page`, parsed.
fn embedded(page: &str) -> Value {
    let open = "<script type=\"application/json\" id=\"data\">";
    let start = page.find(open).expect("the data tag") + open.len();
    let end = start + page[start..].find("</script>").expect("the data tag ends");
    serde_json::from_str(&page[start..end]).expect("the data parses")
}

#[test]
fn the_page_embeds_the_run_compactly_and_needs_no_network() {
    let p = playback();
    let page = html(&p);
    for marker in [MARK_STYLE, MARK_DATA, MARK_SCRIPT] {
        assert!(!page.contains(marker), "{marker} left in the page");
    }
    for remote in ["http://", "https://", "src=", "<link"] {
        assert!(!page.contains(remote), "the page refers to {remote}");
    }
    let d = embedded(&page);
    // the `</script>` of the event's detail is escaped, and reads back as it was
    assert_eq!(d["events"][0]["fault"]["detail"], "</script><b>");
    assert_eq!(d["agents"], 5);
    assert_eq!(d["leader"], 5);
    assert_eq!(d["steps"], serde_json::json!([0, 1]));
    // agent 1 at step 1: x = 0.71, y = 0.12345678 kept to 0.1 mm; u to 1 um
    assert_eq!(d["x"][0][1], 7100);
    assert_eq!(d["y"][0][1], 1235);
    assert_eq!(d["ux"][0][0], 12346);
    assert_eq!(d["fiedler"][0], 0.123457);
    // status codes: solved, then the final state's `end`
    assert_eq!(d["status"][0], serde_json::json!([0, 10]));
    assert_eq!(d["statuses"][10], "end");
    assert_eq!(d["links"][0], serde_json::json!([1, 2, 3, 4, 4, 5]));
    assert_eq!(d["inactive"][0], serde_json::json!([2, 3]));
    // lines of sight: only the G_s edge that is no G_n edge
    assert_eq!(d["sight"][0], serde_json::json!([1, 3]));
    assert_eq!(d["weights"]["0:1"], serde_json::json!([2.0, 0.9877]));
    assert_eq!(
        d["command"],
        serde_json::json!(["tether-world", "run", "fig3-14"])
    );
    assert_eq!(
        d["obstacles"].as_array().unwrap().len(),
        p.scenario.obstacles.len()
    );
}

#[test]
fn an_absent_agent_is_null_in_its_arrays() {
    let mut p = playback();
    p.steps[1].agents.retain(|a| a.id != 3);
    let d = embedded(&html(&p));
    assert!(d["x"][2][1].is_null() && d["status"][2][1].is_null());
    assert!(!d["x"][2][0].is_null());
    assert!(!d["x"][3][1].is_null());
}

#[test]
fn write_names_the_missing_file() {
    let dir = std::env::temp_dir().join(format!("tether-viewer-empty-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let e = write(&dir).unwrap_err().to_string();
    assert!(e.contains("world.json"), "{e}");
    assert!(!dir.join(FILE).exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn every_status_code_names_its_status() {
    for code in 0u8.. {
        let Some(s) = SolveStatus::from_code(code) else {
            break;
        };
        assert_eq!(
            super::STATUSES[super::status_code(s, false) as usize],
            s.as_str()
        );
    }
    assert_eq!(
        super::STATUSES[super::status_code(SolveStatus::Solved, true) as usize],
        "end"
    );
}
