//! The life of an agent process, whatever the transport: connect, build the controller from
//! the run configuration, wrap it with the run's planned faults ([`FaultInjector`]), and
//! serve views until the world says stop.

use super::error::{AgentError, ServeError};
use super::iceoryx2::agent_end::{read_config, Iceoryx2Agent};
use super::inject::FaultInjector;
use super::run_config::RunConfig;
use super::transport::{monotonic_ns, AgentEnd, Order, Stamps};
#[cfg(feature = "clap")]
use super::zenoh::bundle::{Bundle, BundleError};
use super::zenoh::{agent_end, ZenohAgent, ZenohSettings};
use crate::view::{AgentId, Controller};
use std::time::Duration;

/// How an agent's service loop ended.
#[derive(Debug, PartialEq, Eq)]
pub enum Ending {
    /// The world said stop.
    Stopped,
}

/// Serves the world's views on `end` until it says stop: each view is handed to
/// `controller`, and its decision sent back with the agent's timestamps (taken, solve
/// start, solve end). Returns an error if the world disappears or a message is corrupt.
pub fn serve(
    end: &mut dyn AgentEnd,
    controller: &mut dyn Controller,
) -> Result<Ending, ServeError> {
    loop {
        let (view, received_ns) = match end.next_order()? {
            Order::Stop => return Ok(Ending::Stopped),
            Order::Decide { view, received_ns } => (view, received_ns),
        };
        let solve_start_ns = monotonic_ns();
        let decision = {
            let _solve =
                tracing::debug_span!("solve", agent = end.id(), step = view.step).entered();
            controller.try_decide(&view)
        };
        let solve_end_ns = monotonic_ns();
        let stamps = Stamps {
            received_ns,
            solve_start_ns,
            solve_end_ns,
        };
        end.answer(view.step, &decision, stamps)?;
    }
}

/// The flags with which an agent process (`tether-agent`, `tether-leader`) joins a run.
#[cfg(feature = "clap")]
#[derive(Debug, Clone, clap::Args)]
pub struct JoinArgs {
    /// The run to join (the world's `--run`).
    #[arg(long, value_parser = crate::args::run_name)]
    pub run: String,
    /// How long to wait for the world's services (s, above 0, at most a day); an agent the
    /// world started waits on past it while that world lives.
    #[arg(long, default_value_t = 10.0, value_parser = crate::args::seconds)]
    pub connect_timeout: f64,
    /// Join over Zenoh, from another host: the world's `--listen` endpoint
    /// (`tcp/HOST:PORT`, `tls/HOST:PORT`). Default: over iceoryx2, on the world's host.
    #[arg(long, value_parser = crate::args::endpoint)]
    pub connect: Option<String>,
    /// A Zenoh configuration file as the base of this end's (TLS, authentication); only
    /// with `--connect`. Default: Zenoh's defaults.
    #[arg(long, requires = "connect")]
    pub zenoh_config: Option<std::path::PathBuf>,
    /// With `--connect`: this agent's bundle of the run's keystore (`KEYS/agent-<id>/` of
    /// `tether-world keys init`), for mutual TLS with its own certificate: the world lets it
    /// touch its own keys only. Default: none (a world listening beyond loopback refuses
    /// agents without one unless it runs `--insecure`).
    #[arg(long, value_name = "DIR", requires = "connect")]
    pub keys: Option<std::path::PathBuf>,
}

#[cfg(feature = "clap")]
impl JoinArgs {
    /// `--connect-timeout` as a duration.
    pub fn timeout(&self) -> Duration {
        Duration::from_secs_f64(self.connect_timeout)
    }

    /// Where to join over Zenoh (`--connect`), if not over iceoryx2, with the bundle of
    /// `--keys` read.
    pub fn zenoh(&self) -> Result<Option<ZenohSettings>, BundleError> {
        let Some(endpoint) = &self.connect else {
            return Ok(None);
        };
        Ok(Some(ZenohSettings {
            endpoint: endpoint.clone(),
            file: self.zenoh_config.clone(),
            keys: self.keys.as_deref().map(Bundle::load).transpose()?,
        }))
    }
}

