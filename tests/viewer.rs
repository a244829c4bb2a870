//! `viewer.html` in a real browser: a run's viewer opened at `#step=K` in headless Chromium
//! draws every agent where `trajectory.csv` puts it at step K, in its own colour, with no
//! console message; `view` refreshes a folder's viewer and shows a disconnection record.
//! Chromium is driven by its own command line (`--screenshot`, `--dump-dom`); without it
//! the browser tests print why and pass as skipped (`.ci/run` installs it).
//!
//! Ignored, run with `-- --ignored`: the README's screenshots (written to `docs/img/`) and
//! the load time of a 64-agent run's viewer.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use tether_tests::{
    assert_one_line_failure, s, stdout, trajectory, workspace_root, write_trajectory, TempRun,
    TrajectoryRow, WorldCmd,
};

/// The browser window (CSS pixels, at a device scale factor of 1).
const WINDOW: (u32, u32) = (1280, 800);

/// The first of `chromium`, `chromium-browser` on PATH.
fn chromium() -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .flat_map(|d| ["chromium", "chromium-browser"].map(|b| d.join(b)))
        .find(|p| p.is_file())
}

/// Chromium, or a line saying why the test is skipped.
fn browser_or_skip(test: &str) -> Option<PathBuf> {
    let found = chromium();
    if found.is_none() {
        eprintln!("{test}: skipped: no chromium on PATH (.ci/run installs it)");
    }
    found
}

/// Headless Chromium on `url` in a window of `WINDOW`, with `extra` flags and a fresh
/// profile in `t`.
fn headless(bin: &Path, t: &TempRun, url: &str, extra: &[String]) -> Output {
    headless_in(bin, t, url, WINDOW, extra)
}

/// [`headless`] in a window of `size`.
fn headless_in(bin: &Path, t: &TempRun, url: &str, size: (u32, u32), extra: &[String]) -> Output {
    let profile = t.join("chromium-profile");
    let _ = std::fs::remove_dir_all(&profile);
    let out = Command::new(bin)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--hide-scrollbars",
            "--force-device-scale-factor=1",
            "--enable-logging=stderr",
            "--v=0",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg(format!("--window-size={},{}", size.0, size.1))
        .args(extra)
        .arg(url)
        .output()
        .expect("chromium starts");
    assert!(
        out.status.success(),
        "chromium on {url}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// The console messages Chromium logged (the viewer logs none: any is an error or a warning).
fn console(out: &Output) -> Vec<String> {
    String::from_utf8_lossy(&out.stderr)
        .lines()
        .filter(|l| l.contains(":CONSOLE"))
        .map(str::to_string)
        .collect()
}

/// The page `url` after its scripts ran, laid out in a viewport of `WINDOW` as a screenshot
/// is: the body's `data-*` attributes by name. `--dump-dom` lays the page out in a viewport
/// shorter than the window by the height of a browser's toolbars, so the window is made
/// that much taller, and the viewport the page saw is checked.
fn body_data(bin: &Path, t: &TempRun, url: &str) -> (Vec<(String, String)>, Output) {
    let (data, out) = dump(bin, t, url, WINDOW);
    let seen = get(&data, "viewport").map(str::to_string);
    let height = seen
        .as_deref()
        .and_then(|v| v.split_once('x'))
        .and_then(|(_, h)| h.parse::<u32>().ok());
    let Some(height) = height.filter(|&h| h != WINDOW.1) else {
        return (data, out);
    };
    let taller = (WINDOW.0, WINDOW.1 + WINDOW.1.saturating_sub(height));
    let (data, out) = dump(bin, t, url, taller);
    let want = format!("{}x{}", WINDOW.0, WINDOW.1);
    assert_eq!(
        get(&data, "viewport"),
        Some(want.as_str()),
        "the page's viewport"
    );
    (data, out)
}

/// `--dump-dom` of `url` in a window of `size`: the body's `data-*` attributes.
fn dump(bin: &Path, t: &TempRun, url: &str, size: (u32, u32)) -> (Vec<(String, String)>, Output) {
    let out = headless_in(bin, t, url, size, &["--dump-dom".into()]);
    let dom = String::from_utf8_lossy(&out.stdout).into_owned();
    let start = dom.find("<body").expect("the DOM has a body");
    let tag = &dom[start..start + dom[start..].find('>').expect("the body tag ends")];
    let mut data = Vec::new();
    for part in tag.split(" data-").skip(1) {
        let (name, value) = part.split_once("=\"").expect("an attribute with a value");
        let value = value.split('"').next().unwrap_or_default();
        data.push((
            name.to_string(),
            value.replace("&quot;", "\"").replace("&amp;", "&"),
        ));
    }
    (data, out)
}

fn get<'a>(data: &'a [(String, String)], name: &str) -> Option<&'a str> {
    data.iter()
        .find(|(n, _)| n == name)
        .map(|(_, v)| v.as_str())
}

