//! The gradient controller of the thesis's reference \[2\] as a flock, on the real engine:
//! four gradient followers and the bounded leader (`--controller gradient`) through a
//! straight corridor and round a 90-degree corner, in both update orders. Every state keeps
//! every pair `D_c` apart and every agent `D_o` from the walls, and every link active at
//! both ends stays within `D_n` with its line of sight clear by `D_l` after the step: the
//! four conditions (3.33) the input bounds promise.

use tether_common::geometry::min_clearance;
use tether_common::{AgentId, ControllerKind, Mode, RunPlan, UpdateMode, Vec2};
use tether_world::flock::InProcess;
use tether_world::outcome::Outcome;
use tether_world::outcome::RunEnd;
use tether_world::report::{Memory, StepRecord};
use tether_world::scenario::{load, parse_override, Scenario, Source};
use tether_world::sensing::Sensors;
use tether_world::simulation::World;

const MODES: [UpdateMode; 2] = [UpdateMode::Sequential, UpdateMode::Simultaneous];

/// `fig3-12` (a walled corridor, single file at spacing `D_r` behind the leader, wall
/// circles of radius 0.05 at spacing 0.08) with `sets` as `--set` overrides.
fn scenario(sets: &[&str]) -> Scenario {
    let overrides: Vec<_> = sets
        .iter()
        .map(|s| parse_override(s).unwrap_or_else(|e| panic!("--set {s}: {e}")))
        .collect();
    load(&Source::from_arg("fig3-12"), &overrides)
        .unwrap_or_else(|e| panic!("fig3-12 with {sets:?}: {e}"))
}

/// Runs the gradient flock of `scenario` in-process to its end, checks every step, and
/// returns how it ended and the final positions.
fn run(scenario: &Scenario, mode: UpdateMode) -> (RunEnd, Vec<Vec2>) {
    let plan = RunPlan {
        update: mode,
        mode: Mode::Inprocess,
        controller: ControllerKind::Gradient,
        ..RunPlan::default()
    };
    let mut flock = InProcess::new(&scenario.briefing(&plan, None)).expect("the gradient flock");
    let mut memory = Memory::default();
    let end = World::new(scenario, mode).run(&mut flock, &mut memory, &|| false);
    let mut links = 0;
    for (k, record) in memory.steps.iter().enumerate() {
        check_state(scenario, mode, record);
        if let Some(next) = memory.steps.get(k + 1) {
            links += check_links(scenario, mode, record, next);
        }
    }
    assert!(
        links >= memory.steps.len(),
        "{mode:?}: only {links} links checked over {} steps",
        memory.steps.len()
    );
    let last = memory.steps.last().expect("a final state");
    (end, positions(last))
}

fn positions(record: &StepRecord) -> Vec<Vec2> {
    record.agents.iter().map(|a| a.position).collect()
}

/// Every pair `D_c` apart, every agent `D_o` from every wall circle.
fn check_state(scenario: &Scenario, mode: UpdateMode, record: &StepRecord) {
    let p = &scenario.params;
    let x = positions(record);
    let step = record.step;
    for a in 0..x.len() {
        for c in &scenario.obstacles {
            let gap = (x[a] - c.center).norm() - c.radius;
            assert!(
                gap >= p.d_o,
                "{mode:?} step {step}: agent {} {gap} < D_o",
                a + 1
            );
        }
        for b in a + 1..x.len() {
            let gap = (x[a] - x[b]).norm();
            assert!(
                gap >= p.d_c,
                "{mode:?} step {step}: {}-{} {gap} < D_c",
                a + 1,
                b + 1
            );
        }
    }
}

