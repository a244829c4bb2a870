//! Behaviour pinned byte for byte: the SHA-256 of `trajectory.csv` for every preset, both
//! update orders and both controllers, recorded before the restructuring of issue 12 and
//! checked here in-process and with every agent its own process. A change that alters a
//! single bit of a trajectory fails this test; one that means to must update the table and
//! say so. The MPC rows were updated for issue 17's solver changes (pruning to the trust
//! box, re-linearised half-planes, trust radius 0.025): every preset kept its outcome and
//! step count, processes and in-process identical; the gradient rows are unchanged. They
//! were updated again for issue 34's trust-region rules (`trust_growth_share`,
//! `decrease_floor`, `trust_fit`, then `forecast_floor` and the rejection within
//! `decrease_floor`, then `extrapolation_ratio` with `decrease_floor` at 1e-9; fig3-13 and
//! fig3-14 only), each time with the same outcomes, step counts, min Fiedler values and
//! closest pairs, and no J worse by 1e-8 in `resolve`.

use tether_tests::{describe, trajectory_sha256, TempRun, WorldCmd};

/// (preset, update, controller, SHA-256 of trajectory.csv).
const RECORDED: [(&str, &str, &str, &str); 20] = [
    (
        "fig3-12",
        "simultaneous",
        "mpc",
        "36d3fbcca8d04d2bdd620abb8b99a89a1843db784d7f113e96960ba8ee3d7dd3",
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
        "d54b42afb8e64d74c5c75095d9863b3bfc042d228b4c47a6fa1cbe25b3536984",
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
        "25c9bc9cad9624abc547a132ef808599c5e539a708d21be51367b31e2514589f",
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
        "82e91433de00fe7d58578d030b3edbde9d8bfcda42db9651eab2acc98d2ef627",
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
        "a9ec884f36306190976fad7e4cc953e9b2170f27b90570135da82775402411fb",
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
        "f2dbcb5879ea4e03c2c215df0054cb810d5530bc09d5e1d4e41a85a839448b85",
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
        "1ef0c6597d132ecd27c7ac9f9e22ebd5b22e5cb679d35ce6365c0c4f346bad8c",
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
        "1a00408c1ec27c4985bd1b7d84088c2c2c782ff4dbd48c60a7dfef01a63d7e2a",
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
        "99cce6eec7b4ae16c8923e17194d601156b826237fee806da5614abe7f66255c",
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
        "b81096b99a8be12696494b91645e961e22ee6b1159340a2cf96e78421c93714e",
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
