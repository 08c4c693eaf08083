//! Special functions and quadrature used by the rough-surface models.
//!
//! - [`erf`] / [`erfc`]: W. J. Cody, "Rational Chebyshev approximations for the error function",
//!   Math. Comp. 23 (1969) 631–638 (the SPECFUN `CALERF` coefficient sets, three intervals
//!   |x| ≤ 0.46875, ≤ 4, > 4). Relative error below 1e-15 in both functions for every x where the
//!   result is a normal f64; `erfc` underflows to 0 for x ≥ 26.543 (true value < 1e-296).
//! - [`gaussian_cdf`]: Φ(x) = ½·erfc(−x/√2), accurate in relative terms in the lower tail.
//! - `integrate`: adaptive composite 20-point Gauss–Legendre (interval bisection, error estimated
//!   from the difference between one panel and its two halves), nodes computed once by Newton
//!   iteration on the Legendre recurrence.

use std::f64::consts::{FRAC_1_SQRT_2, PI};
use std::sync::OnceLock;

/// 1/√π.
const FRAC_1_SQRT_PI: f64 = 0.564_189_583_547_756_3;
/// 1/√(2π).
pub(crate) const FRAC_1_SQRT_2PI: f64 = 0.398_942_280_401_432_7;

// Cody (1969) coefficients as published in SPECFUN CALERF.
// A/B: erf on |x| ≤ 0.46875; C/D: exp(x²)·erfc on (0.46875, 4]; P/Q: asymptotic erfc on (4, ∞).
#[allow(clippy::excessive_precision)]
const A: [f64; 5] = [
    3.161_123_743_870_565_60e0,
    1.138_641_541_510_501_56e2,
    3.774_852_376_853_020_21e2,
    3.209_377_589_138_469_47e3,
    1.857_777_061_846_031_53e-1,
];
#[allow(clippy::excessive_precision)]
const B: [f64; 4] = [
    2.360_129_095_234_412_09e1,
    2.440_246_379_344_441_73e2,
    1.282_616_526_077_372_28e3,
    2.844_236_833_439_170_62e3,
];
#[allow(clippy::excessive_precision)]
const C: [f64; 9] = [
    5.641_884_969_886_700_89e-1,
    8.883_149_794_388_375_94e0,
    6.611_919_063_714_162_95e1,
    2.986_351_381_974_001_31e2,
    8.819_522_212_417_690_90e2,
    1.712_047_612_634_070_58e3,
    2.051_078_377_826_071_47e3,
    1.230_339_354_797_997_25e3,
    2.153_115_354_744_038_46e-8,
];
#[allow(clippy::excessive_precision)]
const D: [f64; 8] = [
    1.574_492_611_070_983_47e1,
    1.176_939_508_913_124_99e2,
    5.371_811_018_620_098_58e2,
    1.621_389_574_566_690_19e3,
    3.290_799_235_733_459_63e3,
    4.362_619_090_143_247_16e3,
    3.439_367_674_143_721_64e3,
    1.230_339_354_803_749_42e3,
];
#[allow(clippy::excessive_precision)]
const P: [f64; 6] = [
    3.053_266_349_612_323_44e-1,
    3.603_448_999_498_044_39e-1,
    1.257_817_261_112_292_46e-1,
    1.608_378_514_874_227_66e-2,
    6.587_491_615_298_378_03e-4,
    1.631_538_713_730_209_78e-2,
];
#[allow(clippy::excessive_precision)]
const Q: [f64; 5] = [
    2.568_520_192_289_822_42e0,
    1.872_952_849_923_460_47e0,
    5.279_051_029_514_284_12e-1,
    6.051_834_131_244_131_91e-2,
    2.335_204_976_268_691_85e-3,
];
/// Below this |x|, erf(x) = x·2/√π to working precision.
const X_SMALL: f64 = 1.11e-16;
/// Above this x, erfc(x) underflows.
const X_BIG: f64 = 26.543;

