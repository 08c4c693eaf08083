//! Greenwood–Tripp asperity contact of two Gaussian rough surfaces.
//!
//! F_n(λ) = (1/√(2π))·∫_λ^∞ (s − λ)ⁿ·exp(−s²/2) ds = E[(X − λ)₊ⁿ], X ~ N(0, 1), λ = h/σ,
//! defined by the integral for every real λ (λ ≤ 0 means the mean planes have crossed).
//!
//! - [`greenwood_tripp_f`]: reference quadrature (adaptive Gauss–Legendre after t = u², which
//!   removes the tⁿ endpoint singularity; ≈1e-14 relative).
//! - [`f52`], [`f52_derivative`]: the hot-path F_{5/2}. A table of ln F_{5/2} and its exact
//!   slope −(5/2)F_{3/2}/F_{5/2} on λ ∈ [−10, 37] with step 1/32, built once — from the
//!   quadrature up to λ = 10, from the logarithm of the asymptotic series below above it —
//!   and interpolated by cubic Hermite (≤ 1e-9 relative; ≤ 1e-6 is required on [−3, 6]).
//!   (Session 16 extended it from [−10, 10]: the series, summed per call, was 5–8 % of a
//!   coupled crank-train run, whose tilted films have λ of 10–40 over much of the land.)
//!   Outside the table the asymptotic series are used, both accurate to rounding there:
//!   λ > 37: F_n = φ(λ)·Σ_k (−1)^k Γ(n+2k+1)/(2^k k! λ^(n+2k+1)) (from e^(−t²/2) expanded
//!   under the Laplace integral), which underflows to 0 near λ ≈ 38 — harmless, since the
//!   asperity pressure there is below 1e-300 Pa;
//!   λ < −10: F_n = Σ_k C(n, 2k)·(2k − 1)!!·|λ|^(n−2k) (the Gaussian moments of (|λ| + X)ⁿ;
//!   the neglected mass below X = λ is < 1e-23).
//!   `f52_derivative` is the derivative of exactly the function `f52` evaluates (the Hermite
//!   interpolant's slope), so Newton Jacobians are consistent; it equals −(5/2)F_{3/2} to ≤ 1e-7.
//! - [`f52_paper_fit`]: the paper's 4.4086e-5·(4 − λ)^6.804. Measured against the exact value
//!   (a property of the fit, kept to reproduce the paper): within 10 % on λ ∈ [0.2, 2.0]
//!   (best 1.6 % low at 1.5, 9.2 % low at 2), 10.7 % low at λ = 0 and about 11 % low on [−1, 0),
//!   35 % low at λ = 2.5 (the exact value is 53 % above the fit), 3.9× low at 3, 57× low at
//!   3.5. All low: the fit under-predicts asperity load.
//! - [`f2_exact`]: closed form of F₂ with erfc.

use super::special::{erfc, gaussian_pdf, integrate};
use std::f64::consts::{FRAC_1_SQRT_2, PI, SQRT_2};
use std::sync::OnceLock;

/// Which F_{5/2} the Greenwood–Tripp pressure uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AsperityModel {
    /// Exact F_{5/2} (tabulated quadrature): the default for design work.
    #[default]
    Exact,
    /// The paper's power-law fit 4.4086e-5·(4 − λ)^6.804, to reproduce the paper (low by up to
    /// 11 % for λ ≤ 2, 35 % at λ = 2.5, 3.9× at λ = 3).
    PaperFit,
}

/// Greenwood–Tripp asperity contact parameters.
///
/// p_a = (16√2/15)·π·(ηβσ)²·√(σ/β)·E*·F_{5/2}(λ), λ = h/σ with h the nominal gap and σ the
/// composite roughness. (The equivalent literature form with (8√2/15)·π uses E′ = 2E*; the
/// factor 2 is applied once, here.)
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    /// Which F_{5/2} to use.
    pub model: AsperityModel,
    /// Effective contact modulus E* in Pa, 1/E* = (1 − ν₁²)/E₁ + (1 − ν₂²)/E₂.
    pub e_star_pa: f64,
    /// Roughness parameter ηβσ (asperity density × radius × σ), dimensionless; paper: 0.04.
    pub eta_beta_sigma: f64,
    /// Asperity slope measure σ/β (σ over asperity radius), dimensionless; paper: 0.001.
    pub sigma_over_beta: f64,
    /// Boundary friction coefficient of the asperity contacts, τ_a = μ_b·p_a; paper: 0.02.
    pub mu_boundary: f64,
}

