//! The assembled finite-element model of the equivalent beam: node layout, DOF map, K, M, the
//! pin-load matrix, the static solution on rigid supports and natural frequencies.

use nalgebra::{DMatrix, DVector};

use super::data::{check_pin_forces, BeamModelOptions, BeamSegment, CrankshaftBeam};
use super::element::{timoshenko_mass, timoshenko_stiffness};
use super::linalg;
use super::CrankshaftError;

/// What a node of the beam mesh is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NodeKind {
    /// Centre of main journal `j` (0 = MB1, free end).
    Journal(usize),
    /// Crank-pin centre of throw `k` (0 = cylinder 1).
    Pin(usize),
    /// A segment boundary or a subdivision node.
    Inner,
}

/// One node of the beam mesh.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BeamNode {
    /// Axial position, m (the origin of [`CrankshaftBeam::journal_z_m`]).
    pub z_m: f64,
    /// What the node is.
    pub kind: NodeKind,
}

/// Indices of a node's DOFs in a displacement vector. The tilts are `[tilt_x, tilt_y]`; the
/// element on the node's left uses `tilt_left`, the one on its right `tilt_right`. They are the
/// same indices except at a hinged journal.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NodeDofs {
    /// Displacement u_x.
    pub ux: usize,
    /// Displacement u_y.
    pub uy: usize,
    /// Tilts seen by the element on the left (towards MB1).
    pub tilt_left: [usize; 2],
    /// Tilts seen by the element on the right (towards MB7).
    pub tilt_right: [usize; 2],
}

impl NodeDofs {
    /// The node's distinct DOF indices: ux, uy, left tilts, then right tilts if separate.
    pub fn indices(&self) -> Vec<usize> {
        let mut v = vec![self.ux, self.uy, self.tilt_left[0], self.tilt_left[1]];
        if self.tilt_right != self.tilt_left {
            v.extend(self.tilt_right);
        }
        v
    }

    /// True when the node is hinged (separate left and right tilts).
    pub fn is_hinged(&self) -> bool {
        self.tilt_right != self.tilt_left
    }
}

/// Displacement of one node, read from a full displacement vector.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NodeDisplacement {
    /// [u_x, u_y], m.
    pub u_m: [f64; 2],
    /// Tilts [de_x/dz, de_y/dz] seen by the element on the left, rad (m/m).
    pub tilt_left: [f64; 2],
    /// Tilts seen by the element on the right, rad (m/m).
    pub tilt_right: [f64; 2],
}

impl NodeDisplacement {
    /// Mean of the left and right tilts (the tilt itself at an unhinged node), rad.
    pub fn tilt(&self) -> [f64; 2] {
        [
            0.5 * (self.tilt_left[0] + self.tilt_right[0]),
            0.5 * (self.tilt_left[1] + self.tilt_right[1]),
        ]
    }
}

/// The mesh: nodes in axial order and their DOFs in the full model.
#[derive(Clone, Debug, PartialEq)]
pub struct BeamLayout {
    /// Nodes, ordered by z.
    pub nodes: Vec<BeamNode>,
    /// DOFs of each node (same index as `nodes`).
    pub dofs: Vec<NodeDofs>,
    /// Number of DOFs of the full model.
    pub n_dofs: usize,
    journal_nodes: Vec<usize>,
    pin_nodes: Vec<usize>,
}

impl BeamLayout {
    /// Node index of main journal `j` (0 = MB1).
    ///
    /// # Panics
    /// If `j` is not a journal.
    pub fn journal_node(&self, j: usize) -> usize {
        self.journal_nodes[j]
    }

    /// Node index of the pin of throw `k`.
    ///
    /// # Panics
    /// If `k` is not a throw.
    pub fn pin_node(&self, k: usize) -> usize {
        self.pin_nodes[k]
    }

    /// Number of main journals.
    pub fn n_journals(&self) -> usize {
        self.journal_nodes.len()
    }

    /// Number of throws.
    pub fn n_throws(&self) -> usize {
        self.pin_nodes.len()
    }

    /// The support DOFs of rigid main bearings, [ux, uy] of each journal in journal order.
    pub fn support_dofs(&self) -> Vec<usize> {
        self.journal_nodes
            .iter()
            .flat_map(|&n| [self.dofs[n].ux, self.dofs[n].uy])
            .collect()
    }

