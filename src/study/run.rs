//! Simulating operating conditions of a study: main-bearing loads from the crank train, then
//! every main bearing through engine cycles until periodic, the bearings in parallel (rayon).
//!
//! Load models (`numerics.load_model`):
//! - `determinate`: each throw's force halved between its two neighbouring main bearings (the
//!   paper's simple-beam check); each bearing runs its own cycles, journals aligned;
//! - `coupled`: the flexible crankshaft (`[crankshaft]`, Craig–Bampton reduced) on the seven
//!   films, one Newton solve over all journal translations and tilts per step
//!   ([`crate::crank_train`]); the loads are whatever the shaft and films share out.
//!
//! Counterweights are neglected (as in `engine/`), the housing is rigid and each film
//! isothermal at its temperature: supply + the condition's given rise, or the rise of a global
//! heat balance per bearing (`[thermal]`, see [`super::thermal`]), iterated on the balance
//! grid with the determinate loads (for either load model) before the run at the study's
//! numerics.

use super::thermal::{
    solve_heat_balance, BalancePoint, HeatBalance, HeatBalanceError, ThermalModel,
};
use super::{Condition, DesignOverrides, LoadModel, OilCase, Study, StudyError};
use crate::crank_train::{run_crank_train, CrankTrainResult, CrankTrainSettings};
use crate::cycle::{run_cycles, CycleError, CycleResult, CycleSettings, LoadDiagram};
use crate::engine::{determinate_bearing_loads, throw_forces};
use crate::film::{FilmPattern, FilmSettings, FilmSolver, Grid};
use rayon::prelude::*;
use std::f64::consts::PI;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// Numerics of a run (the study's, possibly coarsened for exploration).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunSettings {
    /// Film grid.
    pub grid: Grid,
    /// Crank-angle step, degrees.
    pub step_deg: f64,
    /// Most cycles per bearing.
    pub max_cycles: usize,
    /// Periodicity tolerance (fraction of clearance).
    pub periodicity: f64,
}

impl RunSettings {
    /// The study's own numerics.
    pub fn of(study: &Study) -> Self {
        Self {
            grid: study.grid(),
            step_deg: study.numerics.step_deg,
            max_cycles: study.numerics.max_cycles,
            periodicity: study.numerics.periodicity,
        }
    }
}

/// Errors of a run.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The study data.
    #[error(transparent)]
    Study(#[from] StudyError),
    /// A capability that is not available yet.
    #[error("{0}")]
    NotAvailable(String),
    /// A bearing's cycle run failed.
    #[error("main bearing {bearing} at {condition} ({case}): {source}")]
    Bearing {
        /// Bearing number (1-based).
        bearing: usize,
        /// Condition name.
        condition: String,
        /// Oil case name.
        case: String,
        /// What failed.
        #[source]
        source: CycleError,
    },
    /// The coupled crank train failed.
    #[error("crank train at {condition}: {source}")]
    CrankTrain {
        /// Condition name.
        condition: String,
        /// What failed.
        #[source]
        source: crate::crank_train::CrankTrainError,
    },
    /// A bearing's heat balance has no answer.
    #[error("main bearing {bearing} at {condition} ({case}): {source}")]
    Thermal {
        /// Bearing number (1-based).
        bearing: usize,
        /// Condition name.
        condition: String,
        /// Oil case name.
        case: String,
        /// What failed.
        #[source]
        source: Box<HeatBalanceError<CycleError>>,
    },
}

/// One main bearing's run.
#[derive(Clone, Debug)]
pub struct BearingRun {
    /// Bearing number, 1 (free end) … 7 (flywheel end).
    pub bearing: usize,
    /// Its load diagram (bearing frame, the force the journal puts on the film).
    pub load: LoadDiagram,
    /// The periodic cycle.
    pub cycle: CycleResult,
    /// Radial clearance, m (for orbits in clearance units).
    pub clearance_m: f64,
    /// Effective film temperature, °C.
    pub film_temperature_c: f64,
    /// The heat balance that set it (`None`: the condition's given rise).
    pub heat_balance: Option<HeatBalance>,
    /// `Some((bearing, shift_deg))`: not simulated; this is that (1-based) bearing's periodic
    /// cycle delayed by the shift, because its film problem and load diagram are the same up
    /// to the shift (`numerics.reuse_shifted_bearings`).
    pub shifted_from: Option<(usize, f64)>,
}

/// One operating condition with one oil case.
#[derive(Clone, Debug)]
pub struct ConditionRun {
    /// Condition name.
    pub condition: String,
    /// Oil case name.
    pub case: String,
    /// Engine speed, rpm.
    pub speed_rpm: f64,
    /// Endurance-cycle share, %.
    pub time_share_pct: f64,
    /// Oil supply temperature, °C.
    pub supply_temperature_c: f64,
    /// Effective film temperature, mean over the bearings, °C.
    pub film_temperature_c: f64,
    /// Per bearing, MB1 first.
    pub bearings: Vec<BearingRun>,
    /// How the crank train converged (coupled loads only).
    pub crank_train: Option<TrainNumerics>,
    /// Wall time, s.
    pub wall_s: f64,
}

