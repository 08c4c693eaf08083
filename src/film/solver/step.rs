//! Bordered Newton for one implicit time step: the film's unknowns and the journal position
//! in one iteration.
//!
//! Why: the nested scheme (a position Newton whose every trial position gets a film solved to
//! round-off) spends most of its factorizations on films at positions that are thrown away.
//! Here each iteration linearises the film residual R(u, s) = 0 and the force balance
//! G(u, s) = F(u, s) + m·ẍ(s) − W = 0 together:
//!
//! ```text
//! [ J    R_s ] [Δu]     [R]        Δu = a + B·Δs,  J·a = −R,  J·B = −R_s
//! [ F_u  K_s ] [Δs] = − [G]   ⇒   (K_s + F_u·B)·Δs = −G − F_u·a
//! ```
//!
//! so one linear solve with J (three right-hand sides) serves both. `a` is solved to the
//! inexact-Newton tolerance; `B` (the film's position sensitivities) only needs to be good
//! enough for the position update and comes from the latest LU applied once.

use super::asperity::StiffnessSum;
use super::{FilmSolver, SolveAccuracy, Trace};
use crate::film::{FilmError, FilmSolution, JournalInertia, JournalState, Sensitivities};

/// Settings of a bordered time step, with defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepSettings {
    /// Force-balance tolerance relative to the caller's force scale.
    pub force_tolerance: f64,
    /// Film residual tolerance (relative, as [`super::FilmSettings::tolerance`]).
    pub film_tolerance: f64,
    /// Iteration limit; beyond it the step reports [`FilmError::NotConverged`].
    pub max_iterations: usize,
    /// Force error, as a fraction of `force_tolerance`, within which a film-only update may
    /// end a step: from a film residual of at most 1e-5, after the step's first update, on a
    /// rigid shell, with the forces inside this bound, the next update moves the film alone
    /// and holds the journal (no position derivatives, no new gap) when the load change that
    /// film update brings (linearized) keeps the forces inside the bound; else the journal
    /// moves as usual. The step still ends only when both tolerances hold. 0 turns it off.
    /// Default 0.1: on 24 × 240 at 1° the same iterations and factorizations per cycle on
    /// every grid measured, 2.8 % fewer instructions, and the accepted steps' force errors
    /// at most 1e-7 of the scale (12 × 120 at 4°: median 1.1e-12, against 2.2e-13 without
    /// film-only updates). Without the check of the load change the forces ended up to 7e-7
    /// (the journal held while the film's correction moved the load), and relaxed and
    /// unrelaxed cycles drifted apart by 1.4e-5 in p_max (tests/film_relax_fronts.rs)
    /// (BENCHMARKS.md session 34).
    pub film_only_force: f64,
}

/// Film residual (relative) at or below which a step's update may move the film alone
/// ([`StepSettings::film_only_force`]): a final polish, which Newton's quadratic convergence
/// takes far below the film tolerance. From larger residuals (a film in deep asperity
/// contact, whose forces the asperities balance early) film-only updates ended steps just
/// under the tolerance instead, and the cycle's mass-balance error of a load rotating at half
/// the journal speed (8 × 64, 8°) rose from 1.5e-10 to 1.04e-8; with this bound it stays at
/// 1.5e-10 (tests/film_band_lu.rs), and the 24 × 240 counts are unchanged.
const FILM_ONLY_RESIDUAL: f64 = 1e-5;

impl Default for StepSettings {
    fn default() -> Self {
        Self {
            force_tolerance: 1e-6,
            film_tolerance: 1e-8,
            // 25 until session 16: hard steps on coarse grids (wide clearances at 8°) stopped
            // a few iterations short of converging and went to the nested fallback, which
            // failed on some of them (default study: 2 of 125 evaluations failed). 40 turned 3
            // of the 5 failing conditions of those two designs into converged ones; steps that
            // converge take the same path as before.
            max_iterations: 40,
            film_only_force: 0.1,
        }
    }
}

/// One film's part of a bordered Newton iteration of a coupled system (the crank train's
/// step over all journals): what the journal puts on the film at the current iterate, and how
/// that changes with the film's update and with the journal state.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FilmLinearization {
    /// Film residual relative to its scale (as [`super::FilmSettings::tolerance`]).
    pub film_residual: f64,
    /// The film's tolerance on it.
    pub film_tolerance: f64,
    /// Film plus asperity force and moment [F_x, F_y, M_x, M_y], N and N·m (as
    /// [`FilmSolution::force_n`] and [`FilmSolution::moment_nm`]).
    pub load: [f64; 4],
    /// Their change F_u·a along the film update a = −J⁻¹R at a fixed journal state.
    pub load_change: [f64; 4],
}

/// Result of one bordered time step.
#[derive(Clone, Debug)]
pub struct StepOutcome {
    /// Journal state that balances the load (tilts as given).
    pub state: JournalState,
    /// The film at that state.
    pub solution: FilmSolution,
    /// Bordered Newton iterations.
    pub iterations: usize,
    /// Numeric factorizations spent.
    pub factorizations: usize,
    /// Of the iterations, updates that moved the film alone, the journal held
    /// ([`StepSettings::film_only_force`]).
    pub film_only_updates: usize,
    /// Force residual relative to the force scale.
    pub residual: f64,
}

