//! The world's end over Zenoh ([`ZenohWorld`]), for the agents of a run that come from
//! other hosts (its remote ids).
//!
//! The world listens on its endpoint and declares:
//! - per remote id, a queryable on `tether/<run>/join/<id>`: a join ([`super::Join`]) is
//!   answered with the run configuration and a fresh [`Ticket`] ([`super::Admission`]), or
//!   refused in words ([`admit`]); a queryable on `tether/<run>/config` answers the
//!   configuration alone (the leader reading N);
//! - a subscriber on every agent's input key, whose callback queues each message by id and
//!   wakes [`ZenohWorld::collect`] (a condition variable: it sleeps, never spins). Only the
//!   remote ids' messages of the input's size that carry the id's ticket are kept, at most
//!   [`MAX_QUEUED`] per id; the others are counted (a forged one with the session it names)
//!   and dropped as they come, so that a flood costs bounded memory and cannot push a real
//!   input out of the queue;
//! - a liveliness subscriber on the agents' tokens: when the token of the session that
//!   holds an id goes, that agent is dead, detected by liveliness;
//! - its own liveliness token, whose loss tells every agent that the world is gone.
//!
//! Every message is opened by [`super::envelope`] (the protocol version, the ticket) and
//! judged as over iceoryx2 ([`Inbox::take`], then the wire message's own decode). An input
//! whose ticket is not the one its id was given is `forged`: counted with the session it
//! names, never applied.

use super::envelope::{self, EnvelopeError, InputFrame, Kind, Ticket};
use super::{config, key_exprs, Admission, Join, ZenohError, ZenohSettings};
use crate::ipc::error::{CreateError, StepError};
use crate::ipc::run_config::RunConfig;
use crate::ipc::transport::{
    monotonic_ns, still_waiting, Awaited, Inbox, Liveness, WorldEnd, MAX_NAMED,
};
use crate::plan::Detection;
use crate::view::{AgentId, View};
use crate::wire::{InputMsg, ViewKind, ViewMsg};
use std::collections::{BTreeMap, BTreeSet, VecDeque};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::time::{Duration, Instant};
use zenoh::liveliness::LivelinessToken;
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::qos::CongestionControl;
use zenoh::query::{Query, Queryable};
use zenoh::sample::{Sample, SampleKind};
use zenoh::{Session, Wait};

/// The most messages kept per agent between two waits of the world: far above what one
/// step brings (a hello, an input), low enough that a flood costs little.
pub const MAX_QUEUED: usize = 64;

/// The size of an input message over Zenoh, frame included: anything else is dropped as it
/// arrives.
fn input_bytes() -> usize {
    envelope::seal_input(
        &InputFrame::new([0; 16], "", 0),
        &envelope::zeroed::<InputMsg>(),
    )
    .len()
}

/// The session that holds an id, and the ticket it was given.
#[derive(Debug, Clone, PartialEq, Eq)]
struct Claim {
    zid: String,
    ticket: Ticket,
}

/// What the callbacks tell the world's thread.
#[derive(Debug, Default)]
struct State {
    /// Messages received per remote id, not yet judged.
    queued: BTreeMap<AgentId, VecDeque<Vec<u8>>>,
    /// Messages of a remote id dropped as they came (the wrong size, or its queue full).
    dropped: BTreeMap<AgentId, u64>,
    /// Messages on the input keys of ids that do not come over Zenoh (or no id at all).
    stray: u64,
    /// Inputs of a remote id without its ticket, and the sessions they named.
    forged: BTreeMap<AgentId, (u64, Vec<String>)>,
    /// The session that holds each id (admitted, its token not gone).
    claims: BTreeMap<AgentId, Claim>,
    /// Ids whose session's token went (cleared when a session claims the id again).
    lost: BTreeSet<AgentId>,
    /// Bumped by every callback, so a waiter knows whether it missed one.
    generation: u64,
}

#[derive(Debug, Default)]
struct Shared {
    state: Mutex<State>,
    changed: Condvar,
}

impl Shared {
    fn lock(&self) -> MutexGuard<'_, State> {
        self.state.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Changes the state with `f` and wakes the waiter.
    fn update(&self, f: impl FnOnce(&mut State)) {
        let mut s = self.lock();
        f(&mut s);
        s.generation += 1;
        drop(s);
        self.changed.notify_all();
    }
}

/// What the world keeps declared for as long as it runs.
struct Declared {
    _token: LivelinessToken,
    _queryables: Vec<Queryable<()>>,
    _subscribers: (Subscriber<()>, Subscriber<()>),
}