/// erfc(|x|) for |x| > 0.46875 (Cody intervals 2 and 3).
fn erfc_abs_tail(y: f64) -> f64 {
    let r = if y <= 4.0 {
        let mut num = C[8] * y;
        let mut den = y;
        for i in 0..7 {
            num = (num + C[i]) * y;
            den = (den + D[i]) * y;
        }
        (num + C[7]) / (den + D[7])
    } else if y < X_BIG {
        let z = 1.0 / (y * y);
        let mut num = P[5] * z;
        let mut den = z;
        for i in 0..4 {
            num = (num + P[i]) * z;
            den = (den + Q[i]) * z;
        }
        let r = z * (num + P[4]) / (den + Q[4]);
        (FRAC_1_SQRT_PI - r) / y
    } else {
        return 0.0;
    };
    // exp(−y²) split as exp(−ys²)·exp(−(y−ys)(y+ys)) with ys = y rounded down to 1/16, so the
    // rounding error of y² does not get amplified by the large exponent.
    let ys = (16.0 * y).trunc() / 16.0;
    let del = (y - ys) * (y + ys);
    (-ys * ys).exp() * (-del).exp() * r
}

/// erf(x) for |x| ≤ 0.46875 (Cody interval 1).
fn erf_small(x: f64) -> f64 {
    let y = x.abs();
    let ysq = if y > X_SMALL { y * y } else { 0.0 };
    let mut num = A[4] * ysq;
    let mut den = ysq;
    for i in 0..3 {
        num = (num + A[i]) * ysq;
        den = (den + B[i]) * ysq;
    }
    x * (num + A[3]) / (den + B[3])
}

/// Error function erf(x) = (2/√π)∫₀ˣ exp(−t²) dt (Cody 1969; relative error < 1e-15).
pub fn erf(x: f64) -> f64 {
    if x.is_nan() {
        return f64::NAN;
    }
    let y = x.abs();
    if y <= 0.46875 {
        return erf_small(x);
    }
    let r = (0.5 - erfc_abs_tail(y)) + 0.5;
    if x < 0.0 {
        -r
    } else {
        r
    }
}

/// Complementary error function erfc(x) = 1 − erf(x), computed without cancellation for large x
/// (Cody 1969; relative error < 1e-15 until it underflows at x ≈ 26.5).
pub fn erfc(x: f64) -> f64 {
    if x.is_nan() {
        return f64::NAN;
    }
    let y = x.abs();
    if y <= 0.46875 {
        return 1.0 - erf_small(x);
    }
    let r = erfc_abs_tail(y);
    if x < 0.0 {
        2.0 - r
    } else {
        r
    }
}

/// Standard normal cumulative distribution Φ(x) = ½·erfc(−x/√2) (accurate in relative terms in
/// the lower tail, where 1 + erf would cancel).
pub fn gaussian_cdf(x: f64) -> f64 {
    0.5 * erfc(-x * FRAC_1_SQRT_2)
}

/// Standard normal density φ(x) = exp(−x²/2)/√(2π).
#[inline]
pub(crate) fn gaussian_pdf(x: f64) -> f64 {
    let a = -0.5 * x * x;
    // Below −746 exp is exactly 0, but libm reaches that through its slow underflow path
    // (errno): most film cells sit at h/σ ≫ 40, where the asperity pressure is this zero.
    if a < -746.0 {
        return 0.0;
    }
    FRAC_1_SQRT_2PI * a.exp()
}

