//! Load diagrams: the force the journal puts on the film over 720° of crank angle.

use std::path::Path;

/// A load diagram, periodic over 720° CA, linearly interpolated.
#[derive(Clone, Debug, PartialEq)]
pub struct LoadDiagram {
    /// Crank angles, degrees, strictly increasing within [0, 720].
    pub crank_deg: Vec<f64>,
    /// Force [Fx, Fy] in the bearing frame, N.
    pub force_n: Vec<[f64; 2]>,
    /// Moments [Mx, My] the journal puts on the film about the mid-plane, N·m, as the film
    /// defines them ([`crate::film::FilmSolution::moment_nm`]: ∬ z·(dFx, dFy)); balanced by
    /// the journal's tilt.
    pub moment_nm: Option<Vec<[f64; 2]>>,
}

/// Errors reading a load diagram.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// The file could not be read.
    #[error("{path}: {message}")]
    Io {
        /// File.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// A malformed line or column.
    #[error("{path}, line {line}: {message}")]
    Malformed {
        /// File.
        path: String,
        /// 1-based line number (1 = header).
        line: usize,
        /// What is wrong.
        message: String,
    },
}

impl LoadDiagram {
    /// A constant load.
    pub fn constant(force_n: [f64; 2]) -> Self {
        Self {
            crank_deg: vec![0.0, 720.0],
            force_n: vec![force_n, force_n],
            moment_nm: None,
        }
    }

    /// A load of constant magnitude rotating at `ratio` × journal speed (in the journal's
    /// sense), starting along `angle0_rad`, sampled every `step_deg`.
    pub fn rotating(magnitude_n: f64, ratio: f64, angle0_rad: f64, step_deg: f64) -> Self {
        let n = (720.0 / step_deg).round() as usize;
        let crank_deg: Vec<f64> = (0..=n).map(|i| i as f64 * step_deg).collect();
        let force_n = crank_deg
            .iter()
            .map(|d| {
                let a = angle0_rad + ratio * d.to_radians();
                [magnitude_n * a.cos(), magnitude_n * a.sin()]
            })
            .collect();
        Self {
            crank_deg,
            force_n,
            moment_nm: None,
        }
    }

