//! The posterior Cramér–Rao bound of the filter's own model along the truth
//! (METHOD.md §14; Tichavský, Muravchik & Nehorai, IEEE TSP 1998, in the conditional
//! form of Zuo, Niu & Varshney, IEEE TSP 2011).
//!
//! The filter's model is the Euler map φ(x) = x + Δt f(x) with additive noise
//! Q = diag(σ_w²) and measurements y = H x + v, R = σ_v² I. Along the truth the
//! bound's information J_k obeys
//! J_{k+1} = Q⁻¹ + Hᵀ R⁻¹ H − Q⁻¹ F_k (J_k + F_kᵀ Q⁻¹ F_k)⁻¹ F_kᵀ Q⁻¹, F_k = ∂φ/∂x at x_k,
//! and P_k = J_k⁻¹ bounds the mean squared error of every estimator of that model.
//! With the study's start (the initial state known, P_0 = 0, J_0 infinite) the
//! covariance form is the one that can start: P⁻ = F P Fᵀ + Q, then the Kalman
//! update with H and R. That recursion is [`Riccati::step`].
//!
//! F_k = I + Δt J(x_k) with J the Jacobian of f by automatic differentiation of
//! the model's own `f` ([`Linearisation::along`]), kept sparse: a step costs
//! O(n · (nnz(J) + n m)) for n states and m measured ones, and the Jacobians,
//! which do not depend on the sensors, are computed once for every set.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt;
use faer::linalg::matmul::matmul;
use faer::sparse::linalg::matmul::sparse_dense_matmul;
use faer::sparse::{SparseRowMat, Triplet};
use faer::{Accum, Mat, Par};
use netobs_dynamics::{Trajectory, VectorField};

use crate::{ObservabilityError, jacobian};

/// The Jacobians J(x_k) of f along a trajectory, each sparse.
#[derive(Debug, Clone)]
pub struct Linearisation {
    n: usize,
    dt: f64,
    jacobians: Vec<SparseRowMat<usize, f64>>,
}

impl Linearisation {
    /// J(x_k) at the samples x_0 … x_{K−1} of `truth` (the steps K of its grid).
    pub fn along<F: VectorField>(f: &F, truth: &Trajectory) -> Result<Self, ObservabilityError> {
        let n = f.dim();
        let steps = truth.len().saturating_sub(1);
        let mut jacobians = Vec::with_capacity(steps);
        let mut entries = Vec::new();
        for x in truth.states().take(steps) {
            let jac = jacobian(f, x)?;
            entries.clear();
            for i in 0..n {
                for j in 0..n {
                    if jac[(i, j)] != 0.0 {
                        entries.push(Triplet::new(i, j, jac[(i, j)]));
                    }
                }
            }
            jacobians.push(SparseRowMat::try_new_from_triplets(n, n, &entries).map_err(|_| {
                ObservabilityError::Decomposition {
                    what: "the sparse Jacobian",
                }
            })?);
        }
        Ok(Linearisation {
            n,
            dt: truth.grid().dt(),
            jacobians,
        })
    }

    /// Number of states n.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// Number of steps K.
    pub fn steps(&self) -> usize {
        self.jacobians.len()
    }

    /// The integration step Δt.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Non-zeros of J at step k.
    pub fn nonzeros(&self, k: usize) -> usize {
        self.jacobians[k].compute_nnz()
    }
}

/// The covariance-form Riccati recursion of the bound for one set of measured
/// states, from P_0 = 0. Sequential faer calls, so its bits do not depend on
/// the thread pool.
pub struct Riccati {
    /// σ_w² per state.
    q: Vec<f64>,
    r: f64,
    measured: Vec<usize>,
    /// P (symmetric).
    p: Mat<f64>,
    /// Scratch: J P; J (J P)ᵀ = J P Jᵀ; H P⁻ (m × n); S⁻¹ H P⁻; S.
    jp: Mat<f64>,
    jpj: Mat<f64>,
    rows: Mat<f64>,
    solved: Mat<f64>,
    s: Mat<f64>,
    memory: MemBuffer,
}

impl std::fmt::Debug for Riccati {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Riccati")
            .field("states", &self.p.nrows())
            .field("measured", &self.measured)
            .finish_non_exhaustive()
    }
}

impl Riccati {
    /// `sigma_w` per state, σ_v, and the measured states (each below n).
    pub fn new(sigma_w: &[f64], sigma_v: f64, measured: &[usize]) -> Result<Self, ObservabilityError> {
        let n = sigma_w.len();
        crate::lie::check_outputs(n, measured)?;
        let m = measured.len();
        let factor = llt::factor::cholesky_in_place_scratch::<f64>(m, Par::Seq, Default::default());
        let solve = llt::solve::solve_in_place_scratch::<f64>(m, n, Par::Seq);
        Ok(Riccati {
            q: sigma_w.iter().map(|s| s * s).collect(),
            r: sigma_v * sigma_v,
            measured: measured.to_vec(),
            p: Mat::zeros(n, n),
            jp: Mat::zeros(n, n),
            jpj: Mat::zeros(n, n),
            rows: Mat::zeros(m, n),
            solved: Mat::zeros(m, n),
            s: Mat::zeros(m, m),
            memory: MemBuffer::new(factor.or(solve)),
        })
    }

