//! The flexible crankshaft as a Timoshenko beam, and its Craig–Bampton reduction to the
//! main-journal DOFs.
//!
//! This module owns the crankshaft's elasticity and inertia in bending. It takes forces at the
//! crank pins and gives stiffness, mass and load matrices at the main-journal DOFs, plus static
//! bearing loads on rigid supports. It must not know oil films, cycles or optimizers: a film
//! talks to it only through the journal DOFs of [`ReducedCrankshaft`].
//!
//! - Data: [`CrankshaftBeam`] (journal positions; per throw the pin position and the segments
//!   of its span, each with L, EI, κGA, ρA, ρI), usually built from a [`CrankshaftGeometry`]
//!   (whose doc says how the equivalent beam is made); [`BeamModelOptions`].
//! - Model: [`CrankshaftModel`] — Timoshenko elements ([`timoshenko_stiffness`],
//!   [`timoshenko_mass`]) with nodes at every journal centre, pin centre and segment boundary;
//!   optional hinges at the journals; static solution on rigid supports; natural frequencies.
//! - [`lever_rule_loads`]: the statically determinate split, for comparison.
//! - Reduction: [`CrankshaftModel::reduce`] → [`ReducedCrankshaft`] (paper eqs. 5–7).
//!
//! # Frame, DOFs and sign conventions
//!
//! ```text
//!   MB1        MB2        MB3   …   MB7          x, y: the bearing frame of crate::film
//!    ┃  ┌─pin─┐ ┃  ┌─pin─┐ ┃          ┃          (the crank turns from +x towards +y)
//!    ╋━━┥     ┝━╋━━┥     ┝━╋━━  …  ━━━╋ ──► z    z: along the crank axis, from the MB1
//!    ┃  └─────┘ ┃  └─────┘ ┃          ┃          centre (free end) towards the flywheel
//!   z₀          z₁         z₂         z₆
//! ```
//!
//! Per node: u_x, u_y (m) and the cross-section tilts tilt_x, tilt_y (rad): the slopes of the
//! section normal in the x–z and y–z planes, `tilt_x ≈ du_x/dz`, `tilt_y ≈ du_y/dz` (exactly so
//! for Euler–Bernoulli; with shear, the section rotation, which differs from the centre-line
//! slope by the shear strain). Tilts are slopes, not rotation vectors, so they need no
//! handedness and equal a film's `tilt_x = de_x/dz`, `tilt_y = de_y/dz` when the film's local
//! z runs the same way as this z. Work-conjugate loads: a force F_x at a node does work on u_x;
//! the generalised force on tilt_x is the first moment ∫ z·f_x dz about the node (N·m). So a
//! film's force and moment ([`crate::film::FilmSolution`]: force and moments the journal puts on
//! the film) enter the journal's u and tilt DOFs with a minus sign.
//!
//! Bending only: axial and torsional DOFs are neglected (torsion would carry the pin force's
//! moment about the axis, axial motion the thrust bearing), and so are gyroscopic effects and
//! the crank-angle dependence of a real throw's anisotropic stiffness (the equivalent sections
//! are isotropic, so K and M are constant in the bearing frame). Pin loads are [Fx, Fy] per
//! throw in N, the force on the pin — the sign of [`crate::engine::throw_force`]; bearing loads
//! are the forces the journals put on their supports, so Σ bearing loads = Σ pin forces.
//!
//! # Hinges
//!
//! With [`BeamModelOptions::hinged_at_journals`], each inner journal node has a second tilt
//! pair: the elements left and right of it rotate independently, no bending moment crosses the
//! support, and on rigid supports each span becomes simply supported — the statically
//! determinate case. A film moment on a hinged journal would have to be split between the two
//! sides; the option is meant for the comparison with the lever rule, not for film coupling.

mod data;
mod element;
mod linalg;
mod model;
mod reduction;

pub use data::{
    lever_rule_loads, BeamModelOptions, BeamSegment, CrankshaftBeam, CrankshaftGeometry, Material,
    ThrowSpan,
};
pub use element::{shear_parameter, timoshenko_mass, timoshenko_stiffness};
pub use model::{
    BeamLayout, BeamNode, CrankshaftModel, NodeDisplacement, NodeDofs, NodeKind, StaticSolution,
    Supports,
};
pub use reduction::ReducedCrankshaft;

/// Errors of the crankshaft module: bad data and singular matrices.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CrankshaftError {
    /// A datum out of range; `field` is its path in the data, e.g. `throws[2].pin_z_m`.
    #[error("invalid crankshaft datum `{field}` = {value}: allowed {allowed}")]
    Invalid {
        /// Path of the field.
        field: String,
        /// The offending value (a count for list lengths).
        value: f64,
        /// The allowed range.
        allowed: String,
    },
    /// A matrix that must be symmetric positive definite is not (factorization failed).
    #[error("singular or indefinite matrix: {context}")]
    Singular {
        /// Which matrix.
        context: &'static str,
    },
}
