//! The film solver: workspace, semismooth Newton on the universal p–θ variable, outputs.

use super::band::{BandLu, BandPrecond};
use super::coefficients::CoefficientTable;
use super::krylov::{self, LuPrecond};
use super::pattern::{FilmPattern, JM, JP, KM, KP, NONE, SELF};
use super::{FilmError, FilmProblem, FilmSolution, Grid, JournalState, Sensitivities};
use crate::surface::SurfaceModel;
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::lu::partial_pivoting::factor::PartialPivLuParams;
use faer::sparse::linalg::lu::NumericLu;
use faer::sparse::SparseColMatRef;
use faer::{Conj, MatMut, Par, Spec};
use std::f64::consts::PI;
use std::sync::Arc;

mod asperity;
mod relax;
mod step;
mod surface;
use asperity::CellAsperity;
pub use step::{FilmLinearization, StepOutcome, StepSettings};
use surface::nominal_gap;

/// Settings of the film solver, with defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FilmSettings {
    /// Convergence tolerance on the max-norm of the flux residual, relative to the largest
    /// flux term. The discrete problem is piecewise linear, so once the cavitation set is
    /// right one step reaches round-off: 1e-10 costs nothing extra.
    pub tolerance: f64,
    /// Iteration limit (each iteration is one numeric LU).
    pub max_iterations: usize,
    /// Force/moment sensitivities to the journal state: off, approximate (from the last LU,
    /// good for Newton iterations on the journal position) or exact.
    pub sensitivities: SensitivityMode,
    /// Include the tilt columns of the sensitivities (else they are zero; only valid with the
    /// tilts held fixed). On the mirror half grid they cost one more factorization of the
    /// half matrix (see [`FilmSolver`], "Mirror symmetry").
    pub tilt_sensitivities: bool,
    /// Keep the pressure, fill and film fields in the solution.
    pub keep_fields: bool,
    /// Solve aligned journals on the axial half grid (see [`FilmSolver`], "Mirror symmetry"):
    /// the same answers, half the unknowns. Used only when the problem qualifies; the solver
    /// returns to the full grid by itself, for good, at the first tilted state.
    pub mirror_symmetry: bool,
    /// In a transient, reuse a stale LU only while no cell has changed branch since its
    /// factorization, and for one BiCGSTAB iteration (the limits of the bordered step,
    /// `STEP_MAX_FLIPS`, `STEP_KRYLOV_MAX`). The crank train's trial films set it: 25 % less
    /// CPU per coupled run (BENCHMARKS.md, session 14). Off for the single-bearing cycle's
    /// nested fallback, whose position Newton it made fail on coarse grids.
    pub strict_lu_reuse_in_transients: bool,
    /// Compute the friction torques and powers, the flows and (with `keep_fields`) the fields
    /// of every solution. Off: forces, moments, h_min, p_max, contact ratio and stored oil
    /// only, for trial solves whose other outputs would be thrown away (the crank train's
    /// Newton iterations); [`FilmSolver::complete_outputs`] adds the rest for the one kept.
    pub friction_and_flows: bool,
    /// Factor the Jacobian with the film's band LU ([`super::BandLu`]: the ring of cells cut
    /// where the film is cavitated across the width, 3–5× cheaper than faer's sparse LU on
    /// these grids, BENCHMARKS.md session 15); faer's partial-pivoting sparse LU when off,
    /// and whenever the band LU refuses a pivot.
    pub structured_lu: bool,
    /// In a bordered time step (single bearing or crank train), relax the cells with a large
    /// residual locally after the step predictor and after every Newton update, so that
    /// cavitation fronts move as far as their local balances want instead of one cell per
    /// iteration (src/film/solver/relax.rs). The same converged films to the step tolerances.
    /// One bearing at 24 × 240 over a cycle: 14 % fewer factorizations at 1° steps, 27 % at 4°.
    /// The crank train at 12 × 120, 4°: 32 % fewer Newton iterations and 21 % fewer
    /// factorizations (BENCHMARKS.md session 19). The threshold after the predictor is chosen
    /// by trials as the film goes (src/film/solver/relax.rs): 24 × 240 at 1°, 13 % fewer
    /// factorizations again (session 33).
    pub relax_fronts: bool,
}

impl Default for FilmSettings {
    fn default() -> Self {
        Self {
            tolerance: 1e-10,
            max_iterations: 60,
            sensitivities: SensitivityMode::Exact,
            tilt_sensitivities: true,
            keep_fields: true,
            mirror_symmetry: true,
            strict_lu_reuse_in_transients: false,
            relax_fronts: true,
            friction_and_flows: true,
            structured_lu: true,
        }
    }
}

/// Storage term of one implicit time step of constant length: backward Euler
/// ∂(θh_T)/∂t ≈ (θh_T − m_n)/Δt for the first step, then BDF2
/// (3θh_T − 4m_n + m_{n−1})/(2Δt). Both are conservative: the discrete storage change is
/// exactly what the fluxes deliver.
#[derive(Clone, Debug)]
struct Transient {
    /// BDF2 once two old levels of equal step exist, else backward Euler.
    bdf2: bool,
    /// Step length, s.
    dt_s: f64,
    /// θ·h_T/c per cell at the last accepted step.
    mass_prev: Vec<f64>,
    /// The same one step earlier (for BDF2), with its stored volume.
    mass_prev2: Option<(Vec<f64>, f64)>,
    /// Stored oil volume outside the feed cells at the last accepted step, m³.
    volume_prev_m3: f64,
    /// Universal variable of the last accepted step: the restart point after a failed trial.
    u_accepted: Vec<f64>,
    /// Journal state of the last accepted step.
    state_accepted: JournalState,
    /// The accepted level before it: the linear extrapolation in time that starts the next
    /// step ([`Transient::extrapolate`]). `None` until two levels were accepted.
    previous: Option<PreviousLevel>,
    /// True from an accepted step until the first solve of the next one.
    step_fresh: bool,
}

/// The accepted time level before the last one (see [`Transient::previous`]).
#[derive(Clone, Debug)]
struct PreviousLevel {
    /// Its universal variable (same layout as `u_accepted`).
    u: Vec<f64>,
    /// Its journal state.
    state: JournalState,
    /// Length of the step from it to the last accepted level, s.
    dt_s: f64,
}

/// A saved transient state (see [`FilmSolver::transient_checkpoint`]).
#[derive(Clone, Debug)]
pub struct TransientCheckpoint(Transient);

impl Transient {
    /// Leading coefficient of the time derivative: 1 (backward Euler) or 3/2 (BDF2).
    fn a0(&self) -> f64 {
        if self.bdf2 {
            1.5
        } else {
            1.0
        }
    }

    /// The old-level part of the discrete time derivative of cell c (times Δt).
    fn history(&self, c: usize) -> f64 {
        match (&self.mass_prev2, self.bdf2) {
            (Some((m2, _)), true) => bdf2_old_level(self.mass_prev[c], m2[c]),
            _ => self.mass_prev[c],
        }
    }

    /// The start of the next step from the last two accepted levels: u and the journal state
    /// extrapolated linearly to the end of a step of `dt_s`, or `None` before two levels exist.
    ///
    /// Why: the cavitation fronts move by about a cell per step, so starting from the last
    /// level leaves 10–30 cells on the wrong branch and the semismooth Newton iteration
    /// corrects them over 3–5 factorizations. Measured on one bearing, 24 × 240, 1° steps
    /// (BENCHMARKS.md session 14): 40 % fewer factorizations than the position tangent alone,
    /// the same converged films.
    fn extrapolate(&self, dt_s: f64, u: &mut [f64]) -> Option<JournalState> {
        let prev = self.previous.as_ref()?;
        let r = dt_s / prev.dt_s;
        for ((x, a), b) in u.iter_mut().zip(&self.u_accepted).zip(&prev.u) {
            *x = a + r * (a - b);
        }
        let (a, b) = (&self.state_accepted, &prev.state);
        Some(JournalState {
            ex_m: a.ex_m + r * (a.ex_m - b.ex_m),
            ey_m: a.ey_m + r * (a.ey_m - b.ey_m),
            tilt_x: a.tilt_x + r * (a.tilt_x - b.tilt_x),
            tilt_y: a.tilt_y + r * (a.tilt_y - b.tilt_y),
        })
    }

    /// The same discrete derivative of the stored volume, m³/s.
    fn rate(&self, v: f64) -> f64 {
        match (&self.mass_prev2, self.bdf2) {
            (Some((_, v2)), true) => (1.5 * v - 2.0 * self.volume_prev_m3 + 0.5 * v2) / self.dt_s,
            _ => (v - self.volume_prev_m3) / self.dt_s,
        }
    }
}

/// Which sensitivities a solve returns.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SensitivityMode {
    /// None.
    Off,
    /// From the most recent LU of this workspace, applied once (a chord approximation): exact
    /// when the LU is current, else accurate to the drift since it was computed. Costs one
    /// triangular solve per column.
    Approximate,
    /// To 1e-9 relative (BiCGSTAB on the last LU, or a fresh factorization).
    Exact,
}

/// A condensed FE compliance as the film uses it. Its local part (a cell's mean displacement
/// under its own pressure, m/Pa) joins the layer's in `compliance` and is solved inside the
/// Newton iteration like the layer; the rest, δ_nl = (C_FE − c_local)·p, is a gap field
/// iterated to a fixed point around the film solve ([`FilmSolver::solve`]).
///
/// Why the self part and not the housing's uniform-pressure compliance: the latter puts the
/// whole smooth response of the housing on every cell's own pressure, and the fixed point
/// then has to undo it; on a housing that breathes (every node moved by the total force) it
/// did not converge in 60 iterations, against 9 with the self part
/// (tests/film_fe_compliance.rs).
#[derive(Clone, Debug)]
struct FeElastic {
    op: crate::elastic::CondensedCompliance,
    local_m_per_pa: f64,
}

/// Aitken's dynamic relaxation of a vector fixed point x ← x + ω·r (Irons & Tuck 1969;
/// Küttler & Wall 2008): ω ← −ω·rₖ₋₁ᵀ(rₖ − rₖ₋₁)/|rₖ − rₖ₋₁|², from ω = ½, kept in
/// [0.02, 1.5].
struct Aitken {
    omega: f64,
    r_prev: Option<Vec<f64>>,
}

impl Default for Aitken {
    fn default() -> Self {
        Self {
            omega: 0.5,
            r_prev: None,
        }
    }
}

impl Aitken {
    /// The relaxation for the update along residual `r` (and remembers `r`).
    fn relaxation(&mut self, r: &[f64]) -> f64 {
        match &mut self.r_prev {
            Some(rp) => {
                let (mut num, mut den) = (0.0, 0.0);
                for (a, b) in r.iter().zip(rp.iter()) {
                    num += b * (a - b);
                    den += (a - b) * (a - b);
                }
                if den > 0.0 {
                    self.omega = (-self.omega * num / den).clamp(0.02, 1.5);
                }
                rp.copy_from_slice(r);
            }
            None => self.r_prev = Some(r.to_vec()),
        }
        self.omega
    }
}

/// Fixed-point tolerance on the FE gap field, relative to the clearance (1e-6 c is 55 pm in
/// the default bearing, 5e-5 of a 1 µm film).
const FE_TOLERANCE: f64 = 1e-6;
/// Fixed-point iteration limit of the FE gap field.
const FE_MAX_ITERATIONS: usize = 60;

/// Scale of the void fraction relative to the dimensionless pressure in the universal
/// variable (θ = 1 + κ·u for u < 0).
const KAPPA: f64 = 1.0;

/// The flow coefficients of a gap (dimensionless, see the module docs): what the residual,
/// the Jacobian and the state derivatives read of the geometry. Per cell: the expected gap
/// h_T/c and its derivative per metre (the storage term), and of the θ-face j + ½ the
/// Poiseuille conductance, the Couette term and their derivatives by the gap per metre. Per
/// axial face (n_axial + 1 per column of cells): the conductance and its derivative. And the
/// film thickness of every cell itself, m (the friction reads it).
#[derive(Debug, Clone, Default)]
pub(super) struct FlowCoefficients {
    h_cell: Vec<f64>,
    ht_cell: Vec<f64>,
    dht_cell: Vec<f64>,
    t_th: Vec<f64>,
    dt_th: Vec<f64>,
    a_th: Vec<f64>,
    da_th: Vec<f64>,
    t_z: Vec<f64>,
    dt_z: Vec<f64>,
}

impl FlowCoefficients {
    /// Zeros for `cells` cells and `axial_faces` axial faces.
    fn new(cells: usize, axial_faces: usize) -> Self {
        let mut f = Self::default();
        f.resize(cells, axial_faces);
        f
    }

    fn resize(&mut self, cells: usize, axial_faces: usize) {
        for v in [
            &mut self.h_cell,
            &mut self.ht_cell,
            &mut self.dht_cell,
            &mut self.t_th,
            &mut self.dt_th,
            &mut self.a_th,
            &mut self.da_th,
        ] {
            v.resize(cells, 0.0);
        }
        self.t_z.resize(axial_faces, 0.0);
        self.dt_z.resize(axial_faces, 0.0);
    }

    /// The derivatives' arrays (of the gap's expected value and of the conductances) copied
    /// from `other`, a copy of the same gap's.
    fn derivatives_from(&mut self, other: &Self) {
        self.dht_cell.copy_from_slice(&other.dht_cell);
        self.dt_th.copy_from_slice(&other.dt_th);
        self.da_th.copy_from_slice(&other.da_th);
        self.dt_z.copy_from_slice(&other.dt_z);
    }

    /// Sized as `other`.
    fn resize_like(&mut self, other: &Self) {
        self.resize(other.t_th.len(), other.t_z.len());
    }
}

/// What a geometry update writes besides the flow coefficients (the workspace's arrays of the
/// same names, moved out while they are written), and whether `asperity` was all zeros.
struct GapCells {
    asperity: Vec<CellAsperity>,
    t_mid: Vec<f64>,
    was_zero: bool,
}

/// Per-bearing film workspace: problem data, the shared pattern, numeric factors, buffers and
/// the last solution for warm starts.
///
/// # Mirror symmetry
///
/// For an aligned journal (γ = 0) the gap h(θ, z) = c − e·(cos θ, sin θ) + δ does not depend
/// on z, the edges z = ±L/2 are both ambient, and when the feed cells are mirror-symmetric
/// (k ↔ n_axial−1−k) so is the whole discrete problem: the residual commutes with the mirror,
/// so (the solution being unique for this M-matrix complementarity problem) it is symmetric,
/// and so is every Newton iterate from a symmetric start (the Jacobian commutes with the
/// mirror too). With n_axial even the mid-plane is a face between cell rows n_axial/2 − 1
/// and n_axial/2, and its flux t·(p_a − p_b) vanishes. The solver then works on the lower
/// half (z < 0, cells k < n_axial/2) with that face closed (zero transmissibility, like a
/// wall) and ambient pressure at z = −L/2: the same discrete equations restricted to symmetric
/// fields. An elastic shell keeps this, since the layer compliance δ = C·p is local.
/// Outputs are those of the full film: cell-area integrals (forces, torques, volumes) and
/// flows count every cell twice, moments and the force/tilt and moment/position sensitivities
/// are zero by symmetry (z is odd, every field even), fields are mirrored back to
/// n_axial × n_circ, and h_min_z is the z < 0 one of a mirror pair (the full grid picks the
/// same on exact ties, its first cell in j·n_axial + k order).
///
/// The tilt sensitivities (dh/dγ = −z·(cos θ, sin θ) is odd) are the odd solution: they solve
/// the same half grid with the mid-plane face antisymmetric instead (one more factorization
/// of the half matrix, see `odd_solve`), and give the moment/tilt terms.
///
/// It is chosen at construction when [`FilmSettings::mirror_symmetry`] is set, n_axial is
/// even with n_axial/2 ≥ 2 and the feed map is symmetric. A tilted state, an asymmetric warm
/// start or deformation, a full-grid checkpoint, or switching the setting off moves the
/// workspace to the full grid for good, its warm start, transient history and tangent
/// mirrored across, so the answers stay those of the full grid.
pub struct FilmSolver {
    problem: FilmProblem,
    /// The problem viscosity's maps from reduced pressure, constants evaluated once.
    reduced: crate::oil::ReducedPressureMap,
    /// The pattern solved on: the problem's grid, or its axial half (`mirror_face`).
    pattern: Arc<FilmPattern>,
    /// The caller's full-grid pattern (kept to leave the half grid).
    full_pattern: Arc<FilmPattern>,
    /// Axial cells of the grid solved on (n_axial, or n_axial/2 on the mirror half).
    nz: usize,
    /// The last axial face (k = nz) is the mid-plane symmetry face, not an ambient edge.
    mirror_face: bool,
    settings: FilmSettings,
    surface: SurfaceModel,
    coefficients: std::sync::Arc<CoefficientTable>,
    /// Reduced dimensionless supply pressure per cell, `NaN` where the cell is not a feed.
    supply: Vec<f64>,
    is_supply: Vec<bool>,
    /// Per column of cells j: whether a feed cell is in it or in column j + 1 (whether a face
    /// of column j may carry supply flow, [`Self::output_flows`]).
    supply_faces: Vec<bool>,
    // scales
    p_ref: f64,
    q_ref: f64,
    omega_ref: f64,
    d_theta: f64,
    d_zeta: f64,
    // geometry tables
    cos_c: Vec<f64>,
    sin_c: Vec<f64>,
    cos_f: Vec<f64>,
    sin_f: Vec<f64>,
    /// Per θ-face: Δθ over the distance its Poiseuille flux spans (1, or more at a groove edge).
    th_face_factor: Vec<f64>,
    /// Axial position of each cell centre, m.
    z_c: Vec<f64>,
    /// Axial position, m, at which each axial face's conductance takes the gap (the face, or
    /// half-way to a groove's or the bearing's edge; see [`FilmSolver::build`]).
    z_f: Vec<f64>,
    /// Per axial face: Δz over the distance its Poiseuille flux spans (1, or more at a groove
    /// edge).
    z_face_factor: Vec<f64>,
    /// The smallest of `flow.h_cell` (m), kept by the geometry update that wrote it.
    h_cell_min: f64,
    /// Asperity contact load per cell, averaged over the cell's width at the current gap
    /// ([`asperity::CellAsperity`]), evaluated once per geometry update (the force, its
    /// linearization and the outputs all use it).
    asperity: Vec<CellAsperity>,
    /// Every cell of `asperity` is zero ([`CellAsperity::is_zero`]: no cell near contact), so
    /// the passes that sum asperity terms skip them, and an aligned geometry update leaves
    /// such columns unwritten (they were 40 of a cell's 112 bytes written per update).
    asperity_zero: bool,
    /// The Jacobian a bordered step fills beside its residual, for the next iteration
    /// (swapped into `values` when the iteration goes on; see `bordered_iterations`).
    values_ahead: Vec<f64>,
    /// Column (θ index) of every cell of the grid solved on: c / nz without the division.
    cell_column: Vec<u32>,
    /// The front relaxation's workspaces, kept between calls (all false / empty).
    relax_queued: Vec<bool>,
    relax_queue: std::collections::VecDeque<usize>,
    /// The branches of every column of cells when a relaxation starts (bit k: row k
    /// pressurised).
    relax_side: Vec<u64>,
    /// The front cells and their residuals when a relaxation starts.
    relax_front: Vec<(usize, f64)>,
    /// The residuals a relaxation knows, each valid where its stamp is the call's number
    /// (`relax_calls`, counted on).
    relax_known: Vec<f64>,
    relax_stamp: Vec<u32>,
    relax_calls: u32,
    /// The threshold of the relaxation after the step predictor, chosen by trials.
    predictor_relax: relax::PredictorRelaxTuning,
    /// Backward-Euler storage term, when the film is solved as one step of a transient.
    transient: Option<Transient>,
    /// θ·h_T/c per cell and the stored volume (m³, outside the feed) of the last successful
    /// solve: what a transient step accepts.
    last_mass: Vec<f64>,
    last_volume_m3: f64,
    /// Journal state of the last solve (bearing frame).
    last_state: JournalState,
    /// The flow coefficients of the current gap.
    flow: FlowCoefficients,
    /// The same, computed on the pool's other core for what is read there (the Jacobian
    /// and the state derivatives beside the residual and the factorization), and whether it
    /// is the current gap's ([`Self::helper_flow`]; see [`Self::update_geometry_beside`]).
    flow_beside: FlowCoefficients,
    flow_beside_current: bool,
    /// The pressures (Pa) of every cell a bordered step's load last worked out, kept for the
    /// step's outputs ([`Self::pressure_of`]).
    pressures_last: Vec<f64>,
    /// Transmissibility of the mid-plane face per column j on the mirror half (what the full
    /// grid uses there; it only enters the odd, tilt-sensitivity system), else empty.
    t_mid: Vec<f64>,
    deformation: Option<Vec<f64>>,
    /// Condensed FE compliance of shell and housing, when the problem has one ([`FeElastic`]).
    fe: Option<FeElastic>,
    /// Its non-local part δ_nl = (C_FE − c_local)·p at the last fixed-point iterate, m per
    /// cell (empty without FE compliance); part of the fixed gap in `update_geometry`.
    nl_delta: Vec<f64>,
    /// dδ_nl/ds for the `tangent_cols` state components (m per unit of s, column-major),
    /// from the last sensitivities: the predictor moves δ_nl with u.
    nl_tangent: Vec<f64>,
    /// Shell compliance C = t/E_c, m/Pa, when the shell is elastic (δ = C·p is then part of
    /// the film's unknowns, see `update_geometry` and `add_elastic_jacobian`).
    compliance: Option<f64>,
    /// Total gap field δ (fixed deformation + C·p) of the last geometry update, m; empty for
    /// a rigid shell.
    delta_total: Vec<f64>,
    // Newton state
    u: Vec<f64>,
    res: Vec<f64>,
    values: Vec<f64>,
    rhs: Vec<f64>,
    /// The bordered step's Newton update [a, B] (as long as `rhs`, swapped with it), kept
    /// between steps.
    step_update: Vec<f64>,
    x: Vec<f64>,
    lu: NumericLu<usize, f64>,
    /// The band factors, and whether they (not `lu`) hold the current factorization.
    band: BandLu,
    lu_is_band: bool,
    /// Mirror half: the factors of the odd (antisymmetric) Jacobian for the tilt columns of
    /// the sensitivities (band or sparse, as for `lu`), and its values.
    lu_odd: NumericLu<usize, f64>,
    band_odd: BandLu,
    lu_odd_is_band: bool,
    /// Numeric factorizations since the workspace was built: band, sparse (faer).
    lu_counts: [usize; 2],
    values_odd: Vec<f64>,
    mem: MemBuffer,
    kmem: MemBuffer,
    /// The numeric LU holds the factors of some earlier Jacobian of this workspace.
    lu_ready: bool,
    /// Branch (pressure or cavitated) of every cell when the LU was computed.
    lu_branch: Vec<bool>,
    /// Jacobian values the LU was computed from.
    lu_values: Vec<f64>,
    /// Running estimate of BiCGSTAB iterations per solve on the current LU.
    krylov_estimate: f64,
    /// Most branch changes since the factorization with which the LU is still tried.
    flip_limit: usize,
    /// A bordered time step is running: the stale LU is reused under the step's limits
    /// (`STEP_KRYLOV_MAX`, `STEP_MAX_FLIPS`).
    in_step: bool,
    /// Newton updates of the running bordered step still followed by a front relaxation
    /// (src/film/solver/relax.rs).
    relax_updates_left: usize,
    has_warm_start: bool,
    /// du/ds of the last solve with sensitivities (column-major, 4 columns) and the state it
    /// belongs to: a first-order predictor for the next warm start.
    tangent: Vec<f64>,
    tangent_cols: usize,
    tangent_state: Option<JournalState>,
    /// The change of u and of the journal state over the next time step as the caller
    /// expects it ([`FilmSolver::expect_step_change`]), used once by the step's predictor in
    /// place of the linear extrapolation in time.
    expected_change: Option<(Vec<f64>, [f64; 4])>,
    /// A coupled step ([`FilmSolver::coupled_step_begin`]): the last linearization's film
    /// update a and responses B (column-major, 1 + 4 columns), and the predictor's tangent
    /// state and fresh-step flag at its start (restored when it is abandoned).
    coupled_du: Vec<f64>,
    coupled_start: Option<(Option<JournalState>, bool)>,
    /// B of `coupled_du` was computed in this coupled step, and the stiffness it gave.
    coupled_responses: bool,
    /// The current iterate of a coupled step has been evaluated (`res` is its residual).
    coupled_evaluated: bool,
    coupled_stiffness: Option<[[f64; 4]; 4]>,
    /// A coarser film (half the cells each way) that provides cold starts.
    coarse: Option<Box<FilmSolver>>,
    factorizations: usize,
    krylov_iterations: usize,
}

