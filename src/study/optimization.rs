//! A study's design optimization end to end (`lubeopt optimize`): NSGA-II over the
//! `[optimize]` design space through the resumable evaluation archive, the feasible
//! non-dominated front, its confirmation at the study's full numerics, the sensitivities of the
//! recommended design, the recommended design per oil grade, and the outputs (`pareto.csv`,
//! plots, `report.md`).
//!
//! It owns the order of these steps and what the designer reads; it must not know how a film
//! or a cycle is solved (designs are simulated only through [`StudyProblem`]) nor how NSGA-II
//! works inside (it sees [`crate::optimize`]'s functions).

use super::design::{
    margin_columns, objective_columns, pareto_header, pareto_record, variable_columns,
    DesignFigures, OptimizeSpec, Quantity, RefineMethod, SecondObjective, StudyProblem,
};
use super::Study;
use crate::optimize::archive::{canonical_design, Archive, ArchiveLayout, Archived};
use crate::optimize::local::{nelder_mead, NelderMeadSettings};
use crate::optimize::nsga2::{nsga2_with_observer, Nsga2Settings};
use crate::optimize::pareto::non_dominated;
use crate::optimize::sqp::{self, SqpSettings};
use crate::optimize::{Bounds, EpsilonConstraint, OptimizeError, Point, Problem, Restricted};
use crate::output::{scatter_plot, OutputError, Series, StagedOutput};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Errors of an optimization run (its results are outcomes, not errors).
#[derive(Debug, thiserror::Error)]
pub enum OptimizationError {
    /// The optimizer or the archive refused (bad settings, archive of another layout, I/O).
    #[error(transparent)]
    Optimize(#[from] OptimizeError),
    /// Writing the results failed.
    #[error(transparent)]
    Output(#[from] OutputError),
}

/// Run options of `lubeopt optimize` (the study's `[optimize]` unless overridden).
#[derive(Clone, Debug)]
pub struct OptimizeOptions {
    /// Most evaluations of the search (default: population × (generations + 1)).
    pub max_evaluations: Option<usize>,
    /// Seed of NSGA-II.
    pub seed: u64,
    /// Front designs re-evaluated at the study's full numerics.
    pub confirm: usize,
}

/// What a long run reports while it goes.
#[derive(Clone, Debug)]
pub enum Stage {
    /// The search: evaluations done and planned, feasible members, lowest friction so far, W.
    Search {
        /// Evaluations finished (archive hits included).
        done: usize,
        /// Evaluations planned.
        planned: usize,
        /// Feasible members of the population.
        feasible: usize,
        /// Lowest feasible friction power, W.
        best_w: f64,
    },
    /// Nelder–Mead refinement of the search's best design (`iterations` at most).
    Refine {
        /// Iteration limit.
        iterations: u64,
    },
    /// Sensitivity evaluations around the recommended design (`planned` in all).
    Sensitivity {
        /// Planned.
        planned: usize,
    },
    /// Confirmation of front designs at full numerics (`planned` in all).
    Confirm {
        /// Planned.
        planned: usize,
    },
    /// The recommendation simulated once more on the `check_grid`.
    Check {
        /// Fidelity label of the check.
        fidelity: String,
    },
}

/// A design with its figures at one fidelity.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct DesignResult {
    /// Design variables (units of their names; a grade as its choice index).
    pub x: Vec<f64>,
    /// Figures.
    pub figures: DesignFigures,
    /// Constraint margins ([`margin_columns`] order).
    pub margins: Vec<f64>,
    /// Fidelity label.
    pub fidelity: String,
}

impl DesignResult {
    /// All margins met.
    pub fn feasible(&self) -> bool {
        self.margins.iter().all(|&m| m >= 0.0)
    }
}

/// Change of the objectives with one variable around the recommended design (finite
/// differences at the exploration fidelity).
#[derive(Clone, Debug)]
pub struct Sensitivity {
    /// Variable name.
    pub variable: String,
    /// Value at the recommended design, and the two values compared (a grade by its name).
    pub at: String,
    /// The lower and upper neighbour the difference is taken between.
    pub between: (String, String),
    /// Friction power change across the pair, W.
    pub d_friction_w: f64,
    /// Worst minimum film change across the pair, µm.
    pub d_h_min_um: f64,
    /// Wear proxy (endurance-weighted asperity friction energy) change across the pair, kJ/h.
    pub d_asperity_energy_kj_per_h: f64,
    /// Change per unit of the variable: (friction W, h_min µm, wear proxy kJ/h) per unit; NaN
    /// for a grade.
    pub per_unit: (f64, f64, f64),
    /// A neighbour failed: the reason.
    pub failed: Option<String>,
}

/// The local refinement of the search's best design.
#[derive(Clone, Debug)]
pub struct Refinement {
    /// Where it started (the search's lowest-friction feasible design).
    pub start: DesignResult,
    /// The method.
    pub method: RefineMethod,
    /// The best design it found (its figures), if it found one that could be simulated.
    pub best: Option<DesignResult>,
    /// Iterations (archive hits included in the evaluations).
    pub iterations: u64,
    /// Problem evaluations.
    pub evaluations: u64,
    /// Whether the method converged (else the iteration limit or a failure stopped it).
    pub converged: bool,
    /// How it ended.
    pub reason: String,
}

/// Everything `lubeopt optimize` found.
#[derive(Debug)]
pub struct OptimizationOutcome {
    /// Feasible non-dominated designs over the whole archive at the exploration fidelity, by
    /// friction power.
    pub front: Vec<DesignResult>,
    /// Front designs re-evaluated at full numerics (`confirm` of them spread along the front,
    /// the lowest-friction one first), with the index of their front design; a failed
    /// confirmation carries its reason.
    pub confirmed: Vec<(usize, Result<DesignResult, String>)>,
    /// Every design confirmed at the full-numerics fidelity so far (earlier runs included).
    pub confirmed_all: Vec<DesignResult>,
    /// With a `check_grid`: the recommendation (the lowest-friction design of `confirmed_all`
    /// that is feasible) and its figures on that grid, then, while a check is infeasible, the
    /// next candidates (at most [`MAX_CHECKS`] in all); a failed check carries its reason.
    pub check: Vec<(DesignResult, Result<DesignResult, String>)>,
    /// With `coupled_check`: the recommended design (as the report names it) and its figures
    /// with the coupled crank train at the confirmation fidelity, or why that run failed.
    pub coupled_check: Option<(DesignResult, Result<DesignResult, String>)>,
    /// Lowest-friction feasible design per grade choice (one entry when there is no grade
    /// variable), at the exploration fidelity.
    pub per_grade: Vec<(String, Option<DesignResult>)>,
    /// Sensitivities around the search's lowest-friction feasible design (the recommendation
    /// unless a neighbour of the sensitivity step beat it).
    pub sensitivities: Vec<Sensitivity>,
    /// Nelder–Mead refinement, when `refine_iterations > 0` and the search found a feasible
    /// design.
    pub refinement: Option<Refinement>,
    /// Every evaluation at the exploration fidelity: design, objectives, feasible, failure.
    pub explored: Vec<Point>,
    /// New simulations of this run (search + sensitivity + confirmation).
    pub simulations: usize,
    /// Archive rows found when the run started.
    pub resumed: usize,
    /// Wall time, s.
    pub wall_s: f64,
    /// Wall time summed over simulations (the simulator's share), s.
    pub simulator_s: f64,
    /// Exploration and full-numerics fidelity labels.
    pub fidelity: (String, String),
    /// Seed of the search.
    pub seed: u64,
}

/// Most designs simulated on the `check_grid` in one run.
pub const MAX_CHECKS: usize = 3;

/// File beside the archive keeping each simulated design's detailed figures, so that a resumed
/// run reports them without simulating again.
const FIGURES_FILE: &str = "design_figures.jsonl";

#[derive(Serialize, Deserialize)]
struct FiguresLine {
    fidelity: String,
    x: Vec<f64>,
    figures: DesignFigures,
}

fn load_figures(path: &Path) -> Vec<FiguresLine> {
    std::fs::read_to_string(path)
        .map(|t| {
            t.lines()
                .filter_map(|l| serde_json::from_str::<FiguresLine>(l).ok())
                .collect()
        })
        .unwrap_or_default()
}

/// Runs the optimization of `study` (its `[optimize]` = `spec`) with archive and outputs in
/// `out`, calling `progress` as it goes (rayon: run it inside the pool that should do the work).
///
/// # Errors
/// Bad optimizer settings, an archive of another layout, or output I/O. Failed designs are
/// outcomes (archived with their reason), never errors.
pub fn optimize(
    study: &Study,
    spec: &OptimizeSpec,
    out: &Path,
    options: &OptimizeOptions,
    progress: &(dyn Fn(Stage) + Sync),
) -> Result<(OptimizationOutcome, Vec<String>), OptimizationError> {
    let start = Instant::now();
    std::fs::create_dir_all(out).map_err(|e| OutputError::Io {
        path: out.display().to_string(),
        message: e.to_string(),
    })?;
    let layout = ArchiveLayout::new(
        variable_columns(spec),
        objective_columns(spec),
        margin_columns(spec),
    );
    let (archive, warnings) = Archive::open(out.join("evaluations.csv"), layout)?;
    let warnings: Vec<String> = warnings.iter().map(|w| w.to_string()).collect();
    let resumed = archive.len();
    let explore_fid = spec.fidelity(study);
    let full_fid = spec.confirm_fidelity(study);
    let saved = load_figures(&out.join(FIGURES_FILE));
    let preload = |p: &StudyProblem<'_>, fid: &str| {
        p.preload(
            saved
                .iter()
                .filter(|l| l.fidelity == fid)
                .map(|l| (l.x.clone(), l.figures.clone())),
        )
    };
    let explore = StudyProblem::new(study, spec, spec.explore_settings(study));
    preload(&explore, &explore_fid);
    let archived = Archived::new(explore, archive, explore_fid.clone())?;
    let settings = Nsga2Settings {
        population: spec.population,
        generations: spec.generations,
        max_evaluations: options.max_evaluations,
        seed: options.seed,
        ..Default::default()
    };
    let planned = settings.planned_evaluations();
    let search = nsga2_with_observer(&archived, &settings, |p| {
        progress(Stage::Search {
            done: p.evaluations,
            planned,
            feasible: p.feasible,
            best_w: p.best.first().copied().unwrap_or(f64::INFINITY),
        });
        std::ops::ControlFlow::Continue(())
    })?;

