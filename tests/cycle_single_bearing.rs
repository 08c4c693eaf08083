//! One bearing over engine cycles: limits with known answers (constant load, loads rotating
//! at journal speed and at half of it), mass balance over a cycle, and time-step convergence.
//! These run on a 12 × 120 grid: the properties tested do not depend on the grid, and the
//! suite must stay quick.

use lubeopt::cycle::{run_cycles, CycleSettings, LoadDiagram};
use lubeopt::film::*;
use lubeopt::surface::{AsperityModel, Contact, Roughness};
use std::f64::consts::PI;

fn grid() -> Grid {
    Grid {
        n_axial: 12,
        n_circ: 120,
    }
}

fn bearing(supply: SupplyFeature, roughness: Roughness) -> FilmProblem {
    let mut p = FilmProblem::representative_main_bearing(grid());
    p.supply = vec![Supply {
        feature: supply,
        pressure_pa: 3e5,
    }];
    p.roughness = roughness;
    p.contact = Contact::new(AsperityModel::Exact, 1.2e11);
    p.viscosity = FilmViscosity::isoviscous(0.007);
    p
}

fn groove() -> SupplyFeature {
    SupplyFeature::AxialGroove {
        center_rad: PI / 2.0,
        width_rad: 5f64.to_radians(),
    }
}

/// A circumferential groove at the mid-plane: rotationally symmetric, so a load rotating with
/// the journal sees the same film as a steady one.
fn ring() -> SupplyFeature {
    SupplyFeature::CircumferentialGroove {
        z_m: 0.0,
        width_m: 3e-3,
    }
}

#[test]
fn constant_load_settles_to_the_steady_equilibrium() {
    // Start from the centred journal with a full film and apply a constant load: the squeeze
    // film lets the journal sink, and once the transient dies out it must rest at the steady
    // equilibrium (to 1e-4·c: the step balance is solved to 1e-6 of the load).
    let prob = bearing(groove(), Roughness::smooth());
    let c = prob.geometry.clearance_m;
    let load = LoadTarget {
        force_n: [0.0, -20_000.0],
    };
    let mut steady = FilmSolver::with_problem(prob.clone(), FilmSettings::default()).unwrap();
    let eq = solve_equilibrium(&mut steady, load, None, EquilibriumSettings::default()).unwrap();

    let mut s = FilmSolver::with_problem(prob.clone(), FilmSettings::default()).unwrap();
    let mut state = JournalState::at(0.0, 0.0);
    s.solve(&state).unwrap();
    let dt = 2f64.to_radians() / prob.speed_rad_s;
    s.begin_transient(dt).unwrap();
    let settings = EquilibriumSettings {
        tolerance: 1e-6,
        max_iterations: 30,
    };
    for _ in 0..400 {
        state = solve_force_balance(&mut s, load, state, settings, 20_000.0)
            .unwrap()
            .state;
        s.accept_step();
    }
    let d = (state.ex_m - eq.state.ex_m).hypot(state.ey_m - eq.state.ey_m) / c;
    assert!(
        d < 1e-4,
        "transient rest position differs from steady by {d}·c"
    );

    // And through the cycle driver: a constant diagram stays there.
    let mut s2 = FilmSolver::with_problem(prob, FilmSettings::default()).unwrap();
    let res = run_cycles(
        &mut s2,
        &LoadDiagram::constant(load.force_n),
        CycleSettings {
            step_deg: 4.0,
            max_cycles: 3,
            ..Default::default()
        },
        |_| {},
    )
    .unwrap();
    assert!(res.periodic);
    let last = res.steps.last().unwrap();
    let d2 =
        (last.eccentricity_m[0] - eq.state.ex_m).hypot(last.eccentricity_m[1] - eq.state.ey_m) / c;
    assert!(d2 < 1e-4, "cycle driver drifted by {d2}·c");
}

