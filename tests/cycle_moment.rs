//! One bearing under a load and a moment: the journal tilts until the film's moment balances
//! the applied one. Checked against a linearisation built from plain film solves (central
//! differences, no Newton), the mirror symmetry of the film about its mid-plane, and the
//! balance and mass conservation over a cycle with a moving moment.

use lubeopt::cycle::{run_cycles, CycleSettings, LoadDiagram};
use lubeopt::film::*;
use lubeopt::surface::{AsperityModel, Contact, Roughness};

fn bearing() -> FilmProblem {
    let mut p = FilmProblem::representative_main_bearing(Grid {
        n_axial: 12,
        n_circ: 96,
    });
    p.roughness = Roughness::smooth();
    p.contact = Contact::new(AsperityModel::Exact, 1.2e11);
    p.viscosity = FilmViscosity::isoviscous(0.007);
    p
}

const LOAD: [f64; 2] = [0.0, -20_000.0];

/// A constant load and moment, sampled every 10°.
fn diagram(force: impl Fn(f64) -> [f64; 2], moment: impl Fn(f64) -> [f64; 2]) -> LoadDiagram {
    let crank_deg: Vec<f64> = (0..=72).map(|i| i as f64 * 10.0).collect();
    LoadDiagram {
        force_n: crank_deg.iter().map(|&d| force(d)).collect(),
        moment_nm: Some(crank_deg.iter().map(|&d| moment(d)).collect()),
        crank_deg,
    }
}

fn settings() -> CycleSettings {
    CycleSettings {
        step_deg: 10.0,
        max_cycles: 8,
        periodicity_tolerance: 1e-6,
        ..Default::default()
    }
}

fn last_state(r: &lubeopt::cycle::CycleResult) -> [f64; 4] {
    let s = r.steps.last().unwrap();
    [
        s.eccentricity_m[0],
        s.eccentricity_m[1],
        s.tilt[0],
        s.tilt[1],
    ]
}

#[test]
fn a_small_moment_tilts_the_journal_as_the_linearised_film_says() {
    let prob = bearing();
    let (c, half) = (prob.geometry.clearance_m, 0.5 * prob.geometry.length_m);
    // The aligned steady equilibrium, then d[F; M]/d[e; γ] there by central differences of
    // steady film solves (independent of the solver's own sensitivities and of the Newton).
    let mut f = FilmSolver::with_problem(prob.clone(), FilmSettings::default()).unwrap();
    let eq = solve_equilibrium(
        &mut f,
        LoadTarget { force_n: LOAD },
        None,
        EquilibriumSettings::default(),
    )
    .unwrap();
    let s0 = eq.state.to_array();
    let out = |f: &mut FilmSolver, s: [f64; 4]| {
        let sol = f
            .solve(&JournalState {
                ex_m: s[0],
                ey_m: s[1],
                tilt_x: s[2],
                tilt_y: s[3],
            })
            .unwrap();
        [
            sol.force_n[0],
            sol.force_n[1],
            sol.moment_nm[0],
            sol.moment_nm[1],
        ]
    };
    let steps = [1e-3 * c, 1e-3 * c, 1e-3 * c / half, 1e-3 * c / half];
    let mut jac = nalgebra::Matrix4::<f64>::zeros();
    for j in 0..4 {
        let (mut a, mut b) = (s0, s0);
        a[j] += steps[j];
        b[j] -= steps[j];
        let (fa, fb) = (out(&mut f, a), out(&mut f, b));
        for i in 0..4 {
            jac[(i, j)] = (fa[i] - fb[i]) / (2.0 * steps[j]);
        }
    }
    // A moment that tilts the edges by about 2 % of the clearance.
    let m = [3.0, -2.0];
    let lin = jac
        .lu()
        .solve(&nalgebra::Vector4::new(0.0, 0.0, m[0], m[1]))
        .unwrap();
    let mut cyc = FilmSolver::with_problem(prob.clone(), FilmSettings::default()).unwrap();
    let r = run_cycles(&mut cyc, &diagram(|_| LOAD, |_| m), settings(), |_| {}).unwrap();
    assert!(r.periodic, "residual {}", r.summary.periodicity_residual);
    let s = last_state(&r);
    let edge = |v: [f64; 4]| (v[0].abs() + half * v[2].abs()).max(v[1].abs() + half * v[3].abs());
    let d = [s[0] - s0[0], s[1] - s0[1], s[2] - s0[2], s[3] - s0[3]];
    let lin_a = [lin[0], lin[1], lin[2], lin[3]];
    let err = edge([
        d[0] - lin_a[0],
        d[1] - lin_a[1],
        d[2] - lin_a[2],
        d[3] - lin_a[3],
    ]);
    eprintln!(
        "edge displacement {:.3e} of c, nonlinear − linear {:.3e} of it, {} cycles",
        edge(lin_a) / c,
        err / edge(lin_a),
        r.summary.cycles
    );
    // The response is linear to first order: the difference is the second-order term, a few
    // per cent of the (edge) displacement at this amplitude; 10 % asserted.
    assert!(
        edge(lin_a) > 5e-3 * c && edge(lin_a) < 0.1 * c,
        "the moment should tilt the edges by a few per cent of c: {:.2e}",
        edge(lin_a) / c
    );
    assert!(
        err < 0.1 * edge(lin_a),
        "tilted state {d:?} vs linearised {lin_a:?}: {:.2e} of the displacement",
        err / edge(lin_a)
    );
    // And the film's moment is the applied one.
    let last = r.steps.last().unwrap();
    for (film, applied) in last.moment_nm.iter().zip(m) {
        assert!((film - applied).abs() < 1e-5 * 20_000.0 * half);
    }
}

