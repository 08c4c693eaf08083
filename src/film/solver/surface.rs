//! The film thickness over the bearing surface between the cells' centres: the rigid gap at
//! any point, the minimum film (at the edges, inside a cell under an edge relief, between
//! columns in θ) and the contact area across a cell's width.
//!
//! Why here: the solver's fields are values per cell, but a tilted journal's thinnest film is
//! at a bearing edge, half a cell beyond the edge cells' centres, and a relief puts it inside
//! a cell (BENCHMARKS.md, session 21). This module knows the geometry of the gap, not the
//! Reynolds equation.

use super::FilmSolver;
use crate::film::{BearingGeometry, JournalState};

/// The rigid gap of the bearing at angle (cos θ, sin θ) and axial position z, m: the
/// clearance less the journal's displacement there, plus the shell's edge relief.
#[inline(always)]
pub(super) fn nominal_gap(
    g: &BearingGeometry,
    st: &JournalState,
    (cos, sin): (f64, f64),
    z: f64,
) -> f64 {
    g.clearance_m - (st.ex_m + st.tilt_x * z) * cos - (st.ey_m + st.tilt_y * z) * sin
        + g.edge_relief.gap_m(z, g.length_m)
}

impl FilmSolver {
    /// The axial position of the bearing edge next to row `k` of the grid solved on, if any.
    pub(super) fn edge_of_row(&self, k: usize) -> Option<f64> {
        let l = self.problem.geometry.length_m;
        if k == 0 {
            Some(-0.5 * l)
        } else if k + 1 == self.nz && !self.mirror_face {
            Some(0.5 * l)
        } else {
            None
        }
    }

    /// The film thickness at column j's centre angle and axial position z within row k's
    /// cell, m: the rigid gap there plus the cell's deformation (uniform over the cell).
    pub(super) fn surface_gap(&self, st: &JournalState, j: usize, k: usize, z: f64) -> f64 {
        let g = &self.problem.geometry;
        let cs = (self.cos_c[j], self.sin_c[j]);
        let h = self.flow.h_cell[j * self.nz + k];
        nominal_gap(g, st, cs, z) + (h - nominal_gap(g, st, cs, self.z_c[k]))
    }

    /// The share of cell (j, k)'s width where asperities touch (h < 4σ, paper eq. 22), with the
    /// gap taken linear over each half of the cell (exact for a tilted journal on a plain
    /// bore). A centre-value test would count an edge strip narrower than a cell as all or
    /// nothing.
    pub(super) fn contact_fraction(
        &self,
        st: &JournalState,
        j: usize,
        k: usize,
        sigma: f64,
    ) -> f64 {
        if sigma <= 0.0 {
            return 0.0;
        }
        let limit = crate::surface::CONTACT_LAMBDA * sigma;
        let h = self.flow.h_cell[j * self.nz + k];
        let dz = self.cell_width_m();
        let z = self.z_c[k];
        // Far from contact (most cells): the gap falls across half a cell by at most the
        // tilt's slope there plus the relief at the centre (the relief is ≥ 0), so neither
        // end can reach the limit. Spares the two end gaps, with the same answer.
        let g = &self.problem.geometry;
        let slope = (st.tilt_x * self.cos_c[j] + st.tilt_y * self.sin_c[j]).abs();
        if h - slope * 0.5 * dz - g.edge_relief.gap_m(z, g.length_m) >= limit {
            return 0.0;
        }
        // Below `limit` along the segment from gap a to gap b.
        let below = |a: f64, b: f64| {
            let (lo, hi) = (a.min(b), a.max(b));
            if hi < limit {
                1.0
            } else if lo >= limit {
                0.0
            } else {
                (limit - lo) / (hi - lo)
            }
        };
        let (lo, hi) = (
            self.surface_gap(st, j, k, z - 0.5 * dz),
            self.surface_gap(st, j, k, z + 0.5 * dz),
        );
        0.5 * (below(lo, h) + below(h, hi))
    }

