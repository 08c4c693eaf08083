//! Comparisons of two film solvers' answers on the same problem, shared by the tests that
//! check one solver path against another (mirror half vs full grid, band vs sparse LU).
#![allow(dead_code)]

use lubeopt::cycle::{run_cycles, CycleResult, CycleSettings, LoadDiagram};
use lubeopt::film::*;

/// Largest relative difference of a against b over named values; `floor` guards zeros.
pub fn worst(pairs: &[(&str, f64, f64, f64)]) -> (f64, String) {
    let mut w = (0.0f64, String::new());
    for &(name, a, b, floor) in pairs {
        let d = (a - b).abs() / b.abs().max(floor);
        if d > w.0 || d.is_nan() {
            w = (d, format!("{name}: {a:e} vs {b:e}"));
        }
    }
    w
}

/// Compares two solutions of the same film: every scalar the solver returns, the
/// sensitivities' force rows and position columns, and the fields (relative to their max).
pub fn compare(a: &FilmSolution, b: &FilmSolution, length_m: f64) -> f64 {
    let fscale = b.force_n[0].hypot(b.force_n[1]).max(1.0);
    let qscale = b
        .edge_flow_m3_s
        .abs()
        .max(b.supply_flow_m3_s.abs())
        .max(1e-12);
    // A film symmetric about the mid-plane has its minimum at two mirror-image places at
    // once (an aligned journal's two edges), and round-off picks one: the same place then.
    let z_a = if a.h_min_z_m != 0.0 && (a.h_min_z_m + b.h_min_z_m).abs() <= 1e-9 * length_m {
        -a.h_min_z_m
    } else {
        a.h_min_z_m
    };
    let mut v = vec![
        ("Fx", a.force_n[0], b.force_n[0], fscale),
        ("Fy", a.force_n[1], b.force_n[1], fscale),
        ("Fhx", a.hydro_force_n[0], b.hydro_force_n[0], fscale),
        ("Fhy", a.hydro_force_n[1], b.hydro_force_n[1], fscale),
        ("Fax", a.asperity_force_n[0], b.asperity_force_n[0], fscale),
        ("Fay", a.asperity_force_n[1], b.asperity_force_n[1], fscale),
        ("Mx", a.moment_nm[0], b.moment_nm[0], fscale * length_m),
        ("My", a.moment_nm[1], b.moment_nm[1], fscale * length_m),
        ("P_h", a.hydraulic_power_w, b.hydraulic_power_w, 1e-9),
        ("P_a", a.asperity_power_w, b.asperity_power_w, 1e-6),
        (
            "T_full",
            a.hydraulic_torque_full_film_nm,
            b.hydraulic_torque_full_film_nm,
            1e-12,
        ),
        ("h_min", a.h_min_m, b.h_min_m, 1e-12),
        ("h_min_theta", a.h_min_theta_rad, b.h_min_theta_rad, 1.0),
        ("h_min_z", z_a, b.h_min_z_m, length_m),
        ("p_max", a.p_max_pa, b.p_max_pa, 1.0),
        ("pa_max", a.p_asperity_max_pa, b.p_asperity_max_pa, 1e3),
        ("contact", a.contact_ratio, b.contact_ratio, 1e-3),
        (
            "cavitated",
            a.cavitated_fraction,
            b.cavitated_fraction,
            1e-3,
        ),
        ("Q_supply", a.supply_flow_m3_s, b.supply_flow_m3_s, qscale),
        ("Q_edge", a.edge_flow_m3_s, b.edge_flow_m3_s, qscale),
        ("Q_feed", a.feed_inflow_m3_s, b.feed_inflow_m3_s, qscale),
        ("V", a.stored_volume_m3, b.stored_volume_m3, 1e-15),
        ("dV/dt", a.storage_rate_m3_s, b.storage_rate_m3_s, qscale),
    ];
    let mut sens = Vec::new();
    if let (Some(sa), Some(sb)) = (&a.sensitivities, &b.sensitivities) {
        // Per block: force/position (N/m), force/tilt and moment/position (N, zero for an
        // aligned journal: against K·L), moment/tilt (N·m).
        let block_max = |r0: usize, c0: usize| {
            let mut m = 0.0f64;
            for r in r0..r0 + 2 {
                for c in c0..c0 + 2 {
                    m = m.max(sb.jacobian[r][c].abs());
                }
            }
            m
        };
        let kpp = block_max(0, 0).max(1e-30);
        let kmt = block_max(2, 2).max(kpp * length_m * length_m);
        for r in 0..4 {
            for c in 0..4 {
                let scale = match (r < 2, c < 2) {
                    (true, true) => kpp,
                    (false, false) => kmt,
                    _ => kpp * length_m,
                };
                sens.push((sa.jacobian[r][c], sb.jacobian[r][c], scale));
            }
        }
    }
    for (a, b, s) in &sens {
        v.push(("K", *a, *b, *s));
    }
    let (mut w, mut what) = worst(&v);
    for (name, fa, fb) in [
        ("pressure", &a.pressure_pa, &b.pressure_pa),
        ("fill", &a.fill, &b.fill),
        ("film", &a.film_m, &b.film_m),
    ] {
        assert_eq!(fa.len(), fb.len(), "{name} field length");
        let scale = fb.iter().fold(0.0f64, |m, x| m.max(x.abs())).max(1e-30);
        let d = fa
            .iter()
            .zip(fb)
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
            / scale;
        if d > w {
            (w, what) = (d, format!("field {name}"));
        }
    }
    eprintln!("worst relative difference {w:e} ({what})");
    w
}

