//! LU of the film Jacobian that uses its structure.
//!
//! Cells are numbered axial-fastest (`c = j·n_axial + k`, [`super::FilmPattern`]), so the
//! 5-point matrix is a band of half-width `n_axial` (the θ-neighbours), closed into a ring by
//! the periodic wrap between the first and the last column of cells. The last column of cells
//! is kept as a dense border ("arrow" form): an LU of the band without pivoting, the Schur
//! complement on the border, and a dense LU with partial pivoting of that (nalgebra). It costs
//! about 4·n_axial²·cells multiply-adds, all in contiguous loops of length n_axial, where faer's
//! general sparse LU (COLAMD ordering, supernodal) spends most of its time in bookkeeping on
//! this small, narrow matrix (BENCHMARKS.md, session 15). The band is never held whole: the
//! elimination loads each column when it first reaches it into a window of a few spans of
//! n_axial + 1 columns, and only the factors are stored (BENCHMARKS.md, session 20: seven
//! 24 × 240 films on two busy cores ran 9 % faster than with the whole 2.2 MB band each).
//!
//! No pivoting in the band: the generalised Jacobian of the film is column diagonally
//! dominant (pressurised columns: Poiseuille conductances that sum to the diagonal, plus the
//! edge conductance; cavitated columns: the upwind Couette transport and the storage term;
//! feed cells: identity rows), and Gaussian elimination without pivoting is stable on such
//! matrices. An elastic shell perturbs the diagonal; a pivot below [`PIVOT_FLOOR`] of its
//! column's largest entry refuses the factorization, and the caller then uses faer's
//! partial-pivoting LU.
//!
//! This module knows the pattern only (sizes and the CSC slots), not the physics.

use super::pattern::{FilmPattern, JM, JP, KM, KP, NONE, SELF};
use faer::dyn_stack::{MemStack, StackReq};
use faer::matrix_free::{LinOp, Precond};
use faer::{MatMut, MatRef, Par};
use nalgebra::{DMatrix, DVectorViewMut};

/// The slot of the opposite neighbour: entry (c, r) of a neighbour r = neighbours[c][d] is
/// slot `OPPOSITE[d]` of column r.
const OPPOSITE: [usize; 5] = [SELF, JP, JM, KP, KM];

/// Smallest accepted pivot, relative to the largest entry of its column in the matrix.
pub const PIVOT_FLOOR: f64 = 1e-12;

/// Why a band factorization was refused.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BandRefusal {
    /// The pattern is not a ring of at least three columns of cells.
    Shape,
    /// A pivot (cell index) fell below `PIVOT_FLOOR` (1e-12) of its column.
    SmallPivot(usize),
    /// The border's Schur complement is singular.
    SingularBorder,
}

/// The factors (see the module docs). Entry (i, col) of the band part is stored at
/// `band[col·w + i + nz − col]`, `w = 2·nz + 1` (column-major: each column's rows
/// col−nz..=col+nz contiguous, as LAPACK's band storage).
#[derive(Debug, Clone, Default)]
pub struct BandLu {
    /// Half-bandwidth and border size: cells per column of cells.
    nz: usize,
    /// Unknowns in the band part (all but the border column of cells).
    m: usize,
    /// The ring is cut before column of cells B + 1: cell c is unknown (c − shift) mod n, so
    /// that B is the border.
    shift: usize,
    /// First band column with an entry in a border row (the border rows fill from there).
    bottom_first: usize,
    /// First band row with an entry in a border column (the border columns fill from there;
    /// `m` when the border is a column of feed cells, which nothing depends on).
    right_first: usize,
    /// The band columns the elimination is working on (stored as above, column c at
    /// (c − base)·w for a base that moves on as the elimination does, WINDOW_SPANS·(nz + 1)
    /// columns). A column is loaded from the matrix just before the elimination first reaches
    /// it and left once its factors are copied out, so the band is never held whole: on
    /// 24 × 240 it would be 2.2 MB, which with seven bearings and two cores busy leaves the
    /// caches for memory on every pass.
    window: Vec<f64>,
    /// The same for the rows of the upper factor's border (band rows × border columns,
    /// row-major, row r at (r − base)·nz).
    right_window: Vec<f64>,
    /// The matrix entries of the ring's ends, whose neighbours wrap: the first and last `nz`
    /// band columns (`window` layout) and the same band rows of the border columns
    /// (`right_window` layout), placed once per factorization and loaded from here.
    edge_band: Vec<f64>,
    edge_right: Vec<f64>,
    /// Tests: eliminate with the general kernel (sizes unknown at compile time, one pivot at
    /// a time) instead of the sized ones.
    #[cfg(test)]
    general_kernel: bool,
    /// Tests: no trivial runs ([`trivial_run`]): every pivot by the general path.
    #[cfg(test)]
    no_runs: bool,
    /// Border rows × band columns (nz × m, row-major): the lower factor's border.
    bottom: Vec<f64>,
    /// Reciprocal pivots of the band part.
    inv_pivot: Vec<f64>,
    /// Largest entry per column of the matrix (pivot check).
    col_max: Vec<f64>,
    /// Per band column, the first row that may hold a non-zero: the column's own entries
    /// above the diagonal (the elimination fills only below a row that holds one). Where it
    /// is the diagonal, U's column is zero above it, and the back substitution skips it.
    top: Vec<usize>,
    /// Border Schur complement, assembled dense (nz × nz, row-major), then factored.
    corner: Vec<f64>,
    corner_lu: Option<nalgebra::linalg::LU<f64, nalgebra::Dyn, nalgebra::Dyn>>,
    /// Copies of the factors laid out for column-oriented substitution (contiguous axpys):
    /// `lower_t[i·nz + d]` = L(i+1+d, i), `upper_t[i·nz + e]` = U(i−nz+e, i) (m × nz), and
    /// `right_t[b·m + i]` = `right[i·nz + b]` (nz × m).
    lower_t: Vec<f64>,
    upper_t: Vec<f64>,
    right_t: Vec<f64>,
}

impl BandLu {
    /// Number of unknowns of the current factors.
    pub fn dim(&self) -> usize {
        self.m + self.nz
    }