/// Cubic smoothstep s(t) = t²(3 − 2t) on [0, 1], clamped outside; C¹ with s'(0) = s'(1) = 0.
#[inline]
pub(crate) fn smoothstep(t: f64) -> f64 {
    let t = t.clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Number of Gauss–Legendre nodes per panel.
const GL_ORDER: usize = 20;

/// Gauss–Legendre nodes and weights on [−1, 1] (computed once).
fn gauss_legendre() -> &'static ([f64; GL_ORDER], [f64; GL_ORDER]) {
    static GL: OnceLock<([f64; GL_ORDER], [f64; GL_ORDER])> = OnceLock::new();
    GL.get_or_init(|| {
        let n = GL_ORDER;
        let mut x = [0.0; GL_ORDER];
        let mut w = [0.0; GL_ORDER];
        for i in 0..n {
            // Tricomi's initial guess, then Newton on P_n.
            let mut z = (PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            let mut dp = 0.0;
            for _ in 0..100 {
                let (mut p0, mut p1) = (1.0, z);
                for k in 2..=n {
                    let kf = k as f64;
                    let p2 = ((2.0 * kf - 1.0) * z * p1 - (kf - 1.0) * p0) / kf;
                    p0 = p1;
                    p1 = p2;
                }
                dp = n as f64 * (z * p1 - p0) / (z * z - 1.0);
                let dz = p1 / dp;
                z -= dz;
                if dz.abs() < 1e-16 {
                    break;
                }
            }
            x[i] = z;
            w[i] = 2.0 / ((1.0 - z * z) * dp * dp);
        }
        (x, w)
    })
}

/// One Gauss–Legendre panel on [a, b].
fn gl_panel<F: Fn(f64) -> f64>(f: &F, a: f64, b: f64) -> f64 {
    let (x, w) = gauss_legendre();
    let c = 0.5 * (a + b);
    let r = 0.5 * (b - a);
    let mut s = 0.0;
    for i in 0..GL_ORDER {
        s += w[i] * f(c + r * x[i]);
    }
    s * r
}

/// ∫ f over [breakpoints[0], breakpoints[last]] by adaptive Gauss–Legendre, to a relative
/// accuracy of about `rel_tol` of the integral's magnitude. Breakpoints mark places where the
/// integrand changes scale (a peak, a kink) and must be increasing.
pub(crate) fn integrate<F: Fn(f64) -> f64>(f: F, breakpoints: &[f64], rel_tol: f64) -> f64 {
    const COARSE_SPLIT: usize = 4;
    const MAX_DEPTH: u32 = 30;
    let total_width = breakpoints[breakpoints.len() - 1] - breakpoints[0];
    if total_width <= 0.0 {
        return 0.0;
    }
    // Coarse pass: panels and a first estimate of the integral's magnitude.
    let mut panels: Vec<(f64, f64, f64)> = Vec::new();
    let mut scale = 0.0;
    for pair in breakpoints.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        if b <= a {
            continue;
        }
        let h = (b - a) / COARSE_SPLIT as f64;
        for k in 0..COARSE_SPLIT {
            let lo = a + h * k as f64;
            let hi = if k + 1 == COARSE_SPLIT { b } else { lo + h };
            let v = gl_panel(&f, lo, hi);
            scale += v.abs();
            panels.push((lo, hi, v));
        }
    }
    let tol = rel_tol * scale + f64::MIN_POSITIVE;
    let mut total = 0.0;
    let mut stack: Vec<(f64, f64, f64, u32)> =
        panels.into_iter().map(|(a, b, v)| (a, b, v, 0)).collect();
    while let Some((a, b, whole, depth)) = stack.pop() {
        let m = 0.5 * (a + b);
        let left = gl_panel(&f, a, m);
        let right = gl_panel(&f, m, b);
        let halves = left + right;
        let diff = (halves - whole).abs();
        // Converged: within this panel's share of the tolerance, or down to rounding of the
        // panel itself (a peaked integrand can hold far more than its share of the total).
        if diff <= tol * (b - a) / total_width
            || diff <= 8.0 * f64::EPSILON * halves.abs()
            || depth >= MAX_DEPTH
        {
            total += halves;
        } else {
            stack.push((a, m, left, depth + 1));
            stack.push((m, b, right, depth + 1));
        }
    }
    total
}

#[cfg(test)]
#[allow(clippy::excessive_precision)] // reference values quoted at full published precision
mod tests {
    use super::*;

    #[test]
    fn the_density_shortcut_changes_nothing() {
        // The cut-off sits where exp itself returns exactly 0.
        assert_eq!((-746.0f64).exp(), 0.0);
        for i in 0..2000 {
            let x = 30.0 + 0.005 * i as f64;
            assert_eq!(
                gaussian_pdf(x),
                FRAC_1_SQRT_2PI * (-0.5 * x * x).exp(),
                "x = {x}"
            );
        }
    }

    /// erf by the positive-term series erf(x) = (2/√π)·exp(−x²)·Σ 2ⁿx²ⁿ⁺¹/(1·3···(2n+1)):
    /// no cancellation, independent of Cody's coefficients.
    fn erf_series(x: f64) -> f64 {
        let mut term = x;
        let mut sum = x;
        let mut n = 0.0;
        loop {
            n += 1.0;
            term *= 2.0 * x * x / (2.0 * n + 1.0);
            sum += term;
            if term.abs() < 1e-18 * sum.abs() {
                break;
            }
        }
        2.0 * FRAC_1_SQRT_PI * (-x * x).exp() * sum
    }

