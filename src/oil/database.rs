//! [`Oil`] and the embedded oil database (`data/oils.toml`).

use std::sync::OnceLock;

use serde::{Deserialize, Serialize};

use super::viscosity::{DEFAULT_BARUS_LIMIT_PA, HTHS_SHEAR_RATE_PER_S, HTHS_TEMPERATURE_C};
use super::{
    check_grade, density_kg_m3, require, validate_material, Cross, FilmViscosity, Grade, OilError,
    ViscosityModel, Vogel,
};

const OILS_TOML: &str = include_str!("../../data/oils.toml");

/// One oil: the viscosity model (Vogel, Barus α, Cross) and density, plus the data-sheet values
/// it came from.
///
/// The model fields (`vogel`, `density_15_kg_m3`, `alpha_per_pa`, `cross`) are what every
/// computation uses; `kv40_mm2_s`, `kv100_mm2_s` and `hths_mpas` are the data-sheet values,
/// kept for reporting and grade checks. A model need not reproduce them exactly (the two
/// physics.md oils fit their 150 °C point from Walther, not from HTHS; see `data/oils.toml`).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Oil {
    /// Display and lookup name, e.g. `"SAE 0W20"`.
    pub name: String,
    /// SAE J300 grade text, e.g. `"0W-20"`; checked by [`Oil::validate`] when present.
    pub grade: Option<String>,
    /// Low-shear, ambient-pressure viscosity–temperature law.
    pub vogel: Vogel,
    /// Density at 15 °C, kg/m³.
    pub density_15_kg_m3: f64,
    /// Barus pressure–viscosity coefficient, 1/Pa.
    pub alpha_per_pa: f64,
    /// Shear thinning.
    pub cross: Cross,
    /// Data-sheet kinematic viscosity at 40 °C, mm²/s.
    pub kv40_mm2_s: Option<f64>,
    /// Data-sheet kinematic viscosity at 100 °C, mm²/s.
    pub kv100_mm2_s: Option<f64>,
    /// Data-sheet HTHS viscosity (150 °C, 10⁶ 1/s), mPa·s.
    pub hths_mpas: Option<f64>,
}

impl Oil {
    /// Low-shear, ambient-pressure (Vogel) dynamic viscosity at `t_c` (°C), Pa·s.
    pub fn viscosity_pas(&self, t_c: f64) -> f64 {
        self.vogel.viscosity_pas(t_c)
    }

    /// Density at `t_c` (°C): ρ₁₅·(1 − 0.00065·(T − 15)), kg/m³.
    pub fn density_kg_m3(&self, t_c: f64) -> f64 {
        density_kg_m3(self.density_15_kg_m3, t_c)
    }

    /// Low-shear kinematic viscosity at `t_c` (°C), mm²/s.
    pub fn kinematic_mm2_s(&self, t_c: f64) -> f64 {
        self.viscosity_pas(t_c) / self.density_kg_m3(t_c) * 1e6
    }

    /// The model's HTHS: η at 150 °C, p = 0 and γ̇ = 10⁶ 1/s with the Cross factor, mPa·s.
    pub fn hths_model_mpas(&self) -> f64 {
        self.viscosity_pas(HTHS_TEMPERATURE_C) * self.cross.factor(HTHS_SHEAR_RATE_PER_S) * 1e3
    }

    /// The film solver's viscosity law at `t_c` (°C) under `model`: Barus α only from
    /// [`ViscosityModel::TemperaturePressure`] on, Cross only with
    /// [`ViscosityModel::TemperaturePressureShear`].
    pub fn film_viscosity(&self, model: ViscosityModel, t_c: f64) -> FilmViscosity {
        let eta0_pas = self.viscosity_pas(t_c);
        match model {
            ViscosityModel::Temperature => FilmViscosity::isoviscous(eta0_pas),
            ViscosityModel::TemperaturePressure => FilmViscosity {
                eta0_pas,
                alpha_per_pa: self.alpha_per_pa,
                cross: None,
                barus_limit_pa: DEFAULT_BARUS_LIMIT_PA,
            },
            ViscosityModel::TemperaturePressureShear => FilmViscosity {
                eta0_pas,
                alpha_per_pa: self.alpha_per_pa,
                cross: Some(self.cross),
                barus_limit_pa: DEFAULT_BARUS_LIMIT_PA,
            },
        }
    }

