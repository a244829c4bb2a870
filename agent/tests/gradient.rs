//! The gradient controller of [2] (`tether_agent::Gradient`) and the bounded leader
//! (`tether_leader::BoundedLeader`) on hand-made views: the pull towards a neighbour within
//! `u_max`, a blocked descent, the follower's neighbour rules, and the leader cut by its
//! links. The bounds on random trials are in `gradient_bounds.rs`; the flock in a corridor
//! runs on the world's engine (`world/tests/gradient_flock.rs`).

use tether_agent::gradient::bounds;
use tether_agent::{Follower, Gradient, SolverSettings};
use tether_common::{
    AgentId, Circle, Controller, Params, SensedAgent, SolveStatus, UpdateMode, Vec2, View,
};
use tether_leader::BoundedLeader;
use tether_tests::Rng;

const MODES: [UpdateMode; 2] = [UpdateMode::Sequential, UpdateMode::Simultaneous];

fn sensed(id: AgentId, x: f64, y: f64) -> SensedAgent {
    SensedAgent {
        id,
        offset: Vec2::new(x, y),
    }
}

fn view(agent: AgentId, agents: Vec<SensedAgent>, obstacles: Vec<Circle>) -> View {
    View {
        agent,
        agents,
        obstacles,
        ..View::default()
    }
}

#[test]
fn gradient_moves_towards_a_far_neighbour_within_u_max() {
    for mode in MODES {
        let mut g = Gradient::new(1, Params::default(), mode);
        let d = g.decide(&view(1, vec![sensed(2, 0.95, 0.1)], vec![]));
        assert_eq!(d.status, SolveStatus::Solved);
        assert!(
            d.input.dot(&Vec2::new(0.95, 0.1)) > 0.0,
            "{mode:?}: {:?}",
            d.input
        );
        // Far from D_r the quartic pull exceeds u_max: the step is cut to it.
        assert!((d.input.norm() - g.u_max()).abs() < 1e-12, "{:?}", d.input);
        assert_eq!((d.scp_iterations, d.solver_iterations), (0, 0));
        assert_eq!(d.weights, vec![(2, 1.0)]);
        assert!(d.inactive_links.is_empty());
        assert!(d.solve_us >= 0.0);
        let b = g.last_bounds().unwrap();
        assert!(b.con > 0.0 && b.col > 0.3 && b.obs.is_infinite() && b.los.is_infinite());
        // Near D_r the pull is weak: the step is the gradient itself, (3.34).
        let d = g.decide(&view(1, vec![sensed(2, 0.75, 0.0)], vec![]));
        let pull = 9.77 * 4.0 * 0.05f64.powi(3);
        assert!(
            (d.input - Vec2::new(pull, 0.0)).norm() < 1e-12,
            "{:?}",
            d.input
        );
        // At D_r nothing pulls: no move, and that is not a deadlock.
        let d = g.decide(&view(1, vec![sensed(2, 0.7, 0.0)], vec![]));
        assert!(d.input.norm() < 1e-15);
        assert_eq!(d.status, SolveStatus::Solved);
    }
}

#[test]
fn gradient_is_blocked_when_the_descent_leaves_no_safe_step() {
    // Two neighbours at exactly D_n on either side cancel their pulls; a non-neighbour
    // pulls sideways (f4), where both links would grow beyond D_n.
    let p = Params::default();
    for mode in MODES {
        let mut g = Gradient::new(1, p.clone(), mode);
        let agents = vec![
            sensed(2, 1.0, 0.0),
            sensed(3, -1.0, 0.0),
            sensed(4, 0.0, 1.5),
        ];
        let d = g.decide(&view(1, agents, vec![]));
        assert_eq!(d.status, SolveStatus::Fallback, "{mode:?}: {d:?}");
        assert_eq!(d.input, Vec2::zeros());
        let b = g.last_bounds().unwrap();
        assert_eq!(b.con, 0.0);
        assert!((b.direction - Vec2::new(0.0, 1.0)).norm() < 1e-12);
    }
}

/// The gradient controller keeps the neighbour sets, triplet rules and weights of the
/// follower: the same views give the same `inactive_links` and `weights`.
#[test]
fn gradient_keeps_the_followers_neighbours_triplets_and_weights() {
    let p = Params::default();
    let mut g = Gradient::new(1, p.clone(), UpdateMode::Simultaneous);
    let mut f = Follower::new(1, p, UpdateMode::Simultaneous, SolverSettings::default());
    // 2 sits almost on the line to 3: rule 1 drops 1-3. 4 moves away step after step.
    let mut views = Vec::new();
    for k in 0..4 {
        let x4 = -0.6 - 0.05 * k as f64;
        views.push(view(
            1,
            vec![
                sensed(2, 0.45, 0.05),
                sensed(3, 0.9, 0.0),
                sensed(4, x4, 0.3),
                sensed(5, 0.0, 1.5),
            ],
            vec![Circle::new(0.0, -0.5, 0.05)],
        ));
    }
    for v in &views {
        let (dg, df) = (g.decide(v), f.decide(v));
        assert_eq!(dg.inactive_links, vec![3]);
        assert_eq!(dg.inactive_links, df.inactive_links);
        assert_eq!(dg.weights, df.weights);
    }
    let w: Vec<(AgentId, f64)> = g.decide(&views[3]).weights;
    assert!(w.iter().find(|(id, _)| *id == 4).unwrap().1 > 1.0, "{w:?}");
}

