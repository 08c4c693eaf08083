//! Mirror symmetry of aligned films: the half-grid solver (`FilmSettings::mirror_symmetry`)
//! against the full grid (setting off) on the same problems.
//!
//! Tolerance 1e-8 relative: both solve the same discrete equations (the half grid is the
//! full one restricted to mirror-symmetric fields), and the solver takes the same decisions
//! on both (branch-flip counts are scaled to the full grid), so what differs is the
//! round-off of a different elimination order, amplified at most to the point where a
//! Newton iteration stops (film tolerance 1e-10 steady, 1e-8 in a time step). Quantities
//! that vanish by symmetry (moments) are compared with the force times the width instead.

use lubeopt::cycle::{CycleResult, LoadDiagram};
use lubeopt::elastic::LayerCompliance;
use lubeopt::film::*;
use std::f64::consts::PI;
use std::sync::Arc;

mod common_film;
use common_film::{compare, compare_equilibria, compare_steps, one_cycle, states, synthetic};

const TOL: f64 = 1e-8;

fn grid(n_axial: usize, n_circ: usize) -> Grid {
    Grid { n_axial, n_circ }
}

fn problem(g: Grid) -> FilmProblem {
    FilmProblem::representative_main_bearing(g)
}

/// Without the front relaxation of bordered steps: its Gauss–Seidel pass takes the cells in
/// another order on the half grid than on the full one (and the full grid's mid-plane pair
/// one at a time), so the two would take different paths to films that agree only to the
/// step tolerances, not to round-off. tests/film_relax_fronts.rs compares it with the
/// unrelaxed iteration.
fn settings(mirror: bool) -> FilmSettings {
    FilmSettings {
        mirror_symmetry: mirror,
        tilt_sensitivities: false,
        relax_fronts: false,
        ..FilmSettings::default()
    }
}

fn pair(p: &FilmProblem) -> (FilmSolver, FilmSolver) {
    pair_with(p, settings(true))
}

/// A solver with the mirror setting as in `s` and one with it off, on one shared pattern.
fn pair_with(p: &FilmProblem, s: FilmSettings) -> (FilmSolver, FilmSolver) {
    let pattern = Arc::new(FilmPattern::new(p.grid).unwrap());
    let m = FilmSolver::new(p.clone(), pattern.clone(), s).unwrap();
    let off = FilmSettings {
        mirror_symmetry: false,
        ..s
    };
    let f = FilmSolver::new(p.clone(), pattern, off).unwrap();
    (m, f)
}

/// Steady solves on a sequence of aligned states (warm starts, exact sensitivities with and
/// without the tilt columns), on a grid without (8 × 64) and with (12 × 120, 24 × 240) the
/// coarse-grid cold start, rigid and elastic: the mirrored solver stays on the half grid
/// and agrees with the full one, the moment/tilt sensitivities included.
#[test]
fn steady_solves_agree_with_the_full_grid() {
    for (g, elastic, tilt) in [
        (grid(8, 64), false, false),
        (grid(8, 64), false, true),
        (grid(12, 120), false, true),
        (grid(24, 240), false, false),
        (grid(12, 120), true, false),
        (grid(12, 120), true, true),
    ] {
        let mut p = problem(g);
        if elastic {
            p.compliance = Some(LayerCompliance {
                thickness_m: 1e-3,
                youngs_modulus_pa: 90e9,
                poisson_ratio: 0.33,
            });
        }
        let (mut m, mut f) = pair_with(
            &p,
            FilmSettings {
                tilt_sensitivities: tilt,
                ..settings(true)
            },
        );
        assert!(m.is_mirrored(), "{g:?}: the mirror was not chosen");
        assert!(!f.is_mirrored());
        for st in states(p.geometry.clearance_m) {
            let a = m.solve(&st).unwrap();
            let b = f.solve(&st).unwrap();
            assert!(m.is_mirrored(), "an aligned solve left the half grid");
            assert!(a.sensitivities.is_some());
            if tilt {
                let j = b.sensitivities.unwrap().jacobian;
                assert!(
                    j[2][2].abs() > 0.0 && j[3][3].abs() > 0.0,
                    "no moment/tilt terms"
                );
            }
            let w = compare(&a, &b, p.geometry.length_m);
            assert!(
                w < TOL,
                "{g:?} elastic {elastic} tilt {tilt} at {st:?}: {w:e}"
            );
            assert_eq!(m.state_vector().len(), g.cells());
        }
    }
}

