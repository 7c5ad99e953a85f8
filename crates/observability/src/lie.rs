//! Lie derivatives by Taylor-mode AD, the observability matrix and δ_o.
//!
//! Along the flow ẋ = f(x), x(0) = x₀, the Taylor coefficients of x(t) obey
//! x_[k+1] = f(x)_[k] / (k + 1); evaluating f on the series truncated at degree k gives
//! f(x)_[k] exactly, as jets carrying ∂/∂x₀. For the output h(x) = x_o,
//! L_f^j h(x₀) = dʲ/dtʲ x_o(0) = j! · x_o,[j], and ∇L_f^j h(x₀) is j! times its dual part.

use faer::Mat;
use netobs_dynamics::{Trajectory, VectorField};
use rayon::prelude::*;

use crate::ObservabilityError;
use crate::jet::{Jet, Tape};
use crate::linalg::{gram, singular_values, symmetric_eigenvalues};

/// Lie derivatives of the measured states and their gradients at one state.
#[derive(Debug, Clone, PartialEq)]
pub struct LieDerivatives {
    /// L_f^j h_o(x) in row j·m + o (m outputs, in the order given).
    pub values: Vec<f64>,
    /// ∇L_f^j h_o(x) in row j·m + o, one column per state variable.
    pub gradients: Mat<f64>,
}

/// L_f^j h_o and ∇L_f^j h_o for j = 0..`orders` and every measured state o.
pub fn lie_derivatives<F: VectorField>(
    f: &F,
    x: &[f64],
    outputs: &[usize],
    orders: usize,
) -> Result<LieDerivatives, ObservabilityError> {
    check_state(f, x)?;
    check_outputs(f.dim(), outputs)?;
    let n = f.dim();
    let m = outputs.len();
    let (series, len) = flow_series(f, x, orders.saturating_sub(1));
    let w = n + 1;
    let mut values = vec![0.0; orders * m];
    let mut gradients = Mat::zeros(orders * m, n);
    let mut factorial = 1.0;
    for j in 0..orders {
        if j > 0 {
            factorial *= j as f64;
        }
        for (r, &o) in outputs.iter().enumerate() {
            let row = j * m + r;
            let coef = &series[o * len + j * w..o * len + (j + 1) * w];
            values[row] = factorial * coef[0];
            for c in 0..n {
                gradients[(row, c)] = factorial * coef[1 + c];
            }
        }
    }
    let finite = values.iter().all(|v| v.is_finite())
        && (0..gradients.nrows()).all(|r| (0..n).all(|c| gradients[(r, c)].is_finite()));
    if !finite {
        return Err(ObservabilityError::NonFinite {
            what: format!("a Lie derivative of order below {orders}"),
        });
    }
    Ok(LieDerivatives { values, gradients })
}

/// The observability matrix O(x): rows ∇L_f^j h_o, j = 0..n−1, row j·m + o.
pub fn observability_matrix<F: VectorField>(
    f: &F,
    x: &[f64],
    outputs: &[usize],
) -> Result<Mat<f64>, ObservabilityError> {
    Ok(lie_derivatives(f, x, outputs, f.dim())?.gradients)
}

/// The Jacobian ∂f_i/∂x_j at `x` (forward mode: degree-0 jets).
pub fn jacobian<F: VectorField>(f: &F, x: &[f64]) -> Result<Mat<f64>, ObservabilityError> {
    check_state(f, x)?;
    let n = f.dim();
    let tape = Tape::new(0, n);
    let mut block = vec![0.0; n + 1];
    let xs: Vec<Jet<'_>> = (0..n)
        .map(|i| {
            block.fill(0.0);
            block[0] = x[i];
            block[1 + i] = 1.0;
            tape.jet(&block)
        })
        .collect();
    let dx = f.eval_alloc(&xs);
    let mut jac = Mat::zeros(n, n);
    for (i, d) in dx.into_iter().enumerate() {
        tape.read(d, &mut block);
        for j in 0..n {
            if !block[1 + j].is_finite() {
                return Err(ObservabilityError::NonFinite {
                    what: format!("∂f_{i}/∂x_{j}"),
                });
            }
            jac[(i, j)] = block[1 + j];
        }
    }
    Ok(jac)
}

/// Coefficient blocks (layout of [`Tape`]) of x(t) to degree `degree`, one per state,
/// and the block length.
fn flow_series<F: VectorField>(f: &F, x: &[f64], degree: usize) -> (Vec<f64>, usize) {
    let n = f.dim();
    let mut tape = Tape::new(degree, n);
    let len = tape.block_len();
    let w = n + 1;
    let mut series = vec![0.0; n * len];
    for i in 0..n {
        series[i * len] = x[i];
        series[i * len + 1 + i] = 1.0;
    }
    let mut block = vec![0.0; len];
    for k in 0..degree {
        tape.clear(k);
        let xs: Vec<Jet<'_>> = series.chunks_exact(len).map(|b| tape.jet(b)).collect();
        for (i, d) in f.eval_alloc(&xs).into_iter().enumerate() {
            tape.read(d, &mut block);
            let next = &mut series[i * len + (k + 1) * w..i * len + (k + 2) * w];
            for (t, v) in next.iter_mut().zip(&block[k * w..(k + 1) * w]) {
                *t = v / (k + 1) as f64;
            }
        }
    }
    (series, len)
}

