//! The key expressions of run `<run>` over Zenoh, all under `tether/<run>/`, so two runs on
//! one Zenoh network never hear each other. Run names are checked
//! ([`crate::ipc::check_run_name`]: letters, digits and `-`), so they are one chunk of a key.

use crate::view::AgentId;

/// Where a process reads the run configuration without joining (a queryable of the world):
/// the leader, to learn N.
pub fn config(run: &str) -> String {
    format!("tether/{run}/config")
}

/// Where agent `id` asks to join and gets the run configuration with its ticket (a
/// queryable of the world per remote id, so that access control can give agent `id` its
/// own and no other).
pub fn join(run: &str, id: AgentId) -> String {
    format!("tether/{run}/join/{id}")
}

/// The views (and the stop) for agent `id`, world to agent.
pub fn view(run: &str, id: AgentId) -> String {
    format!("tether/{run}/agent/{id}/view")
}

/// The hello and the inputs of agent `id`, agent to world.
pub fn input(run: &str, id: AgentId) -> String {
    format!("tether/{run}/agent/{id}/input")
}

/// Every agent's inputs (what the world subscribes to).
pub fn inputs(run: &str) -> String {
    format!("tether/{run}/agent/*/input")
}

/// The liveliness token of agent `id` in Zenoh session `zid`.
pub fn agent_token(run: &str, id: AgentId, zid: &str) -> String {
    format!("tether/{run}/alive/agent/{id}/{zid}")
}

/// Every agent's liveliness token.
pub fn agent_tokens(run: &str) -> String {
    format!("tether/{run}/alive/agent/*/*")
}

/// The world's liveliness token.
pub fn world_token(run: &str) -> String {
    format!("tether/{run}/alive/world")
}

/// The agent id in an input key or an agent token key of `run`, and the session id after it
/// (tokens only).
pub fn parse_agent(run: &str, key: &str) -> Option<(AgentId, Option<String>)> {
    let rest = key.strip_prefix(&format!("tether/{run}/"))?;
    let mut parts = rest.split('/');
    match (parts.next()?, parts.next()?) {
        ("agent", id) if parts.next() == Some("input") => Some((id.parse().ok()?, None)),
        ("alive", "agent") => {
            let id = parts.next()?.parse().ok()?;
            Some((id, Some(parts.next()?.to_string())))
        }
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_and_sessions_come_back_from_their_keys() {
        assert_eq!(parse_agent("r1", &input("r1", 4)), Some((4, None)));
        assert_eq!(
            parse_agent("r1", &agent_token("r1", 12, "ab12")),
            Some((12, Some("ab12".into())))
        );
        assert_eq!(parse_agent("r2", &input("r1", 4)), None);
        assert_eq!(parse_agent("r1", &view("r1", 4)), None);
        assert_eq!(parse_agent("r1", "tether/r1/agent/x/input"), None);
    }
}
