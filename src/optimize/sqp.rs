//! Sequential quadratic programming for single-objective, inequality-constrained, box-bounded
//! problems whose only access is [`Problem::evaluate`]:
//!
//! ```text
//!   min f(x)   s.t.  g(x) >= 0 (the margins),   l <= x <= u
//! ```
//!
//! Method (Nocedal & Wright 2006, ch. 18): gradients by forward or central finite differences
//! (evaluated in parallel); a BFGS approximation of the Lagrangian Hessian with Powell's (1978)
//! damping so it stays positive definite; at each iterate the QP subproblem
//!
//! ```text
//!   min ½ dᵀB d + ∇fᵀd + ρ Σ t   s.t.  g + J d + t >= 0,  t >= 0,  l − x <= d <= u − x
//! ```
//!
//! solved by Clarabel. The elastic slacks `t` (ℓ1 penalty ρ, as in Sℓ1QP, Fletcher 1985) keep
//! the QP feasible when the linearised constraints are inconsistent, so an infeasible problem
//! ends as a reported [`SqpStatus::Infeasible`] instead of a QP failure. The step is globalised
//! by a backtracking Armijo line search on the ℓ1 merit `φ = f + ν Σ max(0, −g)`, with ν kept
//! above the largest multiplier.
//!
//! Everything runs in variables scaled to the box, `z = (x − l)/(u − l) ∈ [0, 1]`; variables
//! with `l = u` are fixed and left out. Finite-difference steps are therefore relative to each
//! variable's span, and tolerances on steps are in those units.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::{evaluate_checked, validate_bounds, EpsilonConstraint, Evaluation, OptimizeError};
use super::{Problem, Result};

/// Finite-difference scheme for gradients.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum FiniteDifference {
    /// `(F(z + h) − F(z))/h`: n evaluations per gradient, error O(h).
    Forward,
    /// `(F(z + h) − F(z − h))/2h`: 2n evaluations per gradient, error O(h²).
    Central,
}

/// SQP settings. Tolerances on steps and gradients are in box-scaled variables.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SqpSettings {
    /// Iteration limit. Default 100.
    pub max_iterations: usize,
    /// Gradient scheme. Default [`FiniteDifference::Forward`].
    pub gradient: FiniteDifference,
    /// Finite-difference step as a fraction of each variable's span; `None` picks 1e-7 for
    /// forward and 1e-5 for central differences (≈ ε^{1/2} and ε^{1/3}, for a smooth model
    /// computed to full precision; a model solved to a tolerance needs larger steps). Default
    /// none.
    pub fd_step: Option<f64>,
    /// Converged when the QP step's max-norm falls below this (and the point is feasible).
    /// Default 1e-9.
    pub step_tolerance: f64,
    /// Converged when the KKT residual (stationarity and complementarity, max-norm) falls below
    /// this times `max(1, |f|)` (and the point is feasible). Default 1e-7.
    pub optimality_tolerance: f64,
    /// Largest total violation `Σ max(0, −g)` accepted as feasible. Default 1e-8.
    pub constraint_tolerance: f64,
    /// Backtracking steps per line search. Default 40.
    pub max_line_search: usize,
    /// Armijo sufficient-decrease fraction in (0, 1/2). Default 1e-4.
    pub armijo: f64,
    /// Weight ρ of the elastic slacks in the QP, relative to `max(1, ‖∇f‖∞)`; it must exceed
    /// the constraint multipliers for the QP to honour consistent linearisations. Default 1e4.
    pub elastic_weight: f64,
}

impl Default for SqpSettings {
    fn default() -> Self {
        Self {
            max_iterations: 100,
            gradient: FiniteDifference::Forward,
            fd_step: None,
            step_tolerance: 1e-9,
            optimality_tolerance: 1e-7,
            constraint_tolerance: 1e-8,
            max_line_search: 40,
            armijo: 1e-4,
            elastic_weight: 1e4,
        }
    }
}

