//! A feed groove in the loaded zone: the film must not depend on where the grid happens to
//! put the groove's edges.
//!
//! The groove holds the supply pressure up to its physical edge, and the film builds its
//! pressure from there. A feed cell's value sits at its centre, so a solver that treats the
//! feed cells as the groove moves the edge by up to a cell as the grid changes: on 120 cells
//! (3°) a 5° groove became 3° wide and the land towards the minimum film 2.5° longer. With
//! the groove 12.5° upstream of the minimum film at ε = 0.97 that changed the load capacity
//! by +42 % against a fine grid, and by ±14 % as the same physical problem was rotated
//! against the grid (BENCHMARKS.md, session 13). The solver now lets the edge faces'
//! transmissibilities reach to the physical edge (`FilmProblem::groove_edge_faces`).
//!
//! A circumferential groove has the same correction across the width (`groove_edge_rows`).
//!
//! References are the solver itself on a grid 16× finer (1920 cells, 0.19°), and the
//! rotation invariance of the physics: rotating the groove and the journal together by any
//! angle rotates the force with them and leaves its size unchanged.

use lubeopt::film::*;

/// Film of the representative main bearing (8 axial cells, mirror half) with a 5° groove at
/// `groove_deg`, the journal at eccentricity ratio `eps` with its minimum film at `min_deg`:
/// returns the load |W| (N) and its direction (degrees).
fn load(n_circ: usize, groove_deg: f64, min_deg: f64, eps: f64) -> (f64, f64) {
    let mut p = FilmProblem::representative_main_bearing(Grid { n_axial: 8, n_circ });
    p.supply[0].feature = SupplyFeature::AxialGroove {
        center_rad: groove_deg.to_radians(),
        width_rad: 5f64.to_radians(),
    };
    let c = p.geometry.clearance_m;
    let mut s = FilmSolver::with_problem(p, FilmSettings::default()).unwrap();
    let phi = min_deg.to_radians();
    let sol = s
        .solve(&JournalState::at(eps * c * phi.cos(), eps * c * phi.sin()))
        .unwrap();
    let [fx, fy] = sol.force_n;
    (fx.hypot(fy), fy.atan2(fx).to_degrees())
}

/// Groove at 90°, minimum film at 105° (15° downstream of the groove centre, 12.5° of land),
/// as in the end main bearings' critical film of the default engine.
const GROOVE: f64 = 90.0;
const MIN_FILM: f64 = 105.0;

#[test]
fn rotating_the_problem_against_the_grid_leaves_the_load_unchanged() {
    for (n_circ, eps, tol) in [
        // Measured spread: 3.3 % (120 cells) and 0.8 % (240) at ε = 0.97, 1.4 % and 0.7 % at
        // 0.9; before the edge correction 28 % and 17 % (0.97), 43 % and 24 % (0.9). What is
        // left is the resolution of the pressure rise over the land, 4 cells on 120.
        (120, 0.97, 0.05),
        (240, 0.97, 0.015),
        (120, 0.9, 0.03),
        (240, 0.9, 0.015),
    ] {
        let dth = 360.0 / n_circ as f64;
        let runs: Vec<(f64, f64)> = [0.0, 0.25, 0.5, 0.75]
            .iter()
            .map(|f| {
                let r = f * dth;
                let (w, a) = load(n_circ, GROOVE + r, MIN_FILM + r, eps);
                (w, a - r)
            })
            .collect();
        let wmax = runs.iter().map(|r| r.0).fold(f64::MIN, f64::max);
        let wmin = runs.iter().map(|r| r.0).fold(f64::MAX, f64::min);
        let spread = wmax / wmin - 1.0;
        assert!(
            spread < tol,
            "{n_circ} cells, ε {eps}: load varies by {:.1} % as the problem turns against the \
             grid (allowed {:.1} %): {runs:?}",
            100.0 * spread,
            100.0 * tol
        );
        // The direction turns with the problem (within half a degree: 1/6 of a cell on 120).
        let amax = runs.iter().map(|r| r.1).fold(f64::MIN, f64::max);
        let amin = runs.iter().map(|r| r.1).fold(f64::MAX, f64::min);
        assert!(amax - amin < 0.5, "{n_circ} cells, ε {eps}: {runs:?}");
    }
}

