//! Observability measures for networks of dynamical systems (METHOD.md §5).
//!
//! - **δ_o**: the observability matrix O(x) stacks ∇L_f^j h_o, j = 0..n−1, for every
//!   measured state o; δ_o(x) = |λ_min(OᵀO)/λ_max(OᵀO)|, also as (σ_min/σ_max)², and
//!   its time average along a trajectory. The derivatives come from Taylor-mode
//!   automatic differentiation ([`Jet`]) of the same generic vector field the simulator
//!   runs, so every [`VectorField`](netobs_dynamics::VectorField) gets δ_o for free.
//! - **Gramian**: W = Σ_k Φ_kᵀ CᵀC Φ_k Δt along the truth, Φ the state-transition matrix
//!   of the RK4 step's tangent map.
//! - **Structural observability**: reachability and generic rank on the dependency
//!   graph of the Jacobian's sparsity pattern, and the minimum number of sensors.
//! - **The information bound**: the posterior Cramér–Rao bound of the filter's own
//!   Euler model along the truth (METHOD.md §14), a Riccati recursion on the sparse
//!   Jacobians, no particles.
//!
//! Eigenvalues and singular values are faer's. Results never contain NaN: non-finite
//! inputs or overflowing derivatives are reported as errors.
#![forbid(unsafe_code)]

mod bound;
mod error;
mod gramian;
mod jet;
mod lie;
mod linalg;
mod structural;

pub use bound::{Linearisation, Riccati, bound_cost, information_bound};
pub use error::ObservabilityError;
pub use gramian::{Gramian, gramian};
pub use jet::{Jet, Tape};
pub use lie::{
    GlobalDeltaO, LieDerivatives, LocalDeltaO, delta_o, global_delta_o, jacobian, lie_derivatives,
    observability_matrix, resolution,
};
pub use structural::{DependencyGraph, SPARSITY_PROBES, StructuralCheck};
