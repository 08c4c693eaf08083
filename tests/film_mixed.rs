//! Mixed lubrication in the film solver: the smooth limit, asperity contact taking part in
//! the load balance, consistency of contact outputs, and the viscosity models inside the solve.

use lubeopt::film::*;
use lubeopt::oil::{database, ViscosityModel};
use lubeopt::surface::{Roughness, SurfaceModel, CONTACT_LAMBDA};
use std::f64::consts::PI;

fn bearing(roughness: Roughness, viscosity: FilmViscosity) -> FilmProblem {
    FilmProblem {
        roughness,
        viscosity,
        ..FilmProblem::representative_main_bearing(Grid::default())
    }
}

#[test]
fn smooth_limit_of_the_rough_film() {
    // σ → 0: H = h/σ → ∞, every flow and shear factor → its smooth value and contact → 0, so
    // the rough solver must reproduce the plain Reynolds solution (to 1e-6: the factors differ
    // from 1 by O(σ²/h²) ≈ 1e-8 at σ = 1 nm).
    let visc = FilmViscosity::isoviscous(0.007);
    let st = JournalState::at(10e-6, -40e-6);
    let smooth =
        FilmSolver::with_problem(bearing(Roughness::smooth(), visc), FilmSettings::default())
            .unwrap()
            .solve(&st)
            .unwrap();
    let rough = FilmSolver::with_problem(
        bearing(Roughness::composite(1e-9), visc),
        FilmSettings::default(),
    )
    .unwrap()
    .solve(&st)
    .unwrap();
    let f = |s: &FilmSolution| s.force_n[0].hypot(s.force_n[1]);
    assert!((f(&smooth) - f(&rough)).abs() < 1e-6 * f(&smooth));
    assert!(
        (smooth.hydraulic_power_w - rough.hydraulic_power_w).abs()
            < 1e-6 * smooth.hydraulic_power_w
    );
    assert_eq!(rough.asperity_power_w, 0.0);
    assert_eq!(rough.contact_ratio, 0.0);
}

#[test]
fn asperity_contact_carries_load_when_the_film_runs_thin() {
    // A heavy load on a rough 0W20 film at 130 °C, 600 rpm, η(T) model (with Barus this load
    // lies beyond the law's divergence, see the next test): the equilibrium enters mixed
    // lubrication.
    // Checks: asperity force and friction appear, the contact ratio counts exactly the cells
    // with h/σ < 4, the total force balances the load, and asperity friction = μ_b·F_n·R·ω
    // within the angular spread of the contact zone (all asperity pressure points near the
    // load line, so |Σ p_a dA| ≤ Σ p_a dA: the friction sum bounds the force norm from above).
    let oil = database().get("SAE 0W20").unwrap();
    let visc = oil.film_viscosity(ViscosityModel::Temperature, 130.0);
    let mut prob = bearing(
        Roughness {
            rq_journal_m: 0.2e-6,
            rq_shell_m: 0.5e-6,
            gamma: 1.0,
        },
        visc,
    );
    prob.speed_rad_s = 600.0 * PI / 30.0;
    let sigma = prob.roughness.sigma_m();
    let mut s = FilmSolver::with_problem(prob.clone(), FilmSettings::default()).unwrap();
    let load = LoadTarget {
        force_n: [0.0, -120_000.0],
    };
    let eq = solve_equilibrium(&mut s, load, None, EquilibriumSettings::default()).unwrap();
    let sol = &eq.solution;
    assert!(
        sol.h_min_m / sigma < CONTACT_LAMBDA,
        "expected mixed lubrication, h/σ = {}",
        sol.h_min_m / sigma
    );
    assert!(sol.asperity_power_w > 0.0 && sol.contact_ratio > 0.0);
    let in_contact = sol
        .film_m
        .iter()
        .filter(|&&h| h / sigma < CONTACT_LAMBDA)
        .count();
    assert!((sol.contact_ratio - in_contact as f64 / sol.film_m.len() as f64).abs() < 1e-15);
    let f = sol.force_n;
    assert!((f[0]).abs() < 1e-6 * 120_000.0 && (f[1] + 120_000.0).abs() < 1e-6 * 120_000.0);
    let fa = sol.asperity_force_n[0].hypot(sol.asperity_force_n[1]);
    let p_expect = prob.contact.mu_boundary * fa * prob.geometry.radius_m * prob.speed_rad_s;
    assert!(sol.asperity_power_w >= p_expect * (1.0 - 1e-12));
    assert!(
        sol.asperity_power_w <= p_expect * 1.2,
        "{} vs {p_expect}",
        sol.asperity_power_w
    );
}

