//! `--trace FILE`: the run as a Chrome trace (the JSON trace-event format that Perfetto and
//! chrome://tracing open). One track per process: the world (pid 0) and each agent (pid =
//! its id). Each step is a `step` span on the world's track and, on each agent's track, a
//! `downlink`, an `agent` span holding its `solve`, and an `uplink`. The world builds it from
//! the timestamps the agents send back with their inputs, so no process merges files.

use crate::report::StepRecord;
use serde_json::{json, Value};

/// The trace of `steps` (the run's records), times relative to its first step.
pub fn chrome_trace(steps: &[StepRecord], leader: u32) -> Value {
    let origin = steps
        .iter()
        .find_map(|r| r.timing.as_ref().map(|t| t.started_ns))
        .unwrap_or(0);
    let us = |ns: u64| ns.saturating_sub(origin) as f64 / 1000.0;
    let span = |name: String, pid: u32, from: u64, to: u64, step: u64| {
        json!({"name": name, "cat": "tether", "ph": "X", "pid": pid, "tid": 0,
               "ts": us(from), "dur": to.saturating_sub(from) as f64 / 1000.0, "args": {"step": step}})
    };
    let mut events = vec![
        json!({"name": "process_name", "ph": "M", "pid": 0, "tid": 0, "args": {"name": "world"}}),
    ];
    let mut agents: Vec<u32> = steps
        .iter()
        .flat_map(|r| r.agents.iter().map(|a| a.id))
        .collect();
    agents.sort_unstable();
    agents.dedup();
    for id in agents {
        let name = if id == leader {
            format!("leader (agent {id})")
        } else {
            format!("agent {id}")
        };
        events.push(
            json!({"name": "process_name", "ph": "M", "pid": id, "tid": 0, "args": {"name": name}}),
        );
        events.push(json!({"name": "process_sort_index", "ph": "M", "pid": id, "tid": 0, "args": {"sort_index": id}}));
    }
    for r in steps {
        let Some(t) = &r.timing else { continue };
        events.push(span(
            format!("step {}", r.step),
            0,
            t.started_ns,
            t.applied_ns,
            r.step,
        ));
        for h in &t.hops {
            let n = h.ns;
            events.push(span("downlink".into(), h.agent, n[0], n[1], r.step));
            events.push(span("agent".into(), h.agent, n[1], n[4], r.step));
            events.push(span("solve".into(), h.agent, n[2], n[3], r.step));
            events.push(span("uplink".into(), h.agent, n[4], n[5], r.step));
        }
    }
    json!({"traceEvents": events, "displayTimeUnit": "ms"})
}
