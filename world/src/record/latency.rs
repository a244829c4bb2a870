//! Where the time of a step goes: per stage, per agent and over all agents (`--profile`).
//!
//! The stages of one agent's step, from its [`Hops`]:
//! - `downlink`: the world published the view → the agent received it;
//! - `agent`: the agent received the view → it published its input (`solve` is inside it);
//! - `solve`: its controller ran;
//! - `uplink`: the agent published → the world received it;
//! - `round_trip`: the world published → the world received, `downlink + agent + uplink`.
//!
//! And of the world's step: `world` (the world's own work: sensing, ground truth, applying,
//! judging; the step less the time spent waiting for the flock) and `step` (the whole step).
//! Percentiles come from HDR histograms at 3 significant figures, in microseconds.

use crate::report::Hops;
use crate::report::{Event, Sink, StepRecord};
use hdrhistogram::Histogram;
use serde::Serialize;
use std::collections::BTreeMap;
use std::io::{self, Write};

/// The agent stages, in order.
pub const AGENT_STAGES: [&str; 5] = ["downlink", "agent", "solve", "uplink", "round_trip"];
/// The world's stages, in order: its own work, then the whole step.
pub const WORLD_STAGES: [&str; 2] = ["world", "step"];

/// One agent's stage times of one step (ns), from its hops.
pub fn stages(h: &Hops) -> [u64; 5] {
    let d = |a: usize, b: usize| h.ns[b].saturating_sub(h.ns[a]);
    [d(0, 1), d(1, 4), d(2, 3), d(4, 5), d(0, 5)]
}

/// Percentiles of one stage (µs).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Percentiles {
    /// Median stage time (µs).
    pub p50: f64,
    /// 90th percentile.
    pub p90: f64,
    /// 99th percentile.
    pub p99: f64,
    /// 99.9th percentile.
    pub p999: f64,
    /// Longest stage time (µs).
    pub max: f64,
    /// Number of stage times recorded.
    pub count: u64,
}

/// The histogram of every percentile tether reports: values from 1 to 1e11 (ns or µs) at 3
/// significant figures; larger samples saturate at the top.
pub fn histogram() -> Histogram<u64> {
    histogram_to(TOP)
}

/// The top of [`histogram`]'s values.
const TOP: u64 = 100_000_000_000;

/// [`histogram`] with room for values up to `high` only (at most [`TOP`]): the same buckets
/// from 1 up, so the same percentiles of samples up to `high`, and fewer counts to allocate.
fn histogram_to(high: u64) -> Histogram<u64> {
    Histogram::new_with_bounds(1, high.clamp(2, TOP), 3).expect("valid histogram bounds")
}

fn percentiles(h: &Histogram<u64>) -> Percentiles {
    let us = |ns: u64| ns as f64 / 1000.0;
    Percentiles {
        p50: us(h.value_at_quantile(0.5)),
        p90: us(h.value_at_quantile(0.9)),
        p99: us(h.value_at_quantile(0.99)),
        p999: us(h.value_at_quantile(0.999)),
        max: us(h.max()),
        count: h.len(),
    }
}

/// The `latency` section of `summary.json`.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Latency {
    /// Each agent stage over all agents.
    pub all: BTreeMap<String, Percentiles>,
    /// Each agent stage per agent id.
    pub per_agent: BTreeMap<String, BTreeMap<String, Percentiles>>,
    /// Each world stage (`world`, `step`).
    pub world: BTreeMap<String, Percentiles>,
}

/// Steps of one agent whose stage times are kept as they come: as many as take the room of a
/// histogram per stage (5 x 229 kB; 10,000 agents' would be 11 GB), so a long run of a few
/// agents counts them and a short run of many keeps them.
const KEPT_STEPS: usize = 28_672;

/// One agent's stage times: kept as they come for its first [`KEPT_STEPS`] steps, then
/// counted in one histogram per stage. Either way the same percentiles.
enum AgentTimes {
    Kept(Vec<[u64; 5]>),
    Counted(Vec<Histogram<u64>>),
}

impl AgentTimes {
    fn record(&mut self, st: [u64; 5]) {
        match self {
            Self::Kept(kept) if kept.len() < KEPT_STEPS => kept.push(st),
            Self::Kept(kept) => {
                let mut hs: Vec<_> = (0..5).map(|_| histogram()).collect();
                for s in kept.iter().chain([&st]) {
                    count(&mut hs, s);
                }
                *self = Self::Counted(hs);
            }
            Self::Counted(hs) => count(hs, &st),
        }
    }

    /// Its percentiles per stage; kept times are counted in histograms as large as their
    /// largest value needs.
    fn percentiles(&self) -> BTreeMap<String, Percentiles> {
        match self {
            Self::Counted(hs) => named(hs, &AGENT_STAGES),
            Self::Kept(kept) => {
                let mut hs: Vec<_> = (0..5)
                    .map(|k| histogram_to(kept.iter().map(|s| s[k]).max().unwrap_or(0)))
                    .collect();
                kept.iter().for_each(|s| count(&mut hs, s));
                named(&hs, &AGENT_STAGES)
            }
        }
    }
}

/// Counts one step's stage times `st` in the histograms `hs` of the stages.
fn count(hs: &mut [Histogram<u64>], st: &[u64; 5]) {
    for (h, &ns) in hs.iter_mut().zip(st) {
        h.saturating_record(ns.max(1));
    }
}

