//! The generic optimizers against problems with known answers: ZDT1 and Binh–Korn fronts
//! (NSGA-II, hypervolume), Hock–Schittkowski 71 (SQP), Rosenbrock on a disk (Nelder–Mead),
//! plus the archive's resume, truncation and merge guarantees and thread-count determinism.

use std::collections::HashSet;
use std::fs;
use std::ops::ControlFlow;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};

use lubeopt::optimize::archive::{self, Archive, ArchiveLayout, ArchiveWarning, Archived, Record};
use lubeopt::optimize::local::{nelder_mead, NelderMeadSettings};
use lubeopt::optimize::nsga2::{
    nsga2, nsga2_with_observer, Nsga2Result, Nsga2Settings, Nsga2Termination,
};
use lubeopt::optimize::pareto::{dominates, hypervolume_2d};
use lubeopt::optimize::sqp::{
    epsilon_constraint, minimize, FiniteDifference, SqpSettings, SqpStatus,
};
use lubeopt::optimize::{doe, Bounds, Evaluation, OptimizeError, Point, Problem};

fn scratch(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("optimize-{name}"));
    let _ = fs::remove_dir_all(&d);
    fs::create_dir_all(&d).unwrap();
    d
}

// ---------------------------------------------------------------- problems

/// ZDT1 (Zitzler, Deb & Thiele 2000): f1 = x1, f2 = g (1 − √(f1/g)), g = 1 + 9 Σ_{i>1} x_i/(n−1).
/// Pareto front: g = 1, f2 = 1 − √f1, f1 ∈ [0, 1].
struct Zdt1 {
    bounds: Vec<Bounds>,
}

impl Zdt1 {
    fn new(n: usize) -> Self {
        Self {
            bounds: vec![Bounds::new(0.0, 1.0); n],
        }
    }
}

impl Problem for Zdt1 {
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
        let n = x.len() as f64;
        let g = 1.0 + 9.0 * x[1..].iter().sum::<f64>() / (n - 1.0);
        Evaluation::ok(vec![x[0], g * (1.0 - (x[0] / g).sqrt())], vec![])
    }
}

/// Binh & Korn (1997): f1 = 4x² + 4y², f2 = (x−5)² + (y−5)², subject to (x−5)² + y² ≤ 25 and
/// (x−8)² + (y+3)² ≥ 7.7, x ∈ [0, 5], y ∈ [0, 3]. Pareto set: x = y ∈ [0, 3], then y = 3,
/// x ∈ [3, 5]; neither constraint is active on it.
struct BinhKorn {
    bounds: Vec<Bounds>,
}

impl BinhKorn {
    fn new() -> Self {
        Self {
            bounds: vec![Bounds::new(0.0, 5.0), Bounds::new(0.0, 3.0)],
        }
    }
}

fn binh_korn(x: f64, y: f64) -> ([f64; 2], [f64; 2]) {
    (
        [
            4.0 * x * x + 4.0 * y * y,
            (x - 5.0).powi(2) + (y - 5.0).powi(2),
        ],
        // Margins scaled to O(1) so that the total violation weighs them alike.
        [
            (25.0 - (x - 5.0).powi(2) - y * y) / 25.0,
            ((x - 8.0).powi(2) + (y + 3.0).powi(2) - 7.7) / 7.7,
        ],
    )
}

impl Problem for BinhKorn {
    fn bounds(&self) -> &[Bounds] {
        &self.bounds
    }
    fn n_objectives(&self) -> usize {
        2
    }
    fn n_constraints(&self) -> usize {
        2
    }
    fn evaluate(&self, x: &[f64]) -> Evaluation {
        let (f, g) = binh_korn(x[0], x[1]);
        Evaluation::ok(f.to_vec(), g.to_vec())
    }
}

/// Binh–Korn front value f1*(ε) = min f1 subject to f2 ≤ ε, from the Pareto set above.
fn binh_korn_front_f1(eps: f64) -> f64 {
    if eps >= 8.0 {
        let t = 5.0 - (eps / 2.0).sqrt(); // on x = y = t: f2 = 2 (t − 5)²
        8.0 * t * t
    } else {
        let x = 5.0 - (eps - 4.0).sqrt(); // on y = 3: f2 = (x − 5)² + 4
        4.0 * x * x + 36.0
    }
}

