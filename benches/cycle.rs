//! One bearing through one engine cycle (720° CA) of the synthetic main-bearing diagram,
//! starting from the steady film under the load at 0°: the unit the crank train and the
//! optimizer call per bearing and condition; and the whole run to periodicity.

use criterion::{criterion_group, criterion_main, Criterion};
use lubeopt::cycle::{run_cycles, CycleSettings, LoadDiagram};
use lubeopt::film::*;
use lubeopt::surface::{AsperityModel, Contact};
use std::hint::black_box;

/// The benchmark bearing of benches/film.rs.
fn bearing(grid: Grid) -> FilmProblem {
    let mut p = FilmProblem::representative_main_bearing(grid);
    p.contact = Contact::new(AsperityModel::Exact, 1.2e11);
    p.viscosity.alpha_per_pa = 1.2e-8;
    p
}

fn cycle(c: &mut Criterion) {
    let diagram = LoadDiagram::from_csv(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/studies/load-diagrams/main-bearing-synthetic.csv"
    )))
    .unwrap();
    let mut g = c.benchmark_group("cycle");
    g.sample_size(10);
    let g12 = Grid {
        n_axial: 12,
        n_circ: 120,
    };
    // `_full_grid`: the same cycle with the mirror symmetry off (the solver before it).
    for (name, grid, step, mirror, max_cycles) in [
        ("12x120_step4deg", g12, 4.0, true, 1),
        ("12x120_step4deg_full_grid", g12, 4.0, false, 1),
        ("24x240_step4deg", Grid::default(), 4.0, true, 1),
        // The issue-3 target case: ≤ 0.5 s per cycle at 1° on 24 × 240.
        ("24x240_step1deg", Grid::default(), 1.0, true, 1),
        // The whole run to periodicity (a start-up cycle on 6 × 60, then the cycles
        // on 24 × 240 until the journal repeats to 1e-3 of the clearance: two).
        (
            "24x240_step1deg_to_periodicity",
            Grid::default(),
            1.0,
            true,
            12,
        ),
    ] {
        let film_settings = FilmSettings {
            mirror_symmetry: mirror,
            ..FilmSettings::default()
        };
        let settings = CycleSettings {
            step_deg: step,
            max_cycles,
            ..Default::default()
        };
        // On a worker of a two-thread pool, as `lubeopt transient` runs: the film then writes
        // its position derivatives on the second core beside each factorization.
        let pool = rayon::ThreadPoolBuilder::new().build().unwrap();
        g.bench_function(name, |b| {
            b.iter(|| {
                let mut s = FilmSolver::with_problem(bearing(grid), film_settings).unwrap();
                black_box(pool.install(|| run_cycles(&mut s, &diagram, settings, |_| {}).unwrap()))
            })
        });
    }
    g.finish();
}

criterion_group!(benches, cycle);
criterion_main!(benches);