impl SqpSettings {
    /// Checks every setting.
    pub fn validate(&self) -> Result<()> {
        let bad = |field, reason: String| Err(OptimizeError::BadSettings { field, reason });
        let positive = |v: f64| v > 0.0 && v.is_finite();
        if self.max_iterations == 0 {
            return bad("max_iterations", "must be >= 1".into());
        }
        if let Some(h) = self.fd_step {
            if !(positive(h) && h < 0.5) {
                return bad("fd_step", format!("{h} not in (0, 0.5)"));
            }
        }
        for (field, v) in [
            ("step_tolerance", self.step_tolerance),
            ("optimality_tolerance", self.optimality_tolerance),
            ("constraint_tolerance", self.constraint_tolerance),
            ("elastic_weight", self.elastic_weight),
        ] {
            if !positive(v) {
                return bad(field, format!("{v} must be > 0"));
            }
        }
        if !(self.armijo > 0.0 && self.armijo < 0.5) {
            return bad("armijo", format!("{} not in (0, 0.5)", self.armijo));
        }
        if self.max_line_search == 0 {
            return bad("max_line_search", "must be >= 1".into());
        }
        Ok(())
    }

    fn step(&self) -> f64 {
        self.fd_step.unwrap_or(match self.gradient {
            FiniteDifference::Forward => 1e-7,
            FiniteDifference::Central => 1e-5,
        })
    }
}

/// How an SQP run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum SqpStatus {
    /// A feasible KKT point to the tolerances.
    Converged,
    /// The iteration limit was reached.
    MaxIterations,
    /// No step along the QP direction decreased the merit function.
    LineSearchFailed,
    /// The iterates stalled at a point that violates the constraints: the constraint set is
    /// (locally) infeasible.
    Infeasible,
    /// The QP subproblem could not be solved.
    QpFailed,
    /// An evaluation needed for a gradient, or at the start point, failed.
    EvaluationFailed,
}

/// Result of an SQP run.
#[derive(Debug, Clone, PartialEq)]
pub struct SqpResult {
    /// Final design (the best merit point reached).
    pub x: Vec<f64>,
    /// Objective at `x`.
    pub f: f64,
    /// Constraint margins at `x`.
    pub margins: Vec<f64>,
    /// Total violation `Σ max(0, −g)` at `x`.
    pub violation: f64,
    /// KKT residual at the last iterate (box-scaled, max-norm; NaN if not computed).
    pub kkt_residual: f64,
    /// Constraint multipliers of the last QP (`λ ≥ 0`, one per margin).
    pub multipliers: Vec<f64>,
    /// SQP iterations (QP subproblems solved).
    pub iterations: usize,
    /// Problem evaluations made.
    pub evaluations: usize,
    /// Whether `status` is [`SqpStatus::Converged`].
    pub converged: bool,
    /// How the run ended.
    pub status: SqpStatus,
    /// The reason in words, with the residuals that decided it.
    pub reason: String,
}

/// Minimises the single objective of `problem` from `x0` (clamped to the bounds).
///
/// Errors on bad settings, a problem with other than one objective (scalarise it with
/// [`EpsilonConstraint`]) or a start point of the wrong length; numerical outcomes are in the
/// result's [`SqpStatus`].
pub fn minimize<P: Problem + ?Sized>(
    problem: &P,
    x0: &[f64],
    settings: &SqpSettings,
) -> Result<SqpResult> {
    settings.validate()?;
    let bounds = problem.bounds();
    validate_bounds(bounds)?;
    if problem.n_objectives() != 1 {
        return Err(OptimizeError::BadProblem(format!(
            "SQP needs one objective, the problem has {}",
            problem.n_objectives()
        )));
    }
    if x0.len() != bounds.len() || x0.iter().any(|v| !v.is_finite()) {
        return Err(OptimizeError::BadProblem(format!(
            "start point must be {} finite values, got {x0:?}",
            bounds.len()
        )));
    }
    Ok(Sqp::new(problem, x0, settings).run())
}