    /// erfc by the Laplace continued fraction, evaluated backwards with many terms.
    fn erfc_cf(x: f64) -> f64 {
        let mut f = x;
        for k in (1..=400).rev() {
            f = x + (k as f64 / 2.0) / f;
        }
        FRAC_1_SQRT_PI * (-x * x).exp() / f
    }

    #[test]
    fn erf_and_erfc_match_reference_values() {
        // (x, erf x, erfc x) from a 30-digit evaluation. Tolerance 2e-15 relative: Cody's
        // approximations are good to ~1e-16, the last bit may differ.
        let cases = [
            (0.1, 0.112462916018284898, 0.887537083981715102),
            (0.3, 0.328626759459127416, 0.671373240540872584),
            (0.46875, 0.492613473217937992, 0.507386526782062008),
            (0.5, 0.520499877813046538, 0.479500122186953462),
            (1.0, 0.842700792949714869, 0.157299207050285131),
            (2.0, 0.995322265018952734, 0.00467773498104726584),
            (3.0, 0.999977909503001415, 2.20904969985854414e-5),
            (4.0, 0.9999999845827421, 1.54172579002800189e-8),
            (4.5, 0.999999999803383956, 1.96616044154288748e-10),
            (5.0, 0.99999999999846254, 1.53745979442803485e-12),
            (6.0, 0.999999999999999978, 2.15197367124989131e-17),
            (10.0, 1.0, 2.08848758376254476e-45),
            (26.0, 1.0, 5.66319240885614285e-296),
            (-0.3, -0.328626759459127416, 1.32862675945912742),
            (-2.0, -0.995322265018952734, 1.99532226501895273),
            (-5.0, -0.99999999999846254, 1.99999999999846254),
        ];
        for (x, e, ec) in cases {
            assert!(((erf(x) - e) / e).abs() < 2e-15, "erf({x}) = {}", erf(x));
            assert!(
                ((erfc(x) - ec) / ec).abs() < 2e-15,
                "erfc({x}) = {}",
                erfc(x)
            );
        }
        assert_eq!(erf(0.0), 0.0);
        assert_eq!(erfc(0.0), 1.0);
        assert_eq!(erfc(30.0), 0.0);
        assert_eq!(erf(f64::INFINITY), 1.0);
        assert_eq!(erfc(f64::NEG_INFINITY), 2.0);
        assert!(erf(f64::NAN).is_nan() && erfc(f64::NAN).is_nan());
    }

    #[test]
    fn erf_and_erfc_match_independent_series_on_dense_grid() {
        // Independent check of every Cody interval: series for erf up to x = 3 and continued
        // fraction for erfc from x = 2. Tolerance 1e-13 relative (the brief's accuracy target);
        // the observed error is ~3e-16.
        let mut worst: f64 = 0.0;
        for i in 1..=3000 {
            let x = i as f64 * 0.001;
            worst = worst.max(((erf(x) - erf_series(x)) / erf_series(x)).abs());
        }
        for i in 0..=2400 {
            let x = 2.0 + i as f64 * 0.01;
            worst = worst.max(((erfc(x) - erfc_cf(x)) / erfc_cf(x)).abs());
        }
        assert!(worst < 1e-13, "worst relative error {worst:e}");
    }

    #[test]
    fn gaussian_cdf_tails() {
        // Φ(−10) = 7.61985302416052607e-24 (30-digit reference); relative accuracy in the tail is
        // the reason Φ is built on erfc. Tolerance 1e-14.
        let v = gaussian_cdf(-10.0);
        assert!(((v - 7.61985302416052607e-24) / v).abs() < 1e-14);
        assert_eq!(gaussian_cdf(0.0), 0.5);
        assert!((gaussian_cdf(1.0) - 0.841344746068542949).abs() < 1e-15);
    }

    #[test]
    fn gauss_legendre_integrates_polynomials_and_smooth_functions() {
        // A 20-point rule is exact for degree ≤ 39: ∫₀¹ x³⁹ = 1/40 to rounding (1e-15).
        let v = integrate(|x: f64| x.powi(39), &[0.0, 1.0], 1e-14);
        assert!((v - 1.0 / 40.0).abs() < 1e-15);
        // ∫₀^∞ exp(−x²/2) = √(π/2): 1e-14 relative.
        let v = integrate(|x: f64| (-0.5 * x * x).exp(), &[0.0, 2.0, 40.0], 1e-15);
        assert!((v / (PI / 2.0).sqrt() - 1.0).abs() < 1e-14);
    }
}
