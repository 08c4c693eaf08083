//! Crankshaft data: the equivalent straight beam ([`CrankshaftBeam`]), the geometric description
//! it is usually built from ([`CrankshaftGeometry`]), model options, validation, and the
//! statically determinate lever-rule split.

use serde::{Deserialize, Serialize};

use super::CrankshaftError;

/// Relative tolerance on "the segments of a span add up to the journal spacing".
const SPAN_LENGTH_RTOL: f64 = 1e-9;

/// One prismatic piece of the equivalent beam. Bending is isotropic (the same properties in the
/// x–z and y–z planes), so the matrices do not depend on the crank angle in the bearing frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BeamSegment {
    /// Length along the crank axis, m. > 0.
    pub length_m: f64,
    /// Bending stiffness EI, N·m². > 0.
    pub bending_stiffness_nm2: f64,
    /// Shear stiffness κGA (shear coefficient × shear modulus × area), N. > 0; `f64::INFINITY`
    /// gives an Euler–Bernoulli segment (Φ = 12EI/(κGA·L²) = 0; `inf` in TOML, not
    /// representable in JSON).
    pub shear_stiffness_n: f64,
    /// Mass per unit length ρA, kg/m. > 0.
    pub mass_per_length_kg_m: f64,
    /// Rotary (transverse) mass moment of inertia per unit length ρI about a transverse axis
    /// through the crank axis, kg·m. ≥ 0 (0 drops rotary inertia).
    pub rotary_inertia_kg_m: f64,
}

impl BeamSegment {
    /// A solid circular section of diameter `d` (m) and length `l` (m): I = πd⁴/64,
    /// A = πd²/4, Cowper's shear coefficient κ = 6(1 + ν)/(7 + 6ν), G = E/(2(1 + ν)).
    pub fn solid_circular(material: &Material, d: f64, l: f64) -> Self {
        let a = 0.25 * std::f64::consts::PI * d * d;
        let i = a * d * d / 16.0;
        Self {
            length_m: l,
            bending_stiffness_nm2: material.youngs_modulus_pa * i,
            shear_stiffness_n: material.cowper_circular_shear_coefficient()
                * material.shear_modulus_pa()
                * a,
            mass_per_length_kg_m: material.density_kg_m3 * a,
            rotary_inertia_kg_m: material.density_kg_m3 * i,
        }
    }

    /// Mass of the segment, kg.
    pub fn mass_kg(&self) -> f64 {
        self.length_m * self.mass_per_length_kg_m
    }

    fn validate(&self, at: &str) -> Result<(), CrankshaftError> {
        let f = |name: &str| format!("{at}.{name}");
        require(
            self.length_m > 0.0 && self.length_m.is_finite(),
            &f("length_m"),
            self.length_m,
            "finite > 0 m",
        )?;
        require(
            self.bending_stiffness_nm2 > 0.0 && self.bending_stiffness_nm2.is_finite(),
            &f("bending_stiffness_nm2"),
            self.bending_stiffness_nm2,
            "finite EI > 0 N·m²",
        )?;
        require(
            self.shear_stiffness_n > 0.0,
            &f("shear_stiffness_n"),
            self.shear_stiffness_n,
            "κGA > 0 N (f64::INFINITY for Euler–Bernoulli)",
        )?;
        require(
            self.mass_per_length_kg_m > 0.0 && self.mass_per_length_kg_m.is_finite(),
            &f("mass_per_length_kg_m"),
            self.mass_per_length_kg_m,
            "finite ρA > 0 kg/m",
        )?;
        require(
            self.rotary_inertia_kg_m >= 0.0 && self.rotary_inertia_kg_m.is_finite(),
            &f("rotary_inertia_kg_m"),
            self.rotary_inertia_kg_m,
            "finite ρI ≥ 0 kg·m",
        )
    }
}

/// The part of the beam between two neighbouring main journals: one crank throw.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ThrowSpan {
    /// Axial position of the crank-pin centre (where the throw's force acts), m, same origin
    /// as [`CrankshaftBeam::journal_z_m`]; strictly between the two journal centres.
    pub pin_z_m: f64,
    /// Segments from the left journal centre to the right one (typically journal half, web,
    /// pin, web, journal half); their lengths must add up to the journal spacing.
    pub segments: Vec<BeamSegment>,
}