/// Film parameter below which asperities touch (paper eq. 22), for both models.
pub const CONTACT_LAMBDA: f64 = 4.0;

impl Contact {
    /// Contact with the paper's ηβσ = 0.04, σ/β = 0.001, μ_b = 0.02.
    pub fn new(model: AsperityModel, e_star_pa: f64) -> Self {
        Self {
            model,
            e_star_pa,
            eta_beta_sigma: 0.04,
            sigma_over_beta: 0.001,
            mu_boundary: 0.02,
        }
    }

    /// Pressure coefficient K in Pa with p_a = K·F_{5/2}(λ).
    pub fn coefficient_pa(&self) -> f64 {
        16.0 * SQRT_2 / 15.0
            * PI
            * self.eta_beta_sigma
            * self.eta_beta_sigma
            * self.sigma_over_beta.sqrt()
            * self.e_star_pa
    }

    /// Asperity contact pressure p_a in Pa at nominal gap `h_m` (any sign) and composite
    /// roughness `sigma_m`; 0 for σ ≤ 0 (smooth surfaces carry no asperity load).
    pub fn pressure_pa(&self, h_m: f64, sigma_m: f64) -> f64 {
        if sigma_m <= 0.0 {
            return 0.0;
        }
        let lambda = h_m / sigma_m;
        let f = match self.model {
            AsperityModel::Exact => f52(lambda),
            AsperityModel::PaperFit => f52_paper_fit(lambda),
        };
        self.coefficient_pa() * f
    }

    /// p_a in Pa and its derivative dp_a/dh in Pa/m (for Newton Jacobians); (0, 0) for σ ≤ 0.
    /// The derivative is that of exactly the function [`Contact::pressure_pa`] evaluates.
    pub fn pressure_and_derivative(&self, h_m: f64, sigma_m: f64) -> (f64, f64) {
        if sigma_m <= 0.0 {
            return (0.0, 0.0);
        }
        let lambda = h_m / sigma_m;
        let (f, df) = match self.model {
            AsperityModel::Exact => f52_with_derivative(lambda),
            AsperityModel::PaperFit => paper_fit_with_derivative(lambda),
        };
        let k = self.coefficient_pa();
        (k * f, k * df / sigma_m)
    }

    /// Asperity (boundary) shear stress τ_a = μ_b·p_a in Pa.
    pub fn shear_pa(&self, h_m: f64, sigma_m: f64) -> f64 {
        self.mu_boundary * self.pressure_pa(h_m, sigma_m)
    }

    /// Whether asperities touch: λ = h/σ < 4 (paper eq. 22), the same threshold for both models
    /// so that they agree on what "contact" is. Always false for σ ≤ 0.
    pub fn in_contact(&self, h_m: f64, sigma_m: f64) -> bool {
        sigma_m > 0.0 && h_m / sigma_m < CONTACT_LAMBDA
    }
}

/// Effective contact modulus E* in Pa: 1/E* = (1 − ν₁²)/E₁ + (1 − ν₂²)/E₂.
pub fn effective_modulus_pa(e1_pa: f64, nu1: f64, e2_pa: f64, nu2: f64) -> f64 {
    1.0 / ((1.0 - nu1 * nu1) / e1_pa + (1.0 - nu2 * nu2) / e2_pa)
}

/// Relative accuracy requested from the reference quadrature.
const QUAD_REL_TOL: f64 = 1e-14;
/// Exponent drop of the Gaussian kept by the quadrature: exp(−45) ≈ 3e-20 of the peak.
const QUAD_EXP_RANGE: f64 = 90.0;
/// Below this λ the endpoint s = λ carries no weight and the integrand is smooth in s.
const QUAD_DEEP_LAMBDA: f64 = -9.5;

