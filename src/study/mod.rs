//! Study files: the engine, its seven main bearings, the oil cases, the operating conditions
//! and the numerics, as a TOML file with engineering units in the keys (`clearance_um`), read
//! with serde and checked field by field before anything runs.
//!
//! This module owns the file format and its conversion to the SI problem data of the layers
//! below (engine, film, cycle). It runs nothing itself; [`run`] simulates operating conditions.
//! It must not know how the optimizer varies a design: a design reaches it as plain overrides
//! ([`DesignOverrides`]).

pub mod design;
pub mod optimization;
pub mod report;
pub mod run;
pub mod shaft;
pub mod sweep;
pub mod thermal;
pub mod write;

use crate::elastic::{FeCompliance, LayerCompliance};
use crate::engine::{Engine, PressureTrace, SyntheticPressure};
use crate::film::{BearingGeometry, EdgeRelief, FilmProblem, Grid, Supply, SupplyFeature};
use crate::oil::{database, FilmViscosity, Oil, ViscosityModel};
use crate::surface::{effective_modulus_pa, AsperityModel, Contact, Roughness};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

/// Errors of reading or checking a study file. Every message names the file and the field.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// The file could not be read.
    #[error("{path}: {message}")]
    Io {
        /// File.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// TOML syntax or a field of the wrong type or name.
    #[error("{path}: {message}")]
    Parse {
        /// File.
        path: String,
        /// The parser's message (with line and column).
        message: String,
    },
    /// A value out of its allowed range.
    #[error("{path}: `{field}` = {value}: allowed {allowed}")]
    Invalid {
        /// File.
        path: String,
        /// Field, dotted (`condition[2].speed_rpm`).
        field: String,
        /// The value given.
        value: String,
        /// What is allowed.
        allowed: String,
    },
}

/// Engine data of the study file (mm, kg).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct EngineSpec {
    /// Cylinder bore, mm.
    pub bore_mm: f64,
    /// Stroke, mm.
    pub stroke_mm: f64,
    /// Con-rod length between centres, mm.
    pub conrod_mm: f64,
    /// Reciprocating mass per cylinder, kg.
    pub reciprocating_mass_kg: f64,
    /// Rotating mass per throw at the crank radius, kg.
    pub rotating_mass_kg: f64,
    /// Firing order, cylinders numbered from the free end.
    pub firing_order: Vec<usize>,
    /// Main bearing with the thrust bearing beside it (1-based; axial loads are neglected).
    #[serde(default = "default_thrust")]
    pub thrust_bearing_beside: usize,
}

fn default_thrust() -> usize {
    6
}

/// Main-bearing data shared by all seven, with optional per-bearing overrides.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BearingSpec {
    /// Journal diameter, mm.
    pub diameter_mm: f64,
    /// Bearing (land) width, mm.
    pub width_mm: f64,
    /// Radial clearance, µm.
    pub clearance_um: f64,
    /// Journal RMS roughness Rq, µm.
    pub rq_journal_um: f64,
    /// Shell RMS roughness Rq, µm.
    pub rq_shell_um: f64,
    /// Axial supply groove centre, degrees in the bearing frame (90 = top, cylinder side).
    pub supply_groove_center_deg: f64,
    /// Axial supply groove width, degrees.
    pub supply_groove_width_deg: f64,
    /// Journal Young's modulus, GPa.
    pub e_journal_gpa: f64,
    /// Journal Poisson ratio.
    pub nu_journal: f64,
    /// Shell lining Young's modulus, GPa.
    pub e_shell_gpa: f64,
    /// Shell lining Poisson ratio.
    pub nu_shell: f64,
    /// Effective elastic layer thickness of the shell, mm: the shell then deflects by
    /// δ = p·t/E_c under the film pressure (thin layer on a rigid backing, E = `e_shell_gpa`,
    /// ν = `nu_shell`, see [`crate::elastic`]). A lumped estimate of lining, steel back and
    /// housing together. Absent = rigid housing (the default).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub elastic_layer_mm: Option<f64>,
    /// Edge relief of the shell bore: radial depth at each edge, µm (a parabolic profile over
    /// `edge_relief_width_mm`, see [`crate::film::EdgeRelief`]). Given together with the width;
    /// absent = a plain cylindrical bore (the default).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub edge_relief_um: Option<f64>,
    /// Axial width of the edge relief zone at each edge, mm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub edge_relief_width_mm: Option<f64>,
    /// Nodes of a compliance matrix condensed from an FE model of shell and housing: a CSV
    /// file with columns `theta_deg` (bearing frame) and `z_mm` (0 at the mid-plane), one row
    /// per node in the matrix's order, a tensor grid over the bore; relative to the study
    /// file. Given together with `fe_compliance_matrix_um_per_kn`; applies to every main
    /// bearing, and adds to `elastic_layer_mm` when both are given (see [`crate::elastic`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fe_compliance_nodes: Option<String>,
    /// The matrix of `fe_compliance_nodes`: MatrixMarket (`.mtx`) or a dense CSV without
    /// header, µm of radial displacement (opening the gap) per kN of radial nodal force.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fe_compliance_matrix_um_per_kn: Option<String>,
    /// FNV-1a of the two FE files' contents (set on loading; part of the model key, so an
    /// archive does not resume across an edited matrix).
    #[serde(skip_deserializing, skip_serializing_if = "Option::is_none")]
    pub fe_compliance_digest: Option<String>,
    /// The FE compliance read from those files.
    #[serde(skip)]
    pub fe_compliance: Option<std::sync::Arc<FeCompliance>>,
    /// Asperity contact model: `exact` Greenwood–Tripp or `paper_fit`.
    #[serde(default = "default_asperity")]
    pub asperity_model: String,
    /// Per-bearing changes (e.g. a narrower thrust-side bearing).
    #[serde(default, rename = "override")]
    pub overrides: Vec<BearingOverride>,
}

fn default_asperity() -> String {
    "exact".into()
}

/// Changes of one main bearing from the shared data.
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BearingOverride {
    /// Bearing number, 1 (free end) … 7 (flywheel end).
    pub bearing: usize,
    /// Journal diameter, mm.
    pub diameter_mm: Option<f64>,
    /// Bearing width, mm.
    pub width_mm: Option<f64>,
    /// Radial clearance, µm.
    pub clearance_um: Option<f64>,
    /// This bearing's own FE compliance (nodes file, as `[main_bearings]
    /// fe_compliance_nodes`); with `fe_compliance_matrix_um_per_kn` it replaces the shared one
    /// for this bearing (an end bearing's cap and block differ from the inner ones').
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fe_compliance_nodes: Option<String>,
    /// Its matrix (as `[main_bearings] fe_compliance_matrix_um_per_kn`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fe_compliance_matrix_um_per_kn: Option<String>,
    /// FNV-1a of the two files (set on loading; part of the model key).
    #[serde(skip_deserializing, skip_serializing_if = "Option::is_none")]
    pub fe_compliance_digest: Option<String>,
    /// The FE compliance read from those files.
    #[serde(skip)]
    pub fe_compliance: Option<std::sync::Arc<FeCompliance>>,
}

