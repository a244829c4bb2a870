//! An agent's end over Zenoh ([`ZenohAgent`], an [`AgentEnd`]), for an agent on another
//! host: it connects to the world's endpoint, declares its liveliness token, watches the
//! world's, joins by a query that returns the run configuration ([`ZenohAgent::join`]),
//! says hello ([`ZenohAgent::hello`]), then takes views and answers them.
//!
//! The subscribers' callbacks hand every view, and the world's death, to one channel, on
//! which [`AgentEnd::next_order`] sleeps: nothing spins, and the world's death ends the
//! wait at once (its token goes when its process dies, or after the lease when its host
//! stops answering).

use super::envelope::{self, Kind};
use super::{config, keys, Join, ZenohError, ZenohSettings};
use crate::ipc::error::{ConnectError, ServeError};
use crate::ipc::run_config::RunConfig;
use crate::ipc::transport::{monotonic_ns, AgentEnd, Order, Stamps};
use crate::run_name::check_run_name;
use crate::view::{AgentId, Decision};
use crate::wire::{InputKind, InputMsg, ViewKind, ViewMsg};
use std::sync::mpsc;
use std::time::{Duration, Instant};
use zenoh::liveliness::LivelinessToken;
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::qos::CongestionControl;
use zenoh::sample::SampleKind;
use zenoh::{Session, Wait};

/// What the callbacks hand the agent's thread.
enum Note {
    View(Vec<u8>),
    WorldAlive,
    WorldGone,
}

/// An agent's end of the run over Zenoh.
pub struct ZenohAgent {
    id: AgentId,
    run: String,
    notes: mpsc::Receiver<Note>,
    input: Publisher<'static>,
    _declared: (LivelinessToken, Subscriber<()>, Subscriber<()>),
    _session: Session,
}

impl ZenohAgent {
    /// Joins run `run` as agent `id` at the world `settings` names, waiting up to `timeout`
    /// for the connection and the world's answer; returns the run configuration, without
    /// saying hello (the world does not count this agent until [`Self::hello`]).
    pub fn join(
        settings: &ZenohSettings,
        run: &str,
        id: AgentId,
        timeout: Duration,
    ) -> Result<(Self, RunConfig), ConnectError> {
        check_run_name(run)?;
        let until = Instant::now() + timeout;
        let session = open(settings, timeout)?;
        let (tx, notes) = mpsc::channel();
        let key = keys::world_token(run);
        let world_tx = tx.clone();
        let world = session
            .liveliness()
            .declare_subscriber(&key)
            .history(true)
            .callback(move |sample| {
                let _ = world_tx.send(match sample.kind() {
                    SampleKind::Put => Note::WorldAlive,
                    SampleKind::Delete => Note::WorldGone,
                });
            })
            .wait()
            .map_err(ZenohError::of("declare liveliness subscriber", &key))?;
        let zid = session.zid().to_string();
        let key = keys::agent_token(run, id, &zid);
        let token = session
            .liveliness()
            .declare_token(&key)
            .wait()
            .map_err(ZenohError::of("declare liveliness token", &key))?;
        let key = keys::view(run, id);
        let views = session
            .declare_subscriber(&key)
            .callback(move |sample| {
                let _ = tx.send(Note::View(sample.payload().to_bytes().into_owned()));
            })
            .wait()
            .map_err(ZenohError::of("declare subscriber", &key))?;
        let key = keys::input(run, id);
        let input = session
            .declare_publisher(key.clone())
            .congestion_control(CongestionControl::Block)
            .express(true)
            .wait()
            .map_err(ZenohError::of("declare publisher", &key))?;
        let join = Join { id: Some(id), zid };
        let run_config = ask(&session, settings, run, &join, until, timeout)?;
        if id == 0 || id as usize > run_config.briefing.agents {
            return Err(ConnectError::NotInRun {
                id,
                run: run.into(),
                agents: run_config.briefing.agents,
            });
        }
        let link = Self {
            id,
            run: run.into(),
            notes,
            input,
            _declared: (token, world, views),
            _session: session,
        };
        Ok((link, run_config))
    }

    /// Tells the world this agent is ready to serve: call it once the controller is built.
    pub fn hello(&self) -> Result<(), ConnectError> {
        let mut m = envelope::zeroed::<InputMsg>();
        m.agent = self.id;
        m.kind = InputKind::Hello as u32;
        m.sent_ns = monotonic_ns();
        self.put(&m).map_err(ConnectError::from)
    }

