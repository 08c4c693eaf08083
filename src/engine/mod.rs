//! The engine side of a crank train: geometry of an in-line engine, slider-crank kinematics,
//! cylinder pressure (synthetic single-zone Wiebe trace), the forces each crank throw puts on
//! the crankshaft, and the statically determinate main-bearing loads (each throw's force split
//! between its two neighbouring main bearings — the paper's simple-beam check).
//!
//! This module owns engine data and forces in the bearing frame (x–y, the crank turning from
//! +x towards +y, cylinder axes along +y, crank angle from cylinder 1's firing TDC). It must not
//! know films, cycles' numerics or optimizers: it hands out load diagrams.
//!
//! Neglected (so far): counterweights, crankshaft flexibility and the statically indeterminate
//! load sharing (issue 4), piston secondary motion, speed fluctuation (ω constant), friction
//! forces. Pressures are gauge over the crankcase.

mod pressure;

pub use pressure::{PressureTrace, SyntheticPressure, WiebeCombustion};

use crate::cycle::LoadDiagram;

/// Geometry and masses of an in-line engine (SI).
#[derive(Clone, Debug, PartialEq)]
pub struct Engine {
    /// Cylinder bore, m.
    pub bore_m: f64,
    /// Stroke, m (crank radius r = stroke/2).
    pub stroke_m: f64,
    /// Con-rod length between centres, m.
    pub conrod_m: f64,
    /// Reciprocating mass per cylinder (piston, pin, rod share), kg.
    pub reciprocating_mass_kg: f64,
    /// Rotating mass per throw at the crank radius (pin, rod big-end share), kg.
    pub rotating_mass_kg: f64,
    /// Firing order, cylinders numbered 1..n from the free end.
    pub firing_order: Vec<usize>,
}

impl Engine {
    /// The representative heavy-duty six of physics.md §7 (*typical* data): 127 × 165 mm,
    /// 270 mm rod, 7.0 kg reciprocating and 3.8 kg rotating per cylinder, firing 1-5-3-6-2-4.
    pub fn representative_six() -> Self {
        Self {
            bore_m: 0.127,
            stroke_m: 0.165,
            conrod_m: 0.270,
            reciprocating_mass_kg: 7.0,
            rotating_mass_kg: 3.8,
            firing_order: vec![1, 5, 3, 6, 2, 4],
        }
    }

    /// Number of cylinders.
    pub fn cylinders(&self) -> usize {
        self.firing_order.len()
    }

    /// Crank radius, m.
    pub fn crank_radius_m(&self) -> f64 {
        0.5 * self.stroke_m
    }

    /// Piston area, m².
    pub fn piston_area_m2(&self) -> f64 {
        0.25 * std::f64::consts::PI * self.bore_m * self.bore_m
    }

    /// Crank angle (degrees of cylinder 1's cycle) at which cylinder `k` (1-based) is at its
    /// firing TDC: even spacing of 720°/n in firing order.
    pub fn firing_offset_deg(&self, k: usize) -> f64 {
        let pos = self.firing_order.iter().position(|&c| c == k).unwrap_or(0);
        pos as f64 * 720.0 / self.cylinders() as f64
    }

    /// Checks the data, naming the field.
    pub fn validate(&self) -> Result<(), EngineError> {
        let pos = |field: &'static str, v: f64| {
            if v > 0.0 && v.is_finite() {
                Ok(())
            } else {
                Err(EngineError::Invalid {
                    field,
                    value: v,
                    allowed: "> 0".into(),
                })
            }
        };
        pos("bore_m", self.bore_m)?;
        pos("stroke_m", self.stroke_m)?;
        pos("conrod_m", self.conrod_m)?;
        if self.conrod_m <= self.crank_radius_m() {
            return Err(EngineError::Invalid {
                field: "conrod_m",
                value: self.conrod_m,
                allowed: format!("> crank radius {} m", self.crank_radius_m()),
            });
        }
        for (f, v) in [
            ("reciprocating_mass_kg", self.reciprocating_mass_kg),
            ("rotating_mass_kg", self.rotating_mass_kg),
        ] {
            if !(v >= 0.0 && v.is_finite()) {
                return Err(EngineError::Invalid {
                    field: f,
                    value: v,
                    allowed: ">= 0".into(),
                });
            }
        }
        let n = self.firing_order.len();
        let mut seen = vec![false; n + 1];
        for &c in &self.firing_order {
            if c == 0 || c > n || seen[c] {
                return Err(EngineError::Invalid {
                    field: "firing_order",
                    value: c as f64,
                    allowed: format!("a permutation of 1..={n}"),
                });
            }
            seen[c] = true;
        }
        Ok(())
    }
}