/// The world's end over Zenoh.
pub struct ZenohWorld {
    run: String,
    views: BTreeMap<AgentId, Publisher<'static>>,
    shared: Arc<Shared>,
    declared: Declared,
    session: Session,
}

impl ZenohWorld {
    /// Listens as `settings` say and serves run `run_config` to the agents of `remote`.
    pub fn create(
        run_config: &RunConfig,
        settings: &ZenohSettings,
        remote: &BTreeSet<AgentId>,
    ) -> Result<Self, CreateError> {
        let run = run_config.run.clone();
        let session = zenoh::open(config::world(settings, &run, remote.iter().copied())?)
            .wait()
            .map_err(ZenohError::of("listen on", &settings.endpoint))?;
        let shared = Arc::new(Shared::default());
        let mut queryables = Vec::new();
        for &id in remote {
            queryables.push(join_queryable(&session, run_config, id, &shared)?);
        }
        queryables.push(config_queryable(&session, run_config)?);
        let inputs = input_subscriber(&session, &run, remote, &shared)?;
        let tokens = token_subscriber(&session, &run, &shared)?;
        let key = key_exprs::world_token(&run);
        let token = session
            .liveliness()
            .declare_token(&key)
            .wait()
            .map_err(ZenohError::of("declare liveliness token", &key))?;
        let mut views = BTreeMap::new();
        for &id in remote {
            let key = key_exprs::view(&run, id);
            let publisher = session
                .declare_publisher(key.clone())
                .congestion_control(CongestionControl::Block)
                .express(true)
                .wait()
                .map_err(ZenohError::of("declare publisher", &key))?;
            views.insert(id, publisher);
        }
        Ok(Self {
            run,
            views,
            shared,
            declared: Declared {
                _token: token,
                _queryables: queryables,
                _subscribers: (inputs, tokens),
            },
            session,
        })
    }

    fn publish(&self, id: AgentId, m: &ViewMsg) -> Result<(), StepError> {
        let publisher = self.views.get(&id).ok_or(StepError::NoSuchAgent {
            id,
            agents: self.views.len(),
        })?;
        // an id no session holds yet gets a ticket of zeros, which no agent holds
        let ticket = self
            .shared
            .lock()
            .claims
            .get(&id)
            .map_or([0; 16], |c| c.ticket);
        publisher
            .put(envelope::seal_view(&ticket, m))
            .wait()
            .map_err(|e| ZenohError::of("put", publisher.key_expr().as_str())(e).into())
    }
}

/// How long [`ZenohWorld`]'s close waits for the agents told to stop to leave. They leave
/// within milliseconds on a quiet machine; over TLS on 2 busy cores one took over a second,
/// and an agent whose stop is still in flight when the world's token goes ends with "the
/// world is gone". The wait ends as soon as the last one has left.
const CLOSE_GRACE: Duration = Duration::from_secs(5);

/// The queryable of agent `id`'s join: an admission (with a ticket), or a refusal in words.
fn join_queryable(
    session: &Session,
    run_config: &RunConfig,
    id: AgentId,
    shared: &Arc<Shared>,
) -> Result<Queryable<()>, CreateError> {
    let run = run_config.run.clone();
    let (config, sh) = (run_config.clone(), shared.clone());
    let key = key_exprs::join(&run, id);
    session
        .declare_queryable(&key)
        .callback(move |q: Query| {
            let bytes = q.payload().map(|p| p.to_bytes().into_owned());
            let verdict = {
                let mut s = sh.lock();
                admit(&mut s, id, bytes.as_deref().unwrap_or(&[]), &run)
            };
            let sent = match verdict {
                Ok(ticket) => {
                    let answer = Admission {
                        ticket: super::ticket_hex(&ticket),
                        config: config.clone(),
                    };
                    let json = serde_json::to_string(&answer).expect("an admission encodes");
                    sh.update(|_| {});
                    q.reply(
                        q.key_expr().clone(),
                        envelope::seal(Kind::Admission, json.as_bytes()),
                    )
                    .wait()
                }
                Err(why) => {
                    tracing::warn!(run = %run, agent = id, "refused a join: {why}");
                    q.reply_err(why).wait()
                }
            };
            if let Err(e) = sent {
                tracing::warn!(error = %e, "could not answer a join");
            }
        })
        .wait()
        .map_err(|e| ZenohError::of("declare queryable", &key)(e).into())
}

/// The queryable of the configuration alone (no ticket, no claim).
fn config_queryable(
    session: &Session,
    run_config: &RunConfig,
) -> Result<Queryable<()>, CreateError> {
    let json = serde_json::to_string(run_config).map_err(CreateError::Encode)?;
    let answer = envelope::seal(Kind::Config, json.as_bytes());
    let key = key_exprs::config(&run_config.run);
    session
        .declare_queryable(&key)
        .callback(move |q: Query| {
            if let Err(e) = q.reply(q.key_expr().clone(), answer.clone()).wait() {
                tracing::warn!(error = %e, "could not answer a configuration query");
            }
        })
        .wait()
        .map_err(|e| ZenohError::of("declare queryable", &key)(e).into())
}

