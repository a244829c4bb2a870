//! Initial positions of the flock (Assumption 3.1: `G_n` connected at k = 0).

use super::file::FormationSpec;
use super::initial::Grid;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tether_common::{Params, Vec2};

/// Offsets from the leader of the staggered two-column formation, front to back.
const STAGGERED: [(f64, f64); 4] = [(-0.65, 0.25), (-1.0, -0.35), (-1.55, 0.15), (-2.0, -0.4)];

/// Why no formation could be made.
#[derive(Debug, Clone, PartialEq)]
pub enum FormationError {
    /// `given` lists a number of positions other than N.
    Count {
        /// How many were given.
        given: usize,
        /// Number of agents N, the leader included.
        expected: usize,
    },
    /// A spacing or margin that makes no formation.
    Value {
        /// The scenario-file key (`formation.spacing` or `formation.margin`).
        field: &'static str,
        /// The value it was given (m).
        value: f64,
        /// Why it is rejected.
        reason: String,
    },
    /// The random draw found no place for a follower.
    NoRoom {
        /// The id of the follower left without a place.
        id: usize,
    },
}

/// Positions of agents 1..=N (index id - 1), the leader (N) at `leader`, the others behind
/// it, "behind" being `-heading`.
pub fn positions(
    spec: &FormationSpec,
    params: &Params,
    leader: Vec2,
    heading: Vec2,
    seed: u64,
) -> Result<Vec<Vec2>, FormationError> {
    let n = params.agents;
    let side = Vec2::new(-heading.y, heading.x);
    let at = |back: f64, left: f64| leader + heading * back + side * left;
    // followers by rank: rank 1 is right behind the leader (agent N-1), rank N-1 is agent 1
    let by_rank: Vec<Vec2> = match spec {
        FormationSpec::Line { spacing } => {
            let s = spacing.unwrap_or(params.d_r);
            if !(s.is_finite() && s >= params.d_c && s <= params.d_n) {
                return Err(FormationError::Value {
                    field: "formation.spacing",
                    value: s,
                    reason: format!(
                        "must lie in [d_c, d_n] = [{}, {}] to start connected and collision-free",
                        params.d_c, params.d_n
                    ),
                });
            }
            (1..n).map(|r| at(-(r as f64) * s, 0.0)).collect()
        }
        FormationSpec::Staggered => (1..n)
            .map(|r| {
                let (dx, dy) = STAGGERED[(r - 1) % 4];
                at(dx - 1.4 * ((r - 1) / 4) as f64, dy)
            })
            .collect(),
        FormationSpec::Random { margin } => {
            random(params, leader, heading, seed, margin.unwrap_or(0.05))?
        }
        FormationSpec::Given { positions } => {
            if positions.len() != n {
                return Err(FormationError::Count {
                    given: positions.len(),
                    expected: n,
                });
            }
            return Ok(positions.iter().map(|p| Vec2::new(p[0], p[1])).collect());
        }
    };
    let mut all: Vec<Vec2> = by_rank.into_iter().rev().collect();
    all.push(leader);
    Ok(all)
}

/// Followers drawn one by one, front to back: each at a random distance in
/// `[D_c + margin, D_n - margin]` from a random agent already placed, in the half-plane
/// behind it, at least `D_c + margin` from every other agent, and behind the leader.
fn random(
    params: &Params,
    leader: Vec2,
    heading: Vec2,
    seed: u64,
    margin: f64,
) -> Result<Vec<Vec2>, FormationError> {
    let (lo, hi) = (params.d_c + margin, params.d_n - margin);
    if !(margin.is_finite() && margin >= 0.0 && lo < hi) {
        return Err(FormationError::Value {
            field: "formation.margin",
            value: margin,
            reason: format!(
                "must be non-negative and below (d_n - d_c) / 2 = {}",
                (params.d_n - params.d_c) / 2.0
            ),
        });
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut placed = vec![leader];
    // the agents placed, filed by cell: only those around a candidate can be within `lo` of
    // it, so each try costs O(1) and the draw O(N), with the same outcome as testing all
    let mut grid = Grid::new(2.0 * lo);
    grid.insert(0, leader);
    for rank in 1..params.agents {
        let mut found = None;
        for _ in 0..10_000 {
            let anchor = placed[rng.random_range(0..placed.len())];
            let angle = rng.random_range(-std::f64::consts::FRAC_PI_2..std::f64::consts::FRAC_PI_2);
            let dist = rng.random_range(lo..hi);
            let back = -heading * angle.cos() + Vec2::new(-heading.y, heading.x) * angle.sin();
            let p = anchor + back * dist;
            let behind = (p - leader).dot(&heading) < -params.d_c;
            if behind && grid.around(p).all(|k| (p - placed[k]).norm() >= lo) {
                found = Some(p);
                break;
            }
        }
        let p = found.ok_or(FormationError::NoRoom {
            id: params.agents - rank,
        })?;
        grid.insert(placed.len(), p);
        placed.push(p);
    }
    // placed: leader, rank 1 (agent N-1), ..., rank N-1 (agent 1); the caller wants the
    // followers by rank
    placed.remove(0);
    Ok(placed)
}
