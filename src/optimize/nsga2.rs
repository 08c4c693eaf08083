//! NSGA-II (Deb, Pratap, Agarwal & Meyarivan 2002, "A fast and elitist multiobjective genetic
//! algorithm: NSGA-II", IEEE TEC 6(2)) for box-bounded real variables with constraints.
//!
//! - Variation: simulated binary crossover (SBX, Deb & Agrawal 1995) and polynomial mutation
//!   (Deb & Goyal 1996), both in the bounded form of Deb's reference C implementation.
//! - Selection: binary tournament on the crowded comparison (rank, then crowding distance);
//!   elitist survival from parents ∪ offspring by fast non-dominated sort and crowding.
//! - Constraints: Deb's constrained domination ([`pareto::constrained_dominates`]); a failed
//!   evaluation has infinite violation.
//!
//! Determinism: every random number is drawn on the calling thread from a `ChaCha8Rng` seeded
//! with [`Nsga2Settings::seed`]; only the evaluations of a generation run in parallel (rayon),
//! and they are collected in index order, so a seed gives bit-identical results for any thread
//! count. Designs already evaluated in the current population, or repeated within a batch, are
//! not evaluated again.

use std::collections::HashMap;
use std::ops::ControlFlow;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::pareto::{self, constrained_dominates};
use super::{evaluate_checked, validate_bounds, Bounds, Evaluation, OptimizeError, Point};
use super::{Problem, Result};

/// NSGA-II settings. Defaults follow Deb 2002 (η_c = η_m = 20, p_c = 0.9, p_m = 1/n).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Nsga2Settings {
    /// Population size (and offspring per generation), >= 4. Default 100.
    pub population: usize,
    /// Number of generations after the initial population. Default 100.
    pub generations: usize,
    /// Optional cap on problem evaluations: the run stops before a generation that could
    /// exceed it (>= `population`). Default none.
    pub max_evaluations: Option<usize>,
    /// Probability that a pair of parents is crossed, in [0, 1]. Default 0.9.
    pub crossover_probability: f64,
    /// SBX distribution index η_c > 0 (larger: children nearer the parents). Default 20.
    pub crossover_eta: f64,
    /// Per-variable mutation probability in [0, 1]; `None` means 1/n. Default none.
    pub mutation_probability: Option<f64>,
    /// Polynomial-mutation distribution index η_m > 0. Default 20.
    pub mutation_eta: f64,
    /// Seed of the random stream. Default 0.
    pub seed: u64,
    /// Designs placed first in the initial population (e.g. a design of experiments or a
    /// previous front), clamped to the bounds; the rest is drawn uniformly. Default empty.
    pub initial_designs: Vec<Vec<f64>>,
}

impl Default for Nsga2Settings {
    fn default() -> Self {
        Self {
            population: 100,
            generations: 100,
            max_evaluations: None,
            crossover_probability: 0.9,
            crossover_eta: 20.0,
            mutation_probability: None,
            mutation_eta: 20.0,
            seed: 0,
            initial_designs: Vec::new(),
        }
    }
}

impl Nsga2Settings {
    /// Checks every setting against a problem of `n_variables` variables.
    pub fn validate(&self, n_variables: usize) -> Result<()> {
        let bad = |field, reason: String| Err(OptimizeError::BadSettings { field, reason });
        if self.population < 4 {
            return bad("population", format!("{} < 4", self.population));
        }
        if let Some(m) = self.max_evaluations {
            if m < self.population {
                return bad(
                    "max_evaluations",
                    format!("{m} is below the population {}", self.population),
                );
            }
        }
        if !(0.0..=1.0).contains(&self.crossover_probability) {
            return bad(
                "crossover_probability",
                format!("{} not in [0, 1]", self.crossover_probability),
            );
        }
        if let Some(p) = self.mutation_probability {
            if !(0.0..=1.0).contains(&p) {
                return bad("mutation_probability", format!("{p} not in [0, 1]"));
            }
        }
        if !(self.crossover_eta > 0.0 && self.crossover_eta.is_finite()) {
            return bad(
                "crossover_eta",
                format!("{} must be > 0", self.crossover_eta),
            );
        }
        if !(self.mutation_eta > 0.0 && self.mutation_eta.is_finite()) {
            return bad("mutation_eta", format!("{} must be > 0", self.mutation_eta));
        }
        if self.initial_designs.len() > self.population {
            return bad(
                "initial_designs",
                format!(
                    "{} designs exceed the population {}",
                    self.initial_designs.len(),
                    self.population
                ),
            );
        }
        if let Some(d) = self
            .initial_designs
            .iter()
            .find(|d| d.len() != n_variables || d.iter().any(|v| !v.is_finite()))
        {
            return bad(
                "initial_designs",
                format!("design {d:?} is not {n_variables} finite values"),
            );
        }
        Ok(())
    }

