//! Steady equilibrium: the journal position at which the film carries a given load.

use super::{FilmError, FilmSolution, FilmSolver, JournalState, SensitivityMode};
use std::f64::consts::PI;

/// Largest eccentricity ratio at which a smooth film is said to carry a load.
pub const SMOOTH_EPS_MAX: f64 = 0.99;

/// The load to carry: the force the journal puts on the film (bearing frame), N.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoadTarget {
    /// [Wx, Wy], N.
    pub force_n: [f64; 2],
}

/// Settings of the equilibrium Newton iteration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EquilibriumSettings {
    /// Relative force tolerance |F − W| / |W|. The film solve itself resolves forces to about
    /// 1e-8 relative (its flux tolerance), so tighter values stall.
    pub tolerance: f64,
    /// Newton iteration limit on the journal position.
    pub max_iterations: usize,
}

impl Default for EquilibriumSettings {
    fn default() -> Self {
        Self {
            tolerance: 1e-7,
            max_iterations: 40,
        }
    }
}

/// A converged equilibrium.
#[derive(Clone, Debug)]
pub struct Equilibrium {
    /// Journal state at equilibrium (bearing frame).
    pub state: JournalState,
    /// Eccentricity ratio ε = e/c.
    pub eccentricity_ratio: f64,
    /// Attitude angle: from the load line to the line of centres, in the sense of rotation, rad.
    pub attitude_rad: f64,
    /// The film solution at equilibrium.
    pub solution: FilmSolution,
    /// Position Newton iterations.
    pub iterations: usize,
    /// Numeric factorizations over all film solves.
    pub factorizations: usize,
    /// Final relative force residual.
    pub residual: f64,
}