/// Adds `delta(cell)` to every cell's u; returns how many cells changed branch (pressurised
/// against cavitated), which decides whether the front relaxation follows.
#[inline]
fn add_counting_flips(u: &mut [f64], delta: impl Fn(usize) -> f64) -> usize {
    let mut flips = 0;
    for (cell, u) in u.iter_mut().enumerate() {
        let old = *u;
        *u += delta(cell);
        flips += usize::from((old >= 0.0) != (*u >= 0.0));
    }
    flips
}

/// The share of the columns of cells (numerator, denominator) whose residual the calling
/// core works out beside the Jacobian in a piezoviscous film; the helper does the rest after
/// the Jacobian (see `bordered_iterations`).
const RESIDUAL_COLUMNS_HERE: (usize, usize) = (2, 3);

impl FilmSolver {
    /// Solves one time step of a transient (see [`FilmSolver::begin_transient`]): finds the
    /// journal position (tilts held at `guess`'s) at which film plus asperity force plus the
    /// journal's inertia balance `load_n`, by the bordered Newton iteration of this module,
    /// starting from `guess`. `force_scale` (N) makes the force tolerance relative. The film
    /// stays in the frame of the bearing (a feed fixed in the bearing is required, as for every
    /// transient). On failure the workspace is back at the last accepted step, so the caller
    /// may retry by another method.
    pub fn solve_step(
        &mut self,
        load_n: [f64; 2],
        guess: JournalState,
        inertia: Option<JournalInertia>,
        force_scale: f64,
        settings: StepSettings,
    ) -> Result<StepOutcome, FilmError> {
        if self.fe.is_some() {
            return Err(FilmError::InvalidInput {
                field: "fe_compliance",
                value: 0.0,
                allowed:
                    "no FE compliance in a bordered step (use solve, the nested position Newton)"
                        .into(),
            });
        }
        if self.transient.is_none() || self.problem.feed_follows_journal() {
            return Err(FilmError::InvalidInput {
                field: "transient",
                value: 0.0,
                allowed: "a transient started with begin_transient on a fixed feed".into(),
            });
        }
        if guess.tilt_x != 0.0 || guess.tilt_y != 0.0 {
            self.leave_mirror();
        }
        self.in_step = true;
        // The iteration's update buffer is kept between steps (a fresh zeroed one per step was
        // 0.7 % of a cycle's instructions).
        let mut du = std::mem::take(&mut self.step_update);
        du.resize(self.rhs.len(), 0.0);
        let result =
            self.bordered_iterations(load_n, guess, inertia, force_scale, settings, &mut du);
        self.step_update = du;
        self.in_step = false;
        if result.is_err() {
            self.drop_predictor_trial();
            if let Some(tr) = &self.transient {
                self.u.copy_from_slice(&tr.u_accepted);
            }
            self.tangent_state = None;
        }
        result
    }

