//! Synthetic cylinder pressure: a single-zone model of the closed cycle (polytropic
//! compression and expansion, Wiebe heat release) between inlet-valve closing and exhaust-valve
//! opening, manifold pressure elsewhere; the heat released is calibrated to a target peak.
//!
//! dp/dψ = −κ·p/V·dV/dψ + (κ − 1)/V·dQ/dψ,  Q = Q_tot·(1 − exp(−6.908·((ψ − ψ_s)/Δψ)^(m+1)))
//! (Heywood, Internal Combustion Engine Fundamentals, §9.2). One exponent κ for gas and heat
//! release is the single-zone simplification; gas exchange is not modelled (the open part of the
//! cycle is held at the manifold pressure).

use super::{piston_kinematics, Engine, EngineError};

/// Wiebe heat-release law.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WiebeCombustion {
    /// Start of combustion, degrees from firing TDC (negative before TDC).
    pub start_deg: f64,
    /// Combustion duration (99.9 % burnt), degrees.
    pub duration_deg: f64,
    /// Wiebe shape exponent m.
    pub shape_m: f64,
}

impl Default for WiebeCombustion {
    /// Heavy-duty diesel at rated load (*typical*): start 8° before TDC, 50° long, m = 2.
    fn default() -> Self {
        Self {
            start_deg: -8.0,
            duration_deg: 50.0,
            shape_m: 2.0,
        }
    }
}

/// The synthetic closed-cycle pressure model and its calibration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SyntheticPressure {
    /// Geometric compression ratio.
    pub compression_ratio: f64,
    /// Polytropic exponent κ.
    pub polytropic: f64,
    /// Intake/exhaust manifold pressure, absolute, Pa.
    pub manifold_pa: f64,
    /// Crankcase pressure, absolute, Pa (gauge pressures are relative to it).
    pub crankcase_pa: f64,
    /// Inlet-valve closing, degrees from firing TDC (negative).
    pub ivc_deg: f64,
    /// Exhaust-valve opening, degrees from firing TDC.
    pub evo_deg: f64,
    /// Heat release law.
    pub combustion: WiebeCombustion,
    /// Heat released per cycle, J.
    pub heat_j: f64,
}

impl Default for SyntheticPressure {
    /// Turbocharged heavy-duty diesel near rated load (*typical*): ε 17, κ 1.35, 4.5 bar
    /// absolute boost, IVC −150°, EVO +130°, no heat (motored) until calibrated.
    fn default() -> Self {
        Self {
            compression_ratio: 17.0,
            polytropic: 1.35,
            manifold_pa: 4.5e5,
            crankcase_pa: 1.0e5,
            ivc_deg: -150.0,
            evo_deg: 130.0,
            combustion: WiebeCombustion::default(),
            heat_j: 0.0,
        }
    }
}

/// A sampled cylinder pressure over 720° from firing TDC, gauge Pa.
#[derive(Clone, Debug, PartialEq)]
pub struct PressureTrace {
    /// Sample spacing, degrees.
    pub step_deg: f64,
    /// Gauge pressure at 0, step, 2·step, … (720° excluded), Pa.
    pub gauge_pa: Vec<f64>,
}

impl PressureTrace {
    /// Gauge pressure at `deg` from firing TDC (periodic, linear between samples), Pa.
    pub fn at(&self, deg: f64) -> f64 {
        let n = self.gauge_pa.len();
        let x = deg.rem_euclid(720.0) / self.step_deg;
        let i = (x.floor() as usize) % n;
        let t = x - x.floor();
        self.gauge_pa[i] * (1.0 - t) + self.gauge_pa[(i + 1) % n] * t
    }

    /// Peak gauge pressure, Pa.
    pub fn peak_pa(&self) -> f64 {
        self.gauge_pa.iter().cloned().fold(f64::MIN, f64::max)
    }