/// Short-bearing (Ocvirk) eccentricity and attitude for the load: the starting guess.
fn ocvirk_guess(solver: &FilmSolver, w: f64) -> (f64, f64) {
    let p = solver.problem();
    let g = p.geometry;
    let eta = p.viscosity.eta0_pas;
    let u = p.speed_rad_s * g.radius_m;
    let load = |eps: f64| {
        eta * u * g.length_m.powi(3) * eps * (PI * PI * (1.0 - eps * eps) + 16.0 * eps * eps).sqrt()
            / (4.0 * g.clearance_m.powi(2) * (1.0 - eps * eps).powi(2))
    };
    let (mut lo, mut hi) = (1e-6, 0.999);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if load(mid) < w {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    // A finite bearing carries less than the short-bearing theory at the same ε: start a
    // little further out, but not against the wall.
    let eps = (0.5 * (lo + hi)).clamp(0.05, 0.95);
    let att = (PI * (1.0 - eps * eps).sqrt() / (4.0 * eps)).atan();
    (eps, att)
}

/// Finds the aligned journal position (e_x, e_y) at which the total film force (hydrodynamic
/// plus asperity) equals the load, by Newton's method with the film's own sensitivities.
///
/// The tilts of `initial` (if given) are held fixed. Without `initial`, the start is the
/// equilibrium on the coarse companion grid (recursively), or on the coarsest grid the
/// short-bearing (Ocvirk) solution. The position Newton uses approximate (chord)
/// sensitivities, so those in the returned solution are approximate too; re-solve with
/// [`super::SensitivityMode::Exact`] where exact ones are needed. Returns
/// [`FilmError::LoadNotCarried`] when the load needs the journal beyond the admissible
/// region (a smooth film: ε > [`SMOOTH_EPS_MAX`]; a rough one, whose iteration failed: more
/// than twice the load film and asperities carry along the load 2σ into the asperities, where
/// the Greenwood–Tripp model ends), and [`FilmError::NotConverged`] if the position iteration
/// fails otherwise.
pub fn solve_equilibrium(
    solver: &mut FilmSolver,
    load: LoadTarget,
    initial: Option<JournalState>,
    settings: EquilibriumSettings,
) -> Result<Equilibrium, FilmError> {
    let w = load.force_n;
    let wmag = w[0].hypot(w[1]);
    if !(wmag > 0.0 && wmag.is_finite()) {
        return Err(FilmError::InvalidInput {
            field: "load",
            value: wmag,
            allowed: "> 0 N (finite)".into(),
        });
    }
    if solver.problem().speed_rad_s <= 0.0 {
        return Err(FilmError::InvalidInput {
            field: "speed_rad_s",
            value: solver.problem().speed_rad_s,
            allowed: "> 0 rad/s for a steady hydrodynamic film".into(),
        });
    }
    let c = solver.problem().geometry.clearance_m;
    let mut factorizations = 0;
    let state = match initial {
        Some(s) => s,
        None => {
            // Cold start: the equilibrium on the coarse companion grid (recursively), whose
            // position and film are then interpolated; failing that, the short-bearing guess.
            let coarse_eq = solver
                .coarse_solver()
                .and_then(|cs| solve_equilibrium(cs, load, None, settings).ok());
            match coarse_eq {
                Some(eq) => {
                    factorizations += eq.factorizations;
                    solver.prolongate_from_coarse();
                    eq.state
                }
                None => {
                    let (eps, att) = ocvirk_guess(solver, wmag);
                    let dir = w[1].atan2(w[0]) + att;
                    JournalState::at(eps * c * dir.cos(), eps * c * dir.sin())
                }
            }
        }
    };
    let mut settings_film = solver.settings();
    let caller_settings = settings_film;
    // Exact sensitivities (quadratic convergence) where factorizations are cheap; on fine grids
    // the chord approximation from the last LU costs one triangular solve per column.
    settings_film.sensitivities = if solver.problem().grid.cells() <= 1500 {
        SensitivityMode::Exact
    } else {
        SensitivityMode::Approximate
    };
    settings_film.tilt_sensitivities = false;
    solver.set_settings(settings_film);
    let mut result = position_newton(solver, load, state, settings, factorizations, wmag, None);
    if let Err(FilmError::NotConverged { .. }) = result {
        // A load far beyond what the film and its asperity contact carry at the admissible
        // limit is said to be so. A rough film's force error then stays near 1 all the way
        // there, the damping shrinks the steps, and the limit is not reached within the
        // iterations (a 1e9 N load on the benchmark bearing stopped at e/c ≈ 1.009 of the
        // admissible 1.018). Probed along the load, with a factor 2 of margin for the
        // attitude: a load near the capacity keeps the "did not converge".
        let sigma = solver.problem().roughness.sigma_m();
        if sigma > 0.0 {
            let e = (c + 2.0 * sigma) * (1.0 - 1e-3);
            let (ux, uy) = (w[0] / wmag, w[1] / wmag);
            if let Ok(sol) = solver.solve(&JournalState::at(e * ux, e * uy)) {
                let carried = sol.force_n[0].hypot(sol.force_n[1]);
                if carried < 0.5 * wmag {
                    result = Err(FilmError::LoadNotCarried {
                        load_n: wmag,
                        capacity_n: carried,
                        eps_max: 1.0 + 2.0 * sigma / c,
                    });
                }
            }
        }
    }
    solver.set_settings(caller_settings);
    result
}

/// Force balance of one solve (steady or a transient time step) from `initial`: the journal
/// position at which the total film force equals `load`, to `settings.tolerance` relative to
/// `force_scale` (N; use the largest load of a diagram so that zero loads are fine). The
/// caller's sensitivity settings are used as they are (approximate ones suffice).
pub fn solve_force_balance(
    solver: &mut FilmSolver,
    load: LoadTarget,
    initial: JournalState,
    settings: EquilibriumSettings,
    force_scale: f64,
) -> Result<Equilibrium, FilmError> {
    position_newton(solver, load, initial, settings, 0, force_scale, None)
}

/// Journal inertia in a time step: m·ẍ with ẍ ≈ (x − 2x_n + x_{n−1})/Δt² (second order,
/// constant steps), so the balance of the step is F_film(x) + m·ẍ(x) = W.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JournalInertia {
    /// Journal (and attached) mass, kg.
    pub mass_kg: f64,
    /// Step length, s.
    pub dt_s: f64,
    /// Position at the last step [ex, ey], m.
    pub x_n: [f64; 2],
    /// Position one step earlier, m.
    pub x_nm1: [f64; 2],
}

