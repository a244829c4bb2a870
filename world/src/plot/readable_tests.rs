//! The readable static figures of issue 14: snapshot labels that never overlap, one colour
//! per agent named in the legend, sweep legends off the data, a single-value axis round its
//! value, titles that carry the `--set` overrides, the broken link of a disconnection, and
//! the failure classes of a sweep.

use super::failures::{failures, stacks};
use super::panels::axis_range;
use super::snapshots::{label_width, place_labels, LabelBox};
use super::sweep::Case;
use super::tests::{read, temp_dir};
use super::*;
use std::collections::BTreeMap;
use tether_common::Vec2;

/// Every `<text>` of an SVG: its x, y and content.
fn texts(svg: &str) -> Vec<(f64, f64, String)> {
    let attr = |tag: &str, name: &str| -> f64 {
        tag.split(&format!(" {name}=\""))
            .nth(1)
            .and_then(|v| v.split('"').next())
            .and_then(|v| v.parse().ok())
            .unwrap_or(f64::NAN)
    };
    svg.split("<text")
        .skip(1)
        .map(|t| {
            let (tag, rest) = t.split_once('>').unwrap();
            let content = rest.split("</text>").next().unwrap().trim().to_string();
            (attr(tag, "x"), attr(tag, "y"), content)
        })
        .collect()
}

/// `frames` steps of `agents` agents (ids 1.., the leader last) that never move.
fn standing(frames: u64, agents: u32) -> Vec<Frame> {
    (0..frames)
        .map(|k| Frame {
            step: k,
            agents: (1..=agents)
                .map(|id| AgentAt {
                    id,
                    position: Vec2::new(f64::from(id) * 0.6, 0.0),
                    input: Vec2::zeros(),
                    body: None,
                })
                .collect(),
            links: (1..agents).map(|i| (i, i + 1)).collect(),
            fiedler: 0.5,
        })
        .collect()
}

fn scene(leader: u32) -> Scene<'static> {
    Scene {
        title: "still".into(),
        obstacles: &[],
        centre_line: &[],
        target: None,
        leader,
        broken: None,
    }
}

/// The snapshots of four agents standing still for 300 steps, in a fresh `name` folder.
fn still_flock(name: &str) -> (std::path::PathBuf, String) {
    let dir = temp_dir(name);
    let path = dir.join("snapshots.svg");
    snapshots(&path, &scene(4), &standing(300, 4)).unwrap();
    let svg = read(&path);
    (dir, svg)
}

