//! Classic design-chart quantities (Raimondi & Boyd) of one film solution.

use super::{
    BearingGeometry, EdgeRelief, FilmError, FilmProblem, FilmSettings, FilmSolver, FilmViscosity,
    Grid, JournalState, Supply, SupplyFeature,
};
use crate::surface::{AsperityModel, Contact, Roughness};
use std::f64::consts::PI;

/// One design-chart point: smooth, isoviscous, rigid, aligned, full 360° bearing fed at
/// ambient pressure along an axial line at the maximum film thickness.
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct ChartPoint {
    /// Sommerfeld number S = (R/c)²·μN/P, N in rev/s, P = W/(L·D).
    pub sommerfeld: f64,
    /// Attitude angle from the load line to the line of centres, degrees.
    pub attitude_deg: f64,
    /// (R/c)·f with a full film's shear over the whole circumference.
    pub friction_variable: f64,
    /// (R/c)·f with shear on the oil-filled fraction θ only.
    pub friction_variable_film: f64,
    /// Q/(R·c·N·L), Q the inflow at the feed line.
    pub flow_variable: f64,
    /// Side leakage over inflow, Qs/Q.
    pub side_flow_ratio: f64,
    /// P/p_max.
    pub p_ratio: f64,
    /// h_min/c.
    pub h_min_over_c: f64,
    /// Newton iterations (numeric factorizations).
    pub iterations: usize,
    /// Wall time of the solve, ms.
    pub solve_ms: f64,
}

/// The dimensionless chart problem at a given L/D (R = 50 mm, c/R = 1e-3, η = 10 mPa·s,
/// 1000 rpm: the chart quantities do not depend on these choices).
pub fn chart_problem(l_over_d: f64, grid: Grid) -> FilmProblem {
    let r = 0.05;
    FilmProblem {
        geometry: BearingGeometry {
            radius_m: r,
            length_m: l_over_d * 2.0 * r,
            clearance_m: 1e-3 * r,
            edge_relief: EdgeRelief::NONE,
        },
        grid,
        supply: vec![Supply {
            feature: SupplyFeature::MaxFilmLine,
            pressure_pa: 0.0,
        }],
        roughness: Roughness::smooth(),
        contact: Contact::new(AsperityModel::Exact, 1e11),
        viscosity: FilmViscosity::isoviscous(0.01),
        speed_rad_s: 1000.0 * 2.0 * PI / 60.0,
        compliance: None,
        fe_compliance: None,
    }
}

/// Solves one design-chart point at eccentricity ratio `eps`.
pub fn chart_point(l_over_d: f64, eps: f64, grid: Grid) -> Result<ChartPoint, FilmError> {
    if !(l_over_d > 0.0 && l_over_d.is_finite()) {
        return Err(FilmError::InvalidInput {
            field: "l_over_d",
            value: l_over_d,
            allowed: "> 0".into(),
        });
    }
    if !(0.0..1.0).contains(&eps) || eps == 0.0 {
        return Err(FilmError::InvalidInput {
            field: "eccentricity",
            value: eps,
            allowed: "(0, 1)".into(),
        });
    }
    let prob = chart_problem(l_over_d, grid);
    let settings = FilmSettings {
        sensitivities: super::SensitivityMode::Off,
        ..Default::default()
    };
    let start = std::time::Instant::now();
    let mut solver = FilmSolver::with_problem(prob.clone(), settings)?;
    let sol = solver.solve(&JournalState::at(eps * prob.geometry.clearance_m, 0.0))?;
    let solve_ms = start.elapsed().as_secs_f64() * 1e3;
    Ok(chart_quantities(&prob, &sol, solve_ms))
}

/// Design-chart quantities of a solution whose line of centres is known from `sol`.
pub fn chart_quantities(
    prob: &FilmProblem,
    sol: &super::FilmSolution,
    solve_ms: f64,
) -> ChartPoint {
    let g = prob.geometry;
    let w = sol.force_n[0].hypot(sol.force_n[1]);
    let n_rps = prob.speed_rad_s / (2.0 * PI);
    let p_mean = w / (g.length_m * 2.0 * g.radius_m);
    let r_over_c = g.radius_m / g.clearance_m;
    let sommerfeld = r_over_c * r_over_c * prob.viscosity.eta0_pas * n_rps / p_mean;
    let load_angle = sol.force_n[1].atan2(sol.force_n[0]);
    let mut att = (sol.frame_rotation_rad - load_angle).rem_euclid(2.0 * PI);
    if att > PI {
        att -= 2.0 * PI;
    }
    let f_full = sol.hydraulic_torque_full_film_nm / g.radius_m / w;
    let f_film = sol.hydraulic_torque_nm / g.radius_m / w;
    let q_scale = g.radius_m * g.clearance_m * n_rps * g.length_m;
    ChartPoint {
        sommerfeld,
        attitude_deg: att.to_degrees(),
        friction_variable: r_over_c * f_full,
        friction_variable_film: r_over_c * f_film,
        flow_variable: sol.feed_inflow_m3_s / q_scale,
        side_flow_ratio: sol.edge_flow_m3_s / sol.feed_inflow_m3_s,
        p_ratio: p_mean / sol.p_max_pa,
        h_min_over_c: sol.h_min_m / g.clearance_m,
        iterations: sol.iterations,
        solve_ms,
    }
}
