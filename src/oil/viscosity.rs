//! Viscosity laws: Vogel (temperature), Barus (pressure), Cross (shear), density, Walther.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use super::{require, OilError};

/// Thermal expansion coefficient of the density law ρ(T) = ρ₁₅·(1 − 0.00065·(T − 15)), in 1/K.
pub const DENSITY_EXPANSION_PER_K: f64 = 0.00065;
/// Temperature of the HTHS measurement (ASTM D4683 / CEC L-36), °C.
pub const HTHS_TEMPERATURE_C: f64 = 150.0;
/// Shear rate of the HTHS measurement, 1/s.
pub const HTHS_SHEAR_RATE_PER_S: f64 = 1e6;

/// Oil density at `t_c` (°C) from the density at 15 °C: ρ₁₅·(1 − 0.00065·(T − 15)), kg/m³.
pub fn density_kg_m3(density_15_kg_m3: f64, t_c: f64) -> f64 {
    density_15_kg_m3 * (1.0 - DENSITY_EXPANSION_PER_K * (t_c - 15.0))
}

/// Walther (ASTM D341) kinematic viscosity at `t_c` (°C) through KV40 and KV100, mm²/s.
///
/// log₁₀ log₁₀(ν + 0.7) = A − B·log₁₀(T/K), with A and B from the two data points. This is the
/// simple form of D341, good for ν ≳ 2 mm²/s (the whole engine-oil range up to 150 °C); it is an
/// extrapolation tool, not a model the film solver uses. Returns NaN when a KV is ≤ 0.3 mm²/s
/// (the double logarithm is undefined there) or not finite.
pub fn walther_kv_mm2_s(kv40_mm2_s: f64, kv100_mm2_s: f64, t_c: f64) -> f64 {
    let z = |nu: f64| (nu + 0.7).log10().log10();
    let x = |t: f64| (t + 273.15).log10();
    let (x1, x2) = (x(40.0), x(100.0));
    let (z1, z2) = (z(kv40_mm2_s), z(kv100_mm2_s));
    let b = (z1 - z2) / (x2 - x1);
    let a = z1 + b * x1;
    10f64.powf(10f64.powf(a - b * x(t_c))) - 0.7
}

/// Vogel viscosity–temperature law η(T) = A·exp(B/(T + C)), T in °C (low shear, ambient pressure).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Vogel {
    /// A, Pa·s.
    pub a_pas: f64,
    /// B, K.
    pub b_k: f64,
    /// C, K (the law has its pole at T = −C °C).
    pub c_k: f64,
}

impl Vogel {
    /// Dynamic viscosity at `t_c` (°C), Pa·s.
    ///
    /// Valid for T > −C (for engine oils C ≈ 90–150 K). At or below the pole the law has no
    /// meaning and this returns `f64::INFINITY` rather than the near-zero value the formula gives.
    pub fn viscosity_pas(&self, t_c: f64) -> f64 {
        let d = t_c + self.c_k;
        if d <= 0.0 {
            f64::INFINITY
        } else {
            self.a_pas * (self.b_k / d).exp()
        }
    }

    /// Checks A > 0, B > 0 (viscosity falls with temperature) and C > 0 (pole below 0 °C).
    pub fn validate(&self) -> Result<(), OilError> {
        require(
            self.a_pas > 0.0 && self.a_pas.is_finite(),
            "vogel.a_pas",
            self.a_pas,
            "finite A > 0 Pa·s",
        )?;
        require(
            self.b_k > 0.0 && self.b_k.is_finite(),
            "vogel.b_k",
            self.b_k,
            "finite B > 0 K",
        )?;
        require(
            self.c_k > 0.0 && self.c_k.is_finite(),
            "vogel.c_k",
            self.c_k,
            "finite C > 0 K (pole below 0 °C; engine oils have C ≈ 90–150 K)",
        )
    }