#[test]
fn the_load_converges_with_the_circumferential_grid() {
    let (w_ref, a_ref) = load(1920, GROOVE, MIN_FILM, 0.97);
    // Measured against 1920 cells: −1.5 %, +0.48 %, +0.06 %, +0.02 % (before the correction
    // +42 %, +17 %, +4.3 %, +4.4 %: the edge then sat at the same cell centre on 480 and 960).
    // Allowed: the measured error with a margin, falling at least as fast as first order.
    for (n_circ, tol) in [(120, 0.025), (240, 0.01), (480, 0.003)] {
        let (w, a) = load(n_circ, GROOVE, MIN_FILM, 0.97);
        let err = (w / w_ref - 1.0).abs();
        assert!(
            err < tol,
            "{n_circ} cells: |W| {w:.1} N vs {w_ref:.1} N on 1920 ({:.2} %, allowed {:.2} %)",
            100.0 * err,
            100.0 * tol
        );
        assert!(
            (a - a_ref).abs() < 0.5,
            "{n_circ} cells: direction {a} vs {a_ref}"
        );
    }
}

#[test]
fn a_groove_narrower_than_a_cell_still_feeds_and_keeps_its_edges() {
    // A 1° groove on 3° cells: one feed column, both edges inside it. Rotating the problem
    // by a third of a cell must still leave the load nearly unchanged (the edges are where
    // the groove says, the feed column where the grid allows).
    let narrow = |n_circ: usize, r: f64| {
        let mut p = FilmProblem::representative_main_bearing(Grid { n_axial: 8, n_circ });
        p.supply[0].feature = SupplyFeature::AxialGroove {
            center_rad: (GROOVE + r).to_radians(),
            width_rad: 1f64.to_radians(),
        };
        let c = p.geometry.clearance_m;
        let mut s = FilmSolver::with_problem(p, FilmSettings::default()).unwrap();
        let phi = (MIN_FILM + r).to_radians();
        let sol = s
            .solve(&JournalState::at(0.9 * c * phi.cos(), 0.9 * c * phi.sin()))
            .unwrap();
        assert!(sol.supply_flow_m3_s > 0.0, "the groove feeds");
        sol.force_n[0].hypot(sol.force_n[1])
    };
    let w0 = narrow(120, 0.0);
    let w1 = narrow(120, 1.0);
    let w_fine = narrow(960, 0.0);
    for w in [w0, w1] {
        // Measured within 0.9 % of the 960-cell film (before the correction +6 % and +25 %);
        // allowed 3 %.
        assert!(
            (w / w_fine - 1.0).abs() < 0.03,
            "{w} vs {w_fine} on 960 cells"
        );
    }
}

#[test]
fn a_circumferential_groove_keeps_its_edges_across_the_width() {
    // A 4 mm circumferential groove in the 40 mm bearing, at the mid-plane (mirror half grid)
    // and 5 mm off it (full grid), journal at ε 0.8: the load against 192 rows across.
    // Measured after the correction: 16 rows +3.2 % / +2.6 %, 24 rows +1.5 % / +1.2 %, 48 rows
    // +0.20 % / +0.17 %; before it +13 % / +11 %, +20 % / +17 %, +12 % / +11 % (the edges
    // snapped to the row centres, and did not settle with refinement).
    let load = |n_axial: usize, z_m: f64| {
        let mut p = FilmProblem::representative_main_bearing(Grid {
            n_axial,
            n_circ: 120,
        });
        p.supply[0].feature = SupplyFeature::CircumferentialGroove { z_m, width_m: 4e-3 };
        let c = p.geometry.clearance_m;
        let mut s = FilmSolver::with_problem(p, FilmSettings::default()).unwrap();
        let phi = 250f64.to_radians();
        let sol = s
            .solve(&JournalState::at(0.8 * c * phi.cos(), 0.8 * c * phi.sin()))
            .unwrap();
        sol.force_n[0].hypot(sol.force_n[1])
    };
    for z_m in [0.0, 5e-3] {
        let w_ref = load(192, z_m);
        for (n_axial, tol) in [(16, 0.04), (24, 0.02), (48, 0.005)] {
            let err = (load(n_axial, z_m) / w_ref - 1.0).abs();
            assert!(
                err < tol,
                "groove at z {z_m} m, {n_axial} rows: {:.2} % off 192 rows (allowed {:.1} %)",
                100.0 * err,
                100.0 * tol
            );
        }
    }
}
