//! The study report of an all-conditions run: `summary.csv` (the study's published reference
//! side by side with lubeopt's figures) and `report.md` (what matches, what differs and why,
//! and the model's limits). Every statement about the results is computed from the runs; the
//! only fixed text is about the model.

use super::run::{mean_contact_ratio, ConditionRun, RunSettings};
use super::thermal::ThermalModel;
use super::write::endurance_of;
use super::Study;
use crate::output::{OutputError, StagedOutput};
use std::fmt::Write as _;

/// One row of `summary.csv`: the reduction of hydraulic friction of `case` against the study's
/// first case at one condition (or `weighted` over the endurance cycle).
#[derive(Clone, Debug, serde::Serialize)]
pub struct SummaryRow {
    /// Condition name, or `weighted`.
    pub condition: String,
    /// Engine speed, rpm (NaN for the weighted row).
    pub speed_rpm: f64,
    /// Endurance-cycle share, % (100 for the weighted row).
    pub time_share_pct: f64,
    /// The compared case.
    pub case: String,
    /// The reference's reduction, % (NaN where the reference gives none).
    pub reference_hydraulic_reduction_pct: f64,
    /// lubeopt's reduction, %.
    pub hydraulic_reduction_pct: f64,
    /// lubeopt − reference, percentage points.
    pub difference_pct_points: f64,
}

fn reduction(runs: &[ConditionRun], cond: &str, case: &str, base: &str) -> f64 {
    let find = |c: &str| runs.iter().find(|r| r.condition == cond && r.case == c);
    match (find(case), find(base)) {
        (Some(r), Some(b)) => 100.0 * (1.0 - r.hydraulic_power_w() / b.hydraulic_power_w()),
        _ => f64::NAN,
    }
}

/// Rows of `summary.csv`, for every case after the first.
pub fn summary_rows(study: &Study, runs: &[ConditionRun]) -> Vec<SummaryRow> {
    let base = &study.cases[0].name;
    let mut rows = Vec::new();
    for case in study.cases.iter().skip(1).map(|c| &c.name) {
        let refd = study.reference.as_ref().filter(|r| &r.case == case);
        for c in &study.conditions {
            if !runs.iter().any(|r| r.condition == c.name) {
                continue;
            }
            let ours = reduction(runs, &c.name, case, base);
            let theirs = refd
                .and_then(|r| r.hydraulic_reduction_pct.get(&c.name).copied())
                .unwrap_or(f64::NAN);
            rows.push(SummaryRow {
                condition: c.name.clone(),
                speed_rpm: c.speed_rpm,
                time_share_pct: c.time_share_pct,
                case: case.clone(),
                reference_hydraulic_reduction_pct: theirs,
                hydraulic_reduction_pct: ours,
                difference_pct_points: ours - theirs,
            });
        }
        let (e, b) = (endurance_of(runs, case), endurance_of(runs, base));
        let ours = 100.0 * (1.0 - e.hydraulic_power_w / b.hydraulic_power_w);
        let theirs = refd
            .and_then(|r| r.weighted_hydraulic_reduction_pct)
            .unwrap_or(f64::NAN);
        rows.push(SummaryRow {
            condition: "weighted".into(),
            speed_rpm: f64::NAN,
            time_share_pct: 100.0,
            case: case.clone(),
            reference_hydraulic_reduction_pct: theirs,
            hydraulic_reduction_pct: ours,
            difference_pct_points: ours - theirs,
        });
    }
    rows
}

fn pct(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.1}")
    } else {
        "–".into()
    }
}

/// Per-bearing minimum films of a case at a condition, µm (MB1 first).
fn films(runs: &[ConditionRun], cond: &str, case: &str) -> Option<Vec<f64>> {
    runs.iter()
        .find(|r| r.condition == cond && r.case == case)
        .map(|r| {
            r.bearings
                .iter()
                .map(|b| b.cycle.summary.min_h_min_m * 1e6)
                .collect()
        })
}