    /// Factors the matrix with `pattern`'s structure and CSC `values` (in the order of
    /// [`FilmPattern::symbolic`]).
    pub fn factorize(&mut self, pattern: &FilmPattern, values: &[f64]) -> Result<(), BandRefusal> {
        let (nz, nc) = (pattern.grid.n_axial, pattern.grid.n_circ);
        self.corner_lu = None;
        if nc < 3 || nz == 0 {
            return Err(BandRefusal::Shape);
        }
        let n = nz * nc;
        let m = n - nz;
        let w = 2 * nz + 1;
        self.nz = nz;
        self.m = m;
        let reset = |v: &mut Vec<f64>, len: usize| {
            v.clear();
            v.resize(len, 0.0);
        };
        // Where to cut the ring: before a column of cells on whose unknowns the column
        // upstream of it does not depend (fully cavitated: there the θ-flux is the upwind
        // Couette term alone), so the border rows couple to the band's last block only and do
        // not fill; the border columns always do (their Couette flux feeds the next block).
        // Without such a column: the natural cut, with both borders filling (twice the work).
        // Better still, a column of cells that is coupled to nothing (a feed groove over the
        // whole width: identity rows, and the neighbours' rows hold no entries in its columns):
        // as the border it leaves a pure band, and the elimination no longer carries the
        // border columns (half its work).
        let isolated = |b: usize| {
            (b * nz..(b + 1) * nz).all(|c0| {
                (1..5).all(|d| {
                    let r0 = pattern.neighbours[c0][d];
                    r0 == NONE
                        || (values[pattern.slots[c0][d]] == 0.0
                            && values[pattern.slots[r0][OPPOSITE[d]]] == 0.0)
                })
            })
        };
        let cut = (0..nc).find(|&b| isolated(b)).or_else(|| {
            (0..nc).find(|&b| {
                let next = (b + 1) % nc;
                (0..nz).all(|k| values[pattern.slots[next * nz + k][JM]] == 0.0)
            })
        });
        let shift = ((cut.unwrap_or(nc - 1) + 1) % nc) * nz;
        self.shift = shift;
        // Border rows are read from this column on; with a cut they are zero before it.
        let bottom_from = if cut.is_some() { m - nz } else { 0 };
        self.bottom.resize(nz * m, 0.0);
        for a in 0..nz {
            self.bottom[a * m + bottom_from..(a + 1) * m].fill(0.0);
        }
        reset(&mut self.corner, nz * nz);
        // Every pivot writes its inverse, and every interior column its largest entry when
        // it is loaded: only the ring's ends, which the loop below accumulates, start at zero.
        self.inv_pivot.resize(m, 0.0);
        self.col_max.resize(n, 0.0);
        self.col_max[..nz].fill(0.0);
        self.col_max[m - nz..].fill(0.0);
        self.top.resize(n, 0);
        reset(&mut self.edge_band, 2 * nz * w);
        reset(&mut self.edge_right, 2 * nz * nz);
        // (Every slot is written when its column is loaded.)
        self.window.resize(WINDOW_SPANS * (nz + 1) * w, 0.0);
        self.right_window.resize(WINDOW_SPANS * (nz + 1) * nz, 0.0);
        // Every entry of these that a substitution reads is written by the elimination.
        for v in [&mut self.lower_t, &mut self.upper_t, &mut self.right_t] {
            v.resize(m * nz, 0.0);
        }
        let mut bottom_first = m;
        let mut right_first = m;
        // The ring's ends (band columns within nz of either end, and the border columns):
        // their neighbours wrap. The interior columns come straight from the pattern when the
        // elimination loads them ([`load_column`]).
        for c in (0..nz).chain(m - nz..n) {
            let c0 = if c + shift >= n {
                c + shift - n
            } else {
                c + shift
            };
            // (c0 − shift) mod n without a division per entry.
            let wrap = |i: usize| if i >= shift { i - shift } else { i + n - shift };
            for d in 0..5 {
                let r0 = pattern.neighbours[c0][d];
                if r0 == NONE {
                    continue;
                }
                let r = wrap(r0);
                let v = values[pattern.slots[c0][d]];
                self.col_max[c] = self.col_max[c].max(v.abs());
                match (r < m, c < m) {
                    (true, true) => self.edge_band[edge_index(c, nz, m) * w + r + nz - c] = v,
                    (true, false) => {
                        self.edge_right[edge_index(r, nz, m) * nz + c - m] = v;
                        if v != 0.0 {
                            right_first = right_first.min(r);
                        }
                    }
                    // (Zero by the choice of the cut where c < bottom_from.)
                    (false, true) if c >= bottom_from => {
                        self.bottom[(r - m) * m + c] = v;
                        if v != 0.0 {
                            bottom_first = bottom_first.min(c);
                        }
                    }
                    (false, true) => debug_assert_eq!(v, 0.0),
                    (false, false) => self.corner[(r - m) * nz + c - m] = v,
                }
            }
        }
        self.bottom_first = bottom_first;
        self.right_first = right_first;
        // (Tests compare the sized kernels with the general one.)
        #[cfg(test)]
        let general = self.general_kernel;
        #[cfg(not(test))]
        let general = false;
        let parts = Parts {
            nz,
            m,
            bottom_first,
            right_first,
            lower_t: &mut self.lower_t,
            upper_t: &mut self.upper_t,
            right_t: &mut self.right_t,
            window: &mut self.window,
            right_window: &mut self.right_window,
            source: Source {
                pattern,
                values,
                shift,
                edge_band: &self.edge_band,
                edge_right: &self.edge_right,
                #[cfg(test)]
                no_runs: self.no_runs,
            },
            bottom: &mut self.bottom,
            inv_pivot: &mut self.inv_pivot,
            col_max: &mut self.col_max,
            top: &mut self.top,
            corner: &mut self.corner,
        };
        #[cfg(target_arch = "x86_64")]
        let eliminated = if general {
            eliminate::<0>(parts)
        } else if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2 (checked just above).
            unsafe { eliminate_avx2(parts) }
        } else {
            eliminate_sized(parts)
        };
        #[cfg(not(target_arch = "x86_64"))]
        let eliminated = if general {
            eliminate::<0>(parts)
        } else {
            eliminate_sized(parts)
        };
        // Name the cell in the caller's numbering.
        eliminated.map_err(|e| match e {
            BandRefusal::SmallPivot(i) => BandRefusal::SmallPivot((i + shift) % n),
            e => e,
        })?;
        let lu = DMatrix::from_row_slice(nz, nz, &self.corner).lu();
        if !lu.is_invertible() {
            return Err(BandRefusal::SingularBorder);
        }
        self.corner_lu = Some(lu);
        Ok(())
    }

    /// Whether band column c is an upwind column of a cavitated region, loaded from the matrix
    /// with no entry above its diagonal (`top` there) and so no fill below it: its multipliers
    /// are the axial neighbour's (first) and the θ-neighbour's downstream (last) alone, and
    /// [`BandLu::factorize`] stores only those two.
    #[inline(always)]
    fn upwind(&self, c: usize) -> bool {
        is_upwind(&self.top, c, self.nz)
    }

    /// Solves A·x = b in place for one right-hand side of length [`BandLu::dim`].
    pub fn solve_in_place(&self, b: &mut [f64]) {
        self.solve_many(b, 1);
    }

    /// Solves A·X = B in place for `k` right-hand sides stored column after column in `b`
    /// (length k·[`BandLu::dim`]). One pass over the factors serves every column (the factors
    /// of a full 12 × 120 grid outgrow the L2 cache); each column's arithmetic is exactly
    /// that of a solve of its own.
    pub fn solve_many(&self, b: &mut [f64], k: usize) {
        let n = self.dim();
        let b = &mut b[..n * k];
        // The ring cut at `shift`: into the factors' numbering and back (through a copy of the
        // shorter part: `rotate_left` took a percent of a cycle's time).
        let mut spill = Vec::new();
        for col in b.chunks_exact_mut(n) {
            rotate_by_copy(col, self.shift, &mut spill);
        }
        #[cfg(test)]
        let general = self.general_kernel;
        #[cfg(not(test))]
        let general = false;
        #[cfg(target_arch = "x86_64")]
        let done = if general {
            self.substitute::<0>(b, k);
            true
        } else if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2 (checked just above).
            unsafe { self.substitute_avx2(b, k) };
            true
        } else {
            false
        };
        #[cfg(not(target_arch = "x86_64"))]
        let done = if general {
            self.substitute::<0>(b, k);
            true
        } else {
            false
        };
        if !done {
            self.substitute_sized(b, k);
        }
        for col in b.chunks_exact_mut(n) {
            rotate_by_copy(col, n - self.shift, &mut spill);
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn substitute_avx2(&self, b: &mut [f64], k: usize) {
        self.substitute_sized(b, k)
    }

    /// [`Self::substitute`] with n_axial fixed at compile time where the grids have it (as
    /// [`eliminate_sized`]).
    #[inline(always)]
    fn substitute_sized(&self, b: &mut [f64], k: usize) {
        match self.nz {
            4 => self.substitute::<4>(b, k),
            6 => self.substitute::<6>(b, k),
            8 => self.substitute::<8>(b, k),
            12 => self.substitute::<12>(b, k),
            16 => self.substitute::<16>(b, k),
            24 => self.substitute::<24>(b, k),
            32 => self.substitute::<32>(b, k),
            _ => self.substitute::<0>(b, k),
        }
    }

    #[inline(always)]
    fn substitute<const N: usize>(&self, b: &mut [f64], k: usize) {
        let (nz, m) = (self.nz, self.m);
        let n = m + nz;
        let Some(corner) = &self.corner_lu else {
            return;
        };
        // Forward: unit lower factor by columns, then the border rows. (One right-hand side
        // without the per-column iterator over them: a tenth of a solve.)
        // Pivots below `full` have all N multipliers (N ≠ 0): their axpys on fixed-size
        // arrays ([`axpy_fixed`]), the rest through the general path; the same arithmetic.
        let full = if N != 0 { m.saturating_sub(N) } else { 0 };
        if k == 1 {
            let x = &mut b[..n];
            // Two pivots at a time: x[i + 1..=i + 1 + N] loaded once, pivot i's product
            // subtracted, then pivot i + 1's (each entry's products and sums in the order of
            // one pivot at a time), stored once.
            let pairs = if N != 0 { full / 2 } else { 0 };
            for (p, l) in self.lower_t[..pairs * 2 * N]
                .chunks_exact(2 * N.max(1))
                .enumerate()
            {
                let i = 2 * p;
                let upwind = (self.upwind(i), self.upwind(i + 1));
                forward_pair::<N>(x, i, l.split_at(N), upwind);
            }
            for (i, l) in self.lower_t[..full * N]
                .chunks_exact(N.max(1))
                .enumerate()
                .skip(2 * pairs)
            {
                let xi = x[i];
                if xi != 0.0 {
                    axpy_fixed::<N>(&mut x[i + 1..i + 1 + N], -xi, l);
                }
            }
            for i in full..m {
                let len = nz.min(m - 1 - i);
                let xi = x[i];
                if xi != 0.0 {
                    axpy_n::<N>(
                        &mut x[i + 1..i + 1 + len],
                        -xi,
                        &self.lower_t[i * nz..i * nz + len],
                    );
                }
            }
        } else {
            let pairs = if N != 0 { full / 2 } else { 0 };
            for (p, l) in self.lower_t[..pairs * 2 * N]
                .chunks_exact(2 * N.max(1))
                .enumerate()
            {
                let i = 2 * p;
                let upwind = (self.upwind(i), self.upwind(i + 1));
                for x in b.chunks_exact_mut(n).take(k) {
                    forward_pair::<N>(x, i, l.split_at(N), upwind);
                }
            }
            for (i, l) in self.lower_t[..full * N]
                .chunks_exact(N.max(1))
                .enumerate()
                .skip(2 * pairs)
            {
                for x in b.chunks_exact_mut(n).take(k) {
                    let xi = x[i];
                    if xi != 0.0 {
                        axpy_fixed::<N>(&mut x[i + 1..i + 1 + N], -xi, l);
                    }
                }
            }
            for i in full..m {
                let len = nz.min(m - 1 - i);
                let l = &self.lower_t[i * nz..i * nz + len];
                for x in b.chunks_exact_mut(n).take(k) {
                    let xi = x[i];
                    if xi != 0.0 {
                        axpy_n::<N>(&mut x[i + 1..i + 1 + len], -xi, l);
                    }
                }
            }
        }
        let f = self.bottom_first.min(m);
        for x in b.chunks_exact_mut(n).take(k) {
            for a in 0..nz {
                let s = dot(&self.bottom[a * m + f..(a + 1) * m], &x[f..m]);
                x[m + a] -= s;
            }
            let mut y = DVectorViewMut::from_slice(&mut x[m..], nz);
            corner.solve_mut(&mut y);
        }
        // Back: the border columns first (zero above `right_first`), then the upper factor by
        // columns.
        let rf = self.right_first.min(m);
        for bb in 0..nz {
            let r = &self.right_t[bb * m + rf..(bb + 1) * m];
            for x in b.chunks_exact_mut(n).take(k) {
                let yb = x[m + bb];
                if yb != 0.0 {
                    axpy(&mut x[rf..m], -yb, r);
                }
            }
        }
        // Pivots from `lowest` on have all N entries of U above them (N ≠ 0).
        let lowest = if N != 0 { N.min(m) } else { m };
        if k == 1 {
            let x = &mut b[..n];
            // Two pivots at a time, as in the forward pass: x[i − 1 − N..=i] loaded once,
            // pivot i's product subtracted, x[i − 1] scaled, pivot i − 1's product
            // subtracted, stored once.
            let mut i = m;
            while N != 0 && i >= lowest + 2 {
                i -= 2;
                let u = &self.upper_t[i * N..(i + 2) * N];
                let inv = (self.inv_pivot[i + 1], self.inv_pivot[i]);
                let zero = (self.top[i + 1] == i + 1, self.top[i] == i);
                backward_pair::<N>(x, i + 1, u, inv, zero);
            }
            for i in (lowest..i).rev() {
                let xi = x[i] * self.inv_pivot[i];
                x[i] = xi;
                // (A zero column of U: nothing to subtract.)
                if xi != 0.0 && self.top[i] != i {
                    axpy_fixed::<N>(&mut x[i - N..i], -xi, &self.upper_t[i * N..(i + 1) * N]);
                }
            }
            for i in (0..lowest).rev() {
                let lo = i.saturating_sub(nz);
                let xi = x[i] * self.inv_pivot[i];
                x[i] = xi;
                // (A zero column of U: nothing to subtract.)
                if xi != 0.0 && self.top[i] != i {
                    axpy_n::<N>(
                        &mut x[lo..i],
                        -xi,
                        &self.upper_t[i * nz + lo + nz - i..(i + 1) * nz],
                    );
                }
            }
            return;
        }
        let mut i = m;
        while N != 0 && i >= lowest + 2 {
            i -= 2;
            let u = &self.upper_t[i * N..(i + 2) * N];
            let inv = (self.inv_pivot[i + 1], self.inv_pivot[i]);
            let zero = (self.top[i + 1] == i + 1, self.top[i] == i);
            for x in b.chunks_exact_mut(n).take(k) {
                backward_pair::<N>(x, i + 1, u, inv, zero);
            }
        }
        for i in (lowest..i).rev() {
            let u = &self.upper_t[i * N..(i + 1) * N];
            let inv = self.inv_pivot[i];
            for x in b.chunks_exact_mut(n).take(k) {
                let xi = x[i] * inv;
                x[i] = xi;
                if xi != 0.0 && self.top[i] != i {
                    axpy_fixed::<N>(&mut x[i - N..i], -xi, u);
                }
            }
        }
        for i in (0..lowest).rev() {
            let lo = i.saturating_sub(nz);
            let u = &self.upper_t[i * nz + lo + nz - i..(i + 1) * nz];
            let inv = self.inv_pivot[i];
            for x in b.chunks_exact_mut(n).take(k) {
                let xi = x[i] * inv;
                x[i] = xi;
                if xi != 0.0 && self.top[i] != i {
                    axpy_n::<N>(&mut x[lo..i], -xi, u);
                }
            }
        }
    }

    /// Solves in place for every column of `rhs` (contiguous columns are solved directly,
    /// strided ones through a copy).
    pub fn solve_columns(&self, mut rhs: MatMut<'_, f64>) {
        let mut tmp = Vec::new();
        for j in 0..rhs.ncols() {
            let col = rhs.as_mut().col_mut(j);
            match col.try_as_col_major_mut() {
                Some(c) => self.solve_in_place(c.as_slice_mut()),
                None => {
                    tmp.clear();
                    tmp.extend(rhs.as_mut().col_mut(j).iter().copied());
                    self.solve_in_place(&mut tmp);
                    let col = rhs.as_mut().col_mut(j);
                    col.iter_mut().zip(&tmp).for_each(|(x, &t)| *x = t);
                }
            }
        }
    }
}

