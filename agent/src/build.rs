//! [`build`]: the follower controller a run plan asks for, the one place that chooses it
//! (the in-process engine and `tether-agent` both call it).

use crate::dump::ProblemDump;
use crate::{Follower, Gradient};
use std::path::PathBuf;
use tether_common::{AgentId, Briefing, Controller, ControllerKind};
use thiserror::Error;

/// Why a follower could not be built.
#[derive(Debug, Error)]
pub enum BuildError {
    /// The id is N, the leader's: `tether-leader` serves it.
    #[error("id {0} is the leader: start tether-leader instead")]
    Leader(AgentId),
    /// The plan's controller cannot drive the briefing's bodies (the \[2\] baseline under
    /// `double` or `unicycle`).
    #[error(transparent)]
    Refused(#[from] tether_common::plan::PlanError),
    /// The problem dump (`--dump-problems`) cannot be opened.
    #[error("problem dump {}: {source}", path.display())]
    Dump {
        /// The follower's dump file, `problems-<id>.jsonl`.
        path: PathBuf,
        /// Why it cannot be opened.
        source: std::io::Error,
    },
}

/// Follower `id`'s controller for `briefing`: the MPC follower (writing its problems when the
/// plan dumps them) or the gradient controller of \[2\].
pub fn build(id: AgentId, briefing: &Briefing) -> Result<Box<dyn Controller>, BuildError> {
    if id == briefing.leader() {
        return Err(BuildError::Leader(id));
    }
    let plan = &briefing.plan;
    plan.check_dynamics(&briefing.dynamics)?;
    let params = briefing.params.clone();
    Ok(match plan.controller {
        ControllerKind::Gradient => Box::new(Gradient::new(id, params, plan.update)),
        ControllerKind::Mpc => {
            let follower = Follower::new(id, params, plan.update, plan.solver.clone())
                .with_dynamics(briefing.dynamics);
            match briefing.dump_file(id) {
                Some(path) => {
                    let dump = ProblemDump::open(&path)
                        .map_err(|source| BuildError::Dump { path, source })?;
                    Box::new(follower.with_dump(dump))
                }
                None => Box::new(follower),
            }
        }
    })
}
