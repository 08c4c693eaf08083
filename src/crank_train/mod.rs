//! The crank train: the Craig–Bampton reduced crankshaft carried by its main-journal supports
//! (oil films, or linear springs for checks), integrated implicitly over crank angle with one
//! Newton solve per step over all journal DOFs — translations and tilts — until the whole train
//! repeats from cycle to cycle.
//!
//! This module owns that coupling: the shaft's equation of motion in reduced coordinates, the
//! step loop, the train's periodicity and force balance. It knows the shaft only as a
//! [`ReducedCrankshaft`], the bearings only through [`JournalSupport`], and the engine only as
//! a function giving the pin forces at a crank angle. It must not know studies, oils or
//! optimizers.
//!
//! # Model
//!
//! With q the reduced coordinates (journal DOFs first, then modal amplitudes), per step n → n+1
//! of length Δt (paper eqs. 5–7 with the films as the boundary forces):
//!
//! ```text
//!   M̄ (q − 2qₙ + qₙ₋₁)/Δt² + K̄ q + Σⱼ Gⱼᵀ Fⱼ(Gⱼ q) = f̄(t),     f̄ = Tᵀ P (pin forces)
//! ```
//!
//! where Gⱼ picks journal j's state [e_x, e_y, γ_x, γ_y] (at a hinged journal γ is the mean of
//! the two sides, and the film moment is shared between them) and Fⱼ = [F_x, F_y, M_x, M_y] is
//! what the journal puts on its support at the end of the step — for a film, the implicit
//! (BDF2) step of the mass-conserving Reynolds equation, so squeeze and cavitation history are
//! in it. The modal rows carry no support force and are linear, so they are eliminated exactly
//! (a Schur complement built once per step length); Newton runs on the journal DOFs only, with
//! the supports in parallel (rayon). A step first runs bordered iterations
//! ([`CrankTrainSettings::bordered_steps`]): each film is linearized once per iteration at its
//! current, unconverged iterate (its update a = −J⁻¹R and responses B = −J⁻¹R_s), the train
//! solves (K̄_S + Σ GᵀKⱼG) Δq = −r − Σ GᵀF_u·aⱼ with the condensed stiffnesses Kⱼ = K_s + F_u·B,
//! and every film moves with its journal by a + B·Δs, until forces and films both converge.
//! Where that fails (or a support cannot, e.g. an FE housing) the nested step runs: the films
//! solved to their tolerance at every trial state, the Jacobian K̄_S + Σ GᵀJⱼG from their
//! sensitivities, a backtracking line search. A step whose Newton fails is retaken in 4, then 16
//! sub-steps from the same old levels, then 64.
//!
//! The bearing housings are rigid and on one straight line (their centres at the origin of
//! each film's frame); the film's z runs along the shaft's z (MB1 → MB7). The shaft's second
//! time derivative is the same backward difference as a single bearing's journal mass
//! ([`crate::cycle`]): first order, and it damps the fixed-interface modes (kHz, far above the
//! load harmonics) rather than resolving them. Gravity, gyroscopic moments and torsion are
//! neglected (see [`crate::crankshaft`]).
//!
//! # Limits
//!
//! - Rigid shells: a tilted journal loads a bearing edge, and without elastic deformation the
//!   edge pressure is not grid-converged (measured at 1900 rpm: 607 / 933 / 1705 MPa on 8 × 64
//!   / 12 × 120 / 24 × 240, 4°), while the edge film and the friction are: MB1's cycle min
//!   h_min is −0.08 / −0.10 / −0.14 µm. (Until the films integrated the asperity load over
//!   each cell's width and took h_min at the edges, it was 0.92 / 0.58 / 0.19 µm: the cell
//!   centres approached the edge as the grid was refined, BENCHMARKS.md, session 21.)
//!   `[main_bearings] elastic_layer_mm` gives the films an elastic shell (thin-layer
//!   compliance, [`crate::elastic`]); on one tilted film (tilt 2e-4, edge near contact) that
//!   brings p_max from 2030 / 1801 / 1632 MPa (rigid) to 78 / 77 / 80 MPa on 8 × 64 / 12 × 120
//!   / 24 × 240 (tests/film_elastic.rs). In the coupled cycle at 1900 rpm a 1 mm layer gives
//!   232 / 254 / 273 MPa and MB1's h_min −0.01 / 0.00 / −0.06 µm on 8 × 64 at 8° / 12 × 120 /
//!   24 × 240 at 4°: both converge, and the end bearings still run into their edges. (A 3 mm
//!   layer once stalled while the supports kept the journal inside the rigid clearance
//!   circle: an elastic shell recedes, and the journal now may
//!   follow it, [`JournalSupport::admissible`].) A compliance matrix condensed from an FE
//!   model of the housing works the same way (`[main_bearings] fe_compliance_*`).
//! - The first cycle is a start-up (loads ramped from zero), by default run on coarser
//!   grids, whose shaft state and films then carry over to the films' own grids
//!   ([`CrankTrainSettings::coarse_start_cycles`]); periodicity is judged from the second
//!   cycle on the own grids.
//! - Cost: the films are >95 % of the time. A bordered step takes about 6.5 film
//!   linearizations (the film's residual after the step predictor is ~0.4 and its cavitation
//!   set moves a ring of cells per iteration), half the factorizations of the nested step
//!   (BENCHMARKS.md, session 18); about 1 % of the steps fall back to the nested step.

mod support;

pub use support::{JournalSupport, LinearSupport};

use crate::crankshaft::{NodeDofs, ReducedCrankshaft};
use crate::cycle::{record, summarize, CycleResult, LastCycle, StepRecord};
use crate::film::{FilmError, FilmLinearization, FilmSolution, JournalState};
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;
use std::time::Instant;

/// Iterations of a bordered step ([`Train::bordered_step`]) before it is left to the nested
/// Newton step.
const BORDERED_MAX_ITERATIONS: usize = 15;

/// The first cycle on the supports' own grids whose periodicity is judged: the first one
/// starts from the start-up's films carried over from coarser grids (or from rest), so its
/// records are replaced unless it is the last one run.
const FIRST_JUDGED_CYCLE: usize = 2;

/// Film residual tolerance of a bordered step (relative, or the film's own if looser), as
/// the single bearing's bordered step ([`crate::film::StepSettings::film_tolerance`]): a
/// film residual of 1e-8 moves its force by about 1e-8 of the load, far inside the step's
/// force tolerance.
const BORDERED_FILM_TOLERANCE: f64 = 1e-8;