/// ε-constraint refinement: minimises objective `objective` of `problem` subject to
/// `f_bounded(x) <= epsilon` and the problem's constraints, by [`minimize`] on an
/// [`EpsilonConstraint`] view. The result's `f` is objective `objective`; its margins are the
/// problem's followed by `epsilon − f_bounded`.
pub fn epsilon_constraint<P: Problem + ?Sized>(
    problem: &P,
    objective: usize,
    bounded: usize,
    epsilon: f64,
    x0: &[f64],
    settings: &SqpSettings,
) -> Result<SqpResult> {
    let view = EpsilonConstraint::new(problem, objective, vec![(bounded, epsilon)])?;
    minimize(&view, x0, settings)
}

/// Evaluated iterate.
#[derive(Clone)]
struct Iterate {
    z: Vec<f64>,
    f: f64,
    g: Vec<f64>,
    violation: f64,
}

struct Sqp<'a, P: ?Sized> {
    problem: &'a P,
    settings: &'a SqpSettings,
    /// Indices of the free (non-fixed) variables.
    free: Vec<usize>,
    /// A full design holding the fixed values; free entries are overwritten.
    base: Vec<f64>,
    m: usize,
    evaluations: usize,
}

impl<'a, P: Problem + ?Sized> Sqp<'a, P> {
    fn new(problem: &'a P, x0: &[f64], settings: &'a SqpSettings) -> Self {
        let bounds = problem.bounds();
        let free = (0..bounds.len())
            .filter(|&i| bounds[i].span() > 0.0)
            .collect();
        let base = x0.iter().zip(bounds).map(|(&v, b)| b.clamp(v)).collect();
        Self {
            problem,
            settings,
            free,
            base,
            m: problem.n_constraints(),
            evaluations: 0,
        }
    }

    fn x_of(&self, z: &[f64]) -> Vec<f64> {
        let b = self.problem.bounds();
        let mut x = self.base.clone();
        for (&i, &zi) in self.free.iter().zip(z) {
            x[i] = b[i].clamp(b[i].lower + zi * b[i].span());
        }
        x
    }

    fn z_of(&self, x: &[f64]) -> Vec<f64> {
        let b = self.problem.bounds();
        self.free
            .iter()
            .map(|&i| ((x[i] - b[i].lower) / b[i].span()).clamp(0.0, 1.0))
            .collect()
    }

    fn eval_raw(&self, z: &[f64]) -> Evaluation {
        evaluate_checked(self.problem, &self.x_of(z))
    }

    fn iterate(&mut self, z: Vec<f64>) -> std::result::Result<Iterate, String> {
        self.evaluations += 1;
        let e = self.eval_raw(&z);
        to_iterate(z, e)
    }

    /// Finite-difference gradient of f and Jacobian of g (row-major m × nf), evaluated in
    /// parallel and combined in index order.
    fn gradients(&mut self, it: &Iterate) -> std::result::Result<(Vec<f64>, Vec<f64>), String> {
        let nf = self.free.len();
        let h = self.settings.step();
        let central = self.settings.gradient == FiniteDifference::Central;
        // For each variable: the points (z + a·h e_k) used and the divisor.
        // (variable, offset, weight, centred pair?); one-sided near a bound, stepping inwards.
        let mut plan: Vec<(usize, f64, f64, bool)> = Vec::new();
        for k in 0..nf {
            let (up, down) = (it.z[k] + h <= 1.0, it.z[k] - h >= 0.0);
            if central && up && down {
                plan.push((k, h, 0.5 / h, true));
                plan.push((k, -h, -0.5 / h, true));
            } else if up {
                plan.push((k, h, 1.0 / h, false));
            } else {
                plan.push((k, -h, -1.0 / h, false));
            }
        }
        let evals: Vec<Evaluation> = plan
            .par_iter()
            .map(|&(k, off, _, _)| {
                let mut z = it.z.clone();
                z[k] += off;
                self.eval_raw(&z)
            })
            .collect();
        self.evaluations += evals.len();
        let mut grad = vec![0.0; nf];
        let mut jac = vec![0.0; self.m * nf];
        for (&(k, _, w, centred), e) in plan.iter().zip(&evals) {
            if e.violation().is_infinite() || !e.objectives[0].is_finite() {
                return Err(format!(
                    "finite-difference evaluation failed near x = {:?}: {}",
                    self.x_of(&it.z),
                    failure_reason(e)
                ));
            }
            // One-sided: subtract the centre value; a centred pair differences itself.
            let (f0, g0) = if centred {
                (0.0, None)
            } else {
                (it.f, Some(&it.g))
            };
            grad[k] += w * (e.objectives[0] - f0);
            for i in 0..self.m {
                let gi0 = g0.map_or(0.0, |g| g[i]);
                jac[i * nf + k] += w * (e.margins[i] - gi0);
            }
        }
        Ok((grad, jac))
    }

