//! The elastic shell in the film: the thin-layer compliance δ = C·p solved inside the film's
//! Newton iteration (see `lubeopt::elastic` and `lubeopt::film`).

use lubeopt::elastic::LayerCompliance;
use lubeopt::film::*;
use std::f64::consts::PI;

/// A lumped 3 mm layer of a 90 GPa, ν = 0.33 lining: C = 2.25e-14 m/Pa, i.e. 2.25 µm per
/// 100 MPa — the order of h_min under an edge-loaded journal, so the coupling is strong.
fn layer(thickness_mm: f64) -> LayerCompliance {
    LayerCompliance {
        thickness_m: thickness_mm * 1e-3,
        youngs_modulus_pa: 90e9,
        poisson_ratio: 0.33,
    }
}

/// The representative main bearing (rough, asperity contact) with a piezoviscous oil, so that
/// p(u) is nonlinear and dp/du enters the elastic Jacobian.
fn problem(grid: Grid, compliance: Option<LayerCompliance>) -> FilmProblem {
    let mut p = FilmProblem::representative_main_bearing(grid);
    p.viscosity.alpha_per_pa = 1.5e-8;
    p.compliance = compliance;
    p
}

fn grid(n_axial: usize, n_circ: usize) -> Grid {
    Grid { n_axial, n_circ }
}

/// A heavily loaded, tilted journal: the +z edge runs within ~1 µm of the shell when rigid.
fn tilted() -> JournalState {
    let c = 55e-6;
    JournalState {
        ex_m: 0.1 * c,
        ey_m: -0.91 * c,
        tilt_x: 0.0,
        tilt_y: -2e-4,
    }
}

fn solver(prob: FilmProblem) -> FilmSolver {
    FilmSolver::with_problem(prob, FilmSettings::default()).unwrap()
}

#[test]
fn film_is_rigid_gap_plus_compliance_times_pressure() {
    // The reported film field minus the rigid gap of the journal state must be C·p per cell
    // (hydrodynamic pressure, as documented), to round-off of h (~1e-20 m; allow 1e-17 m).
    let l = layer(3.0);
    let cm = l.compliance_m_per_pa();
    let prob = problem(grid(12, 120), Some(l));
    let (nz, nc) = (prob.grid.n_axial, prob.grid.n_circ);
    let g = prob.geometry;
    let st = tilted();
    let sol = solver(prob).solve(&st).unwrap();
    let mut dmax = 0.0f64;
    for j in 0..nc {
        let th = 2.0 * PI * j as f64 / nc as f64;
        for k in 0..nz {
            let c = j * nz + k;
            let z = -0.5 * g.length_m + (k as f64 + 0.5) * g.length_m / nz as f64;
            let rigid = g.clearance_m
                - (st.ex_m + st.tilt_x * z) * th.cos()
                - (st.ey_m + st.tilt_y * z) * th.sin();
            let delta = sol.film_m[c] - rigid;
            let expect = cm * sol.pressure_pa[c];
            assert!(
                (delta - expect).abs() < 1e-17,
                "cell {c}: δ {delta} vs C·p {expect}"
            );
            dmax = dmax.max(delta);
        }
    }
    // Not vacuous: the shell deflects by a good fraction of the film.
    assert!(dmax > 0.5e-6, "max δ {dmax}");
}

#[test]
fn elastic_newton_converges_quadratically() {
    // Exact Jacobian ⇒ quadratic convergence: tightening the tolerance from 1e-6 to 1e-12
    // costs at most two more iterations from the same start (a fixed-point or a Jacobian
    // missing the δ(p) terms converges linearly and needs many more). The start is a warm one
    // (the converged film at a neighbouring position), as in every cycle or equilibrium step.
    let prob = problem(grid(12, 120), Some(layer(3.0)));
    let st = tilted();
    let near = JournalState {
        ey_m: st.ey_m + 0.3e-6,
        ..st
    };
    let iterations = |tol: f64| {
        let mut s = solver(prob.clone());
        s.solve(&near).unwrap();
        s.set_settings(FilmSettings {
            tolerance: tol,
            ..FilmSettings::default()
        });
        s.solve(&st).unwrap().iterations
    };
    let (loose, tight) = (iterations(1e-6), iterations(1e-12));
    eprintln!("elastic Newton iterations: tol 1e-6: {loose}, tol 1e-12: {tight}");
    assert!(tight <= loose + 2, "{loose} → {tight}");
    assert!(tight <= 8, "{tight} iterations from a warm start");
}