    /// Reads a measured trace: CSV with `crank_angle_deg` (from firing TDC, increasing, within
    /// a 720° span) and one of `pressure_bar`, `pressure_mpa` or `pressure_pa` (gauge; the unit
    /// is in the header). Resampled every 0.5° by periodic linear interpolation.
    pub fn from_csv(path: &std::path::Path) -> Result<Self, EngineError> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| EngineError::Trace {
            path: name.clone(),
            line: 0,
            message: e.to_string(),
        })?;
        Self::from_csv_str(&text, &name)
    }

    /// Parses trace CSV text (`name` is used in messages).
    pub fn from_csv_str(text: &str, name: &str) -> Result<Self, EngineError> {
        let bad = |line: usize, message: String| EngineError::Trace {
            path: name.to_string(),
            line,
            message,
        };
        let mut rdr = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .comment(Some(b'#'))
            .from_reader(text.as_bytes());
        let headers = rdr
            .headers()
            .map_err(|e| bad(1, format!("cannot read the header: {e}")))?
            .clone();
        let col = |n: &str| headers.iter().position(|h| h == n);
        let ia = col("crank_angle_deg")
            .ok_or_else(|| bad(1, "missing column `crank_angle_deg`".into()))?;
        let (ip, unit) = [
            ("pressure_bar", 1e5),
            ("pressure_mpa", 1e6),
            ("pressure_pa", 1.0),
        ]
        .iter()
        .find_map(|(n, u)| col(n).map(|i| (i, *u)))
        .ok_or_else(|| {
            bad(
                1,
                "missing pressure column: one of pressure_bar, pressure_mpa, pressure_pa".into(),
            )
        })?;
        let mut pts: Vec<(f64, f64)> = Vec::new();
        for rec in rdr.records() {
            let rec =
                rec.map_err(|e| bad(e.position().map_or(0, |p| p.line() as usize), e.to_string()))?;
            let line = rec.position().map_or(0, |p| p.line() as usize);
            let num = |i: usize, what: &str| -> Result<f64, EngineError> {
                let s = rec.get(i).unwrap_or("");
                match s.parse::<f64>() {
                    Ok(v) if v.is_finite() => Ok(v),
                    _ => Err(bad(
                        line,
                        format!("`{what}` = {s:?} is not a finite number"),
                    )),
                }
            };
            let a = num(ia, "crank_angle_deg")?;
            let p = num(ip, headers.get(ip).unwrap_or("pressure"))? * unit;
            if let Some(&(last, _)) = pts.last() {
                if a <= last {
                    return Err(bad(
                        line,
                        format!("crank_angle_deg = {a} does not increase (previous {last})"),
                    ));
                }
            }
            if let Some(&(first, _)) = pts.first() {
                if a - first > 720.0 {
                    return Err(bad(
                        line,
                        format!(
                            "crank_angle_deg = {a}: the trace spans more than 720° from {first}"
                        ),
                    ));
                }
            }
            if !(-1e6..=100e6).contains(&p) {
                return Err(bad(
                    line,
                    format!("pressure {p:.3e} Pa: allowed -1 bar to 1000 bar gauge"),
                ));
            }
            pts.push((a, p));
        }
        if pts.len() < 8 {
            return Err(bad(
                1,
                "at least 8 samples over the cycle are needed".into(),
            ));
        }
        // Periodic linear interpolation onto 0.5° from firing TDC.
        let step_deg = 0.5;
        let first = pts[0].0;
        let xs: Vec<f64> = pts.iter().map(|(a, _)| a - first).collect();
        let gauge_pa = (0..1440)
            .map(|i| {
                let x = (i as f64 * step_deg - first).rem_euclid(720.0);
                let k = xs.partition_point(|&v| v <= x);
                let (x0, p0, x1, p1) = if k == 0 || k == xs.len() {
                    let (xl, pl) = (xs[xs.len() - 1], pts[pts.len() - 1].1);
                    (
                        xl - if k == 0 { 720.0 } else { 0.0 },
                        pl,
                        xs[0] + if k == 0 { 0.0 } else { 720.0 },
                        pts[0].1,
                    )
                } else {
                    (xs[k - 1], pts[k - 1].1, xs[k], pts[k].1)
                };
                let t = if x1 > x0 { (x - x0) / (x1 - x0) } else { 0.0 };
                p0 + t * (p1 - p0)
            })
            .collect();
        Ok(Self { step_deg, gauge_pa })
    }
}

impl SyntheticPressure {
    /// Absolute pressure over the closed part, sampled every `step_deg` from IVC to EVO
    /// (RK4 with ten sub-steps per sample). Returns (ψ in degrees, p in Pa).
    fn closed_cycle(&self, e: &Engine, step_deg: f64) -> Vec<(f64, f64)> {
        let a = e.piston_area_m2();
        let r = e.crank_radius_m();
        let vd = a * e.stroke_m;
        let vc = vd / (self.compression_ratio - 1.0);
        let vol = |psi_deg: f64| {
            let (s, ds, _) = piston_kinematics(r, e.conrod_m, psi_deg.to_radians());
            (vc + a * (e.conrod_m + r - s), -a * ds)
        };
        let w = self.combustion;
        let dq = |psi: f64| {
            if psi <= w.start_deg {
                return 0.0;
            }
            let y = (psi - w.start_deg) / w.duration_deg;
            // d/dψ of Q_tot(1 − exp(−a y^(m+1))), per radian.
            let aw = 6.908;
            self.heat_j
                * aw
                * (w.shape_m + 1.0)
                * y.powf(w.shape_m)
                * (-aw * y.powf(w.shape_m + 1.0)).exp()
                / w.duration_deg.to_radians()
        };
        let k = self.polytropic;
        let rhs = |psi: f64, p: f64| {
            let (v, dv) = vol(psi);
            -k * p / v * dv + (k - 1.0) / v * dq(psi)
        };
        let mut out = Vec::new();
        let mut psi = self.ivc_deg;
        let mut p = self.manifold_pa;
        out.push((psi, p));
        let sub = 10;
        let h = step_deg / sub as f64;
        let hr = h.to_radians();
        while psi < self.evo_deg - 1e-9 {
            for _ in 0..sub {
                let k1 = rhs(psi, p);
                let k2 = rhs(psi + 0.5 * h, p + 0.5 * hr * k1);
                let k3 = rhs(psi + 0.5 * h, p + 0.5 * hr * k2);
                let k4 = rhs(psi + h, p + hr * k3);
                p += hr / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
                psi += h;
            }
            out.push((psi, p));
        }
        out
    }