    fn bordered_iterations(
        &mut self,
        w: [f64; 2],
        guess: JournalState,
        inertia: Option<JournalInertia>,
        force_scale: f64,
        settings: StepSettings,
        du: &mut Vec<f64>,
    ) -> Result<StepOutcome, FilmError> {
        let n = self.u.len();
        let c = self.problem.geometry.clearance_m;
        let sigma = self.surface.sigma_m();
        // As in the position Newton: rough films may run up to 2σ into the asperities, smooth
        // ones stay inside ε = 0.99.
        let e_max = if sigma > 0.0 {
            c + 2.0 * sigma
        } else {
            0.99 * c
        };
        let k_m = inertia.map_or(0.0, |m| m.mass_kg / (m.dt_s * m.dt_s));
        let mut s = guess;
        let e0 = s.ex_m.hypot(s.ey_m);
        if e0 > e_max {
            s.ex_m *= 0.98 * e_max / e0;
            s.ey_m *= 0.98 * e_max / e0;
        }
        self.start_iterate(&s)?;
        self.relax_after_predictor();
        // `du`: [a, B] of the last iteration, as the right-hand sides' buffer it was solved in
        // (swapped with it, not copied); written before it is read.
        let mut k_film = [[0.0; 2]; 2];
        let mut it = 0;
        // Merit max(film, force residual) of the last iterations, and the damping of the update.
        let mut merit: Vec<f64> = Vec::with_capacity(settings.max_iterations + 1);
        let mut damping = 1.0_f64;
        let mut film_only_updates = 0;
        // On a rigid shell the residual, the load and the Jacobian only read the film: the
        // Jacobian is filled on the pool's second core beside the residual and the load (in a
        // spare buffer, used when the iteration goes on). That way round because the helper
        // core reads the film from the other's cache: the Jacobian beside the residual alone
        // took this phase 94 ms over issue 3's cycle, the residual beside the Jacobian and the
        // load 90 ms, this 80 ms, all in turn 120 ms (phase timers, BENCHMARKS.md session 29).
        let ahead = self.compliance.is_none();
        loop {
            let (rmax, scale, load) = if ahead {
                let mut res = std::mem::take(&mut self.res);
                let mut v = std::mem::take(&mut self.values_ahead);
                v.resize(self.values.len(), 0.0);
                // The helper takes the last columns' residual after the Jacobian when the
                // load's pressures cost a logarithm each (a piezoviscous film): the calling
                // core's residual and load took half as long again as the Jacobian alone
                // (phase timers, BENCHMARKS.md session 32).
                let (nz, nc) = (self.nz, self.problem.grid.n_circ);
                let split = if self.problem.viscosity.alpha_per_pa > 0.0 {
                    (nc * RESIDUAL_COLUMNS_HERE.0).div_ceil(RESIDUAL_COLUMNS_HERE.1)
                } else {
                    nc
                };
                // The load's pressures are kept for the step's outputs, should this iterate
                // be the converged one.
                let mut pressures = std::mem::take(&mut self.pressures_last);
                pressures.resize(n, 0.0);
                let this = &*self;
                let (head, tail) = res.split_at_mut(split * nz);
                let (((scale, rmax), load), (scale_b, rmax_b)) = super::beside(
                    || {
                        let r = this.residual_columns_into(&this.flow, head, 0..split);
                        let load = this.load_with(|c| {
                            pressures[c] = this.pressure_of(c);
                            pressures[c]
                        });
                        (r, load)
                    },
                    || {
                        this.fill_rigid_jacobian_into(&mut v);
                        this.residual_columns_into(this.helper_flow(), tail, split..nc)
                    },
                );
                let (scale, rmax) = (scale.merge(scale_b), rmax.merge(rmax_b));
                self.pressures_last = pressures;
                self.res = res;
                self.values_ahead = v;
                (rmax.max(), scale.max().max(f64::MIN_POSITIVE), load)
            } else {
                let (rmax, scale) = self.residual();
                (rmax, scale, self.total_load())
            };
            let rel = rmax / scale;
            let f = [load[0], load[1]];
            let fi = inertia.map_or([0.0, 0.0], |m| m.force([s.ex_m, s.ey_m]));
            let g = [f[0] + fi[0] - w[0], f[1] + fi[1] - w[1]];
            let gerr = g[0].hypot(g[1]) / force_scale;
            if super::tracing() {
                eprintln!(
                    "step it {it} film {rel:.2e} force {gerr:.2e} fact {} kry {}",
                    self.factorizations, self.krylov_iterations
                );
            }
            if rel <= settings.film_tolerance && gerr <= settings.force_tolerance && it > 0 {
                // (The pressures of this iterate when the load above kept them.)
                let pressures = std::mem::take(&mut self.pressures_last);
                let kept = ahead.then_some(&pressures[..]);
                let done = self.finish_step(s, it, [rel, gerr], k_film, du, kept);
                self.pressures_last = pressures;
                return done.map(|o| StepOutcome {
                    film_only_updates,
                    ..o
                });
            }
            if it >= settings.max_iterations || !rel.is_finite() || !gerr.is_finite() {
                return Err(FilmError::NotConverged {
                    iterations: it,
                    residual: rel.max(gerr),
                });
            }
            // The semismooth iteration can fall into a two-cycle between cavitation (or
            // contact) sets, repeating the same pair of iterates. Halve the update when two
            // iterations made no progress, and double it back towards full steps otherwise.
            let m = rel.max(gerr);
            damping = if it >= 2 && m > 0.9 * merit[it - 2] {
                (0.5 * damping).max(1.0 / 16.0)
            } else {
                (2.0 * damping).min(1.0)
            };
            merit.push(m);
            // Once an update has balanced the forces well inside their tolerance and only the
            // film is short of its own, the journal may stay where it is: a film update alone
            // (no position derivatives, no new gap) on a rigid shell, when the load change it
            // brings keeps the forces inside that bound.
            let held_bound = settings.film_only_force * settings.force_tolerance;
            let film_only_candidate =
                ahead && it > 0 && rel <= FILM_ONLY_RESIDUAL && gerr <= held_bound;
            it += 1;
            if ahead {
                std::mem::swap(&mut self.values, &mut self.values_ahead);
            } else {
                self.fill_jacobian();
            }
            // a = −J⁻¹R to the inexact-Newton tolerance.
            for cell in 0..n {
                self.rhs[cell] = -self.res[cell];
            }
            let lin_tol = (0.1 * settings.film_tolerance / rel.max(1e-300)).clamp(1e-10, 1e-2);
            if film_only_candidate {
                self.linear_solve(1, SolveAccuracy::Relative(lin_tol))?;
                du[..n].copy_from_slice(&self.rhs[..n]);
                let (f_a, _) = self.load_linearization_parts::<0, 2, true>(du);
                let held = [g[0] + damping * f_a[0], g[1] + damping * f_a[1]];
                if held[0].hypot(held[1]) / force_scale <= held_bound {
                    // (`du`'s position columns and `k_film` stay the last coupled update's:
                    // the next step's tangent and the step's stiffness.)
                    let flips = add_counting_flips(&mut self.u, |cell| damping * du[cell]);
                    self.relax_after_update(flips);
                    film_only_updates += 1;
                    continue;
                }
                // The film's correction would unbalance the forces: the journal moves too.
            }
            if !film_only_candidate && self.solve_with_derivatives_beside(2)? {
                std::mem::swap(du, &mut self.rhs);
            } else {
                if !film_only_candidate {
                    self.linear_solve(1, SolveAccuracy::Relative(lin_tol))?;
                    du[..n].copy_from_slice(&self.rhs[..n]);
                }
                // B = −J⁻¹R_s from the current LU (exact if just factored, else a chord step).
                self.state_derivative_rhs(0, 2);
                self.linear_solve(2, SolveAccuracy::Stale)?;
                du[n..3 * n].copy_from_slice(&self.rhs[..2 * n]);
            }
            // Condensed force balance.
            // The load change here, the stiffness on the other core.
            let this = &*self;
            let ((f_a, _), (_, k4)) = super::beside(
                || this.load_linearization_parts::<0, 2, true>(du),
                || this.load_linearization_parts::<2, 2, false>(du),
            );
            let k = [[k4[0][0], k4[0][1]], [k4[1][0], k4[1][1]]];
            k_film = k;
            let rhs = [w[0] - fi[0] - f[0] - f_a[0], w[1] - fi[1] - f[1] - f_a[1]];
            let (a11, a12, a21, a22) = (k[0][0] + k_m, k[0][1], k[1][0], k[1][1] + k_m);
            let det = a11 * a22 - a12 * a21;
            if !(det.abs() > 0.0 && det.is_finite()) {
                return Err(FilmError::NotConverged {
                    iterations: it,
                    residual: gerr,
                });
            }
            let mut dx = damping * (a22 * rhs[0] - a12 * rhs[1]) / det;
            let mut dy = damping * (-a21 * rhs[0] + a11 * rhs[1]) / det;
            // Steps no longer than a quarter clearance, and at most halfway to the wall.
            let step = dx.hypot(dy);
            if step > 0.25 * c {
                dx *= 0.25 * c / step;
                dy *= 0.25 * c / step;
            }
            // Trust region on the approach: the film may close by at most half its current
            // minimum (floored at σ/4 in contact) per iteration. The asperity pressure and the
            // film's stiffness grow steeply as h falls, so a full Newton step from a wide film
            // overshoots into deep contact, and the semismooth iteration then cycles.
            let e_old = s.ex_m.hypot(s.ey_m);
            if e_old > 0.0 {
                let approach = (dx * s.ex_m + dy * s.ey_m) / e_old;
                let h_now = self.h_cell_min;
                let allowed = 0.5 * h_now.max(0.25 * sigma).max(1e-3 * c);
                if approach > allowed {
                    dx *= allowed / approach;
                    dy *= allowed / approach;
                }
            }
            let (nx, ny) = (s.ex_m + dx, s.ey_m + dy);
            let e_new = nx.hypot(ny);
            let scale_s = if e_new >= e_max {
                let e_old = s.ex_m.hypot(s.ey_m);
                ((e_old + 0.5 * (e_max - e_old)) / e_new).min(1.0)
            } else {
                1.0
            };
            let (tx, ty) = (nx * scale_s, ny * scale_s);
            let (dx, dy) = (tx - s.ex_m, ty - s.ey_m);
            s.ex_m = tx;
            s.ey_m = ty;
            // The film moves, and the gap with it, while the other core computes its own
            // copy of the gap's coefficients for the next Jacobian.
            let mut flips = 0;
            let (flips_out, du) = (&mut flips, &*du);
            self.update_geometry_beside(&s, move |u| {
                *flips_out = add_counting_flips(u, |cell| {
                    damping * du[cell] + du[n + cell] * dx + du[2 * n + cell] * dy
                });
            })?;
            self.relax_after_update(flips);
        }
    }