/// Every link active at both ends of the decisions of `record` stays within `D_n`, its line
/// of sight clear by `D_l`, at `next`. A follower's active links are its weights; the
/// leader's are every agent it senses within `D_n` when it decides (after the followers'
/// moves in sequential order). Returns how many links it checked.
fn check_links(
    scenario: &Scenario,
    mode: UpdateMode,
    record: &StepRecord,
    next: &StepRecord,
) -> usize {
    let p = &scenario.params;
    let n = record.agents.len();
    let leader = n - 1;
    let (x, after) = (positions(record), positions(next));
    let mut seen_by_leader = x.clone();
    if mode == UpdateMode::Sequential {
        seen_by_leader[..leader].copy_from_slice(&after[..leader]);
    }
    let sensors = Sensors::new(p, &scenario.obstacles);
    let active = |a: usize| -> Vec<usize> {
        if a == leader {
            (0..leader)
                .filter(|&b| {
                    let (l, f) = (seen_by_leader[leader], seen_by_leader[b]);
                    sensors.sees_agent(l, f) && (f - l).norm() <= p.d_n
                })
                .collect()
        } else {
            let d = record.agents[a].decision.as_ref().expect("a decision");
            d.weights
                .iter()
                .map(|&(id, _): &(AgentId, f64)| id as usize - 1)
                .collect()
        }
    };
    let step = record.step;
    let mut checked = 0;
    for a in 0..n {
        for b in active(a) {
            if !active(b).contains(&a) {
                continue;
            }
            checked += 1;
            let len = (after[a] - after[b]).norm();
            assert!(
                len <= p.d_n,
                "{mode:?} step {step}: link {}-{} {len} > D_n",
                a + 1,
                b + 1
            );
            let clear = min_clearance(after[a], after[b], &scenario.obstacles).map_or(1.0, |c| c.1);
            assert!(
                clear >= p.d_l,
                "{mode:?} step {step}: link {}-{} line of sight {clear} < D_l",
                a + 1,
                b + 1
            );
        }
    }
    checked
}

/// Straight through a corridor 0.5 m wide and 3 m long (leader at 0.05 m per step, starting
/// 0.3 m before the entrance): safe at every step, and the whole flock gets through in
/// both orders.
#[test]
fn a_gradient_flock_threads_a_straight_corridor_safely() {
    let s = scenario(&[
        "params.leader_speed=0.05",
        "corridor.first_length=3.0",
        "leader.start_before=0.3",
        "leader.target_beyond=5.0",
    ]);
    for mode in MODES {
        let (end, last) = run(&s, mode);
        assert_eq!(
            end.outcome,
            Outcome::Reached,
            "{mode:?}: {end:?}, final {last:?}"
        );
        let exit = s.centre_line.last().expect("a centre line").x;
        assert!(last.iter().all(|x| x.x > exit), "{mode:?}: {last:?}");
    }
}

/// The same round a 90-degree turn (leader at 0.025 m per step): safety at every step in
/// both orders. Simultaneously, the flock rounds the corner and leaves the corridor. In
/// sequential order it deadlocks (known, not asserted): the link 2-3 wraps the inner corner
/// with its line of sight at exactly `D_l` and 2 pinned at `D_o` against the outer wall, and
/// `-grad U` points into those active limits, so (3.34) cuts every step to 0 (fallback).
#[test]
fn a_gradient_flock_rounds_a_corner_safely() {
    let s = scenario(&[
        "params.leader_speed=0.025",
        "corridor.first_length=1.7",
        "corridor.turns=[{ angle = 90.0, length = 2.5 }]",
        "leader.target_beyond=2.5",
        "run.max_steps=1500",
    ]);
    for mode in MODES {
        let (end, last) = run(&s, mode);
        eprintln!(
            "corner, {mode:?}: {} at step {}",
            end.outcome.as_str(),
            end.steps
        );
        assert!(
            !matches!(end.outcome, Outcome::Collision | Outcome::Disconnected),
            "{mode:?}: {end:?}"
        );
        if mode == UpdateMode::Simultaneous {
            assert_eq!(end.outcome, Outcome::Reached, "{end:?}, final {last:?}");
            let exit = s.centre_line.last().expect("a centre line").y;
            assert!(last.iter().all(|x| x.y > exit), "final {last:?}");
        }
    }
}
