//! The asperity contact load of a cell, integrated over the cell's width.
//!
//! Why: a tilted journal closes the gap linearly across the width, and near an edge contact
//! the Greenwood–Tripp pressure falls by a decade per σ of gap. With σ = 0.5 µm and a tilt
//! of 350 µrad (the end bearings of the default engine under firing) it falls by a decade
//! every 1.4 mm, less than a 24 × 240 cell is wide (1.7 mm). The pressure at the cell centre
//! then misses most of the edge strip's load, and the film was not grid-converged: the cell
//! centres approach the edge as the grid is refined and the reported minimum film fell with
//! the axial cell width, at the tilt's slope (BENCHMARKS.md, session 21).
//!
//! Here each cell's load is the average of p_a over the cell's axial extent, where the gap
//! is evaluated exactly at composite Gauss–Legendre points, with its first axial moment (the
//! edge strip's lever arm) and the derivatives the Newton iterations need. The gap is taken
//! at the cell's centre angle: across a cell in θ it varies by e·Δθ²/8 at most near the
//! minimum film (7 nm on 240 cells), against σ/4 or more across the width.
//!
//! This module knows the contact model and a cell's gap profile, not the Reynolds equation.

use crate::surface::Contact;

/// Gauss–Legendre nodes on [−1, 1] (6 points, exact for polynomials of degree 11).
const NODES: [f64; 6] = [
    -0.932_469_514_203_152,
    -0.661_209_386_466_264_5,
    -0.238_619_186_083_196_9,
    0.238_619_186_083_196_9,
    0.661_209_386_466_264_5,
    0.932_469_514_203_152,
];
/// Their weights (sum 2).
const WEIGHTS: [f64; 6] = [
    0.171_324_492_379_170_4,
    0.360_761_573_048_138_6,
    0.467_913_934_572_691,
    0.467_913_934_572_691,
    0.360_761_573_048_138_6,
    0.171_324_492_379_170_4,
];

/// Cells whose smallest gap is this many σ or more take the centre value: there p_a is below
/// 1e-10 of its value at h = 0 (exact model; the paper's fit is zero beyond 4σ), so the
/// switch changes nothing a force balance can see.
const QUADRATURE_LAMBDA: f64 = 6.0;

/// Cells whose gap is this many σ or more carry no asperity load. There the exact model
/// gives p_a = K·F_{5/2}(λ) ≤ 1.4e-53·K (K ≈ 2.4e-4·E*: below 1e-45 Pa for E* up to
/// 3e11 Pa), far below the round-off of any film pressure or of a sum of asperity loads
/// that has a cell nearer contact (F_{5/2} falls by e^(−λ²/2)). Evaluating it (a table and an
/// exponential, or two exponentials and a series past λ = 37) was 4 % of a tilted film's
/// instructions, where most cells are 15σ or more from contact (BENCHMARKS.md, session 26).
/// The paper's fit is zero beyond 4σ anyway.
const NEGLIGIBLE_LAMBDA: f64 = 15.0;

/// Largest change of gap, in σ, across one sub-interval of the composite rule. Six points
/// integrate the Greenwood–Tripp pressure over 2σ to about 1e-7 relative.
const SUBINTERVAL_SIGMA: f64 = 2.0;

/// Most sub-intervals per cell (a change of gap of 32σ across one cell).
const MAX_SUBINTERVALS: usize = 16;

/// The asperity load of one cell: p_a averaged over its width and the moments the force,
/// moment and Newton linearizations need. With s = z − z_c: `p0` = ⟨p_a⟩ (Pa), `p1` =
/// ⟨p_a·s⟩ (Pa·m), `d0` = ⟨dp_a/dh⟩ (Pa/m), `d1` = ⟨dp_a/dh·s⟩ (Pa), `d2` = ⟨dp_a/dh·s²⟩
/// (Pa·m).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct CellAsperity {
    pub p0: f64,
    pub p1: f64,
    pub d0: f64,
    pub d1: f64,
    pub d2: f64,
}

