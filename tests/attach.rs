//! Attach mode over real processes: the world starts its first step only when every agent,
//! the leader included, has connected with a working controller, and the commands it prints
//! for a person run as printed.

use std::io::{BufRead, BufReader, Read};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::Duration;
use tether_tests::{agent_cmd, stderr, trajectory, wait_for_exit, TempRun};

#[test]
fn a_leader_started_as_a_follower_is_refused_and_the_world_never_starts() {
    let t = TempRun::new("noleader");
    let out = t.join("run");
    let w = t
        .world("ch2-open")
        .attach()
        .out(&out)
        .deadline_ms(500)
        .connect_timeout(6.0)
        .stderr(Stdio::piped())
        .spawn();
    // The leader (id 5 of 5) started by mistake as `tether-agent --id 5`: it joins the run,
    // learns that id 5 is the leader, and is refused before it says hello.
    let mistake = agent_cmd(t.name(), 5)
        .stderr(Stdio::piped())
        .output()
        .expect("tether-agent runs");
    assert!(!mistake.status.success(), "tether-agent --id 5 is refused");
    let refusal = stderr(&mistake);
    assert!(refusal.contains("id 5 is the leader"), "{refusal}");
    t.assert_never_starts_without_leader(w, &out);
}

#[test]
fn the_printed_commands_start_with_an_absolute_binary_and_run_as_printed() {
    let t = TempRun::new("printed");
    let out = t.join("run");
    let mut w = t.attached_world("ch2-open", &out);
    let mut err = BufReader::new(w.stderr.take().expect("piped stderr"));
    let mut printed = Vec::new();
    let mut line = String::new();
    while printed.len() < 5 {
        line.clear();
        let read = err.read_line(&mut line).expect("world stderr");
        assert!(read > 0, "the world stopped before printing 5 commands");
        if let Some(cmd) = line.strip_prefix("  ") {
            printed.push(cmd.trim_end().to_string());
        }
    }
    for (i, cmd) in printed.iter().enumerate() {
        let program = cmd.split(' ').next().unwrap_or_default();
        assert!(Path::new(program).is_absolute(), "{cmd}");
        assert!(Path::new(program).exists(), "{cmd}");
        let flags = if i < 4 {
            format!("--run {} --id {}", t.name(), i + 1)
        } else {
            format!("--run {}", t.name())
        };
        assert!(cmd.ends_with(&flags), "{cmd} should end with {flags}");
    }
    assert!(printed[..4].iter().all(|c| c.contains("/tether-agent ")));
    assert!(printed[4].contains("/tether-leader "), "{}", printed[4]);
    // Run each line through a shell from another folder, exactly as a person would paste it.
    let mut agents: Vec<Child> = printed
        .iter()
        .map(|cmd| {
            Command::new("sh")
                .args(["-c", cmd])
                .current_dir(std::env::temp_dir())
                .env_remove("RUST_LOG")
                .spawn()
                .expect("sh starts")
        })
        .collect();
    let status = wait_for_exit(&mut w, Duration::from_secs(120)).expect("the world finishes");
    let mut rest = String::new();
    let _ = err.read_to_string(&mut rest);
    assert!(status.success(), "{rest}");
    let rows = trajectory(&out);
    assert!(
        !rows.is_empty() && rows.len().is_multiple_of(5),
        "every step has every agent"
    );
    for a in &mut agents {
        let st = wait_for_exit(a, Duration::from_secs(10)).expect("agents stop when told");
        assert!(st.success(), "a pasted agent command exits 0 at the end");
    }
}
