//! The transient (backward-Euler, mass-conserving) film: squeeze against the short-bearing
//! closed form, and the discrete mass balance of a step.

use lubeopt::film::*;
use lubeopt::surface::{AsperityModel, Contact, Roughness};
use std::f64::consts::PI;

fn squeeze_problem(l_over_d: f64) -> FilmProblem {
    let r = 0.05;
    FilmProblem {
        geometry: BearingGeometry {
            radius_m: r,
            length_m: l_over_d * 2.0 * r,
            clearance_m: 50e-6,
            edge_relief: EdgeRelief::NONE,
        },
        grid: Grid {
            n_axial: 24,
            n_circ: 240,
        },
        // A one-cell vent at ambient pressure on the receding side, where the closed form has
        // p = 0 anyway: it only gives the cavitated zone access to oil.
        supply: vec![Supply {
            feature: SupplyFeature::Hole {
                center_rad: PI,
                z_m: 0.0,
                diameter_m: 1e-4,
            },
            pressure_pa: 0.0,
        }],
        roughness: Roughness::smooth(),
        contact: Contact::new(AsperityModel::Exact, 1e11),
        viscosity: FilmViscosity::isoviscous(0.01),
        speed_rad_s: 0.0,
        compliance: None,
        fe_compliance: None,
    }
}