/// The crankshaft as an equivalent straight beam from the MB1 journal centre to the MB7 journal
/// centre: journal positions and, per throw, the segments of its span.
///
/// Throw k (0-based, cylinder k + 1) lies between journals k and k + 1, as in
/// [`crate::engine`]. The pin's radial offset is not modelled: a transverse pin force acts on
/// the axis at [`ThrowSpan::pin_z_m`] (its moment about the crank axis is torque, and torsion is
/// neglected). Overhangs outside MB1 and MB7 (nose, pulley, flange, flywheel) are not included.
///
/// `Default` is [`CrankshaftGeometry::default`] turned into a beam: a *representative*
/// heavy-duty six, not the paper's data (the paper's crankshaft data did not survive).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CrankshaftBeam {
    /// Main-journal centre positions along the crank axis z, m, strictly increasing: index 0 is
    /// MB1 (free end), the last one MB7 (flywheel end).
    pub journal_z_m: Vec<f64>,
    /// One span per throw, `journal_z_m.len() − 1` of them, in order from the free end.
    pub throws: Vec<ThrowSpan>,
}

impl Default for CrankshaftBeam {
    fn default() -> Self {
        CrankshaftGeometry::default()
            .to_beam()
            .expect("the representative geometry is valid")
    }
}

impl CrankshaftBeam {
    /// Number of main journals (supports).
    pub fn n_journals(&self) -> usize {
        self.journal_z_m.len()
    }

    /// Number of throws (spans).
    pub fn n_throws(&self) -> usize {
        self.throws.len()
    }

    /// Sum of the segment masses, kg (the beam's total mass).
    pub fn total_mass_kg(&self) -> f64 {
        self.throws
            .iter()
            .flat_map(|t| t.segments.iter())
            .map(BeamSegment::mass_kg)
            .sum()
    }

    /// Checks the data, naming the first bad field.
    pub fn validate(&self) -> Result<(), CrankshaftError> {
        let nj = self.journal_z_m.len();
        require(
            nj >= 2,
            "journal_z_m",
            nj as f64,
            "at least 2 journals (entries)",
        )?;
        require(
            self.throws.len() == nj - 1,
            "throws",
            self.throws.len() as f64,
            &format!("one span per pair of journals: {} entries", nj - 1),
        )?;
        for (j, &z) in self.journal_z_m.iter().enumerate() {
            require(z.is_finite(), &format!("journal_z_m[{j}]"), z, "finite m")?;
            if j > 0 {
                let prev = self.journal_z_m[j - 1];
                require(
                    z > prev,
                    &format!("journal_z_m[{j}]"),
                    z,
                    &format!("> journal_z_m[{}] = {prev} m", j - 1),
                )?;
            }
        }
        for (k, t) in self.throws.iter().enumerate() {
            let (z0, z1) = (self.journal_z_m[k], self.journal_z_m[k + 1]);
            require(
                !t.segments.is_empty(),
                &format!("throws[{k}].segments"),
                0.0,
                "at least one segment",
            )?;
            for (s, seg) in t.segments.iter().enumerate() {
                seg.validate(&format!("throws[{k}].segments[{s}]"))?;
            }
            let len: f64 = t.segments.iter().map(|s| s.length_m).sum();
            let spacing = z1 - z0;
            require(
                (len - spacing).abs() <= SPAN_LENGTH_RTOL * spacing,
                &format!("throws[{k}].segments"),
                len,
                &format!(
                    "total length = journal spacing {spacing} m (rel. tol. {SPAN_LENGTH_RTOL})"
                ),
            )?;
            require(
                t.pin_z_m > z0 && t.pin_z_m < z1,
                &format!("throws[{k}].pin_z_m"),
                t.pin_z_m,
                &format!("strictly inside ({z0}, {z1}) m"),
            )?;
        }
        Ok(())
    }
}

/// Linear-elastic isotropic material of the crankshaft.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Material {
    /// Young's modulus E, Pa. Default 210 GPa (steel). > 0.
    pub youngs_modulus_pa: f64,
    /// Poisson's ratio ν. Default 0.30. In (−1, 0.5).
    pub poisson_ratio: f64,
    /// Density ρ, kg/m³. Default 7850. > 0.
    pub density_kg_m3: f64,
}

