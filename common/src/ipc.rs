//! The iceoryx2 side of one run: its isolated configuration, its services, and the two ends
//! of the lockstep protocol ([`WorldLink`] in the world, [`AgentLink`] in each agent).
//!
//! Every run has its own iceoryx2 prefix (`tether_<run>_`), so two runs never see each
//! other's services. Per agent `i` there is a view service `tether/agent/<i>/view`
//! (publish-subscribe, world to agent) paired with an event service of the same name that
//! wakes the agent, and an input service `tether/agent/<i>/input` (agent to world, at most
//! one publisher). The agents' input events all go to one event service,
//! `tether/world/inbox`, so the world sleeps on a single listener and, when woken, reads
//! every input that arrived. The run configuration is published once on `tether/config`
//! with a history of one, so an agent started late (attach mode) still gets it.
//!
//! Nothing here spins: every wait is a blocking wait on an event with a timeout.

use crate::plan::{Briefing, PlannedFault};
use crate::view::{AgentId, Decision, View};
use crate::wire::{ConfigMsg, InputKind, InputMsg, ViewKind, ViewMsg, WireError, Zeroed};
use iceoryx2::node::NodeView;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::prelude::*;
use serde::{Deserialize, Serialize};
use std::time::{Duration, Instant};
use thiserror::Error;

/// Most agents a run may have in processes mode (each service's limits are sized for it).
pub const MAX_AGENTS: usize = crate::wire::MAX_SENSED;
/// How often a waiting agent checks that its world is still alive.
pub const WORLD_CHECK: Duration = Duration::from_millis(250);

/// Everything an agent process needs to know about its run, sent by the world once on
/// [`CONFIG`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunConfig {
    /// The run's name.
    pub run: String,
    /// The world's process id (an agent exits when it is gone).
    pub world_pid: u32,
    /// What every controller of the run is built from.
    pub briefing: Briefing,
}