/// The design-chart feed (an axial line following the journal) is symmetric too.
#[test]
fn following_feed_agrees_with_the_full_grid() {
    let p = chart_problem(0.5, grid(12, 120));
    let (mut m, mut f) = pair(&p);
    assert!(m.is_mirrored());
    let st = JournalState::at(0.5 * p.geometry.clearance_m, 0.3 * p.geometry.clearance_m);
    let w = compare(
        &m.solve(&st).unwrap(),
        &f.solve(&st).unwrap(),
        p.geometry.length_m,
    );
    assert!(w < TOL, "{w:e}");
}

/// Equilibrium under a load (position Newton with the coarse-grid cold start).
#[test]
fn equilibrium_agrees_with_the_full_grid() {
    for g in [grid(8, 64), grid(12, 120)] {
        let p = problem(g);
        let (mut m, mut f) = pair(&p);
        let (de, w) = compare_equilibria(&mut m, &mut f, &p);
        assert!(m.is_mirrored());
        assert!(de < TOL, "{g:?}: positions differ by {de:e} c");
        assert!(w < TOL, "{g:?}: {w:e}");
    }
}

fn cycle(p: &FilmProblem, mirror: bool, diagram: &LoadDiagram, step_deg: f64) -> CycleResult {
    let (r, s) = one_cycle(p, settings(mirror), diagram, step_deg);
    assert_eq!(s.is_mirrored(), mirror, "the cycle left the half grid");
    r
}

/// One engine cycle (bordered time steps, BDF2, with its fallbacks) on the synthetic main
/// bearing diagram and on a rotating load: every step's outputs agree, and so does the
/// cycle's mass balance.
#[test]
fn cycle_agrees_with_the_full_grid() {
    let rot = LoadDiagram::rotating(20e3, 0.5, -PI / 2.0, 2.0);
    for (g, step, diagram) in [
        (grid(8, 64), 8.0, synthetic()),
        (grid(12, 120), 4.0, synthetic()),
        (grid(8, 64), 8.0, rot),
    ] {
        let p = problem(g);
        let a = cycle(&p, true, &diagram, step);
        let b = cycle(&p, false, &diagram, step);
        assert_eq!(a.steps.len(), b.steps.len());
        let w = compare_steps(&a, &b, &p);
        let (ma, mb) = (a.summary.mass_balance_error, b.summary.mass_balance_error);
        eprintln!(
            "{g:?} @{step}°: worst step difference {w:e}, mass balance {ma:e} vs {mb:e}, \
             factorizations {} vs {}",
            a.summary.factorizations, b.summary.factorizations
        );
        assert!(w < TOL, "{g:?}: steps differ by {w:e}");
        assert!(ma <= 2.0 * mb + 1e-12, "mass balance {ma:e} vs {mb:e}");
    }
}

/// A feed hole off the mid-plane breaks the symmetry: the mirror is not used, and the answers
/// are those of the setting off, to the last bit (the same code path). A hole at the
/// mid-plane of an even grid sits on one cell row (k = n/2), so it breaks it too.
#[test]
fn asymmetric_supply_disables_the_mirror() {
    for z_m in [0.01, 0.0] {
        let mut p = problem(grid(8, 64));
        p.supply = vec![Supply {
            feature: SupplyFeature::Hole {
                center_rad: PI / 2.0,
                z_m,
                diameter_m: 4e-3,
            },
            pressure_pa: 3e5,
        }];
        let (mut m, mut f) = pair(&p);
        assert!(
            !m.is_mirrored(),
            "z = {z_m}: mirror chosen on an asymmetric feed"
        );
        let st = JournalState::at(0.7 * p.geometry.clearance_m, 0.0);
        let (a, b) = (m.solve(&st).unwrap(), f.solve(&st).unwrap());
        assert_eq!(a.force_n, b.force_n);
        assert_eq!(a.moment_nm, b.moment_nm);
        assert_eq!(a.edge_flow_m3_s, b.edge_flow_m3_s);
        assert_eq!(a.pressure_pa, b.pressure_pa);
    }
    // Two holes placed symmetrically (on cell rows 1 and 6) keep it.
    let mut p = problem(grid(8, 64));
    p.supply = [-0.0125, 0.0125]
        .iter()
        .map(|&z_m| Supply {
            feature: SupplyFeature::Hole {
                center_rad: PI / 2.0,
                z_m,
                diameter_m: 6e-3,
            },
            pressure_pa: 3e5,
        })
        .collect();
    let (mut m, mut f) = pair(&p);
    assert!(m.is_mirrored());
    let st = JournalState::at(0.7 * p.geometry.clearance_m, 0.0);
    let w = compare(
        &m.solve(&st).unwrap(),
        &f.solve(&st).unwrap(),
        p.geometry.length_m,
    );
    assert!(w < TOL, "{w:e}");
}

