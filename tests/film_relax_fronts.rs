//! Local relaxation of cavitation fronts in bordered time steps
//! (`FilmSettings::relax_fronts`) changes the path of each step's Newton iteration, not its
//! end: over whole cycles the steps agree with the unrelaxed iteration, and the iteration takes
//! fewer factorizations, which is the point of it.
//!
//! Tolerance (positions against the clearance, forces against the load, p_max against itself):
//! both runs stop each step at the same film (1e-8) and force (1e-6 of the diagram's largest
//! load) tolerances, but from different last iterates, so each step may end anywhere inside
//! them, and the storage term carries such differences from step to step. A force error of
//! 1e-6 of the peak load moves the peak pressure by a few times that near the load peak
//! (measured: 5e-7 on 12 × 120; 9e-7 in p_max with an earlier variant): 1e-5. Under the load
//! rotating at half the journal speed the film has collapsed to h ≈ σ, where the peak
//! pressure moves 10–100 times faster with the journal than the force does (measured 5e-5):
//! 1e-3.

use lubeopt::cycle::LoadDiagram;
use lubeopt::film::*;
use std::f64::consts::PI;

mod common_film;
use common_film::{compare_steps, one_cycle, synthetic};

#[test]
fn relaxed_fronts_give_the_same_cycles_with_fewer_factorizations() {
    let rot = LoadDiagram::rotating(20e3, 0.5, -PI / 2.0, 2.0);
    for (g, step, diagram, tolerance, most) in [
        (
            Grid {
                n_axial: 12,
                n_circ: 120,
            },
            4.0,
            synthetic(),
            1e-5,
            0.85,
        ),
        (
            Grid {
                n_axial: 24,
                n_circ: 240,
            },
            4.0,
            synthetic(),
            1e-5,
            0.85,
        ),
        (
            Grid {
                n_axial: 8,
                n_circ: 64,
            },
            8.0,
            rot,
            1e-3,
            1.1,
        ),
    ] {
        let p = FilmProblem::representative_main_bearing(g);
        let settings = |relax: bool| FilmSettings {
            relax_fronts: relax,
            ..FilmSettings::default()
        };
        let (a, _) = one_cycle(&p, settings(true), &diagram, step);
        let (b, _) = one_cycle(&p, settings(false), &diagram, step);
        let w = compare_steps(&a, &b, &p);
        let (fa, fb) = (a.summary.factorizations, b.summary.factorizations);
        eprintln!("{g:?} @{step}°: worst step difference {w:e}, factorizations {fa} vs {fb}");
        assert!(w < tolerance, "{g:?}: steps differ by {w:e}");
        // Each step's film residual is below 1e-8 of its scale, and so is its mass error; over
        // a cycle they add up (measured: up to 4e-9; 1e-8 with an earlier variant that
        // relaxed every cell).
        let (ma, mb) = (a.summary.mass_balance_error, b.summary.mass_balance_error);
        eprintln!("mass balance {ma:e} vs {mb:e}");
        assert!(ma < 1e-7 && mb < 1e-7, "mass balance {ma:e} vs {mb:e}");
        // Where fronts move (the synthetic diagram) that is the point (`most` 0.85: measured 23 %
        // and 28 % fewer). The collapsed film has no fronts to move: no more than 10 % extra
        // there (measured 7 % fewer).
        assert!(
            (fa as f64) < most * fb as f64,
            "{g:?}: {fa} factorizations relaxed, {fb} not"
        );
    }
}