/// Errors of engine data.
#[derive(Debug, thiserror::Error)]
pub enum EngineError {
    /// A datum out of range.
    #[error("invalid engine datum `{field}` = {value}: allowed {allowed}")]
    Invalid {
        /// Field.
        field: &'static str,
        /// Value.
        value: f64,
        /// Allowed range.
        allowed: String,
    },
    /// A malformed cylinder-pressure file.
    #[error("{path}, line {line}: {message}")]
    Trace {
        /// File.
        path: String,
        /// 1-based line (1 = header).
        line: usize,
        /// What is wrong.
        message: String,
    },
}

/// Slider-crank kinematics at crank angle α from TDC (rad): piston distance from the crank
/// centre s, ds/dα and d²s/dα² (m, m/rad, m/rad²).
pub fn piston_kinematics(r: f64, l: f64, alpha: f64) -> (f64, f64, f64) {
    let (sa, ca) = alpha.sin_cos();
    let q = (l * l - r * r * sa * sa).sqrt();
    let s = r * ca + q;
    let ds = -r * sa - r * r * sa * ca / q;
    let dds = -r * ca - r * r * (2.0 * alpha).cos() / q - r.powi(4) * sa * sa * ca * ca / q.powi(3);
    (s, ds, dds)
}

/// Force a throw puts on the main bearings (the force its journals put on the films, summed),
/// bearing frame, N: from the con-rod force of gas pressure `p_pa` and reciprocating inertia,
/// plus the centrifugal force of the rotating mass. `alpha` is the cylinder's own crank angle
/// from its TDC (rad), `omega` the crank speed (rad/s).
pub fn throw_force(e: &Engine, alpha: f64, omega: f64, p_pa: f64) -> [f64; 2] {
    let r = e.crank_radius_m();
    let l = e.conrod_m;
    let (s, _ds, dds) = piston_kinematics(r, l, alpha);
    let acc = omega * omega * dds;
    let (sa, ca) = alpha.sin_cos();
    // Pin at r(−sin α, cos α); rod direction from pin to piston pin.
    let pin = [-r * sa, r * ca];
    let d = [(0.0 - pin[0]) / l, (s - pin[1]) / l];
    // Piston along y: m_rec·a = −p·A + R·d_y (R the rod force on the piston, along d).
    let rmag = (e.reciprocating_mass_kg * acc + p_pa * e.piston_area_m2()) / d[1];
    let m_rot = e.rotating_mass_kg;
    [
        m_rot * omega * omega * pin[0] - rmag * d[0],
        m_rot * omega * omega * pin[1] - rmag * d[1],
    ]
}

/// The force on every throw's pin at crank angle `theta_deg` of cylinder 1 (throw k belongs to
/// cylinder k + 1; [`throw_force`] for each at its own crank angle from its firing TDC).
/// `pressure(cylinder, deg)` gives the gauge pressure (Pa) at that cylinder's own angle in
/// [0, 720).
pub fn throw_forces(
    e: &Engine,
    omega: f64,
    pressure: &impl Fn(usize, f64) -> f64,
    theta_deg: f64,
) -> Vec<[f64; 2]> {
    (1..=e.cylinders())
        .map(|cyl| {
            let a_deg = (theta_deg - e.firing_offset_deg(cyl)).rem_euclid(720.0);
            throw_force(e, a_deg.to_radians(), omega, pressure(cyl, a_deg))
        })
        .collect()
}

