//! The crank train's coupling (reduced crankshaft on its supports, implicit in crank angle)
//! against limits with independent answers: linear springs far stiffer than the shaft give the
//! continuous beam on rigid supports, a shaft hinged at every journal gives the lever rule,
//! and at every step the support forces balance the pin forces less the shaft's inertia.
//! The film-supported train is checked in `cli_run.rs` (one engine condition).

use lubeopt::crank_train::{run_crank_train, CrankTrainSettings, LinearSupport};
use lubeopt::crankshaft::{
    lever_rule_loads, BeamModelOptions, CrankshaftBeam, CrankshaftGeometry, CrankshaftModel,
    ReducedCrankshaft,
};
use std::f64::consts::PI;

fn shaft(hinged: bool, n_modes: usize) -> (CrankshaftBeam, ReducedCrankshaft) {
    let beam = CrankshaftGeometry::default().to_beam().unwrap();
    let model = CrankshaftModel::new(
        &beam,
        &BeamModelOptions {
            hinged_at_journals: hinged,
            elements_per_segment: 2,
        },
    )
    .unwrap();
    let reduced = model.reduce(n_modes).unwrap();
    (beam, reduced)
}

fn springs(k: f64, kt: f64) -> Vec<LinearSupport> {
    vec![
        LinearSupport {
            stiffness_n_m: k,
            tilt_stiffness_nm: kt,
            clearance_m: 55e-6,
            width_m: 0.04,
        };
        7
    ]
}

/// Pin forces of a firing-like pattern, constant in time.
fn fixed_pins(_deg: f64) -> Vec<[f64; 2]> {
    (0..6)
        .map(|k| {
            let a = 2.0 * PI * k as f64 / 3.0;
            [-5e4 * a.sin() + 1e4, -1.2e5 * (1.0 + 0.5 * a.cos())]
        })
        .collect()
}

/// Pin forces rotating with the crank at different phases and sizes.
fn rotating_pins(deg: f64) -> Vec<[f64; 2]> {
    (0..6)
        .map(|k| {
            let a = (deg + 120.0 * k as f64).to_radians();
            let m = 3e4 * (1.0 + 0.3 * k as f64);
            [m * a.cos(), m * a.sin() - 2e4]
        })
        .collect()
}

fn quasi_static(step_deg: f64, max_cycles: usize) -> CrankTrainSettings {
    CrankTrainSettings {
        step_deg,
        max_cycles,
        force_tolerance: 1e-10,
        shaft_inertia: false,
        ..Default::default()
    }
}

/// The constant firing-like pins at 1900 rpm, quasi-static, 10° steps, two cycles.
fn run_fixed_pins<S: lubeopt::crank_train::JournalSupport>(
    reduced: &ReducedCrankshaft,
    supports: &mut [S],
) -> Result<lubeopt::crank_train::CrankTrainResult, lubeopt::crank_train::CrankTrainError> {
    let omega = 1900.0 * PI / 30.0;
    run_crank_train(
        reduced,
        supports,
        &fixed_pins,
        omega,
        quasi_static(10.0, 2),
        |_| {},
    )
}

fn max_err(a: &[[f64; 2]], b: &[[f64; 2]]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x[0] - y[0]).abs().max((x[1] - y[1]).abs()))
        .fold(0.0, f64::max)
}

fn last_loads(r: &lubeopt::crank_train::CrankTrainResult) -> Vec<[f64; 2]> {
    r.bearings
        .iter()
        .map(|b| b.steps.last().unwrap().load_n)
        .collect()
}