    /// The first iterate of a bordered iteration at journal state `s`: the gap there and the
    /// predicted film (with an elastic shell, the gap of the predicted pressure); the
    /// iteration's factorization and Krylov counts reset.
    fn start_iterate(&mut self, s: &JournalState) -> Result<(), FilmError> {
        self.update_geometry_beside(s, |_| {})?;
        self.start_film(s);
        self.impose_supply();
        if self.compliance.is_some() {
            // The gap depends on the predicted pressure.
            self.update_geometry(s)?;
        }
        self.factorizations = 0;
        self.krylov_iterations = 0;
        self.relax_updates_left = super::relax::UPDATES_RELAXED;
        Ok(())
    }

    /// Film plus asperity force and moment [F_x, F_y, M_x, M_y] on the journal at the current
    /// u and geometry (N, N·m; the moment ∬ z·dF about the mid-plane, as
    /// [`FilmSolution::moment_nm`]).
    fn total_load(&self) -> [f64; 4] {
        self.load_with(|c| self.pressure_of(c))
    }

    /// [`Self::total_load`] with the pressure of cell c (Pa) from `pressure`, called once per
    /// cell in order (the bordered step keeps them as it goes).
    fn load_with(&self, mut pressure: impl FnMut(usize) -> f64) -> [f64; 4] {
        let (nz, nc) = (self.nz, self.problem.grid.n_circ);
        let da = self.cell_area_m2();
        // (Zero asperity terms add nothing: each sum below stays as it is, bit for bit.)
        let contact = self.surface.sigma_m() > 0.0 && !self.asperity_zero;
        let mut f = [0.0; 4];
        for j in 0..nc {
            let (cc, sc) = (self.cos_c[j], self.sin_c[j]);
            for k in 0..nz {
                let cell = j * nz + k;
                let p = pressure(cell);
                let z = self.z_c[k];
                let asp = if contact {
                    self.asperity[cell].load((cc, sc), z)
                } else {
                    [0.0; 4]
                };
                f[0] += (p * cc + asp[0]) * da;
                f[1] += (p * sc + asp[1]) * da;
                f[2] += (z * p * cc + asp[2]) * da;
                f[3] += (z * p * sc + asp[3]) * da;
            }
        }
        f
    }