    /// Evaluations the run plans to make at most: the initial population plus one population
    /// per generation, capped by `max_evaluations` (for a progress bar).
    pub fn planned_evaluations(&self) -> usize {
        let full = self.population * (self.generations + 1);
        let gens_in_budget = self
            .max_evaluations
            .map_or(full, |m| m / self.population * self.population);
        full.min(gens_in_budget)
    }
}

/// Progress report handed to the observer after the initial population and after every
/// generation.
#[derive(Debug, Clone, Copy)]
pub struct Progress<'a> {
    /// Generations completed (0 after the initial population).
    pub generation: usize,
    /// Problem evaluations made so far.
    pub evaluations: usize,
    /// Evaluations planned ([`Nsga2Settings::planned_evaluations`]).
    pub planned_evaluations: usize,
    /// Feasible members of the current population.
    pub feasible: usize,
    /// Per objective, the smallest value over all feasible evaluations so far (infinite while
    /// there is none).
    pub best: &'a [f64],
}

/// Why a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Nsga2Termination {
    /// All generations done.
    Generations,
    /// The next generation would exceed [`Nsga2Settings::max_evaluations`].
    MaxEvaluations,
    /// The observer asked to stop.
    Observer,
}

/// Result of an NSGA-II run.
#[derive(Debug, Clone, PartialEq)]
pub struct Nsga2Result {
    /// Final population, ordered by rank then by survival order.
    pub population: Vec<Point>,
    /// Non-domination rank (0 = first front) of each member of `population`.
    pub rank: Vec<usize>,
    /// Feasible non-dominated subset of the final population, duplicates removed.
    pub front: Vec<Point>,
    /// Problem evaluations made.
    pub evaluations: usize,
    /// Generations completed.
    pub generations: usize,
    /// Why the run ended.
    pub termination: Nsga2Termination,
}

/// Runs NSGA-II on `problem`.
pub fn nsga2<P: Problem + ?Sized>(problem: &P, settings: &Nsga2Settings) -> Result<Nsga2Result> {
    nsga2_with_observer(problem, settings, |_| ControlFlow::Continue(()))
}

