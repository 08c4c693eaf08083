//! Problem data of one film: bearing geometry, grid, supply features, journal state.

use super::FilmError;
use crate::oil::FilmViscosity;
use crate::surface::{Contact, Roughness};
use std::f64::consts::PI;

/// Bearing geometry (SI).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BearingGeometry {
    /// Journal radius R, m.
    pub radius_m: f64,
    /// Bearing width L (axial length of the film), m.
    pub length_m: f64,
    /// Radial clearance c, m.
    pub clearance_m: f64,
    /// Edge relief of the shell bore (none by default).
    pub edge_relief: EdgeRelief,
}

/// Edge relief (crowning) of the shell bore: over the last `width_m` of each edge the bore
/// opens by a parabolic profile, δ(z) = depth·((|z| − (L/2 − width))/width)², zero slope
/// where it starts and `depth_m` at the edge.
///
/// Why: real main bearing shells carry an edge relief so that a journal tilted by the
/// crankshaft's bending does not run on the bore's sharp edge. Without it the thinnest film of
/// a tilted journal sits at the very edge cell; with it, where the relief starts
/// (tests/film_edge_relief.rs).
///
/// What it does not do (measured, BENCHMARKS.md sessions 19 and 21): it does not make the
/// coupled crank train's end-bearing film grid-converged. At 1900 rpm, 10 µm over 3 mm, rigid
/// shells, MB1's cycle minimum (the surface minimum, found inside the cell that holds the
/// relief's start) is −0.21 / 0.01 / −0.24 µm on 12 × 120 / 16 × 160 / 24 × 240 cells (plain
/// bore: −0.10 / – / −0.14 µm). The tilted journal then bears on the relief's start instead of
/// the edge. The Reynolds equation sees the gap at the cell centres only, and a 12 × 120 cell
/// (3.3 mm) spans most of the zone. Resolve the zone with axial cells narrower than its width.
///
/// Limits: the relief is the same all around the bore and on both edges. The relief zone is
/// solved with the same averaged Reynolds equation, since its film is still thin against the
/// bore's length scales (depths of micrometres over millimetres).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EdgeRelief {
    /// Radial depth of the relief at each edge, m (0: none).
    pub depth_m: f64,
    /// Axial width of the relief zone at each edge, m (0: none; at most L/2).
    pub width_m: f64,
}

impl EdgeRelief {
    /// No relief: a plain cylindrical bore.
    pub const NONE: EdgeRelief = EdgeRelief {
        depth_m: 0.0,
        width_m: 0.0,
    };

    /// True when the bore has a relief.
    pub fn is_active(&self) -> bool {
        self.depth_m > 0.0 && self.width_m > 0.0
    }

    /// Gap added by the relief at axial position `z_m` (from the mid-plane) of a bearing
    /// `length_m` wide, m.
    pub fn gap_m(&self, z_m: f64, length_m: f64) -> f64 {
        if !self.is_active() {
            return 0.0;
        }
        let x = (z_m.abs() - (0.5 * length_m - self.width_m)) / self.width_m;
        if x <= 0.0 {
            0.0
        } else {
            self.depth_m * x.min(1.0).powi(2)
        }
    }
}

/// Finite-volume grid of the unwrapped film.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Grid {
    /// Cells across the width (axial).
    pub n_axial: usize,
    /// Cells around the circumference (periodic).
    pub n_circ: usize,
}

impl Default for Grid {
    /// 24 × 240: the paper's grid study shows < 1 % change beyond it.
    fn default() -> Self {
        Self {
            n_axial: 24,
            n_circ: 240,
        }
    }
}

impl Grid {
    /// Smallest grid accepted: coarser grids cannot resolve the pressure peak.
    pub const MIN_AXIAL: usize = 4;
    /// Smallest circumferential cell count accepted.
    pub const MIN_CIRC: usize = 16;

