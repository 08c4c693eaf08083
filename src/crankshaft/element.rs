//! The shear-deformable (Timoshenko) two-node beam element in one bending plane.
//!
//! Local DOFs `(w₁, θ₁, w₂, θ₂)`: transverse displacement and cross-section tilt (θ = dw/dz for
//! Euler–Bernoulli) at the left and right node. With Φ = 12EI/(κGA·L²), the stiffness and the
//! consistent mass (translational ρA and rotary ρI parts) are those of the shear-deformable beam
//! of Przemieniecki, *Theory of Matrix Structural Analysis* (McGraw-Hill, 1968), which equal the
//! interdependent-interpolation element of Friedman & Kosmatka, Comput. Struct. 47 (1993)
//! 473–481. The element is exact for
//! the static response of a prismatic piece to nodal loads; Φ = 0 gives the classical cubic
//! Euler–Bernoulli matrices. Its shear strain is constant along the element, so natural
//! frequencies of shear-deformable beams converge as h² (Euler–Bernoulli: h⁴).

/// Φ = 12EI/(κGA·L²), 0 when κGA is infinite.
pub fn shear_parameter(ei: f64, kga: f64, l: f64) -> f64 {
    if kga.is_infinite() {
        0.0
    } else {
        12.0 * ei / (kga * l * l)
    }
}

/// Element stiffness matrix, DOFs `(w₁, θ₁, w₂, θ₂)`:
/// `EI/((1+Φ)L³)·[[12, 6L, −12, 6L], [6L, (4+Φ)L², −6L, (2−Φ)L²], …]`.
pub fn timoshenko_stiffness(ei: f64, kga: f64, l: f64) -> [[f64; 4]; 4] {
    let p = shear_parameter(ei, kga, l);
    let c = ei / ((1.0 + p) * l.powi(3));
    let (l2, a, b) = (l * l, 4.0 + p, 2.0 - p);
    let k = [
        [12.0, 6.0 * l, -12.0, 6.0 * l],
        [6.0 * l, a * l2, -6.0 * l, b * l2],
        [-12.0, -6.0 * l, 12.0, -6.0 * l],
        [6.0 * l, b * l2, -6.0 * l, a * l2],
    ];
    k.map(|row| row.map(|v| c * v))
}