/// One oil case: an oil of the database and the viscosity model.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct OilCase {
    /// Case label used in the results (`15w40_t`).
    pub name: String,
    /// Oil name in the database (`SAE 15W40`).
    pub oil: String,
    /// `t` = η(T), `tp` = η(T,p), `tps` = η(T,p,γ̇).
    pub viscosity_model: String,
}

/// How the main-bearing loads are found.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum LoadModel {
    /// Each throw's force split between its two neighbouring bearings (paper's simple beam).
    #[default]
    Determinate,
    /// The flexible crankshaft on the seven films (statically indeterminate).
    Coupled,
}

/// Numerics of the bearing runs.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Numerics {
    /// Film grid, `AXIALxCIRCUMFERENTIAL` cells.
    #[serde(default = "default_grid")]
    pub grid: String,
    /// Crank-angle step, degrees (divides 720).
    #[serde(default = "default_step")]
    pub step_deg: f64,
    /// Most cycles per bearing before giving up on periodicity.
    #[serde(default = "default_cycles")]
    pub max_cycles: usize,
    /// Periodicity tolerance (journal position at the cycle start, fraction of clearance).
    #[serde(default = "default_periodicity")]
    pub periodicity: f64,
    /// Load model.
    #[serde(default)]
    pub load_model: LoadModel,
    /// With determinate loads, a bearing whose film problem and load diagram repeat an
    /// earlier bearing's up to a whole number of crank-angle steps (MB5–MB7 of a
    /// mirror-symmetric six-cylinder engine are MB3–MB1 delayed by 360°) takes that bearing's
    /// periodic cycle, shifted, instead of being simulated again. Exact up to the periodicity
    /// tolerance; `false` simulates every bearing.
    #[serde(default = "default_true")]
    pub reuse_shifted_bearings: bool,
}

fn default_true() -> bool {
    true
}

fn default_grid() -> String {
    "24x240".into()
}
fn default_step() -> f64 {
    4.0
}
fn default_cycles() -> usize {
    8
}
fn default_periodicity() -> f64 {
    1e-3
}

impl Default for Numerics {
    fn default() -> Self {
        Self {
            grid: default_grid(),
            step_deg: default_step(),
            max_cycles: default_cycles(),
            periodicity: default_periodicity(),
            load_model: LoadModel::Determinate,
            reuse_shifted_bearings: true,
        }
    }
}

/// One operating condition.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Condition {
    /// Name used on the command line and in results (`1900rpm`).
    pub name: String,
    /// Engine speed, rpm.
    pub speed_rpm: f64,
    /// Peak cylinder pressure (gauge) of the synthetic trace, MPa.
    pub peak_pressure_mpa: Option<f64>,
    /// Closed-cycle IMEP of the synthetic trace, MPa.
    pub imep_mpa: Option<f64>,
    /// A measured trace instead (CSV `crank_angle_deg` and `pressure_bar` or `pressure_mpa`,
    /// gauge; relative to the study file).
    pub pressure_trace: Option<PathBuf>,
    /// Intake manifold (absolute) pressure of the synthetic trace, bar; sets the compression
    /// line (default 4.5 bar, a boosted rated point).
    pub manifold_pressure_bar: Option<f64>,
    /// Oil gallery (supply) gauge pressure, bar.
    pub supply_pressure_bar: f64,
    /// Oil supply temperature, °C.
    pub oil_temperature_c: f64,
    /// Film temperature rise over the supply, K (isothermal film at supply + rise).
    #[serde(default)]
    pub temperature_rise_c: f64,
    /// Share of the endurance cycle, %.
    #[serde(default)]
    pub time_share_pct: f64,
}

/// A study file.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Study {
    /// Study name (results go to `results/<name>/`).
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// The engine.
    pub engine: EngineSpec,
    /// The main bearings.
    pub main_bearings: BearingSpec,
    /// Oil cases (at least one).
    #[serde(rename = "case")]
    pub cases: Vec<OilCase>,
    /// Numerics.
    #[serde(default)]
    pub numerics: Numerics,
    /// Operating conditions (at least one).
    #[serde(rename = "condition")]
    pub conditions: Vec<Condition>,
    /// Film temperature model (`given` rises, or a heat balance).
    #[serde(default)]
    pub thermal: thermal::ThermalSpec,
    /// Published figures to compare with (`summary.csv`, `report.md`).
    #[serde(default)]
    pub reference: Option<Reference>,
    /// Design optimization (`lubeopt optimize`).
    #[serde(default)]
    pub optimize: Option<design::OptimizeSpec>,
    /// Trade-off sweep (`lubeopt sweep`) over the `[optimize]` design space.
    #[serde(default)]
    pub sweep: Option<sweep::SweepSpec>,
    /// The crankshaft of the coupled load model (`[crankshaft]`; defaults otherwise).
    #[serde(default)]
    pub crankshaft: shaft::CrankshaftSpec,
    /// Where the file was read from (for relative paths and messages).
    #[serde(skip)]
    pub origin: PathBuf,
}

/// Published results a study is compared with: the hydraulic friction reduction of one case
/// against the study's first (reference) case, per condition and endurance-weighted.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Reference {
    /// Where the figures come from.
    pub source: String,
    /// The case whose reduction against the first case the source reports.
    pub case: String,
    /// Hydraulic friction reduction per condition name, %.
    pub hydraulic_reduction_pct: std::collections::BTreeMap<String, f64>,
    /// Endurance-weighted hydraulic friction reduction, %.
    pub weighted_hydraulic_reduction_pct: Option<f64>,
}

/// Design changes applied on top of a study (what the optimizer varies), SI.
#[derive(Clone, Debug, Default)]
pub struct DesignOverrides {
    /// Radial clearance of every main bearing, m.
    pub clearance_m: Option<f64>,
    /// Radial clearance of single main bearings, `(bearing (1-based), m)`; before `clearance_m`.
    pub bearing_clearance_m: Vec<(usize, f64)>,
    /// Composite roughness σ, m (split between journal and shell in the study's ratio).
    pub sigma_m: Option<f64>,
    /// Journal RMS roughness Rq, m (with `shell_rq_m`, in place of `sigma_m`'s split).
    pub journal_rq_m: Option<f64>,
    /// Shell RMS roughness Rq, m.
    pub shell_rq_m: Option<f64>,
    /// An oil replacing the case's (e.g. fitted from grade parameters).
    pub oil: Option<Oil>,
    /// Centre of every main bearing's axial feed groove, degrees in the bearing frame (θ from
    /// +x towards +y, 90° = towards the cylinders).
    pub groove_center_deg: Option<f64>,
    /// Angular width of every main bearing's axial feed groove, degrees.
    pub groove_width_deg: Option<f64>,
}

