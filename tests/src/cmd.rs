//! Commands: where the workspace binaries are, the `tether-world` command line as a builder,
//! agents started by hand, and the checks made on what a command printed.

use std::ffi::{OsStr, OsString};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Output, Stdio};
use std::time::{Duration, Instant};

/// A binary of the workspace, from the same profile as the running test: cargo builds the
/// binaries of a package for its integration tests, and those of every package when the
/// whole workspace is tested, next to the test executables' `deps/` folder.
pub fn bin(name: &str) -> PathBuf {
    let exe = std::env::current_exe().expect("the test executable has a path");
    // target/<profile>/deps/<test>-<hash>
    let dir = exe
        .parent()
        .and_then(Path::parent)
        .expect("the test executable lies in target/<profile>/deps");
    let path = dir.join(name);
    assert!(
        path.exists(),
        "{} is not built: run the tests with `cargo test --release --workspace`",
        path.display()
    );
    path
}

/// `name` with the environment every test runs a tether binary in: no `RUST_LOG` (the
/// processes log only what they always log) and `RUST_BACKTRACE=1` (a panic shows plainly,
/// which the error tests look for).
fn clean(name: &str) -> Command {
    let mut cmd = Command::new(bin(name));
    cmd.env_remove("RUST_LOG").env("RUST_BACKTRACE", "1");
    cmd
}

/// `tether-agent --run RUN --id ID`, an agent started by hand (attach mode).
pub fn agent_cmd(run: &str, id: u32) -> Command {
    let mut cmd = clean("tether-agent");
    cmd.args(["--run", run, "--id", &id.to_string()]);
    cmd
}

/// `tether-leader --run RUN`, the leader started by hand (attach mode).
pub fn leader_cmd(run: &str) -> Command {
    let mut cmd = clean("tether-leader");
    cmd.args(["--run", run]);
    cmd
}

/// The `tether-world` command line, built flag by flag in the order the calls come:
/// `WorldCmd::run("fig3-13").inprocess().update("sequential").out(&dir).quiet().output()`.
/// The process gets the clean environment of every test (no `RUST_LOG`, `RUST_BACKTRACE=1`).
#[derive(Debug)]
pub struct WorldCmd {
    args: Vec<OsString>,
    cwd: Option<PathBuf>,
    stdout: Option<Stdio>,
    stderr: Option<Stdio>,
    fd_limit: Option<u64>,
}

impl WorldCmd {
    /// `tether-world ARGS`: any subcommand, or none.
    pub fn new<I: IntoIterator<Item = S>, S: AsRef<OsStr>>(args: I) -> Self {
        Self {
            args: args.into_iter().map(|a| a.as_ref().to_owned()).collect(),
            cwd: None,
            stdout: None,
            stderr: None,
            fd_limit: None,
        }
    }

    /// `tether-world run SCENARIO` (a preset name or a file).
    pub fn run(scenario: impl AsRef<OsStr>) -> Self {
        Self::new([OsStr::new("run"), scenario.as_ref()])
    }

    /// `tether-world draw SCENARIO`.
    pub fn draw(scenario: impl AsRef<OsStr>) -> Self {
        Self::new([OsStr::new("draw"), scenario.as_ref()])
    }

    /// `tether-world validate FILE...`.
    pub fn validate<I: IntoIterator<Item = S>, S: AsRef<OsStr>>(files: I) -> Self {
        Self::new(["validate"]).args(files)
    }

    /// One more argument.
    pub fn arg(mut self, arg: impl AsRef<OsStr>) -> Self {
        self.args.push(arg.as_ref().to_owned());
        self
    }

    /// More arguments.
    pub fn args<I: IntoIterator<Item = S>, S: AsRef<OsStr>>(mut self, args: I) -> Self {
        self.args
            .extend(args.into_iter().map(|a| a.as_ref().to_owned()));
        self
    }

    fn flag(self, flag: &str, value: impl AsRef<OsStr>) -> Self {
        self.arg(flag).arg(value)
    }

    /// `--mode MODE` (`processes` or `inprocess`).
    pub fn mode(self, mode: &str) -> Self {
        self.flag("--mode", mode)
    }