/// The subscriber on every input key of `run`: the messages of `remote` ids kept (bounded),
/// the rest counted.
fn input_subscriber(
    session: &Session,
    run: &str,
    remote: &BTreeSet<AgentId>,
    shared: &Arc<Shared>,
) -> Result<Subscriber<()>, CreateError> {
    let (r, sh, ids, size) = (
        run.to_string(),
        shared.clone(),
        remote.clone(),
        input_bytes(),
    );
    let key = key_exprs::inputs(run);
    session
        .declare_subscriber(&key)
        .callback(move |sample: Sample| {
            let id = key_exprs::parse_agent(&r, sample.key_expr().as_str())
                .map(|(id, _)| id)
                .filter(|id| ids.contains(id));
            let bytes = sample.payload().to_bytes();
            sh.update(|s| match id {
                None => s.stray += 1,
                Some(id) if bytes.len() != size => *s.dropped.entry(id).or_default() += 1,
                Some(id) => s.keep(id, &bytes),
            });
        })
        .wait()
        .map_err(|e| ZenohError::of("declare subscriber", &key)(e).into())
}

/// The liveliness subscriber on the agents' tokens: an id whose holder's token goes is lost.
fn token_subscriber(
    session: &Session,
    run: &str,
    shared: &Arc<Shared>,
) -> Result<Subscriber<()>, CreateError> {
    let (r, sh) = (run.to_string(), shared.clone());
    let key = key_exprs::agent_tokens(run);
    session
        .liveliness()
        .declare_subscriber(&key)
        .callback(move |sample: Sample| {
            let Some((id, Some(zid))) = key_exprs::parse_agent(&r, sample.key_expr().as_str())
            else {
                return;
            };
            if sample.kind() == SampleKind::Delete {
                sh.update(|s| {
                    if s.claims.get(&id).is_some_and(|c| c.zid == zid) {
                        tracing::info!(agent = id, "its liveliness token went");
                        s.claims.remove(&id);
                        s.lost.insert(id);
                    }
                });
            }
        })
        .wait()
        .map_err(|e| ZenohError::of("declare liveliness subscriber", &key)(e).into())
}

/// Whether the join `bytes` of agent `id` may have it in run `run`: its ticket (the one it
/// holds already, for a retried query of the same session), recorded in `s`; or the sentence
/// the agent is told.
fn admit(s: &mut State, id: AgentId, bytes: &[u8], run: &str) -> Result<Ticket, String> {
    let body = envelope::open(bytes, Kind::Join).map_err(|e| match e {
        EnvelopeError::Version { theirs, ours } => format!(
            "protocol version mismatch: the agent speaks tether Zenoh protocol {theirs}, the world {ours}"
        ),
        e => e.to_string(),
    })?;
    let join: Join =
        serde_json::from_slice(body).map_err(|e| format!("a join that does not parse: {e}"))?;
    match s.claims.get(&id) {
        Some(c) if c.zid == join.zid => Ok(c.ticket),
        Some(_) => Err(format!(
            "agent {id} of run {run:?} is taken by another live session"
        )),
        None => {
            let ticket = crate::random::bytes::<16>();
            s.claims.insert(
                id,
                Claim {
                    zid: join.zid,
                    ticket,
                },
            );
            s.lost.remove(&id);
            Ok(ticket)
        }
    }
}

impl State {
    /// Keeps the input `bytes` of remote id `id` if it carries the id's ticket (at most
    /// [`MAX_QUEUED`], the oldest dropped first), else counts it as forged.
    fn keep(&mut self, id: AgentId, bytes: &[u8]) {
        let ticket = self.claims.get(&id).map(|c| c.ticket);
        match envelope::open_input(bytes) {
            Ok((frame, _)) if Some(frame.ticket) == ticket => {
                let q = self.queued.entry(id).or_default();
                if q.len() >= MAX_QUEUED {
                    q.pop_front();
                    *self.dropped.entry(id).or_default() += 1;
                }
                q.push_back(bytes.to_vec());
            }
            Ok((frame, _)) => {
                let (count, named) = self.forged.entry(id).or_default();
                *count += 1;
                let session = frame.session();
                if named.len() < MAX_NAMED && !named.contains(&session) {
                    named.push(session);
                }
            }
            Err(_) => *self.dropped.entry(id).or_default() += 1,
        }
    }
}

