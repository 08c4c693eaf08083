//! Derivative-free local refinement: Nelder–Mead (Nelder & Mead 1965, argmin's implementation)
//! on an exact ℓ1 penalty of the constraints,
//!
//! ```text
//!   F(z) = f(x(clamp(z))) + μ Σ max(0, −g_i(x(clamp(z)))) + μ Σ_k dist(z_k, [0, 1])
//! ```
//!
//! in variables scaled to the box, `z = (x − l)/(u − l)`; the model is only ever evaluated
//! inside the bounds, and leaving the box is penalised so the simplex comes back. A failed
//! evaluation costs `+∞`. The penalty is exact (the constrained minimiser is a minimiser of F)
//! once μ exceeds the largest constraint multiplier, so it should be set with the scale of the
//! caller's margins in mind. Nelder–Mead can stall on a non-smooth F at an active constraint;
//! the run is therefore restarted from its best point with a fresh simplex until a restart no
//! longer improves (Kelley 1999).
//!
//! Use it where the model is noisy or non-smooth and finite-difference SQP ([`super::sqp`])
//! struggles; it needs many more evaluations on smooth problems.

use std::cell::RefCell;

use argmin::core::{CostFunction, Executor, State, TerminationReason};
use argmin::solver::neldermead::NelderMead;
use serde::{Deserialize, Serialize};

use super::{evaluate_checked, validate_bounds, Evaluation, OptimizeError, Problem, Result};

/// Nelder–Mead settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NelderMeadSettings {
    /// Iteration limit over all restarts. Default 2000.
    pub max_iterations: u64,
    /// Edge of the initial simplex as a fraction of each variable's span. Default 0.1.
    pub initial_step: f64,
    /// Stop a pass when the standard deviation of the simplex's penalised costs falls below
    /// this (objective units). Default 1e-12.
    pub sd_tolerance: f64,
    /// Penalty weight μ on the total violation and on leaving the box. Default 1e3.
    pub penalty: f64,
    /// Restarts from the best point after the first pass (0 = none). Default 3.
    pub restarts: usize,
}

impl Default for NelderMeadSettings {
    fn default() -> Self {
        Self {
            max_iterations: 2000,
            initial_step: 0.1,
            sd_tolerance: 1e-12,
            penalty: 1e3,
            restarts: 3,
        }
    }
}

impl NelderMeadSettings {
    /// Checks every setting.
    pub fn validate(&self) -> Result<()> {
        let bad = |field, reason: String| Err(OptimizeError::BadSettings { field, reason });
        if self.max_iterations == 0 {
            return bad("max_iterations", "must be >= 1".into());
        }
        if !(self.initial_step > 0.0 && self.initial_step <= 1.0) {
            return bad(
                "initial_step",
                format!("{} not in (0, 1]", self.initial_step),
            );
        }
        if !(self.sd_tolerance >= 0.0 && self.sd_tolerance.is_finite()) {
            return bad(
                "sd_tolerance",
                format!("{} must be >= 0", self.sd_tolerance),
            );
        }
        if !(self.penalty > 0.0 && self.penalty.is_finite()) {
            return bad("penalty", format!("{} must be > 0", self.penalty));
        }
        Ok(())
    }
}

/// Result of a Nelder–Mead refinement.
#[derive(Debug, Clone, PartialEq)]
pub struct NelderMeadResult {
    /// Best design found (inside the bounds).
    pub x: Vec<f64>,
    /// Objective at `x` (NaN if every evaluation failed).
    pub f: f64,
    /// Margins at `x`.
    pub margins: Vec<f64>,
    /// Total violation at `x`.
    pub violation: f64,
    /// Penalised cost F at `x`.
    pub cost: f64,
    /// Nelder–Mead iterations over all passes.
    pub iterations: u64,
    /// Problem evaluations (argmin's cost count).
    pub evaluations: u64,
    /// Passes run (1 + restarts used).
    pub passes: usize,
    /// Whether the last pass stopped on the tolerance (not the iteration limit).
    pub converged: bool,
    /// How the run ended, in words.
    pub reason: String,
}