/// Greenwood–Tripp integral F_n(λ) = (1/√(2π))·∫_λ^∞ (s − λ)ⁿ·exp(−s²/2) ds, by adaptive
/// quadrature (reference implementation, ≈1e-14 relative; a few hundred to a few thousand
/// integrand evaluations). Defined for every real λ; n must be > −1 (NaN otherwise), and the
/// accuracy quoted holds for n ≥ 0 (for −1 < n < 0 the integrand is singular at s = λ).
pub fn greenwood_tripp_f(n: f64, lambda: f64) -> f64 {
    if n.is_nan() || n <= -1.0 || lambda.is_nan() {
        return f64::NAN;
    }
    if lambda == f64::INFINITY {
        return 0.0;
    }
    if lambda == f64::NEG_INFINITY {
        return f64::INFINITY;
    }
    // Upper limit: where the Gaussian has dropped by exp(−45) from its largest value on [λ, ∞).
    let s_peak = lambda.max(0.0);
    let s_hi = (s_peak * s_peak + QUAD_EXP_RANGE).sqrt();
    if lambda > QUAD_DEEP_LAMBDA {
        // t = s − λ = u²: tⁿ dt = 2u^(2n+1) du, smooth at u = 0.
        let p = 2.0 * n + 1.0;
        let g = |u: f64| 2.0 * u.powf(p) * gaussian_pdf(u * u + lambda);
        let u_hi = (s_hi - lambda).sqrt();
        if lambda < 0.0 {
            integrate(g, &[0.0, (-lambda).sqrt(), u_hi], QUAD_REL_TOL)
        } else {
            integrate(g, &[0.0, u_hi], QUAD_REL_TOL)
        }
    } else {
        let g = |s: f64| (s - lambda).powf(n) * gaussian_pdf(s);
        let s_lo = (QUAD_EXP_RANGE).sqrt();
        integrate(g, &[-s_lo, 0.0, s_lo], QUAD_REL_TOL)
    }
}

/// F₂(λ) in closed form: ½(λ² + 1)·erfc(λ/√2) − λ·exp(−λ²/2)/√(2π). For large positive λ the
/// two terms cancel (relative error ≈ λ⁴·1e-16, e.g. 1e-12 at λ = 10).
pub fn f2_exact(lambda: f64) -> f64 {
    0.5 * (lambda * lambda + 1.0) * erfc(lambda * FRAC_1_SQRT_2) - lambda * gaussian_pdf(lambda)
}

/// Paper's fit F_{5/2}(λ) ≈ 4.4086e-5·(4 − λ)^6.804 for λ < 4, else 0.
pub fn f52_paper_fit(lambda: f64) -> f64 {
    paper_fit_with_derivative(lambda).0
}

const PAPER_FIT_C: f64 = 4.4086e-5;
const PAPER_FIT_EXP: f64 = 6.804;

fn paper_fit_with_derivative(lambda: f64) -> (f64, f64) {
    if lambda < CONTACT_LAMBDA {
        let d = CONTACT_LAMBDA - lambda;
        let f = PAPER_FIT_C * d.powf(PAPER_FIT_EXP - 1.0);
        (f * d, -PAPER_FIT_EXP * f)
    } else if lambda.is_nan() {
        (f64::NAN, f64::NAN)
    } else {
        (0.0, 0.0)
    }
}

/// Exact F_{5/2}(λ), fast: tabulated cubic Hermite of ln F inside λ ∈ [−10, 37] (≤ 1e-9
/// relative), asymptotic series outside (module docs). The table is built on first use
/// (≈ 20 ms, 1282 quadratures); a call then costs one `exp` and a cubic (≈ 30 ns).
pub fn f52(lambda: f64) -> f64 {
    f52_with_derivative(lambda).0
}

/// dF_{5/2}/dλ = −(5/2)·F_{3/2}(λ): the derivative of the interpolant [`f52`] evaluates
/// (equal to −(5/2)·F_{3/2} to ≤ 1e-7 relative).
pub fn f52_derivative(lambda: f64) -> f64 {
    f52_with_derivative(lambda).1
}

/// Γ(7/2) = 15√π/8.
const GAMMA_7_2: f64 = 3.323_350_970_447_842_6;
/// Γ(5/2) = 3√π/4.
const GAMMA_5_2: f64 = 1.329_340_388_179_137;

const TABLE_LO: f64 = -10.0;
/// The table's upper end: beyond it F_{5/2} is subnormal (ln F < −708 near λ ≈ 37.2).
const TABLE_HI: f64 = 37.0;
/// Above this the table's nodes come from the asymptotic series (in logarithms, so that they
/// do not underflow), below it from the quadrature.
const QUADRATURE_HI: f64 = 10.0;
const TABLE_STEPS_PER_UNIT: f64 = 32.0;