/// How a coupled run's crank train converged: what to look at when a run is slow or its
/// answers look odd.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct TrainNumerics {
    /// Start-up cycles on coarser films before the cycles on the run's grid.
    pub startup_cycles: usize,
    /// Cycles on the run's grid.
    pub cycles: usize,
    /// Newton iterations of the train over the last cycle (bordered iterations that fell
    /// back to the nested step included).
    pub newton_iterations: usize,
    /// Steps of the last cycle whose bordered iterations did not converge (taken by the
    /// nested Newton step instead).
    pub bordered_fallbacks: usize,
    /// Steps of the last cycle retaken in sub-steps.
    pub substepped_steps: usize,
    /// Wall time in the films over the whole run, s.
    pub film_wall_s: f64,
}

impl TrainNumerics {
    fn of(r: &CrankTrainResult) -> Self {
        Self {
            startup_cycles: r.startup_cycles,
            cycles: r.cycles,
            newton_iterations: r.newton_iterations,
            bordered_fallbacks: r.bordered_fallbacks,
            substepped_steps: r.substepped_steps,
            film_wall_s: r.support_wall_s,
        }
    }
}

impl ConditionRun {
    /// Cycle-mean hydraulic friction power summed over the bearings, W.
    pub fn hydraulic_power_w(&self) -> f64 {
        self.bearings
            .iter()
            .map(|b| b.cycle.summary.mean_hydraulic_power_w)
            .sum()
    }

    /// Cycle-mean asperity friction power summed over the bearings, W.
    pub fn asperity_power_w(&self) -> f64 {
        self.bearings
            .iter()
            .map(|b| b.cycle.summary.mean_asperity_power_w)
            .sum()
    }

    /// Smallest cycle minimum film over the bearings, m, and the bearing (1-based).
    pub fn min_h_min(&self) -> (f64, usize) {
        self.bearings
            .iter()
            .map(|b| (b.cycle.summary.min_h_min_m, b.bearing))
            .fold((f64::INFINITY, 0), |a, b| if b.0 < a.0 { b } else { a })
    }

    /// Largest peak pressure over the bearings, Pa.
    pub fn max_p_max_pa(&self) -> f64 {
        self.bearings
            .iter()
            .map(|b| b.cycle.summary.max_p_max_pa)
            .fold(0.0, f64::max)
    }

    /// Whether every bearing reached periodicity.
    pub fn periodic(&self) -> bool {
        self.bearings.iter().all(|b| b.cycle.periodic)
    }
}

/// Cycle-mean contact ratio of a bearing's periodic cycle.
pub fn mean_contact_ratio(c: &CycleResult) -> f64 {
    let n = c.steps.len().max(1) as f64;
    c.steps.iter().map(|s| s.contact_ratio).sum::<f64>() / n
}

/// The statically determinate main-bearing load diagrams of a condition (bearing frame),
/// sampled every 0.5° — the loads of `load_model = "determinate"`, and those the heat balance
/// of either load model uses.
pub fn bearing_loads(study: &Study, condition: &Condition) -> Result<Vec<LoadDiagram>, RunError> {
    let engine = study.engine();
    let trace = study.pressure_trace(condition)?;
    let omega = condition.speed_rpm * PI / 30.0;
    Ok(determinate_bearing_loads(
        &engine,
        omega,
        |_, deg| trace.at(deg),
        0.5,
    ))
}