/// A decoded screenshot.
struct Image {
    width: u32,
    height: u32,
    channels: usize,
    bytes: Vec<u8>,
}

impl Image {
    fn read(path: &Path) -> Self {
        let file = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let mut reader = png::Decoder::new(std::io::BufReader::new(file))
            .read_info()
            .expect("a PNG");
        let mut bytes = vec![0; reader.output_buffer_size().expect("a sane size")];
        let info = reader.next_frame(&mut bytes).expect("a frame");
        assert_eq!(info.bit_depth, png::BitDepth::Eight);
        let channels = match info.color_type {
            png::ColorType::Rgb => 3,
            png::ColorType::Rgba => 4,
            other => panic!("{}: colour type {other:?}", path.display()),
        };
        Self {
            width: info.width,
            height: info.height,
            channels,
            bytes,
        }
    }

    /// The colour at CSS pixel `(x, y)`, or `None` off the image.
    fn at(&self, x: f64, y: f64) -> Option<[u8; 3]> {
        let (x, y) = (x.floor(), y.floor());
        if x < 0.0 || y < 0.0 || x >= f64::from(self.width) || y >= f64::from(self.height) {
            return None;
        }
        let k = (y as usize * self.width as usize + x as usize) * self.channels;
        Some([self.bytes[k], self.bytes[k + 1], self.bytes[k + 2]])
    }
}

fn close(a: [u8; 3], b: [u8; 3]) -> bool {
    a.iter().zip(&b).all(|(&p, &q)| p.abs_diff(q) <= 12)
}

/// The viewer's projection (`data-projection`): page pixel of world point `(x, y)`.
struct Projection {
    scale: f64,
    x0: f64,
    y0: f64,
}

impl Projection {
    fn of(data: &[(String, String)]) -> Self {
        let v: serde_json::Value =
            serde_json::from_str(get(data, "projection").expect("data-projection")).unwrap();
        let n = |k: &str| {
            v[k].as_f64()
                .unwrap_or_else(|| panic!("projection.{k}: {v}"))
        };
        Self {
            scale: n("scale"),
            x0: n("x0"),
            y0: n("y0"),
        }
    }

    fn pixel(&self, x: f64, y: f64) -> (f64, f64) {
        (self.x0 + self.scale * x, self.y0 - self.scale * y)
    }
}

fn url(dir: &Path, fragment: &str) -> String {
    let page = std::fs::canonicalize(dir.join("viewer.html")).expect("the run wrote viewer.html");
    format!("file://{}#{fragment}", page.display())
}

/// fig3-14 run as processes into `t`'s folder `name`, with `set` overrides.
fn fig3_14(t: &TempRun, name: &str, set: &[&str]) -> PathBuf {
    let out = t.join(name);
    let mut cmd = t.world("fig3-14").out(&out).quiet();
    for kv in set {
        cmd = cmd.set(kv);
    }
    cmd.succeeds();
    assert!(
        out.join("viewer.html").exists(),
        "{}: no viewer.html",
        out.display()
    );
    out
}

/// The rows of step `k`.
fn rows_at(rows: &[TrajectoryRow], k: u64) -> Vec<TrajectoryRow> {
    rows.iter().filter(|r| r.step == k).copied().collect()
}