/// Odd grids, and the setting off, stay on the full grid.
#[test]
fn odd_grid_and_setting_off_use_the_full_grid() {
    let p = problem(grid(9, 64));
    let s = FilmSolver::with_problem(p, settings(true)).unwrap();
    assert!(!s.is_mirrored());
    let p = problem(grid(8, 64));
    let mut s = FilmSolver::with_problem(p, settings(true)).unwrap();
    assert!(s.is_mirrored());
    s.set_settings(settings(false));
    assert!(!s.is_mirrored());
}

/// Steady: a tilted solve after aligned ones leaves the half grid and gives what a full-grid
/// solver gives (with the same warm-start history); so does a request for tilt
/// sensitivities at an aligned state, whose moment/tilt terms the half grid cannot give.
#[test]
fn tilt_after_aligned_solves_switches_to_the_full_grid() {
    let p = problem(grid(12, 120));
    let c = p.geometry.clearance_m;
    let (mut m, mut f) = pair(&p);
    for st in states(c).iter().take(2) {
        m.solve(st).unwrap();
        f.solve(st).unwrap();
    }
    let tilted = JournalState {
        tilt_x: 0.2 * c / p.geometry.length_m,
        tilt_y: -0.3 * c / p.geometry.length_m,
        ..states(c)[2]
    };
    let a = m.solve(&tilted).unwrap();
    assert!(!m.is_mirrored(), "a tilted solve stayed on the half grid");
    let b = f.solve(&tilted).unwrap();
    let w = compare(&a, &b, p.geometry.length_m);
    assert!(w < TOL, "{w:e}");
    assert!(b.moment_nm[0].abs() > 1e-3 * b.force_n[0].hypot(b.force_n[1]) * 0.04);
    // Also against a fresh full-grid solver (cold start).
    let mut fresh = FilmSolver::with_problem(p.clone(), settings(false)).unwrap();
    let w = compare(&a, &fresh.solve(&tilted).unwrap(), p.geometry.length_m);
    assert!(w < TOL, "fresh: {w:e}");

    // Tilt sensitivities asked for at an aligned state: computed on the half grid.
    let (mut m, mut f) = pair(&p);
    let st = states(c)[1];
    m.solve(&st).unwrap();
    f.solve(&st).unwrap();
    let tilt_on = FilmSettings {
        tilt_sensitivities: true,
        ..settings(true)
    };
    m.set_settings(tilt_on);
    f.set_settings(FilmSettings {
        mirror_symmetry: false,
        ..tilt_on
    });
    let a = m.solve(&st).unwrap();
    assert!(m.is_mirrored());
    let b = f.solve(&st).unwrap();
    let (ja, jb) = (a.sensitivities.unwrap(), b.sensitivities.unwrap());
    let scale = jb.jacobian[2][2].abs().max(jb.jacobian[3][3].abs());
    assert!(scale > 0.0);
    for r in 0..4 {
        for col in 0..4 {
            let d = (ja.jacobian[r][col] - jb.jacobian[r][col]).abs();
            let s = if r < 2 && col < 2 {
                jb.jacobian[0][0].abs().max(jb.jacobian[1][1].abs())
            } else {
                scale
            };
            assert!(
                d < 1e-7 * s,
                "J[{r}][{col}] {} vs {}",
                ja.jacobian[r][col],
                jb.jacobian[r][col]
            );
        }
    }
}

