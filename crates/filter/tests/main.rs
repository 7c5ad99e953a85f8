//! The filter's integration tests, one binary (one link, one instantiation of the
//! filters for each model the tests share): the particle and ensemble Kalman
//! filters against the exact Kalman filter, and model files through the filter.

mod common;
mod ensemble;
mod filter;
mod model_files;