impl Default for Material {
    fn default() -> Self {
        Self {
            youngs_modulus_pa: 210e9,
            poisson_ratio: 0.30,
            density_kg_m3: 7850.0,
        }
    }
}

impl Material {
    /// Shear modulus G = E/(2(1 + ν)), Pa.
    pub fn shear_modulus_pa(&self) -> f64 {
        self.youngs_modulus_pa / (2.0 * (1.0 + self.poisson_ratio))
    }

    /// Cowper's (1966) shear coefficient of a solid circular section, κ = 6(1 + ν)/(7 + 6ν)
    /// (0.886 for ν = 0.3).
    pub fn cowper_circular_shear_coefficient(&self) -> f64 {
        6.0 * (1.0 + self.poisson_ratio) / (7.0 + 6.0 * self.poisson_ratio)
    }

    /// Checks the data, naming the field.
    pub fn validate(&self) -> Result<(), CrankshaftError> {
        require(
            self.youngs_modulus_pa > 0.0 && self.youngs_modulus_pa.is_finite(),
            "material.youngs_modulus_pa",
            self.youngs_modulus_pa,
            "finite E > 0 Pa",
        )?;
        require(
            self.poisson_ratio > -1.0 && self.poisson_ratio < 0.5,
            "material.poisson_ratio",
            self.poisson_ratio,
            "−1 < ν < 0.5",
        )?;
        require(
            self.density_kg_m3 > 0.0 && self.density_kg_m3.is_finite(),
            "material.density_kg_m3",
            self.density_kg_m3,
            "finite ρ > 0 kg/m³",
        )
    }
}

/// Geometric description of an in-line crankshaft with equal throws, from which the
/// equivalent beam is built ([`CrankshaftGeometry::to_beam`]).
///
/// Every span is `[journal half, web, pin, web, journal half]`, the pin centred between the
/// journals. `Default` is a *representative* heavy-duty six-cylinder crankshaft (physics.md §7:
/// Ø115 mm journals, 40 mm bearings; the other dimensions are typical of a 127 × 165 mm
/// engine) — not the paper's data.
///
/// How the equivalent beam is built (a modelling choice, state it when quoting results):
/// - journal and pin segments are solid circular Timoshenko sections of their diameters
///   ([`BeamSegment::solid_circular`]);
/// - a web segment (length = web thickness) has `web_stiffness_ratio` × the journal's EI and
///   κGA. The value is an assumption, not derived: a straight-beam web section taken from the
///   real web (w × h ≈ 170 × 190 mm) would be ~10× stiffer than the journal, while the
///   classical frame idealisation (web as a beam of length r bending over its thickness) would
///   be ~50× softer; the truth for a strongly overlapped throw lies between. The default 0.3
///   makes a whole throw bend like a journal-diameter shaft of about 0.46 of its stiffness.
///   Calibrate it against an FE model of the actual crankshaft when one is available. (With it
///   the default beam's first free–free bending frequency is ≈ 296 Hz; on rigid main bearings
///   the lowest is ≈ 3.2 kHz.);
/// - mass: journal and pin from their sections; the web as a w × h rectangle, h = r +
///   (D_journal + D_pin)/2; counterweights are not included;
/// - rotary inertia per length about a transverse axis through the crank axis, averaged over
///   the throw orientation (the pin's and web's offset contribute ρA·d²/2, d the offset of
///   their centroid), so it is the same in both bending planes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CrankshaftGeometry {
    /// Number of throws (cylinders); journals = throws + 1. Default 6. ≥ 1.
    pub n_throws: usize,
    /// Journal spacing = cylinder pitch (bore spacing), m. Default 0.152.
    pub cylinder_pitch_m: f64,
    /// Main-journal diameter, m. Default 0.115.
    pub journal_diameter_m: f64,
    /// Length of the journal segment (≈ bearing width), m. Default 0.040.
    pub journal_length_m: f64,
    /// Crank-pin diameter, m. Default 0.100.
    pub pin_diameter_m: f64,
    /// Web thickness along the axis, m. Default 0.030. The pin length is the rest of the pitch,
    /// pitch − journal − 2·web (0.052 m by default), and must be > 0.
    pub web_thickness_m: f64,
    /// Web width perpendicular to the throw plane, m (mass only). Default 0.170.
    pub web_width_m: f64,
    /// Crank radius r = stroke/2, m (web height and rotary inertia only). Default 0.0825.
    pub crank_radius_m: f64,
    /// Web EI and κGA as a fraction of the journal's (see the type's doc). Default 0.3. > 0.
    pub web_stiffness_ratio: f64,
    /// Material. Default steel, 210 GPa, ν = 0.3, 7850 kg/m³.
    pub material: Material,
}