#[test]
fn stiff_springs_reproduce_the_continuous_beam_on_rigid_supports() {
    // Springs of 1e13 N/m under a shaft whose journal stiffness is ~1e9 N/m: the support loads
    // differ from the rigid-support solution by the relative compliance, ~1e-4 of the load
    // (asserted 1e-3). Tilt springs zero: rigid supports in the beam model restrain
    // translations only.
    let (_, reduced) = shaft(false, 4);
    let mut sup = springs(1e13, 0.0);
    let r = run_fixed_pins(&reduced, &mut sup).unwrap();
    let (_, rigid) = reduced.static_rigid_supports(&fixed_pins(0.0)).unwrap();
    let scale = rigid.iter().map(|f| f[0].hypot(f[1])).fold(0.0, f64::max);
    let err = max_err(&last_loads(&r), &rigid);
    eprintln!(
        "stiff springs vs rigid supports: {:.2e} of the largest load",
        err / scale
    );
    assert!(err < 1e-3 * scale);
    // And they are not the lever rule (the continuous beam is indeterminate).
    let lever = lever_rule_loads(
        &CrankshaftGeometry::default().to_beam().unwrap(),
        &fixed_pins(0.0),
    )
    .unwrap();
    assert!(max_err(&rigid, &lever) > 0.05 * scale);
}

#[test]
fn a_shaft_hinged_at_every_journal_reproduces_the_lever_rule() {
    // Hinged journals carry no bending moment, so each span is simply supported and the loads
    // are statically determinate whatever the support stiffness: the lever rule to the Newton
    // tolerance (1e-10 of the load; 1e-7 asserted for round-off in the 28-DOF solve).
    let omega = 1400.0 * PI / 30.0;
    let (beam, reduced) = shaft(true, 0);
    for k in [2e8, 5e9] {
        let mut sup = springs(k, 0.0);
        let r = run_crank_train(
            &reduced,
            &mut sup,
            &rotating_pins,
            omega,
            quasi_static(10.0, 2),
            |_| {},
        )
        .unwrap();
        let mut worst: f64 = 0.0;
        for (i, bal) in r.balance.iter().enumerate() {
            let lever = lever_rule_loads(&beam, &rotating_pins(bal.crank_angle_deg)).unwrap();
            let loads: Vec<[f64; 2]> = r.bearings.iter().map(|b| b.steps[i].load_n).collect();
            worst = worst.max(max_err(&loads, &lever));
        }
        eprintln!("hinged shaft on {k:.0e} N/m springs vs lever rule: {worst:.2e} N");
        assert!(worst < 1e-7 * 1e5, "{worst} N");
    }
}

#[test]
fn support_forces_balance_pin_forces_less_shaft_inertia_at_every_step() {
    // With the shaft's mass and rotating loads on soft springs (the shaft rings): Σ support
    // forces = Σ pin forces − Σ m·ü at every step, to the Newton tolerance (1e-8 of the
    // largest pin force). The inertia term must be present (it is not negligible here), and
    // a second cycle repeats the first (periodic, linear system).
    let omega = 2150.0 * PI / 30.0;
    let (_, reduced) = shaft(false, 4);
    let mut sup = springs(3e7, 1e5);
    let settings = CrankTrainSettings {
        step_deg: 2.0,
        max_cycles: 6,
        force_tolerance: 1e-8,
        ..Default::default()
    };
    let r = run_crank_train(&reduced, &mut sup, &rotating_pins, omega, settings, |_| {}).unwrap();
    let scale = 3e4 * 2.5;
    let worst = r
        .balance
        .iter()
        .map(|b| b.imbalance_n())
        .fold(0.0, f64::max);
    let inertia = r
        .balance
        .iter()
        .map(|b| b.shaft_inertia_n[0].hypot(b.shaft_inertia_n[1]))
        .fold(0.0, f64::max);
    eprintln!(
        "force balance: worst {worst:.2e} N, shaft inertia up to {inertia:.0} N, {} cycles, residual {:.1e}",
        r.cycles, r.periodicity_residual
    );
    assert!(worst < 1e-6 * scale);
    assert!(
        inertia > 1e-3 * scale,
        "inertia {inertia} N: the test needs a moving shaft"
    );
    assert!(r.periodic);
}

/// A linear spring whose journal may not leave a circle of `limit_m` (its admissible
/// region), as a film's journal may not run more than 2σ into the asperities: a load beyond
/// k·limit cannot be carried.
struct Stop {
    spring: LinearSupport,
    limit_m: f64,
}