/// Settings of the crank-train run, with defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CrankTrainSettings {
    /// Crank-angle step, degrees (divides 720).
    pub step_deg: f64,
    /// Most cycles (720° CA each).
    pub max_cycles: usize,
    /// Periodicity tolerance: every journal's position (and edge displacement from its tilt)
    /// at the cycle start repeats within this fraction of its clearance.
    pub periodicity_tolerance: f64,
    /// Force tolerance of each step's balance, relative to the largest pin force of the cycle
    /// (moments: that force times the bearing width). Default 1e-4 (≈ 30 N at 25 MPa): at
    /// 1900 rpm it gives the same cycle min h_min as 1e-5 to 1 nm, with 8 % fewer Newton
    /// iterations.
    pub force_tolerance: f64,
    /// Newton iterations per step before the step is retaken in sub-steps.
    pub max_newton: usize,
    /// Include the shaft's inertia (M̄ q̈); off: quasi-static shaft.
    pub shaft_inertia: bool,
    /// The run starts from centred journals and an unloaded shaft and ramps the pin forces
    /// up smoothly over this many degrees of the first cycle (0: full loads from the start,
    /// with the journals at rest under their rigid-support loads).
    pub ramp_deg: f64,
    /// Start-up cycles on the supports' coarsest halving ([`JournalSupport::half_grid_copy`],
    /// repeated while every support has one: for films, down to 6 × 48 cells or more), the
    /// ramp included, before the cycles on their own grids, when `max_cycles` ≥ 2; the fine
    /// films then start from the start-up's shaft state and films (journal states and fill
    /// fields carried over grid by grid). Measured at 1900 rpm on 12 × 120 and 24 × 240:
    /// periodic after two fine cycles instead of three. They change only the path to the
    /// periodic cycle; `cycles` counts the fine ones. A start-up that fails is dropped and the
    /// run starts cold. 0: none.
    pub coarse_start_cycles: usize,
    /// Steps by bordered iterations first ([`JournalSupport::bordered_begin`]: one film
    /// linear solve per train Newton iteration), the nested Newton step (films solved to
    /// their tolerance at every trial) where they do not converge or a support cannot take
    /// them. Off: nested steps only.
    pub bordered_steps: bool,
    /// From the second cycle on the supports' own grids, each step starts from the change
    /// the same step made in the last cycle (shaft coordinates and the supports' own
    /// unknowns, [`JournalSupport::expect_step_change`]) instead of the last two levels
    /// extrapolated in time. It changes the path of each step's Newton iteration, not the
    /// converged step. Measured at 1900 rpm on 24 × 240 at 4°: the second cycle's train
    /// Newton iterations 1207 → 760, support solves 9485 → 6580 (BENCHMARKS.md, session 25).
    /// It keeps the last cycle's accepted levels: steps + 1 of every film (58 MB for seven
    /// 24 × 240 films at 4°). Not where the last cycle's step was still in the load ramp.
    pub previous_cycle_predictor: bool,
}

impl Default for CrankTrainSettings {
    fn default() -> Self {
        Self {
            step_deg: 4.0,
            max_cycles: 8,
            periodicity_tolerance: 1e-3,
            force_tolerance: 1e-4,
            max_newton: 30,
            shaft_inertia: true,
            ramp_deg: 180.0,
            coarse_start_cycles: 1,
            bordered_steps: true,
            previous_cycle_predictor: true,
        }
    }
}

/// The forces on the whole shaft at one step (bearing frame, N).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct BalanceRecord {
    /// Crank angle at the end of the step within the cycle, degrees.
    pub crank_angle_deg: f64,
    /// Σ pin forces.
    pub pin_force_n: [f64; 2],
    /// Σ forces the journals put on their supports.
    pub support_force_n: [f64; 2],
    /// The shaft's inertia force, d(momentum)/dt = Σ m ü over the shaft.
    pub shaft_inertia_n: [f64; 2],
}

impl BalanceRecord {
    /// |Σ pins − Σ supports − inertia|, N: zero at an exact balance.
    pub fn imbalance_n(&self) -> f64 {
        let d = |k: usize| self.pin_force_n[k] - self.support_force_n[k] - self.shaft_inertia_n[k];
        d(0).hypot(d(1))
    }
}

/// Result of a crank-train run to periodicity.
#[derive(Clone, Debug, Default)]
pub struct CrankTrainResult {
    /// Per main bearing (MB1 first): the steps and summary of the last cycle; each step's load
    /// is the force the journal put on the bearing.
    pub bearings: Vec<CycleResult>,
    /// Per step of the last cycle: the forces on the whole shaft.
    pub balance: Vec<BalanceRecord>,
    /// Cycles run on the supports' own grids.
    pub cycles: usize,
    /// Start-up cycles run before them on coarser grids
    /// ([`CrankTrainSettings::coarse_start_cycles`]; 0 when there were none or they failed).
    pub startup_cycles: usize,
    /// Largest change of a journal's state at the cycle start between the last two cycles,
    /// in clearances.
    pub periodicity_residual: f64,
    /// Whether the periodicity tolerance was reached.
    pub periodic: bool,
    /// Newton iterations over the last cycle (a bordered step's that fell back included).
    pub newton_iterations: usize,
    /// Support solves (all bearings) over the last cycle.
    pub support_solves: usize,
    /// Steps of the last cycle retaken in sub-steps.
    pub substepped_steps: usize,
    /// Steps of the last cycle whose bordered iterations did not converge (or were refused),
    /// taken by the nested Newton step ([`CrankTrainSettings::bordered_steps`]).
    pub bordered_fallbacks: usize,
    /// Wall time in support solves over the whole run, s.
    pub support_wall_s: f64,
    /// Wall time of the whole run, s.
    pub wall_s: f64,
}

/// Errors of a crank-train run.
#[derive(Debug, thiserror::Error)]
pub enum CrankTrainError {
    /// A setting or input is out of range.
    #[error("invalid crank-train input `{field}` = {value}: allowed {allowed}")]
    Invalid {
        /// Field.
        field: &'static str,
        /// Value.
        value: f64,
        /// Allowed range.
        allowed: String,
    },
    /// A support failed where no fallback was left.
    #[error("main bearing {bearing} at crank angle {crank_deg:.1}° of cycle {cycle}: {source}")]
    Support {
        /// Bearing (1-based).
        bearing: usize,
        /// Crank angle, degrees.
        crank_deg: f64,
        /// Cycle (1-based).
        cycle: usize,
        /// The support's error.
        #[source]
        source: FilmError,
    },
    /// The step's Newton iteration found no balance, in full and in sub-steps.
    #[error("no force balance of the crank train at crank angle {crank_deg:.1}° of cycle {cycle}: {reason}")]
    NotConverged {
        /// Crank angle, degrees.
        crank_deg: f64,
        /// Cycle (1-based).
        cycle: usize,
        /// Why.
        reason: String,
    },
    /// The shaft's step matrix is singular.
    #[error("crank train: {0}")]
    Singular(String),
}

/// How journal j's state is read from the boundary coordinates: per state component
/// [e_x, e_y, γ_x, γ_y], up to two (index, weight) pairs.
#[derive(Clone, Copy, Debug)]
struct JournalMap([[(usize, f64); 2]; 4]);