/// Consistent element mass matrix, DOFs `(w₁, θ₁, w₂, θ₂)`: translational inertia `rho_a`
/// (ρA, kg/m) plus rotary inertia `rho_i` (ρI, kg·m), both with the Timoshenko shape functions.
pub fn timoshenko_mass(ei: f64, kga: f64, l: f64, rho_a: f64, rho_i: f64) -> [[f64; 4]; 4] {
    let p = shear_parameter(ei, kga, l);
    let p2 = p * p;
    let d = (1.0 + p) * (1.0 + p);
    // Translational part: ρAL/(210(1+Φ)²)·[…].
    let ct = rho_a * l / (210.0 * d);
    let m11 = 70.0 * p2 + 147.0 * p + 78.0;
    let m12 = (35.0 * p2 + 77.0 * p + 44.0) * l / 4.0;
    let m13 = 35.0 * p2 + 63.0 * p + 27.0;
    let m14 = -(35.0 * p2 + 63.0 * p + 26.0) * l / 4.0;
    let m22 = (7.0 * p2 + 14.0 * p + 8.0) * l * l / 4.0;
    let m24 = -(7.0 * p2 + 14.0 * p + 6.0) * l * l / 4.0;
    let mt = [
        [m11, m12, m13, m14],
        [m12, m22, -m14, m24],
        [m13, -m14, m11, -m12],
        [m14, m24, -m12, m22],
    ];
    // Rotary part: ρI/(30(1+Φ)²L)·[…].
    let cr = rho_i / (30.0 * d * l);
    let r12 = (3.0 - 15.0 * p) * l;
    let r22 = (10.0 * p2 + 5.0 * p + 4.0) * l * l;
    let r24 = (5.0 * p2 - 5.0 * p - 1.0) * l * l;
    let mr = [
        [36.0, r12, -36.0, r12],
        [r12, r22, -r12, r24],
        [-36.0, -r12, 36.0, -r12],
        [r12, r24, -r12, r22],
    ];
    let mut m = [[0.0; 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            m[i][j] = ct * mt[i][j] + cr * mr[i][j];
        }
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_element_cantilever_is_exact() {
        // Clamp node 1, tip load P at node 2: w = PL³/3EI + PL/κGA, θ = PL²/2EI (shear does not
        // tilt the section). The element is exact, so round-off only (1e-12 relative).
        let (ei, kga, l, p) = (1.8e6, 6.0e8, 0.152, 1e4);
        let k = timoshenko_stiffness(ei, kga, l);
        let (a, b, c) = (k[2][2], k[2][3], k[3][3]);
        let det = a * c - b * b;
        let w = c * p / det;
        let t = -b * p / det;
        let w_ref = p * l.powi(3) / (3.0 * ei) + p * l / kga;
        assert!((w - w_ref).abs() < 1e-12 * w_ref, "{w} vs {w_ref}");
        let t_ref = p * l * l / (2.0 * ei);
        assert!((t - t_ref).abs() < 1e-12 * t_ref);
    }

    /// Interdependent shape functions of Friedman & Kosmatka (1993), ξ = z/L: w = Σ N_i q_i,
    /// ψ = Σ P_i q_i, with constant shear strain w' − ψ.
    fn shape(xi: f64, l: f64, p: f64) -> ([f64; 4], [f64; 4], [f64; 4]) {
        let c = 1.0 / (1.0 + p);
        let (x2, x3) = (xi * xi, xi * xi * xi);
        let n = [
            c * (2.0 * x3 - 3.0 * x2 - p * xi + 1.0 + p),
            c * l * (x3 - (2.0 + 0.5 * p) * x2 + (1.0 + 0.5 * p) * xi),
            c * (-2.0 * x3 + 3.0 * x2 + p * xi),
            c * l * (x3 - (1.0 - 0.5 * p) * x2 - 0.5 * p * xi),
        ];
        let psi = [
            c * 6.0 * (x2 - xi) / l,
            c * (3.0 * x2 - (4.0 + p) * xi + 1.0 + p),
            -c * 6.0 * (x2 - xi) / l,
            c * (3.0 * x2 - (2.0 - p) * xi),
        ];
        // dψ/dz.
        let dpsi = [
            c * 6.0 * (2.0 * xi - 1.0) / (l * l),
            c * (6.0 * xi - 4.0 - p) / l,
            -c * 6.0 * (2.0 * xi - 1.0) / (l * l),
            c * (6.0 * xi - 2.0 + p) / l,
        ];
        (n, psi, dpsi)
    }

    #[test]
    fn matrices_equal_the_integrals_of_the_shape_functions() {
        // Independent derivation: M = ∫ ρA NᵀN + ρI PᵀP dz and K = ∫ EI P'ᵀP' + κGA γᵀγ dz with
        // γ = N' − P = −Φ/((1+Φ)L)·(1, L/2, −1, L/2) (constant), by 5-point Gauss–Legendre
        // (exact to degree 9; the integrands are degree ≤ 6). Round-off only (1e-12 relative).
        let (ei, l, ra, ri) = (2.0e5, 0.3, 12.0, 0.4);
        for kga in [1e7, 2e6, f64::INFINITY] {
            let p = shear_parameter(ei, kga, l);
            let gp = [
                (-0.906_179_845_938_664, 0.236_926_885_056_189),
                (-0.538_469_310_105_683, 0.478_628_670_499_366),
                (0.0, 0.568_888_888_888_889),
                (0.538_469_310_105_683, 0.478_628_670_499_366),
                (0.906_179_845_938_664, 0.236_926_885_056_189),
            ];
            let g = -p / ((1.0 + p) * l);
            let gamma = [g, g * 0.5 * l, -g, g * 0.5 * l];
            let (mut m, mut k) = ([[0.0; 4]; 4], [[0.0; 4]; 4]);
            for &(x, w) in &gp {
                let xi = 0.5 * (x + 1.0);
                let (n, psi, dpsi) = shape(xi, l, p);
                let dz = 0.5 * w * l;
                for i in 0..4 {
                    for j in 0..4 {
                        m[i][j] += dz * (ra * n[i] * n[j] + ri * psi[i] * psi[j]);
                        k[i][j] += dz * ei * dpsi[i] * dpsi[j];
                        if kga.is_finite() {
                            k[i][j] += dz * kga * gamma[i] * gamma[j];
                        }
                    }
                }
            }
            let (km, mm) = (
                timoshenko_stiffness(ei, kga, l),
                timoshenko_mass(ei, kga, l, ra, ri),
            );
            let (ks, ms) = (ei / l.powi(3), ra * l);
            for i in 0..4 {
                for j in 0..4 {
                    assert!((km[i][j] - k[i][j]).abs() < 1e-12 * ks, "K[{i}][{j}] Φ={p}");
                    assert!((mm[i][j] - m[i][j]).abs() < 1e-12 * ms, "M[{i}][{j}] Φ={p}");
                }
            }
        }
    }

    #[test]
    fn euler_bernoulli_limit_and_rigid_modes() {
        let (ei, l, ra, ri) = (2.0e5, 0.3, 12.0, 0.01);
        let k = timoshenko_stiffness(ei, f64::INFINITY, l);
        let m = timoshenko_mass(ei, f64::INFINITY, l, ra, ri);
        // Classical cubic element: ρAL/420·[156, 22L, 54, −13L; …].
        let c = ra * l / 420.0;
        assert!((m[0][0] - c * 156.0 - ri * 36.0 / (30.0 * l)).abs() < 1e-12);
        assert!((m[0][3] - (-13.0 * l * c + ri * 3.0 * l / (30.0 * l))).abs() < 1e-12);
        assert!((k[1][1] - 4.0 * ei / l).abs() < 1e-9 && (k[1][3] - 2.0 * ei / l).abs() < 1e-9);
        // Rigid translation (1, 0, 1, 0) and rotation (−L/2, 1, L/2, 1) are stress-free for
        // any Φ; the translation's kinetic mass is ρAL for any Φ.
        for kga in [f64::INFINITY, 1e7, 1e5] {
            let k = timoshenko_stiffness(ei, kga, l);
            let m = timoshenko_mass(ei, kga, l, ra, ri);
            for v in [[1.0, 0.0, 1.0, 0.0], [-0.5 * l, 1.0, 0.5 * l, 1.0]] {
                for row in &k {
                    let f: f64 = row.iter().zip(&v).map(|(a, b)| a * b).sum();
                    assert!(f.abs() < 1e-9 * ei, "rigid mode loaded: {f}");
                }
            }
            let t = [1.0, 0.0, 1.0, 0.0];
            let mut mass = 0.0;
            for i in 0..4 {
                for j in 0..4 {
                    mass += t[i] * m[i][j] * t[j];
                    assert!((m[i][j] - m[j][i]).abs() < 1e-15 && (k[i][j] - k[j][i]).abs() < 1e-6);
                }
            }
            assert!((mass - ra * l).abs() < 1e-12 * ra * l, "mass {mass}");
        }
    }
}
