//! The world's end over Zenoh ([`ZenohWorld`]), for the agents of a run that come from
//! other hosts (its remote ids).
//!
//! The world listens on its endpoint and declares:
//! - a queryable on `tether/<run>/config`: an agent's join ([`super::Join`]) is answered with
//!   the run configuration, or refused in words ([`admit`]);
//! - a subscriber on every agent's input key, whose callback queues each message by id and
//!   wakes [`ZenohWorld::collect`] (a condition variable: it sleeps, never spins);
//! - a liveliness subscriber on the agents' tokens: when the token of the session that
//!   holds an id goes, that agent is dead, detected by liveliness;
//! - its own liveliness token, whose loss tells every agent that the world is gone.
//!
//! Every message is opened by [`super::envelope`] (the protocol version) and judged as
//! over iceoryx2 ([`Inbox::take`], then the wire message's own decode).

use super::envelope::{self, EnvelopeError, Kind};
use super::{config, keys, Join, ZenohError, ZenohSettings};
use crate::ipc::error::{CreateError, StepError};
use crate::ipc::run_config::RunConfig;
use crate::ipc::transport::{monotonic_ns, still_waiting, Awaited, Inbox, Liveness, WorldEnd};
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
use zenoh::sample::SampleKind;
use zenoh::{Session, Wait};

/// What the callbacks tell the world's thread.
#[derive(Debug, Default)]
struct State {
    /// Messages received per agent id, not yet judged.
    queued: BTreeMap<AgentId, VecDeque<Vec<u8>>>,
    /// The session that holds each id (admitted, its token not gone).
    claims: BTreeMap<AgentId, String>,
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

/// The world's end over Zenoh.
pub struct ZenohWorld {
    run: String,
    views: BTreeMap<AgentId, Publisher<'static>>,
    shared: Arc<Shared>,
    _declared: (
        LivelinessToken,
        Queryable<()>,
        Subscriber<()>,
        Subscriber<()>,
    ),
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
        let session = zenoh::open(config::world(settings)?)
            .wait()
            .map_err(ZenohError::of("listen on", &settings.endpoint))?;
        let shared = Arc::new(Shared::default());
        let json = serde_json::to_string(run_config).map_err(CreateError::Encode)?;
        let answer = envelope::seal(Kind::Config, json.as_bytes());
        let (n, ids, r, sh) = (
            run_config.briefing.agents,
            remote.clone(),
            run.clone(),
            shared.clone(),
        );
        let key = keys::config(&run);
        let queryable = session
            .declare_queryable(&key)
            .callback(move |q: Query| {
                let bytes = q.payload().map(|p| p.to_bytes().into_owned());
                let verdict = {
                    let mut s = sh.lock();
                    admit(&mut s, bytes.as_deref().unwrap_or(&[]), &r, n, &ids)
                };
                let sent = match verdict {
                    Ok(()) => q.reply(q.key_expr().clone(), answer.clone()).wait(),
                    Err(why) => {
                        tracing::warn!(run = %r, "refused a join: {why}");
                        q.reply_err(why).wait()
                    }
                };
                if let Err(e) = sent {
                    tracing::warn!(error = %e, "could not answer a join");
                }
            })
            .wait()
            .map_err(ZenohError::of("declare queryable", &key))?;
        let (r, sh) = (run.clone(), shared.clone());
        let key = keys::inputs(&run);
        let inputs = session
            .declare_subscriber(&key)
            .callback(move |sample| {
                let Some((id, _)) = keys::parse_agent(&r, sample.key_expr().as_str()) else {
                    return;
                };
                let bytes = sample.payload().to_bytes().into_owned();
                sh.update(|s| s.queued.entry(id).or_default().push_back(bytes));
            })
            .wait()
            .map_err(ZenohError::of("declare subscriber", &key))?;
        let (r, sh) = (run.clone(), shared.clone());
        let key = keys::agent_tokens(&run);
        let tokens = session
            .liveliness()
            .declare_subscriber(&key)
            .callback(move |sample| {
                let Some((id, Some(zid))) = keys::parse_agent(&r, sample.key_expr().as_str())
                else {
                    return;
                };
                if sample.kind() == SampleKind::Delete {
                    sh.update(|s| {
                        if s.claims.get(&id) == Some(&zid) {
                            tracing::info!(agent = id, "its liveliness token went");
                            s.claims.remove(&id);
                            s.lost.insert(id);
                        }
                    });
                }
            })
            .wait()
            .map_err(ZenohError::of("declare liveliness subscriber", &key))?;
        let key = keys::world_token(&run);
        let token = session
            .liveliness()
            .declare_token(&key)
            .wait()
            .map_err(ZenohError::of("declare liveliness token", &key))?;
        let mut views = BTreeMap::new();
        for &id in remote {
            let key = keys::view(&run, id);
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
            _declared: (token, queryable, inputs, tokens),
            session,
        })
    }

    fn publish(&self, id: AgentId, m: &ViewMsg) -> Result<(), StepError> {
        let publisher = self.views.get(&id).ok_or(StepError::NoSuchAgent {
            id,
            agents: self.views.len(),
        })?;
        publisher
            .put(envelope::seal(Kind::View, envelope::body(m)))
            .wait()
            .map_err(|e| ZenohError::of("put", publisher.key_expr().as_str())(e).into())
    }
}