/// The factors' storage, borrowed for the elimination kernel.
struct Parts<'a> {
    nz: usize,
    m: usize,
    bottom_first: usize,
    right_first: usize,
    lower_t: &'a mut [f64],
    upper_t: &'a mut [f64],
    right_t: &'a mut [f64],
    window: &'a mut [f64],
    right_window: &'a mut [f64],
    source: Source<'a>,
    bottom: &'a mut [f64],
    inv_pivot: &'a mut [f64],
    col_max: &'a mut [f64],
    top: &'a mut [usize],
    corner: &'a mut [f64],
}

/// Where the elimination loads the band's columns from: the matrix on its pattern, cut at
/// `shift` (the interior), and the ends placed by [`BandLu::factorize`].
struct Source<'a> {
    pattern: &'a FilmPattern,
    values: &'a [f64],
    shift: usize,
    edge_band: &'a [f64],
    edge_right: &'a [f64],
    #[cfg(test)]
    no_runs: bool,
}

/// Band columns (and border rows) the windows hold, in spans of nz + 1 (the columns one pivot
/// touches): the live span moves to the front when the window is full, once every
/// (WINDOW_SPANS − 1)·(nz + 1) pivots.
const WINDOW_SPANS: usize = 4;

/// Index among the ring's ends (`edge_band`, `edge_right`) of band column or row c.
#[inline(always)]
fn edge_index(c: usize, nz: usize, m: usize) -> usize {
    if c < nz {
        c
    } else {
        c + 2 * nz - m
    }
}

/// Loads band column c and border row c into the windows' slot `slot`: the interior from the
/// matrix (and its largest entry into `col_max`, its first non-zero row into `top`), the ends
/// from their copies.
#[inline(always)]
fn load_column<const N: usize>(
    c: usize,
    slot: usize,
    (nz, m): (usize, usize),
    src: &Source<'_>,
    window: &mut [f64],
    right_window: &mut [f64],
    (col_max, top): (&mut [f64], &mut [usize]),
) {
    let w = 2 * nz + 1;
    let col = &mut window[slot * w..(slot + 1) * w];
    let row = &mut right_window[slot * nz..(slot + 1) * nz];
    if c >= nz && c + nz < m {
        if N != 0 {
            // (Sizes known here: stores in place of two calls to memset.)
            fill_zero::<N>(col, row);
        } else {
            col.fill(0.0);
            row.fill(0.0);
        }
        // Every neighbour lies in the band at a fixed offset from the diagonal (the shift is
        // a whole number of columns of cells).
        let mut offset = [0usize; 5];
        offset[SELF] = nz;
        offset[JM] = 0;
        offset[JP] = 2 * nz;
        offset[KM] = nz - 1;
        offset[KP] = nz + 1;
        let (nb, sl) = column_source(c, src, m + nz);
        let mut cmax = 0.0f64;
        for d in 0..5 {
            if nb[d] == NONE {
                continue;
            }
            let v = src.values[sl[d]];
            // (`f64::max` without its NaN handling: a NaN entry is skipped either way.)
            let a = v.abs();
            if a > cmax {
                cmax = a;
            }
            col[offset[d]] = v;
        }
        col_max[c] = cmax;
        // Above the diagonal only the θ- and axial neighbours upstream (rows c − nz, c − 1).
        top[c] = if col[0] != 0.0 {
            c - nz
        } else if col[nz - 1] != 0.0 {
            c - 1
        } else {
            c
        };
    } else {
        let e = edge_index(c, nz, m);
        col.copy_from_slice(&src.edge_band[e * w..(e + 1) * w]);
        row.copy_from_slice(&src.edge_right[e * nz..(e + 1) * nz]);
        top[c] = col[..nz]
            .iter()
            .position(|&v| v != 0.0)
            .map_or(c, |k| c + k - nz);
    }
}