    /// `--mode inprocess`.
    pub fn inprocess(self) -> Self {
        self.mode("inprocess")
    }

    /// `--update UPDATE` (`simultaneous` or `sequential`).
    pub fn update(self, update: &str) -> Self {
        self.flag("--update", update)
    }

    /// `--controller CONTROLLER` (`mpc` or `gradient`).
    pub fn controller(self, controller: &str) -> Self {
        self.flag("--controller", controller)
    }

    /// `--out DIR`.
    pub fn out(self, dir: impl AsRef<Path>) -> Self {
        self.flag("--out", dir.as_ref())
    }

    /// `--set KEY=VALUE`.
    pub fn set(self, key_value: &str) -> Self {
        self.flag("--set", key_value)
    }

    /// `--run NAME`: the run's iceoryx2 prefix.
    pub fn run_name(self, name: &str) -> Self {
        self.flag("--run", name)
    }

    /// `--attach`: wait for agents started by hand.
    pub fn attach(self) -> Self {
        self.arg("--attach")
    }

    /// `--connect-timeout SECONDS`.
    pub fn connect_timeout(self, seconds: f64) -> Self {
        self.flag("--connect-timeout", seconds.to_string())
    }

    /// `--deadline-ms MS`.
    pub fn deadline_ms(self, ms: u64) -> Self {
        self.flag("--deadline-ms", ms.to_string())
    }

    /// `--quiet`.
    pub fn quiet(self) -> Self {
        self.arg("--quiet")
    }

    /// `--force`.
    pub fn force(self) -> Self {
        self.arg("--force")
    }

    /// Runs in `dir` (keeps default outputs such as `runs/` and `initial.svg` out of the
    /// source tree). Default: the test's own working directory.
    pub fn cwd(mut self, dir: impl AsRef<Path>) -> Self {
        self.cwd = Some(dir.as_ref().to_path_buf());
        self
    }

    /// Where the world's stdout goes for [`Self::spawn`] (default: inherited).
    pub fn stdout(mut self, to: Stdio) -> Self {
        self.stdout = Some(to);
        self
    }

    /// Where the world's stderr goes for [`Self::spawn`] (default: inherited).
    pub fn stderr(mut self, to: Stdio) -> Self {
        self.stderr = Some(to);
        self
    }

    /// Starts the world with at most `n` open file descriptors (soft and hard limit, like
    /// `ulimit -n N`).
    pub fn fd_limit(mut self, n: u64) -> Self {
        self.fd_limit = Some(n);
        self
    }

    /// The command line, for failure messages: `tether-world run fig3-13 ...`.
    pub fn line(&self) -> String {
        std::iter::once("tether-world".to_string())
            .chain(self.args.iter().map(|a| a.to_string_lossy().into_owned()))
            .collect::<Vec<_>>()
            .join(" ")
    }

    /// The command, ready to run.
    pub fn command(self) -> Command {
        let mut cmd = clean("tether-world");
        cmd.args(&self.args);
        if let Some(dir) = self.cwd {
            cmd.current_dir(dir);
        }
        if let Some(to) = self.stdout {
            cmd.stdout(to);
        }
        if let Some(to) = self.stderr {
            cmd.stderr(to);
        }
        if let Some(n) = self.fd_limit {
            let limit = libc::rlimit {
                rlim_cur: n as libc::rlim_t,
                rlim_max: n as libc::rlim_t,
            };
            use std::os::unix::process::CommandExt;
            // SAFETY: setrlimit is async-signal-safe and touches nothing of the parent.
            unsafe {
                cmd.pre_exec(move || {
                    if libc::setrlimit(libc::RLIMIT_NOFILE, &limit) == 0 {
                        Ok(())
                    } else {
                        Err(std::io::Error::last_os_error())
                    }
                });
            }
        }
        cmd
    }

    /// Runs it to completion and returns what it printed.
    pub fn output(self) -> Output {
        let line = self.line();
        self.command()
            .output()
            .unwrap_or_else(|e| panic!("{line}: cannot start: {e}"))
    }

