//! The film's constitutive coefficients as functions of the nominal gap h alone: Poiseuille
//! conductances φx,z·(h/c)³/g(U/h) and the Couette gap (h_T + σφs)/c (dimensionless).
//!
//! They are evaluated at every face for every journal position, so for rough surfaces or
//! shear-thinning oils (erf, exp and powers per call) they are tabulated once per film on a
//! uniform grid in h and interpolated by cubic Hermite polynomials with nodal derivatives.
//! The interpolant then *is* the model: values and derivatives are mutually consistent (the
//! Newton Jacobian and the sensitivities differentiate the same function the residual uses).
//! A smooth Newtonian film uses the exact closed forms (H³ and H).

use crate::oil::FilmViscosity;
use crate::surface::SurfaceModel;
use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock, Weak};

/// Conductances and Couette gap with their derivatives with respect to h (per metre).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Coeffs {
    pub kx: f64,
    pub kz: f64,
    pub hc: f64,
    pub dkx: f64,
    pub dkz: f64,
    pub dhc: f64,
    /// Couette shear per unit η₀U on the journal: (φf − φfs)·g(U/h)/h, 1/m (paper eq. 24).
    pub shear: f64,
    /// Pressure-flow shear factor φfp.
    pub phi_fp: f64,
    /// Expected gap h_T/c (the film's oil content per area, over c).
    pub ht: f64,
    /// d(h_T/c)/dh = φc/c, 1/m.
    pub dht: f64,
}

/// Definition of the coefficients at nominal gap h (the "exact" model).
#[derive(Clone, Debug)]
struct Exact {
    surface: SurfaceModel,
    c: f64,
    sigma: f64,
    h_floor: f64,
    ht_floor: f64,
    u_surf: f64,
    viscosity: FilmViscosity,
}

impl Exact {
    /// [kx, kz, hc, shear, φfp, h_T/c] at h. Below h = 0.5σ the Patir–Cheng fits are frozen (their validity
    /// limit), and the shear-flow correction is scaled with the expected gap so that the
    /// Couette gap h_T + σφs stays positive (at H = 0.5 it is ≥ 0.08σ for any roughness split).
    fn at(&self, h: f64) -> [f64; NF] {
        let he = h.max(self.h_floor);
        let ff = self.surface.flow(he);
        let g = if self.u_surf > 0.0 && he > 0.0 {
            self.viscosity.shear_factor(self.u_surf / he)
        } else {
            1.0
        };
        let h3 = (he / self.c).powi(3) / g;
        let ht = self.surface.expected_gap_m(h);
        let scale = if ht < self.ht_floor {
            ht / self.ht_floor
        } else {
            1.0
        };
        let sh = self.surface.shear(he);
        [
            ff.phi_x * h3,
            ff.phi_z * h3,
            (ht + self.sigma * ff.phi_s * scale) / self.c,
            sh.couette_journal() * g / he,
            sh.phi_fp,
            ht / self.c,
        ]
    }
}

/// Tabulated (or closed-form) coefficients of one film.
#[derive(Clone, Debug)]
pub(crate) struct CoefficientTable {
    exact: Exact,
    closed_form: bool,
    h0: f64,
    /// 1/dh of the fine intervals (the lookup multiplies: three divisions per lookup were a
    /// tenth of a geometry update).
    inv_dh: f64,
    /// Intervals of spacing dh from `h0` up to `h_split`; above, spacing dh_c (1/dh_c:
    /// `inv_dh_c`).
    n_fine: usize,
    h_split: f64,
    inv_dh_c: f64,
    /// Intervals above `h_split`, as a float (the lookup's range check).
    n_coarse: f64,
    /// The interpolation data by interval, grouped by what each lookup needs.
    intervals: Intervals,
}

/// One function on one interval [hᵢ, hᵢ₊₁] of the table: [vᵢ, v'ᵢ⁺, vᵢ₊₁, v'ᵢ₊₁⁻], the four
/// numbers its cubic Hermite interpolation reads (value and right derivative at the left node,
/// value and left derivative at the right one). One-sided derivatives keep the interpolant
/// exact on either side of the kink at h = 0.5σ, which is a node.
#[derive(Clone, Copy, Debug, Default)]
#[repr(C, align(32))]
struct One([f64; 4]);