#[test]
fn load_rotating_with_the_journal_is_carried_like_a_steady_one() {
    // In a frame turning with the load the journal surface speed is ω − Ω and the shell's −Ω,
    // so the film sees (ω − 2Ω)/2 as mean speed: for Ω = ω the same magnitude as a steady
    // film (reversed). With a rotationally symmetric feed and smooth surfaces the eccentricity
    // must equal the steady one; backward Euler at 2° CA is first order in ωΔt = 0.035, allow
    // 3 %.
    let prob = bearing(ring(), Roughness::smooth());
    let c = prob.geometry.clearance_m;
    let w = 15_000.0;
    let mut steady = FilmSolver::with_problem(prob.clone(), FilmSettings::default()).unwrap();
    let eq = solve_equilibrium(
        &mut steady,
        LoadTarget { force_n: [0.0, -w] },
        None,
        EquilibriumSettings::default(),
    )
    .unwrap();
    let mut s = FilmSolver::with_problem(prob, FilmSettings::default()).unwrap();
    let res = run_cycles(
        &mut s,
        &LoadDiagram::rotating(w, 1.0, -PI / 2.0, 2.0),
        CycleSettings {
            step_deg: 2.0,
            max_cycles: 4,
            periodicity_tolerance: 2e-3,
            ..Default::default()
        },
        |_| {},
    )
    .unwrap();
    let eps: Vec<f64> = res
        .steps
        .iter()
        .map(|r| r.eccentricity_m[0].hypot(r.eccentricity_m[1]) / c)
        .collect();
    let mean = eps.iter().sum::<f64>() / eps.len() as f64;
    assert!(
        (mean - eq.eccentricity_ratio).abs() < 0.03 * eq.eccentricity_ratio,
        "rotating-load ε {mean} vs steady {}",
        eq.eccentricity_ratio
    );
}

#[test]
fn load_rotating_at_half_journal_speed_collapses_the_film() {
    // Ω = ω/2: the film's mean speed (ω − 2Ω)/2 vanishes, so there is no hydrodynamic load
    // capacity and only squeeze resists: over a few cycles the journal runs into asperity
    // contact (h/σ < 4), whereas the same load fixed in space is carried without contact.
    let sigma = 0.5e-6;
    // A coarser grid than the other tests: the collapse does not depend on resolution, and
    // steps deep in asperity contact are the costliest of the suite.
    let mut prob = bearing(ring(), Roughness::composite(sigma));
    prob.grid = Grid {
        n_axial: 8,
        n_circ: 64,
    };
    let w = 30_000.0;
    let settings = CycleSettings {
        step_deg: 4.0,
        max_cycles: 3,
        ..Default::default()
    };
    let mut s = FilmSolver::with_problem(prob.clone(), FilmSettings::default()).unwrap();
    let still = run_cycles(&mut s, &LoadDiagram::constant([0.0, -w]), settings, |_| {}).unwrap();
    assert!(
        still.summary.min_h_min_m / sigma > 4.0,
        "fixed load: h/σ {}",
        still.summary.min_h_min_m / sigma
    );
    assert!(still.steps.iter().all(|r| r.contact_ratio == 0.0));
    let mut s = FilmSolver::with_problem(prob, FilmSettings::default()).unwrap();
    let half = run_cycles(
        &mut s,
        &LoadDiagram::rotating(w, 0.5, -PI / 2.0, 4.0),
        settings,
        |_| {},
    )
    .unwrap();
    assert!(
        half.summary.min_h_min_m / sigma < 4.0,
        "half-speed load: h/σ {} should reach contact",
        half.summary.min_h_min_m / sigma
    );
    assert!(half.steps.iter().any(|r| r.contact_ratio > 0.0));
    assert!(half.summary.mean_asperity_power_w > 1e3 * still.summary.mean_asperity_power_w);
}

/// A main-bearing-like diagram: a firing peak along −y every 360° on a rotating inertia load.
fn engine_like() -> LoadDiagram {
    let mut rows = String::from("crank_angle_deg,fx_n,fy_n\n");
    for i in 0..=360 {
        let a = 2.0 * i as f64;
        let gas = 60_000.0 * (-((a % 360.0 - 10.0) / 25.0).powi(2)).exp();
        let inertia = 6_000.0;
        let t = (2.0 * a).to_radians();
        rows.push_str(&format!(
            "{a},{},{}\n",
            inertia * t.cos(),
            -gas + inertia * t.sin() - 3_000.0
        ));
    }
    LoadDiagram::from_csv_str(&rows, "engine-like").unwrap()
}

#[test]
fn cycle_mass_balance_and_time_step_convergence() {
    // Discrete mass conservation over a whole cycle (supply − edge − storage), to 1e-6 of the
    // oil passed; and halving the crank-angle step changes the cycle's minimum film by < 2 %
    // (the criterion).
    let prob = bearing(groove(), Roughness::composite(0.4e-6));
    let diagram = engine_like();
    let run = |step: f64| {
        let mut s = FilmSolver::with_problem(prob.clone(), FilmSettings::default()).unwrap();
        run_cycles(
            &mut s,
            &diagram,
            CycleSettings {
                step_deg: step,
                max_cycles: 6,
                periodicity_tolerance: 1e-3,
                ..Default::default()
            },
            |_| {},
        )
        .unwrap()
    };
    let coarse = run(4.0);
    let fine = run(2.0);
    assert!(
        fine.periodic,
        "not periodic after {} cycles",
        fine.summary.cycles
    );
    assert!(
        fine.summary.mass_balance_error < 1e-6,
        "mass balance {}",
        fine.summary.mass_balance_error
    );
    let (a, b) = (coarse.summary.min_h_min_m, fine.summary.min_h_min_m);
    assert!((a - b).abs() < 0.02 * b, "min h_min {a} (4°) vs {b} (2°)");
}

