//! The agent processes the world started itself: spawned (the leader as `tether-leader`,
//! followers as `tether-agent`, or the command `--agent ID=COMMAND` gave for the id, with
//! how to join in its environment: [`ENV_RUN`], ...), asked whether they live (`waitpid`),
//! and reaped at the end.

use super::{Launch, StartError};
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};
use tether_common::ipc::Liveness;
use tether_common::plan::Detection;
use tether_common::AgentId;

/// The run an agent process joins (what `tether-agent` gets as `--run`).
pub const ENV_RUN: &str = "TETHER_RUN";
/// Its id (`--id`; the leader's too).
pub const ENV_ID: &str = "TETHER_ID";
/// The world's Zenoh endpoint, for an agent that joins over Zenoh (`--connect`).
pub const ENV_CONNECT: &str = "TETHER_CONNECT";
/// The Zenoh configuration file it builds on (`--zenoh-config`).
pub const ENV_ZENOH_CONFIG: &str = "TETHER_ZENOH_CONFIG";
/// Its bundle of the run's keystore (`--keys`).
pub const ENV_KEYS: &str = "TETHER_KEYS";

/// The children of one run, by agent id.
pub(super) struct Children {
    run: String,
    agents: usize,
    /// The agents that connect over Zenoh, and the flags that tell them where.
    remote: BTreeSet<AgentId>,
    connect: Vec<String>,
    /// The keystore whose bundle each remote agent gets (`--keys KEYS/agent-<id>`).
    keystore: Option<PathBuf>,
    bin_dir: Option<PathBuf>,
    /// The commands of `--agent`, by id.
    commands: BTreeMap<AgentId, Vec<String>>,
    /// With `--pin`: the CPUs agents go round ([`super::affinity`]).
    cpus: Option<Vec<usize>>,
    list: Vec<(AgentId, Child)>,
}

impl Children {
    /// None yet, for a run of `agents` agents started as `launch` says, `commands` in place
    /// of the agent binaries for their ids.
    pub(super) fn new(
        launch: &Launch,
        agents: usize,
        commands: &BTreeMap<AgentId, Vec<String>>,
    ) -> Self {
        let remote = launch.remote.as_ref();
        let mut connect = Vec::new();
        if let Some(r) = remote {
            connect.extend(["--connect".to_string(), r.settings.endpoint.clone()]);
            if let Some(file) = &r.settings.file {
                let file = std::path::absolute(file).unwrap_or_else(|_| file.clone());
                connect.extend(["--zenoh-config".to_string(), file.display().to_string()]);
            }
        }
        Self {
            run: launch.run.clone(),
            agents,
            remote: remote.and_then(|r| r.ids(agents).ok()).unwrap_or_default(),
            connect,
            keystore: launch
                .keystore
                .as_ref()
                .map(|k| std::path::absolute(k).unwrap_or_else(|_| k.clone())),
            bin_dir: launch.bin_dir.clone(),
            commands: commands.clone(),
            cpus: Some(super::affinity::allowed()).filter(|c| launch.pin && !c.is_empty()),
            list: Vec::new(),
        }
    }

    /// Where `tether-agent` and `tether-leader` are: as given (made absolute against the
    /// current directory), else beside this executable.
    fn bin_dir(&self) -> PathBuf {
        let dir = self.bin_dir.clone().unwrap_or_else(|| {
            std::env::current_exe()
                .ok()
                .and_then(|p| p.parent().map(Path::to_path_buf))
                .unwrap_or_else(|| PathBuf::from("."))
        });
        std::path::absolute(&dir).unwrap_or(dir)
    }

    /// Whether agent `id` connects over Zenoh.
    pub(super) fn is_remote(&self, id: AgentId) -> bool {
        self.remote.contains(&id)
    }

