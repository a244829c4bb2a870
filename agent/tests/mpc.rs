//! The MPC step against a dense brute-force search of the same problem, and its fallback.

use tether_agent::mpc::{Limits, Motion, Mpc, Problem, Stage};
use tether_agent::potential::Link;
use tether_agent::{Follower, SolverSettings};
use tether_common::{Circle, Controller, Params, SensedAgent, SolveStatus, UpdateMode, Vec2, View};
use tether_tests::Rng;

/// The best input on a grid over the box, refined twice around the best point, among the
/// inputs that keep to the same safe set.
fn brute_force(problem: &Problem, limits: &Limits, max_step: f64) -> (Vec2, f64) {
    brute_force_near(problem, limits, Vec2::zeros(), max_step, max_step)
}

/// The same search over the square of half-width `half` around `centre`.
fn brute_force_near(
    problem: &Problem,
    limits: &Limits,
    centre: Vec2,
    half: f64,
    max_step: f64,
) -> (Vec2, f64) {
    let mut best = (centre, problem.cost(&[centre]).0);
    let (mut centre, mut half, n) = (centre, half, 200);
    for _ in 0..3 {
        for i in 0..=n {
            for j in 0..=n {
                let u = centre
                    + Vec2::new(
                        -half + 2.0 * half * i as f64 / n as f64,
                        -half + 2.0 * half * j as f64 / n as f64,
                    );
                if u.amax() > max_step || limits.violation(&[u]) > 0.0 {
                    continue;
                }
                let c = problem.cost(&[u]).0;
                if c < best.1 {
                    best = (u, c);
                }
            }
        }
        centre = best.0;
        half *= 4.0 / n as f64;
    }
    best
}

/// One random instance's surroundings: `1 + case % 3` links, a non-neighbour on even cases,
/// an obstacle on cases 2 and 3 mod 4; the agents are the links and the non-neighbour.
fn random_surroundings(
    case: usize,
    rng: &mut Rng,
) -> (Vec<Link>, Vec<Vec2>, Vec<Circle>, Vec<Vec2>) {
    let links: Vec<Link> = (0..1 + case % 3)
        .map(|k| Link {
            id: k as u32 + 2,
            position: Vec2::from(rng.polar(0.45, 0.95)),
            weight: rng.uniform(0.2, 2.0),
        })
        .collect();
    let others = if case.is_multiple_of(2) {
        vec![Vec2::from(rng.polar(1.1, 1.9))]
    } else {
        vec![]
    };
    let obstacles: Vec<Circle> = if case % 4 >= 2 {
        let c = Vec2::from(rng.polar(0.3, 0.6));
        vec![Circle {
            center: c,
            radius: 0.05,
        }]
    } else {
        vec![]
    };
    let agents: Vec<Vec2> = links
        .iter()
        .map(|l| l.position)
        .chain(others.iter().copied())
        .collect();
    (links, others, obstacles, agents)
}

/// A horizon-1 point-mass problem in simultaneous updates.
fn one_stage<'a>(
    params: &'a Params,
    obstacles: &'a [Circle],
    links: Vec<Link>,
    others: Vec<Vec2>,
    agents: Vec<Vec2>,
) -> Problem<'a> {
    Problem {
        params,
        update: UpdateMode::Simultaneous,
        obstacles,
        stages: vec![Stage {
            links,
            others,
            agents,
            yields: Vec::new(),
            link_velocities: Vec::new(),
            link_moves: Vec::new(),
        }],
        cohesion: 0.1,
        motion: Motion::single(),
    }
}

