//! A run's files are private to its user: every file of a run is closed to other users (no
//! file is ever open to them, not even for a moment: a racing user never gets a writable
//! handle), two users' runs of the same name coexist, a file another user planted under a
//! run's prefix is refused by name instead of blocking or corrupting the run, files planted
//! under the names a default run might take cannot block it, and a symlink another user
//! planted at the root path is refused whatever it points at.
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
    assert!(!files.is_empty(), "the run has its files");
    assert!(
        !files
            .iter()
            .any(|f| f.to_string_lossy().ends_with(".global_mgmt")),
        "tether's service type makes no global_mgmt segment: {files:?}"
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

#[test]
fn another_user_racing_for_a_runs_shared_memory_never_gets_a_writable_handle() {
    skip_unless_second_user!();
    let t = TempRun::new("race");
    let prefix = shm_prefix(t.name());
    // as nobody, over and over: open every file of the run's prefix for writing (without
    // creating one: dd's nocreat), saying each file seen once and each one opened
    let script = format!(
        r#"seen=""; while :; do for f in /dev/shm/{prefix}*; do [ -e "$f" ] || continue; \
        case " $seen " in *" $f "*) ;; *) seen="$seen $f"; echo "seen $f";; esac; \
        dd of="$f" conv=notrunc,nocreat count=0 status=none 2>/dev/null && echo "won $f"; \
        done; done"#
    );
    let mut racer = as_nobody(Path::new("/bin/sh"))
        .unwrap()
        .arg("-c")
        .arg(script)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("the racer starts");
    let out = racer.stdout.take().unwrap();
    let said = std::thread::spawn(move || std::io::read_to_string(out).unwrap_or_default());
    for k in 0..16 {
        t.world("ch2-open")
            .set("run.max_steps=3")
            .out(t.join(format!("run{k}")))
            .quiet()
            .succeeds();
    }
    racer.kill().unwrap();
    racer.wait().unwrap();
    let said = said.join().unwrap();
    let won: Vec<&str> = said.lines().filter(|l| l.starts_with("won ")).collect();
    assert!(won.is_empty(), "nobody got a writable handle: {won:?}");
    assert!(
        said.lines().any(|l| l.starts_with("seen ")),
        "the racer saw the runs' files (it raced for real)"
    );
}

#[test]
fn files_planted_under_the_next_default_run_names_cannot_block_a_run() {
    skip_unless_second_user!();
    let t = TempRun::new("plantmany");
    // what a default name used to be, w<pid>: plant 400 files under the next pids' names
    let last: u32 = std::fs::read_to_string("/proc/sys/kernel/ns_last_pid")
        .ok()
        .and_then(|s| s.trim().parse().ok())
        .unwrap_or(1000);
    let planted: Vec<PathBuf> = (1..=400)
        .map(|k| PathBuf::from(format!("/dev/shm/tether_{}_w{}_planted", uid(), last + k)))
        .collect();
    for p in &planted {
        std::fs::write(p, b"").unwrap();
        std::os::unix::fs::chown(p, Some(NOBODY), Some(NOBODY)).unwrap();
    }
    // a run without --run, as processes
    let o = tether_tests::WorldCmd::run("ch2-open")
        .set("run.max_steps=3")
        .out(t.join("run"))
        .quiet()
        .cwd(t.dir())
        .stderr(Stdio::piped())
        .output();
    for p in &planted {
        let _ = std::fs::remove_file(p);
    }
    assert!(o.status.success(), "the run started: {}", stderr(&o));
    let world = tether_tests::json(&t.join("run/world.json"));
    let command: Vec<String> = world["tether"]["command"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c.as_str().unwrap().to_string())
        .collect();
    assert!(
        !command.contains(&"--run".to_string()),
        "a default name: {command:?}"
    );
}

#[test]
fn a_symlink_another_user_planted_at_the_root_path_is_refused_whatever_it_points_at() {
    skip_unless_second_user!();
    use tether_common::ipc::iceoryx2::private::{ensure_root_in, PrivateError};
    let t = TempRun::new("rootlink");
    // a /tmp of our own: anyone may create in it, only the owner may remove
    let base = t.join("tmp");
    std::fs::create_dir(&base).unwrap();
    std::fs::set_permissions(&base, std::os::unix::fs::PermissionsExt::from_mode(0o1777)).unwrap();
    // a folder of the victim's (ours), open to its group, that the link points at
    let victim = t.join("victims-folder");
    std::fs::create_dir(&victim).unwrap();
    std::fs::set_permissions(&victim, std::os::unix::fs::PermissionsExt::from_mode(0o750)).unwrap();
    let link = base.join(format!("tether-{}", uid()));
    let o = as_nobody(Path::new("/bin/ln"))
        .unwrap()
        .arg("-s")
        .arg(&victim)
        .arg(&link)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "nobody planted the link: {}",
        stderr(&o)
    );
    let e = ensure_root_in(&base).unwrap_err();
    assert!(matches!(e, PrivateError::NotAFolder { .. }), "{e}");
    assert!(e.to_string().contains("symlink"), "{e}");
    let mode = std::fs::metadata(&victim).unwrap().mode() & 0o777;
    assert_eq!(mode, 0o750, "the folder it points at is left as it was");
}
