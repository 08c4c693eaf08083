//! Trade-off sweeps (`lubeopt sweep`, `lubeopt merge`): the study file's `[sweep]` section, a
//! design of experiments over a subset of the `[optimize]` design variables; the evaluation of
//! its designs in parallel (rayon) through the resumable evaluation archive, whole or one shard
//! `k/n` of it; the merging of shard archives; and the designer's outputs, `sweep.csv` and the
//! maps `sweep_maps.svg`.
//!
//! This module owns the sweep's settings, design list, archive layout and files. It must not
//! know the film solver or the optimizers: a design is simulated by
//! [`StudyProblem::simulate`], designs come from [`crate::optimize::doe`], and storage,
//! resume, sharding and merging are [`crate::optimize::archive`]'s.
//!
//! # Settings
//! The sweep reuses the `[optimize]` section's case, variables (bounds), limits and exploration
//! fidelity (grid, step, cycles); every one of them may be overridden in `[sweep]`. Designs are
//! a full factorial (`levels`, one count per swept variable or one for all; last variable
//! fastest) or a seeded maximin Latin hypercube (`samples`, `seed`, `tries`). Variables not
//! swept are held at the midpoint of their bounds or at their `fixed` value. At most
//! [`MAX_DESIGNS`] designs.
//!
//! # Archive
//! One row per design (the archive's format and identity rules), with the five responses in the
//! archive's objective columns ([`RESPONSES`], the sweep optimizes nothing) and no margin
//! columns: feasibility is judged from the responses and the limits when `sweep.csv` is
//! written, so changing a limit needs no new simulation. The fidelity label
//! ([`SweepPlan::fidelity`]) names the grid, step, cycles and oil case, everything of the
//! settings that changes a response; it cannot see edits of the engine or the conditions, so
//! an archive belongs to one study. The unsharded archive is `evaluations.csv`, shard `k` of
//! `n` writes `evaluations.shard-k-of-n.csv` (shards on one shared disk never share a file).
//! The sweep's folder is `results/<study>/sweep/` by default, so that its archive (another
//! layout) never meets `lubeopt optimize`'s `results/<study>/evaluations.csv`.

use super::design::{OptimizeSpec, StudyProblem};
use super::{Study, StudyError};
use crate::optimize::archive::{
    canonical_design, design_id, merge, shard_indices, Archive, ArchiveLayout, ArchiveWarning,
    Archived, MergeReport,
};
use crate::optimize::doe::{full_factorial, latin_hypercube};
use crate::optimize::{Bounds, Evaluation, OptimizeError, Problem, Status};
use crate::output::{plot_error, register_font, OutputError, StagedOutput};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// Most designs of one sweep.
pub const MAX_DESIGNS: usize = 100_000;

/// Response columns of the sweep archive (its "objective" columns), in this order.
pub const RESPONSES: [&str; 5] = [
    "friction_power_w",
    "hydraulic_power_w",
    "asperity_power_w",
    "min_h_min_um",
    "max_p_max_mpa",
];

/// The unsharded archive's file name.
pub const ARCHIVE: &str = "evaluations.csv";

/// Level counts of a full factorial: one for every swept variable, or one per variable.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(untagged, expecting = "an integer or an array of integers")]
pub enum Levels {
    /// The same count for every swept variable.
    All(i64),
    /// One count per swept variable, in the order of `variables`.
    Each(Vec<i64>),
}

/// The `[sweep]` section of a study file (all fields optional but `method`; absent ones take
/// `[optimize]`'s value or the default said).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// `full_factorial` or `latin_hypercube`.
    pub method: String,
    /// Full factorial: levels per swept variable, each 1 to 1000 (1 = the midpoint).
    pub levels: Option<Levels>,
    /// Latin hypercube: number of designs, 1 to [`MAX_DESIGNS`].
    pub samples: Option<i64>,
    /// Latin hypercube: seed (default `[optimize].seed`).
    pub seed: Option<u64>,
    /// Latin hypercube: candidate hypercubes, the maximin one is kept, 1 to 1000 (default 20).
    pub tries: Option<i64>,
    /// Swept variables, names of `[optimize]` variables (default: all of them).
    pub variables: Option<Vec<String>>,
    /// Values of variables that are not swept, in their unit (default: midpoint of bounds).
    #[serde(default)]
    pub fixed: BTreeMap<String, f64>,
    /// Bounds replacing `[optimize]`'s, `name = [lower, upper]` in the variable's unit.
    #[serde(default)]
    pub bounds: BTreeMap<String, [f64; 2]>,
    /// The two variables of the maps (x, y), swept ones (default: the first two swept).
    pub map: Option<Vec<String>>,
    /// Oil case (default `[optimize].case`).
    pub case: Option<String>,
    /// Feasibility limit on the worst minimum film, µm (default `[optimize]`'s).
    pub min_h_min_um: Option<f64>,
    /// Feasibility limit on the peak film pressure, MPa (default `[optimize]`'s).
    pub max_p_max_mpa: Option<f64>,
    /// Grid (default `[optimize].grid`).
    pub grid: Option<String>,
    /// Crank-angle step, degrees (default `[optimize].step_deg`).
    pub step_deg: Option<f64>,
    /// Cycles per bearing (default `[optimize].max_cycles`).
    pub max_cycles: Option<usize>,
}

const DEFAULT_TRIES: usize = 20;

fn invalid(
    study: &Study,
    field: impl Into<String>,
    value: impl ToString,
    allowed: &str,
) -> StudyError {
    StudyError::Invalid {
        path: study.origin.display().to_string(),
        field: field.into(),
        value: value.to_string(),
        allowed: allowed.into(),
    }
}

impl SweepSpec {
    /// The `[optimize]` design space with this section's overrides applied.
    fn space(&self, opt: &OptimizeSpec) -> OptimizeSpec {
        fn set<T: Clone>(value: &mut T, given: &Option<T>) {
            if let Some(g) = given {
                value.clone_from(g);
            }
        }
        let mut s = opt.clone();
        set(&mut s.case, &self.case);
        set(&mut s.min_h_min_um, &self.min_h_min_um);
        set(&mut s.max_p_max_mpa, &self.max_p_max_mpa);
        set(&mut s.grid, &self.grid);
        set(&mut s.step_deg, &self.step_deg);
        set(&mut s.max_cycles, &self.max_cycles);
        for v in &mut s.variables {
            if let Some([lo, hi]) = self.bounds.get(&v.name) {
                (v.lower, v.upper) = (*lo, *hi);
            }
        }
        s
    }

    /// An `[optimize]` error about a value this section overrides, renamed to the `sweep.` field.
    fn rename(&self, e: StudyError, space: &OptimizeSpec) -> StudyError {
        let StudyError::Invalid {
            path,
            field,
            value,
            allowed,
        } = e
        else {
            return e;
        };
        let overridden = [
            ("optimize.case", self.case.is_some()),
            ("optimize.min_h_min_um", self.min_h_min_um.is_some()),
            ("optimize.max_p_max_mpa", self.max_p_max_mpa.is_some()),
            ("optimize.grid", self.grid.is_some()),
            ("optimize.step_deg", self.step_deg.is_some()),
            ("optimize.max_cycles", self.max_cycles.is_some()),
        ];
        let mut field = match overridden.iter().find(|(f, on)| *on && field == *f) {
            Some((f, _)) => f.replace("optimize.", "sweep."),
            None => field,
        };
        for (i, v) in space.variables.iter().enumerate() {
            if field.starts_with(&format!("optimize.variable[{i}] "))
                && self.bounds.contains_key(&v.name)
            {
                field = format!("sweep.bounds.{}", v.name);
            }
        }
        StudyError::Invalid {
            path,
            field,
            value,
            allowed,
        }
    }

