//! The faer decompositions the measures need, run sequentially so that results are
//! bit-identical whatever the thread pool (samples are spread over rayon instead).

use faer::diag::Diag;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::evd::{self, ComputeEigenvectors};
use faer::linalg::matmul::matmul;
use faer::linalg::svd::{self, ComputeSvdVectors};
use faer::{Accum, Mat, MatRef, Par};

use crate::ObservabilityError;

/// Eigenvalues of the symmetric matrix `a` (lower triangle read), ascending.
pub(crate) fn symmetric_eigenvalues(a: MatRef<'_, f64>) -> Result<Vec<f64>, ObservabilityError> {
    let n = a.nrows();
    let mut s = Diag::<f64>::zeros(n);
    let mut mem = MemBuffer::new(evd::self_adjoint_evd_scratch::<f64>(
        n,
        ComputeEigenvectors::No,
        Par::Seq,
        Default::default(),
    ));
    evd::self_adjoint_evd(
        a,
        s.as_mut(),
        None,
        Par::Seq,
        MemStack::new(&mut mem),
        Default::default(),
    )
    .map_err(|_| ObservabilityError::Decomposition {
        what: "symmetric eigendecomposition",
    })?;
    Ok(s.column_vector().iter().copied().collect())
}

/// Singular values of `a`, descending.
pub(crate) fn singular_values(a: MatRef<'_, f64>) -> Result<Vec<f64>, ObservabilityError> {
    let (m, n) = a.shape();
    let mut s = Diag::<f64>::zeros(m.min(n));
    let mut mem = MemBuffer::new(svd::svd_scratch::<f64>(
        m,
        n,
        ComputeSvdVectors::No,
        ComputeSvdVectors::No,
        Par::Seq,
        Default::default(),
    ));
    svd::svd(
        a,
        s.as_mut(),
        None,
        None,
        Par::Seq,
        MemStack::new(&mut mem),
        Default::default(),
    )
    .map_err(|_| ObservabilityError::Decomposition {
        what: "singular value decomposition",
    })?;
    Ok(s.column_vector().iter().copied().collect())
}

/// The Gram matrix aᵀa.
pub(crate) fn gram(a: MatRef<'_, f64>) -> Mat<f64> {
    let mut g = Mat::zeros(a.ncols(), a.ncols());
    matmul(g.as_mut(), Accum::Replace, a.transpose(), a, 1.0, Par::Seq);
    g
}