/// ln F_{5/2} and d ln F_{5/2}/dλ at equally spaced nodes.
struct F52Table {
    ln_f: Vec<f64>,
    dln_f: Vec<f64>,
}

fn f52_table() -> &'static F52Table {
    static TABLE: OnceLock<F52Table> = OnceLock::new();
    TABLE.get_or_init(|| {
        let n = ((TABLE_HI - TABLE_LO) * TABLE_STEPS_PER_UNIT).round() as usize;
        let mut ln_f = Vec::with_capacity(n + 1);
        let mut dln_f = Vec::with_capacity(n + 1);
        for i in 0..=n {
            let lambda = TABLE_LO + i as f64 / TABLE_STEPS_PER_UNIT;
            if lambda <= QUADRATURE_HI {
                let f = greenwood_tripp_f(2.5, lambda);
                let g = greenwood_tripp_f(1.5, lambda);
                ln_f.push(f.ln());
                dln_f.push(-2.5 * g / f);
            } else {
                // F_n = φ(λ)·S_n(λ): ln F = −λ²/2 − ln √(2π) + ln S_{5/2}, and the slope
                // −(5/2)·F_{3/2}/F_{5/2} = −(5/2)·S_{3/2}/S_{5/2}.
                let s52 = large_lambda_series(2.5, GAMMA_7_2, lambda);
                let s32 = large_lambda_series(1.5, GAMMA_5_2, lambda);
                ln_f.push(
                    -0.5 * lambda * lambda - 0.5 * (2.0 * std::f64::consts::PI).ln() + s52.ln(),
                );
                dln_f.push(-2.5 * s32 / s52);
            }
        }
        F52Table { ln_f, dln_f }
    })
}

/// F_{5/2}(λ) and dF_{5/2}/dλ.
pub(crate) fn f52_with_derivative(lambda: f64) -> (f64, f64) {
    if lambda.is_nan() {
        return (f64::NAN, f64::NAN);
    }
    if lambda > TABLE_HI {
        return (
            f_large_lambda(2.5, GAMMA_7_2, lambda),
            -2.5 * f_large_lambda(1.5, GAMMA_5_2, lambda),
        );
    }
    if lambda < TABLE_LO {
        return (
            f_very_negative_lambda(2.5, lambda),
            -2.5 * f_very_negative_lambda(1.5, lambda),
        );
    }
    let table = f52_table();
    let last = table.ln_f.len() - 2;
    let x = (lambda - TABLE_LO) * TABLE_STEPS_PER_UNIT;
    let i = (x.floor() as usize).min(last);
    let t = x - i as f64;
    let h = 1.0 / TABLE_STEPS_PER_UNIT;
    let (l0, l1) = (table.ln_f[i], table.ln_f[i + 1]);
    let (m0, m1) = (table.dln_f[i] * h, table.dln_f[i + 1] * h);
    // Cubic Hermite basis on t ∈ [0, 1].
    let t2 = t * t;
    let t3 = t2 * t;
    let ln_f = (2.0 * t3 - 3.0 * t2 + 1.0) * l0
        + (t3 - 2.0 * t2 + t) * m0
        + (-2.0 * t3 + 3.0 * t2) * l1
        + (t3 - t2) * m1;
    let dln_dt = (6.0 * t2 - 6.0 * t) * l0
        + (3.0 * t2 - 4.0 * t + 1.0) * m0
        + (-6.0 * t2 + 6.0 * t) * l1
        + (3.0 * t2 - 2.0 * t) * m1;
    let f = ln_f.exp();
    (f, f * dln_dt * TABLE_STEPS_PER_UNIT)
}

/// Asymptotic F_n(λ) for large positive λ: φ(λ)·Σ_k (−1)^k Γ(n+2k+1)/(2^k k! λ^(n+2k+1)),
/// summed while the terms decrease. `gamma_n1` = Γ(n + 1).
fn f_large_lambda(n: f64, gamma_n1: f64, lambda: f64) -> f64 {
    let pdf = gaussian_pdf(lambda);
    if pdf == 0.0 {
        return 0.0;
    }
    pdf * large_lambda_series(n, gamma_n1, lambda)
}