/// What went wrong on the iceoryx2 side, with the operation that failed.
#[derive(Debug, Error)]
pub enum IpcError {
    /// A run name iceoryx2 cannot use as a prefix.
    #[error("run name {0:?}: use 1-32 characters out of A-Z a-z 0-9 -")]
    RunName(String),
    /// An iceoryx2 call failed.
    #[error("{op}: {detail}")]
    Iceoryx {
        /// The operation, e.g. `create service tether/agent/3/view`.
        op: String,
        /// iceoryx2's error.
        detail: String,
    },
    /// A malformed message.
    #[error("{0}")]
    Wire(#[from] WireError),
    /// The run configuration never came or did not parse.
    #[error("run configuration: {0}")]
    Config(String),
    /// Another world already runs under this name.
    #[error("run {0:?} is already in use by a live world; pick another --run name")]
    RunInUse(String),
    /// The world is gone (killed, crashed).
    #[error("the world process {0} is gone")]
    WorldGone(u32),
}

fn op<E: std::fmt::Debug>(what: impl Into<String>) -> impl FnOnce(E) -> IpcError {
    let op = what.into();
    move |e| IpcError::Iceoryx {
        op,
        detail: format!("{e:?}"),
    }
}

/// The iceoryx2 prefix of a run.
pub fn prefix(run: &str) -> String {
    format!("tether_{run}_")
}

/// The isolated iceoryx2 configuration of run `run`.
pub fn config(run: &str) -> Result<Config, IpcError> {
    // no `_`: it ends the run's name inside the prefix, so a dead run's files can be told apart
    let ok = !run.is_empty()
        && run.len() <= 32
        && run.chars().all(|c| c.is_ascii_alphanumeric() || c == '-');
    if !ok {
        return Err(IpcError::RunName(run.to_string()));
    }
    let mut c = Config::default();
    c.global.prefix =
        FileName::new(prefix(run).as_bytes()).map_err(|_| IpcError::RunName(run.to_string()))?;
    Ok(c)
}

/// The view service of agent `id`.
pub fn view_service(id: AgentId) -> String {
    format!("tether/agent/{id}/view")
}

/// The input service of agent `id`.
pub fn input_service(id: AgentId) -> String {
    format!("tether/agent/{id}/input")
}

/// The world's inbox event service.
pub const INBOX: &str = "tether/world/inbox";
/// The run configuration service.
pub const CONFIG: &str = "tether/config";

fn service_name(name: &str) -> Result<ServiceName, IpcError> {
    ServiceName::new(name).map_err(op(format!("service name {name}")))
}

fn node(cfg: &Config, name: &str) -> Result<Node<ipc::Service>, IpcError> {
    let node_name = NodeName::new(name).map_err(op(format!("node name {name}")))?;
    NodeBuilder::new()
        .name(&node_name)
        .config(cfg)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(op("create node"))
}

/// Monotonic clock (`CLOCK_MONOTONIC`, shared by every process of the machine), in ns.
pub fn monotonic_ns() -> u64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes into the timespec we own; CLOCK_MONOTONIC always exists.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

/// Loans a sample, zero-fills it (a valid empty message), lets `fill` write it in place in
/// shared memory and sends it.
fn publish<T: Zeroed + std::fmt::Debug + ZeroCopySend, E>(
    publisher: &Publisher<ipc::Service, T, ()>,
    what: &str,
    fill: impl FnOnce(&mut T) -> Result<(), E>,
) -> Result<(), IpcError>
where
    IpcError: From<E>,
{
    let mut sample = publisher
        .loan_uninit()
        .map_err(op(format!("loan {what}")))?;
    // SAFETY: `T: Zeroed`, so the zero-filled payload is a valid `T`.
    let mut sample = unsafe {
        std::ptr::write_bytes(sample.payload_mut().as_mut_ptr(), 0, 1);
        sample.assume_init()
    };
    fill(sample.payload_mut())?;
    sample.send().map_err(op(format!("send {what}")))?;
    Ok(())
}

impl From<std::convert::Infallible> for IpcError {
    fn from(e: std::convert::Infallible) -> Self {
        match e {}
    }
}

/// The world's ports to one agent.
struct AgentPorts {
    view: Publisher<ipc::Service, ViewMsg, ()>,
    wake: Notifier<ipc::Service>,
    input: Subscriber<ipc::Service, InputMsg, ()>,
}

/// An input as the world received it: the message, copied out of shared memory after
/// validation, and when it arrived.
#[derive(Debug, Clone)]
pub struct Received {
    /// The decision, or why it does not decode.
    pub decision: Result<Decision, WireError>,
    /// The message's timestamps: agent received, solve start, solve end, agent sent (ns).
    pub agent_ns: [u64; 4],
    /// When the world took it (ns).
    pub received_ns: u64,
}

/// What the world gets back for one agent in one wait.
#[derive(Debug, Clone, Default)]
pub struct Inbox {
    /// The input for the step asked, if it came.
    pub input: Option<Received>,
    /// Messages that were not an input for the step asked (another step, a wrong id, a
    /// hello): never applied, only counted.
    pub rejected: u64,
}

/// The world's end of the run.
pub struct WorldLink {
    agents: Vec<AgentPorts>,
    inbox: Listener<ipc::Service>,
    _config: Publisher<ipc::Service, ConfigMsg, ()>,
    _services: Vec<Box<dyn std::any::Any>>,
    node: Node<ipc::Service>,
}

impl WorldLink {
    /// Creates every service of the run and publishes its configuration. Fails with
    /// [`IpcError::RunInUse`] if a live world already holds the run's name.
    pub fn create(run_config: &RunConfig) -> Result<Self, IpcError> {
        let n = run_config.briefing.agents;
        let cfg = config(&run_config.run)?;
        let node = node(&cfg, "tether-world")?;
        let nodes = n + 4;
        let config_service = node
            .service_builder(&service_name(CONFIG)?)
            .publish_subscribe::<ConfigMsg>()
            .max_publishers(1)
            .max_subscribers(nodes)
            .max_nodes(nodes)
            .history_size(1)
            .subscriber_max_buffer_size(1)
            .subscriber_max_borrowed_samples(1)
            .create()
            .map_err(|e| match e {
                iceoryx2::service::builder::publish_subscribe::PublishSubscribeCreateError::AlreadyExists => {
                    IpcError::RunInUse(run_config.run.clone())
                }
                e => op(format!("create service {CONFIG}"))(e),
            })?;
        let config_pub = config_service
            .publisher_builder()
            .create()
            .map_err(op("create config publisher"))?;
        let json =
            serde_json::to_string(run_config).map_err(|e| IpcError::Config(e.to_string()))?;
        publish(&config_pub, "run configuration", |m: &mut ConfigMsg| {
            m.fill(&json)
        })?;
        let inbox_service = node
            .service_builder(&service_name(INBOX)?)
            .event()
            .max_notifiers(nodes)
            .max_listeners(2)
            .max_nodes(nodes)
            .create()
            .map_err(op(format!("create service {INBOX}")))?;
        let inbox = inbox_service
            .listener_builder()
            .create()
            .map_err(op("create inbox listener"))?;
        let mut services: Vec<Box<dyn std::any::Any>> =
            vec![Box::new(config_service), Box::new(inbox_service)];
        let mut agents = Vec::with_capacity(n);
        for id in 1..=n as AgentId {
            let name = view_service(id);
            let view_service = node
                .service_builder(&service_name(&name)?)
                .publish_subscribe::<ViewMsg>()
                .max_publishers(1)
                .max_subscribers(2)
                .max_nodes(4)
                .subscriber_max_buffer_size(2)
                .create()
                .map_err(op(format!("create service {name}")))?;
            let wake_service = node
                .service_builder(&service_name(&name)?)
                .event()
                .max_notifiers(2)
                .max_listeners(2)
                .max_nodes(4)
                .create()
                .map_err(op(format!("create event service {name}")))?;
            let input_name = input_service(id);
            let input_service = node
                .service_builder(&service_name(&input_name)?)
                .publish_subscribe::<InputMsg>()
                .max_publishers(1)
                .max_subscribers(2)
                .max_nodes(4)
                .subscriber_max_buffer_size(4)
                .create()
                .map_err(op(format!("create service {input_name}")))?;
            let ports = AgentPorts {
                view: view_service
                    .publisher_builder()
                    .create()
                    .map_err(op(format!("publisher {name}")))?,
                wake: wake_service
                    .notifier_builder()
                    .create()
                    .map_err(op(format!("notifier {name}")))?,
                input: input_service
                    .subscriber_builder()
                    .create()
                    .map_err(op(format!("subscriber {input_name}")))?,
            };
            services.push(Box::new(view_service));
            services.push(Box::new(wake_service));
            services.push(Box::new(input_service));
            agents.push(ports);
        }
        Ok(Self {
            agents,
            inbox,
            _config: config_pub,
            _services: services,
            node,
        })
    }