    /// Displacement of `node` from a full displacement vector `u`.
    ///
    /// # Panics
    /// If `node` is out of range or `u` is shorter than [`BeamLayout::n_dofs`].
    pub fn node_displacement(&self, u: &DVector<f64>, node: usize) -> NodeDisplacement {
        let d = &self.dofs[node];
        NodeDisplacement {
            u_m: [u[d.ux], u[d.uy]],
            tilt_left: [u[d.tilt_left[0]], u[d.tilt_left[1]]],
            tilt_right: [u[d.tilt_right[0]], u[d.tilt_right[1]]],
        }
    }
}

/// Result of a static solve on rigid supports.
#[derive(Clone, Debug, PartialEq)]
pub struct StaticSolution {
    /// Full displacement vector (zero at the support DOFs), m and rad.
    pub displacement: DVector<f64>,
    /// Per journal, the force the journal puts on its rigid support (the bearing load,
    /// [Fx, Fy] N); the reaction on the shaft is its negative. Σ = Σ pin forces.
    pub bearing_loads: Vec<[f64; 2]>,
}

/// Supports for an eigenvalue analysis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Supports {
    /// No supports: four rigid-body modes at 0 Hz (two translations, two tilts).
    Free,
    /// Rigid main bearings: u_x = u_y = 0 at every journal, tilts free.
    Rigid,
}

/// The assembled beam model (full, unreduced).
///
/// DOFs per node: u_x, u_y, tilt_x, tilt_y (see the module doc for the tilt convention), plus a
/// second tilt pair at each hinged inner journal. x–z and y–z bending are uncoupled and use
/// the same element matrices (isotropic sections).
#[derive(Clone, Debug)]
pub struct CrankshaftModel {
    /// Mesh and DOF map.
    pub layout: BeamLayout,
    /// Stiffness matrix, N/m, N/rad, N·m/rad blocks. Free–free: singular (rigid-body modes).
    pub k: DMatrix<f64>,
    /// Consistent mass matrix (translational + rotary inertia), kg, kg·m, kg·m².
    pub m: DMatrix<f64>,
    /// Pin-load matrix P (n_dofs × 2·n_throws): the nodal force vector is f = P·p with
    /// p = [F₁x, F₁y, F₂x, F₂y, …], F_k the force on throw k's pin (N).
    pub load_matrix: DMatrix<f64>,
    /// Whether the inner journals are hinged.
    pub hinged_at_journals: bool,
}

/// One element before assembly: end nodes and properties.
struct Element {
    a: usize,
    b: usize,
    length_m: f64,
    seg: BeamSegment,
}