fn leader_view(position: Vec2, agents: Vec<SensedAgent>, obstacles: Vec<Circle>) -> View {
    View {
        agent: 5,
        agents,
        obstacles,
        own_position: Some(position),
        ..View::default()
    }
}

#[test]
fn bounded_leader_is_cut_when_a_follower_is_near_d_n_behind() {
    let p = Params::default();
    let path = vec![Vec2::zeros(), Vec2::new(10.0, 0.0)];
    for (mode, allowed) in [
        // Simultaneous: its half of the link, the disk of radius D_n/2 about the midpoint.
        (UpdateMode::Simultaneous, 0.01),
        // Sequential: the follower's position is final, the link may reach D_n.
        (UpdateMode::Sequential, 0.02),
    ] {
        let mut l = BoundedLeader::new(path.clone(), 0.05, p.clone(), mode);
        let free = l.decide(&leader_view(Vec2::zeros(), vec![], vec![]));
        assert_eq!(
            (free.input, free.status),
            (Vec2::new(0.05, 0.0), SolveStatus::Path)
        );
        let cut = l.decide(&leader_view(
            Vec2::zeros(),
            vec![sensed(4, -0.98, 0.0)],
            vec![],
        ));
        assert_eq!(cut.status, SolveStatus::Path);
        assert!(
            (cut.input - Vec2::new(allowed, 0.0)).norm() < 1e-8,
            "{mode:?}: {:?}",
            cut.input
        );
        assert!((l.last_bounds().unwrap().con - allowed).abs() < 1e-8);
        // A follower at D_n straight behind, in simultaneous mode, leaves no step forward.
        if mode == UpdateMode::Simultaneous {
            let stuck = l.decide(&leader_view(
                Vec2::zeros(),
                vec![sensed(4, -1.0, 0.0)],
                vec![],
            ));
            assert_eq!(
                (stuck.input, stuck.status),
                (Vec2::zeros(), SolveStatus::Fallback)
            );
        }
    }
}

#[test]
fn a_cut_bounded_leader_does_not_skip_its_corner() {
    let p = Params::default();
    let path = vec![Vec2::zeros(), Vec2::new(0.03, 0.0), Vec2::new(0.03, 1.0)];
    let mut l = BoundedLeader::new(path, 0.05, p, UpdateMode::Simultaneous);
    let cut = l.decide(&leader_view(
        Vec2::zeros(),
        vec![sensed(4, -0.98, 0.0)],
        vec![],
    ));
    assert!(cut.input.norm() < 0.02, "{:?}", cut.input);
    let at = cut.input;
    // Free again: it goes to the corner first, then up, 0.05 along the path in all.
    let next = l.decide(&leader_view(at, vec![], vec![]));
    let corner = Vec2::new(0.03, 0.0);
    let rest = 0.05 - (corner - at).norm();
    let expect = corner + Vec2::new(0.0, rest) - at;
    assert!(
        (next.input - expect).norm() < 1e-12,
        "{:?} vs {expect:?}",
        next.input
    );
}

#[test]
fn bounded_leader_never_exceeds_its_path_speed() {
    let p = Params::default();
    let mut rng = Rng::seeded(0x5eed_0007);
    for mode in MODES {
        for speed in [0.025, 0.05, 0.1] {
            let path = vec![
                Vec2::zeros(),
                Vec2::new(1.0, 0.0),
                Vec2::new(1.0, 1.0),
                Vec2::new(3.0, 1.0),
            ];
            let mut l = BoundedLeader::new(path, speed, p.clone(), mode);
            let mut x = Vec2::new(-0.05, 0.0);
            for _ in 0..300 {
                let agents = (0..rng.below(4))
                    .map(|k| SensedAgent {
                        id: k as AgentId + 1,
                        offset: Vec2::from(rng.polar(p.d_c, p.d_s)),
                    })
                    .collect();
                let circles = vec![Circle {
                    center: Vec2::from(rng.polar(0.3, 1.5)),
                    radius: 0.05,
                }];
                let d = l.decide(&leader_view(x, agents, circles));
                let norm = d.input.norm();
                assert!(norm <= speed + 1e-15, "{mode:?} {speed}: {norm}");
                assert!(
                    norm <= bounds::u_max(&p) + 1e-15,
                    "{mode:?} {speed}: {norm}"
                );
                x += d.input;
            }
            assert!(
                x.x > 0.5,
                "{mode:?} {speed}: the leader made no progress: {x:?}"
            );
        }
    }
}
