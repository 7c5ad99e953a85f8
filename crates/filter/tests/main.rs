//! The filter's integration tests, one binary (one link, one instantiation of the
//! filters for each model the tests share): the particle filter against the exact
//! Kalman filter and the ensemble Kalman filter, and model files through the filter.

mod common;
mod ensemble;
mod filter;
mod model_files;