impl JournalInertia {
    /// Inertia force m·ẍ of the step at position `x`, N (second-order difference).
    pub(crate) fn force(&self, x: [f64; 2]) -> [f64; 2] {
        let k = self.mass_kg / (self.dt_s * self.dt_s);
        [
            k * (x[0] - 2.0 * self.x_n[0] + self.x_nm1[0]),
            k * (x[1] - 2.0 * self.x_n[1] + self.x_nm1[1]),
        ]
    }
}

/// [`solve_force_balance`] with journal inertia.
pub fn solve_force_balance_with_inertia(
    solver: &mut FilmSolver,
    load: LoadTarget,
    initial: JournalState,
    settings: EquilibriumSettings,
    force_scale: f64,
    inertia: JournalInertia,
) -> Result<Equilibrium, FilmError> {
    position_newton(
        solver,
        load,
        initial,
        settings,
        0,
        force_scale,
        Some(inertia),
    )
}

/// Newton on the journal position (tilts fixed) for total film force = `load`, with
/// backtracking from infeasible trials and from trials deep in the asperities; the force
/// residual is measured relative to `force_scale` (N). Works for steady and transient
/// (time-step) solves alike.
pub(crate) fn position_newton(
    solver: &mut FilmSolver,
    load: LoadTarget,
    mut state: JournalState,
    settings: EquilibriumSettings,
    mut factorizations: usize,
    force_scale: f64,
    inertia: Option<JournalInertia>,
) -> Result<Equilibrium, FilmError> {
    let w = load.force_n;
    let wmag = w[0].hypot(w[1]);
    let c = solver.problem().geometry.clearance_m;
    let sigma = solver.problem().roughness.sigma_m();
    // Smooth films must stay inside the clearance, and beyond ε = 0.99 the thin-film model
    // without roughness (and the default grid) no longer means anything: the load is then
    // "not carried". Rough films may run into asperity contact, up to 2σ of interference.
    let e_max = if sigma > 0.0 {
        c + 2.0 * sigma
    } else {
        c * SMOOTH_EPS_MAX
    };
    let mut accepted: Option<JournalState> = None;
    let mut last_err = f64::INFINITY;
    let mut history: Vec<f64> = Vec::new();
    let mut damping = 1.0_f64;
    let mut from: Option<Backtrack> = None;
    let cell_angle = std::f64::consts::TAU / solver.problem().grid.n_circ as f64;
    let mut it = 0;
    while it <= settings.max_iterations {
        let sol = match solver.solve(&state) {
            Ok(sol) => sol,
            // A trial position the film model cannot take (Barus divergence, a smooth film
            // closing, no convergence): go back halfway towards the last good position.
            Err(
                e @ (FilmError::PiezoviscousDivergence { .. }
                | FilmError::FilmCollapsed { .. }
                | FilmError::NotConverged { .. }),
            ) => match accepted {
                Some(good) if (state.ex_m - good.ex_m).hypot(state.ey_m - good.ey_m) > 1e-6 * c => {
                    state.ex_m = 0.5 * (state.ex_m + good.ex_m);
                    state.ey_m = 0.5 * (state.ey_m + good.ey_m);
                    solver.reset();
                    it += 1;
                    continue;
                }
                _ => return Err(e),
            },
            Err(e) => return Err(e),
        };
        accepted = Some(state);
        factorizations += sol.factorizations;
        let fi = inertia.map_or([0.0, 0.0], |m| m.force([state.ex_m, state.ey_m]));
        let r = [sol.force_n[0] + fi[0] - w[0], sol.force_n[1] + fi[1] - w[1]];
        let err = r[0].hypot(r[1]) / force_scale;
        if crate::film::tracing() {
            eprintln!(
                "position it {it} force {err:.2e} e/c {:.5} h_min {:.3e} damping {damping}",
                state.ex_m.hypot(state.ey_m) / c,
                sol.h_min_m
            );
        }
        if err <= settings.tolerance {
            return Ok(converged(state, w, c, sol, it, factorizations, err));
        }
        if it == settings.max_iterations {
            break;
        }
        // Backtracking out of the asperities: a trial that closes a rough film further into
        // contact (below 3σ) and more than doubles the force error is replaced by half the
        // step, down to 1/32 of it. Why: the asperity pressure rises steeply as h falls, and
        // the film's sensitivities (of its current cavitation and contact sets, from the last
        // LU) do not see it coming: from a nearly balanced 8 × 64 film at h_min ≈ 1.1 µm
        // (σ = 0.75 µm) full steps landed 1–2 µm deeper at 10³ times the load, and the
        // iteration cycled between the two for 60 iterations. Only there: elsewhere the
        // undamped iteration's excursions are how it leaves a local minimum of the error that
        // is not a balance (a smooth film's step at 228° of the mobility test does).
        if let Some(b) = &mut from {
            let deeper = sol.h_min_m < b.h_min_m && sol.h_min_m < 3.0 * sigma;
            if deeper && err > 2.0 * b.error && b.lambda > 1.0 / 32.0 {
                b.lambda *= 0.5;
                state.ex_m = b.state.ex_m + b.lambda * b.step[0];
                state.ey_m = b.state.ey_m + b.lambda * b.step[1];
                it += 1;
                continue;
            }
        }
        damping = next_damping(&history, err, damping);
        history.push(err);
        last_err = err;
        let e_now = state.ex_m.hypot(state.ey_m);
        let carried = sol.force_n[0].hypot(sol.force_n[1]);
        if sigma == 0.0 && e_now >= e_max * (1.0 - 1e-3) && carried < wmag {
            return Err(FilmError::LoadNotCarried {
                load_n: wmag,
                capacity_n: carried,
                eps_max: SMOOTH_EPS_MAX,
            });
        }
        let jac = sol.sensitivities.map(|s| s.jacobian).unwrap_or_default();
        let k_m = inertia.map_or(0.0, |m| m.mass_kg / (m.dt_s * m.dt_s));
        let (a, b, cc, d) = (jac[0][0] + k_m, jac[0][1], jac[1][0], jac[1][1] + k_m);
        let det = a * d - b * cc;
        if !(det.abs() > 0.0 && det.is_finite()) {
            break;
        }
        let mut dx = -damping * (d * r[0] - b * r[1]) / det;
        let mut dy = -damping * (-cc * r[0] + a * r[1]) / det;
        // Keep the journal inside the admissible region: at most halfway to the wall, and
        // steps no longer than a quarter clearance.
        let step = dx.hypot(dy);
        if step > 0.25 * c {
            dx *= 0.25 * c / step;
            dy *= 0.25 * c / step;
        }
        // In the asperities (a rough film below 3σ) the attitude turns by at most half a
        // cell per iteration: there the film force is smooth only between the grid's cells,
        // and the sensitivities of the current cells see nothing of the next ones (the thin
        // films that needed the backtracking above kept proposing turns of a cell or more,
        // 4× too long).
        let e_now = state.ex_m.hypot(state.ey_m);
        if e_now > 0.0 && sol.h_min_m < 3.0 * sigma {
            let turn = (dy * state.ex_m - dx * state.ey_m) / e_now;
            let allowed = 0.5 * cell_angle * e_now.max(0.1 * c);
            if turn.abs() > allowed {
                let k = allowed / turn.abs();
                let (rx, ry) = (state.ex_m / e_now, state.ey_m / e_now);
                let radial = dx * rx + dy * ry;
                let (tx, ty) = (dx - radial * rx, dy - radial * ry);
                dx = radial * rx + k * tx;
                dy = radial * ry + k * ty;
            }
        }
        // Trust region on the approach, as the bordered step's: the film closes by at most
        // half its current minimum (floored at σ/4 in contact) per iteration. Why: near a
        // balance the radial stiffness of the last LU can be far too small (a front about to
        // move, a contact set about to grow), and a full step then lands deep in the
        // asperities at 10³ times the load. On 8 × 64 at 8° (0W-20, 57.8 µm, σ 0.23 µm, MB1
        // at 1900 rpm, 408°) the iteration jumped from h_min 1.0 µm to 0.3 µm every few
        // iterations and failed after 60 (BENCHMARKS.md, session 23).
        if e_now > 0.0 {
            let approach = (dx * state.ex_m + dy * state.ey_m) / e_now;
            let allowed = 0.5 * sol.h_min_m.max(0.25 * sigma).max(1e-3 * c);
            if approach > allowed {
                dx *= allowed / approach;
                dy *= allowed / approach;
            }
        }
        let (nx, ny) = (state.ex_m + dx, state.ey_m + dy);
        let e_new = nx.hypot(ny);
        let e_old = state.ex_m.hypot(state.ey_m);
        let old = state;
        if e_new >= e_max {
            let target = e_old + 0.5 * (e_max - e_old);
            let s = target / e_new;
            state.ex_m = nx * s;
            state.ey_m = ny * s;
        } else {
            state.ex_m = nx;
            state.ey_m = ny;
        }
        from = Some(Backtrack {
            state: old,
            error: err,
            h_min_m: sol.h_min_m,
            step: [state.ex_m - old.ex_m, state.ey_m - old.ey_m],
            lambda: 1.0,
        });
        it += 1;
    }
    Err(FilmError::NotConverged {
        iterations: settings.max_iterations,
        residual: last_err,
    })
}