    /// Runs it to completion, asserts exit code 0 and returns what it printed.
    pub fn succeeds(self) -> Output {
        let line = self.line();
        let o = self.output();
        assert_eq!(o.status.code(), Some(0), "{line}\n{}", describe(&o));
        o
    }

    /// Starts it.
    pub fn spawn(self) -> Child {
        let line = self.line();
        self.command()
            .spawn()
            .unwrap_or_else(|e| panic!("{line}: cannot start: {e}"))
    }
}

/// Waits (looking every 20 ms) up to `limit` for `child` to exit; `None` if it is still
/// running then.
pub fn wait_for_exit(child: &mut Child, limit: Duration) -> Option<ExitStatus> {
    let until = Instant::now() + limit;
    loop {
        if let Some(status) = child.try_wait().expect("try_wait on a child") {
            return Some(status);
        }
        if Instant::now() > until {
            return None;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Asserts that every one of `children` exits within `limit` (by itself: a run that never
/// started, or whose world is gone); `what` says who they are in the failure message.
pub fn assert_all_exit(children: &mut [Child], limit: Duration, what: &str) {
    for c in children {
        assert!(
            wait_for_exit(c, limit).is_some(),
            "{what} did not exit within {limit:?}"
        );
    }
}

/// stdout as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// stderr as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Everything the command printed, for failure messages.
pub fn describe(o: &Output) -> String {
    format!(
        "exit {:?}\n--- stdout ---\n{}--- stderr ---\n{}",
        o.status.code(),
        stdout(o),
        stderr(o)
    )
}

/// The non-empty lines of `text`.
pub fn lines(text: &str) -> Vec<&str> {
    text.lines().filter(|l| !l.trim().is_empty()).collect()
}

/// Asserts that `text` shows no panic and no backtrace.
pub fn assert_no_panic(text: &str, context: &str) {
    for bad in [
        "panicked",
        "stack backtrace",
        "RUST_BACKTRACE",
        "thread 'main'",
    ] {
        assert!(
            !text.contains(bad),
            "{context}: output shows {bad:?}:\n{text}"
        );
    }
}

/// Asserts a failed command: exit code neither 0 nor a signal, and exactly one line on
/// stderr, with no panic; returns that line.
pub fn assert_one_line_failure(o: &Output, context: &str) -> String {
    assert!(
        o.status.code().is_some_and(|c| c != 0),
        "{context}: expected a non-zero exit code\n{}",
        describe(o)
    );
    let err = stderr(o);
    assert_no_panic(&err, context);
    assert_no_panic(&stdout(o), context);
    let l = lines(&err);
    assert_eq!(
        l.len(),
        1,
        "{context}: expected a one-line error on stderr\n{}",
        describe(o)
    );
    l[0].to_string()
}

/// Agents and obstacles of a scenario, as `validate` reports them ("ok X: 5 agents, 154
/// obstacles, ...").
pub fn counts(scenario: &str) -> (usize, usize) {
    let o = WorldCmd::validate([scenario]).succeeds();
    let out = stdout(&o);
    let after = out
        .split_once(": ")
        .unwrap_or_else(|| panic!("validate {scenario}: unexpected output {out:?}"))
        .1;
    let words: Vec<&str> = after.split_whitespace().collect();
    assert_eq!(words[1].trim_end_matches(','), "agents", "{out:?}");
    assert_eq!(words[3].trim_end_matches(','), "obstacles", "{out:?}");
    (
        words[0].parse().expect("agent count"),
        words[2].parse().expect("obstacle count"),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_builder_keeps_the_order_of_its_calls() {
        let cmd = WorldCmd::run("fig3-13")
            .inprocess()
            .update("sequential")
            .out("runs/x")
            .set("corridor.half_width=0.2")
            .quiet();
        assert_eq!(
            cmd.line(),
            "tether-world run fig3-13 --mode inprocess --update sequential --out runs/x \
             --set corridor.half_width=0.2 --quiet"
        );
        let cmd = WorldCmd::validate(["a.toml", "b.toml"]).connect_timeout(0.5);
        assert_eq!(
            cmd.line(),
            "tether-world validate a.toml b.toml --connect-timeout 0.5"
        );
    }
}