/// Two functions on one interval, [`One`] after [`One`], on one cache line.
#[derive(Clone, Copy, Debug, Default)]
#[repr(C, align(64))]
struct Two([f64; 8]);

/// The table by interval, the functions grouped by the lookups of a geometry update so that
/// each reads one cache line: a cell's expected gap; a θ-face's kx and Couette gap; a z-face's
/// kz; and the outputs' shear terms. (Stored by node, a lookup touched four or five lines of a
/// table of ~1 MB per film, and the tilted films' lookups, scattered along the table, were a
/// fifth of a coupled run.)
#[derive(Clone, Debug, Default)]
struct Intervals {
    ht: Vec<One>,
    kz: Vec<One>,
    kx_hc: Vec<Two>,
    shear_fp: Vec<Two>,
}

/// Where h lies in its interval: t ∈ [0, 1) and 1/Δh of the interval.
#[derive(Clone, Copy)]
struct Basis {
    t: f64,
    inv_dh: f64,
}

impl Basis {
    /// Value and derivative (per metre) of one function from its interval's polynomial
    /// coefficients [a₀, a₁, a₂, a₃] in t, by Horner's rule: 6 multiplications and 5
    /// additions, where the Hermite basis in the nodal values took 20 and 17 (the table was
    /// a tenth of a coupled run's instructions, BENCHMARKS.md, session 26).
    #[inline(always)]
    fn apply(&self, r: &[f64]) -> (f64, f64) {
        let t = self.t;
        (
            ((r[3] * t + r[2]) * t + r[1]) * t + r[0],
            ((3.0 * r[3] * t + 2.0 * r[2]) * t + r[1]) * self.inv_dh,
        )
    }
}

/// The tables in use, by their inputs written out (Debug prints every f64 in its shortest
/// exact form, so equal keys are equal inputs): films with the same surfaces, clearance,
/// surface speed and viscosity share one table.
type TableCache = Mutex<HashMap<String, Weak<CoefficientTable>>>;

impl CoefficientTable {
    /// [`Self::new`], shared with every film alive that has the same inputs (the table is a
    /// function of them alone, so a shared one is the same to the bit). Why: the main job's
    /// seven bearings of one condition built seven equal tables of ~230 KB, whose lookups
    /// then missed the cores' caches (the geometry update was 12 % of the job, a quarter of
    /// it in the lookups' loads; BENCHMARKS.md session 30).
    pub fn shared(
        surface: SurfaceModel,
        c: f64,
        u_surf: f64,
        viscosity: FilmViscosity,
    ) -> Arc<Self> {
        static TABLES: OnceLock<TableCache> = OnceLock::new();
        let tables = TABLES.get_or_init(|| Mutex::new(HashMap::new()));
        let key = format!("{surface:?}|{c:?}|{u_surf:?}|{viscosity:?}");
        // (A poisoned lock only means another thread panicked while holding it: the map of
        // weak references is still valid.)
        let lock = || tables.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(t) = lock().get(&key).and_then(Weak::upgrade) {
            return t;
        }
        // Built outside the lock: another thread may build the same one meanwhile, and
        // either copy is the same table.
        let built = Arc::new(Self::new(surface, c, u_surf, viscosity));
        let mut map = lock();
        map.retain(|_, t| t.strong_count() > 0);
        match map.get(&key).and_then(Weak::upgrade) {
            Some(t) => t,
            None => {
                map.insert(key, Arc::downgrade(&built));
                built
            }
        }
    }