#[test]
fn snapshot_labels_of_a_flock_that_stands_still_do_not_overlap() {
    let (dir, svg) = still_flock("labels");
    let boxes: Vec<(String, LabelBox)> = texts(&svg)
        .into_iter()
        .filter(|t| t.2.starts_with("k="))
        .map(|(x, y, text)| {
            // centred on x, bottom at y (the label's anchor)
            let w = label_width(&text);
            let (x, y) = (x.round() as i32, y.round() as i32);
            let b = LabelBox {
                x0: x - w / 2,
                y0: y - 18,
                x1: x - w / 2 + w,
                y1: y,
            };
            (text, b)
        })
        .collect();
    assert_eq!(boxes.len(), 5, "{boxes:?}");
    for (i, a) in boxes.iter().enumerate() {
        for b in &boxes[i + 1..] {
            assert!(!a.1.intersects(&b.1), "{} overlaps {}", a.0, b.0);
        }
    }
    // the placement itself: five labels on one anchor, and two wide ones side by side
    let placed = place_labels(&[(100, 100); 5], &[40; 5]);
    for (i, a) in placed.iter().enumerate() {
        assert!(
            placed[i + 1..].iter().all(|b| !a.intersects(b)),
            "{placed:?}"
        );
    }
    assert_eq!(placed[0].y1, 91, "the first goes straight above its anchor");
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn each_agent_keeps_its_colour_in_every_snapshot_and_the_legend_names_it() {
    let (dir, svg) = still_flock("ids");
    let path = dir.join("snapshots.svg");
    let names: Vec<String> = texts(&svg).into_iter().map(|t| t.2).collect();
    // the followers' colours, in id order (the palette of colour_map)
    for (id, colour) in [(1, "#1F77B4"), (2, "#FF7F0E"), (3, "#2CA02C")] {
        assert!(names.contains(&format!("agent {id}")), "{names:?}");
        // one filled dot per snapshot, and one in the legend
        let dots = svg
            .split("<circle")
            .filter(|c| c.contains(&format!("fill=\"{colour}\"")))
            .count();
        assert_eq!(dots, 6, "agent {id}");
    }
    assert!(names.contains(&"leader".to_string()));
    // a large flock keeps one "followers" entry
    snapshots(&path, &scene(20), &standing(10, 20)).unwrap();
    let names: Vec<String> = texts(&read(&path)).into_iter().map(|t| t.2).collect();
    assert!(names.contains(&"followers".to_string()) && !names.contains(&"agent 1".into()));
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn a_sweep_legend_stays_off_the_data() {
    let dir = temp_dir("sweep-legend");
    let path = dir.join("reached.svg");
    // the data climbs into the upper right corner, where the legend used to go
    let lines = vec![
        Line {
            label: "mpc u_N=0.05".into(),
            points: vec![(0.2, 0.0), (0.4, 60.0), (0.6, 100.0), (0.8, 100.0)],
        },
        Line {
            label: "gradient u_N=0.05".into(),
            points: vec![(0.2, 0.0), (0.4, 40.0), (0.6, 90.0), (0.8, 100.0)],
        },
    ];
    let panel = Panel {
        title: "φ = 0°".into(),
        lines,
    };
    panels(&path, "t", "x", "y", Some((0.0, 100.0)), &[panel]).unwrap();
    let svg = read(&path);
    let num = |tag: &str, name: &str| -> f64 {
        tag.split(&format!(" {name}=\""))
            .nth(1)
            .and_then(|v| v.split('"').next())
            .and_then(|v| v.parse().ok())
            .unwrap()
    };
    let legend = svg
        .split("<rect")
        .find(|r| r.contains("stroke=\"#B4B4B4\""))
        .expect("a legend box");
    let (x, y) = (num(legend, "x"), num(legend, "y"));
    let (w, h) = (num(legend, "width"), num(legend, "height"));
    let markers: Vec<(f64, f64)> = svg
        .split("<circle")
        .skip(1)
        .map(|c| (num(c, "cx"), num(c, "cy")))
        .collect();
    assert_eq!(markers.len(), 8);
    for (cx, cy) in markers {
        let inside = cx >= x - 4.0 && cx <= x + w + 4.0 && cy >= y - 4.0 && cy <= y + h + 4.0;
        assert!(
            !inside,
            "marker ({cx}, {cy}) under the legend {x} {y} {w} {h}"
        );
    }
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn a_sweep_axis_with_one_value_is_drawn_round_it() {
    assert_eq!(axis_range(0.0, 1.0), (-0.05, 1.05));
    let (a, b) = axis_range(0.4, 0.4);
    assert!(
        (a - 0.3).abs() < 1e-12 && (b - 0.5).abs() < 1e-12,
        "{a} {b}"
    );
    assert_eq!(axis_range(3.0, 3.0), (2.7, 3.3));
    assert_eq!(axis_range(f64::INFINITY, f64::NEG_INFINITY), (0.0, 1.0));
    let dir = temp_dir("one-width");
    let path = dir.join("reached.svg");
    let panel = Panel {
        title: "one width".into(),
        lines: vec![Line {
            label: "mpc".into(),
            points: vec![(0.4, 50.0)],
        }],
    };
    panels(
        &path,
        "t",
        "path width",
        "reached",
        Some((0.0, 100.0)),
        &[panel],
    )
    .unwrap();
    let values: Vec<f64> = texts(&read(&path))
        .into_iter()
        .filter_map(|t| t.2.parse().ok())
        .collect();
    // y ticks 0..100; x ticks round 0.4, none negative, none at 1 m and beyond but 100 %
    assert!(values.iter().all(|&v| v >= 0.0), "{values:?}");
    assert!(values.iter().any(|&v| v > 0.3 && v < 0.5), "{values:?}");
    assert!(!values.iter().any(|&v| v > 0.5 && v < 10.0), "{values:?}");
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn the_title_of_a_run_carries_its_overrides() {
    use crate::scenario::{load, parse_override, Source};
    let set = parse_override(r#"params.los_margin="min""#).unwrap();
    let s = load(&Source::Preset("fig3-14".into()), &[set]).unwrap();
    assert_eq!(s.title(), "fig3-14 (params.los_margin=min)");
    let plain = load(&Source::Preset("fig3-14".into()), &[]).unwrap();
    assert_eq!(plain.title(), "fig3-14");
    let dir = temp_dir("title");
    let path = dir.join("snapshots.svg");
    snapshots(&path, &super::scene(&s), &[]).unwrap();
    let svg = read(&path);
    assert!(
        svg.contains("fig3-14 (params.los_margin=min): trajectories and snapshots"),
        "{svg}"
    );
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn the_broken_link_is_marked_on_its_snapshot() {
    let dir = temp_dir("broken");
    let path = dir.join("snapshots.svg");
    let mut frames = standing(120, 4);
    // at step 100 the leader is 1.2 m from agent 3; the run ends there
    frames.truncate(101);
    frames[100].agents[3].position.x += 0.6;
    frames[100].links.pop();
    let sc = Scene {
        broken: Some(Broken {
            step: 100,
            agents: [3, 4],
            label: "3-4 broke at k=100 (d_n, 1.200 m)".into(),
        }),
        ..scene(4)
    };
    snapshots(&path, &sc, &frames).unwrap();
    let svg = read(&path);
    let names: Vec<String> = texts(&svg).into_iter().map(|t| t.2).collect();
    assert!(
        names.contains(&"3-4 broke at k=100 (d_n, 1.200 m)".to_string()),
        "{names:?}"
    );
    assert!(names.contains(&"link that broke".to_string()));
    assert!(names.contains(&"k=100".to_string()));
    // dashed: several short red segments along the link
    let red = svg.matches("stroke=\"#C80000\"").count();
    assert!(red >= 5, "{red} red strokes");
    std::fs::remove_dir_all(dir).ok();
}

fn case(width: Option<f64>, outcome: &str, class: [&str; 4]) -> Case {
    Case {
        axes: BTreeMap::new(),
        outcome: outcome.into(),
        steps: 10.0,
        means: Vec::new(),
        path_width: width,
        failure: class.map(str::to_string),
    }
}

#[test]
fn failure_classes_stack_per_path_width() {
    let cases = vec![
        case(
            Some(0.4),
            "disconnected",
            ["corner", "leader", "d_n", "soft"],
        ),
        case(
            Some(0.3),
            "disconnected",
            ["mouth", "leader", "d_n", "soft"],
        ),
        case(Some(0.3), "deadlock", ["mouth", "", "", "d_c"]),
        case(Some(0.3), "reached", ["", "", "", ""]),
        case(
            Some(0.4),
            "disconnected",
            ["corner", "followers", "line_of_sight", "d_l"],
        ),
    ];
    let refs: Vec<&Case> = cases.iter().collect();
    let [place, link, limit, held] = stacks(&refs);
    let widths: Vec<&str> = place.iter().map(|p| p.0.as_str()).collect();
    assert_eq!(widths, ["0.3", "0.4"]);
    assert_eq!(place[0].1, vec![("mouth".into(), 2)]);
    assert_eq!(place[1].1, vec![("corner".into(), 2)]);
    assert_eq!(link[0].1, vec![("leader".into(), 1), ("none".into(), 1)]);
    assert_eq!(
        limit[1].1,
        vec![("d_n".into(), 1), ("line_of_sight".into(), 1)]
    );
    assert_eq!(held[0].1, vec![("soft".into(), 1), ("d_c".into(), 1)]);
    let dir = temp_dir("failures");
    let path = dir.join("failures.svg");
    failures(&path, &cases).unwrap();
    let svg = read(&path);
    let names: Vec<String> = texts(&svg).into_iter().map(|t| t.2).collect();
    for want in ["which link broke", "line_of_sight", "d_c", "0.3", "0.4"] {
        assert!(names.contains(&want.to_string()), "{want}: {names:?}");
    }
    assert!(svg.contains("failure classes of the 4 failed cases"));
    std::fs::remove_dir_all(dir).ok();
}
