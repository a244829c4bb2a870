//! What the world tells every agent of its run, once, on the configuration service.

use crate::plan::Briefing;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Everything an agent process needs to know about its run, sent by the world once on
/// [`super::CONFIG`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunConfig {
    /// The run's name.
    pub run: String,
    /// The world's process id (an agent exits when it is gone).
    pub world_pid: u32,
    /// What every controller of the run is built from.
    pub briefing: Briefing,
}

impl RunConfig {
    /// Checks, before anything starts, that the configuration of a run of `briefing` fits
    /// the one message that carries it to the agents ([`crate::wire::CONFIG_BYTES`] of
    /// JSON), counted with the longest run name and process id; the error names the limit.
    pub fn check_fits(briefing: &Briefing) -> Result<(), ConfigSizeError> {
        let widest = Self {
            run: "x".repeat(32),
            world_pid: u32::MAX,
            briefing: briefing.clone(),
        };
        let bytes = serde_json::to_string(&widest)
            .map_err(ConfigSizeError::Encode)?
            .len();
        if bytes > crate::wire::CONFIG_BYTES {
            return Err(ConfigSizeError::TooLarge {
                bytes,
                points: briefing.path.len(),
                faults: briefing.plan.kills.len() + briefing.plan.faults.len(),
            });
        }
        Ok(())
    }
}

/// Why a run's configuration cannot travel to its agent processes.
#[derive(Debug, Error)]
pub enum ConfigSizeError {
    /// The configuration does not encode as JSON.
    #[error("the run configuration does not encode: {0}")]
    Encode(#[source] serde_json::Error),
    /// It is larger than its message.
    #[error("processes mode: the run configuration is {bytes} bytes, at most {limit} fit in its message (a path of {points} points, {faults} planned faults): shorten the path or run --mode inprocess", limit = crate::wire::CONFIG_BYTES)]
    TooLarge {
        /// Its size as JSON, with the longest run name and process id.
        bytes: usize,
        /// The points of the leader's path.
        points: usize,
        /// The planned faults.
        faults: usize,
    },
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::RunPlan;

    fn briefing(points: usize) -> Briefing {
        Briefing {
            agents: 5,
            params: crate::Params::default(),
            path: (0..points)
                .map(|k| [k as f64 * 0.123456789, -1.0 / 3.0])
                .collect(),
            plan: RunPlan::default(),
            dynamics: Default::default(),
            profile: None,
            dump_dir: None,
        }
    }

    #[test]
    fn a_configuration_too_long_for_its_message_is_refused_naming_the_limit() {
        assert!(RunConfig::check_fits(&briefing(10)).is_ok());
        let e = RunConfig::check_fits(&briefing(4000))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("at most 65536") && e.contains("4000 points"),
            "{e}"
        );
        // the check is the message's own limit, counted with the widest name and pid
        let mut fits = 10;
        while RunConfig::check_fits(&briefing(fits + 10)).is_ok() {
            fits += 10;
        }
        let json = |points| {
            serde_json::to_string(&RunConfig {
                run: "x".repeat(32),
                world_pid: u32::MAX,
                briefing: briefing(points),
            })
            .unwrap()
            .len()
        };
        assert!(json(fits) <= crate::wire::CONFIG_BYTES);
        assert!(json(fits + 10) > crate::wire::CONFIG_BYTES);
    }
}