    /// Builds the table for clearance `c` over gaps from −6σ to 3c (beyond, the exact model
    /// is evaluated directly).
    pub fn new(surface: SurfaceModel, c: f64, u_surf: f64, viscosity: FilmViscosity) -> Self {
        let sigma = surface.sigma_m();
        let h_floor = 0.5 * sigma;
        let ht_floor = if sigma > 0.0 {
            surface.expected_gap_m(h_floor)
        } else {
            0.0
        };
        let closed_form = sigma == 0.0 && viscosity.cross.is_none();
        let exact = Exact {
            surface,
            c,
            sigma,
            h_floor,
            ht_floor,
            u_surf,
            viscosity,
        };
        if closed_form {
            return Self {
                exact,
                closed_form,
                h0: 0.0,
                inv_dh: 1.0,
                n_fine: 0,
                h_split: 0.0,
                inv_dh_c: 1.0,
                n_coarse: 0.0,
                intervals: Intervals::default(),
            };
        }
        // Spacing: c/2000 and at most σ/20, so that the quartic interpolation error of the
        // roughness factors (which vary on the scale σ) stays below ~1e-7 relative.
        let mut dh = c / 2000.0;
        if sigma > 0.0 {
            dh = dh.min(sigma / 20.0).max(c / 20_000.0);
        }
        let below = (6.0 * sigma / dh).ceil();
        // A smooth shear-thinning film starts a little above h = 0 (the shear term is 1/h).
        let h0 = if sigma > 0.0 {
            h_floor - (below + (0.5 * sigma / dh).ceil()) * dh
        } else {
            1e-3 * c
        };
        // Above h_split the roughness terms have decayed (24σ above the floor: Patir–Cheng's
        // exponential factors to < 1e-5, the power-law ones' fourth derivatives to ~1e-6)
        // and what is left varies on the scale of h itself (h³, the Cross factor of U/h): a
        // spacing 8× coarser, and at least c/250 (at h ≥ 0.15c a step of ≤ 3 % of h), keeps
        // the interpolation within 3e-8 there (unit test; the fine part's target is 1e-7),
        // with a table a fifth the size (a lookup then stays in the core's cache).
        let n_fine = (((h_floor + 24.0 * sigma).max(0.15 * c) - h0) / dh).ceil() as usize;
        let h_split = h0 + n_fine as f64 * dh;
        let dh_c = (8.0 * dh).max(c / 250.0);
        let n_coarse = ((3.0 * c - h_split) / dh_c).ceil() as usize + 2;
        let eps = 1e-3 * dh;
        let node_h = |i: usize| {
            if i <= n_fine {
                h0 + i as f64 * dh
            } else {
                h_split + (i - n_fine) as f64 * dh_c
            }
        };
        let nodes: Vec<[f64; 3 * NF]> = (0..=n_fine + n_coarse)
            .map(|i| {
                let h = node_h(i);
                let v = exact.at(h);
                let (p1, p2) = (exact.at(h + eps), exact.at(h + 2.0 * eps));
                let (m1, m2) = (exact.at(h - eps), exact.at(h - 2.0 * eps));
                // Second-order one-sided differences.
                let mut node = [0.0; 3 * NF];
                for k in 0..NF {
                    node[k] = v[k];
                    node[NF + k] = (-3.0 * v[k] + 4.0 * p1[k] - p2[k]) / (2.0 * eps);
                    node[2 * NF + k] = (3.0 * v[k] - 4.0 * m1[k] + m2[k]) / (2.0 * eps);
                }
                node
            })
            .collect();
        let mut intervals = Intervals::default();
        for (i, (a, b)) in nodes.iter().zip(nodes.iter().skip(1)).enumerate() {
            let step = if i < n_fine { dh } else { dh_c };
            // The cubic Hermite interpolant of value and one-sided derivative at both nodes,
            // as a polynomial in t = (h − hᵢ)/Δh.
            let one = |k: usize| {
                let (v0, m0, v1, m1) = (a[k], a[k + NF] * step, b[k], b[k + 2 * NF] * step);
                [
                    v0,
                    m0,
                    3.0 * (v1 - v0) - 2.0 * m0 - m1,
                    2.0 * (v0 - v1) + m0 + m1,
                ]
            };
            let two = |k: usize, l: usize| {
                let (x, y) = (one(k), one(l));
                [x[0], x[1], x[2], x[3], y[0], y[1], y[2], y[3]]
            };
            intervals.kx_hc.push(Two(two(0, 2)));
            intervals.kz.push(One(one(1)));
            intervals.shear_fp.push(Two(two(3, 4)));
            intervals.ht.push(One(one(5)));
        }
        Self {
            exact,
            closed_form,
            h0,
            inv_dh: 1.0 / dh,
            n_fine,
            h_split,
            inv_dh_c: 1.0 / dh_c,
            n_coarse: (intervals.ht.len() - n_fine) as f64,
            intervals,
        }
    }

