//! Compliance matrix condensed from an external finite-element model of shell and housing.
//!
//! A user with an FE model of the main-bearing housing (cap, block, shell) condenses it to the
//! radial degrees of freedom of the bore's surface nodes: C (m/N), the radial displacement of
//! node a (positive opens the gap) per unit radial force on node b. This module reads such a
//! matrix ([`FeCompliance::from_files`]) and turns it into an operator on any set of surface
//! patches ([`FeCompliance::condense`]): nodal forces are the patches' pressure forces shared
//! out with the interpolation weights (the transpose of the interpolation, which makes the
//! condensed operator symmetric when C is and keeps the force total), and the patch
//! displacement is the nodal displacement interpolated back:
//!
//! ```text
//!   δ = W · C · Wᵀ · (A p)       W: bilinear weights of the patch centres on the node grid
//! ```
//!
//! It knows nothing of films or grids: the film passes its cells as patches.
//!
//! # Input
//! - Nodes: a CSV file with columns `theta_deg` (bearing frame, the film's θ) and `z_mm` (axial,
//!   0 at the mid-plane), one row per node in the matrix's order. The nodes must form a tensor
//!   grid (every angle paired with every axial position once), periodic in θ, at least three
//!   angles; spacing need not be uniform.
//! - Matrix: MatrixMarket (`.mtx`: `coordinate` or `array`, `real`, `general` or `symmetric`)
//!   or a dense CSV of N rows of N numbers without a header, in the unit the caller names
//!   (the study key says it: `fe_compliance_matrix_um_per_kn`).
//!
//! # Limits of validity
//! - Linear elasticity, small displacements, radial displacements only (the tangential and
//!   axial ones do not change the gap to first order).
//! - Only the hydrodynamic pressure loads the nodes (as for the layer model).
//! - Patches outside the nodes' axial range take the nearest edge nodes' response.
//! - Maxwell–Betti: C must be symmetric (checked to 1e-6 of its largest entry).

use super::ElasticError;
use std::f64::consts::PI;
use std::path::Path;

/// A condensed FE compliance on a tensor grid of bore nodes (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct FeCompliance {
    /// Distinct node angles θ, rad, ascending in [0, 2π).
    theta_rad: Vec<f64>,
    /// Distinct node axial positions z, m, ascending.
    z_m: Vec<f64>,
    /// File node index of grid node (θ index j, z index k), at `j * z_m.len() + k`.
    node_of: Vec<usize>,
    /// C, m/N, N × N row-major in the file's node order.
    matrix_m_per_n: Vec<f64>,
}

/// A surface patch: centre and area, the unit the film passes (one per cell).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Patch {
    /// Centre angle θ, rad (bearing frame).
    pub theta_rad: f64,
    /// Centre axial position z, m (0 at the mid-plane).
    pub z_m: f64,
    /// Area, m².
    pub area_m2: f64,
}

/// [`FeCompliance`] condensed on a set of patches: δ = W·C·Wᵀ·(A p).
#[derive(Clone, Debug, PartialEq)]
pub struct CondensedCompliance {
    /// Per patch: the four nodes (file indices) and weights of its centre.
    weights: Vec<[(usize, f64); 4]>,
    /// Patch areas, m².
    area_m2: Vec<f64>,
    /// C, m/N (as [`FeCompliance`]).
    matrix_m_per_n: Vec<f64>,
    /// Nodes.
    n_nodes: usize,
}

fn file_err(path: &Path, line: usize, message: impl Into<String>) -> ElasticError {
    ElasticError::File {
        path: path.to_path_buf(),
        line,
        message: message.into(),
    }
}

fn read(path: &Path) -> Result<String, ElasticError> {
    std::fs::read_to_string(path).map_err(|e| file_err(path, 0, format!("cannot read: {e}")))
}

fn number(path: &Path, line: usize, s: &str) -> Result<f64, ElasticError> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| file_err(path, line, format!("`{}` is not a number", s.trim())))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(file_err(
            path,
            line,
            format!("`{}` is not finite", s.trim()),
        ))
    }
}