/// Runs every main bearing of `condition` with oil `case` (and the design's changes) to a
/// periodic cycle, in parallel on the current rayon pool. `progress` receives the fraction
/// done (0…1) from any thread.
pub fn run_condition(
    study: &Study,
    condition: &Condition,
    case: &OilCase,
    design: &DesignOverrides,
    settings: RunSettings,
    progress: &(dyn Fn(f64) + Sync),
) -> Result<ConditionRun, RunError> {
    let start = Instant::now();
    let loads = bearing_loads(study, condition)?;
    let pattern = Arc::new(
        FilmPattern::new(settings.grid)
            .map_err(|e| RunError::NotAvailable(format!("grid: {e}")))?,
    );
    let nb = loads.len();
    let done: Vec<AtomicU64> = (0..nb).map(|_| AtomicU64::new(0)).collect();
    let report = |i: usize, f: f64| {
        done[i].store(f.to_bits(), Ordering::Relaxed);
        let total: f64 = done
            .iter()
            .map(|d| f64::from_bits(d.load(Ordering::Relaxed)))
            .sum();
        progress(total / nb as f64);
    };
    let cycle_settings = CycleSettings {
        step_deg: settings.step_deg,
        max_cycles: settings.max_cycles,
        periodicity_tolerance: settings.periodicity,
        ..Default::default()
    };
    let thermal = &study.thermal;
    let balance_pattern = match thermal.model {
        ThermalModel::Given => None,
        ThermalModel::HeatBalance => Some(Arc::new(
            FilmPattern::new(thermal.balance_grid())
                .map_err(|e| RunError::NotAvailable(format!("thermal.grid: {e}")))?,
        )),
    };
    let balance_settings = CycleSettings {
        step_deg: thermal.step_deg,
        max_cycles: thermal.max_cycles,
        periodicity_tolerance: settings.periodicity,
        ..Default::default()
    };
    let given_c = condition.oil_temperature_c + condition.temperature_rise_c;
    let fail = |bearing: usize, source: CycleError| RunError::Bearing {
        bearing,
        condition: condition.name.clone(),
        case: case.name.clone(),
        source,
    };
    let film_settings = FilmSettings {
        keep_fields: false,
        ..Default::default()
    };
    let film_error = |e| CycleError::Film {
        crank_deg: 0.0,
        cycle: 0,
        source: e,
    };
    // Bearings that repeat an earlier one up to a crank-angle shift: their heat balance (on the
    // determinate loads, either load model) and, with determinate loads, their cycles are
    // that bearing's.
    let twins = if study.numerics.reuse_shifted_bearings {
        let problems: Vec<_> = (1..=nb)
            .map(|b| study.bearing_problem_at(b, condition, case, design, settings.grid, given_c))
            .collect();
        shifted_twins(&loads, |i, j| problems[i] == problems[j], settings.step_deg)
    } else {
        vec![None; nb]
    };
    // The film temperature per bearing: given, or the heat balance on the balance grid (with
    // the determinate loads for either load model).
    let mut temperatures: Vec<(f64, Option<HeatBalance>)> = loads
        .par_iter()
        .enumerate()
        .map(|(i, load)| {
            let bearing = i + 1;
            let Some(bp) = &balance_pattern else {
                return Ok((given_c, None));
            };
            if twins[i].is_some() {
                return Ok((f64::NAN, None)); // filled in from its twin below
            }
            let oil = study.oil(case, design);
            let hb = solve_heat_balance(
                condition.oil_temperature_c,
                condition.temperature_rise_c,
                thermal,
                |t| {
                    let problem = study.bearing_problem_at(
                        bearing,
                        condition,
                        case,
                        design,
                        thermal.balance_grid(),
                        t,
                    );
                    let mut solver =
                        FilmSolver::new(problem, bp.clone(), film_settings).map_err(film_error)?;
                    let r = run_cycles(&mut solver, load, balance_settings, |_| {})?;
                    Ok(BalancePoint {
                        power_w: r.summary.mean_hydraulic_power_w + r.summary.mean_asperity_power_w,
                        flow_m3_s: r.summary.mean_edge_flow_m3_s,
                        density_kg_m3: oil.density_kg_m3(t),
                    })
                },
            )
            .map_err(|source| RunError::Thermal {
                bearing,
                condition: condition.name.clone(),
                case: case.name.clone(),
                source: Box::new(source),
            })?;
            Ok((hb.film_temperature_c, Some(hb)))
        })
        .collect::<Result<_, RunError>>()?;
    for i in 0..nb {
        if let Some((j, _)) = twins[i] {
            temperatures[i] = temperatures[j];
        }
    }
    let solver_of = |i: usize| -> Result<FilmSolver, RunError> {
        let problem = study.bearing_problem_at(
            i + 1,
            condition,
            case,
            design,
            settings.grid,
            temperatures[i].0,
        );
        FilmSolver::new(problem, pattern.clone(), film_settings)
            .map_err(|e| fail(i + 1, film_error(e)))
    };
    let bearing_run =
        |i: usize, load: LoadDiagram, cycle: CycleResult, solver: &FilmSolver| BearingRun {
            bearing: i + 1,
            load,
            cycle,
            clearance_m: solver.problem().geometry.clearance_m,
            film_temperature_c: temperatures[i].0,
            heat_balance: temperatures[i].1,
            shifted_from: None,
        };
    let mut numerics = None;
    let bearings: Vec<BearingRun> = match study.numerics.load_model {
        LoadModel::Determinate => {
            let mut runs: Vec<Option<BearingRun>> = loads
                .par_iter()
                .enumerate()
                .map(|(i, load)| {
                    if twins[i].is_some() {
                        report(i, 1.0);
                        return Ok(None);
                    }
                    let mut solver = solver_of(i)?;
                    let cycle = run_cycles(&mut solver, load, cycle_settings, |f| report(i, f))
                        .map_err(|e| fail(i + 1, e))?;
                    Ok(Some(bearing_run(i, load.clone(), cycle, &solver)))
                })
                .collect::<Result<_, RunError>>()?;
            let mut out: Vec<BearingRun> = Vec::with_capacity(nb);
            for (i, load) in loads.into_iter().enumerate() {
                let run = match twins[i] {
                    None => runs[i].take().expect("simulated above"),
                    Some((j, shift)) => {
                        let from = &out[j];
                        BearingRun {
                            bearing: i + 1,
                            load,
                            cycle: from.cycle.shifted(shift),
                            clearance_m: from.clearance_m,
                            film_temperature_c: temperatures[i].0,
                            heat_balance: temperatures[i].1,
                            shifted_from: Some((j + 1, shift)),
                        }
                    }
                };
                out.push(run);
            }
            out
        }
        LoadModel::Coupled => {
            let mut solvers: Vec<FilmSolver> = (0..nb)
                .into_par_iter()
                .map(solver_of)
                .collect::<Result<_, RunError>>()?;
            let train = run_coupled(study, condition, settings, &mut solvers, &|f| {
                for i in 0..nb {
                    report(i, f)
                }
            })?;
            numerics = Some(TrainNumerics::of(&train));
            train
                .bearings
                .into_iter()
                .zip(&solvers)
                .enumerate()
                .map(|(i, (cycle, solver))| {
                    let load = LoadDiagram {
                        crank_deg: cycle
                            .steps
                            .iter()
                            .map(|r| r.crank_angle_deg % 720.0)
                            .collect(),
                        force_n: cycle.steps.iter().map(|r| r.load_n).collect(),
                        moment_nm: Some(cycle.steps.iter().map(|r| r.moment_nm).collect()),
                    };
                    bearing_run(i, load, cycle, solver)
                })
                .collect()
        }
    };
    progress(1.0);
    Ok(ConditionRun {
        condition: condition.name.clone(),
        case: case.name.clone(),
        speed_rpm: condition.speed_rpm,
        time_share_pct: condition.time_share_pct,
        supply_temperature_c: condition.oil_temperature_c,
        film_temperature_c: bearings.iter().map(|b| b.film_temperature_c).sum::<f64>()
            / bearings.len().max(1) as f64,
        bearings,
        crank_train: numerics,
        wall_s: start.elapsed().as_secs_f64(),
    })
}

