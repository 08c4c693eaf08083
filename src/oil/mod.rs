//! Lubricating oil: viscosity models, the oil database, SAE J300 grades and fitting.
//!
//! This module owns everything about the oil as a material and nothing about where it flows:
//!
//! - [`Vogel`]: low-shear, ambient-pressure viscosity η(T) = A·exp(B/(T + C)), T in °C.
//! - Barus pressure dependence η(T, p) = η(T)·exp(α p) and [`Cross`] shear thinning
//!   η(T, p, γ̇) = η(T, p)·(r + (1 − r)/(1 + (K γ̇)^m)), r = η∞/η₀ (the paper's eqs. 17–19,
//!   selected by [`ViscosityModel`]).
//! - Density ρ(T) = ρ₁₅·(1 − 0.00065·(T − 15)) ([`density_kg_m3`]) and the kinematic ↔ dynamic
//!   conversion η = ρ·ν; the Walther / ASTM D341 extrapolation ([`walther_kv_mm2_s`]).
//! - [`Oil`] and the embedded [`OilDatabase`] (`data/oils.toml`, reached through [`database`]).
//! - SAE J300 grades ([`Grade`], [`grade_limits`], [`check_grade`]; table in `data/sae_j300.toml`).
//! - Fitting an [`Oil`] to data-sheet values ([`GradeParameters`], [`fit_oil`]).
//!
//! The hand-off to a film solver is [`FilmViscosity`]: η(p, γ̇) at one temperature. This module
//! must not know about films, bearings, grids or engines — it never sees a gap, a speed or a load;
//! the caller computes the temperature, the pressure and the shear rate (γ̇ ≈ U/h) and asks.
//!
//! Units: SI inside (Pa·s, Pa, kg/m³, m²/s, s) except temperature, which is °C as in the Vogel
//! formula. Data-sheet quantities keep their customary units and say so in their names
//! (`kv100_mm2_s` in mm²/s, `hths_mpas` in mPa·s).

mod database;
mod fit;
mod grade;
mod viscosity;

pub use database::{database, Oil, OilDatabase};
pub use fit::{fit_oil, GradeParameters};
pub use grade::{check_grade, grade_limits, winter_limits, Grade, GradeLimits, WinterLimits};
pub use viscosity::{
    density_kg_m3, walther_kv_mm2_s, Cross, FilmViscosity, ReducedPressureMap, ViscosityModel,
    Vogel, DEFAULT_BARUS_LIMIT_PA, DENSITY_EXPANSION_PER_K, HTHS_SHEAR_RATE_PER_S,
    HTHS_TEMPERATURE_C,
};

/// Errors of the oil module: bad input, unknown names, grade violations, failed fits, bad data.
#[derive(Debug, thiserror::Error)]
pub enum OilError {
    /// No oil of that name in the database.
    #[error("unknown oil {name:?}; known oils: {known}")]
    UnknownOil {
        /// The name asked for.
        name: String,
        /// The database's oil names, comma-separated.
        known: String,
    },
    /// The text is not an SAE J300 grade (or names an empty grade such as 25W-8).
    #[error("unknown SAE J300 grade: {0}")]
    UnknownGrade(String),
    /// The text is not a viscosity-model name (`t`, `tp`, `tps`).
    #[error("unknown viscosity model {0:?}; expected \"t\", \"tp\" or \"tps\"")]
    UnknownModel(String),
    /// A data-sheet quantity lies outside the range its SAE J300 grade allows.
    #[error("{quantity} = {value} is outside SAE {grade}: allowed {}", range_text(.min, .max))]
    OutsideGrade {
        /// The quantity with its unit, e.g. `"KV100 (mm²/s)"`.
        quantity: &'static str,
        /// The offending value, in the unit named by `quantity`.
        value: f64,
        /// Inclusive lower limit.
        min: f64,
        /// Exclusive upper limit (`f64::INFINITY` when the grade sets none).
        max: f64,
        /// The grade, e.g. `"0W-20"`.
        grade: String,
    },
    /// An input parameter is outside its allowed range (or not finite).
    #[error("invalid {field} = {value}: allowed {allowed}")]
    InvalidParameter {
        /// The parameter's name as it appears in the input struct or file.
        field: String,
        /// The rejected value.
        value: f64,
        /// The allowed range, in words.
        allowed: String,
    },
    /// The data are valid one by one but no physically sensible model fits them.
    #[error("fit failed: {0}")]
    FitFailed(String),
    /// A data file (embedded or supplied) does not parse or is inconsistent.
    #[error("oil data: {0}")]
    Data(String),
}

fn range_text(min: &f64, max: &f64) -> String {
    if max.is_finite() {
        format!("{min} ≤ value < {max}")
    } else {
        format!("value ≥ {min}")
    }
}

/// `Ok` when `ok` holds, otherwise [`OilError::InvalidParameter`] naming `field`.
///
/// Callers write the condition so that NaN fails it (`x > 0.0`, never `!(x <= 0.0)`).
pub(crate) fn require(ok: bool, field: &str, value: f64, allowed: &str) -> Result<(), OilError> {
    if ok {
        Ok(())
    } else {
        Err(OilError::InvalidParameter {
            field: field.to_string(),
            value,
            allowed: allowed.to_string(),
        })
    }
}

/// Plausibility range of ρ₁₅ (kg/m³); catches g/cm³ entered for kg/m³.
pub(crate) const DENSITY_RANGE_KG_M3: (f64, f64) = (500.0, 1500.0);
/// Upper plausibility bound of α (1/Pa); catches 1/GPa entered for 1/Pa. Engine oils: 1e-8..3e-8.
pub(crate) const ALPHA_MAX_PER_PA: f64 = 1e-7;

/// Checks the material constants shared by [`Oil`] and [`GradeParameters`].
pub(crate) fn validate_material(
    density_15_kg_m3: f64,
    alpha_per_pa: f64,
    cross: &Cross,
) -> Result<(), OilError> {
    let (lo, hi) = DENSITY_RANGE_KG_M3;
    require(
        density_15_kg_m3 > lo && density_15_kg_m3 < hi,
        "density_15_kg_m3",
        density_15_kg_m3,
        &format!("{lo} < ρ15 < {hi} kg/m³ (engine oils are 800–900)"),
    )?;
    require(
        (0.0..ALPHA_MAX_PER_PA).contains(&alpha_per_pa),
        "alpha_per_pa",
        alpha_per_pa,
        &format!("0 ≤ α < {ALPHA_MAX_PER_PA} 1/Pa (engine oils are 1e-8 to 3e-8)"),
    )?;
    cross.validate()
}