/// Runs NSGA-II, calling `observer` after the initial population and after each generation; it
/// may return [`ControlFlow::Break`] to stop the run (the result is then that of the last
/// completed generation).
pub fn nsga2_with_observer<P, F>(
    problem: &P,
    settings: &Nsga2Settings,
    mut observer: F,
) -> Result<Nsga2Result>
where
    P: Problem + ?Sized,
    F: FnMut(&Progress) -> ControlFlow<()>,
{
    let bounds = problem.bounds();
    validate_bounds(bounds)?;
    let n = bounds.len();
    settings.validate(n)?;
    let n_pop = settings.population;
    let n_obj = problem.n_objectives();
    let p_mut = settings.mutation_probability.unwrap_or(1.0 / n as f64);
    let planned = settings.planned_evaluations();
    let mut rng = ChaCha8Rng::seed_from_u64(settings.seed);

    // Initial population: the caller's designs, then uniform samples.
    let mut designs: Vec<Vec<f64>> = settings
        .initial_designs
        .iter()
        .map(|d| d.iter().zip(bounds).map(|(&v, b)| b.clamp(v)).collect())
        .collect();
    while designs.len() < n_pop {
        designs.push(
            bounds
                .iter()
                .map(|b| b.lower + rng.random::<f64>() * b.span())
                .collect(),
        );
    }
    for d in &mut designs {
        problem.snap(d);
    }
    let mut best = vec![f64::INFINITY; n_obj];
    let (evals, made) = evaluate_batch(problem, &designs, &HashMap::new());
    let mut evaluations = made;
    let mut population: Vec<Point> = designs
        .into_iter()
        .zip(evals)
        .map(|(x, evaluation)| Point { x, evaluation })
        .collect();
    update_best(&mut best, &population);
    let (mut rank, mut crowding) = rank_and_crowding(&population);

    let mut generation = 0;
    let mut termination = Nsga2Termination::Generations;
    fn report<'b>(
        generation: usize,
        evaluations: usize,
        planned_evaluations: usize,
        population: &[Point],
        best: &'b [f64],
    ) -> Progress<'b> {
        Progress {
            generation,
            evaluations,
            planned_evaluations,
            feasible: population
                .iter()
                .filter(|p| p.evaluation.is_feasible())
                .count(),
            best,
        }
    }
    if observer(&report(0, evaluations, planned, &population, &best)).is_break() {
        termination = Nsga2Termination::Observer;
    }

    while termination == Nsga2Termination::Generations && generation < settings.generations {
        if settings
            .max_evaluations
            .is_some_and(|m| evaluations + n_pop > m)
        {
            termination = Nsga2Termination::MaxEvaluations;
            break;
        }
        // Variation.
        let mut children = Vec::with_capacity(n_pop + 1);
        while children.len() < n_pop {
            let a = tournament(&mut rng, &rank, &crowding);
            let b = tournament(&mut rng, &rank, &crowding);
            let (mut c1, mut c2) = if rng.random::<f64>() < settings.crossover_probability {
                sbx(
                    &mut rng,
                    &population[a].x,
                    &population[b].x,
                    bounds,
                    settings.crossover_eta,
                )
            } else {
                (population[a].x.clone(), population[b].x.clone())
            };
            polynomial_mutation(&mut rng, &mut c1, bounds, p_mut, settings.mutation_eta);
            polynomial_mutation(&mut rng, &mut c2, bounds, p_mut, settings.mutation_eta);
            problem.snap(&mut c1);
            problem.snap(&mut c2);
            children.push(c1);
            children.push(c2);
        }
        children.truncate(n_pop);

        // Evaluation (parallel, in index order); designs known from the parents are reused.
        let known: HashMap<Vec<u64>, &Evaluation> = population
            .iter()
            .map(|p| (bits(&p.x), &p.evaluation))
            .collect();
        let (evals, made) = evaluate_batch(problem, &children, &known);
        drop(known);
        evaluations += made;
        let offspring: Vec<Point> = children
            .into_iter()
            .zip(evals)
            .map(|(x, evaluation)| Point { x, evaluation })
            .collect();
        update_best(&mut best, &offspring);

        // Elitist survival from parents ∪ offspring.
        let mut combined = population;
        combined.extend(offspring);
        let (next, next_rank, next_crowding) = survivors(combined, n_pop);
        population = next;
        rank = next_rank;
        crowding = next_crowding;
        generation += 1;

        if observer(&report(
            generation,
            evaluations,
            planned,
            &population,
            &best,
        ))
        .is_break()
        {
            termination = Nsga2Termination::Observer;
        }
    }

    let front = pareto::non_dominated(&population);
    Ok(Nsga2Result {
        population,
        rank,
        front,
        evaluations,
        generations: generation,
        termination,
    })
}

/// Exact bit patterns of a design, the key for reusing evaluations.
fn bits(x: &[f64]) -> Vec<u64> {
    x.iter().map(|v| v.to_bits()).collect()
}

/// Evaluates `designs` in parallel, each distinct design once and none that is in `known`.
/// Returns the evaluations in the order of `designs` and the number of problem calls.
fn evaluate_batch<P: Problem + ?Sized>(
    problem: &P,
    designs: &[Vec<f64>],
    known: &HashMap<Vec<u64>, &Evaluation>,
) -> (Vec<Evaluation>, usize) {
    enum Source<'a> {
        Known(&'a Evaluation),
        New(usize),
    }
    // One slot per distinct new design, holding the index of its first occurrence.
    let mut slot_of: HashMap<Vec<u64>, usize> = HashMap::new();
    let mut to_run: Vec<usize> = Vec::new();
    let sources: Vec<Source> = designs
        .iter()
        .enumerate()
        .map(|(i, x)| {
            let key = bits(x);
            if let Some(e) = known.get(&key) {
                return Source::Known(e);
            }
            Source::New(*slot_of.entry(key).or_insert_with(|| {
                to_run.push(i);
                to_run.len() - 1
            }))
        })
        .collect();
    let fresh: Vec<Evaluation> = to_run
        .par_iter()
        .map(|&i| evaluate_checked(problem, &designs[i]))
        .collect();
    let evals = sources
        .iter()
        .map(|s| match s {
            Source::Known(e) => (*e).clone(),
            Source::New(k) => fresh[*k].clone(),
        })
        .collect();
    (evals, fresh.len())
}