    // Detailed figures: this run's or saved ones, else simulated again (a resumed archive
    // written before the figures file, or after a kill).
    let details =
        |archived: &Archived<StudyProblem<'_>>, x: &[f64]| -> Result<DesignResult, String> {
            let inner = archived_problem(archived);
            let f = match inner.details(x) {
                Some(f) => f,
                None => {
                    let f = inner.simulate(x)?;
                    inner.preload([(x.to_vec(), f.clone())]);
                    f
                }
            };
            Ok(DesignResult {
                x: x.to_vec(),
                margins: inner.margins(&f),
                figures: f,
                fidelity: archived.fidelity().to_string(),
            })
        };
    // A design through the archive, then its figures at that fidelity, or why it failed.
    let evaluate =
        |archived: &Archived<StudyProblem<'_>>, x: &[f64]| -> Result<DesignResult, String> {
            match archived.evaluate(x).status {
                crate::optimize::Status::Failed(reason) => Err(reason),
                crate::optimize::Status::Ok => details(archived, x),
            }
        };
    // Sensitivities around the search's lowest-friction feasible design: the search alone
    // decides it, so a re-run (whose archive also holds these neighbours, which may move the
    // front) asks for the same neighbours and simulates nothing.
    let centre = search
        .front
        .iter()
        .min_by(|a, b| a.evaluation.objectives[0].total_cmp(&b.evaluation.objectives[0]))
        .and_then(|p| details(&archived, &p.x).ok());
    let sensitivities = match &centre {
        Some(c) => {
            progress(Stage::Sensitivity {
                planned: 2 * spec.variables.len(),
            });
            sensitivities(&archived, spec, c, &details)
        }
        None => Vec::new(),
    };
    // Nelder–Mead from the same design, friction under the constraints, grade held: a
    // deterministic sequence, so a re-run finds every design in the archive.
    let refinement = match &centre {
        Some(c) if spec.refine_iterations > 0 => {
            progress(Stage::Refine {
                iterations: spec.refine_iterations,
            });
            Some(refine(&archived, spec, c, &details)?)
        }
        _ => None,
    };
    // The front over the whole archive at this fidelity.
    let explored_points = |a: &Archive| -> Vec<Point> {
        a.records()
            .iter()
            .filter(|r| r.fidelity == explore_fid)
            .map(|r| Point {
                x: r.x.clone(),
                evaluation: r.evaluation.clone(),
            })
            .collect()
    };
    let mut front_points = non_dominated(&explored_points(&archived.archive()));
    front_points.sort_by(|p, q| p.evaluation.objectives[0].total_cmp(&q.evaluation.objectives[0]));
    let front: Vec<DesignResult> = front_points
        .par_iter()
        .filter_map(|p| details(&archived, &p.x).ok())
        .collect();

    // Per grade: the lowest-friction feasible design of each choice.
    let explored = explored_points(&archived.archive());
    let grade_of = |x: &[f64]| archived_problem(&archived).chosen_grade(x);
    let labels: Vec<String> = match spec.grade_variable() {
        Some((_, grades)) => grades.iter().map(|g| g.to_string()).collect(),
        None => vec![String::new()],
    };
    let per_grade: Vec<(String, Option<DesignResult>)> = labels
        .par_iter()
        .map(|label| {
            let best = explored
                .iter()
                .filter(|p| p.evaluation.is_feasible())
                .filter(|p| {
                    label.is_empty() || grade_of(&p.x).map(|g| g.to_string()) == Some(label.clone())
                })
                .min_by(|a, b| a.evaluation.objectives[0].total_cmp(&b.evaluation.objectives[0]));
            (
                label.clone(),
                best.and_then(|p| details(&archived, &p.x).ok()),
            )
        })
        .collect();

    let mut figures_out: Vec<FiguresLine> = Vec::new();
    let (calls_explore, archive) = close_fidelity(archived, &mut figures_out)?;

    // Confirmation at the study's own numerics.
    let full = StudyProblem::new(study, spec, spec.confirm_settings(study));
    preload(&full, &full_fid);
    let archived_full = Archived::new(full, archive, full_fid.clone())?;
    let n_confirm = options.confirm.min(front.len());
    if n_confirm > 0 {
        progress(Stage::Confirm { planned: n_confirm });
    }
    // Spread along the front (its lowest-friction end first): designs at the exploration's
    // constraint edge may fail at full numerics, the others show how much margin that costs.
    let picks: Vec<usize> = match n_confirm {
        0 => Vec::new(),
        1 => vec![0],
        k => {
            let mut v: Vec<usize> = (0..k)
                .map(|j| (j * (front.len() - 1) + (k - 1) / 2) / (k - 1))
                .collect();
            v.dedup();
            v
        }
    };
    let confirmed: Vec<(usize, Result<DesignResult, String>)> = picks
        .into_par_iter()
        .map(|i| (i, evaluate(&archived_full, &front[i].x)))
        .collect();
    // Every design ever confirmed at this fidelity (this run's and earlier runs'), with its
    // figures where they are known (this run or the figures file).
    let confirmed_all: Vec<DesignResult> = archived_full
        .archive()
        .records()
        .iter()
        .filter(|r| r.fidelity == full_fid && r.evaluation.is_ok())
        .filter_map(|r| {
            let f = archived_problem(&archived_full).details(&r.x)?;
            Some(DesignResult {
                x: r.x.clone(),
                margins: archived_problem(&archived_full).margins(&f),
                figures: f,
                fidelity: full_fid.clone(),
            })
        })
        .collect();
    let (calls_full, archive) = close_fidelity(archived_full, &mut figures_out)?;

    // The recommendation once more on the check grid (archived like every evaluation). When
    // it fails there, the next candidate is the lowest-friction confirmed design whose film
    // exceeds the limit by the film the check took off, scaled: a deterministic sequence, so
    // a re-run finds every check in the archive.
    let (check, calls_check, archive) = match (spec.check(study), recommendation(&confirmed_all)) {
        (Some((settings, check_fid)), Some(_)) => {
            let chk = StudyProblem::new(study, spec, settings);
            preload(&chk, &check_fid);
            let archived_chk = Archived::new(chk, archive, check_fid.clone())?;
            let mut candidates: Vec<&DesignResult> =
                confirmed_all.iter().filter(|c| c.feasible()).collect();
            candidates.sort_by(|a, b| {
                a.figures
                    .friction_power_w
                    .total_cmp(&b.figures.friction_power_w)
            });
            let mut checks: Vec<(DesignResult, Result<DesignResult, String>)> = Vec::new();
            let mut needed_um = spec.min_h_min_um;
            while checks.len() < MAX_CHECKS {
                let Some(&rec) = candidates.iter().find(|c| {
                    c.figures.min_h_min_um >= needed_um && !checks.iter().any(|k| k.0.x == c.x)
                }) else {
                    break;
                };
                progress(Stage::Check {
                    fidelity: check_fid.clone(),
                });
                let r = evaluate(&archived_chk, &rec.x);
                let next = match &r {
                    Ok(c) if c.feasible() => None,
                    Ok(c) if c.figures.min_h_min_um < spec.min_h_min_um => {
                        Some(spec.min_h_min_um * rec.figures.min_h_min_um / c.figures.min_h_min_um)
                    }
                    // Infeasible by another limit, or failed: the next design up the front.
                    _ => Some(needed_um.max(rec.figures.min_h_min_um) * (1.0 + 1e-9)),
                };
                checks.push((rec.clone(), r));
                match next {
                    Some(h) => needed_um = needed_um.max(h),
                    None => break,
                }
            }
            let (calls, archive) = close_fidelity(archived_chk, &mut figures_out)?;
            (checks, calls, archive)
        }
        _ => (Vec::new(), 0, archive),
    };
    // The recommendation (as the report will name it) with the coupled crank train.
    let recommended = first_feasible_check(&check)
        .or_else(|| recommendation(&confirmed_all))
        .cloned();
    let (coupled_check, calls_coupled, archive) = match (spec.coupled_check(study), recommended) {
        (Some((coupled, settings, fid)), Some(rec)) => {
            let prob = StudyProblem::new(&coupled, spec, settings);
            preload(&prob, &fid);
            let archived = Archived::new(prob, archive, fid.clone())?;
            progress(Stage::Check {
                fidelity: fid.clone(),
            });
            let r = evaluate(&archived, &rec.x);
            let (calls, archive) = close_fidelity(archived, &mut figures_out)?;
            (Some((rec, r)), calls, archive)
        }
        _ => (None, 0, archive),
    };
    write_figures(&out.join(FIGURES_FILE), &figures_out)?;
    let simulator_s = archive
        .records()
        .iter()
        .rev()
        .take(calls_explore + calls_full + calls_check + calls_coupled)
        .map(|r| r.evaluation.wall_s)
        .sum::<f64>()
        + 0.0; // an empty sum is −0.0

    Ok((
        OptimizationOutcome {
            front,
            confirmed,
            per_grade,
            sensitivities,
            refinement,
            confirmed_all,
            check,
            coupled_check,
            explored: explored_points(&archive),
            simulations: calls_explore + calls_full + calls_check + calls_coupled,
            resumed,
            wall_s: start.elapsed().as_secs_f64(),
            simulator_s,
            fidelity: (explore_fid, full_fid),
            seed: options.seed,
        },
        warnings,
    ))
}

