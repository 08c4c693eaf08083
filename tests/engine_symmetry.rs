//! Bearings that repeat one another up to a crank-angle shift (`numerics.reuse_shifted_bearings`).
//!
//! In an in-line engine every cylinder shares the axis direction, so throw k's pin force in
//! the fixed frame is one function of its own phase: T_k(φ) = T(φ − o_k), with the firing
//! offsets o = 0, 480, 240, 600, 120, 360° for cylinders 1…6 (order 1-5-3-6-2-4, 120° apart).
//! The determinate split gives MB1 = ½T(φ), MB7 = ½T(φ − 360°), and for the inner bearings
//! ½(T_k + T_{k+1}), so MB3, MB5 and MB6 are MB2 delayed by 480°, 120° and 360°; MB4 is its own.
//! Identical bearings under delayed loads have the same periodic cycle, delayed: the run
//! simulates MB1, MB2 and MB4 only. These tests check the detection and that the copies are
//! what an independent simulation of each bearing gives.

use lubeopt::study::run::{run_condition, ConditionRun, RunSettings};
use lubeopt::study::{DesignOverrides, Study, DEFAULT_ENGINE_STUDY};

fn run(reuse: bool, design: &DesignOverrides) -> ConditionRun {
    let mut study = Study::parse(
        DEFAULT_ENGINE_STUDY,
        std::path::Path::new("default-engine.toml"),
    )
    .unwrap();
    study.numerics.reuse_shifted_bearings = reuse;
    let cond = study.condition("1900rpm").unwrap().clone();
    let settings = RunSettings {
        grid: lubeopt::film::Grid {
            n_axial: 8,
            n_circ: 64,
        },
        step_deg: 8.0,
        max_cycles: 12,
        // Tight, so that both runs sit on the periodic cycle and differ only by what is left.
        periodicity: 1e-6,
    };
    run_condition(&study, &cond, &study.cases[0], design, settings, &|_| {}).unwrap()
}

#[test]
fn shifted_bearings_are_detected_and_equal_their_own_simulation() {
    let reused = run(true, &DesignOverrides::default());
    let shifts: Vec<Option<(usize, f64)>> =
        reused.bearings.iter().map(|b| b.shifted_from).collect();
    assert_eq!(
        shifts,
        vec![
            None,
            None,
            Some((2, 480.0)),
            None,
            Some((2, 120.0)),
            Some((2, 360.0)),
            Some((1, 360.0)),
        ]
    );
    let own = run(false, &DesignOverrides::default());
    assert!(own.bearings.iter().all(|b| b.shifted_from.is_none()));
    for (a, b) in reused.bearings.iter().zip(&own.bearings) {
        assert!(a.cycle.periodic && b.cycle.periodic);
        // Both runs stop within 1e-6·c of the periodic orbit at the cycle start; the cycle
        // quantities then agree to about that (1e-5 relative asserted for the film and the
        // powers, far below the 1e-3 differences the default tolerance leaves).
        let (sa, sb) = (&a.cycle.summary, &b.cycle.summary);
        let rel = |x: f64, y: f64| (x - y).abs() / y.abs().max(1e-30);
        assert!(
            rel(sa.min_h_min_m, sb.min_h_min_m) < 1e-5,
            "MB{}: min h_min {} vs {}",
            a.bearing,
            sa.min_h_min_m,
            sb.min_h_min_m
        );
        assert!(rel(sa.mean_hydraulic_power_w, sb.mean_hydraulic_power_w) < 1e-5);
        assert!(rel(sa.max_p_max_pa, sb.max_p_max_pa) < 1e-5);
        assert_eq!(sa.min_h_min_crank_deg, sb.min_h_min_crank_deg);
        // Step by step over the cycle, on the same crank angles.
        assert_eq!(a.cycle.steps.len(), b.cycle.steps.len());
        for (p, q) in a.cycle.steps.iter().zip(&b.cycle.steps) {
            assert_eq!(p.crank_angle_deg, q.crank_angle_deg);
            assert!(
                (p.h_min_m - q.h_min_m).abs() < 1e-5 * q.h_min_m,
                "MB{} at {}°: h_min {} vs {}",
                a.bearing,
                p.crank_angle_deg,
                p.h_min_m,
                q.h_min_m
            );
            assert!((p.load_n[0] - q.load_n[0]).abs() < 1e-6 * (1.0 + q.load_n[0].abs()));
        }
    }
}

#[test]
fn a_bearing_that_differs_is_simulated() {
    // MB7 with its own clearance is not MB1 any more; MB6 still repeats MB2.
    let design = DesignOverrides {
        bearing_clearance_m: vec![(7, 60e-6)],
        ..Default::default()
    };
    let r = run(true, &design);
    assert_eq!(r.bearings[6].shifted_from, None);
    assert_eq!(r.bearings[5].shifted_from, Some((2, 360.0)));
    assert!((r.bearings[6].clearance_m - 60e-6).abs() < 1e-15);
}
