//! Validation of the steady film solver against closed forms, published finite-bearing tables,
//! an independent 1-D reference solver and conservation laws. Each tolerance says why.

use lubeopt::film::*;
use lubeopt::surface::{AsperityModel, Contact, Roughness};
use std::f64::consts::PI;
use std::sync::Arc;

fn grid() -> Grid {
    Grid::default()
}

/// Short-bearing (Ocvirk, half-Sommerfeld) Sommerfeld number and attitude (physics.md §6).
fn ocvirk(l_over_d: f64, eps: f64) -> (f64, f64) {
    let root = (PI * PI * (1.0 - eps * eps) + 16.0 * eps * eps).sqrt();
    let s = (1.0 / PI) * (1.0 / l_over_d).powi(2) * (1.0 - eps * eps).powi(2) / (eps * root);
    let phi = (PI * (1.0 - eps * eps).sqrt() / (4.0 * eps))
        .atan()
        .to_degrees();
    (s, phi)
}

#[test]
fn short_bearing_limit_matches_ocvirk() {
    // physics.md: at L/D = 1/4, ε = 0.4 a finite solution is within ~4 % in S and 0.5° in φ;
    // the error must shrink as L/D → 0 (the finite solution converges to Ocvirk's).
    let mut prev = f64::INFINITY;
    for ld in [0.25, 0.125, 0.0625] {
        let p = chart_point(ld, 0.4, grid()).unwrap();
        let (s, phi) = ocvirk(ld, 0.4);
        let err = (p.sommerfeld - s).abs() / s;
        assert!(err < 0.04, "L/D {ld}: S {} vs Ocvirk {s}", p.sommerfeld);
        assert!(
            (p.attitude_deg - phi).abs() < 0.5,
            "L/D {ld}: φ {} vs {phi}",
            p.attitude_deg
        );
        assert!(err < prev, "error must decrease with L/D");
        prev = err;
    }
    // At L/D = 1/16 the end-leakage-dominated film is Ocvirk's to better than 0.5 %.
    assert!(prev < 5e-3, "S error at L/D = 1/16: {prev}");
}

/// Independent reference: the infinitely long bearing with Swift–Stieber (Reynolds) rupture,
/// fed at ambient pressure at the maximum film (θ = π with the journal displaced along +x).
/// Full film: H³ dP/dθ = H − H*, P(π) = 0, and P = dP/dθ = 0 at rupture where H = H*.
/// Returns (S, attitude in degrees), S = 1/(6π|F̄|) with P = p/(6ηω(R/c)²).
fn long_bearing_reference(eps: f64) -> (f64, f64) {
    let h = |t: f64| 1.0 - eps * t.cos();
    let n = 20_000;
    let integrate = |hstar: f64| -> (f64, Vec<(f64, f64)>) {
        // Rupture angle in the divergent part after the minimum film at 2π.
        let tc = 2.0 * PI + ((1.0 - hstar) / eps).clamp(-1.0, 1.0).acos();
        let dt = (tc - PI) / n as f64;
        let mut p = 0.0;
        let mut pts = Vec::with_capacity(n + 1);
        pts.push((PI, 0.0));
        let f = |t: f64| (h(t) - hstar) / h(t).powi(3);
        for i in 0..n {
            let t0 = PI + i as f64 * dt;
            // Simpson on each sub-interval.
            p += dt / 6.0 * (f(t0) + 4.0 * f(t0 + 0.5 * dt) + f(t0 + dt));
            pts.push((t0 + dt, p));
        }
        (p, pts)
    };
    let (mut lo, mut hi) = (1.0 - eps + 1e-12, 1.0 + eps - 1e-12);
    // P at rupture is positive for H* too small (not enough pressure drop) and negative for
    // H* too large; bisect.
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if integrate(mid).0 > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let (_, pts) = integrate(0.5 * (lo + hi));
    let (mut fx, mut fy) = (0.0, 0.0);
    for w in pts.windows(2) {
        let (t0, p0) = w[0];
        let (t1, p1) = w[1];
        let dt = t1 - t0;
        fx += 0.5 * (p0 * t0.cos() + p1 * t1.cos()) * dt;
        fy += 0.5 * (p0 * t0.sin() + p1 * t1.sin()) * dt;
    }
    let s = 1.0 / (6.0 * PI * fx.hypot(fy));
    let att = (-fy.atan2(fx)).to_degrees();
    (s, att)
}

