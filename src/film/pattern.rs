//! The film's fixed sparsity pattern and symbolic LU, built once per grid and shared.

use super::{FilmError, Grid};
use faer::sparse::linalg::lu::{factorize_symbolic_lu, LuSymbolicParams, SymbolicLu};
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::SymbolicSparseColMat;
use std::sync::{Arc, OnceLock};

/// Slot of a Jacobian entry within a column: the diagonal and the four neighbours.
pub(crate) const SELF: usize = 0;
/// Row of the cell upstream in θ (j − 1).
pub(crate) const JM: usize = 1;
/// Row of the cell downstream in θ (j + 1).
pub(crate) const JP: usize = 2;
/// Row of the axial neighbour k − 1.
pub(crate) const KM: usize = 3;
/// Row of the axial neighbour k + 1.
pub(crate) const KP: usize = 4;
/// Marker of an absent entry (axial edge).
pub(crate) const NONE: usize = usize::MAX;

/// Grid topology, the 5-point sparsity pattern (periodic in θ) and its symbolic LU.
///
/// Cells are numbered `c = j·n_axial + k` (axial index fastest), so the matrix is
/// block-cyclic-tridiagonal with `n_axial`-wide blocks. The pattern does not depend on the
/// cavitation set or on the supply cells (rows of supply cells keep explicit zeros), so one
/// symbolic factorization serves every solve on this grid.
#[derive(Debug)]
pub struct FilmPattern {
    pub(crate) grid: Grid,
    pub(crate) symbolic: SymbolicSparseColMat<usize>,
    /// faer's symbolic LU of the pattern, built on the first general (non-band) factorization:
    /// the band LU ([`super::band`]) serves every rigid film, and this analysis was half of a
    /// workspace's set-up (6 of 11 ms on 24 × 240, BENCHMARKS.md session 35).
    lu_symbolic: OnceLock<SymbolicLu<usize>>,
    /// For column c, the value index of (row = neighbour d of c, col = c), d in SELF..=KP.
    pub(crate) slots: Vec<[usize; 5]>,
    /// Neighbour cell indices [self, jm, jp, km, kp] (NONE at axial edges).
    pub(crate) neighbours: Vec<[usize; 5]>,
    /// The pattern of the axial half grid (n_axial/2 × n_circ) used by mirror-symmetric
    /// solves, built on first use and shared by every solver that shares this pattern.
    half: OnceLock<Arc<FilmPattern>>,
}

impl FilmPattern {
    /// Builds the pattern (its symbolic LU waits for its first use, [`Self::lu_symbolic`]).
    pub fn new(grid: Grid) -> Result<Self, FilmError> {
        let (nz, nc) = (grid.n_axial, grid.n_circ);
        let n = nz * nc;
        let mut neighbours = Vec::with_capacity(n);
        for j in 0..nc {
            for k in 0..nz {
                let c = j * nz + k;
                let jm = ((j + nc - 1) % nc) * nz + k;
                let jp = ((j + 1) % nc) * nz + k;
                let km = if k > 0 { c - 1 } else { NONE };
                let kp = if k + 1 < nz { c + 1 } else { NONE };
                neighbours.push([c, jm, jp, km, kp]);
            }
        }
        // Column c holds rows {c and its neighbours}: the pattern is structurally symmetric.
        let mut col_ptr = Vec::with_capacity(n + 1);
        let mut row_idx = Vec::with_capacity(5 * n);
        let mut slots = vec![[NONE; 5]; n];
        col_ptr.push(0usize);
        for c in 0..n {
            let mut rows: Vec<(usize, usize)> = neighbours[c]
                .iter()
                .enumerate()
                .filter(|(_, &r)| r != NONE)
                .map(|(d, &r)| (r, d))
                .collect();
            rows.sort_unstable();
            for (r, d) in rows {
                slots[c][d] = row_idx.len();
                row_idx.push(r);
            }
            col_ptr.push(row_idx.len());
        }
        let symbolic = SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx);
        Ok(Self {
            grid,
            symbolic,
            lu_symbolic: OnceLock::new(),
            slots,
            neighbours,
            half: OnceLock::new(),
        })
    }

    /// faer's symbolic LU of the pattern (forced supernodal: about 4× faster numeric
    /// factorizations on this matrix than faer's automatic choice, rust-notes.md), analysed
    /// on the first call and shared by every solver on this pattern.
    pub(crate) fn lu_symbolic(&self) -> Result<&SymbolicLu<usize>, FilmError> {
        if let Some(s) = self.lu_symbolic.get() {
            return Ok(s);
        }
        let built = factorize_symbolic_lu(
            self.symbolic.as_ref(),
            LuSymbolicParams {
                supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
                ..Default::default()
            },
        )
        .map_err(|e| FilmError::Factorization(format!("{e:?}")))?;
        // Another thread may have won the race: either analysis is the same.
        let _ = self.lu_symbolic.set(built);
        Ok(self.lu_symbolic.get().expect("set just above"))
    }

    /// Runs faer's symbolic LU analysis of the pattern now rather than on the first general
    /// factorization (a solver that needs it pays it then; for benches and warm-up).
    pub fn analyse_general_lu(&self) -> Result<(), FilmError> {
        self.lu_symbolic().map(|_| ())
    }

    /// [`Self::lu_symbolic`] where a general factorization on this pattern has succeeded
    /// (which analysed it): the solves with its factors.
    pub(crate) fn lu_symbolic_analysed(&self) -> &SymbolicLu<usize> {
        self.lu_symbolic
            .get()
            .expect("general LU factors exist only after the pattern's symbolic analysis")
    }

    /// The pattern of the mirror half grid (`n_axial/2` cells across, the same around): the
    /// 5-point pattern of a grid whose last axial row has no neighbour beyond it, which is
    /// what a symmetry face (zero flux) needs. Built once per shared full pattern.
    pub(crate) fn mirror_half(&self) -> Result<Arc<FilmPattern>, FilmError> {
        if let Some(h) = self.half.get() {
            return Ok(h.clone());
        }
        let built = Arc::new(FilmPattern::new(Grid {
            n_axial: self.grid.n_axial / 2,
            n_circ: self.grid.n_circ,
        })?);
        // Another thread may have won the race: use whichever was stored.
        let _ = self.half.set(built.clone());
        Ok(self.half.get().cloned().unwrap_or(built))
    }

    /// The grid this pattern belongs to.
    pub fn grid(&self) -> Grid {
        self.grid
    }

    /// The Jacobian's sparsity pattern (compressed columns; the solver's values follow it).
    pub fn symbolic(&self) -> faer::sparse::SymbolicSparseColMatRef<'_, usize> {
        self.symbolic.as_ref()
    }

    /// Number of stored entries of the Jacobian.
    pub fn nnz(&self) -> usize {
        self.symbolic.row_idx().len()
    }
}