    fn ports(&self, id: AgentId) -> &AgentPorts {
        &self.agents[id as usize - 1]
    }

    /// Publishes `view` to its agent and wakes it; returns the send time (ns).
    pub fn send_view(&self, view: &View) -> Result<u64, IpcError> {
        let p = self.ports(view.agent);
        let mut sent = 0;
        publish(&p.view, "view", |m: &mut ViewMsg| {
            m.fill(view, ViewKind::Decide)?;
            sent = monotonic_ns();
            m.sent_ns = sent;
            Ok::<(), WireError>(())
        })?;
        p.wake.notify().map_err(op("wake agent"))?;
        Ok(sent)
    }

    /// Tells agent `id` to exit.
    pub fn send_stop(&self, id: AgentId) -> Result<(), IpcError> {
        let p = self.ports(id);
        publish(&p.view, "stop", |m: &mut ViewMsg| {
            m.agent = id;
            m.kind = ViewKind::Stop as u32;
            Ok::<(), std::convert::Infallible>(())
        })?;
        p.wake.notify().map_err(op("wake agent"))?;
        Ok(())
    }

    /// Drains agent `id`'s input service: the decision for `step`, if there, and how many
    /// other messages were thrown away.
    fn drain(&self, id: AgentId, step: u64, hello: bool) -> Result<Inbox, IpcError> {
        let mut out = Inbox::default();
        while let Some(sample) = self
            .ports(id)
            .input
            .receive()
            .map_err(op("receive input"))?
        {
            let m: &InputMsg = sample.payload();
            let wanted = if hello {
                m.kind == InputKind::Hello as u32
            } else {
                m.kind == InputKind::Decision as u32 && m.step == step
            };
            if m.agent != id || !wanted || out.input.is_some() {
                out.rejected += 1;
                continue;
            }
            out.input = Some(Received {
                decision: m.to_decision(),
                agent_ns: [m.received_ns, m.solve_start_ns, m.solve_end_ns, m.sent_ns],
                received_ns: monotonic_ns(),
            });
        }
        Ok(out)
    }

