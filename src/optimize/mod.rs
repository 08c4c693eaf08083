//! Generic optimization machinery: multi-objective search (NSGA-II), Pareto utilities, local
//! refinement (SQP with finite-difference gradients, Nelder–Mead), designs of experiments and
//! the resumable evaluation archive.
//!
//! This module owns the algorithms and their bookkeeping. It must not know bearings, films,
//! engines or units: it sees a simulation only through the [`Problem`] trait — box bounds on
//! `n` real variables, and an [`Evaluation`] per design with objectives (all minimised) and
//! constraint margins (feasible when every margin is `>= 0`). Everything else (which physical
//! quantity a variable is, how an objective is computed, how a margin is scaled) belongs to the
//! caller.
//!
//! # Conventions
//! - A design is a `&[f64]` inside [`Problem::bounds`].
//! - An evaluation that could not be computed is [`Status::Failed`]: it is infeasible with an
//!   infinite violation, and never stops a run. A *panic* inside [`Problem::evaluate`] is a bug,
//!   not an outcome, and does propagate; the [`archive`] keeps every evaluation finished before
//!   it so that a re-run resumes.
//! - Constraint violation is the L1 sum `Σ max(0, −margin)`; margins should therefore be scaled
//!   by the caller to comparable magnitudes.
//! - Stochastic algorithms take a `seed` and are bit-reproducible for any rayon thread count:
//!   random numbers are drawn on the calling thread, evaluations run in parallel and are
//!   collected in index order.

pub mod archive;
pub mod doe;
pub mod local;
pub mod nsga2;
pub mod pareto;
pub mod sqp;

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

/// Closed interval `[lower, upper]` of one design variable.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Bounds {
    /// Lower bound.
    pub lower: f64,
    /// Upper bound (`>= lower`; equal bounds fix the variable).
    pub upper: f64,
}

impl Bounds {
    /// Interval `[lower, upper]`.
    pub fn new(lower: f64, upper: f64) -> Self {
        Self { lower, upper }
    }

    /// Width `upper − lower`.
    pub fn span(&self) -> f64 {
        self.upper - self.lower
    }

    /// `v` moved into the interval.
    pub fn clamp(&self, v: f64) -> f64 {
        v.max(self.lower).min(self.upper)
    }

    /// Whether `v` lies in the interval.
    pub fn contains(&self, v: f64) -> bool {
        v >= self.lower && v <= self.upper
    }
}

/// Whether an evaluation produced numbers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Status {
    /// Objectives and margins are valid.
    Ok,
    /// The simulation could not produce a result; the reason is kept for the archive.
    Failed(String),
}

/// Outcome of one evaluation: objectives (minimised) and constraint margins (feasible when every
/// margin `>= 0`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    /// Objective values, all minimised.
    pub objectives: Vec<f64>,
    /// Constraint margins; the design is feasible when all are `>= 0`.
    pub margins: Vec<f64>,
    /// Whether the numbers are valid.
    pub status: Status,
    /// Wall time spent on the evaluation, s (informative only; no algorithm reads it).
    pub wall_s: f64,
}

impl Evaluation {
    /// A successful evaluation (wall time 0; set [`Evaluation::wall_s`] if known).
    pub fn ok(objectives: Vec<f64>, margins: Vec<f64>) -> Self {
        Self {
            objectives,
            margins,
            status: Status::Ok,
            wall_s: 0.0,
        }
    }

    /// A failed evaluation of the given shape: objectives and margins are NaN.
    pub fn failed(reason: impl Into<String>, n_objectives: usize, n_constraints: usize) -> Self {
        Self {
            objectives: vec![f64::NAN; n_objectives],
            margins: vec![f64::NAN; n_constraints],
            status: Status::Failed(reason.into()),
            wall_s: 0.0,
        }
    }

    /// Whether [`Evaluation::status`] is [`Status::Ok`].
    pub fn is_ok(&self) -> bool {
        self.status == Status::Ok
    }

    /// Total constraint violation `Σ max(0, −margin)`; infinite for a failed evaluation or one
    /// with a NaN objective or margin (such a point must lose against any other).
    pub fn violation(&self) -> f64 {
        if !self.is_ok()
            || self.objectives.iter().any(|v| v.is_nan())
            || self.margins.iter().any(|v| v.is_nan())
        {
            return f64::INFINITY;
        }
        self.margins.iter().map(|&m| (-m).max(0.0)).sum()
    }

    /// Whether the evaluation succeeded and every margin is `>= 0`.
    pub fn is_feasible(&self) -> bool {
        self.violation() == 0.0
    }
}

/// A design together with its evaluation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Point {
    /// Design variables.
    pub x: Vec<f64>,
    /// Its evaluation.
    pub evaluation: Evaluation,
}