impl JournalMap {
    fn new(d: &NodeDofs) -> Self {
        let tilt = |k: usize| {
            if d.is_hinged() {
                [(d.tilt_left[k], 0.5), (d.tilt_right[k], 0.5)]
            } else {
                [(d.tilt_left[k], 1.0), (d.tilt_left[k], 0.0)]
            }
        };
        Self([
            [(d.ux, 1.0), (d.ux, 0.0)],
            [(d.uy, 1.0), (d.uy, 0.0)],
            tilt(0),
            tilt(1),
        ])
    }

    fn state(&self, q: &DVector<f64>) -> JournalState {
        let v = |k: usize| self.0[k].iter().map(|&(i, w)| w * q[i]).sum::<f64>();
        JournalState {
            ex_m: v(0),
            ey_m: v(1),
            tilt_x: v(2),
            tilt_y: v(3),
        }
    }

    /// Writes `s` into q (at a hinged journal both sides take the tilt).
    fn set(&self, q: &mut DVector<f64>, s: &JournalState) {
        let v = s.to_array();
        for (k, pairs) in self.0.iter().enumerate() {
            for &(i, w) in pairs {
                if w != 0.0 {
                    q[i] = v[k];
                }
            }
        }
    }

    /// r += Gᵀ f.
    fn add_force(&self, r: &mut DVector<f64>, f: [f64; 4]) {
        for (k, pairs) in self.0.iter().enumerate() {
            for &(i, w) in pairs {
                r[i] += w * f[k];
            }
        }
    }

    /// a += Gᵀ J G.
    fn add_jacobian(&self, a: &mut DMatrix<f64>, jac: &[[f64; 4]; 4]) {
        for (k, rows) in self.0.iter().enumerate() {
            for (l, cols) in self.0.iter().enumerate() {
                for &(i, wi) in rows {
                    for &(c, wc) in cols {
                        a[(i, c)] += wi * wc * jac[k][l];
                    }
                }
            }
        }
    }
}

/// The shaft's step equations for one step length, with the modal rows eliminated:
/// A = K̄ + a·M̄ (a = 1/Δt², or 0 for a quasi-static shaft), boundary block S = A_bb − P A_mb
/// with P = A_bm A_mm⁻¹.
struct StepSystem {
    a: f64,
    s: DMatrix<f64>,
    p: DMatrix<f64>,
    amm_inv: DMatrix<f64>,
    amb: DMatrix<f64>,
}

impl StepSystem {
    fn new(shaft: &ReducedCrankshaft, a: f64) -> Result<Self, CrankTrainError> {
        let (nb, nm) = (shaft.n_boundary, shaft.n_modes);
        let full = &shaft.k + &shaft.m * a;
        let abb = full.view((0, 0), (nb, nb)).into_owned();
        let abm = full.view((0, nb), (nb, nm)).into_owned();
        let amb = full.view((nb, 0), (nm, nb)).into_owned();
        let amm = full.view((nb, nb), (nm, nm)).into_owned();
        let amm_inv = if nm == 0 {
            DMatrix::zeros(0, 0)
        } else {
            amm.cholesky()
                .ok_or_else(|| {
                    CrankTrainError::Singular("modal block K̄ + M̄/Δt² not definite".into())
                })?
                .inverse()
        };
        let p = &abm * &amm_inv;
        let s = abb - &p * &amb;
        Ok(Self {
            a,
            s,
            p,
            amm_inv,
            amb,
        })
    }

    /// g = f̄ − a·M̄(−2qₙ + qₙ₋₁): the right-hand side of A q + GᵀF = g.
    fn rhs(
        &self,
        shaft: &ReducedCrankshaft,
        f: &DVector<f64>,
        qn: &DVector<f64>,
        qnm1: &DVector<f64>,
    ) -> DVector<f64> {
        if self.a == 0.0 {
            return f.clone();
        }
        f - &shaft.m * ((qnm1 - qn * 2.0) * self.a)
    }

    /// The boundary right-hand side g_b − P g_m.
    fn boundary_rhs(&self, g: &DVector<f64>) -> DVector<f64> {
        let nb = self.s.nrows();
        let gb = g.rows(0, nb).into_owned();
        if self.p.ncols() == 0 {
            return gb;
        }
        gb - &self.p * g.rows(nb, self.p.ncols())
    }

    /// The full q from the boundary part: η = A_mm⁻¹(g_m − A_mb q_b).
    fn full(&self, g: &DVector<f64>, qb: &DVector<f64>) -> DVector<f64> {
        let (nb, nm) = (self.s.nrows(), self.amm_inv.nrows());
        let mut q = DVector::zeros(nb + nm);
        q.rows_mut(0, nb).copy_from(qb);
        if nm > 0 {
            let eta = &self.amm_inv * (g.rows(nb, nm) - &self.amb * qb);
            q.rows_mut(nb, nm).copy_from(&eta);
        }
        q
    }
}

/// The run's fixed data: shaft, maps, scales.
struct Train<'a> {
    shaft: &'a ReducedCrankshaft,
    maps: Vec<JournalMap>,
    /// Per journal: clearance, width.
    scales: Vec<(f64, f64)>,
    /// Largest pin force over the cycle, N.
    force_scale: f64,
    tolerance: f64,
    max_newton: usize,
    inertia: bool,
    pins: &'a (dyn Fn(f64) -> Vec<[f64; 2]> + Sync),
    /// Load ramp of the first cycle, degrees (0: none).
    ramp_deg: f64,
}

/// One step's outcome.
struct Step {
    qb: DVector<f64>,
    q: DVector<f64>,
    sols: Vec<FilmSolution>,
    newton: usize,
    solves: usize,
    /// The supports have accepted it already (sub-steps).
    accepted: bool,
}

/// Why a step's Newton stopped.
enum StepFailure {
    Support(usize, FilmError),
    Stalled(String),
}

