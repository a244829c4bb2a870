//! The option `leader_wait`: the leader holds its step while it would stretch one of its
//! links past `D_n - margin`, and resumes once the link is short enough again.

use tether_common::{Controller, Params, SensedAgent, SolveStatus, Vec2, View};
use tether_leader::Leader;

fn view(at: Vec2, others: &[(u32, Vec2)]) -> View {
    View {
        own_position: Some(at),
        agents: others
            .iter()
            .map(|&(id, offset)| SensedAgent { id, offset })
            .collect(),
        ..View::default()
    }
}

#[test]
fn the_waiting_leader_holds_while_a_link_would_pass_its_limit_and_resumes() {
    let p = Params {
        leader_wait: true,
        leader_wait_margin: 0.02,
        ..Params::default()
    };
    let path = vec![Vec2::new(0.0, 0.0), Vec2::new(5.0, 0.0)];
    let mut leader = Leader::new(path.clone(), 0.05).waiting_for(&p);
    let x = Vec2::zeros();
    // a follower 0.95 m behind: the step would make it 1.00 > 0.98 -> hold
    let d = leader.decide(&view(x, &[(4, Vec2::new(-0.95, 0.0))]));
    assert_eq!((d.status, d.input), (SolveStatus::Waiting, Vec2::zeros()));
    // still held the next step, with the follower no closer
    let d = leader.decide(&view(x, &[(4, Vec2::new(-0.96, 0.0))]));
    assert_eq!(d.status, SolveStatus::Waiting);
    // the follower caught up: 0.90 -> 0.95 <= 0.98, the leader moves at its speed again
    let d = leader.decide(&view(x, &[(4, Vec2::new(-0.90, 0.0))]));
    assert_eq!(d.status, SolveStatus::Path);
    assert!((d.input - Vec2::new(0.05, 0.0)).norm() < 1e-12);
    // an agent beyond D_n is not a link; one ahead of it gets nearer: no hold
    let d = leader.decide(&view(
        x,
        &[(3, Vec2::new(-1.2, 0.0)), (2, Vec2::new(0.99, 0.0))],
    ));
    assert_eq!(d.status, SolveStatus::Path);
    // without the option, the same view does not hold it
    let mut plain = Leader::new(path, 0.05).waiting_for(&Params::default());
    let d = plain.decide(&view(x, &[(4, Vec2::new(-0.95, 0.0))]));
    assert_eq!(d.status, SolveStatus::Path);
}

#[test]
fn a_held_step_keeps_the_waypoint_it_heads_for() {
    let p = Params {
        leader_wait: true,
        ..Params::default()
    };
    // right before a corner: a held step must not skip the corner waypoint
    let path = vec![
        Vec2::new(0.0, 0.0),
        Vec2::new(1.0, 0.0),
        Vec2::new(1.0, 1.0),
    ];
    let mut leader = Leader::new(path, 0.05).waiting_for(&p);
    let x = Vec2::new(0.98, 0.0);
    let d = leader.decide(&view(x, &[(4, Vec2::new(-0.97, 0.0))]));
    assert_eq!(d.status, SolveStatus::Waiting);
    let d = leader.decide(&view(x, &[(4, Vec2::new(-0.5, 0.0))]));
    // 0.02 m to the corner, then 0.03 m up the next leg
    assert!(
        (x + d.input - Vec2::new(1.0, 0.03)).norm() < 1e-12,
        "{:?}",
        d.input
    );
}