/// Opens `dir`'s viewer at step `k`, screenshots it to `png` and checks (a) every agent's
/// pixel at its step-k position in trajectory.csv has its colour, (b) no console message,
/// (c) the page shows step k. Returns the page's `data-*`.
fn check_drawn_at(
    bin: &Path,
    t: &TempRun,
    dir: &Path,
    k: u64,
    png: &Path,
) -> Vec<(String, String)> {
    let fragment = format!("step={k}");
    let (data, dom) = body_data(bin, t, &url(dir, &fragment));
    assert_eq!(
        get(&data, "step"),
        Some(k.to_string().as_str()),
        "#step={k} honoured"
    );
    assert_eq!(get(&data, "errors"), None, "no script error");
    assert!(console(&dom).is_empty(), "console: {:?}", console(&dom));
    let shot = headless(
        bin,
        t,
        &url(dir, &fragment),
        &[format!("--screenshot={}", png.display())],
    );
    assert!(console(&shot).is_empty(), "console: {:?}", console(&shot));
    let image = Image::read(png);
    assert_eq!((image.width, image.height), WINDOW);
    let colours: Vec<[u8; 3]> =
        serde_json::from_str(get(&data, "colours").expect("data-colours")).unwrap();
    let view = Projection::of(&data);
    let rows = trajectory(dir);
    let here = rows_at(&rows, k);
    assert!(!here.is_empty(), "step {k} is in trajectory.csv");
    let background = image
        .at(2.0, f64::from(WINDOW.1) / 2.0)
        .expect("on the image");
    for r in &here {
        let want = colours[r.id as usize - 1];
        assert!(
            !close(want, background),
            "agent {} is not drawn in the background's colour",
            r.id
        );
        let (x, y) = view.pixel(r.x, r.y);
        let got = image
            .at(x, y)
            .unwrap_or_else(|| panic!("agent {} at ({x}, {y}) is off the page", r.id));
        assert!(
            close(got, want),
            "agent {} at step {k}: pixel ({x:.1}, {y:.1}) is {got:?}, its colour is {want:?}",
            r.id
        );
    }
    // where agent 1 was at step 0, far from everyone at step k, nothing of its colour
    let start = rows_at(&rows, 0)[0];
    let far = here
        .iter()
        .all(|r| (r.x - start.x).hypot(r.y - start.y) > 0.5);
    if far {
        let (x, y) = view.pixel(start.x, start.y);
        let got = image.at(x, y).expect("on the page");
        assert!(
            !close(got, colours[0]),
            "step 0's agent 1 is not drawn at step {k}"
        );
    }
    data
}

#[test]
fn a_viewer_draws_the_agents_where_the_trajectory_puts_them() {
    let Some(bin) = browser_or_skip("a_viewer_draws_the_agents_where_the_trajectory_puts_them")
    else {
        return;
    };
    let t = TempRun::new("viewer");
    let dir = fig3_14(&t, "run", &[]);
    for k in [0, 150, 364] {
        let data = check_drawn_at(&bin, &t, &dir, k, &t.join(format!("step{k}.png")));
        assert!(get(&data, "first-frame-ms").is_some());
    }
    // a step between two states opens the state before it; past the end, the last one
    let (data, _) = body_data(&bin, &t, &url(&dir, "step=99999"));
    assert_eq!(get(&data, "step"), Some("364"));
}

/// The disconnection record of the los_margin = "min" run, as the diagnosis writes it.
const DISCONNECTION: &str = r#"{"kind":"disconnection","step":91,"components":[[1,2,3,4],[5]],"link":{"agents":[4,5],"distance":1.0123,"los_clearance":0.31,"crossed":"d_n"},"agents":[{"id":4,"status":"solved","binding":"none"},{"id":5,"status":"path","binding":"none"}]}"#;

/// The los_margin = "min" run in `t`, its events.jsonl given the disconnection record when
/// the world did not write one, its viewer refreshed by `view`.
fn los_min(t: &TempRun) -> PathBuf {
    let dir = fig3_14(t, "min", &["params.los_margin=\"min\""]);
    let events = dir.join("events.jsonl");
    let text = std::fs::read_to_string(&events).unwrap();
    if !text.contains("\"disconnection\"") {
        // before the end event, where the world writes it
        let (before, end) = text
            .trim_end()
            .rsplit_once('\n')
            .unwrap_or(("", text.trim_end()));
        let before = if before.is_empty() {
            String::new()
        } else {
            format!("{before}\n")
        };
        std::fs::write(&events, format!("{before}{DISCONNECTION}\n{end}\n")).unwrap();
    }
    let out = WorldCmd::new(["view", s(&dir)]).succeeds();
    assert_eq!(stdout(&out).trim(), s(&dir.join("viewer.html")));
    dir
}