/// Penalised cost in box-scaled free variables; remembers the best evaluation seen.
struct Penalised<'a, P: ?Sized> {
    problem: &'a P,
    free: &'a [usize],
    base: &'a [f64],
    penalty: f64,
    best: &'a RefCell<Option<(f64, Vec<f64>, Evaluation)>>,
}

impl<P: Problem + ?Sized> Penalised<'_, P> {
    fn x_of(&self, z: &[f64]) -> Vec<f64> {
        let b = self.problem.bounds();
        let mut x = self.base.to_vec();
        for (&i, &zi) in self.free.iter().zip(z) {
            x[i] = b[i].clamp(b[i].lower + zi.clamp(0.0, 1.0) * b[i].span());
        }
        x
    }
}

impl<P: Problem + ?Sized> CostFunction for Penalised<'_, P> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, z: &Vec<f64>) -> std::result::Result<f64, argmin::core::Error> {
        let x = self.x_of(z);
        let e = evaluate_checked(self.problem, &x);
        let outside: f64 = z.iter().map(|&v| (v - v.clamp(0.0, 1.0)).abs()).sum();
        let violation = e.violation();
        let cost = if violation.is_finite() && e.objectives[0].is_finite() {
            e.objectives[0] + self.penalty * (violation + outside)
        } else {
            f64::INFINITY
        };
        let mut best = self.best.borrow_mut();
        if best.as_ref().is_none_or(|(c, _, _)| cost < *c) {
            *best = Some((cost, x, e));
        }
        Ok(cost)
    }
}

