//! Design optimization of a study: the design space and limits of the study file's
//! `[optimize]` section, the simulation seen by the optimizer as `evaluate(&x) -> Evaluation`
//! (every operating condition, all main bearings, endurance-weighted), and the outputs
//! (archive, Pareto set, plot, report).
//!
//! Objectives: endurance-weighted friction power (hydraulic + asperity, minimised) against
//! either the worst-case minimum film over all bearings and conditions (maximised, so −h_min
//! is minimised; the default) or the endurance-weighted asperity friction energy, the wear
//! proxy (minimised), as [`OptimizeSpec::second_objective`] chooses. Constraints (margins
//! ≥ 0): h_min ≥ `min_h_min_um`, p_max ≤ `max_p_max_mpa`, and the optional wear-proxy and
//! h_min/σ limits.

use super::run::{run_condition, RunSettings};
use super::{parse_grid, DesignOverrides, Study, StudyError};
use crate::endurance::{weigh, ConditionFigures};
use crate::oil::{database, fit_oil, grade_limits, Grade, GradeParameters, Oil};
use crate::optimize::{Bounds, Evaluation, Problem};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// What a design variable sets, from its name in the study file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    /// `clearance_um`: radial clearance of every main bearing, µm.
    Clearance,
    /// `clearance_mb<N>_um`: radial clearance of main bearing N (1-based), µm.
    BearingClearance(usize),
    /// `roughness_um`: composite σ, µm, split between journal and shell in the study's ratio.
    Roughness,
    /// `journal_rq_um`: journal RMS roughness Rq, µm.
    JournalRq,
    /// `shell_rq_um`: shell RMS roughness Rq, µm.
    ShellRq,
    /// `grade`: the SAE J300 grade, a discrete choice among `choices` (the value is its index).
    Grade,
    /// `kv100_mm2_s`: kinematic viscosity at 100 °C, mm²/s.
    Kv100,
    /// `kv100_grade_fraction`: KV100 as a fraction of the grade's J300 window (0 = minimum).
    Kv100GradeFraction,
    /// `kv40_mm2_s`: kinematic viscosity at 40 °C, mm²/s.
    Kv40,
    /// `hths_mpas`: HTHS viscosity (150 °C, 10⁶ 1/s), mPa·s.
    Hths,
    /// `hths_above_grade_min_mpas`: HTHS above the grade's J300 minimum, mPa·s.
    HthsAboveGradeMin,
    /// `alpha_per_gpa`: Barus pressure–viscosity coefficient, 1/GPa.
    Alpha,
    /// `groove_center_deg`: centre of every main bearing's axial feed groove, degrees in the
    /// bearing frame (90° = towards the cylinders).
    GrooveCenter,
    /// `groove_width_deg`: angular width of every main bearing's axial feed groove, degrees.
    GrooveWidth,
}

/// The variable names a study file may use (besides `clearance_mb<N>_um`), with the range
/// their bounds must lie in.
const QUANTITIES: [(&str, Quantity, f64, f64); 13] = [
    ("clearance_um", Quantity::Clearance, 5.0, 500.0),
    ("roughness_um", Quantity::Roughness, 0.0, 5.0),
    ("journal_rq_um", Quantity::JournalRq, 0.0, 5.0),
    ("shell_rq_um", Quantity::ShellRq, 0.0, 5.0),
    ("grade", Quantity::Grade, 0.0, f64::INFINITY),
    ("kv100_mm2_s", Quantity::Kv100, 2.0, 40.0),
    (
        "kv100_grade_fraction",
        Quantity::Kv100GradeFraction,
        0.0,
        1.0,
    ),
    ("kv40_mm2_s", Quantity::Kv40, 5.0, 500.0),
    ("hths_mpas", Quantity::Hths, 1.0, 8.0),
    (
        "hths_above_grade_min_mpas",
        Quantity::HthsAboveGradeMin,
        0.0,
        3.0,
    ),
    ("alpha_per_gpa", Quantity::Alpha, 3.0, 40.0),
    ("groove_center_deg", Quantity::GrooveCenter, -360.0, 360.0),
    ("groove_width_deg", Quantity::GrooveWidth, 0.1, 179.0),
];

impl Quantity {
    /// The quantity of a variable name and the range of its bounds, if the name is known.
    pub fn parse(name: &str, bearings: usize) -> Option<(Self, f64, f64)> {
        if let Some(n) = name
            .strip_prefix("clearance_mb")
            .and_then(|r| r.strip_suffix("_um"))
            .and_then(|n| n.parse::<usize>().ok())
        {
            return (1..=bearings).contains(&n).then_some((
                Quantity::BearingClearance(n),
                5.0,
                500.0,
            ));
        }
        QUANTITIES
            .iter()
            .find(|q| q.0 == name)
            .map(|&(_, q, lo, hi)| (q, lo, hi))
    }

    /// Whether the quantity describes the oil.
    pub fn is_oil(self) -> bool {
        matches!(
            self,
            Quantity::Grade
                | Quantity::Kv100
                | Quantity::Kv100GradeFraction
                | Quantity::Kv40
                | Quantity::Hths
                | Quantity::HthsAboveGradeMin
                | Quantity::Alpha
        )
    }

    /// Whether the quantity is one of the continuous oil parameters the oil is refitted from.
    pub fn refits_oil(self) -> bool {
        self.is_oil() && self != Quantity::Grade
    }
}

fn nan() -> f64 {
    f64::NAN
}

/// One design variable with its bounds.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct VariableSpec {
    /// What it sets, with its unit in the name: `clearance_um` (all main bearings),
    /// `clearance_mb<N>_um` (bearing N), `roughness_um` (composite σ), `journal_rq_um`,
    /// `shell_rq_um`, `grade` (discrete, with `choices`), `kv100_mm2_s`,
    /// `kv100_grade_fraction`, `kv40_mm2_s`, `hths_mpas`, `hths_above_grade_min_mpas`,
    /// `alpha_per_gpa`.
    pub name: String,
    /// Lower bound, in the variable's unit (for `grade`: omitted; 0, the first choice).
    #[serde(default = "nan")]
    pub lower: f64,
    /// Upper bound (for `grade`: omitted; the index of the last choice).
    #[serde(default = "nan")]
    pub upper: f64,
    /// SAE J300 grades a `grade` variable chooses among, e.g. `["0W-16", "0W-20", "15W-40"]`;
    /// each must have an oil in the database (its representative oil).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub choices: Option<Vec<String>>,
}