#[test]
fn start_up_cycles_on_the_half_grid_reach_the_cold_start_periodic_cycle_sooner() {
    // One bearing and diagram run cold (steady film under the 0° load) and after one
    // start-up cycle on the half grid (6 × 60) whose journal and fill field carry over: both
    // reach the same periodic cycle, the warm run in fewer cycles on the fine grid.
    // Tolerance: each run ends within about its last periodicity residual r (in clearances) of
    // the periodic orbit (the orbit's error contracts ~250× per cycle), and h_min moves no
    // more than the journal does, so the two cycle minima may differ by (r_cold + r_warm)·c;
    // asserted with a factor 2. The cycle-mean power likewise, relative.
    // The shipped synthetic main-bearing diagram, at 1900 rpm: a cold start takes three
    // cycles there.
    let prob = bearing(groove(), Roughness::composite(0.5e-6));
    let c = prob.geometry.clearance_m;
    let diagram = LoadDiagram::from_csv(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("studies/load-diagrams/main-bearing-synthetic.csv"),
    )
    .unwrap();
    let run = |coarse_start_cycles: usize| {
        let mut s = FilmSolver::with_problem(prob.clone(), FilmSettings::default()).unwrap();
        run_cycles(
            &mut s,
            &diagram,
            CycleSettings {
                step_deg: 4.0,
                max_cycles: 6,
                coarse_start_cycles,
                ..Default::default()
            },
            |_| {},
        )
        .unwrap()
    };
    let (cold, warm) = (run(0), run(1));
    assert!(cold.periodic && warm.periodic);
    assert!(
        warm.summary.cycles < cold.summary.cycles,
        "warm start: {} fine cycles, cold: {}",
        warm.summary.cycles,
        cold.summary.cycles
    );
    let r = cold.summary.periodicity_residual + warm.summary.periodicity_residual;
    let (a, b) = (cold.summary.min_h_min_m, warm.summary.min_h_min_m);
    assert!(
        (a - b).abs() <= 2.0 * r * c,
        "min h_min {a} (cold) vs {b} (warm), residuals {r}"
    );
    let (pa, pb) = (
        cold.summary.mean_hydraulic_power_w,
        warm.summary.mean_hydraulic_power_w,
    );
    assert!((pa - pb).abs() <= 2.0 * r * pa, "power {pa} vs {pb} W");
    assert!(warm.summary.mass_balance_error < 1e-6);
}

/// Independent reference: the short-bearing (Ocvirk) mobility solution, half-Sommerfeld,
/// quasi-static, integrated with RK4 in time. With h = c − e·n(θ) and n = (cos θ, sin θ), the
/// short-bearing pressure is p = (6η/h³)·max(v·n, 0)·(L²/4 − z²) with the "squeeze velocity"
/// v = ė + (ω/2)·(e_y, −e_x), so the film force is F = ηRL³·∫ max(v·n, 0)·n/h³ dθ. Given the
/// load W and e, F is linear in |v| and its direction is set by φ = arg v: find φ so that F ∥ W,
/// then |v| = |W|/|F(φ, |v| = 1)|, and ė = v − (ω/2)(e_y, −e_x). (Booker's mobility method for
/// the short bearing, evaluated by quadrature instead of his closed forms.)
struct ShortBearingMobility {
    eta: f64,
    r: f64,
    l: f64,
    c: f64,
    omega: f64,
}

impl ShortBearingMobility {
    fn unit_force(&self, e: [f64; 2], phi: f64) -> [f64; 2] {
        let n = 400;
        let (mut fx, mut fy) = (0.0, 0.0);
        let d = PI / n as f64;
        for i in 0..n {
            let t = phi - PI / 2.0 + (i as f64 + 0.5) * d;
            let (s, co) = t.sin_cos();
            let h = self.c - e[0] * co - e[1] * s;
            let w = (t - phi).cos() / (h * h * h);
            fx += w * co * d;
            fy += w * s * d;
        }
        let k = self.eta * self.r * self.l.powi(3);
        [k * fx, k * fy]
    }