fn check_state<F: VectorField>(f: &F, x: &[f64]) -> Result<(), ObservabilityError> {
    if x.len() != f.dim() {
        return Err(ObservabilityError::Dimension {
            what: "the state",
            expected: f.dim(),
            got: x.len(),
        });
    }
    if x.iter().any(|v| !v.is_finite()) {
        return Err(ObservabilityError::NonFinite {
            what: "the state".into(),
        });
    }
    Ok(())
}

pub(crate) fn check_outputs(dim: usize, outputs: &[usize]) -> Result<(), ObservabilityError> {
    if outputs.is_empty() {
        return Err(ObservabilityError::NoOutputs);
    }
    match outputs.iter().find(|&&o| o >= dim) {
        Some(&index) => Err(ObservabilityError::StateIndex { index, dim }),
        None => Ok(()),
    }
}

/// Smallest eigenvalue ratio f64 resolves for a matrix O with `rows` rows: 10 · rows · ε.
///
/// Forming OᵀO and its eigendecomposition each perturb λ_min by about rows · ε · λ_max,
/// so |λ_min/λ_max| below this bound is rounding noise. The SVD form is resolved when
/// σ_min/σ_max (not its square) exceeds the same bound.
pub fn resolution(rows: usize) -> f64 {
    10.0 * rows as f64 * f64::EPSILON
}

/// δ_o at one state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalDeltaO {
    /// |λ_min/λ_max| of OᵀO (faer's self-adjoint eigendecomposition).
    pub eig: f64,
    /// (σ_min/σ_max)² from faer's SVD of O: the same quantity, far more accurate.
    pub svd: f64,
    /// `eig` exceeds [`resolution`] (otherwise it is rounding noise, ≈ 0).
    pub resolvable: bool,
    /// σ_min/σ_max exceeds [`resolution`].
    pub svd_resolvable: bool,
}

/// δ_o(x) = |λ_min(OᵀO)/λ_max(OᵀO)| ∈ [0, 1] for the measured states `outputs`.
pub fn delta_o<F: VectorField>(f: &F, x: &[f64], outputs: &[usize]) -> Result<LocalDeltaO, ObservabilityError> {
    let o = observability_matrix(f, x, outputs)?;
    let tau = resolution(o.nrows());
    let lambda = symmetric_eigenvalues(gram(o.as_ref()).as_ref())?;
    let sigma = singular_values(o.as_ref())?;
    let ratio = |lo: f64, hi: f64| if hi > 0.0 { (lo / hi).abs() } else { 0.0 };
    let eig = ratio(lambda[0], lambda[lambda.len() - 1]);
    let sigma_ratio = ratio(sigma[sigma.len() - 1], sigma[0]);
    Ok(LocalDeltaO {
        eig,
        svd: sigma_ratio * sigma_ratio,
        resolvable: eig > tau,
        svd_resolvable: sigma_ratio > tau,
    })
}

/// Time average of δ_o along a trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GlobalDeltaO {
    /// Mean of the eigenvalue form over the samples.
    pub delta_o: f64,
    /// Mean of the SVD form over the samples.
    pub delta_o_svd: f64,
    /// `delta_o` exceeds [`resolution`]: each sample errs by at most that much, so a
    /// mean above it is not noise.
    pub resolvable: bool,
    /// The square root of `delta_o_svd` exceeds [`resolution`].
    pub svd_resolvable: bool,
    /// Fraction of the samples whose own eigenvalue form is resolvable.
    pub resolvable_fraction: f64,
    /// Number of samples averaged.
    pub samples: usize,
}

/// δ_o averaged over samples `transient_steps`, `transient_steps + stride`, … of the
/// trajectory. Samples are evaluated in parallel and summed in order, so the result
/// does not depend on the thread count.
pub fn global_delta_o<F: VectorField>(
    f: &F,
    trajectory: &Trajectory,
    outputs: &[usize],
    transient_steps: usize,
    stride: usize,
) -> Result<GlobalDeltaO, ObservabilityError> {
    if trajectory.dim() != f.dim() {
        return Err(ObservabilityError::Dimension {
            what: "the trajectory",
            expected: f.dim(),
            got: trajectory.dim(),
        });
    }
    check_outputs(f.dim(), outputs)?;
    if stride == 0 {
        return Err(ObservabilityError::Sampling {
            reason: "the stride must be at least 1".into(),
        });
    }
    if transient_steps >= trajectory.len() {
        return Err(ObservabilityError::Sampling {
            reason: format!(
                "the transient ({transient_steps} steps) covers the whole trajectory ({} samples)",
                trajectory.len()
            ),
        });
    }
    let indices: Vec<usize> = (transient_steps..trajectory.len()).step_by(stride).collect();
    let locals = indices
        .par_iter()
        .map(|&k| {
            delta_o(f, trajectory.state(k), outputs).map_err(|e| match e {
                ObservabilityError::NonFinite { what } => ObservabilityError::NonFinite {
                    what: format!("{what} at sample {k} (t = {})", trajectory.time(k)),
                },
                other => other,
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let count = locals.len() as f64;
    let (mut eig, mut svd, mut resolved) = (0.0, 0.0, 0usize);
    for l in &locals {
        eig += l.eig;
        svd += l.svd;
        resolved += usize::from(l.resolvable);
    }
    let tau = resolution(outputs.len() * f.dim());
    let (eig, svd) = (eig / count, svd / count);
    Ok(GlobalDeltaO {
        delta_o: eig,
        delta_o_svd: svd,
        resolvable: eig > tau,
        svd_resolvable: svd.sqrt() > tau,
        resolvable_fraction: resolved as f64 / count,
        samples: locals.len(),
    })
}
