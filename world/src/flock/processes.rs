//! The multi-process flock: every agent is its own process (`tether-agent` for the
//! followers, `tether-leader` for agent N), talking to the world through the link layer's
//! world end ([`tether_common::ipc::WorldEnd`], iceoryx2 today). [`Processes`] is a
//! [`Flock`], so the world loop is the one the in-process engine runs, and the trajectory is
//! the same byte for byte.
//!
//! Life cycle: create the run's services and publish its configuration; start the agents
//! (or, in attach mode, wait for a person to start them); wait until every agent said hello;
//! serve the steps; at the end tell every agent to stop, reap the children (killing those
//! that do not exit in time) and remove every iceoryx2 file of the run.
//!
//! Faults: `--kill` sends SIGKILL to an agent's process at the start of a step. An agent
//! that gives no input for a step is a fault of that step: `dead` when its process is gone
//! (`waitpid` for children, else whatever the transport tells: iceoryx2's dead-node list),
//! else `missed_deadline`. A dead agent is then handled by the [`FaultPolicy`]; a late one
//! just loses its step (its late input is thrown away) and is asked again at the next.
//! A restarted agent answers again from the next step, or, with a restart hold, the same
//! step once more ([`hold`]).

mod children;
mod hold;

use crate::flock::{AgentFault, FaultAction, Flock, Hops, Reply};
use crate::simulation::Event;
use children::Children;
use std::collections::BTreeSet;
use std::path::PathBuf;
use std::time::{Duration, Instant};
use tether_common::ipc::zenoh::Remote;
use tether_common::ipc::{
    self, Awaited, CreateError, Liveness, Received, RunConfig, StepError, WorldEnd,
};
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
    /// The agents that come over Zenoh and where the world listens (default: none, all over
    /// iceoryx2).
    pub remote: Option<Remote>,
}

impl Launch {
    /// Run `run`'s agents started by the world, 20 s to connect.
    pub fn new(run: impl Into<String>) -> Self {
        Self {
            run: run.into(),
            attach: false,
            connect_timeout: Duration::from_secs(20),
            bin_dir: None,
            remote: None,
        }
    }
}

