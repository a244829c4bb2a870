//! An agent's end over Zenoh ([`ZenohAgent`], an [`AgentEnd`]), for an agent on another
//! host: it connects to the world's endpoint, declares its liveliness token, watches the
//! world's, joins by a query on its own join key that returns the run configuration and its
//! ticket ([`ZenohAgent::join`]), says hello ([`ZenohAgent::hello`]), then takes views and
//! answers them. A view without its ticket, or one that does not decode, is refused: the
//! agent goes on, and its next input tells the world how many it refused, so garbage or a
//! forged stop from a peer cannot end it.
//!
//! The subscribers' callbacks hand every view, and the world's death, to one channel, on
//! which [`AgentEnd::next_order`] sleeps: nothing spins, and the world's death ends the
//! wait at once (its token goes when its process dies, or after the lease when its host
//! stops answering).

use super::envelope::{self, InputFrame, Kind, Ticket};
use super::{config, key_exprs, Admission, Join, ZenohError, ZenohSettings};
use crate::ipc::error::{ConnectError, ServeError};
use crate::ipc::run_config::RunConfig;
use crate::ipc::transport::{monotonic_ns, AgentEnd, Order, Stamps};
use crate::run_name::check_run_name;
use crate::view::{AgentId, Answer};
use crate::wire::{InputKind, InputMsg, ViewKind};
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

/// The agent's liveliness token and its subscribers to the world's token and its views:
/// held for their lifetime.
type Declared = (LivelinessToken, Subscriber<()>, Subscriber<()>);

/// An agent's end of the run over Zenoh.
pub struct ZenohAgent {
    id: AgentId,
    run: String,
    ticket: Ticket,
    zid: String,
    /// Views refused since the last input.
    refused: u32,
    /// Views refused in all.
    refused_all: u64,
    notes: mpsc::Receiver<Note>,
    input: Publisher<'static>,
    _declared: Declared,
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
        let zid = session.zid().to_string();
        let (declared, input) = declare(&session, run, id, &zid, tx)?;
        let join = Join { zid: zid.clone() };
        let payload = envelope::seal(
            Kind::Join,
            serde_json::to_string(&join)
                .expect("a join encodes")
                .as_bytes(),
        );
        let key = key_exprs::join(run, id);
        let asked = Asked {
            session: &session,
            settings,
            run,
            until,
            timeout,
        };
        let bytes = asked.ask(&key, Some(payload), id)?;
        let admission: Admission = decode(&bytes, Kind::Admission, run)?;
        let ticket = super::ticket_of(&admission.ticket).ok_or_else(|| ConnectError::Refused {
            run: run.into(),
            id,
            reason: "the world's answer holds no ticket".into(),
        })?;
        let run_config = admission.config;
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
            ticket,
            zid,
            refused: 0,
            refused_all: 0,
            notes,
            input,
            _declared: declared,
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
        let frame = InputFrame::new(self.ticket, &self.zid, self.refused);
        self.input
            .put(envelope::seal_input(&frame, m))
            .wait()
            .map_err(ZenohError::of("put", self.input.key_expr().as_str()))
    }

    /// The order a view message `bytes` gives, or `None` when it is refused (not this
    /// agent's ticket, not for this agent, or undecodable): counted, said in the log.
    fn order_of(&mut self, bytes: &[u8], received_ns: u64) -> Option<Order> {
        let decoded = envelope::open_view(bytes)
            .map_err(|e| e.to_string())
            .and_then(|(ticket, m)| {
                if ticket != self.ticket {
                    return Err("not this agent's ticket".into());
                }
                if m.agent != self.id {
                    return Err(format!("a view for agent {}", m.agent));
                }
                match m.kind().map_err(|e| e.to_string())? {
                    ViewKind::Stop => Ok(Order::Stop),
                    _ => Ok(Order::Decide {
                        view: m.to_view().map_err(|e| e.to_string())?,
                        received_ns,
                    }),
                }
            });
        match decoded {
            Ok(order) => Some(order),
            Err(why) => {
                self.refused = self.refused.saturating_add(1);
                self.refused_all += 1;
                // the first, then every thousandth: a flood of garbage is no flood of logs
                if self.refused_all % 1000 == 1 {
                    tracing::warn!(
                        agent = self.id,
                        refused = self.refused_all,
                        "a view refused: {why}"
                    );
                }
                None
            }
        }
    }
}

/// Opens an agent's session to the world's endpoint (an error after `timeout` if nothing
/// answers there).
fn open(settings: &ZenohSettings, timeout: Duration) -> Result<Session, ConnectError> {
    Ok(zenoh::open(config::agent(settings, timeout)?)
        .wait()
        .map_err(ZenohError::of("connect to", &settings.endpoint))?)
}

