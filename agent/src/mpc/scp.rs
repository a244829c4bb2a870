//! The sequential convex programming loop of the MPC step and its result.
//!
//! Variables `z = [u_0, .., u_{H-1}, slacks.., v]`: the inputs, one epigraph slack per convex
//! hinge (`f2` per stage, `f3` per stage and link, or per stage for the minimum reading, `f4`
//! per stage and non-neighbour), in the soft solve only one violation `v >= 0` shared by every
//! limit of stage 0, and, for horizons above 1, one violation `w >= 0` shared by the limits of
//! the predicted stages (always soft: they rest on extrapolated neighbours).

use super::problem::{reach, Limits, Problem};
use super::qp::{Qp, QpSolver, Row};
use crate::potential::{self, Terms};
use crate::SolverSettings;
use nalgebra::{Matrix2, Vector2};
use tether_common::{LosMargin, SolveStatus, Vec2};

/// The result of one MPC step.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// The planned inputs, one per stage; the first is applied.
    pub inputs: Vec<Vec2>,
    /// `Solved`, `IterationLimit` or `Fallback`.
    pub status: SolveStatus,
    /// Convex subproblems solved.
    pub scp_iterations: u32,
    /// Clarabel interior-point iterations over all subproblems.
    pub solver_iterations: u32,
    /// The true cost `J` (3.27) reached.
    pub cost: f64,
    /// The potential's terms at the plan, summed over stages.
    pub terms: Terms,
    /// The largest violation of a hard limit at the plan (m; 0 or less unless `Fallback`).
    pub violation: f64,
}

/// The follower's MPC solver: settings and the Clarabel solver kept across steps.
pub struct Mpc {
    settings: SolverSettings,
    qp: QpSolver,
    /// The last plan, to start the next step from (shifted by one stage).
    previous: Option<Vec<Vec2>>,
}

/// One `f3` epigraph slack: its stage, column, weight, and the (link, circle) pairs it covers.
struct LosSlack {
    stage: usize,
    col: usize,
    weight: f64,
    pairs: Vec<(usize, usize)>,
}

/// Where each variable of the subproblem lives, fixed for one step.
struct Layout {
    horizon: usize,
    /// Per stage: the `f2` slack and the circles it covers.
    f2: Vec<Option<(usize, Vec<usize>)>>,
    /// `f3` slacks.
    f3: Vec<LosSlack>,
    /// `f4` slacks: stage, column, non-neighbour index.
    f4: Vec<(usize, usize, usize)>,
    /// The violation variable of the soft solve (stage 0).
    v: Option<usize>,
    /// The violation variable of the predicted stages.
    w: Option<usize>,
    n: usize,
}

impl Layout {
    fn new(problem: &Problem, settings: &SolverSettings, soft: bool) -> Self {
        let p = problem.params;
        let horizon = problem.stages.len();
        let mut n = 2 * horizon;
        let mut next = || {
            n += 1;
            n - 1
        };
        let mut f2 = Vec::new();
        let mut f3 = Vec::new();
        let mut f4 = Vec::new();
        for (t, stage) in problem.stages.iter().enumerate() {
            let reach = reach(settings, t) + settings.relevance_margin;
            let near: Vec<usize> = (0..problem.obstacles.len())
                .filter(|&k| {
                    potential::surface_distance(Vec2::zeros(), &problem.obstacles[k]).value
                        <= p.d_or + reach
                })
                .collect();
            f2.push(if near.is_empty() || p.c2 == 0.0 {
                None
            } else {
                Some((next(), near))
            });
            let covers = |li: usize| -> Vec<(usize, usize)> {
                (0..problem.obstacles.len())
                    .filter(|&k| {
                        potential::clearance(
                            Vec2::zeros(),
                            stage.links[li].position,
                            &problem.obstacles[k],
                        )
                        .value
                            <= p.d_lr + reach
                    })
                    .map(|k| (li, k))
                    .collect()
            };
            if p.c3 != 0.0 {
                match p.los_margin {
                    LosMargin::Weighted => {
                        for (li, l) in stage.links.iter().enumerate() {
                            let pairs = covers(li);
                            if !pairs.is_empty() && l.weight > 0.0 {
                                f3.push(LosSlack {
                                    stage: t,
                                    col: next(),
                                    weight: l.weight,
                                    pairs,
                                });
                            }
                        }
                    }
                    LosMargin::Min => {
                        let pairs: Vec<_> = (0..stage.links.len()).flat_map(covers).collect();
                        if !pairs.is_empty() {
                            f3.push(LosSlack {
                                stage: t,
                                col: next(),
                                weight: 1.0,
                                pairs,
                            });
                        }
                    }
                }
            }
            if p.c4 != 0.0 && problem.cohesion != 0.0 {
                for k in 0..stage.others.len() {
                    f4.push((t, next(), k));
                }
            }
        }
        let v = soft.then(&mut next);
        let w = (horizon > 1).then(&mut next);
        Self {
            horizon,
            f2,
            f3,
            f4,
            v,
            w,
            n,
        }
    }