/// Hock & Schittkowski (1981) problem 71: min x1 x4 (x1 + x2 + x3) + x3 subject to
/// x1 x2 x3 x4 ≥ 25, Σ x_i² = 40 (as two inequalities), 1 ≤ x_i ≤ 5.
struct Hs71 {
    bounds: Vec<Bounds>,
}

impl Problem for Hs71 {
    fn bounds(&self) -> &[Bounds] {
        &self.bounds
    }
    fn n_objectives(&self) -> usize {
        1
    }
    fn n_constraints(&self) -> usize {
        3
    }
    fn evaluate(&self, x: &[f64]) -> Evaluation {
        let f = x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2];
        let prod = x[0] * x[1] * x[2] * x[3];
        let sq: f64 = x.iter().map(|v| v * v).sum();
        Evaluation::ok(vec![f], vec![prod - 25.0, sq - 40.0, 40.0 - sq])
    }
}

/// Rosenbrock's function on the unit disk: min (1 − x)² + 100 (y − x²)² s.t. x² + y² ≤ 1.
struct RosenbrockDisk {
    bounds: Vec<Bounds>,
}

fn rosenbrock(x: f64, y: f64) -> f64 {
    (1.0 - x).powi(2) + 100.0 * (y - x * x).powi(2)
}

impl Problem for RosenbrockDisk {
    fn bounds(&self) -> &[Bounds] {
        &self.bounds
    }
    fn n_objectives(&self) -> usize {
        1
    }
    fn n_constraints(&self) -> usize {
        1
    }
    fn evaluate(&self, x: &[f64]) -> Evaluation {
        Evaluation::ok(
            vec![rosenbrock(x[0], x[1])],
            vec![1.0 - x[0] * x[0] - x[1] * x[1]],
        )
    }
}

/// Wraps a problem, counts completed calls and panics ("the process dies") once `die_after`
/// calls have started.
struct Mortal<P> {
    inner: P,
    started: AtomicUsize,
    completed: AtomicUsize,
    die_after: Option<usize>,
}

impl<P> Mortal<P> {
    fn new(inner: P, die_after: Option<usize>) -> Self {
        Self {
            inner,
            started: AtomicUsize::new(0),
            completed: AtomicUsize::new(0),
            die_after,
        }
    }
}

impl<P: Problem> Problem for Mortal<P> {
    fn bounds(&self) -> &[Bounds] {
        self.inner.bounds()
    }
    fn n_objectives(&self) -> usize {
        self.inner.n_objectives()
    }
    fn n_constraints(&self) -> usize {
        self.inner.n_constraints()
    }
    fn evaluate(&self, x: &[f64]) -> Evaluation {
        let k = self.started.fetch_add(1, Ordering::SeqCst);
        if self.die_after.is_some_and(|n| k >= n) {
            panic!("simulated kill after {k} evaluations");
        }
        let e = self.inner.evaluate(x);
        self.completed.fetch_add(1, Ordering::SeqCst);
        e
    }
}

// ---------------------------------------------------------------- helpers

/// Keeps the expected "simulated kill" panics out of the test output; other panics still print.
fn quiet_simulated_kills() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let default = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            let msg = info
                .payload()
                .downcast_ref::<String>()
                .map(String::as_str)
                .unwrap_or("");
            if !msg.starts_with("simulated kill") {
                default(info);
            }
        }));
    });
}

fn front_objectives(points: &[Point]) -> Vec<Vec<f64>> {
    points
        .iter()
        .map(|p| p.evaluation.objectives.clone())
        .collect()
}

/// Bitwise key of a point (wall time excluded: it is measured, not computed).
fn point_key(p: &Point) -> (Vec<u64>, Vec<u64>, Vec<u64>, String) {
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    (
        bits(&p.x),
        bits(&p.evaluation.objectives),
        bits(&p.evaluation.margins),
        format!("{:?}", p.evaluation.status),
    )
}