/// The elimination with AVX2 enabled (plain multiplies and adds, no FMA: the same rounding as
/// [`eliminate`] on any CPU, so results do not depend on the machine).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn eliminate_avx2(p: Parts<'_>) -> Result<(), BandRefusal> {
    eliminate_sized(p)
}

/// [`eliminate`] with its vectors of length n_axial fixed at compile time for the grids in
/// use, full grids and mirror halves (fully unrolled: no loop or remainder per axpy; 22 % fewer
/// instructions on 24 × 240, BENCHMARKS.md session 20).
#[inline(always)]
fn eliminate_sized(p: Parts<'_>) -> Result<(), BandRefusal> {
    match p.nz {
        4 => eliminate::<4>(p),
        6 => eliminate::<6>(p),
        8 => eliminate::<8>(p),
        12 => eliminate::<12>(p),
        16 => eliminate::<16>(p),
        24 => eliminate::<24>(p),
        32 => eliminate::<32>(p),
        _ => eliminate::<0>(p),
    }
}

/// Right-looking elimination of the band part, updating the borders and the border block;
/// `N` is n_axial if the caller fixed it, else 0.
#[inline(always)]
fn eliminate<const N: usize>(p: Parts<'_>) -> Result<(), BandRefusal> {
    let Parts {
        nz,
        m,
        bottom_first,
        right_first,
        lower_t,
        upper_t,
        right_t,
        window,
        right_window,
        source,
        bottom,
        inv_pivot,
        col_max,
        top,
        corner,
    } = p;
    let w = 2 * nz + 1;
    let capacity = window.len() / w;
    // Column (and border row) j lives at j − base of the windows.
    let mut base = 0;
    load_span::<N>(
        0..(nz + 1).min(m),
        base,
        (nz, m),
        &source,
        window,
        right_window,
        (col_max, top),
    );
    // Row i of U (right of the diagonal) and column i of L (below it), contiguous; the next
    // pivot's row of U when two go together.
    let (mut urow, mut lcol, mut urow2) = (vec![0.0; nz], vec![0.0; nz], vec![0.0; nz]);
    let mut i = 0;
    // Pivots from here on may have border entries (and pivots of the run below must not).
    let border_from = right_first.min(bottom_first);
    while i < m {
        // A run of upwind columns of cells (cavitated, or feed cells) followed by one more:
        // pivots that neither change nor are changed by any other ([`trivial_run`]).
        #[cfg(test)]
        let runs = !source.no_runs;
        #[cfg(not(test))]
        let runs = true;
        if N != 0 && runs && i % N == 0 {
            let end = trivial_run::<N>(i, (m, border_from), &source);
            if end > i {
                #[cfg(test)]
                tests::TRIVIAL_PIVOTS.with(|t| t.set(t.get() + end - i));
                for (c, inv) in (i..end).zip(&mut inv_pivot[i..end]) {
                    *inv = trivial_pivot::<N>(c, m + nz, &source, (col_max, &mut *top), lower_t)?;
                }
                // The columns after the run, as the next pivot expects them (untouched by the
                // run: its rows of U are zero).
                i = end;
                base = i;
                let span = i..i + nz;
                load_span::<N>(
                    span,
                    base,
                    (nz, m),
                    &source,
                    window,
                    right_window,
                    (col_max, top),
                );
                continue;
            }
        }
        // Two interior pivots without border rows go in one pass over their columns
        // ([`interior_pair`]).
        let pair = N != 0 && i + 2 + nz <= m && i + 1 < right_first;
        // Column i + nz is first touched by this pivot (and i + 1 + nz by the next).
        for c in (i + nz..).take(if pair { 2 } else { 1 }) {
            if c > nz && c < m {
                if c - base >= capacity {
                    // Full: the live columns i..c move to the front.
                    window.copy_within((i - base) * w..(c - base) * w, 0);
                    right_window.copy_within((i - base) * nz..(c - base) * nz, 0);
                    base = i;
                }
                load_column::<N>(
                    c,
                    c - base,
                    (nz, m),
                    &source,
                    window,
                    right_window,
                    (col_max, &mut *top),
                );
            }
        }
        let band = &mut *window;
        let right = &mut *right_window;
        let iw = i - base;
        let piv = band[iw * w + nz];
        // (A NaN pivot is refused too.)
        if piv.abs().partial_cmp(&(PIVOT_FLOOR * col_max[i])) != Some(std::cmp::Ordering::Greater) {
            return Err(BandRefusal::SmallPivot(i));
        }
        let inv = 1.0 / piv;
        inv_pivot[i] = inv;
        let last = (i + nz).min(m - 1);
        let len = last - i;
        if pair {
            inv_pivot[i + 1] = interior_pair::<N>(
                band,
                (iw, i),
                (inv, col_max[i + 1]),
                (lower_t, upper_t),
                (&mut urow, &mut urow2),
                (is_upwind(top, i, nz), is_upwind(top, i + 1, nz)),
            )?;
            // The border rows, pivot by pivot as in the one-pivot path (they are apart from
            // the band).
            for (k, ur) in [(i, &urow), (i + 1, &urow2)] {
                if k >= bottom_first {
                    let kw = k - base;
                    let upper_right = &right[kw * nz..(kw + 1) * nz];
                    border_rows::<N>(
                        (bottom, corner),
                        (k, m),
                        inv_pivot[k],
                        &ur[..N],
                        upper_right,
                    );
                }
            }
            i += 2;
            continue;
        }
        if N != 0 && len == N {
            // Every pivot but the last nz: the same arithmetic with the sizes fixed.
            interior_pivot::<N>(
                (band, right),
                (iw, i, m),
                inv,
                i >= right_first,
                (lower_t, upper_t, right_t),
                (&mut lcol, &mut urow),
            );
        } else {
            // Column i below the diagonal: the multipliers (contiguous in column-major storage).
            let col = &mut band[iw * w + nz + 1..iw * w + nz + 1 + len];
            for (x, l) in col.iter_mut().zip(lcol.iter_mut()) {
                *x *= inv;
                *l = *x;
            }
            lower_t[i * nz..i * nz + len].copy_from_slice(&lcol[..len]);
            // Row i right of the diagonal: U(i, i+1+d) sits in column i+1+d, d+1 above its
            // diagonal. Final now: copy it into the substitution layouts.
            for d in 0..len {
                let u = band[(iw + 1 + d) * w + nz - 1 - d];
                urow[d] = u;
                upper_t[(i + 1 + d) * nz + nz - 1 - d] = u;
            }
            let (rhead, rtail) = right.split_at_mut((iw + 1) * nz);
            let upper_right = &rhead[iw * nz..];
            for (b, &u) in upper_right.iter().enumerate() {
                right_t[b * m + i] = u;
            }
            // The rank-one update column by column: column j = i+1+d loses U(i, j)·L(·, i) on
            // rows i+1..=last (contiguous). Entry by entry the same products and sums as a
            // row-wise update, in the same order over pivots: the factors are bit-identical to
            // it. A zero U(i, j) skips the column (whole cavitated regions, predictably).
            for (d, &u) in urow[..len].iter().enumerate() {
                if u != 0.0 {
                    let start = (iw + 1 + d) * w + nz - d;
                    axpy_n::<N>(&mut band[start..start + len], -u, &lcol[..len]);
                }
            }
            // Rows above `right_first` have no border entries, nor gain any.
            if i >= right_first {
                for (d, &l) in lcol[..len].iter().enumerate() {
                    if l != 0.0 {
                        let ro = d * nz;
                        axpy_n::<N>(&mut rtail[ro..ro + nz], -l, upper_right);
                    }
                }
            }
        }
        if i >= bottom_first {
            let upper_right = &right[iw * nz..(iw + 1) * nz];
            border_rows::<N>((bottom, corner), (i, m), inv, &urow[..len], upper_right);
        }
        i += 1;
    }
    Ok(())
}

/// Loads band columns `span` into the windows from their first slot on (column c at c − base),
/// as [`load_column`].
#[inline(always)]
fn load_span<const N: usize>(
    span: std::ops::Range<usize>,
    base: usize,
    sizes: (usize, usize),
    src: &Source<'_>,
    window: &mut [f64],
    right_window: &mut [f64],
    (col_max, top): (&mut [f64], &mut [usize]),
) {
    for c in span {
        load_column::<N>(
            c,
            c - base,
            sizes,
            src,
            window,
            right_window,
            (col_max, top),
        );
    }
}