    /// Number of cells.
    pub fn cells(&self) -> usize {
        self.n_axial * self.n_circ
    }
}

/// Where oil is fed into the film. Feed cells are held at the supply pressure and full of oil.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SupplyFeature {
    /// Axial groove over the whole width, centred at `center_rad` (bearing frame), `width_rad`
    /// wide; at least the one column of cells nearest the centre.
    AxialGroove {
        /// Centre angle θ, rad.
        center_rad: f64,
        /// Angular width, rad.
        width_rad: f64,
    },
    /// Circular hole centred at (θ, z).
    Hole {
        /// Centre angle θ, rad.
        center_rad: f64,
        /// Axial position of the centre, m (0 = mid-plane).
        z_m: f64,
        /// Hole diameter, m; at least the nearest cell.
        diameter_m: f64,
    },
    /// Circumferential groove all around at axial position `z_m`, `width_m` wide.
    CircumferentialGroove {
        /// Axial position of the groove centre, m.
        z_m: f64,
        /// Groove width, m; at least one row of cells.
        width_m: f64,
    },
    /// The design-chart feed: an axial line over the whole width at the position of maximum
    /// film thickness, following the journal (Raimondi & Boyd). Only meaningful for steady
    /// solutions; the solver works in the frame of the line of centres.
    MaxFilmLine,
}

/// A supply feature with its gauge pressure.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Supply {
    /// Geometry of the feed.
    pub feature: SupplyFeature,
    /// Supply pressure above the cavitation pressure, Pa (≥ 0).
    pub pressure_pa: f64,
}

/// Everything that defines one film problem except the journal position.
#[derive(Clone, Debug, PartialEq)]
pub struct FilmProblem {
    /// Bearing geometry.
    pub geometry: BearingGeometry,
    /// Grid.
    pub grid: Grid,
    /// Oil feeds (at least one).
    pub supply: Vec<Supply>,
    /// Surface roughness of journal and shell.
    pub roughness: Roughness,
    /// Asperity contact model (Greenwood–Tripp).
    pub contact: Contact,
    /// Viscosity law at the film temperature.
    pub viscosity: FilmViscosity,
    /// Journal angular speed ω, rad/s (≥ 0; the shell is fixed).
    pub speed_rad_s: f64,
    /// Elastic compliance of the shell: the gap opens by δ = C·p under the hydrodynamic
    /// pressure, solved together with the film (see [`crate::film`]); `None` = rigid shell.
    pub compliance: Option<crate::elastic::LayerCompliance>,
    /// Compliance condensed from an FE model of shell and housing ([`crate::elastic`]); adds
    /// to `compliance` when both are given. `None` = none.
    pub fe_compliance: Option<std::sync::Arc<crate::elastic::FeCompliance>>,
}

impl FilmProblem {
    /// The representative heavy-duty main bearing of physics.md §7 (*typical* data, not a
    /// test oracle): D 115 mm, L 40 mm, c 55 µm, composite σ 0.5 µm split equally, steel
    /// journal on a 90 GPa lining, an axial groove 5° wide at θ = 90° fed at 3 bar, 1900 rpm,
    /// and an isoviscous 6.9 mPa·s film (SAE 0W20 near 100 °C). Change fields as needed.
    pub fn representative_main_bearing(grid: Grid) -> Self {
        use crate::surface::{effective_modulus_pa, AsperityModel};
        Self {
            geometry: BearingGeometry {
                radius_m: 0.0575,
                length_m: 0.04,
                clearance_m: 55e-6,
                edge_relief: EdgeRelief::NONE,
            },
            grid,
            supply: vec![Supply {
                feature: SupplyFeature::AxialGroove {
                    center_rad: PI / 2.0,
                    width_rad: 5f64.to_radians(),
                },
                pressure_pa: 3e5,
            }],
            roughness: Roughness::composite(0.5e-6),
            contact: Contact::new(
                AsperityModel::Exact,
                effective_modulus_pa(210e9, 0.3, 90e9, 0.33),
            ),
            viscosity: FilmViscosity::isoviscous(0.0069),
            speed_rad_s: 1900.0 * PI / 30.0,
            compliance: None,
            fe_compliance: None,
        }
    }

