//! Vector fields of oscillator networks and chaotic benchmarks, the integrators that
//! advance them, the measurement model, and the random streams every draw comes from.
//!
//! The one abstraction is [`VectorField`]: ẋ = f(x) written once, generic over
//! [`Scalar`], so the truth simulator (RK4 in `f64`), the particle filter (Euler with
//! noise passed in, over a batch-of-particles scalar) and the observability measures
//! (automatic differentiation) all run the same `f`.
#![forbid(unsafe_code)]

mod chaotic;
mod error;
mod expr;
mod field;
mod file_model;
mod integrate;
mod kuramoto;
mod measure;
mod model;
mod modelfile;
mod network;
mod program;
mod rossler;
mod scalar;
pub mod stream;

pub use chaotic::ChaoticSystem;
pub use error::DynamicsError;
pub use field::{StateLayout, VectorField};
pub use file_model::FileModel;
pub use integrate::{Euler, Rk4, TimeGrid, Trajectory, simulate};
pub use kuramoto::{Frequencies, Kuramoto, KuramotoParams, REFERENCE_OMEGA};
pub use measure::{Measurement, Sensor, SensorSet, VarMask};
pub use model::{Model, NodeParameter};
pub use modelfile::{
    Aggregate, Arrange, Initial, MAX_VARIABLES, ModelDefaults, ModelSpec, NodeParameterSpec, NormalizeDefault,
    Symmetry, Values,
};
pub use network::Adjacency;
pub use rossler::{CouplingVariable, RosslerNetwork, RosslerParams};
pub use scalar::{Scalar, nan_max, nan_min};
