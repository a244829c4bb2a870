//! Ground-truth metrics of one configuration: the sensing graph `G_s` (3.8), the neighbour
//! graph `G_n` and its Laplacian `L_n` (3.9)-(3.10), the Fiedler value, the closest pair and
//! the closest agent-obstacle distance.

use crate::simulation::sensing::Sensors;
use tether_common::geometry::surface_distance;
use tether_common::graph::{fiedler_value, is_connected, laplacian, Edge};
use tether_common::{Circle, Params, Vec2};

/// What the world knows of one configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct GroundTruth {
    /// Edges of `G_s` (0-based indices, `i < j`).
    pub sensing: Vec<Edge>,
    /// Edges of `G_n`: sensing edges no longer than `D_n`.
    pub neighbours: Vec<Edge>,
    /// Fiedler value of `L_n` over the present agents.
    pub fiedler: f64,
    /// Whether `G_n` over the present agents is connected.
    pub connected: bool,
    /// The closest pair of agents and their distance.
    pub closest_pair: Option<(usize, usize, f64)>,
    /// The agent closest to an obstacle surface and that distance.
    pub closest_obstacle: Option<(usize, f64)>,
}

impl GroundTruth {
    /// Measures a configuration where every agent is present.
    pub fn measure(params: &Params, obstacles: &[Circle], positions: &[Vec2]) -> Self {
        Self::measure_present(params, obstacles, positions, &vec![true; positions.len()])
    }

    /// Measures a configuration over the agents marked `present` (removed agents are out of
    /// the graph and the distances).
    pub fn measure_present(
        params: &Params,
        obstacles: &[Circle],
        positions: &[Vec2],
        present: &[bool],
    ) -> Self {
        let sensors = Sensors::new(params, obstacles);
        let idx: Vec<usize> = (0..positions.len()).filter(|&i| present[i]).collect();
        let mut sensing = Vec::new();
        let mut neighbours = Vec::new();
        let mut closest_pair: Option<(usize, usize, f64)> = None;
        for (a, &i) in idx.iter().enumerate() {
            let near = sensors.circles_near(positions[i], params.d_s);
            for &j in &idx[a + 1..] {
                let d = (positions[i] - positions[j]).norm();
                if closest_pair.is_none_or(|c| d < c.2) {
                    closest_pair = Some((i, j, d));
                }
                if sensors.sees_agent_among(positions[i], positions[j], &near) {
                    sensing.push((i, j));
                    if d <= params.d_n {
                        neighbours.push((i, j));
                    }
                }
            }
        }
        let closest_obstacle = idx
            .iter()
            .flat_map(|&i| {
                obstacles
                    .iter()
                    .map(move |c| (i, surface_distance(positions[i], c)))
            })
            .min_by(|a, b| a.1.total_cmp(&b.1));
        // the graph over present agents only: renumber
        let pos_of = |i: usize| idx.iter().position(|&k| k == i).expect("present");
        let renumbered: Vec<Edge> = neighbours
            .iter()
            .map(|&(i, j)| (pos_of(i), pos_of(j)))
            .collect();
        let fiedler = fiedler_value(&laplacian(idx.len(), &renumbered));
        let connected = is_connected(idx.len(), &renumbered);
        Self {
            sensing,
            neighbours,
            fiedler,
            connected,
            closest_pair,
            closest_obstacle,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_chain_is_connected_and_an_occluded_link_breaks_it() {
        let p = Params::default();
        let chain: Vec<Vec2> = (0..5).map(|k| Vec2::new(0.7 * k as f64, 0.0)).collect();
        let t = GroundTruth::measure(&p, &[], &chain);
        assert!(t.connected);
        assert!((t.fiedler - 0.381966).abs() < 1e-5);
        assert_eq!(t.neighbours.len(), 4);
        assert_eq!(t.sensing.len(), 7); // pairs within 2 m
        let (_, _, d) = t.closest_pair.unwrap();
        assert!((d - 0.7).abs() < 1e-12);
        // an obstacle on the line of sight between agents 2 and 3 (indices 1 and 2)
        let t = GroundTruth::measure(&p, &[Circle::new(1.05, 0.0, 0.05)], &chain);
        assert!(!t.connected);
        assert_eq!(t.fiedler, 0.0);
        let (i, d) = t.closest_obstacle.unwrap();
        assert!(i == 1 || i == 2);
        assert!((d - 0.3).abs() < 1e-9);
    }

    #[test]
    fn removed_agents_leave_the_graph() {
        let p = Params::default();
        let chain: Vec<Vec2> = (0..3).map(|k| Vec2::new(0.7 * k as f64, 0.0)).collect();
        let t = GroundTruth::measure_present(&p, &[], &chain, &[true, false, true]);
        // 0 and 2 are 1.4 apart: sensed, not neighbours
        assert!(!t.connected);
        assert_eq!(t.sensing, vec![(0, 2)]);
    }
}
