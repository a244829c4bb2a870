//! The world's end of the protocol against a misbehaving agent, over real iceoryx2 (both
//! ends in this process, each with its own node).

use std::time::Duration;
use std::time::Instant;
use tether_common::ipc::iceoryx2::channel::{self, Channel};
use tether_common::ipc::{self, Awaited, Iceoryx2Agent, Iceoryx2World, RunConfig, WorldEnd};
use tether_common::plan::Detection;
use tether_common::wire::InputKind;
use tether_common::{Briefing, Params, RunPlan};

fn config(run: &str) -> RunConfig {
    let params = Params {
        agents: 2,
        ..Params::default()
    };
    RunConfig {
        run: run.into(),
        world_pid: std::process::id(),
        briefing: Briefing {
            agents: 2,
            params,
            path: vec![[0.0, 0.0], [1.0, 0.0]],
            plan: RunPlan::default(),
            dynamics: Default::default(),
            profile: None,
            dump_dir: None,
        },
    }
}

/// What the test asks the misbehaving agent to send.
enum Send {
    Decision {
        step: u64,
        agent: u32,
        x: f64,
    },
    BadStatus {
        step: u64,
    },
    /// Claim agent 1's input service a second time.
    Claim,
}

#[test]
fn inputs_for_another_step_or_from_another_id_are_never_taken_and_a_second_publisher_is_refused() {
    let run = format!("link{}", std::process::id());
    let world = Iceoryx2World::create(&config(&run)).expect("services");
    let (to_agent, orders) = std::sync::mpsc::channel::<Send>();
    let (sent, done) = std::sync::mpsc::channel::<()>();
    let agent_run = run.clone();
    // The agent lives in its own thread (iceoryx2 ports stay on the thread that made them).
    let agent = std::thread::spawn(move || {
        let (agent, got) = Iceoryx2Agent::connect(&agent_run, 1, Duration::from_secs(5))
            .expect("agent 1 connects");
        assert_eq!(got.briefing.agents, 2);
        for order in orders {
            match order {
                Send::Decision { step, agent: id, x } => agent
                    .send_raw(|m| {
                        m.step = step;
                        m.agent = id;
                        m.kind = InputKind::Decision as u32;
                        m.input = [x, 0.0];
                    })
                    .unwrap(),
                Send::BadStatus { step } => agent
                    .send_raw(|m| {
                        m.step = step;
                        m.agent = 1;
                        m.kind = InputKind::Decision as u32;
                        m.status = 99;
                    })
                    .unwrap(),
                Send::Claim => {
                    // while this link holds agent 1's input service, a second one is refused
                    let e = Iceoryx2Agent::connect(&agent_run, 1, Duration::from_secs(3))
                        .err()
                        .expect("refused");
                    assert!(e.to_string().contains("already running"), "{e}");
                    sent.send(()).unwrap();
                    break;
                }
            }
            sent.send(()).unwrap();
        }
    });
    let mut alive = |_| true;
    let hello = world
        .collect(&[1], Awaited::Hello, Duration::from_secs(5), &mut alive)
        .unwrap();
    assert!(hello[0].input.is_some(), "hello");
    // The transport tells who is alive: agent 1's node, in this process; agent 2 never came,
    // so it is not known dead (the deadline decides).
    let one = world.liveness(1);
    assert!(one.alive && one.pid == Some(std::process::id()), "{one:?}");
    assert_eq!(one.detected_by, Detection::DeadNodeList);
    let two = world.liveness(2);
    assert!(two.alive && two.pid.is_none(), "{two:?}");
    let order = |o: Send| {
        to_agent.send(o).unwrap();
        done.recv().unwrap();
    };
    // Step 3 is asked; the agent answers step 7, then as agent 2.
    order(Send::Decision {
        step: 7,
        agent: 1,
        x: 0.1,
    });
    order(Send::Decision {
        step: 3,
        agent: 2,
        x: 0.1,
    });
    let got = world
        .collect(
            &[1],
            Awaited::Input(3),
            Duration::from_millis(300),
            &mut alive,
        )
        .unwrap();
    assert!(
        got[0].input.is_none(),
        "neither is the input of agent 1 for step 3"
    );
    assert_eq!(got[0].rejected, 2);
    // It answers step 4 twice: the first answer counts, the second is thrown away.
    order(Send::Decision {
        step: 4,
        agent: 1,
        x: 0.05,
    });
    order(Send::Decision {
        step: 4,
        agent: 1,
        x: 0.07,
    });
    let got = world
        .collect(
            &[1],
            Awaited::Input(4),
            Duration::from_millis(300),
            &mut alive,
        )
        .unwrap();
    assert_eq!(
        got[0]
            .input
            .as_ref()
            .unwrap()
            .decision
            .as_ref()
            .unwrap()
            .input
            .x,
        0.05
    );
    assert_eq!(got[0].rejected, 1);
    // A non-finite input decodes (the world loop rejects it as an invalid input) ...
    order(Send::Decision {
        step: 5,
        agent: 1,
        x: f64::NAN,
    });
    let got = world
        .collect(
            &[1],
            Awaited::Input(5),
            Duration::from_millis(300),
            &mut alive,
        )
        .unwrap();
    assert!(got[0]
        .input
        .as_ref()
        .unwrap()
        .decision
        .as_ref()
        .unwrap()
        .input
        .x
        .is_nan());
    // ... a bad status code does not.
    order(Send::BadStatus { step: 6 });
    let got = world
        .collect(
            &[1],
            Awaited::Input(6),
            Duration::from_millis(300),
            &mut alive,
        )
        .unwrap();
    assert!(got[0].input.as_ref().unwrap().decision.is_err());
    // The claim is made while the world waits (it hands the configuration to newcomers).
    to_agent.send(Send::Claim).unwrap();
    let _ = world
        .collect(
            &[1],
            Awaited::Input(99),
            Duration::from_millis(1500),
            &mut alive,
        )
        .unwrap();
    done.recv().unwrap();
    agent.join().expect("the agent thread's checks hold");
    // An id the run does not have is an error, not a panic.
    for id in [0, 3] {
        let e = world.send_stop(id).unwrap_err();
        assert!(e.to_string().contains("not in this run"), "{e}");
    }
    let e = world
        .collect(&[3], Awaited::Input(1), Duration::ZERO, &mut alive)
        .unwrap_err();
    assert!(e.to_string().contains("ids are 1..=2"), "{e}");
    // A second world cannot take the run's name while this one lives.
    let e = Iceoryx2World::create(&config(&run)).err().expect("refused");
    assert!(e.to_string().contains("already in use"), "{e}");
    drop(world);
    ipc::remove_run_files(&run).unwrap();
}

