//! The world's sensing alone: runs a preset in-process (simultaneous), then replays the
//! positions of each of its steps through the ground truth and every agent's view, as the
//! world does per step (the circles near each agent found once for both), `REPEATS` times. Prints the p50 over the steps of the best repeat.
//!
//! `cargo build --release --workspace --examples`, then
//! `./target/release/examples/sensing_replay [PRESET] [REPEATS] [FILE]`
//! (defaults: `fig3-13`, 9). With `FILE`, the positions are read from it if it exists (one
//! line per step, `x y` per agent), else written to it after the run: the run is then done
//! once only. Under `valgrind --tool=callgrind --toggle-collect='sensing_replay::replay'` it
//! counts the instructions of the replays only.

use std::time::Instant;
use tether_common::{AgentId, RunPlan, Vec2};
use tether_world::flock::InProcess;
use tether_world::report::Memory;
use tether_world::scenario::{self, Source};
use tether_world::sensing::index::AgentIndex;
use tether_world::sensing::Sensors;
use tether_world::simulation::World;
use tether_world::truth::GroundTruth;

/// One replay of every step: the ground truth and each agent's view. Returns a checksum
/// (the views' sizes) so that nothing is optimised away, and each step's time (ns).
#[inline(never)]
fn replay(sensors: &Sensors, steps: &[Vec<Vec2>], leader: AgentId, d_s: f64) -> (usize, Vec<u64>) {
    let mut sum = 0;
    let mut times = Vec::with_capacity(steps.len());
    for positions in steps {
        let started = Instant::now();
        let present = vec![true; positions.len()];
        let index = AgentIndex::new(positions, d_s);
        let near = GroundTruth::circles_near(sensors, positions, &present);
        let truth = GroundTruth::sense_among(sensors, &index, positions, &present, &near);
        sum += truth.sensing.len();
        for id in 1..=positions.len() as AgentId {
            let view = sensors.view(
                Some(&index),
                Some(&near[id as usize - 1]),
                0,
                id,
                positions,
                &present,
                Vec2::zeros(),
                id == leader,
            );
            sum += view.agents.len() + view.obstacles.len();
        }
        times.push(started.elapsed().as_nanos() as u64);
    }
    (sum, times)
}

/// The positions at the start of each step of the scenario's in-process run.
fn run(scenario: &scenario::Scenario) -> Result<Vec<Vec<Vec2>>, String> {
    let plan = RunPlan::default();
    let mut flock = InProcess::new(&scenario.briefing(&plan, None)).map_err(|e| e.to_string())?;
    let mut memory = Memory::default();
    World::new(scenario, plan.update).run(&mut flock, &mut memory, &|| false);
    Ok(memory
        .steps
        .iter()
        .map(|r| r.agents.iter().map(|a| a.position).collect())
        .collect())
}

/// Positions written by this example: one line per step, `x y` per agent.
fn parse(text: &str) -> Result<Vec<Vec<Vec2>>, String> {
    text.lines()
        .map(|line| {
            let v: Vec<f64> = line
                .split_whitespace()
                .map(|w| w.parse().map_err(|e| format!("position {w:?}: {e}")))
                .collect::<Result<_, String>>()?;
            Ok(v.chunks_exact(2).map(|c| Vec2::new(c[0], c[1])).collect())
        })
        .collect()
}

fn main() -> Result<(), String> {
    let mut args = std::env::args().skip(1);
    let preset = args.next().unwrap_or_else(|| "fig3-13".into());
    let repeats: usize = match args.next() {
        Some(r) => r.parse().map_err(|e| format!("REPEATS {r:?}: {e}"))?,
        None => 9,
    };
    let file = args.next();
    let scenario = scenario::load(&Source::from_arg(&preset), &[]).map_err(|e| e.to_string())?;
    let steps = match file.as_deref().map(std::fs::read_to_string) {
        Some(Ok(text)) => parse(&text)?,
        _ => {
            let steps = run(&scenario)?;
            if let Some(file) = &file {
                let text: String = steps
                    .iter()
                    .map(|ps| {
                        let xs: Vec<String> =
                            ps.iter().map(|p| format!("{:?} {:?}", p.x, p.y)).collect();
                        xs.join(" ") + "\n"
                    })
                    .collect();
                std::fs::write(file, text).map_err(|e| format!("{file}: {e}"))?;
            }
            steps
        }
    };
    let sensors = Sensors::new(&scenario.params, &scenario.obstacles);
    let mut best = u64::MAX;
    let mut checksum = 0;
    for _ in 0..repeats {
        let (sum, mut times) = replay(&sensors, &steps, scenario.leader(), scenario.params.d_s);
        times.sort_unstable();
        best = best.min(times.get(times.len() / 2).copied().unwrap_or(0));
        checksum = sum;
    }
    println!(
        "{preset}: {} steps, {} circles, sensing + ground truth p50 {:.1} us per step (best of {repeats}), checksum {checksum}",
        steps.len(),
        scenario.obstacles.len(),
        best as f64 / 1000.0
    );
    Ok(())
}

/// mimalloc: a step allocates many small vectors (the solver's subproblems, the views).
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;