#[test]
fn scp_matches_brute_force_on_small_instances() {
    let params = Params::default();
    let settings = SolverSettings::default();
    let mut rng = Rng::seeded(0x9e37_79b9_7f4a_7c15);
    let (mut compared, mut global) = (0, 0);
    for case in 0..40 {
        let (links, others, obstacles, agents) = random_surroundings(case, &mut rng);
        // Only instances whose starting point is safe compare like with like.
        let problem = one_stage(&params, &obstacles, links, others, agents);
        let limits = Limits::new(&problem, &settings);
        if limits.violation(&[Vec2::zeros()]) > 0.0 {
            continue;
        }
        let solution = Mpc::new(settings.clone()).solve(&problem);
        let (grid_u, grid_cost) = brute_force(&problem, &limits, settings.max_step);
        assert!(
            matches!(solution.status, SolveStatus::Solved),
            "case {case}: {:?}",
            solution.status
        );
        assert!(
            solution.violation <= 0.0,
            "case {case}: unsafe input {:?}",
            solution.inputs[0]
        );
        let tol = 1e-6 + 1e-4 * grid_cost.abs();
        // SCP is a local method and the cost is nonconvex: it must reach a local minimum
        // (nothing better on a fine grid around it) and, on most instances, the global one.
        let (local_u, local_cost) = brute_force_near(
            &problem,
            &limits,
            solution.inputs[0],
            0.02,
            settings.max_step,
        );
        assert!(
            solution.cost <= local_cost + tol,
            "case {case}: SCP {:?} cost {} is not a local minimum: {local_u:?} has {local_cost}",
            solution.inputs[0],
            solution.cost
        );
        if solution.cost <= grid_cost + tol {
            global += 1;
        } else {
            eprintln!("case {case}: a local minimum, cost {} against the grid's {grid_cost} at {grid_u:?}", solution.cost);
        }
        compared += 1;
    }
    eprintln!("{global} of {compared} instances at the global minimum");
    assert!(compared >= 30, "only {compared} instances compared");
    assert!(
        global * 10 >= compared * 9,
        "global minimum on only {global} of {compared} instances"
    );
}

#[test]
fn the_trust_region_rules_lose_no_cost_against_the_plain_scp() {
    // growth share, fit, decrease floor and forecast floor (issue 34) against the SCP
    // without them (all 0)
    let params = Params::default();
    let rules = SolverSettings::default();
    let plain = SolverSettings {
        trust_growth_share: 0.0,
        trust_fit: 0.0,
        decrease_floor: 0.0,
        forecast_floor: 0.0,
        ..rules.clone()
    };
    let mut rng = Rng::seeded(0x51_7cc1_b727_220a);
    let (mut compared, mut fewer) = (0, 0);
    for case in 0..60 {
        let (links, others, obstacles, agents) = random_surroundings(case, &mut rng);
        let problem = one_stage(&params, &obstacles, links, others, agents);
        if Limits::new(&problem, &rules).violation(&[Vec2::zeros()]) > 0.0 {
            continue;
        }
        let with = Mpc::new(rules.clone()).solve(&problem);
        let without = Mpc::new(plain.clone()).solve(&problem);
        assert!(
            with.cost <= without.cost + 1e-8,
            "case {case}: J {} with the rules against {} without",
            with.cost,
            without.cost
        );
        assert!(
            with.violation <= 0.0,
            "case {case}: unsafe {:?}",
            with.inputs
        );
        fewer += usize::from(with.solver_iterations < without.solver_iterations);
        compared += 1;
    }
    eprintln!("{fewer} of {compared} instances took fewer Clarabel iterations with the rules");
    assert!(compared >= 40, "only {compared} instances compared");
}

#[test]
fn an_infeasible_start_gives_the_least_violating_input_as_fallback() {
    let params = Params::default();
    let settings = SolverSettings::default();
    // The neighbour is already beyond D_n: no input keeps the link limit at u = 0, and the
    // only way to reduce the violation is towards it.
    let far = Vec2::new(1.1, 0.0);
    let problem = Problem {
        params: &params,
        update: UpdateMode::Simultaneous,
        obstacles: &[],
        stages: vec![Stage {
            links: vec![Link {
                id: 2,
                position: far,
                weight: 1.0,
            }],
            others: vec![],
            agents: vec![far],
            yields: Vec::new(),
            link_velocities: Vec::new(),
            link_moves: Vec::new(),
        }],
        cohesion: 0.1,
        motion: Motion::single(),
    };
    let s = Mpc::new(settings).solve(&problem);
    assert_eq!(s.status, SolveStatus::Fallback);
    let before = Limits::new(&problem, &SolverSettings::default()).violation(&[Vec2::zeros()]);
    assert!(
        s.violation < before,
        "violation {} not below {before}",
        s.violation
    );
    assert!(
        s.inputs[0].x > 0.05,
        "moves towards the neighbour: {:?}",
        s.inputs[0]
    );
}