impl CrankshaftModel {
    /// Meshes and assembles `beam`: nodes at every journal centre, every pin centre, every
    /// segment boundary, and `elements_per_segment − 1` more inside each piece.
    pub fn new(beam: &CrankshaftBeam, options: &BeamModelOptions) -> Result<Self, CrankshaftError> {
        beam.validate()?;
        options.validate()?;
        let nj = beam.n_journals();
        let hinged = options.hinged_at_journals;
        let mut nodes: Vec<BeamNode> = Vec::new();
        let mut dofs: Vec<NodeDofs> = Vec::new();
        let mut n_dofs = 0usize;
        let mut add_node = |z: f64, kind: NodeKind, nodes: &mut Vec<BeamNode>| {
            let base = n_dofs;
            let hinge = hinged && matches!(kind, NodeKind::Journal(j) if j > 0 && j + 1 < nj);
            let left = [base + 2, base + 3];
            let right = if hinge { [base + 4, base + 5] } else { left };
            n_dofs += if hinge { 6 } else { 4 };
            nodes.push(BeamNode { z_m: z, kind });
            dofs.push(NodeDofs {
                ux: base,
                uy: base + 1,
                tilt_left: left,
                tilt_right: right,
            });
            nodes.len() - 1
        };
        let mut journal_nodes = vec![add_node(
            beam.journal_z_m[0],
            NodeKind::Journal(0),
            &mut nodes,
        )];
        let mut pin_nodes = Vec::with_capacity(beam.n_throws());
        let mut elements: Vec<Element> = Vec::new();
        let n_sub = options.elements_per_segment;
        for (k, t) in beam.throws.iter().enumerate() {
            let (z0, z1) = (beam.journal_z_m[k], beam.journal_z_m[k + 1]);
            let tol = 1e-9 * (z1 - z0);
            // Pieces (start, end, segment) with the pin position as an extra cut.
            let mut cuts: Vec<(f64, f64, BeamSegment)> = Vec::new();
            let mut z = z0;
            for (s, seg) in t.segments.iter().enumerate() {
                let end = if s + 1 == t.segments.len() {
                    z1
                } else {
                    z + seg.length_m
                };
                if t.pin_z_m > z + tol && t.pin_z_m < end - tol {
                    cuts.push((z, t.pin_z_m, *seg));
                    cuts.push((t.pin_z_m, end, *seg));
                } else {
                    cuts.push((z, end, *seg));
                }
                z = end;
            }
            let mut prev = *journal_nodes.last().expect("journal 0 exists");
            let mut pin_node = None;
            for (c, &(za, zb, seg)) in cuts.iter().enumerate() {
                let h = (zb - za) / n_sub as f64;
                for e in 0..n_sub {
                    let last = e + 1 == n_sub;
                    let node = if last && c + 1 == cuts.len() {
                        let n = add_node(z1, NodeKind::Journal(k + 1), &mut nodes);
                        journal_nodes.push(n);
                        n
                    } else if last && pin_node.is_none() && (zb - t.pin_z_m).abs() <= tol {
                        let n = add_node(zb, NodeKind::Pin(k), &mut nodes);
                        pin_node = Some(n);
                        n
                    } else {
                        let zn = if last { zb } else { za + (e + 1) as f64 * h };
                        add_node(zn, NodeKind::Inner, &mut nodes)
                    };
                    elements.push(Element {
                        a: prev,
                        b: node,
                        length_m: h,
                        seg,
                    });
                    prev = node;
                }
            }
            pin_nodes.push(pin_node.ok_or_else(|| CrankshaftError::Invalid {
                field: format!("throws[{k}].pin_z_m"),
                value: t.pin_z_m,
                allowed: "strictly inside the span".into(),
            })?);
        }

        let mut kmat = DMatrix::zeros(n_dofs, n_dofs);
        let mut mmat = DMatrix::zeros(n_dofs, n_dofs);
        for el in &elements {
            let s = &el.seg;
            let ke =
                timoshenko_stiffness(s.bending_stiffness_nm2, s.shear_stiffness_n, el.length_m);
            let me = timoshenko_mass(
                s.bending_stiffness_nm2,
                s.shear_stiffness_n,
                el.length_m,
                s.mass_per_length_kg_m,
                s.rotary_inertia_kg_m,
            );
            let (da, db) = (&dofs[el.a], &dofs[el.b]);
            for plane in 0..2 {
                let (wa, wb) = if plane == 0 {
                    (da.ux, db.ux)
                } else {
                    (da.uy, db.uy)
                };
                let idx = [wa, da.tilt_right[plane], wb, db.tilt_left[plane]];
                for i in 0..4 {
                    for j in 0..4 {
                        kmat[(idx[i], idx[j])] += ke[i][j];
                        mmat[(idx[i], idx[j])] += me[i][j];
                    }
                }
            }
        }
        let nt = beam.n_throws();
        let mut load = DMatrix::zeros(n_dofs, 2 * nt);
        for (k, &n) in pin_nodes.iter().enumerate() {
            load[(dofs[n].ux, 2 * k)] = 1.0;
            load[(dofs[n].uy, 2 * k + 1)] = 1.0;
        }
        Ok(Self {
            layout: BeamLayout {
                nodes,
                dofs,
                n_dofs,
                journal_nodes,
                pin_nodes,
            },
            k: kmat,
            m: mmat,
            load_matrix: load,
            hinged_at_journals: hinged,
        })
    }

    /// Number of DOFs.
    pub fn n_dofs(&self) -> usize {
        self.layout.n_dofs
    }

    /// Nodal force vector f = P·p of the pin forces (`pin_forces[k]` = [Fx, Fy] on throw k, N).
    pub fn load_vector(&self, pin_forces: &[[f64; 2]]) -> Result<DVector<f64>, CrankshaftError> {
        check_pin_forces(pin_forces, self.layout.n_throws())?;
        let p = DVector::from_iterator(
            2 * pin_forces.len(),
            pin_forces.iter().flat_map(|f| f.iter().copied()),
        );
        Ok(&self.load_matrix * p)
    }