/// A question to run `run`'s world, asked until `until`.
struct Asked<'a> {
    session: &'a Session,
    settings: &'a ZenohSettings,
    run: &'a str,
    until: Instant,
    timeout: Duration,
}

impl Asked<'_> {
    /// The world's answer on `key` (with `payload`), or its refusal (of agent `id`). A query
    /// that no world answers (none yet, or another run's name) is asked again every 100 ms.
    fn ask(
        &self,
        key: &str,
        payload: Option<Vec<u8>>,
        id: AgentId,
    ) -> Result<Vec<u8>, ConnectError> {
        loop {
            let asked = Instant::now();
            let mut get = self.session.get(key).timeout(
                self.until
                    .saturating_duration_since(asked)
                    .max(Duration::from_millis(100)),
            );
            if let Some(p) = &payload {
                get = get.payload(p.clone());
            }
            let replies = get.wait().map_err(ZenohError::of("query", key))?;
            if let Ok(reply) = replies.recv() {
                return match reply.into_result() {
                    Ok(sample) => Ok(sample.payload().to_bytes().into_owned()),
                    Err(refusal) => Err(ConnectError::Refused {
                        run: self.run.into(),
                        id,
                        reason: String::from_utf8_lossy(&refusal.payload().to_bytes()).into_owned(),
                    }),
                };
            }
            if Instant::now() >= self.until {
                return Err(ConnectError::NoAnswer {
                    run: self.run.into(),
                    endpoint: self.settings.endpoint.clone(),
                    secs: self.timeout.as_secs_f64(),
                });
            }
            // no queryable matched (no world of this run yet): ask again shortly
            std::thread::sleep(
                Duration::from_millis(100)
                    .min(self.until.saturating_duration_since(Instant::now())),
            );
        }
    }
}

/// The JSON a `kind` answer of run `run`'s world carries.
fn decode<T: serde::de::DeserializeOwned>(
    bytes: &[u8],
    kind: Kind,
    run: &str,
) -> Result<T, ConnectError> {
    let body = envelope::open(bytes, kind).map_err(|source| ConnectError::Envelope {
        run: run.into(),
        source,
    })?;
    serde_json::from_slice(body).map_err(ConnectError::Decode)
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
    let asked = Asked {
        session: &session,
        settings,
        run,
        until,
        timeout,
    };
    let found = asked
        .ask(&key_exprs::config(run), None, 0)
        .and_then(|bytes| decode(&bytes, Kind::Config, run));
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
                    if let Some(order) = self.order_of(&bytes, monotonic_ns()) {
                        return Ok(order);
                    }
                }
                Ok(Note::WorldAlive) => continue,
                Ok(Note::WorldGone) | Err(_) => {
                    return Err(ServeError::WorldLost(self.run.clone()))
                }
            }
        }
    }

    fn answer(&mut self, step: u64, answer: &Answer, stamps: Stamps) -> Result<(), ServeError> {
        let mut out = envelope::zeroed::<InputMsg>();
        out.fill_answer(step, self.id, answer);
        out.received_ns = stamps.received_ns;
        out.solve_start_ns = stamps.solve_start_ns;
        out.solve_end_ns = stamps.solve_end_ns;
        out.sent_ns = monotonic_ns();
        self.put(&out)?;
        self.refused = 0;
        Ok(())
    }
}

/// What an agent declares on its session: its liveliness token, the subscribers to the
/// world's token and to its views (both feeding `tx`), and its input publisher.
fn declare(
    session: &Session,
    run: &str,
    id: AgentId,
    zid: &str,
    tx: mpsc::Sender<Note>,
) -> Result<(Declared, Publisher<'static>), ZenohError> {
    let key = key_exprs::world_token(run);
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
    let key = key_exprs::agent_token(run, id, zid);
    let token = session
        .liveliness()
        .declare_token(&key)
        .wait()
        .map_err(ZenohError::of("declare liveliness token", &key))?;
    let key = key_exprs::view(run, id);
    let views = session
        .declare_subscriber(&key)
        .callback(move |sample| {
            let _ = tx.send(Note::View(sample.payload().to_bytes().into_owned()));
        })
        .wait()
        .map_err(ZenohError::of("declare subscriber", &key))?;
    let key = key_exprs::input(run, id);
    let input = session
        .declare_publisher(key.clone())
        .congestion_control(CongestionControl::Block)
        .express(true)
        .wait()
        .map_err(ZenohError::of("declare publisher", &key))?;
    Ok(((token, world, views), input))
}