    fn e_dot(&self, e: [f64; 2], w: [f64; 2]) -> [f64; 2] {
        let target = w[1].atan2(w[0]);
        let wrap = |a: f64| (a + PI).rem_euclid(2.0 * PI) - PI;
        let g = |phi: f64| {
            let f = self.unit_force(e, phi);
            wrap(f[1].atan2(f[0]) - target)
        };
        // The force direction turns monotonically with φ: bracket the root, then bisect.
        let mut lo = target - PI / 2.0;
        let mut hi = target + PI / 2.0;
        while g(lo) > 0.0 {
            lo -= 0.5;
        }
        while g(hi) < 0.0 {
            hi += 0.5;
        }
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if g(mid) < 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let phi = 0.5 * (lo + hi);
        let f = self.unit_force(e, phi);
        let vmag = w[0].hypot(w[1]) / f[0].hypot(f[1]);
        let v = [vmag * phi.cos(), vmag * phi.sin()];
        [
            v[0] - 0.5 * self.omega * e[1],
            v[1] + 0.5 * self.omega * e[0],
        ]
    }

    /// Minimum film over the periodic cycle of `diagram` (RK4, `steps` per 720°).
    fn min_film(&self, diagram: &LoadDiagram, steps: usize, cycles: usize) -> f64 {
        let dt = 4.0 * PI / self.omega / steps as f64;
        let mut e = [0.0, -0.3 * self.c];
        let mut hmin = f64::INFINITY;
        for cyc in 0..cycles {
            for i in 0..steps {
                let a = |k: f64| (i as f64 + k) * 720.0 / steps as f64;
                let add = |e: [f64; 2], d: [f64; 2], s: f64| [e[0] + s * d[0], e[1] + s * d[1]];
                let k1 = self.e_dot(e, diagram.at(a(0.0)));
                let k2 = self.e_dot(add(e, k1, 0.5 * dt), diagram.at(a(0.5)));
                let k3 = self.e_dot(add(e, k2, 0.5 * dt), diagram.at(a(0.5)));
                let k4 = self.e_dot(add(e, k3, dt), diagram.at(a(1.0)));
                for j in 0..2 {
                    e[j] += dt / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
                }
                if cyc == cycles - 1 {
                    hmin = hmin.min(self.c - e[0].hypot(e[1]));
                }
            }
        }
        hmin
    }
}

#[test]
fn short_bearing_mobility_reference_agrees_in_minimum_film() {
    // A narrow bearing (L/D = 0.2) fed at ambient pressure through a top groove, under an
    // engine-like diagram. The references differ in known ways: Ocvirk neglects circumferential
    // pressure flow (≈ 5–8 % on load at L/D = 0.2, physics.md §6) and half-Sommerfeld ignores
    // film history and reformation (JFO); both shift h_min by a few per cent at moderate ε.
    // The finite bearing carries less than Ocvirk's, so its film is thinner. Require agreement
    // within 12 % of the reference cycle minimum (measured: 4.37 µm vs 4.82 µm, −9 %).
    let c = 50e-6;
    let omega = 2000.0 * PI / 30.0;
    let mut prob = FilmProblem::representative_main_bearing(Grid {
        n_axial: 12,
        n_circ: 120,
    });
    prob.geometry = BearingGeometry {
        radius_m: 0.05,
        length_m: 0.02,
        clearance_m: c,
        edge_relief: EdgeRelief::NONE,
    };
    prob.supply = vec![Supply {
        feature: groove(),
        pressure_pa: 0.0,
    }];
    prob.roughness = Roughness::smooth();
    prob.viscosity = FilmViscosity::isoviscous(0.01);
    prob.speed_rad_s = omega;
    let mut rows = String::from("crank_angle_deg,fx_n,fy_n\n");
    for i in 0..=180 {
        let a = 4.0 * i as f64;
        let peak = 9_000.0 * (-((a - 370.0) / 30.0).powi(2)).exp();
        let t = (2.0 * a).to_radians();
        rows.push_str(&format!(
            "{a},{},{}\n",
            1_500.0 * t.cos(),
            -peak + 1_500.0 * t.sin() - 1_500.0
        ));
    }
    let diagram = LoadDiagram::from_csv_str(&rows, "mobility").unwrap();
    let reference = ShortBearingMobility {
        eta: 0.01,
        r: 0.05,
        l: 0.02,
        c,
        omega,
    }
    .min_film(&diagram, 1440, 4);
    let mut s = FilmSolver::with_problem(prob, FilmSettings::default()).unwrap();
    let res = run_cycles(
        &mut s,
        &diagram,
        CycleSettings {
            // 4° steps: halving them moves min h_min by < 2 % (the convergence test above).
            step_deg: 4.0,
            max_cycles: 6,
            ..Default::default()
        },
        |_| {},
    )
    .unwrap();
    let ours = res.summary.min_h_min_m;
    eprintln!("mobility reference: JFO {ours:e} m vs short bearing {reference:e} m");
    assert!(
        (ours - reference).abs() < 0.12 * reference,
        "JFO finite bearing h_min {ours} vs short-bearing mobility {reference}"
    );
}

