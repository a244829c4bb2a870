//! The iceoryx2 building block of every link, written once: a publish-subscribe service
//! ([`Topic`]) whose readers sleep on an event service ([`Event`]) until a writer rings it.
//!
//! A [`Sender`] publishes a sample and rings a bell; a [`Receiver`] takes the samples that
//! arrived and sleeps on its listener until the next ring. Usually the topic and its event
//! service share a name ([`Channel`]); the world's inputs instead all ring one shared event
//! service (the inbox), so the parts can be put together by hand as well.
//!
//! Every error names the operation and the service, and keeps iceoryx2's error as its
//! source ([`ChannelError`], [`Iceoryx2Error`]).

use crate::wire::Zeroed;
use iceoryx2::node::NodeCreationFailure;
use iceoryx2::port::listener::{Listener, ListenerCreateError, ListenerWaitError};
use iceoryx2::port::notifier::{Notifier, NotifierCreateError, NotifierNotifyError};
use iceoryx2::port::publisher::{Publisher, PublisherCreateError};
use iceoryx2::port::subscriber::{Subscriber, SubscriberCreateError};
use iceoryx2::port::update_connections::{ConnectionFailure, UpdateConnections};
use iceoryx2::port::{LoanError, ReceiveError, SendError};
use iceoryx2::prelude::*;
use iceoryx2::sample::Sample;
use iceoryx2::service::builder::event::{EventCreateError, EventOpenError};
use iceoryx2::service::builder::publish_subscribe::{
    PublishSubscribeCreateError, PublishSubscribeOpenError,
};
use iceoryx2::service::port_factory::{event, publish_subscribe};
use iceoryx2::service::service_name::ServiceNameError;
use std::fmt::Debug;
use std::time::Duration;

/// The iceoryx2 service variant of every tether process: between processes, in shared memory.
pub use super::service::Ipc;
/// The builder of a publish-subscribe service, on which its creator sets the limits.
pub type TopicBuilder<T> = iceoryx2::service::builder::publish_subscribe::Builder<T, (), Ipc>;
/// The builder of an event service, on which its creator sets the limits.
pub type EventBuilder = iceoryx2::service::builder::event::Builder<Ipc>;

macro_rules! iceoryx2_errors {
    ($($(#[$doc:meta])* $variant:ident($ty:ty),)*) => {
        /// iceoryx2's own error, by the kind of call that returned it (and tether's check
        /// of the run's private files, which comes before the first call).
        #[derive(Debug)]
        pub enum Iceoryx2Error {
            $($(#[$doc])* $variant($ty),)*
        }

        $(impl From<$ty> for Iceoryx2Error {
            fn from(e: $ty) -> Self {
                Self::$variant(e)
            }
        })*

        impl Iceoryx2Error {
            /// iceoryx2's error itself.
            pub fn error(&self) -> &(dyn std::error::Error + Send + Sync + 'static) {
                match self {
                    $(Self::$variant(e) => e,)*
                }
            }
        }
    };
}

iceoryx2_errors! {
    /// A name iceoryx2 does not take as a service name.
    ServiceName(ServiceNameError),
    /// Not iceoryx2's but tether's own check before a node is made: the run's files are not
    /// private to this user (see [`super::private`]).
    Private(super::private::PrivateError),
    /// A name iceoryx2 does not take as a node name.
    NodeName(SemanticStringError),
    /// No node.
    Node(NodeCreationFailure),
    /// A publish-subscribe service not created (`AlreadyExists`: it has a live owner).
    CreateTopic(PublishSubscribeCreateError),
    /// An event service not created.
    CreateEvent(EventCreateError),
    /// A publish-subscribe service not opened (`DoesNotExist`: nobody made it).
    OpenTopic(PublishSubscribeOpenError),
    /// An event service not opened.
    OpenEvent(EventOpenError),
    /// No publisher (`ExceedsMaxSupportedPublishers`: the service has its publisher).
    Publisher(PublisherCreateError),
    /// No subscriber.
    Subscriber(SubscriberCreateError),
    /// No notifier.
    Notifier(NotifierCreateError),
    /// No listener.
    Listener(ListenerCreateError),
    /// No sample to write into.
    Loan(LoanError),
    /// A sample not sent.
    Send(SendError),
    /// Receiving failed.
    Receive(ReceiveError),
    /// Ringing failed.
    Notify(NotifierNotifyError),
    /// Sleeping on a listener failed.
    Wait(ListenerWaitError),
    /// A publisher's connections (its history to newcomers) not updated.
    Connections(ConnectionFailure),
    /// Not iceoryx2's: polling a listener's file descriptor failed (see [`Sleeper::sleep`]).
    Poll(std::io::Error),
}

/// An iceoryx2 call that failed: the operation, the service (or node) it was for, and
/// iceoryx2's own error, which is its [`std::error::Error::source`].
#[derive(Debug)]
pub struct ChannelError {
    /// The operation, e.g. `create service`.
    pub op: &'static str,
    /// The service or node, e.g. `tether/agent/3/view`.
    pub service: String,
    /// iceoryx2's error.
    pub source: Iceoryx2Error,
}

impl std::fmt::Display for ChannelError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} {}: {}", self.op, self.service, self.source.error())
    }
}

impl std::error::Error for ChannelError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        Some(self.source.error())
    }
}

