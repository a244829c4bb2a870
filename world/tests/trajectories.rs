//! Behaviour pinned byte for byte: the SHA-256 of `trajectory.csv` for every preset, both
//! update orders and both controllers, recorded before the restructuring of issue 12 and
//! checked here in-process and with every agent its own process. A change that alters a
//! single bit of a trajectory fails this test; one that means to must update the table and
//! say so. The MPC rows were updated for issue 17's solver changes (pruning to the trust
//! box, re-linearised half-planes, trust radius 0.025): every preset kept its outcome and
//! step count, processes and in-process identical; the gradient rows are unchanged.

use tether_tests::{describe, trajectory_sha256, TempRun, WorldCmd};

/// (preset, update, controller, SHA-256 of trajectory.csv).
const RECORDED: [(&str, &str, &str, &str); 20] = [
    (
        "fig3-12",
        "simultaneous",
        "mpc",
        "727499cbb09ebd9e41a44c83a09c1e5f575417dfe0c57bc93bcd082ccca7e605",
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
        "efb3af0d204a55a1aa9ed92d8aeeb619d39a3273970ffe3d2523f19d534e238f",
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
        "a11dab5c6bb87f040dcbee0ebec4e67c2053d23aba6e3ea4a833b507e6a13743",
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
        "14f75a463196c3bf6b3df59c3ee0b23bab30cfe195ec9499e235070645431997",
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
        "464bb80e4dcdf597bb43b07c30df6eb2adbf49217f53ca73c250adf7c9350279",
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
        "6c16d7ef02019f39fc9589a8248b50b2368f72d859c440262c180352df015459",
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
        "1b17d94c15aa5b550de13c0d9b0204c19e9b74c795bd5ba5853d34345d79ab6c",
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
        "4cd0767607dc94a02e1a02c8efbf7caadc892f6f15c52c0f333ce5f51cc1f969",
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
        "0373f14b3ff10eb5e970372dcbcafb0b14d037d9bea28b181f9e36ac173d2306",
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
        "9e1ab715cbdd0644b5de01adcb7ab32e0a28ff436121853e5bd88c166a66f038",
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
    Ok(trajectory_sha256(&out))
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