    /// Coefficients and derivatives at nominal gap h (m). Always inlined: each call site
    /// uses a few of the fields, and the interpolation of the others is then dropped.
    #[inline(always)]
    pub fn eval(&self, h: f64) -> Coeffs {
        self.lookup(h, |c| c, |i, bs| self.interpolate_all(i, bs))
    }

    /// Every coefficient from interval `i`'s table.
    #[inline(always)]
    fn interpolate_all(&self, i: usize, bs: Basis) -> Coeffs {
        let iv = &self.intervals;
        let (kx, dkx) = bs.apply(&iv.kx_hc[i].0[..4]);
        let (hc, dhc) = bs.apply(&iv.kx_hc[i].0[4..]);
        let (kz, dkz) = bs.apply(&iv.kz[i].0);
        let (shear, _) = bs.apply(&iv.shear_fp[i].0[..4]);
        let (phi_fp, _) = bs.apply(&iv.shear_fp[i].0[4..]);
        let (ht, dht) = bs.apply(&iv.ht[i].0);
        Coeffs {
            kx,
            kz,
            hc,
            dkx,
            dkz,
            dhc,
            shear,
            phi_fp,
            ht,
            dht,
        }
    }

    /// Expected gap h_T/c and its derivative at h (a cell's storage): [`Self::eval`]'s `ht`,
    /// `dht`, reading one cache line.
    #[inline(always)]
    pub fn expected_gap(&self, h: f64) -> (f64, f64) {
        self.lookup(
            h,
            |c| (c.ht, c.dht),
            |i, bs| bs.apply(&self.intervals.ht[i].0),
        )
    }

    /// Circumferential conductance and Couette gap with their derivatives at h (a θ-face):
    /// [`Self::eval`]'s `(kx, dkx, hc, dhc)`, reading one cache line.
    #[inline(always)]
    pub fn theta_face(&self, h: f64) -> (f64, f64, f64, f64) {
        self.lookup(
            h,
            |c| (c.kx, c.dkx, c.hc, c.dhc),
            |i, bs| {
                let r = &self.intervals.kx_hc[i].0;
                let (kx, dkx) = bs.apply(&r[..4]);
                let (hc, dhc) = bs.apply(&r[4..]);
                (kx, dkx, hc, dhc)
            },
        )
    }

    /// Axial conductance and its derivative at h (a z-face): [`Self::eval`]'s `kz`, `dkz`.
    #[inline(always)]
    pub fn axial_face(&self, h: f64) -> (f64, f64) {
        self.lookup(
            h,
            |c| (c.kz, c.dkz),
            |i, bs| bs.apply(&self.intervals.kz[i].0),
        )
    }

    /// Part of the coefficients at h: `pick` of the closed forms (smooth Newtonian film) or of
    /// the exact model outside the table, else `interpolate` on h's interval.
    #[inline(always)]
    fn lookup<R>(
        &self,
        h: f64,
        pick: impl Fn(Coeffs) -> R,
        interpolate: impl Fn(usize, Basis) -> R,
    ) -> R {
        if self.closed_form {
            return pick(self.closed(h));
        }
        match self.locate(h) {
            Some((i, bs)) => interpolate(i, bs),
            None => pick(self.direct(h)),
        }
    }

    /// The interval of h and where h lies in it; `None` outside the table.
    #[inline(always)]
    fn locate(&self, h: f64) -> Option<(usize, Basis)> {
        let (mut i, mut t, mut inv_dh) = (0, 0.0, self.inv_dh);
        let mut fine = false;
        if h < self.h_split {
            let x = (h - self.h0) * inv_dh;
            // (h < h_split: not NaN.) x ≥ 0 past this, so truncation is the floor (and
            // cheaper than the libm call).
            if x < 0.0 {
                return None;
            }
            // SAFETY: 0 ≤ x < n_fine + 1 here (h < h_split), finite and in range of usize.
            i = unsafe { x.to_int_unchecked::<usize>() };
            t = x - i as f64;
            // (Round-off may put h just below h_split at x = n_fine: the coarse part's start.)
            fine = i < self.n_fine;
        }
        if !fine {
            let x = (h - self.h_split) * self.inv_dh_c;
            // Round-off below h_split (NaN stays NaN and falls out below).
            let x = if x < 0.0 { 0.0 } else { x };
            if x.is_nan() || x >= self.n_coarse {
                return None;
            }
            // SAFETY: 0 ≤ x < n_coarse here, finite and in range of usize.
            let j = unsafe { x.to_int_unchecked::<usize>() };
            (i, t, inv_dh) = (self.n_fine + j, x - j as f64, self.inv_dh_c);
        }
        Some((i, Basis { t, inv_dh }))
    }