/// Central differences of re-solved forces and moments against the 4×4 sensitivities.
///
/// Steps of 2e-10 m (tilts 1e-8, the same at the edge, z = L/2) are ~1e-4 of h_min, so the
/// truncation error is ~1e-8 relative; films solved to 1e-12 give forces to ~1e-12, i.e.
/// ~1e-8 after division by the step. A cell changing branch (cavitation boundary) between
/// the ±h solves would add a kink of a cell's worth, so the step is quartered until no cell
/// changes branch. The remaining error budget allows 1e-6 of the column's largest entry.
// Row and column indices of the 4×4 matrix read clearer than iterator chains here.
#[allow(clippy::needless_range_loop)]
fn check_sensitivities(s: &mut FilmSolver, base: JournalState) -> f64 {
    let sol = s.solve(&base).unwrap();
    let jac = sol.sensitivities.unwrap().jacobian;
    let branches =
        |s: &FilmSolver| -> Vec<bool> { s.state_vector().iter().map(|u| *u >= 0.0).collect() };
    let b0 = branches(s);
    let mut worst = 0.0f64;
    for col in 0..4 {
        let mut h = if col < 2 { 2e-10 } else { 1e-8 };
        let (op, om) = loop {
            let mut plus = base;
            let mut minus = base;
            let comp = |st: &mut JournalState, d: f64| match col {
                0 => st.ex_m += d,
                1 => st.ey_m += d,
                2 => st.tilt_x += d,
                _ => st.tilt_y += d,
            };
            comp(&mut plus, h);
            comp(&mut minus, -h);
            let out =
                |x: &FilmSolution| [x.force_n[0], x.force_n[1], x.moment_nm[0], x.moment_nm[1]];
            let sp = out(&s.solve(&plus).unwrap());
            let bp = branches(s);
            let sm = out(&s.solve(&minus).unwrap());
            let bm = branches(s);
            if (bp == b0 && bm == b0) || h < 1e-14 {
                break ((sp, h), sm);
            }
            h *= 0.25;
        };
        let ((op, h), om) = (op, om);
        let scale_f = jac[0][col].abs().max(jac[1][col].abs());
        let scale_m = jac[2][col].abs().max(jac[3][col].abs());
        for row in 0..4 {
            let fd = (op[row] - om[row]) / (2.0 * h);
            let scale = if row < 2 { scale_f } else { scale_m };
            let err = (fd - jac[row][col]).abs() / scale;
            worst = worst.max(err);
            assert!(
                err <= 1e-6,
                "d out{row}/d s{col}: analytic {} vs fd {fd} (rel {err:e})",
                jac[row][col]
            );
        }
    }
    worst
}

fn tight_settings() -> FilmSettings {
    FilmSettings {
        tolerance: 1e-12,
        ..FilmSettings::default()
    }
}

#[test]
fn elastic_sensitivities_match_finite_differences_steady() {
    let prob = problem(grid(12, 120), Some(layer(3.0)));
    let mut s = FilmSolver::with_problem(prob, tight_settings()).unwrap();
    let worst = check_sensitivities(&mut s, tilted());
    eprintln!("steady elastic sensitivities: worst relative FD error {worst:e}");
}