    /// The columns of `u_s` for `s <= t`, paired with the coefficient `c` on axis `axis`:
    /// the entries of `c * y_t[axis]`.
    fn position(&self, t: usize, axis: usize, c: f64) -> impl Iterator<Item = (usize, f64)> {
        (0..=t).map(move |s| (2 * s + axis, c))
    }

    /// Entries of `a . y_t`.
    fn dot(&self, t: usize, a: Vec2) -> Vec<(usize, f64)> {
        self.position(t, 0, a.x)
            .chain(self.position(t, 1, a.y))
            .collect()
    }
}

impl Mpc {
    /// A solver with these settings.
    pub fn new(settings: SolverSettings) -> Self {
        let qp = QpSolver::new(&settings);
        Self {
            settings,
            qp,
            previous: None,
        }
    }

    /// The settings in force.
    pub fn settings(&self) -> &SolverSettings {
        &self.settings
    }

    /// Subproblems that needed a new Clarabel solver, and subproblems solved by updating it.
    pub fn solver_reuse(&self) -> (u64, u64) {
        (self.qp.setups, self.qp.updates)
    }

    /// Solves one MPC step. Starts from `u = 0` (staying put), which is safe unless others
    /// moved into this agent's limits; then the soft solve finds the least-violating input
    /// and the status is `Fallback` (a deadlock step, DESIGN decision 6). When the last plan,
    /// shifted by one stage, is also safe and cheaper, it starts from there instead (fewer
    /// iterations; the result depends only on the follower's own state, so runs stay
    /// deterministic).
    pub fn solve(&mut self, problem: &Problem) -> Solution {
        let s = self.settings.clone();
        let h = problem.stages.len();
        let limits = Limits::new(problem, &s);
        let zero = vec![Vec2::zeros(); h];
        let soft = limits.violation(&Problem::positions(&zero)) > 0.0;
        let layout = Layout::new(problem, &s, soft);
        // the merit the SCP decreases: J, plus the penalties of the soft solve and of the
        // predicted stages; with J and its terms for the result
        let merit = |inputs: &[Vec2]| -> (f64, f64, Terms) {
            let (cost, terms) = problem.cost(inputs);
            let ys = Problem::positions(inputs);
            let mut m = cost;
            if soft {
                m += s.soft_penalty * limits.violation(&ys).max(0.0);
            }
            if h > 1 {
                m += s.soft_penalty * limits.predicted_violation(&ys).max(0.0);
            }
            (m, cost, terms)
        };
        let accept_tol = (0.5 * s.constraint_backoff).max(1e-9);
        let mut current = zero;
        let (mut best, mut cost, mut terms) = merit(&current);
        if let (false, Some(previous)) = (soft, &self.previous) {
            let mut shifted: Vec<Vec2> = previous.iter().skip(1).copied().collect();
            shifted.resize(h, *previous.last().unwrap_or(&Vec2::zeros()));
            let inside = shifted.iter().all(|u| u.amax() <= s.max_step);
            if inside && limits.violation(&Problem::positions(&shifted)) <= 0.0 {
                let (m, c, tt) = merit(&shifted);
                if m < best {
                    current = shifted;
                    (best, cost, terms) = (m, c, tt);
                }
            }
        }
        let mut rho = s.trust_radius;
        let mut status = SolveStatus::IterationLimit;
        let (mut scp, mut ipm) = (0u32, 0u32);
        while scp < s.max_iterations {
            scp += 1;
            let qp = build(problem, &limits, &layout, &current, rho, &s);
            let result = match self.qp.solve(&qp) {
                Ok(r) => r,
                Err(e) => {
                    tracing::warn!(error = %e, "MPC subproblem not solved");
                    status = SolveStatus::IterationLimit;
                    break;
                }
            };
            ipm += result.iterations;
            if !result.solved {
                rho *= 0.5;
                if rho < s.min_trust_radius {
                    status = SolveStatus::Solved;
                    break;
                }
                continue;
            }
            let candidate: Vec<Vec2> = (0..h)
                .map(|t| Vector2::new(result.z[2 * t], result.z[2 * t + 1]))
                .collect();
            let step = candidate
                .iter()
                .zip(&current)
                .map(|(a, b)| (a - b).amax())
                .fold(0.0, f64::max);
            if step < s.step_tolerance {
                status = SolveStatus::Solved;
                break;
            }
            let (m, c, tt) = merit(&candidate);
            let safe = soft || limits.violation(&Problem::positions(&candidate)) <= accept_tol;
            if safe && m < best {
                let decrease = (best - m) / best.abs().max(1e-12);
                current = candidate;
                (best, cost, terms) = (m, c, tt);
                rho = (2.0 * rho).min(2.0 * s.max_step);
                if decrease < s.decrease_tolerance {
                    status = SolveStatus::Solved;
                    break;
                }
            } else {
                rho = 0.5 * rho.min(step);
                if rho < s.min_trust_radius {
                    status = SolveStatus::Solved;
                    break;
                }
            }
        }
        if soft {
            status = SolveStatus::Fallback;
        }
        let violation = limits.violation(&Problem::positions(&current));
        self.previous = Some(current.clone());
        Solution {
            inputs: current,
            status,
            scp_iterations: scp,
            solver_iterations: ipm,
            cost,
            terms,
            violation,
        }
    }
}