/// The `[optimize]` section of a study file.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct OptimizeSpec {
    /// Oil case whose viscosity model (and oil, unless a `grade` variable replaces it) the
    /// designs use.
    pub case: String,
    /// Design variables.
    #[serde(rename = "variable")]
    pub variables: Vec<VariableSpec>,
    /// Constraint: cycle minimum film at every bearing and condition, µm.
    pub min_h_min_um: f64,
    /// Constraint: peak film pressure, MPa.
    pub max_p_max_mpa: f64,
    /// Optional constraint: endurance-weighted asperity friction energy (wear proxy), kJ/h.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_asperity_energy_kj_per_h: Option<f64>,
    /// Optional constraint: worst minimum film over composite roughness, h_min/σ ≥ λ.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_film_ratio: Option<f64>,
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
    /// Front designs re-evaluated at the confirmation fidelity (`--confirm` overrides).
    #[serde(default)]
    pub confirm: usize,
    /// Iterations refining the search's best design (grade fixed, friction minimised under
    /// the constraints), 0 for none.
    #[serde(default)]
    pub refine_iterations: u64,
    /// How: `nelder_mead` (derivative-free, exact penalty on the constraints; the default) or
    /// `sqp` (SQP with finite-difference gradients and clarabel QP subproblems, the h_min and
    /// other limits as ε-constraints).
    #[serde(default)]
    pub refine_method: RefineMethod,
    /// Forward-difference step of the `sqp` refinement, as a fraction of each variable's span.
    /// It must be well above the simulation's noise (periodicity tolerance, coarse grid).
    /// Default 0.02; 1e-4 to 0.2.
    #[serde(default = "default_refine_fd_step")]
    pub refine_fd_step: f64,
    /// Confirmation grid (default: the study's `[numerics]` grid).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub confirm_grid: Option<String>,
    /// Confirmation crank-angle step, degrees (default: the study's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub confirm_step_deg: Option<f64>,
    /// Confirmation cycles per bearing (default: the study's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub confirm_max_cycles: Option<usize>,
    /// Grid of a last check of the recommendation (e.g. `"24x240"`): the lowest-friction design
    /// confirmed feasible is simulated once more on it, at the confirmation step and cycles,
    /// and the report says how its figures move. Absent: no check.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub check_grid: Option<String>,
    /// Simulate the recommended design once more with the coupled crank train (the flexible
    /// crankshaft on the seven films, as `numerics.load_model = "coupled"`) at the confirmation
    /// grid and step, when the study's own loads are determinate. Informative: the report
    /// shows how its figures move under the coupled loads; the recommendation does not change.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub coupled_check: bool,
    /// The Pareto front's objective against friction: `min_h_min` (the worst minimum film,
    /// maximised; the default) or `asperity_energy` (the endurance-weighted asperity friction
    /// energy, the wear proxy, minimised). Under coupled loads a tilted journal closes its film
    /// at the bearing edge for every design, and the wear proxy then tells designs apart where
    /// the film does not.
    #[serde(default, skip_serializing_if = "SecondObjective::is_default")]
    pub second_objective: SecondObjective,
}

/// The second objective of `lubeopt optimize` (the first is friction power).
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum SecondObjective {
    /// The worst cycle minimum film over bearings and conditions, maximised.
    #[default]
    MinHMin,
    /// The endurance-weighted asperity friction energy (wear proxy), minimised.
    AsperityEnergy,
}

impl SecondObjective {
    fn is_default(&self) -> bool {
        *self == Self::MinHMin
    }

    /// Its archive column: the minimised quantity, unit in the name.
    pub fn column(self) -> &'static str {
        match self {
            Self::MinHMin => "neg_min_h_min_um",
            Self::AsperityEnergy => "asperity_energy_kj_per_h",
        }
    }

    /// Its value as minimised (−h_min in µm, or the energy in kJ/h).
    pub fn minimised(self, f: &DesignFigures) -> f64 {
        match self {
            Self::MinHMin => -f.min_h_min_um,
            Self::AsperityEnergy => f.asperity_energy_kj_per_h,
        }
    }

    /// Its figure as reported (h_min in µm, or the energy in kJ/h).
    pub fn figure(self, f: &DesignFigures) -> f64 {
        match self {
            Self::MinHMin => f.min_h_min_um,
            Self::AsperityEnergy => f.asperity_energy_kj_per_h,
        }
    }

    /// Plot axis and report wording.
    pub fn axis(self) -> &'static str {
        match self {
            Self::MinHMin => "worst min h_min over bearings and conditions (µm)",
            Self::AsperityEnergy => "endurance-weighted asperity friction energy (kJ/h)",
        }
    }

    /// What it is, in a sentence of the report, for `bearings` main bearings and
    /// `conditions` operating conditions.
    pub fn description(self, bearings: usize, conditions: usize) -> String {
        match self {
            Self::MinHMin => format!(
                "the worst cycle minimum film over all {bearings} main bearings and {conditions} conditions (maximise)"
            ),
            Self::AsperityEnergy => format!(
                "the wear proxy: the asperity friction energy of all {bearings} main bearings, endurance-weighted over the {conditions} conditions (minimise)"
            ),
        }
    }
}

/// The local refinement method of `lubeopt optimize`.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum RefineMethod {
    /// Nelder–Mead (argmin) with an exact penalty.
    #[default]
    NelderMead,
    /// SQP with clarabel QP subproblems and finite-difference gradients.
    Sqp,
}

/// Lowest accepted `min_h_min_um`, µm (a negative limit is a mean-plane overlap).
const MIN_H_MIN_LIMIT_UM: f64 = -10.0;

