//! The class of a failed run (issue 18): where it failed along the corridor, which link
//! broke, which limit it crossed, and what held the stranded agent, built on the
//! disconnection diagnosis of [`super::diagnosis`].
//!
//! **The stranded agent.** For a disconnection, the end of the broken link outside the
//! leader's component (the one left behind). For a collision, the agent closest to an
//! obstacle when that is the collision, else the one of the closest pair farther from the
//! leader. For a deadlock or a timeout (and a split with no broken link), the follower
//! farthest from the leader at the final state.
//!
//! **Where** ([`Place`]), for a walled corridor, from the stranded agent's position at the
//! final state: `s` is the arc length of its nearest point on the centre line (negative
//! before the entrance, measured along the first straight), `w = eta + r` the wall circles'
//! centre offset (`eta` the half width, `r` the circles' radius) and `d` its distance to the
//! centre line:
//! - `before_mouth`: `s < -(w + D_c)`, or `s <= w` with `d > w` (beside the entrance, outside
//!   the walls);
//! - `mouth`: `-(w + D_c) <= s <= w`: within one wall offset of the entrance line inside, up
//!   to `D_c` more outside (pressed against the first circles or the agent ahead);
//! - `corner`: within `w tan(|phi|/2) + w` of a turn of angle `phi` along the centre line
//!   (the mitred walls' set-back, plus the wall offset);
//! - `straight`: anywhere else, past the exit included.

use super::diagnosis::{self, Binding, Context, Crossed, Disconnection, Moved};
use crate::outcome::{Outcome, COLLISION_TOLERANCE};
use crate::report::StepRecord;
use crate::scenario::Scenario;
use serde::Serialize;
use tether_common::geometry::{
    closest_point_on_segment, cross, point_segment_distance, SegmentPoint,
};
use tether_common::{AgentId, Vec2};

/// Where along the corridor a run failed (see the module's doc for the bounds).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Place {
    /// Outside the corridor, before its entrance.
    BeforeMouth,
    /// At the entrance.
    Mouth,
    /// On a straight leg.
    Straight,
    /// At a turn.
    Corner,
}

/// Which kind of link broke.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LinkKind {
    /// The link to the leader.
    Leader,
    /// A link between two followers.
    Followers,
}

/// What held the stranded agent at its last decision.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Held {
    /// The soft terms of J alone: no hard limit bound it.
    #[serde(rename = "soft")]
    Soft,
    /// A hard limit of its safe set.
    #[serde(untagged)]
    Limit(Binding),
}

impl Place {
    /// The name used in records.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::BeforeMouth => "before_mouth",
            Self::Mouth => "mouth",
            Self::Straight => "straight",
            Self::Corner => "corner",
        }
    }
}

impl LinkKind {
    /// The name used in records.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Leader => "leader",
            Self::Followers => "followers",
        }
    }
}

impl Held {
    /// What a binding means for the stranded agent: `none` is `soft`.
    pub fn of(b: Binding) -> Self {
        match b {
            Binding::None => Self::Soft,
            b => Self::Limit(b),
        }
    }

    /// The name used in records (`soft`, `d_c`, `d_n`, `d_l`, `d_o`).
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Soft => "soft",
            Self::Limit(b) => b.as_str(),
        }
    }
}

/// The class of one failed run, `failure` in `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Failure {
    /// The stranded agent (see the module's doc).
    pub agent: AgentId,
    /// Where it was; `null` without a walled corridor.
    #[serde(rename = "where")]
    pub place: Option<Place>,
    /// Which link broke; `null` when none did (deadlock, timeout, collision).
    pub link: Option<LinkKind>,
    /// The limit the broken link crossed; `null` when none broke.
    pub limit: Option<Crossed>,
    /// What held the stranded agent at its last decision; `null` when it took none.
    pub held: Option<Held>,
}

/// A walled corridor's geometry, as [`Place`] reads it.
#[derive(Debug, Clone)]
pub struct Corridor<'a> {
    centre: &'a [Vec2],
    /// `eta + r`: the wall circles' centre offset from the centre line (m).
    offset: f64,
    d_c: f64,
}

impl<'a> Corridor<'a> {
    /// The corridor of `scenario`; `None` without walls. The half width is measured, as the
    /// smallest distance of a circle's surface to the centre line (decision 8).
    pub fn of(scenario: &'a Scenario) -> Option<Self> {
        let centre = &scenario.centre_line;
        if scenario.exit.is_none() || centre.len() < 2 {
            return None;
        }
        let offset = scenario
            .obstacles
            .iter()
            .map(|c| {
                centre
                    .windows(2)
                    .map(|w| point_segment_distance(c.center, w[0], w[1]))
                    .fold(f64::INFINITY, f64::min)
            })
            .fold(f64::INFINITY, f64::min);
        offset.is_finite().then_some(Self {
            centre,
            offset,
            d_c: scenario.params.d_c,
        })
    }