/// Measured cost of a numeric factorization in units of one triangular solve pair at the
/// default grid (5.5 ms / 0.45 ms on the reference machine, BENCHMARKS.md).
const FACTOR_OVER_SOLVE: f64 = 12.0;
/// The same for the band LU ([`super::band`]): 0.39 ms / 0.058 ms on the 12 × 240 mirror half
/// with a cavitated sector (`cargo bench --bench sparse_lu -- band_lu`).
const BAND_FACTOR_OVER_SOLVE: f64 = 6.0;
/// BiCGSTAB iteration limit before falling back to a fresh factorization.
const KRYLOV_MAX: usize = 6;
/// The same limit inside a bordered time step ([`FilmSolver::solve_step`]) and, with
/// [`FilmSettings::strict_lu_reuse_in_transients`], in every transient solve: a stale LU that
/// does not solve the current Jacobian in one preconditioned iteration is refactored there.
/// Longer Krylov runs saved factorizations but cost more than they saved, because the step
/// also applies the LU once for the position sensitivities and a stale LU there costs extra
/// bordered iterations (cycles at 8 × 64, 12 × 120 and 24 × 240 with limits 6, 4, 3, 2, 1:
/// 1 was the fastest on all three, BENCHMARKS.md "Session 10"). In the coupled crank train
/// (12 × 120, 4°, 1900 rpm) it cut the CPU time by 25 % against the steady limits
/// (BENCHMARKS.md "Session 14").
const STEP_KRYLOV_MAX: usize = 1;
/// Inside a bordered time step the stale LU is tried only when no cell has changed branch
/// since its factorization: with one iteration allowed, 197 of 231 attempts succeeded
/// without flips and 10 of 444 with some (12 × 120 cycle), and a failed attempt costs two
/// triangular solves before the refactorization anyway. Answers do not change.
const STEP_MAX_FLIPS: usize = 0;

/// How accurately a linear solve with the current Jacobian must be done.
#[derive(Clone, Copy, Debug)]
enum SolveAccuracy {
    /// Relative residual tolerance (BiCGSTAB on a stale LU, or a fresh factorization).
    Relative(f64),
    /// A stale LU applied once is good enough (approximate sensitivities).
    Stale,
}
/// Right-hand-side columns a workspace holds: a residual and the four journal state derivatives.
const RHS_COLS: usize = 5;
/// Cells that may have changed branch since the LU was computed for it to be reused.
const MAX_FLIPS_FOR_REUSE: usize = 24;

/// The workspace of faer's general LU on `symbolic`: a numeric factorization, and solves of
/// up to [`RHS_COLS`] right-hand sides.
fn lu_scratch(symbolic: &faer::sparse::linalg::lu::SymbolicLu<usize>) -> StackReq {
    StackReq::any_of(&[
        symbolic.factorize_numeric_lu_scratch::<f64>(
            Par::Seq,
            Spec::<PartialPivLuParams, f64>::default(),
        ),
        symbolic.solve_in_place_scratch::<f64>(RHS_COLS, Par::Seq),
    ])
}

/// Factors `values` (on `pattern`) into the band LU when `band_first` and it accepts them,
/// else into faer's sparse LU; counts the factorization in `counts` ([band, sparse]) and
/// says whether the band LU holds it.
fn factor(
    band_first: bool,
    pattern: &FilmPattern,
    values: &[f64],
    (band, sparse): (&mut BandLu, &mut NumericLu<usize, f64>),
    mem: &mut MemBuffer,
    counts: &mut [usize; 2],
) -> Result<bool, FilmError> {
    let is_band = band_first && band.factorize(pattern, values).is_ok();
    counts[usize::from(!is_band)] += 1;
    if !is_band {
        let symbolic = pattern.lu_symbolic()?;
        // The general LU's workspace, allocated on its first use (as the analysis).
        let req = lu_scratch(symbolic);
        if mem.len() < req.size_bytes() {
            *mem = MemBuffer::new(req);
        }
        let a = SparseColMatRef::new(pattern.symbolic.as_ref(), values);
        symbolic
            .factorize_numeric_lu(
                sparse,
                a,
                Par::Seq,
                MemStack::new(mem),
                Spec::<PartialPivLuParams, f64>::default(),
            )
            .map_err(|e| FilmError::Factorization(format!("{e:?}")))?;
    }
    Ok(is_band)
}

impl FilmSolver {
    /// Validates the problem and builds a workspace on `pattern` (which must be for the
    /// problem's grid).
    pub fn new(
        problem: FilmProblem,
        pattern: Arc<FilmPattern>,
        settings: FilmSettings,
    ) -> Result<Self, FilmError> {
        problem.validate()?;
        if pattern.grid() != problem.grid {
            return Err(FilmError::InvalidInput {
                field: "grid",
                value: problem.grid.cells() as f64,
                allowed: "the grid of the shared pattern".into(),
            });
        }
        let mirror = settings.mirror_symmetry && mirror_qualifies(&problem);
        Self::build(problem, pattern, settings, mirror)
    }

    /// True when the shell has an FE compliance (its films are solved by [`FilmSolver::solve`]
    /// only: [`FilmSolver::solve_step`] refuses them).
    pub fn has_fe_compliance(&self) -> bool {
        self.fe.is_some()
    }

    /// Largest elastic opening of the gap at the last solve, m (0 for a rigid shell): how far
    /// beyond the rigid clearance circle the journal may sit, since the shell recedes.
    pub fn elastic_opening_m(&self) -> f64 {
        self.delta_total.iter().fold(0.0f64, |a, &b| a.max(b))
    }

    /// Numeric factorizations of this workspace so far (its coarse-grid start not counted):
    /// `[band, sparse]`, the second being faer's LU (the band LU off, or refused).
    pub fn lu_counts(&self) -> [usize; 2] {
        self.lu_counts
    }

    /// True while this workspace solves on the axial half grid (mirror symmetry).
    pub fn is_mirrored(&self) -> bool {
        self.mirror_face
    }

    /// How many cells of the full grid each cell solved on stands for (2 on the mirror half).
    fn multiplicity(&self) -> usize {
        if self.mirror_face {
            2
        } else {
            1
        }
    }

    /// Area of one cell, m², times its multiplicity: the weight of cell integrals.
    fn cell_area_m2(&self) -> f64 {
        let g = self.problem.geometry;
        g.radius_m * self.d_theta * g.length_m / self.problem.grid.n_axial as f64
            * self.multiplicity() as f64
    }

    /// Axial width of a cell, m (uniform: groove edge rows move faces, not cells).
    fn cell_width_m(&self) -> f64 {
        self.problem.geometry.length_m / self.problem.grid.n_axial as f64
    }

    /// Index, on the grid solved on, of full-grid axial row `k`.
    fn work_axial(&self, k: usize) -> usize {
        if self.mirror_face {
            k.min(self.problem.grid.n_axial - 1 - k)
        } else {
            k
        }
    }

    /// A per-cell field in the full n_axial × n_circ layout: a full-grid field as it is, a
    /// half-grid one (length cells/2) mirrored about the mid-plane.
    fn to_full_layout(&self, x: &[f64]) -> Vec<f64> {
        self.to_full_layout_signed(x, 1.0)
    }

    /// As [`Self::to_full_layout`], the mirror image (z > 0) multiplied by `sign` (−1 for
    /// odd fields).
    fn to_full_layout_signed(&self, x: &[f64], sign: f64) -> Vec<f64> {
        let (nzf, nc) = (self.problem.grid.n_axial, self.problem.grid.n_circ);
        if x.len() != (nzf / 2) * nc {
            return x.to_vec();
        }
        let nzh = nzf / 2;
        let mut out = vec![0.0; nzf * nc];
        for j in 0..nc {
            for k in 0..nzf {
                out[j * nzf + k] = if k < nzh {
                    x[j * nzh + k]
                } else {
                    sign * x[j * nzh + nzf - 1 - k]
                };
            }
        }
        out
    }

    /// The lower half of a full-grid field when it is exactly mirror-symmetric, else `None`.
    fn to_half_layout(&self, x: &[f64]) -> Option<Vec<f64>> {
        let (nzf, nc) = (self.problem.grid.n_axial, self.problem.grid.n_circ);
        let nzh = nzf / 2;
        let mut out = Vec::with_capacity(nzh * nc);
        for j in 0..nc {
            for k in 0..nzh {
                let (a, b) = (x[j * nzf + k], x[j * nzf + nzf - 1 - k]);
                if a != b && !(a.is_nan() && b.is_nan()) {
                    return None;
                }
                out.push(a);
            }
        }
        Some(out)
    }

    /// Moves a mirror-half workspace to the full grid, for good: the warm start, the last
    /// solve's mass, the transient's old levels, the deformation and the predictor's tangent
    /// are mirrored across (all are even fields), so the next solve is what a full-grid
    /// workspace with the same history would do. The numeric LU is not carried (the next solve
    /// factorizes afresh). No-op on the full grid.
    fn leave_mirror(&mut self) {
        if !self.mirror_face {
            return;
        }
        let Ok(mut full) = Self::build(
            self.problem.clone(),
            self.full_pattern.clone(),
            self.settings,
            false,
        ) else {
            // Unreachable: building on the full pattern allocates only.
            return;
        };
        let n = self.u.len();
        let nf = full.u.len();
        full.u = self.to_full_layout(&self.u);
        full.has_warm_start = self.has_warm_start;
        full.last_mass = self.to_full_layout(&self.last_mass);
        full.last_volume_m3 = self.last_volume_m3;
        full.last_state = self.last_state;
        full.transient = self.transient.as_ref().map(|t| self.transient_to_full(t));
        full.deformation = self.deformation.as_ref().map(|d| self.to_full_layout(d));
        for col in 0..self.tangent_cols {
            // du/dex, du/dey are even about the mid-plane, du/dγx, du/dγy odd.
            let sign = if col < 2 { 1.0 } else { -1.0 };
            let t = self.to_full_layout_signed(&self.tangent[col * n..(col + 1) * n], sign);
            full.tangent[col * nf..(col + 1) * nf].copy_from_slice(&t);
        }
        full.tangent_cols = self.tangent_cols;
        full.tangent_state = self.tangent_state;
        full.coarse = self.coarse.take();
        *self = full;
    }

    /// A transient's old levels in the full layout (mirrored when they are on the half grid).
    fn transient_to_full(&self, t: &Transient) -> Transient {
        Transient {
            bdf2: t.bdf2,
            dt_s: t.dt_s,
            mass_prev: self.to_full_layout(&t.mass_prev),
            mass_prev2: t
                .mass_prev2
                .as_ref()
                .map(|(m, v)| (self.to_full_layout(m), *v)),
            volume_prev_m3: t.volume_prev_m3,
            u_accepted: self.to_full_layout(&t.u_accepted),
            state_accepted: t.state_accepted,
            previous: t.previous.as_ref().map(|p| PreviousLevel {
                u: self.to_full_layout(&p.u),
                state: p.state,
                dt_s: p.dt_s,
            }),
            step_fresh: t.step_fresh,
        }
    }

    /// Leaves the half grid when the state or the settings break the mirror symmetry: a
    /// tilt, or the setting switched off.
    fn leave_mirror_if_needed(&mut self, st: &JournalState) {
        if self.mirror_face
            && (st.tilt_x != 0.0 || st.tilt_y != 0.0 || !self.settings.mirror_symmetry)
        {
            self.leave_mirror();
        }
    }

    /// Builds the workspace on the full grid, or on its mirror half when `mirror`.
    fn build(
        problem: FilmProblem,
        full_pattern: Arc<FilmPattern>,
        settings: FilmSettings,
        mirror: bool,
    ) -> Result<Self, FilmError> {
        let pattern = if mirror {
            full_pattern.mirror_half()?
        } else {
            full_pattern.clone()
        };
        let surface =
            SurfaceModel::new(&problem.roughness).map_err(|e| FilmError::InvalidInput {
                field: "roughness",
                value: problem.roughness.sigma_m(),
                allowed: e.to_string(),
            })?;
        let g = problem.geometry;
        let (nz_full, nc) = (problem.grid.n_axial, problem.grid.n_circ);
        let nz = pattern.grid().n_axial;
        let n = nz * nc;
        let omega_ref = problem.speed_rad_s.max(1.0);
        let p_ref =
            6.0 * problem.viscosity.eta0_pas * omega_ref * (g.radius_m / g.clearance_m).powi(2);
        let q_ref = 0.5 * omega_ref * g.radius_m * g.radius_m * g.clearance_m;
        let d_theta = 2.0 * PI / nc as f64;
        let dz = g.length_m / nz_full as f64;
        let d_zeta = dz / g.radius_m;
        // On the mirror half: the lower half of every column of the full feed map.
        let cells: Vec<Option<f64>> = {
            let full = problem.supply_cells();
            (0..n).map(|c| full[(c / nz) * nz_full + c % nz]).collect()
        };
        let supply: Vec<f64> = cells
            .iter()
            .map(|s| match s {
                Some(p) => problem.viscosity.reduced_pressure(*p) / p_ref,
                None => f64::NAN,
            })
            .collect();
        let is_supply: Vec<bool> = cells.iter().map(Option::is_some).collect();
        let supply_faces = (0..nc)
            .map(|j| {
                let column = |j: usize| is_supply[j * nz..(j + 1) * nz].iter().any(|&s| s);
                column(j) || column((j + 1) % nc)
            })
            .collect();
        let cos_c = (0..nc).map(|j| (j as f64 * d_theta).cos()).collect();
        let sin_c = (0..nc).map(|j| (j as f64 * d_theta).sin()).collect();
        // θ-faces: film evaluated at the face centre, except next to a groove, where the
        // transmissibility reaches to the groove's physical edge (`groove_edge_faces`).
        let edges = problem.groove_edge_faces();
        let face_theta = |j: usize| edges[j].map_or((j as f64 + 0.5) * d_theta, |e| e.0);
        let cos_f = (0..nc).map(|j| face_theta(j).cos()).collect();
        let sin_f = (0..nc).map(|j| face_theta(j).sin()).collect();
        let th_face_factor = edges.iter().map(|e| e.map_or(1.0, |e| e.1)).collect();
        let z_c: Vec<f64> = (0..nz)
            .map(|k| -0.5 * g.length_m + (k as f64 + 0.5) * dz)
            .collect();
        // Axial faces: the gap of a face's conductance is taken at the face, except next to a
        // circumferential groove (`groove_edge_rows`; the half grid's faces are the full
        // grid's first nz + 1) and at the bearing's edges. The flux of an edge face spans
        // the half cell from the edge cell's centre to the edge, where the pressure is
        // ambient, so its gap is taken half-way along that span (as at a groove's edge).
        // At the edge itself, the conductance of a tilted journal's film, which closes
        // across that half cell, was first order in the cell width (BENCHMARKS.md,
        // session 21).
        let edge_rows = problem.groove_edge_rows();
        let n_axial_full = problem.grid.n_axial;
        let z_f = (0..=nz)
            .map(|k| {
                let at_face = -0.5 * g.length_m + k as f64 * dz;
                let z = if k == 0 {
                    at_face + 0.25 * dz
                } else if k == n_axial_full {
                    at_face - 0.25 * dz
                } else {
                    at_face
                };
                edge_rows[k].map_or(z, |e| e.0)
            })
            .collect();
        let z_face_factor = (0..=nz)
            .map(|k| edge_rows[k].map_or(1.0, |e| e.1))
            .collect();
        let nnz = pattern.nnz();
        // Krylov's workspace with the band preconditioner (the general LU's, and its use as a
        // preconditioner, size theirs on first use).
        let kreq = {
            let zeros = vec![0.0; nnz];
            let a = SparseColMatRef::new(pattern.symbolic.as_ref(), &zeros);
            krylov::scratch(None, a, RHS_COLS)
        };
        // FE compliance: the cells as patches (the workspace is never mirrored then).
        let fe = problem.fe_compliance.as_ref().map(|fe| {
            let area = g.radius_m * d_theta * dz;
            let patches: Vec<crate::elastic::Patch> = (0..n)
                .map(|c| crate::elastic::Patch {
                    theta_rad: (c / nz) as f64 * d_theta,
                    z_m: z_c[c % nz],
                    area_m2: area,
                })
                .collect();
            let op = fe.condense(&patches);
            let local_m_per_pa = op.mean_self_compliance_m_per_pa();
            FeElastic { op, local_m_per_pa }
        });
        let layer = problem.compliance.map(|l| l.compliance_m_per_pa());
        let compliance = match (&fe, layer) {
            (None, l) => l,
            (Some(f), l) => Some(f.local_m_per_pa + l.unwrap_or(0.0)),
        };
        let nl_delta = if fe.is_some() {
            vec![0.0; n]
        } else {
            Vec::new()
        };
        let nl_tangent = if fe.is_some() {
            vec![0.0; 4 * n]
        } else {
            Vec::new()
        };
        let coefficients = CoefficientTable::shared(
            surface.clone(),
            g.clearance_m,
            problem.speed_rad_s * g.radius_m,
            problem.viscosity,
        );
        Ok(Self {
            reduced: problem.viscosity.reduced_map(),
            problem,
            settings,
            surface,
            coefficients,
            supply,
            is_supply,
            supply_faces,
            p_ref,
            q_ref,
            omega_ref,
            d_theta,
            d_zeta,
            cos_c,
            sin_c,
            cos_f,
            sin_f,
            th_face_factor,
            z_c,
            z_f,
            z_face_factor,
            h_cell_min: 0.0,
            asperity: vec![CellAsperity::default(); n],
            asperity_zero: true,
            values_ahead: Vec::new(),
            cell_column: (0..n).map(|c| (c / nz) as u32).collect(),
            relax_queued: Vec::new(),
            relax_queue: std::collections::VecDeque::new(),
            relax_side: Vec::new(),
            relax_front: Vec::new(),
            relax_known: Vec::new(),
            relax_stamp: Vec::new(),
            relax_calls: 0,
            predictor_relax: Default::default(),
            transient: None,
            last_mass: vec![0.0; n],
            last_volume_m3: 0.0,
            last_state: JournalState::at(0.0, 0.0),
            flow: FlowCoefficients::new(n, nc * (nz + 1)),
            flow_beside: FlowCoefficients::default(),
            flow_beside_current: false,
            pressures_last: Vec::new(),
            t_mid: if mirror { vec![0.0; nc] } else { Vec::new() },
            deformation: None,
            fe,
            nl_delta,
            nl_tangent,
            compliance,
            delta_total: if compliance.is_some() {
                vec![0.0; n]
            } else {
                Vec::new()
            },
            u: vec![0.0; n],
            res: vec![0.0; n],
            values: vec![0.0; nnz],
            rhs: vec![0.0; RHS_COLS * n],
            step_update: Vec::new(),
            x: vec![0.0; RHS_COLS * n],
            lu: NumericLu::new(),
            band: BandLu::default(),
            lu_is_band: false,
            lu_odd: NumericLu::new(),
            band_odd: BandLu::default(),
            lu_odd_is_band: false,
            lu_counts: [0, 0],
            values_odd: Vec::new(),
            mem: MemBuffer::new(StackReq::EMPTY),
            kmem: MemBuffer::new(kreq),
            lu_ready: false,
            lu_branch: vec![true; n],
            lu_values: vec![0.0; nnz],
            krylov_estimate: 1.0,
            flip_limit: MAX_FLIPS_FOR_REUSE,
            in_step: false,
            relax_updates_left: 0,
            has_warm_start: false,
            tangent: vec![0.0; 4 * n],
            tangent_cols: 0,
            tangent_state: None,
            expected_change: None,
            coupled_du: Vec::new(),
            coupled_start: None,
            coupled_responses: false,
            coupled_evaluated: false,
            coupled_stiffness: None,
            coarse: None,
            factorizations: 0,
            krylov_iterations: 0,
            pattern,
            full_pattern,
            nz,
            mirror_face: mirror,
        })
    }