/// Writes `summary.csv` and `report.md`.
pub fn write_report(
    stage: &mut StagedOutput,
    study: &Study,
    runs: &[ConditionRun],
    given_runs: &[ConditionRun],
    settings: RunSettings,
    wall_s: f64,
    failures: &[String],
) -> Result<(), OutputError> {
    let rows = summary_rows(study, runs);
    stage.write_csv("summary.csv", &rows)?;
    let base = &study.cases[0].name;
    let cases: Vec<&String> = study.cases.iter().map(|c| &c.name).collect();
    let conds: Vec<_> = study
        .conditions
        .iter()
        .filter(|c| runs.iter().any(|r| r.condition == c.name))
        .collect();
    let mut md = String::new();
    let w = &mut md;
    let _ = writeln!(w, "# {}: results\n", study.name);
    if !study.description.is_empty() {
        let _ = writeln!(w, "{}\n", study.description);
    }
    let th = &study.thermal;
    let thermal = match th.model {
        ThermalModel::Given => {
            "film isothermal at supply temperature + each condition's given rise".to_string()
        }
        ThermalModel::HeatBalance => format!(
            "film temperature per bearing from a global heat balance ({:.0} % of the friction heat to the surroundings, effective temperature = supply + {:.2} × outlet rise, c_p {:.0} J/(kg·K), iterated to {} K on a {} grid at {}° steps)",
            100.0 * th.share_to_surroundings,
            th.effective_rise_fraction,
            th.oil_heat_capacity_j_kgk,
            th.tolerance_k,
            th.grid,
            th.step_deg
        ),
    };
    let _ = writeln!(
        w,
        "Run: {} conditions × {} oil cases × {} main bearings; grid {}×{}, {}° crank-angle steps, up to {} cycles to periodicity ({} of clearance); {} loads; {thermal}. Wall time {:.0} s.\n",
        conds.len(),
        cases.len(),
        runs.first().map_or(0, |r| r.bearings.len()),
        settings.grid.n_axial,
        settings.grid.n_circ,
        settings.step_deg,
        settings.max_cycles,
        settings.periodicity,
        match study.numerics.load_model {
            super::LoadModel::Determinate => "statically determinate",
            super::LoadModel::Coupled => "coupled",
        },
        wall_s
    );
    let not_periodic: Vec<String> = runs
        .iter()
        .flat_map(|r| {
            r.bearings
                .iter()
                .filter(|b| !b.cycle.periodic)
                .map(move |b| format!("MB{} {} {}", b.bearing, r.condition, r.case))
        })
        .collect();
    if !failures.is_empty() {
        let _ = writeln!(
            w,
            "**Failed runs** (left out of every table and weighted figure below):\n"
        );
        for f in failures {
            let _ = writeln!(w, "- {f}");
        }
        let _ = writeln!(w);
    }
    if !not_periodic.is_empty() {
        let _ = writeln!(
            w,
            "**Not periodic within the cycle limit** (results are of the last cycle): {}.\n",
            not_periodic.join(", ")
        );
    }

    let _ = writeln!(w, "## Endurance-weighted figures\n");
    let _ = writeln!(
        w,
        "| case | hydraulic W | asperity W | total W | hydraulic reduction % | worst h_min µm | max p_max MPa | asperity energy kJ/h |\n|---|---|---|---|---|---|---|---|"
    );
    let eb = endurance_of(runs, base);
    for c in &cases {
        let e = endurance_of(runs, c);
        let _ = writeln!(
            w,
            "| {c} | {:.1} | {:.4} | {:.1} | {} | {:.3} | {:.1} | {:.4} |",
            e.hydraulic_power_w,
            e.asperity_power_w,
            e.friction_power_w,
            pct(100.0 * (1.0 - e.hydraulic_power_w / eb.hydraulic_power_w)),
            e.min_h_min_m * 1e6,
            e.max_p_max_pa * 1e-6,
            e.asperity_energy_j_per_h * 1e-3
        );
    }

    let _ = writeln!(w, "\n## Hydraulic friction reduction against `{base}`\n");
    if let Some(r) = &study.reference {
        let _ = writeln!(w, "Reference: {} (case `{}`).\n", r.source, r.case);
    }
    let mut head = "| condition | share % |".to_string();
    let mut line = "|---|---|".to_string();
    if let Some(r) = &study.reference {
        let _ = write!(head, " reference ({}) |", r.case);
        line.push_str("---|");
    }
    for c in cases.iter().skip(1) {
        let _ = write!(head, " {c} |");
        line.push_str("---|");
    }
    let _ = writeln!(w, "{head}\n{line}");
    for c in &conds {
        let mut l = format!("| {} | {:.2} |", c.name, c.time_share_pct);
        if let Some(r) = &study.reference {
            let _ = write!(
                l,
                " {} |",
                pct(r
                    .hydraulic_reduction_pct
                    .get(&c.name)
                    .copied()
                    .unwrap_or(f64::NAN))
            );
        }
        for case in cases.iter().skip(1) {
            let _ = write!(l, " {} |", pct(reduction(runs, &c.name, case, base)));
        }
        let _ = writeln!(w, "{l}");
    }
    let mut l = "| weighted | 100 |".to_string();
    if let Some(r) = &study.reference {
        let _ = write!(
            l,
            " {} |",
            pct(r.weighted_hydraulic_reduction_pct.unwrap_or(f64::NAN))
        );
    }
    for case in cases.iter().skip(1) {
        let e = endurance_of(runs, case);
        let _ = write!(
            l,
            " {} |",
            pct(100.0 * (1.0 - e.hydraulic_power_w / eb.hydraulic_power_w))
        );
    }
    let _ = writeln!(w, "{l}\n");
    for case in cases.iter().skip(1) {
        let red: Vec<f64> = conds
            .iter()
            .map(|c| reduction(runs, &c.name, case, base))
            .collect();
        let rising = red.windows(2).all(|p| p[1] >= p[0]);
        let first_last = (red.first().copied(), red.last().copied());
        if let (Some(a), Some(b)) = first_last {
            let _ = writeln!(
                w,
                "- `{case}`: reduction {} with speed ({} % at the first condition, {} % at the last).",
                if rising {
                    "grows monotonically"
                } else if b > a {
                    "grows overall but not monotonically"
                } else {
                    "does not grow"
                },
                pct(a),
                pct(b)
            );
        }
        if let Some(r) = study.reference.as_ref().filter(|r| &r.case == *case) {
            let diffs: Vec<f64> = conds
                .iter()
                .filter_map(|c| {
                    r.hydraulic_reduction_pct
                        .get(&c.name)
                        .map(|v| reduction(runs, &c.name, case, base) - v)
                })
                .collect();
            if !diffs.is_empty() {
                let mean = diffs.iter().sum::<f64>() / diffs.len() as f64;
                let _ = writeln!(
                    w,
                    "- `{case}` against the reference: mean difference {mean:+.1} percentage points, largest {:+.1}.",
                    diffs.iter().cloned().fold(0.0f64, |a, b| if b.abs() > a.abs() { b } else { a })
                );
            }
        }
    }

    why_the_reduction(w, study, runs, &conds, base);
    temperature_model_effect(w, runs, given_runs, &conds, &cases, base);

    let _ = writeln!(w, "\n## Asperity friction and minimum film\n");
    let _ = writeln!(
        w,
        "| condition | case | asperity W | ratio to `{base}` | min h_min µm (bearing) | mean contact ratio (worst bearing) |\n|---|---|---|---|---|---|"
    );
    for c in &conds {
        let b = runs
            .iter()
            .find(|r| r.condition == c.name && &r.case == base);
        for case in &cases {
            if let Some(r) = runs
                .iter()
                .find(|r| r.condition == c.name && &r.case == *case)
            {
                let (h, hb) = r.min_h_min();
                let cr = r
                    .bearings
                    .iter()
                    .map(|b| (mean_contact_ratio(&b.cycle), b.bearing))
                    .fold((0.0, 0), |a, b| if b.0 > a.0 { b } else { a });
                let ratio = b.map_or(f64::NAN, |b| {
                    if b.asperity_power_w() > 0.0 {
                        r.asperity_power_w() / b.asperity_power_w()
                    } else {
                        f64::NAN
                    }
                });
                // No bearing in contact: no "worst" bearing to name.
                let contact = if cr.1 == 0 {
                    "0 (no contact)".to_string()
                } else {
                    format!("{:.2e} (MB{})", cr.0, cr.1)
                };
                let label = if *case == base {
                    format!("{case} (reference)")
                } else {
                    case.to_string()
                };
                let _ = writeln!(
                    w,
                    "| {} | {label} | {:.3e} | {} | {:.3} (MB{hb}) | {contact} |",
                    c.name,
                    r.asperity_power_w(),
                    if *case == base {
                        "1".into()
                    } else if ratio.is_finite() {
                        format!("{ratio:.3e}")
                    } else {
                        "–".into()
                    },
                    h * 1e6,
                );
            }
        }
    }
    let _ = writeln!(w);
    for case in cases.iter().skip(1) {
        let (mut lower, mut total) = (0, 0);
        for c in &conds {
            if let (Some(a), Some(b)) = (films(runs, &c.name, case), films(runs, &c.name, base)) {
                for (x, y) in a.iter().zip(&b) {
                    total += 1;
                    if x < y {
                        lower += 1;
                    }
                }
            }
        }
        let _ = writeln!(
            w,
            "- `{case}` has a lower minimum film than `{base}` at {lower} of {total} bearing-conditions."
        );
    }
    // Pressure–viscosity and shear thinning: cases with the same oil and a richer model.
    for (i, a) in study.cases.iter().enumerate() {
        for b in study.cases.iter().skip(i + 1) {
            if a.oil == b.oil && a.viscosity_model != b.viscosity_model {
                let (mut ge, mut total) = (0, 0);
                for c in &conds {
                    if let (Some(x), Some(y)) =
                        (films(runs, &c.name, &b.name), films(runs, &c.name, &a.name))
                    {
                        for (p, q) in x.iter().zip(&y) {
                            total += 1;
                            if p >= q {
                                ge += 1;
                            }
                        }
                    }
                }
                let _ = writeln!(
                    w,
                    "- `{}` (η model `{}`) has a minimum film ≥ `{}` (η model `{}`) at {ge} of {total} bearing-conditions.",
                    b.name, b.viscosity_model, a.name, a.viscosity_model
                );
            }
        }
    }

    let _ = writeln!(w, "\n## Film temperatures\n");
    let _ = writeln!(
        w,
        "| condition | supply °C | given rise K | {} |\n|---|---|---|{}",
        cases
            .iter()
            .map(|c| format!("{c}: film °C (min–max over bearings)"))
            .collect::<Vec<_>>()
            .join(" | "),
        "---|".repeat(cases.len())
    );
    for c in &conds {
        let mut l = format!(
            "| {} | {:.1} | {:.1} |",
            c.name, c.oil_temperature_c, c.temperature_rise_c
        );
        for case in &cases {
            match runs
                .iter()
                .find(|r| r.condition == c.name && &r.case == *case)
            {
                Some(r) => {
                    let (lo, hi) = r
                        .bearings
                        .iter()
                        .fold((f64::INFINITY, f64::NEG_INFINITY), |a, b| {
                            (a.0.min(b.film_temperature_c), a.1.max(b.film_temperature_c))
                        });
                    let _ = write!(l, " {:.1} ({lo:.1}–{hi:.1}) |", r.film_temperature_c);
                }
                None => l.push_str(" – |"),
            }
        }
        let _ = writeln!(w, "{l}");
    }

    let _ = writeln!(
        w,
        "\n## What the model does not do\n\n\
- Engine and bearing data are representative (physics.md §7), not the paper's unpublished ones; absolute powers and films differ accordingly, and the comparison is between oils on one engine.\n\
- {} The thrust bearing beside MB6 is only flagged (axial loads neglected), so the paper's finding that MB6 is worst cannot appear. {}\n\
- {}; counterweights are neglected.\n\
- One lumped film temperature per bearing and condition (no temperature field); Barus pressure–viscosity is held constant above {:.0} MPa.\n\
- Asperity contact: Greenwood–Tripp with the study's roughness; no wear or running-in of the surfaces.\n\
- Uniform grids: where a feed groove lies in a bearing's loaded zone (the default engine's end bearings under their upward load near 400°, while the journal whirls at about half its speed), the squeeze-carried film next to the groove converges slowly with the circumferential cells: for one such bearing 1.67, 1.55, 1.41, 1.30 µm on 120 to 960 cells (BENCHMARKS.md, session 13). A film found there is optimistic; the same bearing with its groove out of the loaded zone runs at 6.1 µm on every grid.\n\n\
Plots (SVG, and PNG of the same name): `friction.svg` and `asperity_friction.svg` (paper Fig. 11), `h_min_by_bearing.svg` (Fig. 12), `contact_ratio.svg` (Fig. 13). Tables: `conditions.csv`, `bearings.csv`, `endurance.csv`, `summary.csv`.",
        match study.numerics.load_model {
            super::LoadModel::Determinate => "Loads are statically determinate (each throw's force split between its two neighbouring main bearings) and the journals stay aligned: no crankshaft bending, no tilt or moment balance (`numerics.load_model = \"coupled\"` adds them).",
            super::LoadModel::Coupled => "Loads come from the flexible crankshaft (an equivalent Timoshenko beam, Craig–Bampton reduced) on the seven films, with journal tilts and film moments in the balance; with rigid shells the edge pressure under a tilted journal is not grid-converged (the edge film and the friction are, to about 0.1 µm and 1 %); the equivalent beam's stiffness (`[crankshaft]`) is an estimate, not an FE model of a real crankshaft, and the heat balance (if any) uses the determinate loads.",
        },
        repeats_sentence(runs),
        match (
            study.main_bearings.elastic_layer_mm,
            &study.main_bearings.fe_compliance_matrix_um_per_kn,
        ) {
            (None, None) => "Housing and shells are rigid (no elastic deformation)".to_string(),
            (Some(t), None) => format!("Shells deflect as a thin elastic layer on a rigid backing (δ = p·t/E_c per point, t = {t} mm lumped for lining, steel back and housing; hydrodynamic pressure only), not the housing's real, non-local compliance"),
            (layer, Some(m)) => format!(
                "Shells and housing deflect by the compliance matrix `{m}` (condensed from an FE model, the same for every main bearing; radial displacements under the hydrodynamic pressure only, bilinear between its nodes){}",
                layer.map_or(String::new(), |t| format!(", plus a thin elastic layer of {t} mm"))
            ),
        } + &match (
            study.main_bearings.edge_relief_um,
            study.main_bearings.edge_relief_width_mm,
        ) {
            (Some(d), Some(w)) => format!("; the bores have a parabolic edge relief, {d} µm deep over the last {w} mm of each edge (resolve it with axial cells narrower than {w} mm)"),
            _ => "; the bores are plain cylinders (no edge relief)".to_string(),
        },
        crate::oil::DEFAULT_BARUS_LIMIT_PA * 1e-6
    );
    stage.write("report.md", &md)
}