#[test]
fn journal_inertia_adds_the_centripetal_force_of_a_synchronous_orbit() {
    // A load rotating with the journal drives a circular orbit of radius e at ω. With journal
    // mass m the film must supply W + m·ω²·e (the centripetal force is provided by the film,
    // net of the load), so the eccentricity equals the steady one under that force's
    // magnitude. m is exaggerated (4 t) to make the term matter (m ω² e ≈ 5 kN here). Same
    // 3 % tolerance as the massless synchronous test (first-order splitting of the step).
    let prob = bearing(ring(), Roughness::smooth());
    let c = prob.geometry.clearance_m;
    let (w, m, omega) = (15_000.0, 4_000.0, prob.speed_rad_s);
    let mut s = FilmSolver::with_problem(prob.clone(), FilmSettings::default()).unwrap();
    let res = run_cycles(
        &mut s,
        &LoadDiagram::rotating(w, 1.0, -PI / 2.0, 2.0),
        CycleSettings {
            step_deg: 2.0,
            max_cycles: 4,
            periodicity_tolerance: 2e-3,
            journal_mass_kg: m,
            ..Default::default()
        },
        |_| {},
    )
    .unwrap();
    let last = res.steps.last().unwrap();
    let e = last.eccentricity_m;
    let need = [
        last.load_n[0] + m * omega * omega * e[0],
        last.load_n[1] + m * omega * omega * e[1],
    ];
    let mut steady = FilmSolver::with_problem(prob, FilmSettings::default()).unwrap();
    let eq = solve_equilibrium(
        &mut steady,
        LoadTarget { force_n: need },
        None,
        EquilibriumSettings::default(),
    )
    .unwrap();
    let eps = e[0].hypot(e[1]) / c;
    assert!(
        (eps - eq.eccentricity_ratio).abs() < 0.03 * eq.eccentricity_ratio,
        "ε {eps} with inertia vs steady {} under |W + mω²e| = {}",
        eq.eccentricity_ratio,
        need[0].hypot(need[1])
    );
    // And the inertia term is not negligible in this test.
    assert!(m * omega * omega * e[0].hypot(e[1]) > 0.1 * w);
}

#[test]
fn a_cycle_on_a_pool_gives_the_same_numbers_as_on_one_thread() {
    // On a worker of a two-thread pool the film runs independent passes on both cores: its
    // position derivatives beside each factorization (film/solver.rs,
    // `factorize_beside_derivatives`), its next Jacobian beside its residual and its outputs'
    // three parts (`beside`). Each side computes exactly what it computes alone, so the cycle
    // must be the same to the bit. Two films: the isoviscous one, and a piezoviscous one whose
    // journal runs into the asperities (σ 2 µm against a film of 3-4 µm: every output path,
    // the contact terms included).
    let mut rough = bearing(groove(), Roughness::composite(2.0e-6));
    rough.viscosity.alpha_per_pa = 1.2e-8;
    let diagram = LoadDiagram::from_csv(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("studies/load-diagrams/main-bearing-synthetic.csv"),
    )
    .unwrap();
    let settings = CycleSettings {
        step_deg: 8.0,
        max_cycles: 1,
        ..Default::default()
    };
    for (prob, contact) in [
        (bearing(groove(), Roughness::composite(0.5e-6)), false),
        (rough, true),
    ] {
        let run = || {
            let mut s = FilmSolver::with_problem(prob.clone(), FilmSettings::default()).unwrap();
            run_cycles(&mut s, &diagram, settings, |_| {}).unwrap()
        };
        let alone = run();
        if contact {
            // Otherwise the comparison would not cover the contact terms.
            let w = alone.summary.mean_asperity_power_w;
            assert!(w > 0.0, "no asperity contact: {w}");
        }
        for threads in [2, 1] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let pooled = pool.install(run);
            // (Debug prints every float to its shortest round-trip form: equal text, equal
            // bits.)
            assert_eq!(format!("{:?}", alone.steps), format!("{:?}", pooled.steps));
            assert_eq!(
                format!("{:?}", alone.summary),
                format!("{:?}", pooled.summary).replace(
                    &format!("wall_s: {:?}", pooled.summary.wall_s),
                    &format!("wall_s: {:?}", alone.summary.wall_s)
                )
            );
        }
    }
}
