//! One dynamically loaded bearing over engine cycles: a prescribed load diagram over crank
//! angle, implicit time stepping of the mass-conserving film with a Newton solve of the journal
//! force balance per step, cycles repeated until periodic.
//!
//! This module owns the time axis (crank angle ↔ time through the journal speed), the load
//! diagram, the step loop, periodicity and the cycle summary. It knows the film only through
//! [`FilmSolver`]; it must not know engines, crank trains or optimizers (the crank train will
//! hand it, or its successor, loads computed elsewhere).
//!
//! Model: at every step the film force (hydrodynamic plus asperity) plus the journal's inertia
//! m·ẍ (second-order difference; m = 0 by default, a quasi-static balance) equals the
//! applied load; the squeeze term and the
//! cavitation history enter through the backward-Euler storage term of the film (first order
//! in time). Without moments in the diagram the journal stays aligned (tilts zero) and each step
//! is one bordered Newton iteration over film and position; with moments, each step solves
//! the force and moment balance over [e_x, e_y, γ_x, γ_y] ([`solve_force_moment_balance`]),
//! the tilt rate entering through the storage term like the squeeze; the tilt's rotary
//! inertia is neglected.

mod load;

pub use load::{LoadDiagram, LoadError};

use crate::film::{
    solve_force_balance_with_inertia, solve_force_moment_balance, EquilibriumSettings, FilmError,
    FilmSolution, FilmSolver, JournalInertia, JournalState, LoadTarget, SensitivityMode,
    StepSettings,
};
use std::time::Instant;

/// Settings of the cycle loop, with defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CycleSettings {
    /// Crank-angle step, degrees.
    pub step_deg: f64,
    /// Most cycles (720° CA each) to run.
    pub max_cycles: usize,
    /// Periodicity tolerance: journal position at the cycle start repeats within this
    /// fraction of the clearance.
    pub periodicity_tolerance: f64,
    /// Relative force tolerance of each step's balance (to the diagram's largest load).
    pub force_tolerance: f64,
    /// Journal mass, kg (0: quasi-static force balance).
    pub journal_mass_kg: f64,
    /// Start-up cycles on the coarsest halving of the grid that keeps 6 × 48 cells
    /// ([`FilmSolver::half_grid_copy`], repeated: 12 × 120 and 24 × 240 start on 6 × 60)
    /// before the cycles on the film's own grid, when `max_cycles` ≥ 2 and the grid can be
    /// halved; the journal states and fill field carry over, interpolated grid by grid. They
    /// bring the orbit near its periodic state at a small part of the cost, so that the
    /// second cycle on the fine grid is periodic where a cold start needs three (measured on
    /// the representative bearing: the orbit's distance from its periodic state falls ~250×
    /// per cycle, and a cold start's first cycle ends 3e-3 of the clearance away against a
    /// tolerance of 1e-3). They change only the path to the periodic cycle, not the cycle;
    /// `cycles` counts the fine ones. A start-up that fails is dropped and the run starts
    /// cold. 0: none.
    pub coarse_start_cycles: usize,
    /// From the second cycle on a grid, each step starts from the change the same step made
    /// in the last cycle (film and orbit; [`FilmSolver::expect_step_change`]) instead of
    /// the last two levels extrapolated in time: the cavitation fronts then start near where
    /// the step takes them. It changes the path of each step's Newton iteration, not the
    /// converged step. Measured on the representative bearing, 24 × 240 at 1°: the second
    /// cycle's bordered iterations 2151 → 1606, factorizations 1984 → 1280 (BENCHMARKS.md,
    /// session 25). Not for journals under a moment (their steps keep the extrapolation). It
    /// keeps the last cycle's accepted films: steps + 1 fields of the grid solved on (17 MB
    /// for 24 × 240 on its mirror half at 1°).
    pub previous_cycle_predictor: bool,
}

impl Default for CycleSettings {
    fn default() -> Self {
        Self {
            step_deg: 1.0,
            max_cycles: 12,
            periodicity_tolerance: 1e-3,
            force_tolerance: 1e-6,
            journal_mass_kg: 0.0,
            coarse_start_cycles: 1,
            previous_cycle_predictor: true,
        }
    }
}

