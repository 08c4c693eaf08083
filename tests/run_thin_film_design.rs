//! A thin-film design of the default study's design space that the optimizer's 8 × 64
//! exploration grid could not run: SAE 0W20 at 110 °C, 79.6 µm clearance, composite σ 0.75 µm,
//! MB4 at 1400 rpm and MB1 at 1900 rpm. Near the peak load the journal sits at e/c ≈ 0.987
//! (h_min ≈ 1 µm, h/σ ≈ 1.4), where the coarse film's force is smooth only between cells: from
//! a nearly balanced position full Newton steps turned the journal by a cell or more and landed
//! 1–2 µm deeper in the asperities (10³ times the load), and the position iteration cycled for
//! its 60 iterations. With backtracking from such trials and turns limited to half a cell it
//! converges; this checks that the runs complete and agree with a finer grid within the coarse
//! grid's own error.

use lubeopt::film::Grid;
use lubeopt::study::run::{run_condition, ConditionRun, RunSettings};
use lubeopt::study::{DesignOverrides, Study, DEFAULT_ENGINE_STUDY};

fn run(grid: Grid, condition: &str) -> ConditionRun {
    let text = DEFAULT_ENGINE_STUDY
        .replace("clearance_um = 55.0 ", "clearance_um = 79.5964568031 ")
        .replace("rq_journal_um = 0.2 ", "rq_journal_um = 0.298960 ")
        .replace("rq_shell_um = 0.458 ", "rq_shell_um = 0.684618 ")
        .replace("oil = \"SAE 15W40\"", "oil = \"SAE 0W20\"");
    assert_ne!(text, DEFAULT_ENGINE_STUDY);
    let study = Study::parse(&text, std::path::Path::new("thin-film.toml")).unwrap();
    let cond = study.condition(condition).unwrap().clone();
    let settings = RunSettings {
        grid,
        step_deg: 8.0,
        max_cycles: 12,
        periodicity: 1e-3,
    };
    let design = DesignOverrides::default();
    run_condition(&study, &cond, &study.cases[0], &design, settings, &|_| {})
        .unwrap_or_else(|e| panic!("{grid:?}, {condition}: {e}"))
}

#[test]
fn the_thin_film_design_runs_on_the_exploration_grid_and_agrees_with_a_finer_one() {
    for condition in ["1400rpm", "1900rpm"] {
        check(condition);
    }
}

fn check(condition: &str) {
    let coarse = run(
        Grid {
            n_axial: 8,
            n_circ: 64,
        },
        condition,
    );
    let fine = run(
        Grid {
            n_axial: 12,
            n_circ: 120,
        },
        condition,
    );
    assert!(coarse.periodic() && fine.periodic());
    // Deep in the asperities (h/σ ≈ 1.3–1.5) the cycle min h_min converges slowly with the
    // grid (about first order: the Couette flux is upwinded). At 8° the 8 × 64 grid is up to
    // 30 % off the 12 × 120 grid here (MB1 at 1900 rpm: 0.95 against 0.73 µm; MB4 at 1400 rpm
    // 26 % below), bearings that ran before the fix included; 40 % is that grid error with a
    // margin. A cycle that stalled at a non-equilibrium position would miss by the 1–2 µm the
    // failing iterations jumped.
    for (a, b) in coarse.bearings.iter().zip(&fine.bearings) {
        let (h_coarse, h_fine) = (a.cycle.summary.min_h_min_m, b.cycle.summary.min_h_min_m);
        assert!(
            (h_coarse - h_fine).abs() < 0.4 * h_fine,
            "{condition}, MB{}: min h_min {h_coarse} m (8 × 64) vs {h_fine} m (12 × 120)",
            a.bearing
        );
        assert!(a.cycle.summary.mass_balance_error.abs() < 1e-6);
    }
}