/// Turns iceoryx2's error of operation `op` on `service` into a [`ChannelError`].
fn failed<E: Into<Iceoryx2Error>>(
    op: &'static str,
    service: &str,
) -> impl FnOnce(E) -> ChannelError {
    let service = service.to_string();
    move |e| ChannelError {
        op,
        service,
        source: e.into(),
    }
}

/// Creates a node on the run configuration `cfg`, named `name` (the world finds agents by
/// it) or anonymous, with iceoryx2's signal handling off (a Ctrl-C stays the process's own),
/// in this user's private root; the run's shared-memory files are sealed to 0600 after it.
pub fn node(cfg: &Config, name: Option<&str>) -> Result<Node<Ipc>, ChannelError> {
    let who = name.unwrap_or("(anonymous)");
    let prefix = String::from_utf8_lossy(cfg.global.prefix.as_bytes()).into_owned();
    super::private::ensure_root()
        .and_then(|_| super::private::check_shared(&prefix))
        .map_err(failed("private files", who))?;
    let mut builder = NodeBuilder::new();
    if let Some(name) = name {
        let node_name = NodeName::new(name).map_err(failed("node name", name))?;
        builder = builder.name(&node_name);
    }
    let node = builder
        .config(cfg)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<Ipc>()
        .map_err(failed("create node", who))?;
    super::private::seal(&prefix).map_err(failed("private files", who))?;
    Ok(node)
}

fn service_name(name: &str) -> Result<ServiceName, ChannelError> {
    ServiceName::new(name).map_err(failed("service name", name))
}

/// A service of a run, by name; `F` is iceoryx2's port factory of its messaging pattern.
#[derive(Debug)]
pub struct Service<F> {
    name: String,
    factory: F,
}

/// A publish-subscribe service carrying `T`.
pub type Topic<T> = Service<publish_subscribe::PortFactory<Ipc, T, ()>>;
/// An event service: the bells that wake a reader.
pub type Event = Service<event::PortFactory<Ipc>>;

impl<F> Service<F> {
    /// Names the factory that operation `op` on service `name` returned.
    fn made<E: Into<Iceoryx2Error>>(
        op: &'static str,
        name: &str,
        factory: Result<F, E>,
    ) -> Result<Self, ChannelError> {
        let factory = factory.map_err(failed(op, name))?;
        Ok(Self {
            name: name.into(),
            factory,
        })
    }

    /// A port `make` builds from the factory (operation `op`, for its error).
    fn port<P, E: Into<Iceoryx2Error>>(
        &self,
        op: &'static str,
        make: impl FnOnce(&F) -> Result<P, E>,
    ) -> Result<Port<P>, ChannelError> {
        let port = make(&self.factory).map_err(failed(op, &self.name))?;
        Ok(Port {
            service: self.name.clone(),
            port,
        })
    }
}

impl<T: Debug + ZeroCopySend + 'static> Topic<T> {
    /// Creates service `name`, with the limits `limits` sets on its builder.
    pub fn create(
        node: &Node<Ipc>,
        name: &str,
        limits: impl FnOnce(TopicBuilder<T>) -> TopicBuilder<T>,
    ) -> Result<Self, ChannelError> {
        let builder = node.service_builder(&service_name(name)?);
        Self::made(
            "create service",
            name,
            limits(builder.publish_subscribe::<T>()).create(),
        )
    }

    /// Opens service `name`, as its creator made it.
    pub fn open(node: &Node<Ipc>, name: &str) -> Result<Self, ChannelError> {
        let builder = node.service_builder(&service_name(name)?);
        Self::made(
            "open service",
            name,
            builder.publish_subscribe::<T>().open(),
        )
    }

    /// A publisher on it.
    pub fn outlet(&self) -> Result<Outlet<T>, ChannelError> {
        self.port("publish on", |f| f.publisher_builder().create())
    }

    /// A subscriber to it.
    pub fn inlet(&self) -> Result<Inlet<T>, ChannelError> {
        self.port("subscribe to", |f| f.subscriber_builder().create())
    }
}