    /// Static deflection and bearing loads on rigid supports (u_x = u_y = 0 at every journal;
    /// tilts free, so no support moments) under the pin forces.
    ///
    /// # Errors
    /// Bad pin forces; [`CrankshaftError::Singular`] if the supported stiffness is not
    /// positive definite (cannot happen for valid data).
    pub fn static_rigid_supports(
        &self,
        pin_forces: &[[f64; 2]],
    ) -> Result<StaticSolution, CrankshaftError> {
        let f = self.load_vector(pin_forces)?;
        let restrained = self.layout.support_dofs();
        let (u, loads) =
            linalg::solve_restrained(&self.k, &f, &restrained, "full model on rigid supports")?;
        Ok(StaticSolution {
            displacement: u,
            bearing_loads: loads.chunks(2).map(|c| [c[0], c[1]]).collect(),
        })
    }

    /// All natural frequencies (Hz, ascending; each appears twice, once per bending plane).
    ///
    /// # Errors
    /// [`CrankshaftError::Singular`] if M is not positive definite.
    pub fn natural_frequencies_hz(&self, supports: Supports) -> Result<Vec<f64>, CrankshaftError> {
        match supports {
            Supports::Free => linalg::frequencies_hz(&self.k, &self.m, "full mass matrix"),
            Supports::Rigid => {
                let free = free_dofs(self.n_dofs(), &self.layout.support_dofs());
                linalg::frequencies_hz(
                    &linalg::sub(&self.k, &free, &free),
                    &linalg::sub(&self.m, &free, &free),
                    "full mass matrix",
                )
            }
        }
    }
}

/// The complement of `restrained` in 0..n, ascending.
pub(crate) fn free_dofs(n: usize, restrained: &[usize]) -> Vec<usize> {
    let mut is_r = vec![false; n];
    for &r in restrained {
        is_r[r] = true;
    }
    (0..n).filter(|&i| !is_r[i]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mesh_has_the_promised_nodes_and_dofs() {
        let b = CrankshaftBeam::default();
        for hinged in [false, true] {
            for n_sub in [1, 3] {
                let o = BeamModelOptions {
                    hinged_at_journals: hinged,
                    elements_per_segment: n_sub,
                };
                let m = CrankshaftModel::new(&b, &o).unwrap();
                let l = &m.layout;
                // Per span: 5 segments, the pin splits the middle one → 6 pieces × n_sub nodes.
                assert_eq!(l.nodes.len(), 1 + 6 * 6 * n_sub);
                assert_eq!(m.n_dofs(), 4 * l.nodes.len() + if hinged { 10 } else { 0 });
                for j in 0..7 {
                    let n = l.journal_node(j);
                    assert_eq!(l.nodes[n].kind, NodeKind::Journal(j));
                    assert!((l.nodes[n].z_m - b.journal_z_m[j]).abs() < 1e-15);
                    assert_eq!(l.dofs[n].is_hinged(), hinged && (1..6).contains(&j));
                }
                for k in 0..6 {
                    let n = l.pin_node(k);
                    assert_eq!(l.nodes[n].kind, NodeKind::Pin(k));
                    assert!((l.nodes[n].z_m - b.throws[k].pin_z_m).abs() < 1e-12);
                }
                assert!(l.nodes.windows(2).all(|w| w[1].z_m > w[0].z_m));
            }
        }
    }

    #[test]
    fn pin_on_a_segment_boundary_reuses_the_node() {
        // Two segments meeting exactly at the pin: no split, the boundary node is the pin.
        let seg = BeamSegment {
            length_m: 0.5,
            bending_stiffness_nm2: 1e5,
            shear_stiffness_n: 1e8,
            mass_per_length_kg_m: 10.0,
            rotary_inertia_kg_m: 0.01,
        };
        let b = CrankshaftBeam {
            journal_z_m: vec![0.0, 1.0],
            throws: vec![super::super::ThrowSpan {
                pin_z_m: 0.5,
                segments: vec![seg, seg],
            }],
        };
        let m = CrankshaftModel::new(&b, &BeamModelOptions::default()).unwrap();
        assert_eq!(m.layout.nodes.len(), 3);
        assert_eq!(m.layout.pin_node(0), 1);
    }
}