/// One recorded time step (bearing frame, SI).
#[derive(Clone, Copy, Debug, Default, serde::Serialize)]
pub struct StepRecord {
    /// Crank angle at the end of the step within the cycle, degrees (0, 720].
    pub crank_angle_deg: f64,
    /// Applied load [Fx, Fy], N.
    pub load_n: [f64; 2],
    /// Journal centre [ex, ey], m.
    pub eccentricity_m: [f64; 2],
    /// Journal tilt [de_x/dz, de_y/dz] (m/m; zero for an aligned journal).
    pub tilt: [f64; 2],
    /// Film moment about the mid-plane [Mx, My], N·m (see [`FilmSolution::moment_nm`]).
    pub moment_nm: [f64; 2],
    /// Minimum film thickness, m.
    pub h_min_m: f64,
    /// Angle of the minimum film, degrees.
    pub h_min_angle_deg: f64,
    /// Axial position of the minimum film from the mid-plane, m (±width/2: at an edge).
    pub h_min_z_m: f64,
    /// Peak film pressure, Pa.
    pub p_max_pa: f64,
    /// Asperity contact force magnitude, N.
    pub asperity_force_n: f64,
    /// Hydraulic friction power, W.
    pub hydraulic_power_w: f64,
    /// Asperity friction power, W.
    pub asperity_power_w: f64,
    /// Asperity contact area ratio.
    pub contact_ratio: f64,
    /// Supply flow, m³/s.
    pub supply_flow_m3_s: f64,
    /// Edge (side) flow, m³/s.
    pub edge_flow_m3_s: f64,
    /// Rate of change of stored oil, m³/s.
    pub storage_rate_m3_s: f64,
}

/// Summary of the last (periodic) cycle.
#[derive(Clone, Copy, Debug, Default, serde::Serialize)]
pub struct CycleSummary {
    /// Cycles run.
    pub cycles: usize,
    /// |Δ journal position at cycle start| / c between the last two cycles.
    pub periodicity_residual: f64,
    /// Smallest minimum film thickness over the cycle, m.
    pub min_h_min_m: f64,
    /// Crank angle of the smallest film, degrees.
    pub min_h_min_crank_deg: f64,
    /// Largest peak pressure, Pa.
    pub max_p_max_pa: f64,
    /// Cycle-mean hydraulic friction power, W.
    pub mean_hydraulic_power_w: f64,
    /// Cycle-mean asperity friction power, W.
    pub mean_asperity_power_w: f64,
    /// Asperity friction energy per cycle (a wear proxy), J.
    pub asperity_energy_j_per_cycle: f64,
    /// Cycle-mean oil flow through the edges, m³/s.
    pub mean_edge_flow_m3_s: f64,
    /// |∫(supply − edge − storage rate) dt| / ∫ edge dt over the cycle.
    pub mass_balance_error: f64,
    /// Position Newton iterations over the last cycle.
    pub newton_iterations: usize,
    /// Numeric factorizations over the last cycle.
    pub factorizations: usize,
    /// Steps of the last cycle where the bordered step failed and the nested position Newton
    /// took over.
    pub fallback_steps: usize,
    /// Wall time of the whole run, s.
    pub wall_s: f64,
}

/// Result of a run to periodicity.
#[derive(Clone, Debug, Default)]
pub struct CycleResult {
    /// Steps of the last cycle.
    pub steps: Vec<StepRecord>,
    /// Summary of the last cycle.
    pub summary: CycleSummary,
    /// Whether the periodicity tolerance was reached within `max_cycles`.
    pub periodic: bool,
}

impl CycleResult {
    /// The same periodic cycle, `shift_deg` later: the records of crank angle φ move to
    /// φ + shift (wrapped into (0°, 720°], then in order). This is the periodic cycle of a
    /// bearing with the same film problem whose load diagram is this one's delayed by the
    /// shift ([`LoadDiagram::is_shifted_copy_of`]), provided the periodic cycle does not depend
    /// on where it was started and the shift is a whole number of steps. Cycle means, energies
    /// and the mass balance are unchanged; the angle of the smallest film moves with it.
    pub fn shifted(&self, shift_deg: f64) -> CycleResult {
        let wrap = |a: f64| {
            let w = a.rem_euclid(720.0);
            // 0° is the end of the previous cycle: record it as 720°.
            if !(1e-9..=720.0 - 1e-9).contains(&w) {
                720.0
            } else {
                w
            }
        };
        let mut steps: Vec<StepRecord> = self
            .steps
            .iter()
            .map(|r| StepRecord {
                crank_angle_deg: wrap(r.crank_angle_deg + shift_deg),
                ..*r
            })
            .collect();
        steps.sort_by(|a, b| a.crank_angle_deg.total_cmp(&b.crank_angle_deg));
        CycleResult {
            steps,
            summary: CycleSummary {
                min_h_min_crank_deg: wrap(self.summary.min_h_min_crank_deg + shift_deg),
                ..self.summary
            },
            periodic: self.periodic,
        }
    }
}