impl FeCompliance {
    /// Reads nodes (CSV, `theta_deg`, `z_mm`) and matrix (`.mtx` or dense CSV) files; the
    /// matrix entries times `unit_m_per_n` are m/N. Errors name the file and line.
    pub fn from_files(
        nodes: &Path,
        matrix: &Path,
        unit_m_per_n: f64,
    ) -> Result<Self, ElasticError> {
        let (theta_deg, z_mm) = read_nodes(nodes)?;
        let n = theta_deg.len();
        let is_mtx = matrix
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("mtx"));
        let m = if is_mtx {
            read_matrix_market(matrix, n)?
        } else {
            read_dense_csv(matrix, n)?
        };
        let theta: Vec<f64> = theta_deg.iter().map(|t| t.to_radians()).collect();
        let z: Vec<f64> = z_mm.iter().map(|z| z * 1e-3).collect();
        let c: Vec<f64> = m.iter().map(|x| x * unit_m_per_n).collect();
        Self::new(&theta, &z, c).map_err(|e| match e {
            ElasticError::Grid(msg) => file_err(nodes, 0, msg),
            ElasticError::Matrix(msg) => file_err(matrix, 0, msg),
            other => other,
        })
    }

    /// From node angles (rad), axial positions (m), both in the matrix's node order, and C
    /// (m/N, N × N row-major). Checks the tensor grid, symmetry and positive diagonal.
    pub fn new(
        theta_rad: &[f64],
        z_m: &[f64],
        matrix_m_per_n: Vec<f64>,
    ) -> Result<Self, ElasticError> {
        let n = theta_rad.len();
        if z_m.len() != n || matrix_m_per_n.len() != n * n || n == 0 {
            return Err(ElasticError::Matrix(format!(
                "{} nodes need a {n} x {n} matrix ({} entries given)",
                n,
                matrix_m_per_n.len()
            )));
        }
        let wrap = |t: f64| t.rem_euclid(2.0 * PI);
        // Distinct values, merged within 1e-9 (rad or m): the file's rounding.
        let distinct = |v: &mut Vec<f64>| {
            v.sort_by(|a, b| a.total_cmp(b));
            v.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
        };
        let mut th: Vec<f64> = theta_rad.iter().map(|&t| wrap(t)).collect();
        distinct(&mut th);
        if th.len() > 1 && (th[0] + 2.0 * PI - th[th.len() - 1]).abs() < 1e-9 {
            th.pop();
        }
        let mut zs: Vec<f64> = z_m.to_vec();
        distinct(&mut zs);
        if th.len() < 3 {
            return Err(ElasticError::Grid(format!(
                "the nodes need at least 3 distinct angles around the bore ({} found)",
                th.len()
            )));
        }
        if th.len() * zs.len() != n {
            return Err(ElasticError::Grid(format!(
                "{n} nodes do not form a tensor grid of {} angles x {} axial positions",
                th.len(),
                zs.len()
            )));
        }
        let nz = zs.len();
        let mut node_of = vec![usize::MAX; n];
        let find = |v: &[f64], x: f64, periodic: bool| {
            v.iter().position(|&y| {
                let d = (y - x).abs();
                d < 1e-9 || (periodic && (d - 2.0 * PI).abs() < 1e-9)
            })
        };
        for i in 0..n {
            let (Some(j), Some(k)) = (
                find(&th, wrap(theta_rad[i]), true),
                find(&zs, z_m[i], false),
            ) else {
                return Err(ElasticError::Grid(format!(
                    "node {} is off the grid",
                    i + 1
                )));
            };
            if node_of[j * nz + k] != usize::MAX {
                return Err(ElasticError::Grid(format!(
                    "nodes {} and {} are at the same place",
                    node_of[j * nz + k] + 1,
                    i + 1
                )));
            }
            node_of[j * nz + k] = i;
        }
        let cmax = matrix_m_per_n.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        for a in 0..n {
            let d = matrix_m_per_n[a * n + a];
            if !(d > 0.0 && d.is_finite()) {
                return Err(ElasticError::Matrix(format!(
                    "diagonal entry {} is {d:e}: a node must recede under its own force (> 0)",
                    a + 1
                )));
            }
            for b in 0..a {
                let (x, y) = (matrix_m_per_n[a * n + b], matrix_m_per_n[b * n + a]);
                if !x.is_finite() || (x - y).abs() > 1e-6 * cmax {
                    return Err(ElasticError::Matrix(format!(
                        "not symmetric at ({}, {}): {x:e} against {y:e} (Maxwell-Betti)",
                        a + 1,
                        b + 1
                    )));
                }
            }
        }
        Ok(Self {
            theta_rad: th,
            z_m: zs,
            node_of,
            matrix_m_per_n,
        })
    }

    /// Number of nodes.
    pub fn nodes(&self) -> usize {
        self.node_of.len()
    }

    /// Bilinear weights of the point (θ, z) on the node grid: four (file node, weight) pairs
    /// summing to 1; periodic in θ, clamped to the edge nodes in z.
    pub fn weights(&self, theta_rad: f64, z_m: f64) -> [(usize, f64); 4] {
        let th = &self.theta_rad;
        let nt = th.len();
        let t = theta_rad.rem_euclid(2.0 * PI);
        // Interval [θ_j, θ_j+1) with the wrap from the last angle to the first + 2π.
        let j = match th.iter().rposition(|&x| x <= t) {
            Some(j) => j,
            None => nt - 1,
        };
        let (t0, t1) = if j + 1 < nt {
            (th[j], th[j + 1])
        } else {
            (th[nt - 1], th[0] + 2.0 * PI)
        };
        let t_rel = if t < t0 { t + 2.0 * PI } else { t };
        let ft = ((t_rel - t0) / (t1 - t0)).clamp(0.0, 1.0);
        let jn = (j + 1) % nt;
        let zs = &self.z_m;
        let nz = zs.len();
        let (k, fz) = if nz == 1 || z_m <= zs[0] {
            (0, 0.0)
        } else if z_m >= zs[nz - 1] {
            (nz - 2, 1.0)
        } else {
            let k = zs.iter().rposition(|&x| x <= z_m).unwrap_or(0).min(nz - 2);
            (k, (z_m - zs[k]) / (zs[k + 1] - zs[k]))
        };
        let kn = if nz == 1 { 0 } else { k + 1 };
        let node = |a: usize, b: usize| self.node_of[a * nz + b];
        [
            (node(j, k), (1.0 - ft) * (1.0 - fz)),
            (node(jn, k), ft * (1.0 - fz)),
            (node(j, kn), (1.0 - ft) * fz),
            (node(jn, kn), ft * fz),
        ]
    }

    /// The operator δ = W·C·Wᵀ·(A p) on `patches` (see the module docs).
    pub fn condense(&self, patches: &[Patch]) -> CondensedCompliance {
        CondensedCompliance {
            weights: patches
                .iter()
                .map(|p| self.weights(p.theta_rad, p.z_m))
                .collect(),
            area_m2: patches.iter().map(|p| p.area_m2).collect(),
            matrix_m_per_n: self.matrix_m_per_n.clone(),
            n_nodes: self.nodes(),
        }
    }
}

