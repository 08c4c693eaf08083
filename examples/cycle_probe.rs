//! Times one bearing through engine cycles of the synthetic main-bearing diagram, on a worker
//! of a two-thread pool as `lubeopt transient` and `benches/cycle.rs` run it: the bench's
//! bearing (piezoviscous, α = 1.2e-8 1/Pa) or, with ALPHA 0, the isoviscous one. Prints the
//! wall time and the iteration counts, for interleaved comparisons of two builds (a criterion
//! run of the 1° cycle takes a minute; this takes one cycle).
//!
//! `cargo run --release --example cycle_probe -- NZ NC STEP_DEG CYCLES [ALPHA_PER_PA]`, e.g.
//! `24 240 1 1` (issue 3's case as `cargo bench --bench cycle -- 24x240_step1deg`).
use lubeopt::cycle::{run_cycles, CycleSettings, LoadDiagram};
use lubeopt::film::{FilmProblem, FilmSettings, FilmSolver, Grid};
use lubeopt::surface::{AsperityModel, Contact};
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let num = |i: usize, d: f64| args.get(i).map_or(d, |a| a.parse().unwrap());
    let grid = Grid {
        n_axial: num(0, 24.0) as usize,
        n_circ: num(1, 240.0) as usize,
    };
    let mut p = FilmProblem::representative_main_bearing(grid);
    p.contact = Contact::new(AsperityModel::Exact, 1.2e11);
    p.viscosity.alpha_per_pa = num(4, 1.2e-8);
    let diagram = LoadDiagram::from_csv(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/studies/load-diagrams/main-bearing-synthetic.csv"
    )))
    .unwrap();
    let settings = CycleSettings {
        step_deg: num(2, 1.0),
        max_cycles: num(3, 1.0) as usize,
        ..Default::default()
    };
    let pool = rayon::ThreadPoolBuilder::new().build().unwrap();
    let t = Instant::now();
    let mut s = FilmSolver::with_problem(p, FilmSettings::default()).unwrap();
    let r = pool
        .install(|| run_cycles(&mut s, &diagram, settings, |_| {}))
        .unwrap();
    let wall = t.elapsed().as_secs_f64();
    let m = r.summary;
    println!(
        "wall {wall:.3} s cycles {} iterations {} factorizations {} min_h_min {:.9e} m \
         mean_hydraulic {:.9} W",
        m.cycles, m.newton_iterations, m.factorizations, m.min_h_min_m, m.mean_hydraulic_power_w
    );
}