/// The default engine study, embedded (studies/default-engine.toml).
pub const DEFAULT_ENGINE_STUDY: &str = include_str!("../../studies/default-engine.toml");

/// The default optimization study (the default engine plus a design space), embedded: what
/// `lubeopt optimize` runs without a study file.
pub fn default_optimization_study() -> String {
    DEFAULT_ENGINE_STUDY.replace("name = \"default-engine\"", "name = \"default\"")
        + include_str!("../../studies/default-optimize.toml")
}

/// Revision of the simulation model. Raise it with every change to lubeopt that alters what a
/// simulation returns for the same study file (a physics or numerics fix), so that evaluation
/// archives written before the change are not resumed as if they were current.
/// 1: up to session 12; 2: feed-groove edges at their physical position (session 13);
/// 3: time steps start from the films extrapolated in time, and elastic shells let the
/// journal past the rigid clearance circle (session 14: answers agree to 5e-6, but which
/// coarse-grid evaluations fail to converge changed); 4: the bordered time step takes up to
/// 40 iterations instead of 25 (session 16: converged answers unchanged, fewer coarse-grid
/// evaluations fail); 5: runs to periodicity start with a cycle on a coarser grid (session 17:
/// the same periodic cycles within their periodicity residuals, reached in fewer cycles);
/// 6: the position Newton backtracks from trials that raise the force error (session 18:
/// converged answers unchanged, a coarse-grid thin-film evaluation that cycled now runs);
/// 7: the asperity load integrated over each cell's width, the edge faces' conductance
/// half-way to the edge, h_min over the whole surface (edges, and between columns in θ)
/// (session 21: tilted journals' edge films grid-converged; aligned h_min lower by up to
/// e·Δθ²/8); 8: the position Newton limits the film's approach per iteration as the
/// bordered step does (session 23: converged answers within 1.2e-7 relative, the default
/// study's one failing coarse-grid evaluation now runs); 9: from the second cycle on a grid,
/// time steps start from the change the same step made in the last cycle (session 25:
/// converged answers within the step tolerances, reached in fewer iterations); 10: no
/// asperity load in cells 15σ or more from contact, the coefficient table's cubics evaluated
/// by Horner's rule (session 26: asperity loads below 1e-45 Pa are now zero, every other
/// answer within 1e-10 relative, round-off); 11: the front relaxation after the step
/// predictor chooses its threshold by trials (session 33: converged answers within the step
/// tolerances, reached in fewer iterations at fine grids and short steps); 12: that
/// relaxation over-relaxes pressurised cells (session 34: converged answers within the step
/// tolerances, reached in fewer iterations at fine grids); 13: a bordered step whose forces
/// balance well inside their tolerance finishes with film-only updates (session 34: converged
/// answers within the step tolerances, fewer instructions per iteration).
pub const MODEL_REVISION: u32 = 13;

/// What decides one evaluation besides the design and the grid and step: hashed by
/// [`Study::model_key`].
#[derive(Serialize)]
struct ModelKey<'a> {
    revision: u32,
    engine: &'a EngineSpec,
    main_bearings: &'a BearingSpec,
    cases: &'a [OilCase],
    numerics: &'a Numerics,
    conditions: &'a [Condition],
    thermal: &'a thermal::ThermalSpec,
    crankshaft: &'a shaft::CrankshaftSpec,
    case: &'a str,
    variables: &'a [design::VariableSpec],
    limits: [Option<f64>; 4],
    cycles: [Option<usize>; 2],
}

impl Study {
    /// Key of everything that decides what a design's evaluation returns in the design space
    /// `space`, besides the design itself and the grid and crank-angle step: the model
    /// revision, the engine, bearings, oil cases, numerics, conditions, thermal model and
    /// crankshaft, and the space's oil case, variables (grade choices, fixed values), limits
    /// and cycle counts. Eight hex digits of FNV-1a over their JSON. Archive fidelity labels
    /// carry it, so a re-run after any of these changed (or after an update of lubeopt that
    /// changes its answers) simulates afresh instead of resuming rows that no longer hold; the
    /// old rows stay in the file. A measured pressure trace is keyed by its path, not its
    /// content.
    pub fn model_key(&self, space: &design::OptimizeSpec) -> String {
        let key = ModelKey {
            revision: MODEL_REVISION,
            engine: &self.engine,
            main_bearings: &self.main_bearings,
            cases: &self.cases,
            numerics: &self.numerics,
            conditions: &self.conditions,
            thermal: &self.thermal,
            crankshaft: &self.crankshaft,
            case: &space.case,
            variables: &space.variables,
            limits: [
                Some(space.min_h_min_um),
                Some(space.max_p_max_mpa),
                space.max_asperity_energy_kj_per_h,
                space.min_film_ratio,
            ],
            cycles: [Some(space.max_cycles), space.confirm_max_cycles],
        };
        let json = serde_json::to_string(&key).expect("study data serialize");
        let h = crate::optimize::archive::fnv1a64(json.as_bytes());
        format!("{:08x}", h >> 32)
    }

