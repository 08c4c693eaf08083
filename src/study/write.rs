//! Result writers of study runs: CSV tables (engineering units in the column names), SVG plots
//! and the study report, all into a staged folder that replaces the old results only when
//! complete.

use super::run::{mean_contact_ratio, ConditionRun, TrainNumerics};
use crate::endurance::{weigh, ConditionFigures, EnduranceFigures};
use crate::output::{line_plot, OutputError, Series, StagedOutput};

/// One row of `bearings.csv`.
#[derive(Clone, Debug, serde::Serialize)]
pub struct BearingRow {
    /// Engine speed, rpm.
    pub speed_rpm: f64,
    /// Oil case.
    pub case: String,
    /// Bearing number (1 = free end).
    pub bearing: usize,
    /// Cycle minimum film, µm.
    pub min_h_min_um: f64,
    /// Cycle peak film pressure, MPa.
    pub max_p_max_mpa: f64,
    /// Cycle-mean asperity contact area ratio.
    pub contact_ratio: f64,
    /// Cycle-mean hydraulic friction power, W.
    pub hydraulic_power_w: f64,
    /// Cycle-mean asperity friction power, W.
    pub asperity_power_w: f64,
    /// Largest contact ratio over the cycle.
    pub max_contact_ratio: f64,
    /// Asperity friction energy per cycle, J.
    pub asperity_energy_j_per_cycle: f64,
    /// Crank angle of the minimum film, degrees.
    pub min_h_min_crank_deg: f64,
    /// Axial position of the minimum film from the mid-plane, mm (± half the width: at an
    /// edge, as under a tilted journal).
    pub min_h_min_z_mm: f64,
    /// Largest journal tilt over the cycle, µrad (zero with aligned journals).
    pub max_tilt_urad: f64,
    /// Cycles run and whether periodic.
    pub cycles: usize,
    /// Periodicity reached.
    pub periodic: bool,
    /// Periodicity residual (fraction of clearance).
    pub periodicity_residual: f64,
    /// Cycle mass-balance error.
    pub mass_balance_error: f64,
    /// Effective film temperature, °C.
    pub film_temperature_c: f64,
    /// Film temperature over the supply, K.
    pub temperature_rise_k: f64,
    /// Cycle-mean oil flow through the bearing edges, l/min.
    pub edge_flow_lpm: f64,
    /// Empty when simulated; else the bearing whose periodic cycle this is, delayed by
    /// `shift_deg` (same film problem, same load diagram up to the shift).
    pub shifted_from_bearing: Option<usize>,
    /// The delay of that copy, degrees crank angle.
    pub shift_deg: Option<f64>,
}

/// Rows of `bearings.csv` for one condition run.
pub fn bearing_rows(run: &ConditionRun) -> Vec<BearingRow> {
    run.bearings
        .iter()
        .map(|b| {
            let s = &b.cycle.summary;
            BearingRow {
                speed_rpm: run.speed_rpm,
                case: run.case.clone(),
                bearing: b.bearing,
                min_h_min_um: s.min_h_min_m * 1e6,
                max_p_max_mpa: s.max_p_max_pa * 1e-6,
                contact_ratio: mean_contact_ratio(&b.cycle),
                hydraulic_power_w: s.mean_hydraulic_power_w,
                asperity_power_w: s.mean_asperity_power_w,
                max_contact_ratio: b
                    .cycle
                    .steps
                    .iter()
                    .map(|r| r.contact_ratio)
                    .fold(0.0, f64::max),
                asperity_energy_j_per_cycle: s.asperity_energy_j_per_cycle,
                min_h_min_crank_deg: s.min_h_min_crank_deg,
                min_h_min_z_mm: b
                    .cycle
                    .steps
                    .iter()
                    .min_by(|p, q| p.h_min_m.total_cmp(&q.h_min_m))
                    .map_or(0.0, |r| r.h_min_z_m * 1e3),
                max_tilt_urad: b
                    .cycle
                    .steps
                    .iter()
                    .map(|r| r.tilt[0].hypot(r.tilt[1]) * 1e6)
                    .fold(0.0, f64::max),
                cycles: s.cycles,
                periodic: b.cycle.periodic,
                periodicity_residual: s.periodicity_residual,
                mass_balance_error: s.mass_balance_error,
                film_temperature_c: b.film_temperature_c,
                temperature_rise_k: b.film_temperature_c - run.supply_temperature_c,
                edge_flow_lpm: s.mean_edge_flow_m3_s * 6e4,
                shifted_from_bearing: b.shifted_from.map(|t| t.0),
                shift_deg: b.shifted_from.map(|t| t.1),
            }
        })
        .collect()
}