fn update_best(best: &mut [f64], points: &[Point]) {
    for p in points.iter().filter(|p| p.evaluation.is_feasible()) {
        for (b, &v) in best.iter_mut().zip(&p.evaluation.objectives) {
            *b = b.min(v);
        }
    }
}

/// Crowding distance of one front; only a feasible front has meaningful objectives to spread
/// (an infeasible front is a set of equal violations and gets zeros).
fn front_crowding(points: &[Point], front: &[usize]) -> Vec<f64> {
    if front.iter().all(|&i| points[i].evaluation.is_feasible()) {
        let objs: Vec<&[f64]> = front
            .iter()
            .map(|&i| points[i].evaluation.objectives.as_slice())
            .collect();
        pareto::crowding_distance(&objs)
    } else {
        vec![0.0; front.len()]
    }
}

fn rank_and_crowding(points: &[Point]) -> (Vec<usize>, Vec<f64>) {
    let fronts = pareto::non_dominated_sort(points.len(), |i, j| {
        constrained_dominates(&points[i].evaluation, &points[j].evaluation)
    });
    let mut rank = vec![0; points.len()];
    let mut crowding = vec![0.0; points.len()];
    for (r, front) in fronts.iter().enumerate() {
        for (&i, d) in front.iter().zip(front_crowding(points, front)) {
            rank[i] = r;
            crowding[i] = d;
        }
    }
    (rank, crowding)
}

/// Deb 2002 §III-C: fill the next population front by front; the front that does not fit is
/// truncated by decreasing crowding distance (ties by index). Crowding is that of the front in
/// the combined set, as in the paper.
fn survivors(combined: Vec<Point>, n_pop: usize) -> (Vec<Point>, Vec<usize>, Vec<f64>) {
    let fronts = pareto::non_dominated_sort(combined.len(), |i, j| {
        constrained_dominates(&combined[i].evaluation, &combined[j].evaluation)
    });
    let mut chosen: Vec<(usize, usize, f64)> = Vec::with_capacity(n_pop);
    for (r, front) in fronts.iter().enumerate() {
        if chosen.len() == n_pop {
            break;
        }
        let d = front_crowding(&combined, front);
        let mut order: Vec<usize> = (0..front.len()).collect();
        if chosen.len() + front.len() > n_pop {
            order.sort_by(|&a, &b| d[b].total_cmp(&d[a]).then(a.cmp(&b)));
            order.truncate(n_pop - chosen.len());
        }
        chosen.extend(order.into_iter().map(|k| (front[k], r, d[k])));
    }
    let mut slots: Vec<Option<Point>> = combined.into_iter().map(Some).collect();
    let mut population = Vec::with_capacity(n_pop);
    let mut rank = Vec::with_capacity(n_pop);
    let mut crowding = Vec::with_capacity(n_pop);
    for (i, r, d) in chosen {
        population.push(slots[i].take().expect("each survivor is chosen once"));
        rank.push(r);
        crowding.push(d);
    }
    (population, rank, crowding)
}

/// Binary tournament on the crowded comparison: lower rank wins, then larger crowding distance;
/// a full tie goes to the first drawn.
fn tournament(rng: &mut ChaCha8Rng, rank: &[usize], crowding: &[f64]) -> usize {
    let a = rng.random_range(0..rank.len());
    let b = rng.random_range(0..rank.len());
    if rank[b] < rank[a] || (rank[b] == rank[a] && crowding[b] > crowding[a]) {
        b
    } else {
        a
    }
}

/// Bounded SBX (Deb & Agrawal 1995, as in Deb's NSGA-II C code): each variable is crossed with
/// probability 1/2; the spread factor's distribution is truncated so children stay in bounds.
fn sbx(
    rng: &mut ChaCha8Rng,
    p1: &[f64],
    p2: &[f64],
    bounds: &[Bounds],
    eta: f64,
) -> (Vec<f64>, Vec<f64>) {
    let mut c1 = p1.to_vec();
    let mut c2 = p2.to_vec();
    for (k, b) in bounds.iter().enumerate() {
        if rng.random::<f64>() > 0.5 {
            continue;
        }
        let (x1, x2) = (p1[k], p2[k]);
        if (x1 - x2).abs() <= 1e-14 * b.span().max(f64::MIN_POSITIVE) {
            continue;
        }
        let (y1, y2) = (x1.min(x2), x1.max(x2));
        let u = rng.random::<f64>();
        let betaq = |beta: f64| {
            let alpha = 2.0 - beta.powf(-(eta + 1.0));
            if u <= 1.0 / alpha {
                (u * alpha).powf(1.0 / (eta + 1.0))
            } else {
                (1.0 / (2.0 - u * alpha)).powf(1.0 / (eta + 1.0))
            }
        };
        let bq1 = betaq(1.0 + 2.0 * (y1 - b.lower) / (y2 - y1));
        let bq2 = betaq(1.0 + 2.0 * (b.upper - y2) / (y2 - y1));
        let ch1 = b.clamp(0.5 * ((y1 + y2) - bq1 * (y2 - y1)));
        let ch2 = b.clamp(0.5 * ((y1 + y2) + bq2 * (y2 - y1)));
        if rng.random::<f64>() <= 0.5 {
            c1[k] = ch2;
            c2[k] = ch1;
        } else {
            c1[k] = ch1;
            c2[k] = ch2;
        }
    }
    (c1, c2)
}

