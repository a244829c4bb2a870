//! Building a scenario is bounded: 10,000 agents build in-process (the initial-state checks
//! and the random formation use a grid, not all pairs), and sizes above the caps are
//! refused before anything is built, naming the cap. Speed is not asserted here (a loaded
//! machine would make it flaky): the tests print their build times, for the figures,
//! with `cargo test --release -p tether-world --test limits -- --nocapture`.

use std::time::{Duration, Instant};
use tether_world::scenario::{load, parse_override, Source, MAX_SCENARIO_AGENTS};

fn build(
    preset: &str,
    sets: &[&str],
) -> (Result<tether_world::scenario::Scenario, String>, Duration) {
    let overrides: Vec<_> = sets.iter().map(|s| parse_override(s).unwrap()).collect();
    let started = Instant::now();
    let s = load(&Source::Preset(preset.into()), &overrides).map_err(|e| e.to_string());
    (s, started.elapsed())
}

#[test]
fn ten_thousand_agents_build() {
    let (s, took) = build("ch2-open", &["params.agents=10000"]);
    let s = s.expect("10,000 agents in a line build");
    assert_eq!(s.agents(), 10_000);
    eprintln!("10,000 agents in a line: built in {took:?}");
    // a random draw of 2,000 is O(N) too (the old all-pairs test took seconds)
    let (s, took) = build(
        "ch2-open",
        &["params.agents=2000", "formation.kind=\"random\""],
    );
    assert_eq!(s.expect("a random formation of 2,000").agents(), 2000);
    eprintln!("2,000 agents drawn at random: built in {took:?}");
}

#[test]
fn sizes_above_the_caps_are_refused_at_once_naming_the_cap() {
    for (set, cap) in [
        (
            "params.agents=1000000".to_string(),
            MAX_SCENARIO_AGENTS.to_string(),
        ),
        (
            format!("params.agents={}", MAX_SCENARIO_AGENTS + 1),
            MAX_SCENARIO_AGENTS.to_string(),
        ),
        (
            "run.max_steps=1000000000".to_string(),
            "100000000".to_string(),
        ),
        (
            "params.leader_speed=1e-9".to_string(),
            "100000000".to_string(),
        ),
    ] {
        let (s, took) = build("ch2-open", &[&set]);
        let e = s.expect_err(&set);
        assert!(e.contains(&cap) && e.contains("cap"), "{set}: {e}");
        eprintln!("{set}: refused in {took:?}");
    }
    let turns: Vec<String> = (0..10_001)
        .map(|_| "{ angle = 1.0, length = 0.1 }".into())
        .collect();
    let set = format!("corridor.turns=[{}]", turns.join(", "));
    let (s, _) = build("ch2-open", &[&set]);
    let e = s.expect_err("10,001 turns");
    assert!(e.contains("corridor.turns") && e.contains("10000"), "{e}");
}