    /// Checks every datum once, naming the field that is out of range.
    pub fn validate(&self) -> Result<(), FilmError> {
        let g = &self.geometry;
        positive("radius_m", g.radius_m)?;
        positive("length_m", g.length_m)?;
        positive("clearance_m", g.clearance_m)?;
        let r = g.edge_relief;
        if !(r.depth_m >= 0.0 && r.depth_m <= g.clearance_m.max(50e-6)) {
            return Err(FilmError::InvalidInput {
                field: "edge_relief.depth_m",
                value: r.depth_m,
                allowed: format!(
                    "[0, {:e}] m (up to the clearance or 50 µm)",
                    g.clearance_m.max(50e-6)
                ),
            });
        }
        if !(r.width_m >= 0.0 && r.width_m <= 0.5 * g.length_m) {
            return Err(FilmError::InvalidInput {
                field: "edge_relief.width_m",
                value: r.width_m,
                allowed: format!("[0, {:e}] m (up to half the width)", 0.5 * g.length_m),
            });
        }
        if g.clearance_m >= 0.1 * g.radius_m {
            return Err(FilmError::InvalidInput {
                field: "clearance_m",
                value: g.clearance_m,
                allowed: format!(
                    "(0, {:e}) m: thin-film theory needs c ≪ R",
                    0.1 * g.radius_m
                ),
            });
        }
        if self.grid.n_axial < Grid::MIN_AXIAL {
            return Err(FilmError::InvalidInput {
                field: "grid.n_axial",
                value: self.grid.n_axial as f64,
                allowed: format!(">= {}", Grid::MIN_AXIAL),
            });
        }
        if self.grid.n_circ < Grid::MIN_CIRC {
            return Err(FilmError::InvalidInput {
                field: "grid.n_circ",
                value: self.grid.n_circ as f64,
                allowed: format!(">= {}", Grid::MIN_CIRC),
            });
        }
        positive("viscosity.eta0_pas", self.viscosity.eta0_pas)?;
        if !(self.viscosity.alpha_per_pa >= 0.0 && self.viscosity.alpha_per_pa < 1e-6) {
            return Err(FilmError::InvalidInput {
                field: "viscosity.alpha_per_pa",
                value: self.viscosity.alpha_per_pa,
                allowed: "[0, 1e-6) 1/Pa".into(),
            });
        }
        if !(self.speed_rad_s >= 0.0 && self.speed_rad_s.is_finite()) {
            return Err(FilmError::InvalidInput {
                field: "speed_rad_s",
                value: self.speed_rad_s,
                allowed: ">= 0 rad/s".into(),
            });
        }
        if self.supply.is_empty() {
            return Err(FilmError::InvalidInput {
                field: "supply",
                value: 0.0,
                allowed: "at least one supply feature".into(),
            });
        }
        for s in &self.supply {
            if !(s.pressure_pa >= 0.0 && s.pressure_pa.is_finite()) {
                return Err(FilmError::InvalidInput {
                    field: "supply.pressure_pa",
                    value: s.pressure_pa,
                    allowed: ">= 0 Pa (gauge above cavitation)".into(),
                });
            }
        }
        if let Some(layer) = &self.compliance {
            layer.validate().map_err(|e| match e {
                crate::elastic::ElasticError::InvalidInput {
                    field,
                    value,
                    allowed,
                } => FilmError::InvalidInput {
                    field: match field {
                        "thickness_m" => "compliance.thickness_m",
                        "youngs_modulus_pa" => "compliance.youngs_modulus_pa",
                        _ => "compliance.poisson_ratio",
                    },
                    value,
                    allowed: allowed.into(),
                },
                other => FilmError::InvalidInput {
                    field: "compliance",
                    value: f64::NAN,
                    allowed: other.to_string(),
                },
            })?;
        }
        let sigma = self.roughness.sigma_m();
        if !(sigma >= 0.0 && sigma < g.clearance_m) {
            return Err(FilmError::InvalidInput {
                field: "roughness",
                value: sigma,
                allowed: format!(
                    "composite sigma in [0, {:e}) m (below the clearance)",
                    g.clearance_m
                ),
            });
        }
        Ok(())
    }