    /// Convenience: builds its own pattern.
    pub fn with_problem(problem: FilmProblem, settings: FilmSettings) -> Result<Self, FilmError> {
        let pattern = Arc::new(FilmPattern::new(problem.grid)?);
        Self::new(problem, pattern, settings)
    }

    /// The journal state of the last solve.
    pub fn last_state(&self) -> JournalState {
        self.last_state
    }

    /// The problem this workspace solves.
    pub fn problem(&self) -> &FilmProblem {
        &self.problem
    }

    /// Settings in use.
    pub fn settings(&self) -> FilmSettings {
        self.settings
    }

    /// Replaces the settings (keeps the warm start).
    pub fn set_settings(&mut self, settings: FilmSettings) {
        self.settings = settings;
        if !settings.mirror_symmetry {
            self.leave_mirror();
        }
    }

    /// Sets an extra gap field δ (m, per cell `j·n_axial + k`, film-solve frame), e.g. elastic
    /// deformation; `None` for rigid surfaces.
    pub fn set_deformation(&mut self, delta_m: Option<Vec<f64>>) -> Result<(), FilmError> {
        if let Some(d) = &delta_m {
            if d.len() != self.problem.grid.cells() {
                return Err(FilmError::InvalidInput {
                    field: "deformation",
                    value: d.len() as f64,
                    allowed: format!("{} values (one per cell)", self.problem.grid.cells()),
                });
            }
        }
        self.deformation = match delta_m {
            Some(d) if self.mirror_face => match self.to_half_layout(&d) {
                Some(h) => Some(h),
                None => {
                    // An asymmetric gap field breaks the mirror symmetry.
                    self.leave_mirror();
                    Some(d)
                }
            },
            other => other,
        };
        Ok(())
    }

    /// Forgets the warm start (next solve starts from a full, unloaded film).
    pub fn reset(&mut self) {
        self.tangent_state = None;
        match &self.transient {
            // A transient restarts from its last accepted step, never from a steady guess.
            Some(tr) => self.u.copy_from_slice(&tr.u_accepted),
            None => self.has_warm_start = false,
        }
    }

