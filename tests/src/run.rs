//! Temporary runs: a unique run name and folder per test run, and the check that a run left
//! nothing behind (no process, no iceoryx2 file).

use crate::cmd::{agent_cmd, assert_all_exit, leader_cmd, WorldCmd};
use std::path::{Path, PathBuf};
use std::process::{Child, Stdio};
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::{Duration, Instant};

static COUNTER: AtomicU32 = AtomicU32::new(0);

/// A run name no other test or process uses: `t-TAG-PID-N`, with at most 8 letters and
/// digits of `tag`, so that it stays within the 32 characters (A-Z a-z 0-9 -) of a run name.
pub fn run_name(tag: &str) -> String {
    let tag: String = tag
        .chars()
        .filter(char::is_ascii_alphanumeric)
        .take(8)
        .collect();
    format!(
        "t-{tag}-{}-{}",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    )
}

/// This user's id, as the iceoryx2 prefix and root path of its runs hold it.
pub use tether_common::ipc::iceoryx2::private::uid;

/// The prefix of run `run`'s shared-memory files: `tether_<uid>_<run>_`.
pub use tether_common::ipc::prefix as shm_prefix;

/// The iceoryx2 files of run `run` still on disk (under `/dev/shm` and this user's root
/// path `/tmp/tether-<uid>/`).
pub fn iceoryx_files(run: &str) -> Vec<PathBuf> {
    let prefix = shm_prefix(run);
    let mut found = Vec::new();
    fn walk(dir: &Path, prefix: &str, found: &mut Vec<PathBuf>) {
        let Ok(entries) = std::fs::read_dir(dir) else {
            return;
        };
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(&p, prefix, found);
            } else if e.file_name().to_string_lossy().starts_with(prefix) {
                found.push(p);
            }
        }
    }
    walk(
        Path::new(tether_common::ipc::iceoryx2::private::SHM),
        &prefix,
        &mut found,
    );
    walk(
        &tether_common::ipc::iceoryx2::private::root(),
        &prefix,
        &mut found,
    );
    found
}

/// Processes (other than this test and cargo) whose arguments hold `args` in a row, e.g.
/// `["--run", NAME]` or `["--run", NAME, "--id", "3"]`. Zombies have no arguments: they are
/// reaped soon or not ours.
pub fn processes_with(args: &[&str]) -> Vec<u32> {
    assert!(
        !args.is_empty(),
        "processes_with needs an argument to look for"
    );
    let mut pids = Vec::new();
    let Ok(entries) = std::fs::read_dir("/proc") else {
        return pids;
    };
    for e in entries.flatten() {
        let Ok(pid) = e.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        if pid == std::process::id() {
            continue;
        }
        let Ok(cmdline) = std::fs::read(e.path().join("cmdline")) else {
            continue;
        };
        let argv: Vec<&[u8]> = cmdline.split(|&b| b == 0).collect();
        let cargo = argv
            .first()
            .is_some_and(|a| a.rsplit(|&b| b == b'/').next() == Some(&b"cargo"[..]));
        let holds = argv
            .windows(args.len())
            .any(|w| w.iter().zip(args).all(|(a, b)| *a == b.as_bytes()));
        if holds && !cargo {
            pids.push(pid);
        }
    }
    pids
}

/// A run of one test: a unique run name and a fresh folder under the temp dir. When dropped
/// it checks that no process and no iceoryx2 file of its run is left, and panics naming them
/// if one is (unless the test is already failing); the folder is removed when the run is
/// clean and kept, for a look, otherwise.
#[derive(Debug)]
pub struct TempRun {
    name: String,
    dir: PathBuf,
}