impl Default for CrankshaftGeometry {
    fn default() -> Self {
        Self {
            n_throws: 6,
            cylinder_pitch_m: 0.152,
            journal_diameter_m: 0.115,
            journal_length_m: 0.040,
            pin_diameter_m: 0.100,
            web_thickness_m: 0.030,
            web_width_m: 0.170,
            crank_radius_m: 0.0825,
            web_stiffness_ratio: 0.3,
            material: Material::default(),
        }
    }
}

impl CrankshaftGeometry {
    /// The default geometry with the throw count and crank radius of `engine`.
    pub fn for_engine(engine: &crate::engine::Engine) -> Self {
        Self {
            n_throws: engine.cylinders(),
            crank_radius_m: engine.crank_radius_m(),
            ..Self::default()
        }
    }

    /// Pin segment length pitch − journal − 2·web, m.
    pub fn pin_length_m(&self) -> f64 {
        self.cylinder_pitch_m - self.journal_length_m - 2.0 * self.web_thickness_m
    }

    /// Checks the data, naming the field.
    pub fn validate(&self) -> Result<(), CrankshaftError> {
        self.material.validate()?;
        require(self.n_throws >= 1, "n_throws", self.n_throws as f64, "≥ 1")?;
        for (name, v) in [
            ("cylinder_pitch_m", self.cylinder_pitch_m),
            ("journal_diameter_m", self.journal_diameter_m),
            ("journal_length_m", self.journal_length_m),
            ("pin_diameter_m", self.pin_diameter_m),
            ("web_thickness_m", self.web_thickness_m),
            ("web_width_m", self.web_width_m),
            ("crank_radius_m", self.crank_radius_m),
            ("web_stiffness_ratio", self.web_stiffness_ratio),
        ] {
            require(v > 0.0 && v.is_finite(), name, v, "finite > 0")?;
        }
        require(
            self.pin_length_m() > 0.0,
            "web_thickness_m",
            self.web_thickness_m,
            &format!(
                "< (cylinder_pitch_m − journal_length_m)/2 = {} m (the pin needs a length)",
                0.5 * (self.cylinder_pitch_m - self.journal_length_m)
            ),
        )
    }

    /// The equivalent beam (see the type's doc): journals at z = 0, pitch, 2·pitch, … from the
    /// MB1 centre, pins mid-span.
    pub fn to_beam(&self) -> Result<CrankshaftBeam, CrankshaftError> {
        self.validate()?;
        let mat = &self.material;
        let rho = mat.density_kg_m3;
        let r = self.crank_radius_m;
        let half_journal =
            BeamSegment::solid_circular(mat, self.journal_diameter_m, 0.5 * self.journal_length_m);
        let mut pin = BeamSegment::solid_circular(mat, self.pin_diameter_m, self.pin_length_m());
        // Pin centroid offset r from the axis: + ρA r²/2 (orientation average).
        pin.rotary_inertia_kg_m += 0.5 * pin.mass_per_length_kg_m * r * r;
        // Web: w × h rectangle spanning from −D_j/2 to r + D_p/2 radially.
        let (w, h) = (
            self.web_width_m,
            r + 0.5 * (self.journal_diameter_m + self.pin_diameter_m),
        );
        let d = 0.5 * (r + 0.5 * self.pin_diameter_m - 0.5 * self.journal_diameter_m);
        let area = w * h;
        let i_own = 0.5 * (w * h.powi(3) + h * w.powi(3)) / 12.0;
        let web = BeamSegment {
            length_m: self.web_thickness_m,
            bending_stiffness_nm2: self.web_stiffness_ratio * half_journal.bending_stiffness_nm2,
            shear_stiffness_n: self.web_stiffness_ratio * half_journal.shear_stiffness_n,
            mass_per_length_kg_m: rho * area,
            rotary_inertia_kg_m: rho * (i_own + 0.5 * area * d * d),
        };
        let p = self.cylinder_pitch_m;
        let journal_z_m: Vec<f64> = (0..=self.n_throws).map(|j| j as f64 * p).collect();
        let throws = (0..self.n_throws)
            .map(|k| ThrowSpan {
                pin_z_m: (k as f64 + 0.5) * p,
                segments: vec![half_journal, web, pin, web, half_journal],
            })
            .collect();
        let beam = CrankshaftBeam {
            journal_z_m,
            throws,
        };
        beam.validate()?;
        Ok(beam)
    }
}