/// Errors of a cycle run.
#[derive(Debug, thiserror::Error)]
pub enum CycleError {
    /// A setting is out of range.
    #[error("invalid cycle setting `{field}` = {value}: allowed {allowed}")]
    InvalidSetting {
        /// Field name.
        field: &'static str,
        /// Value given.
        value: f64,
        /// Allowed range.
        allowed: &'static str,
    },
    /// The film failed at a step.
    #[error("film failed at crank angle {crank_deg:.1}° of cycle {cycle}: {source}")]
    Film {
        /// Crank angle of the failing step, degrees.
        crank_deg: f64,
        /// Cycle number (1-based).
        cycle: usize,
        /// The film error.
        #[source]
        source: FilmError,
    },
}

/// Runs the bearing through cycles of the load diagram until periodic. `progress` is called
/// with the fraction of `max_cycles` done (for progress bars).
///
/// Called on a worker of a rayon pool of two or more threads (`pool.install`, as `lubeopt
/// transient` does), the film writes each step's position derivatives on another core while
/// it factors its Jacobian: the same numbers, about an eighth less wall time at 1° on
/// 24 × 240 (BENCHMARKS.md, session 27). Called from elsewhere it runs on the caller's thread
/// alone.
pub fn run_cycles(
    solver: &mut FilmSolver,
    diagram: &LoadDiagram,
    settings: CycleSettings,
    progress: impl FnMut(f64),
) -> Result<CycleResult, CycleError> {
    let start = Instant::now();
    if !(settings.step_deg > 0.0
        && settings.step_deg <= 10.0
        && (720.0 / settings.step_deg).fract().abs() < 1e-9)
    {
        return Err(CycleError::InvalidSetting {
            field: "step_deg",
            value: settings.step_deg,
            allowed: "(0, 10] degrees dividing 720",
        });
    }
    if !(settings.journal_mass_kg >= 0.0 && settings.journal_mass_kg.is_finite()) {
        return Err(CycleError::InvalidSetting {
            field: "journal_mass_kg",
            value: settings.journal_mass_kg,
            allowed: ">= 0 kg",
        });
    }
    let omega = solver.problem().speed_rad_s;
    if omega.is_nan() || omega <= 0.0 {
        return Err(CycleError::InvalidSetting {
            field: "speed_rad_s",
            value: omega,
            allowed: "> 0 (the crank angle advances with the journal)",
        });
    }
    // The film forks short jobs onto the pool's second core several times per Newton
    // iteration: keep that core polling for them through the run (see [`crate::parallel`]).
    let mut result = crate::parallel::with_pool_at_hand(|| {
        let mut chain = if settings.coarse_start_cycles > 0 && settings.max_cycles >= 2 {
            coarse_chain(solver)
        } else {
            Vec::new()
        };
        let warm = chain.pop().and_then(|mut coarse| {
            let startup = CycleSettings {
                max_cycles: settings.coarse_start_cycles,
                coarse_start_cycles: 0,
                ..settings
            };
            match march(&mut coarse, diagram, startup, None, |_| {}) {
                Ok(m) => {
                    // Up the chain to the half grid, whose film the fine one starts from.
                    let dt = settings.step_deg.to_radians() / omega;
                    let mut film = coarse;
                    while let Some(mut finer) = chain.pop() {
                        finer.begin_transient_from(&film, dt).ok()?;
                        film = finer;
                    }
                    Some((film, m.end))
                }
                Err(e) => {
                    if crate::film::tracing() {
                        eprintln!("start-up cycles on a coarser grid failed ({e}): cold start");
                    }
                    None
                }
            }
        });
        let warm = warm.as_ref().map(|(film, (state, previous))| Warm {
            film,
            state: *state,
            previous: *previous,
        });
        march(solver, diagram, settings, warm, progress).map(|m| m.result)
    })?;
    result.summary.wall_s = start.elapsed().as_secs_f64();
    Ok(result)
}