/// Bounded polynomial mutation (Deb & Goyal 1996, as in Deb's NSGA-II C code).
fn polynomial_mutation(rng: &mut ChaCha8Rng, x: &mut [f64], bounds: &[Bounds], p: f64, eta: f64) {
    for (v, b) in x.iter_mut().zip(bounds) {
        if rng.random::<f64>() >= p {
            continue;
        }
        let span = b.span();
        if span <= 0.0 {
            continue;
        }
        let d1 = (*v - b.lower) / span;
        let d2 = (b.upper - *v) / span;
        let u = rng.random::<f64>();
        let pow = 1.0 / (eta + 1.0);
        let dq = if u <= 0.5 {
            let val = 2.0 * u + (1.0 - 2.0 * u) * (1.0 - d1).powf(eta + 1.0);
            val.powf(pow) - 1.0
        } else {
            let val = 2.0 * (1.0 - u) + 2.0 * (u - 0.5) * (1.0 - d2).powf(eta + 1.0);
            1.0 - val.powf(pow)
        };
        *v = b.clamp(*v + dq * span);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};

    /// Schaffer's problem: f = (x², (x − 2)²), front x ∈ [0, 2]; `x > 3` fails.
    struct Schaffer {
        bounds: Vec<Bounds>,
        calls: AtomicUsize,
    }
    impl Problem for Schaffer {
        fn bounds(&self) -> &[Bounds] {
            &self.bounds
        }
        fn n_objectives(&self) -> usize {
            2
        }
        fn n_constraints(&self) -> usize {
            0
        }
        fn evaluate(&self, x: &[f64]) -> Evaluation {
            self.calls.fetch_add(1, Ordering::Relaxed);
            if x[0] > 3.0 {
                return Evaluation::failed("out of model range", 2, 0);
            }
            Evaluation::ok(vec![x[0] * x[0], (x[0] - 2.0).powi(2)], vec![])
        }
    }

    fn schaffer() -> Schaffer {
        Schaffer {
            bounds: vec![Bounds::new(-10.0, 10.0)],
            calls: AtomicUsize::new(0),
        }
    }

    #[test]
    fn schaffer_front_inside_zero_two_and_failures_survive() {
        let p = schaffer();
        let s = Nsga2Settings {
            population: 40,
            generations: 40,
            ..Default::default()
        };
        let r = nsga2(&p, &s).unwrap();
        assert_eq!(r.termination, Nsga2Termination::Generations);
        assert_eq!(r.generations, 40);
        assert_eq!(r.evaluations, p.calls.load(Ordering::Relaxed));
        assert!(r.evaluations <= s.planned_evaluations());
        assert!(r.front.len() >= 20, "front of {}", r.front.len());
        for q in &r.front {
            // Within 1 % of the span of the true Pareto set [0, 2] after 1640 evaluations.
            assert!((-0.02..=2.02).contains(&q.x[0]), "{:?}", q.x);
        }
    }

    /// A mixed problem: `x[0]` an integer level in [0, 4] (rounded by `snap`), `x[1]` real.
    /// f = ((x₀ − 2)² + x₁², (x₀ − 2)² + (x₁ − 1)²): the front is x₀ = 2, x₁ ∈ [0, 1].
    struct Mixed {
        bounds: Vec<Bounds>,
        seen: std::sync::Mutex<Vec<Vec<f64>>>,
    }
    impl Problem for Mixed {
        fn bounds(&self) -> &[Bounds] {
            &self.bounds
        }
        fn n_objectives(&self) -> usize {
            2
        }
        fn n_constraints(&self) -> usize {
            0
        }
        fn snap(&self, x: &mut [f64]) {
            x[0] = x[0].round();
        }
        fn evaluate(&self, x: &[f64]) -> Evaluation {
            self.seen.lock().unwrap().push(x.to_vec());
            let d = (x[0] - 2.0).powi(2);
            Evaluation::ok(vec![d + x[1] * x[1], d + (x[1] - 1.0).powi(2)], vec![])
        }
    }

    #[test]
    fn discrete_variables_are_snapped_before_evaluation() {
        let p = Mixed {
            bounds: vec![Bounds::new(0.0, 4.0), Bounds::new(-3.0, 3.0)],
            seen: Default::default(),
        };
        let s = Nsga2Settings {
            population: 20,
            generations: 15,
            ..Default::default()
        };
        let r = nsga2(&p, &s).unwrap();
        let seen = p.seen.lock().unwrap();
        assert!(seen.iter().all(|x| x[0].fract() == 0.0), "unsnapped design");
        // Snapped duplicates are one design: no design evaluated twice.
        let mut keys: Vec<Vec<u64>> = seen.iter().map(|x| bits(x)).collect();
        keys.sort();
        keys.dedup();
        assert_eq!(keys.len(), seen.len());
        assert!(r.front.iter().all(|q| q.x[0] == 2.0), "front off x0 = 2");
        assert!(r.front.len() >= 10);
    }

    #[test]
    fn budget_and_observer_stop() {
        let p = schaffer();
        let s = Nsga2Settings {
            population: 20,
            generations: 100,
            max_evaluations: Some(70),
            ..Default::default()
        };
        let mut seen = Vec::new();
        let r = nsga2_with_observer(&p, &s, |pr| {
            seen.push((pr.generation, pr.evaluations));
            ControlFlow::Continue(())
        })
        .unwrap();
        assert_eq!(r.termination, Nsga2Termination::MaxEvaluations);
        assert!(r.evaluations <= 70);
        assert_eq!(seen.len(), r.generations + 1);
        assert_eq!(s.planned_evaluations(), 60);

        let r = nsga2_with_observer(&p, &s, |pr| {
            if pr.generation == 1 {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        })
        .unwrap();
        assert_eq!(r.termination, Nsga2Termination::Observer);
        assert_eq!(r.generations, 1);
    }

    #[test]
    fn settings_are_validated() {
        let p = schaffer();
        for s in [
            Nsga2Settings {
                population: 2,
                ..Default::default()
            },
            Nsga2Settings {
                crossover_probability: 1.5,
                ..Default::default()
            },
            Nsga2Settings {
                mutation_eta: 0.0,
                ..Default::default()
            },
            Nsga2Settings {
                initial_designs: vec![vec![0.0, 1.0]],
                ..Default::default()
            },
        ] {
            assert!(matches!(
                nsga2(&p, &s),
                Err(OptimizeError::BadSettings { .. })
            ));
        }
    }

    #[test]
    fn variation_stays_in_bounds_and_spreads() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let bounds = [Bounds::new(0.0, 1.0), Bounds::new(-5.0, 5.0)];
        let mut moved = 0;
        for _ in 0..2000 {
            let (mut a, mut b) = sbx(&mut rng, &[0.01, -4.9], &[0.99, 4.9], &bounds, 2.0);
            polynomial_mutation(&mut rng, &mut a, &bounds, 1.0, 5.0);
            polynomial_mutation(&mut rng, &mut b, &bounds, 1.0, 5.0);
            for c in [&a, &b] {
                assert!(c.iter().zip(&bounds).all(|(&v, bd)| bd.contains(v)));
            }
            moved += usize::from(a[0] != 0.01 && a[0] != 0.99);
        }
        assert!(moved > 1000);
    }

    #[test]
    fn batch_evaluates_each_new_design_once() {
        let p = schaffer();
        let designs = vec![vec![1.0], vec![2.0], vec![1.0], vec![0.5]];
        let e05 = Evaluation::ok(vec![0.25, 2.25], vec![]);
        let known: HashMap<Vec<u64>, &Evaluation> = [(bits(&[0.5]), &e05)].into_iter().collect();
        let (evals, made) = evaluate_batch(&p, &designs, &known);
        assert_eq!(made, 2);
        assert_eq!(p.calls.load(Ordering::Relaxed), 2);
        assert_eq!(evals[0], evals[2]);
        assert_eq!(evals[1].objectives, vec![4.0, 0.0]);
        assert_eq!(evals[3], e05);
    }
}