/// The convex subproblem at the iterate `current` with trust radius `rho`.
fn build(
    problem: &Problem,
    limits: &Limits,
    layout: &Layout,
    current: &[Vec2],
    rho: f64,
    s: &SolverSettings,
) -> Qp {
    let p = problem.params;
    let mut qp = Qp::new(layout.n);
    let ys = Problem::positions(current);
    // u^T R u (3.27): 1/2 z^T (R + R^T) z per stage.
    for t in 0..layout.horizon {
        for (i, j) in [(0, 0), (0, 1), (1, 0), (1, 1)] {
            qp.p[(2 * t + i, 2 * t + j)] += p.r[i][j] + p.r[j][i];
        }
    }
    // c1 f1 (3.12): PSD second-order model at y_t, c1 [f + g.d + 1/2 d^T H d], d = y_t - ybar.
    for (t, y) in ys.iter().enumerate() {
        let (v, hess) = potential::f1_model(*y, &problem.stages[t].links, p);
        let lin = p.c1 * (v.gradient - hess * y);
        add_position_quadratic(&mut qp, t, p.c1 * hess, lin);
    }
    // c2 f2 (3.14): s >= D_or - (d(ybar) + g . (y - ybar)) for every near circle, cost c2 s^2.
    for (t, f2) in layout.f2.iter().enumerate() {
        let Some((col, near)) = f2 else { continue };
        qp.p[(*col, *col)] += 2.0 * p.c2;
        qp.le(vec![(*col, -1.0)], 0.0);
        for &k in near {
            let d = potential::surface_distance(ys[t], &problem.obstacles[k]);
            hinge_row(&mut qp, layout, t, *col, d, ys[t], p.d_or);
        }
    }
    // c3 f3 (3.21): the same with the line-of-sight clearances.
    for LosSlack {
        stage: t,
        col,
        weight,
        pairs,
    } in &layout.f3
    {
        qp.p[(*col, *col)] += 2.0 * p.c3 * weight;
        qp.le(vec![(*col, -1.0)], 0.0);
        for &(li, k) in pairs {
            let c = potential::clearance(
                ys[*t],
                problem.stages[*t].links[li].position,
                &problem.obstacles[k],
            );
            hinge_row(&mut qp, layout, *t, *col, c, ys[*t], p.d_lr);
        }
    }
    // c4 f4 (3.26): ||y_t - x_m|| <= D_n + s exactly (an SOC), cost c4 scale s^2.
    for &(t, col, k) in &layout.f4 {
        qp.p[(col, col)] += 2.0 * p.c4 * problem.cohesion;
        qp.le(vec![(col, -1.0)], 0.0);
        let x = problem.stages[t].others[k];
        qp.cones.push(ball_rows(layout, t, x, p.d_n, Some(col)));
    }
    // Hard limits (fixed for the step), relaxed by v in the soft solve.
    let relax = |stage: usize| if stage == 0 { layout.v } else { layout.w };
    for hp in &limits.half_planes {
        let mut e: Vec<(usize, f64)> = layout.dot(hp.stage, -hp.normal);
        e.extend(relax(hp.stage).map(|v| (v, -1.0)));
        qp.le(e, -hp.bound);
    }
    for b in &limits.balls {
        qp.cones.push(ball_rows(
            layout,
            b.stage,
            b.centre,
            b.radius,
            relax(b.stage),
        ));
    }
    for v in [layout.v, layout.w].into_iter().flatten() {
        qp.q[v] += s.soft_penalty;
        qp.le(vec![(v, -1.0)], 0.0);
    }
    // Input box and trust region, per stage and axis.
    for (t, u) in current.iter().enumerate() {
        for axis in 0..2 {
            let col = 2 * t + axis;
            qp.le(vec![(col, 1.0)], s.max_step);
            qp.le(vec![(col, -1.0)], s.max_step);
            qp.le(vec![(col, 1.0)], u[axis] + rho);
            qp.le(vec![(col, -1.0)], rho - u[axis]);
        }
    }
    qp
}