#[derive(serde::Serialize)]
struct StepRow {
    bearing: usize,
    crank_angle_deg: f64,
    load_x_n: f64,
    load_y_n: f64,
    ecc_x_um: f64,
    ecc_y_um: f64,
    h_min_um: f64,
    h_min_angle_deg: f64,
    h_min_z_mm: f64,
    tilt_x_urad: f64,
    tilt_y_urad: f64,
    moment_x_nm: f64,
    moment_y_nm: f64,
    p_max_mpa: f64,
    asperity_force_n: f64,
    contact_ratio: f64,
    hydraulic_power_w: f64,
    asperity_power_w: f64,
    supply_flow_lpm: f64,
    edge_flow_lpm: f64,
}

/// Summary of one condition run (`summary.json`, `--format json`).
#[derive(Clone, Debug, serde::Serialize)]
pub struct ConditionSummary {
    /// Condition name.
    pub condition: String,
    /// Oil case.
    pub case: String,
    /// Engine speed, rpm.
    pub speed_rpm: f64,
    /// Film temperature, °C.
    pub film_temperature_c: f64,
    /// Hydraulic power over all bearings, W.
    pub hydraulic_power_w: f64,
    /// Asperity power over all bearings, W.
    pub asperity_power_w: f64,
    /// Smallest film over the bearings, µm.
    pub min_h_min_um: f64,
    /// Bearing with the smallest film.
    pub min_h_min_bearing: usize,
    /// Largest peak pressure, MPa.
    pub max_p_max_mpa: f64,
    /// All bearings periodic.
    pub periodic: bool,
    /// Wall time, s.
    pub wall_s: f64,
    /// How the crank train converged (coupled loads only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub crank_train: Option<TrainNumerics>,
    /// Per bearing.
    pub bearings: Vec<BearingRow>,
}

/// The summary of a condition run.
pub fn condition_summary(run: &ConditionRun) -> ConditionSummary {
    let (h, hb) = run.min_h_min();
    ConditionSummary {
        condition: run.condition.clone(),
        case: run.case.clone(),
        speed_rpm: run.speed_rpm,
        film_temperature_c: run.film_temperature_c,
        hydraulic_power_w: run.hydraulic_power_w(),
        asperity_power_w: run.asperity_power_w(),
        min_h_min_um: h * 1e6,
        min_h_min_bearing: hb,
        max_p_max_mpa: run.max_p_max_pa() * 1e-6,
        periodic: run.periodic(),
        wall_s: run.wall_s,
        crank_train: run.crank_train,
        bearings: bearing_rows(run),
    }
}