    /// The Vogel law through three points `(t_c, eta_pas)`, solved exactly.
    ///
    /// With yᵢ = ln ηᵢ, the ratio q = (y₁ − y₂)/(y₂ − y₃) equals
    /// (T₂ − T₁)(T₃ + C) / ((T₃ − T₂)(T₁ + C)); clearing the denominators makes it linear in C,
    /// so C = (d₁T₃ − q·d₂T₁)/(q·d₂ − d₁) with d₁ = T₂ − T₁, d₂ = T₃ − T₂ — no iteration needed.
    /// On the admissible branch T₁ + C > 0 the right-hand side falls monotonically from +∞ to
    /// d₁/d₂ as C grows, so a solution exists, and is unique, exactly when q > d₁/d₂; then
    /// B = (y₁ − y₂)(T₁ + C)(T₂ + C)/d₁ > 0 and A = η₁·exp(−B/(T₁ + C)).
    ///
    /// # Errors
    /// [`OilError::InvalidParameter`] if the temperatures are not strictly increasing or a
    /// viscosity is not finite and positive; [`OilError::FitFailed`] if the viscosities do not
    /// strictly decrease, bend the wrong way for a Vogel curve (q ≤ d₁/d₂), or put the pole at or
    /// above 0 °C (C ≤ 0), which no engine oil does.
    pub fn through_points(points: [(f64, f64); 3]) -> Result<Vogel, OilError> {
        let [(t1, e1), (t2, e2), (t3, e3)] = points;
        for (i, &(t, eta)) in points.iter().enumerate() {
            require(t.is_finite(), &format!("points[{i}].t_c"), t, "finite °C")?;
            require(
                eta > 0.0 && eta.is_finite(),
                &format!("points[{i}].eta_pas"),
                eta,
                "finite η > 0 Pa·s",
            )?;
        }
        require(
            t2 > t1,
            "points[1].t_c",
            t2,
            &format!("> points[0].t_c = {t1}"),
        )?;
        require(
            t3 > t2,
            "points[2].t_c",
            t3,
            &format!("> points[1].t_c = {t2}"),
        )?;
        if !(e1 > e2 && e2 > e3) {
            return Err(OilError::FitFailed(format!(
                "viscosity must fall with temperature, got {e1:.6e}, {e2:.6e}, {e3:.6e} Pa·s at \
                 {t1}, {t2}, {t3} °C"
            )));
        }
        let (y1, y2, y3) = (e1.ln(), e2.ln(), e3.ln());
        let (d1, d2) = (t2 - t1, t3 - t2);
        let q = (y1 - y2) / (y2 - y3);
        let vogel_shaped = q > d1 / d2; // NaN fails
        if !vogel_shaped {
            return Err(OilError::FitFailed(format!(
                "the points bend the wrong way for a Vogel curve: ln-drop ratio \
                 (ln η1 − ln η2)/(ln η2 − ln η3) = {q:.6} must exceed (T2 − T1)/(T3 − T2) = {:.6}; \
                 the highest-temperature viscosity is too low for the other two",
                d1 / d2
            )));
        }
        let c = (d1 * t3 - q * d2 * t1) / (q * d2 - d1);
        if !(c > 0.0 && c.is_finite()) {
            return Err(OilError::FitFailed(format!(
                "Vogel C = {c:.4} K puts the viscosity pole at {:.2} °C, at or above 0 °C; the \
                 three points are too strongly curved for an engine oil",
                -c
            )));
        }
        let b = (y1 - y2) * (t1 + c) * (t2 + c) / d1;
        let a = e1 * (-b / (t1 + c)).exp();
        Ok(Vogel {
            a_pas: a,
            b_k: b,
            c_k: c,
        })
    }
}

/// Cross shear-thinning factor r + (1 − r)/(1 + (K γ̇)^m) multiplying the low-shear viscosity.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Cross {
    /// r = η∞/η₀, the high-shear plateau as a fraction of the low-shear viscosity, in (0, 1].
    pub r: f64,
    /// K, s: the reciprocal of the critical shear rate (where the factor is halfway to r).
    pub k_s: f64,
    /// m, dimensionless rate exponent.
    pub m: f64,
}

impl Cross {
    /// A Newtonian oil: factor 1 at every shear rate.
    pub const NEWTONIAN: Cross = Cross {
        r: 1.0,
        k_s: 0.0,
        m: 1.0,
    };

    /// Shear-thinning factor at `shear_rate_per_s` (1/s; the sign is ignored): 1 at γ̇ = 0,
    /// falling monotonically to r as γ̇ → ∞.
    pub fn factor(&self, shear_rate_per_s: f64) -> f64 {
        let x = (self.k_s * shear_rate_per_s.abs()).powf(self.m);
        self.r + (1.0 - self.r) / (1.0 + x)
    }

