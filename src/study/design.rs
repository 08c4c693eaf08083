//! Design optimization of a study: the design space and limits of the study file's
//! `[optimize]` section, the simulation seen by the optimizer as `evaluate(&x) -> Evaluation`
//! (every operating condition, all main bearings, endurance-weighted), and the outputs
//! (archive, Pareto set, plot, report).
//!
//! Objectives: endurance-weighted friction power (hydraulic + asperity, minimised) and the
//! worst-case minimum film over all bearings and conditions (maximised, so −h_min is
//! minimised). Constraints (margins ≥ 0): h_min ≥ `min_h_min_um`, p_max ≤ `max_p_max_mpa`.
//! Variables so far: one radial clearance for all main bearings and the composite roughness;
//! the oil grade parameters are not yet design variables (the oil is the case's).

use super::run::{run_condition, RunSettings};
use super::{parse_grid, DesignOverrides, Study, StudyError};
use crate::endurance::{weigh, ConditionFigures};
use crate::optimize::{Bounds, Evaluation, Problem};
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// One design variable with its bounds.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct VariableSpec {
    /// `clearance_um` (all main bearings) or `roughness_um` (composite σ).
    pub name: String,
    /// Lower bound, in the variable's unit.
    pub lower: f64,
    /// Upper bound.
    pub upper: f64,
}

/// The `[optimize]` section of a study file.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct OptimizeSpec {
    /// Oil case whose oil the designs use.
    pub case: String,
    /// Design variables.
    #[serde(rename = "variable")]
    pub variables: Vec<VariableSpec>,
    /// Constraint: cycle minimum film at every bearing and condition, µm.
    pub min_h_min_um: f64,
    /// Constraint: peak film pressure, MPa.
    pub max_p_max_mpa: f64,
    /// NSGA-II population.
    #[serde(default = "default_population")]
    pub population: usize,
    /// NSGA-II generations.
    #[serde(default = "default_generations")]
    pub generations: usize,
    /// Seed of the optimizer's random numbers.
    #[serde(default)]
    pub seed: u64,
    /// Exploration grid (coarse fidelity).
    #[serde(default = "default_explore_grid")]
    pub grid: String,
    /// Exploration crank-angle step, degrees.
    #[serde(default = "default_explore_step")]
    pub step_deg: f64,
    /// Exploration cycles per bearing.
    #[serde(default = "default_explore_cycles")]
    pub max_cycles: usize,
}

fn default_population() -> usize {
    8
}
fn default_generations() -> usize {
    3
}
fn default_explore_grid() -> String {
    "8x64".into()
}
fn default_explore_step() -> f64 {
    8.0
}
fn default_explore_cycles() -> usize {
    3
}

/// Names of the archive columns of a design space.
pub fn variable_columns(spec: &OptimizeSpec) -> Vec<String> {
    spec.variables.iter().map(|v| v.name.clone()).collect()
}

/// Objective columns.
pub const OBJECTIVES: [&str; 2] = ["friction_power_w", "neg_min_h_min_um"];
/// Margin columns.
pub const MARGINS: [&str; 2] = ["h_min_margin_um", "p_max_margin_mpa"];