    /// Reduced-pressure universal variable of the last solve (for tests and prolongation),
    /// in the full n_axial × n_circ layout (mirrored when solving on the half grid).
    pub fn state_vector(&self) -> std::borrow::Cow<'_, [f64]> {
        if self.mirror_face {
            std::borrow::Cow::Owned(self.to_full_layout(&self.u))
        } else {
            std::borrow::Cow::Borrowed(&self.u)
        }
    }

    /// Sets the universal variable used as warm start (length = cells of the full grid); an
    /// asymmetric one moves a mirror-half workspace to the full grid.
    pub fn set_state_vector(&mut self, u: &[f64]) {
        if u.len() != self.problem.grid.cells() {
            return;
        }
        let half = if self.mirror_face {
            self.to_half_layout(u)
        } else {
            None
        };
        match half {
            Some(h) => self.u.copy_from_slice(&h),
            None => {
                self.leave_mirror();
                self.u.copy_from_slice(u);
            }
        }
        self.has_warm_start = true;
        self.tangent_state = None;
    }

    /// Starts solving this film as a sequence of implicit time steps of length `dt_s` from the
    /// last solved state (its fill field θ is the initial condition). Not available when the
    /// feed follows the journal ([`super::SupplyFeature::MaxFilmLine`] has no meaning under a
    /// moving load).
    pub fn begin_transient(&mut self, dt_s: f64) -> Result<(), FilmError> {
        if self.problem.feed_follows_journal() {
            return Err(FilmError::InvalidInput {
                field: "supply",
                value: 0.0,
                allowed: "a feed fixed in the bearing (groove or hole) for transient solves".into(),
            });
        }
        if !self.has_warm_start {
            return Err(FilmError::InvalidInput {
                field: "transient start",
                value: 0.0,
                allowed: "a solved film as initial condition (solve once first)".into(),
            });
        }
        self.transient = Some(Transient {
            dt_s: 1.0,
            mass_prev: self.last_mass.clone(),
            mass_prev2: None,
            bdf2: false,
            volume_prev_m3: self.last_volume_m3,
            u_accepted: self.u.clone(),
            state_accepted: self.last_state,
            previous: None,
            step_fresh: false,
        });
        self.set_time_step(dt_s)
    }

    /// Starts implicit time steps of `dt_s` from the last solved state of `coarse`, a
    /// [`FilmSolver::half_grid_copy`] of this film that has run through time steps (start-up
    /// cycles): its journal state and its fill field θ, interpolated onto this grid, are the
    /// initial condition (one backward-Euler step, then BDF2), so the film's history is carried
    /// over as well as the journal's position. A steady solve would replace the cavitated
    /// regions' content by the steady one, whose memory decays over a whole cycle (oil moves
    /// round the bearing at half the journal speed).
    pub fn begin_transient_from(
        &mut self,
        coarse: &FilmSolver,
        dt_s: f64,
    ) -> Result<(), FilmError> {
        let g = self.problem.grid;
        let cg = coarse.problem.grid;
        if !coarse.has_warm_start || cg.n_axial * 2 != g.n_axial || cg.n_circ * 2 != g.n_circ {
            return Err(FilmError::InvalidInput {
                field: "transient start",
                value: cg.cells() as f64,
                allowed: "a solved film on half the cells each way".into(),
            });
        }
        let st = coarse.last_state;
        self.leave_mirror_if_needed(&st);
        if !coarse.mirror_face {
            self.leave_mirror();
        }
        self.prolongate(coarse);
        self.impose_supply();
        self.update_geometry(&st)?;
        let mut sol = FilmSolution::default();
        self.record_mass(&mut sol, &st);
        self.tangent_state = None;
        self.begin_transient(dt_s)
    }

    /// The feed cells' universal variable at their supply values (fixed unknowns).
    pub(crate) fn impose_supply(&mut self) {
        for (u, (&fed, &value)) in self
            .u
            .iter_mut()
            .zip(self.is_supply.iter().zip(&self.supply))
        {
            if fed {
                *u = value;
            }
        }
    }

    /// Sets the length of the next time step, s.
    pub fn set_time_step(&mut self, dt_s: f64) -> Result<(), FilmError> {
        if !(dt_s > 0.0 && dt_s.is_finite()) {
            return Err(FilmError::InvalidInput {
                field: "dt_s",
                value: dt_s,
                allowed: "> 0 s".into(),
            });
        }
        if let Some(tr) = self.transient.as_mut() {
            if tr.dt_s != dt_s {
                // BDF2 with constant steps only: restart with one backward-Euler step.
                tr.bdf2 = false;
                tr.mass_prev2 = None;
            }
            tr.dt_s = dt_s;
        }
        Ok(())
    }

    /// Accepts the last solve as the new old time level of the transient.
    pub fn accept_step(&mut self) {
        if let Some(tr) = self.transient.as_mut() {
            let old = std::mem::replace(&mut tr.mass_prev, self.last_mass.clone());
            tr.mass_prev2 = Some((old, tr.volume_prev_m3));
            tr.volume_prev_m3 = self.last_volume_m3;
            tr.bdf2 = true;
            // The old accepted level becomes the previous one (its buffer reused).
            let state = tr.state_accepted;
            match tr.previous.as_mut() {
                Some(p) => {
                    std::mem::swap(&mut p.u, &mut tr.u_accepted);
                    tr.u_accepted.copy_from_slice(&self.u);
                    p.state = state;
                    p.dt_s = tr.dt_s;
                }
                None => {
                    let u = std::mem::replace(&mut tr.u_accepted, self.u.clone());
                    tr.previous = Some(PreviousLevel {
                        u,
                        state,
                        dt_s: tr.dt_s,
                    });
                }
            }
            tr.state_accepted = self.last_state;
            tr.step_fresh = true;
        }
    }

    /// The starting film of a solve: in a transient's first solve after an accepted step, the
    /// last two levels extrapolated in time ([`Transient::extrapolate`]); then the tangent
    /// predictor from the last sensitivities to `st`.
    fn start_film(&mut self, st: &JournalState) {
        let expected = self.expected_change.take();
        if let Some(tr) = self.transient.as_mut() {
            if tr.step_fresh {
                tr.step_fresh = false;
                let predicted = match expected {
                    Some((du, ds)) if du.len() == self.u.len() => {
                        for ((x, a), d) in self.u.iter_mut().zip(&tr.u_accepted).zip(&du) {
                            *x = a + d;
                        }
                        Some(tr.state_accepted.moved_by(ds))
                    }
                    _ => tr.extrapolate(tr.dt_s, &mut self.u),
                };
                if let Some(s_ex) = predicted {
                    // The tangent then corrects from the extrapolated state to `st`; an FE gap
                    // field follows the journal to the extrapolated state first.
                    if let Some(last) = self.tangent_state {
                        self.move_nl_delta(&s_ex.minus(&last));
                        self.tangent_state = Some(s_ex);
                    }
                }
            }
        }
        self.predict(st);
    }

    /// The universal variable (film) of the last accepted time step, in the layout the
    /// workspace solves on (the mirror half or the full grid); `None` outside a transient.
    pub fn accepted_film(&self) -> Option<&[f64]> {
        self.transient.as_ref().map(|tr| tr.u_accepted.as_slice())
    }

    /// Tells the next time step's predictor how the film and the journal state are expected
    /// to change over the step: `du` in the layout of [`Self::accepted_film`], `ds` =
    /// [Δe_x, Δe_y, Δγ_x, Δγ_y] (m, rad). The step then starts from the last accepted level
    /// plus this change (and the tangent from there to the trial state) instead of the last
    /// two levels extrapolated in time. Used once; ignored when the layout has changed.
    ///
    /// Why: a caller that has solved a similar step before (under a periodic load, the same
    /// step one period earlier) knows where the cavitation fronts go, which the extrapolation
    /// does not.
    pub fn expect_step_change(&mut self, du: Vec<f64>, ds: [f64; 4]) {
        self.expected_change = Some((du, ds));
    }

    /// The transient's old time levels, to return to after a failed attempt at a step that
    /// accepted intermediate levels (sub-steps).
    pub fn transient_checkpoint(&self) -> Option<TransientCheckpoint> {
        self.transient.clone().map(TransientCheckpoint)
    }

    /// Restores a [`FilmSolver::transient_checkpoint`]: old levels, step length and the
    /// accepted film as the warm start.
    ///
    /// A checkpoint taken on the mirror half grid is mirrored when this workspace has left
    /// it since; one from the full grid moves a mirror-half workspace to the full grid.
    pub fn restore_transient(&mut self, checkpoint: &TransientCheckpoint) {
        let cp = if checkpoint.0.u_accepted.len() == self.u.len() {
            checkpoint.0.clone()
        } else {
            self.leave_mirror();
            self.transient_to_full(&checkpoint.0)
        };
        if cp.u_accepted.len() != self.u.len() {
            // A checkpoint of another grid: nothing to restore.
            return;
        }
        self.u.copy_from_slice(&cp.u_accepted);
        self.transient = Some(cp);
        self.tangent_state = None;
    }

    /// Returns to steady solves.
    pub fn end_transient(&mut self) {
        self.transient = None;
    }

    /// True while solves are time steps.
    pub fn is_transient(&self) -> bool {
        self.transient.is_some()
    }

    /// Tangent predictor: u ← u + (du/ds)·(s − s_last) from the last sensitivities. Once a
    /// position step is known, this removes its first-order effect before Newton starts.
    fn predict(&mut self, st: &JournalState) {
        let Some(last) = self.tangent_state else {
            return;
        };
        let n = self.u.len();
        let ds = st.minus(&last);
        for (col, d) in ds.iter().enumerate().take(self.tangent_cols) {
            if *d != 0.0 {
                let t = &self.tangent[col * n..(col + 1) * n];
                for (u, dt) in self.u.iter_mut().zip(t) {
                    *u += dt * d;
                }
            }
        }
        self.move_nl_delta(&ds);
        self.impose_supply();
    }

    /// Moves an FE gap field δ_nl with the journal by its tangent: δ_nl += (dδ_nl/ds)·ds.
    fn move_nl_delta(&mut self, ds: &[f64; 4]) {
        if self.nl_tangent.is_empty() {
            return;
        }
        let n = self.u.len();
        for (col, d) in ds.iter().enumerate().take(self.tangent_cols) {
            let t = &self.nl_tangent[col * n..(col + 1) * n];
            for (x, dt) in self.nl_delta.iter_mut().zip(t) {
                *x += dt * d;
            }
        }
    }

    /// Solves the film at journal state `state` (bearing frame), warm-started from the last
    /// solve of this workspace.
    ///
    /// With an FE compliance the film is solved to a fixed point of its non-local gap field
    /// (`FeElastic`) with Aitken's relaxation, to `FE_TOLERANCE` (1e-6) of the clearance. The
    /// sensitivities are then those of the film with the local part only (a chord
    /// approximation for the callers' position Newton iterations, which stop on their force
    /// residuals).
    pub fn solve(&mut self, state: &JournalState) -> Result<FilmSolution, FilmError> {
        if self.fe.is_none() {
            return self.solve_film(state);
        }
        let n = self.u.len();
        let tol = FE_TOLERANCE * self.problem.geometry.clearance_m;
        let (mut p, mut d) = (vec![0.0; n], vec![0.0; n]);
        let mut r = vec![0.0; n];
        let mut aitken = Aitken::default();
        let mut rmax = f64::INFINITY;
        // Sensitivities once, at the fixed point (the inner solves do without).
        let mode = self.settings.sensitivities;
        self.settings.sensitivities = SensitivityMode::Off;
        let result = (|| {
            for it in 0..FE_MAX_ITERATIONS {
                let mut sol = self.solve_film(state)?;
                let Some(fe) = &self.fe else {
                    unreachable!("checked above")
                };
                for (c, pc) in p.iter_mut().enumerate() {
                    *pc = self.pressure_of(c);
                }
                fe.op.apply(&p, &mut d);
                for c in 0..n {
                    r[c] = d[c] - fe.local_m_per_pa * p[c] - self.nl_delta[c];
                }
                rmax = r.iter().fold(0.0f64, |a, b| a.max(b.abs()));
                if tracing() {
                    eprintln!("fe fixed point {it}: |dδ| {rmax:.3e} m");
                }
                if rmax <= tol {
                    if mode != SensitivityMode::Off {
                        self.settings.sensitivities = mode;
                        self.fill_jacobian();
                        sol.sensitivities = Some(self.sensitivities(state)?);
                    }
                    return Ok(sol);
                }
                let omega = aitken.relaxation(&r);
                for (x, rc) in self.nl_delta.iter_mut().zip(&r) {
                    *x += omega * rc;
                }
            }
            Err(FilmError::NotConverged {
                iterations: FE_MAX_ITERATIONS,
                residual: rmax / self.problem.geometry.clearance_m,
            })
        })();
        self.settings.sensitivities = mode;
        result
    }

    /// [`FilmSolver::solve`] at the current non-local gap field.
    fn solve_film(&mut self, state: &JournalState) -> Result<FilmSolution, FilmError> {
        if self.problem.feed_follows_journal() {
            self.solve_following_feed(state)
        } else {
            self.solve_in_frame(state)
        }
    }

    /// Feed on the line of centres: solve in the frame where the journal lies on +x, then
    /// rotate back. The tangential sensitivity follows from rotational equivariance.
    fn solve_following_feed(&mut self, state: &JournalState) -> Result<FilmSolution, FilmError> {
        let e = state.ex_m.hypot(state.ey_m);
        let psi = if e > 0.0 {
            state.ey_m.atan2(state.ex_m)
        } else {
            0.0
        };
        let local = state.rotated(-psi);
        let mut sol = self.solve_in_frame(&local)?;
        let rot = |v: [f64; 2]| -> [f64; 2] {
            let (s, c) = psi.sin_cos();
            [c * v[0] - s * v[1], s * v[0] + c * v[1]]
        };
        if let Some(sens) = sol.sensitivities.as_mut() {
            let j = &mut sens.jacobian;
            let f = [
                sol.force_n[0],
                sol.force_n[1],
                sol.moment_nm[0],
                sol.moment_nm[1],
            ];
            // d/dφ of the rotated configuration: outputs turn by R'·out, states by (−ey, ex, −γy, γx).
            let gen_out = [-f[1], f[0], -f[3], f[2]];
            let e_loc = e.max(1e-12 * self.problem.geometry.clearance_m);
            for (row, go) in gen_out.iter().enumerate() {
                let tilt_part = j[row][2] * (-local.tilt_y) + j[row][3] * local.tilt_x;
                j[row][1] = (go - tilt_part) / e_loc;
            }
            // Rotate the 4x4 (outputs and states both in blocks of 2) back to the bearing frame.
            let (s, c) = psi.sin_cos();
            let r = [[c, -s], [s, c]];
            let mut out = [[0.0; 4]; 4];
            for bo in 0..2 {
                for bi in 0..2 {
                    for a in 0..2 {
                        for b in 0..2 {
                            let mut acc = 0.0;
                            for p in 0..2 {
                                for q in 0..2 {
                                    acc += r[a][p] * j[2 * bo + p][2 * bi + q] * r[b][q];
                                }
                            }
                            out[2 * bo + a][2 * bi + b] = acc;
                        }
                    }
                }
            }
            *j = out;
        }
        sol.hydro_force_n = rot(sol.hydro_force_n);
        sol.asperity_force_n = rot(sol.asperity_force_n);
        sol.force_n = rot(sol.force_n);
        sol.moment_nm = rot(sol.moment_nm);
        sol.h_min_theta_rad = (sol.h_min_theta_rad + psi).rem_euclid(2.0 * PI);
        sol.frame_rotation_rad = psi;
        Ok(sol)
    }

    /// Film thickness coefficients for the journal state (dimensionless, see module docs).
    fn update_geometry(&mut self, st: &JournalState) -> Result<(), FilmError> {
        let _t = Trace::new("geometry", self.u.len());
        self.flow_beside_current = false;
        // Elastic shell: δ = δ_fixed + C·p(u) from the current pressure (hydrodynamic only;
        // the asperity pressure does not deform the shell in this model).
        if let Some(cm) = self.compliance {
            let mut d = std::mem::take(&mut self.delta_total);
            for (i, di) in d.iter_mut().enumerate() {
                let fixed = self.deformation.as_ref().map_or(0.0, |f| f[i])
                    + self.nl_delta.get(i).copied().unwrap_or(0.0);
                *di = fixed + cm * self.pressure_of(i);
            }
            self.delta_total = d;
        }
        let mut flow = std::mem::take(&mut self.flow);
        let mut cells = self.take_gap_cells();
        let gap = self.gap_into(st, &mut flow, Some(&mut cells), true);
        self.flow = flow;
        self.finish_geometry(cells, gap)
    }

    /// [`Self::update_geometry`] to rigid-shell state `st` after `also` (given the film u)
    /// has run, while the pool's other core computes the same flow coefficients into
    /// `flow_beside`, for the Jacobian and the state derivatives it computes next
    /// ([`Self::helper_flow`]). The helper reading the calling core's freshly written
    /// coefficients, and the calling core overwriting the lines the helper had read, cost a
    /// geometry update two to three times its time alone (BENCHMARKS.md, session 32); each
    /// core now reads what it wrote itself. Both copies come from the one function
    /// ([`Self::gap_into`]), so they are the same to the bit. With an elastic shell (whose
    /// gap depends on u), or outside a pool of two, the plain update after `also`.
    pub(super) fn update_geometry_beside(
        &mut self,
        st: &JournalState,
        also: impl FnOnce(&mut [f64]) + Send,
    ) -> Result<(), FilmError> {
        let pool = rayon::current_thread_index().is_some() && rayon::current_num_threads() >= 2;
        if self.compliance.is_some() || !pool {
            also(&mut self.u);
            return self.update_geometry(st);
        }
        let _t = Trace::new("geometry", self.u.len());
        self.flow_beside_current = false;
        let mut u = std::mem::take(&mut self.u);
        let mut flow = std::mem::take(&mut self.flow);
        let mut flow_beside = std::mem::take(&mut self.flow_beside);
        flow_beside.resize_like(&flow);
        let mut cells = self.take_gap_cells();
        let this = &*self;
        let (gap, ()) = beside(
            || {
                also(&mut u);
                this.gap_into(st, &mut flow, Some(&mut cells), false)
            },
            || {
                this.gap_into(st, &mut flow_beside, None, true);
            },
        );
        self.u = u;
        self.flow = flow;
        self.flow_beside = flow_beside;
        let done = self.finish_geometry(cells, gap);
        if done.is_ok() {
            self.flow_beside_current = true;
        } else {
            // The calling core's copy is whole again for whatever reads it next.
            self.flow.derivatives_from(&self.flow_beside);
        }
        done
    }

    /// The flow coefficients the Jacobian and the state derivatives read: the copy computed
    /// on the pool's other core when it is the current gap's, else the calling core's (the
    /// same values either way).
    fn helper_flow(&self) -> &FlowCoefficients {
        if self.flow_beside_current {
            &self.flow_beside
        } else {
            &self.flow
        }
    }

    /// The per-cell arrays of the geometry update other than the flow coefficients, moved out
    /// of the workspace while it is written.
    fn take_gap_cells(&mut self) -> GapCells {
        GapCells {
            asperity: std::mem::take(&mut self.asperity),
            t_mid: std::mem::take(&mut self.t_mid),
            was_zero: self.asperity_zero,
        }
    }

    /// Puts back what [`Self::gap_into`] wrote with its smallest gap and contact flag, and
    /// refuses a collapsed smooth film.
    fn finish_geometry(
        &mut self,
        cells: GapCells,
        (h_min, all_zero): (f64, bool),
    ) -> Result<(), FilmError> {
        self.asperity = cells.asperity;
        self.t_mid = cells.t_mid;
        self.h_cell_min = h_min;
        self.asperity_zero = all_zero;
        if self.surface.sigma_m() == 0.0 && h_min <= 0.0 {
            return Err(FilmError::FilmCollapsed { h_min_m: h_min });
        }
        Ok(())
    }

    crate::film::wide::avx2_method! {
        /// The gap's coefficients at journal state `st` into `flow`, and with `cells` the film
        /// thickness, the asperity loads and the mid-plane transmissibilities too; returns the
        /// smallest gap (m) and whether no cell is near contact (true without `cells`). Reads the
        /// problem, the grid's tables and the shell's deformation only.
        fn gap_into / gap_into_avx2 => gap_into_body(&self, st: &JournalState, flow: &mut FlowCoefficients, cells: Option<&mut GapCells>, derivatives: bool,) -> (f64, bool)
    }

    #[inline(always)]
    fn gap_into_body(
        &self,
        st: &JournalState,
        flow: &mut FlowCoefficients,
        mut cells: Option<&mut GapCells>,
        derivatives: bool,
    ) -> (f64, bool) {
        let g = self.problem.geometry;
        let (nz, nc) = (self.nz, self.problem.grid.n_circ);
        let sigma = self.surface.sigma_m();
        let omega = self.problem.speed_rad_s;
        let s_speed = omega / self.omega_ref;
        let d_theta = self.d_theta;
        let d_zeta = self.d_zeta;
        // The axial faces' scale, once (it was two divisions per face).
        let z_ratio = d_theta / d_zeta;
        let table = &self.coefficients;
        let mut h_min = f64::INFINITY;
        let delta = if self.compliance.is_some() {
            Some(self.delta_total.as_slice())
        } else {
            self.deformation.as_deref()
        };
        // The shell's edge relief opens the gap by a profile of z alone.
        let relief = g.edge_relief;
        let gap = |cos: f64, sin: f64, z: f64| nominal_gap(&g, st, (cos, sin), z);
        // Every array this loop reads or writes, borrowed once (the loop is a fifth of a
        // transient step's time; through `self` each access reloads pointers and lengths).
        let contact = &self.problem.contact;
        let (cos_c, sin_c, cos_f, sin_f) = (&self.cos_c, &self.sin_c, &self.cos_f, &self.sin_f);
        let (z_c, z_f) = (&self.z_c[..nz], &self.z_f[..=nz]);
        let (th_face_factor, z_face_factor) = (&self.th_face_factor, &self.z_face_factor);
        let mirror_face = self.mirror_face;
        let dz_cell = self.cell_width_m();
        let half_dz = 0.5 * dz_cell;
        let FlowCoefficients {
            h_cell,
            ht_cell,
            dht_cell,
            t_th,
            dt_th,
            a_th,
            da_th,
            t_z,
            dt_z,
        } = flow;
        let mut all_zero = true;
        // An aligned journal on a rigid shell: the gap depends on θ only, so every cell and
        // face of a column of cells has the same coefficients (bit for bit: the same
        // arguments), looked up once per column instead of once per cell.
        if st.tilt_x == 0.0 && st.tilt_y == 0.0 && delta.is_none() && !relief.is_active() {
            // The axial faces' factors with the edges' doubling, once (the loop over a
            // column's faces then has no branch).
            let edge_factor: Vec<f64> = z_face_factor[..=nz]
                .iter()
                .enumerate()
                .map(|(kf, &zf)| if kf == 0 || kf == nz { 2.0 } else { 1.0 } * zf)
                .collect();
            for j in 0..nc {
                let h = gap(cos_c[j], sin_c[j], 0.0);
                let (ht, dht) = table.expected_gap(h);
                let (kz, dkz) = table.axial_face(h);
                let (kx, dkx, hc, dhc) = table.theta_face(gap(cos_f[j], sin_f[j], 0.0));
                h_min = h_min.min(h);
                let t_scale = th_face_factor[j] * d_zeta / d_theta;
                let cells_j = j * nz..(j + 1) * nz;
                h_cell[cells_j.clone()].fill(h);
                if let Some(cl) = cells.as_deref_mut() {
                    let pa = CellAsperity::uniform(contact, h, sigma);
                    // A column away from contact in a film that had none: its zeros are there.
                    let zero = pa.is_zero();
                    if !(zero && cl.was_zero) {
                        cl.asperity[cells_j.clone()].fill(pa);
                    }
                    all_zero &= zero;
                    if mirror_face {
                        cl.t_mid[j] = kz * z_ratio;
                    }
                }
                ht_cell[cells_j.clone()].fill(ht);
                t_th[cells_j.clone()].fill(kx * t_scale);
                a_th[cells_j.clone()].fill(s_speed * d_zeta * hc);
                let faces = j * (nz + 1)..(j + 1) * (nz + 1);
                let tz = &mut t_z[faces.clone()];
                for (t, &edge) in tz.iter_mut().zip(&edge_factor) {
                    *t = edge * kz * z_ratio;
                }
                if mirror_face {
                    tz[nz] = 0.0;
                }
                if derivatives {
                    dht_cell[cells_j.clone()].fill(dht);
                    dt_th[cells_j.clone()].fill(dkx * t_scale);
                    da_th[cells_j].fill(s_speed * d_zeta * dhc);
                    let dtz = &mut dt_z[faces];
                    for (dt, &edge) in dtz.iter_mut().zip(&edge_factor) {
                        *dt = edge * dkz * z_ratio;
                    }
                    if mirror_face {
                        dtz[nz] = 0.0;
                    }
                }
            }
            return (h_min, all_zero);
        }
        for j in 0..nc {
            let (cc, sc) = (cos_c[j], sin_c[j]);
            let (cf, sf) = (cos_f[j], sin_f[j]);
            let t_scale = th_face_factor[j] * d_zeta / d_theta;
            let jp = (j + 1) % nc;
            // |dh/dz| of the rigid gap at this angle (the relief aside).
            let slope = (st.tilt_x * cc + st.tilt_y * sc).abs();
            for (k, &z) in z_c.iter().enumerate() {
                let idx = j * nz + k;
                let dcell = delta.map_or(0.0, |d| d[idx]);
                let h = gap(cc, sc, z) + dcell;
                h_cell[idx] = h;
                if let Some(cl) = cells.as_deref_mut() {
                    // The gap across the cell's width at this angle: the tilt and the relief
                    // vary it, the shell's deformation is one value per cell.
                    let a = CellAsperity::over_width(
                        contact,
                        sigma,
                        |zq| gap(cc, sc, zq) + dcell,
                        (z, dz_cell, h, slope * half_dz + relief.gap_m(z, g.length_m)),
                    );
                    all_zero &= a.is_zero();
                    cl.asperity[idx] = a;
                }
                let dht;
                (ht_cell[idx], dht) = table.expected_gap(h);
                h_min = h_min.min(h);
                // θ-face j+½: deformation interpolated from the two cells.
                let dface = delta.map_or(0.0, |d| 0.5 * (d[idx] + d[jp * nz + k]));
                let hf = gap(cf, sf, z) + dface;
                let (kx, dkx, hc, dhc) = table.theta_face(hf);
                t_th[idx] = kx * t_scale;
                a_th[idx] = s_speed * d_zeta * hc;
                if derivatives {
                    dht_cell[idx] = dht;
                    dt_th[idx] = dkx * t_scale;
                    da_th[idx] = s_speed * d_zeta * dhc;
                }
            }
            for (kf, &z) in z_f.iter().enumerate() {
                let idx = j * (nz + 1) + kf;
                if kf == nz && mirror_face {
                    // The mid-plane symmetry face: no flux, like a closed wall (the struct's
                    // docs). Every face term of the residual, Jacobian and sensitivities
                    // carries t_z or dt_z, so this is the whole boundary condition. The full
                    // grid's interior-face value is kept for the odd system.
                    t_z[idx] = 0.0;
                    if derivatives {
                        dt_z[idx] = 0.0;
                    }
                    if let Some(cl) = cells.as_deref_mut() {
                        let hf = gap(cc, sc, z) + delta.map_or(0.0, |d| d[j * nz + nz - 1]);
                        cl.t_mid[j] = table.axial_face(hf).0 * z_ratio;
                    }
                    continue;
                }
                let (dface, edge) = if kf == 0 {
                    (delta.map_or(0.0, |d| d[j * nz]), 2.0)
                } else if kf == nz {
                    (delta.map_or(0.0, |d| d[j * nz + nz - 1]), 2.0)
                } else {
                    (
                        delta.map_or(0.0, |d| 0.5 * (d[j * nz + kf - 1] + d[j * nz + kf])),
                        1.0,
                    )
                };
                let hf = gap(cc, sc, z) + dface;
                let (kz, dkz) = table.axial_face(hf);
                let edge = edge * z_face_factor[kf];
                t_z[idx] = edge * kz * z_ratio;
                if derivatives {
                    dt_z[idx] = edge * dkz * z_ratio;
                }
            }
        }
        (h_min, all_zero)
    }

    /// Flux residual for the universal variable `self.u`; returns (max |R|, residual scale).
    fn residual(&mut self) -> (f64, f64) {
        let mut res = std::mem::take(&mut self.res);
        let r = self.residual_into(&mut res);
        self.res = res;
        r
    }

    /// [`Self::residual`] written into `res` (of the film's length), reading the film only.
    pub(super) fn residual_into(&self, res: &mut [f64]) -> (f64, f64) {
        let _t = Trace::new("residual", self.u.len());
        let nc = self.problem.grid.n_circ;
        let (scale, rmax) = self.residual_columns_into(&self.flow, res, 0..nc);
        (rmax.max(), scale.max().max(f64::MIN_POSITIVE))
    }

    crate::film::wide::avx2_method! {
        /// The entries of [`Self::residual_into`] of the cells of columns of cells `columns` into
        /// `res` (those cells only, in order), from the flow coefficients `flow` (the current
        /// gap's, either copy): every entry to the bit what the whole pass gives it, with the
        /// same terms in the same order (a range not starting the ring first takes its first
        /// column's upstream θ-face, as the whole pass does; column 0 takes the ring's last one
        /// last). Returns the running maxima of the residual scale's terms and of the entries'
        /// magnitudes (feed cells aside) over these cells: the whole pass's, combined over ranges
        /// that cover the ring ([`MaxLanes::merge`]), since a largest element does not depend on
        /// the grouping.
        fn residual_columns_into / residual_columns_into_avx2 => residual_columns_into_body(&self, flow: &FlowCoefficients, res: &mut [f64], columns: std::ops::Range<usize>,) -> (MaxLanes, MaxLanes)
    }

    #[inline(always)]
    fn residual_columns_into_body(
        &self,
        flow: &FlowCoefficients,
        res: &mut [f64],
        columns: std::ops::Range<usize>,
    ) -> (MaxLanes, MaxLanes) {
        let (nz, nc) = (self.nz, self.problem.grid.n_circ);
        let (j0, j1) = (columns.start, columns.end);
        let (mut lanes, mut rmax) = (MaxLanes::default(), MaxLanes::default());
        if j0 >= j1 {
            return (lanes, rmax);
        }
        let first = j0 * nz;
        let res = &mut res[..(j1 - j0) * nz];
        let u = &self.u;
        res.iter_mut().for_each(|r| *r = 0.0);
        let pp = |x: f64| x.max(0.0);
        let th = |x: f64| if x < 0.0 { 1.0 + KAPPA * x } else { 1.0 };
        // The θ-faces j + ½ of column j: the next column, and u on both sides, the Poiseuille
        // conductances and the Couette terms.
        let faces = |j: usize| {
            let jp = if j + 1 == nc { 0 } else { j + 1 };
            let (this, next) = (j * nz..(j + 1) * nz, jp * nz..(jp + 1) * nz);
            (
                jp,
                [
                    &u[this.clone()],
                    &u[next],
                    &flow.t_th[this.clone()],
                    &flow.a_th[this],
                ],
            )
        };
        let flux = |[uc, ud, tt, aa]: [&[f64]; 4], k: usize| {
            tt[k] * (pp(uc[k]) - pp(ud[k])) + aa[k] * th(uc[k])
        };
        if j0 > 0 {
            let (_, f) = faces(j0 - 1);
            for (k, r) in res[..nz].iter_mut().enumerate() {
                *r -= flux(f, k);
            }
        }
        // Column by column on slices (no index arithmetic or bounds checks per cell); every
        // cell receives the same terms in the same order as a cell-by-cell loop.
        for j in j0..j1 {
            let (jp, f) = faces(j);
            let [uc, ud, tt, aa] = f;
            let at = (j - j0) * nz;
            // The next column's share of the face when it is in this range (column 0's comes
            // last, below).
            if jp > j && jp < j1 {
                let (rc, rd) = res[at..at + 2 * nz].split_at_mut(nz);
                for k in 0..nz {
                    let (pc, pd) = (pp(uc[k]), pp(ud[k]));
                    let flux = tt[k] * (pc - pd) + aa[k] * th(uc[k]);
                    rc[k] += flux;
                    rd[k] -= flux;
                    lanes.push(k, tt[k] * pc.max(pd) + aa[k]);
                }
            } else {
                let rc = &mut res[at..at + nz];
                for k in 0..nz {
                    let (pc, pd) = (pp(uc[k]), pp(ud[k]));
                    rc[k] += tt[k] * (pc - pd) + aa[k] * th(uc[k]);
                    lanes.push(k, tt[k] * pc.max(pd) + aa[k]);
                }
            }
            let tz = &flow.t_z[j * (nz + 1)..(j + 1) * (nz + 1)];
            let rc = &mut res[at..at + nz];
            rc[0] += tz[0] * pp(uc[0]);
            rc[nz - 1] += tz[nz] * pp(uc[nz - 1]);
            for kf in 1..nz {
                let flux = tz[kf] * (pp(uc[kf - 1]) - pp(uc[kf]));
                rc[kf - 1] += flux;
                rc[kf] -= flux;
            }
        }
        if j0 == 0 {
            let (_, f) = faces(nc - 1);
            for (k, r) in res[..nz].iter_mut().enumerate() {
                *r -= flux(f, k);
            }
        }
        let cells = first..first + res.len();
        if let Some(tr) = &self.transient {
            let beta = self.storage_coefficient(tr.dt_s);
            let a0 = tr.a0();
            let (ht, m1, uu) = (
                &flow.ht_cell[cells.clone()],
                &tr.mass_prev[cells.clone()],
                &u[cells.clone()],
            );
            // (`Transient::history` with its match hoisted out of the loop.)
            match (&tr.mass_prev2, tr.bdf2) {
                (Some((m2, _)), true) => {
                    let m2 = &m2[cells.clone()];
                    for i in 0..res.len() {
                        let hist = bdf2_old_level(m1[i], m2[i]);
                        res[i] += beta * (a0 * th(uu[i]) * ht[i] - hist);
                        lanes.push(first + i, beta * ht[i]);
                    }
                }
                _ => {
                    for i in 0..res.len() {
                        res[i] += beta * (a0 * th(uu[i]) * ht[i] - m1[i]);
                        lanes.push(first + i, beta * ht[i]);
                    }
                }
            }
        }
        for ((c, r), &feed) in cells.zip(res.iter_mut()).zip(&self.is_supply[first..]) {
            if feed {
                *r = 0.0;
            } else {
                rmax.push(c, r.abs());
            }
        }
        (lanes, rmax)
    }

    /// The residual scale of [`Self::residual_into`] alone (the same value: a largest element
    /// does not depend on the order it is taken in), without the residual, from the flow
    /// coefficients `flow` (the current gap's, either copy).
    pub(super) fn residual_scale_from(&self, flow: &FlowCoefficients) -> f64 {
        let (nz, nc) = (self.nz, self.problem.grid.n_circ);
        let u = &self.u;
        let mut lanes = MaxLanes::default();
        let pp = |x: f64| x.max(0.0);
        for j in 0..nc {
            let jp = if j + 1 == nc { 0 } else { j + 1 };
            let (uc, ud) = (&u[j * nz..(j + 1) * nz], &u[jp * nz..(jp + 1) * nz]);
            let (tt, aa) = (
                &flow.t_th[j * nz..(j + 1) * nz],
                &flow.a_th[j * nz..(j + 1) * nz],
            );
            for k in 0..nz {
                lanes.push(k, tt[k] * pp(uc[k]).max(pp(ud[k])) + aa[k]);
            }
        }
        if let Some(tr) = &self.transient {
            let beta = self.storage_coefficient(tr.dt_s);
            for (c, &ht) in flow.ht_cell[..u.len()].iter().enumerate() {
                lanes.push(c, beta * ht);
            }
        }
        lanes.max().max(f64::MIN_POSITIVE)
    }

    /// Cell c's entry of [`Self::residual_into`], to the bit: the same terms in the same
    /// order (the θ-face upstream, then the cell's own, its axial faces, the storage term; in
    /// the first column of cells the upstream face comes after the axial ones, as the column
    /// loop reaches it last). For the few cells a front relaxation looks at, where a whole
    /// residual pass cost a fifth of the relaxation (BENCHMARKS.md, session 29).
    pub(super) fn cell_residual(&self, c: usize) -> f64 {
        if self.is_supply[c] {
            return 0.0;
        }
        let (nz, nc) = (self.nz, self.problem.grid.n_circ);
        let u = &self.u;
        let pp = |x: f64| x.max(0.0);
        let th = |x: f64| if x < 0.0 { 1.0 + KAPPA * x } else { 1.0 };
        let j = self.cell_column[c] as usize;
        let k = c - j * nz;
        let jm = if j == 0 { nc - 1 } else { j - 1 };
        let jp = if j + 1 == nc { 0 } else { j + 1 };
        // The θ-flux out of cell (i, k) into (i + 1, k).
        let theta_flux = |i: usize, next: usize| {
            let (a, b) = (i * nz + k, next * nz + k);
            self.flow.t_th[a] * (pp(u[a]) - pp(u[b])) + self.flow.a_th[a] * th(u[a])
        };
        let mut r = 0.0;
        if j > 0 {
            r -= theta_flux(jm, j);
        }
        r += theta_flux(j, jp);
        let tz = &self.flow.t_z[j * (nz + 1)..(j + 1) * (nz + 1)];
        let uc = &u[j * nz..(j + 1) * nz];
        if k == 0 {
            r += tz[0] * pp(uc[0]);
        }
        if k == nz - 1 {
            r += tz[nz] * pp(uc[nz - 1]);
        }
        if k >= 1 {
            r -= tz[k] * (pp(uc[k - 1]) - pp(uc[k]));
        }
        if k + 1 < nz {
            r += tz[k + 1] * (pp(uc[k]) - pp(uc[k + 1]));
        }
        if j == 0 {
            r -= theta_flux(jm, j);
        }
        if let Some(tr) = &self.transient {
            let beta = self.storage_coefficient(tr.dt_s);
            r += beta * (tr.a0() * th(u[c]) * self.flow.ht_cell[c] - tr.history(c));
        }
        r
    }

    /// Dimensionless coefficient of the storage term, 2·Δθ·Δζ/(ω_ref·Δt) (fluxes are scaled by
    /// ω_ref·R²·c/2, cell areas by R²).
    fn storage_coefficient(&self, dt_s: f64) -> f64 {
        2.0 * self.d_theta * self.d_zeta / (self.omega_ref * dt_s)
    }

    /// Generalised Jacobian for the current branch of every cell.
    fn fill_jacobian(&mut self) {
        let mut v = std::mem::take(&mut self.values);
        self.fill_rigid_jacobian_into(&mut v);
        self.values = v;
        if let Some(cm) = self.compliance {
            let storage = self.jacobian_storage();
            self.add_elastic_jacobian(cm, storage);
        }
    }

    /// The storage term's diagonal coefficient of a cavitated cell's column, over κ·h_T (0
    /// outside a transient; includes the leading BDF coefficient).
    fn jacobian_storage(&self) -> f64 {
        self.transient
            .as_ref()
            .map_or(0.0, |tr| tr.a0() * self.storage_coefficient(tr.dt_s))
    }

    crate::film::wide::avx2_method! {
        /// The Jacobian of a rigid shell (all of it without a compliance: [`Self::fill_jacobian`]
        /// adds the elastic part) written into `v` (the pattern's values), reading the film only.
        pub(super) fn fill_rigid_jacobian_into / fill_rigid_jacobian_into_avx2 => fill_rigid_jacobian_into_body(&self, v: &mut [f64])
    }

    #[inline(always)]
    fn fill_rigid_jacobian_into_body(&self, v: &mut [f64]) {
        let (nz, nc) = (self.nz, self.problem.grid.n_circ);
        let storage = self.jacobian_storage();
        let p = &self.pattern;
        // Every slot belongs to one column (cell) and each column writes all of its slots,
        // zeros included (a zeroing pass first was a fifth of this fill's time).
        let (u, is_supply) = (&self.u[..], &self.is_supply[..]);
        let flow = self.helper_flow();
        let (t_th, t_z, a_th, ht) = (
            &flow.t_th[..],
            &flow.t_z[..],
            &flow.a_th[..],
            &flow.ht_cell[..],
        );
        for j in 0..nc {
            let base = j * (nz + 1);
            for k in 0..nz {
                let c = j * nz + k;
                let (nb, slots) = (&p.neighbours[c], &p.slots[c]);
                let (km, kp) = (nb[KM] != NONE, nb[KP] != NONE);
                if is_supply[c] {
                    v[slots[SELF]] = 1.0;
                    v[slots[JM]] = 0.0;
                    v[slots[JP]] = 0.0;
                    if km {
                        v[slots[KM]] = 0.0;
                    }
                    if kp {
                        v[slots[KP]] = 0.0;
                    }
                    continue;
                }
                if u[c] >= 0.0 {
                    // Pressure column: Poiseuille transmissibilities.
                    let t_jp = t_th[c];
                    let t_jm = t_th[nb[JM]];
                    let t_km = t_z[base + k];
                    let t_kp = t_z[base + k + 1];
                    v[slots[SELF]] = t_jp + t_jm + t_km + t_kp;
                    for (d, t) in [(JM, t_jm), (JP, t_jp), (KM, t_km), (KP, t_kp)] {
                        let r = nb[d];
                        if r != NONE {
                            v[slots[d]] = if is_supply[r] { 0.0 } else { -t };
                        }
                    }
                } else {
                    // Cavitated column: upwind transport (and storage) of the fill fraction.
                    let a = KAPPA * a_th[c];
                    v[slots[SELF]] = a + storage * KAPPA * ht[c];
                    // (`storage` includes the leading BDF coefficient.)
                    v[slots[JP]] = if is_supply[nb[JP]] { 0.0 } else { -a };
                    v[slots[JM]] = 0.0;
                    if km {
                        v[slots[KM]] = 0.0;
                    }
                    if kp {
                        v[slots[KP]] = 0.0;
                    }
                }
            }
        }
    }

    /// Adds the elastic part of the Jacobian (compliance `cm`, m/Pa): every pressurised cell k
    /// moves the gap of its own cell and of its four faces through δ_k = C·p_k(u_k), so column
    /// k gains ∂R_r/∂h_f · ∂h_f/∂δ_k · C · dp_k/du_k for each row r touching a face f of k
    /// (∂h_f/∂δ_k = ½ on interior faces, where δ_f is the mean of the two cells, 1 on the
    /// axial edges), plus the storage term ∂(β a₀ θ h_T)/∂h_c · C · dp/du on the diagonal.
    /// Every touched row is k or one of its neighbours: the pattern does not change.
    fn add_elastic_jacobian(&mut self, cm: f64, storage: f64) {
        let nz = self.nz;
        let pp = |x: f64| x.max(0.0);
        let th = |x: f64| if x < 0.0 { 1.0 + KAPPA * x } else { 1.0 };
        let n = self.u.len();
        for k in 0..n {
            if self.is_supply[k] || self.u[k] <= 0.0 {
                continue;
            }
            let w = cm * self.dp_du(k);
            let p = &self.pattern;
            let nb = p.neighbours[k];
            let slots = p.slots[k];
            let u = &self.u;
            let v = &mut self.values;
            let is_supply = &self.is_supply;
            let mut add = |d: usize, val: f64| {
                let r = nb[d];
                if r != NONE && !is_supply[r] {
                    v[slots[d]] += val;
                }
            };
            let j = k / nz;
            let kk = k % nz;
            // θ-face k → jp (flux stored at index k).
            let d = nb[JP];
            let f = 0.5
                * w
                * (self.flow.dt_th[k] * (pp(u[k]) - pp(u[d])) + self.flow.da_th[k] * th(u[k]));
            add(SELF, f);
            add(JP, -f);
            // θ-face jm → k (flux stored at index jm).
            let m = nb[JM];
            let f = 0.5
                * w
                * (self.flow.dt_th[m] * (pp(u[m]) - pp(u[k])) + self.flow.da_th[m] * th(u[m]));
            add(JM, f);
            add(SELF, -f);
            // Axial faces below (kk) and above (kk + 1).
            let base = j * (nz + 1);
            if kk == 0 {
                add(SELF, w * self.flow.dt_z[base] * pp(u[k]));
            } else {
                let lo = nb[KM];
                let f = 0.5 * w * self.flow.dt_z[base + kk] * (pp(u[lo]) - pp(u[k]));
                add(KM, f);
                add(SELF, -f);
            }
            if kk + 1 == nz {
                add(SELF, w * self.flow.dt_z[base + nz] * pp(u[k]));
            } else {
                let hi = nb[KP];
                let f = 0.5 * w * self.flow.dt_z[base + kk + 1] * (pp(u[k]) - pp(u[hi]));
                add(SELF, f);
                add(KP, -f);
            }
            if storage != 0.0 {
                add(SELF, storage * th(u[k]) * self.flow.dht_cell[k] * w);
            }
        }
    }

    fn factorize(&mut self) -> Result<(), FilmError> {
        let _t = Trace::new("factorize", self.u.len());
        self.lu_is_band = factor(
            self.settings.structured_lu,
            &self.pattern,
            &self.values,
            (&mut self.band, &mut self.lu),
            &mut self.mem,
            &mut self.lu_counts,
        )?;
        self.factored();
        Ok(())
    }

    /// Whether the next [`Self::linear_solve`] with [`SolveAccuracy::Relative`] factors the
    /// Jacobian anew for certain (it neither reuses the factors as they are nor tries the stale
    /// ones first), and a second core of the current rayon pool could work beside it.
    fn factors_beside(&self) -> bool {
        if rayon::current_thread_index().is_none() || rayon::current_num_threads() < 2 {
            return false;
        }
        if self.lu_ready && self.values == self.lu_values {
            return false;
        }
        !(self.lu_ready && self.stale_lu_may_pay(1))
    }

    /// Factors the Jacobian ([`Self::factorize`]) while the other core of the pool writes the
    /// journal state derivatives of the residual into right-hand-side columns
    /// `first..first + ncols` ([`Self::state_derivative_rhs`]): the two only read the film, and
    /// each computes exactly what it computes alone. Only from a rayon worker thread (a join
    /// from outside the pool would block on it): see [`Self::factors_beside`].
    fn factorize_beside_derivatives(
        &mut self,
        first: usize,
        ncols: usize,
    ) -> Result<(), FilmError> {
        let mut rhs = std::mem::take(&mut self.rhs);
        let mut band = std::mem::take(&mut self.band);
        let mut lu = std::mem::replace(&mut self.lu, NumericLu::new());
        let mut mem = std::mem::replace(&mut self.mem, MemBuffer::new(StackReq::EMPTY));
        let mut counts = self.lu_counts;
        // The record of what is factored is written on the helper too (a copy of the 5·n
        // values was a twentieth of the calling core's time, BENCHMARKS.md session 30).
        let mut lu_values = std::mem::take(&mut self.lu_values);
        let mut lu_branch = std::mem::take(&mut self.lu_branch);
        let this = &*self;
        let (factored, ()) = rayon::join(
            || {
                let _t = Trace::new("factorize", this.u.len());
                factor(
                    this.settings.structured_lu,
                    &this.pattern,
                    &this.values,
                    (&mut band, &mut lu),
                    &mut mem,
                    &mut counts,
                )
            },
            || {
                this.state_derivative_into(&mut rhs, first, ncols);
                this.record_factored(&mut lu_values, &mut lu_branch);
            },
        );
        self.rhs = rhs;
        self.band = band;
        self.lu = lu;
        self.mem = mem;
        self.lu_counts = counts;
        self.lu_values = lu_values;
        self.lu_branch = lu_branch;
        match factored {
            Ok(is_band) => self.lu_is_band = is_band,
            Err(e) => {
                // The record already names these values: no factors may be taken for them.
                self.lu_ready = false;
                return Err(e);
            }
        }
        self.factored_recorded();
        Ok(())
    }

    /// The bookkeeping of a fresh factorization of the current values.
    fn factored(&mut self) {
        let mut lu_values = std::mem::take(&mut self.lu_values);
        let mut lu_branch = std::mem::take(&mut self.lu_branch);
        self.record_factored(&mut lu_values, &mut lu_branch);
        self.lu_values = lu_values;
        self.lu_branch = lu_branch;
        self.factored_recorded();
    }

    /// What a factorization of the current values factored: the values and each cell's
    /// branch.
    fn record_factored(&self, lu_values: &mut [f64], lu_branch: &mut [bool]) {
        lu_values.copy_from_slice(&self.values);
        for (b, &u) in lu_branch.iter_mut().zip(&self.u) {
            *b = u >= 0.0;
        }
    }

    /// [`Self::factored`] once [`Self::record_factored`] is written.
    fn factored_recorded(&mut self) {
        self.factorizations += 1;
        self.lu_ready = true;
        self.krylov_estimate = 1.0;
        // Counted on the full grid, so the mirror half takes the same decisions.
        self.flip_limit = MAX_FLIPS_FOR_REUSE.max(self.problem.grid.cells() / 40);
    }

    /// Solves J·x = rhs (first `ncols` columns of `self.rhs`, result in place) with the current
    /// Jacobian values: BiCGSTAB on the stale LU when there is one and it still pays, a fresh
    /// factorization otherwise.
    fn linear_solve(&mut self, ncols: usize, how: SolveAccuracy) -> Result<(), FilmError> {
        let _t = Trace::new("linear_solve", self.u.len());
        let n = self.u.len();
        // The factors belong to exactly these values: a direct solve is exact.
        if self.lu_ready && self.values == self.lu_values {
            self.lu_solve(ncols);
            return Ok(());
        }
        let flips = self.flips_since_factored();
        let step_like = self.step_like();
        let reusable = self.lu_ready && flips <= self.flip_limit_now();
        let rel_tolerance = match how {
            SolveAccuracy::Stale if reusable => {
                // One application of the stale inverse (chord step): enough for Newton
                // iterations on the journal position.
                self.lu_solve(ncols);
                return Ok(());
            }
            SolveAccuracy::Stale => 1e-6,
            SolveAccuracy::Relative(t) => t,
        };
        let refactor_cost = self.refactor_cost(ncols);
        if reusable && self.krylov_cost(ncols) < refactor_cost {
            let a = SparseColMatRef::new(self.pattern.symbolic.as_ref(), &self.values);
            let b = faer::MatRef::from_column_major_slice(&self.rhs[..n * ncols], n, ncols);
            let x = MatMut::from_column_major_slice_mut(&mut self.x[..n * ncols], n, ncols);
            let krylov_max = if step_like {
                STEP_KRYLOV_MAX
            } else {
                KRYLOV_MAX
            };
            let max_its =
                ((refactor_cost / (2.0 * ncols as f64)).ceil() as usize).clamp(1, krylov_max);
            let its = if self.lu_is_band {
                let stack = MemStack::new(&mut self.kmem);
                let precond = BandPrecond(&self.band);
                krylov::preconditioned_solve(a, precond, b, x, rel_tolerance, max_its, stack)
            } else {
                let symbolic = self.pattern.lu_symbolic()?;
                // The general LU as preconditioner: its solves' workspace on first use.
                let req = krylov::scratch(Some(symbolic), a, RHS_COLS);
                if self.kmem.len() < req.size_bytes() {
                    self.kmem = MemBuffer::new(req);
                }
                let stack = MemStack::new(&mut self.kmem);
                let precond = LuPrecond {
                    lu: faer::sparse::linalg::lu::LuRef::new_unchecked(symbolic, &self.lu),
                    symbolic,
                };
                krylov::preconditioned_solve(a, precond, b, x, rel_tolerance, max_its, stack)
            };
            if let Some(its) = its {
                self.krylov_iterations += its;
                self.krylov_estimate = 0.5 * (self.krylov_estimate + its as f64);
                self.rhs[..n * ncols].copy_from_slice(&self.x[..n * ncols]);
                return Ok(());
            }
            // The stale LU could not cope with this many branch changes: do not try it again
            // with as many before the next factorization.
            self.krylov_estimate = max_its as f64 + 1.0;
            self.flip_limit = (flips / 2).max(1);
        }
        self.factorize()?;
        self.lu_solve(ncols);
        Ok(())
    }

    /// Cells whose branch differs from the one the factors were computed on (counted on the
    /// full grid, so that the mirror half takes the same decisions). A stale LU only pays while
    /// few have.
    fn flips_since_factored(&self) -> usize {
        self.lu_branch
            .iter()
            .zip(&self.u)
            .filter(|(b, u)| **b != (**u >= 0.0))
            .count()
            * self.multiplicity()
    }

    /// Bordered time steps (and, when set, every transient solve) keep the stale LU only while
    /// nothing flipped and for one iteration.
    fn step_like(&self) -> bool {
        self.in_step || (self.transient.is_some() && self.settings.strict_lu_reuse_in_transients)
    }

    fn flip_limit_now(&self) -> usize {
        if self.step_like() {
            STEP_MAX_FLIPS
        } else {
            self.flip_limit
        }
    }

    /// Cost model, in triangular-solve units: BiCGSTAB costs two per iteration and column; a
    /// refactorization costs FACTOR_OVER_SOLVE plus one per column.
    fn krylov_cost(&self, ncols: usize) -> f64 {
        2.0 * self.krylov_estimate.max(1.0) * ncols as f64
    }

    fn refactor_cost(&self, ncols: usize) -> f64 {
        let factor_cost = if self.lu_is_band {
            BAND_FACTOR_OVER_SOLVE
        } else {
            FACTOR_OVER_SOLVE
        };
        factor_cost + ncols as f64
    }

    /// Whether [`Self::linear_solve`] of `ncols` columns to a relative tolerance would try the
    /// stale factors (BiCGSTAB) before any refactorization.
    fn stale_lu_may_pay(&self, ncols: usize) -> bool {
        self.flips_since_factored() <= self.flip_limit_now()
            && self.krylov_cost(ncols) < self.refactor_cost(ncols)
    }

    /// Solves J x = b in place for `ncols` right-hand sides stored column-major in `self.rhs`.
    fn lu_solve(&mut self, ncols: usize) {
        let _t = Trace::new("lu_solve", self.u.len());
        let n = self.u.len();
        if self.lu_is_band {
            self.band.solve_many(&mut self.rhs[..n * ncols], ncols);
            return;
        }
        let rhs = MatMut::from_column_major_slice_mut(&mut self.rhs[..n * ncols], n, ncols);
        let lu = faer::sparse::linalg::lu::LuRef::new_unchecked(
            self.pattern.lu_symbolic_analysed(),
            &self.lu,
        );
        lu.solve_in_place_with_conj(Conj::No, rhs, Par::Seq, MemStack::new(&mut self.mem));
    }

    /// Newton iteration in the current frame.
    fn solve_in_frame(&mut self, st: &JournalState) -> Result<FilmSolution, FilmError> {
        self.leave_mirror_if_needed(st);
        self.update_geometry(st)?;
        let n = self.u.len();
        if !self.has_warm_start && !self.cold_start_from_coarse(st) {
            self.u.iter_mut().for_each(|x| *x = 0.0);
        }
        if self.has_warm_start {
            self.start_film(st);
        }
        self.impose_supply();
        if self.compliance.is_some() {
            // The gap depends on the starting pressure.
            self.update_geometry(st)?;
        }
        let tol = self.settings.tolerance;
        let mut iterations = 0;
        let mut rel;
        self.factorizations = 0;
        self.krylov_iterations = 0;
        loop {
            let (rmax, scale) = self.residual();
            rel = rmax / scale;
            if rel <= tol {
                break;
            }
            if iterations >= self.settings.max_iterations || !rel.is_finite() {
                self.tangent_state = None;
                // In a transient, restart from the last accepted step rather than cold.
                match &self.transient {
                    Some(tr) => self.u.copy_from_slice(&tr.u_accepted),
                    None => self.has_warm_start = false,
                }
                return Err(FilmError::NotConverged {
                    iterations,
                    residual: rel,
                });
            }
            self.fill_jacobian();
            iterations += 1;
            for c in 0..n {
                self.rhs[c] = -self.res[c];
            }
            // Inexact Newton: the linear tolerance asks for a tenth of the remaining way to the
            // nonlinear tolerance (the problem is piecewise linear, so once the cavitation set
            // is right the residual falls by about this factor per step).
            let lin_tol = (0.1 * tol / rel).clamp(1e-10, 1e-2);
            self.linear_solve(1, SolveAccuracy::Relative(lin_tol))?;
            if std::env::var_os("LUBEOPT_TRACE").is_some() {
                eprintln!(
                    "it {iterations} rel {rel:e} fact {} kry {}",
                    self.factorizations, self.krylov_iterations
                );
            }
            if self.compliance.is_some() {
                self.elastic_line_search(st)?;
            } else {
                for c in 0..n {
                    self.u[c] += self.rhs[c];
                }
            }
        }
        self.has_warm_start = true;
        let mut sol = self.outputs(st, iterations, rel)?;
        self.record_mass(&mut sol, st);
        if self.settings.sensitivities != SensitivityMode::Off {
            self.fill_jacobian();
            sol.sensitivities = Some(self.sensitivities(st)?);
        } else {
            self.tangent_state = None;
        }
        sol.factorizations = self.factorizations;
        sol.krylov_iterations = self.krylov_iterations;
        Ok(sol)
    }

    /// Elastic shell: applies the Newton update in `self.rhs` with backtracking on ‖R‖₂.
    ///
    /// Why: with δ = C·p the residual is no longer piecewise linear in u. From a poor start
    /// (e.g. the unloaded film, where dp/du = 0 and the first step is the rigid one) a full
    /// step can predict rigid-film pressures whose deflection opens the gap by many microns,
    /// and the undamped iteration then cycles. Halving the step until the residual falls
    /// (Armijo, factor 1 − 10⁻⁴λ) restores convergence; near the solution the full step is
    /// accepted and the convergence is quadratic. Leaves the geometry and residual current.
    fn elastic_line_search(&mut self, st: &JournalState) -> Result<(), FilmError> {
        let n = self.u.len();
        let norm2 = |r: &[f64], sup: &[bool]| -> f64 {
            r.iter()
                .zip(sup)
                .filter(|(_, s)| !**s)
                .map(|(x, _)| x * x)
                .sum::<f64>()
                .sqrt()
        };
        let r0 = norm2(&self.res, &self.is_supply);
        let u0 = self.u.clone();
        let mut lambda = 1.0;
        loop {
            for ((u, u0), du) in self.u.iter_mut().zip(&u0).zip(&self.rhs[..n]) {
                *u = u0 + lambda * du;
            }
            self.update_geometry(st)?;
            self.residual();
            let r = norm2(&self.res, &self.is_supply);
            // Smallest step 1/64: beyond, the direction is no use and the next Jacobian (at
            // the new point) is the better bet.
            if (r.is_finite() && r <= (1.0 - 1e-4 * lambda) * r0) || lambda <= 1.0 / 64.0 {
                if tracing() {
                    eprintln!("elastic line search: step {lambda}, |R| {r0:e} -> {r:e}");
                }
                return Ok(());
            }
            lambda *= 0.5;
        }
    }

    /// Cold start: solve the same film on a grid with half the cells each way (recursively)
    /// and interpolate its universal variable. A coarse Newton iteration costs a fraction of
    /// a fine one, and the fine iteration then starts with nearly the right cavitation set.
    /// Returns false when the grid is too coarse to halve or the coarse solve fails.
    fn cold_start_from_coarse(&mut self, st: &JournalState) -> bool {
        let Some(coarse) = self.coarse_solver() else {
            return false;
        };
        coarse.reset();
        if coarse.solve_in_frame(st).is_err() {
            return false;
        }
        self.prolongate_from_coarse();
        true
    }

    /// The coarser companion film (half the cells each way), built on first use; `None` when
    /// the grid is too coarse to halve (below 6 × 48 cells after halving).
    pub(crate) fn coarse_solver(&mut self) -> Option<&mut FilmSolver> {
        if self.coarse.is_none() {
            // A warm start only: a deformation field, if any, is left out.
            self.coarse = Some(Box::new(self.half_grid_workspace()?));
        }
        self.coarse.as_deref_mut()
    }

    /// A new workspace for the same film on half the cells each way (same settings, no fields
    /// kept), for start-up cycles that only need to bring a transient near its periodic
    /// state; `None` when the grid is too coarse to halve (below 6 × 48 cells after halving)
    /// or a prescribed deformation field ([`FilmSolver::set_deformation`]) belongs to this
    /// grid.
    pub fn half_grid_copy(&self) -> Option<FilmSolver> {
        if self.deformation.is_some() {
            return None;
        }
        self.half_grid_workspace()
    }

    fn half_grid_workspace(&self) -> Option<FilmSolver> {
        let g = self.problem.grid;
        let (nz, nc) = (g.n_axial, g.n_circ);
        if nz % 2 != 0 || nc % 2 != 0 || nz / 2 < 6 || nc / 2 < 48 {
            return None;
        }
        let mut p = self.problem.clone();
        p.grid = Grid {
            n_axial: nz / 2,
            n_circ: nc / 2,
        };
        let settings = FilmSettings {
            keep_fields: false,
            ..self.settings
        };
        FilmSolver::with_problem(p, settings).ok()
    }

    /// Interpolates the coarse companion's universal variable onto this grid (linear in θ,
    /// piecewise constant across the width) and marks it as the warm start.
    pub(crate) fn prolongate_from_coarse(&mut self) {
        let Some(coarse) = self.coarse.take() else {
            return;
        };
        self.prolongate(&coarse);
        self.coarse = Some(coarse);
    }

    /// Interpolates the universal variable of `coarse` (a film on half the cells each way)
    /// onto this grid and marks it as the warm start.
    fn prolongate(&mut self, coarse: &FilmSolver) {
        let (nz, nc) = (self.nz, self.problem.grid.n_circ);
        let (nzc, ncc) = (coarse.nz, nc / 2);
        let uc = &coarse.u;
        for j in 0..nc {
            let jc = j / 2;
            let jn = (jc + 1) % ncc;
            for k in 0..nz {
                // Full-grid rows k (this grid's lower half when mirrored) and k/2 (coarse).
                let kc = coarse.work_axial(k / 2);
                let a = uc[jc * nzc + kc];
                self.u[j * nz + k] = if j % 2 == 0 {
                    a
                } else {
                    0.5 * (a + uc[jn * nzc + kc])
                };
            }
        }
        self.has_warm_start = true;
    }

    /// Stores θ·h_T of this solve (for accepting it as a time level) and reports the stored
    /// volume outside the feed and, in a transient, its rate of change.
    fn record_mass(&mut self, sol: &mut FilmSolution, st: &JournalState) {
        self.last_state = *st;
        let g = self.problem.geometry;
        let da = self.cell_area_m2();
        let mut vol = 0.0;
        for c in 0..self.u.len() {
            let theta = if self.u[c] < 0.0 {
                1.0 + KAPPA * self.u[c]
            } else {
                1.0
            };
            self.last_mass[c] = theta * self.flow.ht_cell[c];
            if !self.is_supply[c] {
                vol += self.last_mass[c] * g.clearance_m * da;
            }
        }
        self.last_volume_m3 = vol;
        sol.stored_volume_m3 = vol;
        if let Some(tr) = &self.transient {
            sol.storage_rate_m3_s = tr.rate(vol);
        }
    }

    /// Pressure (Pa) from the universal variable of cell c.
    fn pressure_of(&self, c: usize) -> f64 {
        let q = self.u[c].max(0.0) * self.p_ref;
        self.reduced.pressure(q)
    }

    /// dp/du of a cell (u = q/p_ref): p_ref·η(p)/η(0); 0 where the film is cavitated or fed.
    pub(crate) fn dp_du(&self, c: usize) -> f64 {
        if self.u[c] > 0.0 && !self.is_supply[c] {
            let q = self.u[c] * self.p_ref;
            self.p_ref * self.reduced.factor(q)
        } else {
            0.0
        }
    }

    fn outputs(
        &self,
        st: &JournalState,
        iterations: usize,
        residual: f64,
    ) -> Result<FilmSolution, FilmError> {
        self.outputs_to(
            st,
            iterations,
            residual,
            self.settings.friction_and_flows,
            None,
        )
    }

    /// Fills in what a solve with [`FilmSettings::friction_and_flows`] off left out (friction,
    /// flows, fields), at the state of the last solve; `lean` is that solve's solution, whose
    /// iteration counts, stored oil and sensitivities are kept. The same numbers as a solve
    /// with the setting on.
    pub fn complete_outputs(&self, lean: FilmSolution) -> Result<FilmSolution, FilmError> {
        let mut full =
            self.outputs_to(&self.last_state, lean.iterations, lean.residual, true, None)?;
        full.stored_volume_m3 = lean.stored_volume_m3;
        full.storage_rate_m3_s = lean.storage_rate_m3_s;
        full.factorizations = lean.factorizations;
        full.krylov_iterations = lean.krylov_iterations;
        full.frame_rotation_rad = lean.frame_rotation_rad;
        full.sensitivities = lean.sensitivities;
        Ok(full)
    }

    /// The solution's outputs at the current film; friction, flows and fields when `full`;
    /// from the cells' `pressures` (Pa, [`Self::pressure_of`] of each) when the caller has
    /// them.
    pub(super) fn outputs_to(
        &self,
        st: &JournalState,
        iterations: usize,
        residual: f64,
        full: bool,
        pressures: Option<&[f64]>,
    ) -> Result<FilmSolution, FilmError> {
        let _t = Trace::new("outputs", self.u.len());
        let prob = &self.problem;
        let g = prob.geometry;
        let n = self.u.len();
        let alpha = prob.viscosity.alpha_per_pa;
        let qmax = self.u.iter().cloned().fold(0.0f64, f64::max) * self.p_ref;
        // Only the pure Barus law (no limit) has a largest reduced pressure, 1/α.
        if prob.viscosity.barus_limit_pa.is_infinite() && alpha * qmax >= 1.0 - 1e-12 {
            return Err(FilmError::PiezoviscousDivergence {
                alpha_q: alpha * qmax,
            });
        }
        let computed: Vec<f64>;
        let p = match pressures {
            Some(p) => p,
            None => {
                computed = (0..n).map(|c| self.pressure_of(c)).collect();
                &computed
            }
        };
        let mut sol = FilmSolution {
            iterations,
            residual,
            h_min_m: f64::INFINITY,
            ..Default::default()
        };
        // Three independent reads of the film, on the pool's two cores when there are two
        // (each sums its cells in the same order as one loop over them would).
        let (cells, (friction, flows)) = beside(
            || self.output_loads(st, p, &mut sol),
            || {
                if full {
                    (Some(self.output_friction(p)), Some(self.output_flows()))
                } else {
                    (None, None)
                }
            },
        );
        let (thinnest, contact_area, cav_cells, fill) = cells;
        let thinnest = self.refine_minimum_in_z(st, thinnest);
        (sol.h_min_m, sol.h_min_theta_rad) = self.refine_minimum_in_theta(st, thinnest);
        sol.h_min_z_m = thinnest.2;
        sol.force_n = [
            sol.hydro_force_n[0] + sol.asperity_force_n[0],
            sol.hydro_force_n[1] + sol.asperity_force_n[1],
        ];
        if self.mirror_face {
            // z is odd and the pressures even about the mid-plane: the moments vanish.
            sol.moment_nm = [0.0, 0.0];
        }
        let omega = prob.speed_rad_s;
        let [f_film, f_full, f_asp] = friction.unwrap_or([0.0; 3]);
        sol.hydraulic_torque_nm = f_film * g.radius_m;
        sol.hydraulic_torque_full_film_nm = f_full * g.radius_m;
        sol.asperity_torque_nm = f_asp * g.radius_m;
        sol.hydraulic_power_w = sol.hydraulic_torque_nm * omega;
        sol.asperity_power_w = sol.asperity_torque_nm * omega;
        sol.contact_ratio = contact_area / n as f64;
        sol.cavitated_fraction = cav_cells as f64 / n as f64;
        let Some([edge, supply_net, feed_in]) = flows else {
            return Ok(sol);
        };
        // On the mirror half every flow has its mirror image (the closed mid-plane face
        // carries none): count it twice.
        let q_scale = self.q_ref * self.multiplicity() as f64;
        sol.edge_flow_m3_s = edge * q_scale;
        sol.supply_flow_m3_s = supply_net * q_scale;
        sol.feed_inflow_m3_s = feed_in * q_scale;
        if let Some(fill) = fill {
            sol.pressure_pa = self.to_full_layout(p);
            sol.fill = self.to_full_layout(&fill);
            sol.film_m = self.to_full_layout(&self.flow.h_cell);
        }
        Ok(sol)
    }

    /// The outputs' loads and extremes at pressures `p`: film and asperity forces and moments,
    /// p_max, the largest asperity pressure into `sol`; returns the thinnest film's column,
    /// row and axial position among the cell centres and the edges, the cells' worth of film
    /// area where asperities touch, the cavitated cells and, when the settings keep fields,
    /// the fill field.
    fn output_loads(
        &self,
        st: &JournalState,
        p: &[f64],
        sol: &mut FilmSolution,
    ) -> ((usize, usize, f64), f64, usize, Option<Vec<f64>>) {
        let (nz, nc) = (self.nz, self.problem.grid.n_circ);
        let da = self.cell_area_m2();
        let sigma = self.surface.sigma_m();
        let mut contact_area = 0.0;
        let mut thinnest = (0, 0, 0.0);
        let mut cav_cells = 0usize;
        let mut fill = self.settings.keep_fields.then(|| vec![1.0; nz * nc]);
        for j in 0..nc {
            let (cc, sc) = (self.cos_c[j], self.sin_c[j]);
            for k in 0..nz {
                let c = j * nz + k;
                let z = self.z_c[k];
                let h = self.flow.h_cell[c];
                let theta = if self.u[c] < 0.0 {
                    1.0 + KAPPA * self.u[c]
                } else {
                    1.0
                };
                if let Some(f) = fill.as_mut() {
                    f[c] = theta;
                }
                if theta < 1.0 {
                    cav_cells += 1;
                }
                let pc = p[c];
                sol.hydro_force_n[0] += pc * cc * da;
                sol.hydro_force_n[1] += pc * sc * da;
                let asp = if self.asperity_zero {
                    CellAsperity::default()
                } else {
                    self.asperity[c]
                };
                let pa = asp.p0;
                sol.asperity_force_n[0] += pa * cc * da;
                sol.asperity_force_n[1] += pa * sc * da;
                sol.moment_nm[0] += (z * (pc + pa) + asp.p1) * cc * da;
                sol.moment_nm[1] += (z * (pc + pa) + asp.p1) * sc * da;
                contact_area += self.contact_fraction(st, j, k, sigma);
                sol.p_asperity_max_pa = sol.p_asperity_max_pa.max(pa);
                if pc > sol.p_max_pa {
                    sol.p_max_pa = pc;
                }
                if h < sol.h_min_m {
                    sol.h_min_m = h;
                    thinnest = (j, k, z);
                }
                // The bearing's edges: a tilted journal's film is thinnest there, half a cell
                // beyond the edge cells' centres.
                if let Some(ze) = self.edge_of_row(k) {
                    let he = self.surface_gap(st, j, k, ze);
                    if he < sol.h_min_m {
                        sol.h_min_m = he;
                        thinnest = (j, k, ze);
                    }
                }
            }
        }
        (thinnest, contact_area, cav_cells, fill)
    }

    crate::film::wide::avx2_method! {
        /// The friction forces on the journal at pressures `p` (N): [in the film (the cavitated
        /// cells' Couette shear by their fill), over the full film, of the asperities].
        fn output_friction / output_friction_avx2 => output_friction_body(&self, p: &[f64]) -> [f64; 3]
    }

    #[inline(always)]
    fn output_friction_body(&self, p: &[f64]) -> [f64; 3] {
        // (Beside the loads, on the pool's other core: its own copy.)
        let flow = self.helper_flow();
        let prob = &self.problem;
        let g = prob.geometry;
        let (nz, nc) = (self.nz, prob.grid.n_circ);
        let da = self.cell_area_m2();
        let u_surf = prob.speed_rad_s * g.radius_m;
        let mut f_full = 0.0;
        let mut f_film = 0.0;
        let mut f_asp = 0.0;
        let (mut cf_h, mut cf) = (f64::NAN, super::coefficients::Coeffs::default());
        for j in 0..nc {
            let jp = (j + 1) % nc;
            let jm = (j + nc - 1) % nc;
            for k in 0..nz {
                let c = j * nz + k;
                let h = flow.h_cell[c];
                let theta = if self.u[c] < 0.0 {
                    1.0 + KAPPA * self.u[c]
                } else {
                    1.0
                };
                let pa = if self.asperity_zero {
                    0.0
                } else {
                    self.asperity[c].p0
                };
                // Shear stress on the journal (paper eq. 24). The table's lookup once per gap
                // (an aligned journal's column of cells shares one).
                if h.to_bits() != cf_h.to_bits() {
                    cf = self.coefficients.eval(h);
                    cf_h = h;
                }
                let eta_p = prob.viscosity.eta0_pas * prob.viscosity.pressure_factor(p[c]);
                let tau_c = eta_p * u_surf * cf.shear;
                let dpdx = (p[jp * nz + k] - p[jm * nz + k]) / (2.0 * g.radius_m * self.d_theta);
                let tau_p = cf.phi_fp * 0.5 * h.max(0.0) * dpdx;
                f_full += (tau_c + tau_p) * da;
                f_film += (theta * tau_c + tau_p) * da;
                f_asp += prob.contact.mu_boundary * pa * da;
            }
        }
        [f_film, f_full, f_asp]
    }

    /// The film's flows (dimensionless fluxes): [out at both edges, net out of the supply
    /// cells, into the film from the supply].
    fn output_flows(&self) -> [f64; 3] {
        // (Beside the loads, on the pool's other core: its own copy.)
        let flow = self.helper_flow();
        let (nz, nc) = (self.nz, self.problem.grid.n_circ);
        let pp = |x: f64| x.max(0.0);
        let th = |x: f64| if x < 0.0 { 1.0 + KAPPA * x } else { 1.0 };
        let u = &self.u;
        let mut edge = 0.0;
        let mut supply_net = 0.0;
        let mut feed_in = 0.0;
        for j in 0..nc {
            let jp = (j + 1) % nc;
            let base = j * (nz + 1);
            let c0 = j * nz;
            let lo = flow.t_z[base] * pp(u[c0]);
            let hi = flow.t_z[base + nz] * pp(u[c0 + nz - 1]);
            edge += lo + hi;
            if self.is_supply[c0] {
                supply_net += lo;
            }
            if self.is_supply[c0 + nz - 1] {
                supply_net += hi;
            }
            // Only faces of a feed cell carry supply flow: the others' fluxes are not formed
            // (they were nearly all of this pass; the sums are the same, term for term).
            if !self.supply_faces[j] {
                continue;
            }
            for k in 0..nz {
                let c = j * nz + k;
                let d = jp * nz + k;
                let (sc, sd) = (self.is_supply[c], self.is_supply[d]);
                if sc || sd {
                    let flux = flow.t_th[c] * (pp(u[c]) - pp(u[d])) + flow.a_th[c] * th(u[c]);
                    if sc {
                        supply_net += flux;
                        if !sd {
                            feed_in += flux;
                        }
                    }
                    if sd {
                        supply_net -= flux;
                    }
                }
                if k + 1 < nz && (sc || self.is_supply[c + 1]) {
                    let fz = flow.t_z[base + k + 1] * (pp(u[c]) - pp(u[c + 1]));
                    if sc {
                        supply_net += fz;
                    }
                    if self.is_supply[c + 1] {
                        supply_net -= fz;
                    }
                }
            }
        }
        [edge, supply_net, feed_in]
    }

    /// Force/moment sensitivities from the factorization at the converged cavitation set:
    /// du/ds = −J⁻¹ ∂R/∂s (∂R/∂s assembled analytically at fixed u), then the chain rule.
    fn sensitivities(&mut self, _st: &JournalState) -> Result<Sensitivities, FilmError> {
        let _t = Trace::new("sensitivities", self.u.len());
        let (nz, nc) = (self.nz, self.problem.grid.n_circ);
        let n = nz * nc;
        let ncols = if self.settings.tilt_sensitivities {
            4
        } else {
            2
        };
        self.state_derivative_rhs(0, ncols);
        // 1e-9 relative: the derivatives feed Newton iterations on positions, which need them
        // to a few digits only, but they are also compared with finite differences.
        let how = match self.settings.sensitivities {
            SensitivityMode::Approximate => SolveAccuracy::Stale,
            _ => SolveAccuracy::Relative(1e-9),
        };
        if self.mirror_face && ncols == 4 {
            // Tilt columns: their right-hand sides are odd about the mid-plane, so are their
            // solutions, and those solve the odd restriction of the Jacobian (`odd_solve`).
            self.linear_solve(2, how)?;
            self.odd_solve(2 * n, 2)?;
        } else {
            self.linear_solve(ncols, how)?;
        }
        if self.fe.is_some() {
            self.fe_sensitivities(ncols)?;
        }
        self.tangent[..ncols * n].copy_from_slice(&self.rhs[..ncols * n]);
        self.tangent_cols = ncols;
        self.tangent_state = Some(*_st);
        let da = self.cell_area_m2();
        let mut jac = [[0.0; 4]; 4];
        let mut k_asp = asperity::StiffnessSum::default();
        for j in 0..nc {
            let (cc, sc) = (self.cos_c[j], self.sin_c[j]);
            for k in 0..nz {
                let c = j * nz + k;
                let z = self.z_c[k];
                let dp_du = self.dp_du(c);
                let asp = &self.asperity[c];
                let rows = [cc, sc, z * cc, z * sc];
                // Elastic shell: the cell gap also moves with its pressure, dh_c = C·dp_c, so
                // the asperity load changes by its gap response·C·dp/du·du/ds as well.
                let mut via_u = asp.gap_response((cc, sc), z);
                for (v, r) in via_u.iter_mut().zip(rows) {
                    *v = dp_du * (r + *v * self.compliance.unwrap_or(0.0));
                }
                k_asp.add(asp, (cc, sc), z, da);
                for (row, v) in jac.iter_mut().zip(via_u) {
                    for (s, x) in row.iter_mut().enumerate().take(ncols) {
                        *x += v * self.rhs[s * n + c] * da;
                    }
                }
            }
        }
        for (row, asp) in jac.iter_mut().zip(k_asp.matrix()) {
            for (x, a) in row.iter_mut().zip(asp).take(ncols) {
                *x += a;
            }
        }
        if self.mirror_face {
            // The position responses are even, the tilt ones odd, z is odd: the moments'
            // position derivatives and the forces' tilt derivatives vanish over the full width
            // (the sums above over the lower half alone do not).
            for r in 0..2 {
                jac[r][2] = 0.0;
                jac[r][3] = 0.0;
                jac[2 + r][0] = 0.0;
                jac[2 + r][1] = 0.0;
            }
        }
        Ok(Sensitivities { jacobian: jac })
    }

    /// With an FE compliance: corrects the state responses du/ds in `rhs[..ncols·n]` (those of
    /// the film with the local compliance only) for the non-local gap field, which moves with
    /// the pressure too: du/ds = x₀ − J⁻¹·(∂R/∂h)·N·(dp/du)·du/ds, N = C_FE − c_local, solved
    /// as a fixed point with Aitken's relaxation, like the field itself in
    /// [`FilmSolver::solve`], to 1e-4 of the largest response (the position Newton iterations
    /// need a few digits). Without it the callers'
    /// position Newton iterations see a housing as stiff as its local part and crawl.
    fn fe_sensitivities(&mut self, ncols: usize) -> Result<(), FilmError> {
        let n = self.u.len();
        let x0 = self.rhs[..ncols * n].to_vec();
        let mut x = x0.clone();
        let mut g = vec![0.0; ncols * n];
        let (mut pc, mut dc) = (vec![0.0; n], vec![0.0; n]);
        let mut r = vec![0.0; ncols * n];
        let mut aitken = Aitken::default();
        for it in 0..FE_MAX_ITERATIONS {
            let Some(fe) = &self.fe else {
                return Ok(());
            };
            for col in 0..ncols {
                for c in 0..n {
                    pc[c] = self.dp_du(c) * x[col * n + c];
                }
                fe.op.apply(&pc, &mut dc);
                for c in 0..n {
                    g[col * n + c] = dc[c] - fe.local_m_per_pa * pc[c];
                }
            }
            self.gap_derivative_rhs(&g, 0, ncols);
            self.linear_solve(ncols, SolveAccuracy::Stale)?;
            let mut rmax = 0.0f64;
            let mut xmax = 0.0f64;
            for i in 0..ncols * n {
                r[i] = x0[i] + self.rhs[i] - x[i];
                rmax = rmax.max(r[i].abs());
                xmax = xmax.max(x[i].abs());
            }
            if tracing() {
                eprintln!("fe sensitivities {it}: |dx|/|x| {:.3e}", rmax / xmax);
            }
            if rmax <= 1e-4 * xmax {
                // dδ_nl/ds of the converged responses, for the predictor.
                self.nl_tangent[..ncols * n].copy_from_slice(&g);
                break;
            }
            let omega = aitken.relaxation(&r);
            for (xi, ri) in x.iter_mut().zip(&r) {
                *xi += omega * ri;
            }
        }
        self.rhs[..ncols * n].copy_from_slice(&x);
        Ok(())
    }

    /// Mirror half: solves the odd (antisymmetric) restriction of the current Jacobian for
    /// `ncols` right-hand sides at `self.rhs[offset..]`, in place, with a fresh factorization.
    ///
    /// For an odd perturbation x (x_{k'} = −x_k, k' the mirror row of k) the mid-plane face
    /// flux t_mid·(x_k − x_{k'}) of a pressurised cell in the last row is 2·t_mid·x_k, where
    /// the even system has 0 (the elastic face terms there vanish at a symmetric state, since
    /// they carry p_k − p_{k'}): the odd matrix is the even one plus 2·t_mid on those diagonals.
    fn odd_solve(&mut self, offset: usize, ncols: usize) -> Result<(), FilmError> {
        let _t = Trace::new("odd_solve", self.u.len());
        let (nz, nc) = (self.nz, self.problem.grid.n_circ);
        let n = nz * nc;
        self.values_odd.clear();
        self.values_odd.extend_from_slice(&self.values);
        for j in 0..nc {
            let c = j * nz + nz - 1;
            if !self.is_supply[c] && self.u[c] >= 0.0 {
                self.values_odd[self.pattern.slots[c][SELF]] += 2.0 * self.t_mid[j];
            }
        }
        self.lu_odd_is_band = factor(
            self.settings.structured_lu,
            &self.pattern,
            &self.values_odd,
            (&mut self.band_odd, &mut self.lu_odd),
            &mut self.mem,
            &mut self.lu_counts,
        )?;
        self.factorizations += 1;
        if self.lu_odd_is_band {
            self.band_odd
                .solve_many(&mut self.rhs[offset..offset + n * ncols], ncols);
            return Ok(());
        }
        let rhs = MatMut::from_column_major_slice_mut(
            &mut self.rhs[offset..offset + n * ncols],
            n,
            ncols,
        );
        let lu = faer::sparse::linalg::lu::LuRef::new_unchecked(
            self.pattern.lu_symbolic_analysed(),
            &self.lu_odd,
        );
        lu.solve_in_place_with_conj(Conj::No, rhs, Par::Seq, MemStack::new(&mut self.mem));
        Ok(())
    }

    /// Writes −∂R/∂s (the flux residual's derivative at fixed u) for the first `ncols` journal
    /// state components s = (ex, ey, γx, γy) into right-hand-side columns `first..first+ncols`.
    fn state_derivative_rhs(&mut self, first: usize, ncols: usize) {
        let mut rhs = std::mem::take(&mut self.rhs);
        self.state_derivative_into(&mut rhs, first, ncols);
        self.rhs = rhs;
    }

    crate::film::wide::avx2_method! {
        /// [`Self::state_derivative_rhs`] into `rhs` (the workspace's layout), reading the film
        /// only: it can run beside a factorization ([`Self::factorize_beside_derivatives`]).
        fn state_derivative_into / state_derivative_into_avx2 => state_derivative_into_body(&self, rhs: &mut [f64], first: usize, ncols: usize)
    }

    #[inline(always)]
    fn state_derivative_into_body(&self, rhs: &mut [f64], first: usize, ncols: usize) {
        // dh/ds at a point (cos, sin, z) for s = ex, ey, γx, γy.
        let dh = |cs: f64, sn: f64, z: f64, s: usize| [-cs, -sn, -z * cs, -z * sn][s];
        let dh_th = |j: usize, k: usize, s: usize| dh(self.cos_f[j], self.sin_f[j], self.z_c[k], s);
        let dh_z =
            |j: usize, kf: usize, s: usize| dh(self.cos_c[j], self.sin_c[j], self.z_f[kf], s);
        let dh_cell =
            |j: usize, k: usize, s: usize| dh(self.cos_c[j], self.sin_c[j], self.z_c[k], s);
        // The column counts the steps use (2 aligned, 4 tilted) a column of cells at a time.
        match ncols {
            2 => self.state_derivative_columns::<2>(rhs, first),
            4 => self.state_derivative_columns::<4>(rhs, first),
            _ => self.derivative_rhs::<0>(rhs, first, ncols, dh_th, dh_z, dh_cell),
        }
    }

    /// [`Self::state_derivative_into`] for the first `NC` state components, to the bit what
    /// [`Self::derivative_rhs`] writes (each entry's terms in its order: the θ-face upstream,
    /// the cell's own, its axial faces, the storage term; the first column's upstream face
    /// last but for the storage term), a column of cells at a time: the general loop's index
    /// arithmetic and scattered stores took about as long as a factorization's elimination
    /// on the main job's small grids (perf, BENCHMARKS.md session 30).
    #[inline(always)]
    fn state_derivative_columns<const NC: usize>(&self, rhs: &mut [f64], first: usize) {
        let (nz, nc) = (self.nz, self.problem.grid.n_circ);
        let n = nz * nc;
        let pp = |x: f64| x.max(0.0);
        let th = |x: f64| if x < 0.0 { 1.0 + KAPPA * x } else { 1.0 };
        let dh = gap_derivative::<NC>;
        let storage = self.transient.as_ref().map(|tr| {
            let beta = self.storage_coefficient(tr.dt_s);
            beta * tr.a0()
        });
        let u = &self.u;
        let flow = self.helper_flow();
        let out = &mut rhs[first * n..(first + NC) * n];
        // The θ-faces' terms of the column before (after the loop: of the last column, which
        // the first column's cells receive last), and the axial faces' of this one.
        let mut before = vec![[0.0; NC]; nz];
        let mut axial = vec![[0.0; NC]; nz + 1];
        let mut face = vec![[0.0; NC]; nz];
        for j in 0..nc {
            let jp = if j + 1 == nc { 0 } else { j + 1 };
            let (uc, ud) = (&u[j * nz..(j + 1) * nz], &u[jp * nz..(jp + 1) * nz]);
            let (dtt, dat) = (
                &flow.dt_th[j * nz..(j + 1) * nz],
                &flow.da_th[j * nz..(j + 1) * nz],
            );
            let dtz = &flow.dt_z[j * (nz + 1)..(j + 1) * (nz + 1)];
            let (cf, sf, cc, sc) = (self.cos_f[j], self.sin_f[j], self.cos_c[j], self.sin_c[j]);
            for k in 0..nz {
                let dflux = dtt[k] * (pp(uc[k]) - pp(ud[k])) + dat[k] * th(uc[k]);
                let g = dh(cf, sf, self.z_c[k]);
                face[k] = std::array::from_fn(|s| dflux * g[s]);
            }
            for (kf, a) in axial.iter_mut().enumerate() {
                let dflux = if kf == 0 {
                    dtz[0] * pp(uc[0])
                } else if kf == nz {
                    dtz[nz] * pp(uc[nz - 1])
                } else {
                    dtz[kf] * (pp(uc[kf - 1]) - pp(uc[kf]))
                };
                let g = dh(cc, sc, self.z_f[kf]);
                *a = std::array::from_fn(|s| dflux * g[s]);
            }
            for k in 0..nz {
                let c = j * nz + k;
                // The storage term's factor and the cell's dh/ds (last in every entry but the
                // first column's, which receive the last column's θ-faces before it).
                let (dm, g) = self.derivative_storage::<NC>(c, k, j, (storage, &flow.dht_cell));
                let feed = self.is_supply[c];
                for s in 0..NC {
                    let mut r = 0.0;
                    if j > 0 {
                        r += before[k][s];
                    }
                    r -= face[k][s];
                    if k == 0 {
                        r -= axial[0][s];
                    } else {
                        r += axial[k][s];
                    }
                    r -= axial[k + 1][s];
                    if j > 0 {
                        if storage.is_some() {
                            r -= dm * g[s];
                        }
                        if feed {
                            r = 0.0;
                        }
                    }
                    out[s * n + c] = r;
                }
            }
            std::mem::swap(&mut before, &mut face);
        }
        for (k, last) in before.iter().enumerate() {
            let (dm, g) = self.derivative_storage::<NC>(k, k, 0, (storage, &flow.dht_cell));
            for (s, v) in last.iter().enumerate() {
                let mut r = out[s * n + k] + v;
                if storage.is_some() {
                    r -= dm * g[s];
                }
                out[s * n + k] = if self.is_supply[k] { 0.0 } else { r };
            }
        }
    }

    /// The storage term's factor of cell c (row k, column j) in [`Self::derivative_rhs`]
    /// (zero outside a transient) and the cell's dh/ds.
    #[inline(always)]
    fn derivative_storage<const NC: usize>(
        &self,
        c: usize,
        k: usize,
        j: usize,
        (storage, dht_cell): (Option<f64>, &[f64]),
    ) -> (f64, [f64; NC]) {
        let th = |x: f64| if x < 0.0 { 1.0 + KAPPA * x } else { 1.0 };
        let dm = storage.map_or(0.0, |beta_a0| beta_a0 * th(self.u[c]) * dht_cell[c]);
        (
            dm,
            gap_derivative::<NC>(self.cos_c[j], self.sin_c[j], self.z_c[k]),
        )
    }

    /// Writes −(∂R/∂h)·g for `ncols` gap fields g (m per cell, column-major in `g`) into
    /// right-hand-side columns `first..`: faces take the mean of their two cells' gaps (the
    /// edges their cell's), as `update_geometry` interpolates δ. Full grid only.
    fn gap_derivative_rhs(&mut self, g: &[f64], first: usize, ncols: usize) {
        let (nz, nc) = (self.nz, self.problem.grid.n_circ);
        let n = nz * nc;
        let mut rhs = std::mem::take(&mut self.rhs);
        self.derivative_rhs::<0>(
            &mut rhs,
            first,
            ncols,
            |j, k, s| 0.5 * (g[s * n + j * nz + k] + g[s * n + ((j + 1) % nc) * nz + k]),
            |j, kf, s| {
                let col = s * n + j * nz;
                if kf == 0 {
                    g[col]
                } else if kf == nz {
                    g[col + nz - 1]
                } else {
                    0.5 * (g[col + kf - 1] + g[col + kf])
                }
            },
            |j, k, s| g[s * n + j * nz + k],
        );
        self.rhs = rhs;
    }

    /// −∂R/∂(gap) applied to a gap perturbation given per θ-face (`dh_th(j, k, s)`: the face
    /// j+½ of row k), per axial face (`dh_z(j, kf, s)`) and per cell (`dh_cell`, the storage
    /// term), for columns s < `ncols`, written into `rhs` columns `first..`; zero in feed cells.
    /// `NC` is `ncols` when the caller fixed it at compile time, else 0.
    fn derivative_rhs<const NC: usize>(
        &self,
        rhs: &mut [f64],
        first: usize,
        ncols: usize,
        dh_th: impl Fn(usize, usize, usize) -> f64,
        dh_z: impl Fn(usize, usize, usize) -> f64,
        dh_cell: impl Fn(usize, usize, usize) -> f64,
    ) {
        let ncols = if NC != 0 { NC } else { ncols };
        let (nz, nc) = (self.nz, self.problem.grid.n_circ);
        let n = nz * nc;
        let pp = |x: f64| x.max(0.0);
        let th = |x: f64| if x < 0.0 { 1.0 + KAPPA * x } else { 1.0 };
        rhs[first * n..(first + ncols) * n]
            .iter_mut()
            .for_each(|x| *x = 0.0);
        let u = &self.u;
        let flow = self.helper_flow();
        for j in 0..nc {
            let jp = (j + 1) % nc;
            for k in 0..nz {
                let c = j * nz + k;
                let d = jp * nz + k;
                let dflux_dh = flow.dt_th[c] * (pp(u[c]) - pp(u[d])) + flow.da_th[c] * th(u[c]);
                for s in 0..ncols {
                    let v = dflux_dh * dh_th(j, k, s);
                    rhs[(first + s) * n + c] -= v;
                    rhs[(first + s) * n + d] += v;
                }
            }
            let base = j * (nz + 1);
            for kf in 0..=nz {
                let (lo, hi, dflux) = if kf == 0 {
                    (j * nz, NONE, flow.dt_z[base] * pp(u[j * nz]))
                } else if kf == nz {
                    let c = j * nz + nz - 1;
                    (c, NONE, flow.dt_z[base + nz] * pp(u[c]))
                } else {
                    let lo = j * nz + kf - 1;
                    (
                        lo,
                        lo + 1,
                        flow.dt_z[base + kf] * (pp(u[lo]) - pp(u[lo + 1])),
                    )
                };
                for s in 0..ncols {
                    let v = dflux * dh_z(j, kf, s);
                    rhs[(first + s) * n + lo] -= v;
                    if hi != NONE {
                        rhs[(first + s) * n + hi] += v;
                    }
                }
            }
        }
        // Storage term: β·θ·h_T(h_c) depends on the gap of the cell.
        if let Some(tr) = &self.transient {
            let beta = self.storage_coefficient(tr.dt_s);
            for j in 0..nc {
                for k in 0..nz {
                    let c = j * nz + k;
                    let dm = beta * tr.a0() * th(u[c]) * flow.dht_cell[c];
                    for s in 0..ncols {
                        rhs[(first + s) * n + c] -= dm * dh_cell(j, k, s);
                    }
                }
            }
        }
        for s in 0..ncols {
            for c in 0..n {
                if self.is_supply[c] {
                    rhs[(first + s) * n + c] = 0.0;
                }
            }
        }
    }

    /// Reference pressure of the dimensionless scaling, Pa (6 η₀ ω_ref (R/c)²).
    pub fn reference_pressure_pa(&self) -> f64 {
        self.p_ref
    }
}

