//! The study's crankshaft (`[crankshaft]`, used by `numerics.load_model = "coupled"`): the
//! equivalent-beam data in engineering units and the reduced model built from them with the
//! study's engine and main-bearing data.

use super::{Study, StudyError};
use crate::crankshaft::{BeamModelOptions, CrankshaftGeometry, CrankshaftModel, ReducedCrankshaft};
use serde::{Deserialize, Serialize};

/// `[crankshaft]`: the equivalent beam of [`CrankshaftGeometry`] (whose doc says how it is
/// made), with the journal diameter and length taken from `[main_bearings]` and the crank
/// radius from the stroke. Every field has the default crankshaft's value.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(default, deny_unknown_fields)]
pub struct CrankshaftSpec {
    /// Journal spacing (cylinder pitch), mm. Default 152.
    pub cylinder_pitch_mm: f64,
    /// Crank-pin diameter, mm. Default 100.
    pub pin_diameter_mm: f64,
    /// Web thickness along the axis, mm. Default 30.
    pub web_thickness_mm: f64,
    /// Web width, mm (mass only). Default 170.
    pub web_width_mm: f64,
    /// Web bending and shear stiffness as a fraction of the journal's. Default 0.3.
    pub web_stiffness_ratio: f64,
    /// Fixed-interface modes kept in the Craig–Bampton reduction (0: Guyan). Default 4.
    pub modes: usize,
    /// Hinges at the inner journals (no bending moment across a support: the determinate
    /// limit, for checks). Default false.
    pub hinged_at_journals: bool,
    /// Include the shaft's inertia. Default true.
    pub shaft_inertia: bool,
}

impl Default for CrankshaftSpec {
    fn default() -> Self {
        let g = CrankshaftGeometry::default();
        Self {
            cylinder_pitch_mm: g.cylinder_pitch_m * 1e3,
            pin_diameter_mm: g.pin_diameter_m * 1e3,
            web_thickness_mm: g.web_thickness_m * 1e3,
            web_width_mm: g.web_width_m * 1e3,
            web_stiffness_ratio: g.web_stiffness_ratio,
            modes: 4,
            hinged_at_journals: false,
            shaft_inertia: true,
        }
    }
}

impl Study {
    /// The equivalent crankshaft beam's geometry (SI).
    pub fn crankshaft_geometry(&self) -> CrankshaftGeometry {
        let s = &self.crankshaft;
        let b = &self.main_bearings;
        CrankshaftGeometry {
            n_throws: self.engine.firing_order.len(),
            cylinder_pitch_m: s.cylinder_pitch_mm * 1e-3,
            journal_diameter_m: b.diameter_mm * 1e-3,
            journal_length_m: b.width_mm * 1e-3,
            pin_diameter_m: s.pin_diameter_mm * 1e-3,
            web_thickness_m: s.web_thickness_mm * 1e-3,
            web_width_m: s.web_width_mm * 1e-3,
            crank_radius_m: 0.5 * self.engine.stroke_mm * 1e-3,
            web_stiffness_ratio: s.web_stiffness_ratio,
            ..CrankshaftGeometry::default()
        }
    }

    /// The Craig–Bampton reduced crankshaft of the study.
    pub fn reduced_crankshaft(&self) -> Result<ReducedCrankshaft, StudyError> {
        let fail =
            |e: crate::crankshaft::CrankshaftError| self.invalid("crankshaft", "", &e.to_string());
        let beam = self.crankshaft_geometry().to_beam().map_err(fail)?;
        let model = CrankshaftModel::new(
            &beam,
            &BeamModelOptions {
                hinged_at_journals: self.crankshaft.hinged_at_journals,
                elements_per_segment: 1,
            },
        )
        .map_err(fail)?;
        model.reduce(self.crankshaft.modes).map_err(fail)
    }

    /// Checks `[crankshaft]`, naming the field.
    pub(super) fn validate_crankshaft(&self) -> Result<(), StudyError> {
        let s = &self.crankshaft;
        for (field, v, lo, hi) in [
            (
                "crankshaft.cylinder_pitch_mm",
                s.cylinder_pitch_mm,
                20.0,
                2000.0,
            ),
            ("crankshaft.pin_diameter_mm", s.pin_diameter_mm, 5.0, 1000.0),
            (
                "crankshaft.web_thickness_mm",
                s.web_thickness_mm,
                1.0,
                500.0,
            ),
            ("crankshaft.web_width_mm", s.web_width_mm, 5.0, 2000.0),
        ] {
            self.check(field, v, lo, hi, &format!("{lo} to {hi} mm"))?;
        }
        self.check(
            "crankshaft.web_stiffness_ratio",
            s.web_stiffness_ratio,
            1e-3,
            10.0,
            "0.001 to 10",
        )?;
        if s.modes > 40 {
            return Err(self.invalid("crankshaft.modes", s.modes, "0 to 40"));
        }
        // Geometry that does not close (pin length ≤ 0) and the like.
        self.crankshaft_geometry()
            .validate()
            .map_err(|e| self.invalid("crankshaft", "", &e.to_string()))
    }
}