/// How the beam is turned into a finite-element model.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BeamModelOptions {
    /// A hinge at every *inner* main-journal node: the journal's tilt DOFs are duplicated so the
    /// elements left and right of it rotate independently (no bending moment across the
    /// support). The end journals carry one element only and need no hinge. Default false.
    pub hinged_at_journals: bool,
    /// Equal elements per segment (or per part of a segment split by the pin node). 1 is exact
    /// for statics (the element is exact for nodal loads on a prismatic piece); raise it for
    /// natural frequencies. Default 1. In 1..=1000.
    pub elements_per_segment: usize,
}

impl Default for BeamModelOptions {
    fn default() -> Self {
        Self {
            hinged_at_journals: false,
            elements_per_segment: 1,
        }
    }
}

impl BeamModelOptions {
    /// Checks the data, naming the field.
    pub fn validate(&self) -> Result<(), CrankshaftError> {
        require(
            (1..=1000).contains(&self.elements_per_segment),
            "elements_per_segment",
            self.elements_per_segment as f64,
            "1..=1000",
        )
    }
}

/// Statically determinate split of each throw's force to its two neighbouring journals by the
/// lever rule on the pin's axial position (simply supported spans): journal k gets
/// F·(z_{k+1} − z_pin)/(z_{k+1} − z_k), journal k + 1 gets F·(z_pin − z_k)/(z_{k+1} − z_k).
///
/// `pin_forces[k]` = [Fx, Fy] (N) on throw k's pin. Returns, per journal, the force the journal
/// puts on its support (the bearing load, N) — the convention of
/// [`crate::engine::determinate_bearing_loads`], which this reproduces for mid-span pins.
pub fn lever_rule_loads(
    beam: &CrankshaftBeam,
    pin_forces: &[[f64; 2]],
) -> Result<Vec<[f64; 2]>, CrankshaftError> {
    beam.validate()?;
    check_pin_forces(pin_forces, beam.n_throws())?;
    let mut out = vec![[0.0; 2]; beam.n_journals()];
    for (k, (t, f)) in beam.throws.iter().zip(pin_forces).enumerate() {
        let (z0, z1) = (beam.journal_z_m[k], beam.journal_z_m[k + 1]);
        let right = (t.pin_z_m - z0) / (z1 - z0);
        for c in 0..2 {
            out[k][c] += (1.0 - right) * f[c];
            out[k + 1][c] += right * f[c];
        }
    }
    Ok(out)
}

/// Checks a pin-force list: one finite [Fx, Fy] per throw.
pub(crate) fn check_pin_forces(
    pin_forces: &[[f64; 2]],
    n_throws: usize,
) -> Result<(), CrankshaftError> {
    require(
        pin_forces.len() == n_throws,
        "pin_forces",
        pin_forces.len() as f64,
        &format!("one [Fx, Fy] per throw: {n_throws} entries"),
    )?;
    for (k, f) in pin_forces.iter().enumerate() {
        for (c, v) in f.iter().enumerate() {
            require(
                v.is_finite(),
                &format!("pin_forces[{k}][{c}]"),
                *v,
                "finite N",
            )?;
        }
    }
    Ok(())
}