    /// Checks the section against its study: every field's range, the variable names against
    /// `[optimize]`, the design count.
    pub fn validate(&self, study: &Study) -> Result<(), StudyError> {
        let Some(opt) = &study.optimize else {
            return Err(invalid(
                study,
                "sweep",
                "a [sweep] without [optimize]",
                "a [sweep] together with the [optimize] design space (case, variables, limits)",
            ));
        };
        let names: Vec<&str> = opt.variables.iter().map(|v| v.name.as_str()).collect();
        let allowed_names = format!("a variable of [optimize]: {}", names.join(", "));
        for name in self.bounds.keys() {
            if !names.contains(&name.as_str()) {
                return Err(invalid(
                    study,
                    format!("sweep.bounds.{name}"),
                    name,
                    &allowed_names,
                ));
            }
        }
        let space = self.space(opt);
        space.validate(study).map_err(|e| self.rename(e, &space))?;
        let swept = self.swept_indices(study, opt)?;
        for (name, &v) in &self.fixed {
            let Some(i) = names.iter().position(|n| n == name) else {
                return Err(invalid(
                    study,
                    format!("sweep.fixed.{name}"),
                    v,
                    &allowed_names,
                ));
            };
            if swept.contains(&i) {
                return Err(invalid(
                    study,
                    format!("sweep.fixed.{name}"),
                    v,
                    "only variables that are not swept (remove it from sweep.variables)",
                ));
            }
            let b = &space.variables[i];
            if !(v.is_finite() && v >= b.lower && v <= b.upper) {
                return Err(invalid(
                    study,
                    format!("sweep.fixed.{name}"),
                    v,
                    &format!("{} to {} (the variable's bounds)", b.lower, b.upper),
                ));
            }
        }
        let count = match self.method.as_str() {
            "full_factorial" => {
                if let Some(s) = self.samples {
                    return Err(invalid(
                        study,
                        "sweep.samples",
                        s,
                        "only with method = \"latin_hypercube\"",
                    ));
                }
                self.levels(study, swept.len())?
                    .iter()
                    .try_fold(1usize, |acc, &l| acc.checked_mul(l))
                    .unwrap_or(usize::MAX)
            }
            "latin_hypercube" => {
                if self.levels.is_some() {
                    return Err(invalid(
                        study,
                        "sweep.levels",
                        "given",
                        "only with method = \"full_factorial\"",
                    ));
                }
                self.tries(study)?;
                match self.samples {
                    Some(n) if n >= 1 && n as u64 <= MAX_DESIGNS as u64 => n as usize,
                    Some(n) => {
                        return Err(invalid(
                            study,
                            "sweep.samples",
                            n,
                            &format!("1 to {MAX_DESIGNS}"),
                        ))
                    }
                    None => {
                        return Err(invalid(
                            study,
                            "sweep.samples",
                            "missing",
                            &format!(
                                "1 to {MAX_DESIGNS} designs with method = \"latin_hypercube\""
                            ),
                        ))
                    }
                }
            }
            other => {
                return Err(invalid(
                    study,
                    "sweep.method",
                    other,
                    "full_factorial, latin_hypercube",
                ));
            }
        };
        if count > MAX_DESIGNS {
            return Err(invalid(
                study,
                "sweep.levels",
                format!("{count} designs"),
                &format!("at most {MAX_DESIGNS} designs (the product of the levels)"),
            ));
        }
        self.map_indices(study, opt, &swept)?;
        Ok(())
    }

    /// Indices (into `[optimize]`'s variables) of the swept variables, in `variables` order.
    fn swept_indices(&self, study: &Study, opt: &OptimizeSpec) -> Result<Vec<usize>, StudyError> {
        let names: Vec<&str> = opt.variables.iter().map(|v| v.name.as_str()).collect();
        let Some(list) = &self.variables else {
            return Ok((0..names.len()).collect());
        };
        if list.is_empty() {
            return Err(invalid(
                study,
                "sweep.variables",
                "[]",
                "at least one variable of [optimize]",
            ));
        }
        let mut out = Vec::new();
        for (j, name) in list.iter().enumerate() {
            let i = names.iter().position(|n| n == name).ok_or_else(|| {
                invalid(
                    study,
                    format!("sweep.variables[{j}]"),
                    name,
                    &format!("a variable of [optimize]: {}", names.join(", ")),
                )
            })?;
            if out.contains(&i) {
                return Err(invalid(
                    study,
                    format!("sweep.variables[{j}]"),
                    name,
                    "each variable once",
                ));
            }
            out.push(i);
        }
        Ok(out)
    }

    /// Level counts per swept variable.
    fn levels(&self, study: &Study, n: usize) -> Result<Vec<usize>, StudyError> {
        let check = |field: String, l: i64| {
            if (1..=1000).contains(&l) {
                Ok(l as usize)
            } else {
                Err(invalid(study, field, l, "1 to 1000 levels"))
            }
        };
        match &self.levels {
            None => Err(invalid(
                study,
                "sweep.levels",
                "missing",
                "a count 1 to 1000, or one per swept variable, with method = \"full_factorial\"",
            )),
            Some(Levels::All(l)) => Ok(vec![check("sweep.levels".into(), *l)?; n]),
            Some(Levels::Each(v)) => {
                if v.len() != n {
                    return Err(invalid(
                        study,
                        "sweep.levels",
                        format!("{v:?}"),
                        &format!("one count per swept variable ({n}), or a single count"),
                    ));
                }
                v.iter()
                    .enumerate()
                    .map(|(i, &l)| check(format!("sweep.levels[{i}]"), l))
                    .collect()
            }
        }
    }

    fn tries(&self, study: &Study) -> Result<usize, StudyError> {
        match self.tries {
            None => Ok(DEFAULT_TRIES),
            Some(t) if (1..=1000).contains(&t) => Ok(t as usize),
            Some(t) => Err(invalid(study, "sweep.tries", t, "1 to 1000")),
        }
    }

    /// Indices of the map variables (1 or 2, swept ones).
    fn map_indices(
        &self,
        study: &Study,
        opt: &OptimizeSpec,
        swept: &[usize],
    ) -> Result<Vec<usize>, StudyError> {
        let Some(list) = &self.map else {
            // A grade is a panel row of its own, not a map axis.
            return Ok(swept
                .iter()
                .copied()
                .filter(|&i| opt.variables[i].name != "grade")
                .take(2)
                .collect());
        };
        let swept_names: Vec<&str> = swept
            .iter()
            .map(|&i| opt.variables[i].name.as_str())
            .collect();
        if list.is_empty() || list.len() > 2 {
            return Err(invalid(
                study,
                "sweep.map",
                format!("{list:?}"),
                "one or two swept variables (x, y)",
            ));
        }
        let mut out = Vec::new();
        for (j, name) in list.iter().enumerate() {
            let i = opt
                .variables
                .iter()
                .position(|v| &v.name == name && v.name != "grade")
                .filter(|i| swept.contains(i));
            match i {
                Some(i) if !out.contains(&i) => out.push(i),
                _ => {
                    return Err(invalid(
                        study,
                        format!("sweep.map[{j}]"),
                        name,
                        &format!("a swept variable, each once: {}", swept_names.join(", ")),
                    ))
                }
            }
        }
        Ok(out)
    }
}

/// A checked sweep, ready to run: its effective design space and its designs.
#[derive(Clone, Debug)]
pub struct SweepPlan {
    /// `[optimize]` with the sweep's overrides (case, bounds, limits, fidelity).
    pub space: OptimizeSpec,
    /// Indices of the swept variables in `space.variables`.
    pub swept: Vec<usize>,
    /// Indices of the map variables (x, then y if two).
    pub map: Vec<usize>,
    /// `full_factorial` or `latin_hypercube`.
    pub method: String,
    /// The designs, one value per variable of `space` (units of the variable names), in the
    /// order of the design of experiments.
    pub designs: Vec<Vec<f64>>,
    /// The study's [`Study::model_key`] for `space`.
    pub model_key: String,
}

/// The plan of a study's `[sweep]` (`seed` overrides the Latin hypercube's seed).
pub fn plan(study: &Study, seed: Option<u64>) -> Result<SweepPlan, StudyError> {
    let (Some(spec), Some(opt)) = (&study.sweep, &study.optimize) else {
        return Err(invalid(
            study,
            "sweep",
            "absent",
            "a [sweep] section (method, levels or samples) beside [optimize]",
        ));
    };
    spec.validate(study)?;
    let space = spec.space(opt);
    let swept = spec.swept_indices(study, opt)?;
    let map = spec.map_indices(study, opt, &swept)?;
    // A grade index spans [−½, n − ½] in a Latin hypercube, so that rounding gives every
    // choice the same share (full factorials take each choice below).
    let bounds: Vec<Bounds> = swept
        .iter()
        .map(|&i| {
            let v = &space.variables[i];
            let pad = if spec.method != "full_factorial" && v.choices.is_some() {
                0.5
            } else {
                0.0
            };
            Bounds::new(v.lower - pad, v.upper + pad)
        })
        .collect();
    let doe_err = |e: OptimizeError| invalid(study, "sweep", &spec.method, &e.to_string());
    let points = if spec.method == "full_factorial" {
        let mut levels = spec.levels(study, swept.len())?;
        // A grade takes each of its choices (its bounds are 0 and the last index).
        for (l, &i) in levels.iter_mut().zip(&swept) {
            if let Some(c) = &space.variables[i].choices {
                *l = c.len();
            }
        }
        full_factorial(&bounds, &levels).map_err(doe_err)?
    } else {
        let n = spec.samples.expect("validated") as usize;
        let seed = seed.or(spec.seed).unwrap_or(opt.seed);
        latin_hypercube(&bounds, n, spec.tries(study)?, seed).map_err(doe_err)?
    };
    let base: Vec<f64> = space
        .variables
        .iter()
        .map(|v| {
            spec.fixed
                .get(&v.name)
                .copied()
                .unwrap_or(0.5 * (v.lower + v.upper))
        })
        .collect();
    let grade = space.variables.iter().position(|v| v.name == "grade");
    let designs = points
        .into_iter()
        .map(|p| {
            let mut x = base.clone();
            for (&i, v) in swept.iter().zip(p) {
                x[i] = v;
            }
            // A grade is an index: snapped to the nearest choice.
            if let Some(g) = grade {
                let last = space.variables[g].upper;
                x[g] = x[g].round().clamp(0.0, last);
            }
            x
        })
        .collect();
    Ok(SweepPlan {
        model_key: study.model_key(&space),
        space,
        swept,
        map,
        method: spec.method.clone(),
        designs,
    })
}

