//! The MPC cost `J = sum_t U(y_t) + u_t^T R u_t` (3.27) term by term, in the follower's local
//! frame (its current position is the origin, `y` is a predicted position `x_i + u`): the
//! potential field `U` of (3.11) and its four terms, and the input cost. Gains `c1..c4` are
//! applied by [`Terms::total`] and [`gradient`], not inside the terms' values.
//!
//! One module per term holds everything about its equation: its value and gradient, the
//! convex model the SCP minimises, and which sensed agents and obstacles matter within a
//! step's reach ([`Term`]):
//! - [`input`]: `u^T R u` (3.27), exact quadratic;
//! - [`f1`] (3.12) / (2.17): `sum_{j in N^sigma} w_ij (||y - x_j|| - D_r)^n`, PSD
//!   second-order model;
//! - [`f2`] (3.14)-(3.15): `hinge(D_or - ||y - o_i||)^2`, `o_i` the closest obstacle point,
//!   hinge of the linearised distances;
//! - [`f3`] (3.21)-(3.25): the line-of-sight margin, per link weighted or on the minimum over
//!   links (`LosMargin`, decision 10 in docs/decisions.md), on the clamped segment, hinge
//!   of the linearised clearances;
//! - [`f4`] (3.26) / (2.21): `scale * sum_m hinge(||y - x_m|| - D_n)^2` over sensed
//!   non-neighbours, `scale` from [`f4::cohesion_scale`] (decision 11 in
//!   docs/decisions.md), exact cone.
//!
//! "Goes to infinity" in the thesis is a hard constraint in the MPC, not part of `U`
//! (decision 4 in docs/decisions.md); the hinges are zero beyond `D_or` and `D_lr`.

pub mod f1;
pub mod f2;
pub mod f3;
pub mod f4;
pub mod input;

use crate::qp::{self, Columns, Qp};
use serde::{Deserialize, Serialize};
use tether_common::{AgentId, Circle, Params, Vec2};

/// An active link `j in N_i^sigma` as the potential sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Link {
    /// The neighbour's id.
    pub id: AgentId,
    /// Its position in the local frame (m).
    pub position: Vec2,
    /// Its link weight `w_ij`.
    pub weight: f64,
}

/// Everything `U` depends on besides the agent's own position, at one stage.
#[derive(Debug, Clone, Copy)]
pub struct Surroundings<'a> {
    /// `N_i^sigma` with weights.
    pub links: &'a [Link],
    /// Sensed non-neighbours (beyond `D_n` at step k), positions in the local frame.
    pub others: &'a [Vec2],
    /// Sensed obstacle circles, local frame.
    pub obstacles: &'a [Circle],
    /// The factor of `f4`, from [`f4::cohesion_scale`].
    pub cohesion: f64,
}

/// A term's value and gradient with respect to `y`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Value {
    /// The term's value at `y`.
    pub value: f64,
    /// Its gradient in `y`.
    pub gradient: Vec2,
}

/// The four terms of (3.11) at one position, without their gains.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Terms {
    /// `f1` (3.12), summed over `N_i^sigma`.
    pub f1: f64,
    /// `f2` (3.14).
    pub f2: f64,
    /// `f3` (3.21).
    pub f3: f64,
    /// `f4` (3.26), summed over the sensed non-neighbours, scale included.
    pub f4: f64,
}

impl Terms {
    /// `U = c1 f1 + c2 f2 + c3 f3 + c4 f4` (3.11).
    pub fn total(&self, p: &Params) -> f64 {
        p.c1() * self.f1 + p.c2 * self.f2 + p.c3 * self.f3 + p.c4 * self.f4
    }

    /// Term-wise sum.
    pub fn add(&self, o: &Terms) -> Terms {
        Terms {
            f1: self.f1 + o.f1,
            f2: self.f2 + o.f2,
            f3: self.f3 + o.f3,
            f4: self.f4 + o.f4,
        }
    }
}