#[test]
fn elastic_sensitivities_match_finite_differences_transient() {
    // One implicit step from a fixed old level: the storage term's δ(p) derivative is in J.
    let prob = problem(grid(12, 120), Some(layer(3.0)));
    let mut s = FilmSolver::with_problem(prob, tight_settings()).unwrap();
    let st = tilted();
    s.solve(&JournalState {
        ey_m: st.ey_m + 0.5e-6,
        ..st
    })
    .unwrap();
    s.begin_transient(1e-4).unwrap();
    let worst = check_sensitivities(&mut s, st);
    eprintln!("transient elastic sensitivities: worst relative FD error {worst:e}");
}

#[test]
fn stiff_layer_reproduces_the_rigid_film() {
    // E = 1e22 Pa: C·p ≈ 1e-16 m at 100 MPa, ~1e-10 of h_min; both films are solved to 1e-10
    // along different Newton paths, so forces agree to ~1e-9. Allow 1e-7.
    let stiff = LayerCompliance {
        youngs_modulus_pa: 1e22,
        ..layer(3.0)
    };
    let st = tilted();
    let r = solver(problem(grid(12, 120), None)).solve(&st).unwrap();
    let e = solver(problem(grid(12, 120), Some(stiff)))
        .solve(&st)
        .unwrap();
    let fr = r.force_n[0].hypot(r.force_n[1]);
    let mr = r.moment_nm[0].hypot(r.moment_nm[1]);
    for a in 0..2 {
        assert!((r.force_n[a] - e.force_n[a]).abs() < 1e-7 * fr);
        assert!((r.moment_nm[a] - e.moment_nm[a]).abs() < 1e-7 * mr);
    }
    assert!((r.h_min_m - e.h_min_m).abs() < 1e-7 * r.h_min_m);
    assert!((r.p_max_pa - e.p_max_pa).abs() < 1e-7 * r.p_max_pa);
}

#[test]
fn elastic_shell_lowers_peak_pressure_at_40_kn() {
    // At a heavy equilibrium the shell recedes under the pressure peak: the peak spreads and
    // the minimum film grows (the physical direction of the EHL effect).
    let load = LoadTarget {
        force_n: [0.0, -40e3],
    };
    let mut out = Vec::new();
    let mut ecc = Vec::new();
    for comp in [None, Some(layer(3.0))] {
        let mut prob = FilmProblem::representative_main_bearing(Grid::default());
        prob.compliance = comp;
        let mut s = solver(prob);
        let eq = solve_equilibrium(&mut s, load, None, EquilibriumSettings::default()).unwrap();
        let f = eq.solution.force_n;
        assert!(f[0].abs() < 1e-5 * 40e3 && (f[1] + 40e3).abs() < 1e-5 * 40e3);
        eprintln!(
            "40 kN, elastic {}: eps {:.4} p_max {:.2} MPa h_min {:.3} µm",
            comp.is_some(),
            eq.eccentricity_ratio,
            eq.solution.p_max_pa / 1e6,
            eq.solution.h_min_m * 1e6
        );
        out.push(eq.solution);
        ecc.push(eq.eccentricity_ratio);
    }
    assert!(ecc[1] > ecc[0], "ε rigid {} elastic {}", ecc[0], ecc[1]);
    // Measured: rigid ε 0.9285, p_max 51.6 MPa, h_min 3.932 µm; elastic ε 0.9303, p_max
    // 43.9 MPa, h_min 3.899 µm. The peak falls by 15 %; the journal must move further in
    // (the gap opens where the pressure is), and h_min, which lies downstream of the peak
    // where p is small, ends up slightly *smaller* (−0.8 %): at this aligned load the shell
    // costs stiffness, it does not protect the film. (Under an edge load it does: see the
    // tilted-journal test below.) So: p_max lower by > 5 %, ε larger, h_min within 5 %.
    assert!(out[1].p_max_pa < 0.95 * out[0].p_max_pa);
    assert!((out[1].h_min_m - out[0].h_min_m).abs() < 0.05 * out[0].h_min_m);
}

