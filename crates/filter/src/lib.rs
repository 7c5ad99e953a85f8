//! The bootstrap particle filter and the Monte Carlo score η it yields.
//!
//! [`ParticleFilter`] runs one filter over structure-of-arrays [`Particles`] whose
//! propagation evaluates the model's generic `f` on [`Lanes`] batches.
//! [`Experiment`] pairs a model with its truth and keys every run's noise by the
//! seed; [`MonteCarlo`] runs many (set, run) items on its own rayon pool; and
//! [`EtaScore`] turns the runs into η_i, quartiles and η.

mod config;
mod error;
mod experiment;
mod filter;
pub mod lanes;
mod montecarlo;
pub mod normal;
mod particles;
mod resample;
mod score;

pub use config::{FilterConfig, FilterParams};
pub use error::FilterError;
pub use experiment::{Experiment, RunOutcome};
pub use filter::{ParticleFilter, StepOutcome};
pub use lanes::Lanes;
pub use montecarlo::{MonteCarlo, Watch};
pub use particles::Particles;
pub use resample::Resampler;
pub use score::{EtaScore, Normalization, Quartiles, Ranges, quantile_sorted};