pub fn states(c: f64) -> Vec<JournalState> {
    [(0.3, 0.0), (0.6, 1.0), (0.85, 2.5), (0.97, -2.0)]
        .iter()
        .map(|&(eps, ang)| {
            let a: f64 = ang;
            JournalState::at(eps * c * a.cos(), eps * c * a.sin())
        })
        .collect()
}

pub fn synthetic() -> LoadDiagram {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("studies/load-diagrams/main-bearing-synthetic.csv");
    LoadDiagram::from_csv(&path).unwrap()
}

/// Largest relative difference between two runs' steps (positions against the clearance,
/// forces and moments against the load, flows against the largest flow).
pub fn compare_steps(a: &CycleResult, b: &CycleResult, p: &FilmProblem) -> f64 {
    assert_eq!(a.steps.len(), b.steps.len());
    let g = p.grid;
    let c = p.geometry.clearance_m;
    let mut w = 0.0f64;
    for (x, y) in a.steps.iter().zip(&b.steps) {
        let fscale = y.load_n[0].hypot(y.load_n[1]).max(1.0);
        let q = y.edge_flow_m3_s.abs().max(y.supply_flow_m3_s.abs());
        let (d, what) = worst(&[
            ("ex", x.eccentricity_m[0], y.eccentricity_m[0], c),
            ("ey", x.eccentricity_m[1], y.eccentricity_m[1], c),
            ("h_min", x.h_min_m, y.h_min_m, 1e-12),
            ("h_min_z", x.h_min_z_m, y.h_min_z_m, p.geometry.length_m),
            ("p_max", x.p_max_pa, y.p_max_pa, 1.0),
            ("P_h", x.hydraulic_power_w, y.hydraulic_power_w, 1e-9),
            ("P_a", x.asperity_power_w, y.asperity_power_w, 1e-6),
            ("F_a", x.asperity_force_n, y.asperity_force_n, fscale),
            ("contact", x.contact_ratio, y.contact_ratio, 1e-3),
            ("Q_s", x.supply_flow_m3_s, y.supply_flow_m3_s, q),
            ("Q_e", x.edge_flow_m3_s, y.edge_flow_m3_s, q),
            ("dV", x.storage_rate_m3_s, y.storage_rate_m3_s, q),
            (
                "Mx",
                x.moment_nm[0],
                y.moment_nm[0],
                fscale * p.geometry.length_m,
            ),
            (
                "My",
                x.moment_nm[1],
                y.moment_nm[1],
                fscale * p.geometry.length_m,
            ),
        ]);
        if d > w {
            eprintln!("{g:?} {}°: {d:e} ({what})", x.crank_angle_deg);
        }
        w = w.max(d);
    }
    w
}

/// Both solvers' steady equilibria under the same load (2 kN, −25 kN; position Newton to 1e-10
/// with the coarse-grid cold start): how far apart the positions are (in clearances) and the
/// worst relative difference of the films ([`compare`]).
pub fn compare_equilibria(a: &mut FilmSolver, b: &mut FilmSolver, p: &FilmProblem) -> (f64, f64) {
    let load = LoadTarget {
        force_n: [2e3, -25e3],
    };
    let set = EquilibriumSettings {
        tolerance: 1e-10,
        ..Default::default()
    };
    let ea = solve_equilibrium(a, load, None, set).unwrap();
    let eb = solve_equilibrium(b, load, None, set).unwrap();
    let c = p.geometry.clearance_m;
    let de = (ea.state.ex_m - eb.state.ex_m).hypot(ea.state.ey_m - eb.state.ey_m) / c;
    eprintln!("{:?}: position difference {de:e} c", p.grid);
    (de, compare(&ea.solution, &eb.solution, p.geometry.length_m))
}

/// One cycle of `diagram` at `step_deg` on a fresh solver of `p` with `settings`; the solver is
/// returned too, for checks of its state afterwards.
pub fn one_cycle(
    p: &FilmProblem,
    settings: FilmSettings,
    diagram: &LoadDiagram,
    step_deg: f64,
) -> (CycleResult, FilmSolver) {
    let mut s = FilmSolver::with_problem(p.clone(), settings).unwrap();
    let r = run_cycles(
        &mut s,
        diagram,
        CycleSettings {
            step_deg,
            max_cycles: 1,
            ..Default::default()
        },
        |_| {},
    )
    .unwrap();
    (r, s)
}