/// Runs `a` and `b` on the two cores of the current rayon pool when called from one of its
/// workers and the pool has a second thread, else one after the other (a join from outside
/// the pool would block on it). Either way each computes exactly what it computes alone.
fn beside<RA: Send, RB: Send>(
    a: impl FnOnce() -> RA + Send,
    b: impl FnOnce() -> RB + Send,
) -> (RA, RB) {
    if rayon::current_thread_index().is_some() && rayon::current_num_threads() >= 2 {
        rayon::join(a, b)
    } else {
        (a(), b())
    }
}

/// The largest of a sequence of values as four interleaved running maxima (value i goes to
/// lane i mod 4), so that the comparisons of consecutive values do not wait on each other.
/// NaNs are ignored as by `f64::max`; the lanes start at 0.
#[derive(Clone, Copy, Default)]
struct MaxLanes([f64; 4]);

impl MaxLanes {
    #[inline(always)]
    fn push(&mut self, i: usize, v: f64) {
        let l = &mut self.0[i & 3];
        if v > *l {
            *l = v;
        }
    }

    fn max(&self) -> f64 {
        self.0.iter().fold(0.0, |a, &b| a.max(b))
    }

    /// The lanes of both, as if every value pushed into `other` had been pushed here.
    fn merge(mut self, other: Self) -> Self {
        for (l, &v) in self.0.iter_mut().zip(&other.0) {
            if v > *l {
                *l = v;
            }
        }
        self
    }
}