    /// The load change F_u·a of the film update `a` (column 0 of `du`) and the condensed
    /// stiffness K_s + F_u·B of the first `NC` state columns (1..=NC of `du`: e_x, e_y,
    /// γ_x, γ_y), from the current branch of every cell; rows as [`Self::total_load`].
    /// `NC` is fixed at compile time (0, 2 or 4 at the call sites), so that the loops over the
    /// columns unroll. Only the first `NR` rows are formed (2: the forces of an aligned step,
    /// which has no use for the moments; 4: all), the rest are zero.
    fn load_linearization<const NC: usize, const NR: usize>(
        &self,
        du: &[f64],
    ) -> ([f64; 4], [[f64; 4]; 4]) {
        self.load_linearization_parts::<NC, NR, true>(du)
    }

    crate::film::wide::avx2_method! {
        /// [`Self::load_linearization`], the load change only when `FA` (else zeros): the two
        /// parts are separate sums, each the same with the other or without it (the bordered
        /// step forms them on the pool's two cores).
        fn load_linearization_parts<const NC: usize, const NR: usize, const FA: bool> / load_linearization_parts_avx2 => load_linearization_parts_body(&self, du: &[f64],) -> ([f64; 4], [[f64; 4]; 4])
    }

    #[inline(always)]
    fn load_linearization_parts_body<const NC: usize, const NR: usize, const FA: bool>(
        &self,
        du: &[f64],
    ) -> ([f64; 4], [[f64; 4]; 4]) {
        let ncols = NC;
        let (nz, nc) = (self.nz, self.problem.grid.n_circ);
        let n = nz * nc;
        let da = self.cell_area_m2();
        let sigma = self.surface.sigma_m();
        let mut fa = [0.0; 4];
        let mut k = [[0.0; 4]; 4];
        // Elastic shell: the asperity load follows the cell's own pressure through δ = C·p.
        let cm = if sigma > 0.0 && !self.asperity_zero {
            self.compliance.unwrap_or(0.0)
        } else {
            0.0
        };
        for j in 0..nc {
            let (cc, sc) = (self.cos_c[j], self.sin_c[j]);
            for kk in 0..nz {
                let cell = j * nz + kk;
                let z = self.z_c[kk];
                let mut dir = [cc * da, sc * da, z * cc * da, z * sc * da];
                if cm != 0.0 {
                    let g = self.asperity[cell].gap_response((cc, sc), z);
                    for (d, g) in dir.iter_mut().zip(g) {
                        *d += g * cm * da;
                    }
                }
                let dp_du = self.dp_du(cell);
                let mut dp = [0.0; 4];
                for (b, x) in dp.iter_mut().enumerate().take(ncols) {
                    *x = dp_du * du[(1 + b) * n + cell];
                }
                let da_p = dp_du * du[cell];
                for a in 0..NR {
                    if FA {
                        fa[a] += da_p * dir[a];
                    }
                    for b in 0..ncols {
                        k[a][b] += dp[b] * dir[a];
                    }
                }
            }
        }
        // The asperity load's own stiffness (at fixed film), a column of cells at a time.
        let mut k_asp = StiffnessSum::default();
        if ncols > 0 && sigma > 0.0 && !self.asperity_zero {
            for j in 0..nc {
                let mut g = [0.0; 3];
                for kk in 0..nz {
                    let m = StiffnessSum::moments(&self.asperity[j * nz + kk], self.z_c[kk]);
                    for (g, m) in g.iter_mut().zip(m) {
                        *g += m;
                    }
                }
                k_asp.add_column((self.cos_c[j], self.sin_c[j]), g, da);
            }
        }
        let k_asp = k_asp.matrix();
        for (row, asp) in k.iter_mut().zip(k_asp).take(NR) {
            for (x, a) in row.iter_mut().zip(asp).take(ncols) {
                *x += a;
            }
        }
        (fa, k)
    }

    /// Outputs of the converged step (at the film's `pressures`, Pa, when the caller has them:
    /// [`Self::pressure_of`] of every cell); keeps B as the tangent of the next step's
    /// predictor.
    fn finish_step(
        &mut self,
        s: JournalState,
        iterations: usize,
        [film_residual, residual]: [f64; 2],
        k_film: [[f64; 2]; 2],
        du: &[f64],
        pressures: Option<&[f64]>,
    ) -> Result<StepOutcome, FilmError> {
        let _t = Trace::new("step_outputs", self.u.len());
        let n = self.u.len();
        self.score_predictor_trial();
        self.has_warm_start = true;
        let full = self.settings.friction_and_flows;
        let mut solution = self.outputs_to(&s, iterations, film_residual, full, pressures)?;
        self.record_mass(&mut solution, &s);
        self.tangent[..2 * n].copy_from_slice(&du[n..3 * n]);
        self.tangent_cols = 2;
        self.tangent_state = Some(s);
        let mut jac = [[0.0; 4]; 4];
        for a in 0..2 {
            jac[a][..2].copy_from_slice(&k_film[a]);
        }
        solution.sensitivities = Some(Sensitivities { jacobian: jac });
        solution.factorizations = self.factorizations;
        solution.krylov_iterations = self.krylov_iterations;
        Ok(StepOutcome {
            state: s,
            solution,
            iterations,
            factorizations: self.factorizations,
            film_only_updates: 0,
            residual,
        })
    }
}