impl CellAsperity {
    /// Every term exactly +0 (the default: a cell beyond the contact's reach).
    #[inline(always)]
    pub fn is_zero(&self) -> bool {
        (self.p0.to_bits() | self.p1.to_bits() | self.d0.to_bits() | self.d1.to_bits())
            | self.d2.to_bits()
            == 0
    }

    /// A cell of uniform gap `h`: the centre value, no moments.
    pub fn uniform(contact: &Contact, h: f64, sigma: f64) -> Self {
        if h >= NEGLIGIBLE_LAMBDA * sigma {
            return Self::default();
        }
        let (p0, d0) = contact.pressure_and_derivative(h, sigma);
        Self {
            p0,
            d0,
            ..Self::default()
        }
    }

    /// A cell centred at `z_c` of width `dz` whose gap at axial position z is `gap(z)` (m).
    /// `h_c` = gap(z_c); `slack` (m) bounds how far below h_c the gap falls inside the cell
    /// (it spares the gap's evaluation at the cell's ends where h_c − slack is far from
    /// contact).
    pub fn over_width(
        contact: &Contact,
        sigma: f64,
        gap: impl Fn(f64) -> f64,
        (z_c, dz, h_c, slack): (f64, f64, f64, f64),
    ) -> Self {
        if sigma <= 0.0 {
            return Self::default();
        }
        if h_c - slack >= QUADRATURE_LAMBDA * sigma {
            return Self::uniform(contact, h_c, sigma);
        }
        let (lo, hi) = (gap(z_c - 0.5 * dz), gap(z_c + 0.5 * dz));
        if lo.min(hi).min(h_c) >= QUADRATURE_LAMBDA * sigma {
            return Self::uniform(contact, h_c, sigma);
        }
        let spread = (hi - lo).abs() / sigma;
        let m = ((spread / SUBINTERVAL_SIGMA).ceil() as usize).clamp(1, MAX_SUBINTERVALS);
        let sub = dz / m as f64;
        let mut out = Self::default();
        for i in 0..m {
            let centre = -0.5 * dz + (i as f64 + 0.5) * sub;
            for (x, w) in NODES.iter().zip(WEIGHTS) {
                let s = centre + 0.5 * sub * x;
                let (p, d) = contact.pressure_and_derivative(gap(z_c + s), sigma);
                // Weight of the point in the cell average.
                let w = 0.5 * w / m as f64;
                out.p0 += w * p;
                out.p1 += w * p * s;
                out.d0 += w * d;
                out.d1 += w * d * s;
                out.d2 += w * d * s * s;
            }
        }
        out
    }

    /// The cell's load on the journal per unit area, in the rows of
    /// [`super::FilmSolver::total_load`] (F_x, F_y, M_x, M_y) at angle (cos, sin) and centre
    /// `z_c`: ∫ p_a·(1, z)·(cos, sin).
    pub fn load(&self, (cc, sc): (f64, f64), z_c: f64) -> [f64; 4] {
        let m = z_c * self.p0 + self.p1;
        [self.p0 * cc, self.p0 * sc, m * cc, m * sc]
    }

    /// The derivative of [`Self::load`] in the journal state (e_x, e_y, γ_x, γ_y), through the
    /// gap h = c − (e_x + γ_x·z)·cos − (e_y + γ_y·z)·sin at fixed film (one cell's part of
    /// [`StiffnessSum`]).
    #[cfg(test)]
    pub fn stiffness(&self, (cc, sc): (f64, f64), z_c: f64) -> [[f64; 4]; 4] {
        let mut sum = StiffnessSum::default();
        sum.add(self, (cc, sc), z_c, 1.0);
        sum.matrix()
    }