/// dh/ds of the rigid gap at a point (cos θ, sin θ, z) for the first `NC` of the journal
/// state components s = e_x, e_y, γ_x, γ_y.
#[inline(always)]
fn gap_derivative<const NC: usize>(cs: f64, sn: f64, z: f64) -> [f64; NC] {
    let all = [-cs, -sn, -z * cs, -z * sn];
    std::array::from_fn(|s| all[s])
}

/// The old-level part of BDF2's discrete derivative (times Δt), 2·m_n − m_{n−1}/2, from the last
/// two accepted levels of a cell.
#[inline(always)]
fn bdf2_old_level(m_n: f64, m_nm1: f64) -> f64 {
    2.0 * m_n - 0.5 * m_nm1
}

/// Whether the problem is mirror-symmetric about the mid-plane for an aligned journal: an even
/// number of axial cells (so the mid-plane is a face), at least two per half, and a feed map
/// that is the same in rows k and n_axial − 1 − k (same cells, same pressures). The gap, the
/// viscosity law, the roughness and a (local) elastic layer do not depend on z.
fn mirror_qualifies(problem: &FilmProblem) -> bool {
    let nz = problem.grid.n_axial;
    // A measured housing is not mirror-symmetric in general.
    if !nz.is_multiple_of(2) || nz / 2 < 2 || problem.fe_compliance.is_some() {
        return false;
    }
    let map = problem.supply_cells();
    map.chunks(nz)
        .all(|col| (0..nz / 2).all(|k| col[k] == col[nz - 1 - k]))
}