impl Train<'_> {
    /// The pin forces at crank angle `deg` from the start of the run (ramped in the first
    /// `ramp_deg` by a smooth step 3s² − 2s³).
    fn pin_forces(&self, deg: f64) -> Vec<[f64; 2]> {
        let mut f = (self.pins)(deg.rem_euclid(720.0));
        if deg < self.ramp_deg {
            let s = deg / self.ramp_deg;
            let w = s * s * (3.0 - 2.0 * s);
            f.iter_mut().for_each(|x| {
                x[0] *= w;
                x[1] *= w;
            });
        }
        f
    }

    fn states(&self, qb: &DVector<f64>) -> Vec<JournalState> {
        self.maps.iter().map(|m| m.state(qb)).collect()
    }

    fn respond_all<S: JournalSupport>(
        &self,
        supports: &mut [S],
        qb: &DVector<f64>,
        wall: &mut f64,
    ) -> Result<Vec<FilmSolution>, StepFailure> {
        let states = self.states(qb);
        let out: Vec<Result<FilmSolution, FilmError>> = timed(wall, || {
            supports
                .par_iter_mut()
                .zip(states.par_iter())
                .map(|(s, st)| s.respond(st))
                .collect()
        });
        out.into_iter()
            .enumerate()
            .map(|(j, r)| r.map_err(|e| StepFailure::Support(j, e)))
            .collect()
    }

    /// Keeps every journal's state admissible for its support.
    /// The bearings (1-based) whose journal state in `qb` lies outside their admissible
    /// region ([`JournalSupport::admissible`]).
    fn outside_admissible<S: JournalSupport>(
        &self,
        supports: &[S],
        qb: &DVector<f64>,
    ) -> Vec<usize> {
        self.maps
            .iter()
            .zip(supports)
            .enumerate()
            .filter(|(_, (m, s))| {
                let st = m.state(qb);
                s.admissible(st) != st
            })
            .map(|(j, _)| j + 1)
            .collect()
    }

    fn clamp<S: JournalSupport>(&self, supports: &[S], qb: &mut DVector<f64>) {
        for (m, s) in self.maps.iter().zip(supports) {
            let st = m.state(qb);
            let a = s.admissible(st);
            if a != st {
                m.set(qb, &a);
            }
        }
    }

    /// Boundary residual S q_b + Σ GᵀF − h, its scaled max-norm (≤ 1: converged) and scaled
    /// 2-norm (the line search's merit).
    fn residual(
        &self,
        sys: &StepSystem,
        h: &DVector<f64>,
        qb: &DVector<f64>,
        sols: &[FilmSolution],
    ) -> (DVector<f64>, f64, f64) {
        let loads: Vec<[f64; 4]> = sols
            .iter()
            .map(|s| [s.force_n[0], s.force_n[1], s.moment_nm[0], s.moment_nm[1]])
            .collect();
        self.residual_of_loads(sys, h, qb, &loads)
    }

    /// [`Self::residual`] with the supports' loads [F_x, F_y, M_x, M_y] given.
    fn residual_of_loads(
        &self,
        sys: &StepSystem,
        h: &DVector<f64>,
        qb: &DVector<f64>,
        loads: &[[f64; 4]],
    ) -> (DVector<f64>, f64, f64) {
        let mut r = &sys.s * qb - h;
        for (m, f) in self.maps.iter().zip(loads) {
            m.add_force(&mut r, *f);
        }
        let (mut worst, mut sum): (f64, f64) = (0.0, 0.0);
        for (m, &(_, width)) in self.maps.iter().zip(&self.scales) {
            for (k, pairs) in m.0.iter().enumerate() {
                let scale = if k < 2 { 1.0 } else { width };
                for &(i, w) in pairs {
                    if w != 0.0 {
                        let x = r[i] / (self.tolerance * self.force_scale * scale);
                        worst = worst.max(x.abs());
                        sum += x * x;
                    }
                }
            }
        }
        (r, worst, sum.sqrt())
    }

    /// The right-hand sides of the step ending at `crank_deg` from old levels qₙ, qₙ₋₁: the
    /// full one g and its journal part h.
    fn step_rhs(
        &self,
        sys: &StepSystem,
        crank_deg: f64,
        qn: &DVector<f64>,
        qnm1: &DVector<f64>,
    ) -> Result<(DVector<f64>, DVector<f64>), String> {
        let f = self
            .shaft
            .load_vector(&self.pin_forces(crank_deg))
            .map_err(|e| e.to_string())?;
        let g = sys.rhs(self.shaft, &f, qn, qnm1);
        let h = sys.boundary_rhs(&g);
        Ok((g, h))
    }

    /// The step of [`Self::step`] by bordered iterations: every support linearized once per
    /// iteration (one film linear solve) at its current iterate, the train's Newton system
    /// on their condensed stiffnesses, and each support moved with its journal. `Err` (the
    /// linearizations spent) when a support cannot take them or the iteration does not
    /// converge in [`BORDERED_MAX_ITERATIONS`]: the supports are then back at their last
    /// accepted step, for [`Self::step`].
    ///
    /// Why: [`Self::step`] solves every film to its tolerance at every trial state, 8–9 film
    /// Newton iterations per step over ~4 train iterations (session 16), most of them on
    /// states that are then moved.
    #[allow(clippy::too_many_arguments)]
    fn bordered_step<S: JournalSupport>(
        &self,
        supports: &mut [S],
        sys: &StepSystem,
        crank_deg: f64,
        qn: &DVector<f64>,
        qnm1: &DVector<f64>,
        guess: &DVector<f64>,
        wall: &mut f64,
    ) -> Result<Step, usize> {
        let nb = self.shaft.n_boundary;
        let (g, h) = self
            .step_rhs(sys, crank_deg, qn, qnm1)
            .map_err(|_| 0usize)?;
        let mut qb = guess.rows(0, nb).into_owned();
        self.clamp(supports, &mut qb);
        let mut states = self.states(&qb);
        let began: Vec<bool> = timed(wall, || {
            supports
                .par_iter_mut()
                .zip(states.par_iter())
                .map(|(s, st)| s.bordered_begin(st))
                .collect()
        });
        let abandon = |supports: &mut [S]| supports.iter_mut().for_each(|s| s.bordered_abandon());
        if !began.iter().all(|b| *b) {
            abandon(supports);
            return Err(0);
        }
        let mut spent = 0;
        let mut merits: Vec<f64> = Vec::with_capacity(BORDERED_MAX_ITERATIONS + 1);
        let mut damping = 1.0_f64;
        // A film's residual in units of its tolerance (≤ 1: converged).
        let film_error =
            |l: &FilmLinearization| l.film_residual / l.film_tolerance.max(BORDERED_FILM_TOLERANCE);
        // The films' residuals and loads at the iterate, when the last update already
        // evaluated them in the same parallel task as the move (one barrier fewer per
        // iteration; each film's operations and their order are unchanged).
        let mut evaluated: Option<Vec<Result<FilmLinearization, FilmError>>> = None;
        for it in 0..=BORDERED_MAX_ITERATIONS {
            // Residuals and loads first (cheap): the converged iterate needs no update.
            let lins: Result<Vec<FilmLinearization>, FilmError> = match evaluated.take() {
                Some(e) => e.into_iter().collect(),
                None => timed(wall, || {
                    supports
                        .par_iter_mut()
                        .map(|s| s.bordered_evaluate())
                        .collect()
                }),
            };
            spent += 1;
            let Ok(mut lins) = lins else {
                abandon(supports);
                return Err(spent);
            };
            let loads: Vec<[f64; 4]> = lins.iter().map(|l| l.load).collect();
            let (r, norm, _) = self.residual_of_loads(sys, &h, &qb, &loads);
            let films = lins.iter().map(film_error).fold(0.0, f64::max);
            if crate::film::tracing() {
                eprintln!(
                    "crank train {crank_deg:.1}°: bordered {it}, force {norm:.3e}, film {films:.3e} of the tolerances"
                );
            }
            if it > 0 && norm <= 1.0 && films <= 1.0 {
                let sols: Result<Vec<FilmSolution>, FilmError> = timed(wall, || {
                    supports
                        .par_iter_mut()
                        .zip(states.par_iter())
                        .zip(lins.par_iter())
                        .map(|((s, st), l)| s.bordered_finish_bare(st, l, it))
                        .collect()
                });
                let Ok(sols) = sols else {
                    abandon(supports);
                    return Err(spent);
                };
                let q = sys.full(&g, &qb);
                return Ok(Step {
                    qb,
                    q,
                    sols,
                    newton: it,
                    solves: spent * supports.len(),
                    accepted: false,
                });
            }
            if it == BORDERED_MAX_ITERATIONS || !(norm.is_finite() && films.is_finite()) {
                break;
            }
            // As the single bearing's bordered step: halve the update when two iterations
            // made no progress (the films are only piecewise smooth), else back towards
            // full steps.
            let merit = norm;
            damping = if it >= 2 && merit > 0.9 * merits[it - 2] && merit > 1.0 {
                (0.5 * damping).max(1.0 / 16.0)
            } else {
                (2.0 * damping).min(1.0)
            };
            merits.push(merit);
            if norm <= 1.0 {
                // The forces balance: the films converge where they are (their own Newton
                // iterations, the gaps left as they are) before the balance is checked again.
                // A film already within its tolerance stays as it is (no factorization).
                let moved: Result<Vec<_>, FilmError> = timed(wall, || {
                    supports
                        .par_iter_mut()
                        .zip(lins.par_iter_mut().zip(states.par_iter()))
                        .map(|(s, (l, st))| {
                            if film_error(l) > 1.0 {
                                s.bordered_linearize(l, BORDERED_FILM_TOLERANCE)?;
                                s.bordered_advance(1.0, [0.0; 4], st)?;
                            }
                            Ok(s.bordered_evaluate())
                        })
                        .collect()
                });
                match moved {
                    Ok(e) => evaluated = Some(e),
                    Err(_) => break,
                }
                continue;
            }
            let stiffness: Result<Vec<[[f64; 4]; 4]>, FilmError> = timed(wall, || {
                supports
                    .par_iter_mut()
                    .zip(lins.par_iter_mut())
                    .map(|(s, l)| s.bordered_linearize_and_stiffness(l, BORDERED_FILM_TOLERANCE))
                    .collect()
            });
            let Ok(stiffness) = stiffness else {
                break;
            };
            let mut jac = sys.s.clone();
            let mut rhs = -&r;
            for ((m, l), k) in self.maps.iter().zip(&lins).zip(&stiffness) {
                m.add_jacobian(&mut jac, k);
                m.add_force(&mut rhs, l.load_change.map(|x| -x));
            }
            let Some(dq) = jac.lu().solve(&rhs) else {
                break;
            };
            // The trust region of `step`: no journal edge moves more than a quarter of its
            // clearance per iteration.
            let mut lambda = damping;
            for (m, &(c, w)) in self.maps.iter().zip(&self.scales) {
                let d = m.state(&dq);
                let edge = damping * (d.ex_m.hypot(d.ey_m) + 0.5 * w * d.tilt_x.hypot(d.tilt_y));
                if edge > 0.25 * c {
                    lambda = lambda.min(damping * 0.25 * c / edge);
                }
            }
            let mut trial = &qb + &dq * lambda;
            self.clamp(supports, &mut trial);
            let next = self.states(&trial);
            let moved: Result<Vec<_>, FilmError> = timed(wall, || {
                supports
                    .par_iter_mut()
                    .zip(states.par_iter().zip(next.par_iter()))
                    .map(|(s, (a, b))| {
                        s.bordered_advance(damping, b.minus(a), b)?;
                        Ok(s.bordered_evaluate())
                    })
                    .collect()
            });
            match moved {
                Ok(e) => evaluated = Some(e),
                Err(_) => break,
            }
            qb = trial;
            states = next;
        }
        abandon(supports);
        Err(spent)
    }

    /// One implicit step of length Δt (system `sys`) ending at crank angle `crank_deg`, from
    /// old levels qₙ, qₙ₋₁, starting Newton at `guess`.
    #[allow(clippy::too_many_arguments)]
    fn step<S: JournalSupport>(
        &self,
        supports: &mut [S],
        sys: &StepSystem,
        crank_deg: f64,
        qn: &DVector<f64>,
        qnm1: &DVector<f64>,
        guess: DVector<f64>,
        wall: &mut f64,
    ) -> Result<Step, StepFailure> {
        let nb = self.shaft.n_boundary;
        let (g, h) = self
            .step_rhs(sys, crank_deg, qn, qnm1)
            .map_err(StepFailure::Stalled)?;
        let mut solves = 0;
        // From the guess, and from the last position if the supports refuse the guess.
        let mut qb = guess.rows(0, nb).into_owned();
        self.clamp(supports, &mut qb);
        let mut sols = match self.respond_all(supports, &qb, wall) {
            Ok(s) => s,
            Err(_) => {
                qb = qn.rows(0, nb).into_owned();
                solves += supports.len();
                self.respond_all(supports, &qb, wall)?
            }
        };
        solves += supports.len();
        let (mut r, mut norm, mut merit) = self.residual(sys, &h, &qb, &sols);
        let mut newton = 0;
        while norm > 1.0 {
            if newton == self.max_newton {
                return Err(StepFailure::Stalled(format!(
                    "{} Newton iterations, residual {:.2e} of the force tolerance",
                    newton, norm
                )));
            }
            newton += 1;
            if crate::film::tracing() {
                eprintln!("crank train {crank_deg:.1}°: Newton {newton}, residual {norm:.3e}");
                for (j, st) in self.states(&qb).iter().enumerate() {
                    let m = &self.maps[j];
                    eprintln!(
                        "  MB{} residual F = ({:.3e}, {:.3e}) N, M = ({:.3e}, {:.3e}) N·m",
                        j + 1,
                        r[m.0[0][0].0],
                        r[m.0[1][0].0],
                        r[m.0[2][0].0],
                        r[m.0[3][0].0]
                    );
                    let f = sols[j].force_n;
                    eprintln!(
                        "  MB{} e = ({:.2}, {:.2}) µm, tilt = ({:.2e}, {:.2e}), F = ({:.0}, {:.0}) N, M = ({:.1}, {:.1}) N·m",
                        j + 1,
                        st.ex_m * 1e6,
                        st.ey_m * 1e6,
                        st.tilt_x,
                        st.tilt_y,
                        f[0],
                        f[1],
                        sols[j].moment_nm[0],
                        sols[j].moment_nm[1]
                    );
                }
            }
            let mut jac = sys.s.clone();
            for (m, s) in self.maps.iter().zip(&sols) {
                let Some(sens) = s.sensitivities else {
                    return Err(StepFailure::Stalled(
                        "a support gave no sensitivities".into(),
                    ));
                };
                m.add_jacobian(&mut jac, &sens.jacobian);
            }
            let dq = jac
                .lu()
                .solve(&(-&r))
                .ok_or_else(|| StepFailure::Stalled("singular Newton matrix".into()))?;
            if crate::film::tracing() {
                let d: Vec<String> = self
                    .maps
                    .iter()
                    .map(|m| {
                        let st = m.state(&dq);
                        format!(
                            "({:.1}, {:.1}; {:.1e}, {:.1e})",
                            st.ex_m * 1e6,
                            st.ey_m * 1e6,
                            st.tilt_x,
                            st.tilt_y
                        )
                    })
                    .collect();
                eprintln!("  Newton step (µm; tilt): {}", d.join(" "));
            }
            // Trust region: no journal edge moves more than a quarter of its clearance per
            // iteration (the films stiffen by orders of magnitude into contact, so a full step
            // from far away lands deep in the asperities).
            let mut lambda: f64 = 1.0;
            for (m, &(c, w)) in self.maps.iter().zip(&self.scales) {
                let d = m.state(&dq);
                let edge = d.ex_m.hypot(d.ey_m) + 0.5 * w * d.tilt_x.hypot(d.tilt_y);
                if edge > 0.25 * c {
                    lambda = lambda.min(0.25 * c / edge);
                }
            }
            // Backtracking: accept the first step length that lowers the residual.
            // The journals that the full step would push past their admissible region (into
            // the asperities beyond the contact model's limit), for the message if it stalls.
            let pushed_out = self.outside_admissible(supports, &(&qb + &dq * lambda));
            loop {
                let mut trial = &qb + &dq * lambda;
                self.clamp(supports, &mut trial);
                solves += supports.len();
                if let Ok(s) = self.respond_all(supports, &trial, wall) {
                    let (rt, nt, mt) = self.residual(sys, &h, &trial, &s);
                    if mt < merit {
                        if crate::film::tracing() {
                            eprintln!("  accepted λ = {lambda:.3e}, merit {merit:.3e} → {mt:.3e}");
                        }
                        qb = trial;
                        sols = s;
                        r = rt;
                        norm = nt;
                        merit = mt;
                        break;
                    }
                }
                lambda *= 0.5;
                if lambda < 1e-3 {
                    let limit = if pushed_out.is_empty() {
                        String::new()
                    } else {
                        format!(
                            "; the step pushes main bearing {} past the contact limit (a rough \
                             film at most 2σ into the asperities, a smooth one inside ε = 0.99): \
                             the load needs more contact than the mixed-lubrication model holds",
                            pushed_out
                                .iter()
                                .map(|b| b.to_string())
                                .collect::<Vec<_>>()
                                .join(", ")
                        )
                    };
                    return Err(StepFailure::Stalled(format!(
                        "no decrease of the residual along the Newton step (at {norm:.2e} of the tolerance){limit}"
                    )));
                }
            }
        }
        let q = sys.full(&g, &qb);
        Ok(Step {
            qb,
            q,
            sols,
            newton,
            solves,
            accepted: false,
        })
    }
}