/// `U`'s terms at `y` (3.11).
pub fn field(y: Vec2, s: &Surroundings, params: &Params) -> Terms {
    Terms {
        f1: f1::value(y, s.links, params).value,
        f2: f2::value(y, s.obstacles, params).value,
        f3: f3::value(y, s.links, s.obstacles, params).value,
        f4: f4::value(y, s.others, s.cohesion, params).value,
    }
}

/// `grad U = c1 grad f1 + c2 grad f2 + c3 grad f3 + c4 grad f4` at `y` (3.11).
pub fn gradient(y: Vec2, s: &Surroundings, params: &Params) -> Vec2 {
    params.c1() * f1::value(y, s.links, params).gradient
        + params.c2 * f2::value(y, s.obstacles, params).gradient
        + params.c3 * f3::value(y, s.links, s.obstacles, params).gradient
        + params.c4 * f4::value(y, s.others, s.cohesion, params).gradient
}

/// A term of `J` (3.27) as the SCP sees it: at each stage of a step it chooses the sensed
/// agents and obstacles that can matter within the step's reach and reserves the epigraph
/// slack columns its convex model needs ([`Term::plan`]); the returned [`StageModel`] then
/// writes that model at every iterate.
pub trait Term {
    /// Plans the term at one stage: `reach` is how far the agent can get by then (m, the
    /// relevance margin included); the slack columns are taken from `columns` in order.
    fn plan(
        &self,
        stage: &Surroundings,
        params: &Params,
        reach: f64,
        columns: &mut Columns,
    ) -> Planned;
}

/// A term's model for one stage, as [`Term::plan`] returns it.
pub type Planned = Box<dyn StageModel>;

/// One term's convex model at one stage, its columns fixed for the step.
pub trait StageModel {
    /// Adds the term's gain times its convex model around `y`, the iterate's position at
    /// stage `t`, to `qp`: cost entries, then rows and cones.
    fn write(&self, qp: &mut Qp, t: usize, y: Vec2, stage: &Surroundings, params: &Params);
}

/// The terms of `J` in the order the SCP takes their columns (within a stage) and writes
/// their cost entries and rows (all stages of one term, then the next term).
pub const TERMS: [&dyn Term; 5] = [&input::InputCost, &f1::F1, &f2::F2, &f3::F3, &f4::F4];

fn hinge(x: f64) -> f64 {
    x.max(0.0)
}

/// The convex model of `hinge(margin - d(y))` at `ybar`, for the epigraph slack `slack >= 0`:
/// `slack >= margin - (d + g . (y_t - ybar))`, i.e.
/// `-g . y_t - slack <= d - g . ybar - margin`, with `d`, `g` the distance and its gradient
/// at `ybar`.
fn hinge_row(qp: &mut Qp, t: usize, slack: usize, d: Value, ybar: Vec2, margin: f64) {
    let e = qp::dot(t, -d.gradient).chain(std::iter::once((slack, -1.0)));
    qp.le_from(e, d.value - d.gradient.dot(&ybar) - margin);
}

#[cfg(test)]
pub(crate) mod testing {
    //! Checks shared by the terms' tests.

    use super::*;

    pub fn v(x: f64, y: f64) -> Vec2 {
        Vec2::new(x, y)
    }

    pub fn links() -> Vec<Link> {
        vec![
            Link {
                id: 2,
                position: v(0.9, 0.1),
                weight: 1.5,
            },
            Link {
                id: 3,
                position: v(-0.4, 0.3),
                weight: 0.5,
            },
        ]
    }

    /// Central finite differences of `f` at `y` against its gradient.
    pub fn check_gradient(f: impl Fn(Vec2) -> Value, y: Vec2) {
        let h = 1e-6;
        let g = f(y).gradient;
        for k in 0..2 {
            let mut e = Vec2::zeros();
            e[k] = h;
            let fd = (f(y + e).value - f(y - e).value) / (2.0 * h);
            assert!(
                (fd - g[k]).abs() < 1e-5 * (1.0 + g[k].abs()),
                "component {k}: fd {fd} vs {}",
                g[k]
            );
        }
    }