impl SweepPlan {
    /// Fidelity label of the archive rows: grid, step, cycles, oil case and model key.
    pub fn fidelity(&self) -> String {
        format!(
            "{}@{}deg/{}cyc/{} #{}",
            self.space.grid,
            self.space.step_deg,
            self.space.max_cycles,
            self.space.case,
            self.model_key
        )
    }

    /// Archive columns: the variables of the space, the [`RESPONSES`], no margins.
    pub fn layout(&self) -> ArchiveLayout {
        ArchiveLayout::new(
            self.space
                .variables
                .iter()
                .map(|v| v.name.clone())
                .collect::<Vec<_>>(),
            RESPONSES.iter().map(|s| s.to_string()).collect::<Vec<_>>(),
            Vec::new(),
        )
    }
}

/// The study seen by the archive: a design's five responses ([`RESPONSES`]), no margins.
pub struct SweepProblem<'a> {
    inner: StudyProblem<'a>,
}

impl<'a> SweepProblem<'a> {
    /// The plan's designs on the study at the plan's exploration fidelity.
    pub fn new(study: &'a Study, plan: &'a SweepPlan) -> Self {
        Self {
            inner: StudyProblem::new(study, &plan.space, plan.space.explore_settings(study)),
        }
    }
}

impl Problem for SweepProblem<'_> {
    fn bounds(&self) -> &[Bounds] {
        self.inner.bounds()
    }
    fn n_objectives(&self) -> usize {
        RESPONSES.len()
    }
    fn n_constraints(&self) -> usize {
        0
    }
    fn evaluate(&self, x: &[f64]) -> Evaluation {
        match self.inner.simulate(x) {
            Ok(f) => Evaluation::ok(
                vec![
                    f.friction_power_w,
                    f.hydraulic_power_w,
                    f.asperity_power_w,
                    f.min_h_min_um,
                    f.max_p_max_mpa,
                ],
                Vec::new(),
            ),
            Err(reason) => Evaluation::failed(reason, RESPONSES.len(), 0),
        }
    }
}

/// Errors of a sweep or a merge (bad input is [`SweepError::is_input`]).
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// The study file.
    #[error(transparent)]
    Study(#[from] StudyError),
    /// A `--shard` that is not `k/n` with 1 <= k <= n.
    #[error("--shard = {value}: allowed K/N with 1 <= K <= N <= 10000, e.g. 1/4")]
    Shard {
        /// What was given.
        value: String,
    },
    /// A folder without shard archives.
    #[error("{dir}: no shard archives evaluations.shard-K-of-N.csv to merge")]
    NoShards {
        /// The folder.
        dir: String,
    },
    /// Reading, writing or merging an archive.
    #[error(transparent)]
    Archive(#[from] OptimizeError),
    /// Writing results.
    #[error(transparent)]
    Output(#[from] OutputError),
}

impl SweepError {
    /// Whether the error is the user's input (study, shard, an archive of another layout or an
    /// unreadable archive) rather than an internal or system failure.
    pub fn is_input(&self) -> bool {
        matches!(
            self,
            Self::Study(_)
                | Self::Shard { .. }
                | Self::NoShards { .. }
                | Self::Archive(OptimizeError::HeaderMismatch { .. } | OptimizeError::Parse { .. })
        )
    }
}

/// Shard `k` of `n` (1-based `k`): designs `i` with `i % n == k − 1`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct Shard {
    /// Total number of shards (first, so that shards sort by `n`, then `k`).
    pub n: usize,
    /// This shard, 1 to `n`.
    pub k: usize,
}

impl std::str::FromStr for Shard {
    type Err = SweepError;
    fn from_str(s: &str) -> Result<Self, SweepError> {
        let bad = || SweepError::Shard {
            value: s.to_string(),
        };
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let (k, n): (usize, usize) = (
            k.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if k == 0 || k > n || n > 10_000 {
            return Err(bad());
        }
        Ok(Self { n, k })
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.k, self.n)
    }
}

impl Shard {
    /// The shard's archive file name, `evaluations.shard-k-of-n.csv`.
    pub fn archive_name(&self) -> String {
        format!("evaluations.shard-{}-of-{}.csv", self.k, self.n)
    }

    /// The shard of an archive file name, if it is one.
    pub fn of_archive_name(name: &str) -> Option<Self> {
        let (k, n) = name
            .strip_prefix("evaluations.shard-")?
            .strip_suffix(".csv")?
            .split_once("-of-")?;
        let s: Self = format!("{k}/{n}").parse().ok()?;
        (s.archive_name() == name).then_some(s)
    }
}

/// The default folder of a study's sweep, `results/<study>/sweep`.
pub fn default_dir(study: &Study) -> PathBuf {
    Path::new("results").join(&study.name).join("sweep")
}

/// The five responses of an evaluated design.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Responses {
    /// Endurance-weighted hydraulic + asperity friction power, W.
    pub friction_power_w: f64,
    /// Weighted hydraulic friction power, W.
    pub hydraulic_power_w: f64,
    /// Weighted asperity friction power, W.
    pub asperity_power_w: f64,
    /// Worst cycle minimum film over bearings and conditions, µm.
    pub min_h_min_um: f64,
    /// Worst peak film pressure, MPa.
    pub max_p_max_mpa: f64,
}

/// What is known of a design.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// Simulated.
    Done(Responses),
    /// The simulation failed, with its reason.
    Failed(String),
    /// Not evaluated yet (`--max-evaluations`).
    Pending,
}

/// One design of the sweep and its outcome.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepRow {
    /// The design, one value per variable of the plan's space (their units).
    pub x: Vec<f64>,
    /// Its outcome.
    pub outcome: Outcome,
}

impl SweepRow {
    fn of(x: &[f64], e: Option<&Evaluation>) -> Self {
        let outcome = match e {
            None => Outcome::Pending,
            Some(Evaluation {
                status: Status::Failed(r),
                ..
            }) => Outcome::Failed(r.clone()),
            Some(e) => {
                let o = &e.objectives;
                Outcome::Done(Responses {
                    friction_power_w: o[0],
                    hydraulic_power_w: o[1],
                    asperity_power_w: o[2],
                    min_h_min_um: o[3],
                    max_p_max_mpa: o[4],
                })
            }
        };
        Self {
            x: x.to_vec(),
            outcome,
        }
    }

    /// The responses if simulated.
    pub fn responses(&self) -> Option<&Responses> {
        match &self.outcome {
            Outcome::Done(r) => Some(r),
            _ => None,
        }
    }

    /// Simulated and within both limits of `space`.
    pub fn feasible(&self, space: &OptimizeSpec) -> bool {
        self.responses().is_some_and(|r| {
            r.min_h_min_um >= space.min_h_min_um && r.max_p_max_mpa <= space.max_p_max_mpa
        })
    }
}

/// Progress of a running sweep.
#[derive(Clone, Copy, Debug)]
pub struct SweepProgress {
    /// Designs of this run (shard) with an outcome.
    pub done: usize,
    /// Designs of this run (shard).
    pub total: usize,
    /// Of the done ones, feasible.
    pub feasible: usize,
}

/// What a sweep run did.
#[derive(Debug)]
pub struct SweepRun {
    /// The archive file written.
    pub archive: PathBuf,
    /// The designs of this run (all, or the shard's), in design order.
    pub rows: Vec<SweepRow>,
    /// Designs simulated by this run.
    pub simulated: usize,
    /// Designs answered by the archive (nothing recomputed).
    pub from_archive: usize,
    /// Designs left for a later run (`max_new`).
    pub pending: usize,
    /// Tolerated problems of the archive (a truncated last line).
    pub warnings: Vec<ArchiveWarning>,
}