/// What a check of a design changes: a finer grid, or the coupled crank train's loads.
#[derive(Clone, Copy)]
enum CheckKind {
    FinerGrid,
    CoupledLoads,
}

impl CheckKind {
    /// (heading, where, why a margin that disappears is not a margin).
    fn words(self) -> (&'static str, &'static str, &'static str) {
        match self {
            Self::FinerGrid => (
                "Checked on a finer grid",
                "on the finer grid",
                "its margin at `{}` is an artefact of that grid",
            ),
            Self::CoupledLoads => (
                "Checked with the coupled crank train",
                "under the coupled loads",
                "the determinate loads of `{}` do not carry its margin over to a flexible crankshaft",
            ),
        }
    }
}

/// The report's paragraph and table on a check of the recommendation: on a finer grid, or
/// with the coupled crank train.
fn check_text(
    (rec, check): &(DesignResult, Result<DesignResult, String>),
    design_label: &str,
    kind: CheckKind,
) -> String {
    let (heading, place, artefact) = kind.words();
    let c = match check {
        Ok(c) => c,
        Err(e) => {
            return format!(
            "**Its check {place} failed** ({design_label}): {e}. It is unproven beyond `{}`.\n\n",
            rec.fidelity
        )
        }
    };
    let (a, b) = (&rec.figures, &c.figures);
    let pct = |x: f64, y: f64| 100.0 * (y / x - 1.0);
    let verdict = if c.feasible() {
        "it stays feasible".to_string()
    } else {
        format!(
            "**infeasible {place}** (h_min margin {:.3} µm, p_max margin {:.1} MPa): {}",
            c.margins[0],
            c.margins[1],
            artefact.replace("{}", &rec.fidelity)
        )
    };
    let mut t = format!(
        "**{heading} (`{}`):** {} — {:.1} W ({:+.1} %), worst film {:.3} µm at MB{} in `{}` ({:+.1} %, margin {:.3} µm), p_max {:.1} MPa: {verdict}.\n\n\
         | bearing | worst h_min µm, `{}` | `{}` | change % |\n|---|---|---|---|\n",
        c.fidelity,
        design_label,
        b.friction_power_w,
        pct(a.friction_power_w, b.friction_power_w),
        b.min_h_min_um,
        b.critical_bearing,
        b.critical_condition,
        pct(a.min_h_min_um, b.min_h_min_um),
        c.margins[0],
        b.max_p_max_mpa,
        rec.fidelity,
        c.fidelity
    );
    for (i, (x, y)) in a
        .bearing_h_min_um
        .iter()
        .zip(&b.bearing_h_min_um)
        .enumerate()
    {
        t.push_str(&format!(
            "| MB{} | {x:.3} | {y:.3} | {:+.1} |\n",
            i + 1,
            pct(*x, *y)
        ));
    }
    t.push('\n');
    t
}

