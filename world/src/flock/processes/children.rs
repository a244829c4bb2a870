//! The agent processes the world started itself: spawned (the leader as `tether-leader`,
//! followers as `tether-agent`), asked whether they live (`waitpid`), and reaped at the end.

use super::{Launch, StartError};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};
use tether_common::ipc::Liveness;
use tether_common::plan::Detection;
use tether_common::AgentId;

/// The children of one run, by agent id.
pub(super) struct Children {
    run: String,
    agents: usize,
    bin_dir: Option<PathBuf>,
    list: Vec<(AgentId, Child)>,
}

impl Children {
    /// None yet, for a run of `agents` agents started as `launch` says.
    pub(super) fn new(launch: &Launch, agents: usize) -> Self {
        Self {
            run: launch.run.clone(),
            agents,
            bin_dir: launch.bin_dir.clone(),
            list: Vec::new(),
        }
    }

    /// Where `tether-agent` and `tether-leader` are: as given, else beside this executable.
    fn bin_dir(&self) -> PathBuf {
        self.bin_dir.clone().unwrap_or_else(|| {
            std::env::current_exe()
                .ok()
                .and_then(|p| p.parent().map(Path::to_path_buf))
                .unwrap_or_else(|| PathBuf::from("."))
        })
    }

    /// Starts the process of agent `id` (replacing a previous child of that id).
    pub(super) fn spawn(&mut self, id: AgentId) -> Result<(), StartError> {
        let leader = id as usize == self.agents;
        let path = self.bin_dir().join(if leader {
            "tether-leader"
        } else {
            "tether-agent"
        });
        let mut cmd = Command::new(&path);
        cmd.args(["--run", &self.run]);
        if !leader {
            cmd.args(["--id", &id.to_string()]);
        }
        // Its own process group: a Ctrl-C on the terminal reaches the world only, which then
        // stops the flock in order.
        std::os::unix::process::CommandExt::process_group(&mut cmd, 0);
        let child = cmd
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .spawn()
            .map_err(|source| StartError::Spawn {
                path: path.display().to_string(),
                source,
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