/// The percentiles of histograms `hs`, by the stage names `names`.
fn named(hs: &[Histogram<u64>], names: &[&str]) -> BTreeMap<String, Percentiles> {
    names
        .iter()
        .zip(hs)
        .map(|(n, h)| (n.to_string(), percentiles(h)))
        .collect()
}

/// Collects the stage times of a run and writes them per step to `latency.csv`.
pub struct Profile<W: Write> {
    all: Vec<Histogram<u64>>,
    per_agent: BTreeMap<u32, AgentTimes>,
    world: Vec<Histogram<u64>>,
    csv: W,
    error: Option<io::Error>,
}

impl<W: Write> Profile<W> {
    /// A profile writing its raw rows to `csv`.
    pub fn new(mut csv: W) -> Self {
        let error = writeln!(
            csv,
            "step,id,downlink_us,agent_us,solve_us,uplink_us,round_trip_us,world_us,step_us"
        )
        .err();
        Self {
            all: (0..5).map(|_| histogram()).collect(),
            per_agent: BTreeMap::new(),
            world: (0..2).map(|_| histogram()).collect(),
            csv,
            error,
        }
    }

    /// The percentiles so far.
    pub fn latency(&self) -> Latency {
        Latency {
            all: named(&self.all, &AGENT_STAGES),
            per_agent: self
                .per_agent
                .iter()
                .map(|(id, times)| (id.to_string(), times.percentiles()))
                .collect(),
            world: named(&self.world, &WORLD_STAGES),
        }
    }

    /// The first write error, if any (rows after it were not written).
    pub fn error(&mut self) -> Option<io::Error> {
        self.error.take()
    }
}

impl<W: Write> Sink for Profile<W> {
    fn step(&mut self, r: &StepRecord) {
        let Some(t) = &r.timing else { return };
        let step_ns = t.applied_ns.saturating_sub(t.started_ns);
        let world_ns = step_ns.saturating_sub(t.flock_ns);
        self.world[0].saturating_record(world_ns.max(1));
        self.world[1].saturating_record(step_ns.max(1));
        for h in &t.hops {
            let st = stages(h);
            count(&mut self.all, &st);
            self.per_agent
                .entry(h.agent)
                .or_insert_with(|| AgentTimes::Kept(Vec::new()))
                .record(st);
            if self.error.is_none() {
                let us = |ns: u64| ns as f64 / 1000.0;
                self.error = writeln!(
                    self.csv,
                    "{},{},{:.3},{:.3},{:.3},{:.3},{:.3},{:.3},{:.3}",
                    r.step,
                    h.agent,
                    us(st[0]),
                    us(st[1]),
                    us(st[2]),
                    us(st[3]),
                    us(st[4]),
                    us(world_ns),
                    us(step_ns)
                )
                .err();
            }
        }
        // a step's rows at once: what is recorded is on disk, one write a step
        if self.error.is_none() {
            self.error = self.csv.flush().err();
        }
    }

    fn event(&mut self, _: &Event) {}
}

/// The terminal table of a profile: one row per stage over all agents, then the world.
pub fn table(l: &Latency) -> String {
    let mut out = format!(
        "{:<12} {:>10} {:>10} {:>10} {:>10} {:>10} {:>8}\n",
        "stage (µs)", "p50", "p90", "p99", "p99.9", "max", "count"
    );
    let row = |name: &str, p: &Percentiles| {
        format!(
            "{:<12} {:>10.1} {:>10.1} {:>10.1} {:>10.1} {:>10.1} {:>8}\n",
            name, p.p50, p.p90, p.p99, p.p999, p.max, p.count
        )
    };
    for name in AGENT_STAGES {
        out += &row(name, &l.all[name]);
    }
    for name in WORLD_STAGES {
        out += &row(name, &l.world[name]);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_agents_kept_times_take_no_more_room_than_its_histograms() {
        // a step's five times (40 B) against one count (8 B) of each stage's histogram
        assert_eq!(KEPT_STEPS, histogram().distinct_values());
    }

    #[test]
    fn an_agents_percentiles_are_the_same_kept_or_counted() {
        let mut direct: Vec<_> = (0..5).map(|_| histogram()).collect();
        let mut times = AgentTimes::Kept(Vec::new());
        for k in 0..=KEPT_STEPS as u64 {
            // stage 3: one sample past the top, which saturates either way
            let top = if k == 500 { u64::MAX } else { 1 };
            let st = [k % 977, 3 * k % 7919, k * k % 104_729 + 1, top, 10 * k];
            count(&mut direct, &st);
            times.record(st);
            if k == 1000 || k == KEPT_STEPS as u64 - 1 {
                assert!(matches!(times, AgentTimes::Kept(_)), "{k}");
                let expect = named(&direct, &AGENT_STAGES);
                assert_eq!(times.percentiles(), expect, "{k}");
            }
        }
        assert!(matches!(times, AgentTimes::Counted(_)));
        let expect = named(&direct, &AGENT_STAGES);
        assert_eq!(times.percentiles(), expect);
        assert_eq!(expect["uplink"].count, KEPT_STEPS as u64 + 1);
    }

    #[test]
    fn stages_add_up_to_the_round_trip() {
        let h = Hops {
            agent: 2,
            step: 3,
            ns: [100, 150, 160, 900, 910, 1000],
        };
        let s = stages(&h);
        assert_eq!(s, [50, 760, 740, 90, 900]);
        assert_eq!(s[0] + s[1] + s[3], s[4]);
    }
}