impl ZenohWorld {
    /// Judges the messages queued for `wanted` into `got`, one inbox per id.
    fn judge(&self, wanted: &[AgentId], awaited: Awaited, got: &mut [Inbox]) -> u64 {
        let mut s = self.shared.lock();
        for (slot, &id) in got.iter_mut().zip(wanted) {
            slot.rejected += s.dropped.remove(&id).unwrap_or(0);
            if let Some((count, named)) = s.forged.remove(&id) {
                slot.forged += count;
                slot.forged_by.extend(named);
            }
            let Some(batch) = s.queued.get_mut(&id).map(std::mem::take) else {
                continue;
            };
            for bytes in batch {
                // (kept with its ticket: it opens)
                if let Ok((frame, m)) = envelope::open_input(&bytes) {
                    slot.refused_views += u64::from(frame.refused);
                    slot.take(id, awaited, &m);
                }
            }
        }
        s.generation
    }
}

impl WorldEnd for ZenohWorld {
    fn agents(&self) -> usize {
        self.views.len()
    }

    fn send_view(&self, view: &View) -> Result<u64, StepError> {
        let mut m = envelope::zeroed::<ViewMsg>();
        m.fill(view, ViewKind::Decide)?;
        let sent = monotonic_ns();
        m.sent_ns = sent;
        self.publish(view.agent, &m)?;
        Ok(sent)
    }

    fn send_stop(&self, id: AgentId) -> Result<(), StepError> {
        let mut m = envelope::zeroed::<ViewMsg>();
        m.agent = id;
        m.kind = ViewKind::Stop as u32;
        self.publish(id, &m)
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
        loop {
            let seen = self.judge(wanted, awaited, &mut got);
            let now = Instant::now();
            if !still_waiting(&got, wanted, alive) || now >= until {
                return Ok(got);
            }
            // Sleep until a callback changes something (unless one did since the drain), or
            // 50 ms pass: `alive` also asks waitpid, which rings no bell.
            let slice = (until - now).min(Duration::from_millis(50));
            let s = self.shared.lock();
            if s.generation == seen {
                let _ = self.shared.changed.wait_timeout(s, slice);
            }
        }
    }

    fn liveness(&self, id: AgentId) -> Liveness {
        Liveness {
            alive: !self.shared.lock().lost.contains(&id),
            pid: None,
            detected_by: Detection::Liveliness,
        }
    }

    fn stray(&self) -> u64 {
        self.shared.lock().stray
    }

    fn close(self: Box<Self>) {
        // The world told every agent to stop before closing: give those still connected up
        // to [`CLOSE_GRACE`] to leave (their tokens go as they exit), so no stop is lost with
        // the session.
        {
            let s = self.shared.lock();
            let _ = self
                .shared
                .changed
                .wait_timeout_while(s, CLOSE_GRACE, |s| !s.claims.is_empty());
        }
        let Self {
            run,
            views,
            declared,
            session,
            ..
        } = *self;
        drop((views, declared));
        if let Err(e) = session.close().wait() {
            tracing::warn!(run = %run, error = %e, "could not close the Zenoh session");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn join(zid: &str) -> Vec<u8> {
        let j = Join { zid: zid.into() };
        envelope::seal(Kind::Join, serde_json::to_string(&j).unwrap().as_bytes())
    }

    #[test]
    fn a_join_is_admitted_once_per_id_with_a_ticket_and_refused_in_words_otherwise() {
        let mut s = State::default();
        let t = admit(&mut s, 2, &join("a"), "r1").unwrap();
        // the same session again (a retried query) keeps its claim and its ticket
        assert_eq!(admit(&mut s, 2, &join("a"), "r1"), Ok(t));
        let e = admit(&mut s, 2, &join("b"), "r1").unwrap_err();
        assert_eq!(e, r#"agent 2 of run "r1" is taken by another live session"#);
        // once the claimant's token went, another session may have the id, with a new ticket
        s.claims.remove(&2);
        s.lost.insert(2);
        let t2 = admit(&mut s, 2, &join("b"), "r1").unwrap();
        assert_ne!(t, t2);
        assert!(!s.lost.contains(&2));
        let mut other = join("e");
        other[4..8].copy_from_slice(&7u32.to_le_bytes());
        let e = admit(&mut s, 4, &other, "r1").unwrap_err();
        assert_eq!(
            e,
            format!(
                "protocol version mismatch: the agent speaks tether Zenoh protocol 7, the world {}",
                envelope::PROTOCOL
            )
        );
        assert!(
            admit(&mut s, 4, b"seven b", "r1").is_err(),
            "garbage is refused in words"
        );
    }
}