    /// Waits until each agent of `ids` has answered `step` (or said hello, with `hello`),
    /// or `deadline` has passed. Sleeps on the inbox between arrivals.
    pub fn collect(
        &self,
        ids: &[AgentId],
        step: u64,
        hello: bool,
        deadline: Duration,
        alive: &mut dyn FnMut(AgentId) -> bool,
    ) -> Result<Vec<Inbox>, IpcError> {
        let until = Instant::now() + deadline;
        let mut got: Vec<Inbox> = vec![Inbox::default(); ids.len()];
        loop {
            for (slot, &id) in got.iter_mut().zip(ids) {
                let more = self.drain(id, step, hello)?;
                slot.rejected += more.rejected;
                if slot.input.is_none() {
                    slot.input = more.input;
                } else if more.input.is_some() {
                    slot.rejected += 1;
                }
            }
            let now = Instant::now();
            // Done when every agent answered or is dead (no use waiting for the dead).
            let waiting = got
                .iter()
                .zip(ids)
                .any(|(g, &id)| g.input.is_none() && alive(id));
            if !waiting || now >= until {
                return Ok(got);
            }
            // A wake-up can come early (spurious or for another agent): loop and re-check.
            // While agents connect, the configuration's history reaches a new subscriber only
            // when the publisher updates its connections, so the world does that every 20 ms.
            // Wake at least every 50 ms to notice agents that died.
            let slice = (until - now).min(Duration::from_millis(if hello { 20 } else { 50 }));
            // (every wait, not only while connecting: a restarted agent, or an intruder to be
            // refused, must get the configuration too)
            self._config
                .update_connections()
                .map_err(op("deliver the run configuration"))?;
            self.inbox
                .timed_wait(|_| {}, slice)
                .map_err(op("wait on the inbox"))?;
        }
    }

    /// N.
    pub fn agents(&self) -> usize {
        self.agents.len()
    }

    /// What iceoryx2's node list says of agent `id` (its node is `tether-agent-<id>`): `Some((alive,
    /// pid))`, or `None` when it has no node (never came, or cleaned up).
    pub fn agent_node(&self, id: AgentId) -> Option<(bool, u32)> {
        let name = format!("tether-agent-{id}");
        let mut found: Option<(bool, u32)> = None;
        let _ = Node::<ipc::Service>::list(self.node.config(), |state| {
            let (alive, details) = match &state {
                NodeState::Alive(v) => (true, v.details().clone()),
                NodeState::Dead(v) => (false, v.details().clone()),
                _ => return CallbackProgression::Continue,
            };
            if let Some(d) = details.filter(|d| d.name().to_string() == name) {
                // a live node of this id wins over a dead one (a restarted agent)
                if found.is_none_or(|(a, _)| !a) {
                    found = Some((alive, d.process_id().value() as u32));
                }
            }
            CallbackProgression::Continue
        });
        found
    }