/// Newton on the whole journal state [e_x, e_y, γ_x, γ_y] for film force = `load` and film
/// moment = `moment_nm` (both the journal's action on the film, the moment as
/// [`FilmSolution::moment_nm`] defines it: ∬ z·dF about the mid-plane), with journal inertia
/// on the translations if given (the tilt's rotary inertia is neglected). Works for steady and
/// transient solves; the solver must compute tilt sensitivities (`tilt_sensitivities`).
///
/// The iteration is scaled in edge displacements (γ·L/2, m) and moment residuals over L/2
/// (N), so that force and moment rows weigh alike. Steps are limited so that no edge moves
/// more than a quarter clearance, trial states keep both edges inside the admissible
/// eccentricity (rough films up to 2σ into the asperities), and the step is halved when two
/// iterations make no progress (the film force is only piecewise smooth).
pub fn solve_force_moment_balance(
    solver: &mut FilmSolver,
    load: LoadTarget,
    moment_nm: [f64; 2],
    mut state: JournalState,
    settings: EquilibriumSettings,
    force_scale: f64,
    inertia: Option<JournalInertia>,
) -> Result<Equilibrium, FilmError> {
    let g = solver.problem().geometry;
    let (c, half) = (g.clearance_m, 0.5 * g.length_m);
    let sigma = solver.problem().roughness.sigma_m();
    let e_max = if sigma > 0.0 {
        c + 2.0 * sigma
    } else {
        c * SMOOTH_EPS_MAX
    };
    let edges_inside = |s: &JournalState| {
        [-1.0, 1.0]
            .iter()
            .all(|&k| (s.ex_m + k * half * s.tilt_x).hypot(s.ey_m + k * half * s.tilt_y) < e_max)
    };
    let w = load.force_n;
    let mut accepted: Option<JournalState> = None;
    let mut history: Vec<f64> = Vec::new();
    let mut damping = 1.0_f64;
    let mut factorizations = 0;
    let mut last_err = f64::INFINITY;
    let mut it = 0;
    while it <= settings.max_iterations {
        let sol = match solver.solve(&state) {
            Ok(sol) => sol,
            Err(
                e @ (FilmError::PiezoviscousDivergence { .. }
                | FilmError::FilmCollapsed { .. }
                | FilmError::NotConverged { .. }),
            ) => match accepted {
                // Back halfway towards the last state the film could take.
                Some(good) if !same_state(&state, &good, 1e-6 * c, half) => {
                    state = midway(&state, &good);
                    solver.reset();
                    it += 1;
                    continue;
                }
                _ => return Err(e),
            },
            Err(e) => return Err(e),
        };
        accepted = Some(state);
        factorizations += sol.factorizations;
        let fi = inertia.map_or([0.0, 0.0], |m| m.force([state.ex_m, state.ey_m]));
        let r = [
            sol.force_n[0] + fi[0] - w[0],
            sol.force_n[1] + fi[1] - w[1],
            (sol.moment_nm[0] - moment_nm[0]) / half,
            (sol.moment_nm[1] - moment_nm[1]) / half,
        ];
        let err = r.iter().map(|v| v.abs()).fold(0.0, f64::max) / force_scale;
        if err <= settings.tolerance {
            return Ok(converged(state, w, c, sol, it, factorizations, err));
        }
        if it == settings.max_iterations {
            last_err = err;
            break;
        }
        damping = next_damping(&history, err, damping);
        history.push(err);
        last_err = err;
        let Some(jac) = sol.sensitivities.map(|s| s.jacobian) else {
            break;
        };
        let k_m = inertia.map_or(0.0, |m| m.mass_kg / (m.dt_s * m.dt_s));
        // In the scaled unknowns y = [e_x, e_y, γ_x·L/2, γ_y·L/2] and residual rows.
        let a = nalgebra::Matrix4::from_fn(|i, j| {
            let row = if i >= 2 { 1.0 / half } else { 1.0 };
            let col = if j >= 2 { 1.0 / half } else { 1.0 };
            jac[i][j] * row * col + if i == j && i < 2 { k_m } else { 0.0 }
        });
        let Some(dy) = a
            .lu()
            .solve(&nalgebra::Vector4::new(-r[0], -r[1], -r[2], -r[3]))
        else {
            break;
        };
        let mut dy = dy * damping;
        // No edge moves more than a quarter clearance per iteration.
        let edge_move = [-1.0, 1.0]
            .iter()
            .map(|&k| (dy[0] + k * dy[2]).hypot(dy[1] + k * dy[3]))
            .fold(0.0, f64::max);
        if edge_move > 0.25 * c {
            dy *= 0.25 * c / edge_move;
        }
        let mut next = JournalState {
            ex_m: state.ex_m + dy[0],
            ey_m: state.ey_m + dy[1],
            tilt_x: state.tilt_x + dy[2] / half,
            tilt_y: state.tilt_y + dy[3] / half,
        };
        // Inside the admissible region at both edges: halve towards the current state.
        let mut tries = 0;
        while !edges_inside(&next) && tries < 30 {
            next = midway(&next, &state);
            tries += 1;
        }
        if !edges_inside(&next) {
            break;
        }
        state = next;
        it += 1;
    }
    Err(FilmError::NotConverged {
        iterations: settings.max_iterations,
        residual: last_err,
    })
}

