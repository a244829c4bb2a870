//! Tests of the failure classes on constructed runs in the corridor of fig3-14: centre line
//! (0, 0) - (1, 0) - (1, 2.5) - (3.5, 2.5), `eta + r = 0.25`, `D_c = 0.3`.

use super::*;
use crate::scenario::{load, Source};
use crate::simulation::diagnosis::tests::{record, v};
use crate::simulation::diagnosis::{diagnose, Binding};
use tether_common::{SolverSettings, UpdateMode};

fn fig3_14() -> Scenario {
    load(&Source::Preset("fig3-14".into()), &[]).unwrap()
}

fn ctx<'a>(s: &'a Scenario, solver: &'a SolverSettings) -> Context<'a> {
    Context {
        params: &s.params,
        obstacles: &s.obstacles,
        update: UpdateMode::Simultaneous,
        solver,
    }
}

#[test]
fn places_follow_the_corridor() {
    let s = fig3_14();
    let c = Corridor::of(&s).unwrap();
    let cases = [
        (v(-1.0, 0.0), Place::BeforeMouth),
        (v(-0.3, 0.0), Place::Mouth),
        (v(0.2, 0.0), Place::Mouth),
        (v(-0.1, 0.6), Place::BeforeMouth),
        (v(0.35, 0.0), Place::Straight),
        (v(1.0, 0.1), Place::Corner),
        (v(1.0, 1.5), Place::Straight),
        (v(1.1, 2.4), Place::Corner),
        (v(3.0, 2.5), Place::Straight),
        (v(5.0, 2.5), Place::Straight),
    ];
    for (x, want) in cases {
        assert_eq!(c.place(x), want, "at {x}");
    }
    // no walls, no place
    let open = load(&Source::Preset("open-wide".into()), &[]).unwrap();
    assert!(Corridor::of(&open).is_none());
}

#[test]
fn the_leaders_link_breaking_at_a_corner_is_classed_leader_d_n_corner_soft() {
    let s = fig3_14();
    let solver = SolverSettings::default();
    let ctx = ctx(&s, &solver);
    let chain = [v(-0.75, 0.0), v(-0.2, 0.0), v(0.35, 0.0), v(0.9, 0.0)];
    let mut before = chain.to_vec();
    before.push(v(1.0, 0.85));
    let mut after = chain.to_vec();
    after.push(v(1.0, 1.0));
    let links: [&[u32]; 4] = [&[2], &[1, 3], &[2, 4], &[3, 5]];
    let r0 = record(40, &s.params, &s.obstacles, &before, &links);
    let r1 = record(41, &s.params, &s.obstacles, &after, &[]);
    let d = diagnose(&ctx, 5, Some(&r0), &r1).expect("split");
    assert_eq!(d.components, vec![vec![1, 2, 3, 4], vec![5]]);
    let f = classify(&s, &ctx, Outcome::Disconnected, Some(&d), Some(&r0), &r1).unwrap();
    assert_eq!(
        f,
        Failure {
            agent: 4,
            place: Some(Place::Corner),
            link: Some(LinkKind::Leader),
            limit: Some(Crossed::Dn),
            held: Some(Held::Soft),
        }
    );
    let json = serde_json::to_string(&f).unwrap();
    assert_eq!(
        json,
        r#"{"agent":4,"where":"corner","link":"leader","limit":"d_n","held":"soft"}"#
    );
    // a run that reached has no class
    assert!(classify(&s, &ctx, Outcome::Reached, Some(&d), Some(&r0), &r1).is_none());
}

#[test]
fn a_deadlock_at_the_mouth_held_by_d_c_names_the_rearmost_follower() {
    let s = fig3_14();
    let solver = SolverSettings::default();
    let ctx = ctx(&s, &solver);
    let tail = [v(0.0, 0.0), v(0.5, 0.0), v(0.9, 0.0), v(1.0, 0.7)];
    let mut before = vec![v(-0.5, 0.0)];
    before.extend(tail);
    // agent 1 stops on its buffered Voronoi limit with agent 2: 0.1 m, less the back-off
    let mut after = vec![v(-0.4 - 1e-6, 0.0)];
    after.extend(tail);
    let links: [&[u32]; 4] = [&[2], &[1, 3], &[2, 4], &[3, 5]];
    let r0 = record(200, &s.params, &s.obstacles, &before, &links);
    let r1 = record(201, &s.params, &s.obstacles, &after, &[]);
    assert!(r1.truth.connected);
    let f = classify(&s, &ctx, Outcome::Deadlock, None, Some(&r0), &r1).unwrap();
    assert_eq!(
        f,
        Failure {
            agent: 1,
            place: Some(Place::Mouth),
            link: None,
            limit: None,
            held: Some(Held::Limit(Binding::Dc)),
        }
    );
    assert_eq!(f.held.unwrap().as_str(), "d_c");
    assert_eq!(
        serde_json::to_string(&f).unwrap(),
        r#"{"agent":1,"where":"mouth","link":null,"limit":null,"held":"d_c"}"#
    );
    // a timeout of the same state, with agent 1 not having moved: soft terms held it
    let f = classify(&s, &ctx, Outcome::Timeout, None, Some(&r0), &r0).unwrap();
    assert_eq!((f.agent, f.held), (1, Some(Held::Soft)));
}

#[test]
fn a_collision_with_a_wall_names_the_agent_at_the_wall() {
    let s = fig3_14();
    let solver = SolverSettings::default();
    let ctx = ctx(&s, &solver);
    // agent 3 pressed against the left wall (its circles' surfaces at y = 0.2)
    let xs = [
        v(-0.6, 0.0),
        v(-0.1, 0.0),
        v(0.4, 0.15),
        v(0.9, 0.0),
        v(1.0, 0.7),
    ];
    let r = record(10, &s.params, &s.obstacles, &xs, &[]);
    let f = classify(&s, &ctx, Outcome::Collision, None, None, &r).unwrap();
    assert_eq!(
        (f.agent, f.place, f.link, f.held),
        (3, Some(Place::Straight), None, None)
    );
}