/// The design the report recommends: the first check that is feasible on the check grid,
/// else the lowest-friction design confirmed feasible, else the search's best.
fn final_recommendation(o: &OptimizationOutcome) -> Option<&DesignResult> {
    checked_recommendation(o)
        .or_else(|| recommendation(&o.confirmed_all))
        .or_else(|| o.front.first())
}

/// The first check that is feasible on the check grid.
fn checked_recommendation(o: &OptimizationOutcome) -> Option<&DesignResult> {
    first_feasible_check(&o.check)
}

/// The first of `checks` whose checked figures are feasible.
fn first_feasible_check(
    checks: &[(DesignResult, Result<DesignResult, String>)],
) -> Option<&DesignResult> {
    checks
        .iter()
        .find_map(|(_, c)| c.as_ref().ok().filter(|c| c.feasible()))
}

/// Ends the work at one archived fidelity: its simulation count, the archive back, and the
/// figures of its designs appended to `figures_out`.
fn close_fidelity(
    archived: Archived<StudyProblem<'_>>,
    figures_out: &mut Vec<FiguresLine>,
) -> Result<(usize, Archive), OptimizationError> {
    let calls = archived.calls();
    let fidelity = archived.fidelity().to_string();
    let (problem, archive) = archived.into_parts()?;
    figures_out.extend(
        problem
            .all_details()
            .into_iter()
            .map(|(x, figures)| FiguresLine {
                fidelity: fidelity.clone(),
                x,
                figures,
            }),
    );
    Ok((calls, archive))
}

/// The report's bold line naming a recommended design at its fidelity.
fn recommended_line(heading: &str, design: &str, c: &DesignResult) -> String {
    format!(
        "**{heading} (`{}`):** {design} — {:.1} W, worst film {:.3} µm at MB{} in `{}` (margin {:.3} µm), p_max {:.1} MPa, asperity energy {:.3} kJ/h.\n\n",
        c.fidelity,
        c.figures.friction_power_w,
        c.figures.min_h_min_um,
        c.figures.critical_bearing,
        c.figures.critical_condition,
        c.margins[0],
        c.figures.max_p_max_mpa,
        c.figures.asperity_energy_kj_per_h
    )
}

/// What a designer should take: the lowest-friction design that full numerics confirm as
/// feasible.
fn recommendation(confirmed: &[DesignResult]) -> Option<&DesignResult> {
    confirmed.iter().filter(|c| c.feasible()).min_by(|a, b| {
        a.figures
            .friction_power_w
            .total_cmp(&b.figures.friction_power_w)
    })
}

fn archived_problem<'p, 'a>(a: &'p Archived<StudyProblem<'a>>) -> &'p StudyProblem<'a> {
    a.problem()
}

/// Writes the figures file atomically (temporary file, then rename).
fn write_figures(path: &Path, lines: &[FiguresLine]) -> Result<(), OutputError> {
    let io = |e: std::io::Error| OutputError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    let mut text = String::new();
    for l in lines {
        // Non-finite figures (no roughness: h/σ infinite) do not survive JSON; such a design is
        // simulated again when needed.
        if let Ok(s) = serde_json::to_string(l) {
            text.push_str(&s);
            text.push('\n');
        }
    }
    let tmp = path.with_extension("jsonl.tmp");
    std::fs::write(&tmp, text).map_err(io)?;
    std::fs::rename(&tmp, path).map_err(io)
}

type Details<'f, 'a> =
    dyn Fn(&Archived<StudyProblem<'a>>, &[f64]) -> Result<DesignResult, String> + Sync + 'f;

/// Finite differences of friction and worst film across each variable around `best`:
/// central (±10 % of the span, shortened at a bound), or the neighbouring grades of a grade.
fn sensitivities<'a>(
    archived: &Archived<StudyProblem<'a>>,
    spec: &OptimizeSpec,
    best: &DesignResult,
    details: &Details<'_, 'a>,
) -> Vec<Sensitivity> {
    let problem = archived_problem(archived);
    let bearings = problem.study.bearings();
    (0..spec.variables.len())
        .into_par_iter()
        .map(|i| {
            let v = &spec.variables[i];
            let q = spec.quantity(i, bearings);
            let x0 = best.x[i];
            let (lo, hi) = if q == Quantity::Grade {
                ((x0 - 1.0).max(v.lower), (x0 + 1.0).min(v.upper))
            } else {
                let h = 0.1 * (v.upper - v.lower);
                ((x0 - h).max(v.lower), (x0 + h).min(v.upper))
            };
            let at = |val: f64| -> Vec<f64> {
                let mut x = best.x.clone();
                x[i] = val;
                problem.snap(&mut x);
                canonical_design(&x)
            };
            let label = |val: f64| match q {
                Quantity::Grade => problem
                    .chosen_grade(&at(val))
                    .map_or(val.to_string(), |g| g.to_string()),
                _ => format!("{val:.4}"),
            };
            let mut s = Sensitivity {
                variable: v.name.clone(),
                at: label(x0),
                between: (label(lo), label(hi)),
                d_friction_w: f64::NAN,
                d_h_min_um: f64::NAN,
                d_asperity_energy_kj_per_h: f64::NAN,
                per_unit: (f64::NAN, f64::NAN, f64::NAN),
                failed: None,
            };
            if lo == hi {
                s.failed = Some("only one value".into());
                return s;
            }
            let run = |val: f64| -> Result<DesignResult, String> {
                let x = at(val);
                let e = archived.evaluate(&x);
                match e.status {
                    crate::optimize::Status::Failed(r) => Err(r),
                    crate::optimize::Status::Ok => details(archived, &x),
                }
            };
            let (a, b) = rayon::join(|| run(lo), || run(hi));
            match (a, b) {
                (Ok(a), Ok(b)) => {
                    s.d_friction_w = b.figures.friction_power_w - a.figures.friction_power_w;
                    s.d_h_min_um = b.figures.min_h_min_um - a.figures.min_h_min_um;
                    s.d_asperity_energy_kj_per_h =
                        b.figures.asperity_energy_kj_per_h - a.figures.asperity_energy_kj_per_h;
                    if q != Quantity::Grade {
                        let span = hi - lo;
                        s.per_unit = (
                            s.d_friction_w / span,
                            s.d_h_min_um / span,
                            s.d_asperity_energy_kj_per_h / span,
                        );
                    }
                }
                (Err(e), _) | (_, Err(e)) => s.failed = Some(e),
            }
            s
        })
        .collect()
}