#[test]
fn long_bearing_limit_matches_one_dimensional_reference() {
    // The finite solution tends to the long-bearing one as L/D → ∞ with an end-leakage error
    // of order D/L: require the error to fall with L/D (roughly halving per doubling) and to be
    // below 2 % in S and 0.5° in φ at L/D = 32 (measured 1.5 %, 4.2 % at 16, 10.7 % at 8).
    let eps = 0.6;
    let (s_ref, att_ref) = long_bearing_reference(eps);
    let mut prev = f64::INFINITY;
    for ld in [8.0, 16.0, 32.0] {
        let g = Grid {
            n_axial: 24,
            n_circ: 240,
        };
        let p = chart_point(ld, eps, g).unwrap();
        let err = (p.sommerfeld - s_ref).abs() / s_ref;
        assert!(
            err < 0.7 * prev,
            "L/D {ld}: error {err} did not fall like D/L"
        );
        prev = err;
        if ld == 32.0 {
            assert!(err < 0.02, "S {} vs long-bearing {s_ref}", p.sommerfeld);
            assert!(
                (p.attitude_deg - att_ref).abs() < 0.5,
                "φ {} vs {att_ref}",
                p.attitude_deg
            );
        }
    }
}

#[test]
fn raimondi_boyd_full_bearing_l_over_d_one() {
    // Raimondi & Boyd (1958) 360° bearing, L/D = 1, as tabulated in Shigley's design-chart
    // tables: (h0/c, S, φ deg, (r/c)f, Q/(rcNL), Qs/Q, P/pmax). Their finite-difference grid
    // was coarse and values are given to three digits: tolerances 2.5 % (S, f, Q), 0.6° (φ),
    // 0.03 (Qs/Q), 5 % (P/pmax: the peak is grid-sensitive at high ε).
    let table = [
        (0.8, 0.631, 73.82, 12.8, 3.59, 0.280, 0.529),
        (0.6, 0.264, 63.10, 5.79, 4.02, 0.519, 0.484),
        (0.4, 0.121, 50.58, 3.22, 4.33, 0.680, 0.415),
        (0.2, 0.0446, 36.24, 1.70, 4.62, 0.842, 0.323),
    ];
    for (hc, s, phi, f, q, qs, pr) in table {
        let p = chart_point(1.0, 1.0 - hc, grid()).unwrap();
        let rel = |a: f64, b: f64| (a - b).abs() / b;
        assert!(
            rel(p.sommerfeld, s) < 0.025,
            "h/c {hc}: S {} vs {s}",
            p.sommerfeld
        );
        assert!(
            (p.attitude_deg - phi).abs() < 0.6,
            "h/c {hc}: φ {} vs {phi}",
            p.attitude_deg
        );
        assert!(
            rel(p.friction_variable, f) < 0.025,
            "h/c {hc}: f {} vs {f}",
            p.friction_variable
        );
        assert!(
            rel(p.flow_variable, q) < 0.025,
            "h/c {hc}: Q {} vs {q}",
            p.flow_variable
        );
        assert!(
            (p.side_flow_ratio - qs).abs() < 0.03,
            "h/c {hc}: Qs/Q {} vs {qs}",
            p.side_flow_ratio
        );
        assert!(
            rel(p.p_ratio, pr) < 0.05,
            "h/c {hc}: P/pmax {} vs {pr}",
            p.p_ratio
        );
        assert!((p.h_min_over_c - hc).abs() < 1e-12);
    }
}

#[test]
fn friction_identity_of_full_film_shear() {
    // With Couette shear over the whole circumference, the friction force is exactly
    // ηUL·2πR/(c√(1−ε²)) + (e/2)·W·sin φ (integrate the pressure term by parts), i.e.
    // (r/c)f = 2π²S/√(1−ε²) + (ε/2) sin φ (physics.md §6). The discrete sums reproduce it to
    // the quadrature error of the midpoint rule on a smooth periodic integrand (≪ 0.5 %).
    for (ld, eps) in [(0.5, 0.3), (1.0, 0.6), (2.0, 0.8)] {
        let p = chart_point(ld, eps, grid()).unwrap();
        let expect = 2.0 * PI * PI * p.sommerfeld / (1.0f64 - eps * eps).sqrt()
            + 0.5 * eps * p.attitude_deg.to_radians().sin();
        let rel = (p.friction_variable - expect).abs() / expect;
        assert!(
            rel < 5e-3,
            "L/D {ld} ε {eps}: {} vs {expect}",
            p.friction_variable
        );
        // Shear only on the oil fraction can only lower the friction.
        assert!(p.friction_variable_film < p.friction_variable);
    }
}