/// Band column c's matrix entries (of `n` unknowns in all): the ring's neighbours and slots
/// of the cell it is.
#[inline(always)]
fn column_source<'s>(c: usize, src: &Source<'s>, n: usize) -> (&'s [usize; 5], &'s [usize; 5]) {
    let c0 = if c + src.shift >= n {
        c + src.shift - n
    } else {
        c + src.shift
    };
    (&src.pattern.neighbours[c0], &src.pattern.slots[c0])
}

/// Whether every band column of column of cells j is upwind (no matrix entry above its
/// diagonal: none in the rows of the cells upstream in θ and axially, [`BandLu::upwind`]).
#[inline(always)]
fn column_of_cells_upwind<const N: usize>(j: usize, src: &Source<'_>, n: usize) -> bool {
    (j * N..(j + 1) * N).all(|c| {
        let (nb, sl) = column_source(c, src, n);
        src.values[sl[JM]] == 0.0 && (nb[KM] == NONE || src.values[sl[KM]] == 0.0)
    })
}

/// Where a run of trivial pivots from pivot i (the first of a column of cells) ends: i itself
/// when there is none. Columns of cells J0..=J1 whose band columns are all upwind, followed by
/// one more such column, are trivial: an upwind column is neither filled nor updated by any
/// pivot (every earlier row of U is zero in it), and its row of U is zero when the columns of
/// the cells after it (axially, and in θ: the next column of cells) are upwind too, so its
/// pivot updates nothing either. Their factors are the matrix entries themselves: the pivot
/// and its two multipliers (the axial and θ-neighbours downstream). Whole cavitated regions
/// and feed grooves are such runs; their pivots took as long as pressurised ones by the
/// general path's bookkeeping (`examples/band_lu_probe.rs`). Only interior columns of cells
/// (not the first, not the last two), and only pivots before any with border entries.
#[inline(always)]
fn trivial_run<const N: usize>(
    i: usize,
    (m, border_from): (usize, usize),
    src: &Source<'_>,
) -> usize {
    let n = m + N;
    let j0 = i / N;
    // The column after a run is at most the last but one.
    let last = (m / N).saturating_sub(2);
    if j0 == 0 || j0 + 1 > last {
        return i;
    }
    let mut j = j0;
    while j <= last && (j + 1) * N <= border_from && column_of_cells_upwind::<N>(j, src, n) {
        j += 1;
    }
    // Columns j0..j − 1 are upwind: j0..j − 2 are the run, j − 1 follows it.
    if j >= j0 + 2 {
        (j - 1) * N
    } else {
        i
    }
}

/// Pivot c (of `n` unknowns) of a trivial run ([`trivial_run`]): its largest entry and first row as
/// [`load_column`] finds them, the pivot checked as the general path checks it, its two
/// multipliers into L's layout as for an upwind column ([`store_multipliers`]), and the
/// pivot's inverse returned. The products are the general path's.
#[inline(always)]
fn trivial_pivot<const N: usize>(
    c: usize,
    n: usize,
    src: &Source<'_>,
    (col_max, top): (&mut [f64], &mut [usize]),
    lower_t: &mut [f64],
) -> Result<f64, BandRefusal> {
    let (nb, sl) = column_source(c, src, n);
    let mut cmax = 0.0f64;
    for d in 0..5 {
        if nb[d] != NONE {
            let a = src.values[sl[d]].abs();
            if a > cmax {
                cmax = a;
            }
        }
    }
    col_max[c] = cmax;
    top[c] = c;
    let piv = src.values[sl[SELF]];
    if piv.abs().partial_cmp(&(PIVOT_FLOOR * cmax)) != Some(std::cmp::Ordering::Greater) {
        return Err(BandRefusal::SmallPivot(c));
    }
    let inv = 1.0 / piv;
    // The entries below the diagonal: the axial neighbour downstream (row c + 1, absent at the
    // far edge, where the general path multiplies a zero) and the θ-neighbour (row c + N).
    let kp = if nb[KP] == NONE {
        0.0
    } else {
        src.values[sl[KP]]
    };
    let lt = &mut lower_t[c * N..(c + 1) * N];
    lt[0] = kp * inv;
    lt[N - 1] = src.values[sl[JP]] * inv;
    Ok(inv)
}

/// Pivot i's part in the border rows (`bottom`, n_axial rows of length m) and the border
/// block (`corner`): each row's multiplier (entry i times `inv`, the pivot's inverse), then
/// the row loses it times U's row i (`urow`, right of the diagonal) and the block row times
/// `upper_right` (U's row i in the border columns).
#[inline(always)]
fn border_rows<const N: usize>(
    (bottom, corner): (&mut [f64], &mut [f64]),
    (i, m): (usize, usize),
    inv: f64,
    urow: &[f64],
    upper_right: &[f64],
) {
    let nz = upper_right.len();
    for a in 0..nz {
        let row = &mut bottom[a * m..(a + 1) * m];
        let l = row[i] * inv;
        row[i] = l;
        if l != 0.0 {
            axpy_n::<N>(&mut row[i + 1..i + 1 + urow.len()], -l, urow);
            axpy_n::<N>(&mut corner[a * nz..(a + 1) * nz], -l, upper_right);
        }
    }
}

/// Pivots i and i + 1 of [`eliminate`], both with full columns of `N` multipliers and no
/// border entries, in one pass over the columns they update: each column's entries are loaded
/// once, lose pivot i's product, give up U(i + 1, j), lose pivot i + 1's product and are
/// stored once. Entry by entry the same products and sums in the same order as two passes
/// of the one-pivot path (bit-identical factors), without the reload of every column by the
/// second pivot, one row lower than the first stored it (measured, `examples/band_lu_probe.rs`:
/// −9 % on 24 × 240, −17 % on its 12 × 240 mirror half). `inv` is pivot i's inverse and
/// `col_max_next` the largest entry of column i + 1; returns the inverse of pivot i + 1 or
/// refuses it, as [`eliminate`] does. `urow`/`urow2` get rows i and i + 1 of U.
#[inline(always)]
fn interior_pair<const N: usize>(
    band: &mut [f64],
    (iw, i): (usize, usize),
    (inv, col_max_next): (f64, f64),
    (lower_t, upper_t): (&mut [f64], &mut [f64]),
    (urow, urow2): (&mut [f64], &mut [f64]),
    upwind: (bool, bool),
) -> Result<f64, BandRefusal> {
    let w = 2 * N + 1;
    // Every array the pair touches, sliced once to lengths fixed by N (so that no index
    // below needs a bounds check): columns i..=i + 1 + N of the window (column i + d at
    // d·w), U's columns i + 1..=i + 1 + N in the substitution's layout (column i + 1 + d at
    // d·N), and L's columns i and i + 1.
    let cols = &mut band[iw * w..(iw + 2 + N) * w];
    let ut = &mut upper_t[(i + 1) * N..(i + 2 + N) * N];
    let lt = &mut lower_t[i * N..(i + 2) * N];
    let (urow, urow2) = (&mut urow[..N], &mut urow2[..N]);
    // Pivot i's multipliers (only into L's layout: nothing reads the window's column i again;
    // an upwind column's two alone, [`BandLu::upwind`]).
    let la: [f64; N] = std::array::from_fn(|k| cols[N + 1 + k] * inv);
    store_multipliers::<N>(&mut lt[..N], &la, upwind.0);
    // Column i + 1: U(i, i + 1), then pivot i + 1 and its multipliers.
    let o1 = w + N - 1;
    let u0 = cols[o1];
    urow[0] = u0;
    ut[N - 1] = u0;
    if u0 != 0.0 {
        axpy_fixed::<N>(&mut cols[o1 + 1..o1 + 1 + N], -u0, &la);
    }
    let piv = cols[o1 + 1];
    if piv.abs().partial_cmp(&(PIVOT_FLOOR * col_max_next)) != Some(std::cmp::Ordering::Greater) {
        return Err(BandRefusal::SmallPivot(i + 1));
    }
    let inv2 = 1.0 / piv;
    let b0 = o1 + 2;
    let lb: [f64; N] = std::array::from_fn(|k| cols[b0 + k] * inv2);
    store_multipliers::<N>(&mut lt[N..], &lb, upwind.1);
    // Pivot i's multipliers of rows i + 2..i + N (it does not reach row i + N + 1).
    let mut la_next = [0.0; N];
    la_next[..N - 1].copy_from_slice(&la[1..]);
    // Columns j = i + 1 + d, d = 1..N: U(i, j) at o, rows i + 1..=i + N + 1 from o + 1.
    for d in 1..N {
        let o = (1 + d) * w + N - 1 - d;
        let ua = cols[o];
        urow[d] = ua;
        ut[d * N + N - 1 - d] = ua;
        let x0 = cols[o + 1];
        if ua != 0.0 {
            let x0 = x0 + -ua * la[0];
            // U(i + 1, j), final now.
            urow2[d - 1] = x0;
            ut[d * N + N - d] = x0;
            cols[o + 1] = x0;
            let rest: &mut [f64; N] = (&mut cols[o + 2..o + 2 + N]).try_into().unwrap();
            let mut r = *rest;
            for k in 0..N - 1 {
                r[k] += -ua * la_next[k];
            }
            if x0 != 0.0 {
                for k in 0..N {
                    r[k] += -x0 * lb[k];
                }
            }
            *rest = r;
        } else {
            // Pivot i leaves the column as it is (whole cavitated regions).
            urow2[d - 1] = x0;
            ut[d * N + N - d] = x0;
            if x0 != 0.0 {
                axpy_fixed::<N>(&mut cols[o + 2..o + 2 + N], -x0, &lb);
            }
        }
    }
    // Column i + 1 + N, first reached by pivot i + 1: U(i + 1, i + 1 + N) at its top.
    let o = (1 + N) * w;
    let ub = cols[o];
    urow2[N - 1] = ub;
    ut[N * N] = ub;
    if ub != 0.0 {
        axpy_fixed::<N>(&mut cols[o + 1..o + 1 + N], -ub, &lb);
    }
    Ok(inv2)
}