#[test]
fn pressure_viscosity_raises_load_capacity_and_shear_thinning_lowers_it() {
    // At a fixed journal position, Barus (α > 0) can only raise the pressure (the reduced
    // pressure is the α = 0 solution, and p = −ln(1 − αq)/α ≥ q), and Cross thinning (g < 1)
    // raises the Poiseuille conductance, which lowers the film pressure.
    let oil = database().get("SAE 0W20").unwrap();
    let st = JournalState::at(0.0, -40e-6);
    let load = |m: ViscosityModel| {
        let visc = oil.film_viscosity(m, 100.0);
        let sol =
            FilmSolver::with_problem(bearing(Roughness::smooth(), visc), FilmSettings::default())
                .unwrap()
                .solve(&st)
                .unwrap();
        sol.force_n[0].hypot(sol.force_n[1])
    };
    let t = load(ViscosityModel::Temperature);
    let tp = load(ViscosityModel::TemperaturePressure);
    let tps = load(ViscosityModel::TemperaturePressureShear);
    assert!(tp > t, "Barus must raise the load: {tp} vs {t}");
    assert!(tps < tp, "shear thinning must lower it: {tps} vs {tp}");
}

#[test]
fn flow_factors_change_the_film_only_at_small_film_parameter() {
    // The expected gap and flow factors depend on H = h/σ; for σ = 0.5 µm and h_min ≈ 15 µm
    // (H > 30 everywhere) they must change the load by well under 0.1 %.
    let sm = SurfaceModel::new(&Roughness::composite(0.5e-6)).unwrap();
    let ff = sm.flow(15e-6);
    assert!((ff.phi_x - 1.0).abs() < 1e-6 && (ff.h_t_m - 15e-6).abs() < 1e-12);
    let visc = FilmViscosity::isoviscous(0.007);
    let st = JournalState::at(0.0, -40e-6);
    let a = FilmSolver::with_problem(bearing(Roughness::smooth(), visc), FilmSettings::default())
        .unwrap()
        .solve(&st)
        .unwrap();
    let b = FilmSolver::with_problem(
        bearing(Roughness::composite(0.5e-6), visc),
        FilmSettings::default(),
    )
    .unwrap()
    .solve(&st)
    .unwrap();
    let f = |s: &FilmSolution| s.force_n[0].hypot(s.force_n[1]);
    assert!((f(&a) - f(&b)).abs() < 1e-3 * f(&a));
}

#[test]
fn barus_divergence_is_reported_not_returned_as_a_number() {
    // With the pure Barus law (no limit) and α = 1.2e-8 1/Pa the reduced pressure q is bounded
    // by 1/α ≈ 83 MPa; a position whose isoviscous-in-q solution exceeds it has no Barus
    // solution (infinite pressure). The solver must say so.
    let oil = database().get("SAE 0W20").unwrap();
    let mut visc = oil.film_viscosity(ViscosityModel::TemperaturePressure, 130.0);
    visc.barus_limit_pa = f64::INFINITY;
    let mut prob = bearing(Roughness::composite(0.5e-6), visc);
    prob.speed_rad_s = 600.0 * PI / 30.0;
    let mut s = FilmSolver::with_problem(prob.clone(), FilmSettings::default()).unwrap();
    let a = (-70f64).to_radians();
    let at = JournalState::at(0.99 * 55e-6 * a.cos(), 0.99 * 55e-6 * a.sin());
    let r = s.solve(&at);
    assert!(
        matches!(r, Err(FilmError::PiezoviscousDivergence { .. })),
        "{r:?}"
    );
    // The default law holds η constant above its limit (physics.md: Barus is valid to roughly
    // 100–300 MPa): the same film now has a finite pressure above the limit, and its force
    // equals the pressure integral of the isoviscous-in-q solution mapped back through p(q),
    // i.e. the film is the same linear problem in q.
    prob.viscosity.barus_limit_pa = lubeopt::oil::DEFAULT_BARUS_LIMIT_PA;
    let mut s = FilmSolver::with_problem(prob, FilmSettings::default()).unwrap();
    let sol = s.solve(&at).unwrap();
    assert!(
        sol.p_max_pa > lubeopt::oil::DEFAULT_BARUS_LIMIT_PA && sol.p_max_pa.is_finite(),
        "p_max {}",
        sol.p_max_pa
    );
}