/// Runs the crank train through cycles until periodic.
///
/// `shaft`: the reduced crankshaft (journal j carried by `supports[j]`); `pins(deg)`: the force
/// on every throw's pin at that crank angle of cylinder 1 (N, `[0, 720)`); `omega`: crank
/// speed, rad/s. `progress` gets the fraction of `max_cycles` done.
pub fn run_crank_train<S: JournalSupport>(
    shaft: &ReducedCrankshaft,
    supports: &mut [S],
    pins: &(dyn Fn(f64) -> Vec<[f64; 2]> + Sync),
    omega: f64,
    settings: CrankTrainSettings,
    progress: impl FnMut(f64),
) -> Result<CrankTrainResult, CrankTrainError> {
    let start = Instant::now();
    let invalid = |field: &'static str, value: f64, allowed: &str| CrankTrainError::Invalid {
        field,
        value,
        allowed: allowed.into(),
    };
    if !(settings.step_deg > 0.0
        && settings.step_deg <= 10.0
        && ((720.0 / settings.step_deg).round() * settings.step_deg - 720.0).abs() < 1e-9)
    {
        return Err(invalid(
            "step_deg",
            settings.step_deg,
            "(0, 10] degrees dividing 720",
        ));
    }
    if !(omega > 0.0 && omega.is_finite()) {
        return Err(invalid("omega", omega, "> 0 rad/s"));
    }
    if supports.len() != shaft.journal_dofs.len() {
        return Err(invalid(
            "supports",
            supports.len() as f64,
            &format!("one per main journal ({})", shaft.journal_dofs.len()),
        ));
    }
    if settings.max_cycles == 0 {
        return Err(invalid("max_cycles", 0.0, ">= 1"));
    }
    let mut startup = None;
    // The supports on half, a quarter, … of their cells (finest first), as far as all of them
    // halve.
    let mut chain: Vec<Vec<S>> = Vec::new();
    if settings.coarse_start_cycles > 0 && settings.max_cycles >= 2 {
        loop {
            let finer: &[S] = chain.last().map_or(&*supports, |v| v.as_slice());
            let copies: Option<Vec<S>> = finer.iter().map(|s| s.half_grid_copy()).collect();
            match copies {
                Some(c) => chain.push(c),
                None => break,
            }
        }
    }
    if let Some(mut coarse) = chain.pop() {
        let startup_settings = CrankTrainSettings {
            max_cycles: settings.coarse_start_cycles,
            coarse_start_cycles: 0,
            ..settings
        };
        match march(
            shaft,
            &mut coarse,
            pins,
            omega,
            startup_settings,
            None,
            |_| {},
        ) {
            Ok(m) => {
                // Up the chain to the half grids, whose films the fine ones start from.
                let dt = settings.step_deg.to_radians() / omega;
                let mut films = Some(coarse);
                while let Some(mut finer) = chain.pop() {
                    let Some(prev) = films.take() else { break };
                    let carried = finer
                        .iter_mut()
                        .zip(&prev)
                        .all(|(f, c)| f.start_from(c, dt).is_ok());
                    films = carried.then_some(finer);
                }
                if let Some(f) = films {
                    startup = Some((f, m.q, m.q_prev));
                }
            }
            Err(e) => {
                if crate::film::tracing() {
                    eprintln!("start-up cycles on coarser grids failed ({e}): cold start");
                }
            }
        }
    }
    let warm = startup.as_ref().map(|(coarse, q, q_prev)| Warm {
        supports: coarse,
        q,
        q_prev,
        cycles: settings.coarse_start_cycles,
    });
    let mut result = march(shaft, supports, pins, omega, settings, warm, progress)?.result;
    result.wall_s = start.elapsed().as_secs_f64();
    for b in &mut result.bearings {
        b.summary.wall_s = result.wall_s;
    }
    Ok(result)
}