#[test]
fn elastic_transient_step_conserves_mass() {
    // As tests/film_transient.rs: oil in − oil out − change of stored oil = 0 per step, to the
    // solver tolerance (1e-6 of the edge flow), now with the gap moving with the pressure.
    let mut prob = FilmProblem::representative_main_bearing(grid(12, 120));
    prob.compliance = Some(layer(3.0));
    let c = prob.geometry.clearance_m;
    let mut s = solver(prob);
    s.solve(&JournalState::at(0.0, -0.5 * c)).unwrap();
    s.begin_transient(5e-5).unwrap();
    for i in 1..=20 {
        let a = -PI / 2.0 + 0.1 * i as f64;
        let e = (0.5 + 0.02 * i as f64) * c;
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

#[test]
fn edge_pressure_of_a_tilted_journal_converges_with_the_grid_when_elastic() {
    // Tilt 2e-4 with the +z edge near contact. Measured (this test's printout): rigid p_max
    // 2030 / 1801 / 1632 MPa on 8×64 / 12×120 / 24×240 (a near-singular edge peak that the
    // grid keeps resolving differently); elastic 78.1 / 77.0 / 80.3 MPa. Require the elastic
    // spread within 5 % and the rigid one beyond 10 %. (Before the edge faces took their gap
    // half-way to the edge, the rigid peak was 2558 / 2344 / 1787 MPa.) The rigid h_min at
    // this fixed state is the gap at the edge, 0.67089 µm on every grid.
    let st = tilted();
    let mut spread = Vec::new();
    let mut h_min = Vec::new();
    for comp in [None, Some(layer(3.0))] {
        let sols: Vec<FilmSolution> = [grid(8, 64), grid(12, 120), grid(24, 240)]
            .iter()
            .map(|g| solver(problem(*g, comp)).solve(&st).unwrap())
            .collect();
        let p: Vec<f64> = sols.iter().map(|s| s.p_max_pa).collect();
        h_min.push(sols[2].h_min_m);
        eprintln!(
            "elastic {}: h_min {:?} µm",
            comp.is_some(),
            sols.iter().map(|s| s.h_min_m * 1e6).collect::<Vec<_>>()
        );
        eprintln!(
            "elastic {}: p_max {:?} MPa",
            comp.is_some(),
            p.iter().map(|x| x / 1e6).collect::<Vec<_>>()
        );
        let (lo, hi) = p
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
        spread.push((hi - lo) / hi);
    }
    assert!(spread[0] > 0.1, "rigid spread {}", spread[0]);
    assert!(spread[1] < 0.05, "elastic spread {}", spread[1]);
    // Under the edge load the receding shell protects the film (24×240: 0.67 → 1.36 µm).
    assert!(
        h_min[1] > 1.5 * h_min[0],
        "h_min rigid {} elastic {}",
        h_min[0],
        h_min[1]
    );
}

#[test]
fn elastic_bordered_time_steps_balance_the_load() {
    // The bordered step (film + position in one Newton, as the cycle uses it) with the shell
    // deflecting: a constant 40 kN load from the half-clearance position; every step must
    // converge and balance the load to its tolerance (1e-6 of the force scale; the reported
    // force is the film's at the converged u, so allow 1e-5 for the film residual's share).
    let mut prob = FilmProblem::representative_main_bearing(grid(12, 120));
    prob.compliance = Some(layer(3.0));
    let c = prob.geometry.clearance_m;
    let mut s = solver(prob);
    let mut st = JournalState::at(0.0, -0.5 * c);
    s.solve(&st).unwrap();
    s.begin_transient(1e-4).unwrap();
    let w = [0.0, -40e3];
    let mut iterations = Vec::new();
    for _ in 0..20 {
        let out = s
            .solve_step(w, st, None, 40e3, StepSettings::default())
            .unwrap();
        let f = out.solution.force_n;
        assert!((f[0] - w[0]).hypot(f[1] - w[1]) < 1e-5 * 40e3, "{f:?}");
        iterations.push(out.iterations);
        st = out.state;
        s.accept_step();
    }
    eprintln!(
        "bordered elastic steps: iterations {iterations:?}, final ε {:.4}",
        st.ex_m.hypot(st.ey_m) / c
    );
}
