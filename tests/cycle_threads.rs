//! Determinism across thread counts: a film on a worker of a two-thread pool runs its
//! independent passes (the factorization beside the position derivatives, the next Jacobian
//! beside the residual, the outputs' three parts) on both cores; alone, in turn. Each part
//! computes exactly what it computes alone, so the same cycle must give the same records to
//! the bit either way: a piezoviscous film whose journal runs into the asperities (every
//! output path, the contact terms included) over one cycle of the synthetic diagram.

use lubeopt::cycle::{run_cycles, CycleSettings, LoadDiagram};
use lubeopt::film::*;
use lubeopt::surface::{AsperityModel, Contact, Roughness};
use std::f64::consts::PI;

fn bearing() -> FilmProblem {
    let mut p = FilmProblem::representative_main_bearing(Grid {
        n_axial: 8,
        n_circ: 64,
    });
    p.supply = vec![Supply {
        feature: SupplyFeature::AxialGroove {
            center_rad: PI / 2.0,
            width_rad: 5f64.to_radians(),
        },
        pressure_pa: 3e5,
    }];
    // σ = 2 µm against a film of about 3-4 µm: asperity contact over part of the cycle.
    p.roughness = Roughness::composite(2.0e-6);
    p.contact = Contact::new(AsperityModel::Exact, 1.2e11);
    p.viscosity.alpha_per_pa = 1.2e-8;
    p
}

fn records(threads: Option<usize>) -> (String, f64) {
    let diagram = LoadDiagram::from_csv(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/studies/load-diagrams/main-bearing-synthetic.csv"
    )))
    .unwrap();
    let settings = CycleSettings {
        step_deg: 8.0,
        max_cycles: 1,
        ..Default::default()
    };
    let run = || {
        let mut s = FilmSolver::with_problem(bearing(), FilmSettings::default()).unwrap();
        run_cycles(&mut s, &diagram, settings, |_| {}).unwrap()
    };
    let r = match threads {
        Some(t) => rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build()
            .unwrap()
            .install(run),
        None => run(),
    };
    // Debug prints each f64 in its shortest round-trip form: equal strings, equal bits.
    (format!("{:?}", r.steps), r.summary.mean_asperity_power_w)
}

#[test]
fn a_cycle_gives_the_same_records_to_the_bit_on_one_core_and_on_two() {
    let (alone, asperity_w) = records(None);
    // The case must exercise the contact terms, or the comparison would not cover them.
    assert!(asperity_w > 0.0, "no asperity contact: {asperity_w}");
    assert_eq!(alone, records(Some(2)).0, "two threads");
    assert_eq!(alone, records(Some(1)).0, "a one-thread pool");
}
