//! An agent's end of a run over iceoryx2 ([`Iceoryx2Agent`], an [`AgentEnd`]): it opens the
//! services the world made and reads the run configuration ([`Iceoryx2Agent::join`]), says hello
//! once its controller is built ([`Iceoryx2Agent::hello`]), then takes views from its view
//! channel and answers on its input topic, ringing the world's inbox. The world counts an
//! agent only by its hello, so an agent whose controller was refused is never counted.
//!
//! Nothing here spins: every wait is a blocking wait on an event with a timeout, except
//! reading the configuration, which sleeps between attempts.

use super::channel::{
    node, Channel, ChannelError, Event, Iceoryx2Error, Ipc, Receiver, Sender, Topic,
};
use super::cleanup::tidy_if_unused;
use super::names::{self, input_service, view_service, CONFIG, INBOX, PROBE_NODE};
use crate::ipc::error::{ConnectError, ServeError};
use crate::ipc::run_config::RunConfig;
use crate::ipc::transport::{monotonic_ns, AgentEnd, Order, Stamps};
use crate::view::{AgentId, Answer};
use crate::wire::{ConfigMsg, InputKind, InputMsg, ViewKind, ViewMsg};
use iceoryx2::prelude::*;
use std::time::{Duration, Instant};

/// How often a waiting agent checks that its world is still alive.
pub const WORLD_CHECK: Duration = Duration::from_millis(250);

/// The pid of the world that started this agent process, which the world puts in the
/// environment of every agent it starts: past `--connect-timeout` such an agent goes on
/// waiting for the run's services and configuration while that world lives (a world that
/// starts 256 agents on loaded cores may take longer than any fixed timeout to serve them).
pub const ENV_WORLD_PID: &str = "TETHER_WORLD_PID";

/// The wait for the run's services and configuration: until its timeout, and past it while
/// the world of [`ENV_WORLD_PID`] lives (checked every [`WORLD_CHECK`] at most).
struct ConfigWait {
    until: Instant,
    world: Option<libc::pid_t>,
    checked: Instant,
    alive: bool,
}

impl ConfigWait {
    fn new(timeout: Duration) -> Self {
        let now = Instant::now();
        let world = std::env::var(ENV_WORLD_PID)
            .ok()
            .and_then(|p| p.parse().ok());
        Self {
            until: now + timeout,
            world: world.filter(|&p: &libc::pid_t| p > 0),
            checked: now,
            alive: true,
        }
    }

    fn goes_on(&mut self) -> bool {
        let now = Instant::now();
        if now < self.until {
            return true;
        }
        let Some(pid) = self.world else {
            return false;
        };
        if now >= self.checked + WORLD_CHECK {
            self.checked = now;
            // SAFETY: kill with signal 0 only checks that the process exists.
            self.alive = unsafe { libc::kill(pid, 0) } == 0;
        }
        self.alive
    }
}

/// An agent's end of the run over iceoryx2.
pub struct Iceoryx2Agent {
    id: AgentId,
    world_pid: u32,
    view: Receiver<ViewMsg>,
    input: Sender<InputMsg>,
    _services: (Topic<ConfigMsg>, Channel<ViewMsg>, Topic<InputMsg>, Event),
    _node: Node<Ipc>,
}

impl Iceoryx2Agent {
    /// Connects agent `id` to run `run` and says hello at once ([`Self::join`] then
    /// [`Self::hello`]): for tools and tests that need no controller.
    pub fn connect(
        run: &str,
        id: AgentId,
        timeout: Duration,
    ) -> Result<(Self, RunConfig), ConnectError> {
        let (link, run_config) = Self::join(run, id, timeout)?;
        link.hello()?;
        Ok((link, run_config))
    }

    /// Joins run `run` as agent `id`, waiting up to `timeout` for the world's services, and
    /// returns the run configuration, without saying hello: the world does not count this
    /// agent until [`Self::hello`].
    pub fn join(
        run: &str,
        id: AgentId,
        timeout: Duration,
    ) -> Result<(Self, RunConfig), ConnectError> {
        let cfg = names::config(run)?;
        let node = node(&cfg, Some(&names::agent_node(id)))?;
        let (config_topic, run_config) = match fetch_config(&node, run, timeout) {
            Ok(found) => found,
            Err(e) => {
                drop(node);
                tidy_if_unused(run, &cfg);
                return Err(e);
            }
        };
        if id == 0 || id as usize > run_config.briefing.agents {
            return Err(ConnectError::NotInRun {
                id,
                run: run.into(),
                agents: run_config.briefing.agents,
            });
        }
        let view = Channel::<ViewMsg>::open(&node, &view_service(id))?;
        let input = Topic::<InputMsg>::open(&node, &input_service(id))?;
        let inbox = Event::open(&node, INBOX)?;
        let link = Self {
            id,
            world_pid: run_config.world_pid,
            view: view.receiver()?,
            input: Sender::new(
                input
                    .outlet()
                    .map_err(|source| ConnectError::Taken { id, source })?,
                inbox.bell()?,
            ),
            _services: (config_topic, view, input, inbox),
            _node: node,
        };
        Ok((link, run_config))
    }