    /// The gauge pressure trace over 720° from firing TDC, every `step_deg` (must divide the
    /// valve timings' grid well; 0.5° is a good choice).
    pub fn trace(&self, e: &Engine, step_deg: f64) -> PressureTrace {
        let closed = self.closed_cycle(e, step_deg);
        let n = (720.0 / step_deg).round() as usize;
        let mut g = vec![self.manifold_pa - self.crankcase_pa; n];
        for (psi, p) in closed {
            let idx = ((psi.rem_euclid(720.0)) / step_deg).round() as usize % n;
            g[idx] = p - self.crankcase_pa;
        }
        PressureTrace {
            step_deg,
            gauge_pa: g,
        }
    }

    /// Calibrates the heat released so that the peak gauge pressure is `peak_pa` (bisection;
    /// the peak grows monotonically with the heat).
    pub fn calibrated(mut self, e: &Engine, peak_pa: f64) -> Result<Self, EngineError> {
        self.heat_j = 0.0;
        let motored = self.trace(e, 0.5).peak_pa();
        if !(peak_pa > motored && peak_pa < 60e6) {
            return Err(EngineError::Invalid {
                field: "peak_pressure",
                value: peak_pa,
                allowed: format!("({:.1} MPa motored peak, 60 MPa)", motored * 1e-6),
            });
        }
        let (mut lo, mut hi) = (0.0, 1e5);
        for _ in 0..60 {
            self.heat_j = 0.5 * (lo + hi);
            if self.trace(e, 0.5).peak_pa() < peak_pa {
                lo = self.heat_j;
            } else {
                hi = self.heat_j;
            }
        }
        self.heat_j = 0.5 * (lo + hi);
        Ok(self)
    }

    /// Calibrates the heat released *and* the start of combustion so that the trace has peak
    /// gauge pressure `peak_pa` and closed-cycle IMEP `imep_pa`: for each start angle the heat is
    /// set by [`Self::calibrated`]; the IMEP then falls monotonically as combustion starts
    /// earlier (more of the heat goes into compression work), so the start is bisected over
    /// [−40°, +15°].
    pub fn calibrated_to(
        mut self,
        e: &Engine,
        peak_pa: f64,
        imep_pa: f64,
    ) -> Result<Self, EngineError> {
        let at = |start: f64, base: Self| -> Result<(Self, f64), EngineError> {
            let mut s = base;
            s.combustion.start_deg = start;
            let s = s.calibrated(e, peak_pa)?;
            let imep = s.imep_pa(e);
            Ok((s, imep))
        };
        let (mut early, mut late) = (-40.0, 15.0);
        let (_, imep_early) = at(early, self)?;
        let (_, imep_late) = at(late, self)?;
        if !(imep_pa >= imep_early && imep_pa <= imep_late) {
            return Err(EngineError::Invalid {
                field: "imep",
                value: imep_pa,
                allowed: format!(
                    "[{:.2}, {:.2}] MPa for a {:.1} MPa peak with these boost and burn duration",
                    imep_early * 1e-6,
                    imep_late * 1e-6,
                    peak_pa * 1e-6
                ),
            });
        }
        for _ in 0..40 {
            let mid = 0.5 * (early + late);
            let (_, imep) = at(mid, self)?;
            if imep < imep_pa {
                early = mid;
            } else {
                late = mid;
            }
        }
        let (s, _) = at(0.5 * (early + late), self)?;
        self = s;
        Ok(self)
    }