/// Copies of `solver`'s film on half, a quarter, … of the cells each way, down to the coarsest
/// that still has 6 × 48 ([`FilmSolver::half_grid_copy`]), finest first; empty when the grid
/// does not halve.
fn coarse_chain(solver: &FilmSolver) -> Vec<FilmSolver> {
    let mut chain: Vec<FilmSolver> = Vec::new();
    while let Some(c) = chain.last().unwrap_or(solver).half_grid_copy() {
        chain.push(c);
    }
    chain
}

/// A finished march: the result and the journal's last two states (current, previous).
struct March {
    result: CycleResult,
    end: (JournalState, JournalState),
}

/// Where start-up cycles left the bearing at 0°: their film (carried to the half grid) and
/// the journal's last two states.
#[derive(Clone, Copy)]
struct Warm<'a> {
    film: &'a FilmSolver,
    state: JournalState,
    previous: JournalState,
}

/// The cycles of [`run_cycles`] (settings checked), from the steady film under the load at 0°
/// or from where start-up cycles left it (`warm`).
fn march(
    solver: &mut FilmSolver,
    diagram: &LoadDiagram,
    settings: CycleSettings,
    warm: Option<Warm>,
    mut progress: impl FnMut(f64),
) -> Result<March, CycleError> {
    let omega = solver.problem().speed_rad_s;
    let c = solver.problem().geometry.clearance_m;
    let n_steps = (720.0 / settings.step_deg).round() as usize;
    let dt = settings.step_deg.to_radians() / omega;
    let scale = diagram.max_load_n().max(1.0);
    let film_err = |crank_deg: f64, cycle: usize| {
        move |e: FilmError| CycleError::Film {
            crank_deg,
            cycle,
            source: e,
        }
    };

    // Initial condition: the steady film under the load at 0° (or a centred journal).
    let moments = diagram.has_moments();
    let half = 0.5 * solver.problem().geometry.length_m;
    let mut fs = solver.settings();
    fs.sensitivities = SensitivityMode::Approximate;
    fs.tilt_sensitivities = moments;
    // The steps record scalars only: the three full-grid fields of every step would cost a
    // conversion from the mirror half and three allocations each (2.2 % of the instructions
    // of a 24 × 240 cycle at 1°, callgrind, BENCHMARKS.md session 24).
    fs.keep_fields = false;
    solver.set_settings(fs);
    let w0 = diagram.at(0.0);
    let mut state = if let Some(w) = warm {
        w.state
    } else if w0[0].hypot(w0[1]) > 1e-6 * scale {
        match crate::film::solve_equilibrium(
            solver,
            LoadTarget { force_n: w0 },
            None,
            EquilibriumSettings::default(),
        ) {
            Ok(eq) => eq.state,
            Err(_) => JournalState::at(0.0, 0.0),
        }
    } else {
        JournalState::at(0.0, 0.0)
    };
    if moments && warm.is_none() {
        // The steady tilted state under the load and moment at 0°, if the film finds one.
        if let Ok(eq) = solve_force_moment_balance(
            solver,
            LoadTarget { force_n: w0 },
            diagram.moment_at(0.0),
            state,
            EquilibriumSettings::default(),
            scale,
            None,
        ) {
            state = eq.state;
        }
    }
    solver.set_settings(fs);
    // From the start-up film (journal and fill field), or from the steady film at `state`.
    let carried = warm.is_some_and(|w| solver.begin_transient_from(w.film, dt).is_ok());
    if !carried {
        solver.solve(&state).map_err(film_err(0.0, 1))?;
        solver.begin_transient(dt).map_err(film_err(0.0, 1))?;
    }

    let eq_settings = EquilibriumSettings {
        tolerance: settings.force_tolerance,
        max_iterations: 30,
    };
    let mut prev = warm.map_or(state, |w| w.previous);
    let mut cycle_start = state;
    let mut result = CycleResult::default();
    // The accepted levels (film and journal state) of the last cycle: each step of the next
    // one expects the change the same step made there (the step predictor).
    let mut levels = LastCycle::new(n_steps);
    for cycle in 1..=settings.max_cycles {
        levels.begin(solver.accepted_film().map(|u| (u.to_vec(), state)));
        let mut steps = Vec::with_capacity(n_steps);
        let mut newton = 0;
        let mut facts = 0;
        let mut fallbacks = 0;
        for i in 1..=n_steps {
            let crank = i as f64 * settings.step_deg;
            let w = diagram.at(crank);
            if moments {
                let inertia = JournalInertia {
                    mass_kg: settings.journal_mass_kg,
                    dt_s: dt,
                    x_n: [state.ex_m, state.ey_m],
                    x_nm1: [prev.ex_m, prev.ey_m],
                };
                let (next, sol, its, fac, sub) = moment_step(
                    solver,
                    diagram,
                    (crank, settings.step_deg),
                    (state, prev),
                    inertia,
                    eq_settings,
                    scale,
                )
                .map_err(film_err(crank % 720.0, cycle))?;
                if sub {
                    fallbacks += 1;
                } else {
                    solver.accept_step();
                }
                newton += its;
                facts += fac;
                prev = state;
                state = next;
                steps.push(record(crank, w, &state, &sol));
                continue;
            }
            // The change of the same step in the last cycle as the starting guess, else the
            // orbit extrapolated linearly.
            let same_step = levels.step(i).filter(|_| settings.previous_cycle_predictor);
            let guess = match same_step {
                Some(((u0, s0), (u1, s1))) => {
                    let du: Vec<f64> = u1.iter().zip(u0).map(|(a, b)| a - b).collect();
                    let ds = s1.minus(s0);
                    solver.expect_step_change(du, ds);
                    JournalState::at(state.ex_m + ds[0], state.ey_m + ds[1])
                }
                None => {
                    JournalState::at(2.0 * state.ex_m - prev.ex_m, 2.0 * state.ey_m - prev.ey_m)
                }
            };
            let guess = clamp_inside(guess, c, solver.problem().roughness.sigma_m());
            let inertia = JournalInertia {
                mass_kg: settings.journal_mass_kg,
                dt_s: dt,
                x_n: [state.ex_m, state.ey_m],
                x_nm1: [prev.ex_m, prev.ey_m],
            };
            let load = LoadTarget { force_n: w };
            let mut substepped = false;
            let step_settings = StepSettings {
                force_tolerance: settings.force_tolerance,
                ..Default::default()
            };
            // The bordered step first; the nested position Newton (robust, slower) when it
            // fails, from the extrapolated and then from the last position.
            // (The bordered step refuses an FE compliance at once, whose gap field is iterated
            // around whole film solves: such films go to the nested Newton.)
            let (next, sol, its, fac) =
                match solver.solve_step(w, guess, Some(inertia), scale, step_settings) {
                    Ok(o) => (o.state, o.solution, o.iterations, o.factorizations),
                    Err(e) => {
                        if crate::film::tracing() && !solver.has_fe_compliance() {
                            eprintln!("bordered step failed at {crank}°: {e}");
                        }
                        let eq = solve_force_balance_with_inertia(
                            solver,
                            load,
                            guess,
                            eq_settings,
                            scale,
                            inertia,
                        )
                        .or_else(|_| {
                            solver.reset();
                            solve_force_balance_with_inertia(
                                solver,
                                load,
                                state,
                                eq_settings,
                                scale,
                                inertia,
                            )
                        });
                        if !solver.has_fe_compliance() {
                            fallbacks += 1;
                        }
                        match eq {
                            Ok(eq) => (eq.state, eq.solution, eq.iterations, eq.factorizations),
                            Err(_) => {
                                // Last resort: the same interval in sub-steps (the load moves
                                // less per solve); they are accepted as they go.
                                // Four sub-steps, then sixteen from the same old levels.
                                let checkpoint = solver.transient_checkpoint();
                                let mut tries = [4, 16].into_iter().map(|n| {
                                    if let Some(cp) = &checkpoint {
                                        solver.restore_transient(cp);
                                    }
                                    solver.reset();
                                    substeps(
                                        solver,
                                        diagram,
                                        (crank - settings.step_deg, settings.step_deg),
                                        (dt, n),
                                        state,
                                        prev,
                                        settings.journal_mass_kg,
                                        scale,
                                        step_settings,
                                    )
                                });
                                let first = tries.next().expect("two tries");
                                let (st, sol, its) = first
                                    .or_else(|_| tries.next().expect("two tries"))
                                    .map_err(film_err(crank % 720.0, cycle))?;
                                substepped = true;
                                (st, sol, its, 0)
                            }
                        }
                    }
                };
            if !substepped {
                solver.accept_step();
            }
            newton += its;
            facts += fac;
            prev = state;
            state = next;
            steps.push(record(crank, w, &state, &sol));
            levels.record(i, solver.accepted_film().map(|u| (u.to_vec(), state)));
        }
        // The larger of the two edges' moves (the centre's for an aligned journal).
        let residual = [-half, half]
            .iter()
            .map(|&z| {
                (state.ex_m - cycle_start.ex_m + z * (state.tilt_x - cycle_start.tilt_x))
                    .hypot(state.ey_m - cycle_start.ey_m + z * (state.tilt_y - cycle_start.tilt_y))
            })
            .fold(0.0, f64::max)
            / c;
        cycle_start = state;
        result.steps = steps;
        result.summary = summarize(&result.steps, dt, cycle, residual, newton, facts);
        result.summary.fallback_steps = fallbacks;
        progress(cycle as f64 / settings.max_cycles as f64);
        if crate::film::tracing() {
            eprintln!(
                "cycle {cycle} residual {residual:.3e} iterations {newton} factorizations {facts}"
            );
        }
        if cycle >= 2 && residual <= settings.periodicity_tolerance {
            result.periodic = true;
            break;
        }
    }
    progress(1.0);
    solver.end_transient();
    Ok(March {
        result,
        end: (state, prev),
    })
}

