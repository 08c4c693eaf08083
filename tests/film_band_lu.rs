//! The film's band LU (`FilmSettings::structured_lu`, the default) against faer's sparse LU
//! with partial pivoting (the setting off) on the same problems: steady films on the mirror
//! half and the full grid, tilted and elastic ones, equilibria and engine cycles.
//!
//! Both factor the same Jacobians, so a steady film differs by the round-off of another
//! elimination order amplified to where Newton stops (film tolerance 1e-10): 1e-8 relative,
//! as for the mirror test. In cycles the two may take different reuse decisions (the cost
//! model prices a band factorization at 6 triangular solves, a sparse one at 12), which would
//! move the steps within their own tolerances (film residual 1e-8, force balance 1e-6 of the
//! load); on these cases they took the same ones and agreed to 5e-11, so 1e-8 is kept.

use lubeopt::cycle::{CycleResult, LoadDiagram};
use lubeopt::elastic::LayerCompliance;
use lubeopt::film::*;
use std::f64::consts::PI;
use std::sync::Arc;

mod common_film;
use common_film::{compare, compare_equilibria, compare_steps, one_cycle, states, synthetic};

const STEADY_TOL: f64 = 1e-8;
const CYCLE_TOL: f64 = 1e-8;

fn grid(n_axial: usize, n_circ: usize) -> Grid {
    Grid { n_axial, n_circ }
}

fn settings(band: bool) -> FilmSettings {
    FilmSettings {
        structured_lu: band,
        ..FilmSettings::default()
    }
}

/// A band and a sparse solver on one shared pattern.
fn pair(p: &FilmProblem) -> (FilmSolver, FilmSolver) {
    let pattern = Arc::new(FilmPattern::new(p.grid).unwrap());
    let b = FilmSolver::new(p.clone(), pattern.clone(), settings(true)).unwrap();
    let s = FilmSolver::new(p.clone(), pattern, settings(false)).unwrap();
    (b, s)
}

fn elastic(p: &mut FilmProblem) {
    p.compliance = Some(LayerCompliance {
        thickness_m: 1e-3,
        youngs_modulus_pa: 90e9,
        poisson_ratio: 0.33,
    });
}

/// Aligned states (mirror half grid) and then tilted ones (full grid), rigid and elastic,
/// exact sensitivities with the tilt columns (the odd system of the half grid included).
#[test]
fn steady_films_agree_with_the_sparse_lu() {
    for (g, soft) in [
        (grid(8, 64), false),
        (grid(12, 120), false),
        (grid(24, 240), false),
        (grid(12, 120), true),
    ] {
        let mut p = FilmProblem::representative_main_bearing(g);
        if soft {
            elastic(&mut p);
        }
        let (mut band, mut sparse) = pair(&p);
        let c = p.geometry.clearance_m;
        let tilted = states(c).into_iter().map(|s| JournalState {
            tilt_x: 2e-4 * s.ey_m / c,
            tilt_y: -3e-4 * s.ex_m / c,
            ..s
        });
        for st in states(c).into_iter().chain(tilted) {
            let a = band.solve(&st).unwrap();
            let b = sparse.solve(&st).unwrap();
            let w = compare(&a, &b, p.geometry.length_m);
            assert!(w < STEADY_TOL, "{g:?} elastic {soft} at {st:?}: {w:e}");
        }
        let ([nb, ns], [mb, ms]) = (band.lu_counts(), sparse.lu_counts());
        eprintln!("{g:?} elastic {soft}: band solver {nb} band + {ns} sparse LUs, sparse {ms}");
        // The band LU did the work (a refusal would fall back silently), and the setting off
        // never uses it.
        assert!(nb > 0 && ns <= nb / 10, "{nb} band, {ns} sparse");
        assert_eq!(mb, 0);
    }
}

#[test]
fn equilibrium_agrees_with_the_sparse_lu() {
    for g in [grid(8, 64), grid(24, 240)] {
        let p = FilmProblem::representative_main_bearing(g);
        let (mut band, mut sparse) = pair(&p);
        let (de, w) = compare_equilibria(&mut band, &mut sparse, &p);
        assert!(de < STEADY_TOL, "{g:?}: positions differ by {de:e} c");
        assert!(w < STEADY_TOL, "{g:?}: {w:e}");
    }
}

fn cycle(p: &FilmProblem, band: bool, diagram: &LoadDiagram, step_deg: f64) -> CycleResult {
    one_cycle(p, settings(band), diagram, step_deg).0
}

/// One engine cycle on the synthetic main-bearing diagram (cavitated sectors: the ring is cut)
/// and on a rotating load, rigid and elastic.
#[test]
fn cycles_agree_with_the_sparse_lu() {
    let rot = LoadDiagram::rotating(20e3, 0.5, -PI / 2.0, 2.0);
    for (g, step, diagram, soft) in [
        (grid(8, 64), 8.0, synthetic(), false),
        (grid(12, 120), 4.0, synthetic(), false),
        (grid(8, 64), 8.0, rot, false),
        (grid(8, 64), 8.0, synthetic(), true),
    ] {
        let mut p = FilmProblem::representative_main_bearing(g);
        if soft {
            elastic(&mut p);
        }
        let a = cycle(&p, true, &diagram, step);
        let b = cycle(&p, false, &diagram, step);
        let w = compare_steps(&a, &b, &p);
        let (ma, mb) = (a.summary.mass_balance_error, b.summary.mass_balance_error);
        eprintln!(
            "{g:?} @{step}° elastic {soft}: worst step difference {w:e}, mass balance {ma:e} \
             vs {mb:e}, factorizations {} vs {}",
            a.summary.factorizations, b.summary.factorizations
        );
        assert!(w < CYCLE_TOL, "{g:?}: steps differ by {w:e}");
        // Mass conservation does not depend on the linear solver.
        assert!(ma < 1e-8 && mb < 1e-8, "mass balance {ma:e} vs {mb:e}");
    }
}
