//! The world's end of a run over iceoryx2 ([`Iceoryx2World`], a [`WorldEnd`]).
//!
//! Per agent `i` the world creates a view channel `tether/agent/<i>/view` (publish-subscribe
//! world to agent, and the event service of the same name that wakes the agent) and an input
//! topic `tether/agent/<i>/input` (agent to world, at most one publisher). The agents'
//! inputs all ring one event service, `tether/world/inbox`, so the world sleeps on a single
//! listener and, when woken, reads every input that arrived. The run configuration is
//! published once on `tether/config` with a history of one, so an agent started late
//! (attach mode) still gets it, and last, once every other service is there, so an agent
//! started early finds its own services as soon as it has the configuration.

use super::capacity::{check_capacity, raise_fd_limit, shm_free};
use super::channel::{
    node, Channel, Event, Iceoryx2Error, Inlet, Ipc, Outlet, Sender, Sleeper, Topic,
};
use super::cleanup::{clean_dead_runs, remove_run_files};
use super::names::{self, input_service, view_service, CONFIG, INBOX, WORLD_NODE};
use crate::ipc::error::{CreateError, StepError};
use crate::ipc::run_config::RunConfig;
use crate::ipc::transport::{monotonic_ns, Awaited, Inbox, Liveness, WorldEnd};
use crate::plan::Detection;
use crate::view::{AgentId, View};
use crate::wire::{ConfigMsg, InputMsg, ViewKind, ViewMsg};
use iceoryx2::node::NodeView;
use iceoryx2::prelude::*;
use iceoryx2::service::builder::publish_subscribe::PublishSubscribeCreateError;
use std::time::{Duration, Instant};

/// How often a waiting world hands the configuration's history to subscribers that came
/// since (the agents of a run, a restarted agent, an intruder to be refused).
const CONNECTIONS: Duration = Duration::from_millis(20);

/// The world's ports to one agent (ports first: they drop before their services).
struct AgentPorts {
    view: Sender<ViewMsg>,
    input: Inlet<InputMsg>,
    _services: (Channel<ViewMsg>, Topic<InputMsg>),
}

/// The world's end of the run over iceoryx2.
pub struct Iceoryx2World {
    run: String,
    agents: Vec<AgentPorts>,
    inbox: Sleeper,
    config: Outlet<ConfigMsg>,
    _services: (Topic<ConfigMsg>, Event),
    node: Node<Ipc>,
}

impl Iceoryx2World {
    /// Prepares the machine for run `run_config` and creates its world's end: removes the
    /// files of dead runs, checks that the machine's capacity fits N agents, then
    /// [`Iceoryx2World::create`].
    pub fn open(run_config: &RunConfig) -> Result<Box<dyn WorldEnd>, CreateError> {
        for dead in clean_dead_runs() {
            tracing::info!(run = %dead, "removed the iceoryx2 files of a dead run");
        }
        check_capacity(run_config.briefing.agents, raise_fd_limit(), shm_free())?;
        Ok(Box::new(Self::create(run_config)?))
    }

    /// Creates every service of the run and publishes its configuration. Fails with
    /// [`CreateError::RunInUse`] if a live world already holds the run's name; after any
    /// other failure, removes the files it made.
    pub fn create(run_config: &RunConfig) -> Result<Self, CreateError> {
        match Self::build(run_config) {
            Ok(link) => Ok(link),
            // A live world holds the name: its files are not ours to remove.
            Err(e @ CreateError::RunInUse(_)) => Err(e),
            Err(e) => {
                let _ = remove_run_files(&run_config.run);
                Err(e)
            }
        }
    }

    fn build(run_config: &RunConfig) -> Result<Self, CreateError> {
        let n = run_config.briefing.agents;
        let cfg = names::config(&run_config.run)?;
        let node = node(&cfg, Some(WORLD_NODE))?;
        let nodes = n + 4;
        let config_topic = Topic::<ConfigMsg>::create(&node, CONFIG, |b| {
            b.max_publishers(1)
                .max_subscribers(nodes)
                .max_nodes(nodes)
                .history_size(1)
                .subscriber_max_buffer_size(1)
                .subscriber_max_borrowed_samples(1)
        })
        .map_err(|e| match e.source {
            Iceoryx2Error::CreateTopic(PublishSubscribeCreateError::AlreadyExists) => {
                CreateError::RunInUse(run_config.run.clone())
            }
            _ => e.into(),
        })?;
        let config = config_topic.outlet()?;
        let json = serde_json::to_string(run_config).map_err(CreateError::Encode)?;
        let inbox_event = Event::create(&node, INBOX, |b| {
            b.max_notifiers(nodes).max_listeners(2).max_nodes(nodes)
        })?;
        let inbox = inbox_event.sleeper()?;
        let mut agents = Vec::with_capacity(n);
        for id in 1..=n as AgentId {
            let view = Channel::<ViewMsg>::create(
                &node,
                &view_service(id),
                |b| {
                    b.max_publishers(1)
                        .max_subscribers(2)
                        .max_nodes(4)
                        .subscriber_max_buffer_size(2)
                },
                |b| b.max_notifiers(2).max_listeners(2).max_nodes(4),
            )?;
            let input = Topic::<InputMsg>::create(&node, &input_service(id), |b| {
                b.max_publishers(1)
                    .max_subscribers(2)
                    .max_nodes(4)
                    .subscriber_max_buffer_size(4)
            })?;
            agents.push(AgentPorts {
                view: view.sender()?,
                input: input.inlet()?,
                _services: (view, input),
            });
        }
        // The configuration last: an agent started by hand takes it as the sign that every
        // service of the run is there, and opens its own at once.
        config.publish(|m: &mut ConfigMsg| Ok::<(), CreateError>(m.fill(&json)?))?;
        Ok(Self {
            run: run_config.run.clone(),
            agents,
            inbox,
            config,
            _services: (config_topic, inbox_event),
            node,
        })
    }