/// Advances one step of length `dt` from crank angle `crank0` in `n_sub` backward-Euler
/// sub-steps (each accepted), for steps that neither the bordered nor the nested Newton could
/// take in one; leaves the solver set for steps of `dt` again.
#[allow(clippy::too_many_arguments)]
fn substeps(
    solver: &mut FilmSolver,
    diagram: &LoadDiagram,
    (crank0, step_deg): (f64, f64),
    (dt, n_sub): (f64, usize),
    state: JournalState,
    prev: JournalState,
    mass_kg: f64,
    scale: f64,
    step_settings: StepSettings,
) -> Result<(JournalState, FilmSolution, usize), FilmError> {
    let h = dt / n_sub as f64;
    solver.set_time_step(h)?;
    // Positions one sub-step apart, starting from the linear interpolation of the last step.
    let f = 1.0 / n_sub as f64;
    let mut before = JournalState::at(
        state.ex_m - f * (state.ex_m - prev.ex_m),
        state.ey_m - f * (state.ey_m - prev.ey_m),
    );
    let mut cur = state;
    let mut out = None;
    let mut its = 0;
    for k in 1..=n_sub {
        let w = diagram.at(crank0 + step_deg * k as f64 / n_sub as f64);
        let inertia = JournalInertia {
            mass_kg,
            dt_s: h,
            x_n: [cur.ex_m, cur.ey_m],
            x_nm1: [before.ex_m, before.ey_m],
        };
        let (st, sol, i) = match solver.solve_step(w, cur, Some(inertia), scale, step_settings) {
            Ok(o) => (o.state, o.solution, o.iterations),
            Err(_) => {
                solver.reset();
                let eq = solve_force_balance_with_inertia(
                    solver,
                    LoadTarget { force_n: w },
                    cur,
                    EquilibriumSettings {
                        tolerance: step_settings.force_tolerance,
                        max_iterations: 60,
                    },
                    scale,
                    inertia,
                )?;
                (eq.state, eq.solution, eq.iterations)
            }
        };
        solver.accept_step();
        its += i;
        before = cur;
        cur = st;
        out = Some(sol);
    }
    solver.set_time_step(dt)?;
    Ok((cur, out.expect("at least one sub-step"), its))
}

