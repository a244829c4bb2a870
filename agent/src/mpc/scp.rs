//! The sequential convex programming loop of the MPC step and its result.
//!
//! Variables `z = [u_0, .., u_{H-1}, slacks.., v, w]`: the inputs, the epigraph slacks the
//! terms of `J` reserve stage by stage ([`crate::potential::Term`]: for `f2`, `f3` and `f4`),
//! in the soft solve only one violation `v >= 0` shared by every limit of stage 0, and, for
//! horizons above 1, one violation `w >= 0` shared by the limits of the predicted stages
//! (always soft: they rest on extrapolated neighbours), and, for a unicycle, its controls
//! `(v_t, omega_t)` ([`super::model`]).

use super::extrapolation::series_end;
use super::limits::{reach, sight_planes, Limits, SightPlanes};
use super::model::ControlColumns;
use super::momentum::Momentum;
use super::problem::Problem;
use super::trust::{TrustRegion, TrustRules};
use crate::potential::{StageModel, Terms, TERMS};
use crate::qp::{Columns, Qp, QpSolver};
use crate::SolverSettings;
use tether_common::{SolveStatus, Vec2};

/// The result of one MPC step.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// The planned stage displacements, one per stage (the inputs `u` of (3.1) under the
    /// point mass).
    pub inputs: Vec<Vec2>,
    /// The planned controls of the follower's model, one per stage; the first is applied
    /// (the same as `inputs` under the point mass).
    pub controls: Vec<Vec2>,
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

/// Where each variable of the subproblem lives, fixed for one step.
struct Layout {
    /// Per term of [`TERMS`], per stage: its model, with the slack columns it took.
    models: Vec<Vec<Box<dyn StageModel>>>,
    /// The violation variable of the soft solve (stage 0).
    v: Option<usize>,
    /// The violation variable of the predicted stages.
    w: Option<usize>,
    /// A unicycle's control columns.
    controls: Option<ControlColumns>,
    n: usize,
}