#[test]
fn view_shows_the_disconnection_and_refuses_a_folder_without_a_run() {
    let t = TempRun::new("viewdisc");
    let empty = t.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let o = WorldCmd::new(["view", s(&empty)]).output();
    let line = assert_one_line_failure(&o, "view on an empty folder");
    assert!(line.contains("world.json"), "{line}");
    let Some(bin) = browser_or_skip("view_shows_the_disconnection") else {
        return;
    };
    let dir = los_min(&t);
    let page = std::fs::read_to_string(dir.join("viewer.html")).unwrap();
    assert!(
        page.contains("\"crossed\":\"d_n\""),
        "the record is embedded"
    );
    let out = headless(&bin, &t, &url(&dir, "step=91"), &["--dump-dom".into()]);
    let dom = String::from_utf8_lossy(&out.stdout);
    assert!(console(&out).is_empty(), "console: {:?}", console(&out));
    let box_start = dom
        .find("id=\"disconnection\"")
        .expect("the disconnection box");
    let shown = &dom[box_start..box_start + dom[box_start..].find("</section>").unwrap()];
    assert!(!shown.starts_with("id=\"disconnection\" hidden"), "{shown}");
    assert!(
        shown.contains("G_n split at step 91 into {1,2,3,4} {5}"),
        "{shown}"
    );
    assert!(shown.contains("link 4-5 crossed d_n"), "{shown}");
    assert!(shown.contains("agent 5: path, bound by none"), "{shown}");
    check_drawn_at(&bin, &t, &dir, 91, &t.join("split.png"));
}

/// Writes the README's two screenshots into docs/img/: fig3-14 mid-corner, and the
/// los_margin = "min" run at its disconnection (step 91).
#[test]
#[ignore]
fn readme_screenshots() {
    let Some(bin) = browser_or_skip("readme_screenshots") else {
        return;
    };
    let t = TempRun::new("shots");
    let img = workspace_root().join("docs/img");
    std::fs::create_dir_all(&img).unwrap();
    let dir = fig3_14(&t, "run", &[]);
    for (dir, k, name) in [
        (dir, 100, "viewer-fig3-14.png"),
        (los_min(&t), 91, "viewer-los-min-91.png"),
    ] {
        let png = img.join(name);
        check_drawn_at(&bin, &t, &dir, k, &png);
        let bytes = std::fs::metadata(&png).unwrap().len();
        assert!(bytes < 300_000, "{}: {bytes} bytes", png.display());
        println!("{}: {bytes} bytes", png.display());
    }
}

/// The size and load-to-first-frame time of the viewer of a 64-agent open-wide run, and of
/// the same flock over 3000 steps (its trajectory extended by hand): printed, not asserted
/// beyond a first frame being drawn.
#[test]
#[ignore]
fn load_time_of_a_64_agent_viewer() {
    let Some(bin) = browser_or_skip("load_time_of_a_64_agent_viewer") else {
        return;
    };
    let t = TempRun::new("viewerload");
    let fig = fig3_14(&t, "fig", &[]);
    let wide = t.join("wide");
    t.world("open-wide")
        .set("params.agents=64")
        .out(&wide)
        .quiet()
        .succeeds();
    let long = t.join("long");
    std::fs::create_dir_all(&long).unwrap();
    std::fs::copy(wide.join("world.json"), long.join("world.json")).unwrap();
    let start = rows_at(&trajectory(&wide), 0);
    let rows: Vec<TrajectoryRow> = (0..3000u64)
        .flat_map(|k| {
            start.iter().map(move |r| {
                let wiggle = 0.3 * (k as f64 / 50.0 + f64::from(r.id)).sin();
                TrajectoryRow {
                    step: k,
                    x: r.x + 0.01 * k as f64,
                    y: r.y + wiggle,
                    ..*r
                }
            })
        })
        .collect();
    write_trajectory(&long, &rows);
    WorldCmd::new(["view", s(&long)]).succeeds();
    for (name, dir) in [
        ("fig3-14", &fig),
        ("open-wide, 64 agents", &wide),
        ("64 agents x 3000 steps", &long),
    ] {
        let bytes = std::fs::metadata(dir.join("viewer.html")).unwrap().len();
        let (data, out) = body_data(&bin, &t, &url(dir, "step=0&bench=200"));
        assert!(console(&out).is_empty(), "console: {:?}", console(&out));
        let first = get(&data, "first-frame-ms").expect("a first frame");
        let frame = get(&data, "frame-ms").expect("the bench ran");
        println!("{name}: viewer.html {bytes} bytes, first frame drawn {first} ms after navigation start, {frame} ms per frame");
    }
}
