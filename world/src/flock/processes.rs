//! The multi-process flock: every agent is its own process (`tether-agent` for the
//! followers, `tether-leader` for agent N), talking to the world through the link layer's
//! world end ([`tether_common::ipc::WorldEnd`], iceoryx2 today). [`Processes`] is a
//! [`Flock`](crate::flock::Flock) ([`step`]), so the world loop is the one the in-process
//! engine runs, and the trajectory is the same byte for byte.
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
//!
//! Paced (`--pace-ms`), the world waits for no one: it applies what came by each tick
//! ([`paced`]), and a slow agent decides on the newest view once it is free.

mod affinity;
mod children;
mod exposure;
mod hold;
mod paced;
mod step;
mod wait;

use crate::report::Event;
use crate::report::{AgentFault, FaultAction, Hops, Reply};
use children::Children;
use exposure::exposure;
use std::collections::BTreeSet;
use std::path::PathBuf;
use std::time::{Duration, Instant};
use tether_common::ipc::Remote;
use tether_common::ipc::{
    self, Awaited, CreateError, Inbox, Liveness, RunConfig, StepError, WorldEnd,
};
use tether_common::plan::{Detection, FaultKind, FaultPolicy};
use tether_common::wire::WireError;
use tether_common::{AgentId, Briefing, Decision, View};
use thiserror::Error;
use wait::HelloWait;

/// How the agent processes of a run are hosted: what `world.json` does not record, because
/// it belongs to this machine and this sitting, not to the run.
#[derive(Debug, Clone)]
pub struct Launch {
    /// The run's name (its iceoryx2 prefix).
    pub run: String,
    /// Wait for agents started by hand instead of starting them.
    pub attach: bool,
    /// How long the world waits for every agent to connect (once per 64 agents at the
    /// start, and again from each hello: [`wait::HelloWait`]) and a restarted one to rejoin.
    pub connect_timeout: Duration,
    /// Where `tether-agent` and `tether-leader` are (default: beside this executable).
    pub bin_dir: Option<PathBuf>,
    /// Pin the world and each agent it starts to one CPU ([`affinity`]; default off).
    pub pin: bool,
    /// The agents that come over Zenoh and where the world listens (default: none, all over
    /// iceoryx2).
    pub remote: Option<Remote>,
    /// The keystore of `--keys`: the agents the world starts get their bundle of it.
    pub keystore: Option<PathBuf>,
    /// `--insecure`: listening beyond loopback without mutual TLS is allowed.
    pub insecure: bool,
}

impl Launch {
    /// Run `run`'s agents started by the world, 20 s to connect.
    pub fn new(run: impl Into<String>) -> Self {
        Self {
            run: run.into(),
            attach: false,
            connect_timeout: Duration::from_secs(20),
            bin_dir: None,
            pin: false,
            remote: None,
            keystore: None,
            insecure: false,
        }
    }
}

