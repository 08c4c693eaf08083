//! Criterion benchmarks of the film solver hot paths at the default 24 × 240 grid:
//! numeric factorization, one film solve (cold and warm-started), one steady equilibrium.

use criterion::{criterion_group, criterion_main, Criterion};
use lubeopt::film::*;
use lubeopt::surface::{AsperityModel, Contact};
use std::hint::black_box;
use std::sync::Arc;

/// The representative main bearing with Barus α 1.2e-8 1/Pa and E* 1.2e11 Pa.
fn main_bearing(grid: Grid) -> FilmProblem {
    let mut p = FilmProblem::representative_main_bearing(grid);
    p.contact = Contact::new(AsperityModel::Exact, 1.2e11);
    p.viscosity.alpha_per_pa = 1.2e-8;
    p
}

fn film(c: &mut Criterion) {
    let grid = Grid::default();
    let pattern = Arc::new(FilmPattern::new(grid).unwrap());
    let load = LoadTarget {
        force_n: [0.0, -40_000.0],
    };
    let mut g = c.benchmark_group("film_24x240");
    g.sample_size(20);
    // The pattern with faer's symbolic LU (which a workspace now analyses only when the band
    // LU refuses a matrix), and a whole workspace's set-up on its own pattern (mirror half
    // included), as a single-bearing transient run starts.
    g.bench_function("pattern_and_symbolic_lu", |b| {
        b.iter(|| {
            let p = FilmPattern::new(black_box(grid)).unwrap();
            p.analyse_general_lu().unwrap();
            p
        })
    });
    g.bench_function("workspace_set_up", |b| {
        b.iter(|| FilmSolver::with_problem(main_bearing(grid), FilmSettings::default()).unwrap())
    });
    let mut solver =
        FilmSolver::new(main_bearing(grid), pattern.clone(), FilmSettings::default()).unwrap();
    let eq = solve_equilibrium(&mut solver, load, None, EquilibriumSettings::default()).unwrap();
    let st = eq.state;
    g.bench_function("solve_cold", |b| {
        b.iter(|| {
            solver.reset();
            black_box(solver.solve(&st).unwrap())
        })
    });
    let near = JournalState::at(st.ex_m + 0.3e-6, st.ey_m - 0.3e-6);
    for (name, mode) in [
        ("solve_warm_nearby_pair", SensitivityMode::Off),
        (
            "solve_warm_nearby_pair_approx_sensitivities",
            SensitivityMode::Approximate,
        ),
        (
            "solve_warm_nearby_pair_exact_sensitivities",
            SensitivityMode::Exact,
        ),
    ] {
        let mut set = solver.settings();
        set.sensitivities = mode;
        solver.set_settings(set);
        g.bench_function(name, |b| {
            b.iter(|| {
                // Alternate between two positions 0.42 µm apart (h_min ≈ 4.4 µm) so every
                // solve is a real warm start: one iteration is two solves.
                black_box(solver.solve(&near).unwrap());
                black_box(solver.solve(&st).unwrap())
            })
        });
    }
    solver.set_settings(FilmSettings::default());
    g.bench_function("equilibrium_cold", |b| {
        b.iter(|| {
            solver.reset();
            black_box(
                solve_equilibrium(&mut solver, load, None, EquilibriumSettings::default()).unwrap(),
            )
        })
    });
    g.finish();

    // The design-chart point of the README (smooth, isoviscous, L/D 0.5, ε 0.6).
    let mut g = c.benchmark_group("chart_24x240");
    g.sample_size(20);
    let mut chart = FilmSolver::new(
        chart_problem(0.5, grid),
        pattern,
        FilmSettings {
            sensitivities: SensitivityMode::Off,
            ..Default::default()
        },
    )
    .unwrap();
    let at = JournalState::at(0.6 * chart.problem().geometry.clearance_m, 0.0);
    g.bench_function("solve_cold", |b| {
        b.iter(|| {
            chart.reset();
            black_box(chart.solve(&at).unwrap())
        })
    });
    g.finish();
}

criterion_group!(benches, film);
criterion_main!(benches);