/// One step of a diagram with moments: the force and moment balance from the linearly
/// extrapolated state, then from the last state, then in 4 and 16 accepted sub-steps.
/// Returns the state, its film, Newton iterations, factorizations and whether sub-steps were
/// taken (they are accepted as they go; otherwise the caller accepts the step).
fn moment_step(
    solver: &mut FilmSolver,
    diagram: &LoadDiagram,
    (crank, step_deg): (f64, f64),
    (state, prev): (JournalState, JournalState),
    inertia: JournalInertia,
    eq_settings: EquilibriumSettings,
    scale: f64,
) -> Result<(JournalState, FilmSolution, usize, usize, bool), FilmError> {
    let load = LoadTarget {
        force_n: diagram.at(crank),
    };
    let m = diagram.moment_at(crank);
    let guess = JournalState {
        ex_m: 2.0 * state.ex_m - prev.ex_m,
        ey_m: 2.0 * state.ey_m - prev.ey_m,
        tilt_x: 2.0 * state.tilt_x - prev.tilt_x,
        tilt_y: 2.0 * state.tilt_y - prev.tilt_y,
    };
    let solve = |solver: &mut FilmSolver, from: JournalState| {
        solve_force_moment_balance(solver, load, m, from, eq_settings, scale, Some(inertia))
    };
    let first = solve(solver, guess).or_else(|_| {
        solver.reset();
        solve(solver, state)
    });
    if let Ok(eq) = first {
        return Ok((
            eq.state,
            eq.solution,
            eq.iterations,
            eq.factorizations,
            false,
        ));
    }
    let checkpoint = solver.transient_checkpoint();
    let dt = inertia.dt_s;
    let mut last_err = None;
    for n in [4usize, 16] {
        if let Some(cp) = &checkpoint {
            solver.restore_transient(cp);
        }
        solver.reset();
        let h = dt / n as f64;
        solver.set_time_step(h)?;
        let (mut cur, mut before) = (state, prev);
        // The old level one sub-step back, on the line between the last two steps.
        let f = 1.0 / n as f64;
        before.ex_m = state.ex_m - f * (state.ex_m - prev.ex_m);
        before.ey_m = state.ey_m - f * (state.ey_m - prev.ey_m);
        let mut out = None;
        let mut its = 0;
        let mut facs = 0;
        for k in 1..=n {
            let a = crank - step_deg + step_deg * k as f64 / n as f64;
            let sub_inertia = JournalInertia {
                dt_s: h,
                x_n: [cur.ex_m, cur.ey_m],
                x_nm1: [before.ex_m, before.ey_m],
                ..inertia
            };
            match solve_force_moment_balance(
                solver,
                LoadTarget {
                    force_n: diagram.at(a),
                },
                diagram.moment_at(a),
                cur,
                EquilibriumSettings {
                    max_iterations: 60,
                    ..eq_settings
                },
                scale,
                Some(sub_inertia),
            ) {
                Ok(eq) => {
                    solver.accept_step();
                    its += eq.iterations;
                    facs += eq.factorizations;
                    before = cur;
                    cur = eq.state;
                    out = Some(eq.solution);
                }
                Err(e) => {
                    last_err = Some(e);
                    out = None;
                    break;
                }
            }
        }
        if let Some(sol) = out {
            solver.set_time_step(dt)?;
            return Ok((cur, sol, its, facs, true));
        }
    }
    if let Some(cp) = &checkpoint {
        solver.restore_transient(cp);
    }
    solver.set_time_step(dt)?;
    Err(last_err.expect("a sub-step failed"))
}

