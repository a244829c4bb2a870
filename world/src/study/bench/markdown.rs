//! The benches as markdown tables (what the README shows).

use super::runtime::RuntimeBench;
use super::solver::SolverBench;

/// The solver bench as a markdown table, after a line naming the floor.
pub fn solver_markdown(b: &SolverBench) -> String {
    let f = &b.floor;
    let mut out = format!(
        "Floor (a bare Clarabel solve, setup included, of a fixed SOCP: 4 variables, 8 linear rows, one 3-cone; {} Clarabel iterations): p50 {:.1} µs, p99 {:.1} µs over {} solves.\n\n",
        f.iterations, f.p50_us, f.p99_us, f.repeats
    );
    out.push_str(
        "| preset | update | outcome | steps | solves | solve p50 (µs) | p50 / floor | p90 | p99 | max | SCP it. p50 | Clarabel it. p50 | steps/s |\n\
         |---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for r in &b.rows {
        out.push_str(&format!(
            "| {} | {} | {} | {} | {} | {:.0} | {:.1} | {:.0} | {:.0} | {:.0} | {} | {} | {:.0} |\n",
            r.preset,
            r.update,
            r.outcome,
            r.steps,
            r.solves,
            r.p50_us,
            r.floor_ratio,
            r.p90_us,
            r.p99_us,
            r.max_us,
            r.scp_p50,
            r.ipm_p50,
            r.steps_per_s
        ));
    }
    out
}

/// The runtime bench as a markdown table.
pub fn runtime_markdown(b: &RuntimeBench) -> String {
    let mut out = format!(
        "Floor (bare iceoryx2 ping-pong between two processes, pub-sub + event), before the rows: round trip p50 {:.1} µs, p99 {:.1} µs. Zenoh floor (the same over loopback TCP, sync API): p50 {:.1} µs, p99 {:.1} µs ({:.1}x iceoryx2's p50). Each turn of a row measures the floor again right before its processes run, and holds its ratios against that floor (`floor p50`: the turns' median). {} steps per `open-wide` run; a named scenario runs to its end unless `--steps` caps it. {}\n\n",
        b.floor_rtt_us[0],
        b.floor_rtt_us[1],
        b.zenoh_floor_rtt_us[0],
        b.zenoh_floor_rtt_us[1],
        b.zenoh_floor_rtt_us[0] / b.floor_rtt_us[0].max(1e-9),
        b.steps,
        if b.repeat > 1 {
            format!(
                "Each row: the medians of {} turns (in-process, then processes, one right after the other); each ratio the median of the turns' ratios.",
                b.repeat
            )
        } else {
            String::new()
        }
    );
    out.push_str(
        "| scenario | N | update | steps | outcome | steps/s in-process | steps/s processes | step p50/p99 in-process (µs) | step p50/p99 processes (µs) | IPC overhead p50/p99 (µs) | of which world's own work p50/p99 (µs) | processes / in-process | floor p50 (µs) | overhead / floor | (processes - in-process) / floor |\n\
         |---|---:|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for r in &b.rows {
        out.push_str(&format!(
            "| {} | {} | {} | {} | {} | {:.0} | {:.0} | {:.0} / {:.0} | {:.0} / {:.0} | {:.0} / {:.0} | {:.0} / {:.0} | {:.2} | {:.1} | {:.1} | {:.1} |\n",
            r.scenario,
            r.agents,
            r.update,
            r.steps,
            r.outcome,
            r.inprocess_steps_per_s,
            r.processes_steps_per_s,
            r.inprocess_step_us[0],
            r.inprocess_step_us[1],
            r.processes_step_us[0],
            r.processes_step_us[1],
            r.overhead_us[0],
            r.overhead_us[1],
            r.world_us[0],
            r.world_us[1],
            r.step_ratio,
            r.floor_rtt_p50_us,
            r.floor_ratio,
            r.extra_floor_ratio
        ));
    }
    if !b.versus_sequential.is_empty() {
        out.push_str(
            "\nThe processes flock (simultaneous) against the in-process sequential engine, steps/s:",
        );
        for v in &b.versus_sequential {
            out.push_str(&format!(
                " {} N = {}: {:.0} / {:.0} = {:.2}x;",
                v.scenario,
                v.agents,
                v.processes_simultaneous_steps_per_s,
                v.inprocess_sequential_steps_per_s,
                v.ratio
            ));
        }
        out.pop();
        out.push_str(".\n");
    }
    if b.rows.iter().any(|r| r.zenoh.is_some()) {
        out.push_str(
            "\nOver Zenoh (processes, every agent over loopback TCP):\n\n\
             | scenario | N | update | steps/s over Zenoh | step p50/p99 over Zenoh (µs) | IPC overhead p50/p99 (µs) | Zenoh / iceoryx2 step p50 | Zenoh floor p50 (µs) | overhead / Zenoh floor |\n\
             |---|---:|---|---:|---:|---:|---:|---:|---:|\n",
        );
        for r in &b.rows {
            let Some(z) = &r.zenoh else { continue };
            out.push_str(&format!(
                "| {} | {} | {} | {:.0} | {:.0} / {:.0} | {:.0} / {:.0} | {:.2} | {:.1} | {:.1} |\n",
                r.scenario,
                r.agents,
                r.update,
                z.steps_per_s,
                z.step_us[0],
                z.step_us[1],
                z.overhead_us[0],
                z.overhead_us[1],
                z.step_ratio,
                z.floor_rtt_p50_us,
                z.floor_ratio
            ));
        }
    }
    out
}