    fn run(mut self) -> SqpResult {
        let nf = self.free.len();
        let m = self.m;
        let s = self.settings;
        let z0 = self.z_of(&self.base.clone());
        let mut it = match self.iterate(z0) {
            Ok(it) => it,
            Err(reason) => {
                return self.finish_failed(SqpStatus::EvaluationFailed, reason);
            }
        };
        if nf == 0 {
            let feasible = it.violation <= s.constraint_tolerance;
            let (status, reason) = if feasible {
                (SqpStatus::Converged, "all variables are fixed".to_string())
            } else {
                (
                    SqpStatus::Infeasible,
                    format!(
                        "all variables are fixed and the point violates the constraints by {:e}",
                        it.violation
                    ),
                )
            };
            return self.finish(&it, f64::NAN, vec![0.0; m], 0, status, reason);
        }
        let (mut grad, mut jac) = match self.gradients(&it) {
            Ok(gj) => gj,
            Err(reason) => {
                return self.finish(
                    &it,
                    f64::NAN,
                    vec![0.0; m],
                    0,
                    SqpStatus::EvaluationFailed,
                    reason,
                )
            }
        };
        let mut hess = identity(nf);
        let mut first_update = true;
        let mut nu = 0.0_f64; // merit penalty
        let mut lambda = vec![0.0; m];
        let mut kkt = f64::NAN;
        let mut restarted = false;

        for iteration in 1..=s.max_iterations {
            let gnorm = grad.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
            let rho = s.elastic_weight * gnorm.max(1.0);
            let qp = match solve_qp(&hess, &grad, &jac, &it.g, &it.z, rho) {
                Ok(qp) => qp,
                Err(reason) => {
                    return self.finish(&it, kkt, lambda, iteration, SqpStatus::QpFailed, reason)
                }
            };
            lambda = qp.lambda.clone();
            kkt = kkt_residual(&grad, &jac, &it, &qp);
            let dnorm = qp.d.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
            let feasible = it.violation <= s.constraint_tolerance;
            if feasible && kkt <= s.optimality_tolerance * it.f.abs().max(1.0) {
                let reason = format!("KKT residual {kkt:.3e} below tolerance");
                return self.finish(&it, kkt, lambda, iteration, SqpStatus::Converged, reason);
            }
            if dnorm <= s.step_tolerance {
                return if feasible {
                    let reason =
                        format!("step {dnorm:.3e} below tolerance (KKT residual {kkt:.3e})");
                    self.finish(&it, kkt, lambda, iteration, SqpStatus::Converged, reason)
                } else {
                    let reason = format!(
                        "stalled at a point violating the constraints by {:.3e}: the linearised \
                         constraints cannot be satisfied (locally infeasible constraint set)",
                        it.violation
                    );
                    self.finish(&it, kkt, lambda, iteration, SqpStatus::Infeasible, reason)
                };
            }

            // Merit penalty above the multipliers (Nocedal & Wright 2006, eq. 18.36).
            let lmax = lambda.iter().fold(0.0_f64, |a, &v| a.max(v));
            nu = nu.max(1.1 * lmax + 1e-8 * gnorm.max(1.0));
            let lin_violation: f64 = (0..m)
                .map(|i| {
                    let gi = it.g[i] + (0..nf).map(|k| jac[i * nf + k] * qp.d[k]).sum::<f64>();
                    (-gi).max(0.0)
                })
                .sum();
            let dir_deriv = dot(&grad, &qp.d) + nu * (lin_violation - it.violation);
            let phi0 = it.f + nu * it.violation;

            // Backtracking Armijo search on φ; failed trial points count as φ = ∞.
            let mut alpha = 1.0;
            let mut accepted = None;
            for _ in 0..s.max_line_search {
                let z: Vec<f64> =
                    it.z.iter()
                        .zip(&qp.d)
                        .map(|(&zi, &di)| (zi + alpha * di).clamp(0.0, 1.0))
                        .collect();
                if let Ok(trial) = self.iterate(z) {
                    let phi = trial.f + nu * trial.violation;
                    let target = if dir_deriv < 0.0 {
                        phi0 + s.armijo * alpha * dir_deriv
                    } else {
                        phi0
                    };
                    if phi <= target && phi.is_finite() {
                        accepted = Some(trial);
                        break;
                    }
                }
                alpha *= 0.5;
            }
            let Some(next) = accepted else {
                if !restarted {
                    // A poor Hessian model can make the direction useless: restart once.
                    restarted = true;
                    hess = identity(nf);
                    first_update = true;
                    continue;
                }
                let reason = format!(
                    "no decrease of the ℓ1 merit along the QP step (|d| = {dnorm:.3e}, \
                     directional derivative {dir_deriv:.3e}, violation {:.3e}, KKT residual \
                     {kkt:.3e})",
                    it.violation
                );
                return self.finish(
                    &it,
                    kkt,
                    lambda,
                    iteration,
                    SqpStatus::LineSearchFailed,
                    reason,
                );
            };
            restarted = false;

            let (grad_n, jac_n) = match self.gradients(&next) {
                Ok(gj) => gj,
                Err(reason) => {
                    return self.finish(
                        &next,
                        kkt,
                        lambda,
                        iteration,
                        SqpStatus::EvaluationFailed,
                        reason,
                    )
                }
            };
            // Damped BFGS on the Lagrangian gradient ∇f − Jᵀλ (Powell 1978).
            let step: Vec<f64> = next.z.iter().zip(&it.z).map(|(a, b)| a - b).collect();
            let lag = |g: &[f64], j: &[f64]| -> Vec<f64> {
                (0..nf)
                    .map(|k| g[k] - (0..m).map(|i| j[i * nf + k] * lambda[i]).sum::<f64>())
                    .collect()
            };
            let y: Vec<f64> = lag(&grad_n, &jac_n)
                .iter()
                .zip(lag(&grad, &jac))
                .map(|(a, b)| a - b)
                .collect();
            if first_update {
                let sy = dot(&step, &y);
                if sy > 0.0 {
                    let scale = dot(&y, &y) / sy;
                    hess = identity(nf);
                    hess.iter_mut().for_each(|v| *v *= scale);
                }
                first_update = false;
            }
            damped_bfgs(&mut hess, &step, &y);
            it = next;
            grad = grad_n;
            jac = jac_n;
        }
        let reason = format!(
            "iteration limit {} reached (violation {:.3e}, KKT residual {kkt:.3e})",
            s.max_iterations, it.violation
        );
        self.finish(
            &it,
            kkt,
            lambda,
            s.max_iterations,
            SqpStatus::MaxIterations,
            reason,
        )
    }