/// An optimization problem as the optimizers see it: box bounds, and an evaluation per design.
///
/// `evaluate` is called concurrently from rayon worker threads, hence `Sync`. It must be a
/// deterministic function of `x` for the seeded algorithms to be reproducible.
pub trait Problem: Sync {
    /// Bounds of the design variables (their number is the problem's dimension).
    fn bounds(&self) -> &[Bounds];
    /// Number of objectives in every [`Evaluation`].
    fn n_objectives(&self) -> usize;
    /// Number of constraint margins in every [`Evaluation`].
    fn n_constraints(&self) -> usize;
    /// Evaluates one design inside the bounds.
    fn evaluate(&self, x: &[f64]) -> Evaluation;

    /// Moves a design inside the bounds onto the problem's admissible set, e.g. rounds a
    /// discrete (integer-coded) variable. The population algorithms call it on every candidate
    /// before it is evaluated, so that two candidates naming the same discrete design are one
    /// design (evaluated once). Default: every variable is continuous (no change).
    fn snap(&self, _x: &mut [f64]) {}

    /// Number of design variables.
    fn n_variables(&self) -> usize {
        self.bounds().len()
    }
}

impl<P: Problem + ?Sized> Problem for &P {
    fn bounds(&self) -> &[Bounds] {
        (**self).bounds()
    }
    fn n_objectives(&self) -> usize {
        (**self).n_objectives()
    }
    fn n_constraints(&self) -> usize {
        (**self).n_constraints()
    }
    fn evaluate(&self, x: &[f64]) -> Evaluation {
        (**self).evaluate(x)
    }
    fn snap(&self, x: &mut [f64]) {
        (**self).snap(x)
    }
}

/// Calls `problem.evaluate` and turns an evaluation of the wrong shape into a failure, so that
/// the algorithms can index objectives and margins without checks.
pub(crate) fn evaluate_checked<P: Problem + ?Sized>(problem: &P, x: &[f64]) -> Evaluation {
    let (no, nc) = (problem.n_objectives(), problem.n_constraints());
    let e = problem.evaluate(x);
    if e.objectives.len() != no || e.margins.len() != nc {
        let reason = format!(
            "evaluation has {} objectives and {} margins, the problem declares {no} and {nc}",
            e.objectives.len(),
            e.margins.len()
        );
        return Evaluation {
            wall_s: e.wall_s,
            ..Evaluation::failed(reason, no, nc)
        };
    }
    e
}

/// Checks that the bounds are finite and ordered.
pub(crate) fn validate_bounds(bounds: &[Bounds]) -> Result<()> {
    if bounds.is_empty() {
        return Err(OptimizeError::BadProblem("no design variables".into()));
    }
    for (i, b) in bounds.iter().enumerate() {
        if !(b.lower.is_finite() && b.upper.is_finite() && b.lower <= b.upper) {
            return Err(OptimizeError::BadProblem(format!(
                "bounds of variable {i} are [{}, {}]: need finite lower <= upper",
                b.lower, b.upper
            )));
        }
    }
    Ok(())
}

/// ε-constraint scalarisation of a multi-objective problem (Haimes et al. 1971): minimise
/// objective `objective` subject to `f_j(x) <= ε_j` for each `(j, ε_j)` in `limits`, on top of
/// the problem's own margins (appended after them as `ε_j − f_j`).
///
/// It is itself a single-objective [`Problem`], so [`sqp::minimize`] and
/// [`local::nelder_mead`] refine points of a Pareto front through it.
#[derive(Debug, Clone)]
pub struct EpsilonConstraint<P> {
    /// The multi-objective problem.
    pub problem: P,
    /// Index of the objective to minimise.
    pub objective: usize,
    /// `(objective index, upper limit)` pairs turned into constraints.
    pub limits: Vec<(usize, f64)>,
}

impl<P: Problem> EpsilonConstraint<P> {
    /// Minimise objective `objective` of `problem` with `f_j <= ε_j` for every `(j, ε_j)`.
    ///
    /// Errors if an index is not an objective of `problem`.
    pub fn new(problem: P, objective: usize, limits: Vec<(usize, f64)>) -> Result<Self> {
        let no = problem.n_objectives();
        if objective >= no || limits.iter().any(|&(j, _)| j >= no) {
            return Err(OptimizeError::BadSettings {
                field: "objective",
                reason: format!("objective index out of range: the problem has {no} objectives"),
            });
        }
        Ok(Self {
            problem,
            objective,
            limits,
        })
    }
}

impl<P: Problem> Problem for EpsilonConstraint<P> {
    fn bounds(&self) -> &[Bounds] {
        self.problem.bounds()
    }
    fn n_objectives(&self) -> usize {
        1
    }
    fn n_constraints(&self) -> usize {
        self.problem.n_constraints() + self.limits.len()
    }
    fn snap(&self, x: &mut [f64]) {
        self.problem.snap(x)
    }
    fn evaluate(&self, x: &[f64]) -> Evaluation {
        let e = evaluate_checked(&self.problem, x);
        let mut margins = e.margins;
        margins.extend(self.limits.iter().map(|&(j, eps)| eps - e.objectives[j]));
        Evaluation {
            objectives: vec![e.objectives[self.objective]],
            margins,
            status: e.status,
            wall_s: e.wall_s,
        }
    }
}