/// Bordered iterations driven from outside: a coupled system (the crank train) linearizes
/// every film at its current iterate, solves its own Newton system with the films' condensed
/// stiffnesses, and moves each film with its journal. One film linear solve per iteration of
/// the coupled system, instead of a film solved to its tolerance at every trial state.
impl FilmSolver {
    /// Starts the iterations of the current time step at journal state `state`, from the film
    /// the step predictor gives there. The full grid is used (the tilt responses are odd about
    /// the mid-plane). Refuses an FE compliance (its gap field is iterated around whole film
    /// solves) and a film outside a transient on a fixed feed.
    pub fn coupled_step_begin(&mut self, state: &JournalState) -> Result<(), FilmError> {
        if self.fe.is_some() {
            return Err(FilmError::InvalidInput {
                field: "fe_compliance",
                value: 0.0,
                allowed: "no FE compliance in a coupled bordered step".into(),
            });
        }
        let Some(tr) = &self.transient else {
            return Err(FilmError::InvalidInput {
                field: "transient",
                value: 0.0,
                allowed: "a transient started with begin_transient".into(),
            });
        };
        if self.problem.feed_follows_journal() {
            return Err(FilmError::InvalidInput {
                field: "transient",
                value: 0.0,
                allowed: "a feed fixed in the bearing".into(),
            });
        }
        self.coupled_start = Some((self.tangent_state, tr.step_fresh));
        self.leave_mirror();
        self.in_step = true;
        self.start_iterate(state)?;
        self.relax_after_predictor();
        self.coupled_responses = false;
        self.coupled_evaluated = false;
        self.coupled_stiffness = None;
        let n = self.u.len();
        self.coupled_du.clear();
        self.coupled_du.resize(5 * n, 0.0);
        Ok(())
    }

    /// Evaluates the film at the current iterate: its residual and load, with `load_change`
    /// zero until [`Self::coupled_step_linearize`]. Cheap (no factorization), so that the
    /// train can test convergence before any film is linearized: the last iterate of a step
    /// needs no update.
    pub fn coupled_step_evaluate(&mut self) -> Result<FilmLinearization, FilmError> {
        let (rmax, scale) = self.residual();
        let rel = rmax / scale;
        if !rel.is_finite() {
            return Err(FilmError::NotConverged {
                iterations: 0,
                residual: rel,
            });
        }
        self.coupled_evaluated = true;
        Ok(FilmLinearization {
            film_residual: rel,
            film_tolerance: self.settings.tolerance,
            load: self.total_load(),
            load_change: [0.0; 4],
        })
    }

    /// Linearizes the film at the iterate `lin` evaluated ([`Self::coupled_step_evaluate`]):
    /// the film update a = −J⁻¹R, solved for a film residual tolerance `film_tolerance`
    /// (relative; the inexact-Newton tolerance follows from it) and kept for
    /// [`Self::coupled_step_advance`], and its load change into `lin.load_change`.
    pub fn coupled_step_linearize(
        &mut self,
        lin: &mut FilmLinearization,
        film_tolerance: f64,
    ) -> Result<(), FilmError> {
        if !self.coupled_evaluated {
            *lin = self.coupled_step_evaluate()?;
        }
        self.fill_jacobian();
        for cell in 0..self.u.len() {
            self.rhs[cell] = -self.res[cell];
        }
        self.linearize_filled(lin, film_tolerance)
    }

    /// [`Self::coupled_step_linearize`] once the Jacobian is filled and −R is in the first
    /// right-hand side.
    fn linearize_filled(
        &mut self,
        lin: &mut FilmLinearization,
        film_tolerance: f64,
    ) -> Result<(), FilmError> {
        let n = self.u.len();
        let rel = lin.film_residual;
        let lin_tol = (0.1 * film_tolerance / rel.max(1e-300)).clamp(1e-10, 1e-2);
        self.linear_solve(1, SolveAccuracy::Relative(lin_tol))?;
        self.coupled_du[..n].copy_from_slice(&self.rhs[..n]);
        let (load_change, _) = self.load_linearization::<0, 4>(&self.coupled_du);
        lin.load_change = load_change;
        Ok(())
    }

    /// [`Self::coupled_step_linearize`] followed by [`Self::coupled_step_responses`], with the
    /// same numbers; where the linearization factors the Jacobian anew, the responses' right-hand
    /// sides are written beside the factorization on the other core of the pool, and all five
    /// columns take one pass over the factors.
    pub fn coupled_step_linearize_and_respond(
        &mut self,
        lin: &mut FilmLinearization,
        film_tolerance: f64,
    ) -> Result<[[f64; 4]; 4], FilmError> {
        if !self.coupled_evaluated {
            *lin = self.coupled_step_evaluate()?;
        }
        self.fill_jacobian();
        let n = self.u.len();
        for cell in 0..n {
            self.rhs[cell] = -self.res[cell];
        }
        if !self.solve_with_derivatives_beside(4)? {
            self.linearize_filled(lin, film_tolerance)?;
            return self.coupled_step_responses();
        }
        self.coupled_du[..n].copy_from_slice(&self.rhs[..n]);
        let (load_change, _) = self.load_linearization::<0, 4>(&self.coupled_du);
        lin.load_change = load_change;
        Ok(self.keep_responses(n))
    }