    fn finish(
        &self,
        it: &Iterate,
        kkt: f64,
        multipliers: Vec<f64>,
        iterations: usize,
        status: SqpStatus,
        reason: String,
    ) -> SqpResult {
        SqpResult {
            x: self.x_of(&it.z),
            f: it.f,
            margins: it.g.clone(),
            violation: it.violation,
            kkt_residual: kkt,
            multipliers,
            iterations,
            evaluations: self.evaluations,
            converged: status == SqpStatus::Converged,
            status,
            reason,
        }
    }

    fn finish_failed(&self, status: SqpStatus, reason: String) -> SqpResult {
        SqpResult {
            x: self.base.clone(),
            f: f64::NAN,
            margins: vec![f64::NAN; self.m],
            violation: f64::INFINITY,
            kkt_residual: f64::NAN,
            multipliers: vec![0.0; self.m],
            iterations: 0,
            evaluations: self.evaluations,
            converged: false,
            status,
            reason,
        }
    }
}

fn failure_reason(e: &Evaluation) -> String {
    match &e.status {
        super::Status::Failed(r) => r.clone(),
        super::Status::Ok => "non-finite objective or NaN margin".into(),
    }
}

fn to_iterate(z: Vec<f64>, e: Evaluation) -> std::result::Result<Iterate, String> {
    let violation = e.violation();
    if violation.is_infinite() || !e.objectives[0].is_finite() {
        return Err(format!("evaluation failed: {}", failure_reason(&e)));
    }
    Ok(Iterate {
        z,
        f: e.objectives[0],
        g: e.margins,
        violation,
    })
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn identity(n: usize) -> Vec<f64> {
    let mut h = vec![0.0; n * n];
    for k in 0..n {
        h[k * n + k] = 1.0;
    }
    h
}

/// Powell-damped BFGS update of the dense symmetric `b` (n × n): replaces `y` by
/// `r = θy + (1 − θ)Bs` with θ chosen so that `sᵀr >= 0.2 sᵀBs`, which keeps B positive
/// definite on non-convex Lagrangians (Nocedal & Wright 2006, Procedure 18.2).
fn damped_bfgs(b: &mut [f64], s: &[f64], y: &[f64]) {
    let n = s.len();
    let bs: Vec<f64> = (0..n).map(|i| dot(&b[i * n..(i + 1) * n], s)).collect();
    let sbs = dot(s, &bs);
    if sbs <= f64::MIN_POSITIVE {
        return;
    }
    let sy = dot(s, y);
    let theta = if sy >= 0.2 * sbs {
        1.0
    } else {
        0.8 * sbs / (sbs - sy)
    };
    let r: Vec<f64> = (0..n)
        .map(|i| theta * y[i] + (1.0 - theta) * bs[i])
        .collect();
    let sr = dot(s, &r);
    if sr <= f64::MIN_POSITIVE {
        return;
    }
    for i in 0..n {
        for j in 0..n {
            b[i * n + j] += -bs[i] * bs[j] / sbs + r[i] * r[j] / sr;
        }
    }
}

struct QpSolution {
    d: Vec<f64>,
    lambda: Vec<f64>,
    /// Multipliers of `d <= 1 − z` and of `d >= −z`.
    mu_upper: Vec<f64>,
    mu_lower: Vec<f64>,
}

/// Builds and solves the elastic QP (variables `(d, t)`) with Clarabel. Constraint rows, all in
/// the nonnegative cone as `A w + s = b`, `s >= 0`:
/// `−J d − t + s = g` (linearised margins), `−t + s = 0`, `d + s = 1 − z`, `−d + s = z`.
fn solve_qp(
    hess: &[f64],
    grad: &[f64],
    jac: &[f64],
    g: &[f64],
    z: &[f64],
    rho: f64,
) -> std::result::Result<QpSolution, String> {
    let nf = grad.len();
    let m = g.len();
    let nv = nf + m;
    let rows = 2 * m + 2 * nf;

    // P: upper triangle of blockdiag(B, 0), column by column.
    let mut p_colptr = vec![0];
    let mut p_rows = Vec::new();
    let mut p_vals = Vec::new();
    for j in 0..nv {
        if j < nf {
            for i in 0..=j {
                // Symmetrise: B is symmetric up to rounding in the updates.
                let v = 0.5 * (hess[i * nf + j] + hess[j * nf + i]);
                if v != 0.0 {
                    p_rows.push(i);
                    p_vals.push(v);
                }
            }
        }
        p_colptr.push(p_rows.len());
    }
    let p = CscMatrix::new(nv, nv, p_colptr, p_rows, p_vals);

    let mut a_colptr = vec![0];
    let mut a_rows = Vec::new();
    let mut a_vals = Vec::new();
    for j in 0..nf {
        for i in 0..m {
            let v = jac[i * nf + j];
            if v != 0.0 {
                a_rows.push(i);
                a_vals.push(-v);
            }
        }
        a_rows.push(2 * m + j);
        a_vals.push(1.0);
        a_rows.push(2 * m + nf + j);
        a_vals.push(-1.0);
        a_colptr.push(a_rows.len());
    }
    for i in 0..m {
        a_rows.push(i);
        a_vals.push(-1.0);
        a_rows.push(m + i);
        a_vals.push(-1.0);
        a_colptr.push(a_rows.len());
    }
    let a = CscMatrix::new(rows, nv, a_colptr, a_rows, a_vals);

    let mut q = grad.to_vec();
    q.extend(std::iter::repeat_n(rho, m));
    let mut b = g.to_vec();
    b.extend(std::iter::repeat_n(0.0, m));
    b.extend(z.iter().map(|zi| 1.0 - zi));
    b.extend_from_slice(z);
    let cones = [SupportedConeT::NonnegativeConeT(rows)];

    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .max_iter(200)
        .build()
        .map_err(|e| format!("QP settings: {e}"))?;
    let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings)
        .map_err(|e| format!("QP setup: {e}"))?;
    solver.solve();
    let sol = &solver.solution;
    match sol.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {}
        other => {
            return Err(format!(
                "QP subproblem not solved: Clarabel status {other:?}"
            ))
        }
    }
    Ok(QpSolution {
        d: sol.x[..nf].to_vec(),
        lambda: sol.z[..m].to_vec(),
        mu_upper: sol.z[2 * m..2 * m + nf].to_vec(),
        mu_lower: sol.z[2 * m + nf..].to_vec(),
    })
}

