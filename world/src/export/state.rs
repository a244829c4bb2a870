//! The JSON channels beside the scene: `/agents/<id>/state`, one message per agent per step,
//! and `/events`, every line of `events.jsonl` at its step. Both carry a small JSON schema of
//! their own so that Foxglove's panels (Raw Messages, Plot, State Transitions) know the
//! fields. Under `double` and `unicycle` an agent's state also carries its body's velocity
//! and heading.

use crate::record::playback::AgentState;
use serde_json::{json, Value};

/// The schema name of an agent's state messages.
pub const AGENT_SCHEMA: &str = "tether.AgentState";

/// The schema name of the event messages.
pub const EVENT_SCHEMA: &str = "tether.Event";

/// The topic of agent `id`'s state.
pub fn agent_topic(id: u32) -> String {
    format!("/agents/{id}/state")
}

/// The topic of the events.
pub const EVENT_TOPIC: &str = "/events";

fn xy(title: &str) -> Value {
    json!({
        "type": "object",
        "description": title,
        "properties": { "x": { "type": "number" }, "y": { "type": "number" } },
        "required": ["x", "y"],
    })
}

/// The JSON schema of [`agent_state`]'s messages; with `body` (a `double` or `unicycle`
/// run) also the body's velocity, speed and heading.
pub fn agent_schema(body: bool) -> Value {
    let mut schema = json!({
        "title": AGENT_SCHEMA,
        "description": "One agent at step k: position x_i(k), input u_i(k) (x(k+1) = x(k) + u(k), (3.1)) and the status of its decision",
        "type": "object",
        "properties": {
            "step": { "type": "integer", "minimum": 0, "description": "the step k" },
            "id": { "type": "integer", "minimum": 1, "description": "the agent's id (the leader is N)" },
            "leader": { "type": "boolean" },
            "position": xy("x_i(k) (m)"),
            "input": xy("u_i(k) (m per step)"),
            "input_norm": { "type": "number", "description": "|u_i(k)| (m per step)" },
            "status": { "type": "string", "description": "solved, iteration_limit, fallback, path, arrived, frozen, waiting, or end at the final state" },
        },
        "required": ["step", "id", "leader", "position", "input", "input_norm", "status"],
    });
    if body {
        let p = &mut schema["properties"];
        p["velocity"] = xy("the body's velocity v_i(k) (m per step)");
        p["speed"] = json!({ "type": "number", "description": "|v_i(k)| (m per step)" });
        p["heading"] = json!({ "type": "number", "description": "the heading theta_i(k) (rad, from the x axis)" });
    }
    schema
}

/// The JSON schema of the event messages: an `events.jsonl` line, whose fields depend on its
/// `kind`.
pub fn event_schema() -> Value {
    json!({
        "title": EVENT_SCHEMA,
        "description": "One line of events.jsonl: link deactivation and reactivation, fallback, fault, injection, stray messages, restart, the end",
        "type": "object",
        "properties": {
            "kind": { "type": "string" },
            "step": { "type": "integer", "minimum": 0 },
        },
        "required": ["kind", "step"],
    })
}

/// Agent `a`'s state message at step `step`; at the run's final state (`last`), which has no
/// decision, the status is `end`, as in `trajectory.csv`. An agent with a body also gets
/// its velocity, speed and heading (`body.csv`).
pub fn agent_state(step: u64, a: &AgentState, leader: u32, last: bool) -> Value {
    let status = if last { "end" } else { a.status.as_str() };
    let mut m = json!({
        "step": step,
        "id": a.id,
        "leader": a.id == leader,
        "position": { "x": a.position.x, "y": a.position.y },
        "input": { "x": a.input.x, "y": a.input.y },
        "input_norm": a.input.norm(),
        "status": status,
    });
    if let Some(b) = &a.body {
        m["velocity"] = json!({ "x": b.velocity.x, "y": b.velocity.y });
        m["speed"] = json!(b.velocity.norm());
        m["heading"] = json!(b.heading);
    }
    m
}