impl TempRun {
    /// A fresh run whose name and folder contain `tag`.
    pub fn new(tag: &str) -> Self {
        let name = run_name(tag);
        let dir = std::env::temp_dir().join(format!("tether-test-{name}-{tag}"));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir)
            .unwrap_or_else(|e| panic!("{}: cannot create: {e}", dir.display()));
        Self { name, dir }
    }

    /// Keeps the folder, as a failed test does (a failed attempt's evidence).
    pub fn keep(self) {
        eprintln!("kept {} of a failed attempt", self.dir.display());
        std::mem::forget(self);
    }

    /// The run name (`--run`).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// A path inside the folder.
    pub fn join(&self, name: impl AsRef<Path>) -> PathBuf {
        self.dir.join(name)
    }

    /// `tether-world run SCENARIO --run NAME`, started in the folder.
    pub fn world(&self, scenario: &str) -> WorldCmd {
        WorldCmd::run(scenario).run_name(&self.name).cwd(&self.dir)
    }

    /// A world of `scenario` in attach mode writing into `out`, quiet, waiting up to 30 s
    /// for its agents, its stderr piped (where it prints the agents' commands), started.
    pub fn attached_world(&self, scenario: &str, out: &Path) -> Child {
        self.world(scenario)
            .attach()
            .out(out)
            .quiet()
            .connect_timeout(30.0)
            .stderr(Stdio::piped())
            .spawn()
    }

    /// Starts the `n` agents of the run by hand (attach mode): followers 1..N-1, then the
    /// leader N. Agent 1's stderr is piped (a test reads it); the others' go to the test's
    /// output, where a failure to connect shows. Each waits up to 30 s for the world, as
    /// [`TempRun::attached_world`] waits for them: a world slow to start on a loaded machine
    /// must not outlast the agents' own 10 s default.
    pub fn start_agents(&self, n: u32) -> Vec<Child> {
        let mut agents: Vec<Child> = (1..n)
            .map(|id| {
                agent_cmd(&self.name, id)
                    .args(["--connect-timeout", "30"])
                    .stderr(if id == 1 {
                        Stdio::piped()
                    } else {
                        Stdio::inherit()
                    })
                    .spawn()
                    .unwrap_or_else(|e| panic!("tether-agent {id}: cannot start: {e}"))
            })
            .collect();
        agents.push(
            leader_cmd(&self.name)
                .args(["--connect-timeout", "30"])
                .spawn()
                .unwrap_or_else(|e| panic!("tether-leader: cannot start: {e}")),
        );
        agents
    }

    /// Starts the 5 agents of attached world `w`'s run by hand and asserts that the run
    /// ends well: the world and every agent exit 0.
    pub fn finish_attached(&self, mut w: Child) {
        let mut agents = self.start_agents(5);
        assert!(w.wait().expect("the world").success(), "the attached world");
        for a in &mut agents {
            assert!(a.wait().expect("an agent").success(), "an attached agent");
        }
    }

    /// Asserts that attach-mode world `w` (started with its stderr piped, writing into `out`)
    /// never starts a run whose followers 1..=4 of 5 connect but whose leader never does:
    /// it exits with code 2 naming exactly `agents [5]`, writes no run folder, and the
    /// followers exit by themselves.
    pub fn assert_never_starts_without_leader(&self, w: Child, out: &Path) {
        let mut followers: Vec<Child> = (1..=4)
            .map(|id| {
                agent_cmd(&self.name, id)
                    .spawn()
                    .expect("a follower starts")
            })
            .collect();
        let o = w.wait_with_output().expect("world output");
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains("agents [5] did not connect"), "{err}");
        assert!(!out.exists(), "no run folder for a run that never started");
        assert_all_exit(
            &mut followers,
            std::time::Duration::from_secs(5),
            "the followers of a run that never started",
        );
    }

    /// What the run left behind: its processes and its iceoryx2 files, or nothing.
    pub fn leftovers(&self) -> Option<String> {
        let alive = processes_with(&["--run", &self.name]);
        let files = iceoryx_files(&self.name);
        if alive.is_empty() && files.is_empty() {
            return None;
        }
        Some(format!(
            "run {} left processes {alive:?} and iceoryx2 files {files:?}",
            self.name
        ))
    }

    /// Asserts that the run left nothing behind (so far).
    pub fn assert_clean(&self) {
        if let Some(left) = self.leftovers() {
            panic!("{left}");
        }
    }
}