/// The series of [`f_large_lambda`] without its factor φ(λ).
fn large_lambda_series(n: f64, gamma_n1: f64, lambda: f64) -> f64 {
    let inv2 = 1.0 / (lambda * lambda);
    let mut term = gamma_n1 / lambda.powf(n + 1.0);
    let mut sum = term;
    for k in 1..200 {
        let kf = k as f64;
        let next = -term * (n + 2.0 * kf - 1.0) * (n + 2.0 * kf) * inv2 / (2.0 * kf);
        if next.abs() >= term.abs() {
            break;
        }
        term = next;
        sum += term;
        if term.abs() < 1e-17 * sum.abs() {
            break;
        }
    }
    sum
}

/// F_n(λ) for λ ≪ 0 from the Gaussian moments of (a + X)ⁿ, a = −λ:
/// Σ_k C(n, 2k)·(2k − 1)!!·a^(n−2k), summed while the terms decrease.
fn f_very_negative_lambda(n: f64, lambda: f64) -> f64 {
    let a = -lambda;
    let inv2 = 1.0 / (a * a);
    let mut term = a.powf(n);
    let mut sum = term;
    for k in 1..200 {
        let kf = k as f64;
        let next = term * (n - 2.0 * kf + 2.0) * (n - 2.0 * kf + 1.0) * inv2 / (2.0 * kf);
        if next.abs() >= term.abs() && k > 1 {
            break;
        }
        term = next;
        sum += term;
        if term.abs() < 1e-17 * sum.abs() {
            break;
        }
    }
    sum
}

#[cfg(test)]
#[allow(clippy::excessive_precision)] // reference values quoted at full published precision
mod tests {
    use super::*;

    /// F_{5/2}, F_{3/2}, F₂ at λ from a 30–40-digit quadrature (mpmath; for λ ≥ 10 in the
    /// Laplace form e^(−λ²/2)/√(2π)·∫tⁿe^(−λt−t²/2)dt, which resolves the 1/λ scale).
    const REF: [(f64, f64, f64, f64); 18] = [
        (-20.0, 1797.2383246620268, 89.52661109945504, 401.0),
        (-10.0, 322.15330720108544, 31.741587709726317, 101.0),
        (
            -5.0,
            60.083558764240675,
            11.349387798006594,
            25.999999980656705,
        ),
        (
            -3.0,
            18.811329832415762,
            5.4183772765116954,
            9.9997965649195131,
        ),
        (
            -1.0,
            2.7555018673794269,
            1.4045974704739524,
            1.9246602166562292,
        ),
        (0.0, 0.61663421899684391, 0.43001999366225977, 0.5),
        (
            0.5,
            0.24040157067407211,
            0.19520360374379063,
            0.20963926002533388,
        ),
        (
            1.0,
            0.080562335570811469,
            0.075668177390975071,
            0.075339783343770753,
        ),
        (
            1.5,
            0.02286305602081809,
            0.024639480307483736,
            0.022847010624951123,
        ),
        (
            2.0,
            0.0054237051974844139,
            0.0066481776235870931,
            0.0057687267145199321,
        ),
        (
            2.5,
            0.0010636889501332787,
            0.0014699382395379915,
            0.0011993223779556366,
        ),
        (
            3.0,
            0.00017087299621442437,
            0.00026396755426946728,
            0.00020343508048692374,
        ),
        (
            3.5,
            2.2312407198234689e-5,
            3.8227077760961096e-5,
            2.7945864560546502e-5,
        ),
        (
            4.0,
            2.3533810525876061e-6,
            4.4391559585392519e-6,
            3.0902081034972542e-6,
        ),
        (
            6.0,
            3.1429685319198841e-11,
            8.2035805898151654e-11,
            4.8445767455118284e-11,
        ),
        (
            8.0,
            1.0339176028096327e-17,
            3.4783997922186912e-17,
            1.8075064471458499e-17,
        ),
        (
            10.0,
            7.5012440039247267e-26,
            3.1012065086731691e-25,
            1.4529276957119803e-25,
        ),
        (
            12.0,
            1.1302527577336462e-35,
            5.553217240644714e-35,
            2.3857971696213262e-35,
        ),
    ];

    fn rel(a: f64, b: f64) -> f64 {
        ((a - b) / b).abs()
    }