/// The whole life of an agent process: join run `run` as agent `id` (over iceoryx2, or over
/// Zenoh at `zenoh`), build its controller from the run configuration with `make`, say
/// hello, and serve views until the world says stop. Returns why it ended if it was not a
/// stop. An agent whose controller `make` refuses (the leader's id given to `tether-agent`,
/// say) exits without a hello, so the world never counts it and keeps waiting for that id.
pub fn run_agent(
    run: &str,
    id: AgentId,
    timeout: Duration,
    zenoh: Option<&ZenohSettings>,
    make: impl FnOnce(&RunConfig) -> Result<Box<dyn Controller>, String>,
) -> Result<(), AgentError> {
    match zenoh {
        None => {
            let (mut link, config) = Iceoryx2Agent::join(run, id, timeout)?;
            let controller = make(&config).map_err(AgentError::Controller)?;
            link.hello().map_err(super::error::ConnectError::from)?;
            live(run, &mut link, &config, controller)
        }
        Some(settings) => {
            if let Some(bundle) = &settings.keys {
                if bundle.agent_id() != Some(id) {
                    return Err(super::error::ConnectError::BundleOf {
                        id,
                        cn: bundle.info.cn.clone(),
                    }
                    .into());
                }
            }
            let (mut link, config) = ZenohAgent::join(settings, run, id, timeout)?;
            let controller = make(&config).map_err(AgentError::Controller)?;
            link.hello()?;
            live(run, &mut link, &config, controller)
        }
    }
}

/// Serves the views on `end`, joined and said hello, with `controller` wrapped in the run's
/// planned faults.
fn live(
    run: &str,
    end: &mut dyn AgentEnd,
    config: &RunConfig,
    controller: Box<dyn Controller>,
) -> Result<(), AgentError> {
    let id = end.id();
    tracing::info!(run, id, "connected");
    let plans = config.briefing.plan.faults_of(id);
    let slow = config.briefing.plan.slowdown(id);
    let mut controller = FaultInjector::new(id, plans, controller).slowed(slow);
    serve(end, &mut controller)?;
    tracing::info!(run, id, "stopped by the world");
    Ok(())
}

/// The whole life of the leader's process: its id is N, which only the run configuration
/// tells, so it reads the configuration first, then lives as [`run_agent`] does.
pub fn run_leader(
    run: &str,
    timeout: Duration,
    zenoh: Option<&ZenohSettings>,
    make: impl FnOnce(&RunConfig) -> Result<Box<dyn Controller>, String>,
) -> Result<(), AgentError> {
    let config = match zenoh {
        None => read_config(run, timeout)?,
        Some(settings) => agent_end::read_config(settings, run, timeout)?,
    };
    run_agent(run, config.briefing.leader(), timeout, zenoh, make)
}

/// An agent process's exit: success, or its error on stderr behind `who` and failure.
pub fn exit_code(who: &str, ended: Result<(), AgentError>) -> std::process::ExitCode {
    match ended {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{who}: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::view::{Answer, Decision, View};
    use std::collections::VecDeque;

    /// A scripted world: hands out `orders`, records the answers.
    struct Script {
        orders: VecDeque<Result<Order, ServeError>>,
        answers: Vec<(u64, Decision, Stamps)>,
    }

    impl AgentEnd for Script {
        fn id(&self) -> AgentId {
            2
        }
        fn next_order(&mut self) -> Result<Order, ServeError> {
            self.orders.pop_front().expect("the script ran out")
        }
        fn answer(&mut self, step: u64, d: &Answer, stamps: Stamps) -> Result<(), ServeError> {
            self.answers
                .push((step, d.clone().expect("a decision"), stamps));
            Ok(())
        }
    }

    struct StepX;

    impl Controller for StepX {
        fn decide(&mut self, view: &View) -> Decision {
            Decision {
                input: crate::Vec2::new(view.step as f64, 0.0),
                ..Decision::default()
            }
        }
    }

    fn decide(step: u64, received_ns: u64) -> Result<Order, ServeError> {
        Ok(Order::Decide {
            view: View {
                agent: 2,
                step,
                ..View::default()
            },
            received_ns,
        })
    }

    #[test]
    fn every_view_is_answered_in_order_with_its_stamps_until_stop() {
        let mut end = Script {
            orders: [decide(4, 11), decide(5, 12), Ok(Order::Stop)].into(),
            answers: Vec::new(),
        };
        assert_eq!(serve(&mut end, &mut StepX).unwrap(), Ending::Stopped);
        let steps: Vec<u64> = end.answers.iter().map(|a| a.0).collect();
        assert_eq!(steps, [4, 5]);
        for (step, d, s) in &end.answers {
            assert_eq!(d.input.x, *step as f64);
            assert_eq!(s.received_ns, 7 + step);
            assert!(s.received_ns <= s.solve_start_ns && s.solve_start_ns <= s.solve_end_ns);
        }
    }

    #[test]
    fn a_gone_world_ends_the_loop_with_its_error() {
        let mut end = Script {
            orders: [decide(1, 1), Err(ServeError::WorldGone(42))].into(),
            answers: Vec::new(),
        };
        let e = serve(&mut end, &mut StepX).unwrap_err();
        assert_eq!(e.to_string(), "the world process 42 is gone");
        assert_eq!(end.answers.len(), 1);
    }
}
