//! The multi-process flock: every agent is its own process (`tether-agent` for the
//! followers, `tether-leader` for agent N), talking to the world over iceoryx2
//! ([`tether_common::ipc`]). [`Processes`] is a [`Flock`], so the world loop is the one the
//! in-process engine runs, and the trajectory is the same byte for byte.
//!
//! Life cycle: create the run's services and publish its configuration; start the agents
//! (or, in attach mode, wait for a person to start them); wait until every agent said hello;
//! serve the steps; at the end tell every agent to stop, reap the children (killing those
//! that do not exit in time) and remove every iceoryx2 file of the run.
//!
//! Faults: `--kill` sends SIGKILL to an agent's process at the start of a step. An agent
//! that gives no input for a step is a fault of that step: `dead` when its process is gone
//! (`waitpid` for children, iceoryx2's dead-node list for attached agents), else
//! `missed_deadline`. A dead agent is then handled by the [`FaultPolicy`]; a late one just
//! loses its step (its late input is thrown away) and is asked again at the next.

use crate::flock::{AgentFault, FaultAction, Flock, Hops, Reply};
use crate::simulation::Event;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};
use tether_common::ipc::{self, IpcError, Received, RunConfig, WorldLink};
use tether_common::plan::{Detection, FaultKind, FaultPolicy, Injection};
use tether_common::{AgentId, Briefing, View};
use thiserror::Error;

/// How the agent processes of a run are hosted: what `world.json` does not record, because
/// it belongs to this machine and this sitting, not to the run.
#[derive(Debug, Clone)]
pub struct Launch {
    /// The run's name (its iceoryx2 prefix).
    pub run: String,
    /// Wait for agents started by hand instead of starting them.
    pub attach: bool,
    /// How long the world waits for every agent to connect (and a restarted one to rejoin).
    pub connect_timeout: Duration,
    /// Where `tether-agent` and `tether-leader` are (default: beside this executable).
    pub bin_dir: Option<PathBuf>,
}

impl Launch {
    /// Run `run`'s agents started by the world, 20 s to connect.
    pub fn new(run: impl Into<String>) -> Self {
        Self {
            run: run.into(),
            attach: false,
            connect_timeout: Duration::from_secs(20),
            bin_dir: None,
        }
    }
}

/// Why the flock could not be started.
#[derive(Debug, Error)]
pub enum StartError {
    /// iceoryx2 refused.
    #[error(transparent)]
    Ipc(#[from] IpcError),
    /// More agents than the services are sized for.
    #[error("{0} agents: processes mode supports at most {max}", max = ipc::MAX_AGENTS)]
    TooManyAgents(usize),
    /// An agent binary is missing or would not start.
    #[error(
        "cannot start {path}: {source} (build every binary: cargo build --release --workspace)"
    )]
    Spawn {
        /// The binary.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// A system limit too low for this flock.
    #[error("{0}")]
    Limit(String),
    /// Some agents never said hello.
    #[error("agents {missing:?} did not connect within {secs:.0} s{hint}")]
    NotConnected {
        /// Their ids.
        missing: Vec<AgentId>,
        /// The timeout.
        secs: f64,
        /// What to do.
        hint: String,
    },
}

/// The agents as processes.
pub struct Processes {
    launch: Launch,
    briefing: Briefing,
    agents: usize,
    link: Option<WorldLink>,
    children: Vec<(AgentId, Child)>,
    /// Agents whose process died and were frozen or removed.
    dead: BTreeSet<AgentId>,
    /// Messages received that were not the input asked for (never applied).
    pub rejected: u64,
    hops: Vec<Hops>,
    events: Vec<Event>,
    /// Restarted agents, to report when they answer again.
    rejoining: BTreeSet<AgentId>,
}

fn bin_dir(launch: &Launch) -> PathBuf {
    launch.bin_dir.clone().unwrap_or_else(|| {
        std::env::current_exe()
            .ok()
            .and_then(|p| p.parent().map(Path::to_path_buf))
            .unwrap_or_else(|| PathBuf::from("."))
    })
}

/// Raises the soft limit of open files to the hard limit; returns the limit in force.
fn raise_fd_limit() -> u64 {
    let mut lim = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    // SAFETY: getrlimit/setrlimit read and write the struct we own.
    unsafe {
        if libc::getrlimit(libc::RLIMIT_NOFILE, &mut lim) != 0 {
            return u64::MAX;
        }
        if lim.rlim_cur < lim.rlim_max {
            let raised = libc::rlimit {
                rlim_cur: lim.rlim_max,
                rlim_max: lim.rlim_max,
            };
            if libc::setrlimit(libc::RLIMIT_NOFILE, &raised) == 0 {
                return raised.rlim_cur;
            }
        }
        lim.rlim_cur
    }
}