    /// Checks 0 < r ≤ 1, K ≥ 0 and m > 0 (all finite).
    pub fn validate(&self) -> Result<(), OilError> {
        require(
            self.r > 0.0 && self.r <= 1.0,
            "cross.r",
            self.r,
            "0 < r ≤ 1",
        )?;
        require(
            self.k_s >= 0.0 && self.k_s.is_finite(),
            "cross.k_s",
            self.k_s,
            "finite K ≥ 0 s",
        )?;
        require(
            self.m > 0.0 && self.m.is_finite(),
            "cross.m",
            self.m,
            "finite m > 0",
        )
    }
}

/// Which viscosity dependencies a film solver applies (the paper's eqs. 17, 18, 19).
///
/// Text form (serde and [`FromStr`]): `"t"`, `"tp"`, `"tps"`, case-insensitive; the long forms
/// `"temperature"`, `"temperature_pressure"`, `"temperature_pressure_shear"` are accepted too.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(try_from = "String", into = "&'static str")]
pub enum ViscosityModel {
    /// η(T): Vogel only (eq. 17).
    #[default]
    Temperature,
    /// η(T, p): Vogel and Barus (eq. 18).
    TemperaturePressure,
    /// η(T, p, γ̇): Vogel, Barus and Cross (eq. 19).
    TemperaturePressureShear,
}

impl ViscosityModel {
    /// All models, in order of increasing detail (for loops over variants).
    pub const ALL: [ViscosityModel; 3] = [
        ViscosityModel::Temperature,
        ViscosityModel::TemperaturePressure,
        ViscosityModel::TemperaturePressureShear,
    ];

    /// The short name: `"t"`, `"tp"` or `"tps"`.
    pub fn as_str(self) -> &'static str {
        match self {
            ViscosityModel::Temperature => "t",
            ViscosityModel::TemperaturePressure => "tp",
            ViscosityModel::TemperaturePressureShear => "tps",
        }
    }
}

impl fmt::Display for ViscosityModel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for ViscosityModel {
    type Err = OilError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "t" | "temperature" => Ok(ViscosityModel::Temperature),
            "tp" | "temperature_pressure" => Ok(ViscosityModel::TemperaturePressure),
            "tps" | "temperature_pressure_shear" => Ok(ViscosityModel::TemperaturePressureShear),
            _ => Err(OilError::UnknownModel(s.to_string())),
        }
    }
}

impl TryFrom<String> for ViscosityModel {
    type Error = OilError;

    fn try_from(s: String) -> Result<Self, Self::Error> {
        s.parse()
    }
}

impl From<ViscosityModel> for &'static str {
    fn from(m: ViscosityModel) -> Self {
        m.as_str()
    }
}

/// Pressure above which [`FilmViscosity`] holds the Barus factor constant by default, Pa.
///
/// Barus is valid to roughly 100–300 MPa (physics.md §2) and overpredicts beyond; taken
/// literally it also bounds the reduced pressure q = (1 − e^(−αp))/α by 1/α, so that a film
/// asked to carry more has no finite pressure. Holding η constant above 200 MPa keeps every
/// film solvable and stays within Roelands' law (z ≈ 0.6) by a factor < 2 up to 300 MPa.
pub const DEFAULT_BARUS_LIMIT_PA: f64 = 200e6;

/// What a film solver needs at one (isothermal) temperature:
/// η(p, γ̇) = eta0·exp(alpha·min(p, barus_limit))·cross.factor(γ̇).
///
/// `alpha_per_pa` is 0 and `cross` is `None` when the [`ViscosityModel`] excludes them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FilmViscosity {
    /// Low-shear viscosity at ambient pressure at the film temperature, Pa·s.
    pub eta0_pas: f64,
    /// Barus pressure–viscosity coefficient, 1/Pa (0: pressure-independent).
    pub alpha_per_pa: f64,
    /// Shear thinning (`None`: Newtonian).
    pub cross: Option<Cross>,
    /// Pressure above which the Barus factor is held at exp(α·limit), Pa
    /// ([`DEFAULT_BARUS_LIMIT_PA`]; `f64::INFINITY` for the pure law, whose films can diverge).
    pub barus_limit_pa: f64,
}

impl FilmViscosity {
    /// A constant viscosity, independent of pressure and shear rate.
    pub fn isoviscous(eta_pas: f64) -> Self {
        FilmViscosity {
            eta0_pas: eta_pas,
            alpha_per_pa: 0.0,
            cross: None,
            barus_limit_pa: DEFAULT_BARUS_LIMIT_PA,
        }
    }