    /// With the Jacobian filled and −R in the first right-hand-side column: where the solve
    /// would factor anew and the pool has a second core ([`Self::factors_beside`]), factors
    /// while the `ncols` position derivatives are written into the next columns, and solves
    /// all of them in one pass over the factors; `false` (nothing done) otherwise. The same
    /// numbers as the residual's solve, then the derivatives' on the fresh factors.
    fn solve_with_derivatives_beside(&mut self, ncols: usize) -> Result<bool, FilmError> {
        if !self.factors_beside() {
            return Ok(false);
        }
        self.factorize_beside_derivatives(1, ncols)?;
        self.lu_solve(1 + ncols);
        Ok(true)
    }

    /// Keeps the four responses B solved into the right-hand sides from `offset` on, and the
    /// condensed stiffness they give ([`Self::coupled_step_responses`]).
    fn keep_responses(&mut self, offset: usize) -> [[f64; 4]; 4] {
        let n = self.u.len();
        self.coupled_du[n..].copy_from_slice(&self.rhs[offset..offset + 4 * n]);
        self.coupled_responses = true;
        let (_, stiffness) = self.load_linearization::<4, 4>(&self.coupled_du);
        self.coupled_stiffness = Some(stiffness);
        stiffness
    }

    /// After [`Self::coupled_step_linearize`]: the film's responses B = −J⁻¹R_s to the journal
    /// state (from the latest LU applied once; kept for [`Self::coupled_step_advance`] and as
    /// the next step's predictor) and the condensed stiffness d(load)/d[e_x, e_y, γ_x, γ_y] =
    /// K_s + F_u·B of the film held on its linearized residual, rows as
    /// [`FilmLinearization::load`]. Only needed where the journal is to move.
    pub fn coupled_step_responses(&mut self) -> Result<[[f64; 4]; 4], FilmError> {
        self.state_derivative_rhs(0, 4);
        self.linear_solve(4, SolveAccuracy::Stale)?;
        Ok(self.keep_responses(0))
    }

    /// Moves the film by λ·a + B·`ds` (the last linearization's; `ds` = [Δe_x, Δe_y, Δγ_x,
    /// Δγ_y], m and rad) to the journal's new state `state`. With `ds` zero on a rigid shell
    /// the gap stays as it is (and is not recomputed).
    pub fn coupled_step_advance(
        &mut self,
        lambda: f64,
        ds: [f64; 4],
        state: &JournalState,
    ) -> Result<(), FilmError> {
        let n = self.u.len();
        self.coupled_evaluated = false;
        let du = &self.coupled_du;
        let flips = add_counting_flips(&mut self.u, |cell| {
            if ds == [0.0; 4] {
                lambda * du[cell]
            } else {
                lambda * du[cell]
                    + du[n + cell] * ds[0]
                    + du[2 * n + cell] * ds[1]
                    + du[3 * n + cell] * ds[2]
                    + du[4 * n + cell] * ds[3]
            }
        });
        if ds != [0.0; 4] || self.compliance.is_some() {
            self.update_geometry(state)?;
        }
        self.relax_after_update(flips);
        Ok(())
    }

    /// Ends the step at the current iterate (state `state`, last linearized as `lin`): its
    /// solution (lean when [`super::FilmSettings::friction_and_flows`] is off, as a solve's),
    /// with the last [`Self::coupled_step_responses`]' stiffness as its sensitivities (none
    /// when the step took none), whose B becomes the next step's predictor.
    /// [`Self::accept_step`] then makes it the new old level.
    pub fn coupled_step_finish(
        &mut self,
        state: &JournalState,
        lin: &FilmLinearization,
        iterations: usize,
    ) -> Result<FilmSolution, FilmError> {
        self.coupled_step_end(state, lin, iterations, true)
    }

    /// [`Self::coupled_step_finish`] without the outputs: forces, h_min, p_max, contact and
    /// friction stay at their defaults (the iterations, residual, stored oil and
    /// sensitivities are there). For a caller that either completes the solution with
    /// [`Self::complete_outputs`], which computes every output anew, or discards it.
    pub fn coupled_step_finish_bare(
        &mut self,
        state: &JournalState,
        lin: &FilmLinearization,
        iterations: usize,
    ) -> Result<FilmSolution, FilmError> {
        self.coupled_step_end(state, lin, iterations, false)
    }

    fn coupled_step_end(
        &mut self,
        state: &JournalState,
        lin: &FilmLinearization,
        iterations: usize,
        outputs: bool,
    ) -> Result<FilmSolution, FilmError> {
        let n = self.u.len();
        self.score_predictor_trial();
        self.in_step = false;
        self.coupled_evaluated = false;
        self.coupled_start = None;
        self.has_warm_start = true;
        let mut solution = if outputs {
            self.outputs(state, iterations, lin.film_residual)?
        } else {
            FilmSolution {
                iterations,
                residual: lin.film_residual,
                ..Default::default()
            }
        };
        self.record_mass(&mut solution, state);
        if self.coupled_responses {
            self.tangent[..4 * n].copy_from_slice(&self.coupled_du[n..5 * n]);
            self.tangent_cols = 4;
            self.tangent_state = Some(*state);
        }
        solution.sensitivities = self
            .coupled_stiffness
            .take()
            .map(|jacobian| Sensitivities { jacobian });
        solution.factorizations = self.factorizations;
        solution.krylov_iterations = self.krylov_iterations;
        Ok(solution)
    }