#[test]
fn a_channel_carries_a_sample_and_its_ring_wakes_the_sleeping_reader() {
    let run = format!("chan{}", std::process::id());
    let cfg = ipc::config(&run).unwrap();
    let (a, b) = (
        channel::node(&cfg, Some("writer")).unwrap(),
        channel::node(&cfg, None).unwrap(),
    );
    let made = Channel::<u64>::create(&a, "test/chan", |t| t, |e| e).unwrap();
    let again = Channel::<u64>::create(&a, "test/chan", |t| t, |e| e).unwrap_err();
    assert!(
        again.to_string().starts_with("create service test/chan: "),
        "{again}"
    );
    let opened = Channel::<u64>::open(&b, "test/chan").unwrap();
    let (tx, rx) = (made.sender().unwrap(), opened.receiver().unwrap());
    assert!(rx.receive().unwrap().is_none());
    tx.send_copy(7).unwrap();
    let t = Instant::now();
    rx.sleep(Duration::from_secs(5)).unwrap();
    assert!(t.elapsed() < Duration::from_secs(1), "the ring woke it");
    assert_eq!(rx.receive().unwrap().map(|s| *s.payload()), Some(7));
    assert!(rx.receive().unwrap().is_none());
    // Nothing rung: the reader sleeps out its time, it does not wake again and again (the
    // ring above was taken with its sample).
    let (t, mut wakes) = (Instant::now(), 0);
    let within = Duration::from_millis(60);
    while t.elapsed() < within {
        rx.sleep(within.saturating_sub(t.elapsed())).unwrap();
        wakes += 1;
    }
    assert!(wakes <= 3, "{wakes} wake-ups in 60 ms with nothing rung");
    let e = Channel::<u64>::open(&b, "test/none").unwrap_err();
    assert!(e.to_string().starts_with("open service test/none: "), "{e}");
    drop((tx, rx, made, opened, a, b));
    ipc::remove_run_files(&run).unwrap();
}