impl Layout {
    /// Plans every term at every stage, stage by stage (so a stage's slacks are adjacent,
    /// in the order of [`TERMS`]), then the violation variables.
    fn new(problem: &Problem, settings: &SolverSettings, soft: bool) -> Self {
        let horizon = problem.stages.len();
        let mut columns = Columns::after_inputs(horizon);
        let mut models: Vec<Vec<Box<dyn StageModel>>> = TERMS.iter().map(|_| Vec::new()).collect();
        for t in 0..horizon {
            let reach = reach(settings, t) + settings.relevance_margin;
            let stage = problem.surroundings(t);
            for (term, planned) in TERMS.iter().zip(&mut models) {
                planned.push(term.plan(&stage, problem.params, reach, &mut columns));
            }
        }
        let v = soft.then(|| columns.take());
        let w = (horizon > 1 || problem.motion.has_momentum()).then(|| columns.take());
        let controls = problem.motion.columns(horizon, &mut columns);
        Self {
            models,
            v,
            w,
            controls,
            n: columns.count(),
        }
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

    /// Sets the plan of controls the next step starts from (shifted by one stage), as if it
    /// had been the last step's: `None` starts from staying put. For re-solving recorded
    /// problems.
    pub fn start_from(&mut self, plan: Option<Vec<Vec2>>) {
        self.previous = plan;
    }

    /// Subproblems that needed a new Clarabel solver, and subproblems solved by updating it.
    pub fn solver_reuse(&self) -> (u64, u64) {
        (self.qp.setups, self.qp.updates)
    }

    /// Solves one MPC step. Starts from `u = 0` (staying put), which is safe unless others
    /// moved into this agent's limits; then the soft solve finds the least-violating input
    /// and the status is `Fallback` (a deadlock step, decision 6 in docs/decisions.md). When
    /// the last plan, shifted by one stage, is also safe and cheaper, it starts from there
    /// instead (fewer iterations; the result depends only on the follower's own state, so
    /// runs stay deterministic).
    pub fn solve(&mut self, problem: &Problem) -> Solution {
        let settings = self.settings.clone();
        let step = Step::new(problem, &settings);
        let mut best = step.start(self.previous.as_deref());
        let ended = self.descend(&step, &mut best);
        let violation = ended
            .accepted_in
            .as_ref()
            .unwrap_or(&step.limits)
            .violation(&Problem::positions(&best.inputs));
        // A body that cannot stay put safely (its neighbours moved on, its momentum) but
        // found a safe input has solved its step (decision 14); the point mass keeps the
        // thesis's reading, a soft start is a deadlock step.
        let rescued = !problem.motion.is_single() && violation <= 0.0;
        let status = if step.soft && !rescued {
            SolveStatus::Fallback
        } else {
            ended.status
        };
        self.previous = Some(best.controls.clone());
        Solution {
            inputs: best.inputs,
            controls: best.controls,
            status,
            scp_iterations: ended.scp,
            solver_iterations: ended.ipm,
            cost: best.cost,
            terms: best.terms,
            violation,
        }
    }

    /// The SCP loop from `best`: each convex subproblem within the trust region
    /// ([`TrustRegion`]), its solution accepted (into `best`) only when it is safe and lowers
    /// the merit, and then replaced by the end of the series of the last two accepted steps
    /// when that is better ([`super::extrapolation`]). Converged when a step moves less than
    /// `step_tolerance`, or when the trust region says so.
    fn descend(&mut self, step: &Step, best: &mut Iterate) -> Ended {
        let s = step.s;
        let h = step.problem.stages.len();
        let accept_tol = (0.5 * s.constraint_backoff).max(1e-9);
        let mut region = TrustRegion::with_rules(s, step.trust_rules());
        let mut ended = Ended {
            status: SolveStatus::IterationLimit,
            scp: 0,
            ipm: 0,
            accepted_in: None,
        };
        let mut at_current = step.safe_set(&best.inputs);
        // the safe set the iterate was accepted in (its own for the start)
        ended.accepted_in = at_current.clone();
        // the last accepted step's stage displacements
        let mut last_step: Option<Vec<Vec2>> = None;
        while ended.scp < s.max_iterations {
            ended.scp += 1;
            let here = at_current.as_ref().unwrap_or(&step.limits);
            let qp = build(step.problem, here, &step.layout, best, region.rho, s);
            let result = match self.qp.solve(&qp) {
                Ok(r) => r,
                Err(e) => {
                    tracing::warn!(error = %e, "MPC subproblem not solved");
                    ended.status = SolveStatus::IterationLimit;
                    break;
                }
            };
            ended.ipm += result.iterations;
            let converged = if result.solved {
                let motion = &step.problem.motion;
                let controls = motion.candidate(&result.z, h, step.layout.controls);
                let candidate = motion.displacements(&controls);
                let mut moved = largest_move(&candidate, &best.inputs);
                if step.layout.controls.is_some() {
                    moved = moved.max(largest_move(&controls, &best.controls));
                }
                if moved < s.step_tolerance {
                    ended.status = SolveStatus::Solved;
                    break;
                }
                let (m, c, tt) = step.merit(&candidate, &controls);
                let safe =
                    step.soft || here.violation(&Problem::positions(&candidate)) <= accept_tol;
                if safe && m < best.merit {
                    let converged = region.accepted(moved, best.merit, m);
                    let candidate = Iterate {
                        inputs: candidate,
                        controls,
                        merit: m,
                        cost: c,
                        terms: tt,
                    };
                    let last = last_step.as_deref();
                    let (accepted_in, taken) = step.advance(
                        best,
                        candidate,
                        &mut at_current,
                        &mut region,
                        last,
                        converged,
                    );
                    ended.accepted_in = accepted_in;
                    last_step = taken;
                    converged
                } else {
                    region.rejected(moved, safe.then_some(m - best.merit))
                }
            } else {
                region.unsolved()
            };
            if converged {
                ended.status = SolveStatus::Solved;
                break;
            }
        }
        ended
    }
}

/// The largest change of one input's axis between two plans (m).
fn largest_move(a: &[Vec2], b: &[Vec2]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(a, b)| (a - b).amax())
        .fold(0.0, f64::max)
}

/// One MPC step's fixed data: the problem, the settings, the safe set fixed at `y = 0`,
/// whether it is the soft solve, and the subproblem's layout.
struct Step<'p, 'a> {
    problem: &'p Problem<'a>,
    s: &'p SolverSettings,
    limits: Limits,
    /// Staying put already violates a limit: the least-violating input is sought.
    soft: bool,
    /// Re-linearise the safe set at each iterate (not in the soft solve, whose iterates may
    /// be unsafe).
    relinearise: bool,
    layout: Layout,
    /// The line-of-sight half-planes when fixed for the step (simultaneous updates).
    sight: Option<SightPlanes>,
}

/// An iterate of the SCP loop: its stage displacements and the controls that make them, its
/// merit, and `J` with its terms.
struct Iterate {
    inputs: Vec<Vec2>,
    controls: Vec<Vec2>,
    merit: f64,
    cost: f64,
    terms: Terms,
}