/// The representative main bearing, smooth and isoviscous (8 mPa·s), with a 10° groove.
fn grooved_problem(grid: Grid) -> FilmProblem {
    let mut p = FilmProblem::representative_main_bearing(grid);
    p.supply[0].feature = SupplyFeature::AxialGroove {
        center_rad: PI / 2.0,
        width_rad: 10f64.to_radians(),
    };
    p.roughness = Roughness::smooth();
    p.contact = Contact::new(AsperityModel::Exact, 1e11);
    p.viscosity = FilmViscosity::isoviscous(0.008);
    p
}

#[test]
fn steady_mass_conservation() {
    // Finite volumes conserve mass exactly at a converged solution: what the groove delivers
    // leaves through the edges, to 1e-6 relative (the requirement; round-off is ~1e-14).
    let mut s = FilmSolver::with_problem(grooved_problem(grid()), FilmSettings::default()).unwrap();
    for (ex, ey) in [(0.0, -30e-6), (20e-6, -35e-6), (-10e-6, -45e-6)] {
        let sol = s.solve(&JournalState::at(ex, ey)).unwrap();
        let rel = (sol.supply_flow_m3_s - sol.edge_flow_m3_s).abs() / sol.edge_flow_m3_s;
        assert!(
            rel < 1e-6,
            "supply {} edge {}",
            sol.supply_flow_m3_s,
            sol.edge_flow_m3_s
        );
        assert!(sol.edge_flow_m3_s > 0.0);
    }
}

#[test]
fn aligned_journal_is_symmetric_about_mid_plane() {
    // An aligned journal has a film symmetric in z: pressures mirror to round-off and the
    // moments vanish relative to force × width.
    let g = grid();
    let mut s = FilmSolver::with_problem(grooved_problem(g), FilmSettings::default()).unwrap();
    let sol = s.solve(&JournalState::at(15e-6, -35e-6)).unwrap();
    let nz = g.n_axial;
    let pmax = sol.p_max_pa;
    for j in 0..g.n_circ {
        for k in 0..nz / 2 {
            let a = sol.pressure_pa[j * nz + k];
            let b = sol.pressure_pa[j * nz + nz - 1 - k];
            assert!(
                (a - b).abs() <= 1e-9 * pmax,
                "asymmetry at j {j} k {k}: {a} vs {b}"
            );
        }
    }
    let f = sol.force_n[0].hypot(sol.force_n[1]);
    let m = sol.moment_nm[0].hypot(sol.moment_nm[1]);
    assert!(m < 1e-9 * f * 0.04, "moment {m} for force {f}");
}

#[test]
fn grid_convergence_24x240_vs_48x480() {
    // The paper's grid study: < 1 % change beyond 24 × 240. Same journal position on both.
    let coarse = grid();
    let fine = Grid {
        n_axial: 48,
        n_circ: 480,
    };
    let state = JournalState::at(20e-6, -38e-6);
    let a = FilmSolver::with_problem(grooved_problem(coarse), FilmSettings::default())
        .unwrap()
        .solve(&state)
        .unwrap();
    let b = FilmSolver::with_problem(grooved_problem(fine), FilmSettings::default())
        .unwrap()
        .solve(&state)
        .unwrap();
    let fa = a.force_n[0].hypot(a.force_n[1]);
    let fb = b.force_n[0].hypot(b.force_n[1]);
    assert!((fa - fb).abs() / fb < 0.01, "load {fa} vs {fb}");
    assert!(
        (a.p_max_pa - b.p_max_pa).abs() / b.p_max_pa < 0.01,
        "p_max {} vs {}",
        a.p_max_pa,
        b.p_max_pa
    );
}

