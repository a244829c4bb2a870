//! A run's files are private to its user: every file of a run is closed to other users, two
//! users' runs of the same name coexist, and a file another user planted under a run's
//! prefix is refused by name instead of blocking or corrupting the run.
//!
//! The tests that need a second user act as `nobody` through `setpriv`, which only root
//! may do: as another user they say why and pass as skipped. CI runs as root.

use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use tether_tests::{bin, iceoryx_files, shm_prefix, stderr, uid, TempRun};

/// The second user: `nobody`.
const NOBODY: u32 = 65534;

/// `cmd` run as `nobody`, or why that cannot be done on this machine.
fn as_nobody(program: &Path) -> Result<Command, String> {
    if uid() != 0 {
        return Err(format!(
            "acting as a second user needs root (uid is {})",
            uid()
        ));
    }
    let mut c = Command::new("setpriv");
    c.args([
        format!("--reuid={NOBODY}"),
        format!("--regid={NOBODY}"),
        "--clear-groups".into(),
    ])
    .arg(program)
    .env_remove("RUST_LOG")
    .stdin(Stdio::null());
    Ok(c)
}

/// Whether `nobody` can run the binaries where they were built, or why not.
fn nobody_can_run() -> Result<(), String> {
    let probe = as_nobody(&bin("tether-world"))?
        .arg("--version")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .output()
        .map_err(|e| format!("setpriv: {e}"))?;
    if probe.status.success() {
        Ok(())
    } else {
        Err(format!(
            "nobody cannot run {} (a folder above it is closed?): {}",
            bin("tether-world").display(),
            String::from_utf8_lossy(&probe.stderr).trim()
        ))
    }
}

macro_rules! skip_unless_second_user {
    () => {
        if let Err(why) = nobody_can_run() {
            eprintln!("skipped: {why}");
            return;
        }
    };
}

/// The world's stderr up to the line that says it waits for its agents: by then every
/// service of the run exists.
fn wait_until_waiting(w: &mut std::process::Child) {
    use std::io::{BufRead, BufReader};
    let err = w.stderr.take().expect("piped stderr");
    let mut lines = BufReader::new(err).lines();
    loop {
        let line = lines
            .next()
            .expect("the world prints its commands before it exits")
            .expect("world stderr");
        if line.contains("tether-leader") {
            break;
        }
    }
    // keep draining, so the world never blocks on a full pipe
    std::thread::spawn(move || lines.for_each(drop));
}

#[test]
fn every_file_of_a_run_is_closed_to_other_users() {
    let t = TempRun::new("private");
    let out = t.join("run");
    let mut w = t.attached_world("ch2-open", &out);
    wait_until_waiting(&mut w);
    let root = PathBuf::from(format!("/tmp/tether-{}", uid()));
    let m = std::fs::symlink_metadata(&root).expect("the user's root path");
    assert!(m.is_dir() && m.uid() == uid(), "{} is ours", root.display());
    assert_eq!(m.mode() & 0o777, 0o700, "{} is 0700", root.display());
    let files = iceoryx_files(t.name());
    assert!(
        files
            .iter()
            .any(|f| f.to_string_lossy().ends_with(".global_mgmt")),
        "the run made its global_mgmt segment: {files:?}"
    );
    for f in &files {
        let m = std::fs::symlink_metadata(f).expect("a file of the run");
        assert_eq!(m.uid(), uid(), "{}", f.display());
        assert_eq!(
            m.mode() & 0o077,
            0,
            "{} is mode {:o}: others may open it",
            f.display(),
            m.mode() & 0o777
        );
    }
    t.finish_attached(w);
}

#[test]
fn another_users_run_of_the_same_name_coexists_and_cannot_open_ours() {
    skip_unless_second_user!();
    let t = TempRun::new("twousers");
    let out = t.join("root-run");
    let mut w = t.attached_world("ch2-open", &out);
    wait_until_waiting(&mut w);
    let ours = iceoryx_files(t.name());
    assert!(!ours.is_empty(), "root's run has files");

    // nobody runs a whole flock under the same run name, into a folder of its own
    let theirs = t.join("nobody");
    std::fs::create_dir(&theirs).unwrap();
    std::os::unix::fs::chown(&theirs, Some(NOBODY), Some(NOBODY)).unwrap();
    let o: Output = as_nobody(&bin("tether-world"))
        .unwrap()
        .args(["run", "ch2-open", "--quiet", "--run", t.name(), "--out"])
        .arg(theirs.join("run"))
        .stderr(Stdio::piped())
        .output()
        .expect("setpriv runs");
    assert!(o.status.success(), "nobody's run: {}", stderr(&o));
    let summary = std::fs::read_to_string(theirs.join("run/summary.json")).unwrap();
    assert!(summary.contains("\"reached\""), "{summary}");
    let left: Vec<_> = std::fs::read_dir("/dev/shm")
        .unwrap()
        .flatten()
        .filter(|e| {
            e.file_name()
                .to_string_lossy()
                .starts_with(&format!("tether_{NOBODY}_{}_", t.name()))
        })
        .collect();
    assert!(left.is_empty(), "nobody's run cleaned up after itself");

    // nobody can neither read nor write root's files, nor look into root's root path
    for f in ours.iter().take(8) {
        let o = as_nobody(Path::new("/bin/sh"))
            .unwrap()
            .arg("-c")
            .arg(format!(
                "cat '{0}' >/dev/null || echo x >> '{0}'",
                f.display()
            ))
            .stderr(Stdio::null())
            .output()
            .unwrap();
        assert!(!o.status.success(), "nobody opened {}", f.display());
    }
    let ls = as_nobody(Path::new("/bin/ls"))
        .unwrap()
        .arg(format!("/tmp/tether-{}", uid()))
        .stderr(Stdio::null())
        .output()
        .unwrap();
    assert!(!ls.status.success(), "nobody listed root's root path");

    t.finish_attached(w);
}

#[test]
fn a_file_planted_under_a_runs_prefix_by_another_user_is_refused_by_name() {
    skip_unless_second_user!();
    let t = TempRun::new("planted");
    let planted = PathBuf::from(format!(
        "/dev/shm/{}planted_node.global_mgmt",
        shm_prefix(t.name())
    ));
    std::fs::write(&planted, b"garbage").unwrap();
    std::os::unix::fs::chown(&planted, Some(NOBODY), Some(NOBODY)).unwrap();
    let o = t
        .world("ch2-open")
        .quiet()
        .out(t.join("run"))
        .stderr(Stdio::piped())
        .output();
    let err = stderr(&o);
    let _ = std::fs::remove_file(&planted);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains(&planted.display().to_string()) && err.contains("owned by uid 65534"),
        "the error names the planted file and its owner: {err}"
    );
    assert!(!err.contains("panicked"), "{err}");
}