fn assert_same_run(a: &Nsga2Result, b: &Nsga2Result) {
    assert_eq!(a.evaluations, b.evaluations, "evaluation counts differ");
    assert_eq!(a.generations, b.generations);
    assert_eq!(a.rank, b.rank);
    let ka: Vec<_> = a.population.iter().map(point_key).collect();
    let kb: Vec<_> = b.population.iter().map(point_key).collect();
    assert!(ka == kb, "final populations differ");
    let fa: Vec<_> = a.front.iter().map(point_key).collect();
    let fb: Vec<_> = b.front.iter().map(point_key).collect();
    assert!(fa == fb, "fronts differ");
}

// ---------------------------------------------------------------- NSGA-II

#[test]
fn zdt1_hypervolume_within_2_percent_of_true_front() {
    let problem = Zdt1::new(30);
    let settings = Nsga2Settings {
        population: 100,
        generations: 250,
        seed: 1,
        ..Default::default()
    };
    let r = nsga2(&problem, &settings).unwrap();
    // True front f2 = 1 − √f1 on [0, 1] with reference (1.1, 1.1):
    // ∫0¹ (1.1 − (1 − √f1)) df1 + (1.1 − 1)·1.1 = 0.1 + 2/3 + 0.11.
    let true_hv = 0.1 + 2.0 / 3.0 + 0.11;
    let hv = hypervolume_2d(&front_objectives(&r.front), [1.1, 1.1]);
    let fraction = hv / true_hv;
    println!(
        "ZDT1 n=30: {} front points, {} evaluations, HV = {hv:.6} = {:.4} % of {true_hv:.6}",
        r.front.len(),
        r.evaluations,
        100.0 * fraction
    );
    // 2 %: a set of 100 points on the exact front already misses ≈ 0.6 % (the triangles between
    // neighbours), and 25 000 evaluations of NSGA-II on 30 variables leave g slightly above 1;
    // Deb 2002 reports convergence metrics of that order for this budget.
    assert!(fraction > 0.98, "HV fraction {fraction}");
    assert!(hv <= true_hv + 1e-12, "cannot beat the true front");
    for p in &r.front {
        let f = &p.evaluation.objectives;
        assert!(
            f[1] >= 1.0 - f[0].sqrt() - 1e-12,
            "point below the true front: {f:?}"
        );
    }
}

#[test]
fn binh_korn_front_feasible_non_dominated_and_near_reference() {
    let problem = BinhKorn::new();
    let settings = Nsga2Settings {
        population: 100,
        generations: 200,
        seed: 3,
        ..Default::default()
    };
    let r = nsga2(&problem, &settings).unwrap();
    assert!(r.front.len() >= 50, "front of {}", r.front.len());
    for (i, p) in r.front.iter().enumerate() {
        let (f, g) = binh_korn(p.x[0], p.x[1]);
        assert!(
            g.iter().all(|&m| m >= 0.0),
            "infeasible front point {:?}",
            p.x
        );
        assert_eq!(f.to_vec(), p.evaluation.objectives);
        for (j, q) in r.front.iter().enumerate() {
            assert!(
                i == j || !dominates(&q.evaluation.objectives, &p.evaluation.objectives),
                "front point {i} dominated by {j}"
            );
        }
        for q in r.population.iter().filter(|q| q.evaluation.is_feasible()) {
            assert!(!dominates(
                &q.evaluation.objectives,
                &p.evaluation.objectives
            ));
        }
    }

    let reference = [140.0, 55.0];
    // Dense reference front from the analytic Pareto set (2·10⁵ points)...
    let m = 100_000;
    let mut exact: Vec<[f64; 2]> = (0..=m)
        .map(|k| {
            let t = 3.0 * k as f64 / m as f64;
            binh_korn(t, t).0
        })
        .collect();
    exact.extend((0..=m).map(|k| binh_korn(3.0 + 2.0 * k as f64 / m as f64, 3.0).0));
    let hv_ref = hypervolume_2d(&exact, reference);
    // ...confirmed independently by brute force over a feasible 1001 × 601 grid.
    let mut grid = Vec::new();
    for i in 0..=1000 {
        for j in 0..=600 {
            let (x, y) = (5.0 * i as f64 / 1000.0, 3.0 * j as f64 / 600.0);
            let (f, g) = binh_korn(x, y);
            if g.iter().all(|&v| v >= 0.0) {
                grid.push(f);
            }
        }
    }
    let hv_grid = hypervolume_2d(&grid, reference);
    assert!(
        hv_grid <= hv_ref * (1.0 + 1e-9) && hv_grid > hv_ref * 0.999,
        "{hv_grid} vs {hv_ref}"
    );

    let hv = hypervolume_2d(&front_objectives(&r.front), reference);
    let fraction = hv / hv_ref;
    println!(
        "Binh–Korn: {} front points, HV = {hv:.4} = {:.4} % of reference {hv_ref:.4} (grid {hv_grid:.4})",
        r.front.len(),
        100.0 * fraction
    );
    // 1 %: the front spans f1 ∈ [0, 136]; 100 points on it miss ≈ 0.3 % of the hypervolume,
    // the rest is NSGA-II's distance from the front after 20 000 evaluations on 2 variables.
    assert!(
        fraction > 0.99 && fraction <= 1.0 + 1e-9,
        "HV fraction {fraction}"
    );
}