/// How long one wait for hellos lasts before the world looks whether a signal came.
const HELLO_SLICE: Duration = Duration::from_millis(100);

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
    #[error("{0} agents: processes mode supports at most {max}", max = ipc::MAX_PROCESS_AGENTS)]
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
    /// An `--agent` command that would not start.
    #[error("--agent {id}={command}: cannot start it: {source}")]
    SpawnCommand {
        /// The agent.
        id: AgentId,
        /// The command's words.
        command: String,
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
    /// A listening endpoint beyond loopback without mutual TLS, and no `--insecure`.
    #[error("--listen {endpoint}: beyond the loopback range without mutual TLS, any host that reaches it could read and forge this run's messages; give --keys KEYS (see tether-world keys init) with a tls/ endpoint, or --insecure to accept that")]
    Exposed {
        /// The endpoint.
        endpoint: String,
    },
    /// A keystore with an endpoint that is not TLS.
    #[error("--keys needs a tls/ endpoint (mutual TLS), not --listen {endpoint}")]
    KeysNeedTls {
        /// The endpoint.
        endpoint: String,
    },
    /// SIGINT, SIGTERM or SIGHUP came while the world waited for its agents.
    #[error("interrupted while waiting for the agents ({})", crate::signals::name(*signal))]
    Interrupted {
        /// The signal.
        signal: i32,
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
    /// Messages on keys of ids not in the run, as last counted.
    stray: u64,
    /// The agents whose forged inputs the log has said.
    forged_seen: BTreeSet<AgentId>,
    hops: Vec<Hops>,
    events: Vec<Event>,
    /// Restarted agents, to report when they answer again.
    rejoining: BTreeSet<AgentId>,
    /// With a restart hold only: every view sent to each agent, in order, to bring a
    /// restarted one up to its predecessor's state ([`hold`]).
    told: std::collections::BTreeMap<AgentId, Vec<View>>,
    /// The step begun ([`Pipelined::begin`]): the agents asked and each view's send time
    /// (`None`: not sent), in the order of their views; kept from step to step (no
    /// allocation once it has grown).
    step: u64,
    asked: Vec<(AgentId, Option<u64>)>,
    ids: Vec<AgentId>,
    /// With `--pin`: the CPUs the world may run on again at shutdown.
    unpin: Option<Vec<usize>>,
    /// With `--pace-ms`: the clock and who decides on which view.
    paced: Option<paced::Paced>,
}

impl Processes {
    /// Creates the run's services, sends every agent `briefing`, and starts (or, in attach
    /// mode, awaits) them.
    pub fn start(briefing: &Briefing, launch: &Launch) -> Result<Self, StartError> {
        let n = briefing.agents;
        if n > ipc::MAX_PROCESS_AGENTS {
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
        if let Some(remote) = &launch.remote {
            exposure(&remote.settings, launch.insecure)?;
        }
        // cleans dead runs and checks the machine's limits first
        let link = ipc::open_world(&config, launch.remote.as_ref())?;
        // (the children learn the CPUs to go round before the world takes its own)
        let children = Children::new(launch, n, &briefing.plan.commands);
        let cpus = affinity::allowed();
        let unpin = (launch.pin && !cpus.is_empty() && affinity::pin(cpus[0])).then_some(cpus);
        let mut flock = Self {
            launch: launch.clone(),
            briefing: briefing.clone(),
            link: Some(link),
            children,
            dead: BTreeSet::new(),
            rejected: 0,
            stray: 0,
            forged_seen: BTreeSet::new(),
            hops: Vec::new(),
            events: Vec::new(),
            rejoining: BTreeSet::new(),
            told: Default::default(),
            step: 0,
            asked: Vec::with_capacity(n),
            ids: Vec::with_capacity(n),
            unpin,
            paced: briefing.plan.pace.map(|p| paced::Paced::new(p, n)),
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
        let began = Instant::now();
        let missing = flock.await_hello(&ids, HelloWait::start(launch.connect_timeout, n))?;
        if let Some(signal) = crate::signals::received() {
            return Err(StartError::Interrupted { signal });
        }
        if !missing.is_empty() {
            let hint = if launch.attach {
                String::new()
            } else {
                " (see their errors above)".into()
            };
            return Err(StartError::NotConnected {
                missing,
                secs: began.elapsed().as_secs_f64(),
                hint,
            });
        }
        Ok(flock)
    }

    /// Waits for a hello from each of `ids` as long as `wait` says (extended by each hello),
    /// until every one that has not said it is dead, or a stopping signal came; returns
    /// those that never came.
    fn await_hello(&mut self, ids: &[AgentId], wait: HelloWait) -> Result<Vec<AgentId>, StepError> {
        let (link, children) = (
            self.link.as_deref().expect("the link lives until shutdown"),
            &mut self.children,
        );
        // (an attached agent counts as alive until the timeout)
        let mut alive = |id: AgentId| children.liveness(id).is_none_or(|l| l.alive);
        let mut until = wait.until(Instant::now());
        let mut missing = ids.to_vec();
        // in slices, so that a signal is seen within one
        while crate::signals::received().is_none() && missing.iter().any(|&id| alive(id)) {
            let now = Instant::now();
            if now >= until {
                break;
            }
            let slice = (until - now).min(HELLO_SLICE);
            let got = link.collect(&missing, Awaited::Hello, slice, &mut alive)?;
            missing = missing
                .iter()
                .zip(&got)
                .filter(|(_, g)| g.input.is_none())
                .map(|(&id, _)| id)
                .collect();
            if got.iter().any(|g| g.input.is_some()) {
                until = wait.extended(until, Instant::now());
            }
            if missing.is_empty() {
                break;
            }
        }
        Ok(missing)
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

    /// Handles agent `id`, found dead at step `step`, by the policy; returns its reply: its
    /// fault, or, with a restart hold, the new process's answer to the step's view (the last
    /// it was told; the fault then goes to the flock's events, before the rejoin).
    fn bury(&mut self, id: AgentId, step: u64, detected_by: Detection) -> Reply {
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
        let restarted = respawn.map_err(|e| e.to_string()).and_then(|()| {
            let missing = self
                .await_hello(&[id], HelloWait::one(self.launch.connect_timeout))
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
                let view = self.told.get(&id).and_then(|told| told.last()).cloned();
                match (self.briefing.plan.restart_hold(), view) {
                    (Some(hold), Some(view)) => {
                        self.hold(&view, restarted_at + hold, |held: &str| {
                            restart(format!("{detail}{held}"))
                        })
                    }
                    _ => {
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

    /// Takes what came for agent `id` at `step` (its view sent at `sent`), its refusals noted:
    /// the decision (its hops recorded), or why the input does not decode; `None` when none
    /// came.
    fn take_input(
        &mut self,
        id: AgentId,
        step: u64,
        sent: Option<u64>,
        inbox: Inbox,
    ) -> Option<Result<Decision, WireError>> {
        self.note_refusals(step, id, &inbox);
        let input = inbox.input?;
        if input.decision.is_ok() {
            let (agent_ns, received_ns) = (input.agent_ns, input.received_ns);
            self.hops.push(hops(id, step, sent, agent_ns, received_ns));
        }
        Some(input.decision)
    }

    /// Records what `inbox` of agent `id` at step `step` held besides its input: messages
    /// thrown away, forged ones, the views the agent refused.
    fn note_refusals(&mut self, step: u64, id: AgentId, inbox: &Inbox) {
        self.rejected += inbox.rejected;
        if inbox.rejected > 0 {
            self.events.push(Event::Rejected {
                step,
                agent: id,
                count: inbox.rejected,
            });
        }
        if inbox.forged > 0 {
            // (each is an event of the run folder: the log says it once per agent)
            if self.forged_seen.insert(id) {
                tracing::warn!(agent = id, step, sessions = ?inbox.forged_by, "forged inputs refused");
            }
            self.events.push(Event::Forged {
                step,
                agent: id,
                count: inbox.forged,
                sessions: inbox.forged_by.clone(),
            });
        }
        if inbox.refused_views > 0 {
            self.events.push(Event::RefusedViews {
                step,
                agent: id,
                count: inbox.refused_views,
            });
        }
    }

    /// Records the messages on keys of ids not in the run counted since the last step.
    fn note_stray(&mut self, step: u64) {
        let stray = self.link().stray();
        if stray > self.stray {
            self.events.push(Event::Stray {
                step,
                count: stray - self.stray,
            });
            self.stray = stray;
        }
    }

    /// Stops every agent, reaps the children and closes the link (which removes the
    /// transport's files of the run). Called by `Drop` too; safe to call twice.
    pub fn shutdown(&mut self) {
        let Some(link) = self.link.take() else { return };
        for id in 1..=link.agents() as AgentId {
            let _ = link.send_stop(id);
        }
        self.children.reap(wait::stop_grace(link.agents()));
        link.close();
        if let Some(cpus) = self.unpin.take() {
            affinity::pin_to(&cpus);
        }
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

/// The fault of every agent of a wait the transport itself failed in.
fn ipc_fault(e: &StepError) -> AgentFault {
    AgentFault::new(
        FaultKind::Ipc,
        e.to_string(),
        e.detected_by(),
        FaultAction::Skip,
    )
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
