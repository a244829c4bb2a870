//! One agent's tick of a paced run (`--pace-ms`), as `pacing.csv` records it: what a
//! replay needs to apply the same answers at the same steps without a clock.

use tether_common::plan::Late;
use tether_common::AgentId;

/// Agent `agent` at one tick: whether the step's view went to it (it had answered its
/// previous one), the step of the view its applied input answers, and how it was late.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PaceRow {
    /// The agent.
    pub agent: AgentId,
    /// Whether it was sent this step's view (an agent still deciding on an older one is not).
    pub sent: bool,
    /// The step of the view whose answer is applied at this step (held, for a late agent
    /// under `--late hold`); `None`: no answer applied.
    pub view: Option<u64>,
    /// `None`: its answer came before the tick; else what it got instead.
    pub late: Option<Late>,
}