impl CondensedCompliance {
    /// Patch displacements δ (m, opening the gap) under patch pressures `p_pa` (Pa).
    pub fn apply(&self, p_pa: &[f64], delta_m: &mut [f64]) {
        let n = self.n_nodes;
        let mut f = vec![0.0; n];
        for ((w, a), p) in self.weights.iter().zip(&self.area_m2).zip(p_pa) {
            let force = a * p;
            if force != 0.0 {
                for &(node, wt) in w {
                    f[node] += wt * force;
                }
            }
        }
        let mut d = vec![0.0; n];
        for (a, da) in d.iter_mut().enumerate() {
            let row = &self.matrix_m_per_n[a * n..(a + 1) * n];
            *da = row.iter().zip(&f).map(|(c, f)| c * f).sum();
        }
        for (w, out) in self.weights.iter().zip(delta_m.iter_mut()) {
            *out = w.iter().map(|&(node, wt)| wt * d[node]).sum();
        }
    }

    /// Mean over the patches of the displacement of a patch per unit pressure on itself
    /// alone, m/Pa: the local (self) part of the operator.
    pub fn mean_self_compliance_m_per_pa(&self) -> f64 {
        let n = self.n_nodes;
        let m = self.weights.len();
        if m == 0 {
            return 0.0;
        }
        let mut sum = 0.0;
        for (w, a) in self.weights.iter().zip(&self.area_m2) {
            for &(i, wi) in w {
                for &(j, wj) in w {
                    sum += a * wi * wj * self.matrix_m_per_n[i * n + j];
                }
            }
        }
        sum / m as f64
    }

