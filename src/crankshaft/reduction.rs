//! Craig–Bampton reduction of the beam model to its main-journal DOFs (the paper's eqs. 5–7).
//!
//! Partition the DOFs into boundary `b` (every DOF of every journal node: u_x, u_y and the
//! tilts, both tilt pairs at a hinged journal) and interior `i`. The transformation of eq. 5,
//!
//! ```text
//!   [u_b]   [ I   0 ] [u_b]
//!   [u_i] = [ Ψ   Φ ] [ η ] = T q,     Ψ = −K_ii⁻¹ K_ib,   K_ii Φ = M_ii Φ Λ,  Φᵀ M_ii Φ = I,
//! ```
//!
//! keeps the static constraint modes Ψ and the `n_modes` lowest fixed-interface normal modes Φ,
//! and eq. 6 gives K̄ = TᵀKT, M̄ = TᵀMT, f̄ = Tᵀf. (Damping D is not modelled here.)
//!
//! Statics: TᵀKT is block-diagonal (the constraint modes are K-orthogonal to Φ), its boundary
//! block is the exact static condensation K_bb − K_bi K_ii⁻¹ K_ib, and the reduced load carries
//! the interior pin loads through Ψᵀf_i. So the boundary displacements — and the support
//! reactions — of a static solve are exact for **any** `n_modes`, zero included. What
//! converges with the modes is the interior displacement Tq (the pin deflection); the
//! residual-flexibility (static) correction `(K_ii⁻¹ − Φ Λ⁻¹ Φᵀ) f_i` completes it exactly for
//! static loads ([`ReducedCrankshaft::recover_with_static_correction`]).

use nalgebra::{DMatrix, DVector};

use super::data::check_pin_forces;
use super::linalg;
use super::model::{free_dofs, BeamLayout, CrankshaftModel, NodeDisplacement, NodeDofs, Supports};
use super::CrankshaftError;

/// The Craig–Bampton reduced crankshaft.
///
/// Reduced coordinates q = [boundary DOFs (physical, journal by journal: u_x, u_y, tilt_x,
/// tilt_y, then the right-hand tilts of a hinged journal); modal amplitudes η (kg^½·m)].
#[derive(Clone, Debug)]
pub struct ReducedCrankshaft {
    /// Reduced stiffness K̄ = TᵀKT, (n_boundary + n_modes)².
    pub k: DMatrix<f64>,
    /// Reduced mass M̄ = TᵀMT.
    pub m: DMatrix<f64>,
    /// Number of boundary (journal) DOFs, the first entries of q.
    pub n_boundary: usize,
    /// Number of fixed-interface normal modes kept, the last entries of q.
    pub n_modes: usize,
    /// Reduced load map TᵀP: f̄ = load_map·p with p = [F₁x, F₁y, F₂x, …] the pin forces (N).
    pub load_map: DMatrix<f64>,
    /// Per journal, its DOFs' indices **in q**.
    pub journal_dofs: Vec<NodeDofs>,
    /// Natural frequencies of the kept fixed-interface modes, Hz (ascending).
    pub modal_frequencies_hz: Vec<f64>,
    /// T (n_full × n_reduced): the full displacement is u = T q.
    pub transform: DMatrix<f64>,
    /// Static correction S (n_full × 2·n_throws): u = T q + S p is exact for static pin loads p.
    pub static_correction: DMatrix<f64>,
    /// Mesh and DOF map of the full model, to read recovered displacements.
    pub layout: BeamLayout,
}