    /// True when the feed follows the line of centres (design-chart convention).
    pub fn feed_follows_journal(&self) -> bool {
        self.supply
            .iter()
            .any(|s| matches!(s.feature, SupplyFeature::MaxFilmLine))
    }

    /// The θ-faces next to an axial groove, per face `j + ½` (between columns j and j + 1):
    /// `Some((θ_eval, factor))` where one side is a groove column and the other is not.
    ///
    /// A groove holds its pressure up to its physical edge, but a feed cell's value sits at the
    /// cell centre, so without a correction the edge snaps to the grid and moves by up to a cell
    /// as the grid changes: a first-order error in where the film starts to build pressure,
    /// which dominates when a groove lies in the loaded zone (BENCHMARKS.md, session 13). On
    /// these faces the Poiseuille transmissibility therefore spans the distance d from the
    /// land cell's centre to the edge, `factor = Δθ/d`, and the face's film is evaluated
    /// half-way between them, at `θ_eval`, so that the flux is second-order accurate. The
    /// Couette flux through the face takes the film at the same point; it leaves one cell and
    /// enters the other, so the scheme stays conservative.
    pub(crate) fn groove_edge_faces(&self) -> Vec<Option<(f64, f64)>> {
        let nc = self.grid.n_circ;
        let dth = 2.0 * PI / nc as f64;
        let mut out = vec![None; nc];
        for s in &self.supply {
            let SupplyFeature::AxialGroove {
                center_rad,
                width_rad,
            } = s.feature
            else {
                continue;
            };
            let cols = groove_columns(center_rad, width_rad, nc);
            let in_groove = |j: usize| cols.contains(&j);
            let (lo, hi) = (center_rad - 0.5 * width_rad, center_rad + 0.5 * width_rad);
            for (j, face) in out.iter_mut().enumerate() {
                let jp = (j + 1) % nc;
                match (in_groove(j), in_groove(jp)) {
                    // Downstream edge: land cell j + 1.
                    (true, false) => {
                        let land = jp as f64 * dth;
                        *face = Some(edge_face(land, wrap_pi(land - hi), dth));
                    }
                    // Upstream edge: land cell j.
                    (false, true) => {
                        let land = j as f64 * dth;
                        *face = Some(edge_face(land, -wrap_pi(lo - land), dth));
                    }
                    _ => {}
                }
            }
        }
        out
    }

    /// The axial faces next to a circumferential groove, per face `kf` (between rows kf − 1 and
    /// kf, `0..=n_axial`): `Some((z_eval, factor))` where one side is a groove row and the other
    /// is not. The same correction as [`FilmProblem::groove_edge_faces`], across the width: the
    /// transmissibility spans the distance d from the land row's centre to the groove's
    /// physical edge, `factor = Δz/d`, with the film evaluated half-way at `z_eval` (m).
    pub(crate) fn groove_edge_rows(&self) -> Vec<Option<(f64, f64)>> {
        let nz = self.grid.n_axial;
        let l = self.geometry.length_m;
        let dz = l / nz as f64;
        let z_of = |k: usize| -l / 2.0 + (k as f64 + 0.5) * dz;
        let mut out = vec![None; nz + 1];
        for s in &self.supply {
            let SupplyFeature::CircumferentialGroove { z_m, width_m } = s.feature else {
                continue;
            };
            let rows = groove_rows(z_m, width_m, nz, l);
            let (lo, hi) = (z_m - 0.5 * width_m, z_m + 0.5 * width_m);
            for (kf, face) in out.iter_mut().enumerate().take(nz).skip(1) {
                match (rows.contains(&(kf - 1)), rows.contains(&kf)) {
                    (true, false) => *face = Some(edge_face(z_of(kf), z_of(kf) - hi, dz)),
                    (false, true) => {
                        *face = Some(edge_face(z_of(kf - 1), -(lo - z_of(kf - 1)), dz))
                    }
                    _ => {}
                }
            }
        }
        out
    }