/// One pivot of [`eliminate`] with a full column of `N` multipliers below it (all but the
/// last `N` pivots), on arrays of fixed size: the same products and sums in the same order as
/// the general path, so the factors are bit-identical, without its per-column slicing and
/// length checks (which took more instructions than the arithmetic, BENCHMARKS.md session 22).
#[inline(always)]
fn interior_pivot<const N: usize>(
    (band, right): (&mut [f64], &mut [f64]),
    (iw, i, m): (usize, usize, usize),
    inv: f64,
    border: bool,
    (lower_t, upper_t, right_t): (&mut [f64], &mut [f64], &mut [f64]),
    (lcol, urow): (&mut [f64], &mut [f64]),
) {
    let w = 2 * N + 1;
    let lc: &mut [f64; N] = (&mut lcol[..N]).try_into().unwrap();
    let col: &mut [f64; N] = (&mut band[iw * w + N + 1..iw * w + 2 * N + 1])
        .try_into()
        .unwrap();
    for (x, l) in col.iter_mut().zip(lc.iter_mut()) {
        *x *= inv;
        *l = *x;
    }
    lower_t[i * N..(i + 1) * N].copy_from_slice(lc);
    let lc = *lc;
    // Column i+1+d holds U(i, i+1+d) at `first + 2N·d`, just above the N rows this pivot
    // updates.
    let first = (iw + 1) * w + N - 1;
    let cols = &mut band[first..first + (N - 1) * 2 * N + N + 1];
    let urow: &mut [f64; N] = (&mut urow[..N]).try_into().unwrap();
    let upper_t = &mut upper_t[(i + 1) * N..(i + 1 + N) * N];
    for d in 0..N {
        let p = d * 2 * N;
        let u = cols[p];
        urow[d] = u;
        upper_t[d * N + N - 1 - d] = u;
        if u != 0.0 {
            axpy_fixed::<N>(&mut cols[p + 1..p + 1 + N], -u, &lc);
        }
    }
    // Rows above `right_first` have no border entries, nor gain any (and the substitution
    // reads the border from there on).
    if border {
        let (rhead, rtail) = right.split_at_mut((iw + 1) * N);
        let ur: [f64; N] = rhead[iw * N..(iw + 1) * N].try_into().unwrap();
        for (b, &u) in ur.iter().enumerate() {
            right_t[b * m + i] = u;
        }
        for d in 0..N {
            let l = lc[d];
            if l != 0.0 {
                axpy_fixed::<N>(&mut rtail[d * N..(d + 1) * N], -l, &ur);
            }
        }
    }
}

/// `x.rotate_left(mid)` through `spill` (the same values moved).
#[inline]
fn rotate_by_copy(x: &mut [f64], mid: usize, spill: &mut Vec<f64>) {
    let n = x.len();
    let mid = if mid >= n { 0 } else { mid };
    if mid == 0 {
        return;
    }
    spill.clear();
    if mid <= n - mid {
        spill.extend_from_slice(&x[..mid]);
        x.copy_within(mid.., 0);
        x[n - mid..].copy_from_slice(spill);
    } else {
        spill.extend_from_slice(&x[mid..]);
        x.copy_within(..mid, n - mid);
        x[..n - mid].copy_from_slice(spill);
    }
}

/// [`BandLu::upwind`] on the elimination's `top` (`nz`: n_axial).
#[inline(always)]
fn is_upwind(top: &[usize], c: usize, nz: usize) -> bool {
    top[c] == c && c >= nz
}

/// Stores a pivot's multipliers `l` into `lt` (L's layout): all of them, or for an upwind
/// column ([`BandLu::upwind`]) its first and last, the only ones the substitution reads.
#[inline(always)]
fn store_multipliers<const N: usize>(lt: &mut [f64], l: &[f64; N], upwind: bool) {
    if upwind {
        lt[0] = l[0];
        lt[N - 1] = l[N - 1];
    } else {
        lt.copy_from_slice(l);
    }
}

/// Zeroes a band column (2N + 1 entries) and a border row (N) of the windows.
#[inline(always)]
fn fill_zero<const N: usize>(col: &mut [f64], row: &mut [f64]) {
    for x in &mut col[..2 * N + 1] {
        *x = 0.0;
    }
    let row: &mut [f64; N] = row.try_into().unwrap();
    *row = [0.0; N];
}

/// y += a·x for slices of length `N` (≠ 0), on fixed-size arrays.
#[inline(always)]
fn axpy_fixed<const N: usize>(y: &mut [f64], a: f64, x: &[f64]) {
    let (y, x): (&mut [f64; N], &[f64; N]) = (y.try_into().unwrap(), x.try_into().unwrap());
    for k in 0..N {
        y[k] += a * x[k];
    }
}

/// The forward substitution's pivots i and i + 1 (multipliers `la`, `lb`, N each) on one
/// right-hand side: x[i + 1..=i + 1 + N] loaded once, pivot i's product subtracted, then
/// pivot i + 1's, stored once. Entry by entry the products and sums of two one-pivot passes
/// in their order (bit-identical), without the second pass reloading, one entry further on,
/// what the first just stored.
#[inline(always)]
fn forward_pair<const N: usize>(
    x: &mut [f64],
    i: usize,
    (la, lb): (&[f64], &[f64]),
    (upwind_i, upwind_j): (bool, bool),
) {
    let (la, lb): (&[f64; N], &[f64; N]) = (la.try_into().unwrap(), lb.try_into().unwrap());
    let xi = x[i];
    if upwind_i && upwind_j {
        // Two upwind pivots (cavitated regions): their four entries alone, without the copy
        // of the N + 1 the pair spans. Each entry gets at most one product: the same sums.
        let mut x0 = x[i + 1];
        if xi != 0.0 {
            x0 += -xi * la[0];
            x[i + N] += -xi * la[N - 1];
        }
        x[i + 1] = x0;
        if x0 != 0.0 {
            x[i + 2] += -x0 * lb[0];
            x[i + 1 + N] += -x0 * lb[N - 1];
        }
        return;
    }
    let (head, rest) = x[i + 1..i + 2 + N].split_at_mut(1);
    let rest: &mut [f64; N] = rest.try_into().unwrap();
    let mut x0 = head[0];
    let mut r = *rest;
    if xi != 0.0 {
        x0 += -xi * la[0];
        if upwind_i {
            r[N - 2] += -xi * la[N - 1];
        } else {
            for k in 0..N - 1 {
                r[k] += -xi * la[k + 1];
            }
        }
    }
    if x0 != 0.0 {
        if upwind_j {
            r[0] += -x0 * lb[0];
            r[N - 1] += -x0 * lb[N - 1];
        } else {
            for k in 0..N {
                r[k] += -x0 * lb[k];
            }
        }
    }
    head[0] = x0;
    *rest = r;
}