    /// Reads and checks a study file.
    pub fn load(path: &Path) -> Result<Self, StudyError> {
        let text = std::fs::read_to_string(path).map_err(|e| StudyError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Self::parse(&text, path)
    }

    /// Parses and checks study text; `origin` names it in messages and anchors relative paths.
    pub fn parse(text: &str, origin: &Path) -> Result<Self, StudyError> {
        let mut s: Study = toml::from_str(text).map_err(|e| StudyError::Parse {
            path: origin.display().to_string(),
            message: e.to_string(),
        })?;
        s.origin = origin.to_path_buf();
        if let Some(o) = s.optimize.as_mut() {
            o.complete();
        }
        s.validate()?;
        s.load_fe_compliance()?;
        Ok(s)
    }

    /// A file named in the study: relative paths are the study file's folder's.
    fn study_path(&self, file: impl AsRef<Path>) -> PathBuf {
        let file = file.as_ref();
        self.origin
            .parent()
            .map_or_else(|| file.to_path_buf(), |d| d.join(file))
    }

    /// Reads the FE compliance files of `[main_bearings]` and of its overrides, if named.
    fn load_fe_compliance(&mut self) -> Result<(), StudyError> {
        let b = &self.main_bearings;
        let shared = self.read_fe(
            "main_bearings",
            &b.fe_compliance_nodes,
            &b.fe_compliance_matrix_um_per_kn,
        )?;
        let own: Vec<_> = b
            .overrides
            .iter()
            .enumerate()
            .map(|(i, o)| {
                self.read_fe(
                    &format!("main_bearings.override[{i}]"),
                    &o.fe_compliance_nodes,
                    &o.fe_compliance_matrix_um_per_kn,
                )
            })
            .collect::<Result<_, _>>()?;
        let b = &mut self.main_bearings;
        (b.fe_compliance, b.fe_compliance_digest) = shared.unzip();
        for (o, fe) in b.overrides.iter_mut().zip(own) {
            (o.fe_compliance, o.fe_compliance_digest) = fe.unzip();
        }
        Ok(())
    }

    /// One FE compliance from its two study keys under `section` (both or neither), with the
    /// digest of the files.
    fn read_fe(
        &self,
        section: &str,
        nodes: &Option<String>,
        matrix: &Option<String>,
    ) -> Result<Option<(std::sync::Arc<FeCompliance>, String)>, StudyError> {
        let (nodes, matrix) = match (nodes, matrix) {
            (None, None) => return Ok(None),
            (Some(n), Some(m)) => (n, m),
            (Some(_), None) => {
                return Err(self.invalid(
                    format!("{section}.fe_compliance_matrix_um_per_kn"),
                    "(missing)",
                    "a matrix file (.mtx or dense .csv) with fe_compliance_nodes",
                ))
            }
            (None, Some(_)) => {
                return Err(self.invalid(
                    format!("{section}.fe_compliance_nodes"),
                    "(missing)",
                    "a nodes file (CSV: theta_deg, z_mm) with fe_compliance_matrix_um_per_kn",
                ))
            }
        };
        let (np, mp) = (self.study_path(nodes), self.study_path(matrix));
        // µm/kN → m/N.
        let fe = FeCompliance::from_files(&np, &mp, 1e-9).map_err(|e| {
            self.invalid(
                format!("{section}.fe_compliance_matrix_um_per_kn"),
                matrix,
                &format!("a condensed FE compliance: {e}"),
            )
        })?;
        let mut bytes = std::fs::read(&np).unwrap_or_default();
        bytes.extend(std::fs::read(&mp).unwrap_or_default());
        let digest = format!("{:016x}", crate::optimize::archive::fnv1a64(&bytes));
        Ok(Some((std::sync::Arc::new(fe), digest)))
    }

    fn invalid(&self, field: impl Into<String>, value: impl ToString, allowed: &str) -> StudyError {
        StudyError::Invalid {
            path: self.origin.display().to_string(),
            field: field.into(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }

    fn check(
        &self,
        field: &str,
        v: f64,
        lo: f64,
        hi: f64,
        allowed: &str,
    ) -> Result<(), StudyError> {
        if v.is_finite() && v >= lo && v <= hi {
            Ok(())
        } else {
            Err(self.invalid(field, v, allowed))
        }
    }

    /// Checks every field's range (the message names the file, the field and the range).
    pub fn validate(&self) -> Result<(), StudyError> {
        self.thermal.validate(|f, v, a| self.invalid(f, v, a))?;
        if let Some(r) = &self.reference {
            if !self.cases.iter().any(|c| c.name == r.case) {
                return Err(self.invalid("reference.case", &r.case, "the name of a [[case]]"));
            }
            for (name, v) in &r.hydraulic_reduction_pct {
                if !self.conditions.iter().any(|c| &c.name == name) {
                    return Err(self.invalid(
                        format!("reference.hydraulic_reduction_pct.{name}"),
                        name,
                        "the name of a [[condition]]",
                    ));
                }
                self.check(
                    &format!("reference.hydraulic_reduction_pct.{name}"),
                    *v,
                    -100.0,
                    100.0,
                    "-100 to 100 %",
                )?;
            }
        }
        let e = &self.engine;
        self.check("engine.bore_mm", e.bore_mm, 20.0, 1000.0, "20 to 1000 mm")?;
        self.check(
            "engine.stroke_mm",
            e.stroke_mm,
            20.0,
            2000.0,
            "20 to 2000 mm",
        )?;
        self.check(
            "engine.conrod_mm",
            e.conrod_mm,
            0.6 * e.stroke_mm,
            5.0 * e.stroke_mm,
            "more than half the stroke (0.6 to 5 strokes)",
        )?;
        self.check(
            "engine.reciprocating_mass_kg",
            e.reciprocating_mass_kg,
            0.0,
            1000.0,
            "0 to 1000 kg",
        )?;
        self.check(
            "engine.rotating_mass_kg",
            e.rotating_mass_kg,
            0.0,
            1000.0,
            "0 to 1000 kg",
        )?;
        let engine = self.engine();
        engine.validate().map_err(|err| {
            self.invalid(
                "engine.firing_order",
                format!("{:?}", e.firing_order),
                &err.to_string(),
            )
        })?;
        let nb = self.bearings();
        if !(1..=nb).contains(&e.thrust_bearing_beside) {
            return Err(self.invalid(
                "engine.thrust_bearing_beside",
                e.thrust_bearing_beside,
                &format!("1 to {nb}"),
            ));
        }
        let b = &self.main_bearings;
        self.check(
            "main_bearings.diameter_mm",
            b.diameter_mm,
            10.0,
            1000.0,
            "10 to 1000 mm",
        )?;
        self.check(
            "main_bearings.width_mm",
            b.width_mm,
            2.0,
            1000.0,
            "2 to 1000 mm",
        )?;
        self.check(
            "main_bearings.clearance_um",
            b.clearance_um,
            1.0,
            0.05 * b.diameter_mm * 1e3,
            "1 µm to 5 % of the diameter (c ≪ R)",
        )?;
        for (f, v) in [
            ("main_bearings.rq_journal_um", b.rq_journal_um),
            ("main_bearings.rq_shell_um", b.rq_shell_um),
        ] {
            self.check(f, v, 0.0, 0.25 * b.clearance_um, "0 to a quarter clearance")?;
        }
        self.check(
            "main_bearings.supply_groove_width_deg",
            b.supply_groove_width_deg,
            0.1,
            179.0,
            "0.1 to 179 degrees",
        )?;
        self.check(
            "main_bearings.supply_groove_center_deg",
            b.supply_groove_center_deg,
            -360.0,
            360.0,
            "-360 to 360 degrees",
        )?;
        for (f, v) in [
            ("main_bearings.e_journal_gpa", b.e_journal_gpa),
            ("main_bearings.e_shell_gpa", b.e_shell_gpa),
        ] {
            self.check(f, v, 1.0, 1000.0, "1 to 1000 GPa")?;
        }
        for (f, v) in [
            ("main_bearings.nu_journal", b.nu_journal),
            ("main_bearings.nu_shell", b.nu_shell),
        ] {
            self.check(f, v, 0.0, 0.499, "0 to 0.499")?;
        }
        if let Some(t) = b.elastic_layer_mm {
            self.check(
                "main_bearings.elastic_layer_mm",
                t,
                0.01,
                20.0,
                "0.01 to 20 mm",
            )?;
        }
        match (b.edge_relief_um, b.edge_relief_width_mm) {
            (None, None) => {}
            (Some(d), Some(w)) => {
                self.check(
                    "main_bearings.edge_relief_um",
                    d,
                    0.0,
                    b.clearance_um.max(50.0),
                    "0 µm to the clearance (or 50 µm)",
                )?;
                self.check(
                    "main_bearings.edge_relief_width_mm",
                    w,
                    0.0,
                    0.25 * b.width_mm,
                    "0 mm to a quarter of the bearing width",
                )?;
            }
            (Some(_), None) => {
                return Err(self.invalid(
                    "main_bearings.edge_relief_width_mm",
                    "(missing)",
                    "given with edge_relief_um",
                ))
            }
            (None, Some(_)) => {
                return Err(self.invalid(
                    "main_bearings.edge_relief_um",
                    "(missing)",
                    "given with edge_relief_width_mm",
                ))
            }
        }
        if !matches!(b.asperity_model.as_str(), "exact" | "paper_fit") {
            return Err(self.invalid(
                "main_bearings.asperity_model",
                &b.asperity_model,
                "exact, paper_fit",
            ));
        }
        for (i, o) in b.overrides.iter().enumerate() {
            if !(1..=nb).contains(&o.bearing) {
                return Err(self.invalid(
                    format!("main_bearings.override[{i}].bearing"),
                    o.bearing,
                    &format!("1 to {nb}"),
                ));
            }
            for (f, v, lo, hi) in [
                ("diameter_mm", o.diameter_mm, 10.0, 1000.0),
                ("width_mm", o.width_mm, 2.0, 1000.0),
                ("clearance_um", o.clearance_um, 1.0, 5000.0),
            ] {
                if let Some(v) = v {
                    self.check(
                        &format!("main_bearings.override[{i}].{f}"),
                        v,
                        lo,
                        hi,
                        &format!("{lo} to {hi}"),
                    )?;
                }
            }
        }
        if self.cases.is_empty() {
            return Err(self.invalid("case", "none", "at least one [[case]]"));
        }
        let db = database();
        for (i, c) in self.cases.iter().enumerate() {
            db.get(&c.oil)
                .map_err(|err| self.invalid(format!("case[{i}].oil"), &c.oil, &err.to_string()))?;
            c.viscosity_model.parse::<ViscosityModel>().map_err(|_| {
                self.invalid(
                    format!("case[{i}].viscosity_model"),
                    &c.viscosity_model,
                    "t, tp, tps",
                )
            })?;
            if self.cases[..i].iter().any(|o| o.name == c.name) {
                return Err(self.invalid(format!("case[{i}].name"), &c.name, "unique names"));
            }
        }
        let n = &self.numerics;
        parse_grid(&n.grid).map_err(|a| self.invalid("numerics.grid", &n.grid, &a))?;
        if !(n.step_deg > 0.0
            && n.step_deg <= 10.0
            && ((720.0 / n.step_deg).round() * n.step_deg - 720.0).abs() < 1e-9)
        {
            return Err(self.invalid(
                "numerics.step_deg",
                n.step_deg,
                "(0, 10] degrees dividing 720",
            ));
        }
        if !(1..=100).contains(&n.max_cycles) {
            return Err(self.invalid("numerics.max_cycles", n.max_cycles, "1 to 100"));
        }
        self.check(
            "numerics.periodicity",
            n.periodicity,
            1e-9,
            0.5,
            "1e-9 to 0.5",
        )?;
        if self.conditions.is_empty() {
            return Err(self.invalid("condition", "none", "at least one [[condition]]"));
        }
        for (i, c) in self.conditions.iter().enumerate() {
            let f = |name: &str| format!("condition[{i}].{name}");
            self.check(
                &f("speed_rpm"),
                c.speed_rpm,
                100.0,
                10000.0,
                "100 to 10000 rpm",
            )?;
            self.check(
                &f("supply_pressure_bar"),
                c.supply_pressure_bar,
                0.0,
                100.0,
                "0 to 100 bar",
            )?;
            self.check(
                &f("oil_temperature_c"),
                c.oil_temperature_c,
                -30.0,
                200.0,
                "-30 to 200 °C",
            )?;
            self.check(
                &f("temperature_rise_c"),
                c.temperature_rise_c,
                0.0,
                100.0,
                "0 to 100 K",
            )?;
            self.check(
                &f("time_share_pct"),
                c.time_share_pct,
                0.0,
                100.0,
                "0 to 100 %",
            )?;
            if let Some(m) = c.manifold_pressure_bar {
                self.check(
                    &f("manifold_pressure_bar"),
                    m,
                    0.3,
                    10.0,
                    "0.3 to 10 bar (absolute)",
                )?;
            }
            match (&c.pressure_trace, c.peak_pressure_mpa, c.imep_mpa) {
                (Some(_), None, None) => {}
                (None, Some(p), imep) => {
                    self.check(&f("peak_pressure_mpa"), p, 1.0, 60.0, "1 to 60 MPa")?;
                    if let Some(m) = imep {
                        self.check(&f("imep_mpa"), m, 0.05, 10.0, "0.05 to 10 MPa")?;
                    }
                }
                _ => {
                    return Err(self.invalid(
                        f("pressure_trace"),
                        "",
                        "either pressure_trace, or peak_pressure_mpa (with optional imep_mpa)",
                    ))
                }
            }
            if self.conditions[..i].iter().any(|o| o.name == c.name) {
                return Err(self.invalid(f("name"), &c.name, "unique names"));
            }
        }
        if let Some(o) = &self.optimize {
            o.validate(self)?;
        }
        if let Some(s) = &self.sweep {
            s.validate(self)?;
        }
        let share: f64 = self.conditions.iter().map(|c| c.time_share_pct).sum();
        if share > 0.0 && (share - 100.0).abs() > 0.5 {
            return Err(self.invalid(
                "condition[*].time_share_pct",
                format!("sum {share:.2}"),
                "shares summing to 100 % (±0.5), or all zero",
            ));
        }
        self.validate_crankshaft()?;
        Ok(())
    }

    /// Number of main bearings (cylinders + 1).
    pub fn bearings(&self) -> usize {
        self.engine.firing_order.len() + 1
    }

    /// The engine in SI.
    pub fn engine(&self) -> Engine {
        let e = &self.engine;
        Engine {
            bore_m: e.bore_mm * 1e-3,
            stroke_m: e.stroke_mm * 1e-3,
            conrod_m: e.conrod_mm * 1e-3,
            reciprocating_mass_kg: e.reciprocating_mass_kg,
            rotating_mass_kg: e.rotating_mass_kg,
            firing_order: e.firing_order.clone(),
        }
    }

    /// The grid of the numerics.
    pub fn grid(&self) -> Grid {
        parse_grid(&self.numerics.grid).expect("validated")
    }

    /// Condition by name.
    pub fn condition(&self, name: &str) -> Result<&Condition, StudyError> {
        self.conditions
            .iter()
            .find(|c| c.name == name)
            .ok_or_else(|| {
                let names: Vec<&str> = self.conditions.iter().map(|c| c.name.as_str()).collect();
                self.invalid("--condition", name, &names.join(", "))
            })
    }

    /// The cylinder pressure trace of a condition (synthetic, or read from its CSV).
    pub fn pressure_trace(&self, c: &Condition) -> Result<PressureTrace, StudyError> {
        let engine = self.engine();
        if let Some(p) = &c.pressure_trace {
            let path = self.study_path(p);
            return PressureTrace::from_csv(&path).map_err(|e| StudyError::Invalid {
                path: self.origin.display().to_string(),
                field: format!("condition `{}`.pressure_trace", c.name),
                value: path.display().to_string(),
                allowed: e.to_string(),
            });
        }
        let peak = c.peak_pressure_mpa.expect("validated") * 1e6;
        // The calibration integrates the closed cycle 61 times (2441 with an IMEP target), and
        // a study asks for each condition's trace once per simulation (the optimizer: once per
        // design): a fifth of an exploration's time went here (perf, session 17). It is a pure
        // function of these inputs, so calibrated traces are kept for the process.
        static CALIBRATED: std::sync::OnceLock<
            std::sync::Mutex<std::collections::HashMap<String, PressureTrace>>,
        > = std::sync::OnceLock::new();
        let key = format!(
            "{engine:?}|{peak:?}|{:?}|{:?}",
            c.imep_mpa, c.manifold_pressure_bar
        );
        let memo = CALIBRATED.get_or_init(Default::default);
        if let Some(t) = memo.lock().ok().and_then(|m| m.get(&key).cloned()) {
            return Ok(t);
        }
        let mut base = SyntheticPressure::default();
        if let Some(m) = c.manifold_pressure_bar {
            base.manifold_pa = m * 1e5;
        }
        let synth = match c.imep_mpa {
            Some(imep) => base.calibrated_to(&engine, peak, imep * 1e6),
            None => base.calibrated(&engine, peak),
        }
        .map_err(|e| {
            self.invalid(
                format!("condition `{}`.peak_pressure_mpa / imep_mpa", c.name),
                format!("{peak:.3e} Pa"),
                &e.to_string(),
            )
        })?;
        let trace = synth.trace(&engine, 0.5);
        if let Ok(mut m) = memo.lock() {
            m.insert(key, trace.clone());
        }
        Ok(trace)
    }

    /// Oil of a case (the design's oil when it overrides).
    pub fn oil(&self, case: &OilCase, design: &DesignOverrides) -> Oil {
        design
            .oil
            .clone()
            .unwrap_or_else(|| database().get(&case.oil).expect("validated").clone())
    }

    /// The film problem of main bearing `bearing` (1-based) at a condition and oil case, with
    /// the film at the condition's given temperature (supply + `temperature_rise_c`).
    pub fn bearing_problem(
        &self,
        bearing: usize,
        condition: &Condition,
        case: &OilCase,
        design: &DesignOverrides,
        grid: Grid,
    ) -> FilmProblem {
        let t = condition.oil_temperature_c + condition.temperature_rise_c;
        self.bearing_problem_at(bearing, condition, case, design, grid, t)
    }

    /// [`Study::bearing_problem`] with the film at `film_temperature_c` (°C).
    pub fn bearing_problem_at(
        &self,
        bearing: usize,
        condition: &Condition,
        case: &OilCase,
        design: &DesignOverrides,
        grid: Grid,
        film_temperature_c: f64,
    ) -> FilmProblem {
        let b = &self.main_bearings;
        let o = b.overrides.iter().find(|o| o.bearing == bearing);
        let d = o.and_then(|o| o.diameter_mm).unwrap_or(b.diameter_mm) * 1e-3;
        let w = o.and_then(|o| o.width_mm).unwrap_or(b.width_mm) * 1e-3;
        let c = design
            .bearing_clearance_m
            .iter()
            .find(|(n, _)| *n == bearing)
            .map(|&(_, c)| c)
            .or(design.clearance_m)
            .unwrap_or(o.and_then(|o| o.clearance_um).unwrap_or(b.clearance_um) * 1e-6);
        let rj = design.journal_rq_m.unwrap_or(b.rq_journal_um * 1e-6);
        let rs = design.shell_rq_m.unwrap_or(b.rq_shell_um * 1e-6);
        let roughness = match design.sigma_m {
            Some(sigma) => {
                let s0 = rj.hypot(rs);
                let k = if s0 > 0.0 { sigma / s0 } else { 0.0 };
                if s0 > 0.0 {
                    Roughness {
                        rq_journal_m: rj * k,
                        rq_shell_m: rs * k,
                        gamma: 1.0,
                    }
                } else {
                    Roughness::composite(sigma)
                }
            }
            None => Roughness {
                rq_journal_m: rj,
                rq_shell_m: rs,
                gamma: 1.0,
            },
        };
        let model: ViscosityModel = case.viscosity_model.parse().expect("validated");
        let viscosity: FilmViscosity = self
            .oil(case, design)
            .film_viscosity(model, film_temperature_c);
        let asperity = if b.asperity_model == "paper_fit" {
            AsperityModel::PaperFit
        } else {
            AsperityModel::Exact
        };
        FilmProblem {
            geometry: BearingGeometry {
                radius_m: 0.5 * d,
                length_m: w,
                clearance_m: c,
                edge_relief: match (b.edge_relief_um, b.edge_relief_width_mm) {
                    (Some(depth), Some(width)) => EdgeRelief {
                        depth_m: depth * 1e-6,
                        width_m: width * 1e-3,
                    },
                    _ => EdgeRelief::NONE,
                },
            },
            grid,
            supply: vec![Supply {
                feature: SupplyFeature::AxialGroove {
                    center_rad: design
                        .groove_center_deg
                        .unwrap_or(b.supply_groove_center_deg)
                        .to_radians(),
                    width_rad: design
                        .groove_width_deg
                        .unwrap_or(b.supply_groove_width_deg)
                        .to_radians(),
                },
                pressure_pa: condition.supply_pressure_bar * 1e5,
            }],
            roughness,
            contact: Contact::new(
                asperity,
                effective_modulus_pa(
                    b.e_journal_gpa * 1e9,
                    b.nu_journal,
                    b.e_shell_gpa * 1e9,
                    b.nu_shell,
                ),
            ),
            viscosity,
            speed_rad_s: condition.speed_rpm * PI / 30.0,
            compliance: b.elastic_layer_mm.map(|t| LayerCompliance {
                thickness_m: t * 1e-3,
                youngs_modulus_pa: b.e_shell_gpa * 1e9,
                poisson_ratio: b.nu_shell,
            }),
            fe_compliance: o
                .and_then(|o| o.fe_compliance.clone())
                .or_else(|| b.fe_compliance.clone()),
        }
    }
}

/// Parses `AXIALxCIRCUMFERENTIAL` (e.g. `24x240`); the error says what is allowed.
pub fn parse_grid(s: &str) -> Result<Grid, String> {
    let allowed = "AXIALxCIRCUMFERENTIAL with 4 <= axial <= 400 and 16 <= circumferential <= 4000 cells, e.g. 24x240".to_string();
    let (a, c) = s.split_once(['x', 'X']).ok_or_else(|| allowed.clone())?;
    let (a, c): (usize, usize) = (
        a.trim().parse().map_err(|_| allowed.clone())?,
        c.trim().parse().map_err(|_| allowed.clone())?,
    );
    if !(4..=400).contains(&a) || !(16..=4000).contains(&c) {
        return Err(allowed);
    }
    Ok(Grid {
        n_axial: a,
        n_circ: c,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn default_study() -> Study {
        Study::parse(
            DEFAULT_ENGINE_STUDY,
            Path::new("studies/default-engine.toml"),
        )
        .unwrap()
    }

    #[test]
    fn default_study_loads_with_the_papers_conditions() {
        let s = default_study();
        let names: Vec<&str> = s.conditions.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(
            names,
            ["600rpm", "1000rpm", "1400rpm", "1900rpm", "2150rpm"]
        );
        assert_eq!(s.bearings(), 7);
        let share: f64 = s.conditions.iter().map(|c| c.time_share_pct).sum();
        assert!((share - 100.0).abs() < 0.01);
    }

    #[test]
    fn paper_study_and_default_optimization_study_load() {
        let p = Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/studies/paper-15w40-vs-0w20.toml"
        ));
        let s = Study::load(p).unwrap();
        let cases: Vec<&str> = s.cases.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(cases, ["15w40_t", "0w20_t", "0w20_tps"]);
        assert_eq!(s.conditions.len(), 5);
        let d = Study::parse(&default_optimization_study(), Path::new("default")).unwrap();
        assert_eq!(d.name, "default");
        let opt = d.optimize.as_ref().unwrap();
        assert_eq!(opt.variables.len(), 3);
        // The grade variable's bounds are filled in: its choice indices.
        assert_eq!((opt.variables[0].lower, opt.variables[0].upper), (0.0, 4.0));
        // The coupled study's design section appended to the default engine, as the README
        // puts them together: friction against the wear proxy, the film limit an overlap.
        let text = format!(
            "{DEFAULT_ENGINE_STUDY}{}",
            include_str!("../../studies/coupled-wear-optimize.toml")
        );
        let c = Study::parse(&text, Path::new("coupled-wear.toml")).unwrap();
        let opt = c.optimize.as_ref().unwrap();
        assert_eq!(
            opt.second_objective,
            design::SecondObjective::AsperityEnergy
        );
        assert!(opt.min_h_min_um < 0.0 && opt.max_asperity_energy_kj_per_h.is_some());
    }

    #[test]
    fn out_of_range_field_is_named_with_the_file_and_range() {
        let text = DEFAULT_ENGINE_STUDY.replace("clearance_um = 55.0", "clearance_um = -3.0");
        let e = Study::parse(&text, Path::new("x.toml"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("x.toml") && e.contains("main_bearings.clearance_um"),
            "{e}"
        );
        let text =
            DEFAULT_ENGINE_STUDY.replace("name = \"1900rpm\"", "name = \"1900rpm\"\nspeedrpm = 3");
        let e = Study::parse(&text, Path::new("x.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("speedrpm"), "{e}");
    }

    #[test]
    fn elastic_layer_sets_the_shell_compliance_and_is_range_checked() {
        // Absent in the default study: rigid shells.
        let s = default_study();
        let c = s.condition("1900rpm").unwrap();
        let p = s.bearing_problem(1, c, &s.cases[0], &DesignOverrides::default(), s.grid());
        assert!(p.compliance.is_none());
        let text = DEFAULT_ENGINE_STUDY
            .replace("nu_shell = 0.33", "nu_shell = 0.33\nelastic_layer_mm = 3.0");
        let s = Study::parse(&text, Path::new("x.toml")).unwrap();
        let c = s.condition("1900rpm").unwrap();
        let p = s.bearing_problem(1, c, &s.cases[0], &DesignOverrides::default(), s.grid());
        let l = p.compliance.unwrap();
        assert_eq!(
            (l.thickness_m, l.youngs_modulus_pa, l.poisson_ratio),
            (3e-3, 90e9, 0.33)
        );
        let text = DEFAULT_ENGINE_STUDY.replace(
            "nu_shell = 0.33",
            "nu_shell = 0.33\nelastic_layer_mm = 50.0",
        );
        let e = Study::parse(&text, Path::new("x.toml"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("x.toml") && e.contains("main_bearings.elastic_layer_mm"),
            "{e}"
        );
    }

    #[test]
    fn edge_relief_reaches_the_films_and_needs_depth_and_width() {
        let s = default_study();
        let c = s.condition("1900rpm").unwrap();
        let p = s.bearing_problem(1, c, &s.cases[0], &DesignOverrides::default(), s.grid());
        assert!(!p.geometry.edge_relief.is_active());
        let with = |keys: &str| {
            DEFAULT_ENGINE_STUDY.replace("nu_shell = 0.33", &format!("nu_shell = 0.33\n{keys}"))
        };
        let s = Study::parse(
            &with("edge_relief_um = 8.0\nedge_relief_width_mm = 4.0"),
            Path::new("x.toml"),
        )
        .unwrap();
        let c = s.condition("1900rpm").unwrap();
        for bearing in [1, 7] {
            let p = s.bearing_problem(
                bearing,
                c,
                &s.cases[0],
                &DesignOverrides::default(),
                s.grid(),
            );
            assert_eq!(
                p.geometry.edge_relief,
                EdgeRelief {
                    depth_m: 8e-6,
                    width_m: 4e-3
                }
            );
        }
        for (keys, field) in [
            ("edge_relief_um = 8.0", "main_bearings.edge_relief_width_mm"),
            ("edge_relief_width_mm = 4.0", "main_bearings.edge_relief_um"),
            (
                "edge_relief_um = 8.0\nedge_relief_width_mm = 30.0",
                "main_bearings.edge_relief_width_mm",
            ),
            (
                "edge_relief_um = -1.0\nedge_relief_width_mm = 3.0",
                "main_bearings.edge_relief_um",
            ),
        ] {
            let e = Study::parse(&with(keys), Path::new("x.toml"))
                .unwrap_err()
                .to_string();
            assert!(e.contains("x.toml") && e.contains(field), "{keys}: {e}");
        }
    }

    /// The shared FE compliance reaches every bearing, an override's own matrix its bearing
    /// only (paths relative to the study file); the model key follows the files' contents.
    #[test]
    fn fe_compliance_is_shared_or_per_bearing_and_keyed_by_content() {
        let dir = std::env::temp_dir().join(format!("lubeopt-study-fe-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("n.csv"), "theta_deg,z_mm\n0,0\n120,0\n240,0\n").unwrap();
        std::fs::write(dir.join("shared.csv"), "1,0,0\n0,1,0\n0,0,1\n").unwrap();
        std::fs::write(dir.join("end.csv"), "2,0,0\n0,2,0\n0,0,2\n").unwrap();
        let text = default_optimization_study().replacen(
            "\n[main_bearings]\n",
            "\n[main_bearings]\nfe_compliance_nodes = \"n.csv\"\nfe_compliance_matrix_um_per_kn = \"shared.csv\"\n",
            1,
        ) + "\n[[main_bearings.override]]\nbearing = 1\nfe_compliance_nodes = \"n.csv\"\nfe_compliance_matrix_um_per_kn = \"end.csv\"\n";
        let path = dir.join("s.toml");
        let s = Study::parse(&text, &path).unwrap();
        let c = s.condition("1900rpm").unwrap();
        let fe = |b: usize| {
            s.bearing_problem(b, c, &s.cases[0], &DesignOverrides::default(), s.grid())
                .fe_compliance
                .unwrap()
        };
        assert_eq!(fe(2), fe(7));
        assert_ne!(fe(1), fe(2));
        let (f1, f2) = (fe(1), fe(2));
        assert_eq!(
            f1.condense(&[crate::elastic::Patch {
                theta_rad: 0.0,
                z_m: 0.0,
                area_m2: 1.0
            }])
            .mean_self_compliance_m_per_pa(),
            2.0 * f2
                .condense(&[crate::elastic::Patch {
                    theta_rad: 0.0,
                    z_m: 0.0,
                    area_m2: 1.0
                }])
                .mean_self_compliance_m_per_pa()
        );
        let key = s.model_key(s.optimize.as_ref().unwrap());
        std::fs::write(dir.join("end.csv"), "3,0,0\n0,3,0\n0,0,3\n").unwrap();
        let s2 = Study::parse(&text, &path).unwrap();
        assert_ne!(
            key,
            s2.model_key(s2.optimize.as_ref().unwrap()),
            "an edited matrix must change the key"
        );
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn bearing_problem_is_si_and_design_overrides_apply() {
        let s = default_study();
        let c = s.condition("1900rpm").unwrap();
        let p = s.bearing_problem(1, c, &s.cases[0], &DesignOverrides::default(), s.grid());
        assert!((p.geometry.clearance_m - 55e-6).abs() < 1e-12);
        assert!((p.speed_rad_s - 1900.0 * PI / 30.0).abs() < 1e-9);
        let d = DesignOverrides {
            clearance_m: Some(40e-6),
            sigma_m: Some(0.3e-6),
            ..Default::default()
        };
        let p = s.bearing_problem(1, c, &s.cases[0], &d, s.grid());
        assert!((p.geometry.clearance_m - 40e-6).abs() < 1e-15);
        assert!((p.roughness.sigma_m() - 0.3e-6).abs() < 1e-15);
        // A single bearing's clearance wins over the all-bearing one, only at that bearing;
        // journal and shell Rq give σ = √(Rq_j² + Rq_s²).
        let d = DesignOverrides {
            clearance_m: Some(40e-6),
            bearing_clearance_m: vec![(6, 60e-6)],
            journal_rq_m: Some(0.3e-6),
            shell_rq_m: Some(0.4e-6),
            ..Default::default()
        };
        let p6 = s.bearing_problem(6, c, &s.cases[0], &d, s.grid());
        let p5 = s.bearing_problem(5, c, &s.cases[0], &d, s.grid());
        assert!((p6.geometry.clearance_m - 60e-6).abs() < 1e-15);
        assert!((p5.geometry.clearance_m - 40e-6).abs() < 1e-15);
        assert!((p5.roughness.sigma_m() - 0.5e-6).abs() < 1e-15);
    }

    #[test]
    fn the_model_key_follows_what_decides_an_evaluation_and_nothing_else() {
        let text = default_optimization_study();
        let key = |t: &str| {
            let s = Study::parse(t, Path::new("default")).unwrap();
            s.model_key(s.optimize.as_ref().unwrap())
        };
        let base = key(&text);
        assert_eq!(base.len(), 8);
        assert_eq!(base, key(&text), "deterministic");
        // Search settings and confirmation count decide which designs run, not their figures.
        let renamed = text
            .replace("population = 24", "population = 10")
            .replace("generations = 3", "generations = 1")
            .replace("confirm = 24", "confirm = 2");
        assert_ne!(renamed, text, "the replacements apply");
        assert_eq!(key(&renamed), base);
        // Engine data, a condition, the bearings, a limit, a grade list: new key.
        for (from, to) in [
            ("clearance_um = 55.0", "clearance_um = 56.0"),
            ("peak_pressure_mpa = 25.0", "peak_pressure_mpa = 24.0"),
            (
                "supply_groove_width_deg = 5.0",
                "supply_groove_width_deg = 6.0",
            ),
            ("\"0W-16\", ", ""),
        ] {
            let changed = text.replacen(from, to, 1);
            assert_ne!(changed, text, "{from} is in the default study");
            assert_ne!(key(&changed), base, "{from} -> {to} keeps the key");
        }
        let limit = {
            let mut s = Study::parse(&text, Path::new("default")).unwrap();
            let mut o = s.optimize.take().unwrap();
            o.min_h_min_um += 0.1;
            s.model_key(&o)
        };
        assert_ne!(limit, base);
    }
}