/// Where start-up cycles left the train: their supports (carried to the half grids), the
/// shaft's last two levels and the cycles they ran.
struct Warm<'a, S> {
    supports: &'a [S],
    q: &'a DVector<f64>,
    q_prev: &'a DVector<f64>,
    cycles: usize,
}

/// A finished march: the result and the shaft's last two levels.
struct March {
    result: CrankTrainResult,
    q: DVector<f64>,
    q_prev: DVector<f64>,
}

/// The cycles of [`run_crank_train`] (settings checked), from the start the settings give or
/// from where start-up cycles left the train (`warm`).
fn march<S: JournalSupport>(
    shaft: &ReducedCrankshaft,
    supports: &mut [S],
    pins: &(dyn Fn(f64) -> Vec<[f64; 2]> + Sync),
    omega: f64,
    settings: CrankTrainSettings,
    warm: Option<Warm<S>>,
    mut progress: impl FnMut(f64),
) -> Result<March, CrankTrainError> {
    let start = Instant::now();
    let n_steps = (720.0 / settings.step_deg).round() as usize;
    let dt = settings.step_deg.to_radians() / omega;
    let force_scale = (0..n_steps)
        .flat_map(|i| pins(i as f64 * settings.step_deg))
        .map(|f| f[0].hypot(f[1]))
        .fold(1.0, f64::max);
    let train = Train {
        shaft,
        maps: shaft.journal_dofs.iter().map(JournalMap::new).collect(),
        scales: supports.iter().map(|s| s.clearance_and_width_m()).collect(),
        force_scale,
        tolerance: settings.force_tolerance,
        max_newton: settings.max_newton,
        inertia: settings.shaft_inertia,
        pins,
        ramp_deg: settings.ramp_deg,
    };
    let a_of = |h: f64| if train.inertia { 1.0 / (h * h) } else { 0.0 };
    let system = StepSystem::new(shaft, a_of(dt))?;
    let mut sub_systems: Vec<(usize, StepSystem)> = Vec::new();

    // Start: centred journals on an unloaded shaft when the loads ramp up; else each journal
    // at rest under its rigid-support load at 0°, the shaft statically deflected to match.
    let nb = shaft.n_boundary;
    let p0 = train.pin_forces(0.0);
    let mut qb0 = DVector::zeros(nb);
    if let Some(w) = &warm {
        qb0.copy_from(&w.q.rows(0, nb));
    } else if train.ramp_deg <= 0.0 {
        let (_, rigid) = shaft
            .static_rigid_supports(&p0)
            .map_err(|e| CrankTrainError::Singular(e.to_string()))?;
        for ((m, s), load) in train.maps.iter().zip(supports.iter_mut()).zip(&rigid) {
            let st = s.rest_position(*load);
            m.set(&mut qb0, &st);
        }
        train.clamp(supports, &mut qb0);
    }
    let statics = StepSystem::new(shaft, 0.0)?;
    let f0 = shaft
        .load_vector(&p0)
        .map_err(|e| CrankTrainError::Singular(e.to_string()))?;
    let mut q = match &warm {
        Some(w) => w.q.clone(),
        None => statics.full(&f0, &qb0),
    };
    for (j, (m, s)) in train.maps.iter().zip(supports.iter_mut()).enumerate() {
        // From the start-up film, or (none, or it refuses) from the steady film.
        let carried = warm
            .as_ref()
            .is_some_and(|w| s.start_from(&w.supports[j], dt).is_ok());
        if !carried {
            s.start(&m.state(&qb0), dt)
                .map_err(|source| CrankTrainError::Support {
                    bearing: j + 1,
                    crank_deg: 0.0,
                    cycle: 1,
                    source,
                })?;
        }
    }
    let mut q_prev = warm
        .as_ref()
        .map_or_else(|| q.clone(), |w| w.q_prev.clone());
    // Cycles already run before this march (the load ramp's clock).
    let offset = warm.as_ref().map_or(0, |w| w.cycles);
    let mut cycle_start = qb0.clone();
    let mut result = CrankTrainResult::default();
    let mut wall = 0.0;
    // The accepted levels (shaft coordinates, the supports' own unknowns) of the last cycle:
    // each step of the next one expects the change the same step made there.
    let mut levels = LastCycle::new(n_steps);
    let level_of = |q: &DVector<f64>, supports: &[S]| {
        (
            q.clone(),
            supports
                .iter()
                .map(|s| s.accepted_level())
                .collect::<Vec<_>>(),
        )
    };
    for cycle in 1..=settings.max_cycles {
        levels.begin(Some(level_of(&q, supports)));
        let mut steps: Vec<Vec<StepRecord>> = vec![Vec::with_capacity(n_steps); supports.len()];
        let mut balance = Vec::with_capacity(n_steps);
        let (mut newton, mut solves, mut substepped) = (0, 0, 0);
        let mut fallbacks = 0;
        for i in 1..=n_steps {
            let crank = i as f64 * settings.step_deg;
            // Degrees from the start of the run (the ramp's clock).
            let run_deg = (cycle - 1 + offset) as f64 * 720.0 + crank;
            // (Not where the last cycle's step was still in the load ramp.)
            let same_step = levels.step(i).filter(|_| {
                settings.previous_cycle_predictor
                    && run_deg - 720.0 - settings.step_deg >= train.ramp_deg
            });
            let guess = match same_step {
                Some(((q0, f0), (q1, f1))) => {
                    for (((s, m), a), b) in supports.iter_mut().zip(&train.maps).zip(f0).zip(f1) {
                        if let (Some(a), Some(b)) = (a, b) {
                            let du: Vec<f64> = b.iter().zip(a).map(|(x, y)| x - y).collect();
                            let ds = m.state(q1).minus(&m.state(q0));
                            s.expect_step_change(du, ds);
                        }
                    }
                    &q + (q1 - q0)
                }
                None => predictor(&q, &q_prev),
            };
            let bordered = if settings.bordered_steps {
                train.bordered_step(supports, &system, run_deg, &q, &q_prev, &guess, &mut wall)
            } else {
                Err(0)
            };
            let stepped = match bordered {
                Ok(s) => Ok(s),
                Err(spent) => {
                    // The bordered iterations spent count with the step's Newton iterations.
                    if settings.bordered_steps {
                        fallbacks += 1;
                        newton += spent;
                    }
                    train.step(supports, &system, run_deg, &q, &q_prev, guess, &mut wall)
                }
            };
            let mut step = match stepped {
                Ok(s) => s,
                Err(first) => {
                    substepped += 1;
                    let cps: Vec<S::Checkpoint> = supports.iter().map(|s| s.checkpoint()).collect();
                    let mut last = first;
                    let mut done = None;
                    for n_sub in [4usize, 16, 64] {
                        for (s, cp) in supports.iter_mut().zip(&cps) {
                            s.restore(cp);
                        }
                        if !sub_systems.iter().any(|(n, _)| *n == n_sub) {
                            sub_systems
                                .push((n_sub, StepSystem::new(shaft, a_of(dt / n_sub as f64))?));
                        }
                        let sys = &sub_systems.iter().find(|(n, _)| *n == n_sub).unwrap().1;
                        match substeps(
                            &train,
                            supports,
                            sys,
                            (run_deg - settings.step_deg, settings.step_deg),
                            (dt, n_sub),
                            (&q, &q_prev),
                            &mut wall,
                        ) {
                            Ok(s) => {
                                done = Some(s);
                                break;
                            }
                            Err(e) => last = e,
                        }
                    }
                    for s in supports.iter_mut() {
                        s.set_time_step(dt)
                            .map_err(|e| CrankTrainError::Singular(e.to_string()))?;
                    }
                    match done {
                        Some(s) => s,
                        None => {
                            return Err(match last {
                                StepFailure::Support(j, source) => CrankTrainError::Support {
                                    bearing: j + 1,
                                    crank_deg: crank % 720.0,
                                    cycle,
                                    source,
                                },
                                StepFailure::Stalled(reason) => CrankTrainError::NotConverged {
                                    crank_deg: crank % 720.0,
                                    cycle,
                                    reason,
                                },
                            })
                        }
                    }
                }
            };
            // The kept state's outputs, in a cycle that may be the one reported: a bordered
            // step's solutions leave them all out (`bordered_finish_bare`), the fallbacks'
            // their friction and flows. A cycle that cannot be the one reported keeps
            // records without them (the next cycle's replace them).
            let reportable = cycle >= FIRST_JUDGED_CYCLE || cycle == settings.max_cycles;
            let done: Vec<Result<FilmSolution, FilmError>> = supports
                .par_iter_mut()
                .zip(std::mem::take(&mut step.sols))
                .map(|(s, sol)| if reportable { s.complete(sol) } else { Ok(sol) })
                .collect();
            for (j, r) in done.into_iter().enumerate() {
                step.sols.push(r.map_err(|source| CrankTrainError::Support {
                    bearing: j + 1,
                    crank_deg: crank % 720.0,
                    cycle,
                    source,
                })?);
            }
            if !step.accepted {
                for s in supports.iter_mut() {
                    s.accept();
                }
            }
            newton += step.newton;
            solves += step.solves;
            // Shaft inertia: rigid translation rows of M̄ q̈.
            let mut inertia = [0.0; 2];
            if train.inertia {
                let acc = (&step.q - &q * 2.0 + &q_prev) / (dt * dt);
                let mq = &shaft.m * acc;
                for m in &train.maps {
                    inertia[0] += mq[m.0[0][0].0];
                    inertia[1] += mq[m.0[1][0].0];
                }
            }
            let pin = train
                .pin_forces(run_deg)
                .iter()
                .fold([0.0; 2], |a, f| [a[0] + f[0], a[1] + f[1]]);
            let mut support_force = [0.0; 2];
            for (j, (m, sol)) in train.maps.iter().zip(&step.sols).enumerate() {
                support_force[0] += sol.force_n[0];
                support_force[1] += sol.force_n[1];
                steps[j].push(record(crank, sol.force_n, &m.state(&step.qb), sol));
            }
            balance.push(BalanceRecord {
                crank_angle_deg: crank,
                pin_force_n: pin,
                support_force_n: support_force,
                shaft_inertia_n: inertia,
            });
            q_prev = std::mem::replace(&mut q, step.q);
            levels.record(i, Some(level_of(&q, supports)));
        }
        let qb = q.rows(0, nb).into_owned();
        let residual = train
            .maps
            .iter()
            .zip(&train.scales)
            .map(|(m, &(c, w))| {
                let (a, b) = (m.state(&qb), m.state(&cycle_start));
                let de = (a.ex_m - b.ex_m).hypot(a.ey_m - b.ey_m);
                let dg = (a.tilt_x - b.tilt_x).hypot(a.tilt_y - b.tilt_y) * 0.5 * w;
                de.max(dg) / c
            })
            .fold(0.0, f64::max);
        cycle_start = qb;
        result.bearings = steps
            .into_iter()
            .map(|s| {
                let summary = summarize(&s, dt, cycle, residual, newton, 0);
                CycleResult {
                    steps: s,
                    summary,
                    periodic: false,
                }
            })
            .collect();
        result.balance = balance;
        result.cycles = cycle;
        result.periodicity_residual = residual;
        result.newton_iterations = newton;
        result.support_solves = solves;
        result.substepped_steps = substepped;
        result.bordered_fallbacks = fallbacks;
        progress(cycle as f64 / settings.max_cycles as f64);
        if crate::film::tracing() {
            eprintln!(
                "crank train cycle {cycle}: residual {residual:.3e}, Newton iterations {newton}, support solves {solves}"
            );
        }
        if cycle >= FIRST_JUDGED_CYCLE && residual <= settings.periodicity_tolerance {
            result.periodic = true;
            break;
        }
    }
    for s in supports.iter_mut() {
        s.finish();
    }
    progress(1.0);
    result.support_wall_s = wall;
    result.wall_s = start.elapsed().as_secs_f64();
    result.startup_cycles = offset;
    for b in &mut result.bearings {
        b.periodic = result.periodic;
        b.summary.wall_s = result.wall_s;
    }
    Ok(March { result, q, q_prev })
}