    /// The run's iceoryx2 node (for its dead-node lists).
    pub fn node(&self) -> &Node<ipc::Service> {
        &self.node
    }
}

/// An agent's end of the run.
pub struct AgentLink {
    id: AgentId,
    world_pid: u32,
    view: Subscriber<ipc::Service, ViewMsg, ()>,
    wake: Listener<ipc::Service>,
    input: Publisher<ipc::Service, InputMsg, ()>,
    inbox: Notifier<ipc::Service>,
    _services: Vec<Box<dyn std::any::Any>>,
    _node: Node<ipc::Service>,
}

/// How an agent's service loop ended.
#[derive(Debug, PartialEq, Eq)]
pub enum Ending {
    /// The world said stop.
    Stopped,
}

impl AgentLink {
    /// Connects agent `id` to run `run`, waiting up to `timeout` for the world's services,
    /// and returns the run configuration.
    pub fn connect(
        run: &str,
        id: AgentId,
        timeout: Duration,
    ) -> Result<(Self, RunConfig), IpcError> {
        let cfg = config(run)?;
        let node = node(&cfg, &format!("tether-agent-{id}"))?;
        let (config_service, run_config) = match fetch_config(&node, run, timeout) {
            Ok(found) => found,
            Err(e) => {
                drop(node);
                tidy_if_unused(run, &cfg);
                return Err(e);
            }
        };
        if id == 0 || id as usize > run_config.briefing.agents {
            return Err(IpcError::Config(format!(
                "agent id {id} is not in run {run:?}, whose ids are 1..={}",
                run_config.briefing.agents
            )));
        }
        let name = view_service(id);
        let view_service = node
            .service_builder(&service_name(&name)?)
            .publish_subscribe::<ViewMsg>()
            .open()
            .map_err(op(format!("open service {name}")))?;
        let wake_service = node
            .service_builder(&service_name(&name)?)
            .event()
            .open()
            .map_err(op(format!("open event service {name}")))?;
        let input_name = input_service(id);
        let input_service = node
            .service_builder(&service_name(&input_name)?)
            .publish_subscribe::<InputMsg>()
            .open()
            .map_err(op(format!("open service {input_name}")))?;
        let inbox_service = node
            .service_builder(&service_name(INBOX)?)
            .event()
            .open()
            .map_err(op(format!("open service {INBOX}")))?;
        let link = Self {
            id,
            world_pid: run_config.world_pid,
            view: view_service
                .subscriber_builder()
                .create()
                .map_err(op(format!("subscribe to {name}")))?,
            wake: wake_service
                .listener_builder()
                .create()
                .map_err(op(format!("listen on {name}")))?,
            input: input_service
                .publisher_builder()
                .create()
                .map_err(op(format!(
                    "publish on {input_name} (is agent {id} already running?)"
                )))?,
            inbox: inbox_service
                .notifier_builder()
                .create()
                .map_err(op("notify the world"))?,
            _services: vec![
                Box::new(config_service),
                Box::new(view_service),
                Box::new(wake_service),
                Box::new(input_service),
                Box::new(inbox_service),
            ],
            _node: node,
        };
        publish(&link.input, "hello", |m: &mut InputMsg| {
            m.agent = id;
            m.kind = InputKind::Hello as u32;
            m.sent_ns = monotonic_ns();
            Ok::<(), std::convert::Infallible>(())
        })?;
        link.inbox.notify().map_err(op("notify the world"))?;
        Ok((link, run_config))
    }

    /// Publishes an input message exactly as `fill` writes it, bypassing the controller: for
    /// tools and tests that play a misbehaving agent.
    pub fn send_raw(&self, fill: impl FnOnce(&mut InputMsg)) -> Result<(), IpcError> {
        publish(&self.input, "input", |m: &mut InputMsg| {
            fill(m);
            Ok::<(), std::convert::Infallible>(())
        })?;
        self.inbox.notify().map_err(op("notify the world"))?;
        Ok(())
    }

    fn world_alive(&self) -> bool {
        // SAFETY: kill with signal 0 only checks that the process exists.
        unsafe { libc::kill(self.world_pid as libc::pid_t, 0) == 0 }
    }