/// How the SCP loop ended, what it counted, and the safe set its last accepted iterate was
/// accepted in.
struct Ended {
    status: SolveStatus,
    scp: u32,
    ipm: u32,
    accepted_in: Option<Limits>,
}

impl<'p, 'a> Step<'p, 'a> {
    fn new(problem: &'p Problem<'a>, s: &'p SolverSettings) -> Self {
        let h = problem.stages.len();
        // where the body comes to if it does nothing it need not (at rest: the current
        // configuration)
        let rest = problem.motion.displacements(&problem.motion.rest(h));
        let sight = sight_planes(problem, s);
        let limits = Limits::at_with(problem, s, &Problem::positions(&rest), sight.as_ref());
        let soft = limits.violation(&Problem::positions(&rest)) > 0.0;
        let layout = Layout::new(problem, s, soft);
        Self {
            problem,
            s,
            limits,
            soft,
            relinearise: s.relinearise && !soft,
            layout,
            sight,
        }
    }

    /// The merit the SCP decreases: J (with a unicycle's turn cost,
    /// [`super::Motion::control_cost`]), plus the penalties of the soft solve and of the
    /// predicted stages; with that cost and J's terms for the result.
    fn merit(&self, inputs: &[Vec2], controls: &[Vec2]) -> (f64, f64, Terms) {
        let (cost, terms) = self.problem.cost(inputs);
        let cost = cost + self.problem.motion.control_cost(controls);
        let ys = Problem::positions(inputs);
        let mut m = cost;
        if self.soft {
            m += self.s.soft_penalty * self.limits.violation(&ys).max(0.0);
        }
        if self.problem.stages.len() > 1 {
            m += self.s.soft_penalty * self.limits.predicted_violation(&ys).max(0.0);
        }
        if self.problem.motion.has_momentum() {
            let backoff = self.s.constraint_backoff;
            m += self.s.soft_penalty * Momentum::violation(self.problem, inputs, backoff).max(0.0);
        }
        (m, cost, terms)
    }

    /// The trust region's rules and the floors of convergence: the settings' for the point
    /// mass; a body doubles on every accepted step, keeps its box after a short one and has
    /// no floors (`SolverSettings::trust_growth_share`).
    fn trust_rules(&self) -> TrustRules {
        if self.problem.motion.is_single() {
            TrustRules::of(self.s)
        } else {
            TrustRules::default()
        }
    }

    /// The safe set of an iterate: re-linearised at it, or `None` for the one fixed at
    /// `y = 0`.
    fn safe_set(&self, inputs: &[Vec2]) -> Option<Limits> {
        self.relinearise.then(|| {
            let ys = Problem::positions(inputs);
            Limits::at_with(self.problem, self.s, &ys, self.sight.as_ref())
        })
    }

    /// Moves `best` to the accepted `candidate`, then on to the end of the series it makes
    /// with `last`, the step before it, when that is better ([`super::extrapolation`]; not
    /// after a step that `converged`). Re-linearises the safe set at the new iterate into
    /// `at`; returns the safe set the iterate was accepted in and the step `candidate` took
    /// (`None` with the extrapolation off).
    fn advance(
        &self,
        best: &mut Iterate,
        candidate: Iterate,
        at: &mut Option<Limits>,
        region: &mut TrustRegion,
        last: Option<&[Vec2]>,
        converged: bool,
    ) -> (Option<Limits>, Option<Vec<Vec2>>) {
        let ratio = region.rules.extrapolation;
        // (kept for the next step's series only when there is one to try)
        let taken: Option<Vec<Vec2>> = (ratio > 0.0).then(|| {
            let steps = candidate.inputs.iter().zip(&best.inputs);
            steps.map(|(a, b)| a - b).collect()
        });
        *best = candidate;
        let mut accepted_in = std::mem::replace(at, self.safe_set(&best.inputs));
        let further = (!converged)
            .then(|| {
                let end = series_end(last?, taken.as_deref()?, &best.inputs, ratio)?;
                self.improves(end, at.as_ref(), best.merit)
            })
            .flatten();
        if let Some(further) = further {
            region.jumped();
            *best = further;
            accepted_in = std::mem::replace(at, self.safe_set(&best.inputs));
        }
        (accepted_in, taken)
    }

    /// Whether a plan of stage displacements is inside the input box, `|u| <= max_step`.
    fn inside(&self, inputs: &[Vec2]) -> bool {
        inputs.iter().all(|u| u.amax() <= self.s.max_step)
    }