/// Max-norm KKT residual of the current iterate with the QP's multipliers: stationarity
/// `∇f − Jᵀλ + μ_u − μ_l` and complementarity `λ_i g_i`, `μ_u (1 − z)`, `μ_l z`.
fn kkt_residual(grad: &[f64], jac: &[f64], it: &Iterate, qp: &QpSolution) -> f64 {
    let nf = grad.len();
    let m = it.g.len();
    let mut r = 0.0_f64;
    for k in 0..nf {
        let s = grad[k] - (0..m).map(|i| jac[i * nf + k] * qp.lambda[i]).sum::<f64>()
            + qp.mu_upper[k]
            - qp.mu_lower[k];
        r = r.max(s.abs());
        r = r.max((qp.mu_upper[k] * (1.0 - it.z[k])).abs());
        r = r.max((qp.mu_lower[k] * it.z[k]).abs());
    }
    for i in 0..m {
        r = r.max((qp.lambda[i] * it.g[i]).abs());
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optimize::Bounds;

    /// min (x−2)² + (y−1)²  s.t.  x + y <= 2 (margin 2 − x − y), box [−5, 5]²:
    /// optimum (1.5, 0.5), f = 0.5, λ = 1 (in x units).
    struct Quad {
        b: Vec<Bounds>,
    }
    impl Problem for Quad {
        fn bounds(&self) -> &[Bounds] {
            &self.b
        }
        fn n_objectives(&self) -> usize {
            1
        }
        fn n_constraints(&self) -> usize {
            1
        }
        fn evaluate(&self, x: &[f64]) -> Evaluation {
            Evaluation::ok(
                vec![(x[0] - 2.0).powi(2) + (x[1] - 1.0).powi(2)],
                vec![2.0 - x[0] - x[1]],
            )
        }
    }

    #[test]
    fn convex_qp_with_active_constraint() {
        let p = Quad {
            b: vec![Bounds::new(-5.0, 5.0); 2],
        };
        for gradient in [FiniteDifference::Forward, FiniteDifference::Central] {
            let s = SqpSettings {
                gradient,
                ..Default::default()
            };
            let r = minimize(&p, &[-3.0, 4.0], &s).unwrap();
            assert!(r.converged, "{gradient:?}: {}", r.reason);
            assert!(
                (r.x[0] - 1.5).abs() < 1e-6 && (r.x[1] - 0.5).abs() < 1e-6,
                "{:?}",
                r.x
            );
            assert!((r.f - 0.5).abs() < 1e-7);
            assert!(r.violation <= s.constraint_tolerance);
        }
    }

    #[test]
    fn optimum_on_a_bound_and_fixed_variable() {
        // y fixed at 0.25; the box x <= 1.2 is active before x + y <= 2 (x <= 1.75) is.
        let p = Quad {
            b: vec![Bounds::new(-5.0, 1.2), Bounds::new(0.25, 0.25)],
        };
        let r = minimize(&p, &[-4.0, 0.25], &SqpSettings::default()).unwrap();
        assert!(r.converged, "{}", r.reason);
        assert!((r.x[0] - 1.2).abs() < 1e-9, "{:?}", r.x);
        assert_eq!(r.x[1], 0.25);
        assert!((r.f - (0.64 + 0.5625)).abs() < 1e-9);
    }

    #[test]
    fn bad_inputs_are_errors() {
        let p = Quad {
            b: vec![Bounds::new(-5.0, 5.0); 2],
        };
        assert!(minimize(&p, &[0.0], &SqpSettings::default()).is_err());
        let s = SqpSettings {
            armijo: 0.7,
            ..Default::default()
        };
        assert!(matches!(
            minimize(&p, &[0.0, 0.0], &s),
            Err(OptimizeError::BadSettings {
                field: "armijo",
                ..
            })
        ));
    }

    #[test]
    fn iteration_limit_is_reported_with_residuals() {
        let p = Quad {
            b: vec![Bounds::new(-5.0, 5.0); 2],
        };
        let s = SqpSettings {
            max_iterations: 1,
            ..Default::default()
        };
        let r = minimize(&p, &[-3.0, 4.0], &s).unwrap();
        assert!(!r.converged);
        assert_eq!(r.status, SqpStatus::MaxIterations);
        assert!(r.reason.contains("iteration limit 1"), "{}", r.reason);
        assert!(r.kkt_residual.is_finite());
    }

    #[test]
    fn failed_start_point_is_reported() {
        struct Fails;
        impl Problem for Fails {
            fn bounds(&self) -> &[Bounds] {
                &[Bounds {
                    lower: 0.0,
                    upper: 1.0,
                }]
            }
            fn n_objectives(&self) -> usize {
                1
            }
            fn n_constraints(&self) -> usize {
                0
            }
            fn evaluate(&self, _x: &[f64]) -> Evaluation {
                Evaluation::failed("solver diverged", 1, 0)
            }
        }
        let r = minimize(&Fails, &[0.5], &SqpSettings::default()).unwrap();
        assert_eq!(r.status, SqpStatus::EvaluationFailed);
        assert!(r.reason.contains("solver diverged"), "{}", r.reason);
    }

    #[test]
    fn damped_bfgs_stays_positive_definite() {
        let mut b = identity(2);
        damped_bfgs(&mut b, &[1.0, 0.0], &[-1.0, 0.5]); // negative curvature
                                                        // 2×2 SPD: positive diagonal and determinant.
        assert!(
            b[0] > 0.0 && b[3] > 0.0 && b[0] * b[3] - b[1] * b[2] > 0.0,
            "{b:?}"
        );
    }
}