pub(crate) fn require(
    ok: bool,
    field: &str,
    value: f64,
    allowed: &str,
) -> Result<(), CrankshaftError> {
    if ok {
        Ok(())
    } else {
        Err(CrankshaftError::Invalid {
            field: field.to_string(),
            value,
            allowed: allowed.to_string(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn representative_geometry_builds_and_weighs_plausibly() {
        let g = CrankshaftGeometry::default();
        let b = g.to_beam().unwrap();
        assert_eq!(b.n_journals(), 7);
        assert_eq!(b.n_throws(), 6);
        assert!((g.pin_length_m() - 0.052).abs() < 1e-12);
        // A 12–13 L six's crankshaft between MB1 and MB7, counterweights excluded: order 100 kg.
        let m = b.total_mass_kg();
        assert!((80.0..200.0).contains(&m), "mass {m} kg");
        assert_eq!(b, CrankshaftBeam::default());
        let e = crate::engine::Engine::representative_six();
        assert_eq!(CrankshaftGeometry::for_engine(&e), g);
    }

    #[test]
    fn bad_data_names_the_field() {
        let mut b = CrankshaftBeam::default();
        b.throws[2].segments[1].length_m = -1.0;
        let msg = b.validate().unwrap_err().to_string();
        assert!(msg.contains("throws[2].segments[1].length_m"), "{msg}");
        let mut b = CrankshaftBeam::default();
        b.throws[3].pin_z_m = b.journal_z_m[3];
        let msg = b.validate().unwrap_err().to_string();
        assert!(msg.contains("throws[3].pin_z_m"), "{msg}");
        let mut b = CrankshaftBeam::default();
        b.journal_z_m[4] += 0.01;
        let msg = b.validate().unwrap_err().to_string();
        assert!(msg.contains("throws[3].segments"), "{msg}");
        let mut b = CrankshaftBeam::default();
        b.throws.pop();
        assert!(b.validate().unwrap_err().to_string().contains("throws"));
        let g = CrankshaftGeometry {
            web_thickness_m: 0.06,
            ..Default::default()
        };
        assert!(g
            .to_beam()
            .unwrap_err()
            .to_string()
            .contains("web_thickness_m"));
        let g = CrankshaftGeometry {
            material: Material {
                poisson_ratio: 0.5,
                ..Default::default()
            },
            ..Default::default()
        };
        assert!(g
            .validate()
            .unwrap_err()
            .to_string()
            .contains("poisson_ratio"));
        let o = BeamModelOptions {
            elements_per_segment: 0,
            ..Default::default()
        };
        assert!(o
            .validate()
            .unwrap_err()
            .to_string()
            .contains("elements_per_segment"));
        let b = CrankshaftBeam::default();
        let e = lever_rule_loads(&b, &[[0.0; 2]; 5])
            .unwrap_err()
            .to_string();
        assert!(e.contains("pin_forces"), "{e}");
    }

    #[test]
    fn lever_rule_matches_the_engine_split_for_mid_span_pins() {
        // Mid-span pins: each journal gets half of each neighbouring throw, exactly as
        // engine::determinate_bearing_loads does (binary fractions: exact to round-off).
        let b = CrankshaftBeam::default();
        let f: Vec<[f64; 2]> = (0..6)
            .map(|k| [1e3 * k as f64, -2e4 + 7.0 * k as f64])
            .collect();
        let loads = lever_rule_loads(&b, &f).unwrap();
        for (j, l) in loads.iter().enumerate() {
            let mut e = [0.0; 2];
            for (k, fk) in f.iter().enumerate() {
                if k + 1 == j || k == j {
                    e[0] += 0.5 * fk[0];
                    e[1] += 0.5 * fk[1];
                }
            }
            assert!((l[0] - e[0]).abs() < 1e-9 && (l[1] - e[1]).abs() < 1e-9);
        }
    }

    #[test]
    fn serde_round_trip_and_partial_geometry() {
        // TOML: shortest round-trip float text, read back exactly (serde_json's default
        // float parser is not exact to the last bit).
        let b = CrankshaftBeam::default();
        let s = toml::to_string(&b).unwrap();
        assert_eq!(toml::from_str::<CrankshaftBeam>(&s).unwrap(), b);
        let o = BeamModelOptions {
            hinged_at_journals: true,
            elements_per_segment: 4,
        };
        let s = serde_json::to_string(&o).unwrap();
        assert_eq!(serde_json::from_str::<BeamModelOptions>(&s).unwrap(), o);
        let g: CrankshaftGeometry = toml::from_str("web_stiffness_ratio = 0.5").unwrap();
        assert_eq!(g.web_stiffness_ratio, 0.5);
        assert_eq!(g.journal_diameter_m, 0.115);
        assert!(toml::from_str::<CrankshaftGeometry>("web_ratio = 0.5").is_err());
    }
}