    /// The current bound P_k.
    pub fn covariance(&self) -> &Mat<f64> {
        &self.p
    }

    /// One step k → k + 1: P⁻ = F_k P Fᵀ_k + Q with F_k = I + Δt J_k, then the update
    /// P = P⁻ − P⁻ Hᵀ (H P⁻ Hᵀ + R)⁻¹ H P⁻ (symmetrised).
    pub fn step(&mut self, lin: &Linearisation, k: usize) -> Result<(), ObservabilityError> {
        let (n, dt) = (self.p.nrows(), lin.dt);
        let j = lin.jacobians[k].as_ref();
        // F P Fᵀ = P + Δt (J P + (J P)ᵀ) + Δt² J (J P)ᵀ.
        sparse_dense_matmul(self.jp.as_mut(), Accum::Replace, j, self.p.as_ref(), 1.0, Par::Seq);
        sparse_dense_matmul(self.jpj.as_mut(), Accum::Replace, j, self.jp.transpose(), 1.0, Par::Seq);
        for c in 0..n {
            for r in 0..n {
                self.p[(r, c)] += dt * (self.jp[(r, c)] + self.jp[(c, r)]) + dt * dt * self.jpj[(r, c)];
            }
            self.p[(c, c)] += self.q[c];
        }
        let m = self.measured.len();
        if m > 0 {
            // rows = H P⁻, S = H P⁻ Hᵀ + R, solved = S⁻¹ H P⁻, P −= (H P⁻)ᵀ solved.
            for (a, &o) in self.measured.iter().enumerate() {
                for c in 0..n {
                    self.rows[(a, c)] = self.p[(o, c)];
                }
                for (b, &ob) in self.measured.iter().enumerate() {
                    self.s[(a, b)] = self.p[(o, ob)] + if a == b { self.r } else { 0.0 };
                }
            }
            let stack = MemStack::new(&mut self.memory);
            llt::factor::cholesky_in_place(self.s.as_mut(), Default::default(), Par::Seq, stack, Default::default())
                .map_err(|_| ObservabilityError::Decomposition {
                    what: "the bound's innovation covariance (Cholesky)",
                })?;
            self.solved.copy_from(&self.rows);
            llt::solve::solve_in_place(self.s.as_ref(), self.solved.as_mut(), Par::Seq, stack);
            matmul(
                self.p.as_mut(),
                Accum::Add,
                self.rows.transpose(),
                self.solved.as_ref(),
                -1.0,
                Par::Seq,
            );
        }
        for c in 0..n {
            for r in c + 1..n {
                let mean = 0.5 * (self.p[(r, c)] + self.p[(c, r)]);
                self.p[(r, c)] = mean;
                self.p[(c, r)] = mean;
            }
        }
        Ok(())
    }
}

/// The bound along a whole trajectory for one set of measured states: Σ_k P_k,vv
/// over the steps k = 1..K per state v, like a filter run's summed squared errors.
pub fn information_bound(
    lin: &Linearisation,
    sigma_w: &[f64],
    sigma_v: f64,
    measured: &[usize],
) -> Result<Vec<f64>, ObservabilityError> {
    if sigma_w.len() != lin.dim() {
        return Err(ObservabilityError::Dimension {
            what: "sigma_w",
            expected: lin.dim(),
            got: sigma_w.len(),
        });
    }
    let mut riccati = Riccati::new(sigma_w, sigma_v, measured)?;
    let mut sums = vec![0.0; lin.dim()];
    for k in 0..lin.steps() {
        riccati.step(lin, k)?;
        for (v, s) in sums.iter_mut().enumerate() {
            *s += riccati.p[(v, v)];
        }
    }
    if sums.iter().any(|s| !s.is_finite()) {
        return Err(ObservabilityError::NonFinite {
            what: "the information bound (the Riccati recursion overflowed)".into(),
        });
    }
    Ok(sums)
}

/// Flops of one set's bound: K steps of about 4 n nnz(J) + 2 n² m + 4 n².
pub fn bound_cost(lin: &Linearisation, measured: usize) -> f64 {
    let n = lin.dim() as f64;
    let nnz = (0..lin.steps()).map(|k| lin.nonzeros(k) as f64).sum::<f64>() / lin.steps().max(1) as f64;
    lin.steps() as f64 * (4.0 * n * nnz + 2.0 * n * n * measured as f64 + 4.0 * n * n)
}