/// Free bytes of the shared-memory file system.
fn shm_free() -> Option<u64> {
    let path = std::ffi::CString::new("/dev/shm").expect("no NUL");
    // SAFETY: statvfs writes into the struct we own; the path is NUL-terminated.
    unsafe {
        let mut st: libc::statvfs = std::mem::zeroed();
        (libc::statvfs(path.as_ptr(), &mut st) == 0)
            .then(|| st.f_bavail as u64 * st.f_frsize as u64)
    }
}

/// Checks that the machine's limits fit a flock of `n`: the world holds about 10 file
/// descriptors per agent (measured: 68 for 5 agents, 658 for 64) and the run maps about
/// 20 KB of shared memory per agent (1.4 MB for 64); the margins here are generous.
pub fn check_limits(n: usize, open_files: u64, shm_free: Option<u64>) -> Result<(), String> {
    let files = 32 + 12 * n as u64;
    if open_files < files {
        return Err(format!(
            "{n} agents need about {files} open files in the world, the limit is {open_files}: raise it (ulimit -n {files})"
        ));
    }
    let shm = (4 << 20) + (100 << 10) * n as u64;
    if let Some(free) = shm_free.filter(|&f| f < shm) {
        return Err(format!(
            "{n} agents need about {} MB of shared memory, /dev/shm has {} MB free: enlarge it (in docker: --shm-size)",
            shm >> 20,
            free >> 20
        ));
    }
    Ok(())
}

impl Processes {
    /// Creates the run's services, sends every agent `briefing`, and starts (or, in attach
    /// mode, awaits) them.
    pub fn start(briefing: &Briefing, launch: &Launch) -> Result<Self, StartError> {
        let n = briefing.agents;
        if n > ipc::MAX_AGENTS {
            return Err(StartError::TooManyAgents(n));
        }
        for dead in ipc::clean_dead_runs() {
            tracing::info!(run = %dead, "removed the iceoryx2 files of a dead run");
        }
        check_limits(n, raise_fd_limit(), shm_free()).map_err(StartError::Limit)?;
        let config = RunConfig {
            run: launch.run.clone(),
            world_pid: std::process::id(),
            briefing: briefing.clone(),
        };
        let link = match WorldLink::create(&config) {
            Ok(link) => link,
            // A live world holds the name: its files are not ours to remove.
            Err(e @ IpcError::RunInUse(_)) => return Err(e.into()),
            Err(e) => {
                let _ = ipc::remove_run_files(&launch.run);
                return Err(e.into());
            }
        };
        let mut flock = Self {
            launch: launch.clone(),
            briefing: briefing.clone(),
            agents: n,
            link: Some(link),
            children: Vec::new(),
            dead: BTreeSet::new(),
            rejected: 0,
            hops: Vec::new(),
            events: Vec::new(),
            rejoining: BTreeSet::new(),
        };
        let ids: Vec<AgentId> = (1..=n as AgentId).collect();
        if launch.attach {
            eprintln!(
                "tether-world: run {:?} waits for its agents; start them with",
                launch.run
            );
            for &id in &ids[..n - 1] {
                eprintln!("  tether-agent --run {} --id {id}", launch.run);
            }
            eprintln!("  tether-leader --run {}", launch.run);
        } else {
            for &id in &ids {
                flock.spawn(id)?;
            }
        }
        let missing = flock.await_hello(&ids, launch.connect_timeout)?;
        if !missing.is_empty() {
            let hint = if launch.attach {
                String::new()
            } else {
                " (see their errors above)".into()
            };
            return Err(StartError::NotConnected {
                missing,
                secs: launch.connect_timeout.as_secs_f64(),
                hint,
            });
        }
        Ok(flock)
    }

    /// Starts the process of agent `id`.
    fn spawn(&mut self, id: AgentId) -> Result<(), StartError> {
        let leader = id as usize == self.agents;
        let path = bin_dir(&self.launch).join(if leader {
            "tether-leader"
        } else {
            "tether-agent"
        });
        let mut cmd = Command::new(&path);
        cmd.args(["--run", &self.launch.run]);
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
        self.children.retain(|(i, _)| *i != id);
        self.children.push((id, child));
        Ok(())
    }

    /// Waits for a hello from each of `ids`; returns those that never came.
    fn await_hello(
        &mut self,
        ids: &[AgentId],
        timeout: Duration,
    ) -> Result<Vec<AgentId>, IpcError> {
        let (link, children) = (
            self.link.as_ref().expect("the link lives until shutdown"),
            &mut self.children,
        );
        let mut alive = |id: AgentId| child_alive(children, id).unwrap_or(true);
        let got = link.collect(ids, 0, true, timeout, &mut alive)?;
        Ok(ids
            .iter()
            .zip(&got)
            .filter(|(_, g)| g.input.is_none())
            .map(|(&id, _)| id)
            .collect())
    }