    #[test]
    fn published_f52_and_f2_values() {
        // The brief's printed values (5 significant digits) → tolerance 1e-4 relative.
        let f52_vals = [
            (0.0, 0.61663),
            (0.5, 0.24040),
            (1.0, 0.080562),
            (1.5, 0.022863),
            (2.0, 5.4237e-3),
            (2.5, 1.0637e-3),
            (3.0, 1.7087e-4),
            (3.5, 2.2312e-5),
            (4.0, 2.3534e-6),
        ];
        for (l, v) in f52_vals {
            assert!(rel(greenwood_tripp_f(2.5, l), v) < 1e-4, "quad F52({l})");
            assert!(rel(f52(l), v) < 1e-4, "table F52({l})");
        }
        let f2_vals = [
            (0.0, 0.5),
            (1.0, 0.075340),
            (2.0, 5.7687e-3),
            (3.0, 2.0344e-4),
            (4.0, 3.0902e-6),
        ];
        for (l, v) in f2_vals {
            assert!(rel(greenwood_tripp_f(2.0, l), v) < 1e-4, "quad F2({l})");
            assert!(rel(f2_exact(l), v) < 1e-4, "closed F2({l})");
        }
    }

    #[test]
    fn quadrature_matches_high_precision_reference() {
        // 30-digit reference: the quadrature is good to ~1e-14; tolerance 1e-12.
        for (l, f52v, f32v, f2v) in REF {
            assert!(rel(greenwood_tripp_f(2.5, l), f52v) < 1e-12, "F52({l})");
            assert!(rel(greenwood_tripp_f(1.5, l), f32v) < 1e-12, "F32({l})");
            assert!(rel(greenwood_tripp_f(2.0, l), f2v) < 1e-12, "F2({l})");
        }
        // F_n(0) = 2^(n/2)·Γ((n+1)/2)/(2√π) exactly: n = 5/2 with Γ(7/4) = 0.919062526848883.
        let f0 = 2f64.powf(1.25) * 0.919_062_526_848_883_2 / (2.0 * PI.sqrt());
        assert!(rel(greenwood_tripp_f(2.5, 0.0), f0) < 1e-13);
        // Integer n: F₀ = Φ(−λ), F₁ = φ(λ) − λΦ(−λ).
        assert!(rel(greenwood_tripp_f(0.0, 1.3), 0.5 * erfc(1.3 * FRAC_1_SQRT_2)) < 1e-13);
        // Very negative λ: F₂ = λ² + 1 exactly up to the exp(−λ²/2) tail.
        assert!(rel(greenwood_tripp_f(2.0, -1e3), 1e6 + 1.0) < 1e-13);
        assert_eq!(greenwood_tripp_f(2.5, f64::INFINITY), 0.0);
        assert!(greenwood_tripp_f(-1.0, 0.0).is_nan());
    }

    #[test]
    fn quadrature_matches_closed_form_f2() {
        // F₂ by quadrature vs closed form on λ ∈ [−6, 8]. The closed form cancels for λ > 0:
        // its two terms are ~λ⁴/2 times the result, so erfc's ~1e-15 relative error grows to
        // ~1e-11 at λ = 8. Tolerance 1e-13·max(1, λ⁴); the quadrature is ~1e-14 throughout.
        let mut worst: f64 = 0.0;
        for i in 0..=140 {
            let l = -6.0 + 0.1 * i as f64;
            let r = rel(greenwood_tripp_f(2.0, l), f2_exact(l));
            assert!(r < 1e-13 * l.powi(4).max(1.0), "λ={l}: {r:e}");
            worst = worst.max(r);
        }
        println!("F2 quadrature vs closed form: worst {worst:.1e}");
    }

    #[test]
    fn f52_table_matches_quadrature_on_dense_grid() {
        // Required ≤ 1e-6 relative on [−3, 6]; checked on a grid of step 1/1000 that does not
        // hit the nodes. Observed ≈ 1e-10. The derivative against −(5/2)F_{3/2}: ≤ 1e-7.
        let mut worst_f: f64 = 0.0;
        let mut worst_d: f64 = 0.0;
        for i in 0..=9000 {
            let l = -3.0 + 0.001 * i as f64 + 1.7e-5;
            let (f, d) = f52_with_derivative(l);
            worst_f = worst_f.max(rel(f, greenwood_tripp_f(2.5, l)));
            worst_d = worst_d.max(rel(d, -2.5 * greenwood_tripp_f(1.5, l)));
        }
        println!("f52 table: worst rel {worst_f:.2e}, derivative {worst_d:.2e}");
        assert!(worst_f < 1e-6, "f52 worst {worst_f:e}");
        assert!(worst_d < 1e-7, "f52' worst {worst_d:e}");
        // The rest of the table range and beyond it, coarser: 1e-8 relative.
        for i in 0..=300 {
            let l = -15.0 + 0.1 * i as f64 + 3.3e-3;
            let q = greenwood_tripp_f(2.5, l);
            assert!(rel(f52(l), q) < 1e-8, "λ={l}: {} vs {q}", f52(l));
            let q1 = -2.5 * greenwood_tripp_f(1.5, l);
            assert!(rel(f52_derivative(l), q1) < 1e-7, "λ={l}");
        }
    }

