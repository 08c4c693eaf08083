//! Edge relief of the shell bore (`BearingGeometry::edge_relief`) against bounds that follow
//! from the Reynolds equation, not from the implementation:
//! - at a fixed journal position a relieved bore carries less than the plain bore of the same
//!   width (the gap is larger everywhere, and the smooth film's pressure falls with a wider
//!   gap downstream of the wedge) and more than a plain bore only as wide as the unrelieved
//!   land (the relief zone still carries some pressure); a shallower relief lies closer to
//!   the plain bore;
//! - a tilted journal's thinnest film leaves the edge for the relief's start, and the film
//!   there is thicker than at the plain bore's edge;
//! - the relief is mirror-symmetric, so the half-grid solver gives the full grid's answers.

use lubeopt::film::*;

/// The representative main bearing (its groove at θ = 90°) as a smooth, isoviscous film.
fn problem(grid: Grid, length_m: f64, relief: EdgeRelief) -> FilmProblem {
    let mut p = FilmProblem::representative_main_bearing(grid);
    p.roughness = lubeopt::surface::Roughness::composite(0.0);
    p.geometry.length_m = length_m;
    p.geometry.edge_relief = relief;
    p
}

fn force(p: FilmProblem, s: &JournalState, mirror: bool) -> FilmSolution {
    let settings = FilmSettings {
        mirror_symmetry: mirror,
        ..FilmSettings::default()
    };
    let mut film = FilmSolver::with_problem(p, settings).unwrap();
    film.solve(s).unwrap()
}

const GRID: Grid = Grid {
    n_axial: 24,
    n_circ: 240,
};

fn relief(depth_um: f64, width_mm: f64) -> EdgeRelief {
    EdgeRelief {
        depth_m: depth_um * 1e-6,
        width_m: width_mm * 1e-3,
    }
}

#[test]
fn the_profile_is_zero_on_the_land_and_the_depth_at_the_edge() {
    let r = relief(10.0, 3.0);
    let l = 0.04;
    assert_eq!(r.gap_m(0.0, l), 0.0);
    assert_eq!(r.gap_m(0.017, l), 0.0);
    assert_eq!(r.gap_m(-0.017, l), 0.0);
    assert!((r.gap_m(0.02, l) - 10e-6).abs() < 1e-18);
    // Parabolic: a quarter of the depth halfway into the zone, either edge.
    assert!((r.gap_m(0.0185, l) - 2.5e-6).abs() < 1e-12);
    assert!((r.gap_m(-0.0185, l) - 2.5e-6).abs() < 1e-12);
    assert!(!EdgeRelief::NONE.is_active());
    assert_eq!(EdgeRelief::NONE.gap_m(0.02, l), 0.0);
}

#[test]
fn a_relieved_bore_carries_between_the_plain_bore_and_its_unrelieved_land() {
    let c = 55e-6;
    // Loaded towards −y (the groove at θ = 90° sits in the unloaded half), ε = 0.8.
    let s = JournalState::at(0.0, -0.8 * c);
    let load = |p: FilmProblem| {
        let f = force(p, &s, true).force_n;
        f[0].hypot(f[1])
    };
    let plain = load(problem(GRID, 0.04, EdgeRelief::NONE));
    let deep = load(problem(GRID, 0.04, relief(10.0, 3.0)));
    let shallow = load(problem(GRID, 0.04, relief(2.0, 3.0)));
    // The land alone: 34 mm wide (24 cells on it instead of 24 on 40 mm: the discretization
    // error of either is ~0.1 %, far inside the gaps asserted below).
    let land = load(problem(GRID, 0.034, EdgeRelief::NONE));
    assert!(
        land < deep && deep < shallow && shallow < plain,
        "{land} {deep} {shallow} {plain}"
    );
    // Not trivially close to either bound: the relief removes a real part of the edge load.
    assert!((plain - deep) > 0.02 * plain, "{deep} vs {plain}");
    assert!((deep - land) > 0.02 * plain, "{deep} vs {land}");
}

#[test]
fn a_tilted_journal_runs_thinnest_where_the_relief_starts() {
    let c = 55e-6;
    // Tilt that takes the edge z = +L/2 within 2 µm of the shell: e(z) = e0 + γ·z.
    let s = JournalState {
        ex_m: 0.0,
        ey_m: -0.7 * c,
        tilt_x: 0.0,
        tilt_y: -(0.3 * c - 2e-6) / 0.02,
    };
    let plain = force(problem(GRID, 0.04, EdgeRelief::NONE), &s, true);
    let relieved = force(problem(GRID, 0.04, relief(10.0, 3.0)), &s, true);
    // Plain bore: the thinnest film at the edge itself.
    assert_eq!(plain.h_min_z_m, 0.02);
    // Relieved: near where the relief starts (17 mm), and thicker than the plain bore's edge
    // film.
    assert!(
        (relieved.h_min_z_m - 0.017).abs() < 1.7e-3,
        "{}",
        relieved.h_min_z_m
    );
    assert!(relieved.h_min_m > plain.h_min_m + 0.5e-6);
    // Closed form: the gap at the line of centres (e_x = 0), c − |e(z)| + relief(z), is convex
    // in z; its minimum by a scan of 200 000 points over the width (spacing 0.2 µm: the
    // profile's curvature 2·depth/width² puts the scan within 1e-15 m of it).
    let gap = |z: f64| c - (s.ey_m + s.tilt_y * z).abs() + relief(10.0, 3.0).gap_m(z, 0.04);
    let (want, want_z) = (0..=200_000)
        .map(|i| -0.02 + 0.04 * i as f64 / 200_000.0)
        .map(|z| (gap(z), z))
        .fold((f64::INFINITY, 0.0), |a, b| if b.0 < a.0 { b } else { a });
    // The golden-section search in z is exact to ~1e-9 of a cell; the parabola in θ through
    // three columns misses the cosine's minimum by O(e·Δθ⁴) ≈ 1e-13 m on 240 columns.
    assert!(
        (relieved.h_min_m - want).abs() < 1e-10,
        "{} vs {want}",
        relieved.h_min_m
    );
    assert!(
        (relieved.h_min_z_m - want_z).abs() < 1e-5,
        "z {} vs {want_z}",
        relieved.h_min_z_m
    );
}

#[test]
fn the_relief_keeps_the_mirror_symmetry() {
    let c = 55e-6;
    let s = JournalState::at(0.3 * c, -0.75 * c);
    let p = problem(
        Grid {
            n_axial: 16,
            n_circ: 120,
        },
        0.04,
        relief(8.0, 4.0),
    );
    let half = force(p.clone(), &s, true);
    let full = force(p, &s, false);
    // Same discrete equations; round-off of another elimination order, amplified at most to
    // the Newton tolerance (1e-10): 1e-8 of the force.
    let scale = full.force_n[0].hypot(full.force_n[1]);
    for k in 0..2 {
        assert!(
            (half.force_n[k] - full.force_n[k]).abs() < 1e-8 * scale,
            "{:?} vs {:?}",
            half.force_n,
            full.force_n
        );
    }
    assert!((half.h_min_m - full.h_min_m).abs() < 1e-12);
}