    /// Mean over the patches of the displacement per unit uniform pressure, m/Pa: the
    /// housing's equivalent column (Winkler) compliance.
    pub fn mean_uniform_compliance_m_per_pa(&self) -> f64 {
        let m = self.weights.len();
        if m == 0 {
            return 0.0;
        }
        let mut d = vec![0.0; m];
        self.apply(&vec![1.0; m], &mut d);
        d.iter().sum::<f64>() / m as f64
    }
}

fn read_nodes(path: &Path) -> Result<(Vec<f64>, Vec<f64>), ElasticError> {
    let text = read(path)?;
    let mut rdr = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_reader(text.as_bytes());
    let headers = rdr
        .headers()
        .map_err(|e| file_err(path, 1, format!("bad header: {e}")))?
        .clone();
    let col = |name: &str| {
        headers.iter().position(|h| h == name).ok_or_else(|| {
            file_err(
                path,
                1,
                format!("missing column `{name}` (columns theta_deg, z_mm)"),
            )
        })
    };
    let (ct, cz) = (col("theta_deg")?, col("z_mm")?);
    let (mut th, mut z) = (Vec::new(), Vec::new());
    for rec in rdr.records() {
        let rec = rec.map_err(|e| {
            let line = e.position().map_or(0, |p| p.line() as usize);
            file_err(path, line, e.to_string())
        })?;
        let line = rec.position().map_or(0, |p| p.line() as usize);
        let get = |c: usize| rec.get(c).ok_or_else(|| file_err(path, line, "short row"));
        th.push(number(path, line, get(ct)?)?);
        z.push(number(path, line, get(cz)?)?);
    }
    if th.is_empty() {
        return Err(file_err(path, 1, "no nodes"));
    }
    Ok((th, z))
}

fn read_dense_csv(path: &Path, n: usize) -> Result<Vec<f64>, ElasticError> {
    let text = read(path)?;
    let mut m = Vec::with_capacity(n * n);
    let mut rows = 0;
    for (i, line) in text.lines().enumerate() {
        let l = line.trim();
        if l.is_empty() || l.starts_with('#') {
            continue;
        }
        let row: Vec<f64> = l
            .split(',')
            .map(|s| number(path, i + 1, s))
            .collect::<Result<_, _>>()?;
        if row.len() != n {
            return Err(file_err(
                path,
                i + 1,
                format!(
                    "{} values in the row; the nodes file has {n} nodes",
                    row.len()
                ),
            ));
        }
        m.extend(row);
        rows += 1;
    }
    if rows != n {
        return Err(file_err(
            path,
            0,
            format!("{rows} rows; the nodes file has {n} nodes"),
        ));
    }
    Ok(m)
}