/// The report's sentence on bearings taken from another bearing's cycle, delayed.
fn repeats_sentence(runs: &[ConditionRun]) -> String {
    let mut pairs: Vec<(usize, usize, f64)> = runs
        .iter()
        .flat_map(|r| r.bearings.iter())
        .filter_map(|b| b.shifted_from.map(|(j, s)| (b.bearing, j, s)))
        .collect();
    pairs.sort_by(|a, b| a.partial_cmp(b).expect("finite"));
    pairs.dedup();
    if pairs.is_empty() {
        return "Every bearing was simulated.".into();
    }
    let list = pairs
        .iter()
        .map(|(i, j, s)| format!("MB{i} = MB{j} delayed {s:.0}°"))
        .collect::<Vec<_>>()
        .join(", ");
    format!(
        "The engine is in-line, so every throw's force is one function of its own firing phase, and under the determinate split identical bearings see the same load diagram delayed: {list}. Those bearings take the simulated bearing's periodic cycle, shifted, instead of being run again (exact up to the periodicity tolerance; `numerics.reuse_shifted_bearings = false` runs them all)."
    )
}

/// The report's section explaining the hydraulic reductions: friction against the low-shear
/// viscosity at each case's film temperature, as P ∝ ηⁿ. Every number is computed from the
/// runs and the oils; the fixed text only says what the exponent means.
fn why_the_reduction(
    w: &mut String,
    study: &Study,
    runs: &[ConditionRun],
    conds: &[&super::Condition],
    base: &str,
) {
    let Some(base_case) = study.cases.iter().find(|c| c.name == base) else {
        return;
    };
    let none = super::DesignOverrides::default();
    let eta = |case: &super::OilCase, t_c: f64| study.oil(case, &none).viscosity_pas(t_c);
    let _ = writeln!(
        w,
        "\n## Why the reductions are what they are\n\n\
Hydraulic friction follows the oil's viscosity at the film temperature, P ∝ ηⁿ: n = 1 for a lightly loaded film (Petroff), n ≈ 0.5 for a heavily loaded one, whose thinner film partly offsets the lower viscosity. Below, η is the low-shear viscosity at each case's mean film temperature and n = ln(P/P₀)/ln(η/η₀) against `{base}`.\n\n\
| condition | case | film °C | η mPa·s | η/η₀ | P/P₀ | n |\n|---|---|---|---|---|---|---|"
    );
    let mut ratios: Vec<(String, f64, f64)> = Vec::new();
    for c in conds {
        let Some(r0) = runs
            .iter()
            .find(|r| r.condition == c.name && r.case == base)
        else {
            continue;
        };
        let eta0 = eta(base_case, r0.film_temperature_c);
        let _ = writeln!(
            w,
            "| {} | {base} | {:.1} | {:.2} | 1 | 1 | – |",
            c.name,
            r0.film_temperature_c,
            eta0 * 1e3
        );
        for case in study.cases.iter().filter(|k| k.name != base) {
            let Some(r) = runs
                .iter()
                .find(|r| r.condition == c.name && r.case == case.name)
            else {
                continue;
            };
            let e = eta(case, r.film_temperature_c);
            let (re, rp) = (e / eta0, r.hydraulic_power_w() / r0.hydraulic_power_w());
            let n = rp.ln() / re.ln();
            let _ = writeln!(
                w,
                "| {} | {} | {:.1} | {:.2} | {re:.3} | {rp:.3} | {n:.2} |",
                c.name,
                case.name,
                r.film_temperature_c,
                e * 1e3
            );
            if case.viscosity_model == "t" {
                ratios.push((case.name.clone(), re, n));
            }
        }
    }
    if let (Some(first), Some(last)) = (ratios.first(), ratios.last()) {
        let (lo_n, hi_n) = ratios
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |a, r| {
                (a.0.min(r.2), a.1.max(r.2))
            });
        let _ = writeln!(
            w,
            "\n- `{}`: the viscosity ratio η/η₀ goes from {:.3} at the first condition to {:.3} at the last, and n stays between {lo_n:.2} and {hi_n:.2}. {}",
            first.0,
            first.1,
            last.1,
            if last.1 > first.1 {
                "The viscosity gap narrows as the films get hotter (the thinner oil's higher viscosity index), which works against a reduction that grows with speed; the paper's growth needs n to rise with speed (films that grow thicker relative to the load), which these loads do not give."
            } else {
                "The viscosity gap widens with speed, so the reduction can grow with speed."
            }
        );
        if let Some(r) = study.reference.as_ref().filter(|r| r.case == first.0) {
            let mid_n = 0.5 * (lo_n + hi_n);
            let needed: Vec<String> = conds
                .iter()
                .filter_map(|c| r.hydraulic_reduction_pct.get(&c.name))
                .map(|v| format!("{:.2}", (1.0 - v / 100.0).powf(1.0 / mid_n)))
                .collect();
            if !needed.is_empty() {
                let _ = writeln!(
                    w,
                    "- With n ≈ {mid_n:.2}, the reference's reductions would need η/η₀ = {} at the film temperatures: a pair of oils closer in viscosity at their film temperatures than this study's database oils, which differ by {:.0}–{:.0} % there; or, with these oils, a smaller n (lower Sommerfeld numbers than these loads give). The paper does not publish its film temperatures or loads, so which of the two it is stays open.",
                    needed.join(", "),
                    100.0 * (1.0 - ratios.iter().map(|r| r.1).fold(0.0, f64::max)),
                    100.0 * (1.0 - ratios.iter().map(|r| r.1).fold(1.0, f64::min)),
                );
            }
        }
    }
}

