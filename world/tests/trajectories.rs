//! Behaviour pinned byte for byte: the SHA-256 of `trajectory.csv` for every preset, both
//! update orders and both controllers, recorded before the restructuring of issue 12 and
//! checked here in-process and with every agent its own process. A change that alters a
//! single bit of a trajectory fails this test; one that means to must update the table and
//! say so.

use sha2::{Digest, Sha256};
use tether_tests::{describe, trajectory_bytes, TempRun, WorldCmd};

/// (preset, update, controller, SHA-256 of trajectory.csv).
const RECORDED: [(&str, &str, &str, &str); 20] = [
    (
        "fig3-12",
        "simultaneous",
        "mpc",
        "6e79c25f5e456381e6274ef10e5da5b262689144f87bd376f85a70a181b52293",
    ),
    (
        "fig3-12",
        "simultaneous",
        "gradient",
        "b22e4442c4a9b37f032d42d46a8e3591dbc1724f50c8841d76224cd257c82ad3",
    ),
    (
        "fig3-12",
        "sequential",
        "mpc",
        "32645c0a83e9bc5a8b7c874c6293b3423cb2cba128dcdf4b29503c9ed0a048a3",
    ),
    (
        "fig3-12",
        "sequential",
        "gradient",
        "1d1f1f0249706f40482a7261dc24d61228a837b8467f38f9b62f254dbfc7616b",
    ),
    (
        "fig3-13",
        "simultaneous",
        "mpc",
        "abb977589347a37347f12e940d017d91c265cfcdae5de0bc8840dcb291456154",
    ),
    (
        "fig3-13",
        "simultaneous",
        "gradient",
        "0860e55578858e1a8607df3933daedb7503b1265e0417ca87031c7d8fb5f5257",
    ),
    (
        "fig3-13",
        "sequential",
        "mpc",
        "613c565feb0cccef26bada4fa255a1a15bbdedfac05304f39ad085bf709050d6",
    ),
    (
        "fig3-13",
        "sequential",
        "gradient",
        "034cd032facb8ebbc2a25f540f3632da539714f452ecad848f919fbba2881506",
    ),
    (
        "fig3-14",
        "simultaneous",
        "mpc",
        "802aa0fa70568add109fe40906382fe2b6ac343a5b0ed7f797952dea367cf43c",
    ),
    (
        "fig3-14",
        "simultaneous",
        "gradient",
        "890b4f4efcf4d0be926ddf0c2fea7ccf01ba5b350c93b57dd7fb575b8f135ff8",
    ),
    (
        "fig3-14",
        "sequential",
        "mpc",
        "6cf8707e844e587696d1b161318f4970f77a79d4e9d8c50380ef5c24ff2ecd3a",
    ),
    (
        "fig3-14",
        "sequential",
        "gradient",
        "c6c33a9e6ce3e671f9e5ffc4fce83d605c738b44b9a5b7e0b736925c3f6e6211",
    ),
    (
        "ch2-open",
        "simultaneous",
        "mpc",
        "97f709bd8d0af34d618d48c82ab4edbc8380a62a174be14ebfe33e66de834291",
    ),
    (
        "ch2-open",
        "simultaneous",
        "gradient",
        "ee7fbc67961e08869497449ae0d9b19e829325b359a05819d6ff5706ac082a61",
    ),
    (
        "ch2-open",
        "sequential",
        "mpc",
        "683546e464d0fe8f07d82e78c6171aefd3fc07490bcab66094b13e2c20455406",
    ),
    (
        "ch2-open",
        "sequential",
        "gradient",
        "ef0b9fd442306ade78891121283b9697ff8d9291349fa00533149ebe0a3d29d0",
    ),
    (
        "open-wide",
        "simultaneous",
        "mpc",
        "c3692362fae4e4fbad9c3744da4a13581e400bc139bfdf8213d39fa4b1d47d6a",
    ),
    (
        "open-wide",
        "simultaneous",
        "gradient",
        "36d6d2484d622f553b1d627bc7625fa04477f25544369c8d28433ca7edf85639",
    ),
    (
        "open-wide",
        "sequential",
        "mpc",
        "89be3589fe182b0eaf078183bea0baf8d9cb742546f01fe1af4472c6c2413a99",
    ),
    (
        "open-wide",
        "sequential",
        "gradient",
        "3cdd964a89455c598a5242a36e0512ef06e3a2111451f444830c3129284d911f",
    ),
];

/// Runs one case in `mode` and returns the hash of its trajectory, or the reason it failed.
fn hash(
    mode: &str,
    preset: &str,
    update: &str,
    controller: &str,
    extra: &[&str],
) -> Result<String, String> {
    let dir = TempRun::new(&format!(
        "{preset}-{update}-{controller}-{mode}{}",
        extra.join("")
    ));
    let out = dir.join("run");
    let cmd = WorldCmd::run(preset)
        .mode(mode)
        .update(update)
        .controller(controller)
        .out(&out)
        .args(extra)
        .quiet()
        .cwd(dir.dir());
    let line = cmd.line();
    let o = cmd.output();
    if o.status.code() != Some(0) {
        return Err(format!("{line}\n{}", describe(&o)));
    }
    Ok(format!("{:x}", Sha256::digest(trajectory_bytes(&out))))
}

fn check(mode: &str, extra: &[&str], updates: &[&str]) {
    let mut wrong = Vec::new();
    let cases: Vec<_> = RECORDED.iter().filter(|c| updates.contains(&c.1)).collect();
    for &&(preset, update, controller, expected) in &cases {
        match hash(mode, preset, update, controller, extra) {
            Ok(h) if h == expected => {}
            Ok(h) => wrong.push(format!(
                "{preset} --update {update} --controller {controller} --mode {mode}: {h}, recorded {expected}"
            )),
            Err(e) => wrong.push(e),
        }
    }
    assert!(
        wrong.is_empty(),
        "{} of {} trajectories differ from the recorded ones:\n{}",
        wrong.len(),
        cases.len(),
        wrong.join("\n")
    );
}

#[test]
fn in_process_trajectories_match_the_recorded_hashes() {
    check("inprocess", &[], &["simultaneous", "sequential"]);
}

/// The followers of a simultaneous step decide in parallel: on one thread or three, the
/// same trajectories (the default above is every core).
#[test]
fn in_process_trajectories_do_not_depend_on_the_threads() {
    check("inprocess", &["--threads", "1"], &["simultaneous"]);
    check("inprocess", &["--threads", "3"], &["simultaneous"]);
}

#[test]
fn process_trajectories_match_the_recorded_hashes() {
    check("processes", &[], &["simultaneous", "sequential"]);
}