impl OptimizeSpec {
    /// Checks the section against its study.
    pub fn validate(&self, study: &Study) -> Result<(), StudyError> {
        let inv = |field: String, value: String, allowed: &str| StudyError::Invalid {
            path: study.origin.display().to_string(),
            field,
            value,
            allowed: allowed.into(),
        };
        if !study.cases.iter().any(|c| c.name == self.case) {
            return Err(inv(
                "optimize.case".into(),
                self.case.clone(),
                "a [[case]] name",
            ));
        }
        if self.variables.is_empty() {
            return Err(inv(
                "optimize.variable".into(),
                "none".into(),
                "at least one",
            ));
        }
        for (i, v) in self.variables.iter().enumerate() {
            let (lo, hi) = match v.name.as_str() {
                "clearance_um" => (5.0, 500.0),
                "roughness_um" => (0.0, 5.0),
                _ => {
                    return Err(inv(
                        format!("optimize.variable[{i}].name"),
                        v.name.clone(),
                        "clearance_um, roughness_um",
                    ))
                }
            };
            if !(v.lower >= lo && v.upper <= hi && v.lower < v.upper) {
                return Err(inv(
                    format!("optimize.variable[{i}] ({})", v.name),
                    format!("[{}, {}]", v.lower, v.upper),
                    &format!("{lo} <= lower < upper <= {hi}"),
                ));
            }
            if self.variables[..i].iter().any(|o| o.name == v.name) {
                return Err(inv(
                    format!("optimize.variable[{i}].name"),
                    v.name.clone(),
                    "unique",
                ));
            }
        }
        if !(self.min_h_min_um.is_finite() && self.min_h_min_um >= 0.0) {
            return Err(inv(
                "optimize.min_h_min_um".into(),
                self.min_h_min_um.to_string(),
                ">= 0 µm",
            ));
        }
        if !(self.max_p_max_mpa > 0.0 && self.max_p_max_mpa.is_finite()) {
            return Err(inv(
                "optimize.max_p_max_mpa".into(),
                self.max_p_max_mpa.to_string(),
                "> 0 MPa",
            ));
        }
        if !(4..=1000).contains(&self.population) || !self.population.is_multiple_of(2) {
            return Err(inv(
                "optimize.population".into(),
                self.population.to_string(),
                "an even number 4 to 1000",
            ));
        }
        if !(1..=1000).contains(&self.generations) {
            return Err(inv(
                "optimize.generations".into(),
                self.generations.to_string(),
                "1 to 1000",
            ));
        }
        parse_grid(&self.grid).map_err(|a| inv("optimize.grid".into(), self.grid.clone(), &a))?;
        if !(self.step_deg > 0.0
            && self.step_deg <= 10.0
            && ((720.0 / self.step_deg).round() * self.step_deg - 720.0).abs() < 1e-9)
        {
            return Err(inv(
                "optimize.step_deg".into(),
                self.step_deg.to_string(),
                "(0, 10] dividing 720",
            ));
        }
        if !(1..=100).contains(&self.max_cycles) {
            return Err(inv(
                "optimize.max_cycles".into(),
                self.max_cycles.to_string(),
                "1 to 100",
            ));
        }
        Ok(())
    }

    /// Run settings of the exploration fidelity.
    pub fn explore_settings(&self, study: &Study) -> RunSettings {
        RunSettings {
            grid: parse_grid(&self.grid).expect("validated"),
            step_deg: self.step_deg,
            max_cycles: self.max_cycles,
            periodicity: study.numerics.periodicity,
        }
    }

    /// Fidelity label of the archive.
    pub fn fidelity(&self) -> String {
        format!("{}@{}deg", self.grid, self.step_deg)
    }
}

/// The study as an optimization problem.
pub struct StudyProblem<'a> {
    /// The study.
    pub study: &'a Study,
    /// Its `[optimize]` section.
    pub spec: &'a OptimizeSpec,
    /// Numerics of an evaluation.
    pub settings: RunSettings,
    bounds: Vec<Bounds>,
    /// Detailed figures of the designs simulated by this problem (bit patterns of x → figures),
    /// so that reports need not simulate them again.
    details: std::sync::Mutex<std::collections::HashMap<Vec<u64>, DesignFigures>>,
}

impl<'a> StudyProblem<'a> {
    /// The problem at the given fidelity.
    pub fn new(study: &'a Study, spec: &'a OptimizeSpec, settings: RunSettings) -> Self {
        let bounds = spec
            .variables
            .iter()
            .map(|v| Bounds::new(v.lower, v.upper))
            .collect();
        Self {
            study,
            spec,
            settings,
            bounds,
            details: Default::default(),
        }
    }

    /// Figures of a design this problem has simulated, if any.
    pub fn details(&self, x: &[f64]) -> Option<DesignFigures> {
        let key: Vec<u64> = x.iter().map(|v| v.to_bits()).collect();
        self.details.lock().ok()?.get(&key).cloned()
    }

    /// The design changes of a variable vector.
    pub fn overrides(&self, x: &[f64]) -> DesignOverrides {
        let mut d = DesignOverrides::default();
        for (v, &val) in self.spec.variables.iter().zip(x) {
            match v.name.as_str() {
                "clearance_um" => d.clearance_m = Some(val * 1e-6),
                "roughness_um" => d.sigma_m = Some(val * 1e-6),
                _ => {}
            }
        }
        d
    }

    /// Simulates every condition of the design; `Err` with the reason when a run fails.
    pub fn simulate(&self, x: &[f64]) -> Result<DesignFigures, String> {
        let case = self
            .study
            .cases
            .iter()
            .find(|c| c.name == self.spec.case)
            .ok_or("case not found")?;
        let design = self.overrides(x);
        let mut figs = Vec::new();
        let mut critical = (f64::INFINITY, 0usize, String::new());
        for c in &self.study.conditions {
            let run = run_condition(self.study, c, case, &design, self.settings, &|_| {})
                .map_err(|e| e.to_string())?;
            let (h, b) = run.min_h_min();
            if h < critical.0 {
                critical = (h, b, c.name.clone());
            }
            figs.push(ConditionFigures {
                time_share_pct: c.time_share_pct,
                hydraulic_power_w: run.hydraulic_power_w(),
                asperity_power_w: run.asperity_power_w(),
                min_h_min_m: h,
                max_p_max_pa: run.max_p_max_pa(),
            });
        }
        let e = weigh(&figs);
        Ok(DesignFigures {
            friction_power_w: e.friction_power_w,
            hydraulic_power_w: e.hydraulic_power_w,
            asperity_power_w: e.asperity_power_w,
            min_h_min_um: e.min_h_min_m * 1e6,
            max_p_max_mpa: e.max_p_max_pa * 1e-6,
            critical_bearing: critical.1,
            critical_condition: critical.2,
        })
    }
}