#[test]
fn epsilon_constraint_refines_binh_korn_points_onto_the_front() {
    let problem = BinhKorn::new();
    let r = nsga2(
        &problem,
        &Nsga2Settings {
            population: 40,
            generations: 30,
            seed: 11,
            ..Default::default()
        },
    )
    .unwrap();
    let mut front = r.front.clone();
    front.sort_by(|a, b| a.evaluation.objectives[0].total_cmp(&b.evaluation.objectives[0]));
    let mut worst: f64 = 0.0;
    for p in front.iter().step_by((front.len() / 6).max(1)) {
        let eps = p.evaluation.objectives[1];
        if eps <= 4.0 + 1e-9 {
            continue; // the end point (5, 3): nothing to refine
        }
        let s = SqpSettings {
            gradient: FiniteDifference::Central,
            ..Default::default()
        };
        let q = epsilon_constraint(&problem, 0, 1, eps, &p.x, &s).unwrap();
        assert!(q.converged, "ε = {eps}: {}", q.reason);
        assert!(q.violation <= s.constraint_tolerance, "ε = {eps}");
        assert!(
            q.f <= p.evaluation.objectives[0] + 1e-9,
            "refinement got worse"
        );
        let err = (q.f - binh_korn_front_f1(eps)).abs() / binh_korn_front_f1(eps).max(1.0);
        worst = worst.max(err);
        assert!(
            err < 1e-6,
            "ε = {eps}: f1 = {} vs front {}",
            q.f,
            binh_korn_front_f1(eps)
        );
    }
    println!("ε-constraint refinement: worst relative f1 error {worst:.2e}");
}

#[test]
fn nsga2_same_seed_same_bits_with_1_and_2_threads() {
    let problem = BinhKorn::new();
    let settings = Nsga2Settings {
        population: 40,
        generations: 30,
        seed: 2024,
        ..Default::default()
    };
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| nsga2(&problem, &settings).unwrap())
    };
    let one = run(1);
    let two = run(2);
    assert_same_run(&one, &two);
    let other = nsga2(
        &problem,
        &Nsga2Settings {
            seed: 2025,
            ..settings.clone()
        },
    )
    .unwrap();
    assert_ne!(
        one.population.iter().map(point_key).collect::<Vec<_>>(),
        other.population.iter().map(point_key).collect::<Vec<_>>(),
        "the seed must matter"
    );
}

// ---------------------------------------------------------------- SQP