/// Whether the join `bytes` may have what it asks in run `run` of `n` agents, whose ids
/// `remote` come over Zenoh; a claim it may have is recorded in `s`. A refusal is the
/// sentence the agent is told.
fn admit(
    s: &mut State,
    bytes: &[u8],
    run: &str,
    n: usize,
    remote: &BTreeSet<AgentId>,
) -> Result<(), String> {
    let body = envelope::open(bytes, Kind::Join).map_err(|e| match e {
        EnvelopeError::Version { theirs, ours } => format!(
            "protocol version mismatch: the agent speaks tether Zenoh protocol {theirs}, the world {ours}"
        ),
        e => e.to_string(),
    })?;
    let join: Join =
        serde_json::from_slice(body).map_err(|e| format!("a join that does not parse: {e}"))?;
    let Some(id) = join.id else { return Ok(()) };
    if !remote.contains(&id) {
        return Err(format!(
            "agent {id} does not come over Zenoh in run {run:?} (its ids are 1..={n}, over Zenoh {remote:?})"
        ));
    }
    match s.claims.get(&id) {
        Some(zid) if *zid != join.zid => Err(format!(
            "agent {id} of run {run:?} is taken by another live session"
        )),
        _ => {
            s.claims.insert(id, join.zid);
            s.lost.remove(&id);
            Ok(())
        }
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
            let (seen, batches): (u64, Vec<VecDeque<Vec<u8>>>) = {
                let mut s = self.shared.lock();
                let batches = wanted
                    .iter()
                    .map(|id| s.queued.get_mut(id).map(std::mem::take).unwrap_or_default())
                    .collect();
                (s.generation, batches)
            };
            for ((slot, &id), batch) in got.iter_mut().zip(wanted).zip(batches) {
                for bytes in batch {
                    match envelope::message::<InputMsg>(&bytes, Kind::Input) {
                        Ok(m) => slot.take(id, awaited, &m),
                        Err(e) => {
                            tracing::warn!(agent = id, error = %e, "a message refused");
                            slot.rejected += 1;
                        }
                    }
                }
            }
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

    fn close(self: Box<Self>) {
        // The world told every agent to stop before closing: give those still connected up
        // to a second to leave (their tokens go as they exit), so no stop is lost with the
        // session.
        {
            let s = self.shared.lock();
            let _ = self
                .shared
                .changed
                .wait_timeout_while(s, Duration::from_secs(1), |s| !s.claims.is_empty());
        }
        let Self {
            run,
            views,
            _declared,
            session,
            ..
        } = *self;
        drop((views, _declared));
        if let Err(e) = session.close().wait() {
            tracing::warn!(run = %run, error = %e, "could not close the Zenoh session");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn join(id: Option<AgentId>, zid: &str) -> Vec<u8> {
        let j = Join {
            id,
            zid: zid.into(),
        };
        envelope::seal(Kind::Join, serde_json::to_string(&j).unwrap().as_bytes())
    }

    #[test]
    fn a_join_is_admitted_once_per_id_and_refused_in_words_otherwise() {
        let mut s = State::default();
        let remote: BTreeSet<AgentId> = [2, 4].into();
        let admit = |s: &mut State, b: &[u8]| admit(s, b, "r1", 5, &remote);
        assert_eq!(admit(&mut s, &join(Some(2), "a")), Ok(()));
        // the same session again (a retried query) keeps its claim
        assert_eq!(admit(&mut s, &join(Some(2), "a")), Ok(()));
        let e = admit(&mut s, &join(Some(2), "b")).unwrap_err();
        assert_eq!(e, r#"agent 2 of run "r1" is taken by another live session"#);
        let e = admit(&mut s, &join(Some(3), "c")).unwrap_err();
        assert!(e.starts_with("agent 3 does not come over Zenoh"), "{e}");
        // reading the configuration claims nothing
        assert_eq!(admit(&mut s, &join(None, "d")), Ok(()));
        assert_eq!(s.claims.len(), 1);
        // once the claimant's token went, another session may have the id
        s.claims.remove(&2);
        s.lost.insert(2);
        assert_eq!(admit(&mut s, &join(Some(2), "b")), Ok(()));
        assert!(!s.lost.contains(&2));
        let mut other = join(Some(4), "e");
        other[4..8].copy_from_slice(&7u32.to_le_bytes());
        let e = admit(&mut s, &other).unwrap_err();
        assert_eq!(
            e,
            format!(
                "protocol version mismatch: the agent speaks tether Zenoh protocol 7, the world {}",
                envelope::PROTOCOL
            )
        );
    }
}