impl Drop for TempRun {
    fn drop(&mut self) {
        if std::thread::panicking() {
            eprintln!("kept {} of a failed test", self.dir.display());
            return;
        }
        match self.leftovers() {
            None => {
                let _ = std::fs::remove_dir_all(&self.dir);
            }
            Some(left) => panic!("{left} (folder kept: {})", self.dir.display()),
        }
    }
}

/// The parent of a process, from `/proc/PID/stat` (after the command name in parentheses).
pub fn parent_of(pid: u32) -> Option<u32> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    stat[stat.rfind(')')? + 2..]
        .split_whitespace()
        .nth(1)?
        .parse()
        .ok()
}

/// The world engine under the supervisor `supervisor` (a `tether-world run` the test
/// started): its one child running `run` (the agents are the engine's children). Waits up
/// to 10 s for it to appear.
pub fn engine_of(supervisor: u32) -> u32 {
    let until = Instant::now() + Duration::from_secs(10);
    loop {
        let found = std::fs::read_dir("/proc")
            .expect("/proc")
            .flatten()
            .filter_map(|e| e.file_name().to_str()?.parse::<u32>().ok())
            .find(|&pid| {
                parent_of(pid) == Some(supervisor)
                    && std::fs::read(format!("/proc/{pid}/cmdline"))
                        .is_ok_and(|c| c.split(|&b| b == 0).any(|a| a == b"run"))
            });
        if let Some(pid) = found {
            return pid;
        }
        assert!(
            Instant::now() < until,
            "supervisor {supervisor} has no world engine"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// The resident memory of process `pid` (kB, `VmRSS` of `/proc/<pid>/status`), while it
/// lives.
pub fn rss_kb(pid: u32) -> Option<u64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))?
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::panic::{catch_unwind, AssertUnwindSafe};

    #[test]
    fn run_names_are_unique_and_valid() {
        let (a, b) = (
            run_name("fig3-13 sequential"),
            run_name("fig3-13 sequential"),
        );
        assert_ne!(a, b);
        for name in [a, b] {
            assert!(name.len() <= 32, "{name}");
            assert!(
                name.chars().all(|c| c.is_ascii_alphanumeric() || c == '-'),
                "{name}"
            );
        }
    }

    #[test]
    fn a_run_with_a_file_left_panics_when_dropped_and_keeps_its_folder() {
        let t = TempRun::new("leftfile");
        let dir = t.dir().to_path_buf();
        let file = PathBuf::from(format!("/dev/shm/{}left", shm_prefix(t.name())));
        std::fs::write(&file, b"").expect("a file in /dev/shm");
        let dropped = catch_unwind(AssertUnwindSafe(move || drop(t)));
        let _ = std::fs::remove_file(&file);
        let message = dropped.expect_err("the drop panics");
        let message = message
            .downcast_ref::<String>()
            .expect("a formatted message");
        assert!(message.contains("iceoryx2 files"), "{message}");
        assert!(dir.exists(), "the folder is kept");
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn a_run_with_a_process_left_is_not_clean_and_a_clean_one_is_removed() {
        let t = TempRun::new("leftproc");
        // `read` is built in: the shell waits on its stdin without starting another process
        let mut child = std::process::Command::new("sh")
            .args(["-c", "read x", "--run", t.name()])
            .stdin(Stdio::piped())
            .spawn()
            .expect("sh starts");
        // the command line shows once the exec is through
        let until = std::time::Instant::now() + std::time::Duration::from_secs(5);
        let mut pids = processes_with(&["--run", t.name()]);
        while pids.is_empty() && std::time::Instant::now() < until {
            std::thread::sleep(std::time::Duration::from_millis(10));
            pids = processes_with(&["--run", t.name()]);
        }
        assert_eq!(pids, vec![child.id()]);
        let left = t.leftovers().expect("a process is left");
        assert!(left.contains(&child.id().to_string()), "{left}");
        // a name that merely starts like this one is another run
        let longer = format!("{}0", t.name());
        assert!(processes_with(&["--run", &longer]).is_empty());
        child.kill().expect("kill sh");
        child.wait().expect("reap sh");
        assert_eq!(t.leftovers(), None);
        let dir = t.dir().to_path_buf();
        drop(t);
        assert!(!dir.exists(), "a clean run's folder is removed");
    }
}