    #[test]
    fn f52_outside_the_table_uses_accurate_asymptotics() {
        // Reference values at λ = −20, 12 and the table ends: 1e-12 relative for the series.
        for (l, f52v, f32v, _) in REF {
            if !(TABLE_LO..=TABLE_HI).contains(&l) || l == TABLE_LO || l == TABLE_HI {
                let (f, d) = f52_with_derivative(l);
                assert!(rel(f, f52v) < 1e-9, "F52({l}) = {f}");
                assert!(rel(d, -2.5 * f32v) < 1e-9, "F52'({l}) = {d}");
            }
        }
        assert!(rel(f_large_lambda(2.5, GAMMA_7_2, 12.0), REF[17].1) < 1e-12);
        assert!(rel(f_very_negative_lambda(2.5, -20.0), REF[0].1) < 1e-12);
        // Seamless at the table ends (≤ 1e-9 relative jump).
        for edge in [TABLE_LO, TABLE_HI] {
            let inside = f52(edge);
            let outside = f52(edge + edge.signum() * 1e-12);
            assert!(
                rel(outside, inside) < 1e-9,
                "edge {edge}: {inside} vs {outside}"
            );
        }
        assert_eq!(f52(40.0), 0.0);
        assert!(f52(-1e6) > 0.0 && f52(-1e6).is_finite());
        assert!(f52(f64::NAN).is_nan());
    }

    #[test]
    fn f52_table_above_the_quadrature_matches_the_series() {
        // λ ∈ (10, 37): nodes from the series' logarithm, Hermite in between. ln F is nearly
        // the parabola −λ²/2 there, whose cubic interpolation is exact; the rest (−3.5 ln λ)
        // leaves ≤ h⁴/384·max|(ln F)''''| ≈ 1e-10 relative. Tolerance 1e-9, as the table's.
        for i in 0..=2700 {
            let l = 10.0 + 0.01 * i as f64 + 3.7e-4;
            if l >= TABLE_HI {
                break;
            }
            let (f, d) = f52_with_derivative(l);
            let q = f_large_lambda(2.5, GAMMA_7_2, l);
            let q1 = -2.5 * f_large_lambda(1.5, GAMMA_5_2, l);
            assert!(rel(f, q) < 1e-9, "λ={l}: {f} vs {q}");
            assert!(rel(d, q1) < 1e-9, "λ={l}: {d} vs {q1}");
        }
    }

    #[test]
    fn f52_derivative_matches_finite_difference() {
        // Central difference of f52 with step 1e-5: truncation ~1e-10·F''', rounding ~1e-11/1e-5
        // relative → tolerance 1e-6 relative on [−12, 12].
        for i in 0..=240 {
            let l = -12.0 + 0.1 * i as f64 + 1.3e-3;
            let d = 1e-5;
            let fd = (f52(l + d) - f52(l - d)) / (2.0 * d);
            assert!(
                rel(fd, f52_derivative(l)) < 1e-6,
                "λ={l}: {fd} vs {}",
                f52_derivative(l)
            );
        }
    }