    /// Indicated mean effective pressure of the closed cycle, Pa: ∮p dV / V_d over IVC…EVO
    /// (the gas-exchange loop is not modelled).
    pub fn imep_pa(&self, e: &Engine) -> f64 {
        let a = e.piston_area_m2();
        let r = e.crank_radius_m();
        let closed = self.closed_cycle(e, 0.5);
        let mut work = 0.0;
        for w in closed.windows(2) {
            let (p0, p1) = (w[0].1, w[1].1);
            let s0 = piston_kinematics(r, e.conrod_m, w[0].0.to_radians()).0;
            let s1 = piston_kinematics(r, e.conrod_m, w[1].0.to_radians()).0;
            // dV = −A ds
            work += 0.5 * (p0 + p1) * (-a * (s1 - s0));
        }
        work / (a * e.stroke_m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn measured_trace_reads_units_and_resamples() {
        // A triangle peaking at 360°: resampled values are exact for linear data.
        let make = |peak: f64, header: &str| {
            let mut text = format!("crank_angle_deg,{header}\n");
            for i in 0..72 {
                let a = i as f64 * 10.0;
                text.push_str(&format!(
                    "{a},{}\n",
                    peak * (1.0 - (a - 360.0).abs() / 360.0)
                ));
            }
            text
        };
        let text = make(120.0, "pressure_bar");
        let t = PressureTrace::from_csv_str(&text, "t.csv").unwrap();
        assert!((t.at(360.0) - 120e5).abs() < 1e-6);
        assert!((t.at(180.0) - 60e5).abs() < 1e-6);
        assert!((t.at(715.0) - 120e5 * 5.0 / 360.0).abs() < 1e-3);
        let t2 = PressureTrace::from_csv_str(&make(12.0, "pressure_mpa"), "t.csv").unwrap();
        assert!((t2.at(360.0) - 12e6).abs() < 1e-3);
        // 120 read as MPa is beyond the 1000 bar limit.
        let e = PressureTrace::from_csv_str(&make(120.0, "pressure_mpa"), "t.csv").unwrap_err();
        assert!(e.to_string().contains("1000 bar"), "{e}");
        let e = PressureTrace::from_csv_str("crank_angle_deg,p\n0,1\n", "t.csv").unwrap_err();
        assert!(e.to_string().contains("pressure_bar"), "{e}");
        let e = PressureTrace::from_csv_str(&text.replace("180,60", "180,NaN"), "t.csv")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 20"), "{e}");
    }

    #[test]
    fn motored_cycle_is_polytropic_and_symmetric() {
        // No heat: p·V^κ is constant over the closed part (RK4 on a smooth ODE: 1e-8), so the
        // trace is symmetric about TDC where both sides are closed.
        let e = Engine::representative_six();
        let m = SyntheticPressure::default();
        let closed = m.closed_cycle(&e, 0.5);
        let a = e.piston_area_m2();
        let r = e.crank_radius_m();
        let vc = a * e.stroke_m / (m.compression_ratio - 1.0);
        let pv = |psi: f64, p: f64| {
            let s = piston_kinematics(r, e.conrod_m, psi.to_radians()).0;
            p * (vc + a * (e.conrod_m + r - s)).powf(m.polytropic)
        };
        let c0 = pv(closed[0].0, closed[0].1);
        for &(psi, p) in &closed {
            assert!((pv(psi, p) - c0).abs() < 1e-8 * c0, "pV^κ drifts at {psi}");
        }
        let t = m.trace(&e, 0.5);
        for d in [10.0, 40.0, 90.0, 120.0] {
            assert!((t.at(d) - t.at(720.0 - d)).abs() < 1e-6 * t.peak_pa());
        }
    }

    #[test]
    fn calibration_reaches_the_target_peak() {
        // The paper's rated point: 25 MPa peak. Bisection to 1e-6 of the peak; the IMEP of a
        // fired cycle must be positive and above the motored one.
        let e = Engine::representative_six();
        let fired = SyntheticPressure::default().calibrated(&e, 25e6).unwrap();
        let peak = fired.trace(&e, 0.5).peak_pa();
        assert!((peak - 25e6).abs() < 1e-4 * 25e6, "peak {peak}");
        assert!(fired.imep_pa(&e) > SyntheticPressure::default().imep_pa(&e) + 1e6);
        assert!(SyntheticPressure::default().calibrated(&e, 1e6).is_err());
    }

    #[test]
    fn calibration_to_peak_and_imep() {
        // Rated point of the representative engine: ≈ 400 kW at 1900 rpm is a BMEP of about
        // 2.0 MPa, so a closed-cycle IMEP of 2.4 MPa, with the paper's 25 MPa peak.
        let e = Engine::representative_six();
        let s = SyntheticPressure::default()
            .calibrated_to(&e, 25e6, 2.4e6)
            .unwrap();
        assert!((s.trace(&e, 0.5).peak_pa() - 25e6).abs() < 1e-4 * 25e6);
        assert!(
            (s.imep_pa(&e) - 2.4e6).abs() < 1e-3 * 2.4e6,
            "imep {}",
            s.imep_pa(&e)
        );
        assert!(SyntheticPressure::default()
            .calibrated_to(&e, 25e6, 20e6)
            .is_err());
    }
}