    /// The program and arguments that run agent `id`: `tether-leader --run R` for the
    /// leader (id N), `tether-agent --run R --id ID` for a follower, and for a remote agent
    /// `--connect ENDPOINT` (and `--zenoh-config FILE`).
    fn program(&self, id: AgentId) -> (PathBuf, Vec<String>) {
        if let Some((program, args)) = self.commands.get(&id).and_then(|w| w.split_first()) {
            return (PathBuf::from(program), args.to_vec());
        }
        let leader = id as usize == self.agents;
        let path = self.bin_dir().join(if leader {
            "tether-leader"
        } else {
            "tether-agent"
        });
        let mut args = vec!["--run".to_string(), self.run.clone()];
        if !leader {
            args.extend(["--id".to_string(), id.to_string()]);
        }
        if self.is_remote(id) {
            args.extend(self.connect.iter().cloned());
            if let Some(keys) = &self.keystore {
                let bundle = keys.join(format!("agent-{id}"));
                args.extend(["--keys".to_string(), bundle.display().to_string()]);
            }
        }
        (path, args)
    }

    /// What agent `id`'s process finds in its environment: the flags of `tether-agent` as
    /// variables, for any program.
    fn env(&self, id: AgentId) -> Vec<(&'static str, String)> {
        let mut env = vec![(ENV_RUN, self.run.clone()), (ENV_ID, id.to_string())];
        if self.is_remote(id) {
            let flag = |name: &str| {
                let k = self.connect.iter().position(|w| w == name)?;
                self.connect.get(k + 1).cloned()
            };
            env.extend(flag("--connect").map(|v| (ENV_CONNECT, v)));
            env.extend(flag("--zenoh-config").map(|v| (ENV_ZENOH_CONFIG, v)));
            if let Some(keys) = &self.keystore {
                let bundle = keys.join(format!("agent-{id}"));
                env.push((ENV_KEYS, bundle.display().to_string()));
            }
        }
        env
    }

    /// The shell command that starts agent `id` by hand, as attach mode prints it: the
    /// binary's absolute path, then its flags, each quoted for a POSIX shell if it needs it;
    /// an `--agent` command behind its environment.
    pub(super) fn command_line(&self, id: AgentId) -> String {
        let (path, args) = self.program(id);
        let env = match self.commands.contains_key(&id) {
            true => self.env(id),
            false => Vec::new(),
        };
        env.into_iter()
            .map(|(k, v)| format!("{k}={}", shell_quote(&v)))
            .chain(std::iter::once(shell_quote(&path.display().to_string())))
            .chain(args.iter().map(|a| shell_quote(a)))
            .collect::<Vec<_>>()
            .join(" ")
    }