    /// Marks the supply cells (index `j*n_axial + k`) and their reduced-pressure values, in the
    /// frame where the line of centres is +x when the feed follows the journal.
    pub(crate) fn supply_cells(&self) -> Vec<Option<f64>> {
        let (nz, nc) = (self.grid.n_axial, self.grid.n_circ);
        let dth = 2.0 * PI / nc as f64;
        let l = self.geometry.length_m;
        let dz = l / nz as f64;
        let r = self.geometry.radius_m;
        let mut out = vec![None; nz * nc];
        let col_of = |theta: f64| -> usize {
            let t = theta.rem_euclid(2.0 * PI);
            ((t / dth).round() as usize) % nc
        };
        let z_of = |k: usize| -l / 2.0 + (k as f64 + 0.5) * dz;
        for s in &self.supply {
            let p = s.pressure_pa;
            match s.feature {
                SupplyFeature::AxialGroove {
                    center_rad,
                    width_rad,
                } => {
                    for j in groove_columns(center_rad, width_rad, nc) {
                        for k in 0..nz {
                            out[j * nz + k] = Some(p);
                        }
                    }
                }
                SupplyFeature::MaxFilmLine => {
                    let j = col_of(PI);
                    for k in 0..nz {
                        out[j * nz + k] = Some(p);
                    }
                }
                SupplyFeature::CircumferentialGroove { z_m, width_m } => {
                    for k in groove_rows(z_m, width_m, nz, l) {
                        for j in 0..nc {
                            out[j * nz + k] = Some(p);
                        }
                    }
                }
                SupplyFeature::Hole {
                    center_rad,
                    z_m,
                    diameter_m,
                } => {
                    let rad = 0.5 * diameter_m;
                    let mut any = false;
                    for j in 0..nc {
                        let mut d_th = (j as f64 * dth - center_rad).rem_euclid(2.0 * PI);
                        if d_th > PI {
                            d_th -= 2.0 * PI;
                        }
                        for k in 0..nz {
                            let dx = d_th * r;
                            let dzz = z_of(k) - z_m;
                            if dx * dx + dzz * dzz <= rad * rad {
                                any = true;
                                out[j * nz + k] = Some(p);
                            }
                        }
                    }
                    if !any {
                        let j = col_of(center_rad);
                        let k = (((z_m + l / 2.0) / dz).floor().max(0.0) as usize).min(nz - 1);
                        out[j * nz + k] = Some(p);
                    }
                }
            }
        }
        out
    }
}

fn positive(field: &'static str, v: f64) -> Result<(), FilmError> {
    if v > 0.0 && v.is_finite() {
        Ok(())
    } else {
        Err(FilmError::InvalidInput {
            field,
            value: v,
            allowed: "> 0 (finite)".into(),
        })
    }
}

/// Journal position (and, for transient use, velocity) relative to the bearing, SI.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JournalState {
    /// Eccentricity components at the mid-plane, m.
    pub ex_m: f64,
    /// See `ex_m`.
    pub ey_m: f64,
    /// Tilt of the journal axis, de_x/dz, m/m.
    pub tilt_x: f64,
    /// Tilt of the journal axis, de_y/dz, m/m.
    pub tilt_y: f64,
}