#[test]
fn opposite_moments_give_mirrored_tilts() {
    // The film is symmetric about its mid-plane (groove over the whole width, even axial
    // grid): M → −M must give γ → −γ at the same eccentricity (to the balance tolerance).
    let prob = bearing();
    let c = prob.geometry.clearance_m;
    let run = |m: [f64; 2]| {
        let mut f = FilmSolver::with_problem(prob.clone(), FilmSettings::default()).unwrap();
        let r = run_cycles(&mut f, &diagram(|_| LOAD, |_| m), settings(), |_| {}).unwrap();
        last_state(&r)
    };
    let (a, b) = (run([6.0, 4.0]), run([-6.0, -4.0]));
    assert!(a[2].abs() > 1e-6 && a[3].abs() > 1e-6, "tilted: {a:?}");
    for k in 0..2 {
        assert!((a[k] - b[k]).abs() < 1e-5 * c, "{a:?} vs {b:?}");
        assert!(
            (a[k + 2] + b[k + 2]).abs() < 1e-5 * a[k + 2].abs().max(1e-9),
            "{a:?} vs {b:?}"
        );
    }
}

#[test]
fn a_moving_moment_is_balanced_at_every_step_and_oil_is_conserved() {
    // A load swinging around the lower half and a moment that follows it (as a crankshaft's
    // bending would put on a main bearing).
    let prob = bearing();
    let half = 0.5 * prob.geometry.length_m;
    let force = |d: f64| {
        let a = (-90.0 + 40.0 * (d.to_radians() * 2.0).sin()).to_radians();
        let w = 15_000.0 + 8_000.0 * (d.to_radians()).cos();
        [w * a.cos(), w * a.sin()]
    };
    let moment = |d: f64| {
        let f = force(d);
        [4e-4 * f[0], 4e-4 * f[1]]
    };
    let dia = diagram(force, moment);
    let mut f = FilmSolver::with_problem(prob.clone(), FilmSettings::default()).unwrap();
    let r = run_cycles(&mut f, &dia, settings(), |_| {}).unwrap();
    assert!(r.periodic);
    let scale = dia.max_load_n();
    for s in &r.steps {
        let m = dia.moment_at(s.crank_angle_deg);
        for k in 0..2 {
            // The step balance is solved to 1e-6 of the largest load (moments over L/2).
            assert!(
                (s.moment_nm[k] - m[k]).abs() <= 1.01e-6 * scale * half,
                "at {}°: film moment {:?} vs applied {m:?}",
                s.crank_angle_deg,
                s.moment_nm
            );
        }
        assert!(s.tilt[0] != 0.0 || s.tilt[1] != 0.0);
    }
    eprintln!(
        "moving moment: {} cycles, max tilt {:.2e}, mass balance {:.2e}, min h_min {:.3} µm",
        r.summary.cycles,
        r.steps
            .iter()
            .map(|s| s.tilt[0].hypot(s.tilt[1]))
            .fold(0.0, f64::max),
        r.summary.mass_balance_error,
        r.summary.min_h_min_m * 1e6
    );
    // Mass conservation over the cycle with tilt rates in the storage term: as the aligned
    // cycles (tests/cycle_single_bearing.rs), 1e-6.
    assert!(
        r.summary.mass_balance_error < 1e-6,
        "mass balance {:.2e}",
        r.summary.mass_balance_error
    );
}