/// For each bearing, the earliest bearing it repeats: `Some((j, shift_deg))` (0-based `j`, not
/// itself a repeat) when `same_problem(i, j)` and load `i` is load `j` delayed by a whole
/// number of steps of `step_deg` (to 1e-9 of the larger peak load: the same arithmetic up to
/// round-off, nothing looser).
fn shifted_twins(
    loads: &[LoadDiagram],
    same_problem: impl Fn(usize, usize) -> bool,
    step_deg: f64,
) -> Vec<Option<(usize, f64)>> {
    let steps = (720.0 / step_deg).round() as usize;
    let mut twins: Vec<Option<(usize, f64)>> = vec![None; loads.len()];
    for i in 0..loads.len() {
        twins[i] = (0..i)
            .filter(|&j| twins[j].is_none() && same_problem(i, j))
            .find_map(|j| {
                let tol = 1e-9 * loads[i].max_load_n().max(loads[j].max_load_n());
                (0..steps)
                    .map(|k| k as f64 * step_deg)
                    .find(|&s| loads[i].is_shifted_copy_of(&loads[j], s, tol))
                    .map(|s| (j, s))
            });
    }
    twins
}

/// The coupled load model: the study's reduced crankshaft on the seven films
/// ([`crate::crank_train`]), one Newton solve over all journal DOFs per step.
fn run_coupled(
    study: &Study,
    condition: &Condition,
    settings: RunSettings,
    solvers: &mut [FilmSolver],
    progress: &(dyn Fn(f64) + Sync),
) -> Result<CrankTrainResult, RunError> {
    let shaft = study.reduced_crankshaft()?;
    let engine = study.engine();
    let trace = study.pressure_trace(condition)?;
    let omega = condition.speed_rpm * PI / 30.0;
    let pressure = |_: usize, deg: f64| trace.at(deg);
    let pins = |deg: f64| throw_forces(&engine, omega, &pressure, deg);
    let train_settings = CrankTrainSettings {
        step_deg: settings.step_deg,
        max_cycles: settings.max_cycles,
        periodicity_tolerance: settings.periodicity,
        shaft_inertia: study.crankshaft.shaft_inertia,
        ..Default::default()
    };
    run_crank_train(&shaft, solvers, &pins, omega, train_settings, progress).map_err(|e| {
        RunError::CrankTrain {
            condition: condition.name.clone(),
            source: e,
        }
    })
}