/// Runs the designs of `plan` (all, or those of `shard`) on `study`, in parallel on the current
/// rayon pool, through the archive in `dir` (created if needed): designs already archived are
/// not simulated again, each new evaluation is appended as it finishes, failures with their
/// reason. At most `max_new` designs are simulated (the rest stay pending for a later run).
/// `observer` is called after each evaluation, from the worker threads.
pub fn run(
    study: &Study,
    plan: &SweepPlan,
    dir: &Path,
    shard: Option<Shard>,
    max_new: Option<usize>,
    observer: &(dyn Fn(SweepProgress) + Sync),
) -> Result<SweepRun, SweepError> {
    std::fs::create_dir_all(dir).map_err(|source| OptimizeError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let path = dir.join(shard.map_or_else(|| ARCHIVE.to_string(), |s| s.archive_name()));
    let (archive, warnings) = Archive::open(&path, plan.layout())?;
    let fidelity = plan.fidelity();
    let selected = match shard {
        Some(s) => shard_indices(plan.designs.len(), s.k, s.n)?,
        None => (0..plan.designs.len()).collect(),
    };
    let known = |i: &usize| {
        archive
            .get(&design_id(&plan.designs[*i], &fidelity))
            .is_some()
    };
    let (done, todo): (Vec<usize>, Vec<usize>) = selected.iter().partition(|i| known(i));
    let feasible_known = done
        .iter()
        .filter(|&&i| {
            let r = archive.get(&design_id(&plan.designs[i], &fidelity));
            SweepRow::of(&plan.designs[i], r.map(|r| &r.evaluation)).feasible(&plan.space)
        })
        .count();
    let todo: Vec<usize> = todo
        .into_iter()
        .take(max_new.unwrap_or(usize::MAX))
        .collect();
    let archived = Archived::new(SweepProblem::new(study, plan), archive, fidelity.clone())?;
    let (count, feasible) = (
        AtomicUsize::new(done.len()),
        AtomicUsize::new(feasible_known),
    );
    let total = selected.len();
    observer(SweepProgress {
        done: done.len(),
        total,
        feasible: feasible_known,
    });
    todo.par_iter().for_each(|&i| {
        let x = &plan.designs[i];
        let e = archived.evaluate(x);
        let ok = SweepRow::of(x, Some(&e)).feasible(&plan.space);
        let f = feasible.fetch_add(usize::from(ok), Ordering::SeqCst) + usize::from(ok);
        let d = count.fetch_add(1, Ordering::SeqCst) + 1;
        observer(SweepProgress {
            done: d,
            total,
            feasible: f,
        });
    });
    let simulated = archived.calls();
    let (_, archive) = archived.into_parts()?;
    let rows: Vec<SweepRow> = selected
        .iter()
        .map(|&i| {
            // The archived (canonical, 12 significant digits) design is the one simulated.
            let x = canonical_design(&plan.designs[i]);
            SweepRow::of(
                &x,
                archive
                    .get(&design_id(&x, &fidelity))
                    .map(|r| &r.evaluation),
            )
        })
        .collect();
    let pending = rows
        .iter()
        .filter(|r| r.outcome == Outcome::Pending)
        .count();
    Ok(SweepRun {
        archive: path,
        rows,
        simulated,
        from_archive: done.len(),
        pending,
        warnings,
    })
}

/// What [`merge_shards`] did.
#[derive(Debug)]
pub struct ShardMerge {
    /// The merged archive, `<dir>/evaluations.csv`.
    pub output: PathBuf,
    /// The archives merged, in order (an existing `evaluations.csv` first).
    pub inputs: Vec<PathBuf>,
    /// Rows, duplicates, conflicts.
    pub report: MergeReport,
    /// Shards `k/n` missing from the folder for each `n` met.
    pub missing: Vec<Shard>,
}

/// Merges every `evaluations.shard-k-of-n.csv` of `dir` (and an existing `evaluations.csv`,
/// kept first) into `dir/evaluations.csv`, atomically; reports duplicate and conflicting rows
/// and missing shards.
pub fn merge_shards(dir: &Path) -> Result<ShardMerge, SweepError> {
    let entries = std::fs::read_dir(dir).map_err(|source| OptimizeError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let mut shards: Vec<Shard> = entries
        .filter_map(|e| e.ok())
        .filter_map(|e| Shard::of_archive_name(&e.file_name().to_string_lossy()))
        .collect();
    shards.sort();
    if shards.is_empty() {
        return Err(SweepError::NoShards {
            dir: dir.display().to_string(),
        });
    }
    let output = dir.join(ARCHIVE);
    let mut inputs: Vec<PathBuf> = Vec::new();
    if output.is_file() {
        inputs.push(output.clone());
    }
    inputs.extend(shards.iter().map(|s| dir.join(s.archive_name())));
    let mut missing = Vec::new();
    let mut ns: Vec<usize> = shards.iter().map(|s| s.n).collect();
    ns.dedup();
    for n in ns {
        missing.extend(
            (1..=n)
                .map(|k| Shard { n, k })
                .filter(|s| !shards.contains(s)),
        );
    }
    let report = merge(&inputs, &output)?;
    Ok(ShardMerge {
        output,
        inputs,
        report,
        missing,
    })
}

fn fmt_value(v: f64) -> String {
    if v.is_finite() {
        v.to_string()
    } else {
        String::new()
    }
}

/// Rows of `sweep.csv` (header first): the variables (units in their names), the responses,
/// `feasible`, `status` (`ok`, `failed`, `not_evaluated`) and the failure `reason`.
pub fn table(plan: &SweepPlan, rows: &[SweepRow]) -> Vec<Vec<String>> {
    let mut header: Vec<String> = plan
        .space
        .variables
        .iter()
        .map(|v| v.name.clone())
        .collect();
    header.extend(RESPONSES.iter().map(|s| s.to_string()));
    header.extend(["feasible", "status", "reason"].map(String::from));
    let mut out = vec![header];
    let grades = plan.space.grade_variable();
    for r in rows {
        let mut line: Vec<String> =
            r.x.iter()
                .enumerate()
                .map(|(i, &v)| match &grades {
                    // A grade as its name, not its index.
                    Some((g, names)) if *g == i => names
                        .get(v.max(0.0) as usize)
                        .map_or_else(|| fmt_value(v), |n| n.to_string()),
                    _ => fmt_value(v),
                })
                .collect();
        let (values, status, reason) = match &r.outcome {
            Outcome::Done(f) => (
                vec![
                    f.friction_power_w,
                    f.hydraulic_power_w,
                    f.asperity_power_w,
                    f.min_h_min_um,
                    f.max_p_max_mpa,
                ],
                "ok",
                "",
            ),
            Outcome::Failed(why) => (vec![f64::NAN; 5], "failed", why.as_str()),
            Outcome::Pending => (vec![f64::NAN; 5], "not_evaluated", ""),
        };
        line.extend(values.into_iter().map(fmt_value));
        line.push(r.feasible(&plan.space).to_string());
        line.push(status.into());
        line.push(reason.into());
        out.push(line);
    }
    out
}

/// One row of map panels: a label (the oil case, later the grade) and its designs.
#[derive(Clone, Copy, Debug)]
pub struct MapRow<'a> {
    /// Row label.
    pub label: &'a str,
    /// The designs.
    pub rows: &'a [SweepRow],
}

/// Writes `sweep.csv` and `sweep_maps.svg` of the whole sweep into `stage`.
pub fn write_results(
    stage: &mut StagedOutput,
    study: &Study,
    plan: &SweepPlan,
    rows: &[SweepRow],
) -> Result<(), OutputError> {
    stage.write_csv("sweep.csv", &table(plan, rows))?;
    let title = format!(
        "{}: trade-off maps ({}, {})",
        study.name,
        plan.method,
        plan.fidelity()
    );
    let p = stage.path("sweep_maps.svg");
    // One row of panels per oil grade when the grade is swept, else one for the case.
    let grade = plan
        .space
        .variables
        .iter()
        .position(|v| v.name == "grade")
        .filter(|g| plan.swept.contains(g));
    match (grade, plan.space.grade_variable()) {
        (Some(g), Some((_, grades))) => {
            let groups: Vec<(String, Vec<SweepRow>)> = grades
                .iter()
                .enumerate()
                .map(|(k, gr)| {
                    let rows = rows
                        .iter()
                        .filter(|r| r.x[g] == k as f64)
                        .cloned()
                        .collect();
                    (format!("SAE {gr}"), rows)
                })
                .collect();
            let map_rows: Vec<MapRow> = groups
                .iter()
                .map(|(label, rows)| MapRow { label, rows })
                .collect();
            draw_maps(&p, &title, plan, &map_rows)
        }
        _ => draw_maps(
            &p,
            &title,
            plan,
            &[MapRow {
                label: &plan.space.case,
                rows,
            }],
        ),
    }
}

type Quantity = fn(&Responses) -> f64;

/// The two mapped quantities: label and value of a design's responses.
const QUANTITIES: [(&str, Quantity); 2] = [
    ("endurance-weighted friction power (W)", |r| {
        r.friction_power_w
    }),
    ("worst-case min h_min (µm)", |r| r.min_h_min_um),
];

/// Viridis colour map (five control points, linear between them), `t` in [0, 1].
fn viridis(t: f64) -> RGBColor {
    const C: [(f64, f64, f64); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    } * 4.0;
    let i = (t.floor() as usize).min(3);
    let f = t - i as f64;
    let mix = |a: f64, b: f64| (a + (b - a) * f).round() as u8;
    RGBColor(
        mix(C[i].0, C[i + 1].0),
        mix(C[i].1, C[i + 1].1),
        mix(C[i].2, C[i + 1].2),
    )
}

fn fade(c: RGBColor) -> RGBColor {
    let m = |v: u8| (0.35 * f64::from(v) + 0.65 * 255.0).round() as u8;
    RGBColor(m(c.0), m(c.1), m(c.2))
}

fn short(v: f64) -> String {
    let a = v.abs();
    if a >= 100.0 {
        format!("{v:.0}")
    } else if a >= 10.0 {
        format!("{v:.1}")
    } else {
        format!("{v:.2}")
    }
}

/// Axis label of a variable: `clearance_um` → `clearance (µm)`.
fn axis_label(name: &str) -> String {
    if let Some(base) = name.strip_suffix("_um") {
        format!("{base} (µm)")
    } else if let Some(base) = name.strip_suffix("_deg") {
        format!("{base} (°)")
    } else {
        name.to_string()
    }
}

fn value_range(vals: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = vals
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        (0.0, 1.0)
    } else if hi - lo <= 1e-12 * hi.abs().max(1.0) {
        (lo - 0.5 * lo.abs().max(1e-3), hi + 0.5 * hi.abs().max(1e-3))
    } else {
        (lo, hi)
    }
}