/// Whether `LUBEOPT_TRACE` asks for traces (read once).
pub fn tracing() -> bool {
    static ON: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *ON.get_or_init(|| std::env::var_os("LUBEOPT_TRACE").is_some())
}

/// Timing trace of the solver's phases, printed to stderr when `LUBEOPT_TRACE` is set.
struct Trace(&'static str, usize, Option<std::time::Instant>);
impl Trace {
    fn new(what: &'static str, cells: usize) -> Self {
        static ON: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
        let on = *ON.get_or_init(|| std::env::var_os("LUBEOPT_TRACE").is_some());
        Trace(what, cells, on.then(std::time::Instant::now))
    }
}
impl Drop for Trace {
    fn drop(&mut self) {
        if let Some(t) = self.2 {
            eprintln!(
                "trace {} {} {:.3} ms",
                self.1,
                self.0,
                t.elapsed().as_secs_f64() * 1e3
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::film::chart_problem;
    use crate::film::Grid;

    /// The representative bearing on 8 × 64 (its mirror half, or the full grid) solved steady
    /// at ε = (0.3, −0.6), and its clearance.
    /// A workspace on the representative bearing's 6 × 36 grid (default settings) and its
    /// clearance, m.
    fn small_film() -> (FilmSolver, f64) {
        let prob = FilmProblem::representative_main_bearing(Grid {
            n_axial: 6,
            n_circ: 36,
        });
        let c = prob.geometry.clearance_m;
        (
            FilmSolver::with_problem(prob, FilmSettings::default()).unwrap(),
            c,
        )
    }

    /// Runs `check` on `film` (solved steady, clearance `c`) as it is, then in one transient
    /// step per name of `steps` (backward Euler first, BDF2 after), each solved at a journal a
    /// little nearer the wall and checked before it is accepted.
    pub(crate) fn check_steady_and_steps(
        film: &mut FilmSolver,
        c: f64,
        steps: &[&str],
        mut check: impl FnMut(&mut FilmSolver, &str),
    ) {
        check(film, "steady");
        film.begin_transient(2e-4).unwrap();
        for (i, what) in steps.iter().enumerate() {
            let e = 0.35 + 0.02 * i as f64;
            film.solve(&JournalState::at(e * c, -0.62 * c)).unwrap();
            check(film, what);
            film.accept_step();
        }
    }

    pub(crate) fn solved_film(mirror: bool) -> (FilmSolver, f64) {
        let p = FilmProblem::representative_main_bearing(Grid {
            n_axial: 8,
            n_circ: 64,
        });
        let c = p.geometry.clearance_m;
        let settings = FilmSettings {
            mirror_symmetry: mirror,
            ..FilmSettings::default()
        };
        let mut film = FilmSolver::with_problem(p, settings).unwrap();
        film.solve(&JournalState::at(0.3 * c, -0.6 * c)).unwrap();
        (film, c)
    }

    /// The passes compiled for AVX2 ([`super::super::wide`]) give their baseline bodies'
    /// results to the bit: the gap's coefficients, the residual and its maxima, the Jacobian,
    /// the position derivatives and the friction, on a rough piezoviscous film in
    /// contact, aligned on the mirror half and tilted on the full grid (the gap's two paths).
    /// On a CPU without AVX2 there is nothing to compare (the dispatch runs the bodies).
    #[test]
    fn the_avx2_passes_are_their_bodies_to_the_bit() {
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") {
            for (mirror, tilt) in [(true, 0.0), (false, 2e-4)] {
                let mut p = FilmProblem::representative_main_bearing(Grid {
                    n_axial: 8,
                    n_circ: 64,
                });
                p.viscosity.alpha_per_pa = 1.2e-8;
                let c = p.geometry.clearance_m;
                let settings = FilmSettings {
                    mirror_symmetry: mirror,
                    ..FilmSettings::default()
                };
                let mut film = FilmSolver::with_problem(p, settings).unwrap();
                let st = JournalState {
                    tilt_x: tilt * c / film.problem.geometry.length_m,
                    ..JournalState::at(0.5 * c, -0.8 * c)
                };
                film.solve(&st).unwrap();
                assert!(!film.asperity_zero, "the film should be in contact");
                let same = |a: &dyn std::fmt::Debug, b: &dyn std::fmt::Debug, what: &str| {
                    // Debug prints every f64 to the shortest string that reads back to it.
                    assert_eq!(
                        format!("{a:?}"),
                        format!("{b:?}"),
                        "{what} (mirror {mirror})"
                    );
                };
                for derivatives in [false, true] {
                    let (mut fa, mut fb) = (film.flow.clone(), film.flow.clone());
                    let (mut ca, mut cb) = (film.take_gap_cells(), film.take_gap_cells());
                    cb.asperity.clone_from(&ca.asperity);
                    cb.t_mid.clone_from(&ca.t_mid);
                    let ra = film.gap_into_body(&st, &mut fa, Some(&mut ca), derivatives);
                    // SAFETY: the CPU has AVX2 (checked above).
                    let rb =
                        unsafe { film.gap_into_avx2(&st, &mut fb, Some(&mut cb), derivatives) };
                    same(
                        &(ra, &fa, &ca.asperity, &ca.t_mid),
                        &(rb, &fb, &cb.asperity, &cb.t_mid),
                        "gap",
                    );
                    film.finish_geometry(ca, ra).unwrap();
                }
                let n = film.u.len();
                let nc = film.problem.grid.n_circ;
                let (mut ra, mut rb) = (vec![0.0; n], vec![0.0; n]);
                let a = film.residual_columns_into_body(&film.flow, &mut ra, 0..nc);
                // SAFETY: as above.
                let b = unsafe { film.residual_columns_into_avx2(&film.flow, &mut rb, 0..nc) };
                same(&(a.0 .0, a.1 .0, &ra), &(b.0 .0, b.1 .0, &rb), "residual");
                let (mut va, mut vb) = (film.values.clone(), film.values.clone());
                film.fill_rigid_jacobian_into_body(&mut va);
                // SAFETY: as above.
                unsafe { film.fill_rigid_jacobian_into_avx2(&mut vb) };
                same(&va, &vb, "Jacobian");
                let (mut da, mut db) = (vec![0.0; 4 * n], vec![0.0; 4 * n]);
                film.state_derivative_into_body(&mut da, 0, 4);
                // SAFETY: as above.
                unsafe { film.state_derivative_into_avx2(&mut db, 0, 4) };
                same(&da, &db, "position derivatives");
                let pr: Vec<f64> = (0..n).map(|i| film.pressure_of(i)).collect();
                // SAFETY: as above (both).
                let (fa, fb) = (film.output_friction_body(&pr), unsafe {
                    film.output_friction_avx2(&pr)
                });
                same(&fa, &fb, "friction");
            }
        }
    }

    /// The position derivatives by columns of cells are the general loop's to the bit, for
    /// two and four state components, on the mirror half and the full grid, steady and in
    /// backward-Euler and BDF2 steps, at states with fronts everywhere and a tilted gap.
    #[test]
    fn state_derivatives_by_columns_are_the_general_loop_s_to_the_bit() {
        for mirror in [true, false] {
            let (mut film, c) = solved_film(mirror);
            let check = |film: &mut FilmSolver, what: &str| {
                let n = film.u.len();
                let kept = film.u.clone();
                for offset in [-0.1, 0.2] {
                    for (i, u) in film.u.iter_mut().enumerate() {
                        *u = kept[i] + 0.3 * ((i as f64) * 0.37).sin() + offset;
                    }
                    for ncols in [2, 4] {
                        let (mut fast, mut general) = (vec![7.0; 6 * n], vec![7.0; 6 * n]);
                        film.state_derivative_into(&mut fast, 1, ncols);
                        let dh =
                            |cs: f64, sn: f64, z: f64, s: usize| [-cs, -sn, -z * cs, -z * sn][s];
                        film.derivative_rhs::<0>(
                            &mut general,
                            1,
                            ncols,
                            |j, k, s| dh(film.cos_f[j], film.sin_f[j], film.z_c[k], s),
                            |j, kf, s| dh(film.cos_c[j], film.sin_c[j], film.z_f[kf], s),
                            |j, k, s| dh(film.cos_c[j], film.sin_c[j], film.z_c[k], s),
                        );
                        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                        assert_eq!(
                            bits(&fast),
                            bits(&general),
                            "{what}, mirror {mirror}, {ncols}"
                        );
                    }
                }
                film.u = kept;
            };
            check_steady_and_steps(&mut film, c, &["backward Euler", "BDF2"], check);
            if !mirror {
                let mut tilted = JournalState::at(0.35 * c, -0.6 * c);
                tilted.tilt_x = 0.2 * c / film.problem.geometry.length_m;
                film.solve(&tilted).unwrap();
                check(&mut film, "tilted");
            }
        }
    }

    /// The stale-LU Krylov path must give the direct solution when the LU is fresh (one
    /// BiCGSTAB iteration, no new factorization). Guards the zero-initial-guess workaround.
    #[test]
    fn krylov_on_fresh_lu_converges_at_once() {
        let prob = chart_problem(
            0.5,
            Grid {
                n_axial: 8,
                n_circ: 40,
            },
        );
        let mut s = FilmSolver::with_problem(prob, FilmSettings::default()).unwrap();
        let st = JournalState::at(0.6 * s.problem.geometry.clearance_m, 0.0);
        s.update_geometry(&st).unwrap();
        s.u.iter_mut().for_each(|x| *x = 0.0);
        s.residual();
        s.fill_jacobian();
        s.factorize().unwrap();
        let n = s.u.len();
        for c in 0..n {
            s.rhs[c] = -s.res[c];
        }
        s.lu_solve(1);
        let direct: Vec<f64> = s.rhs[..n].to_vec();
        for c in 0..n {
            s.rhs[c] = -s.res[c];
        }
        s.linear_solve(1, SolveAccuracy::Relative(1e-10)).unwrap();
        assert_eq!(s.factorizations, 1, "krylov fell back to a factorization");
        let scale = direct.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        let err = (0..n)
            .map(|c| (s.rhs[c] - direct[c]).abs())
            .fold(0.0f64, f64::max);
        assert!(
            err < 1e-8 * scale,
            "err {err} scale {scale} x0 {} d0 {}",
            s.rhs[0],
            direct[0]
        );
    }

    /// A step starts from the last two accepted levels extrapolated to its end, with unequal
    /// steps weighted by their lengths: a state linear in time is reproduced to round-off,
    /// once per step (later trials of the same step keep their warm start).
    #[test]
    fn a_residual_in_two_ranges_of_columns_is_the_whole_pass_to_the_bit() {
        // The bordered step splits the residual between the pool's cores by columns of
        // cells: any split must give every entry, the scale and the largest entry of the
        // whole pass, on the mirror half and the full grid, steady and in BDF2 steps, with
        // fronts everywhere (every cell's terms then show their order in the last bit).
        for mirror in [true, false] {
            let (mut film, c) = solved_film(mirror);
            let check = |film: &mut FilmSolver, what: &str| {
                for (i, u) in film.u.iter_mut().enumerate() {
                    *u += 0.3 * ((i as f64) * 0.37).sin();
                }
                film.impose_supply();
                let (nz, nc) = (film.nz, film.problem.grid.n_circ);
                let mut whole = vec![0.0; film.u.len()];
                let (rmax, scale) = film.residual_into(&mut whole);
                for split in [0, 1, nc / 3, nc - 1, nc] {
                    let mut parts = vec![f64::NAN; film.u.len()];
                    let (head, tail) = parts.split_at_mut(split * nz);
                    let (s0, r0) = film.residual_columns_into(&film.flow, head, 0..split);
                    let (s1, r1) = film.residual_columns_into(&film.flow, tail, split..nc);
                    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                    assert_eq!(
                        bits(&parts),
                        bits(&whole),
                        "{what}, mirror {mirror}, {split}"
                    );
                    assert_eq!(r0.merge(r1).max().to_bits(), rmax.to_bits());
                    let s = s0.merge(s1).max().max(f64::MIN_POSITIVE);
                    assert_eq!(s.to_bits(), scale.to_bits(), "{what}, {split}");
                }
            };
            check_steady_and_steps(&mut film, c, &["backward Euler", "BDF2"], check);
        }
    }

    #[test]
    fn the_other_cores_flow_coefficients_are_the_callers_to_the_bit() {
        // What the Jacobian and the state derivatives read on the pool's second core is that
        // core's own copy of the gap's coefficients: it must be what the whole update on the
        // calling core gives, bit for bit, for aligned and tilted states and on the mirror
        // half and the full grid, and must stop being used once the gap moves on without it.
        let (mut s, c) = small_film();
        let bits = |f: &FlowCoefficients| {
            [
                &f.h_cell,
                &f.ht_cell,
                &f.dht_cell,
                &f.t_th,
                &f.dt_th,
                &f.a_th,
                &f.da_th,
                &f.t_z,
                &f.dt_z,
            ]
            .map(|v| v.iter().map(|x| x.to_bits()).collect::<Vec<u64>>())
        };
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        pool.install(|| {
            let aligned = JournalState::at(0.6 * c, -0.7 * c);
            let tilted = JournalState {
                tilt_x: 2e-4,
                tilt_y: -1e-4,
                ..aligned
            };
            let mut moved = 0;
            for st in [aligned, tilted, aligned] {
                if st.tilt_x != 0.0 {
                    s.leave_mirror();
                }
                s.update_geometry_beside(&st, |u| {
                    u.iter_mut().for_each(|x| *x += 1.0);
                    moved += 1;
                })
                .unwrap();
                assert!(s.flow_beside_current);
                assert!(std::ptr::eq(s.helper_flow(), &s.flow_beside));
                assert!(s.u.iter().all(|&x| x >= 1.0), "the film was not moved");
                let (beside, caller) = (bits(&s.flow_beside), bits(&s.flow));
                s.update_geometry(&st).unwrap();
                assert!(!s.flow_beside_current);
                assert!(std::ptr::eq(s.helper_flow(), &s.flow));
                let whole = bits(&s.flow);
                assert_eq!(beside, whole);
                // The calling core's copy has what it reads itself (the gap, the expected
                // gap, the conductances), not the derivatives, which only the helper reads.
                for i in [0, 1, 3, 5, 7] {
                    assert_eq!(caller[i], whole[i], "array {i}");
                }
            }
            assert_eq!(moved, 3);
        });
    }

    #[test]
    fn an_aligned_rigid_gap_is_looked_up_per_column_to_the_same_bits() {
        // The per-column shortcut of update_geometry against the per-cell loop, which a tilt
        // too small to change any gap (1e-300 · z rounds away) selects.
        let (mut s, c) = small_film();
        let aligned = JournalState::at(0.6 * c, -0.7 * c);
        let arrays = |s: &FilmSolver| {
            [
                &s.flow.h_cell,
                &s.asperity.iter().map(|a| a.p0).collect::<Vec<f64>>(),
                &s.asperity.iter().map(|a| a.d0).collect::<Vec<f64>>(),
                &s.flow.ht_cell,
                &s.flow.dht_cell,
                &s.flow.t_th,
                &s.flow.a_th,
                &s.flow.dt_th,
                &s.flow.da_th,
                &s.flow.t_z,
                &s.flow.dt_z,
            ]
            .map(|v| v.clone())
        };
        s.leave_mirror();
        s.update_geometry(&aligned).unwrap();
        let fast = arrays(&s);
        s.update_geometry(&JournalState {
            tilt_x: 1e-300,
            ..aligned
        })
        .unwrap();
        assert_eq!(fast, arrays(&s));
    }

    #[test]
    fn a_step_starts_from_the_levels_extrapolated_in_time() {
        let prob = FilmProblem::representative_main_bearing(Grid {
            n_axial: 4,
            n_circ: 24,
        });
        let mut s = FilmSolver::with_problem(prob, FilmSettings::default()).unwrap();
        let c = s.problem.geometry.clearance_m;
        s.solve(&JournalState::at(0.3 * c, 0.0)).unwrap();
        let n = s.u.len();
        // u(t) = a + b·t per cell, journal x(t) = x0 + v·t; levels at t = 0, 1 ms, 3 ms.
        let a: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
        let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.11).cos() * 100.0).collect();
        let at = |t: f64| -> Vec<f64> { a.iter().zip(&b).map(|(a, b)| a + b * t).collect() };
        let state = |t: f64| JournalState::at((0.3 + 50.0 * t) * c, -20.0 * t * c);
        s.u = at(0.0);
        s.last_state = state(0.0);
        s.begin_transient(1e-3).unwrap();
        s.tangent_state = None;
        // One accepted level only: nothing to extrapolate from.
        s.start_film(&state(1e-3));
        assert_eq!(s.u, at(0.0));
        s.u = at(1e-3);
        s.last_state = state(1e-3);
        s.accept_step();
        s.set_time_step(2e-3).unwrap();
        s.u = at(1e-3);
        s.tangent_state = Some(state(1e-3));
        s.start_film(&state(3e-3));
        let want = at(3e-3);
        // Feed cells are held at the supply pressure by the predictor.
        let err = (0..n)
            .filter(|&i| !s.is_supply[i])
            .map(|i| (s.u[i] - want[i]).abs())
            .fold(0.0, f64::max);
        // Round-off of a + b·t at |b·t| ≤ 0.3: a few ulps of 1.
        assert!(err < 1e-14, "extrapolated u off by {err}");
        let st = s.tangent_state.unwrap();
        let want_st = state(3e-3);
        assert!((st.ex_m - want_st.ex_m).abs() < 1e-12 * c);
        assert!((st.ey_m - want_st.ey_m).abs() < 1e-12 * c);
        // A second trial of the same step keeps its start.
        s.u = at(0.0);
        s.tangent_state = None;
        s.start_film(&state(3e-3));
        assert_eq!(s.u, at(0.0));
    }
}
