//! What a run is called on the machine: its iceoryx2 prefix and configuration, its service
//! names and its node names. Every run has its own prefix (`tether_<uid>_<run>_`), so two
//! runs never see each other's services, nor two users' runs of the same name; its files
//! other than shared memory go under the user's own root path (see [`super::private`]).

pub use crate::run_name::{check_run_name, RunNameError};
use crate::view::AgentId;
use iceoryx2::config::Config;
use iceoryx2::prelude::{FileName, Path, SemanticString};
use std::os::unix::ffi::OsStrExt;

/// The world's inbox event service: every agent's input wakes the world through it.
pub const INBOX: &str = "tether/world/inbox";
/// The run configuration service (publish-subscribe, history of one).
pub const CONFIG: &str = "tether/config";
/// The world's node name.
pub(crate) const WORLD_NODE: &str = "tether-world";
/// The node name of a process that only reads the configuration (the leader learning N).
pub(crate) const PROBE_NODE: &str = "tether-probe";

/// The iceoryx2 prefix of a run of this user: `tether_<uid>_<run>_`.
pub fn prefix(run: &str) -> String {
    format!("tether_{}_{run}_", super::private::uid())
}

/// The isolated iceoryx2 configuration of run `run`.
pub fn config(run: &str) -> Result<Config, RunNameError> {
    check_run_name(run)?;
    let mut c = Config::default();
    c.global.prefix =
        FileName::new(prefix(run).as_bytes()).map_err(|_| RunNameError(run.to_string()))?;
    let root = super::private::root();
    c.global.set_root_path(
        &Path::new(root.as_os_str().as_bytes()).expect("/tmp/tether-<uid>/ is an iceoryx2 path"),
    );
    Ok(c)
}

/// The view service of agent `id` (publish-subscribe world to agent, and the event service
/// of the same name that wakes it).
pub fn view_service(id: AgentId) -> String {
    format!("tether/agent/{id}/view")
}

/// The input service of agent `id` (publish-subscribe agent to world, at most one
/// publisher; its wake-up goes to [`INBOX`]).
pub fn input_service(id: AgentId) -> String {
    format!("tether/agent/{id}/input")
}

/// The node name of agent `id`, by which the world finds it in iceoryx2's node list.
pub(crate) fn agent_node(id: AgentId) -> String {
    format!("tether-agent-{id}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn run_names_are_checked_and_prefixed() {
        let uid = crate::ipc::iceoryx2::private::uid();
        assert_eq!(prefix("r1"), format!("tether_{uid}_r1_"));
        let c = config("r1").unwrap();
        assert_eq!(
            c.global.root_path().to_string(),
            format!("/tmp/tether-{uid}/")
        );
        assert!(config("good-name-7").is_ok());
        assert!(config("a-").is_ok(), "a dash inside or at the end is fine");
        for bad in [
            "",
            "with_underscore",
            "bad/name",
            &"x".repeat(33),
            "-rb",
            "-",
        ] {
            let e = config(bad).unwrap_err();
            assert_eq!(e, RunNameError(bad.to_string()));
            assert!(e.to_string().starts_with("run name "), "{e}");
        }
        assert_eq!(view_service(3), "tether/agent/3/view");
        assert_eq!(input_service(3), "tether/agent/3/input");
        assert_eq!(agent_node(3), "tether-agent-3");
    }
}