/// Cell edges of sorted level values (midpoints; outer cells as wide as their neighbour, a
/// single level spans `fallback`).
fn edges(levels: &[f64], fallback: (f64, f64)) -> Vec<f64> {
    if levels.len() == 1 {
        return vec![fallback.0, fallback.1];
    }
    let mut e = vec![levels[0] - 0.5 * (levels[1] - levels[0])];
    e.extend(levels.windows(2).map(|w| 0.5 * (w[0] + w[1])));
    let n = levels.len();
    e.push(levels[n - 1] + 0.5 * (levels[n - 1] - levels[n - 2]));
    e
}

/// Sorted distinct values.
fn distinct(vals: impl Iterator<Item = f64>) -> Vec<f64> {
    let mut v: Vec<f64> = vals.collect();
    v.sort_by(f64::total_cmp);
    v.dedup();
    v
}

/// The design of each (x level, y level) cell if the designs form a complete grid over the two
/// map variables (each cell once), else `None` (drawn as markers).
/// Designs on a complete grid of two variables.
#[derive(Debug, PartialEq)]
struct Cells {
    /// Sorted x levels.
    xs: Vec<f64>,
    /// Sorted y levels.
    ys: Vec<f64>,
    /// `cell[i][j]`: index of the design at `(xs[i], ys[j])`.
    cell: Vec<Vec<usize>>,
}

fn as_grid(rows: &[SweepRow], ix: usize, iy: usize) -> Option<Cells> {
    let xs = distinct(rows.iter().map(|r| r.x[ix]));
    let ys = distinct(rows.iter().map(|r| r.x[iy]));
    if xs.len() * ys.len() != rows.len() {
        return None;
    }
    let mut cell = vec![vec![usize::MAX; ys.len()]; xs.len()];
    for (k, r) in rows.iter().enumerate() {
        let i = xs.iter().position(|&v| v == r.x[ix])?;
        let j = ys.iter().position(|&v| v == r.x[iy])?;
        if cell[i][j] != usize::MAX {
            return None;
        }
        cell[i][j] = k;
    }
    Some(Cells { xs, ys, cell })
}

type Area<'a> = DrawingArea<SVGBackend<'a>, plotters::coord::Shift>;