    /// The point mass's `inputs` as an iterate, when they are inside the input box, safe in
    /// `limits` (`None`: the safe set fixed at `y = 0`) and of lower merit than `merit`.
    fn improves(&self, inputs: Vec<Vec2>, limits: Option<&Limits>, merit: f64) -> Option<Iterate> {
        debug_assert!(
            self.problem.motion.is_single(),
            "a body's controls are not its inputs"
        );
        let limits = limits.unwrap_or(&self.limits);
        if !(self.inside(&inputs) && limits.violation(&Problem::positions(&inputs)) <= 0.0) {
            return None;
        }
        let (m, cost, terms) = self.merit(&inputs, &inputs);
        (m < merit).then(|| Iterate {
            controls: inputs.clone(),
            inputs,
            merit: m,
            cost,
            terms,
        })
    }

    /// Where the loop starts: at rest ([`super::Motion::rest`]: staying put, or braking),
    /// or the last plan of controls shifted by one stage when its displacements are inside
    /// the input box, safe, and of lower merit (never in the soft solve).
    fn start(&self, previous: Option<&[Vec2]>) -> Iterate {
        let h = self.problem.stages.len();
        let motion = &self.problem.motion;
        let rest = motion.rest(h);
        let inputs = motion.displacements(&rest);
        let (merit, cost, terms) = self.merit(&inputs, &rest);
        let stay = Iterate {
            inputs,
            controls: rest,
            merit,
            cost,
            terms,
        };
        let (false, Some(previous)) = (self.soft, previous) else {
            return stay;
        };
        let mut controls: Vec<Vec2> = previous.iter().skip(1).copied().collect();
        controls.resize(h, *previous.last().unwrap_or(&Vec2::zeros()));
        let controls = motion.admissible(&controls);
        let shifted = motion.displacements(&controls);
        let inside = self.inside(&shifted);
        // (the safe set re-linearised there only when the plan is inside the box)
        if inside
            && self
                .safe_set(&shifted)
                .as_ref()
                .unwrap_or(&self.limits)
                .violation(&Problem::positions(&shifted))
                <= 0.0
        {
            let (m, c, tt) = self.merit(&shifted, &controls);
            if m < stay.merit {
                return Iterate {
                    inputs: shifted,
                    controls,
                    merit: m,
                    cost: c,
                    terms: tt,
                };
            }
        }
        stay
    }
}

/// The convex subproblem at the iterate `at` with trust radius `rho`: every term's model
/// (all stages of one term, then the next), the hard limits, the violation variables' cost,
/// then the input box and trust region (their intersection, one interval per input). With
/// `prune_to_trust_region` the rows and cones that cannot bind inside that box are left out
/// (each row as it is written, before its entries are collected; the cones at the end).
/// The motion model's rows come last ([`super::Motion::write`]).
fn build(
    problem: &Problem,
    limits: &Limits,
    layout: &Layout,
    at: &Iterate,
    rho: f64,
    s: &SolverSettings,
) -> Qp {
    let current = &at.inputs;
    let mut qp = Qp::with_dense(layout.n, 2 * current.len());
    // The input box and the trust region, per stage and axis: one interval, two rows.
    let mut boxes = Vec::with_capacity(2 * current.len());
    for u in current {
        for axis in 0..2 {
            boxes.push((
                (u[axis] - rho).max(-s.max_step),
                (u[axis] + rho).min(s.max_step),
            ));
        }
    }
    if s.prune_to_trust_region {
        qp.prune_from_now(&boxes);
    }
    let ys = Problem::positions(current);
    for planned in &layout.models {
        for (t, (model, y)) in planned.iter().zip(&ys).enumerate() {
            model.write(&mut qp, t, *y, &problem.surroundings(t), problem.params);
        }
    }
    // Hard limits, relaxed by v in the soft solve.
    limits.write(&mut qp, layout.v, layout.w);
    for v in [layout.v, layout.w].into_iter().flatten() {
        qp.q[v] += s.soft_penalty;
        qp.le(vec![(v, -1.0)], 0.0);
    }
    qp.end_pruning();
    for (col, &(lo, hi)) in boxes.iter().enumerate() {
        qp.le(vec![(col, 1.0)], hi);
        qp.le(vec![(col, -1.0)], -lo);
    }
    problem
        .motion
        .write(&mut qp, &at.controls, layout.controls, rho);
    if let (true, Some(w)) = (problem.motion.has_momentum(), layout.w) {
        Momentum::at(problem, current, s.constraint_backoff).write(&mut qp, w);
    }
    qp
}