impl CrankshaftModel {
    /// Craig–Bampton reduction keeping `n_modes` fixed-interface modes (see the module doc).
    ///
    /// # Errors
    /// [`CrankshaftError::Invalid`] if `n_modes` exceeds the number of interior DOFs;
    /// [`CrankshaftError::Singular`] if K_ii or M_ii is not positive definite.
    pub fn reduce(&self, n_modes: usize) -> Result<ReducedCrankshaft, CrankshaftError> {
        let lay = &self.layout;
        let n = lay.n_dofs;
        let mut b: Vec<usize> = Vec::new();
        let mut journal_dofs = Vec::with_capacity(lay.n_journals());
        for j in 0..lay.n_journals() {
            let d = lay.dofs[lay.journal_node(j)];
            let at = |full: usize, b: &Vec<usize>| {
                b.iter()
                    .position(|&x| x == full)
                    .expect("journal DOF listed")
            };
            b.extend(d.indices());
            journal_dofs.push(NodeDofs {
                ux: at(d.ux, &b),
                uy: at(d.uy, &b),
                tilt_left: d.tilt_left.map(|x| at(x, &b)),
                tilt_right: d.tilt_right.map(|x| at(x, &b)),
            });
        }
        let i = free_dofs(n, &b);
        let (nb, ni) = (b.len(), i.len());
        if n_modes > ni {
            return Err(CrankshaftError::Invalid {
                field: "n_modes".into(),
                value: n_modes as f64,
                allowed: format!("0..={ni} (the interior DOFs)"),
            });
        }
        let kii = linalg::sub(&self.k, &i, &i);
        let kib = linalg::sub(&self.k, &i, &b);
        let mii = linalg::sub(&self.m, &i, &i);
        let chol = linalg::cholesky(&kii, "interior stiffness K_ii (fixed journals)")?;
        let psi = -chol.solve(&kib);
        // No modes (Guyan condensation): skip the eigenproblem, the costly step.
        let (lam, phi) = if n_modes == 0 {
            (Vec::new(), DMatrix::zeros(ni, 0))
        } else {
            let (lam, phi_all) = linalg::generalized_eigen(&kii, &mii, "interior mass M_ii")?;
            (lam, phi_all.columns(0, n_modes).into_owned())
        };
        let nr = nb + n_modes;
        let mut t = DMatrix::zeros(n, nr);
        for (r, &d) in b.iter().enumerate() {
            t[(d, r)] = 1.0;
        }
        for (r, &d) in i.iter().enumerate() {
            for c in 0..nb {
                t[(d, c)] = psi[(r, c)];
            }
            for c in 0..n_modes {
                t[(d, nb + c)] = phi[(r, c)];
            }
        }
        let tt = t.transpose();
        let k = linalg::symmetrize(&(&tt * &self.k * &t));
        let m = linalg::symmetrize(&(&tt * &self.m * &t));
        let load_map = &tt * &self.load_matrix;
        // Residual flexibility: (K_ii⁻¹ − Φ Λ⁻¹ Φᵀ) P_i.
        let pi = linalg::sub(
            &self.load_matrix,
            &i,
            &(0..self.load_matrix.ncols()).collect::<Vec<_>>(),
        );
        let mut si = chol.solve(&pi);
        let modal = phi.transpose() * &pi;
        for c in 0..n_modes {
            let col = phi.column(c) * (1.0 / lam[c]);
            for p in 0..pi.ncols() {
                let a = modal[(c, p)];
                si.column_mut(p).axpy(-a, &col, 1.0);
            }
        }
        let mut s = DMatrix::zeros(n, pi.ncols());
        for (r, &d) in i.iter().enumerate() {
            s.row_mut(d).copy_from(&si.row(r));
        }
        Ok(ReducedCrankshaft {
            k,
            m,
            n_boundary: nb,
            n_modes,
            load_map,
            journal_dofs,
            modal_frequencies_hz: lam[..n_modes]
                .iter()
                .map(|l| l.max(0.0).sqrt() / (2.0 * std::f64::consts::PI))
                .collect(),
            transform: t,
            static_correction: s,
            layout: lay.clone(),
        })
    }
}

impl ReducedCrankshaft {
    /// Number of reduced coordinates, n_boundary + n_modes.
    pub fn n_reduced(&self) -> usize {
        self.n_boundary + self.n_modes
    }

    /// Reduced load vector f̄ = load_map·p of the pin forces (`pin_forces[k]` = [Fx, Fy], N).
    pub fn load_vector(&self, pin_forces: &[[f64; 2]]) -> Result<DVector<f64>, CrankshaftError> {
        check_pin_forces(pin_forces, self.layout.n_throws())?;
        let p = pin_vector(pin_forces);
        Ok(&self.load_map * p)
    }

    /// Full displacement u = T q.
    ///
    /// # Panics
    /// If `q` does not have [`ReducedCrankshaft::n_reduced`] entries.
    pub fn recover(&self, q: &DVector<f64>) -> DVector<f64> {
        &self.transform * q
    }

