//! The crank train: the default engine at 1900 rpm (15W40, 25 MPa peak), the flexible
//! crankshaft on seven films, one cycle (720° CA, including the 180° load ramp from centred
//! journals) — the unit of `lubeopt run` with `load_model = "coupled"` — and issue 4's figure,
//! the whole run to a periodic cycle on 24 × 240 (start-up cycle on the coarse grid, then
//! fine cycles until periodic: `lubeopt run studies/default-engine.toml --condition 1900rpm
//! --load-model coupled`).

use criterion::{criterion_group, criterion_main, Criterion};
use lubeopt::crank_train::{run_crank_train, CrankTrainSettings};
use lubeopt::film::{FilmPattern, FilmSettings, FilmSolver, Grid};
use lubeopt::study::{DesignOverrides, Study, DEFAULT_ENGINE_STUDY};
use std::f64::consts::PI;
use std::hint::black_box;

fn crank_train(c: &mut Criterion) {
    let study = Study::parse(DEFAULT_ENGINE_STUDY, std::path::Path::new("default")).unwrap();
    let cond = study.condition("1900rpm").unwrap().clone();
    let engine = study.engine();
    let trace = study.pressure_trace(&cond).unwrap();
    let omega = cond.speed_rpm * PI / 30.0;
    let pins = |deg: f64| lubeopt::engine::throw_forces(&engine, omega, &|_, a| trace.at(a), deg);
    let shaft = study.reduced_crankshaft().unwrap();
    let t = cond.oil_temperature_c + cond.temperature_rise_c;
    let mut g = c.benchmark_group("crank_train");
    g.sample_size(10);
    for (name, grid, step, max_cycles) in [
        (
            "8x64_step8deg_one_cycle",
            Grid {
                n_axial: 8,
                n_circ: 64,
            },
            8.0,
            1,
        ),
        (
            "12x120_step4deg_one_cycle",
            Grid {
                n_axial: 12,
                n_circ: 120,
            },
            4.0,
            1,
        ),
        (
            "24x240_step4deg_to_periodicity",
            Grid {
                n_axial: 24,
                n_circ: 240,
            },
            4.0,
            8,
        ),
    ] {
        let pattern = std::sync::Arc::new(FilmPattern::new(grid).unwrap());
        let settings = CrankTrainSettings {
            step_deg: step,
            max_cycles,
            ..Default::default()
        };
        g.bench_function(name, |b| {
            b.iter(|| {
                let mut films: Vec<FilmSolver> = (1..=7)
                    .map(|j| {
                        let p = study.bearing_problem_at(
                            j,
                            &cond,
                            &study.cases[0],
                            &DesignOverrides::default(),
                            grid,
                            t,
                        );
                        FilmSolver::new(p, pattern.clone(), FilmSettings::default()).unwrap()
                    })
                    .collect();
                black_box(
                    run_crank_train(&shaft, &mut films, &pins, omega, settings, |_| {}).unwrap(),
                )
            })
        });
    }
    g.finish();
}

criterion_group!(benches, crank_train);
criterion_main!(benches);