fn read_matrix_market(path: &Path, n: usize) -> Result<Vec<f64>, ElasticError> {
    let text = read(path)?;
    let mut lines = text.lines().enumerate();
    let (_, head) = lines
        .next()
        .ok_or_else(|| file_err(path, 1, "empty file"))?;
    let h: Vec<String> = head
        .split_whitespace()
        .map(|s| s.to_ascii_lowercase())
        .collect();
    if h.len() != 5 || h[0] != "%%matrixmarket" || h[1] != "matrix" {
        return Err(file_err(
            path,
            1,
            "not a MatrixMarket header (%%MatrixMarket matrix ...)",
        ));
    }
    let coordinate = match h[2].as_str() {
        "coordinate" => true,
        "array" => false,
        f => {
            return Err(file_err(
                path,
                1,
                format!("format `{f}`: allowed coordinate, array"),
            ))
        }
    };
    if h[3] != "real" && h[3] != "integer" {
        return Err(file_err(path, 1, format!("field `{}`: allowed real", h[3])));
    }
    let symmetric = match h[4].as_str() {
        "general" => false,
        "symmetric" => true,
        s => {
            return Err(file_err(
                path,
                1,
                format!("symmetry `{s}`: allowed general, symmetric"),
            ))
        }
    };
    let mut data = lines.filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('%'));
    let (sl, size) = data
        .next()
        .ok_or_else(|| file_err(path, 2, "no size line"))?;
    let dims: Vec<usize> = size
        .split_whitespace()
        .map(|s| {
            s.parse()
                .map_err(|_| file_err(path, sl + 1, format!("bad size `{s}`")))
        })
        .collect::<Result<_, _>>()?;
    if dims.len() < 2 || dims[0] != n || dims[1] != n {
        return Err(file_err(
            path,
            sl + 1,
            format!("size {size}; the nodes file has {n} nodes (need {n} {n})"),
        ));
    }
    let mut m = vec![0.0; n * n];
    if coordinate {
        let nnz = *dims.get(2).ok_or_else(|| {
            file_err(path, sl + 1, "coordinate size line needs rows cols entries")
        })?;
        let mut count = 0;
        for (i, l) in data {
            let f: Vec<&str> = l.split_whitespace().collect();
            if f.len() != 3 {
                return Err(file_err(path, i + 1, "an entry is `row col value`"));
            }
            let idx = |s: &str| -> Result<usize, ElasticError> {
                match s.parse::<usize>() {
                    Ok(v) if (1..=n).contains(&v) => Ok(v - 1),
                    _ => Err(file_err(
                        path,
                        i + 1,
                        format!("index `{s}` outside 1..={n}"),
                    )),
                }
            };
            let (r, c, v) = (idx(f[0])?, idx(f[1])?, number(path, i + 1, f[2])?);
            m[r * n + c] += v;
            if symmetric && r != c {
                m[c * n + r] += v;
            }
            count += 1;
        }
        if count != nnz {
            return Err(file_err(
                path,
                0,
                format!("{count} entries; the size line says {nnz}"),
            ));
        }
    } else {
        // Column-major; a symmetric array lists the lower triangle only.
        let mut vals = Vec::new();
        for (i, l) in data {
            for s in l.split_whitespace() {
                vals.push(number(path, i + 1, s)?);
            }
        }
        let want = if symmetric { n * (n + 1) / 2 } else { n * n };
        if vals.len() != want {
            return Err(file_err(
                path,
                0,
                format!("{} values; an {n} x {n} array needs {want}", vals.len()),
            ));
        }
        let mut it = vals.into_iter();
        for c in 0..n {
            let r0 = if symmetric { c } else { 0 };
            for r in r0..n {
                let v = it.next().unwrap_or(0.0);
                m[r * n + c] = v;
                if symmetric {
                    m[c * n + r] = v;
                }
            }
        }
    }
    Ok(m)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 12 × 3 node grid, uneven in θ, over z ∈ [−20, 20] mm, in a scrambled file order.
    fn grid() -> (Vec<f64>, Vec<f64>) {
        let angles = [
            0.0, 25.0, 60.0, 90.0, 120.0, 150.0, 180.0, 210.0, 240.0, 270.0, 300.0, 330.0,
        ];
        let zs = [-20e-3, 0.0, 20e-3];
        let mut t = Vec::new();
        let mut z = Vec::new();
        for k in [2, 0, 1] {
            for a in angles.iter().rev() {
                t.push(f64::to_radians(*a));
                z.push(zs[k]);
            }
        }
        (t, z)
    }

    fn patches() -> Vec<Patch> {
        let mut p = Vec::new();
        for j in 0..40 {
            for k in 0..6 {
                p.push(Patch {
                    theta_rad: (j as f64 + 0.5) * 2.0 * PI / 40.0,
                    z_m: -20e-3 + (k as f64 + 0.5) * 40e-3 / 6.0,
                    area_m2: 1e-6 * (1.0 + 0.1 * k as f64),
                });
            }
        }
        p
    }

    /// Interpolation weights reproduce linear fields exactly (bilinear on each cell) and
    /// sum to one; θ wraps around.
    #[test]
    fn weights_are_bilinear_and_periodic() {
        let (t, z) = grid();
        let n = t.len();
        let fe = FeCompliance::new(
            &t,
            &z,
            (0..n * n)
                .map(|i| if i % (n + 1) == 0 { 1.0 } else { 0.0 })
                .collect(),
        )
        .unwrap();
        for p in patches() {
            let w = fe.weights(p.theta_rad, p.z_m);
            let s: f64 = w.iter().map(|x| x.1).sum();
            assert!((s - 1.0).abs() < 1e-14);
            // z is linear across the grid: interpolated exactly.
            let zi: f64 = w.iter().map(|&(a, wt)| wt * z[a]).sum();
            assert!((zi - p.z_m).abs() < 1e-15, "{zi} vs {}", p.z_m);
        }
        // A point in the wrap interval [330°, 360°) uses the nodes at 330° and 0°.
        let w = fe.weights(345f64.to_radians(), 0.0);
        let th: Vec<f64> = w
            .iter()
            .filter(|x| x.1 > 0.0)
            .map(|&(a, _)| t[a].to_degrees().round())
            .collect();
        assert!(th.contains(&330.0) && th.contains(&0.0), "{th:?}");
    }

    /// Rigid "breathing" of the housing, C = c₀·11ᵀ: every patch recedes by c₀ times the
    /// total radial force Σ A p, whatever the pressure field and node grid (the weights
    /// share each force out in full). Round-off only.
    #[test]
    fn breathing_housing_moves_every_patch_by_the_total_force() {
        let (t, z) = grid();
        let n = t.len();
        let c0 = 3e-12;
        let fe = FeCompliance::new(&t, &z, vec![c0; n * n]).unwrap();
        let pt = patches();
        let op = fe.condense(&pt);
        let p: Vec<f64> = pt
            .iter()
            .map(|q| 1e6 * (1.0 + q.theta_rad.sin()) * (1.0 + 30.0 * q.z_m))
            .collect();
        let mut d = vec![0.0; pt.len()];
        op.apply(&p, &mut d);
        let total: f64 = pt.iter().zip(&p).map(|(q, p)| q.area_m2 * p).sum();
        for di in d {
            assert!(
                (di - c0 * total).abs() < 1e-12 * c0 * total,
                "{di} vs {}",
                c0 * total
            );
        }
    }

    /// Patches on the nodes and a diagonal C: each patch recedes by C_aa·A·p (W = I).
    #[test]
    fn patches_on_the_nodes_see_the_diagonal() {
        let (t, z) = grid();
        let n = t.len();
        let mut c = vec![0.0; n * n];
        for a in 0..n {
            c[a * n + a] = 1e-12 * (1.0 + a as f64);
        }
        let fe = FeCompliance::new(&t, &z, c.clone()).unwrap();
        let pt: Vec<Patch> = (0..n)
            .map(|a| Patch {
                theta_rad: t[a],
                z_m: z[a],
                area_m2: 2e-6,
            })
            .collect();
        let op = fe.condense(&pt);
        let p: Vec<f64> = (0..n).map(|a| 1e5 * (a as f64 + 1.0)).collect();
        let mut d = vec![0.0; n];
        op.apply(&p, &mut d);
        for a in 0..n {
            let want = c[a * n + a] * 2e-6 * p[a];
            assert!(
                (d[a] - want).abs() < 1e-14 * want,
                "node {a}: {} vs {want}",
                d[a]
            );
        }
    }

    #[test]
    fn bad_grids_and_matrices_are_refused() {
        let (t, z) = grid();
        let n = t.len();
        let eye: Vec<f64> = (0..n * n)
            .map(|i| if i % (n + 1) == 0 { 1e-12 } else { 0.0 })
            .collect();
        // A missing node: not a tensor grid.
        assert!(matches!(
            FeCompliance::new(&t[1..], &z[1..], vec![1e-12; (n - 1) * (n - 1)]),
            Err(ElasticError::Grid(_))
        ));
        let mut asym = eye.clone();
        asym[1] = 1e-13;
        assert!(matches!(
            FeCompliance::new(&t, &z, asym),
            Err(ElasticError::Matrix(_))
        ));
        let mut neg = eye.clone();
        neg[0] = -1.0;
        assert!(matches!(
            FeCompliance::new(&t, &z, neg),
            Err(ElasticError::Matrix(_))
        ));
        assert!(FeCompliance::new(&t, &z, eye).is_ok());
    }

    /// The same matrix from a dense CSV, a MatrixMarket coordinate (symmetric) and array
    /// file; errors name the line.
    #[test]
    fn files_in_every_format_read_alike() {
        let dir = std::env::temp_dir().join(format!("lubeopt-fe-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let nodes = dir.join("nodes.csv");
        std::fs::write(&nodes, "theta_deg,z_mm\n0,0\n120,0\n240,0\n").unwrap();
        let c = [[3.0, 1.0, 0.5], [1.0, 2.0, 0.25], [0.5, 0.25, 4.0]];
        let dense = dir.join("c.csv");
        std::fs::write(&dense, "3,1,0.5\n1,2,0.25\n0.5,0.25,4\n").unwrap();
        let coo = dir.join("c.mtx");
        std::fs::write(
            &coo,
            "%%MatrixMarket matrix coordinate real symmetric\n% housing\n3 3 6\n1 1 3\n2 1 1\n3 1 0.5\n2 2 2\n3 2 0.25\n3 3 4\n",
        )
        .unwrap();
        let arr = dir.join("a.mtx");
        std::fs::write(
            &arr,
            "%%MatrixMarket matrix array real general\n3 3\n3\n1\n0.5\n1\n2\n0.25\n0.5\n0.25\n4\n",
        )
        .unwrap();
        let unit = 1e-9;
        let a = FeCompliance::from_files(&nodes, &dense, unit).unwrap();
        let b = FeCompliance::from_files(&nodes, &coo, unit).unwrap();
        let d = FeCompliance::from_files(&nodes, &arr, unit).unwrap();
        assert_eq!(a, b);
        assert_eq!(a, d);
        for (r, row) in c.iter().enumerate() {
            for (col, v) in row.iter().enumerate() {
                assert_eq!(a.matrix_m_per_n[r * 3 + col], v * unit);
            }
        }
        std::fs::write(&dense, "3,1,0.5\n1,x,0.25\n0.5,0.25,4\n").unwrap();
        let e = FeCompliance::from_files(&nodes, &dense, unit)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("c.csv") && e.contains("line 2") && e.contains("`x`"),
            "{e}"
        );
        std::fs::write(&nodes, "theta_deg,zz\n0,0\n").unwrap();
        let e = FeCompliance::from_files(&nodes, &coo, unit)
            .unwrap_err()
            .to_string();
        assert!(e.contains("nodes.csv") && e.contains("z_mm"), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }
}
