//! Tests of the disconnection diagnosis on constructed configurations.

use super::*;
use crate::report::AgentStep;
use crate::truth::GroundTruth;

const BACKOFF: f64 = 1e-6;

fn params(agents: usize) -> Params {
    Params {
        agents,
        ..Params::default()
    }
}

pub(crate) fn decision(weights: &[AgentId]) -> Decision {
    Decision {
        input: Vec2::zeros(),
        status: SolveStatus::Solved,
        scp_iterations: 1,
        solver_iterations: 1,
        solve_us: 0.0,
        inactive_links: Vec::new(),
        weights: weights.iter().map(|&j| (j, 1.0)).collect(),
    }
}

/// The record of a state where every agent is present, each follower's decision naming
/// the active links `links[i]` (the leader, last, moves along its path).
pub(crate) fn record(
    step: u64,
    p: &Params,
    obstacles: &[Circle],
    xs: &[Vec2],
    links: &[&[AgentId]],
) -> StepRecord {
    let n = xs.len();
    StepRecord {
        step,
        agents: xs
            .iter()
            .enumerate()
            .map(|(i, &x)| {
                let leader = i + 1 == n;
                let mut d = decision(links.get(i).copied().unwrap_or(&[]));
                d.status = if leader {
                    SolveStatus::Path
                } else {
                    SolveStatus::Solved
                };
                AgentStep {
                    id: i as AgentId + 1,
                    position: x,
                    input: Vec2::zeros(),
                    body: None,
                    status: d.status,
                    decision: Some(d),
                    fault: None,
                }
            })
            .collect(),
        truth: GroundTruth::measure(p, obstacles, xs),
        last: false,
        timing: None,
        pacing: Vec::new(),
    }
}

fn ctx<'a>(p: &'a Params, obstacles: &'a [Circle], solver: &'a SolverSettings) -> Context<'a> {
    Context {
        params: p,
        obstacles,
        update: UpdateMode::Simultaneous,
        solver,
    }
}

pub(crate) fn v(x: f64, y: f64) -> Vec2 {
    Vec2::new(x, y)
}