impl lubeopt::crank_train::JournalSupport for Stop {
    type Checkpoint = ();
    fn rest_position(&mut self, load_n: [f64; 2]) -> lubeopt::film::JournalState {
        let rest = self.spring.rest_position(load_n);
        self.admissible(rest)
    }
    fn start(
        &mut self,
        s: &lubeopt::film::JournalState,
        dt_s: f64,
    ) -> Result<(), lubeopt::film::FilmError> {
        self.spring.start(s, dt_s)
    }
    fn respond(
        &mut self,
        s: &lubeopt::film::JournalState,
    ) -> Result<lubeopt::film::FilmSolution, lubeopt::film::FilmError> {
        self.spring.respond(s)
    }
    fn accept(&mut self) {}
    fn set_time_step(&mut self, _dt_s: f64) -> Result<(), lubeopt::film::FilmError> {
        Ok(())
    }
    fn checkpoint(&self) -> Self::Checkpoint {}
    fn restore(&mut self, _checkpoint: &Self::Checkpoint) {}
    fn admissible(&self, s: lubeopt::film::JournalState) -> lubeopt::film::JournalState {
        let e = s.ex_m.hypot(s.ey_m);
        if e <= self.limit_m {
            return s;
        }
        lubeopt::film::JournalState {
            ex_m: s.ex_m * self.limit_m / e,
            ey_m: s.ey_m * self.limit_m / e,
            ..s
        }
    }
    fn clearance_and_width_m(&self) -> (f64, f64) {
        self.spring.clearance_and_width_m()
    }
}

#[test]
fn a_load_past_a_supports_limit_fails_and_names_the_bearing() {
    // Springs of 1e10 N/m carry the ~1e5 N pin loads at ~10 µm; MB4's journal may not leave
    // 1 µm, so its share cannot be carried: the step stalls, and says which bearing the
    // Newton step pushed past its limit (the others are free).
    let (_, reduced) = shaft(false, 4);
    let mut sup: Vec<Stop> = springs(1e10, 0.0)
        .into_iter()
        .enumerate()
        .map(|(j, spring)| Stop {
            spring,
            limit_m: if j == 3 { 1e-6 } else { 1.0 },
        })
        .collect();
    let e = run_fixed_pins(&reduced, &mut sup).expect_err("MB4 cannot carry its load");
    let msg = e.to_string();
    assert!(
        msg.contains("main bearing 4 past the contact limit"),
        "{msg}"
    );
    // The same springs without the stop carry it (the failure is the limit's).
    let mut free = springs(1e10, 0.0);
    assert!(run_fixed_pins(&reduced, &mut free).is_ok());
}

/// Pin forces at a crank angle.
type Pins = Box<dyn Fn(f64) -> Vec<[f64; 2]> + Sync>;

/// The default engine's 1900 rpm condition on coarse numerics (8 × 64 films, 8° steps).
fn film_train(
    settings: CrankTrainSettings,
) -> (
    lubeopt::study::Study,
    lubeopt::crank_train::CrankTrainResult,
    Pins,
) {
    film_train_on(
        lubeopt::film::Grid {
            n_axial: 8,
            n_circ: 64,
        },
        settings,
    )
}