    fn ports(&self, id: AgentId) -> Result<&AgentPorts, StepError> {
        (id as usize)
            .checked_sub(1)
            .and_then(|i| self.agents.get(i))
            .ok_or(StepError::NoSuchAgent {
                id,
                agents: self.agents.len(),
            })
    }

    /// Drains agent `id`'s input service: what is `awaited`, if there, and how many other
    /// messages were thrown away.
    fn drain(&self, id: AgentId, awaited: Awaited) -> Result<Inbox, StepError> {
        let mut out = Inbox::default();
        let input = &self.ports(id)?.input;
        while let Some(sample) = input.receive()? {
            out.take(id, awaited, sample.payload());
        }
        Ok(out)
    }

    /// What iceoryx2's node list says of agent `id` (its node is `tether-agent-<id>`):
    /// `Some((alive, pid))`, or `None` when it has no node (never came, or cleaned up).
    fn agent_node(&self, id: AgentId) -> Option<(bool, u32)> {
        let name = names::agent_node(id);
        let mut found: Option<(bool, u32)> = None;
        let _ = Node::<Ipc>::list(self.node.config(), |state| {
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
}

impl WorldEnd for Iceoryx2World {
    fn agents(&self) -> usize {
        self.agents.len()
    }

    fn send_view(&self, view: &View) -> Result<u64, StepError> {
        let mut sent = 0;
        self.ports(view.agent)?.view.send(|m: &mut ViewMsg| {
            m.fill(view, ViewKind::Decide)?;
            sent = monotonic_ns();
            m.sent_ns = sent;
            Ok::<(), StepError>(())
        })?;
        Ok(sent)
    }

    fn send_stop(&self, id: AgentId) -> Result<(), StepError> {
        self.ports(id)?.view.send(|m: &mut ViewMsg| {
            m.agent = id;
            m.kind = ViewKind::Stop as u32;
            Ok::<(), StepError>(())
        })
    }

    fn collect(
        &self,
        wanted: &[AgentId],
        awaited: Awaited,
        within: Duration,
        alive: &mut dyn FnMut(AgentId) -> bool,
    ) -> Result<Vec<Inbox>, StepError> {
        let until = Instant::now() + within;
        let mut got: Vec<Inbox> = vec![Inbox::default(); wanted.len()];
        // Whether each agent was found dead: asked on the first pass and after each slice
        // that ran out, not at every wake-up (an input that arrived wakes the world; a death
        // rings nothing, so only a slice's end can reveal it).
        let mut dead: Vec<bool> = vec![false; wanted.len()];
        let mut ask_alive = true;
        // When the configuration's publisher last updated its connections.
        let mut connected: Option<Instant> = None;
        loop {
            for (slot, &id) in got.iter_mut().zip(wanted) {
                let more = self.drain(id, awaited)?;
                slot.rejected += more.rejected;
                if slot.input.is_none() {
                    slot.input = more.input;
                } else if more.input.is_some() {
                    slot.rejected += 1;
                }
            }
            if ask_alive {
                for ((d, g), &id) in dead.iter_mut().zip(&got).zip(wanted) {
                    *d = g.input.is_none() && !alive(id);
                }
            }
            let now = Instant::now();
            // Done when every agent answered or is dead (no use waiting for the dead).
            let waiting = got.iter().zip(&dead).any(|(g, &d)| g.input.is_none() && !d);
            if !waiting || now >= until {
                return Ok(got);
            }
            // A wake-up can come early (spurious or for another agent): loop and re-check.
            // While agents connect, the configuration's history reaches a new subscriber only
            // when the publisher updates its connections, so the world does that every
            // CONNECTIONS (not only while connecting: a restarted agent, or an intruder to
            // be refused, must get the configuration too), and not at every wake-up.
            if connected.is_none_or(|t| now >= t + CONNECTIONS) {
                self.config.update_connections()?;
                connected = Some(now);
            }
            // Wake at least every 50 ms to notice agents that died.
            let hello = awaited == Awaited::Hello;
            let slice = (until - now).min(Duration::from_millis(if hello { 20 } else { 50 }));
            self.inbox.sleep(slice)?;
            ask_alive = Instant::now() >= now + slice;
        }
    }

    fn liveness(&self, id: AgentId) -> Liveness {
        let node = self.agent_node(id);
        Liveness {
            alive: node.is_none_or(|(alive, _)| alive),
            pid: node.filter(|(alive, _)| *alive).map(|(_, pid)| pid),
            detected_by: Detection::DeadNodeList,
        }
    }

    fn close(self: Box<Self>) {
        let run = self.run.clone();
        drop(self);
        match remove_run_files(&run) {
            Ok(n) => tracing::debug!(files = n, run = %run, "removed the run's iceoryx2 files"),
            Err(e) => tracing::warn!(error = %e, "could not remove the run's iceoryx2 files"),
        }
    }
}