    /// Full displacement u = T q + S p, exact for static pin loads p whatever `n_modes`; in a
    /// transient it adds the quasi-static response of the truncated modes (mode acceleration).
    ///
    /// # Panics
    /// If `q` has the wrong length.
    pub fn recover_with_static_correction(
        &self,
        q: &DVector<f64>,
        pin_forces: &[[f64; 2]],
    ) -> Result<DVector<f64>, CrankshaftError> {
        check_pin_forces(pin_forces, self.layout.n_throws())?;
        Ok(&self.transform * q + &self.static_correction * pin_vector(pin_forces))
    }

    /// Displacement of any mesh `node` (see [`BeamLayout`]) from reduced coordinates q: only
    /// that node's rows of T q, plus, when `pin_forces` is given, of the static correction S p
    /// (exact for static loads; see [`ReducedCrankshaft::recover_with_static_correction`]).
    ///
    /// # Panics
    /// If `node` is out of range or `q` has the wrong length.
    pub fn node_displacement(
        &self,
        q: &DVector<f64>,
        node: usize,
        pin_forces: Option<&[[f64; 2]]>,
    ) -> Result<NodeDisplacement, CrankshaftError> {
        let p = match pin_forces {
            Some(f) => {
                check_pin_forces(f, self.layout.n_throws())?;
                Some(pin_vector(f))
            }
            None => None,
        };
        let value = |dof: usize| {
            let mut v = self.transform.row(dof).dot(&q.transpose());
            if let Some(p) = &p {
                v += self.static_correction.row(dof).dot(&p.transpose());
            }
            v
        };
        let d = &self.layout.dofs[node];
        Ok(NodeDisplacement {
            u_m: [value(d.ux), value(d.uy)],
            tilt_left: d.tilt_left.map(value),
            tilt_right: d.tilt_right.map(value),
        })
    }

    /// Displacement and tilts of main journal `j` from reduced coordinates q (boundary DOFs
    /// are physical, so no recovery is needed).
    ///
    /// # Panics
    /// If `j` is not a journal or `q` is too short.
    pub fn journal_displacement(&self, q: &DVector<f64>, j: usize) -> NodeDisplacement {
        let d = &self.journal_dofs[j];
        NodeDisplacement {
            u_m: [q[d.ux], q[d.uy]],
            tilt_left: [q[d.tilt_left[0]], q[d.tilt_left[1]]],
            tilt_right: [q[d.tilt_right[0]], q[d.tilt_right[1]]],
        }
    }

    /// The journals' translation DOFs in q ([ux, uy] per journal, journal order).
    pub fn support_dofs(&self) -> Vec<usize> {
        self.journal_dofs
            .iter()
            .flat_map(|d| [d.ux, d.uy])
            .collect()
    }

    /// Static solve of the reduced model on rigid supports (journal translations eliminated):
    /// the reduced coordinates q and, per journal, the bearing load [Fx, Fy] (N, the force the
    /// journal puts on its support — same convention as
    /// [`CrankshaftModel::static_rigid_supports`]).
    ///
    /// # Errors
    /// Bad pin forces; [`CrankshaftError::Singular`] if the supported K̄ is not positive
    /// definite.
    pub fn static_rigid_supports(
        &self,
        pin_forces: &[[f64; 2]],
    ) -> Result<(DVector<f64>, Vec<[f64; 2]>), CrankshaftError> {
        let f = self.load_vector(pin_forces)?;
        let (q, loads) = linalg::solve_restrained(
            &self.k,
            &f,
            &self.support_dofs(),
            "reduced model on rigid supports",
        )?;
        Ok((q, loads.chunks(2).map(|c| [c[0], c[1]]).collect()))
    }

    /// Natural frequencies of the reduced model, Hz ascending (a Rayleigh–Ritz approximation:
    /// each is an upper bound of the full model's).
    pub fn natural_frequencies_hz(&self, supports: Supports) -> Result<Vec<f64>, CrankshaftError> {
        match supports {
            Supports::Free => linalg::frequencies_hz(&self.k, &self.m, "reduced mass matrix"),
            Supports::Rigid => {
                let free = free_dofs(self.n_reduced(), &self.support_dofs());
                linalg::frequencies_hz(
                    &linalg::sub(&self.k, &free, &free),
                    &linalg::sub(&self.m, &free, &free),
                    "reduced mass matrix",
                )
            }
        }
    }
}

fn pin_vector(pin_forces: &[[f64; 2]]) -> DVector<f64> {
    DVector::from_iterator(
        2 * pin_forces.len(),
        pin_forces.iter().flat_map(|f| f.iter().copied()),
    )
}