#[test]
fn sqp_hs71_reaches_the_known_optimum() {
    let problem = Hs71 {
        bounds: vec![Bounds::new(1.0, 5.0); 4],
    };
    let f_star = 17.014_017_3;
    // x* to 9 digits (Hock & Schittkowski 1981; the often-quoted 8-digit rounding
    // (1, 4.7429994, 3.8211503, 1.3794082) is off by 2.4e-7 in x2).
    let x_star = [1.0, 4.742_999_63, 3.821_149_98, 1.379_408_29];
    for (gradient, tol_x) in [
        (FiniteDifference::Central, 1e-6),
        (FiniteDifference::Forward, 1e-6),
    ] {
        let s = SqpSettings {
            gradient,
            ..Default::default()
        };
        let r = minimize(&problem, &[1.0, 5.0, 5.0, 1.0], &s).unwrap();
        let dx =
            r.x.iter()
                .zip(&x_star)
                .fold(0.0_f64, |a, (u, v)| a.max((u - v).abs()));
        println!(
            "HS71 {gradient:?}: f = {:.9} (error {:.2e}), |x − x*|∞ = {dx:.2e}, {} iterations, \
             {} evaluations, {}",
            r.f,
            (r.f - f_star).abs(),
            r.iterations,
            r.evaluations,
            r.reason
        );
        assert!(r.converged, "{gradient:?}: {}", r.reason);
        // f* is given to 8 digits.
        assert!((r.f - f_star).abs() < 1e-6, "f = {}", r.f);
        assert!(dx < tol_x, "x = {:?}", r.x);
        assert!(r.violation <= s.constraint_tolerance);
    }
}

/// Margins that no point satisfies.
struct Infeasible {
    bounds: Vec<Bounds>,
    nonlinear: bool,
}

impl Problem for Infeasible {
    fn bounds(&self) -> &[Bounds] {
        &self.bounds
    }
    fn n_objectives(&self) -> usize {
        1
    }
    fn n_constraints(&self) -> usize {
        2
    }
    fn evaluate(&self, x: &[f64]) -> Evaluation {
        let f = (x[0] - 0.3).powi(2) + x[1] * x[1];
        let g = if self.nonlinear {
            // Inside the unit disk and on or above x + y = 3.
            vec![1.0 - x[0] * x[0] - x[1] * x[1], x[0] + x[1] - 3.0]
        } else {
            vec![x[0] - 0.8, 0.2 - x[0]]
        };
        Evaluation::ok(vec![f], g)
    }
}

#[test]
fn sqp_reports_an_infeasible_constraint_set() {
    for nonlinear in [false, true] {
        let problem = Infeasible {
            bounds: vec![Bounds::new(-2.0, 2.0); 2],
            nonlinear,
        };
        let r = minimize(&problem, &[-1.5, 1.0], &SqpSettings::default()).unwrap();
        println!(
            "infeasible (nonlinear = {nonlinear}): {:?}: {}",
            r.status, r.reason
        );
        assert!(!r.converged);
        assert_eq!(r.status, SqpStatus::Infeasible, "{}", r.reason);
        assert!(r.violation > 0.1);
        assert!(r.reason.contains("infeasible"));
    }
}

// ---------------------------------------------------------------- Nelder–Mead

/// Reference optimum of Rosenbrock on the unit disk, independently: the constraint is active
/// (the free minimum (1, 1) lies outside), so minimise r(θ) = f(cos θ, sin θ) by golden-section
/// search on θ ∈ [0.55, 0.8], where it is unimodal.
fn rosenbrock_disk_reference() -> ([f64; 2], f64) {
    let r = |t: f64| rosenbrock(t.cos(), t.sin());
    let (mut a, mut b) = (0.55_f64, 0.8_f64);
    let g = (5.0_f64.sqrt() - 1.0) / 2.0;
    while b - a > 1e-13 {
        let (c, d) = (b - g * (b - a), a + g * (b - a));
        if r(c) < r(d) {
            b = d;
        } else {
            a = c;
        }
    }
    let t = 0.5 * (a + b);
    ([t.cos(), t.sin()], r(t))
}