/// Runs `f`, adding its wall time to `wall` (the films' share of a run).
fn timed<T>(wall: &mut f64, f: impl FnOnce() -> T) -> T {
    let t = Instant::now();
    let out = f();
    *wall += t.elapsed().as_secs_f64();
    out
}

/// The Newton start of a step: linear extrapolation of the last two levels (measured: fewer
/// Newton iterations than starting from the last level, even after large jumps).
fn predictor(qn: &DVector<f64>, qnm1: &DVector<f64>) -> DVector<f64> {
    qn * 2.0 - qnm1
}

/// Retakes one step of length `dt` from crank angle `crank0` in `n_sub` sub-steps (each
/// accepted), from the old levels `(qₙ, qₙ₋₁)`.
fn substeps<S: JournalSupport>(
    train: &Train,
    supports: &mut [S],
    sys: &StepSystem,
    (crank0, step_deg): (f64, f64),
    (dt, n_sub): (f64, usize),
    (qn, qnm1): (&DVector<f64>, &DVector<f64>),
    wall: &mut f64,
) -> Result<Step, StepFailure> {
    let h = dt / n_sub as f64;
    for (j, s) in supports.iter_mut().enumerate() {
        s.set_time_step(h).map_err(|e| StepFailure::Support(j, e))?;
    }
    let f = 1.0 / n_sub as f64;
    let mut before = qn - (qn - qnm1) * f;
    let mut cur = qn.clone();
    let mut last = None;
    let (mut newton, mut solves) = (0, 0);
    for k in 1..=n_sub {
        let crank = crank0 + step_deg * k as f64 / n_sub as f64;
        let guess = predictor(&cur, &before);
        let st = train.step(supports, sys, crank, &cur, &before, guess, wall)?;
        for s in supports.iter_mut() {
            s.accept();
        }
        newton += st.newton;
        solves += st.solves;
        before = std::mem::replace(&mut cur, st.q.clone());
        last = Some(st);
    }
    let mut st = last.expect("at least one sub-step");
    st.solves = solves;
    st.newton = newton;
    st.accepted = true;
    Ok(st)
}