/// Nelder–Mead (exact penalty) or SQP (ε-constraints) on friction under the problem's margins,
/// the grade fixed at the start's choice.
fn refine<'a>(
    archived: &Archived<StudyProblem<'a>>,
    spec: &OptimizeSpec,
    start: &DesignResult,
    details: &Details<'_, 'a>,
) -> Result<Refinement, OptimizeError> {
    let bounds: Vec<Bounds> = spec
        .variables
        .iter()
        .zip(&start.x)
        .map(|(v, &x)| {
            if v.name == "grade" {
                Bounds::new(x, x)
            } else {
                Bounds::new(v.lower, v.upper)
            }
        })
        .collect();
    let single = EpsilonConstraint::new(archived, 0, Vec::new())?;
    let problem = Restricted {
        problem: single,
        bounds,
    };
    let (x, f, iterations, evaluations, converged, reason) = match spec.refine_method {
        RefineMethod::NelderMead => {
            let settings = NelderMeadSettings {
                max_iterations: spec.refine_iterations,
                restarts: 0,
                ..Default::default()
            };
            let r = nelder_mead(&problem, &start.x, &settings)?;
            (r.x, r.f, r.iterations, r.evaluations, r.converged, r.reason)
        }
        RefineMethod::Sqp => {
            // Tolerances at the level the coarse simulation resolves: a step under 0.1 % of
            // the span, or KKT residuals under 1e-3 of the friction, is noise.
            let settings = SqpSettings {
                max_iterations: spec.refine_iterations as usize,
                fd_step: Some(spec.refine_fd_step),
                step_tolerance: 1e-3,
                optimality_tolerance: 1e-3,
                constraint_tolerance: 1e-6,
                max_line_search: 8,
                ..Default::default()
            };
            let r = sqp::minimize(&problem, &start.x, &settings)?;
            (
                r.x,
                r.f,
                r.iterations as u64,
                r.evaluations as u64,
                r.converged,
                r.reason,
            )
        }
    };
    let best = if f.is_finite() {
        details(archived, &canonical_design(&x)).ok()
    } else {
        None
    };
    Ok(Refinement {
        start: start.clone(),
        method: spec.refine_method,
        best,
        iterations,
        evaluations,
        converged,
        reason,
    })
}

/// Axis label of a variable name: `clearance_um` → `clearance_um (µm)`.
fn axis(name: &str) -> String {
    let unit = [
        ("_um", "µm"),
        ("_mm2_s", "mm²/s"),
        ("_mpas", "mPa·s"),
        ("_per_gpa", "1/GPa"),
    ]
    .iter()
    .find(|(s, _)| name.ends_with(s))
    .map(|(s, u)| (name.trim_end_matches(s), *u));
    match unit {
        Some((n, u)) => format!("{} ({u})", n.replace('_', " ")),
        None => name.replace('_', " "),
    }
}