/// Statically determinate main-bearing loads over 720° (n + 1 bearings for n throws, each
/// throw at mid-span): bearing j carries half of throw j−1 and half of throw j. `pressure`
/// gives each cylinder's gauge pressure (Pa) at its own crank angle (degrees from firing TDC,
/// [0, 720)). Sampled every `step_deg`.
pub fn determinate_bearing_loads(
    e: &Engine,
    omega: f64,
    pressure: impl Fn(usize, f64) -> f64,
    step_deg: f64,
) -> Vec<LoadDiagram> {
    let n = e.cylinders();
    let steps = (720.0 / step_deg).round() as usize;
    let mut out: Vec<LoadDiagram> = (0..=n)
        .map(|_| LoadDiagram {
            crank_deg: Vec::with_capacity(steps),
            force_n: Vec::with_capacity(steps),
            moment_nm: None,
        })
        .collect();
    for i in 0..steps {
        let theta = i as f64 * step_deg;
        let throws = throw_forces(e, omega, &pressure, theta);
        for (j, d) in out.iter_mut().enumerate() {
            let mut f = [0.0; 2];
            for (k, t) in throws.iter().enumerate() {
                if k + 1 == j || k == j {
                    f[0] += 0.5 * t[0];
                    f[1] += 0.5 * t[1];
                }
            }
            d.crank_deg.push(theta);
            d.force_n.push(f);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn slider_crank_matches_closed_forms() {
        // s(0) = r + l, s(π) = l − r; TDC acceleration −ω²r(1 + r/l), BDC +ω²r(1 − r/l);
        // derivatives against central differences (1e-7 relative: step 1e-5 rad).
        let (r, l) = (0.0825, 0.27);
        let (s0, _, a0) = piston_kinematics(r, l, 0.0);
        assert!((s0 - (r + l)).abs() < 1e-15);
        assert!((a0 + r * (1.0 + r / l)).abs() < 1e-12);
        let (sp, _, ap) = piston_kinematics(r, l, PI);
        assert!((sp - (l - r)).abs() < 1e-12);
        assert!((ap - r * (1.0 - r / l)).abs() < 1e-12);
        for a in [0.3, 1.2, 2.5, 4.0, 5.5] {
            let h = 1e-5;
            let (_, d, dd) = piston_kinematics(r, l, a);
            let fd =
                (piston_kinematics(r, l, a + h).0 - piston_kinematics(r, l, a - h).0) / (2.0 * h);
            let fdd =
                (piston_kinematics(r, l, a + h).1 - piston_kinematics(r, l, a - h).1) / (2.0 * h);
            assert!((fd - d).abs() < 1e-7 * r);
            assert!((fdd - dd).abs() < 1e-6 * r);
        }
    }

    #[test]
    fn throw_force_limits() {
        let mut e = Engine::representative_six();
        let w = 1900.0 * PI / 30.0;
        // Gas force alone at firing TDC: straight down, p·A.
        e.reciprocating_mass_kg = 0.0;
        e.rotating_mass_kg = 0.0;
        let f = throw_force(&e, 0.0, w, 10e6);
        assert!(f[0].abs() < 1e-9 && (f[1] + 10e6 * e.piston_area_m2()).abs() < 1e-6);
        // Rotating mass alone: centrifugal m r ω² along the pin direction at any angle.
        e.rotating_mass_kg = 3.8;
        for a in [0.0, 1.0, 2.0, 4.0] {
            let f = throw_force(&e, a, w, 0.0);
            let m = 3.8 * e.crank_radius_m() * w * w;
            assert!((f[0].hypot(f[1]) - m).abs() < 1e-9 * m);
            assert!(
                (f[0] * a.cos() + f[1] * a.sin()).abs() < 1e-9 * m,
                "not along the pin"
            );
        }
    }

    #[test]
    fn determinate_loads_balance_the_throws() {
        // Σ bearing loads = Σ throw forces at every angle (each throw split in halves).
        let e = Engine::representative_six();
        let w = 1400.0 * PI / 30.0;
        let p = |_c: usize, a: f64| {
            if a < 40.0 {
                15e6 * (1.0 - a / 40.0)
            } else {
                0.0
            }
        };
        let loads = determinate_bearing_loads(&e, w, p, 5.0);
        assert_eq!(loads.len(), 7);
        for (i, &theta) in loads[0].crank_deg.iter().enumerate() {
            let mut sum = [0.0; 2];
            for d in &loads {
                sum[0] += d.force_n[i][0];
                sum[1] += d.force_n[i][1];
            }
            let mut expect = [0.0; 2];
            for cyl in 1..=6 {
                let a = (theta - e.firing_offset_deg(cyl)).rem_euclid(720.0);
                let f = throw_force(&e, a.to_radians(), w, p(cyl, a));
                expect[0] += f[0];
                expect[1] += f[1];
            }
            assert!((sum[0] - expect[0]).abs() < 1e-6 && (sum[1] - expect[1]).abs() < 1e-6);
        }
    }

    #[test]
    fn bad_engine_data_names_the_field() {
        let mut e = Engine::representative_six();
        e.conrod_m = 0.05;
        assert!(e.validate().unwrap_err().to_string().contains("conrod_m"));
        let mut e = Engine::representative_six();
        e.firing_order = vec![1, 5, 3, 6, 2, 2];
        assert!(e
            .validate()
            .unwrap_err()
            .to_string()
            .contains("firing_order"));
        assert!(Engine::representative_six().validate().is_ok());
    }
}
