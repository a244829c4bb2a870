//! One error per operation of the link: create a run ([`CreateError`]), connect an agent
//! ([`ConnectError`]), serve views ([`ServeError`], the agent), exchange a step
//! ([`StepError`], the world), and the whole life of an agent process ([`AgentError`]).
//! A transport's own failure is a variant of its own (today iceoryx2's, through
//! [`ChannelError`], whose source is iceoryx2's typed error).

use super::iceoryx2::channel::ChannelError;
use super::zenoh::config::ConfigError;
use super::zenoh::envelope::EnvelopeError;
use super::zenoh::ZenohError;
use crate::plan::Detection;
use crate::run_name::RunNameError;
use crate::view::AgentId;
use crate::wire::WireError;
use thiserror::Error;

/// Why the world could not create its run.
#[derive(Debug, Error)]
pub enum CreateError {
    /// A run name the transport cannot use.
    #[error(transparent)]
    RunName(#[from] RunNameError),
    /// Another world already runs under this name.
    #[error("run {0:?} is already in use by a live world; pick another --run name")]
    RunInUse(String),
    /// A system limit too low for this flock (open files, shared memory).
    #[error(transparent)]
    Capacity(#[from] super::iceoryx2::capacity::CapacityError),
    /// The run configuration does not serialise.
    #[error("run configuration: {0}")]
    Encode(#[source] serde_json::Error),
    /// The run configuration does not fit its message.
    #[error(transparent)]
    Wire(#[from] WireError),
    /// iceoryx2 refused.
    #[error(transparent)]
    Iceoryx2(#[from] ChannelError),
    /// The Zenoh configuration could not be built.
    #[error(transparent)]
    ZenohConfig(#[from] ConfigError),
    /// Zenoh refused (the endpoint cannot be listened on, say).
    #[error(transparent)]
    Zenoh(#[from] ZenohError),
    /// `--remote` named an id the run does not have.
    #[error("--remote {id}: the run's agent ids are 1..={agents}")]
    NoSuchRemote {
        /// The id.
        id: AgentId,
        /// N.
        agents: usize,
    },
}

/// Why an agent (or the leader reading N) could not join its run.
#[derive(Debug, Error)]
pub enum ConnectError {
    /// A run name the transport cannot use.
    #[error(transparent)]
    RunName(#[from] RunNameError),
    /// No world serves the run (yet, or any more) within the timeout.
    #[error("run configuration: no world serves run {run:?} ({source})")]
    NoWorld {
        /// The run.
        run: String,
        /// The last attempt's failure.
        source: ChannelError,
    },
    /// The world's services are there but its configuration never came.
    #[error("run configuration: run {run:?} sent no configuration within {secs:.0} s")]
    NoConfig {
        /// The run.
        run: String,
        /// The timeout (s).
        secs: f64,
    },
    /// The configuration did not parse.
    #[error("run configuration: {0}")]
    Decode(#[source] serde_json::Error),
    /// This agent's id is not one of the run's.
    #[error("run configuration: agent id {id} is not in run {run:?}, whose ids are 1..={agents}")]
    NotInRun {
        /// The id asked for.
        id: AgentId,
        /// The run.
        run: String,
        /// N.
        agents: usize,
    },
    /// Another process already publishes this agent's inputs.
    #[error("{source} (is agent {id} already running?)")]
    Taken {
        /// The id.
        id: AgentId,
        /// The refused claim on the input service.
        source: ChannelError,
    },
    /// A malformed configuration message.
    #[error(transparent)]
    Wire(#[from] WireError),
    /// iceoryx2 refused.
    #[error(transparent)]
    Iceoryx2(#[from] ChannelError),
    /// The Zenoh configuration could not be built.
    #[error(transparent)]
    ZenohConfig(#[from] ConfigError),
    /// Zenoh failed (nothing listens at the endpoint, say).
    #[error(transparent)]
    Zenoh(#[from] ZenohError),
    /// The keystore bundle given is not this agent's.
    #[error("--keys: the bundle of {cn} is not agent {id}'s (give KEYS/agent-{id})")]
    BundleOf {
        /// The agent's id.
        id: AgentId,
        /// The bundle's certificate's common name.
        cn: String,
    },
    /// No world answered the join over Zenoh.
    #[error("run configuration: no world answered for run {run:?} at {endpoint} within {secs:.0} s (is --run the world's run name?)")]
    NoAnswer {
        /// The run.
        run: String,
        /// The world's endpoint.
        endpoint: String,
        /// The timeout (s).
        secs: f64,
    },
    /// The world refused this agent (another protocol version, an id taken or not remote).
    #[error("run {run:?}: the world refused agent {id}: {reason}")]
    Refused {
        /// The run.
        run: String,
        /// The id asked for (0: reading the configuration).
        id: AgentId,
        /// The world's words.
        reason: String,
    },
    /// The world's answer is not a message of this protocol version.
    #[error("run {run:?}: the world's answer: {source}")]
    Envelope {
        /// The run.
        run: String,
        /// Why.
        source: EnvelopeError,
    },
}

/// Why an agent stopped serving views before the world said stop.
#[derive(Debug, Error)]
pub enum ServeError {
    /// The world is gone (killed, crashed).
    #[error("the world process {0} is gone")]
    WorldGone(u32),
    /// A malformed view.
    #[error(transparent)]
    Wire(#[from] WireError),
    /// iceoryx2 failed.
    #[error(transparent)]
    Iceoryx2(#[from] ChannelError),
    /// The world's liveliness token went: it died, or its host is out of reach.
    #[error("the world of run {0:?} is gone (its Zenoh liveliness token went)")]
    WorldLost(String),
    /// A message of another protocol version, or not tether's.
    #[error(transparent)]
    Envelope(#[from] EnvelopeError),
    /// Zenoh failed.
    #[error(transparent)]
    Zenoh(#[from] ZenohError),
}

/// Why the world could not send a view or a stop, or collect inputs.
#[derive(Debug, Error)]
pub enum StepError {
    /// An agent id the run does not have.
    #[error("agent {id} is not in this run, whose ids are 1..={agents}")]
    NoSuchAgent {
        /// The id.
        id: AgentId,
        /// N.
        agents: usize,
    },
    /// A view that does not fit its message.
    #[error(transparent)]
    Wire(#[from] WireError),
    /// iceoryx2 failed.
    #[error(transparent)]
    Iceoryx2(#[from] ChannelError),
    /// Zenoh failed.
    #[error(transparent)]
    Zenoh(#[from] ZenohError),
}

impl StepError {
    /// What detected it, as a fault's `detected_by`.
    pub fn detected_by(&self) -> Detection {
        match self {
            Self::NoSuchAgent { .. } | Self::Wire(_) | Self::Iceoryx2(_) => Detection::Iceoryx2,
            Self::Zenoh(_) => Detection::Zenoh,
        }
    }
}

/// Why an agent process ended other than by the world's stop.
#[derive(Debug, Error)]
pub enum AgentError {
    /// It could not join.
    #[error(transparent)]
    Connect(#[from] ConnectError),
    /// Its controller could not be built from the run configuration.
    #[error("run configuration: {0}")]
    Controller(String),
    /// Serving failed.
    #[error(transparent)]
    Serve(#[from] ServeError),
}

#[cfg(test)]
mod tests {
    use super::*;
    use iceoryx2::service::builder::publish_subscribe::PublishSubscribeCreateError;
    use std::error::Error as _;

    #[test]
    fn iceoryx2s_error_is_the_source_and_the_message_names_the_service() {
        let e = CreateError::from(ChannelError {
            op: "create service",
            service: "tether/config".into(),
            source: PublishSubscribeCreateError::AlreadyExists.into(),
        });
        assert!(
            e.to_string().starts_with("create service tether/config: "),
            "{e}"
        );
        let source = e.source().expect("a source");
        assert_eq!(
            source.downcast_ref::<PublishSubscribeCreateError>(),
            Some(&PublishSubscribeCreateError::AlreadyExists)
        );
    }
}