    fn put(&self, m: &InputMsg) -> Result<(), ZenohError> {
        self.input
            .put(envelope::seal(Kind::Input, envelope::body(m)))
            .wait()
            .map_err(ZenohError::of("put", self.input.key_expr().as_str()))
    }
}

/// Opens an agent's session to the world's endpoint (an error after `timeout` if nothing
/// answers there).
fn open(settings: &ZenohSettings, timeout: Duration) -> Result<Session, ConnectError> {
    Ok(zenoh::open(config::agent(settings, timeout)?)
        .wait()
        .map_err(ZenohError::of("connect to", &settings.endpoint))?)
}

/// Asks run `run`'s world for its configuration with `join`, until `until`: the answer, or
/// the world's refusal. A query that no world answers (none yet, or another run's name) is
/// asked again every 100 ms.
fn ask(
    session: &Session,
    settings: &ZenohSettings,
    run: &str,
    join: &Join,
    until: Instant,
    timeout: Duration,
) -> Result<RunConfig, ConnectError> {
    let key = keys::config(run);
    let payload = envelope::seal(
        Kind::Join,
        serde_json::to_string(join)
            .expect("a join encodes")
            .as_bytes(),
    );
    loop {
        let asked = Instant::now();
        let replies = session
            .get(&key)
            .payload(payload.clone())
            .timeout(
                until
                    .saturating_duration_since(asked)
                    .max(Duration::from_millis(100)),
            )
            .wait()
            .map_err(ZenohError::of("query", &key))?;
        if let Ok(reply) = replies.recv() {
            return match reply.into_result() {
                Ok(sample) => {
                    let bytes = sample.payload().to_bytes();
                    let body = envelope::open(&bytes, Kind::Config).map_err(|source| {
                        ConnectError::Envelope {
                            run: run.into(),
                            source,
                        }
                    })?;
                    serde_json::from_slice(body).map_err(ConnectError::Decode)
                }
                Err(refusal) => Err(ConnectError::Refused {
                    run: run.into(),
                    id: join.id.unwrap_or(0),
                    reason: String::from_utf8_lossy(&refusal.payload().to_bytes()).into_owned(),
                }),
            };
        }
        if Instant::now() >= until {
            return Err(ConnectError::NoAnswer {
                run: run.into(),
                endpoint: settings.endpoint.clone(),
                secs: timeout.as_secs_f64(),
            });
        }
        // no queryable matched (no world of this run yet): ask again shortly
        std::thread::sleep(
            Duration::from_millis(100).min(until.saturating_duration_since(Instant::now())),
        );
    }
}

/// Reads run `run`'s configuration over Zenoh without joining it (the leader learns its id
/// N this way).
pub fn read_config(
    settings: &ZenohSettings,
    run: &str,
    timeout: Duration,
) -> Result<RunConfig, ConnectError> {
    check_run_name(run)?;
    let until = Instant::now() + timeout;
    let session = open(settings, timeout)?;
    let join = Join {
        id: None,
        zid: session.zid().to_string(),
    };
    let found = ask(&session, settings, run, &join, until, timeout);
    let _ = session.close().wait();
    found
}

impl AgentEnd for ZenohAgent {
    fn id(&self) -> AgentId {
        self.id
    }

    fn next_order(&mut self) -> Result<Order, ServeError> {
        loop {
            match self.notes.recv() {
                Ok(Note::View(bytes)) => {
                    let received_ns = monotonic_ns();
                    let m: Box<ViewMsg> = envelope::message(&bytes, Kind::View)?;
                    if m.kind()? == ViewKind::Stop {
                        return Ok(Order::Stop);
                    }
                    let view = m.to_view()?;
                    return Ok(Order::Decide { view, received_ns });
                }
                Ok(Note::WorldAlive) => continue,
                Ok(Note::WorldGone) | Err(_) => {
                    return Err(ServeError::WorldLost(self.run.clone()))
                }
            }
        }
    }

    fn answer(&mut self, step: u64, decision: &Decision, stamps: Stamps) -> Result<(), ServeError> {
        let mut out = envelope::zeroed::<InputMsg>();
        out.fill(step, self.id, decision);
        out.received_ns = stamps.received_ns;
        out.solve_start_ns = stamps.solve_start_ns;
        out.solve_end_ns = stamps.solve_end_ns;
        out.sent_ns = monotonic_ns();
        Ok(self.put(&out)?)
    }
}