/// The report's section comparing the heat-balance film temperatures with the given rises:
/// the hydraulic reduction of each case under both (empty without `given_runs`).
fn temperature_model_effect(
    w: &mut String,
    runs: &[ConditionRun],
    given_runs: &[ConditionRun],
    conds: &[&super::Condition],
    cases: &[&String],
    base: &str,
) {
    if given_runs.is_empty() {
        return;
    }
    let _ = writeln!(
        w,
        "\n## Heat balance against the given rises\n\nThe same runs with each condition's given temperature rise in place of the heat balance (`[thermal] compare_with_given`): the hydraulic reduction against `{base}` under both, percentage points apart.\n"
    );
    let head: String = cases
        .iter()
        .skip(1)
        .map(|c| format!(" {c}: heat balance | {c}: given rise | Δ |"))
        .collect();
    let _ = writeln!(
        w,
        "| condition | given rise K |{head}\n|---|---|{}",
        "---|---|---|".repeat(cases.len().saturating_sub(1))
    );
    let mut deltas: Vec<f64> = Vec::new();
    for c in conds {
        let mut l = format!("| {} | {:.1} |", c.name, c.temperature_rise_c);
        for case in cases.iter().skip(1) {
            let hb = reduction(runs, &c.name, case, base);
            let gv = reduction(given_runs, &c.name, case, base);
            if (hb - gv).is_finite() {
                deltas.push(hb - gv);
            }
            let _ = write!(l, " {} | {} | {:+.1} |", pct(hb), pct(gv), hb - gv);
        }
        let _ = writeln!(w, "{l}");
    }
    let mut l = "| weighted | – |".to_string();
    for case in cases.iter().skip(1) {
        let red = |rs: &[ConditionRun]| {
            let e0 = endurance_of(rs, base);
            100.0 * (1.0 - endurance_of(rs, case).hydraulic_power_w / e0.hydraulic_power_w)
        };
        let (hb, gv) = (red(runs), red(given_runs));
        let _ = write!(l, " {} | {} | {:+.1} |", pct(hb), pct(gv), hb - gv);
    }
    let _ = writeln!(w, "{l}");
    if let Some(m) = deltas.iter().map(|d| d.abs()).reduce(f64::max) {
        let mean = deltas.iter().sum::<f64>() / deltas.len() as f64;
        let _ = writeln!(
            w,
            "\nThe temperature model moves the reductions by at most {m:.1} percentage points (mean {mean:+.1}); on average {}",
            if mean < 0.0 {
                "the heat balance heats the oil with the higher friction more than the given rise does, which narrows the viscosity gap and so the reduction."
            } else {
                "the heat balance leaves the thinner oil relatively hotter than the given rise does, which widens the gap."
            }
        );
    }
}