    /// A term's convex model, planned for one stage (horizon 1, so `y = u`) and written at
    /// `ybar`.
    pub struct Modelled {
        pub qp: Qp,
        pub slacks: usize,
    }

    impl Modelled {
        pub fn new(term: &dyn Term, s: &Surroundings, p: &Params, reach: f64, ybar: Vec2) -> Self {
            let mut columns = Columns::after_inputs(1);
            let model = term.plan(s, p, reach, &mut columns);
            let mut qp = Qp::new(columns.count());
            model.write(&mut qp, 0, ybar, s, p);
            Self {
                slacks: columns.count() - 2,
                qp,
            }
        }

        /// The model's value at `y`: its cost with every slack at the least value its rows
        /// and cones allow (each row and cone holds one slack, with coefficient -1).
        pub fn at(&self, y: Vec2) -> f64 {
            let qp = &self.qp;
            let mut z = vec![0.0; qp.n];
            z[0] = y.x;
            z[1] = y.y;
            let rest = |r: &qp::Row| -> (Option<usize>, f64) {
                let slack = r.entries.iter().find(|e| e.0 >= 2).map(|e| e.0);
                let a: f64 = r
                    .entries
                    .iter()
                    .filter(|e| e.0 < 2)
                    .map(|e| e.1 * y[e.0])
                    .sum();
                (slack, a)
            };
            for r in &qp.rows {
                if let (Some(c), a) = rest(r) {
                    z[c] = z[c].max(a - r.b);
                }
            }
            for [head, r1, r2] in &qp.cones {
                let norm = (r1.b - rest(r1).1).hypot(r2.b - rest(r2).1);
                if let (Some(c), _) = rest(head) {
                    z[c] = z[c].max(norm - head.b);
                }
            }
            let mut cost = 0.0;
            for i in 0..qp.n {
                cost += qp.q[i] * z[i];
                for j in 0..qp.n {
                    cost += 0.5 * z[i] * qp.p[(i, j)] * z[j];
                }
            }
            cost
        }

        /// The model's gradient at `y` by central differences.
        pub fn slope(&self, y: Vec2) -> Vec2 {
            let h = 1e-7;
            let d = |e: Vec2| (self.at(y + e) - self.at(y - e)) / (2.0 * h);
            v(d(v(h, 0.0)), d(v(0.0, h)))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::testing::*;
    use super::*;

    #[test]
    fn total_applies_the_gains() {
        let p = Params::default();
        let t = Terms {
            f1: 1.0,
            f2: 2.0,
            f3: 3.0,
            f4: 4.0,
        };
        assert!((t.total(&p) - (p.c1() + 2.0 * p.c2 + 3.0 * p.c3 + 4.0 * p.c4)).abs() < 1e-12);
        let u = t.add(&t);
        assert_eq!((u.f1, u.f2, u.f3, u.f4), (2.0, 4.0, 6.0, 8.0));
    }

    #[test]
    fn field_and_gradient_are_the_gained_terms() {
        let p = Params::default();
        let obstacles = [Circle::new(0.2, 0.1, 0.05)];
        let others = [v(1.4, 0.2)];
        let links = links();
        let s = Surroundings {
            links: &links,
            others: &others,
            obstacles: &obstacles,
            cohesion: 0.1,
        };
        let y = v(0.05, 0.02);
        let terms = field(y, &s, &p);
        assert!(terms.f1 > 0.0 && terms.f2 > 0.0 && terms.f3 > 0.0 && terms.f4 > 0.0);
        check_gradient(
            |y| Value {
                value: field(y, &s, &p).total(&p),
                gradient: gradient(y, &s, &p),
            },
            y,
        );
    }

    #[test]
    fn terms_without_anything_to_model_reserve_no_column() {
        let p = Params::default();
        let s = Surroundings {
            links: &[],
            others: &[],
            obstacles: &[],
            cohesion: 0.1,
        };
        for term in TERMS {
            let m = Modelled::new(term, &s, &p, 0.4, v(0.1, 0.0));
            assert_eq!(m.slacks, 0);
            assert!(m.qp.rows.is_empty() && m.qp.cones.is_empty());
        }
    }
}