    /// Reads a CSV with a header naming `crank_angle_deg`, `fx_n`, `fy_n` and optionally
    /// `mx_nm`, `my_nm` (any order; other columns are ignored).
    pub fn from_csv(path: &Path) -> Result<Self, LoadError> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| LoadError::Io {
            path: name.clone(),
            message: e.to_string(),
        })?;
        Self::from_csv_str(&text, &name)
    }

    /// Parses CSV text (`name` is used in messages).
    pub fn from_csv_str(text: &str, name: &str) -> Result<Self, LoadError> {
        let bad = |line: usize, message: String| LoadError::Malformed {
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
        let need = |n: &str| {
            col(n).ok_or_else(|| bad(1, format!("missing column `{n}` (columns: crank_angle_deg, fx_n, fy_n, optional mx_nm, my_nm)")))
        };
        let (ia, ix, iy) = (need("crank_angle_deg")?, need("fx_n")?, need("fy_n")?);
        let (imx, imy) = (col("mx_nm"), col("my_nm"));
        let mut d = LoadDiagram {
            crank_deg: Vec::new(),
            force_n: Vec::new(),
            moment_nm: (imx.is_some() || imy.is_some()).then(Vec::new),
        };
        for rec in rdr.records() {
            let rec = rec.map_err(|e| {
                let line = e.position().map_or(0, |p| p.line() as usize);
                bad(line, format!("{e}"))
            })?;
            let line = rec.position().map_or(0, |p| p.line() as usize);
            let num = |i: usize, what: &str| -> Result<f64, LoadError> {
                let s = rec.get(i).unwrap_or("");
                let v: f64 = s
                    .parse()
                    .map_err(|_| bad(line, format!("`{what}` = {s:?} is not a number")))?;
                if !v.is_finite() {
                    return Err(bad(line, format!("`{what}` = {v} is not finite")));
                }
                Ok(v)
            };
            let a = num(ia, "crank_angle_deg")?;
            if !(0.0..=720.0).contains(&a) {
                return Err(bad(
                    line,
                    format!("crank_angle_deg = {a}: allowed 0 to 720"),
                ));
            }
            if let Some(&last) = d.crank_deg.last() {
                if a <= last {
                    return Err(bad(
                        line,
                        format!("crank_angle_deg = {a} does not increase (previous {last})"),
                    ));
                }
            }
            d.crank_deg.push(a);
            d.force_n.push([num(ix, "fx_n")?, num(iy, "fy_n")?]);
            if let Some(m) = d.moment_nm.as_mut() {
                let mx = imx.map(|i| num(i, "mx_nm")).transpose()?.unwrap_or(0.0);
                let my = imy.map(|i| num(i, "my_nm")).transpose()?.unwrap_or(0.0);
                m.push([mx, my]);
            }
        }
        if d.crank_deg.len() < 2 {
            return Err(bad(1, "at least two rows are needed".into()));
        }
        Ok(d)
    }

    /// Largest load magnitude, N.
    pub fn max_load_n(&self) -> f64 {
        self.force_n
            .iter()
            .map(|f| f[0].hypot(f[1]))
            .fold(0.0, f64::max)
    }

    /// Whether `self` is `other` delayed by `shift_deg`: self(φ) = other(φ − shift) for every
    /// φ, to `tol_n` in each force component. Both are piecewise linear, so comparing at the
    /// breakpoints of both (self's samples and other's samples + shift) decides it for all φ.
    /// Diagrams with moments are never matched (moments are not compared).
    pub fn is_shifted_copy_of(&self, other: &LoadDiagram, shift_deg: f64, tol_n: f64) -> bool {
        if self.moment_nm.is_some() || other.moment_nm.is_some() {
            return false;
        }
        let close =
            |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).abs() <= tol_n && (a[1] - b[1]).abs() <= tol_n;
        self.crank_deg
            .iter()
            .all(|&d| close(self.at(d), other.at(d - shift_deg)))
            && other
                .crank_deg
                .iter()
                .all(|&d| close(self.at(d + shift_deg), other.at(d)))
    }

    /// Load at crank angle `deg` (periodic over 720°, linear between samples).
    pub fn at(&self, deg: f64) -> [f64; 2] {
        self.interpolate(&self.force_n, deg)
    }

    /// Moment at crank angle `deg` ([0, 0] without moments), interpolated as [`Self::at`].
    pub fn moment_at(&self, deg: f64) -> [f64; 2] {
        match &self.moment_nm {
            Some(m) => self.interpolate(m, deg),
            None => [0.0, 0.0],
        }
    }

    /// Whether the diagram has a moment other than zero.
    pub fn has_moments(&self) -> bool {
        self.moment_nm
            .as_ref()
            .is_some_and(|m| m.iter().any(|v| v[0] != 0.0 || v[1] != 0.0))
    }

    fn interpolate(&self, values: &[[f64; 2]], deg: f64) -> [f64; 2] {
        let a = deg.rem_euclid(720.0);
        let n = self.crank_deg.len();
        let first = self.crank_deg[0];
        let last = self.crank_deg[n - 1];
        let lerp = |f0: [f64; 2], f1: [f64; 2], t: f64| {
            [f0[0] + t * (f1[0] - f0[0]), f0[1] + t * (f1[1] - f0[1])]
        };
        if a < first || a > last {
            // Wrap from the last sample to the first one + 720°.
            let span = first + 720.0 - last;
            let t = if span > 0.0 {
                (a - last).rem_euclid(720.0) / span
            } else {
                0.0
            };
            return lerp(values[n - 1], values[0], t);
        }
        let i = self.crank_deg.partition_point(|&x| x <= a).clamp(1, n - 1);
        let (a0, a1) = (self.crank_deg[i - 1], self.crank_deg[i]);
        lerp(values[i - 1], values[i], (a - a0) / (a1 - a0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_interpolates_periodically() {
        let d = LoadDiagram::from_csv_str(
            "crank_angle_deg,fx_n,fy_n\n0,0,-100\n360,100,0\n540,0,100\n",
            "t.csv",
        )
        .unwrap();
        assert_eq!(d.at(180.0), [50.0, -50.0]);
        // Wrap 540 → 720 ≡ 0: halfway at 630°.
        let w = d.at(630.0);
        assert!((w[0] - 0.0).abs() < 1e-12 && (w[1] - 0.0).abs() < 1e-12);
        assert_eq!(d.at(720.0), d.at(0.0));
    }

    #[test]
    fn shifted_copies_are_recognised_at_the_shift_only() {
        let a = LoadDiagram::rotating(1000.0, 0.5, 0.3, 2.0);
        // b(φ) = a(φ − 100°): a rotating load started 50° of load angle earlier.
        let b = LoadDiagram::rotating(1000.0, 0.5, 0.3 - 0.5 * 100f64.to_radians(), 2.0);
        assert!(b.is_shifted_copy_of(&a, 100.0, 1e-6));
        assert!(!b.is_shifted_copy_of(&a, 98.0, 1e-6));
        assert!(!b.is_shifted_copy_of(&a, 0.0, 1e-6));
        assert!(a.is_shifted_copy_of(&a, 0.0, 0.0));
        let mut m = a.clone();
        m.moment_nm = Some(vec![[0.0; 2]; m.crank_deg.len()]);
        assert!(
            !m.is_shifted_copy_of(&a, 0.0, 1.0),
            "moments are never matched"
        );
    }

    #[test]
    fn malformed_files_name_the_line() {
        let e = LoadDiagram::from_csv_str("crank_angle_deg,fx_n\n0,1\n", "a.csv").unwrap_err();
        assert!(e.to_string().contains("missing column `fy_n`"), "{e}");
        let e = LoadDiagram::from_csv_str("crank_angle_deg,fx_n,fy_n\n0,1,2\n10,1,NaN\n", "a.csv")
            .unwrap_err();
        assert!(e.to_string().contains("line 3"), "{e}");
        let e =
            LoadDiagram::from_csv_str("crank_angle_deg,fx_n,fy_n\n0,1,2\n10,1,2\n5,1,2\n", "a.csv")
                .unwrap_err();
        assert!(
            e.to_string().contains("line 4") && e.to_string().contains("does not increase"),
            "{e}"
        );
        let e =
            LoadDiagram::from_csv_str("crank_angle_deg,fx_n,fy_n\n0,1,x\n", "a.csv").unwrap_err();
        assert!(
            e.to_string().contains("line 2") && e.to_string().contains("not a number"),
            "{e}"
        );
    }
}