    /// The thinnest point of column j over the width of row k and its two neighbours, from the
    /// thinnest cell centre or edge (j, k, z) found among them: (j, row, z). A shell's edge
    /// relief puts the thinnest film of a tilted journal inside the bearing, where the relief
    /// starts, and cell centres miss it by up to tilt·Δz/2. Within a cell the gap is the
    /// rigid gap (linear in z, plus the relief's convex profile) plus one deformation, so it
    /// is convex there and a golden-section search finds its minimum.
    pub(super) fn refine_minimum_in_z(
        &self,
        st: &JournalState,
        (j, k, z): (usize, usize, f64),
    ) -> (usize, usize, f64) {
        let g = &self.problem.geometry;
        if !g.edge_relief.is_active() {
            // Without relief the gap is linear in z within a cell: centres and edges hold
            // the minimum already.
            return (j, k, z);
        }
        let dz = self.cell_width_m();
        let f = |kk: usize, zz: f64| self.surface_gap(st, j, kk, zz);
        let mut best = (f(k, z), k, z);
        for kk in k.saturating_sub(1)..(k + 2).min(self.nz) {
            let (mut a, mut b) = (self.z_c[kk] - 0.5 * dz, self.z_c[kk] + 0.5 * dz);
            for zz in [a, b] {
                let h = f(kk, zz);
                if h < best.0 {
                    best = (h, kk, zz);
                }
            }
            // 40 golden-section steps shrink the cell by 0.618⁴⁰ ≈ 4e-9.
            const R: f64 = 0.618_033_988_749_894_8;
            let (mut x1, mut x2) = (b - R * (b - a), a + R * (b - a));
            let (mut f1, mut f2) = (f(kk, x1), f(kk, x2));
            for _ in 0..40 {
                if f1 <= f2 {
                    b = x2;
                    (x2, f2) = (x1, f1);
                    x1 = b - R * (b - a);
                    f1 = f(kk, x1);
                } else {
                    a = x1;
                    (x1, f1) = (x2, f2);
                    x2 = a + R * (b - a);
                    f2 = f(kk, x2);
                }
            }
            let (h, zz) = if f1 <= f2 { (f1, x1) } else { (f2, x2) };
            if h < best.0 {
                best = (h, kk, zz);
            }
        }
        (j, best.1, best.2)
    }

    /// The minimum film and its angle (rad) from the thinnest column `j` at (row k, z) and its
    /// two neighbours in θ: the vertex of the parabola through them. The gap is smooth in θ
    /// (c − e·cos(θ − φ) for a rigid shell), and its minimum lies between cell centres: the
    /// columns alone overstate it by up to e·Δθ²/8 (60 nm on 64 columns, 4 nm on 240), the
    /// parabola by O(Δθ⁴).
    pub(super) fn refine_minimum_in_theta(
        &self,
        st: &JournalState,
        (j, k, z): (usize, usize, f64),
    ) -> (f64, f64) {
        let nc = self.problem.grid.n_circ;
        let h0 = self.surface_gap(st, j, k, z);
        let theta = j as f64 * self.d_theta;
        if nc < 3 || !h0.is_finite() {
            return (h0, theta);
        }
        let hm = self.surface_gap(st, (j + nc - 1) % nc, k, z);
        let hp = self.surface_gap(st, (j + 1) % nc, k, z);
        let curvature = hp - 2.0 * h0 + hm;
        if curvature.is_nan() || curvature <= 0.0 {
            return (h0, theta);
        }
        // Vertex offset in cells; within half a cell, as h0 is the smallest of the three.
        let t = (0.5 * (hm - hp) / curvature).clamp(-0.5, 0.5);
        let h = h0 + 0.5 * t * (hp - hm) + 0.5 * t * t * curvature;
        (h.min(h0), theta + t * self.d_theta)
    }
}