    /// Serves views until the world says stop: each view is decoded, handed to `decide`, and
    /// its decision published with the agent's timestamps. Returns an error if the world
    /// disappears (checked every [`WORLD_CHECK`] while waiting) or a message is corrupt.
    pub fn serve(&self, mut decide: impl FnMut(&View) -> Decision) -> Result<Ending, IpcError> {
        loop {
            while let Some(sample) = self.view.receive().map_err(op("receive view"))? {
                let received = monotonic_ns();
                let m: &ViewMsg = sample.payload();
                if m.kind()? == ViewKind::Stop {
                    return Ok(Ending::Stopped);
                }
                let view = m.to_view()?;
                drop(sample);
                let start = monotonic_ns();
                let decision = {
                    let _solve =
                        tracing::debug_span!("solve", agent = self.id, step = view.step).entered();
                    decide(&view)
                };
                let end = monotonic_ns();
                publish(&self.input, "input", |out: &mut InputMsg| {
                    out.fill(view.step, self.id, &decision);
                    out.received_ns = received;
                    out.solve_start_ns = start;
                    out.solve_end_ns = end;
                    out.sent_ns = monotonic_ns();
                    Ok::<(), std::convert::Infallible>(())
                })?;
                self.inbox.notify().map_err(op("notify the world"))?;
            }
            self.wake
                .timed_wait(|_| {}, WORLD_CHECK)
                .map_err(op("wait for a view"))?;
            if !self.world_alive() {
                return Err(IpcError::WorldGone(self.world_pid));
            }
        }
    }
}

/// Opens run `run`'s configuration service and reads the configuration. The world creates
/// every service before it starts an agent; in attach mode a person may be early, so opening
/// is retried (sleeping, not spinning) until `timeout`.
fn fetch_config(
    node: &Node<ipc::Service>,
    run: &str,
    timeout: Duration,
) -> Result<
    (
        iceoryx2::service::port_factory::publish_subscribe::PortFactory<
            ipc::Service,
            ConfigMsg,
            (),
        >,
        RunConfig,
    ),
    IpcError,
> {
    let until = Instant::now() + timeout;
    let config_service = loop {
        match node
            .service_builder(&service_name(CONFIG)?)
            .publish_subscribe::<ConfigMsg>()
            .open()
        {
            Ok(s) => break s,
            Err(e) if Instant::now() >= until => {
                return Err(IpcError::Config(format!(
                    "no world serves run {run:?} ({e:?})"
                )));
            }
            Err(_) => std::thread::sleep(Duration::from_millis(50)),
        }
    };
    let config_sub = config_service
        .subscriber_builder()
        .create()
        .map_err(op("subscribe to the run configuration"))?;
    // The world delivers the configuration (the service's history) to new subscribers within
    // 20 ms; poll for it at that pace until the timeout.
    let sample = loop {
        if let Some(sample) = config_sub
            .receive()
            .map_err(op("receive the run configuration"))?
        {
            break sample;
        }
        if Instant::now() >= until {
            return Err(IpcError::Config(format!(
                "run {run:?} sent no configuration within {:.0} s",
                timeout.as_secs_f64()
            )));
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    let run_config = serde_json::from_str(sample.payload().text()?)
        .map_err(|e| IpcError::Config(e.to_string()))?;
    drop(sample);
    Ok((config_service, run_config))
}

/// Whether any node of the run of `cfg` may still be alive. A node that cannot be told
/// apart, or a node list that fails (nodes come and go while it is read), counts as alive:
/// a run's files are removed only when it is certainly dead.
fn has_live_node(cfg: &Config) -> bool {
    let mut alive = false;
    let listed = Node::<ipc::Service>::list(cfg, |state| {
        alive |= !matches!(state, NodeState::Dead(_));
        CallbackProgression::Continue
    });
    alive || listed.is_err()
}

/// Removes the files of run `run` when no live node uses it any more (an agent that found
/// no world leaves nothing behind).
fn tidy_if_unused(run: &str, cfg: &Config) {
    if !has_live_node(cfg) {
        let _ = remove_run_files(run);
    }
}

/// Reads run `run`'s configuration without joining it (the leader learns its id N this way).
pub fn read_config(run: &str, timeout: Duration) -> Result<RunConfig, IpcError> {
    let cfg = config(run)?;
    let node = node(&cfg, "tether-probe")?;
    let found = fetch_config(&node, run, timeout);
    drop(node);
    if found.is_err() {
        tidy_if_unused(run, &cfg);
    }
    Ok(found?.1)
}

/// Removes the iceoryx2 files of every tether run on this machine that has no live process
/// any more (a world killed with SIGKILL, say): returns the runs cleaned. Runs with a live
/// node are left alone.
pub fn clean_dead_runs() -> Vec<String> {
    let Ok(entries) = std::fs::read_dir("/dev/shm") else {
        return Vec::new();
    };
    // run -> how long ago its newest file was made: a run whose files are younger than a
    // second may be starting (files made, node not yet listed), so it is left alone
    let mut newest: std::collections::BTreeMap<String, Duration> =
        std::collections::BTreeMap::new();
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let Some(run) = name
            .strip_prefix("tether_")
            .and_then(|r| r.split('_').next())
        else {
            continue;
        };
        let age = e
            .metadata()
            .and_then(|m| m.modified())
            .ok()
            .and_then(|t| t.elapsed().ok())
            .unwrap_or_default();
        let slot = newest.entry(run.to_string()).or_insert(age);
        *slot = (*slot).min(age);
    }
    let mut runs: Vec<String> = newest
        .into_iter()
        .filter(|(_, age)| *age > Duration::from_secs(1))
        .map(|(run, _)| run)
        .collect();
    runs.retain(|run| {
        let Ok(cfg) = config(run) else { return false };
        !has_live_node(&cfg) && remove_run_files(run).is_ok()
    });
    runs
}

/// Removes every file iceoryx2 left for run `run` (`/dev/shm/<prefix>*` and files under its
/// root path starting with the prefix). Call only when no process of the run is alive.
pub fn remove_run_files(run: &str) -> std::io::Result<usize> {
    let prefix = prefix(run);
    let root = std::path::PathBuf::from(
        config(run)
            .map(|c| c.global.root_path().to_string())
            .unwrap_or_else(|_| "/tmp/iceoryx2/".into()),
    );
    let mut removed = 0;
    fn sweep(
        dir: &std::path::Path,
        prefix: &str,
        removed: &mut usize,
        recurse: bool,
    ) -> std::io::Result<()> {
        let Ok(entries) = std::fs::read_dir(dir) else {
            return Ok(());
        };
        for e in entries.flatten() {
            let path = e.path();
            let name = e.file_name();
            if e.file_type().map(|t| t.is_dir()).unwrap_or(false) {
                if recurse {
                    sweep(&path, prefix, removed, true)?;
                }
            } else if name.to_string_lossy().starts_with(prefix)
                && std::fs::remove_file(&path).is_ok()
            {
                *removed += 1;
            }
        }
        Ok(())
    }
    sweep(
        std::path::Path::new("/dev/shm"),
        &prefix,
        &mut removed,
        false,
    )?;
    sweep(&root, &prefix, &mut removed, true)?;
    Ok(removed)
}

/// The whole life of an agent process: connect to run `run` as agent `id`, build its
/// controller from the run configuration with `make`, and serve views until the world says
/// stop. Returns why it ended if it was not a stop.
pub fn run_agent(
    run: &str,
    id: AgentId,
    timeout: Duration,
    make: impl FnOnce(&RunConfig) -> Result<Box<dyn crate::Controller>, String>,
) -> Result<(), IpcError> {
    let (link, config) = AgentLink::connect(run, id, timeout)?;
    let mut controller = make(&config).map_err(IpcError::Config)?;
    tracing::info!(run, id, "connected");
    let plans = config.briefing.plan.faults_of(id);
    link.serve(|view| {
        let planned = plans.iter().find(|f| f.step == view.step).map(|f| f.kind);
        if let Some(PlannedFault::Stall { ms }) = planned {
            tracing::info!(id, step = view.step, ms, "injected stall");
            std::thread::sleep(Duration::from_millis(ms));
        }
        let mut decision = controller.decide(view);
        if planned == Some(PlannedFault::Corrupt) {
            tracing::info!(id, step = view.step, "injected corrupt input");
            decision.input = crate::Vec2::new(f64::NAN, f64::INFINITY);
        }
        decision
    })?;
    tracing::info!(run, id, "stopped by the world");
    Ok(())
}

/// Logging for every tether process: `tracing` to stderr, filtered by `RUST_LOG` (default
/// `warn`); iceoryx2's own log goes through the same subscriber, at the level of
/// `IOX2_LOG_LEVEL` (default `error`, so its notices stay quiet).
pub fn init_logging() {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn"));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .try_init();
    iceoryx2::prelude::set_log_level_from_env_or(iceoryx2::prelude::LogLevel::Error);
}