/// Why the flock could not be started.
#[derive(Debug, Error)]
pub enum StartError {
    /// The run could not be created (a name in use, a system limit, the transport).
    #[error(transparent)]
    Create(#[from] CreateError),
    /// Waiting for the agents' hellos failed.
    #[error(transparent)]
    Step(#[from] StepError),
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
    /// A planned kill of an agent that may be on another host.
    #[error("--kill {agent}@{step}: agent {agent} comes over Zenoh from a process this world did not start, which it cannot signal (kill it where it runs, or run without --attach)")]
    RemoteKill {
        /// The agent.
        agent: AgentId,
        /// The step.
        step: u64,
    },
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
    link: Option<Box<dyn WorldEnd>>,
    children: Children,
    /// Agents whose process died and were frozen or removed.
    dead: BTreeSet<AgentId>,
    /// Messages received that were not the input asked for (never applied).
    pub rejected: u64,
    hops: Vec<Hops>,
    events: Vec<Event>,
    /// Restarted agents, to report when they answer again.
    rejoining: BTreeSet<AgentId>,
    /// With a restart hold only: every view sent to each agent, in order, to bring a
    /// restarted one up to its predecessor's state ([`hold`]).
    told: std::collections::BTreeMap<AgentId, Vec<View>>,
}

impl Processes {
    /// Creates the run's services, sends every agent `briefing`, and starts (or, in attach
    /// mode, awaits) them.
    pub fn start(briefing: &Briefing, launch: &Launch) -> Result<Self, StartError> {
        let n = briefing.agents;
        if n > ipc::MAX_AGENTS {
            return Err(StartError::TooManyAgents(n));
        }
        let config = RunConfig {
            run: launch.run.clone(),
            world_pid: std::process::id(),
            briefing: briefing.clone(),
        };
        if let (true, Some(remote)) = (launch.attach, &launch.remote) {
            let ids = remote.ids(n)?;
            if let Some(k) = briefing.plan.kills.iter().find(|k| ids.contains(&k.agent)) {
                return Err(StartError::RemoteKill {
                    agent: k.agent,
                    step: k.step,
                });
            }
        }
        // cleans dead runs and checks the machine's limits first
        let link = ipc::zenoh::open_world(&config, launch.remote.as_ref())?;
        let mut flock = Self {
            launch: launch.clone(),
            briefing: briefing.clone(),
            link: Some(link),
            children: Children::new(launch, n),
            dead: BTreeSet::new(),
            rejected: 0,
            hops: Vec::new(),
            events: Vec::new(),
            rejoining: BTreeSet::new(),
            told: Default::default(),
        };
        let ids: Vec<AgentId> = (1..=n as AgentId).collect();
        if launch.attach {
            eprintln!(
                "tether-world: run {:?} waits for its agents; start them with",
                launch.run
            );
            for &id in &ids {
                eprintln!("  {}", flock.children.command_line(id));
            }
        } else {
            for &id in &ids {
                flock.children.spawn(id)?;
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

    /// Waits for a hello from each of `ids`; returns those that never came.
    fn await_hello(
        &mut self,
        ids: &[AgentId],
        timeout: Duration,
    ) -> Result<Vec<AgentId>, StepError> {
        let (link, children) = (
            self.link.as_deref().expect("the link lives until shutdown"),
            &mut self.children,
        );
        // (an attached agent counts as alive until the timeout)
        let mut alive = |id: AgentId| children.liveness(id).is_none_or(|l| l.alive);
        let got = link.collect(ids, Awaited::Hello, timeout, &mut alive)?;
        Ok(ids
            .iter()
            .zip(&got)
            .filter(|(_, g)| g.input.is_none())
            .map(|(&id, _)| id)
            .collect())
    }

    fn link(&self) -> &dyn WorldEnd {
        self.link.as_deref().expect("the link lives until shutdown")
    }

    /// Whether agent `id`'s process is alive, how that is known, and its pid while it is.
    fn liveness(&mut self, id: AgentId) -> Liveness {
        let link = self.link.as_deref().expect("the link lives until shutdown");
        liveness(&mut self.children, link, id)
    }

    /// SIGKILLs agent `id` (a child, or an attached agent whose pid the transport knows).
    fn kill(&mut self, id: AgentId) {
        if let Some(pid) = self.liveness(id).pid {
            tracing::info!(agent = id, pid, "injected kill");
            // SAFETY: kill(2) on a pid we started or found as this run's agent.
            unsafe { libc::kill(pid as libc::pid_t, libc::SIGKILL) };
        }
    }

    /// Handles agent `id`, found dead at the step of `view` (the view it was sent), by the
    /// policy; returns its reply: its fault, or, with a restart hold, the new process's
    /// answer to `view` (the fault then goes to the flock's events, before the rejoin).
    fn bury(&mut self, view: &View, detected_by: Detection) -> Reply {
        let (id, step) = (view.agent, view.step);
        let detail = self
            .children
            .exit_status(id)
            .unwrap_or_else(|| match detected_by {
                Detection::Liveliness => "its Zenoh liveliness token went".into(),
                _ => "its process is gone".into(),
            });
        let action = match self.briefing.plan.on_fault {
            FaultPolicy::Freeze => FaultAction::Freeze,
            FaultPolicy::Remove => FaultAction::Remove,
            FaultPolicy::Restart => FaultAction::Restart,
        };
        if action != FaultAction::Restart {
            self.dead.insert(id);
            return Err(AgentFault::new(
                FaultKind::Dead,
                detail,
                detected_by,
                action,
            ));
        }
        let restarted_at = Instant::now();
        // The world cannot start a process on another host: an attached remote agent is
        // restarted by whoever started it, and the world waits for it to reconnect.
        let respawn = if self.launch.attach && self.children.is_remote(id) {
            eprintln!(
                "tether-world: agent {id} is gone; waiting {:.0} s for it to reconnect:\n  {}",
                self.launch.connect_timeout.as_secs_f64(),
                self.children.command_line(id)
            );
            Ok(())
        } else {
            self.children.spawn(id)
        };
        let restarted = respawn
            .map_err(|e| e.to_string())
            .and_then(|()| {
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
                let restart = |detail: String| {
                    AgentFault::new(FaultKind::Dead, detail, detected_by, FaultAction::Restart)
                };
                let detail = format!("{detail}; restarted at step {step}");
                match self.briefing.plan.restart_hold() {
                    Some(hold) => self.hold(view, restarted_at + hold, |held: &str| {
                        restart(format!("{detail}{held}"))
                    }),
                    None => {
                        self.rejoining.insert(id);
                        Err(restart(detail))
                    }
                }
            }
            Err(e) => {
                tracing::warn!(agent = id, error = %e, "restart failed: frozen");
                self.dead.insert(id);
                Err(AgentFault::new(
                    FaultKind::Dead,
                    format!("{detail}; restart failed ({e}), frozen"),
                    detected_by,
                    FaultAction::Freeze,
                ))
            }
        }
    }

    /// Counts `count` messages of agent `id` thrown away during `step`, and records them.
    fn note_rejected(&mut self, step: u64, id: AgentId, count: u64) {
        self.rejected += count;
        if count > 0 {
            self.events.push(Event::Rejected {
                step,
                agent: id,
                count,
            });
        }
    }

    /// Stops every agent, reaps the children and closes the link (which removes the
    /// transport's files of the run). Called by `Drop` too; safe to call twice.
    pub fn shutdown(&mut self) {
        let Some(link) = self.link.take() else { return };
        for id in 1..=link.agents() as AgentId {
            let _ = link.send_stop(id);
        }
        self.children.reap(Duration::from_secs(2));
        link.close();
    }
}

/// The hops of agent `id`'s input for `step`: the view sent at `sent` (0 if unknown), the
/// agent's four stamps, the world's receipt.
fn hops(id: AgentId, step: u64, sent: Option<u64>, agent_ns: [u64; 4], received_ns: u64) -> Hops {
    let [a, b, c, d] = agent_ns;
    Hops {
        agent: id,
        step,
        ns: [sent.unwrap_or(0), a, b, c, d, received_ns],
    }
}

/// Whether agent `id` is alive: by `waitpid` if it is a child, else by the transport.
fn liveness(children: &mut Children, link: &dyn WorldEnd, id: AgentId) -> Liveness {
    children.liveness(id).unwrap_or_else(|| link.liveness(id))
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
        if self.briefing.plan.restart_hold().is_some() {
            for &v in &asked {
                self.told.entry(v.agent).or_default().push(v.clone());
            }
        }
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
                self.link.as_deref().expect("the link lives until shutdown"),
                &mut self.children,
            );
            let mut alive = |id: AgentId| liveness(children, link, id).alive;
            let deadline = self.briefing.plan.deadline();
            link.collect(&ids, Awaited::Input(step), deadline, &mut alive)
        };
        let got = match got {
            Ok(g) => g,
            Err(e) => {
                let fault = AgentFault::new(
                    FaultKind::Ipc,
                    e.to_string(),
                    e.detected_by(),
                    FaultAction::Skip,
                );
                return views.iter().map(|_| Err(fault.clone())).collect();
            }
        };
        let mut answers = std::collections::BTreeMap::new();
        for ((&view, inbox), sent) in asked.iter().zip(got).zip(sent) {
            let id = view.agent;
            self.note_rejected(step, id, inbox.rejected);
            let reply = match inbox.input {
                Some(Received {
                    decision: Ok(d),
                    agent_ns,
                    received_ns,
                }) => {
                    self.hops.push(hops(id, step, sent, agent_ns, received_ns));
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
                    Liveness {
                        alive: false,
                        detected_by,
                        ..
                    } => self.bury(view, detected_by),
                    Liveness { alive: true, .. } => Err(AgentFault::new(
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
