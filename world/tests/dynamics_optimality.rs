//! Per-step optimality of the MPC under each body (decision 14 in docs/decisions.md): the
//! problems a run dumps (`--dump-problems`) under `double` and `unicycle`, rebuilt with the
//! follower's model and sensed state, against a brute-force search over the model's controls
//! (a grid over the acceleration disc, or over the speed and turn-rate box, refined twice
//! around its best point). A control is feasible when its true displacement keeps every hard
//! limit with the keep-out limits taken at that displacement itself (the exact limits); its
//! value is the merit the SCP decreases: `J`, the unicycle's turn cost, and the double
//! integrator's soft momentum limits at their penalty.

use tether_agent::mpc::momentum::Momentum;
use tether_agent::mpc::{Limits, Problem};
use tether_agent::resolve::ProblemLine;
use tether_agent::SolverSettings;
use tether_common::dynamics::Model;
use tether_common::Vec2;
use tether_tests::{TempRun, WorldCmd};

/// The merit of the single-stage control `c` in `problem`, or `None` when its displacement
/// breaks a hard limit.
fn merit(problem: &Problem, s: &SolverSettings, c: Vec2) -> Option<f64> {
    let motion = &problem.motion;
    let controls = motion.admissible(&[c]);
    let inputs = motion.displacements(&controls);
    let ys = Problem::positions(&inputs);
    if Limits::at(problem, s, &ys).violation(&ys) > 0.0 {
        return None;
    }
    let momentum = Momentum::violation(problem, &inputs, s.constraint_backoff).max(0.0);
    Some(problem.cost(&inputs).0 + motion.control_cost(&controls) + s.soft_penalty * momentum)
}

/// The box of the model's controls: (centre, half-widths).
fn control_box(problem: &Problem) -> (Vec2, Vec2) {
    let b = problem.motion.dynamics.body;
    match problem.motion.dynamics.model {
        Model::Unicycle => (Vec2::zeros(), Vec2::new(b.max_speed, b.max_turn_rate)),
        _ => (Vec2::zeros(), Vec2::new(b.max_accel, b.max_accel)),
    }
}

/// The best control on an `n` by `n` grid over the box `half` about `centre`, refined
/// `rounds` times about its best point, with its merit.
fn search(
    problem: &Problem,
    s: &SolverSettings,
    centre: Vec2,
    half: Vec2,
    rounds: usize,
) -> Option<(Vec2, f64)> {
    let (outer_centre, outer_half) = control_box(problem);
    let inside = |c: Vec2| (0..2).all(|i| (c[i] - outer_centre[i]).abs() <= outer_half[i]);
    let mut best: Option<(Vec2, f64)> = None;
    let (mut centre, mut half, n) = (centre, half, 60);
    for _ in 0..rounds {
        for i in 0..=n {
            for j in 0..=n {
                let c = centre
                    + Vec2::new(
                        half.x * (2.0 * i as f64 / n as f64 - 1.0),
                        half.y * (2.0 * j as f64 / n as f64 - 1.0),
                    );
                if !inside(c) {
                    continue;
                }
                if let Some(m) = merit(problem, s, c) {
                    if best.is_none_or(|b| m < b.1) {
                        best = Some((c, m));
                    }
                }
            }
        }
        let b = best?;
        centre = b.0;
        half *= 4.0 / n as f64;
    }
    best
}

/// A fig3-14 run of 200 steps under `model` in `update` order with its problems dumped.
fn dumped(t: &TempRun, model: &str, update: &str) -> Vec<(ProblemLine, String)> {
    let out = t.join(format!("{model}-{update}"));
    WorldCmd::run("fig3-14")
        .set(&format!("dynamics={model}"))
        .set("run.max_steps=200")
        .arg("--dump-problems")
        .update(update)
        .inprocess()
        .quiet()
        .out(&out)
        .succeeds();
    let text = std::fs::read_to_string(out.join("problems.jsonl")).expect("problems.jsonl");
    text.lines()
        .map(|l| {
            let line: ProblemLine = serde_json::from_str(l).expect("a problem line");
            let v: serde_json::Value = serde_json::from_str(l).expect("json");
            (line, v["status"].as_str().unwrap_or("").to_string())
        })
        .collect()
}

/// What [`compare`] found.
#[derive(Debug, Default)]
struct Tally {
    compared: usize,
    /// Nothing better on a fine grid about the chosen control.
    local: usize,
    /// Nothing better on the whole grid.
    global: usize,
}

/// Compares every `every`-th solved problem of the dump; panics on a control that breaks a
/// hard limit.
fn compare(lines: &[(ProblemLine, String)], every: usize, what: &str) -> Tally {
    let s = SolverSettings::default();
    let mut tally = Tally::default();
    for (line, status) in lines.iter().step_by(every) {
        if status == "fallback" {
            continue;
        }
        let circles = line.circles();
        let problem = line.problem(&circles).expect("horizon 1");
        let chosen = Vec2::new(line.input[0], line.input[1]);
        let here = format!("{what}, step {} agent {}", line.step, line.agent);
        let Some(m) = merit(&problem, &s, chosen) else {
            panic!("{here}: the chosen control {chosen:?} breaks a hard limit");
        };
        let tol = 1e-6 + 1e-3 * m.abs();
        let (centre, half) = control_box(&problem);
        let local = search(&problem, &s, chosen, half * 0.1, 2).expect("the chosen is feasible");
        let grid = search(&problem, &s, centre, half, 3).expect("the chosen is feasible");
        tally.compared += 1;
        if m <= local.1 + tol {
            tally.local += 1;
        } else {
            eprintln!(
                "{here}: merit {m}, a local search {} at {:?}",
                local.1, local.0
            );
        }
        if m <= grid.1 + tol {
            tally.global += 1;
        } else {
            eprintln!("{here}: merit {m}, the grid {} at {:?}", grid.1, grid.0);
        }
    }
    tally
}

#[test]
fn each_body_s_steps_are_optimal_against_a_brute_force_search_of_its_dump() {
    let t = TempRun::new("dynamics-optimality");
    for model in ["double", "unicycle"] {
        for update in ["simultaneous", "sequential"] {
            let what = format!("{model} {update}");
            let lines = dumped(&t, model, update);
            let t = compare(&lines, 23, &what);
            eprintln!(
                "{what}: of {} problems, {} at a local minimum, {} at the grid's global one",
                t.compared, t.local, t.global
            );
            assert!(
                t.compared >= 25,
                "{what}: only {} problems compared",
                t.compared
            );
            assert!(
                t.local * 10 >= t.compared * 9,
                "{what}: a local minimum on only {} of {} problems",
                t.local,
                t.compared
            );
            assert!(
                t.global * 10 >= t.compared * 8,
                "{what}: the global minimum on only {} of {} problems",
                t.global,
                t.compared
            );
        }
    }
}