fn default_refine_fd_step() -> f64 {
    0.02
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

/// Objective columns of a design space: friction, then its second objective.
pub fn objective_columns(spec: &OptimizeSpec) -> Vec<String> {
    vec![
        "friction_power_w".to_string(),
        spec.second_objective.column().to_string(),
    ]
}

/// Margin columns of a design space: h_min and p_max always, then the optional limits.
pub fn margin_columns(spec: &OptimizeSpec) -> Vec<String> {
    let mut m = vec!["h_min_margin_um".to_string(), "p_max_margin_mpa".into()];
    if spec.max_asperity_energy_kj_per_h.is_some() {
        m.push("asperity_energy_margin_kj_per_h".into());
    }
    if spec.min_film_ratio.is_some() {
        m.push("film_ratio_margin".into());
    }
    m
}

impl OptimizeSpec {
    /// Fills what the file leaves implicit: the bounds of a `grade` variable (0 to the last
    /// choice's index).
    pub fn complete(&mut self) {
        for v in &mut self.variables {
            if let (Some(c), true) = (&v.choices, v.lower.is_nan() && v.upper.is_nan()) {
                v.lower = 0.0;
                v.upper = c.len().saturating_sub(1) as f64;
            }
        }
    }

    /// The two minimised objectives of a design's figures: friction power and the second
    /// objective ([`SecondObjective::minimised`]).
    pub fn objectives(&self, f: &DesignFigures) -> [f64; 2] {
        [f.friction_power_w, self.second_objective.minimised(f)]
    }

    /// The quantity of variable `i` (validated names).
    pub fn quantity(&self, i: usize, bearings: usize) -> Quantity {
        Quantity::parse(&self.variables[i].name, bearings)
            .expect("validated")
            .0
    }

    /// The `grade` variable's index and grades, if there is one.
    pub fn grade_variable(&self) -> Option<(usize, Vec<Grade>)> {
        let i = self.variables.iter().position(|v| v.name == "grade")?;
        let grades = self.variables[i]
            .choices
            .as_ref()?
            .iter()
            .map(|c| c.parse().expect("validated"))
            .collect();
        Some((i, grades))
    }

    /// Checks the section against its study.
    pub fn validate(&self, study: &Study) -> Result<(), StudyError> {
        let inv = |field: String, value: String, allowed: &str| StudyError::Invalid {
            path: study.origin.display().to_string(),
            field,
            value,
            allowed: allowed.into(),
        };
        let Some(case) = study.cases.iter().find(|c| c.name == self.case) else {
            return Err(inv(
                "optimize.case".into(),
                self.case.clone(),
                "a [[case]] name",
            ));
        };
        if self.variables.is_empty() {
            return Err(inv(
                "optimize.variable".into(),
                "none".into(),
                "at least one",
            ));
        }
        let names: Vec<&str> = QUANTITIES.iter().map(|q| q.0).collect();
        let allowed_names = format!(
            "{}, clearance_mb<N>_um (N = 1 to {})",
            names.join(", "),
            study.bearings()
        );
        let mut quantities = Vec::new();
        for (i, v) in self.variables.iter().enumerate() {
            let Some((q, lo, hi)) = Quantity::parse(&v.name, study.bearings()) else {
                return Err(inv(
                    format!("optimize.variable[{i}].name"),
                    v.name.clone(),
                    &allowed_names,
                ));
            };
            if self.variables[..i].iter().any(|o| o.name == v.name) {
                return Err(inv(
                    format!("optimize.variable[{i}].name"),
                    v.name.clone(),
                    "unique",
                ));
            }
            if q == Quantity::Grade {
                let choices = v.choices.as_deref().unwrap_or_default();
                if choices.is_empty() {
                    return Err(inv(
                        format!("optimize.variable[{i}].choices"),
                        "none".into(),
                        "a list of SAE J300 grades, e.g. [\"0W-16\", \"0W-20\", \"15W-40\"]",
                    ));
                }
                for (j, c) in choices.iter().enumerate() {
                    let field = format!("optimize.variable[{i}].choices[{j}]");
                    let g: Grade = c.parse().map_err(|e| {
                        inv(field.clone(), c.clone(), &format!("a J300 grade ({e})"))
                    })?;
                    if grade_oil(&g).is_none() {
                        return Err(inv(
                            field,
                            c.clone(),
                            &format!("a grade with an oil in the database: {}", database_grades()),
                        ));
                    }
                }
                if !(v.lower == 0.0 && v.upper == (choices.len() - 1) as f64) {
                    return Err(inv(
                        format!("optimize.variable[{i}] (grade)"),
                        format!("[{}, {}]", v.lower, v.upper),
                        "no lower/upper: a grade variable ranges over its choices",
                    ));
                }
            } else {
                if v.choices.is_some() {
                    return Err(inv(
                        format!("optimize.variable[{i}].choices"),
                        format!("{:?}", v.choices),
                        "only for the `grade` variable",
                    ));
                }
                if !(v.lower >= lo && v.upper <= hi && v.lower < v.upper) {
                    return Err(inv(
                        format!("optimize.variable[{i}] ({})", v.name),
                        format!("[{}, {}]", v.lower, v.upper),
                        &format!("{lo} <= lower < upper <= {hi}"),
                    ));
                }
            }
            quantities.push(q);
        }
        let has = |q: Quantity| quantities.contains(&q);
        let field = |q: Quantity| {
            let i = quantities.iter().position(|&x| x == q).expect("present");
            format!("optimize.variable[{i}].name")
        };
        for (a, b) in [
            (Quantity::Kv100, Quantity::Kv100GradeFraction),
            (Quantity::Hths, Quantity::HthsAboveGradeMin),
            (Quantity::Roughness, Quantity::JournalRq),
            (Quantity::Roughness, Quantity::ShellRq),
        ] {
            if has(a) && has(b) {
                return Err(inv(
                    field(b),
                    self.variables[quantities.iter().position(|&x| x == b).unwrap()]
                        .name
                        .clone(),
                    "not together with the variable setting the same quantity",
                ));
            }
        }
        // The oils a design's oil parameters start from must have a grade (for the grade-
        // relative variables) and a data sheet (to be refitted).
        let base_oils: Vec<&Oil> = match self.grade_variable() {
            Some((_, grades)) => grades.iter().filter_map(grade_oil).collect(),
            None => vec![database().get(&case.oil).expect("validated")],
        };
        for oil in base_oils {
            let relative = has(Quantity::Kv100GradeFraction) || has(Quantity::HthsAboveGradeMin);
            if relative && oil.grade.is_none() {
                return Err(inv(
                    field(if has(Quantity::Kv100GradeFraction) {
                        Quantity::Kv100GradeFraction
                    } else {
                        Quantity::HthsAboveGradeMin
                    }),
                    oil.name.clone(),
                    "an oil with a J300 grade (or a `grade` variable)",
                ));
            }
            let refit = quantities.iter().any(|q| q.refits_oil());
            if refit
                && (oil.kv40_mm2_s.is_none()
                    || oil.kv100_mm2_s.is_none()
                    || oil.hths_mpas.is_none())
            {
                return Err(inv(
                    format!("optimize.case ({})", self.case),
                    oil.name.clone(),
                    "an oil with data-sheet kv40_mm2_s, kv100_mm2_s and hths_mpas (oil variables refit it)",
                ));
            }
        }
        // A negative limit lets the mean surfaces overlap by that much (the mixed-lubrication
        // model allows up to 2σ): for studies whose wear proxy, not the film, is to decide.
        if !(self.min_h_min_um.is_finite() && self.min_h_min_um >= MIN_H_MIN_LIMIT_UM) {
            return Err(inv(
                "optimize.min_h_min_um".into(),
                self.min_h_min_um.to_string(),
                &format!(
                    ">= {MIN_H_MIN_LIMIT_UM} µm (below 0: a mean-plane overlap in mixed lubrication)"
                ),
            ));
        }
        if !(self.max_p_max_mpa > 0.0 && self.max_p_max_mpa.is_finite()) {
            return Err(inv(
                "optimize.max_p_max_mpa".into(),
                self.max_p_max_mpa.to_string(),
                "> 0 MPa",
            ));
        }
        if let Some(e) = self.max_asperity_energy_kj_per_h {
            if !(e.is_finite() && e >= 0.0) {
                return Err(inv(
                    "optimize.max_asperity_energy_kj_per_h".into(),
                    e.to_string(),
                    ">= 0 kJ/h",
                ));
            }
        }
        if let Some(l) = self.min_film_ratio {
            if !(l.is_finite() && (0.0..=100.0).contains(&l)) {
                return Err(inv(
                    "optimize.min_film_ratio".into(),
                    l.to_string(),
                    "0 to 100 (h_min/σ)",
                ));
            }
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
        if self.refine_iterations > 1000 {
            return Err(inv(
                "optimize.refine_iterations".into(),
                self.refine_iterations.to_string(),
                "0 to 1000",
            ));
        }
        if !(self.refine_fd_step.is_finite() && (1e-4..=0.2).contains(&self.refine_fd_step)) {
            return Err(inv(
                "optimize.refine_fd_step".into(),
                self.refine_fd_step.to_string(),
                "1e-4 to 0.2 (fraction of each variable's span)",
            ));
        }
        if self.confirm > 1000 {
            return Err(inv(
                "optimize.confirm".into(),
                self.confirm.to_string(),
                "0 to 1000",
            ));
        }
        let full = RunSettings::of(study);
        for (prefix, grid, step, cycles) in [
            ("", self.grid.clone(), self.step_deg, self.max_cycles),
            (
                "confirm_",
                self.confirm_grid
                    .clone()
                    .unwrap_or_else(|| study.numerics.grid.clone()),
                self.confirm_step_deg.unwrap_or(full.step_deg),
                self.confirm_max_cycles.unwrap_or(full.max_cycles),
            ),
        ] {
            parse_grid(&grid)
                .map_err(|a| inv(format!("optimize.{prefix}grid"), grid.clone(), &a))?;
            if let Some(g) = &self.check_grid {
                parse_grid(g).map_err(|a| inv("optimize.check_grid".into(), g.clone(), &a))?;
            }
            if !(step > 0.0 && step <= 10.0 && ((720.0 / step).round() * step - 720.0).abs() < 1e-9)
            {
                return Err(inv(
                    format!("optimize.{prefix}step_deg"),
                    step.to_string(),
                    "(0, 10] dividing 720",
                ));
            }
            if !(1..=100).contains(&cycles) {
                return Err(inv(
                    format!("optimize.{prefix}max_cycles"),
                    cycles.to_string(),
                    "1 to 100",
                ));
            }
        }
        Ok(())
    }

    /// Run settings of the confirmation fidelity (the study's numerics unless overridden).
    pub fn confirm_settings(&self, study: &Study) -> RunSettings {
        let full = RunSettings::of(study);
        RunSettings {
            grid: self
                .confirm_grid
                .as_deref()
                .map_or(full.grid, |g| parse_grid(g).expect("validated")),
            step_deg: self.confirm_step_deg.unwrap_or(full.step_deg),
            max_cycles: self.confirm_max_cycles.unwrap_or(full.max_cycles),
            periodicity: full.periodicity,
        }
    }

    /// Run settings and fidelity label of the recommendation's check, when `check_grid` is set:
    /// the confirmation settings on that grid.
    pub fn check(&self, study: &Study) -> Option<(RunSettings, String)> {
        let g = self.check_grid.as_deref()?;
        let settings = RunSettings {
            grid: parse_grid(g).expect("validated"),
            ..self.confirm_settings(study)
        };
        let label = self.label(g, settings.step_deg, study);
        Some((settings, label))
    }

    /// The study with coupled loads, its run settings (the confirmation's) and the fidelity
    /// label of the recommendation's coupled check, when `coupled_check` is set and the
    /// study's loads are determinate.
    pub fn coupled_check(&self, study: &Study) -> Option<(Study, RunSettings, String)> {
        if !self.coupled_check || study.numerics.load_model == super::LoadModel::Coupled {
            return None;
        }
        let mut coupled = study.clone();
        coupled.numerics.load_model = super::LoadModel::Coupled;
        let settings = self.confirm_settings(&coupled);
        let grid = self
            .confirm_grid
            .clone()
            .unwrap_or_else(|| study.numerics.grid.clone());
        let label = self.label(&grid, settings.step_deg, &coupled);
        Some((coupled, settings, label))
    }

    /// Fidelity label of the confirmation rows.
    pub fn confirm_fidelity(&self, study: &Study) -> String {
        let grid = self
            .confirm_grid
            .clone()
            .unwrap_or_else(|| study.numerics.grid.clone());
        self.label(&grid, self.confirm_settings(study).step_deg, study)
    }

    /// An archive fidelity label: grid, crank-angle step, `coupled` when the study's loads
    /// come from the coupled crank train, and the [`Study::model_key`] of this space
    /// (`8x64@8deg #1a2b3c4d`, `12x120@4deg coupled #5e6f7a8b`).
    fn label(&self, grid: &str, step_deg: f64, study: &Study) -> String {
        let coupled = if study.numerics.load_model == super::LoadModel::Coupled {
            " coupled"
        } else {
            ""
        };
        format!("{grid}@{step_deg}deg{coupled} #{}", study.model_key(self))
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

    /// Fidelity label of the exploration's archive rows (see `label`).
    pub fn fidelity(&self, study: &Study) -> String {
        self.label(&self.grid, self.step_deg, study)
    }
}

/// The representative oil of a grade: the first database oil of that grade.
pub fn grade_oil(grade: &Grade) -> Option<&'static Oil> {
    database().oils().iter().find(|o| {
        o.grade
            .as_deref()
            .and_then(|g| g.parse::<Grade>().ok())
            .is_some_and(|g| g == *grade)
    })
}

/// The grades the database has an oil for, for messages.
fn database_grades() -> String {
    database()
        .oils()
        .iter()
        .filter_map(|o| o.grade.clone())
        .collect::<Vec<_>>()
        .join(", ")
}

/// The oil of one design and the data-sheet values its grade is judged by.
#[derive(Clone, Debug)]
pub struct DesignOil {
    /// The oil (the grade's or case's oil, refitted when continuous oil variables are set).
    pub oil: Oil,
    /// Its J300 grade, if known.
    pub grade: Option<Grade>,
    /// KV100, mm²/s.
    pub kv100_mm2_s: f64,
    /// HTHS, mPa·s.
    pub hths_mpas: f64,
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
    quantities: Vec<Quantity>,
    /// Detailed figures of the designs simulated by this problem (bit patterns of x → figures),
    /// so that reports need not simulate them again.
    details: std::sync::Mutex<std::collections::HashMap<Vec<u64>, DesignFigures>>,
}

impl<'a> StudyProblem<'a> {
    /// The problem at the given fidelity.
    pub fn new(study: &'a Study, spec: &'a OptimizeSpec, settings: RunSettings) -> Self {
        // A grade index ranges over [−½, n − ½] for the search, so that rounding gives each
        // of the n choices the same width (on [0, n − 1] the end choices would get half).
        let bounds = spec
            .variables
            .iter()
            .map(|v| match &v.choices {
                Some(_) if v.name == "grade" => Bounds::new(v.lower - 0.5, v.upper + 0.5),
                _ => Bounds::new(v.lower, v.upper),
            })
            .collect();
        let quantities = (0..spec.variables.len())
            .map(|i| spec.quantity(i, study.bearings()))
            .collect();
        Self {
            study,
            spec,
            settings,
            bounds,
            quantities,
            details: Default::default(),
        }
    }

    /// Figures of a design this problem has simulated, if any.
    pub fn details(&self, x: &[f64]) -> Option<DesignFigures> {
        let key: Vec<u64> = x.iter().map(|v| v.to_bits()).collect();
        self.details.lock().ok()?.get(&key).cloned()
    }

    /// Figures of designs simulated earlier (e.g. read back from a figures file), keyed by
    /// the design as the archive hands it over ([`crate::optimize::archive::canonical_design`]).
    pub fn preload(&self, figures: impl IntoIterator<Item = (Vec<f64>, DesignFigures)>) {
        if let Ok(mut d) = self.details.lock() {
            for (x, f) in figures {
                d.insert(x.iter().map(|v| v.to_bits()).collect(), f);
            }
        }
    }

    /// Every design simulated (or preloaded) with its figures, in design order.
    pub fn all_details(&self) -> Vec<(Vec<f64>, DesignFigures)> {
        let mut v: Vec<(Vec<f64>, DesignFigures)> = self
            .details
            .lock()
            .map(|d| {
                d.iter()
                    .map(|(k, f)| (k.iter().map(|&b| f64::from_bits(b)).collect(), f.clone()))
                    .collect()
            })
            .unwrap_or_default();
        v.sort_by(|a, b| {
            a.0.iter()
                .zip(&b.0)
                .map(|(p, q)| p.total_cmp(q))
                .find(|o| o.is_ne())
                .unwrap_or(std::cmp::Ordering::Equal)
        });
        v
    }

    fn value(&self, x: &[f64], q: Quantity) -> Option<f64> {
        self.quantities.iter().position(|&p| p == q).map(|i| x[i])
    }

    /// The grade a design chooses (its `grade` variable), if there is one.
    pub fn chosen_grade(&self, x: &[f64]) -> Option<Grade> {
        let (i, grades) = self.spec.grade_variable()?;
        Some(grades[(x[i].round().max(0.0) as usize).min(grades.len() - 1)])
    }

    /// The oil of a design. `Err` (not simulated) when the oil parameters cannot be fitted or
    /// put the oil outside its SAE J300 grade (KV100 window, HTHS minimum): such a design is
    /// infeasible whatever its films.
    pub fn design_oil(&self, x: &[f64]) -> Result<DesignOil, String> {
        let case = self
            .study
            .cases
            .iter()
            .find(|c| c.name == self.spec.case)
            .ok_or("case not found")?;
        let (base, grade) = match self.chosen_grade(x) {
            Some(g) => (grade_oil(&g).ok_or("no oil of the grade")?, Some(g)),
            None => {
                let o = database().get(&case.oil).map_err(|e| e.to_string())?;
                (o, o.grade.as_deref().and_then(|g| g.parse().ok()))
            }
        };
        let sheet_kv100 = base
            .kv100_mm2_s
            .unwrap_or_else(|| base.kinematic_mm2_s(100.0));
        let sheet_hths = base.hths_mpas.unwrap_or_else(|| base.hths_model_mpas());
        if !self.quantities.iter().any(|q| q.refits_oil()) {
            return Ok(DesignOil {
                oil: base.clone(),
                grade,
                kv100_mm2_s: sheet_kv100,
                hths_mpas: sheet_hths,
            });
        }
        let limits = grade.map(|g| grade_limits(&g).expect("parsed grades have limits"));
        let kv100 = match (
            self.value(x, Quantity::Kv100),
            self.value(x, Quantity::Kv100GradeFraction),
        ) {
            (Some(v), _) => v,
            (None, Some(f)) => {
                let l = limits.ok_or("kv100_grade_fraction needs a grade")?;
                l.kv100_min_mm2_s + f * (l.kv100_max_mm2_s - l.kv100_min_mm2_s)
            }
            (None, None) => sheet_kv100,
        };
        // Parameters that are not variables follow KV100 in the base oil's proportions.
        let scale = kv100 / sheet_kv100;
        let hths = match (
            self.value(x, Quantity::Hths),
            self.value(x, Quantity::HthsAboveGradeMin),
        ) {
            (Some(v), _) => v,
            (None, Some(m)) => {
                limits
                    .ok_or("hths_above_grade_min_mpas needs a grade")?
                    .hths_min_mpas
                    + m
            }
            (None, None) => sheet_hths * scale,
        };
        let kv40 = self
            .value(x, Quantity::Kv40)
            .unwrap_or(base.kv40_mm2_s.ok_or("base oil without KV40")? * scale);
        let alpha = self
            .value(x, Quantity::Alpha)
            .map_or(base.alpha_per_pa, |a| a * 1e-9);
        if let (Some(g), Some(l)) = (grade, limits) {
            if !(kv100 >= l.kv100_min_mm2_s && kv100 < l.kv100_max_mm2_s) {
                return Err(format!(
                    "oil outside SAE J300 {g}: KV100 {kv100:.3} mm²/s not in [{}, {}) (not simulated)",
                    l.kv100_min_mm2_s, l.kv100_max_mm2_s
                ));
            }
            if hths < l.hths_min_mpas {
                return Err(format!(
                    "oil outside SAE J300 {g}: HTHS {hths:.3} mPa·s < {} (not simulated)",
                    l.hths_min_mpas
                ));
            }
        }
        let oil = fit_oil(&GradeParameters {
            name: format!("{} (KV100 {kv100:.2}, HTHS {hths:.2})", base.name),
            grade: None,
            kv40_mm2_s: kv40,
            kv100_mm2_s: kv100,
            hths_mpas: hths,
            density_15_kg_m3: base.density_15_kg_m3,
            alpha_per_pa: alpha,
            cross: base.cross,
        })
        .map_err(|e| format!("oil not fitted (not simulated): {e}"))?;
        Ok(DesignOil {
            oil,
            grade,
            kv100_mm2_s: kv100,
            hths_mpas: hths,
        })
    }

    /// The design changes of a variable vector (the oil only when oil variables are set).
    pub fn overrides(&self, x: &[f64]) -> Result<DesignOverrides, String> {
        let mut d = DesignOverrides::default();
        for (&q, &val) in self.quantities.iter().zip(x) {
            match q {
                Quantity::Clearance => d.clearance_m = Some(val * 1e-6),
                Quantity::BearingClearance(n) => d.bearing_clearance_m.push((n, val * 1e-6)),
                Quantity::Roughness => d.sigma_m = Some(val * 1e-6),
                Quantity::JournalRq => d.journal_rq_m = Some(val * 1e-6),
                Quantity::ShellRq => d.shell_rq_m = Some(val * 1e-6),
                Quantity::GrooveCenter => d.groove_center_deg = Some(val),
                Quantity::GrooveWidth => d.groove_width_deg = Some(val),
                _ => {}
            }
        }
        if self.quantities.iter().any(|q| q.is_oil()) {
            d.oil = Some(self.design_oil(x)?.oil);
        }
        Ok(d)
    }

    /// Simulates every condition of the design; `Err` with the reason when a run fails.
    pub fn simulate(&self, x: &[f64]) -> Result<DesignFigures, String> {
        let case = self
            .study
            .cases
            .iter()
            .find(|c| c.name == self.spec.case)
            .ok_or("case not found")?;
        let oil = self.design_oil(x)?;
        let design = self.overrides(x)?;
        let n = self.study.bearings();
        let mut figs = Vec::new();
        let mut critical = (f64::INFINITY, 0usize, String::new());
        let mut bearing_h_min_um = vec![f64::INFINITY; n];
        let mut bearing_condition = vec![String::new(); n];
        let mut sigma_um: f64 = 0.0;
        // The conditions in parallel (each runs its bearings in parallel too): a design
        // evaluated on its own (a check, a refinement step, the coupled check) then keeps both
        // cores busy through each condition's tail instead of idling one of them five times.
        // The figures are gathered in the study's order, and the first failure in that order
        // is the one reported, as when they ran one after another.
        let runs: Vec<Result<_, String>> = self
            .study
            .conditions
            .par_iter()
            .map(|c| {
                run_condition(self.study, c, case, &design, self.settings, &|_| {})
                    .map_err(|e| e.to_string())
            })
            .collect();
        for (c, run) in self.study.conditions.iter().zip(runs) {
            let run = run?;
            // A cycle that has not repeated is not a result: its figures still carry the
            // start-up transient (on coarse grids it moved h_min by 10 %).
            if let Some(b) = run.bearings.iter().find(|b| !b.cycle.periodic) {
                return Err(format!(
                    "{}: MB{} not periodic after {} cycles (residual {:.1e})",
                    c.name, b.bearing, b.cycle.summary.cycles, b.cycle.summary.periodicity_residual
                ));
            }
            let (h, b) = run.min_h_min();
            if h < critical.0 {
                critical = (h, b, c.name.clone());
            }
            for br in &run.bearings {
                let hb = br.cycle.summary.min_h_min_m * 1e6;
                if hb < bearing_h_min_um[br.bearing - 1] {
                    bearing_h_min_um[br.bearing - 1] = hb;
                    bearing_condition[br.bearing - 1] = c.name.clone();
                }
            }
            for b in 1..=n {
                let p = self
                    .study
                    .bearing_problem(b, c, case, &design, self.settings.grid);
                sigma_um = sigma_um.max(p.roughness.sigma_m() * 1e6);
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
        let min_h_min_um = e.min_h_min_m * 1e6;
        Ok(DesignFigures {
            friction_power_w: e.friction_power_w,
            hydraulic_power_w: e.hydraulic_power_w,
            asperity_power_w: e.asperity_power_w,
            min_h_min_um,
            max_p_max_mpa: e.max_p_max_pa * 1e-6,
            asperity_energy_kj_per_h: e.asperity_energy_j_per_h * 1e-3,
            min_film_ratio: if sigma_um > 0.0 {
                min_h_min_um / sigma_um
            } else {
                f64::INFINITY
            },
            critical_bearing: critical.1,
            critical_condition: critical.2,
            bearing_h_min_um,
            bearing_condition,
            grade: oil.grade.map(|g| g.to_string()),
            kv100_mm2_s: oil.kv100_mm2_s,
            hths_mpas: oil.hths_mpas,
        })
    }

    /// Constraint margins of a design's figures, in [`margin_columns`] order.
    pub fn margins(&self, f: &DesignFigures) -> Vec<f64> {
        let mut m = vec![
            f.min_h_min_um - self.spec.min_h_min_um,
            self.spec.max_p_max_mpa - f.max_p_max_mpa,
        ];
        if let Some(e) = self.spec.max_asperity_energy_kj_per_h {
            m.push(e - f.asperity_energy_kj_per_h);
        }
        if let Some(l) = self.spec.min_film_ratio {
            m.push(f.min_film_ratio - l);
        }
        m
    }
}

/// Endurance figures of one design.
#[derive(Clone, Debug, Serialize, Deserialize)]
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
    /// Endurance-weighted asperity friction energy (wear proxy), kJ per hour of the cycle.
    pub asperity_energy_kj_per_h: f64,
    /// Worst minimum film over the largest composite roughness of the bearings, h_min/σ.
    pub min_film_ratio: f64,
    /// Bearing of the worst film.
    pub critical_bearing: usize,
    /// Condition of the worst film.
    pub critical_condition: String,
    /// Worst minimum film of each bearing over the conditions, µm (index = bearing − 1).
    pub bearing_h_min_um: Vec<f64>,
    /// Condition of each bearing's worst film.
    pub bearing_condition: Vec<String>,
    /// SAE J300 grade of the oil, if known.
    pub grade: Option<String>,
    /// KV100 of the oil, mm²/s.
    pub kv100_mm2_s: f64,
    /// HTHS of the oil, mPa·s.
    pub hths_mpas: f64,
}

impl Problem for StudyProblem<'_> {
    fn bounds(&self) -> &[Bounds] {
        &self.bounds
    }
    fn n_objectives(&self) -> usize {
        2
    }
    fn n_constraints(&self) -> usize {
        margin_columns(self.spec).len()
    }
    fn snap(&self, x: &mut [f64]) {
        if let Some((i, g)) = self.spec.grade_variable() {
            x[i] = x[i].round().clamp(0.0, (g.len() - 1) as f64);
        }
    }
    fn evaluate(&self, x: &[f64]) -> Evaluation {
        let start = Instant::now();
        let mut e = match self.simulate(x) {
            Ok(f) => {
                let key: Vec<u64> = x.iter().map(|v| v.to_bits()).collect();
                let margins = self.margins(&f);
                if let Ok(mut d) = self.details.lock() {
                    d.insert(key, f.clone());
                }
                Evaluation::ok(self.spec.objectives(&f).to_vec(), margins)
            }
            Err(reason) => Evaluation::failed(reason, 2, self.n_constraints()),
        };
        e.wall_s = start.elapsed().as_secs_f64();
        e
    }
}

/// The `pareto.csv` header of a design space: the variables (units in their names; `grade` as
/// its J300 name), the figures, `feasible`, `fidelity` and where the worst film is.
pub fn pareto_header(spec: &OptimizeSpec) -> Vec<String> {
    let mut h = variable_columns(spec);
    h.extend(
        [
            "friction_power_w",
            "hydraulic_power_w",
            "asperity_power_w",
            "min_h_min_um",
            "max_p_max_mpa",
            "asperity_energy_kj_per_h",
            "min_film_ratio",
            "oil_grade",
            "kv100_mm2_s",
            "hths_mpas",
            "feasible",
            "fidelity",
            "critical_bearing",
            "critical_condition",
        ]
        .map(String::from),
    );
    h
}

/// One row of `pareto.csv` in [`pareto_header`] order.
pub fn pareto_record(
    problem: &StudyProblem<'_>,
    x: &[f64],
    f: &DesignFigures,
    fidelity: &str,
) -> Vec<String> {
    let mut r: Vec<String> = problem
        .quantities
        .iter()
        .zip(x)
        .map(|(&q, &v)| match (q, problem.chosen_grade(x)) {
            (Quantity::Grade, Some(g)) => g.to_string(),
            _ => v.to_string(),
        })
        .collect();
    let feasible = problem.margins(f).iter().all(|&m| m >= 0.0);
    r.extend([
        f.friction_power_w.to_string(),
        f.hydraulic_power_w.to_string(),
        f.asperity_power_w.to_string(),
        f.min_h_min_um.to_string(),
        f.max_p_max_mpa.to_string(),
        f.asperity_energy_kj_per_h.to_string(),
        f.min_film_ratio.to_string(),
        f.grade.clone().unwrap_or_default(),
        f.kv100_mm2_s.to_string(),
        f.hths_mpas.to_string(),
        feasible.to_string(),
        fidelity.to_string(),
        f.critical_bearing.to_string(),
        f.critical_condition.clone(),
    ]);
    r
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::DEFAULT_ENGINE_STUDY;
    use std::path::Path;

    fn study(variables: &str) -> Result<Study, StudyError> {
        let text = format!(
            "{DEFAULT_ENGINE_STUDY}\n[optimize]\ncase = \"15w40_t\"\nmin_h_min_um = 1.0\nmax_p_max_mpa = 300.0\n{variables}"
        );
        Study::parse(&text, Path::new("o.toml"))
    }

    fn field(e: StudyError) -> String {
        match e {
            StudyError::Invalid { field, .. } => field,
            other => panic!("not an Invalid error: {other}"),
        }
    }

    #[test]
    fn bad_variables_are_named() {
        let cases = [
            ("[[optimize.variable]]\nname = \"oil_kv\"\nlower = 1.0\nupper = 2.0", "optimize.variable[0].name"),
            ("[[optimize.variable]]\nname = \"clearance_mb9_um\"\nlower = 40.0\nupper = 60.0", "optimize.variable[0].name"),
            ("[[optimize.variable]]\nname = \"grade\"", "optimize.variable[0].choices"),
            ("[[optimize.variable]]\nname = \"grade\"\nchoices = [\"0W-99\"]", "optimize.variable[0].choices[0]"),
            // A J300 grade with no oil in the database.
            ("[[optimize.variable]]\nname = \"grade\"\nchoices = [\"20W-50\"]", "optimize.variable[0].choices[0]"),
            ("[[optimize.variable]]\nname = \"grade\"\nchoices = [\"0W-20\"]\nlower = 0.0\nupper = 3.0", "optimize.variable[0] (grade)"),
            ("[[optimize.variable]]\nname = \"clearance_um\"\nlower = 40.0\nupper = 60.0\nchoices = [\"0W-20\"]", "optimize.variable[0].choices"),
            ("[[optimize.variable]]\nname = \"kv100_mm2_s\"\nlower = 8.0\nupper = 9.0\n[[optimize.variable]]\nname = \"kv100_grade_fraction\"\nlower = 0.0\nupper = 1.0", "optimize.variable[1].name"),
            ("[[optimize.variable]]\nname = \"hths_mpas\"\nlower = 0.5\nupper = 3.0", "optimize.variable[0] (hths_mpas)"),
            ("[[optimize.variable]]\nname = \"kv40_mm2_s\"", "optimize.variable[0] (kv40_mm2_s)"),
        ];
        for (vars, expected) in cases {
            let e = study(vars)
                .err()
                .unwrap_or_else(|| panic!("accepted: {vars}"));
            assert_eq!(field(e), expected, "{vars}");
        }
        assert!(study(
            "[[optimize.variable]]\nname = \"clearance_mb7_um\"\nlower = 40.0\nupper = 60.0"
        )
        .is_ok());
    }

    /// Figures of a design whose film and wear proxy differ, to tell the objectives apart.
    fn figures(h_um: f64, energy_kj_per_h: f64) -> DesignFigures {
        DesignFigures {
            friction_power_w: 2500.0,
            hydraulic_power_w: 2499.0,
            asperity_power_w: 1.0,
            min_h_min_um: h_um,
            max_p_max_mpa: 100.0,
            asperity_energy_kj_per_h: energy_kj_per_h,
            min_film_ratio: h_um / 0.5,
            critical_bearing: 1,
            critical_condition: "1900rpm".into(),
            bearing_h_min_um: vec![h_um; 7],
            bearing_condition: vec!["1900rpm".into(); 7],
            grade: None,
            kv100_mm2_s: 15.0,
            hths_mpas: 4.0,
        }
    }

    #[test]
    fn the_second_objective_is_the_film_or_the_wear_proxy() {
        let var = "[[optimize.variable]]\nname = \"clearance_um\"\nlower = 40.0\nupper = 60.0";
        let f = figures(1.25, 3.5);
        // Default: the worst film, maximised (−h_min minimised), in the archive's
        // `neg_min_h_min_um` column.
        let s = study(var).unwrap();
        let spec = s.optimize.as_ref().unwrap();
        assert_eq!(spec.second_objective, SecondObjective::MinHMin);
        assert_eq!(
            objective_columns(spec),
            ["friction_power_w", "neg_min_h_min_um"]
        );
        assert_eq!(spec.objectives(&f), [2500.0, -1.25]);
        // The wear proxy, minimised as it is.
        let s = study(&format!("second_objective = \"asperity_energy\"\n{var}")).unwrap();
        let spec = s.optimize.as_ref().unwrap();
        assert_eq!(
            objective_columns(spec),
            ["friction_power_w", "asperity_energy_kj_per_h"]
        );
        assert_eq!(spec.objectives(&f), [2500.0, 3.5]);
        // Neither objective changes what a design simulates: the same model key.
        assert_eq!(s.model_key(spec), study(var).unwrap().model_key(spec));
        // An unknown objective is a parse error that names the allowed ones.
        let e = study(&format!("second_objective = \"wear\"\n{var}"))
            .expect_err("an unknown objective");
        let msg = e.to_string();
        assert!(
            msg.contains("min_h_min") && msg.contains("asperity_energy"),
            "{msg}"
        );
    }

    #[test]
    fn a_negative_film_limit_is_an_overlap_down_to_ten_micrometres() {
        let with = |h: &str| {
            let text = format!(
                "{DEFAULT_ENGINE_STUDY}\n[optimize]\ncase = \"15w40_t\"\nmin_h_min_um = {h}\nmax_p_max_mpa = 300.0\n\
                 [[optimize.variable]]\nname = \"clearance_um\"\nlower = 40.0\nupper = 60.0"
            );
            Study::parse(&text, Path::new("o.toml"))
        };
        assert!(with("-2.0").is_ok());
        assert!(with("-10.0").is_ok());
        for bad in ["-10.5", "nan", "inf"] {
            let e = with(bad).err().unwrap_or_else(|| panic!("accepted {bad}"));
            assert_eq!(field(e), "optimize.min_h_min_um", "{bad}");
        }
    }

    #[test]
    fn coupled_studies_say_so_in_their_fidelity_labels() {
        let mut s =
            study("[[optimize.variable]]\nname = \"clearance_um\"\nlower = 40.0\nupper = 60.0")
                .unwrap();
        let spec = s.optimize.clone().unwrap();
        let determinate = spec.fidelity(&s);
        assert!(determinate.starts_with("8x64@8deg #"), "{determinate}");
        s.numerics.load_model = crate::study::LoadModel::Coupled;
        let coupled = spec.fidelity(&s);
        assert!(coupled.starts_with("8x64@8deg coupled #"), "{coupled}");
        // Another model, another key: the two never share archive rows.
        assert_ne!(determinate[11..], coupled[19..]);
        assert!(spec.confirm_fidelity(&s).contains(" coupled #"));
    }

    #[test]
    fn oil_variables_stay_inside_the_grade_or_are_not_simulated() {
        let s = study(
            "[[optimize.variable]]\nname = \"grade\"\nchoices = [\"0W-16\", \"5W-30\"]\n\
             [[optimize.variable]]\nname = \"kv100_grade_fraction\"\nlower = 0.0\nupper = 1.0\n\
             [[optimize.variable]]\nname = \"hths_above_grade_min_mpas\"\nlower = 0.0\nupper = 0.5",
        )
        .unwrap();
        let spec = s.optimize.as_ref().unwrap();
        let p = StudyProblem::new(&s, spec, spec.explore_settings(&s));
        // SAE J300: 5W-30 KV100 in [9.3, 12.5) mm²/s, HTHS ≥ 2.9 mPa·s.
        let mut x = vec![0.8, 0.25, 0.1];
        p.snap(&mut x);
        assert_eq!(x[0], 1.0);
        let o = p.design_oil(&x).unwrap();
        assert_eq!(o.grade.unwrap().to_string(), "5W-30");
        assert!((o.kv100_mm2_s - (9.3 + 0.25 * 3.2)).abs() < 1e-12);
        assert!((o.hths_mpas - 3.0).abs() < 1e-12);
        // The refitted oil reproduces them under its own model (fit_oil's exactness).
        assert!((o.oil.kinematic_mm2_s(100.0) / o.kv100_mm2_s - 1.0).abs() < 1e-9);
        assert!((o.oil.hths_model_mpas() / o.hths_mpas - 1.0).abs() < 1e-9);
        // Absolute HTHS below the grade minimum: refused before any simulation.
        let s =
            study("[[optimize.variable]]\nname = \"hths_mpas\"\nlower = 3.0\nupper = 4.5").unwrap();
        let spec = s.optimize.as_ref().unwrap();
        let p = StudyProblem::new(&s, spec, spec.explore_settings(&s));
        let e = p.evaluate(&[3.2]);
        match &e.status {
            crate::optimize::Status::Failed(r) => {
                assert!(r.contains("15W-40") && r.contains("not simulated"), "{r}")
            }
            other => panic!("{other:?}"),
        }
        assert!(!e.is_feasible());
    }

    #[test]
    fn every_grade_choice_gets_the_same_share_of_the_search_range() {
        let s = study(
            "[[optimize.variable]]\nname = \"grade\"\nchoices = [\"0W-16\", \"0W-20\", \"5W-30\", \"15W-40\"]",
        )
        .unwrap();
        let spec = s.optimize.as_ref().unwrap();
        let p = StudyProblem::new(&s, spec, spec.explore_settings(&s));
        let b = p.bounds()[0];
        // Evenly spaced points over the search range, snapped: each choice takes a quarter
        // (on [0, 3] the two end choices would take a sixth each).
        let n = 4000;
        let mut count = [0usize; 4];
        for k in 0..n {
            let mut x = vec![b.lower + (k as f64 + 0.5) / n as f64 * b.span()];
            p.snap(&mut x);
            count[x[0] as usize] += 1;
        }
        assert!(count.iter().all(|&c| c.abs_diff(n / 4) <= 1), "{count:?}");
    }

    #[test]
    fn a_cycle_that_has_not_repeated_is_a_failure_not_a_figure() {
        // One cycle allowed: periodicity cannot be shown, so the design must fail with the
        // reason (and be infeasible), not return the start-up cycle's figures.
        let s = study(
            "grid = \"8x64\"\nstep_deg = 8.0\nmax_cycles = 1\n[[optimize.variable]]\nname = \"clearance_um\"\nlower = 40.0\nupper = 60.0",
        )
        .unwrap();
        let spec = s.optimize.as_ref().unwrap();
        let p = StudyProblem::new(&s, spec, spec.explore_settings(&s));
        let e = p.evaluate(&[50.0]);
        match &e.status {
            crate::optimize::Status::Failed(r) => {
                assert!(r.contains("not periodic after 1 cycles"), "{r}")
            }
            other => panic!("{other:?}"),
        }
        assert!(!e.is_feasible());
    }
}