/// Minimises the single objective of `problem` from `x0` (clamped to the bounds) by
/// Nelder–Mead on the exact penalty. Errors on bad settings or problem; a run that hits the
/// iteration limit is reported by `converged = false`.
pub fn nelder_mead<P: Problem + ?Sized>(
    problem: &P,
    x0: &[f64],
    settings: &NelderMeadSettings,
) -> Result<NelderMeadResult> {
    settings.validate()?;
    let bounds = problem.bounds();
    validate_bounds(bounds)?;
    if problem.n_objectives() != 1 {
        return Err(OptimizeError::BadProblem(format!(
            "Nelder–Mead needs one objective, the problem has {}",
            problem.n_objectives()
        )));
    }
    if x0.len() != bounds.len() || x0.iter().any(|v| !v.is_finite()) {
        return Err(OptimizeError::BadProblem(format!(
            "start point must be {} finite values, got {x0:?}",
            bounds.len()
        )));
    }
    let base: Vec<f64> = x0.iter().zip(bounds).map(|(&v, b)| b.clamp(v)).collect();
    let free: Vec<usize> = (0..bounds.len())
        .filter(|&i| bounds[i].span() > 0.0)
        .collect();
    let mut z: Vec<f64> = free
        .iter()
        .map(|&i| (base[i] - bounds[i].lower) / bounds[i].span())
        .collect();

    let best = RefCell::new(None);
    let cost = || Penalised {
        problem,
        free: &free,
        base: &base,
        penalty: settings.penalty,
        best: &best,
    };
    let mut iterations = 0u64;
    let mut evaluations = 0u64;
    let mut passes = 0;
    let mut converged = false;
    let mut reason = String::from("no free variables");
    let mut previous = f64::INFINITY;

    if free.is_empty() {
        cost()
            .cost(&z)
            .map_err(|e| OptimizeError::BadProblem(e.to_string()))?;
        evaluations = 1;
        converged = true;
    }
    while !free.is_empty() && passes <= settings.restarts && iterations < settings.max_iterations {
        passes += 1;
        // Simplex: z and one step along each axis, stepping inwards at the upper bound.
        let h = settings.initial_step;
        let mut simplex = vec![z.clone()];
        for k in 0..z.len() {
            let mut v = z.clone();
            v[k] += if v[k] + h <= 1.0 { h } else { -h };
            simplex.push(v);
        }
        let solver = NelderMead::new(simplex)
            .with_sd_tolerance(settings.sd_tolerance)
            .map_err(|e| OptimizeError::BadSettings {
                field: "sd_tolerance",
                reason: e.to_string(),
            })?;
        let budget = settings.max_iterations - iterations;
        let run = Executor::new(cost(), solver)
            .configure(|state| state.max_iters(budget).counting(true))
            .run();
        let res = match run {
            Ok(res) => res,
            Err(e) => {
                reason = format!("Nelder–Mead failed: {e}");
                converged = false;
                break;
            }
        };
        let state = res.state();
        iterations += state.get_iter();
        evaluations += state
            .get_func_counts()
            .get("cost_count")
            .copied()
            .unwrap_or(0);
        converged = matches!(
            state.get_termination_reason(),
            Some(TerminationReason::SolverConverged)
        );
        let best_cost = state.get_best_cost();
        if let Some(p) = state.get_best_param() {
            z = p.iter().map(|v| v.clamp(0.0, 1.0)).collect();
        }
        reason = match state.get_termination_reason() {
            Some(r) => format!("pass {passes}: {r}"),
            None => format!("pass {passes}: stopped"),
        };
        // A restart that improves by less than the tolerance means the simplex had converged.
        if previous - best_cost <= settings.sd_tolerance.max(1e-15 * best_cost.abs()) {
            break;
        }
        previous = best_cost;
    }
    if iterations >= settings.max_iterations {
        converged = false;
        reason = format!(
            "iteration limit {} reached ({reason})",
            settings.max_iterations
        );
    }

    let (cost_value, x, e) = best.into_inner().unwrap_or_else(|| {
        let x = base.clone();
        (
            f64::INFINITY,
            x,
            Evaluation::failed("not evaluated", 1, problem.n_constraints()),
        )
    });
    Ok(NelderMeadResult {
        f: e.objectives[0],
        violation: e.violation(),
        margins: e.margins,
        x,
        cost: cost_value,
        iterations,
        evaluations,
        passes,
        converged,
        reason,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optimize::Bounds;

    /// min (x − 0.3)² + (y + 0.2)² + |xy|-free quadratic in a box; unconstrained optimum inside.
    struct Bowl(Vec<Bounds>);
    impl Problem for Bowl {
        fn bounds(&self) -> &[Bounds] {
            &self.0
        }
        fn n_objectives(&self) -> usize {
            1
        }
        fn n_constraints(&self) -> usize {
            1
        }
        fn evaluate(&self, x: &[f64]) -> Evaluation {
            if x[0] > 0.9 {
                return Evaluation::failed("model undefined", 1, 1);
            }
            Evaluation::ok(
                vec![(x[0] - 0.3).powi(2) + (x[1] + 0.2).powi(2)],
                vec![x[1] + 0.1], // y >= −0.1: active
            )
        }
    }

    #[test]
    fn bowl_with_active_constraint_and_failed_region() {
        let p = Bowl(vec![Bounds::new(-1.0, 1.0); 2]);
        let r = nelder_mead(&p, &[0.85, 0.5], &NelderMeadSettings::default()).unwrap();
        assert!(r.converged, "{}", r.reason);
        assert!((r.x[0] - 0.3).abs() < 1e-5, "{:?}", r.x);
        assert!((r.x[1] + 0.1).abs() < 1e-5, "{:?}", r.x);
        assert!(r.violation < 1e-6);
        assert!(r.evaluations > 0 && r.iterations > 0);
    }

    #[test]
    fn iteration_limit_is_reported() {
        let p = Bowl(vec![Bounds::new(-1.0, 1.0); 2]);
        let s = NelderMeadSettings {
            max_iterations: 3,
            ..Default::default()
        };
        let r = nelder_mead(&p, &[0.85, 0.5], &s).unwrap();
        assert!(!r.converged);
        assert!(r.reason.contains("iteration limit"), "{}", r.reason);
    }
}