/// The back substitution's pivots i and i − 1 on one right-hand side (`u`: U's columns i − 1
/// and i above their diagonals, N entries each; `inv`: the inverses of pivots i and i − 1):
/// x[i − 1 − N..=i] loaded once, x[i] scaled and its product subtracted, x[i − 1] scaled and
/// its product subtracted, stored once; bit-identical to two one-pivot passes, as
/// [`forward_pair`]. `zero`: whether U's columns i and i − 1 are zero above the diagonal
/// ([`BandLu::top`]), whose products are then not formed.
#[inline(always)]
fn backward_pair<const N: usize>(
    x: &mut [f64],
    i: usize,
    u: &[f64],
    (inv_i, inv_j): (f64, f64),
    (zi, zj): (bool, bool),
) {
    if zi && zj {
        // Both columns of U zero above the diagonal: the two scalings alone.
        x[i] *= inv_i;
        x[i - 1] *= inv_j;
        return;
    }
    let (uj, ui) = u.split_at(N);
    let (ui, uj): (&[f64; N], &[f64; N]) = (ui.try_into().unwrap(), uj.try_into().unwrap());
    let (t, rest) = x[i - 1 - N..=i].split_at_mut(1);
    let (rest, last) = rest.split_at_mut(N);
    let rest: &mut [f64; N] = rest.try_into().unwrap();
    let mut r = *rest;
    let xi = last[0] * inv_i;
    last[0] = xi;
    if xi != 0.0 && !zi {
        for k in 0..N {
            r[k] += -xi * ui[k];
        }
    }
    let xj = r[N - 1] * inv_j;
    r[N - 1] = xj;
    if xj != 0.0 && !zj {
        t[0] += -xj * uj[0];
        for k in 0..N - 1 {
            r[k] += -xj * uj[k + 1];
        }
    }
    *rest = r;
}

/// y += a·x, unrolled when both have length `N` (≠ 0); the same arithmetic either way.
#[inline(always)]
fn axpy_n<const N: usize>(y: &mut [f64], a: f64, x: &[f64]) {
    if N != 0 && y.len() == N && x.len() == N {
        axpy_fixed::<N>(y, a, x);
    } else {
        axpy(y, a, x);
    }
}

/// y += a·x.
#[inline(always)]
fn axpy(y: &mut [f64], a: f64, x: &[f64]) {
    for (yi, &xi) in y.iter_mut().zip(x) {
        *yi += a * xi;
    }
}

/// x·y with four partial sums (so that the compiler may vectorise it).
#[inline(always)]
fn dot(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len().min(y.len());
    let (x, y) = (&x[..n], &y[..n]);
    let mut acc = [0.0; 4];
    let (xc, yc) = (x.chunks_exact(4), y.chunks_exact(4));
    let (xr, yr) = (xc.remainder(), yc.remainder());
    for (a, b) in xc.zip(yc) {
        for l in 0..4 {
            acc[l] += a[l] * b[l];
        }
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for (a, b) in xr.iter().zip(yr) {
        s += a * b;
    }
    s
}

/// A [`BandLu`] as BiCGSTAB's preconditioner (stale factors of an earlier Jacobian).
#[derive(Debug, Clone, Copy)]
pub(crate) struct BandPrecond<'a>(pub &'a BandLu);

impl LinOp<f64> for BandPrecond<'_> {
    fn apply_scratch(&self, _rhs_ncols: usize, _par: Par) -> StackReq {
        StackReq::EMPTY
    }
    fn nrows(&self) -> usize {
        self.0.dim()
    }
    fn ncols(&self) -> usize {
        self.0.dim()
    }
    fn apply(&self, mut out: MatMut<'_, f64>, rhs: MatRef<'_, f64>, _par: Par, _: &mut MemStack) {
        out.copy_from(rhs);
        self.0.solve_columns(out);
    }
    fn conj_apply(&self, out: MatMut<'_, f64>, rhs: MatRef<'_, f64>, par: Par, s: &mut MemStack) {
        self.apply(out, rhs, par, s);
    }
}