    /// The derivative of [`Self::load`] in a uniform change of the cell's gap (the elastic
    /// shell's own-pressure deformation, uniform over the cell).
    pub fn gap_response(&self, (cc, sc): (f64, f64), z_c: f64) -> [f64; 4] {
        let m = z_c * self.d0 + self.d1;
        [self.d0 * cc, self.d0 * sc, m * cc, m * sc]
    }
}

/// The asperity load's stiffness in the journal state summed over cells.
///
/// Rows (cos, sin, z·cos, z·sin) and the gap's state derivatives −(cos, sin, z·cos, z·sin)
/// are both u·(1 or z) with u = (cos, sin), so entry (r, s) of a cell's stiffness is
/// −u_r·u_s·G with G one of ⟨dp_a/dh⟩, ⟨dp_a/dh·z⟩, ⟨dp_a/dh·z²⟩. Nine sums (three products of
/// u, three G) carry the whole 4 × 4 matrix: the bordered linearization visits every cell.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct StiffnessSum {
    /// [cos², cos·sin, sin²] × [G₀₀, G₀₁, G₁₁].
    s: [[f64; 3]; 3],
}

impl StiffnessSum {
    /// A cell's G₀₀, G₀₁, G₁₁ about the mid-plane (centre z_c): summed over a column of
    /// cells, they go to [`Self::add_column`] once.
    #[inline(always)]
    pub fn moments(a: &CellAsperity, z_c: f64) -> [f64; 3] {
        let g01 = z_c * a.d0 + a.d1;
        [a.d0, g01, z_c * (g01 + a.d1) + a.d2]
    }

    /// Adds a column of cells at angle (cos, sin) with summed [`Self::moments`] `g`, weighted
    /// by `w` (a cell's area).
    #[inline(always)]
    pub fn add_column(&mut self, (cc, sc): (f64, f64), g: [f64; 3], w: f64) {
        let uu = [cc * cc * w, cc * sc * w, sc * sc * w];
        for (row, u) in self.s.iter_mut().zip(uu) {
            for (x, gi) in row.iter_mut().zip(g) {
                *x += u * gi;
            }
        }
    }

    /// Adds one cell at angle (cos, sin) and centre z_c, weighted by `w` (its area).
    #[inline(always)]
    pub fn add(&mut self, a: &CellAsperity, cs: (f64, f64), z_c: f64, w: f64) {
        self.add_column(cs, Self::moments(a, z_c), w);
    }