    /// Checks the model constants and data-sheet values, and the grade if one is given.
    ///
    /// The grade is checked with the data-sheet KV100 and HTHS where present, otherwise with the
    /// model's own values ([`Oil::kinematic_mm2_s`] at 100 °C, [`Oil::hths_model_mpas`]).
    ///
    /// # Errors
    /// [`OilError::InvalidParameter`] naming the first bad field, [`OilError::UnknownGrade`] or
    /// [`OilError::OutsideGrade`].
    pub fn validate(&self) -> Result<(), OilError> {
        self.vogel.validate()?;
        validate_material(self.density_15_kg_m3, self.alpha_per_pa, &self.cross)?;
        for (field, value) in [
            ("kv40_mm2_s", self.kv40_mm2_s),
            ("kv100_mm2_s", self.kv100_mm2_s),
            ("hths_mpas", self.hths_mpas),
        ] {
            if let Some(v) = value {
                require(v > 0.0 && v.is_finite(), field, v, "finite > 0")?;
            }
        }
        if let (Some(kv40), Some(kv100)) = (self.kv40_mm2_s, self.kv100_mm2_s) {
            require(
                kv40 > kv100,
                "kv40_mm2_s",
                kv40,
                &format!("> kv100_mm2_s = {kv100}"),
            )?;
        }
        if let Some(text) = &self.grade {
            let grade: Grade = text.parse()?;
            let kv100 = self
                .kv100_mm2_s
                .unwrap_or_else(|| self.kinematic_mm2_s(100.0));
            let hths = self.hths_mpas.unwrap_or_else(|| self.hths_model_mpas());
            check_grade(kv100, hths, &grade)?;
        }
        Ok(())
    }
}

/// A set of named oils, looked up case-, space- and dash-insensitively.
#[derive(Clone, Debug)]
pub struct OilDatabase {
    oils: Vec<Oil>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct OilFile {
    oil: Vec<Oil>,
}

/// The lookup key: lower case, without whitespace, `-` and `_`, and without a leading `sae`.
fn lookup_key(name: &str) -> String {
    let compact: String = name
        .chars()
        .filter(|c| !c.is_whitespace() && *c != '-' && *c != '_')
        .flat_map(char::to_lowercase)
        .collect();
    match compact.strip_prefix("sae") {
        Some(rest) => rest.to_string(),
        None => compact,
    }
}

impl OilDatabase {
    /// Parses and validates a database in the `data/oils.toml` format (`[[oil]]` tables with
    /// the fields of [`Oil`]).
    ///
    /// # Errors
    /// [`OilError::Data`] if the text does not parse, an oil is invalid (see [`Oil::validate`]),
    /// a name is empty, or two names share a lookup key.
    pub fn from_toml_str(text: &str) -> Result<OilDatabase, OilError> {
        let file: OilFile = toml::from_str(text).map_err(|e| OilError::Data(e.to_string()))?;
        let mut keys: Vec<String> = Vec::with_capacity(file.oil.len());
        for oil in &file.oil {
            let key = lookup_key(&oil.name);
            if key.is_empty() {
                return Err(OilError::Data(format!("oil name {:?} is empty", oil.name)));
            }
            if let Some(i) = keys.iter().position(|k| *k == key) {
                return Err(OilError::Data(format!(
                    "oil names {:?} and {:?} are the same for lookup",
                    file.oil[i].name, oil.name
                )));
            }
            keys.push(key);
            oil.validate()
                .map_err(|e| OilError::Data(format!("oil {:?}: {e}", oil.name)))?;
        }
        Ok(OilDatabase { oils: file.oil })
    }

    /// The oil called `name`, ignoring case, whitespace, `-`, `_` and a leading `SAE`:
    /// `"SAE 0W20"`, `"0w-20"` and `"sae0w20"` all find `SAE 0W20`.
    ///
    /// # Errors
    /// [`OilError::UnknownOil`] listing the known names.
    pub fn get(&self, name: &str) -> Result<&Oil, OilError> {
        let key = lookup_key(name);
        self.oils
            .iter()
            .find(|o| lookup_key(&o.name) == key)
            .ok_or_else(|| OilError::UnknownOil {
                name: name.to_string(),
                known: self.names().join(", "),
            })
    }