    fn link(&self) -> &WorldLink {
        self.link.as_ref().expect("the link lives until shutdown")
    }

    /// Whether agent `id`'s process is alive, and how that is known.
    fn liveness(&mut self, id: AgentId) -> (bool, Detection) {
        match child_alive(&mut self.children, id) {
            Some(alive) => (alive, Detection::Waitpid),
            None => (
                self.link().agent_node(id).is_none_or(|(alive, _)| alive),
                Detection::DeadNodeList,
            ),
        }
    }

    /// SIGKILLs agent `id` (a child, or an attached agent found by its iceoryx2 node).
    fn kill(&mut self, id: AgentId) {
        let pid = match self.children.iter_mut().find(|(i, _)| *i == id) {
            // never signal a child already reaped: its pid may belong to another process now
            Some((_, child)) => matches!(child.try_wait(), Ok(None)).then(|| child.id()),
            None => self
                .link()
                .agent_node(id)
                .filter(|(alive, _)| *alive)
                .map(|(_, pid)| pid),
        };
        if let Some(pid) = pid {
            tracing::info!(agent = id, pid, "injected kill");
            // SAFETY: kill(2) on a pid we started or found as this run's agent.
            unsafe { libc::kill(pid as libc::pid_t, libc::SIGKILL) };
        }
    }

    /// Handles agent `id`, found dead at `step`, by the policy; returns its fault.
    fn bury(&mut self, id: AgentId, step: u64, detected_by: Detection) -> AgentFault {
        let detail = self
            .exit_status(id)
            .unwrap_or_else(|| "its process is gone".into());
        let action = match self.briefing.plan.on_fault {
            FaultPolicy::Freeze => FaultAction::Freeze,
            FaultPolicy::Remove => FaultAction::Remove,
            FaultPolicy::Restart => FaultAction::Restart,
        };
        if action != FaultAction::Restart {
            self.dead.insert(id);
            return AgentFault::new(FaultKind::Dead, detail, detected_by, action);
        }
        let restarted = self.spawn(id).map_err(|e| e.to_string()).and_then(|()| {
            let missing = self
                .await_hello(&[id], self.launch.connect_timeout)
                .map_err(|e| e.to_string())?;
            if missing.is_empty() {
                Ok(())
            } else {
                Err("the new process did not connect".into())
            }
        });
        match restarted {
            Ok(()) => {
                self.rejoining.insert(id);
                AgentFault::new(
                    FaultKind::Dead,
                    format!("{detail}; restarted at step {step}"),
                    detected_by,
                    FaultAction::Restart,
                )
            }
            Err(e) => {
                tracing::warn!(agent = id, error = %e, "restart failed: frozen");
                self.dead.insert(id);
                AgentFault::new(
                    FaultKind::Dead,
                    format!("{detail}; restart failed ({e}), frozen"),
                    detected_by,
                    FaultAction::Freeze,
                )
            }
        }
    }

    fn exit_status(&mut self, id: AgentId) -> Option<String> {
        let (_, child) = self.children.iter_mut().find(|(i, _)| *i == id)?;
        match child.try_wait() {
            Ok(Some(status)) => Some(format!("process exited ({status})")),
            _ => None,
        }
    }

    /// Stops every agent, reaps the children and removes the run's iceoryx2 files. Called by
    /// `Drop` too; safe to call twice.
    pub fn shutdown(&mut self) {
        let Some(link) = self.link.take() else { return };
        for id in 1..=link.agents() as AgentId {
            let _ = link.send_stop(id);
        }
        let until = Instant::now() + Duration::from_secs(2);
        for (id, child) in &mut self.children {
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
        drop(link);
        match ipc::remove_run_files(&self.launch.run) {
            Ok(n) => {
                tracing::debug!(files = n, run = %self.launch.run, "removed the run's iceoryx2 files")
            }
            Err(e) => tracing::warn!(error = %e, "could not remove the run's iceoryx2 files"),
        }
    }
}

/// Whether child `id` is alive; `None` if it is not a child (attached).
fn child_alive(children: &mut [(AgentId, Child)], id: AgentId) -> Option<bool> {
    let (_, child) = children.iter_mut().find(|(i, _)| *i == id)?;
    Some(matches!(child.try_wait(), Ok(None)))
}

impl Drop for Processes {
    fn drop(&mut self) {
        self.shutdown();
    }
}

impl Flock for Processes {
    fn take_hops(&mut self) -> Vec<Hops> {
        std::mem::take(&mut self.hops)
    }