/// Keeps a trial position within the admissible eccentricity (as the equilibrium does).
fn clamp_inside(s: JournalState, c: f64, sigma: f64) -> JournalState {
    let e_max = if sigma > 0.0 { c + sigma } else { 0.98 * c };
    let e = s.ex_m.hypot(s.ey_m);
    if e > e_max {
        JournalState::at(s.ex_m * e_max / e, s.ey_m * e_max / e)
    } else {
        s
    }
}

/// The record of one step from its journal state and film solution (`w`: the applied load).
pub(crate) fn record(crank: f64, w: [f64; 2], st: &JournalState, s: &FilmSolution) -> StepRecord {
    StepRecord {
        crank_angle_deg: crank,
        load_n: w,
        eccentricity_m: [st.ex_m, st.ey_m],
        tilt: [st.tilt_x, st.tilt_y],
        moment_nm: s.moment_nm,
        h_min_m: s.h_min_m,
        h_min_angle_deg: s.h_min_theta_rad.to_degrees(),
        h_min_z_m: s.h_min_z_m,
        p_max_pa: s.p_max_pa,
        asperity_force_n: s.asperity_force_n[0].hypot(s.asperity_force_n[1]),
        hydraulic_power_w: s.hydraulic_power_w,
        asperity_power_w: s.asperity_power_w,
        contact_ratio: s.contact_ratio,
        supply_flow_m3_s: s.supply_flow_m3_s,
        edge_flow_m3_s: s.edge_flow_m3_s,
        storage_rate_m3_s: s.storage_rate_m3_s,
    }
}

