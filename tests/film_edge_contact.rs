//! A tilted journal in asperity contact at one edge: the film's asperity load and minimum film
//! against independent integrals of the rigid gap over the bearing surface, at a fixed journal
//! state (so the Reynolds solution does not enter the comparison).
//!
//! Why this case: the crankshaft tilts the end journals by about 350 µrad under firing, and
//! the Greenwood–Tripp pressure then lives in a strip along the edge narrower than a cell.

use lubeopt::film::*;
use std::f64::consts::PI;

fn grid(n_axial: usize, n_circ: usize) -> Grid {
    Grid { n_axial, n_circ }
}

/// Representative main bearing (c = 55 µm, L = 40 mm, σ = 0.5 µm): the +z edge's gap is
/// −0.77 µm (the nominal surfaces overlap by 1.5σ), the mid-plane's 5.2 µm (no contact).
fn tilted() -> JournalState {
    let c = 55e-6;
    JournalState {
        ex_m: 0.1 * c,
        ey_m: -0.9 * c,
        tilt_x: 0.0,
        tilt_y: -3e-4,
    }
}

fn gap(prob: &FilmProblem, st: &JournalState, theta: f64, z: f64) -> f64 {
    prob.geometry.clearance_m
        - (st.ex_m + st.tilt_x * z) * theta.cos()
        - (st.ey_m + st.tilt_y * z) * theta.sin()
}

/// ∬ p_a(h(θ, z))·(cos θ, sin θ)·R dθ dz by the composite midpoint rule on 7200 × 4000
/// points; p_a varies on 0.14 rad in θ and 2 mm in z here, so its error is below 1e-5.
fn reference_asperity_force(prob: &FilmProblem, st: &JournalState) -> [f64; 2] {
    let (nt, nzr) = (7200, 4000);
    let (l, r) = (prob.geometry.length_m, prob.geometry.radius_m);
    let sigma = prob.roughness.sigma_m();
    let (dt, dz) = (2.0 * PI / nt as f64, l / nzr as f64);
    let mut f = [0.0; 2];
    for i in 0..nt {
        let th = (i as f64 + 0.5) * dt;
        let mut line = 0.0;
        for k in 0..nzr {
            let z = -0.5 * l + (k as f64 + 0.5) * dz;
            line += prob.contact.pressure_pa(gap(prob, st, th, z), sigma);
        }
        f[0] += line * th.cos() * r * dt * dz;
        f[1] += line * th.sin() * r * dt * dz;
    }
    f
}

#[test]
fn the_asperity_load_of_an_edge_contact_matches_the_surface_integral() {
    let st = tilted();
    let reference = {
        let prob = FilmProblem::representative_main_bearing(grid(8, 64));
        reference_asperity_force(&prob, &st)
    };
    let size = reference[0].hypot(reference[1]);
    assert!(size > 100.0, "the case must carry asperity load: {size} N");
    // What is left: the columns in θ are a periodic trapezoid rule (spectrally accurate), the
    // width's composite Gauss rule is good to ~1e-7, and the reference to ~1e-5. Measured
    // errors: 8 × 64 2.6e-4, 12 × 120 and 24 × 240 2.6e-6 (the reference's own). With p_a at
    // the cell centres, 8 × 64 was 54 % low.
    for (g, tol) in [
        (grid(8, 64), 1e-3),
        (grid(12, 120), 1e-4),
        (grid(24, 240), 1e-4),
    ] {
        let prob = FilmProblem::representative_main_bearing(g);
        let sol = FilmSolver::with_problem(prob, FilmSettings::default())
            .unwrap()
            .solve(&st)
            .unwrap();
        let f = sol.asperity_force_n;
        let err = (f[0] - reference[0]).hypot(f[1] - reference[1]) / size;
        eprintln!(
            "{}x{}: asperity force {f:?} N, reference {reference:?}, error {err:.2e}",
            g.n_axial, g.n_circ
        );
        assert!(
            err < tol,
            "{}x{}: error {err} of {size} N",
            g.n_axial,
            g.n_circ
        );
    }
}

#[test]
fn the_minimum_film_of_a_tilted_journal_is_the_gap_at_the_edge() {
    // A rigid shell's gap at z is c − |e(z)|, smallest at the edge the journal tilts into.
    let st = tilted();
    let c = 55e-6;
    let l = 40e-3;
    let (ex, ey) = (st.ex_m + st.tilt_x * 0.5 * l, st.ey_m + st.tilt_y * 0.5 * l);
    let want = c - ex.hypot(ey);
    let want_theta = ey.atan2(ex).rem_euclid(2.0 * PI);
    for g in [grid(8, 64), grid(12, 120), grid(24, 240)] {
        let prob = FilmProblem::representative_main_bearing(g);
        assert_eq!(prob.geometry.clearance_m, c);
        assert_eq!(prob.geometry.length_m, l);
        let sol = FilmSolver::with_problem(prob, FilmSettings::default())
            .unwrap()
            .solve(&st)
            .unwrap();
        // The parabola through three columns misses the cosine's minimum by O(e·Δθ⁴): 0.1 nm
        // on 64 columns. (The edge cells' centres lie tilt·Δz/2 = 0.75 µm higher on 8 × 64.)
        assert!(
            (sol.h_min_m - want).abs() < 1e-9,
            "{}x{}: h_min {} against {want}",
            g.n_axial,
            g.n_circ,
            sol.h_min_m
        );
        assert_eq!(sol.h_min_z_m, 0.5 * l);
        let dth = 2.0 * PI / g.n_circ as f64;
        assert!(
            (sol.h_min_theta_rad - want_theta).abs() < 0.05 * dth,
            "θ {} against {want_theta}",
            sol.h_min_theta_rad
        );
    }
}