/// Writes `pareto.csv`, the plots and `report.md` into `out` (staged: all or nothing).
///
/// # Errors
/// Output I/O or plotting.
pub fn write_outputs(
    study: &Study,
    spec: &OptimizeSpec,
    outcome: &OptimizationOutcome,
    out: &Path,
) -> Result<PathBuf, OptimizationError> {
    let problem = StudyProblem::new(study, spec, spec.explore_settings(study));
    let mut stage = StagedOutput::new(out)?;
    // pareto.csv: the front at exploration fidelity, then the confirmed designs.
    let mut table = csv::Writer::from_writer(Vec::new());
    let csv_err = |e: csv::Error| OutputError::Io {
        path: "pareto.csv".into(),
        message: e.to_string(),
    };
    table.write_record(pareto_header(spec)).map_err(csv_err)?;
    let confirmed: Vec<&DesignResult> = outcome
        .confirmed
        .iter()
        .filter_map(|(_, r)| r.as_ref().ok())
        .collect();
    for d in outcome.front.iter().chain(confirmed.iter().copied()) {
        table
            .write_record(pareto_record(&problem, &d.x, &d.figures, &d.fidelity))
            .map_err(csv_err)?;
    }
    let bytes = table.into_inner().map_err(|e| OutputError::Io {
        path: "pareto.csv".into(),
        message: e.to_string(),
    })?;
    stage.write("pareto.csv", &String::from_utf8_lossy(&bytes))?;

    // Pareto front coloured by grade, with the confirmed designs.
    let grade_label = |x: &[f64]| {
        problem
            .chosen_grade(x)
            .map_or_else(|| spec.case.clone(), |g| format!("SAE {g}"))
    };
    let second = spec.second_objective;
    let mut groups: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
    for d in &outcome.front {
        let l = grade_label(&d.x);
        let p = (second.figure(&d.figures), d.figures.friction_power_w);
        match groups.iter_mut().find(|g| g.0 == l) {
            Some(g) => g.1.push(p),
            None => groups.push((l, vec![p])),
        }
    }
    let mut markers: Vec<Series> = groups
        .into_iter()
        .map(|(label, points)| Series {
            label: format!("front, {label} ({})", outcome.fidelity.0),
            points,
        })
        .collect();
    if !confirmed.is_empty() {
        markers.push(Series {
            label: format!("confirmed ({})", outcome.fidelity.1),
            points: confirmed
                .iter()
                .map(|d| (second.figure(&d.figures), d.figures.friction_power_w))
                .collect(),
        });
    }
    // The limit on the second objective, as a vertical line over the front's friction.
    let limit_at = match second {
        SecondObjective::MinHMin => Some((spec.min_h_min_um, "h_min limit", "µm")),
        SecondObjective::AsperityEnergy => spec
            .max_asperity_energy_kj_per_h
            .map(|e| (e, "wear-proxy limit", "kJ/h")),
    };
    let limit: Vec<Series> = limit_at
        .map(|(x, what, unit)| Series {
            label: format!("{what} {x} {unit}"),
            points: {
                let ys = outcome.front.iter().map(|d| d.figures.friction_power_w);
                let (lo, hi) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |a, y| {
                    (a.0.min(y), a.1.max(y))
                });
                if lo.is_finite() {
                    vec![(x, lo), (x, hi)]
                } else {
                    Vec::new()
                }
            },
        })
        .into_iter()
        .collect();
    let p = stage.path("pareto.svg");
    let title = match second {
        SecondObjective::MinHMin => {
            "Endurance-weighted friction vs worst minimum film (feasible non-dominated designs)"
        }
        SecondObjective::AsperityEnergy => {
            "Endurance-weighted friction vs wear proxy (feasible non-dominated designs)"
        }
    };
    scatter_plot(
        &p,
        title,
        second.axis(),
        "friction power (W)",
        &markers,
        &limit,
    )?;

    // Friction against each continuous variable over every explored design.
    let mut plots = vec!["pareto.svg".to_string()];
    for (i, v) in spec.variables.iter().enumerate() {
        if v.name == "grade" {
            continue;
        }
        let (mut feas, mut infeas) = (Vec::new(), Vec::new());
        for pnt in outcome.explored.iter().filter(|p| p.evaluation.is_ok()) {
            let xy = (pnt.x[i], pnt.evaluation.objectives[0]);
            if pnt.evaluation.is_feasible() {
                feas.push(xy);
            } else {
                infeas.push(xy);
            }
        }
        // In the order of the values, not of the archive (whose rows come in the order the
        // parallel evaluations finished): the same study gives the same file.
        for pts in [&mut feas, &mut infeas] {
            pts.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
        }
        let file = format!("friction_vs_{}.svg", v.name);
        let p = stage.path(&file);
        scatter_plot(
            &p,
            &format!("Friction power over {} (every design explored)", v.name),
            &axis(&v.name),
            "friction power (W)",
            &[
                Series {
                    label: "feasible".into(),
                    points: feas,
                },
                Series {
                    label: "infeasible".into(),
                    points: infeas,
                },
            ],
            &[],
        )?;
        plots.push(file);
    }

    // h_min margin per bearing of the recommended design (the report's: checked, else
    // confirmed, else the search's best), at each fidelity it was simulated at.
    if let Some(best) = final_recommendation(outcome) {
        let runs: Vec<&DesignResult> = outcome
            .confirmed_all
            .iter()
            .chain(outcome.check.iter().filter_map(|(_, c)| c.as_ref().ok()))
            .chain(outcome.front.iter())
            .filter(|d| d.x == best.x)
            .fold(Vec::new(), |mut v, d| {
                if !v.iter().any(|e: &&DesignResult| e.fidelity == d.fidelity) {
                    v.push(d);
                }
                v
            });
        let series: Vec<Series> = runs
            .iter()
            .map(|d| Series {
                label: format!("margin, {}", d.fidelity),
                points: d
                    .figures
                    .bearing_h_min_um
                    .iter()
                    .enumerate()
                    .map(|(b, h)| ((b + 1) as f64, h - spec.min_h_min_um))
                    .collect(),
            })
            .collect();
        let n = best.figures.bearing_h_min_um.len() as f64;
        let p = stage.path("h_min_margin_by_bearing.svg");
        scatter_plot(
            &p,
            "Recommended design: worst h_min − limit per main bearing (all conditions)",
            "main bearing",
            "h_min margin (µm)",
            &series,
            &[Series {
                label: "limit".into(),
                points: vec![(0.8, 0.0), (n + 0.2, 0.0)],
            }],
        )?;
        plots.push("h_min_margin_by_bearing.svg".into());
    }
    stage.write("report.md", &report(study, spec, outcome, &problem, &plots))?;
    Ok(stage.commit()?)
}