/// The summary of one cycle's steps (`dt`: step length, s).
pub(crate) fn summarize(
    steps: &[StepRecord],
    dt: f64,
    cycles: usize,
    residual: f64,
    newton: usize,
    facts: usize,
) -> CycleSummary {
    let n = steps.len().max(1) as f64;
    let mut s = CycleSummary {
        cycles,
        periodicity_residual: residual,
        min_h_min_m: f64::INFINITY,
        newton_iterations: newton,
        factorizations: facts,
        ..Default::default()
    };
    let mut imbalance = 0.0;
    let mut edge = 0.0;
    for r in steps {
        if r.h_min_m < s.min_h_min_m {
            s.min_h_min_m = r.h_min_m;
            s.min_h_min_crank_deg = r.crank_angle_deg;
        }
        s.max_p_max_pa = s.max_p_max_pa.max(r.p_max_pa);
        s.mean_hydraulic_power_w += r.hydraulic_power_w / n;
        s.mean_asperity_power_w += r.asperity_power_w / n;
        s.asperity_energy_j_per_cycle += r.asperity_power_w * dt;
        s.mean_edge_flow_m3_s += r.edge_flow_m3_s / n;
        imbalance += (r.supply_flow_m3_s - r.edge_flow_m3_s - r.storage_rate_m3_s) * dt;
        edge += r.edge_flow_m3_s * dt;
    }
    s.mass_balance_error = if edge > 0.0 {
        imbalance.abs() / edge
    } else {
        0.0
    };
    s
}

/// The accepted levels of the last cycle, index 0 its start, replaced by the current cycle's
/// as it goes (one buffer: step i needs the last cycle's levels i − 1 and i only, so the
/// current level i − 1 takes its place after step i).
pub(crate) struct LastCycle<T> {
    /// Levels 0..=n of the last cycle, as far as the current one has not replaced them.
    levels: Vec<Option<T>>,
    /// The current cycle's latest level, not yet stored (it replaces an old one that the next
    /// step still needs).
    pending: Option<T>,
    /// Whether `levels` holds a whole cycle.
    complete: bool,
}

impl<T> LastCycle<T> {
    /// For cycles of `n_steps` steps.
    pub(crate) fn new(n_steps: usize) -> Self {
        Self {
            levels: (0..=n_steps).map(|_| None).collect(),
            pending: None,
            complete: false,
        }
    }

    /// Starts a cycle at `start` (its level 0; `None` when there is none to record).
    pub(crate) fn begin(&mut self, start: Option<T>) {
        self.pending = start;
    }

    /// The last cycle's levels before and after step `i` (1-based), when it ran whole.
    pub(crate) fn step(&self, i: usize) -> Option<(&T, &T)> {
        if !self.complete {
            return None;
        }
        match (self.levels.get(i.checked_sub(1)?)?, self.levels.get(i)?) {
            (Some(a), Some(b)) => Some((a, b)),
            _ => None,
        }
    }

    /// Records the current cycle's level after step `i` (1-based, in order; `None`: none to
    /// record, which leaves the next cycle without levels).
    pub(crate) fn record(&mut self, i: usize, level: Option<T>) {
        let n = self.levels.len() - 1;
        self.levels[i - 1] = self.pending.take();
        self.pending = level;
        if i == n {
            self.levels[n] = self.pending.take();
            self.complete = self.levels.iter().all(Option::is_some);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::LastCycle;

    /// Each step of a cycle sees the last cycle's levels around it while the current cycle
    /// overwrites the buffer, and a cycle with a missing level leaves none.
    #[test]
    fn the_last_cycle_s_levels_survive_until_the_same_step_of_the_next() {
        let n = 4;
        let mut l = LastCycle::new(n);
        l.begin(Some(0));
        for i in 1..=n {
            assert!(l.step(i).is_none(), "no cycle before the first");
            l.record(i, Some(i as i32));
        }
        l.begin(Some(100));
        for i in 1..=n {
            assert_eq!(l.step(i), Some((&(i as i32 - 1), &(i as i32))));
            l.record(i, Some(100 + i as i32));
        }
        for i in 1..=n {
            assert_eq!(l.step(i), Some((&(100 + i as i32 - 1), &(100 + i as i32))));
        }
        l.begin(Some(200));
        l.record(1, Some(201));
        l.record(2, None);
        l.record(3, Some(203));
        l.record(4, Some(204));
        assert!(l.step(1).is_none(), "a cycle with a gap is not used");
    }
}