impl Event {
    /// Creates event service `name`, with the limits `limits` sets on its builder.
    pub fn create(
        node: &Node<Ipc>,
        name: &str,
        limits: impl FnOnce(EventBuilder) -> EventBuilder,
    ) -> Result<Self, ChannelError> {
        let builder = node.service_builder(&service_name(name)?);
        Self::made(
            "create event service",
            name,
            limits(builder.event()).create(),
        )
    }

    /// Opens event service `name`, as its creator made it.
    pub fn open(node: &Node<Ipc>, name: &str) -> Result<Self, ChannelError> {
        let builder = node.service_builder(&service_name(name)?);
        Self::made("open event service", name, builder.event().open())
    }

    /// A notifier on it.
    pub fn bell(&self) -> Result<Bell, ChannelError> {
        self.port("notifier on", |f| f.notifier_builder().create())
    }

    /// A listener on it.
    pub fn sleeper(&self) -> Result<Sleeper, ChannelError> {
        self.port("listen on", |f| f.listener_builder().create())
    }
}

/// A port of a service, which keeps the service's name for its errors.
pub struct Port<P> {
    service: String,
    port: P,
}

/// A publisher: writes samples in place in shared memory.
pub type Outlet<T> = Port<Publisher<Ipc, T, ()>>;
/// A subscriber: takes the samples that arrived, oldest first.
pub type Inlet<T> = Port<Subscriber<Ipc, T, ()>>;
/// A notifier: wakes every listener of its event service.
pub type Bell = Port<Notifier<Ipc>>;
/// A listener: sleeps until its event service rings.
pub type Sleeper = Port<Listener<Ipc>>;

impl<T: Debug + ZeroCopySend + 'static> Outlet<T> {
    /// Loans a sample, zero-fills it (a valid empty message), lets `fill` write it in place
    /// and sends it. `fill`'s error stops the send and is returned.
    pub fn publish<E: From<ChannelError>>(
        &self,
        fill: impl FnOnce(&mut T) -> Result<(), E>,
    ) -> Result<(), E>
    where
        T: Zeroed,
    {
        let mut sample = self
            .port
            .loan_uninit()
            .map_err(failed("loan a sample of", &self.service))?;
        // SAFETY: `T: Zeroed`, so the zero-filled payload is a valid `T`.
        let mut sample = unsafe {
            std::ptr::write_bytes(sample.payload_mut().as_mut_ptr(), 0, 1);
            sample.assume_init()
        };
        fill(sample.payload_mut())?;
        sample.send().map_err(failed("send on", &self.service))?;
        Ok(())
    }

    /// Sends a copy of `value`.
    pub fn publish_copy(&self, value: T) -> Result<(), ChannelError> {
        self.port
            .send_copy(value)
            .map_err(failed("send on", &self.service))?;
        Ok(())
    }

    /// Connects subscribers that came since the last call, handing them the history.
    pub fn update_connections(&self) -> Result<(), ChannelError> {
        self.port
            .update_connections()
            .map_err(failed("update the connections of", &self.service))
    }
}

impl<T: Debug + ZeroCopySend + 'static> Inlet<T> {
    /// The oldest sample not yet taken, if any (never waits).
    pub fn receive(&self) -> Result<Option<Sample<Ipc, T, ()>>, ChannelError> {
        self.port
            .receive()
            .map_err(failed("receive from", &self.service))
    }
}

impl Bell {
    /// Wakes the listeners.
    pub fn ring(&self) -> Result<(), ChannelError> {
        self.port
            .notify()
            .map_err(failed("notify", &self.service))?;
        Ok(())
    }
}