    /// Abandons the step: the film goes back to the last accepted level, and the next solve
    /// starts as the step's first would have.
    pub fn coupled_step_abandon(&mut self) {
        self.drop_predictor_trial();
        self.in_step = false;
        self.coupled_evaluated = false;
        if let Some((tangent_state, fresh)) = self.coupled_start.take() {
            self.tangent_state = tangent_state;
            if let Some(tr) = self.transient.as_mut() {
                tr.step_fresh = fresh;
                self.u.copy_from_slice(&tr.u_accepted);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::film::{FilmProblem, FilmSettings, Grid, SensitivityMode, Supply, SupplyFeature};
    use std::f64::consts::PI;

    /// The load linearization compiled for AVX2 ([`crate::film::wide`]) is its body's to the
    /// bit (the solver's other dispatched passes are checked in `solver::tests`).
    #[test]
    fn the_avx2_load_linearization_is_its_body_to_the_bit() {
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") {
            let (film, _) = super::super::tests::solved_film(false);
            let n = film.u.len();
            let du: Vec<f64> = (0..5 * n).map(|i| ((i * 37) % 101) as f64 - 50.0).collect();
            let a = film.load_linearization_parts_body::<4, 4, true>(&du);
            // SAFETY: the CPU has AVX2 (checked above).
            let b = unsafe { film.load_linearization_parts_avx2::<4, 4, true>(&du) };
            assert_eq!(format!("{a:?}"), format!("{b:?}"));
            assert!(a.0.iter().any(|&x| x != 0.0), "a load change to compare");
        }
    }

    /// The coupled step's film, iterated at a fixed tilted journal state, is the transient
    /// solve's film there: the same force and moment, and its condensed stiffness (a separate
    /// sum over the cells, moment rows included) the solve's exact sensitivities. The film is
    /// isoviscous and rigid, so its Jacobian depends only on the gap and the cavitation set,
    /// and the LU the responses come from is exact once the set has settled: agreement to
    /// 1e-7 of each row's largest entry (the solve's sensitivities are to 1e-9).
    #[test]
    fn a_coupled_step_at_a_fixed_state_is_the_transient_solve_there() {
        let mut prob = FilmProblem::representative_main_bearing(Grid {
            n_axial: 8,
            n_circ: 64,
        });
        prob.supply = vec![Supply {
            feature: SupplyFeature::AxialGroove {
                center_rad: PI / 2.0,
                width_rad: 5f64.to_radians(),
            },
            pressure_pa: 3e5,
        }];
        let c = prob.geometry.clearance_m;
        let settings = FilmSettings {
            sensitivities: SensitivityMode::Exact,
            tilt_sensitivities: true,
            ..Default::default()
        };
        let mut film = FilmSolver::with_problem(prob, settings).unwrap();
        let s0 = JournalState {
            ex_m: 0.5 * c,
            ey_m: -0.4 * c,
            tilt_x: 1e-4,
            tilt_y: -2e-4,
        };
        film.solve(&s0).unwrap();
        film.begin_transient(1e-4).unwrap();
        let s1 = JournalState {
            ex_m: s0.ex_m + 0.02 * c,
            ey_m: s0.ey_m - 0.01 * c,
            tilt_x: 1.2e-4,
            tilt_y: -1.9e-4,
        };
        let reference = film.solve(&s1).unwrap();
        let jac = reference.sensitivities.unwrap().jacobian;
        let load = [
            reference.force_n[0],
            reference.force_n[1],
            reference.moment_nm[0],
            reference.moment_nm[1],
        ];
        film.reset();
        film.coupled_step_begin(&s1).unwrap();
        let mut lin = film.coupled_step_evaluate().unwrap();
        film.coupled_step_linearize(&mut lin, 1e-10).unwrap();
        let mut its = 0;
        while lin.film_residual > 1e-10 {
            film.coupled_step_advance(1.0, [0.0; 4], &s1).unwrap();
            lin = film.coupled_step_evaluate().unwrap();
            film.coupled_step_linearize(&mut lin, 1e-10).unwrap();
            its += 1;
            assert!(its < 30, "no convergence: {}", lin.film_residual);
        }
        let k = film.coupled_step_responses().unwrap();
        for r in 0..4 {
            let scale = load.iter().take(2).fold(0.0f64, |a, x| a.max(x.abs()));
            let scale = if r < 2 { scale } else { scale * 0.02 };
            assert!(
                (lin.load[r] - load[r]).abs() < 1e-7 * scale,
                "load {r}: {} vs {}",
                lin.load[r],
                load[r]
            );
            let row = jac[r].iter().fold(0.0f64, |a, x| a.max(x.abs()));
            for s in 0..4 {
                assert!(
                    (k[r][s] - jac[r][s]).abs() <= 1e-7 * row,
                    "stiffness [{r}][{s}]: {} vs {}",
                    k[r][s],
                    jac[r][s]
                );
            }
        }
        film.coupled_step_abandon();
    }
}