    fn take_events(&mut self) -> Vec<Event> {
        std::mem::take(&mut self.events)
    }

    fn decide(&mut self, views: &[View]) -> Vec<Reply> {
        let step = views.first().map_or(0, |v| v.step);
        let kills: Vec<AgentId> = self
            .briefing
            .plan
            .kills
            .iter()
            .filter(|k| {
                k.step == step
                    && !self.dead.contains(&k.agent)
                    && views.iter().any(|v| v.agent == k.agent)
            })
            .map(|k| k.agent)
            .collect();
        for id in kills {
            self.events.push(Event::Injected {
                step,
                agent: id,
                fault: Injection::Kill,
            });
            self.kill(id);
        }
        for plan in self
            .briefing
            .plan
            .faults
            .iter()
            .filter(|p| p.step == step && views.iter().any(|v| v.agent == p.agent))
        {
            if !self.dead.contains(&plan.agent) {
                self.events.push(Event::Injected {
                    step,
                    agent: plan.agent,
                    fault: plan.kind.injection(),
                });
            }
        }
        let asked: Vec<&View> = views
            .iter()
            .filter(|v| !self.dead.contains(&v.agent))
            .collect();
        let mut sent = Vec::with_capacity(asked.len());
        {
            let _publish = tracing::trace_span!("publish_views").entered();
            for v in &asked {
                sent.push(
                    self.link()
                        .send_view(v)
                        .map_err(|e| tracing::warn!(agent = v.agent, error = %e, "view not sent"))
                        .ok(),
                );
            }
        }
        let ids: Vec<AgentId> = asked.iter().map(|v| v.agent).collect();
        let got = {
            let _collect = tracing::trace_span!("collect_inputs", step).entered();
            let (link, children) = (
                self.link.as_ref().expect("the link lives until shutdown"),
                &mut self.children,
            );
            let mut alive = |id: AgentId| match child_alive(children, id) {
                Some(a) => a,
                None => link.agent_node(id).is_none_or(|(a, _)| a),
            };
            link.collect(&ids, step, false, self.briefing.plan.deadline(), &mut alive)
        };
        let got = match got {
            Ok(g) => g,
            Err(e) => {
                let fault = AgentFault::new(
                    FaultKind::Ipc,
                    e.to_string(),
                    Detection::Iceoryx2,
                    FaultAction::Skip,
                );
                return views.iter().map(|_| Err(fault.clone())).collect();
            }
        };
        let mut answers = std::collections::BTreeMap::new();
        for ((&id, inbox), sent) in ids.iter().zip(got).zip(sent) {
            self.rejected += inbox.rejected;
            if inbox.rejected > 0 {
                self.events.push(Event::Rejected {
                    step,
                    agent: id,
                    count: inbox.rejected,
                });
            }
            let reply = match inbox.input {
                Some(Received {
                    decision: Ok(d),
                    agent_ns,
                    received_ns,
                }) => {
                    let s = sent.unwrap_or(0);
                    self.hops.push(Hops {
                        agent: id,
                        step,
                        ns: [
                            s,
                            agent_ns[0],
                            agent_ns[1],
                            agent_ns[2],
                            agent_ns[3],
                            received_ns,
                        ],
                    });
                    if self.rejoining.remove(&id) {
                        self.events.push(Event::Rejoined { step, agent: id });
                    }
                    Ok(d)
                }
                Some(Received {
                    decision: Err(e), ..
                }) => Err(AgentFault::new(
                    FaultKind::InvalidInput,
                    e.to_string(),
                    Detection::InputCheck,
                    FaultAction::Skip,
                )),
                None => match self.liveness(id) {
                    (false, how) => Err(self.bury(id, step, how)),
                    (true, _) => Err(AgentFault::new(
                        FaultKind::MissedDeadline,
                        format!(
                            "no input within {} ms",
                            self.briefing.plan.deadline().as_millis()
                        ),
                        Detection::Deadline,
                        FaultAction::Skip,
                    )),
                },
            };
            answers.insert(id, reply);
        }
        views
            .iter()
            .map(|v| {
                answers
                    .remove(&v.agent)
                    .unwrap_or_else(|| Err(AgentFault::frozen()))
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limits_name_what_to_raise() {
        assert!(check_limits(5, 1024, Some(64 << 20)).is_ok());
        let e = check_limits(64, 256, Some(64 << 20)).unwrap_err();
        assert!(
            e.contains("ulimit -n 800") && e.contains("limit is 256"),
            "{e}"
        );
        let e = check_limits(64, 4096, Some(2 << 20)).unwrap_err();
        assert!(
            e.contains("/dev/shm has 2 MB free") && e.contains("--shm-size"),
            "{e}"
        );
    }
}