/// The default engine's 1900 rpm condition on films of `grid`.
fn film_train_on(
    grid: lubeopt::film::Grid,
    settings: CrankTrainSettings,
) -> (
    lubeopt::study::Study,
    lubeopt::crank_train::CrankTrainResult,
    Pins,
) {
    use lubeopt::film::{FilmPattern, FilmSettings, FilmSolver};
    use lubeopt::study::{DesignOverrides, Study};
    let study = Study::parse(
        lubeopt::study::DEFAULT_ENGINE_STUDY,
        std::path::Path::new("default-engine.toml"),
    )
    .unwrap();
    let cond = study.condition("1900rpm").unwrap().clone();
    let pattern = std::sync::Arc::new(FilmPattern::new(grid).unwrap());
    let t = cond.oil_temperature_c + cond.temperature_rise_c;
    let mut films: Vec<FilmSolver> = (1..=7)
        .map(|b| {
            let p = study.bearing_problem_at(
                b,
                &cond,
                &study.cases[0],
                &DesignOverrides::default(),
                grid,
                t,
            );
            FilmSolver::new(p, pattern.clone(), FilmSettings::default()).unwrap()
        })
        .collect();
    let engine = study.engine();
    let trace = study.pressure_trace(&cond).unwrap();
    let omega = cond.speed_rpm * PI / 30.0;
    let pins =
        move |deg: f64| lubeopt::engine::throw_forces(&engine, omega, &|_, a| trace.at(a), deg);
    let shaft = study.reduced_crankshaft().unwrap();
    let r = run_crank_train(&shaft, &mut films, &pins, omega, settings, |_| {}).unwrap();
    (study, r, Box::new(pins))
}

#[test]
fn seven_films_carry_the_engine_with_loads_between_the_determinate_and_rigid_limits() {
    // The default engine at 1900 rpm on the flexible shaft and seven mixed-lubrication films.
    // 1. Force balance at every step of the last cycle: Σ film forces = Σ pin forces − shaft
    //    inertia to the Newton tolerance. The step stops when every journal's force residual
    //    is within 1e-5 of the largest pin force per component; the shaft's elastic forces
    //    cancel in the sum, so the seven journals' residuals add up to at most 7·√2·1e-5 of
    //    it in magnitude (measured: 1.0e-5 without and 3.2e-5 with the front relaxation of
    //    session 19, which ends the steps at other points inside the tolerance).
    // 2. Loads: the films are about as stiff as the shaft, so each bearing's load lies between
    //    the two limits of support stiffness — the determinate split (supports soft against the
    //    shaft, as if hinged) and the continuous beam on rigid supports — apart from the film's
    //    own dynamics (squeeze lag, shaft inertia). Asserted on each bearing's peak load: within
    //    the bracket of the two limits' peaks widened by 10 % of the larger.
    let settings = CrankTrainSettings {
        step_deg: 8.0,
        max_cycles: 2,
        force_tolerance: 1e-5,
        ..Default::default()
    };
    let (study, r, pins) = film_train(settings);
    let peak_pin = (0..90)
        .flat_map(|i| pins(8.0 * i as f64))
        .map(|f| f[0].hypot(f[1]))
        .fold(0.0, f64::max);
    let worst = r
        .balance
        .iter()
        .map(|b| b.imbalance_n())
        .fold(0.0, f64::max);
    eprintln!(
        "film train: {} cycles, residual {:.1e}, {} Newton iterations in the last cycle, worst imbalance {worst:.2e} N of {peak_pin:.0} N, wall {:.1} s ({:.1} s in films)",
        r.cycles, r.periodicity_residual, r.newton_iterations, r.wall_s, r.support_wall_s
    );
    assert!(
        worst <= 7.0 * 2f64.sqrt() * 1e-5 * peak_pin,
        "imbalance {worst} N"
    );
    let shaft = study.reduced_crankshaft().unwrap();
    let beam = study.crankshaft_geometry().to_beam().unwrap();
    for j in 0..7 {
        let steps = &r.bearings[j].steps;
        let coupled = steps
            .iter()
            .map(|s| s.load_n[0].hypot(s.load_n[1]))
            .fold(0.0, f64::max);
        let (mut det, mut rigid): (f64, f64) = (0.0, 0.0);
        for s in steps {
            let p = pins(s.crank_angle_deg % 720.0);
            let l = lever_rule_loads(&beam, &p).unwrap()[j];
            let g = shaft.static_rigid_supports(&p).unwrap().1[j];
            det = det.max(l[0].hypot(l[1]));
            rigid = rigid.max(g[0].hypot(g[1]));
        }
        let (lo, hi) = (det.min(rigid), det.max(rigid));
        eprintln!(
            "MB{}: peak load coupled {:.1} kN, determinate {:.1} kN, rigid continuous {:.1} kN; min h_min {:.2} µm",
            j + 1,
            coupled * 1e-3,
            det * 1e-3,
            rigid * 1e-3,
            r.bearings[j].summary.min_h_min_m * 1e6
        );
        assert!(
            coupled >= lo - 0.1 * hi && coupled <= hi * 1.1,
            "MB{} peak {coupled} N outside [{lo}, {hi}] ± 10 %",
            j + 1
        );
    }
}