impl JournalState {
    /// Aligned journal at (ex, ey).
    pub fn at(ex_m: f64, ey_m: f64) -> Self {
        Self {
            ex_m,
            ey_m,
            ..Default::default()
        }
    }

    /// The state as a vector [ex, ey, γx, γy].
    pub fn to_array(&self) -> [f64; 4] {
        [self.ex_m, self.ey_m, self.tilt_x, self.tilt_y]
    }

    /// self − other as [Δe_x, Δe_y, Δγ_x, Δγ_y] (m, rad).
    pub fn minus(&self, other: &JournalState) -> [f64; 4] {
        [
            self.ex_m - other.ex_m,
            self.ey_m - other.ey_m,
            self.tilt_x - other.tilt_x,
            self.tilt_y - other.tilt_y,
        ]
    }

    /// The state moved by `ds` = [Δe_x, Δe_y, Δγ_x, Δγ_y] (m, rad).
    pub fn moved_by(&self, ds: [f64; 4]) -> Self {
        Self {
            ex_m: self.ex_m + ds[0],
            ey_m: self.ey_m + ds[1],
            tilt_x: self.tilt_x + ds[2],
            tilt_y: self.tilt_y + ds[3],
        }
    }

    /// Rotates the state by `angle` (positive in the θ sense).
    pub fn rotated(&self, angle: f64) -> Self {
        let (s, c) = angle.sin_cos();
        Self {
            ex_m: c * self.ex_m - s * self.ey_m,
            ey_m: s * self.ex_m + c * self.ey_m,
            tilt_x: c * self.tilt_x - s * self.tilt_y,
            tilt_y: s * self.tilt_x + c * self.tilt_y,
        }
    }
}

/// Columns of an axial groove on `nc` cells centred at θ_j = j·Δθ: those whose centre lies
/// inside the groove, or the nearest one when the groove is narrower than a cell.
fn groove_columns(center_rad: f64, width_rad: f64, nc: usize) -> Vec<usize> {
    let dth = 2.0 * PI / nc as f64;
    let half = 0.5 * width_rad;
    let mut cols: Vec<usize> = (0..nc)
        .filter(|&j| wrap_pi(j as f64 * dth - center_rad).abs() <= half)
        .collect();
    if cols.is_empty() {
        cols.push(((center_rad.rem_euclid(2.0 * PI) / dth).round() as usize) % nc);
    }
    cols
}

/// Rows of a circumferential groove on `nz` rows across the width `l` (centres at
/// −l/2 + (k + ½)·Δz): those whose centre lies inside the groove, or the row holding its
/// centre when the groove is narrower than a row.
fn groove_rows(z_m: f64, width_m: f64, nz: usize, l: f64) -> Vec<usize> {
    let dz = l / nz as f64;
    let rows: Vec<usize> = (0..nz)
        .filter(|&k| (-l / 2.0 + (k as f64 + 0.5) * dz - z_m).abs() <= 0.5 * width_m)
        .collect();
    if rows.is_empty() {
        vec![(((z_m + l / 2.0) / dz).floor().max(0.0) as usize).min(nz - 1)]
    } else {
        rows
    }
}

/// The corrected face between a land cell centred at `land` and a groove edge `offset` away
/// from it (`land − edge`, wrapped where the coordinate is periodic; cells `cell` wide): the
/// point half-way between them and the factor `cell / d` over their distance d. A land centre
/// closer than 10⁻³ of a cell to the edge is, to the grid, on it.
fn edge_face(land: f64, offset: f64, cell: f64) -> (f64, f64) {
    let d = offset.abs().max(1e-3 * cell);
    (land - offset.signum() * 0.5 * d, cell / d)
}

/// An angle wrapped into (−π, π].
fn wrap_pi(x: f64) -> f64 {
    let y = x.rem_euclid(2.0 * PI);
    if y > PI {
        y - 2.0 * PI
    } else {
        y
    }
}