impl Sleeper {
    /// Sleeps until rung or `timeout` has passed. It may also return early for no reason
    /// (a spurious wake-up), so a caller always re-checks what it waits for. A signal that
    /// interrupts the wait (Ctrl-C, whose handler only asks the run to stop at the next
    /// step boundary) is such an early return, not an error: the step goes on.
    ///
    /// It sleeps in `ppoll` on the listener's file descriptor (iceoryx2's
    /// `SynchronousMultiplexing`, what its `WaitSet` waits on), then takes the notifications
    /// without waiting. `Listener::timed_wait` would instead switch the socket to blocking,
    /// set its receive timeout and switch it back for each wait: five system calls more
    /// per wait (the README, "Where the time goes").
    pub fn sleep(&self, timeout: Duration) -> Result<(), ChannelError> {
        // SAFETY: the descriptor stays the listener's: it is only polled, never closed.
        let fd = unsafe { self.port.file_descriptor().native_handle() };
        let mut poll = libc::pollfd {
            fd,
            events: libc::POLLIN,
            revents: 0,
        };
        let within = libc::timespec {
            tv_sec: libc::time_t::try_from(timeout.as_secs()).unwrap_or(libc::time_t::MAX),
            tv_nsec: timeout.subsec_nanos().into(),
        };
        // SAFETY: one valid `pollfd` and a valid timeout, both live for the call; no mask.
        if unsafe { libc::ppoll(&mut poll, 1, &within, std::ptr::null()) } < 0 {
            let e = std::io::Error::last_os_error();
            if e.kind() != std::io::ErrorKind::Interrupted {
                return Err(failed("poll the listener of", &self.service)(e));
            }
        }
        match self.port.try_wait(|_| {}) {
            Ok(_) | Err(ListenerWaitError::InterruptSignal) => Ok(()),
            Err(e) => Err(failed("wait on", &self.service)(e)),
        }
    }
}

/// The writing end of a link: publish, then ring the reader awake.
pub struct Sender<T: Debug + ZeroCopySend + 'static> {
    outlet: Outlet<T>,
    bell: Bell,
}

impl<T: Debug + ZeroCopySend + 'static> Sender<T> {
    /// Puts a publisher and the bell of its reader together.
    pub fn new(outlet: Outlet<T>, bell: Bell) -> Self {
        Self { outlet, bell }
    }

    /// Publishes a sample written in place by `fill` (see [`Outlet::publish`]) and rings.
    pub fn send<E: From<ChannelError>>(
        &self,
        fill: impl FnOnce(&mut T) -> Result<(), E>,
    ) -> Result<(), E>
    where
        T: Zeroed,
    {
        self.outlet.publish(fill)?;
        Ok(self.bell.ring()?)
    }

    /// Publishes a copy of `value` and rings.
    pub fn send_copy(&self, value: T) -> Result<(), ChannelError> {
        self.outlet.publish_copy(value)?;
        self.bell.ring()
    }
}

/// The reading end of a link: take what arrived, sleep until the next ring.
pub struct Receiver<T: Debug + ZeroCopySend + 'static> {
    inlet: Inlet<T>,
    sleeper: Sleeper,
}

impl<T: Debug + ZeroCopySend + 'static> Receiver<T> {
    /// The oldest sample not yet taken, if any (never waits).
    pub fn receive(&self) -> Result<Option<Sample<Ipc, T, ()>>, ChannelError> {
        self.inlet.receive()
    }

    /// Sleeps until rung or `timeout` (see [`Sleeper::sleep`]).
    pub fn sleep(&self, timeout: Duration) -> Result<(), ChannelError> {
        self.sleeper.sleep(timeout)
    }
}

/// A topic and the event service of the same name that wakes its reader.
#[derive(Debug)]
pub struct Channel<T: Debug + ZeroCopySend + 'static> {
    topic: Topic<T>,
    event: Event,
}

impl<T: Debug + ZeroCopySend + 'static> Channel<T> {
    /// Creates both services of `name`, each with its limits.
    pub fn create(
        node: &Node<Ipc>,
        name: &str,
        topic_limits: impl FnOnce(TopicBuilder<T>) -> TopicBuilder<T>,
        event_limits: impl FnOnce(EventBuilder) -> EventBuilder,
    ) -> Result<Self, ChannelError> {
        let topic = Topic::create(node, name, topic_limits)?;
        let event = Event::create(node, name, event_limits)?;
        Ok(Self { topic, event })
    }

    /// Opens both services of `name`.
    pub fn open(node: &Node<Ipc>, name: &str) -> Result<Self, ChannelError> {
        let topic = Topic::open(node, name)?;
        let event = Event::open(node, name)?;
        Ok(Self { topic, event })
    }

    /// The writing end.
    pub fn sender(&self) -> Result<Sender<T>, ChannelError> {
        Ok(Sender::new(self.topic.outlet()?, self.event.bell()?))
    }

    /// The reading end.
    pub fn receiver(&self) -> Result<Receiver<T>, ChannelError> {
        Ok(Receiver {
            inlet: self.topic.inlet()?,
            sleeper: self.event.sleeper()?,
        })
    }
}