    /// Where `x` is along the corridor.
    pub fn place(&self, x: Vec2) -> Place {
        let legs: Vec<(Vec2, Vec2)> = self.centre.windows(2).map(|w| (w[0], w[1])).collect();
        let (leg, point) = legs
            .iter()
            .map(|&(a, b)| closest_point_on_segment(x, a, b))
            .enumerate()
            .fold((0, None::<SegmentPoint>), |best, (k, p)| match best.1 {
                Some(b) if b.distance <= p.distance => best,
                _ => (k, Some(p)),
            });
        let point = point.expect("two points at least");
        let lengths: Vec<f64> = legs.iter().map(|(a, b)| (b - a).norm()).collect();
        let start: f64 = lengths[..leg].iter().sum();
        let (a, b) = legs[0];
        let heading = (b - a) / lengths[0].max(f64::MIN_POSITIVE);
        let (s, d) = if leg == 0 {
            ((x - a).dot(&heading), cross(heading, x - a).abs())
        } else {
            (start + point.t * lengths[leg], point.distance)
        };
        let w = self.offset;
        if s < -(w + self.d_c) || (s <= w && d > w) {
            return Place::BeforeMouth;
        }
        if s <= w {
            return Place::Mouth;
        }
        let mut at = 0.0;
        for k in 0..legs.len().saturating_sub(1) {
            at += lengths[k];
            let (u, v) = (legs[k].1 - legs[k].0, legs[k + 1].1 - legs[k + 1].0);
            let phi = cross(u, v).atan2(u.dot(&v));
            if (s - at).abs() <= w * (phi.abs() / 2.0).tan() + w {
                return Place::Corner;
            }
        }
        Place::Straight
    }
}

/// The class of a run that ended with `outcome` at the state `last`, its previous record
/// `before` (the last decisions), and its first split `disconnection`; `None` for a run that
/// did not fail (`reached`, `interrupted`, `crashed`).
pub fn classify(
    scenario: &Scenario,
    ctx: &Context,
    outcome: Outcome,
    disconnection: Option<&Disconnection>,
    before: Option<&StepRecord>,
    last: &StepRecord,
) -> Option<Failure> {
    use Outcome::*;
    if !matches!(outcome, Disconnected | Deadlock | Collision | Timeout) {
        return None;
    }
    let leader = scenario.leader();
    let n = scenario.agents();
    let (x, present) = diagnosis::configuration(n, last);
    let broken = disconnection.and_then(|d| d.link.as_ref().map(|l| (d, l)));
    let from_leader = |i: usize| (x[i] - x[leader as usize - 1]).norm();
    let farthest = |ids: &mut dyn Iterator<Item = usize>| {
        ids.max_by(|&a, &b| from_leader(a).total_cmp(&from_leader(b)))
            .unwrap_or(0)
    };
    let t = &last.truth;
    let agent = if let Some((d, l)) = broken.filter(|_| outcome != Collision) {
        let home = d.components.iter().find(|c| c.contains(&leader));
        let out = l
            .agents
            .iter()
            .find(|id| home.is_none_or(|c| !c.contains(id)));
        *out.unwrap_or(&l.agents[0])
    } else if outcome == Collision {
        let i = match (t.closest_obstacle, t.closest_pair) {
            (Some((i, d)), _) if d < scenario.params.d_o - COLLISION_TOLERANCE => i,
            (_, Some((i, j, _))) => farthest(&mut [i, j].into_iter()),
            _ => 0,
        };
        i as AgentId + 1
    } else {
        let followers = (0..n).filter(|&i| present[i] && i + 1 != leader as usize);
        farthest(&mut followers.into_iter()) as AgentId + 1
    };
    let held = broken
        .and_then(|(d, _)| d.agents.iter().find(|a| a.id == agent).map(|a| a.binding))
        .or_else(|| {
            let before = before?;
            let decision = before
                .agents
                .iter()
                .find(|a| a.id == agent)?
                .decision
                .as_ref()?;
            let (xb, pb) = diagnosis::configuration(n, before);
            let moved = Moved {
                before: &xb,
                present: &pb,
                after: &x,
            };
            Some(diagnosis::binding(ctx, &moved, agent, decision))
        })
        .map(Held::of)
        .filter(|_| agent != leader);
    Some(Failure {
        agent,
        place: Corridor::of(scenario).map(|c| c.place(x[agent as usize - 1])),
        link: broken.map(|(_, l)| {
            if l.agents.contains(&leader) {
                LinkKind::Leader
            } else {
                LinkKind::Followers
            }
        }),
        limit: broken.map(|(_, l)| l.crossed),
        held,
    })
}

#[cfg(test)]
#[path = "failure_tests.rs"]
mod tests;