impl Precond<f64> for BandPrecond<'_> {
    fn apply_in_place_scratch(&self, _rhs_ncols: usize, _par: Par) -> StackReq {
        StackReq::EMPTY
    }
    fn apply_in_place(&self, rhs: MatMut<'_, f64>, _par: Par, _: &mut MemStack) {
        self.0.solve_columns(rhs);
    }
    fn conj_apply_in_place(&self, rhs: MatMut<'_, f64>, par: Par, s: &mut MemStack) {
        self.apply_in_place(rhs, par, s);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::film::Grid;
    use faer::sparse::SparseColMatRef;

    /// Deterministic pseudo-random numbers in [0, 1).
    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*seed >> 11) as f64 / (1u64 << 53) as f64
    }

    /// A column diagonally dominant matrix on the film pattern, with some identity rows (feed
    /// cells; all of column `groove`, when given: an axial feed groove) and some one-sided
    /// (upwind) columns, as the film's Jacobian has.
    fn film_like(
        pattern: &FilmPattern,
        seed: u64,
        cavitated: std::ops::Range<usize>,
        groove: Option<usize>,
    ) -> Vec<f64> {
        let mut s = seed;
        let n = pattern.neighbours.len();
        let nz = pattern.grid.n_axial;
        let mut v = vec![0.0; pattern.nnz()];
        let feed: Vec<bool> = (0..n)
            .map(|c| lcg(&mut s) < 0.05 || groove == Some(c / nz))
            .collect();
        for c in 0..n {
            let upwind = lcg(&mut s) < 0.4 || cavitated.contains(&(c / nz));
            let mut off = 0.0;
            for d in 1..5 {
                let r = pattern.neighbours[c][d];
                // (The film's Jacobian holds no entries in a feed cell's column either: its
                // value is fixed.)
                if r == NONE || feed[r] || feed[c] || (upwind && d != 2) {
                    continue;
                }
                let x = -(0.1 + lcg(&mut s)) * 10f64.powf(3.0 * lcg(&mut s) - 1.5);
                v[pattern.slots[c][d]] = x;
                off += x.abs();
            }
            v[pattern.slots[c][0]] = if feed[c] {
                1.0
            } else {
                off * (1.0 + 0.1 * lcg(&mut s)) + 1e-3
            };
        }
        // Feed rows: identity.
        for c in 0..n {
            for d in 1..5 {
                let r = pattern.neighbours[c][d];
                if r != NONE && feed[r] {
                    v[pattern.slots[c][d]] = 0.0;
                }
            }
        }
        v
    }

    fn residual(pattern: &FilmPattern, v: &[f64], x: &[f64], b: &[f64]) -> f64 {
        let a = SparseColMatRef::new(pattern.symbolic.as_ref(), v);
        let mut ax = vec![0.0; b.len()];
        for (c, xc) in x.iter().enumerate() {
            for (r, val) in a.row_idx_of_col(c).zip(a.val_of_col(c)) {
                ax[r] += val * xc;
            }
        }
        let bmax = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        ax.iter()
            .zip(b)
            .fold(0.0f64, |m, (p, q)| m.max((p - q).abs()))
            / bmax
    }

    #[test]
    fn solves_film_like_matrices_to_round_off() {
        // Grids as the solver uses them: mirror halves, full grids, a coarse one, and the
        // smallest ring (three columns of cells); without a fully cavitated column (the ring
        // cut at its end), with a cavitated sector (cut inside it, wherever it lies), and with
        // a feed groove across the width (the border, leaving a pure band).
        // Every n_axial with an unrolled kernel (4, 6, 8, 12, 16, 24, 32: the mirror halves
        // of 8 × 64 and 12 × 120 have 4 and 6) and some without.
        for (nz, nc) in [
            (12, 240),
            (24, 240),
            (8, 64),
            (16, 40),
            (32, 12),
            (4, 64),
            (6, 120),
            (5, 20),
            (3, 3),
            (1, 7),
        ] {
            let pattern = FilmPattern::new(Grid {
                n_axial: nz,
                n_circ: nc,
            })
            .unwrap();
            let cases = [
                (0..0, None),
                (nc / 2..nc / 2 + 2, None),
                (nc - 2..nc, None),
                (0..1, None),
                (0..0, Some(nc / 3)),
                (nc / 2..nc / 2 + 2, Some(nc - 1)),
            ];
            // One workspace for all cases: each factorization reuses the windows the last one
            // left (every slot is written when its column is loaded).
            let mut lu = BandLu::default();
            for (cavitated, groove) in cases {
                let v = film_like(&pattern, (nz * 1000 + nc) as u64, cavitated.clone(), groove);
                lu.factorize(&pattern, &v).unwrap();
                if let Some(g) = groove {
                    // A feed column across the width is the border: a pure band.
                    assert_eq!((lu.right_first, lu.bottom_first), (lu.m, lu.m));
                    assert_eq!(lu.shift, ((g + 1) % nc) * nz);
                }
                let mut s = 7;
                let b: Vec<f64> = (0..nz * nc).map(|_| lcg(&mut s) - 0.5).collect();
                let mut x = b.clone();
                lu.solve_in_place(&mut x);
                // Backward stable on a diagonally dominant matrix: the residual is a few ulps
                // of ‖b‖ times the growth of the entries (≤ 2 for column dominance).
                let r = residual(&pattern, &v, &x, &b);
                assert!(
                    r < 1e-12,
                    "{nz}x{nc}, {cavitated:?}, groove {groove:?}: relative residual {r:e}"
                );
                // Several right-hand sides in one pass: each exactly as solved alone.
                let n = nz * nc;
                let mut many: Vec<f64> = (0..3 * n).map(|_| lcg(&mut s) - 0.5).collect();
                let mut alone = many.clone();
                lu.solve_many(&mut many, 3);
                for col in alone.chunks_exact_mut(n) {
                    lu.solve_in_place(col);
                }
                assert_eq!(many, alone);
            }
        }
    }

    #[test]
    fn sized_kernels_give_the_general_kernels_factors_and_solves_to_the_bit() {
        // The unrolled kernels, with their pairs of pivots, claim the general path's products
        // and sums in its order. Odd and even numbers of band pivots, with and without a
        // groove (a pure band, where the pairs run) and cavitated sectors (zero rows of U).
        for (nz, nc) in [(12, 240), (24, 60), (8, 64), (4, 31), (6, 120), (16, 9)] {
            let pattern = FilmPattern::new(Grid {
                n_axial: nz,
                n_circ: nc,
            })
            .unwrap();
            for (cavitated, groove) in [
                (0..0, Some(nc / 3)),
                (nc / 2..nc - 1, Some(nc / 4)),
                (1..3, Some(nc - 1)),
                (0..0, None),
                (nc / 2..nc / 2 + 2, None),
            ] {
                let v = film_like(&pattern, (nz * 77 + nc) as u64, cavitated.clone(), groove);
                let mut sized = BandLu::default();
                sized.factorize(&pattern, &v).unwrap();
                let mut general = BandLu {
                    general_kernel: true,
                    ..BandLu::default()
                };
                general.factorize(&pattern, &v).unwrap();
                // (Of an upwind column's multipliers only the two the substitution reads:
                // the pairs store no others.)
                let read = |i: usize, k: usize| !sized.upwind(i) || k == 0 || k == nz - 1;
                let lower = |lu: &BandLu| -> Vec<f64> {
                    let rows = lu.lower_t.chunks_exact(nz).take(lu.m).enumerate();
                    rows.flat_map(|(i, l)| {
                        l.iter()
                            .enumerate()
                            .map(move |(k, &x)| if read(i, k) { x } else { 0.0 })
                    })
                    .collect()
                };
                let bits = |lu: &BandLu| -> Vec<Vec<u64>> {
                    [
                        &lower(lu),
                        &lu.upper_t,
                        &lu.right_t,
                        &lu.inv_pivot,
                        &lu.bottom,
                        &lu.corner,
                    ]
                    .iter()
                    .map(|v| v.iter().map(|x| x.to_bits()).collect())
                    .collect()
                };
                assert!(
                    bits(&sized) == bits(&general),
                    "{nz}x{nc}, {cavitated:?}, groove {groove:?}: the factors differ"
                );
                // Where `top` says a column of U is zero above its diagonal (the back
                // substitution skips it), it is.
                let mut zero_columns = 0;
                for j in 0..sized.m {
                    if sized.top[j] == j {
                        zero_columns += 1;
                        let col = &sized.upper_t[j * nz..(j + 1) * nz];
                        assert!(
                            col[nz.saturating_sub(j)..].iter().all(|&u| u == 0.0),
                            "{nz}x{nc}, {cavitated:?}: column {j} of U is not zero"
                        );
                    }
                }
                assert!(
                    cavitated.is_empty() || zero_columns >= nz,
                    "{nz}x{nc}: none seen"
                );
                // And the substitutions, for one right-hand side and for three.
                let what = format!("{nz}x{nc}, {cavitated:?}, groove {groove:?}");
                assert_same_solves(&sized, &general, 11, &what);
            }
        }
    }

    /// Two factorizations of the same matrix solve random right-hand sides (one, and three
    /// at once; from `seed`) to the same bits.
    fn assert_same_solves(a: &BandLu, b: &BandLu, seed: u64, what: &str) {
        let n = a.dim();
        let mut s = seed;
        let rhs: Vec<f64> = (0..3 * n).map(|_| lcg(&mut s) - 0.5).collect();
        let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        for k in [1, 3] {
            let (mut x1, mut x2) = (rhs[..k * n].to_vec(), rhs[..k * n].to_vec());
            a.solve_many(&mut x1, k);
            b.solve_many(&mut x2, k);
            assert!(bits(&x1) == bits(&x2), "{what}: {k} solves differ");
        }
    }

    thread_local! {
        /// Pivots taken as trivial runs on this thread ([`trivial_run`]).
        pub(super) static TRIVIAL_PIVOTS: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
    }

    #[test]
    fn trivial_runs_give_the_general_paths_solves_to_the_bit() {
        // The runs claim that their pivots' factors are the matrix entries and that they
        // change no other pivot's. Their solves (one right-hand side and three) must be
        // bit-identical to the same kernel's without them, on factors reused from another
        // matrix (stale entries that a run does not write must not be read), and the runs
        // must have been taken: cavitated sectors of several columns and feed grooves.
        for (nz, nc) in [(12, 240), (24, 60), (8, 64), (6, 120), (4, 31)] {
            let pattern = FilmPattern::new(Grid {
                n_axial: nz,
                n_circ: nc,
            })
            .unwrap();
            let mut with = BandLu::default();
            let mut without = BandLu {
                no_runs: true,
                ..BandLu::default()
            };
            let stale = film_like(&pattern, 5, 0..0, None);
            with.factorize(&pattern, &stale).unwrap();
            without.factorize(&pattern, &stale).unwrap();
            for (cavitated, groove) in [
                (nc / 2..nc - 1, Some(nc / 4)),
                (nc / 3..2 * nc / 3, None),
                (1..nc / 2, Some(nc / 2)),
                (nc / 5..nc / 5 + 3, Some(nc - 1)),
            ] {
                let v = film_like(&pattern, (nz * 13 + nc) as u64, cavitated.clone(), groove);
                let before = TRIVIAL_PIVOTS.with(|t| t.get());
                with.factorize(&pattern, &v).unwrap();
                let taken = TRIVIAL_PIVOTS.with(|t| t.get()) - before;
                // (Without a groove the border's columns fill every row: no run applies.)
                assert!(
                    groove.is_none() || taken >= nz,
                    "{nz}x{nc}, {cavitated:?}: no run taken"
                );
                without.factorize(&pattern, &v).unwrap();
                assert_eq!(TRIVIAL_PIVOTS.with(|t| t.get()) - before, taken);
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&with.inv_pivot), bits(&without.inv_pivot));
                let what = format!("{nz}x{nc}, {cavitated:?}, groove {groove:?}");
                assert_same_solves(&with, &without, 17, &what);
                let n = nz * nc;
                let mut s = 17;
                let b: Vec<f64> = (0..n).map(|_| lcg(&mut s) - 0.5).collect();
                let r = residual(
                    &pattern,
                    &v,
                    &{
                        let mut x = b[..n].to_vec();
                        with.solve_in_place(&mut x);
                        x
                    },
                    &b[..n],
                );
                assert!(r < 1e-9, "{nz}x{nc}: residual {r:e}");
            }
        }
    }

    #[test]
    fn rotation_by_copy_is_rotate_left() {
        let mut spill = Vec::new();
        for n in [1, 2, 5, 24, 240] {
            for mid in [0, 1, n / 3, n / 2, n - 1, n] {
                let mut a: Vec<f64> = (0..n).map(|i| i as f64).collect();
                let mut b = a.clone();
                rotate_by_copy(&mut a, mid, &mut spill);
                b.rotate_left(mid % n.max(1));
                assert_eq!(a, b, "n {n}, mid {mid}");
            }
        }
    }

    #[test]
    fn refuses_a_zero_pivot() {
        let pattern = FilmPattern::new(Grid {
            n_axial: 4,
            n_circ: 16,
        })
        .unwrap();
        let mut v = film_like(&pattern, 3, 0..0, None);
        for c in 0..64 {
            v[pattern.slots[c][0]] = 0.0;
        }
        let mut lu = BandLu::default();
        assert!(matches!(
            lu.factorize(&pattern, &v),
            Err(BandRefusal::SmallPivot(_))
        ));
        // Nor is a refused factorization used afterwards.
        let mut x = vec![1.0; 64];
        lu.solve_in_place(&mut x);
        assert!(x.iter().all(|&v| v == 1.0));
        // The next one is not disturbed by the windows the refusal left half used.
        let good = film_like(&pattern, 3, 0..0, None);
        lu.factorize(&pattern, &good).unwrap();
        let mut fresh = BandLu::default();
        fresh.factorize(&pattern, &good).unwrap();
        let b: Vec<f64> = (0..64).map(|i| (i as f64 * 0.37).sin()).collect();
        let (mut x1, mut x2) = (b.clone(), b.clone());
        lu.solve_in_place(&mut x1);
        fresh.solve_in_place(&mut x2);
        assert_eq!(x1, x2);
    }
}