    /// The oil names, in file order.
    pub fn names(&self) -> Vec<&str> {
        self.oils.iter().map(|o| o.name.as_str()).collect()
    }

    /// All oils, in file order.
    pub fn oils(&self) -> &[Oil] {
        &self.oils
    }
}

/// The embedded oil database (`data/oils.toml`), parsed and validated on first use.
///
/// # Panics
/// If the embedded file does not parse or fails validation. The file is part of the crate and
/// covered by tests, so this cannot happen in a build whose tests pass.
pub fn database() -> &'static OilDatabase {
    static DB: OnceLock<OilDatabase> = OnceLock::new();
    DB.get_or_init(|| {
        OilDatabase::from_toml_str(OILS_TOML)
            .unwrap_or_else(|e| panic!("embedded data/oils.toml is invalid: {e}"))
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::oil::{fit_oil, walther_kv_mm2_s, GradeParameters};

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs()
    }

    /// The oils whose constants physics.md gives; the others are *typical* fits.
    const PHYSICS_OILS: [&str; 2] = ["SAE 15W40", "SAE 0W20"];

    fn params(oil: &Oil) -> GradeParameters {
        GradeParameters {
            name: oil.name.clone(),
            grade: oil.grade.clone(),
            kv40_mm2_s: oil.kv40_mm2_s.unwrap(),
            kv100_mm2_s: oil.kv100_mm2_s.unwrap(),
            hths_mpas: oil.hths_mpas.unwrap(),
            density_15_kg_m3: oil.density_15_kg_m3,
            alpha_per_pa: oil.alpha_per_pa,
            cross: oil.cross,
        }
    }

    #[test]
    fn embedded_database_loads() {
        let names = database().names();
        for n in PHYSICS_OILS {
            assert!(names.contains(&n), "{names:?}");
        }
        assert!(names.len() >= 5, "{names:?}");
    }

    #[test]
    fn physics_oils_keep_their_constants() {
        // Exact: the file must carry physics.md's constants unchanged.
        let o = database().get("SAE 15W40").unwrap();
        assert_eq!(
            (o.vogel.a_pas, o.vogel.b_k, o.vogel.c_k),
            (7.280e-5, 1089.3, 110.7)
        );
        assert_eq!((o.density_15_kg_m3, o.alpha_per_pa), (885.0, 1.5e-8));
        assert_eq!((o.cross.r, o.cross.k_s, o.cross.m), (0.88, 1e-6, 0.9));
        let o = database().get("SAE 0W20").unwrap();
        assert_eq!(
            (o.vogel.a_pas, o.vogel.b_k, o.vogel.c_k),
            (7.326e-5, 1001.9, 120.7)
        );
        assert_eq!((o.density_15_kg_m3, o.alpha_per_pa), (845.0, 1.2e-8));
        assert_eq!((o.cross.r, o.cross.k_s, o.cross.m), (0.89, 1e-6, 0.9));
        assert_eq!(
            (o.kv40_mm2_s, o.kv100_mm2_s, o.hths_mpas),
            (Some(45.0), Some(8.6), Some(2.65))
        );
    }

    #[test]
    fn lookup_variants() {
        let db = database();
        for q in [
            "SAE 0W20",
            "0w-20",
            "sae0w20",
            "  SAE 0W-20 ",
            "0W_20",
            "Sae 0w20",
        ] {
            assert_eq!(db.get(q).unwrap().name, "SAE 0W20", "{q}");
        }
        for q in ["15W40", "sae 15w-40"] {
            assert_eq!(db.get(q).unwrap().name, "SAE 15W40", "{q}");
        }
        match db.get("5W-50") {
            Err(e @ OilError::UnknownOil { .. }) => {
                let msg = e.to_string();
                assert!(msg.contains("5W-50") && msg.contains("SAE 0W20"), "{msg}");
            }
            other => panic!("expected UnknownOil, got {other:?}"),
        }
        assert!(db.get("").is_err());
    }

    #[test]
    fn data_sheet_kv_reproduced_by_model() {
        // physics.md's constants reproduce their KV40/KV100 to 0.2 % (rounding of the
        // constants); the typical oils are exact fits rounded to 7 figures. 0.5 % for all.
        for oil in database().oils() {
            for (t, kv) in [(40.0, oil.kv40_mm2_s), (100.0, oil.kv100_mm2_s)] {
                let kv = kv.unwrap();
                let got = oil.kinematic_mm2_s(t);
                assert!(rel(got, kv) < 5e-3, "{}: KV{t} {got} vs {kv}", oil.name);
            }
        }
    }

    #[test]
    fn every_oil_meets_its_grade_with_data_sheet_and_model_values() {
        for oil in database().oils() {
            let grade: Grade = oil.grade.as_deref().unwrap().parse().unwrap();
            check_grade(oil.kv100_mm2_s.unwrap(), oil.hths_mpas.unwrap(), &grade)
                .unwrap_or_else(|e| panic!("{}: {e}", oil.name));
            check_grade(oil.kinematic_mm2_s(100.0), oil.hths_model_mpas(), &grade)
                .unwrap_or_else(|e| panic!("{} (model): {e}", oil.name));
        }
    }

    #[test]
    fn typical_oils_are_fits_of_their_data() {
        // The *typical* entries' Vogel constants were written by `fit_oil` and rounded to 7
        // significant figures: 1e-6 relative in viscosity over 20–150 °C covers that rounding.
        for oil in database().oils() {
            if PHYSICS_OILS.contains(&oil.name.as_str()) {
                continue;
            }
            let fit = fit_oil(&params(oil)).unwrap();
            for t in [20.0, 40.0, 70.0, 100.0, 125.0, 150.0] {
                let (a, b) = (oil.viscosity_pas(t), fit.viscosity_pas(t));
                assert!(rel(a, b) < 1e-6, "{} at {t} °C: {a} vs fit {b}", oil.name);
            }
            // So they reproduce their data-sheet HTHS under their own model (same 1e-6).
            assert!(rel(oil.hths_model_mpas(), oil.hths_mpas.unwrap()) < 1e-6);
        }
    }

    #[test]
    fn physics_oils_hths_model_gap_is_as_documented() {
        // physics.md's Vogel constants fit a Walther 150 °C point, so with Cross (K = 1e-6 s,
        // m = 0.9: factor r + (1 − r)/2 at 10⁶ 1/s) the model HTHS is 4.466 / 2.803 mPa·s against
        // data-sheet 4.2 / 2.65 — 6 % high. Pin the model values to 0.1 % (hand calculation)
        // so a change of data or formula is noticed.
        let db = database();
        assert!(rel(db.get("SAE 15W40").unwrap().hths_model_mpas(), 4.4658) < 1e-3);
        assert!(rel(db.get("SAE 0W20").unwrap().hths_model_mpas(), 2.8034) < 1e-3);
    }

    #[test]
    fn fitted_150c_viscosity_close_to_walther() {
        // The fit takes its 150 °C point from HTHS / cross.factor(10⁶); Walther extrapolates
        // KV40 and KV100 instead. They are independent estimates and agree only as well as the
        // Cross parameters match the real HTHS/low-shear ratio: physics.md says that ratio is
        // about 0.88, the Cross model gives 0.94–0.945, so the fitted η150 is ~6 % below Walther
        // (4.468 vs 4.747 mPa·s for 15W40, 2.804 vs 2.968 for 0W20). Tolerance 8 %.
        for name in PHYSICS_OILS {
            let oil = database().get(name).unwrap();
            let fit = fit_oil(&params(oil)).unwrap();
            let nu_w = walther_kv_mm2_s(oil.kv40_mm2_s.unwrap(), oil.kv100_mm2_s.unwrap(), 150.0);
            let eta_w = nu_w * 1e-6 * fit.density_kg_m3(150.0);
            let eta_fit = fit.viscosity_pas(150.0);
            assert!(
                rel(eta_fit, eta_w) < 0.08,
                "{name}: fitted {eta_fit} vs Walther {eta_w} Pa·s"
            );
            // And the physics.md constants themselves match Walther at 150 °C (they were fitted
            // to it): 0.5 %, the rounding of the table.
            assert!(rel(oil.viscosity_pas(150.0), eta_w) < 5e-3);
        }
    }

    #[test]
    fn film_viscosity_per_model() {
        let oil = database().get("SAE 0W20").unwrap();
        let t = 100.0;
        let eta0 = oil.viscosity_pas(t);
        for model in ViscosityModel::ALL {
            let fv = oil.film_viscosity(model, t);
            // eta0 is the Vogel value in every model (exact: same expression).
            assert_eq!(fv.eta0_pas, eta0);
            let (alpha, cross) = match model {
                ViscosityModel::Temperature => (0.0, None),
                ViscosityModel::TemperaturePressure => (oil.alpha_per_pa, None),
                ViscosityModel::TemperaturePressureShear => (oil.alpha_per_pa, Some(oil.cross)),
            };
            assert_eq!((fv.alpha_per_pa, fv.cross), (alpha, cross), "{model}");
            // η(p, γ̇) follows eq. 17/18/19 (1e-14 relative: one exp and two products).
            let (p, g) = (5e7, 2e6);
            let want = eta0 * (alpha * p).exp() * cross.map_or(1.0, |c: Cross| c.factor(g));
            assert!(rel(fv.eta_pas(p, g), want) < 1e-14);
        }
    }

    #[test]
    fn oil_conversions() {
        let oil = database().get("SAE 15W40").unwrap();
        // Exact at 15 °C; the kinematic value is η/ρ by definition (1e-14).
        assert_eq!(oil.density_kg_m3(15.0), 885.0);
        let nu = oil.viscosity_pas(100.0) / oil.density_kg_m3(100.0) * 1e6;
        assert!(rel(oil.kinematic_mm2_s(100.0), nu) < 1e-14);
        // hths_model_mpas is η150 · factor(1e6) in mPa·s (1e-14).
        let h = oil.viscosity_pas(150.0) * oil.cross.factor(1e6) * 1e3;
        assert!(rel(oil.hths_model_mpas(), h) < 1e-14);
    }

    const GOOD: &str = r#"
[[oil]]
name = "Test 0W20"
grade = "0W-20"
vogel = { a_pas = 7.326e-5, b_k = 1001.9, c_k = 120.7 }
density_15_kg_m3 = 845.0
alpha_per_pa = 1.2e-8
cross = { r = 0.89, k_s = 1e-6, m = 0.9 }
kv100_mm2_s = 8.6
"#;

    #[test]
    fn custom_database_and_bad_files() {
        let db = OilDatabase::from_toml_str(GOOD).unwrap();
        assert_eq!(db.names(), ["Test 0W20"]);
        assert_eq!(db.get("test0w20").unwrap().hths_mpas, None);
        let bad = [
            // Unknown field (typo).
            GOOD.replace("alpha_per_pa", "alpha_per_Pa"),
            // Missing required field.
            GOOD.replace("density_15_kg_m3 = 845.0", ""),
            // Duplicate lookup key.
            format!("{GOOD}{}", GOOD.replace("Test 0W20", "test 0w-20")),
            // Invalid value: density in g/cm³.
            GOOD.replace("845.0", "0.845"),
            // Outside its grade: KV100 of a 0W-20 at 6.0.
            GOOD.replace("8.6", "6.0"),
            // Unknown grade.
            GOOD.replace("\"0W-20\"", "\"0W-25\""),
            // Not TOML.
            "[[oil]\nname=".to_string(),
        ];
        for text in bad {
            match OilDatabase::from_toml_str(&text) {
                Err(OilError::Data(_)) => {}
                other => panic!("expected Data error for\n{text}\ngot {other:?}"),
            }
        }
    }

    #[test]
    fn validate_uses_model_values_without_data_sheet() {
        // Without KV100/HTHS the grade is checked on the model: physics.md 0W20 gives
        // KV100 8.59 mm²/s and HTHS 2.80 mPa·s, inside 0W-20 but above the 0W-16 maximum 8.2.
        let mut oil = database().get("SAE 0W20").unwrap().clone();
        (oil.kv40_mm2_s, oil.kv100_mm2_s, oil.hths_mpas) = (None, None, None);
        assert!(oil.validate().is_ok());
        oil.grade = Some("0W-16".into());
        match oil.validate() {
            Err(OilError::OutsideGrade {
                quantity, value, ..
            }) => {
                assert!(quantity.starts_with("KV100"));
                // The model value, 8.595 mm²/s (0.1 %, hand calculation).
                assert!(rel(value, 8.595) < 1e-3, "{value}");
            }
            other => panic!("expected OutsideGrade, got {other:?}"),
        }
    }
}