#[test]
fn nelder_mead_rosenbrock_on_disk_reaches_the_constrained_optimum() {
    let (x_ref, f_ref) = rosenbrock_disk_reference();
    // Literature value (e.g. MATLAB's fmincon example): x* ≈ (0.7864, 0.6177), f* ≈ 0.04567.
    assert!((x_ref[0] - 0.7864).abs() < 1e-4 && (x_ref[1] - 0.6177).abs() < 1e-4);
    assert!((f_ref - 0.04567).abs() < 1e-5);

    let problem = RosenbrockDisk {
        bounds: vec![Bounds::new(-1.5, 1.5); 2],
    };
    let s = NelderMeadSettings::default();
    let r = nelder_mead(&problem, &[-1.0, 0.5], &s).unwrap();
    let dx = (r.x[0] - x_ref[0]).abs().max((r.x[1] - x_ref[1]).abs());
    println!(
        "Nelder–Mead on Rosenbrock-disk: x = {:?}, |x − x*|∞ = {dx:.2e}, f − f* = {:.2e}, \
         violation {:.1e}, {} evaluations, {} passes",
        r.x,
        r.f - f_ref,
        r.violation,
        r.evaluations,
        r.passes
    );
    assert!(r.converged, "{}", r.reason);
    assert!(dx < 1e-5, "x = {:?}", r.x);
    assert!((r.f - f_ref).abs() < 1e-7);
    assert!(r.violation < 1e-8);

    // SQP on the same problem agrees with the reference.
    let q = minimize(
        &problem,
        &[-1.0, 0.5],
        &SqpSettings {
            gradient: FiniteDifference::Central,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(q.converged, "{}", q.reason);
    assert!(
        (q.x[0] - x_ref[0]).abs() < 1e-6 && (q.x[1] - x_ref[1]).abs() < 1e-6,
        "{:?}",
        q.x
    );
}

// ---------------------------------------------------------------- archive

fn bk_layout() -> ArchiveLayout {
    ArchiveLayout::new(["x_mm", "y_mm"], ["f1", "f2"], ["g_disk", "g_hole"])
}

#[test]
fn archive_round_trip_keeps_bits_and_answers_without_calling() {
    let dir = scratch("round-trip");
    let path = dir.join("evals.csv");
    let designs = [
        [1.0 / 3.0, 2.0 / 7.0],
        [0.1 + 0.2, 1e-310],
        [4.999_999_999_999_9, 0.0],
        [std::f64::consts::PI, std::f64::consts::E / 3.0],
    ];
    let (a, w) = Archive::open(&path, bk_layout()).unwrap();
    assert!(w.is_empty());
    let archived = Archived::new(Mortal::new(BinhKorn::new(), None), a, "coarse").unwrap();
    let first: Vec<Evaluation> = designs.iter().map(|x| archived.evaluate(x)).collect();
    assert_eq!(archived.calls(), 4);
    let (_, a) = archived.into_parts().unwrap();
    let written: Vec<Record> = a.records().to_vec();
    drop(a);

    let (a, w) = Archive::open(&path, bk_layout()).unwrap();
    assert!(w.is_empty());
    assert_eq!(a.len(), 4);
    for (r, back) in written.iter().zip(a.records()) {
        assert_eq!(r.id, back.id);
        assert_eq!(r.fidelity, back.fidelity);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&r.x), bits(&back.x));
        assert_eq!(
            bits(&r.evaluation.objectives),
            bits(&back.evaluation.objectives)
        );
        assert_eq!(bits(&r.evaluation.margins), bits(&back.evaluation.margins));
        assert_eq!(
            r.evaluation.wall_s.to_bits(),
            back.evaluation.wall_s.to_bits()
        );
    }
    let inner = Mortal::new(BinhKorn::new(), None);
    let archived = Archived::new(&inner, a, "coarse").unwrap();
    for (x, e) in designs.iter().zip(&first) {
        assert_eq!(&archived.evaluate(x), e);
    }
    assert_eq!(
        inner.completed.load(Ordering::SeqCst),
        0,
        "all answered from the file"
    );
    assert_eq!(archived.hits(), 4);
    // Another fidelity is another design.
    drop(archived);
    let (a, _) = Archive::open(&path, bk_layout()).unwrap();
    let archived = Archived::new(&inner, a, "fine").unwrap();
    archived.evaluate(&designs[0]);
    assert_eq!(archived.calls(), 1);

    // A mismatching header is an error naming the file.
    let err = Archive::open(&path, ArchiveLayout::generic(2, 2, 2)).unwrap_err();
    assert!(matches!(err, OptimizeError::HeaderMismatch { .. }));
    assert!(err.to_string().contains("evals.csv"), "{err}");
}

