//! The bootstrap particle filter, the ensemble Kalman filter, and the Monte Carlo
//! score η they yield.
//!
//! [`EnsembleKalman`] (METHOD.md §12) shares the particles' propagation and replaces
//! the weights by a localised Kalman update. [`ParticleFilter`] runs one filter over structure-of-arrays [`Particles`] whose
//! propagation evaluates the model's generic `f` on [`Lanes`] batches (f64, or
//! [`Lanes32`] at [`Precision::F32`]).
//! [`InnovationTests`] check a filter's noise levels against the data on its
//! innovations.
//! [`Experiment`] pairs a model with its truth and keys every run's noise by the
//! seed; [`MonteCarlo`] runs many (set, run) items on its own rayon pool; and
//! [`EtaScore`] turns the runs into η_i, quartiles and η.

mod aligned;
mod config;
mod dots;
mod ensemble;
mod error;
mod experiment;
mod filter;
mod gather;
mod innovations;
pub mod lanes;
mod lanes32;
mod montecarlo;
pub mod normal;
mod particles;
pub mod precision;
mod resample;
mod score;
pub mod weights;

pub use config::{FilterConfig, FilterKind, FilterParams, ProcessNoise};
pub use ensemble::{EnsembleKalman, HopDistances, gaspari_cohn};
pub use error::FilterError;
pub use experiment::{Degeneracy, Experiment, RunOutcome};
pub use filter::{ParticleFilter, Prediction, StepOutcome};
pub use innovations::{InnovationTests, chi_squared_p_value};
pub use lanes::{Lanes, Lanes32};
pub use montecarlo::{MonteCarlo, Watch};
pub use particles::Particles;
pub use precision::{Batch, Precision};
pub use resample::Resampler;
pub use score::{
    COLLAPSED_NORM, EtaScore, Normalization, OVERCONFIDENT_SPREAD_RATIO, Quartiles, Ranges, collapsed_norms,
    node_nrmse, quantile_sorted,
};
