//! `tether-world draw`: an SVG of each preset's initial state, overrides, the default
//! output, and an unwritable output refused cleanly.

use std::path::Path;
use tether_tests::{
    assert_no_panic, assert_one_line_failure, counts, describe, fixture, s, stderr, stdout,
    TempRun, WorldCmd, PRESETS,
};

/// Checks an SVG of an initial state: whole, with a disc and an outline per agent and
/// obstacle, and the agent count in its title.
fn check_drawing(svg: &Path, agents: usize, obstacles: usize, context: &str) {
    let text = std::fs::read_to_string(svg)
        .unwrap_or_else(|e| panic!("{context}: {}: {e}", svg.display()));
    assert!(text.contains("<svg"), "{context}: not SVG");
    assert!(text.trim_end().ends_with("</svg>"), "{context}: truncated");
    // every obstacle and every agent is a filled disc ringed by an outline
    let circles = text.matches("<circle").count();
    assert!(
        circles >= 2 * (obstacles + agents),
        "{context}: {circles} circles for {agents} agents and {obstacles} obstacles"
    );
    assert!(
        text.contains(&format!("initial state ({agents} agents")),
        "{context}: the title gives the agent count"
    );
}

#[test]
fn draw_writes_an_svg_of_each_preset() {
    let t = TempRun::new("draw");
    for preset in PRESETS {
        let (agents, obstacles) = counts(preset);
        let svg = t.join(format!("{preset}.svg"));
        let o = WorldCmd::draw(preset).out(&svg).cwd(t.dir()).output();
        assert_eq!(o.status.code(), Some(0), "draw {preset}\n{}", describe(&o));
        assert_no_panic(&stderr(&o), preset);
        assert!(stdout(&o).contains(s(&svg)), "prints the file it wrote");
        check_drawing(&svg, agents, obstacles, preset);
        if ["fig3-12", "fig3-13", "fig3-14"].contains(&preset) {
            assert!(obstacles > 100, "{preset}: a walled corridor");
        }
    }
}

#[test]
fn draw_takes_files_overrides_and_a_default_output() {
    let t = TempRun::new("draw-set");
    let svg = t.join("eight.svg");
    let o = WorldCmd::draw("fig3-12")
        .out(&svg)
        .set("params.agents=8")
        .cwd(t.dir())
        .output();
    assert!(o.status.success(), "{}", describe(&o));
    let (_, obstacles) = counts("fig3-12");
    check_drawing(&svg, 8, obstacles, "fig3-12 with 8 agents");

    let given = fixture("good/given-ok.toml");
    let o = WorldCmd::draw(&given).cwd(t.dir()).output();
    assert!(o.status.success(), "{}", describe(&o));
    let (agents, obstacles) = counts(s(&given));
    check_drawing(&t.join("initial.svg"), agents, obstacles, "default output");
}

#[test]
fn draw_into_an_unwritable_place_fails_cleanly() {
    let t = TempRun::new("draw-bad-out");
    let blocker = t.join("blocker");
    std::fs::write(&blocker, "a regular file\n").unwrap();
    let dir = t.join("a-directory");
    std::fs::create_dir_all(&dir).unwrap();
    for out in [blocker.join("x.svg"), dir.clone()] {
        let o = WorldCmd::draw("fig3-12").out(&out).cwd(t.dir()).output();
        let context = format!("draw --out {}", out.display());
        let line = assert_one_line_failure(&o, &context);
        assert!(line.contains(s(&out)), "{context}: {line}");
    }
    assert_eq!(std::fs::read(&blocker).unwrap(), b"a regular file\n");
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
}