#[test]
fn start_up_cycles_on_half_grids_reach_the_cold_start_periodic_cycle_sooner() {
    // The train on 12 × 96 films at 8°, cold (ramp from centred journals) and after one
    // start-up cycle on 6 × 48 films whose shaft state and films carry over: the same
    // periodic cycle, the warm run in fewer cycles on the fine grids. Tolerance as for one
    // bearing (tests/cycle_single_bearing.rs): each run is within about its last periodicity
    // residual r (in clearances) of the periodic orbit and a film's h_min moves no more than
    // its journal edge, so per bearing |Δ min h_min| ≤ (r_cold + r_warm)·c, asserted with a
    // factor 2.
    let grid = lubeopt::film::Grid {
        n_axial: 12,
        n_circ: 96,
    };
    let run = |coarse_start_cycles: usize| {
        let settings = CrankTrainSettings {
            step_deg: 8.0,
            max_cycles: 4,
            coarse_start_cycles,
            ..Default::default()
        };
        film_train_on(grid, settings).1
    };
    let (cold, warm) = (run(0), run(1));
    assert!(cold.periodic && warm.periodic);
    assert_eq!((cold.startup_cycles, warm.startup_cycles), (0, 1));
    assert!(
        warm.cycles < cold.cycles,
        "warm start: {} fine cycles, cold: {}",
        warm.cycles,
        cold.cycles
    );
    let r = cold.periodicity_residual + warm.periodicity_residual;
    let study = lubeopt::study::Study::parse(
        lubeopt::study::DEFAULT_ENGINE_STUDY,
        std::path::Path::new("default-engine.toml"),
    )
    .unwrap();
    for j in 0..7 {
        let c = clearance_at_1900rpm(&study, grid, j + 1);
        let (a, b) = (
            cold.bearings[j].summary.min_h_min_m,
            warm.bearings[j].summary.min_h_min_m,
        );
        eprintln!(
            "MB{}: min h_min cold {:.5} µm, warm {:.5} µm (bound {:.5} µm)",
            j + 1,
            a * 1e6,
            b * 1e6,
            2.0 * r * c * 1e6
        );
        assert!((a - b).abs() <= 2.0 * r * c, "MB{}: {a} vs {b}", j + 1);
    }
}

#[test]
fn bordered_steps_reach_the_periodic_cycle_of_nested_steps() {
    // The train on 12 × 96 films at 8°, its steps by bordered iterations (one film linear solve
    // per train iteration) and by nested ones (every film solved to its tolerance at every
    // trial state). Each step converges to its force tolerance, here 1e-6 of the largest pin
    // force, where the journal positions agree to ~1e-6 of the load over the film stiffness
    // (< 1e-4 µm); what is left is each run's distance from the periodic orbit, within about
    // its last periodicity residual r (in clearances), so per bearing |Δ min h_min| ≤
    // (r_a + r_b)·c, asserted with a factor 2 and a 1e-4 µm floor for the step tolerance
    // (measured: 2e-6 µm).
    let grid = lubeopt::film::Grid {
        n_axial: 12,
        n_circ: 96,
    };
    let run = |bordered_steps: bool| {
        let settings = CrankTrainSettings {
            step_deg: 8.0,
            max_cycles: 6,
            force_tolerance: 1e-6,
            periodicity_tolerance: 1e-4,
            bordered_steps,
            ..Default::default()
        };
        film_train_on(grid, settings)
    };
    let ((study, bordered, _), (_, nested, _)) = (run(true), run(false));
    assert!(bordered.periodic && nested.periodic);
    // Most steps converge by the bordered iterations (measured: 4 of 90 fall back).
    assert!(
        bordered.bordered_fallbacks * 10 <= 90,
        "{} of 90 steps fell back to nested steps",
        bordered.bordered_fallbacks
    );
    assert_eq!(nested.bordered_fallbacks, 0);
    let r = bordered.periodicity_residual + nested.periodicity_residual;
    for j in 0..7 {
        let c = clearance_at_1900rpm(&study, grid, j + 1);
        let (a, b) = (
            bordered.bearings[j].summary.min_h_min_m,
            nested.bearings[j].summary.min_h_min_m,
        );
        let bound = (2.0 * r * c).max(1e-10);
        eprintln!(
            "MB{}: min h_min bordered {:.5} µm, nested {:.5} µm (bound {:.5} µm)",
            j + 1,
            a * 1e6,
            b * 1e6,
            bound * 1e6
        );
        assert!((a - b).abs() <= bound, "MB{}: {a} vs {b}", j + 1);
    }
}