/// `slack >= margin - (d + g . (y_t - ybar))`, i.e. `-g . y_t - slack <= d - g . ybar - margin`.
fn hinge_row(
    qp: &mut Qp,
    layout: &Layout,
    t: usize,
    slack: usize,
    d: potential::Value,
    ybar: Vec2,
    margin: f64,
) {
    let mut e = layout.dot(t, -d.gradient);
    e.push((slack, -1.0));
    qp.le(e, d.value - d.gradient.dot(&ybar) - margin);
}

/// `||y_t - centre|| <= radius (+ extra)` as SOC rows: `s = [radius + extra; y_t - centre]`.
fn ball_rows(
    layout: &Layout,
    t: usize,
    centre: Vec2,
    radius: f64,
    extra: Option<usize>,
) -> [Row; 3] {
    let head = Row {
        entries: extra.map(|c| (c, -1.0)).into_iter().collect(),
        b: radius,
    };
    let axis = |a: usize| Row {
        entries: layout.position(t, a, -1.0).collect(),
        b: -centre[a],
    };
    [head, axis(0), axis(1)]
}

/// Adds `1/2 y_t^T H y_t + g . y_t` in terms of the inputs (`y_t = sum_{s <= t} u_s`).
fn add_position_quadratic(qp: &mut Qp, t: usize, hess: Matrix2<f64>, g: Vec2) {
    for a in 0..=t {
        for i in 0..2 {
            qp.q[2 * a + i] += g[i];
            for b in 0..=t {
                for j in 0..2 {
                    qp.p[(2 * a + i, 2 * b + j)] += hess[(i, j)];
                }
            }
        }
    }
}