#[test]
fn the_follower_keeps_every_hard_limit_and_reports_its_links() {
    let params = Params::default();
    let mut f = Follower::new(
        1,
        params.clone(),
        UpdateMode::Simultaneous,
        SolverSettings::default(),
    );
    assert_eq!(f.id(), 1);
    // A neighbour ahead at 0.9, another 0.4 to the side, a wall circle below.
    let view = View {
        step: 0,
        agent: 1,
        agents: vec![
            SensedAgent {
                id: 2,
                offset: Vec2::new(0.9, 0.0),
            },
            SensedAgent {
                id: 3,
                offset: Vec2::new(0.0, 0.5),
            },
        ],
        obstacles: vec![Circle::new(0.2, -0.2, 0.05)],
        ..View::default()
    };
    let d = f.decide(&view);
    assert_eq!(d.status, SolveStatus::Solved);
    assert_eq!(
        d.weights.iter().map(|w| w.0).collect::<Vec<_>>(),
        vec![2, 3]
    );
    assert!(
        (d.weights.iter().map(|w| w.1).sum::<f64>() - 2.0).abs() < 1e-12,
        "(2.20)"
    );
    let y = d.input;
    assert!((y - Vec2::new(0.9, 0.0)).norm() <= params.d_n, "link limit");
    assert!(
        (y - Vec2::new(0.0, 0.5)).norm() >= params.d_c / 2.0,
        "collision limit"
    );
    assert!(
        (y - Vec2::new(0.2, -0.2)).norm() - 0.05 >= params.d_o,
        "obstacle limit"
    );
    assert!(
        y.x > 0.0,
        "the neighbour beyond D_r pulls it forward: {y:?}"
    );
    assert!(d.scp_iterations >= 1 && d.solver_iterations >= 1);
    // Same state and view, same decision (determinism).
    let mut g = Follower::new(
        1,
        params,
        UpdateMode::Simultaneous,
        SolverSettings::default(),
    );
    let e = g.decide(&view);
    assert_eq!(
        (d.input, d.status, d.weights),
        (e.input, e.status, e.weights)
    );
}

#[test]
fn a_yielding_follower_keeps_eps_c_more_but_never_past_where_it_stands() {
    let params = Params::default();
    let settings = SolverSettings::default();
    let (near, far) = (Vec2::new(0.35, 0.0), Vec2::new(-0.6, 0.0));
    let problem = |yields: Vec<bool>| Problem {
        params: &params,
        update: UpdateMode::Simultaneous,
        obstacles: &[],
        stages: vec![Stage {
            links: vec![],
            others: vec![],
            agents: vec![near, far],
            yields,
            link_velocities: Vec::new(),
            link_moves: Vec::new(),
        }],
        cohesion: 0.1,
        motion: Motion::single(),
    };
    let plain = Limits::new(&problem(Vec::new()), &settings);
    let yielding = Limits::new(&problem(vec![true, true]), &settings);
    let backoff = settings.constraint_backoff;
    // the buffered-Voronoi half-planes n . y >= n . x/2 + D_c/2 (+ back-off)
    let bounds = |l: &Limits| l.half_planes.iter().map(|h| h.bound).collect::<Vec<_>>();
    let (a, b) = (bounds(&plain), bounds(&yielding));
    assert!((a[0] - (-0.175 + 0.15 + backoff)).abs() < 1e-12, "{a:?}");
    assert!((a[1] - (-0.3 + 0.15 + backoff)).abs() < 1e-12, "{a:?}");
    // the near one: eps_c more would put the agent's own place out of bounds, so it stops
    // there (bound 0: it may not come nearer); the far one: eps_c more
    assert_eq!(b[0], 0.0);
    assert!((b[1] - (a[1] + params.eps_c)).abs() < 1e-12, "{b:?}");
    assert!(yielding.violation(&[Vec2::zeros()]) <= 0.0);
}