/// Short-bearing pure squeeze, half film (cavitated where the gap opens):
/// W = (η·ė·R·L³/c³)·∫_{−π/2}^{π/2} cos²θ/(1 − ε cos θ)³ dθ, by Simpson's rule.
fn short_squeeze_load(eta: f64, e_dot: f64, r: f64, l: f64, c: f64, eps: f64) -> f64 {
    let n = 20_000;
    let (a, b) = (-PI / 2.0, PI / 2.0);
    let hstep = (b - a) / n as f64;
    let f = |t: f64| t.cos().powi(2) / (1.0 - eps * t.cos()).powi(3);
    let mut sum = f(a) + f(b);
    for i in 1..n {
        sum += f(a + i as f64 * hstep) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    eta * e_dot * r * l.powi(3) / c.powi(3) * sum * hstep / 3.0
}

#[test]
fn pure_squeeze_matches_short_bearing_closed_form() {
    // Journal approaching along +x without rotation, from a full film. With h linear in e,
    // the backward-Euler storage term of a full cell is exactly −ė·cos θ, so one step
    // reproduces the squeeze solution at the new position. At L/D = 1/8 the short-bearing
    // theory is within ~1 % of a finite bearing; allow 2 % for that and the grid.
    let prob = squeeze_problem(0.125);
    let g = prob.geometry;
    let mut s = FilmSolver::with_problem(prob, FilmSettings::default()).unwrap();
    let eps0 = 0.5;
    let e_dot = 1e-3; // m/s
    let dt = 1e-4; // s: the journal moves 0.1 µm = 0.002 c
    s.solve(&JournalState::at(eps0 * g.clearance_m, 0.0))
        .unwrap();
    s.begin_transient(dt).unwrap();
    let e1 = eps0 * g.clearance_m + e_dot * dt;
    let sol = s.solve(&JournalState::at(e1, 0.0)).unwrap();
    let w = short_squeeze_load(
        0.01,
        e_dot,
        g.radius_m,
        g.length_m,
        g.clearance_m,
        e1 / g.clearance_m,
    );
    assert!(
        (sol.force_n[0] - w).abs() < 0.02 * w,
        "Fx {} vs closed form {w}",
        sol.force_n[0]
    );
    assert!(
        sol.force_n[1].abs() < 1e-6 * w,
        "pure squeeze has no side force: {}",
        sol.force_n[1]
    );
    // The receding half cavitates (p would be negative there).
    assert!(
        sol.cavitated_fraction > 0.3 && sol.cavitated_fraction < 0.7,
        "{}",
        sol.cavitated_fraction
    );
}

#[test]
fn squeeze_closed_form_converges_as_l_over_d_falls() {
    // The finite solution approaches the short-bearing limit as L/D → 0.
    let mut prev = f64::INFINITY;
    for ld in [0.5, 0.25, 0.125] {
        let prob = squeeze_problem(ld);
        let g = prob.geometry;
        let mut s = FilmSolver::with_problem(prob, FilmSettings::default()).unwrap();
        s.solve(&JournalState::at(0.5 * g.clearance_m, 0.0))
            .unwrap();
        s.begin_transient(1e-4).unwrap();
        let e1 = 0.5 * g.clearance_m + 1e-7;
        let fx = s.solve(&JournalState::at(e1, 0.0)).unwrap().force_n[0];
        let w = short_squeeze_load(
            0.01,
            1e-3,
            g.radius_m,
            g.length_m,
            g.clearance_m,
            e1 / g.clearance_m,
        );
        let err = (fx - w).abs() / w;
        assert!(err < prev, "L/D {ld}: error {err} did not fall");
        prev = err;
    }
}

#[test]
fn transient_step_conserves_mass() {
    // Oil in − oil out − change of stored oil = 0 for every step, to the solver tolerance
    // (1e-6 relative to the edge flow; round-off is ~1e-12): the journal moves around in a
    // rotating, grooved bearing with cavitation.
    let mut prob = FilmProblem::representative_main_bearing(Grid::default());
    prob.contact = Contact::new(AsperityModel::Exact, 1.2e11);
    prob.viscosity = FilmViscosity::isoviscous(0.007);
    let c = prob.geometry.clearance_m;
    let mut s = FilmSolver::with_problem(prob, FilmSettings::default()).unwrap();
    s.solve(&JournalState::at(0.0, -0.5 * c)).unwrap();
    s.begin_transient(5e-5).unwrap();
    for i in 1..=30 {
        let a = -PI / 2.0 + 0.1 * i as f64;
        let e = (0.5 + 0.012 * i as f64) * c;
        let sol = s
            .solve(&JournalState::at(e * a.cos(), e * a.sin()))
            .unwrap();
        let imbalance = sol.supply_flow_m3_s - sol.edge_flow_m3_s - sol.storage_rate_m3_s;
        let scale = sol.edge_flow_m3_s.abs().max(sol.storage_rate_m3_s.abs());
        assert!(
            imbalance.abs() < 1e-6 * scale,
            "step {i}: imbalance {imbalance} of {scale}"
        );
        s.accept_step();
    }
}

/// A bordered step whose forces balance well inside their tolerance finishes with updates of
/// the film alone (`StepSettings::film_only_force`); the steps must end where the steps that
/// move the journal in every update end, within what the two tolerances allow, and their
/// films must still conserve mass. Eight 1° steps of the representative bearing (12 × 120)
/// under a rotating 20 kN load.
#[test]
fn film_only_updates_end_the_steps_where_coupled_updates_do() {
    let prob = FilmProblem::representative_main_bearing(Grid {
        n_axial: 12,
        n_circ: 120,
    });
    let c = prob.geometry.clearance_m;
    let dt = 1f64.to_radians() / prob.speed_rad_s;
    let start = JournalState::at(0.0, -0.6 * c);
    let scale = 20e3;
    let run = |film_only_force: f64| {
        let mut s = FilmSolver::with_problem(prob.clone(), FilmSettings::default()).unwrap();
        s.solve(&start).unwrap();
        s.begin_transient(dt).unwrap();
        let settings = StepSettings {
            film_only_force,
            ..StepSettings::default()
        };
        let mut guess = start;
        let mut out = Vec::new();
        for i in 0..8 {
            let ang = -PI / 2.0 + 0.02 * i as f64;
            let w = [scale * ang.cos(), scale * ang.sin()];
            let o = s.solve_step(w, guess, None, scale, settings).unwrap();
            s.accept_step();
            guess = o.state;
            out.push(o);
        }
        out
    };
    let (held, moved) = (run(StepSettings::default().film_only_force), run(0.0));
    let film_only: usize = held.iter().map(|o| o.film_only_updates).sum();
    assert!(film_only > 0, "no step finished with a film-only update");
    assert_eq!(moved.iter().map(|o| o.film_only_updates).sum::<usize>(), 0);
    let tol = StepSettings::default().force_tolerance;
    for (i, (a, b)) in held.iter().zip(&moved).enumerate() {
        // Both balance the load to the force tolerance (relative to `scale`), so the two
        // positions may differ by the film's compliance times twice that force, and by the
        // film tolerance's share (far smaller); a factor 4 covers the history both carry
        // from their earlier steps.
        assert!(a.residual <= tol && b.residual <= tol, "step {i}");
        let k = a.solution.sensitivities.unwrap().jacobian;
        let det = k[0][0] * k[1][1] - k[0][1] * k[1][0];
        let compliance = (k[0][0].powi(2) + k[0][1].powi(2) + k[1][0].powi(2) + k[1][1].powi(2))
            .sqrt()
            / det.abs();
        let de = (a.state.ex_m - b.state.ex_m).hypot(a.state.ey_m - b.state.ey_m);
        assert!(
            de <= 4.0 * 2.0 * tol * scale * compliance,
            "step {i}: positions {de:e} m apart, allowed {:e}",
            4.0 * 2.0 * tol * scale * compliance
        );
        let imbalance =
            a.solution.supply_flow_m3_s - a.solution.edge_flow_m3_s - a.solution.storage_rate_m3_s;
        let flow = a
            .solution
            .edge_flow_m3_s
            .abs()
            .max(a.solution.storage_rate_m3_s.abs());
        assert!(
            imbalance.abs() < 1e-6 * flow,
            "step {i}: imbalance {imbalance:e} of {flow:e}"
        );
    }
}