    /// η at gauge pressure `p_pa` (Pa) and shear rate `shear_rate_per_s` (1/s), Pa·s.
    pub fn eta_pas(&self, p_pa: f64, shear_rate_per_s: f64) -> f64 {
        self.eta0_pas * self.pressure_factor(p_pa) * self.shear_factor(shear_rate_per_s)
    }

    /// The pressure factor η(p)/η(0) = exp(α·min(p, limit)).
    pub fn pressure_factor(&self, p_pa: f64) -> f64 {
        if self.alpha_per_pa == 0.0 && (self.barus_limit_pa.is_finite() || p_pa.is_finite()) {
            // exp(0·min(p, limit)) of a finite minimum: exactly 1, without the call (an
            // isoviscous film's friction took one per cell and step).
            return 1.0;
        }
        if p_pa == 0.0 && self.barus_limit_pa >= 0.0 {
            // exp(α·0) (a cavitated or unloaded cell), without the call.
            return 1.0;
        }
        (self.alpha_per_pa * p_pa.min(self.barus_limit_pa)).exp()
    }

    /// Reduced pressure q(p) = ∫₀ᵖ η(0)/η(p') dp', Pa: (1 − e^(−αp))/α up to the limit, then
    /// linear with slope e^(−α·limit). With it the Reynolds equation is linear in q.
    pub fn reduced_pressure(&self, p_pa: f64) -> f64 {
        let a = self.alpha_per_pa;
        if a <= 0.0 {
            return p_pa;
        }
        let pc = self.barus_limit_pa;
        if p_pa <= pc {
            -(-a * p_pa).exp_m1() / a
        } else {
            -(-a * pc).exp_m1() / a + (-a * pc).exp() * (p_pa - pc)
        }
    }

    /// Inverse of [`FilmViscosity::reduced_pressure`], Pa. With the pure law
    /// (`barus_limit_pa` infinite) q ≥ 1/α has no pressure and gives +∞ or NaN.
    pub fn pressure_of_reduced(&self, q_pa: f64) -> f64 {
        self.reduced_map().pressure(q_pa)
    }

    /// η(p)/η(0) at the pressure of reduced pressure `q_pa` (Pa), that is
    /// [`FilmViscosity::pressure_factor`] of [`FilmViscosity::pressure_of_reduced`]: below the
    /// limit e^(αp) = 1/(1 − αq) exactly, so one division in place of three transcendental
    /// functions (dp/du of every pressurised cell in every linearization, BENCHMARKS.md
    /// session 26).
    pub fn pressure_factor_of_reduced(&self, q_pa: f64) -> f64 {
        self.reduced_map().factor(q_pa)
    }

    /// The maps from reduced pressure of [`Self::pressure_of_reduced`] and
    /// [`Self::pressure_factor_of_reduced`] with their constants (the limit's reduced pressure
    /// and factor) evaluated once: a film evaluates them at every cell of every pass, and the
    /// constants' exponentials were a tenth of a piezoviscous cycle (BENCHMARKS.md, session 29).
    pub fn reduced_map(&self) -> ReducedPressureMap {
        let a = self.alpha_per_pa;
        let pc = self.barus_limit_pa;
        let (qc, cap) = if a <= 0.0 {
            (f64::INFINITY, f64::NAN)
        } else if pc.is_finite() {
            (-(-a * pc).exp_m1() / a, (a * pc).exp())
        } else {
            (f64::INFINITY, f64::INFINITY)
        };
        ReducedPressureMap {
            viscosity: *self,
            q_limit_pa: qc,
            cap,
        }
    }

    /// The shear-thinning factor alone at `shear_rate_per_s` (1/s); 1 without a Cross model.
    pub fn shear_factor(&self, shear_rate_per_s: f64) -> f64 {
        self.cross.map_or(1.0, |c| c.factor(shear_rate_per_s))
    }
}

/// [`FilmViscosity`]'s maps from the reduced pressure q (the Reynolds equation's unknown)
/// to the pressure and to η(p)/η(0), with the Barus limit's constants evaluated once
/// ([`FilmViscosity::reduced_map`]). The same numbers as the viscosity's own methods.
#[derive(Clone, Copy, Debug)]
pub struct ReducedPressureMap {
    /// The viscosity (α and the Barus limit).
    viscosity: FilmViscosity,
    /// Reduced pressure at the limit, (1 − e^(−α·limit))/α, Pa (∞ for the pure law or α ≤ 0).
    q_limit_pa: f64,
    /// η/η(0) at and above the limit, e^(α·limit) (unused for α ≤ 0).
    cap: f64,
}