#[test]
fn archive_resume_after_kill_reproduces_the_uninterrupted_run() {
    let dir = scratch("resume");
    let settings = Nsga2Settings {
        population: 20,
        generations: 15,
        seed: 77,
        ..Default::default()
    };

    // Uninterrupted run on a fresh archive.
    let inner = Mortal::new(BinhKorn::new(), None);
    let (a, _) = Archive::open(dir.join("full.csv"), bk_layout()).unwrap();
    let archived = Archived::new(&inner, a, "coarse").unwrap();
    let full = nsga2(&archived, &settings).unwrap();
    let full_calls = inner.completed.load(Ordering::SeqCst);
    let full_ids: HashSet<String> = archived
        .archive()
        .records()
        .iter()
        .map(|r| r.id.clone())
        .collect();
    assert_eq!(
        full_calls,
        full_ids.len(),
        "one inner call per unique design"
    );
    drop(archived);

    // The same run killed mid-generation (137 = 20 initial + 5 generations + 17 of the 6th).
    let path = dir.join("killed.csv");
    let dying = Mortal::new(BinhKorn::new(), Some(137));
    let (a, _) = Archive::open(&path, bk_layout()).unwrap();
    let archived = Archived::new(&dying, a, "coarse").unwrap();
    quiet_simulated_kills();
    let outcome = catch_unwind(AssertUnwindSafe(|| nsga2(&archived, &settings)));
    assert!(outcome.is_err(), "the run must have died");
    drop(archived);
    let before = dying.completed.load(Ordering::SeqCst);
    assert!(
        before > 100 && before <= 137,
        "{before} evaluations before the kill"
    );

    resume_and_compare(
        &path,
        &settings,
        &full,
        &full_ids,
        before,
        "killed mid-generation",
    );

    // The same run stopped cleanly by its observer after generation 7.
    let path = dir.join("stopped.csv");
    let stopping = Mortal::new(BinhKorn::new(), None);
    let (a, _) = Archive::open(&path, bk_layout()).unwrap();
    let archived = Archived::new(&stopping, a, "coarse").unwrap();
    let partial = nsga2_with_observer(&archived, &settings, |p| {
        if p.generation == 7 {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    })
    .unwrap();
    assert_eq!(partial.termination, Nsga2Termination::Observer);
    drop(archived);
    let before = stopping.completed.load(Ordering::SeqCst);
    resume_and_compare(
        &path,
        &settings,
        &full,
        &full_ids,
        before,
        "stopped by observer",
    );
}

/// Re-runs `settings` on the archive at `path` (holding `before` evaluations of an interrupted
/// run) and checks it reproduces `full` bit for bit, calling the inner problem exactly for the
/// designs the archive lacked.
fn resume_and_compare(
    path: &std::path::Path,
    settings: &Nsga2Settings,
    full: &Nsga2Result,
    full_ids: &HashSet<String>,
    before: usize,
    how: &str,
) {
    let resumed_inner = Mortal::new(BinhKorn::new(), None);
    let (a, w) = Archive::open(path, bk_layout()).unwrap();
    assert!(w.is_empty(), "{w:?}");
    assert_eq!(a.len(), before, "every finished evaluation was on disk");
    let archived = Archived::new(&resumed_inner, a, "coarse").unwrap();
    let resumed = nsga2(&archived, settings).unwrap();
    let after = resumed_inner.completed.load(Ordering::SeqCst);
    println!(
        "resume ({how}): {} designs; {before} before the interruption, {after} calls on resume",
        full_ids.len()
    );
    assert_same_run(full, &resumed);
    assert_eq!(
        before + after,
        full_ids.len(),
        "no evaluation lost or repeated"
    );
    assert_eq!(archived.hits(), full.evaluations - after);
    let ids: HashSet<String> = archived
        .archive()
        .records()
        .iter()
        .map(|r| r.id.clone())
        .collect();
    assert_eq!(&ids, full_ids);
}

#[test]
fn archive_tolerates_a_truncated_last_line() {
    let dir = scratch("truncated");
    let path = dir.join("a.csv");
    let (a, _) = Archive::open(&path, bk_layout()).unwrap();
    let archived = Archived::new(BinhKorn::new(), a, "coarse").unwrap();
    for x in [[1.0, 1.0], [2.0, 2.0], [3.0, 3.0]] {
        archived.evaluate(&x);
    }
    drop(archived);
    // A killed writer leaves part of a row without its line break.
    let mut text = fs::read_to_string(&path).unwrap();
    let last_row = text.lines().last().unwrap().to_string();
    text.push_str(&last_row[..last_row.len() / 2]);
    fs::write(&path, &text).unwrap();

    let (a, w) = Archive::open(&path, bk_layout()).unwrap();
    assert_eq!(a.len(), 3);
    assert!(
        matches!(&w[..], [ArchiveWarning::TruncatedLastLine { line: 5, .. }]),
        "{w:?}"
    );
    println!("warning: {}", w[0]);
    let archived = Archived::new(BinhKorn::new(), a, "coarse").unwrap();
    archived.evaluate(&[4.0, 2.5]);
    drop(archived);
    let (a, w) = Archive::open(&path, bk_layout()).unwrap();
    assert!(w.is_empty(), "{w:?}");
    assert_eq!(a.len(), 4);
}

/// Rows of an archive file as text, without the measured `wall_s` column.
fn rows_without_wall(path: &std::path::Path) -> HashSet<Vec<String>> {
    let mut r = csv::Reader::from_path(path).unwrap();
    let wall = r
        .headers()
        .unwrap()
        .iter()
        .position(|h| h == "wall_s")
        .unwrap();
    r.records()
        .map(|rec| {
            rec.unwrap()
                .iter()
                .enumerate()
                .filter(|&(i, _)| i != wall)
                .map(|(_, v)| v.to_string())
                .collect()
        })
        .collect()
}

#[test]
fn archive_merge_of_shards_equals_the_unsharded_archive() {
    let dir = scratch("merge");
    let problem = BinhKorn::new();
    let designs = doe::latin_hypercube(problem.bounds(), 40, 4, 5).unwrap();
    let evaluate_all = |path: &std::path::Path, designs: &[Vec<f64>]| {
        let (a, _) = Archive::open(path, bk_layout()).unwrap();
        let archived = Archived::new(BinhKorn::new(), a, "coarse").unwrap();
        for x in designs {
            archived.evaluate(x);
        }
        archived.into_parts().unwrap();
    };
    evaluate_all(&dir.join("all.csv"), &designs);
    let shards: Vec<PathBuf> = (1..=3)
        .map(|k| {
            let p = dir.join(format!("shard{k}.csv"));
            evaluate_all(&p, &archive::shard(&designs, k, 3).unwrap());
            p
        })
        .collect();
    // Shard 2 given twice: its rows are duplicates, not conflicts.
    let inputs = [&shards[0], &shards[1], &shards[2], &shards[1]];
    let report = archive::merge(&inputs, dir.join("merged.csv")).unwrap();
    assert_eq!(report.rows, 40);
    assert_eq!(
        report.duplicates,
        archive::shard(&designs, 2, 3).unwrap().len()
    );
    assert_eq!(report.conflicts, 0);
    // wall_s is excluded: it is each run's measured time, the only column that may differ.
    assert_eq!(
        rows_without_wall(&dir.join("merged.csv")),
        rows_without_wall(&dir.join("all.csv"))
    );
    let (merged, w) = Archive::open(dir.join("merged.csv"), bk_layout()).unwrap();
    assert!(w.is_empty());
    assert_eq!(merged.len(), 40);

    // Header mismatch: a clear error naming the offending file.
    let other = dir.join("other.csv");
    drop(Archive::open(&other, ArchiveLayout::generic(2, 2, 2)).unwrap());
    let err = archive::merge(&[&shards[0], &other], dir.join("bad.csv")).unwrap_err();
    assert!(matches!(err, OptimizeError::HeaderMismatch { .. }));
    assert!(err.to_string().contains("other.csv"), "{err}");
    assert!(!dir.join("bad.csv").exists());
}