/// Whether two states differ by less than `tol` (m) at both edges (±`half` from the
/// mid-plane).
fn same_state(a: &JournalState, b: &JournalState, tol: f64, half: f64) -> bool {
    [-1.0, 1.0].iter().all(|&k| {
        (a.ex_m - b.ex_m + k * half * (a.tilt_x - b.tilt_x))
            .hypot(a.ey_m - b.ey_m + k * half * (a.tilt_y - b.tilt_y))
            < tol
    })
}

/// The state halfway between two.
fn midway(a: &JournalState, b: &JournalState) -> JournalState {
    JournalState {
        ex_m: 0.5 * (a.ex_m + b.ex_m),
        ey_m: 0.5 * (a.ey_m + b.ey_m),
        tilt_x: 0.5 * (a.tilt_x + b.tilt_x),
        tilt_y: 0.5 * (a.tilt_y + b.tilt_y),
    }
}

/// The equilibrium record of a converged state.
fn converged(
    state: JournalState,
    w: [f64; 2],
    c: f64,
    solution: FilmSolution,
    iterations: usize,
    factorizations: usize,
    residual: f64,
) -> Equilibrium {
    let e = state.ex_m.hypot(state.ey_m);
    let att = (state.ey_m.atan2(state.ex_m) - w[1].atan2(w[0])).rem_euclid(2.0 * PI);
    Equilibrium {
        state,
        eccentricity_ratio: e / c,
        attitude_rad: if att > PI { att - 2.0 * PI } else { att },
        solution,
        iterations,
        factorizations,
        residual,
    }
}

/// Iterates can cycle between cavitation/contact sets (a non-smooth force): halve the step
/// when two iterations made no progress, grow it back otherwise.
/// The iterate a position Newton step was taken from, for backtracking.
struct Backtrack {
    state: JournalState,
    /// Its relative force error.
    error: f64,
    /// Its minimum film, m.
    h_min_m: f64,
    /// The step as applied (after damping and the limits), m.
    step: [f64; 2],
    /// The fraction of `step` being tried.
    lambda: f64,
}

fn next_damping(history: &[f64], err: f64, damping: f64) -> f64 {
    if history.len() >= 2 && err > 0.9 * history[history.len() - 2] {
        (0.5 * damping).max(1.0 / 16.0)
    } else {
        (2.0 * damping).min(1.0)
    }
}
