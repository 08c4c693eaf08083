//! One journal bearing's oil film: grid, film thickness, the mass-conserving average Reynolds
//! equation, forces, friction, flows and sensitivities, and the steady equilibrium under a load.
//!
//! This module owns the film of *one* bearing. It knows the bearing geometry, the journal
//! position, the lubricant's viscosity law (through [`FilmViscosity`]) and the surface
//! statistics (through [`crate::surface`]); it must not know engines, crankshafts, operating
//! cycles or optimizers. The crank train talks to it only through [`JournalState`] in and
//! [`FilmSolution`] out.
//!
//! # Frame and sign conventions (used for every input and output)
//!
//! ```text
//!                 +y
//!                  ^        the journal turns from +x towards +y
//!                  |        (counter-clockwise seen from the free end)
//!              .-''|''-.
//!            /     |  ω↺ \          θ is measured from +x in the same sense,
//!           |      o------|---> +x   z runs along the axis, z ∈ [−L/2, L/2]
//!            \           /
//!              '-.....-'
//!
//!   h(θ, z) = c − e_x(z)·cos θ − e_y(z)·sin θ + δ(θ, z),   e(z) = e + γ·z
//! ```
//!
//! `e = (e_x, e_y)` is the journal centre relative to the bearing centre at the mid-plane, `γ`
//! the tilt (misalignment) of the journal axis in m/m, `δ` an optional extra gap field (elastic
//! or thermal deformation, added by later layers). Loads are the force the journal puts on the
//! film, `W = ∬ p·(cos θ, sin θ) dA` at equilibrium; moments are the first moments of those
//! force densities about the mid-plane, `M_x = ∬ z·p·cos θ dA`, `M_y = ∬ z·p·sin θ dA`, which
//! are work-conjugate to the tilts `γ_x`, `γ_y`.
//!
//! # Equation and method
//!
//! Average Reynolds equation with Patir–Cheng flow factors and JFO mass conservation in the
//! Elrod–Adams p–θ form (paper eqs. 9–16, physics.md §3):
//!
//! ```text
//!   ∂x(φx h³/(12η) ∂x p) + ∂z(φz h³/(12η) ∂z p) = (U/2) ∂x[θ (h_T + σ φs)]
//!   p ≥ 0,  0 ≤ θ ≤ 1,  p·(1 − θ) = 0
//! ```
//!
//! with p the gauge pressure above the cavitation pressure, p = 0 at the bearing edges, p =
//! p_supply on the feed cells, periodic in θ. Pressure–viscosity (Barus) and shear thinning
//! (Cross, γ̇ ≈ U/h) are folded in exactly through the reduced pressure
//! `q = (1 − exp(−α p))/α`: with η = η₀·exp(α p)·g(U/h), the Poiseuille term becomes
//! `φ h³/(12 η₀ g) ∇q`, so the discrete problem stays piecewise linear in (q, θ).
//!
//! Discretisation: cell-centred finite volumes (default 24 axial × 240 circumferential), face
//! transmissibilities from the film at the face centre, Couette flux `θ_upwind·h_c(face)`.
//! Feed cells hold the supply pressure; next to an axial or circumferential groove the face
//! transmissibility reaches to the groove's physical edge instead of the feed cell's centre
//! (second-order in where the film starts to build pressure; a feed hole still snaps to the
//! cells whose centres it covers).
//! The complementarity conditions are enforced with one "universal" unknown per cell,
//! `u ≥ 0 ⇒ q = u, θ = 1` and `u < 0 ⇒ q = 0, θ = 1 + u`, and the resulting piecewise-linear
//! system is solved by a semismooth (active-set) Newton method. Its generalised Jacobian is an
//! M-matrix (Poiseuille columns in the full film, upwind transport columns in the cavitated
//! zone), so the iteration is the primal–dual active-set method for an M-matrix
//! complementarity problem and terminates once the cavitation set stops changing. Each
//! iteration is one numeric LU of that Jacobian: by default the band LU of [`BandLu`] (the
//! ring of cells cut where the film is cavitated across the width, no pivoting, which the
//! column diagonal dominance of the Jacobian allows), else faer's supernodal sparse LU on a
//! symbolic factorization computed once per grid ([`FilmPattern`]), which also takes over
//! whenever the band LU refuses a pivot.
//!
//! # Transient solves
//!
//! [`FilmSolver::begin_transient`] turns every solve into one implicit time step: the storage
//! term ∂(θ h_T)/∂t is added in conservative form, backward Euler for the first step and BDF2
//! after, so that supply − edge flow − storage rate = 0 holds to round-off per step. The time
//! level is advanced by [`FilmSolver::accept_step`]. Journal velocity enters through the gap at
//! the new position against the old time level, and so do its sensitivities.
//!
//! # Limits of validity
//! - Isothermal film at one effective temperature; no energy equation.
//! - Patir–Cheng factors hold above H = h/σ ≈ 0.5; below, they are clamped (see
//!   [`crate::surface`]), and the nominal gap used in h³ and in the shear rate is floored at
//!   0.5σ. A smooth film that closes (h ≤ 0) is reported as [`FilmError::FilmCollapsed`].
//! - Barus pressure–viscosity diverges where α·q → 1; that is reported, not hidden.
//! - Rigid surfaces unless a deformation field δ is given, or the shell is elastic.
//!
//! # Elastic shell
//!
//! With [`FilmProblem::compliance`] set (a [`crate::elastic::LayerCompliance`], C = t/E_c),
//! the gap carries δ_c = C·p_c(u_c) per cell from the *hydrodynamic* pressure (the asperity
//! pressure does not deform the shell in this model; it still follows the deformed gap),
//! faces take the mean of their two cells (the cell's own value on the axial edges). δ is
//! not iterated separately: the Newton iteration updates the geometry from the current
//! pressure every step, and its Jacobian carries ∂R/∂h_f·∂h_f/∂δ_k·C·dp_k/du_k for every
//! face (and, in a transient, the storage term) that a pressurised cell k touches, so the
//! iteration stays Newton (quadratic) and the pattern stays the 5-point one. Because the
//! residual is then no longer piecewise linear, the elastic iteration backtracks on ‖R‖₂.
//! Force and moment sensitivities add the asperity chain term dp_a/dh·C·dp/du·du/ds.
//! - Time steps of constant length (BDF2 restarts with backward Euler when Δt changes).
//!
//! # Mirror symmetry
//!
//! An aligned journal on a grid with an even number of axial cells and a mirror-symmetric
//! feed has a mirror-symmetric film, so [`FilmSolver`] solves only the half z < 0 with a
//! closed (zero-flux) face at the mid-plane and reports the full film's quantities
//! ([`FilmSettings::mirror_symmetry`], on by default; the argument and the rules for leaving
//! the half grid are in the [`FilmSolver`] docs). Half the unknowns: each numeric LU costs
//! about 2.4× less (BENCHMARKS.md, session 12).

