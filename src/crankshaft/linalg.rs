//! Small dense helpers on nalgebra matrices: sub-matrices, SPD solves, the generalised symmetric
//! eigenproblem, and the static solution on rigid (restrained) DOFs.

use nalgebra::{Cholesky, DMatrix, DVector, Dyn, SymmetricEigen};

use super::CrankshaftError;

/// `a[rows, cols]`.
pub(crate) fn sub(a: &DMatrix<f64>, rows: &[usize], cols: &[usize]) -> DMatrix<f64> {
    DMatrix::from_fn(rows.len(), cols.len(), |i, j| a[(rows[i], cols[j])])
}

/// `0.5·(a + aᵀ)`: removes the round-off asymmetry of congruence products.
pub(crate) fn symmetrize(a: &DMatrix<f64>) -> DMatrix<f64> {
    (a + a.transpose()) * 0.5
}

/// Cholesky factor of a symmetric positive-definite matrix, or `Singular { context }`.
pub(crate) fn cholesky(
    a: &DMatrix<f64>,
    context: &'static str,
) -> Result<Cholesky<f64, Dyn>, CrankshaftError> {
    Cholesky::new(a.clone()).ok_or(CrankshaftError::Singular { context })
}

/// Generalised symmetric eigenproblem `K φ = λ M φ` with M positive definite (K may be
/// singular): with M = LLᵀ, the standard problem `L⁻¹KL⁻ᵀ y = λ y`, φ = L⁻ᵀ y. Eigenvalues
/// ascending, eigenvectors M-orthonormal (φᵀMφ = I) in the columns.
pub(crate) fn generalized_eigen(
    k: &DMatrix<f64>,
    m: &DMatrix<f64>,
    context: &'static str,
) -> Result<(Vec<f64>, DMatrix<f64>), CrankshaftError> {
    let n = k.nrows();
    if n == 0 {
        return Ok((Vec::new(), DMatrix::zeros(0, 0)));
    }
    let chol = cholesky(m, context)?;
    let l = chol.l();
    let singular = CrankshaftError::Singular { context };
    let x = l.solve_lower_triangular(k).ok_or(singular.clone())?; // L⁻¹K
    let a = l
        .solve_lower_triangular(&x.transpose())
        .ok_or(singular.clone())?; // L⁻¹(L⁻¹K)ᵀ = L⁻¹KL⁻ᵀ
    let (values, y) = symmetric_eigen(&symmetrize(&a));
    let phi = l.transpose().solve_upper_triangular(&y).ok_or(singular)?;
    Ok((values, phi))
}

/// Eigenvalues (ascending) and orthonormal eigenvectors (columns) of a symmetric matrix.
///
/// nalgebra's implicit QR. Not faer's `self_adjoint_evd`: in faer 0.24.4 its eigenvector path
/// returned eigenvalues 2 % wrong (residual ‖Au − λu‖ ≈ 6λ) on a 320 × 320 matrix of norm 8e12
/// from this module, while its eigenvalues-only path and the same matrix scaled to unit norm
/// were right.
fn symmetric_eigen(a: &DMatrix<f64>) -> (Vec<f64>, DMatrix<f64>) {
    let n = a.nrows();
    let eig = SymmetricEigen::new(a.clone());
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&i, &j| eig.eigenvalues[i].total_cmp(&eig.eigenvalues[j]));
    let values = order.iter().map(|&i| eig.eigenvalues[i]).collect();
    let vectors = DMatrix::from_fn(n, n, |r, c| eig.eigenvectors[(r, order[c])]);
    (values, vectors)
}

/// Natural frequencies f = √λ/2π (Hz) of `K φ = λ M φ`, ascending; eigenvalues that round-off
/// made slightly negative (rigid-body modes) give 0.
pub(crate) fn frequencies_hz(
    k: &DMatrix<f64>,
    m: &DMatrix<f64>,
    context: &'static str,
) -> Result<Vec<f64>, CrankshaftError> {
    let (lam, _) = generalized_eigen(k, m, context)?;
    Ok(lam
        .into_iter()
        .map(|l| l.max(0.0).sqrt() / (2.0 * std::f64::consts::PI))
        .collect())
}

/// Static solution of `K u = f + R` with `u = 0` on `restrained` (R ≠ 0 only there). Returns
/// u and, per restrained DOF in the given order, the force the structure puts on the support,
/// −R = f − K u.
pub(crate) fn solve_restrained(
    k: &DMatrix<f64>,
    f: &DVector<f64>,
    restrained: &[usize],
    context: &'static str,
) -> Result<(DVector<f64>, Vec<f64>), CrankshaftError> {
    let n = k.nrows();
    let mut is_r = vec![false; n];
    for &r in restrained {
        is_r[r] = true;
    }
    let free: Vec<usize> = (0..n).filter(|&i| !is_r[i]).collect();
    let kff = sub(k, &free, &free);
    let ff = DVector::from_fn(free.len(), |i, _| f[free[i]]);
    let uf = cholesky(&kff, context)?.solve(&ff);
    let mut u = DVector::zeros(n);
    for (i, &d) in free.iter().enumerate() {
        u[d] = uf[i];
    }
    let ku = k * &u;
    let loads = restrained.iter().map(|&r| f[r] - ku[r]).collect();
    Ok((u, loads))
}