/// A problem on narrower bounds, e.g. with some variables fixed (`lower == upper`): the local
/// methods then move only the others. Evaluations are the inner problem's.
#[derive(Debug, Clone)]
pub struct Restricted<P> {
    /// The problem.
    pub problem: P,
    /// Bounds inside the problem's.
    pub bounds: Vec<Bounds>,
}

impl<P: Problem> Problem for Restricted<P> {
    fn bounds(&self) -> &[Bounds] {
        &self.bounds
    }
    fn n_objectives(&self) -> usize {
        self.problem.n_objectives()
    }
    fn n_constraints(&self) -> usize {
        self.problem.n_constraints()
    }
    fn evaluate(&self, x: &[f64]) -> Evaluation {
        self.problem.evaluate(x)
    }
    fn snap(&self, x: &mut [f64]) {
        self.problem.snap(x)
    }
}

/// Errors at the boundary of the optimization module: bad settings or problem data, and
/// archive I/O. Numerical outcomes (no convergence, infeasible) are statuses in the results.
#[derive(Debug, thiserror::Error)]
pub enum OptimizeError {
    /// A setting is outside its allowed range.
    #[error("invalid optimizer setting `{field}`: {reason}")]
    BadSettings {
        /// Name of the offending setting.
        field: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// The problem (bounds, dimensions, start point) is unusable.
    #[error("invalid optimization problem: {0}")]
    BadProblem(String),
    /// File-system error on an archive.
    #[error("archive {path}: {source}")]
    Io {
        /// File involved.
        path: PathBuf,
        /// Underlying error.
        source: std::io::Error,
    },
    /// CSV error on an archive.
    #[error("archive {path}: {source}")]
    Csv {
        /// File involved.
        path: PathBuf,
        /// Underlying error.
        source: csv::Error,
    },
    /// An archive's header is not the expected one.
    #[error("archive {path}: header does not match: expected [{}], found [{}] (written for another design space or pair of objectives: give another --out)", expected.join(","), found.join(","))]
    HeaderMismatch {
        /// File involved.
        path: PathBuf,
        /// Expected columns.
        expected: Vec<String>,
        /// Columns found in the file.
        found: Vec<String>,
    },
    /// A complete line of an archive could not be read.
    #[error("archive {path}, line {line}: {reason}")]
    Parse {
        /// File involved.
        path: PathBuf,
        /// 1-based line number.
        line: u64,
        /// What is wrong.
        reason: String,
    },
}

/// Result type of this module.
pub type Result<T> = std::result::Result<T, OptimizeError>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn violation_counts_negative_margins_and_failures() {
        let e = Evaluation::ok(vec![1.0], vec![0.5, -0.25, -1.0]);
        assert_eq!(e.violation(), 1.25);
        assert!(!e.is_feasible());
        assert!(Evaluation::ok(vec![1.0], vec![0.0]).is_feasible());
        assert_eq!(Evaluation::failed("x", 1, 1).violation(), f64::INFINITY);
        assert_eq!(
            Evaluation::ok(vec![f64::NAN], vec![1.0]).violation(),
            f64::INFINITY
        );
    }

    struct Two;
    impl Problem for Two {
        fn bounds(&self) -> &[Bounds] {
            &[Bounds {
                lower: 0.0,
                upper: 1.0,
            }]
        }
        fn n_objectives(&self) -> usize {
            2
        }
        fn n_constraints(&self) -> usize {
            1
        }
        fn evaluate(&self, x: &[f64]) -> Evaluation {
            Evaluation::ok(vec![x[0], 1.0 - x[0]], vec![x[0] - 0.1])
        }
    }

    #[test]
    fn epsilon_constraint_appends_limits() {
        let p = EpsilonConstraint::new(Two, 0, vec![(1, 0.25)]).unwrap();
        let e = p.evaluate(&[0.5]);
        assert_eq!(e.objectives, vec![0.5]);
        assert_eq!(e.margins, vec![0.4, -0.25]);
        assert!(EpsilonConstraint::new(Two, 2, vec![]).is_err());
        assert!(EpsilonConstraint::new(Two, 0, vec![(5, 0.0)]).is_err());
    }

    #[test]
    fn wrong_shape_is_a_failure() {
        struct Bad;
        impl Problem for Bad {
            fn bounds(&self) -> &[Bounds] {
                &[Bounds {
                    lower: 0.0,
                    upper: 1.0,
                }]
            }
            fn n_objectives(&self) -> usize {
                2
            }
            fn n_constraints(&self) -> usize {
                0
            }
            fn evaluate(&self, _x: &[f64]) -> Evaluation {
                Evaluation::ok(vec![1.0], vec![])
            }
        }
        let e = evaluate_checked(&Bad, &[0.0]);
        assert!(!e.is_ok());
        assert_eq!(e.objectives.len(), 2);
    }

    #[test]
    fn bounds_validation() {
        assert!(validate_bounds(&[Bounds::new(0.0, 1.0)]).is_ok());
        assert!(validate_bounds(&[Bounds::new(1.0, 0.0)]).is_err());
        assert!(validate_bounds(&[Bounds::new(0.0, f64::INFINITY)]).is_err());
        assert!(validate_bounds(&[]).is_err());
    }
}
