//! Reuse of a (possibly stale) sparse LU across Newton iterations and solves: the LU of an
//! earlier Jacobian preconditions BiCGSTAB (faer's) on the current one. While the cavitation
//! set and the journal position change little, a few preconditioned iterations replace a fresh
//! numeric factorization (the unit of cost of the whole project).

use faer::dyn_stack::{MemStack, StackReq};
use faer::matrix_free::bicgstab::{bicgstab, bicgstab_scratch, BicgParams};
use faer::matrix_free::{IdentityPrecond, InitialGuessStatus, LinOp, Precond};
use faer::sparse::linalg::lu::{LuRef, SymbolicLu};
use faer::sparse::SparseColMatRef;
use faer::{Conj, MatMut, MatRef, Par};

/// An LU factorization used as a preconditioner.
#[derive(Debug, Clone, Copy)]
pub(crate) struct LuPrecond<'a> {
    pub lu: LuRef<'a, usize, f64>,
    pub symbolic: &'a SymbolicLu<usize>,
}

impl LinOp<f64> for LuPrecond<'_> {
    fn apply_scratch(&self, rhs_ncols: usize, par: Par) -> StackReq {
        self.symbolic.solve_in_place_scratch::<f64>(rhs_ncols, par)
    }
    fn nrows(&self) -> usize {
        self.symbolic.nrows()
    }
    fn ncols(&self) -> usize {
        self.symbolic.ncols()
    }
    fn apply(
        &self,
        mut out: MatMut<'_, f64>,
        rhs: MatRef<'_, f64>,
        par: Par,
        stack: &mut MemStack,
    ) {
        out.copy_from(rhs);
        self.lu.solve_in_place_with_conj(Conj::No, out, par, stack);
    }
    fn conj_apply(
        &self,
        out: MatMut<'_, f64>,
        rhs: MatRef<'_, f64>,
        par: Par,
        stack: &mut MemStack,
    ) {
        self.apply(out, rhs, par, stack);
    }
}

impl Precond<f64> for LuPrecond<'_> {
    fn apply_in_place_scratch(&self, rhs_ncols: usize, par: Par) -> StackReq {
        self.symbolic.solve_in_place_scratch::<f64>(rhs_ncols, par)
    }
    fn apply_in_place(&self, rhs: MatMut<'_, f64>, par: Par, stack: &mut MemStack) {
        self.lu.solve_in_place_with_conj(Conj::No, rhs, par, stack);
    }
    fn conj_apply_in_place(&self, rhs: MatMut<'_, f64>, par: Par, stack: &mut MemStack) {
        self.apply_in_place(rhs, par, stack);
    }
}

/// Workspace size for [`preconditioned_solve`] with up to `ncols` right-hand sides, the
/// general LU on `symbolic` as the preconditioner, or (`None`) one without a workspace of its
/// own (the band LU's).
pub(crate) fn scratch(
    symbolic: Option<&SymbolicLu<usize>>,
    a: SparseColMatRef<'_, usize, f64>,
    ncols: usize,
) -> StackReq {
    let identity = IdentityPrecond { dim: a.nrows() };
    // The preconditioner's scratch does not depend on its numeric values.
    match symbolic {
        Some(symbolic) => bicgstab_scratch(identity, ScratchOnly(symbolic), a, ncols, Par::Seq),
        None => bicgstab_scratch(identity, identity, a, ncols, Par::Seq),
    }
}

/// Stand-in with the preconditioner's workspace layout (for sizing only).
#[derive(Debug)]
struct ScratchOnly<'a>(&'a SymbolicLu<usize>);
impl LinOp<f64> for ScratchOnly<'_> {
    fn apply_scratch(&self, rhs_ncols: usize, par: Par) -> StackReq {
        self.0.solve_in_place_scratch::<f64>(rhs_ncols, par)
    }
    fn nrows(&self) -> usize {
        self.0.nrows()
    }
    fn ncols(&self) -> usize {
        self.0.ncols()
    }
    fn apply(&self, _: MatMut<'_, f64>, _: MatRef<'_, f64>, _: Par, _: &mut MemStack) {}
    fn conj_apply(&self, _: MatMut<'_, f64>, _: MatRef<'_, f64>, _: Par, _: &mut MemStack) {}
}
impl Precond<f64> for ScratchOnly<'_> {
    fn apply_in_place_scratch(&self, rhs_ncols: usize, par: Par) -> StackReq {
        self.0.solve_in_place_scratch::<f64>(rhs_ncols, par)
    }
}

/// Solves `a·x = b` by BiCGSTAB right-preconditioned with `precond` (faer's sparse LU or the
/// film's band LU, [`super::band::BandPrecond`]); `x` starts at zero.
/// Returns the iteration count, or `None` if the tolerance was not reached in `max_iters`.
pub(crate) fn preconditioned_solve(
    a: SparseColMatRef<'_, usize, f64>,
    precond: impl Precond<f64>,
    b: MatRef<'_, f64>,
    x: MatMut<'_, f64>,
    rel_tolerance: f64,
    max_iters: usize,
    stack: &mut MemStack,
) -> Option<usize> {
    // Start from x = 0 but say "maybe non-zero": faer 0.24.4's bicgstab leaves its residual
    // vector uninitialised when told the initial guess is zero (it only sets r = b − A·x in the
    // other branch), so the zero guess is passed explicitly.
    let mut x = x;
    x.fill(0.0);
    let params = BicgParams::<f64> {
        initial_guess: InitialGuessStatus::MaybeNonZero,
        rel_tolerance,
        max_iters,
        ..Default::default()
    };
    let n = a.nrows();
    let res = bicgstab(
        x,
        IdentityPrecond { dim: n },
        precond,
        a,
        b,
        params,
        |_| {},
        Par::Seq,
        stack,
    );
    if std::env::var_os("LUBEOPT_TRACE").is_some() {
        eprintln!("bicgstab: {res:?}");
    }
    res.ok().map(|info| info.iter_count)
}