/// Endurance figures of one design.
#[derive(Clone, Debug, Serialize)]
pub struct DesignFigures {
    /// Weighted hydraulic + asperity friction power, W.
    pub friction_power_w: f64,
    /// Weighted hydraulic power, W.
    pub hydraulic_power_w: f64,
    /// Weighted asperity power, W.
    pub asperity_power_w: f64,
    /// Worst minimum film, µm.
    pub min_h_min_um: f64,
    /// Worst peak pressure, MPa.
    pub max_p_max_mpa: f64,
    /// Bearing of the worst film.
    pub critical_bearing: usize,
    /// Condition of the worst film.
    pub critical_condition: String,
}

impl Problem for StudyProblem<'_> {
    fn bounds(&self) -> &[Bounds] {
        &self.bounds
    }
    fn n_objectives(&self) -> usize {
        2
    }
    fn n_constraints(&self) -> usize {
        2
    }
    fn evaluate(&self, x: &[f64]) -> Evaluation {
        let start = Instant::now();
        let mut e = match self.simulate(x) {
            Ok(f) => {
                let key: Vec<u64> = x.iter().map(|v| v.to_bits()).collect();
                if let Ok(mut d) = self.details.lock() {
                    d.insert(key, f.clone());
                }
                Evaluation::ok(
                    vec![f.friction_power_w, -f.min_h_min_um],
                    vec![
                        f.min_h_min_um - self.spec.min_h_min_um,
                        self.spec.max_p_max_mpa - f.max_p_max_mpa,
                    ],
                )
            }
            Err(reason) => Evaluation::failed(reason, 2, 2),
        };
        e.wall_s = start.elapsed().as_secs_f64();
        e
    }
}

/// One row of `pareto.csv`.
#[derive(Clone, Debug, Serialize)]
pub struct ParetoRow {
    /// Radial clearance of all main bearings, µm (NaN when not a variable).
    pub clearance_um: f64,
    /// Composite roughness σ, µm (NaN when not a variable).
    pub roughness_um: f64,
    /// Endurance-weighted hydraulic + asperity friction power, W.
    pub friction_power_w: f64,
    /// Weighted hydraulic power, W.
    pub hydraulic_power_w: f64,
    /// Weighted asperity power, W.
    pub asperity_power_w: f64,
    /// Worst minimum film over bearings and conditions, µm.
    pub min_h_min_um: f64,
    /// Worst peak pressure, MPa.
    pub max_p_max_mpa: f64,
    /// All constraints met.
    pub feasible: bool,
    /// Fidelity of these figures.
    pub fidelity: String,
    /// Bearing of the worst film.
    pub critical_bearing: usize,
    /// Condition of the worst film.
    pub critical_condition: String,
}

impl ParetoRow {
    /// A row from a design and its figures.
    pub fn new(spec: &OptimizeSpec, x: &[f64], f: &DesignFigures, fidelity: &str) -> Self {
        let var = |name: &str| {
            spec.variables
                .iter()
                .position(|v| v.name == name)
                .map_or(f64::NAN, |i| x[i])
        };
        Self {
            clearance_um: var("clearance_um"),
            roughness_um: var("roughness_um"),
            friction_power_w: f.friction_power_w,
            hydraulic_power_w: f.hydraulic_power_w,
            asperity_power_w: f.asperity_power_w,
            min_h_min_um: f.min_h_min_um,
            max_p_max_mpa: f.max_p_max_mpa,
            feasible: f.min_h_min_um >= spec.min_h_min_um && f.max_p_max_mpa <= spec.max_p_max_mpa,
            fidelity: fidelity.into(),
            critical_bearing: f.critical_bearing,
            critical_condition: f.critical_condition.clone(),
        }
    }
}

/// The study of `lubeopt optimize` and `lubeopt sweep`: the file at `path`, or the embedded
/// default optimization study ([`super::default_optimization_study`]) when there is none.
pub fn load_optimization_study(path: Option<&std::path::Path>) -> Result<Study, StudyError> {
    match path {
        Some(p) => Study::load(p),
        None => Study::parse(
            &super::default_optimization_study(),
            std::path::Path::new("studies/default-engine.toml + default-optimize.toml (embedded)"),
        ),
    }
}