fn design_text(problem: &StudyProblem<'_>, spec: &OptimizeSpec, x: &[f64]) -> String {
    spec.variables
        .iter()
        .zip(x)
        .map(|(v, &val)| {
            if v.name == "grade" {
                format!(
                    "grade {}",
                    problem
                        .chosen_grade(x)
                        .map_or(String::new(), |g| g.to_string())
                )
            } else {
                format!("{} {val:.4}", v.name)
            }
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// The Markdown report: every statement computed from the outcome.
fn report(
    study: &Study,
    spec: &OptimizeSpec,
    o: &OptimizationOutcome,
    problem: &StudyProblem<'_>,
    plots: &[String],
) -> String {
    let mut r = format!(
        "# {} — design optimization\n\n{}\n\n",
        study.name,
        study.description.trim()
    );
    let feasible = o
        .explored
        .iter()
        .filter(|p| p.evaluation.is_feasible())
        .count();
    let failed: Vec<&Point> = o
        .explored
        .iter()
        .filter(|p| !p.evaluation.is_ok())
        .collect();
    r.push_str(&format!(
        "NSGA-II (population {}, generations {}), seed {}; {} designs in the archive at the exploration fidelity `{}` ({} feasible, {} failed); {} new simulations this run ({} archive rows resumed); wall time {:.0} s, of which the simulator {:.0} s of thread time.\n\n",
        spec.population, spec.generations, o.seed, o.explored.len(), o.fidelity.0, feasible, failed.len(), o.simulations, o.resumed, o.wall_s, o.simulator_s
    ));
    r.push_str(&format!(
        "Objectives: endurance-weighted friction power, hydraulic + asperity (minimise), and {}. Constraints: h_min ≥ {} µm, p_max ≤ {} MPa",
        spec.second_objective
            .description(study.bearings(), study.conditions.len()),
        spec.min_h_min_um,
        spec.max_p_max_mpa
    ));
    if let Some(e) = spec.max_asperity_energy_kj_per_h {
        r.push_str(&format!(", asperity friction energy ≤ {e} kJ/h"));
    }
    if let Some(l) = spec.min_film_ratio {
        r.push_str(&format!(", h_min/σ ≥ {l}"));
    }
    r.push_str(". An oil outside its SAE J300 grade (KV100 window, HTHS minimum) is infeasible and not simulated.\n\n");
    r.push_str("Variables: ");
    r.push_str(
        &spec
            .variables
            .iter()
            .map(|v| match &v.choices {
                Some(c) => format!("`grade` ∈ {{{}}}", c.join(", ")),
                None => format!("`{}` ∈ [{}, {}]", v.name, v.lower, v.upper),
            })
            .collect::<Vec<_>>()
            .join(", "),
    );
    r.push_str(&format!(". Oil case `{}`.\n\n", spec.case));

    r.push_str("## Recommendation\n\n");
    match o.front.first() {
        Some(b) => {
            let f = &b.figures;
            r.push_str(&format!(
                "Lowest-friction feasible design: **{}** — {:.1} W ({:.1} W hydraulic, {:.3} W asperity), worst film {:.3} µm at MB{} in `{}` (margin {:.3} µm), p_max {:.1} MPa, h_min/σ {:.2}, asperity energy {:.3} kJ/h; oil {} KV100 {:.2} mm²/s, HTHS {:.2} mPa·s.\n\n",
                design_text(problem, spec, &b.x),
                f.friction_power_w, f.hydraulic_power_w, f.asperity_power_w, f.min_h_min_um,
                f.critical_bearing, f.critical_condition, b.margins[0], f.max_p_max_mpa,
                f.min_film_ratio, f.asperity_energy_kj_per_h,
                f.grade.clone().unwrap_or_else(|| "(no grade)".into()), f.kv100_mm2_s, f.hths_mpas
            ));
            if let Some((_, c)) = o.confirmed.iter().find(|(i, _)| *i == 0) {
                match c {
                    Ok(c) => r.push_str(&format!(
                        "At full numerics (`{}`) it gives {:.1} W and a worst film of {:.3} µm ({}): {:+.1} % friction and {:+.1} % film against the exploration.\n\n",
                        o.fidelity.1, c.figures.friction_power_w, c.figures.min_h_min_um,
                        if c.feasible() { "feasible" } else { "**infeasible at full numerics**" },
                        100.0 * (c.figures.friction_power_w / f.friction_power_w - 1.0),
                        100.0 * (c.figures.min_h_min_um / f.min_h_min_um - 1.0)
                    )),
                    Err(e) => r.push_str(&format!("Its confirmation at full numerics failed: {e}.\n\n")),
                }
            }
            match recommendation(&o.confirmed_all) {
                Some(c) => r.push_str(&recommended_line(
                    "Recommended, feasible at full numerics",
                    &design_text(problem, spec, &c.x),
                    c,
                )),
                None if !o.confirmed_all.is_empty() => r.push_str("**No confirmed design is feasible at full numerics**: the exploration grid over-predicts the film near the limit; confirm more designs (`--confirm N`) or raise `min_h_min_um` for the search.\n\n"),
                None => {}
            }
            for check in &o.check {
                r.push_str(&check_text(
                    check,
                    &design_text(problem, spec, &check.0.x),
                    CheckKind::FinerGrid,
                ));
            }
            if let Some((first, _)) = o.check.first() {
                match checked_recommendation(o) {
                    Some(c) if c.x == first.x => {}
                    Some(c) => r.push_str(&recommended_line(
                        "Recommended, feasible on the check grid too",
                        &design_text(problem, spec, &c.x),
                        c,
                    )),
                    None => r.push_str(&format!(
                        "**No checked design is feasible on the check grid** ({} checked): take the confirmed design with the most film, raise `min_h_min_um`, or confirm on the finer grid.\n\n",
                        o.check.len()
                    )),
                }
            }
            if let Some(check) = &o.coupled_check {
                r.push_str(&check_text(
                    check,
                    &design_text(problem, spec, &check.0.x),
                    CheckKind::CoupledLoads,
                ));
                r.push_str("The coupled check informs and does not change the recommendation. The flexible crankshaft tilts the journals (up to about 350 µrad at the end bearings under firing), and a tilted journal loads the bearing edge: there the film closes into the asperities (an h_min below zero means the mean surfaces overlap, which the mixed-lubrication model allows up to 2σ). That edge film is grid-converged to about 0.1 µm, the edge pressure of a rigid shell is not (at 1900 rpm, 15W40, 55 µm, MB1: −0.08 / −0.10 / −0.14 µm and 607 / 933 / 1705 MPa on 8 × 64 / 12 × 120 / 24 × 240, BENCHMARKS.md, session 21). Judge a design under coupled loads with elastic shells (`[main_bearings] elastic_layer_mm` or an FE compliance), which bound the edge pressure, and with the shells' edge relief (`edge_relief_um`).\n\n");
            }
            r.push_str("Worst film per main bearing (over all conditions) of this design:\n\n| bearing | worst h_min µm | margin µm | condition |\n|---|---|---|---|\n");
            for (i, (h, c)) in f.bearing_h_min_um.iter().zip(&f.bearing_condition).enumerate() {
                r.push_str(&format!(
                    "| MB{} | {h:.3} | {:.3} | {c} |\n",
                    i + 1,
                    h - spec.min_h_min_um
                ));
            }
            r.push('\n');
        }
        None => r.push_str("No feasible design was found within the budget: widen the bounds, relax a limit, or raise the budget.\n\n"),
    }

    if spec.grade_variable().is_some() {
        r.push_str("## Recommended design per oil grade\n\n| grade | design | friction W | hydraulic W | asperity W | worst h_min µm | critical |\n|---|---|---|---|---|---|---|\n");
        for (g, d) in &o.per_grade {
            match d {
                Some(d) => r.push_str(&format!(
                    "| {g} | {} | {:.1} | {:.1} | {:.3} | {:.3} | MB{} at {} |\n",
                    design_text(problem, spec, &d.x),
                    d.figures.friction_power_w,
                    d.figures.hydraulic_power_w,
                    d.figures.asperity_power_w,
                    d.figures.min_h_min_um,
                    d.figures.critical_bearing,
                    d.figures.critical_condition
                )),
                None => r.push_str(&format!(
                    "| {g} | no feasible design explored | | | | | |\n"
                )),
            }
        }
        r.push('\n');
    }

    if !o.sensitivities.is_empty() {
        r.push_str(&format!("## Sensitivities around the search's best design (finite differences at `{}`)\n\n| variable | at | between | Δ friction W | Δ worst h_min µm | Δ wear proxy kJ/h | per unit: W, µm, kJ/h |\n|---|---|---|---|---|---|---|\n", o.fidelity.0));
        for s in &o.sensitivities {
            match &s.failed {
                Some(e) => r.push_str(&format!(
                    "| {} | {} | {} – {} | — | — | — | {e} |\n",
                    s.variable, s.at, s.between.0, s.between.1
                )),
                None => r.push_str(&format!(
                    "| {} | {} | {} – {} | {:+.2} | {:+.4} | {:+.4} | {} |\n",
                    s.variable,
                    s.at,
                    s.between.0,
                    s.between.1,
                    s.d_friction_w,
                    s.d_h_min_um,
                    s.d_asperity_energy_kj_per_h,
                    if s.per_unit.0.is_nan() {
                        "—".to_string()
                    } else {
                        format!(
                            "{:+.4}, {:+.5}, {:+.5}",
                            s.per_unit.0, s.per_unit.1, s.per_unit.2
                        )
                    }
                )),
            }
        }
        r.push_str(match spec.second_objective {
            SecondObjective::MinHMin => "\nA variable whose Δ friction and Δ h_min have the same sign trades friction against film (less friction, less film); one with opposite signs has a direction that improves both, so a recommendation that is not at that variable's bound is held there by another limit, worth checking.\n\n",
            SecondObjective::AsperityEnergy => "\nA variable whose Δ friction and Δ wear proxy have opposite signs trades friction against wear; one with the same sign has a direction that improves both, so a recommendation that is not at that variable's bound is held there by another limit, worth checking.\n\n",
        });
    }

    if let Some(f) = &o.refinement {
        r.push_str(&format!(
            "## Local refinement ({}, grade held)\n\nFrom the search's best design ({}: {:.1} W, worst film {:.3} µm), {} iterations and {} evaluations ({}; {}).\n\n",
            match f.method {
                RefineMethod::NelderMead => "Nelder–Mead, exact penalty on the constraints",
                RefineMethod::Sqp => "SQP with clarabel QPs, forward-difference gradients, the limits as ε-constraints",
            },
            design_text(problem, spec, &f.start.x),
            f.start.figures.friction_power_w,
            f.start.figures.min_h_min_um,
            f.iterations,
            f.evaluations,
            if f.converged { "converged" } else { "stopped by the iteration limit" },
            f.reason
        ));
        match &f.best {
            Some(b) => r.push_str(&format!(
                "Best found: {} — {:.1} W ({:+.2} %), worst film {:.3} µm, {}.\n\n",
                design_text(problem, spec, &b.x),
                b.figures.friction_power_w,
                100.0 * (b.figures.friction_power_w / f.start.figures.friction_power_w - 1.0),
                b.figures.min_h_min_um,
                if b.feasible() {
                    "feasible"
                } else {
                    "infeasible"
                }
            )),
            None => r.push_str("No design of the refinement could be simulated.\n\n"),
        }
    }
    r.push_str(&format!(
        "## Pareto front ({} feasible non-dominated designs at `{}`)\n\n| design | friction W | hydraulic W | asperity W | worst h_min µm | asperity energy kJ/h | p_max MPa | critical |\n|---|---|---|---|---|---|---|---|\n",
        o.front.len(),
        o.fidelity.0
    ));
    for d in &o.front {
        r.push_str(&format!(
            "| {} | {:.1} | {:.1} | {:.3} | {:.3} | {:.4} | {:.1} | MB{} at {} |\n",
            design_text(problem, spec, &d.x),
            d.figures.friction_power_w,
            d.figures.hydraulic_power_w,
            d.figures.asperity_power_w,
            d.figures.min_h_min_um,
            d.figures.asperity_energy_kj_per_h,
            d.figures.max_p_max_mpa,
            d.figures.critical_bearing,
            d.figures.critical_condition
        ));
    }
    if !o.confirmed.is_empty() {
        let ok: Vec<(f64, f64)> = o
            .confirmed
            .iter()
            .filter_map(|(i, c)| c.as_ref().ok().map(|c| (&o.front[*i], c)))
            .map(|(e, c)| {
                (
                    c.figures.friction_power_w / e.figures.friction_power_w - 1.0,
                    c.figures.min_h_min_um / e.figures.min_h_min_um - 1.0,
                )
            })
            .collect();
        let still = o
            .confirmed
            .iter()
            .filter(|(_, c)| c.as_ref().is_ok_and(|c| c.feasible()))
            .count();
        // The feasible confirmed designs that no other feasible confirmed one dominates at
        // full numerics (friction down, worst film up).
        let feasible_full: Vec<[f64; 2]> = o
            .confirmed
            .iter()
            .filter_map(|(_, c)| c.as_ref().ok().filter(|c| c.feasible()))
            .map(|c| spec.objectives(&c.figures))
            .collect();
        let non_dominated = feasible_full
            .iter()
            .filter(|a| {
                !feasible_full
                    .iter()
                    .any(|b| crate::optimize::pareto::dominates(b, a.as_slice()))
            })
            .count();
        let mean = |f: &dyn Fn(&(f64, f64)) -> f64| {
            100.0 * ok.iter().map(f).sum::<f64>() / ok.len().max(1) as f64
        };
        r.push_str(&format!(
            "\n## Confirmed at full numerics (`{}`)\n\n{} of {} front designs (spread along the front) confirmed, {} still feasible, {non_dominated} of those non-dominated among themselves at full numerics. Full numerics against exploration: friction {:+.1} % on average (range {:+.1} to {:+.1} %), worst film {:+.1} % on average.\n\n| design | friction W | worst h_min µm | asperity energy kJ/h | feasible |\n|---|---|---|---|---|\n",
            o.fidelity.1,
            ok.len(),
            o.confirmed.len(),
            still,
            mean(&|d| d.0),
            100.0 * ok.iter().map(|d| d.0).fold(f64::INFINITY, f64::min),
            100.0 * ok.iter().map(|d| d.0).fold(f64::NEG_INFINITY, f64::max),
            mean(&|d| d.1)
        ));
        for (i, c) in &o.confirmed {
            match c {
                Ok(c) => r.push_str(&format!(
                    "| {} | {:.1} | {:.3} | {:.4} | {} |\n",
                    design_text(problem, spec, &o.front[*i].x),
                    c.figures.friction_power_w,
                    c.figures.min_h_min_um,
                    c.figures.asperity_energy_kj_per_h,
                    c.feasible()
                )),
                Err(e) => r.push_str(&format!(
                    "| {} | failed: {e} | | | |\n",
                    design_text(problem, spec, &o.front[*i].x)
                )),
            }
        }
    }
    if !failed.is_empty() {
        r.push_str(&format!(
            "\n## Failed evaluations ({})\n\nTreated as infeasible; the search went on.\n\n",
            failed.len()
        ));
        for p in failed.iter().take(20) {
            if let crate::optimize::Status::Failed(reason) = &p.evaluation.status {
                r.push_str(&format!(
                    "- {}: {reason}\n",
                    design_text(problem, spec, &p.x)
                ));
            }
        }
    }
    r.push_str(&format!("\nPlots: {}. Tables: `pareto.csv` (front, then confirmed rows), `evaluations.csv` (every evaluation, the archive a re-run resumes from).\n", plots.iter().map(|p| format!("`{p}`")).collect::<Vec<_>>().join(", ")));
    r.push_str(&format!("\n## Limits of this study\n\n- The search runs on a coarse grid and crank-angle step; the confirmed rows show how far full numerics move the figures.\n- {}\n- Film isothermal per bearing and condition (the study's `[thermal]` model).\n- A `grade` choice takes the database's representative oil of that grade (typical data, not a product); continuous oil variables refit the Vogel law through KV40, KV100 and HTHS, with the parameters that are not variables following KV100 in the base oil's proportions.\n- Sensitivities are finite differences of coarse-grid figures over ±10 % of each span: they show direction and size, not exact slopes.\n- Uniform grids: where a feed groove lies in a bearing's loaded zone (the default engine's end bearings near 400°), the film next to the groove converges slowly with the circumferential cells (one such bearing: 1.67 µm on 120 cells, 1.30 µm on 960; BENCHMARKS.md, session 13). A critical film there is optimistic: `check_grid` re-simulates the recommendation on a finer grid (its section above), and even 480 cells around still over-predict such a film by about 8 % against 960 (one bearing alone: 1.41 against 1.30 µm); the groove position (`groove_center_deg`) is the design answer (6.1 µm for the same bearing with its groove out of the loaded zone).\n",
        match study.numerics.load_model {
            super::LoadModel::Determinate => "Main-bearing loads are statically determinate (each throw's force split between its two bearings; no crankshaft flexibility), journals aligned (no tilt), the housing rigid, counterweights neglected.",
            super::LoadModel::Coupled => "Main-bearing loads come from the flexible crankshaft (an equivalent Timoshenko beam, Craig–Bampton reduced) on the seven films, with journal tilts and film moments; with rigid shells the edge pressure under a tilted journal is not grid-converged (the edge film is, to about 0.1 µm).",
        }
    ));
    r
}