    #[test]
    fn paper_fit_accuracy_is_as_documented() {
        // Measured fit/exact: 0.893 at λ = 0 (10.7 % low), ≥ 0.90 on [0.2, 2.0] (peak 0.98 at
        // 1.5), 0.908 at 2, 0.654 at 2.5, 0.258 at 3 (3.9× low), 0.018 at 3.5. So "within 10 %
        // for λ ≤ 2" holds on [0.2, 2] and within 11 % on [0, 2]; at λ = 2.5 the fit is 35 %
        // low (the exact value is 53 % above the fit), not 60 %. Tolerances: those bands.
        for i in 0..=20 {
            let l = 0.1 * i as f64;
            let r = f52_paper_fit(l) / f52(l);
            let band = if l < 0.2 { 0.11 } else { 0.10 };
            assert!((r - 1.0).abs() < band, "λ={l}: ratio {r}");
        }
        let r25 = f52_paper_fit(2.5) / f52(2.5);
        assert!((0.6..0.7).contains(&r25), "ratio at 2.5: {r25}");
        let r3 = f52(3.0) / f52_paper_fit(3.0);
        assert!((3.5..4.5).contains(&r3), "exact/fit at 3: {r3}");
        println!(
            "paper fit / exact: λ=0 → {:.3}, λ=2 → {:.3}, λ=2.5 → {r25:.3}, λ=3 → 1/{r3:.2}",
            f52_paper_fit(0.0) / f52(0.0),
            f52_paper_fit(2.0) / f52(2.0)
        );
        assert_eq!(f52_paper_fit(4.0), 0.0);
        assert_eq!(f52_paper_fit(5.0), 0.0);
    }

    #[test]
    fn contact_pressure_and_derivative() {
        let e_star = effective_modulus_pa(210e9, 0.3, 210e9, 0.3);
        let sigma = 0.5e-6;
        for model in [AsperityModel::Exact, AsperityModel::PaperFit] {
            let c = Contact::new(model, e_star);
            // K = (16√2/15)π·0.04²·√0.001·E*.
            let k = 16.0 * 2f64.sqrt() / 15.0 * PI * 0.0016 * 0.001f64.sqrt() * e_star;
            assert!(rel(c.coefficient_pa(), k) < 1e-15);
            assert_eq!(c.pressure_pa(1e-6, 0.0), 0.0);
            assert_eq!(c.pressure_and_derivative(-1e-6, 0.0), (0.0, 0.0));
            assert!(!c.in_contact(-1.0, 0.0));
            assert!(c.in_contact(3.999 * sigma, sigma) && !c.in_contact(4.0 * sigma, sigma));
            // dp/dh by central difference in h (step 1e-11 m = 2e-5 σ): 1e-6 relative.
            for h in [-2e-6, -0.3e-6, 0.0, 0.4e-6, 1e-6, 1.9e-6] {
                let (p, dp) = c.pressure_and_derivative(h, sigma);
                assert_eq!(p, c.pressure_pa(h, sigma));
                let d = 1e-11;
                let fd = (c.pressure_pa(h + d, sigma) - c.pressure_pa(h - d, sigma)) / (2.0 * d);
                assert!(rel(fd, dp) < 1e-6, "{model:?} h={h}: {fd} vs {dp}");
                assert!(dp < 0.0);
            }
            assert!((c.shear_pa(0.0, sigma) - 0.02 * c.pressure_pa(0.0, sigma)).abs() < 1e-9);
        }
        // Exact model at λ = 0, steel on steel: K·F52(0) = K·0.61663 (≈ 71 MPa).
        let c = Contact::new(AsperityModel::Exact, e_star);
        let p0 = c.pressure_pa(0.0, sigma);
        assert!(rel(p0, c.coefficient_pa() * 0.616_634_218_996_843_9) < 1e-9);
    }

    #[test]
    fn effective_modulus_steel_on_steel() {
        // E = 210 GPa, ν = 0.3 on both: E* = E/(2(1 − ν²)) = 115.384… GPa (exact up to rounding).
        let e = effective_modulus_pa(210e9, 0.3, 210e9, 0.3);
        assert!(rel(e, 210e9 / (2.0 * 0.91)) < 1e-15);
        assert!((e / 1e9 - 115.384_615_384_615).abs() < 1e-9);
    }

    #[test]
    fn asperity_model_serde_names() {
        // Plain strings in study files: "exact" / "paper_fit".
        #[derive(serde::Deserialize)]
        struct W {
            m: AsperityModel,
        }
        let w: W = serde_json::from_str(r#"{"m":"paper_fit"}"#).unwrap();
        assert_eq!(w.m, AsperityModel::PaperFit);
        assert_eq!(
            serde_json::to_string(&AsperityModel::Exact).unwrap(),
            r#""exact""#
        );
        assert_eq!(AsperityModel::default(), AsperityModel::Exact);
    }
}