/// Transient: aligned time steps (BDF2 history), then a tilted step: the mirrored solver
/// carries its old levels and warm start across and matches a full-grid solver that took
/// the same steps; an older half-grid checkpoint restored afterwards is mirrored too.
#[test]
fn tilted_step_after_aligned_transient_matches_the_full_grid() {
    let p = problem(grid(8, 64));
    let c = p.geometry.clearance_m;
    let (mut m, mut f) = pair(&p);
    let dt = 8f64.to_radians() / p.speed_rad_s;
    let st0 = JournalState::at(0.0, -0.6 * c);
    for s in [&mut m, &mut f] {
        s.solve(&st0).unwrap();
        s.begin_transient(dt).unwrap();
    }
    let mut guess = st0;
    let mut checkpoint = None;
    for i in 0..4 {
        let ang = -PI / 2.0 + 0.3 * i as f64;
        let w = [20e3 * ang.cos(), 20e3 * ang.sin()];
        let a = m
            .solve_step(w, guess, None, 20e3, StepSettings::default())
            .unwrap();
        let b = f
            .solve_step(w, guess, None, 20e3, StepSettings::default())
            .unwrap();
        m.accept_step();
        f.accept_step();
        let w = compare(&a.solution, &b.solution, p.geometry.length_m);
        assert!(w < TOL, "step {i}: {w:e}");
        guess = a.state;
        if i == 1 {
            checkpoint = Some((
                m.transient_checkpoint().unwrap(),
                f.transient_checkpoint().unwrap(),
            ));
        }
    }
    assert!(m.is_mirrored());
    // An aligned time step with tilt sensitivities (the storage term is in the odd system
    // too), then the tilted one, whose predictor uses the mirrored odd tangent.
    for s in [&mut m, &mut f] {
        let mut set = s.settings();
        set.tilt_sensitivities = true;
        s.set_settings(set);
    }
    let a = m.solve(&guess).unwrap();
    let b = f.solve(&guess).unwrap();
    assert!(m.is_mirrored());
    let w = compare(&a, &b, p.geometry.length_m);
    assert!(w < TOL, "aligned step with tilt sensitivities: {w:e}");
    let tilted = JournalState {
        tilt_x: 0.1 * c / p.geometry.length_m,
        tilt_y: 0.2 * c / p.geometry.length_m,
        ..guess
    };
    let a = m.solve(&tilted).unwrap();
    assert!(!m.is_mirrored());
    let b = f.solve(&tilted).unwrap();
    let w = compare(&a, &b, p.geometry.length_m);
    assert!(w < TOL, "tilted step: {w:e}");
    // Back to the checkpoint taken on the half grid, then the same tilted step again.
    let (cm, cf) = checkpoint.unwrap();
    m.restore_transient(&cm);
    f.restore_transient(&cf);
    let a = m.solve(&tilted).unwrap();
    let b = f.solve(&tilted).unwrap();
    let w = compare(&a, &b, p.geometry.length_m);
    assert!(w < TOL, "tilted step from the checkpoint: {w:e}");
}

/// Leaving the half grid carries the warm start across: right after the switch (the setting
/// turned off) the universal variable is the full solver's, in a steady sequence and in a
/// transient, and the next time step agrees.
#[test]
fn leaving_the_half_grid_keeps_the_warm_start() {
    let p = problem(grid(12, 120));
    let c = p.geometry.clearance_m;
    let close = |a: &[f64], b: &[f64]| {
        assert_eq!(a.len(), b.len());
        let scale = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let d = a
            .iter()
            .zip(b)
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
            / scale;
        eprintln!("warm start difference {d:e}");
        assert!(d < TOL, "warm starts differ by {d:e}");
    };
    let (mut m, mut f) = pair(&p);
    for st in states(c).iter().take(3) {
        m.solve(st).unwrap();
        f.solve(st).unwrap();
    }
    m.set_settings(settings(false));
    assert!(!m.is_mirrored());
    close(&m.state_vector(), &f.state_vector());

    let (mut m, mut f) = pair(&p);
    let dt = 4f64.to_radians() / p.speed_rad_s;
    let st0 = JournalState::at(0.0, -0.6 * c);
    for s in [&mut m, &mut f] {
        s.solve(&st0).unwrap();
        s.begin_transient(dt).unwrap();
    }
    let w = [5e3, -20e3];
    let mut guess = st0;
    for _ in 0..3 {
        let a = m
            .solve_step(w, guess, None, 20e3, StepSettings::default())
            .unwrap();
        f.solve_step(w, guess, None, 20e3, StepSettings::default())
            .unwrap();
        m.accept_step();
        f.accept_step();
        guess = a.state;
    }
    m.set_settings(settings(false));
    assert!(!m.is_mirrored());
    close(&m.state_vector(), &f.state_vector());
    let a = m
        .solve_step(w, guess, None, 20e3, StepSettings::default())
        .unwrap();
    let b = f
        .solve_step(w, guess, None, 20e3, StepSettings::default())
        .unwrap();
    let d = compare(&a.solution, &b.solution, p.geometry.length_m);
    assert!(d < TOL, "step after the switch: {d:e}");
}