impl ReducedPressureMap {
    /// Pressure of reduced pressure `q_pa`, Pa ([`FilmViscosity::pressure_of_reduced`]).
    #[inline]
    pub fn pressure(&self, q_pa: f64) -> f64 {
        let a = self.viscosity.alpha_per_pa;
        // A cavitated or unloaded cell: −ln(1 − α·0)/α is this zero, sign and all.
        if a <= 0.0 || q_pa == 0.0 {
            return q_pa;
        }
        if q_pa <= self.q_limit_pa {
            -(-a * q_pa).ln_1p() / a
        } else {
            self.viscosity.barus_limit_pa + (q_pa - self.q_limit_pa) * self.cap
        }
    }

    /// η(p)/η(0) at the pressure of reduced pressure `q_pa`
    /// ([`FilmViscosity::pressure_factor_of_reduced`]).
    #[inline]
    pub fn factor(&self, q_pa: f64) -> f64 {
        let a = self.viscosity.alpha_per_pa;
        if a <= 0.0 {
            return self.viscosity.pressure_factor(q_pa);
        }
        let d = 1.0 - a * q_pa;
        if d > 0.0 {
            (1.0 / d).min(self.cap)
        } else {
            self.cap
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The map's hoisted constants change no bit: against the closed forms written out with
    /// their constants evaluated at every call (as before session 29), for zeros of both
    /// signs, below, at and above a limit, the pure law and an isoviscous film.
    #[test]
    fn the_reduced_pressure_map_is_the_closed_form_to_the_bit() {
        let direct_pressure = |v: &FilmViscosity, q: f64| {
            let a = v.alpha_per_pa;
            if a <= 0.0 {
                return q;
            }
            let pc = v.barus_limit_pa;
            let qc = if pc.is_finite() {
                -(-a * pc).exp_m1() / a
            } else {
                f64::INFINITY
            };
            if q <= qc {
                -(-a * q).ln_1p() / a
            } else {
                pc + (q - qc) * (a * pc).exp()
            }
        };
        let direct_factor = |v: &FilmViscosity, q: f64| {
            let a = v.alpha_per_pa;
            if a <= 0.0 {
                return v.pressure_factor(direct_pressure(v, q));
            }
            let cap = (a * v.barus_limit_pa).exp();
            let d = 1.0 - a * q;
            if d > 0.0 {
                (1.0 / d).min(cap)
            } else {
                cap
            }
        };
        for (alpha, limit) in [(1.5e-8, 0.5e9), (1.5e-8, f64::INFINITY), (0.0, 0.5e9)] {
            let v = FilmViscosity {
                eta0_pas: 0.007,
                alpha_per_pa: alpha,
                cross: None,
                barus_limit_pa: limit,
            };
            let map = v.reduced_map();
            for q in [0.0, -0.0, 1.0, 1e6, 3e7, 6e7, 0.3e9, 1e9] {
                let (p, f) = (map.pressure(q), map.factor(q));
                assert_eq!(
                    p.to_bits(),
                    direct_pressure(&v, q).to_bits(),
                    "{alpha} {limit} {q}"
                );
                assert_eq!(
                    f.to_bits(),
                    direct_factor(&v, q).to_bits(),
                    "{alpha} {limit} {q}"
                );
            }
        }
        // And the factor at zero pressure is one, with or without its exponential.
        let v = FilmViscosity {
            eta0_pas: 0.007,
            alpha_per_pa: 1.5e-8,
            cross: None,
            barus_limit_pa: 0.5e9,
        };
        for p in [0.0, -0.0] {
            assert_eq!(v.pressure_factor(p), (v.alpha_per_pa * p).exp());
        }
    }

    #[test]
    fn pressure_factor_of_reduced_is_the_factor_at_the_pressure() {
        // Below, at and above a Barus limit, and with the pure law: the closed form against
        // the composition, to round-off (a few ulps of the exponential and the logarithm).
        for limit in [0.5e9, f64::INFINITY] {
            let v = FilmViscosity {
                eta0_pas: 0.007,
                alpha_per_pa: 1.5e-8,
                cross: None,
                barus_limit_pa: limit,
            };
            for p in [0.0, 1e6, 1e8, 0.3e9, 0.5e9, 0.7e9, 2e9] {
                if limit.is_infinite() && p > 1e9 {
                    continue;
                }
                let q = v.reduced_pressure(p);
                let (a, b) = (
                    v.pressure_factor_of_reduced(q),
                    v.pressure_factor(v.pressure_of_reduced(q)),
                );
                assert!(
                    (a - b).abs() <= 1e-12 * b,
                    "limit {limit:e}, p {p:e}: {a} vs {b}"
                );
            }
        }
    }

    /// physics.md §2 constants.
    const V15W40: Vogel = Vogel {
        a_pas: 7.280e-5,
        b_k: 1089.3,
        c_k: 110.7,
    };
    const V0W20: Vogel = Vogel {
        a_pas: 7.326e-5,
        b_k: 1001.9,
        c_k: 120.7,
    };
    const CROSS: Cross = Cross {
        r: 0.88,
        k_s: 1e-6,
        m: 0.9,
    };

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs()
    }

    #[test]
    fn vogel_matches_physics_table() {
        // physics.md quotes η to 4 significant figures from constants given to 4–5 figures;
        // recomputing gives e.g. 100.31 vs 100.1 mPa·s (0.2 %), so 0.5 % covers the rounding.
        let cases = [(V15W40, [100.1, 12.79, 4.75]), (V0W20, [37.4, 6.87, 2.97])];
        for (v, expected_mpas) in cases {
            for (t, e) in [40.0, 100.0, 150.0].into_iter().zip(expected_mpas) {
                let got = v.viscosity_pas(t) * 1e3;
                assert!(rel(got, e) < 5e-3, "{v:?} at {t} °C: {got} vs {e} mPa·s");
            }
        }
    }

    #[test]
    fn vogel_is_infinite_at_and_below_its_pole() {
        // Exact: the branch returns the constant f64::INFINITY.
        assert_eq!(V15W40.viscosity_pas(-110.7), f64::INFINITY);
        assert_eq!(V15W40.viscosity_pas(-200.0), f64::INFINITY);
        assert!(V15W40.viscosity_pas(f64::NAN).is_nan());
        // Just above the pole the law is huge but finite.
        assert!(V15W40.viscosity_pas(-100.0) > 1e10);
    }

    #[test]
    fn vogel_validate_rejects_bad_constants() {
        assert!(V15W40.validate().is_ok());
        let bad = [
            (
                "vogel.a_pas",
                Vogel {
                    a_pas: 0.0,
                    ..V15W40
                },
            ),
            (
                "vogel.b_k",
                Vogel {
                    b_k: -1.0,
                    ..V15W40
                },
            ),
            (
                "vogel.c_k",
                Vogel {
                    c_k: -10.0,
                    ..V15W40
                },
            ),
            (
                "vogel.c_k",
                Vogel {
                    c_k: f64::NAN,
                    ..V15W40
                },
            ),
        ];
        for (field, v) in bad {
            match v.validate() {
                Err(OilError::InvalidParameter { field: f, .. }) => assert_eq!(f, field),
                other => panic!("{v:?}: expected InvalidParameter {field}, got {other:?}"),
            }
        }
    }

    #[test]
    fn through_points_reproduces_its_points() {
        // The solution is closed-form, so only rounding remains: 1e-12 relative.
        for v in [V15W40, V0W20] {
            let pts = [40.0, 100.0, 150.0].map(|t| (t, v.viscosity_pas(t)));
            let fit = Vogel::through_points(pts).unwrap();
            for (t, e) in pts {
                assert!(rel(fit.viscosity_pas(t), e) < 1e-12);
            }
            // ...and it recovers the constants themselves (conditioning of C costs a few digits).
            assert!(rel(fit.c_k, v.c_k) < 1e-8, "{fit:?} vs {v:?}");
            assert!(rel(fit.b_k, v.b_k) < 1e-8);
            assert!(rel(fit.a_pas, v.a_pas) < 1e-8);
        }
    }

    #[test]
    fn through_points_rejects_impossible_shapes() {
        let e = |t: f64| V15W40.viscosity_pas(t);
        // Rising viscosity.
        let rising = [(40.0, e(40.0)), (100.0, e(100.0)), (150.0, 2.0 * e(100.0))];
        assert!(matches!(
            Vogel::through_points(rising),
            Err(OilError::FitFailed(_))
        ));
        // Arrhenius-straight or concave in ln η vs T: q ≤ d1/d2 (here η150 far too low).
        let too_low = [(40.0, e(40.0)), (100.0, e(100.0)), (150.0, 0.2 * e(150.0))];
        assert!(matches!(
            Vogel::through_points(too_low),
            Err(OilError::FitFailed(_))
        ));
        // Nearly flat from 100 to 150 °C: a pole above 0 °C.
        let flat = [(40.0, e(40.0)), (100.0, e(100.0)), (150.0, 0.95 * e(100.0))];
        assert!(matches!(
            Vogel::through_points(flat),
            Err(OilError::FitFailed(_))
        ));
        // Temperatures out of order.
        let unordered = [(100.0, e(100.0)), (40.0, e(40.0)), (150.0, e(150.0))];
        assert!(matches!(
            Vogel::through_points(unordered),
            Err(OilError::InvalidParameter { .. })
        ));
    }

    #[test]
    fn cross_limits() {
        // γ̇ = 0: (K·0)^m = 0 exactly, so the factor is exactly 1.
        assert_eq!(CROSS.factor(0.0), 1.0);
        // γ̇ = 1/K: (Kγ̇)^m = 1, factor r + (1 − r)/2 up to one rounding.
        assert!((CROSS.factor(1e6) - 0.94).abs() < 1e-15);
        // γ̇ → ∞: at 1e15 1/s, (Kγ̇)^m = 1e9^0.9 ≈ 1.3e8, so the factor is r + 1e-9.
        assert!((CROSS.factor(1e15) - CROSS.r).abs() < 1e-8);
        // The sign of γ̇ is irrelevant (exact: abs is taken first).
        assert_eq!(CROSS.factor(-3e5), CROSS.factor(3e5));
        // Monotone decrease between the limits.
        let mut last = 1.0;
        for k in 0..=12 {
            let f = CROSS.factor(10f64.powi(k));
            assert!(f <= last && f >= CROSS.r);
            last = f;
        }
        // Newtonian: exactly 1 everywhere (r = 1 makes the second term vanish exactly).
        assert_eq!(Cross::NEWTONIAN.factor(1e9), 1.0);
    }

    #[test]
    fn cross_validate_rejects_bad_constants() {
        assert!(CROSS.validate().is_ok());
        for (field, c) in [
            ("cross.r", Cross { r: 0.0, ..CROSS }),
            ("cross.r", Cross { r: 1.1, ..CROSS }),
            (
                "cross.k_s",
                Cross {
                    k_s: -1e-6,
                    ..CROSS
                },
            ),
            ("cross.m", Cross { m: 0.0, ..CROSS }),
            (
                "cross.m",
                Cross {
                    m: f64::NAN,
                    ..CROSS
                },
            ),
        ] {
            match c.validate() {
                Err(OilError::InvalidParameter { field: f, .. }) => assert_eq!(f, field),
                other => panic!("{c:?}: expected InvalidParameter {field}, got {other:?}"),
            }
        }
    }

    #[test]
    fn limited_barus_reduced_pressure_round_trips_and_is_smooth_at_the_limit() {
        let fv = FilmViscosity {
            eta0_pas: 0.01,
            alpha_per_pa: 1.5e-8,
            cross: None,
            barus_limit_pa: 200e6,
        };
        // p(q(p)) = p on both branches (1e-12 relative: ln_1p/exp_m1 round-off).
        for p in [0.0, 1e5, 5e7, 1.99e8, 2e8, 2.01e8, 5e8, 2e9] {
            let back = fv.pressure_of_reduced(fv.reduced_pressure(p));
            assert!((back - p).abs() <= 1e-12 * p.max(1.0), "{p} -> {back}");
        }
        // dq/dp = η(0)/η(p) (the definition of q), continuous at the limit: central
        // differences with a 1 Pa step on either side (error ~1e-9 relative).
        let dq = |p: f64| (fv.reduced_pressure(p + 1.0) - fv.reduced_pressure(p - 1.0)) / 2.0;
        for p in [1e8, 1.999e8, 2.001e8, 4e8] {
            let want = 1.0 / fv.pressure_factor(p);
            assert!(
                (dq(p) - want).abs() < 1e-6 * want,
                "{p}: {} vs {want}",
                dq(p)
            );
        }
        // Above the limit q grows without bound: no finite q is out of range.
        assert!(fv.reduced_pressure(1e10) > 1.0 / fv.alpha_per_pa);
        // The pure law: 1/α is the largest reduced pressure.
        let pure = FilmViscosity {
            barus_limit_pa: f64::INFINITY,
            ..fv
        };
        assert!(!pure
            .pressure_of_reduced(1.0 / pure.alpha_per_pa)
            .is_finite());
    }

    #[test]
    fn barus_and_film_viscosity() {
        let fv = FilmViscosity {
            eta0_pas: 0.01,
            alpha_per_pa: 1.5e-8,
            cross: Some(CROSS),
            barus_limit_pa: DEFAULT_BARUS_LIMIT_PA,
        };
        // p = 0, γ̇ = 0: exactly eta0 (exp(0) = 1, factor 1).
        assert_eq!(fv.eta_pas(0.0, 0.0), 0.01);
        // 100 MPa: Barus factor exp(1.5) to rounding (1e-14 relative).
        assert!(rel(fv.eta_pas(1e8, 0.0), 0.01 * 1.5f64.exp()) < 1e-14);
        // Pressure and shear multiply independently (1e-14 relative).
        assert!(rel(fv.eta_pas(1e8, 1e6), 0.01 * 1.5f64.exp() * 0.94) < 1e-14);
        // Isoviscous ignores both (exact).
        let iso = FilmViscosity::isoviscous(0.02);
        assert_eq!(iso.eta_pas(3e8, 1e7), 0.02);
        assert_eq!(iso.shear_factor(1e7), 1.0);
    }

    #[test]
    fn viscosity_model_parsing() {
        use ViscosityModel::*;
        let ok = [
            ("t", Temperature),
            ("T", Temperature),
            (" temperature ", Temperature),
            ("tp", TemperaturePressure),
            ("Tp", TemperaturePressure),
            ("TP", TemperaturePressure),
            ("tps", TemperaturePressureShear),
            ("TPS", TemperaturePressureShear),
            ("Temperature_Pressure_Shear", TemperaturePressureShear),
        ];
        for (s, m) in ok {
            assert_eq!(s.parse::<ViscosityModel>().unwrap(), m, "{s}");
        }
        for s in ["", "x", "tpx", "pt", "t p"] {
            assert!(matches!(
                s.parse::<ViscosityModel>(),
                Err(OilError::UnknownModel(_))
            ));
        }
        assert_eq!(ViscosityModel::default(), Temperature);
        for m in ViscosityModel::ALL {
            assert_eq!(m.to_string().parse::<ViscosityModel>().unwrap(), m);
            // serde: short names out, any accepted form in.
            let json = serde_json::to_string(&m).unwrap();
            assert_eq!(json, format!("\"{}\"", m.as_str()));
            assert_eq!(serde_json::from_str::<ViscosityModel>(&json).unwrap(), m);
        }
        #[derive(Deserialize)]
        struct S {
            model: ViscosityModel,
        }
        let s: S = toml::from_str("model = \"TpS\"").unwrap();
        assert_eq!(s.model, TemperaturePressureShear);
        assert!(toml::from_str::<S>("model = \"eq19\"").is_err());
    }

    #[test]
    fn density_law() {
        // Exact at the reference temperature; 1e-12 at 100 °C against the hand value 836.10375.
        assert_eq!(density_kg_m3(885.0, 15.0), 885.0);
        assert!(rel(density_kg_m3(885.0, 100.0), 885.0 * (1.0 - 0.00065 * 85.0)) < 1e-12);
        assert!((density_kg_m3(885.0, 100.0) - 836.10375).abs() < 1e-9);
    }

    #[test]
    fn walther_reproduces_its_inputs() {
        // Two exact points of the line; rounding through the double log/pow costs ~1e-13.
        for (k40, k100) in [(115.0, 15.3), (45.0, 8.6)] {
            assert!(rel(walther_kv_mm2_s(k40, k100, 40.0), k40) < 1e-10);
            assert!(rel(walther_kv_mm2_s(k40, k100, 100.0), k100) < 1e-10);
            let k150 = walther_kv_mm2_s(k40, k100, 150.0);
            assert!(k150 < k100 && k150 > 1.0);
        }
        // Hand check of the 15W40 extrapolation: 5.880 mm²/s at 150 °C (1e-3 relative, the hand
        // value is given to 4 figures).
        assert!(rel(walther_kv_mm2_s(115.0, 15.3, 150.0), 5.8804) < 1e-3);
        assert!(walther_kv_mm2_s(0.1, 15.3, 150.0).is_nan());
    }
}