    /// The smooth Newtonian film's closed forms (H³ and H).
    #[inline(always)]
    fn closed(&self, h: f64) -> Coeffs {
        let c = self.exact.c;
        let hh = h / c;
        let h2 = hh * hh;
        Coeffs {
            kx: h2 * hh,
            kz: h2 * hh,
            hc: hh,
            dkx: 3.0 * h2 / c,
            dkz: 3.0 * h2 / c,
            dhc: 1.0 / c,
            shear: 1.0 / h,
            phi_fp: 1.0,
            ht: hh,
            dht: 1.0 / c,
        }
    }

    /// Outside the table: the exact model with central-difference derivatives.
    #[inline(never)]
    fn direct(&self, h: f64) -> Coeffs {
        let eps = 1e-6 * self.exact.c;
        let v = self.exact.at(h);
        let p = self.exact.at(h + eps);
        let m = self.exact.at(h - eps);
        let d = |k: usize| (p[k] - m[k]) / (2.0 * eps);
        Coeffs {
            kx: v[0],
            kz: v[1],
            hc: v[2],
            dkx: d(0),
            dkz: d(1),
            dhc: d(2),
            shear: v[3],
            phi_fp: v[4],
            ht: v[5],
            dht: d(5),
        }
    }
}

/// Number of tabulated functions of h.
const NF: usize = 6;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::oil::Cross;
    use crate::surface::Roughness;

    /// Films with the same inputs share one table while one of them is alive; any other input
    /// (here the clearance by one ulp, or the viscosity) gets its own, and so does a film
    /// built after the last one sharing it was dropped.
    #[test]
    fn equal_inputs_share_one_table_and_others_do_not() {
        let surf = SurfaceModel::new(&Roughness {
            rq_journal_m: 0.21e-6,
            rq_shell_m: 0.47e-6,
            gamma: 1.0,
        })
        .unwrap();
        let visc = FilmViscosity {
            eta0_pas: 0.0071,
            alpha_per_pa: 0.0,
            cross: None,
            barus_limit_pa: crate::oil::DEFAULT_BARUS_LIMIT_PA,
        };
        let c = 55e-6;
        let a = CoefficientTable::shared(surf.clone(), c, 11.0, visc);
        let b = CoefficientTable::shared(surf.clone(), c, 11.0, visc);
        assert!(Arc::ptr_eq(&a, &b));
        let near =
            CoefficientTable::shared(surf.clone(), f64::from_bits(c.to_bits() + 1), 11.0, visc);
        assert!(!Arc::ptr_eq(&a, &near));
        let thicker = FilmViscosity {
            eta0_pas: 0.0072,
            ..visc
        };
        assert!(!Arc::ptr_eq(
            &a,
            &CoefficientTable::shared(surf.clone(), c, 11.0, thicker)
        ));
        // The shared table is the one built alone, to the bit.
        let alone = CoefficientTable::new(surf.clone(), c, 11.0, visc);
        for i in 0..200 {
            let h = 0.3e-6 + i as f64 * 0.7e-6;
            let (x, y) = (a.eval(h), alone.eval(h));
            assert_eq!(
                (x.kx.to_bits(), x.ht.to_bits()),
                (y.kx.to_bits(), y.ht.to_bits())
            );
        }
        let weak = Arc::downgrade(&a);
        drop((a, b));
        assert!(weak.upgrade().is_none());
    }

    #[test]
    fn table_reproduces_the_exact_model() {
        // Interpolation error must stay well below the solver's force tolerance (1e-7): check
        // 1e-6 relative (plus a tiny absolute floor for the near-zero contact values).
        let surf = SurfaceModel::new(&Roughness {
            rq_journal_m: 0.2e-6,
            rq_shell_m: 0.5e-6,
            gamma: 1.0,
        })
        .unwrap();
        let visc = FilmViscosity {
            eta0_pas: 0.007,
            alpha_per_pa: 1.2e-8,
            cross: Some(Cross {
                r: 0.89,
                k_s: 1e-6,
                m: 0.9,
            }),
            barus_limit_pa: crate::oil::DEFAULT_BARUS_LIMIT_PA,
        };
        let c = 55e-6;
        let t = CoefficientTable::new(surf, c, 11.0, visc);
        for i in 0..5000 {
            let h = -2e-6 + i as f64 * (2.5 * c) / 5000.0 + 1.234e-9;
            let e = t.exact.at(h);
            let v = t.eval(h);
            let got = [
                (v.kx, e[0]),
                (v.kz, e[1]),
                (v.hc, e[2]),
                (v.shear, e[3]),
                (v.phi_fp, e[4]),
            ];
            for (k, (a, b)) in got.iter().enumerate() {
                assert!(
                    (a - b).abs() <= 1e-6 * b.abs() + 1e-12,
                    "h {h}: coefficient {k} {a} vs {b}"
                );
            }
            // Derivative consistent with the interpolant (finite difference of eval).
            let d = 1e-4 / t.inv_dh;
            let fd = (t.eval(h + d).hc - t.eval(h - d).hc) / (2.0 * d);
            assert!(
                (fd - v.dhc).abs() <= 1e-5 * v.dhc.abs() + 1e-3,
                "h {h}: dhc {} vs {fd}",
                v.dhc
            );
        }
    }

    #[test]
    fn the_coarse_part_of_the_table_interpolates_within_1e_minus_7() {
        // Above h_split the spacing is 8× coarser (at least c/250): the interpolant must stay
        // within the fine part's target, 1e-7 relative, of the exact model there (measured:
        // 4e-9 to 3e-8, the smoothest pair and the smooth shear-thinning film worst), for
        // rough surfaces with γ below, at and above 1, a very smooth pair and a shear-thinning
        // oil (the Cross factor varies on the scale of h).
        let cross = Some(Cross {
            r: 0.89,
            k_s: 1e-6,
            m: 0.9,
        });
        let cases = [
            (0.2e-6, 0.5e-6, 1.0, cross),
            (0.35e-6, 0.35e-6, 1.0 / 6.0, None),
            (0.35e-6, 0.35e-6, 6.0, None),
            (0.05e-6, 0.05e-6, 1.0, None),
            (0.0, 0.0, 1.0, cross),
        ];
        for (rj, rs, gamma, cross) in cases {
            let surf = SurfaceModel::new(&Roughness {
                rq_journal_m: rj,
                rq_shell_m: rs,
                gamma,
            })
            .unwrap();
            let visc = FilmViscosity {
                eta0_pas: 0.007,
                alpha_per_pa: 1.2e-8,
                cross,
                barus_limit_pa: crate::oil::DEFAULT_BARUS_LIMIT_PA,
            };
            let c = 55e-6;
            let t = CoefficientTable::new(surf, c, 11.0, visc);
            let mut worst: f64 = 0.0;
            for i in 0..20_000 {
                let h = t.h_split + (3.0 * c - t.h_split) * (i as f64 + 0.37) / 20_000.0;
                let e = t.exact.at(h);
                let v = t.eval(h);
                for (a, b) in [
                    (v.kx, e[0]),
                    (v.kz, e[1]),
                    (v.hc, e[2]),
                    (v.shear, e[3]),
                    (v.phi_fp, e[4]),
                    (v.ht, e[5]),
                ] {
                    worst = worst.max((a - b).abs() / b.abs());
                }
            }
            eprintln!("rq {rj:e}/{rs:e}, γ {gamma}: worst {worst:e}");
            assert!(worst <= 1e-7, "rq {rj:e}/{rs:e}, γ {gamma}: {worst:e}");
        }
    }
}