#[test]
fn the_leader_walking_away_breaks_its_link_past_d_n_with_the_follower_held_by_d_n() {
    let p = params(3);
    let solver = SolverSettings::default();
    let before = [v(0.0, 0.0), v(0.9, 0.0), v(1.8, 0.0)];
    // follower 2 stops exactly on its link ball round the leader's old position
    let x2 = 1.8 - (1.0 - BACKOFF) + 1e-9;
    let after = [v(0.0, 0.0), v(x2, 0.0), v(2.0, 0.0)];
    let r0 = record(90, &p, &[], &before, &[&[2], &[1, 3]]);
    let r1 = record(91, &p, &[], &after, &[]);
    let d = diagnose(&ctx(&p, &[], &solver), 3, Some(&r0), &r1).expect("split");
    assert_eq!(d.step, 91);
    assert_eq!(d.components, vec![vec![1, 2], vec![3]]);
    let link = d.link.as_ref().unwrap();
    assert_eq!(link.agents, [2, 3]);
    assert_eq!(link.crossed, Crossed::Dn);
    assert!((link.distance - (2.0 - x2)).abs() < 1e-12);
    assert_eq!(link.los_clearance, None);
    assert_eq!(d.agents.len(), 2);
    assert_eq!(
        (d.agents[0].id, d.agents[0].status, d.agents[0].binding),
        (2, SolveStatus::Solved, Binding::Dn)
    );
    assert_eq!(
        (d.agents[1].id, d.agents[1].status, d.agents[1].binding),
        (3, SolveStatus::Path, Binding::None)
    );
    // the shape of the shared record, keys in order
    let json = serde_json::to_string(&d).unwrap();
    assert!(
        json.starts_with(
            r#"{"step":91,"components":[[1,2],[3]],"link":{"agents":[2,3],"distance":"#
        ),
        "{json}"
    );
    assert!(
        json.ends_with(r#""los_clearance":null,"crossed":"d_n"},"agents":[{"id":2,"status":"solved","binding":"d_n"},{"id":3,"status":"path","binding":"none"}]}"#),
        "{json}"
    );
    // a connected state has no diagnosis
    assert!(diagnose(&ctx(&p, &[], &solver), 3, Some(&r0), &r0).is_none());
}

#[test]
fn a_follower_a_little_inside_its_limits_is_held_by_soft_terms_only() {
    let p = params(3);
    let solver = SolverSettings::default();
    let before = [v(0.0, 0.0), v(0.9, 0.0), v(1.8, 0.0)];
    let moved = [v(0.0, 0.0), v(0.85, 0.0), v(2.0, 0.0)];
    let m = Moved {
        before: &before,
        present: &[true; 3],
        after: &moved,
    };
    let b = binding(&ctx(&p, &[], &solver), &m, 2, &decision(&[1, 3]));
    assert_eq!(b, Binding::None);
}

#[test]
fn each_hard_limit_is_named_when_it_binds() {
    let p = params(3);
    let solver = SolverSettings::default();
    let c = ctx(&p, &[], &solver);
    // D_c (simultaneous: the buffered Voronoi half-plane at D_c/2 from the midpoint)
    let before = [v(0.0, 0.0), v(0.7, 0.0), v(1.6, 0.0)];
    let y = 0.35 - p.d_c / 2.0 - BACKOFF;
    let after = [v(y, 0.0), before[1], before[2]];
    let m = Moved {
        before: &before,
        present: &[true; 3],
        after: &after,
    };
    assert_eq!(binding(&c, &m, 1, &decision(&[2])), Binding::Dc);
    // in sequential mode the collision limit is the tangent at D_c from agent 2 itself,
    // which the same move keeps well clear of
    let seq = Context {
        update: UpdateMode::Sequential,
        ..c
    };
    assert_eq!(binding(&seq, &m, 1, &decision(&[2])), Binding::None);
    // D_o: an obstacle ahead, the agent (no active link) stops at r + D_o (+ back-off)
    // from its centre
    let wall = [Circle::new(0.4, -1.0, 0.1)];
    let c = ctx(&p, &wall, &solver);
    let before = [v(0.0, -1.0), v(-0.9, -1.0), v(-1.8, -1.0)];
    let stop = 0.4 - 0.1 - p.d_o - BACKOFF;
    let after = [v(stop, -1.0), before[1], before[2]];
    let m = Moved {
        before: &before,
        present: &[true; 3],
        after: &after,
    };
    assert_eq!(binding(&c, &m, 1, &decision(&[])), Binding::Do);
    // D_l: the link to agent 2 passes a circle; agent 1 moves up to the line-of-sight limit
    let post = [Circle::new(0.5, 0.2, 0.05)];
    let c = ctx(&p, &post, &solver);
    let before = [v(0.0, 0.0), v(0.9, 0.0), v(1.8, 0.0)];
    // a = unit from the centre to the segment's closest point: straight down, (0, -1);
    // a . y >= a . c + r + D_l + backoff  =>  y_y <= 0.2 - 0.05 - 0.05 - backoff
    let after = [v(0.0, 0.1 - BACKOFF), before[1], before[2]];
    let m = Moved {
        before: &before,
        present: &[true; 3],
        after: &after,
    };
    assert_eq!(binding(&c, &m, 1, &decision(&[2])), Binding::Dl);
    // without the link active the same move binds nothing
    assert_eq!(binding(&c, &m, 1, &decision(&[])), Binding::None);
}

#[test]
fn an_occluded_link_crosses_the_line_of_sight_and_the_farthest_past_its_limit_is_named() {
    let p = params(3);
    let solver = SolverSettings::default();
    let post = [Circle::new(0.45, 0.3, 0.05)];
    let before = [v(0.0, 0.0), v(0.9, 0.0), v(1.8, 0.0)];
    // 1 and 2 move up behind the circle: their line of sight cuts it (0.85 m apart)
    let after = [v(0.0, 0.3), v(0.85, 0.3), v(1.8, 0.0)];
    let r0 = record(4, &p, &post, &before, &[&[2], &[1, 3]]);
    let r1 = record(5, &p, &post, &after, &[]);
    let d = diagnose(&ctx(&p, &post, &solver), 3, Some(&r0), &r1).expect("split");
    assert_eq!(d.components, vec![vec![1], vec![2, 3]]);
    let link = d.link.unwrap();
    assert_eq!(link.agents, [1, 2]);
    assert_eq!(link.crossed, Crossed::LineOfSight);
    assert!(link.los_clearance.unwrap() < 0.0);
    // two broken links: the one farther past D_n is named
    let p = params(4);
    let before = [v(0.0, 0.0), v(0.9, 0.0), v(0.8, 0.5), v(1.8, 0.0)];
    let after = [v(-0.3, 0.0), v(0.9, 0.0), v(0.8, 0.5), v(1.8, 0.0)];
    let r0 = record(0, &p, &[], &before, &[]);
    let r1 = record(1, &p, &[], &after, &[]);
    let d = diagnose(&ctx(&p, &[], &solver), 4, Some(&r0), &r1).expect("split");
    assert_eq!(d.components, vec![vec![1], vec![2, 3, 4]]);
    let link = d.link.unwrap();
    assert_eq!(link.agents, [1, 3], "{link:?}");
}

#[test]
fn components_follow_the_present_agents() {
    let present = [true, false, true, true];
    let parts = components(&present, &[(2, 3)]);
    assert_eq!(parts, vec![vec![1], vec![3, 4]]);
}
