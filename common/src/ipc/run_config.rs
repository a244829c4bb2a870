//! What the world tells every agent of its run, once, on the configuration service.

use crate::plan::Briefing;
use serde::{Deserialize, Serialize};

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
