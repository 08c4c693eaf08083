//! Elastic compliance of a bearing's surfaces: how far a surface recedes under a pressure field.
//!
//! This module owns compliance *models* only — the relation δ = C·p between a normal pressure
//! field p (Pa) and the normal displacement δ (m) that opens the gap. It must not know films,
//! journals, engines or grids: the film layer ([`crate::film`]) asks a model for its
//! compliance and applies it cell by cell inside its own Newton iteration.
//!
//! A compliance matrix condensed from an external FE model of shell and housing is read and
//! applied by [`FeCompliance`] (module `fe`).
//!
//! # Built-in model: thin elastic layer on a rigid backing (Winkler / column model)
//!
//! A layer of thickness t, bonded to a rigid backing and loaded by a pressure that varies
//! slowly on the scale of t, deforms in uniaxial strain (the lateral strains are held by the
//! neighbouring material), so each column compresses independently:
//!
//! ```text
//!   δ = p·t / E_c,    E_c = E·(1 − ν) / ((1 + ν)·(1 − 2ν))     (constrained, oedometric modulus)
//! ```
//!
//! (Johnson, *Contact Mechanics*, 1985, §5.9 "thin elastic layer"; the same column model is
//! used for compliant bearing linings in EHL.) Positive pressure opens the gap, δ ≥ 0.
//!
//! # Limits of validity
//! - Local (Winkler): no spreading of the deflection to neighbouring points. It is exact for
//!   a thin layer on a rigid support and a lower bound on the compliance otherwise.
//! - The effective thickness t is a *lumped estimate*: in an engine, lining, steel back and
//!   housing all deform, and their combined response is not a layer. A single t (lining +
//!   steel back + an allowance for the housing) is a first-order stand-in to be calibrated
//!   against a finite-element compliance matrix of the housing when one exists.
//! - Linear elasticity, small displacements.

mod fe;
pub use fe::{CondensedCompliance, FeCompliance, Patch};

/// Errors of the compliance models: a datum out of its range.
#[derive(Debug, thiserror::Error)]
pub enum ElasticError {
    /// A model datum is outside its allowed range.
    #[error("invalid elastic input `{field}` = {value}: allowed {allowed}")]
    InvalidInput {
        /// Name of the offending field.
        field: &'static str,
        /// Its value.
        value: f64,
        /// The allowed range, in words.
        allowed: &'static str,
    },
    /// A compliance file cannot be used (line 0: the file as a whole).
    #[error("{}{}: {message}", path.display(), if *line > 0 { format!(", line {line}") } else { String::new() })]
    File {
        /// The file.
        path: std::path::PathBuf,
        /// 1-based line, 0 for the whole file.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// The FE nodes do not form a usable grid.
    #[error("{0}")]
    Grid(String),
    /// The FE matrix is not a compliance (size, symmetry, sign).
    #[error("{0}")]
    Matrix(String),
}

/// Thin elastic layer on a rigid backing (column model, see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LayerCompliance {
    /// Effective layer thickness t, m (a lumped estimate, see the module docs).
    pub thickness_m: f64,
    /// Young's modulus E of the layer, Pa.
    pub youngs_modulus_pa: f64,
    /// Poisson's ratio ν of the layer, in [0, 0.5).
    pub poisson_ratio: f64,
}

impl LayerCompliance {
    /// Checks every datum, naming the field that is out of range.
    pub fn validate(&self) -> Result<(), ElasticError> {
        if !(self.thickness_m > 0.0 && self.thickness_m.is_finite()) {
            return Err(ElasticError::InvalidInput {
                field: "thickness_m",
                value: self.thickness_m,
                allowed: "> 0 m (finite)",
            });
        }
        if !(self.youngs_modulus_pa > 0.0 && self.youngs_modulus_pa.is_finite()) {
            return Err(ElasticError::InvalidInput {
                field: "youngs_modulus_pa",
                value: self.youngs_modulus_pa,
                allowed: "> 0 Pa (finite)",
            });
        }
        // ν → 0.5 makes the layer incompressible: E_c → ∞ and the column model degenerates.
        if !(self.poisson_ratio >= 0.0 && self.poisson_ratio < 0.5) {
            return Err(ElasticError::InvalidInput {
                field: "poisson_ratio",
                value: self.poisson_ratio,
                allowed: "[0, 0.5)",
            });
        }
        Ok(())
    }

    /// Constrained (oedometric) modulus E_c = E(1 − ν)/((1 + ν)(1 − 2ν)), Pa.
    pub fn constrained_modulus_pa(&self) -> f64 {
        let (e, nu) = (self.youngs_modulus_pa, self.poisson_ratio);
        e * (1.0 - nu) / ((1.0 + nu) * (1.0 - 2.0 * nu))
    }

    /// Compliance C = t/E_c, m/Pa: the gap opening per unit pressure.
    pub fn compliance_m_per_pa(&self) -> f64 {
        self.thickness_m / self.constrained_modulus_pa()
    }

    /// Displacement δ = C·p of a column under pressure `pressure_pa` (Pa), m; positive opens
    /// the gap.
    pub fn displacement_m(&self, pressure_pa: f64) -> f64 {
        self.compliance_m_per_pa() * pressure_pa
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn layer() -> LayerCompliance {
        LayerCompliance {
            thickness_m: 3e-3,
            youngs_modulus_pa: 90e9,
            poisson_ratio: 0.33,
        }
    }

    /// Uniform pressure on the column model: δ = p·t·(1+ν)(1−2ν)/(E(1−ν)), written out here
    /// independently of the implementation's E_c. Round-off only: 1e-14 relative.
    #[test]
    fn uniform_pressure_closed_form() {
        let l = layer();
        let p = 250e6;
        let expect = p * 3e-3 * (1.33 * 0.34) / (90e9 * 0.67);
        let got = l.displacement_m(p);
        assert!(((got - expect) / expect).abs() < 1e-14, "{got} vs {expect}");
        // ν = 0: uniaxial strain and uniaxial stress coincide, E_c = E.
        let l0 = LayerCompliance {
            poisson_ratio: 0.0,
            ..l
        };
        assert_eq!(l0.constrained_modulus_pa(), 90e9);
        // Linear in p and in t.
        let l2 = LayerCompliance {
            thickness_m: 6e-3,
            ..l
        };
        assert!((l2.displacement_m(p) - 2.0 * got).abs() < 1e-15 * got.abs().max(1e-30));
        assert_eq!(l.displacement_m(0.0), 0.0);
    }

    #[test]
    fn validate_names_the_field() {
        assert!(layer().validate().is_ok());
        for (bad, field) in [
            (
                LayerCompliance {
                    thickness_m: 0.0,
                    ..layer()
                },
                "thickness_m",
            ),
            (
                LayerCompliance {
                    youngs_modulus_pa: f64::NAN,
                    ..layer()
                },
                "youngs_modulus_pa",
            ),
            (
                LayerCompliance {
                    poisson_ratio: 0.5,
                    ..layer()
                },
                "poisson_ratio",
            ),
        ] {
            match bad.validate() {
                Err(ElasticError::InvalidInput { field: f, .. }) => assert_eq!(f, field),
                Ok(()) => panic!("{field} accepted"),
                Err(other) => panic!("{field}: {other}"),
            }
        }
    }
}