    /// Starts the process of agent `id` (replacing a previous child of that id).
    pub(super) fn spawn(&mut self, id: AgentId) -> Result<(), StartError> {
        let (path, args) = self.program(id);
        let mut cmd = Command::new(&path);
        cmd.args(&args).envs(self.env(id));
        // past its --connect-timeout, the agent waits for the configuration while we live
        cmd.env(
            tether_common::ipc::iceoryx2::ENV_WORLD_PID,
            std::process::id().to_string(),
        );
        // Its own process group: a Ctrl-C on the terminal reaches the world only, which then
        // stops the flock in order.
        std::os::unix::process::CommandExt::process_group(&mut cmd, 0);
        let cpu = self
            .cpus
            .as_ref()
            .map(|cpus| super::affinity::cpu_of(id, cpus));
        // SAFETY: getpid is async-signal-safe.
        let world = unsafe { libc::getpid() };
        // SAFETY: between fork and exec the closure only makes the prctl, getppid, raise and
        // sched_setaffinity syscalls (async-signal-safe, no allocation); a CPU it cannot
        // take is no error.
        unsafe {
            std::os::unix::process::CommandExt::pre_exec(&mut cmd, move || {
                // the agent dies with the world (a killed supervisor takes the engine, and
                // so every agent, down at once); if the world is already gone, so is it
                libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL, 0, 0, 0);
                if libc::getppid() != world {
                    libc::raise(libc::SIGKILL);
                }
                if let Some(cpu) = cpu {
                    super::affinity::pin(cpu);
                }
                Ok(())
            });
        }
        let child = cmd
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .spawn()
            .map_err(|source| match self.commands.get(&id) {
                Some(words) => StartError::SpawnCommand {
                    id,
                    command: words.join(" "),
                    source,
                },
                None => StartError::Spawn {
                    path: path.display().to_string(),
                    source,
                },
            })?;
        self.list.retain(|(i, _)| *i != id);
        self.list.push((id, child));
        Ok(())
    }

    /// Whether child `id` lives, by `waitpid`, with its pid while it does; `None` if agent
    /// `id` is not a child (attached).
    pub(super) fn liveness(&mut self, id: AgentId) -> Option<Liveness> {
        let (_, child) = self.list.iter_mut().find(|(i, _)| *i == id)?;
        // never hand out the pid of a child already reaped: it may belong to another process now
        let alive = matches!(child.try_wait(), Ok(None));
        Some(Liveness {
            alive,
            pid: alive.then(|| child.id()),
            detected_by: Detection::Waitpid,
        })
    }

    /// How child `id` exited, if it is a child and has.
    pub(super) fn exit_status(&mut self, id: AgentId) -> Option<String> {
        let (_, child) = self.list.iter_mut().find(|(i, _)| *i == id)?;
        match child.try_wait() {
            Ok(Some(status)) => Some(format!("process exited ({status})")),
            _ => None,
        }
    }

    /// Waits up to `grace` in all for every child to exit (checking every 10 ms), and kills
    /// those still running then.
    pub(super) fn reap(&mut self, grace: Duration) {
        let until = Instant::now() + grace;
        for (id, child) in &mut self.list {
            loop {
                match child.try_wait() {
                    Ok(Some(_)) => break,
                    Ok(None) if Instant::now() < until => {
                        std::thread::sleep(Duration::from_millis(10))
                    }
                    _ => {
                        tracing::warn!(agent = *id, "did not stop in time: killed");
                        let _ = child.kill();
                        let _ = child.wait();
                        break;
                    }
                }
            }
        }
    }
}

/// `word` as one word for a POSIX shell: as is if it has only safe characters, else in
/// single quotes (a quote inside written `'\''`).
fn shell_quote(word: &str) -> String {
    let safe = |c: char| c.is_ascii_alphanumeric() || "/._-+=:,@%".contains(c);
    if !word.is_empty() && word.chars().all(safe) {
        word.to_string()
    } else {
        format!("'{}'", word.replace('\'', r"'\''"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plain_words_stay_and_others_are_single_quoted() {
        assert_eq!(
            shell_quote("/opt/bin/tether-agent"),
            "/opt/bin/tether-agent"
        );
        assert_eq!(shell_quote("a b"), "'a b'");
        assert_eq!(shell_quote("it's"), r"'it'\''s'");
        assert_eq!(shell_quote(""), "''");
    }

    #[test]
    fn attach_commands_name_absolute_binaries_and_the_run() {
        let mut launch = Launch::new("demo13");
        launch.bin_dir = Some(PathBuf::from("some dir"));
        let commands =
            BTreeMap::from([(3, vec!["python3".into(), "-m".into(), "my agent".into()])]);
        let c = Children::new(&launch, 5, &commands);
        assert_eq!(
            c.command_line(3),
            "TETHER_RUN=demo13 TETHER_ID=3 python3 -m 'my agent'"
        );
        let dir = std::env::current_dir().unwrap().join("some dir");
        let bin = |name: &str| shell_quote(&dir.join(name).display().to_string());
        assert!(
            bin("tether-agent").starts_with("'/"),
            "{}",
            bin("tether-agent")
        );
        assert_eq!(
            c.command_line(2),
            format!("{} --run demo13 --id 2", bin("tether-agent"))
        );
        assert_eq!(
            c.command_line(5),
            format!("{} --run demo13", bin("tether-leader"))
        );
    }
}