mod band;
mod chart;
mod coefficients;
mod equilibrium;
mod geometry;
mod krylov;
mod pattern;
mod solution;
mod solver;
mod wide;

pub use band::{BandLu, BandRefusal};
pub use chart::{chart_point, chart_problem, chart_quantities, ChartPoint};
pub use equilibrium::{
    solve_equilibrium, solve_force_balance, solve_force_balance_with_inertia,
    solve_force_moment_balance, Equilibrium, EquilibriumSettings, JournalInertia, LoadTarget,
    SMOOTH_EPS_MAX,
};
pub use geometry::{
    BearingGeometry, EdgeRelief, FilmProblem, Grid, JournalState, Supply, SupplyFeature,
};
pub use pattern::FilmPattern;
pub use solution::{FilmSolution, Sensitivities};
pub use solver::{
    tracing, FilmLinearization, FilmSettings, FilmSolver, SensitivityMode, StepOutcome,
    StepSettings, TransientCheckpoint,
};

pub use crate::oil::FilmViscosity;

/// Errors of the film layer: bad problem data, or a film that cannot be solved.
#[derive(Debug, thiserror::Error)]
pub enum FilmError {
    /// A problem datum is outside its allowed range.
    #[error("invalid film input `{field}` = {value}: allowed {allowed}")]
    InvalidInput {
        /// Name of the offending field.
        field: &'static str,
        /// Its value.
        value: f64,
        /// The allowed range, in words.
        allowed: String,
    },
    /// The journal position leaves the clearance of a smooth bearing (h ≤ 0 somewhere).
    #[error("film collapsed: minimum nominal gap {h_min_m:e} m ≤ 0 on a smooth surface")]
    FilmCollapsed {
        /// Minimum nominal gap found, m.
        h_min_m: f64,
    },
    /// The Newton iteration did not converge.
    #[error("film solver did not converge in {iterations} iterations (residual {residual:e})")]
    NotConverged {
        /// Iterations taken.
        iterations: usize,
        /// Final scaled residual (max-norm).
        residual: f64,
    },
    /// The film (with its asperity contact, if rough) cannot carry the load within the
    /// admissible eccentricity: ε ≤ 0.99 for a smooth film, e ≤ c + 2σ for a rough one.
    #[error(
        "the film cannot carry {load_n:.6e} N: about {capacity_n:.6e} N at ε = {eps_max:.4}, the admissible limit"
    )]
    LoadNotCarried {
        /// The load asked for, N.
        load_n: f64,
        /// The load carried at the admissible limit, N.
        capacity_n: f64,
        /// The admissible eccentricity-ratio limit (1 + 2σ/c for a rough film).
        eps_max: f64,
    },
    /// Barus pressure–viscosity diverged (α·q ≥ 1): the pressure exceeds the model's range.
    #[error("piezoviscous pressure diverged (alpha*q = {alpha_q}): the Barus law is out of range")]
    PiezoviscousDivergence {
        /// Largest α·q reached.
        alpha_q: f64,
    },
    /// The sparse factorization failed (singular matrix).
    #[error("sparse LU failed: {0}")]
    Factorization(String),
}