    /// The 4 × 4 stiffness d(F_x, F_y, M_x, M_y)/d(e_x, e_y, γ_x, γ_y).
    pub fn matrix(&self) -> [[f64; 4]; 4] {
        let mut k = [[0.0; 4]; 4];
        for (r, row) in k.iter_mut().enumerate() {
            for (c, x) in row.iter_mut().enumerate() {
                // Trig product index: xx, xy or yy; G index: which of r, c are moment/tilt.
                let p = (r % 2) + (c % 2);
                let g = (r / 2) + (c / 2);
                *x = -self.s[p][g];
            }
        }
        k
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::surface::{effective_modulus_pa, AsperityModel};

    fn contact() -> Contact {
        Contact::new(
            AsperityModel::Exact,
            effective_modulus_pa(210e9, 0.3, 90e9, 0.33),
        )
    }

    /// Reference ⟨f⟩ over the cell by the composite midpoint rule on 20 000 points (its error,
    /// ~(Δs)²·f''/24 with Δs = dz/20 000, is below 1e-8 relative here).
    fn midpoint_average(f: impl Fn(f64) -> f64, dz: f64) -> f64 {
        let n = 20_000;
        (0..n)
            .map(|i| f(-0.5 * dz + (i as f64 + 0.5) * dz / n as f64))
            .sum::<f64>()
            / n as f64
    }

    #[test]
    fn a_linear_gap_across_an_edge_contact_integrates_to_the_fine_reference() {
        // 5 mm cell (8 cells over 40 mm), tilt 350 µrad: the gap changes by 3.5σ across it.
        let (ct, sigma, dz, z_c) = (contact(), 0.5e-6, 5e-3, 17.5e-3);
        let gap = |z: f64| 0.3e-6 - 350e-6 * (z - z_c);
        let a = CellAsperity::over_width(&ct, sigma, gap, (z_c, dz, gap(z_c), f64::INFINITY));
        let p = |s: f64| ct.pressure_pa(gap(z_c + s), sigma);
        let d = |s: f64| ct.pressure_and_derivative(gap(z_c + s), sigma).1;
        let refs = [
            (a.p0, midpoint_average(p, dz)),
            (a.p1, midpoint_average(|s| p(s) * s, dz)),
            (a.d0, midpoint_average(d, dz)),
            (a.d1, midpoint_average(|s| d(s) * s, dz)),
            (a.d2, midpoint_average(|s| d(s) * s * s, dz)),
        ];
        for (got, want) in refs {
            // The composite six-point rule over ≤ 2σ is good to ~1e-7; the reference to 1e-8.
            assert!(
                (got - want).abs() <= 1e-6 * want.abs(),
                "{got} against {want}"
            );
        }
        // The centre value misses most of the edge strip's load: the reason for all this.
        let centre = ct.pressure_pa(gap(z_c), sigma);
        assert!(a.p0 > 1.5 * centre, "{} against {centre}", a.p0);
    }

    #[test]
    fn a_uniform_gap_gives_the_centre_value_and_no_moment() {
        let (ct, sigma, dz, z_c) = (contact(), 0.5e-6, 2e-3, -5e-3);
        let a = CellAsperity::over_width(&ct, sigma, |_| 0.4e-6, (z_c, dz, 0.4e-6, f64::INFINITY));
        let u = CellAsperity::uniform(&ct, 0.4e-6, sigma);
        // Weights sum to one up to round-off; the odd moment cancels to round-off.
        assert!((a.p0 - u.p0).abs() <= 1e-13 * u.p0);
        assert!((a.d0 - u.d0).abs() <= 1e-13 * u.d0.abs());
        assert!(a.p1.abs() <= 1e-13 * u.p0 * dz);
        // ⟨s²⟩ = dz²/12 exactly for the rule (degree 2 ≤ 11).
        assert!((a.d2 - u.d0 * dz * dz / 12.0).abs() <= 1e-12 * (u.d0 * dz * dz).abs());
    }

    #[test]
    fn stiffness_is_the_derivative_of_the_load() {
        // Central differences of load() in each state variable through the gap of a tilted
        // journal, against stiffness(): the same integrals, differentiated by hand.
        let (ct, sigma, dz, z_c) = (contact(), 0.5e-6, 3e-3, 15e-3);
        let (cc, sc) = (0.3f64, -0.954f64);
        let c = 55e-6;
        let at = |st: [f64; 4]| {
            let gap = |z: f64| c - (st[0] + st[2] * z) * cc - (st[1] + st[3] * z) * sc;
            CellAsperity::over_width(&ct, sigma, gap, (z_c, dz, gap(z_c), f64::INFINITY))
        };
        let s0 = [-16e-6, 54e-6, -2e-4, 3e-4];
        let k = at(s0).stiffness((cc, sc), z_c);
        for s in 0..4 {
            let step = if s < 2 { 1e-10 } else { 1e-8 };
            let (mut up, mut dn) = (s0, s0);
            up[s] += step;
            dn[s] -= step;
            let (lu, ld) = (at(up).load((cc, sc), z_c), at(dn).load((cc, sc), z_c));
            for r in 0..4 {
                let fd = (lu[r] - ld[r]) / (2.0 * step);
                // Central differences: O(step²) truncation, round-off ~1e-16·|load|/step.
                let scale = k[r][s].abs().max(1e-3 * k[r][0].abs().max(k[r][1].abs()));
                assert!(
                    (fd - k[r][s]).abs() <= 1e-5 * scale,
                    "row {r} col {s}: {fd} against {}",
                    k[r][s]
                );
            }
        }
    }
}