/// A line plot written twice, as `stem.svg` and `stem.png`.
fn line_plot_svg_png(
    stage: &mut StagedOutput,
    stem: &str,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> Result<(), OutputError> {
    for ext in ["svg", "png"] {
        let p = stage.path(&format!("{stem}.{ext}"));
        line_plot(&p, title, x_label, y_label, series)?;
    }
    Ok(())
}

/// Writes one condition's results: bearings.csv, steps.csv, summary.json, loads.svg (polar
/// load diagrams), orbits.svg, h_min.svg and, when the journals tilt, tilts.svg.
pub fn write_condition(stage: &mut StagedOutput, run: &ConditionRun) -> Result<(), OutputError> {
    stage.write_csv("bearings.csv", &bearing_rows(run))?;
    let mut steps = Vec::new();
    for b in &run.bearings {
        for r in &b.cycle.steps {
            steps.push(StepRow {
                bearing: b.bearing,
                crank_angle_deg: r.crank_angle_deg,
                load_x_n: r.load_n[0],
                load_y_n: r.load_n[1],
                ecc_x_um: r.eccentricity_m[0] * 1e6,
                ecc_y_um: r.eccentricity_m[1] * 1e6,
                h_min_um: r.h_min_m * 1e6,
                h_min_angle_deg: r.h_min_angle_deg,
                h_min_z_mm: r.h_min_z_m * 1e3,
                tilt_x_urad: r.tilt[0] * 1e6,
                tilt_y_urad: r.tilt[1] * 1e6,
                moment_x_nm: r.moment_nm[0],
                moment_y_nm: r.moment_nm[1],
                p_max_mpa: r.p_max_pa * 1e-6,
                asperity_force_n: r.asperity_force_n,
                contact_ratio: r.contact_ratio,
                hydraulic_power_w: r.hydraulic_power_w,
                asperity_power_w: r.asperity_power_w,
                supply_flow_lpm: r.supply_flow_m3_s * 60e3,
                edge_flow_lpm: r.edge_flow_m3_s * 60e3,
            });
        }
    }
    stage.write_csv("steps.csv", &steps)?;
    let summary = condition_summary(run);
    stage.write(
        "summary.json",
        &(serde_json::to_string_pretty(&summary).unwrap_or_default() + "\n"),
    )?;
    let per_bearing = |f: &dyn Fn(&crate::cycle::StepRecord, f64) -> (f64, f64)| -> Vec<Series> {
        run.bearings
            .iter()
            .map(|b| Series {
                label: format!("MB{}", b.bearing),
                points: b.cycle.steps.iter().map(|r| f(r, b.clearance_m)).collect(),
            })
            .collect()
    };
    let title = format!("{} ({})", run.condition, run.case);
    let loads = per_bearing(&|r, _| (r.load_n[0] * 1e-3, r.load_n[1] * 1e-3));
    let p = stage.path("loads.svg");
    line_plot(
        &p,
        &format!("Polar load diagrams, {title}"),
        "Fx (kN)",
        "Fy (kN)",
        &loads,
    )?;
    let orbits = per_bearing(&|r, c| (r.eccentricity_m[0] / c, r.eccentricity_m[1] / c));
    let p = stage.path("orbits.svg");
    line_plot(
        &p,
        &format!("Journal orbits, {title}"),
        "ex / c",
        "ey / c",
        &orbits,
    )?;
    let h = per_bearing(&|r, _| (r.crank_angle_deg, r.h_min_m * 1e6));
    let p = stage.path("h_min.svg");
    line_plot(
        &p,
        &format!("Minimum film over the cycle, {title}"),
        "crank angle (deg)",
        "h_min (µm)",
        &h,
    )?;
    // Journal misalignment, when the journals tilt (coupled crankshaft).
    let tilted = run
        .bearings
        .iter()
        .any(|b| b.cycle.steps.iter().any(|r| r.tilt != [0.0, 0.0]));
    if tilted {
        let t = per_bearing(&|r, _| (r.crank_angle_deg, r.tilt[0].hypot(r.tilt[1]) * 1e6));
        let p = stage.path("tilts.svg");
        line_plot(
            &p,
            &format!("Journal tilt in its bearing, {title}"),
            "crank angle (deg)",
            "tilt |de/dz| (µrad)",
            &t,
        )?;
    }
    Ok(())
}

/// One row of `conditions.csv`.
#[derive(Clone, Debug, serde::Serialize)]
pub struct ConditionRow {
    /// Engine speed, rpm.
    pub speed_rpm: f64,
    /// Oil case.
    pub case: String,
    /// Hydraulic power summed over bearings, W.
    pub hydraulic_power_w: f64,
    /// Asperity power summed over bearings, W.
    pub asperity_power_w: f64,
    /// Hydraulic reduction vs the reference case at this speed, %.
    pub hydraulic_reduction_pct: f64,
    /// Asperity power over the reference case's.
    pub asperity_ratio: f64,
    /// Endurance-cycle share, %.
    pub time_share_pct: f64,
    /// Smallest film over the bearings, µm.
    pub min_h_min_um: f64,
    /// Film temperature, °C.
    pub film_temperature_c: f64,
    /// Condition name.
    pub condition: String,
}

/// Rows of `conditions.csv`; reductions and ratios are against the case `reference` at the
/// same condition (NaN where the reference has no asperity power).
pub fn condition_rows(runs: &[ConditionRun], reference: &str) -> Vec<ConditionRow> {
    runs.iter()
        .map(|r| {
            let base = runs
                .iter()
                .find(|b| b.condition == r.condition && b.case == reference);
            let (hr, ar) = match base {
                Some(b) => (
                    100.0 * (1.0 - r.hydraulic_power_w() / b.hydraulic_power_w()),
                    if b.asperity_power_w() > 0.0 {
                        r.asperity_power_w() / b.asperity_power_w()
                    } else {
                        f64::NAN
                    },
                ),
                None => (f64::NAN, f64::NAN),
            };
            ConditionRow {
                speed_rpm: r.speed_rpm,
                case: r.case.clone(),
                hydraulic_power_w: r.hydraulic_power_w(),
                asperity_power_w: r.asperity_power_w(),
                hydraulic_reduction_pct: hr,
                asperity_ratio: ar,
                time_share_pct: r.time_share_pct,
                min_h_min_um: r.min_h_min().0 * 1e6,
                film_temperature_c: r.film_temperature_c,
                condition: r.condition.clone(),
            }
        })
        .collect()
}

/// Endurance-weighted figures of one case over its conditions.
pub fn endurance_of(runs: &[ConditionRun], case: &str) -> EnduranceFigures {
    let figs: Vec<ConditionFigures> = runs
        .iter()
        .filter(|r| r.case == case)
        .map(|r| ConditionFigures {
            time_share_pct: r.time_share_pct,
            hydraulic_power_w: r.hydraulic_power_w(),
            asperity_power_w: r.asperity_power_w(),
            min_h_min_m: r.min_h_min().0,
            max_p_max_pa: r.max_p_max_pa(),
        })
        .collect();
    weigh(&figs)
}

/// Writes the all-conditions tables and plots: conditions.csv, bearings.csv, endurance.csv,
/// friction, asperity_friction, h_min_by_bearing and contact_ratio plots (SVG and PNG).
pub fn write_study_tables(
    stage: &mut StagedOutput,
    runs: &[ConditionRun],
    cases: &[String],
) -> Result<(), OutputError> {
    let reference = cases.first().cloned().unwrap_or_default();
    stage.write_csv("conditions.csv", &condition_rows(runs, &reference))?;
    let rows: Vec<BearingRow> = runs.iter().flat_map(bearing_rows).collect();
    stage.write_csv("bearings.csv", &rows)?;
    #[derive(serde::Serialize)]
    struct EnduranceRow {
        case: String,
        hydraulic_power_w: f64,
        asperity_power_w: f64,
        friction_power_w: f64,
        hydraulic_reduction_pct: f64,
        min_h_min_um: f64,
        max_p_max_mpa: f64,
        asperity_energy_kj_per_h: f64,
    }
    let base = endurance_of(runs, &reference);
    let end: Vec<EnduranceRow> = cases
        .iter()
        .map(|c| {
            let e = endurance_of(runs, c);
            EnduranceRow {
                case: c.clone(),
                hydraulic_power_w: e.hydraulic_power_w,
                asperity_power_w: e.asperity_power_w,
                friction_power_w: e.friction_power_w,
                hydraulic_reduction_pct: 100.0
                    * (1.0 - e.hydraulic_power_w / base.hydraulic_power_w),
                min_h_min_um: e.min_h_min_m * 1e6,
                max_p_max_mpa: e.max_p_max_pa * 1e-6,
                asperity_energy_kj_per_h: e.asperity_energy_j_per_h * 1e-3,
            }
        })
        .collect();
    stage.write_csv("endurance.csv", &end)?;
    let by_case = |f: &dyn Fn(&ConditionRun) -> f64| -> Vec<Series> {
        cases
            .iter()
            .map(|c| Series {
                label: c.clone(),
                points: runs
                    .iter()
                    .filter(|r| &r.case == c)
                    .map(|r| (r.speed_rpm, f(r)))
                    .collect(),
            })
            .collect()
    };
    line_plot_svg_png(
        stage,
        "friction",
        "Hydraulic friction power, all main bearings (paper Fig. 11)",
        "engine speed (rpm)",
        "hydraulic friction power (W)",
        &by_case(&|r| r.hydraulic_power_w()),
    )?;
    line_plot_svg_png(
        stage,
        "asperity_friction",
        "Asperity friction power, all main bearings (paper Fig. 11)",
        "engine speed (rpm)",
        "asperity friction power (W)",
        &by_case(&|r| r.asperity_power_w()),
    )?;
    // Per bearing, one series per case and condition.
    let per_bearing = |f: &dyn Fn(&BearingRow) -> f64| -> Vec<Series> {
        runs.iter()
            .map(|r| Series {
                label: format!("{} {}", r.condition, r.case),
                points: bearing_rows(r)
                    .iter()
                    .map(|b| (b.bearing as f64, f(b)))
                    .collect(),
            })
            .collect()
    };
    line_plot_svg_png(
        stage,
        "h_min_by_bearing",
        "Cycle minimum film per main bearing (paper Fig. 12)",
        "main bearing (1 = free end)",
        "min h_min (µm)",
        &per_bearing(&|b| b.min_h_min_um),
    )?;
    line_plot_svg_png(
        stage,
        "contact_ratio",
        "Cycle-mean asperity contact ratio per main bearing (paper Fig. 13)",
        "main bearing (1 = free end)",
        "contact ratio",
        &per_bearing(&|b| b.contact_ratio),
    )?;
    Ok(())
}