    /// Tells the world this agent is ready to serve: call it once the controller is built.
    pub fn hello(&self) -> Result<(), ChannelError> {
        let id = self.id;
        self.input.send(|m: &mut InputMsg| {
            m.agent = id;
            m.kind = InputKind::Hello as u32;
            m.sent_ns = monotonic_ns();
            Ok::<(), ChannelError>(())
        })
    }

    /// Publishes an input message exactly as `fill` writes it, bypassing the controller: for
    /// tools and tests that play a misbehaving agent.
    pub fn send_raw(&self, fill: impl FnOnce(&mut InputMsg)) -> Result<(), ChannelError> {
        self.input.send(|m: &mut InputMsg| {
            fill(m);
            Ok::<(), ChannelError>(())
        })
    }

    fn world_alive(&self) -> bool {
        // SAFETY: kill with signal 0 only checks that the process exists.
        unsafe { libc::kill(self.world_pid as libc::pid_t, 0) == 0 }
    }
}

impl AgentEnd for Iceoryx2Agent {
    fn id(&self) -> AgentId {
        self.id
    }

    fn next_order(&mut self) -> Result<Order, ServeError> {
        // The world is asked whether it lives only after a sleep that brought no view (a
        // timeout, or an early wake-up), not after every wake-up: a view that came is served
        // one system call sooner.
        let mut slept = false;
        loop {
            if let Some(sample) = self.view.receive()? {
                let received_ns = monotonic_ns();
                let m: &ViewMsg = sample.payload();
                if m.kind()? == ViewKind::Stop {
                    return Ok(Order::Stop);
                }
                let view = m.to_view()?;
                drop(sample);
                return Ok(Order::Decide { view, received_ns });
            }
            if slept && !self.world_alive() {
                return Err(ServeError::WorldGone(self.world_pid));
            }
            self.view.sleep(WORLD_CHECK)?;
            slept = true;
        }
    }

    fn answer(&mut self, step: u64, answer: &Answer, stamps: Stamps) -> Result<(), ServeError> {
        let id = self.id;
        self.input.send(|out: &mut InputMsg| {
            out.fill_answer(step, id, answer);
            out.received_ns = stamps.received_ns;
            out.solve_start_ns = stamps.solve_start_ns;
            out.solve_end_ns = stamps.solve_end_ns;
            out.sent_ns = monotonic_ns();
            Ok::<(), ServeError>(())
        })
    }
}

/// Opens run `run`'s configuration service and reads the configuration. The world creates
/// every service before it starts an agent; in attach mode a person may be early, so opening
/// is retried (sleeping, not spinning) until `timeout`, and past it while the world that
/// started this process lives ([`ENV_WORLD_PID`]).
fn fetch_config(
    node: &Node<Ipc>,
    run: &str,
    timeout: Duration,
) -> Result<(Topic<ConfigMsg>, RunConfig), ConnectError> {
    let mut wait = ConfigWait::new(timeout);
    let config_topic = loop {
        match Topic::<ConfigMsg>::open(node, CONFIG) {
            Ok(t) => break t,
            Err(e) if matches!(e.source, Iceoryx2Error::ServiceName(_)) => return Err(e.into()),
            Err(source) if !wait.goes_on() => {
                return Err(ConnectError::NoWorld {
                    run: run.into(),
                    source,
                });
            }
            Err(_) => std::thread::sleep(Duration::from_millis(50)),
        }
    };
    let config_in = config_topic.inlet()?;
    // The world delivers the configuration (the service's history) to new subscribers within
    // 20 ms; poll for it at that pace until the timeout.
    let sample = loop {
        if let Some(sample) = config_in.receive()? {
            break sample;
        }
        if !wait.goes_on() {
            return Err(ConnectError::NoConfig {
                run: run.into(),
                secs: timeout.as_secs_f64(),
            });
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    let run_config =
        serde_json::from_str(sample.payload().text()?).map_err(ConnectError::Decode)?;
    drop(sample);
    Ok((config_topic, run_config))
}

/// Reads run `run`'s configuration without joining it (the leader learns its id N this way).
pub fn read_config(run: &str, timeout: Duration) -> Result<RunConfig, ConnectError> {
    let cfg = names::config(run)?;
    let node = node(&cfg, Some(PROBE_NODE))?;
    let found = fetch_config(&node, run, timeout);
    drop(node);
    if found.is_err() {
        tidy_if_unused(run, &cfg);
    }
    Ok(found?.1)
}