/// Radial clearance (m) of main bearing `bearing` in the default engine's 1900 rpm film.
fn clearance_at_1900rpm(
    study: &lubeopt::study::Study,
    grid: lubeopt::film::Grid,
    bearing: usize,
) -> f64 {
    let cond = study.condition("1900rpm").unwrap().clone();
    let t = cond.oil_temperature_c + cond.temperature_rise_c;
    study
        .bearing_problem_at(
            bearing,
            &cond,
            &study.cases[0],
            &lubeopt::study::DesignOverrides::default(),
            grid,
            t,
        )
        .geometry
        .clearance_m
}

#[test]
fn cycle_min_films_converge_in_grid_and_time_step() {
    // Issue 4: time-step and grid convergence of each bearing's cycle min h_min, coupled
    // 1900 rpm. The end journals tilt by ~350 µrad and run into their edges, so the films
    // are thin (−0.1 to 1 µm) and a relative tolerance would mean nothing: the bounds are
    // absolute, in units of the composite roughness σ = 0.5 µm. Measured (this test's
    // printout): halving the step on 8 × 64 moves no bearing by more than 0.035 µm, refining
    // 8 × 64 to 12 × 120 by 0.075 µm (MB4; 16 × 160 moves it 0.032 µm further). Bounds:
    // 0.1σ and 0.25σ. Before the films integrated the asperity load over each cell's width
    // and took h_min at the edges, MB1 moved 0.35 µm between these grids (BENCHMARKS.md,
    // session 21).
    let sigma = 0.5e-6;
    let run = |n_axial, n_circ, step_deg| {
        let settings = CrankTrainSettings {
            step_deg,
            ..Default::default()
        };
        let r = film_train_on(lubeopt::film::Grid { n_axial, n_circ }, settings).1;
        assert!(r.periodic, "{n_axial}x{n_circ} at {step_deg}° not periodic");
        r.bearings
            .iter()
            .map(|b| b.summary.min_h_min_m)
            .collect::<Vec<f64>>()
    };
    let base = run(8, 64, 4.0);
    let half_step = run(8, 64, 2.0);
    let finer = run(12, 120, 4.0);
    for j in 0..7 {
        eprintln!(
            "MB{}: min h_min 8x64@4° {:.3} µm, @2° {:.3} µm, 12x120@4° {:.3} µm",
            j + 1,
            base[j] * 1e6,
            half_step[j] * 1e6,
            finer[j] * 1e6
        );
        assert!(
            (half_step[j] - base[j]).abs() <= 0.1 * sigma,
            "MB{}: step halving moved min h_min {} -> {}",
            j + 1,
            base[j],
            half_step[j]
        );
        assert!(
            (finer[j] - base[j]).abs() <= 0.25 * sigma,
            "MB{}: grid refinement moved min h_min {} -> {}",
            j + 1,
            base[j],
            finer[j]
        );
    }
}