/// Draws the maps: per map row, one panel of friction power and one of worst-case h_min over
/// the two map variables (filled cells with values for a full grid, markers otherwise, a
/// colour bar each), infeasible designs faded and crossed, failed or pending ones grey, the
/// feasible region outlined; with one map variable, line plots of both against it.
pub fn draw_maps(
    path: &Path,
    title: &str,
    plan: &SweepPlan,
    map_rows: &[MapRow],
) -> Result<(), OutputError> {
    register_font();
    let e = |err: &dyn std::fmt::Display| plot_error(path, err);
    let n_rows = map_rows.len().max(1);
    let root = SVGBackend::new(path, (1280, 90 + 470 * n_rows as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let (main, footer) = root.split_vertically(40 + 470 * n_rows as u32);
    let main = main.titled(title, ("sans-serif", 22)).map_err(|x| e(&x))?;
    let s = &plan.space;
    let note = format!(
        "Feasible: h_min ≥ {} µm and p_max ≤ {} MPa (bold outline / ringed). Faded and crossed: infeasible. Grey: failed or not evaluated.",
        s.min_h_min_um, s.max_p_max_mpa
    );
    footer
        .draw_text(
            &note,
            &("sans-serif", 15).into_font().color(&BLACK),
            (20, 15),
        )
        .map_err(|x| e(&x))?;
    let panels = main.split_evenly((n_rows, 2));
    for (q, (label, value)) in QUANTITIES.iter().enumerate() {
        let range = value_range(
            map_rows
                .iter()
                .flat_map(|m| m.rows.iter().filter_map(|r| r.responses().map(value))),
        );
        for (row, m) in map_rows.iter().enumerate() {
            let panel = &panels[2 * row + q];
            let caption = format!("{label}, {}", m.label);
            if plan.map.len() >= 2 {
                map_panel(panel, &caption, plan, m.rows, *value, range).map_err(|x| e(&x))?;
            } else {
                line_panel(panel, &caption, plan, m.rows, *value, q == 1).map_err(|x| e(&x))?;
            }
        }
    }
    root.present().map_err(|x| e(&x))
}

type DrawResult = Result<(), DrawingAreaErrorKind<std::io::Error>>;

fn map_panel(
    panel: &Area,
    caption: &str,
    plan: &SweepPlan,
    rows: &[SweepRow],
    value: Quantity,
    (vmin, vmax): (f64, f64),
) -> DrawResult {
    let (ix, iy) = (plan.map[0], plan.map[1]);
    let (vx, vy) = (&plan.space.variables[ix], &plan.space.variables[iy]);
    let (w, _) = panel.dim_in_pixel();
    let (area, bar) = panel.split_horizontally(w.saturating_sub(110));
    let colour = |v: f64| viridis((v - vmin) / (vmax - vmin));
    let grid = as_grid(rows, ix, iy);
    let (xr, yr) = match &grid {
        Some(Cells { xs, ys, .. }) => {
            let (ex, ey) = (
                edges(xs, (vx.lower, vx.upper)),
                edges(ys, (vy.lower, vy.upper)),
            );
            ((ex[0], ex[ex.len() - 1]), (ey[0], ey[ey.len() - 1]))
        }
        None => {
            let pad = |l: f64, u: f64| (l - 0.04 * (u - l), u + 0.04 * (u - l));
            (pad(vx.lower, vx.upper), pad(vy.lower, vy.upper))
        }
    };
    let mut chart = ChartBuilder::on(&area)
        .caption(caption, ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(44)
        .y_label_area_size(60)
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
        .x_desc(axis_label(&vx.name))
        .y_desc(axis_label(&vy.name))
        .draw()?;
    let text = |s: String, at: (f64, f64), c: RGBColor| {
        Text::new(
            s,
            at,
            ("sans-serif", 13)
                .into_font()
                .color(&c)
                .pos(Pos::new(HPos::Center, VPos::Center)),
        )
    };
    let grey = RGBColor(200, 200, 200);
    let dark = RGBColor(90, 90, 90);
    match &grid {
        Some(Cells { xs, ys, cell }) => {
            let (ex, ey) = (
                edges(xs, (vx.lower, vx.upper)),
                edges(ys, (vy.lower, vy.upper)),
            );
            let feasible = |i: usize, j: usize| rows[cell[i][j]].feasible(&plan.space);
            for i in 0..xs.len() {
                for j in 0..ys.len() {
                    let r = &rows[cell[i][j]];
                    let (x0, x1, y0, y1) = (ex[i], ex[i + 1], ey[j], ey[j + 1]);
                    let centre = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
                    let (fill, label) = match r.responses().map(value) {
                        Some(v) if feasible(i, j) => (colour(v), Some(v)),
                        Some(v) => (fade(colour(v)), Some(v)),
                        None => (grey, None),
                    };
                    chart.draw_series(std::iter::once(Rectangle::new(
                        [(x0, y0), (x1, y1)],
                        fill.filled(),
                    )))?;
                    chart.draw_series(std::iter::once(Rectangle::new(
                        [(x0, y0), (x1, y1)],
                        WHITE.stroke_width(1),
                    )))?;
                    if !feasible(i, j) {
                        let cross = dark.mix(0.6).stroke_width(1);
                        let (dx, dy) = (0.08 * (x1 - x0), 0.08 * (y1 - y0));
                        chart.draw_series([
                            PathElement::new(vec![(x0 + dx, y0 + dy), (x1 - dx, y1 - dy)], cross),
                            PathElement::new(vec![(x0 + dx, y1 - dy), (x1 - dx, y0 + dy)], cross),
                        ])?;
                    }
                    let (s, c) = match (label, &r.outcome) {
                        (Some(v), _) => {
                            let (red, green, blue) =
                                (f64::from(fill.0), f64::from(fill.1), f64::from(fill.2));
                            let light = 0.299 * red + 0.587 * green + 0.114 * blue > 140.0;
                            (short(v), if light { BLACK } else { WHITE })
                        }
                        (None, Outcome::Failed(_)) => ("failed".to_string(), BLACK),
                        (None, _) => ("n/a".to_string(), BLACK),
                    };
                    chart.draw_series(std::iter::once(text(s, centre, c)))?;
                }
            }
            // The feasible region's boundary: cell sides between a feasible and another cell.
            let edge = BLACK.stroke_width(3);
            let mut lines = Vec::new();
            for i in 0..xs.len() {
                for j in 0..ys.len() {
                    if !feasible(i, j) {
                        continue;
                    }
                    let (x0, x1, y0, y1) = (ex[i], ex[i + 1], ey[j], ey[j + 1]);
                    if i == 0 || !feasible(i - 1, j) {
                        lines.push(vec![(x0, y0), (x0, y1)]);
                    }
                    if i + 1 == xs.len() || !feasible(i + 1, j) {
                        lines.push(vec![(x1, y0), (x1, y1)]);
                    }
                    if j == 0 || !feasible(i, j - 1) {
                        lines.push(vec![(x0, y0), (x1, y0)]);
                    }
                    if j + 1 == ys.len() || !feasible(i, j + 1) {
                        lines.push(vec![(x0, y1), (x1, y1)]);
                    }
                }
            }
            chart.draw_series(lines.into_iter().map(|l| PathElement::new(l, edge)))?;
        }
        None => {
            for r in rows {
                let at = (r.x[ix], r.x[iy]);
                match r.responses().map(value) {
                    Some(v) if r.feasible(&plan.space) => {
                        chart.draw_series([
                            Circle::new(at, 7, colour(v).filled()),
                            Circle::new(at, 8, BLACK.stroke_width(2)),
                        ])?;
                    }
                    Some(v) => {
                        chart.draw_series([Circle::new(at, 7, fade(colour(v)).filled())])?;
                        chart.draw_series([Cross::new(at, 6, dark.stroke_width(2))])?;
                    }
                    None => {
                        chart.draw_series([Cross::new(at, 6, grey.stroke_width(2))])?;
                    }
                }
            }
        }
    }
    colour_bar(&bar, vmin, vmax)
}

fn colour_bar(bar: &Area, vmin: f64, vmax: f64) -> DrawResult {
    let mut chart = ChartBuilder::on(bar)
        .margin_top(40)
        .margin_bottom(54)
        .margin_left(6)
        .set_label_area_size(LabelAreaPosition::Right, 56)
        .build_cartesian_2d(0.0..1.0, vmin..vmax)?;
    let fmt = |v: &f64| short(*v);
    chart
        .configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .label_style(("sans-serif", 14))
        .y_labels(6)
        .y_label_formatter(&fmt)
        .draw()?;
    let n = 64;
    chart.draw_series((0..n).map(|k| {
        let (a, b) = (k as f64 / n as f64, (k + 1) as f64 / n as f64);
        let (y0, y1) = (vmin + a * (vmax - vmin), vmin + b * (vmax - vmin));
        Rectangle::new([(0.0, y0), (1.0, y1)], viridis(0.5 * (a + b)).filled())
    }))?;
    Ok(())
}

fn line_panel(
    panel: &Area,
    caption: &str,
    plan: &SweepPlan,
    rows: &[SweepRow],
    value: Quantity,
    show_limit: bool,
) -> DrawResult {
    let ix = plan.map[0];
    let v = &plan.space.variables[ix];
    let mut pts: Vec<(f64, f64, bool)> = rows
        .iter()
        .filter_map(|r| {
            r.responses()
                .map(|f| (r.x[ix], value(f), r.feasible(&plan.space)))
        })
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let limit = plan.space.min_h_min_um;
    let mut ys: Vec<f64> = pts.iter().map(|p| p.1).collect();
    if show_limit {
        ys.push(limit);
    }
    let (y0, y1) = value_range(ys.into_iter());
    let pad = 0.06 * (y1 - y0);
    let span = v.upper - v.lower;
    let mut chart = ChartBuilder::on(panel)
        .caption(caption, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(44)
        .y_label_area_size(64)
        .build_cartesian_2d(
            v.lower - 0.04 * span..v.upper + 0.04 * span,
            y0 - pad..y1 + pad,
        )?;
    chart
        .configure_mesh()
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
        .x_desc(axis_label(&v.name))
        .draw()?;
    chart.draw_series(LineSeries::new(
        pts.iter().map(|p| (p.0, p.1)),
        BLUE.stroke_width(2),
    ))?;
    chart
        .draw_series(
            pts.iter()
                .filter(|p| p.2)
                .map(|p| Circle::new((p.0, p.1), 5, BLUE.filled())),
        )?
        .label("feasible")
        .legend(|(x, y)| Circle::new((x + 9, y), 5, BLUE.filled()));
    chart
        .draw_series(
            pts.iter()
                .filter(|p| !p.2)
                .map(|p| Cross::new((p.0, p.1), 6, RED.stroke_width(2))),
        )?
        .label("infeasible")
        .legend(|(x, y)| Cross::new((x + 9, y), 6, RED.stroke_width(2)));
    if show_limit {
        chart
            .draw_series(LineSeries::new(
                [
                    (v.lower - 0.04 * span, limit),
                    (v.upper + 0.04 * span, limit),
                ],
                RED.mix(0.6).stroke_width(1),
            ))?
            .label(format!("limit {limit} µm"))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], RED.mix(0.6)));
    }
    let failed = rows.iter().filter(|r| r.responses().is_none()).count();
    if failed > 0 {
        chart.draw_series(std::iter::once(Text::new(
            format!("{failed} failed or not evaluated"),
            (v.lower, y1 + 0.5 * pad),
            ("sans-serif", 13).into_font().color(&RED),
        )))?;
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::DEFAULT_ENGINE_STUDY;

    /// The default engine with a two-variable space (clearance × roughness, the 15W40 oil)
    /// and a 4 × 3 full factorial: the fixture of these tests.
    fn default_optimization_study() -> String {
        DEFAULT_ENGINE_STUDY.to_string()
            + r#"
[optimize]
case = "15w40_t"
min_h_min_um = 1.5
max_p_max_mpa = 250.0
population = 4
generations = 2
seed = 1

[[optimize.variable]]
name = "clearance_um"
lower = 35.0
upper = 80.0

[[optimize.variable]]
name = "roughness_um"
lower = 0.2
upper = 0.8

[sweep]
method = "full_factorial"
levels = [4, 3]
"#
    }

    #[test]
    fn grade_sweeps_each_choice_and_is_not_a_map_axis() {
        let s = Study::parse(
            &crate::study::default_optimization_study(),
            Path::new("default"),
        )
        .unwrap();
        let p = plan(&s, None).unwrap();
        // 5 grades × 4 clearances × 3 roughnesses; the grade takes the indices 0 to 4.
        assert_eq!(p.designs.len(), 60);
        let mut grades: Vec<f64> = p.designs.iter().map(|x| x[0]).collect();
        grades.dedup();
        assert_eq!(grades, vec![0.0, 1.0, 2.0, 3.0, 4.0]);
        assert_eq!(p.map, vec![1, 2]);
        let t = table(&p, &rows_of(&p));
        assert_eq!(t[1][0], "0W-16");
        assert_eq!(t[60][0], "15W-40");
        // The maps: one row of panels per grade.
        let d = tmp("grade-maps");
        let mut stage = crate::output::StagedOutput::new(&d).unwrap();
        write_results(&mut stage, &s, &p, &rows_of(&p)).unwrap();
        let dir = stage.commit().unwrap();
        let svg = std::fs::read_to_string(dir.join("sweep_maps.svg")).unwrap();
        for g in [
            "SAE 0W-16",
            "SAE 0W-20",
            "SAE 5W-30",
            "SAE 10W-30",
            "SAE 15W-40",
        ] {
            assert!(svg.contains(g), "no panel row for {g}");
        }
    }

    /// The default optimization study with its `[sweep]` section replaced.
    fn study_with(sweep: &str) -> Result<Study, StudyError> {
        let text = default_optimization_study();
        let base = text.split("\n[sweep]").next().unwrap().to_string();
        Study::parse(&format!("{base}\n[sweep]\n{sweep}\n"), Path::new("s.toml"))
    }

    fn field_of(e: StudyError) -> String {
        match e {
            StudyError::Invalid { field, path, .. } => {
                assert_eq!(path, "s.toml");
                field
            }
            other => panic!("not an Invalid error: {other}"),
        }
    }

    #[test]
    fn default_study_sweeps_clearance_by_roughness() {
        let s = Study::parse(&default_optimization_study(), Path::new("default")).unwrap();
        let p = plan(&s, None).unwrap();
        assert_eq!(p.method, "full_factorial");
        assert_eq!(p.designs.len(), 12);
        assert_eq!(p.map, vec![0, 1]);
        let opt = s.optimize.as_ref().unwrap();
        // Lexicographic, the last variable (roughness) fastest; end points exact.
        assert_eq!(
            p.designs[0],
            vec![opt.variables[0].lower, opt.variables[1].lower]
        );
        assert_eq!(p.designs[2][1], opt.variables[1].upper);
        assert_eq!(p.designs[3][0], p.designs[4][0]);
        assert_eq!(
            p.designs[11],
            vec![opt.variables[0].upper, opt.variables[1].upper]
        );
        assert!(p.fidelity().contains(&opt.case));
        assert_eq!(p.layout().header()[1..3], ["clearance_um", "roughness_um"]);
    }

    #[test]
    fn subset_holds_the_others_at_midpoint_or_fixed() {
        let s =
            study_with("method = \"full_factorial\"\nlevels = 3\nvariables = [\"clearance_um\"]")
                .unwrap();
        let p = plan(&s, None).unwrap();
        let r = &s.optimize.as_ref().unwrap().variables[1];
        assert_eq!(p.designs.len(), 3);
        assert!(p.designs.iter().all(|x| x[1] == 0.5 * (r.lower + r.upper)));
        assert_eq!(p.map, vec![0]);
        let s = study_with(
            "method = \"full_factorial\"\nlevels = [2]\nvariables = [\"roughness_um\"]\nfixed = { clearance_um = 50.0 }\nbounds = { roughness_um = [0.3, 0.6] }",
        )
        .unwrap();
        let p = plan(&s, None).unwrap();
        assert_eq!(p.designs, vec![vec![50.0, 0.3], vec![50.0, 0.6]]);
    }

    #[test]
    fn latin_hypercube_is_seeded_and_inside_the_bounds() {
        let s = study_with("method = \"latin_hypercube\"\nsamples = 7\nseed = 3").unwrap();
        let a = plan(&s, None).unwrap();
        assert_eq!(a.designs.len(), 7);
        for x in &a.designs {
            for (v, b) in x.iter().zip(&a.space.variables) {
                assert!(*v >= b.lower && *v <= b.upper);
            }
        }
        assert_eq!(a.designs, plan(&s, None).unwrap().designs);
        assert_ne!(a.designs, plan(&s, Some(4)).unwrap().designs);
    }

    #[test]
    fn every_bad_field_is_named() {
        let cases = [
            ("method = \"grid\"\nlevels = 2", "sweep.method"),
            ("method = \"full_factorial\"\nlevels = 0", "sweep.levels"),
            ("method = \"full_factorial\"\nlevels = [2, -1]", "sweep.levels[1]"),
            ("method = \"full_factorial\"\nlevels = [2, 2, 2]", "sweep.levels"),
            ("method = \"full_factorial\"", "sweep.levels"),
            ("method = \"full_factorial\"\nlevels = [1000, 1000]", "sweep.levels"),
            ("method = \"full_factorial\"\nlevels = 2\nsamples = 3", "sweep.samples"),
            ("method = \"latin_hypercube\"", "sweep.samples"),
            ("method = \"latin_hypercube\"\nsamples = 0", "sweep.samples"),
            ("method = \"latin_hypercube\"\nsamples = 4\ntries = 0", "sweep.tries"),
            ("method = \"full_factorial\"\nlevels = 2\nvariables = [\"oil_kv100\"]", "sweep.variables[0]"),
            ("method = \"full_factorial\"\nlevels = 2\nvariables = []", "sweep.variables"),
            (
                "method = \"full_factorial\"\nlevels = 2\nvariables = [\"clearance_um\", \"clearance_um\"]",
                "sweep.variables[1]",
            ),
            ("method = \"full_factorial\"\nlevels = 2\nfixed = { clearance_um = 50.0 }", "sweep.fixed.clearance_um"),
            (
                "method = \"full_factorial\"\nlevels = 2\nvariables = [\"clearance_um\"]\nfixed = { roughness_um = 9.0 }",
                "sweep.fixed.roughness_um",
            ),
            ("method = \"full_factorial\"\nlevels = 2\nfixed = { width_mm = 1.0 }", "sweep.fixed.width_mm"),
            ("method = \"full_factorial\"\nlevels = 2\nbounds = { clearance_um = [90.0, 20.0] }", "sweep.bounds.clearance_um"),
            ("method = \"full_factorial\"\nlevels = 2\nbounds = { width_mm = [1.0, 2.0] }", "sweep.bounds.width_mm"),
            ("method = \"full_factorial\"\nlevels = 2\ngrid = \"2x2\"", "sweep.grid"),
            ("method = \"full_factorial\"\nlevels = 2\nstep_deg = 7.0", "sweep.step_deg"),
            ("method = \"full_factorial\"\nlevels = 2\nmax_cycles = 0", "sweep.max_cycles"),
            ("method = \"full_factorial\"\nlevels = 2\ncase = \"0w20\"", "sweep.case"),
            ("method = \"full_factorial\"\nlevels = 2\nmin_h_min_um = -11.0", "sweep.min_h_min_um"),
            ("method = \"full_factorial\"\nlevels = 2\nmax_p_max_mpa = 0.0", "sweep.max_p_max_mpa"),
            ("method = \"full_factorial\"\nlevels = 2\nmap = [\"roughness_um\", \"roughness_um\"]", "sweep.map[1]"),
            (
                "method = \"full_factorial\"\nlevels = 2\nvariables = [\"clearance_um\"]\nmap = [\"roughness_um\"]",
                "sweep.map[0]",
            ),
        ];
        for (text, field) in cases {
            let e = study_with(text).map(|_| ()).expect_err(text);
            assert_eq!(field_of(e), field, "{text}");
        }
        // Range messages say what is allowed.
        let e = study_with("method = \"full_factorial\"\nlevels = 0")
            .unwrap_err()
            .to_string();
        assert!(e.contains("1 to 1000"), "{e}");
        // A [sweep] needs [optimize].
        let text = crate::study::DEFAULT_ENGINE_STUDY.to_string()
            + "\n[sweep]\nmethod = \"full_factorial\"\nlevels = 2\n";
        let e = Study::parse(&text, Path::new("s.toml")).unwrap_err();
        assert_eq!(field_of(e), "sweep");
        // A map given explicitly in the other order is kept.
        let s = study_with(
            "method = \"full_factorial\"\nlevels = 2\nmap = [\"roughness_um\", \"clearance_um\"]",
        )
        .unwrap();
        assert_eq!(plan(&s, None).unwrap().map, vec![1, 0]);
    }

    #[test]
    fn shards_parse_and_name_their_archives() {
        let s: Shard = "2/3".parse().unwrap();
        assert_eq!((s.k, s.n), (2, 3));
        assert_eq!(s.to_string(), "2/3");
        assert_eq!(s.archive_name(), "evaluations.shard-2-of-3.csv");
        assert_eq!(Shard::of_archive_name(&s.archive_name()), Some(s));
        for bad in ["0/2", "3/2", "1", "a/b", "1/0", "-1/2", "1/20000"] {
            let e = bad.parse::<Shard>().unwrap_err();
            assert!(
                e.is_input() && e.to_string().contains("--shard"),
                "{bad}: {e}"
            );
        }
        for name in [
            "evaluations.csv",
            "evaluations.shard-0-of-2.csv",
            "evaluations.shard-01-of-2.csv",
        ] {
            assert_eq!(Shard::of_archive_name(name), None, "{name}");
        }
    }

    fn rows_of(p: &SweepPlan) -> Vec<SweepRow> {
        // Synthetic responses: friction grows with clearance⁻¹, film with clearance⁻¹ too.
        p.designs
            .iter()
            .enumerate()
            .map(|(k, x)| SweepRow {
                x: x.clone(),
                outcome: match k {
                    5 => Outcome::Failed("film collapsed".into()),
                    6 => Outcome::Pending,
                    _ => Outcome::Done(Responses {
                        friction_power_w: 1e5 / x[0],
                        hydraulic_power_w: 1e5 / x[0] - x[1],
                        asperity_power_w: x[1],
                        min_h_min_um: 120.0 / x[0] - x[1],
                        max_p_max_mpa: 150.0,
                    }),
                },
            })
            .collect()
    }

    fn tmp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("lubeopt-sweep-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn table_marks_feasible_failed_and_pending() {
        let s = Study::parse(&default_optimization_study(), Path::new("default")).unwrap();
        let p = plan(&s, None).unwrap();
        let rows = rows_of(&p);
        let t = table(&p, &rows);
        assert_eq!(t.len(), 13);
        let h = &t[0];
        let col = |name: &str| h.iter().position(|c| c == name).unwrap();
        assert_eq!(h[..2], ["clearance_um", "roughness_um"]);
        for name in RESPONSES.iter().chain(&["feasible", "status"]) {
            col(name);
        }
        for (r, line) in rows.iter().zip(&t[1..]) {
            let feasible = r.feasible(&p.space);
            assert_eq!(line[col("feasible")], feasible.to_string());
            if let Some(f) = r.responses() {
                assert_eq!(feasible, f.min_h_min_um >= p.space.min_h_min_um);
                assert_eq!(line[col("status")], "ok");
                let back: f64 = line[col("friction_power_w")].parse().unwrap();
                assert_eq!(back, f.friction_power_w);
            }
        }
        assert_eq!(t[6][col("status")], "failed");
        assert_eq!(t[6][col("reason")], "film collapsed");
        assert_eq!(t[7][col("status")], "not_evaluated");
        assert_eq!(t[7][col("friction_power_w")], "");
        // Both feasible and infeasible designs occur in this synthetic set.
        assert!(rows.iter().any(|r| r.feasible(&p.space)));
        assert!(rows
            .iter()
            .any(|r| r.responses().is_some() && !r.feasible(&p.space)));
    }

    #[test]
    fn maps_draw_cells_markers_and_lines() {
        let d = tmp("maps");
        let s = Study::parse(&default_optimization_study(), Path::new("default")).unwrap();
        let p = plan(&s, None).unwrap();
        let rows = rows_of(&p);
        let one = [MapRow {
            label: "15w40_t",
            rows: &rows,
        }];
        let f = d.join("grid.svg");
        draw_maps(&f, "grid", &p, &one).unwrap();
        let svg = std::fs::read_to_string(&f).unwrap();
        // Every evaluated cell shows its friction value; failed and pending ones say so.
        assert!(
            svg.contains(&short(rows[0].responses().unwrap().friction_power_w)),
            "value text"
        );
        assert!(svg.contains("\nfailed\n") && svg.contains("\nn/a\n"));
        assert!(svg.contains("clearance (µm)") && svg.contains("roughness (µm)"));
        // Two oil cases: two rows of panels.
        let two = [
            one[0],
            MapRow {
                label: "0w20_t",
                rows: &rows,
            },
        ];
        draw_maps(&f, "grid", &p, &two).unwrap();
        assert!(std::fs::read_to_string(&f).unwrap().contains("0w20_t"));
        // Latin hypercube: markers.
        let s2 = study_with("method = \"latin_hypercube\"\nsamples = 9").unwrap();
        let p2 = plan(&s2, None).unwrap();
        let rows2 = rows_of(&p2);
        draw_maps(
            &d.join("lhs.svg"),
            "lhs",
            &p2,
            &[MapRow {
                label: "c",
                rows: &rows2,
            }],
        )
        .unwrap();
        assert!(std::fs::read_to_string(d.join("lhs.svg"))
            .unwrap()
            .contains("<circle"));
        // One variable: line plots with the limit.
        let s3 =
            study_with("method = \"full_factorial\"\nlevels = 5\nvariables = [\"clearance_um\"]")
                .unwrap();
        let p3 = plan(&s3, None).unwrap();
        let rows3 = rows_of(&p3);
        draw_maps(
            &d.join("line.svg"),
            "line",
            &p3,
            &[MapRow {
                label: "c",
                rows: &rows3,
            }],
        )
        .unwrap();
        let svg = std::fs::read_to_string(d.join("line.svg")).unwrap();
        assert!(
            svg.contains("limit") && svg.contains("<polyline"),
            "line plot"
        );
    }

    #[test]
    fn grid_detection_and_edges() {
        assert_eq!(
            edges(&[1.0, 2.0, 4.0], (0.0, 9.0)),
            vec![0.5, 1.5, 3.0, 5.0]
        );
        assert_eq!(edges(&[3.0], (0.0, 9.0)), vec![0.0, 9.0]);
        let r = |a: f64, b: f64| SweepRow {
            x: vec![a, b],
            outcome: Outcome::Pending,
        };
        let rows = [r(1.0, 5.0), r(1.0, 6.0), r(2.0, 5.0), r(2.0, 6.0)];
        let Cells { xs, ys, cell } = as_grid(&rows, 0, 1).unwrap();
        assert_eq!((xs, ys), (vec![1.0, 2.0], vec![5.0, 6.0]));
        assert_eq!(cell, vec![vec![0, 1], vec![2, 3]]);
        assert!(as_grid(&rows[..3], 0, 1).is_none());
        assert!(as_grid(&[r(1.0, 5.0), r(1.0, 5.0), r(2.0, 6.0), r(2.0, 5.0)], 0, 1).is_none());
    }

    #[test]
    fn merge_joins_shards_reports_missing_ones_and_keeps_the_merged_archive() {
        let d = tmp("merge");
        let s = Study::parse(&default_optimization_study(), Path::new("default")).unwrap();
        let p = plan(&s, None).unwrap();
        assert!(matches!(merge_shards(&d), Err(SweepError::NoShards { .. })));
        let fid = p.fidelity();
        let write = |shard: Shard| {
            let (mut a, _) = Archive::open(d.join(shard.archive_name()), p.layout()).unwrap();
            for i in shard_indices(p.designs.len(), shard.k, shard.n).unwrap() {
                let e = Evaluation::ok(vec![i as f64, 1.0, 0.0, 2.0, 100.0], vec![]);
                a.append(crate::optimize::archive::Record::new(
                    &p.designs[i],
                    e,
                    &fid,
                ))
                .unwrap();
            }
        };
        write(Shard { n: 3, k: 1 });
        write(Shard { n: 3, k: 3 });
        let m = merge_shards(&d).unwrap();
        assert_eq!(m.missing, vec![Shard { n: 3, k: 2 }]);
        assert_eq!(m.report.rows, 8);
        write(Shard { n: 3, k: 2 });
        let m = merge_shards(&d).unwrap();
        assert!(m.missing.is_empty());
        assert_eq!(m.inputs[0], d.join(ARCHIVE));
        assert_eq!(
            (m.report.rows, m.report.duplicates, m.report.conflicts),
            (12, 8, 0)
        );
        let (a, _) = Archive::open(d.join(ARCHIVE), p.layout()).unwrap();
        for x in &p.designs {
            assert!(a.get(&design_id(x, &fid)).is_some());
        }
    }
}