fn check_sensitivities(prob: FilmProblem, base: JournalState, steps: [f64; 4]) {
    let mut s = FilmSolver::with_problem(prob, FilmSettings::default()).unwrap();
    let sol = s.solve(&base).unwrap();
    let jac = sol.sensitivities.unwrap().jacobian;
    for (col, h) in steps.iter().enumerate() {
        let mut plus = base;
        let mut minus = base;
        let comp = |st: &mut JournalState, d: f64| match col {
            0 => st.ex_m += d,
            1 => st.ey_m += d,
            2 => st.tilt_x += d,
            _ => st.tilt_y += d,
        };
        comp(&mut plus, *h);
        comp(&mut minus, -*h);
        let sp = s.solve(&plus).unwrap();
        let sm = s.solve(&minus).unwrap();
        let out = |x: &FilmSolution| [x.force_n[0], x.force_n[1], x.moment_nm[0], x.moment_nm[1]];
        let (op, om) = (out(&sp), out(&sm));
        let scale_f = jac[0][col].abs().max(jac[1][col].abs());
        let scale_m = jac[2][col].abs().max(jac[3][col].abs());
        for row in 0..4 {
            let fd = (op[row] - om[row]) / (2.0 * h);
            let scale = if row < 2 { scale_f } else { scale_m };
            assert!(
                (fd - jac[row][col]).abs() <= 0.01 * scale,
                "d out{row}/d s{col}: analytic {} vs fd {fd}",
                jac[row][col]
            );
        }
    }
}

#[test]
fn sensitivities_include_asperity_contact() {
    // Rough surfaces deep in mixed lubrication (h_min/σ ≈ 1.5): the asperity force's
    // derivative enters the Jacobian directly (dp_a/dh); same tolerance as below.
    let mut prob = grooved_problem(grid());
    prob.roughness = Roughness::composite(0.5e-6);
    prob.speed_rad_s = 600.0 * PI / 30.0;
    let a = (-70f64).to_radians();
    let e = 55e-6 - 0.8e-6;
    let base = JournalState {
        ex_m: e * a.cos(),
        ey_m: e * a.sin(),
        tilt_x: 0.0,
        tilt_y: 5e-6,
    };
    check_sensitivities(prob, base, [2e-9, 2e-9, 5e-7, 5e-7]);
}

#[test]
fn sensitivities_match_finite_differences() {
    // The factorization-based derivatives must equal central differences of re-solved forces
    // to the differencing error (steps ~1e-4·c: error ~1e-6 relative away from branch changes;
    // allow 1 % because a cavitation boundary crossing a cell moves the force by a cell's worth).
    let mut prob = grooved_problem(grid());
    prob.viscosity = FilmViscosity {
        eta0_pas: 0.008,
        alpha_per_pa: 1.5e-8,
        cross: None,
        barus_limit_pa: lubeopt::oil::DEFAULT_BARUS_LIMIT_PA,
    };
    let base = JournalState {
        ex_m: 12e-6,
        ey_m: -36e-6,
        tilt_x: 1e-4,
        tilt_y: -2e-4,
    };
    check_sensitivities(prob, base, [5e-9, 5e-9, 5e-6, 5e-6]);
}

#[test]
fn equilibrium_carries_the_load_and_follows_the_feed_convention() {
    // Both feed conventions: the converged position carries the load to the tolerance, and
    // the design-chart feed gives the same ε as the chart mode at that Sommerfeld number.
    let pattern = Arc::new(FilmPattern::new(grid()).unwrap());
    let mut prob = grooved_problem(grid());
    let load = LoadTarget {
        force_n: [2000.0, -15000.0],
    };
    let mut s = FilmSolver::new(prob.clone(), pattern.clone(), FilmSettings::default()).unwrap();
    let eq = solve_equilibrium(&mut s, load, None, EquilibriumSettings::default()).unwrap();
    let f = eq.solution.force_n;
    assert!((f[0] - 2000.0).abs() < 1e-6 * 15000.0 && (f[1] + 15000.0).abs() < 1e-6 * 15000.0);
    prob.supply = vec![Supply {
        feature: SupplyFeature::MaxFilmLine,
        pressure_pa: 0.0,
    }];
    let mut s2 = FilmSolver::new(prob.clone(), pattern, FilmSettings::default()).unwrap();
    let eq2 = solve_equilibrium(&mut s2, load, None, EquilibriumSettings::default()).unwrap();
    let g = prob.geometry;
    let chart = chart_point(
        g.length_m / (2.0 * g.radius_m),
        eq2.eccentricity_ratio,
        grid(),
    )
    .unwrap();
    let w = 2000f64.hypot(15000.0);
    let s_eq = (g.radius_m / g.clearance_m).powi(2) * 0.008 * (1900.0 / 60.0)
        / (w / (g.length_m * 2.0 * g.radius_m));
    assert!(
        (chart.sommerfeld - s_eq).abs() / s_eq < 1e-6,
        "{} vs {s_eq}",
        chart.sommerfeld
    );
    assert!((chart.attitude_deg - eq2.attitude_rad.to_degrees()).abs() < 1e-4);
}
