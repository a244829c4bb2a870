//! The figures on made-up runs: every obstacle and snapshot drawn, true scale kept, long,
//! short, broken and empty series handled, errors naming the file, decimation bounded.

use super::data::{decimate, decimate_min_max, MAX_POINTS};
use super::snapshots::pick_snapshots;
use super::*;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use tether_common::{Circle, Vec2};

/// A fresh directory under the system's temporary directory.
pub(super) fn temp_dir(name: &str) -> PathBuf {
    static N: AtomicUsize = AtomicUsize::new(0);
    let dir = std::env::temp_dir().join(format!(
        "tether-plot-{}-{}-{name}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

pub(super) fn read(path: &Path) -> String {
    let svg = std::fs::read_to_string(path).unwrap();
    assert!(svg.contains("<svg"), "{} is not an SVG", path.display());
    svg
}

fn obstacles() -> Vec<Circle> {
    (0..30)
        .map(|i| Circle {
            center: Vec2::new(
                2.0 + (i % 10) as f64 * 3.0,
                if i < 10 {
                    6.0
                } else if i < 20 {
                    -6.0
                } else {
                    9.0
                },
            ),
            radius: 0.4 + 0.05 * (i % 4) as f64,
        })
        .collect()
}

fn run(n: u64, agents: u32) -> Vec<Frame> {
    (0..n)
        .map(|k| {
            let t = k as f64 * 0.05;
            Frame {
                step: k,
                agents: (0..agents)
                    .map(|id| {
                        let a = f64::from(id) * std::f64::consts::TAU / f64::from(agents);
                        AgentAt {
                            id,
                            position: Vec2::new(t + a.cos(), 0.3 * t.sin() + a.sin()),
                            input: Vec2::new(1.0 / (1.0 + t), 0.1 * f64::from(id)),
                            body: None,
                        }
                    })
                    .collect(),
                links: (1..agents)
                    .map(|j| (0, j))
                    .chain((1..agents).map(|j| (j, j % (agents - 1) + 1)))
                    .collect(),
                fiedler: 0.5 + 0.2 * (t * 0.3).cos(),
            }
        })
        .collect()
}

#[test]
fn snapshots_draws_every_obstacle_and_the_steps() {
    let dir = temp_dir("snapshots");
    let obstacles = obstacles();
    let line = [Vec2::new(-2.0, 0.0), Vec2::new(40.0, 0.0)];
    let scene = Scene {
        title: "corridor".into(),
        obstacles: &obstacles,
        centre_line: &line,
        target: Some(Vec2::new(35.0, 0.0)),
        leader: 0,
        broken: None,
    };
    let frames = run(600, 6);
    let path = dir.join("snapshots.svg");
    snapshots(&path, &scene, &frames).unwrap();
    let svg = read(&path);
    assert!(svg.matches("<circle").count() >= obstacles.len());
    assert!(svg.contains("k=0") && svg.contains("k=599"));
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn snapshots_keeps_true_scale() {
    let dir = temp_dir("scale");
    // A wide, flat scene: the y range is widened, not the circles squashed.
    let obstacles = [
        Circle {
            center: Vec2::new(0.0, 0.0),
            radius: 1.0,
        },
        Circle {
            center: Vec2::new(100.0, 0.0),
            radius: 1.0,
        },
    ];
    let scene = Scene {
        title: "wide".into(),
        obstacles: &obstacles,
        centre_line: &[],
        target: None,
        leader: 0,
        broken: None,
    };
    let path = dir.join("wide.svg");
    snapshots(&path, &scene, &[]).unwrap();
    let svg = read(&path);
    // Two discs (fill and edge each) of the same radius, about 1000 px / 112 m ≈ 9 px;
    // the legend's sample disc is the only other circle.
    let radii: Vec<u32> = svg
        .split("<circle")
        .skip(1)
        .filter_map(|c| c.split(" r=\"").nth(1)?.split('"').next()?.parse().ok())
        .collect();
    assert_eq!(radii.len(), 6, "{radii:?}");
    assert_eq!(
        radii.iter().filter(|&&r| (8..=10).contains(&r)).count(),
        4,
        "{radii:?}"
    );
    assert!(svg.contains("no recorded frames"));
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn time_series_plots_handle_long_short_and_odd_data() {
    let dir = temp_dir("series");
    let mut frames = run(5000, 20);
    frames[10].fiedler = f64::NAN;
    frames[20].agents[3].input = Vec2::new(f64::NAN, 0.0);
    fiedler(&dir.join("fiedler.svg"), "long", &frames).unwrap();
    inputs(&dir.join("inputs.svg"), "long", 0, &frames).unwrap();
    let svg = read(&dir.join("inputs.svg"));
    assert!(svg.contains("agent 0 (leader)") && svg.contains("followers (19)"));
    assert!(svg.len() < 3_000_000, "{} bytes", svg.len());
    read(&dir.join("fiedler.svg"));

    let one = run(1, 3);
    fiedler(&dir.join("f1.svg"), "one", &one).unwrap();
    inputs(&dir.join("i1.svg"), "one", 0, &one).unwrap();
    let flat: Vec<Frame> = run(50, 3)
        .into_iter()
        .map(|f| Frame { fiedler: 0.0, ..f })
        .collect();
    fiedler(&dir.join("flat.svg"), "flat", &flat).unwrap();
    fiedler(&dir.join("f0.svg"), "empty", &[]).unwrap();
    inputs(&dir.join("i0.svg"), "empty", 0, &[]).unwrap();
    assert!(read(&dir.join("f0.svg")).contains("no data"));
    assert!(read(&dir.join("i0.svg")).contains("no data"));
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn initial_state_labels_agents() {
    let dir = temp_dir("initial");
    let obstacles = obstacles();
    let scene = Scene {
        title: "start".into(),
        obstacles: &obstacles,
        centre_line: &[],
        target: Some(Vec2::new(30.0, 0.0)),
        leader: 2,
        broken: None,
    };
    let positions: Vec<(u32, Vec2)> = (0..5)
        .map(|i| (i, Vec2::new(f64::from(i), 0.5 * f64::from(i % 2))))
        .collect();
    let path = dir.join("initial.svg");
    initial_state(
        &path,
        &scene,
        &positions,
        &[(0, 1), (1, 2), (2, 3), (3, 4), (0, 9)],
        None,
    )
    .unwrap();
    let svg = read(&path);
    assert!(svg.matches("<circle").count() >= obstacles.len() + positions.len());
    assert!(
        svg.contains("\n4\n") && svg.contains("5 agents"),
        "no id labels"
    );
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn errors_name_the_file() {
    let path = std::env::temp_dir()
        .join("tether-plot-no-such-dir")
        .join("x")
        .join("f.svg");
    let err = fiedler(&path, "t", &[]).unwrap_err().to_string();
    assert!(
        err.contains("f.svg") && err.contains("cannot write"),
        "{err}"
    );
}

#[test]
fn decimation_bounds_the_points() {
    let pts: Vec<(f64, f64)> = (0..10_001)
        .map(|i| (f64::from(i), f64::from(i % 97)))
        .collect();
    let d = decimate(&pts, MAX_POINTS);
    assert!(d.len() <= MAX_POINTS && d[0] == pts[0] && *d.last().unwrap() == pts[10_000]);
    let m = decimate_min_max(&pts, MAX_POINTS);
    assert!(m.len() <= MAX_POINTS + 4 && m.iter().any(|p| p.1 == 96.0));
    assert_eq!(pick_snapshots(1000), vec![0, 250, 500, 749, 999]);
    assert_eq!(pick_snapshots(3), vec![0, 1, 2]);
}

#[test]
fn legend_glyphs_sit_on_their_labels_rows() {
    let dir = temp_dir("legend");
    let obstacles = obstacles();
    let scene = Scene {
        title: "legend".into(),
        obstacles: &obstacles,
        centre_line: &[],
        target: None,
        leader: 0,
        broken: None,
    };
    let path = dir.join("snapshots.svg");
    snapshots(&path, &scene, &run(50, 4)).unwrap();
    let svg = read(&path);
    // the y of the text element that holds `label`, and of the first polyline drawn in
    // `colour` after the legend box
    let label_y = |label: &str| -> i32 {
        let at = svg.find(&format!("\n{label}\n")).expect(label);
        let tag = &svg[svg[..at].rfind("<text").unwrap()..at];
        tag.split(" y=\"")
            .nth(1)
            .unwrap()
            .split('"')
            .next()
            .unwrap()
            .parse()
            .unwrap()
    };
    let legend = svg.rfind("<rect").unwrap();
    let track_y = |colour: &str| -> i32 {
        let after = &svg[legend..];
        let line = after
            .split("<polyline")
            .find(|l| l.contains(&format!("stroke=\"{colour}\"")))
            .expect(colour);
        let points = line.split("points=\"").nth(1).unwrap();
        points.split([',', ' ']).nth(1).unwrap().parse().unwrap()
    };
    for (label, colour) in [("leader", "#DC1414"), ("agent 1", "#1F77B4")] {
        let (text, track) = (label_y(label), track_y(colour));
        // the label's top is at `y`; its row is about one font size high
        assert!(
            (text..text + 16).contains(&track),
            "{label}: track at y {track}, label at y {text}"
        );
    }
    std::fs::remove_dir_all(dir).ok();
}
