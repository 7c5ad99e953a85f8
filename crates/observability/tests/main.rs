//! The observability measures' integration tests, one binary: δ_o and the Gramian
//! on linear systems with known answers, Lie derivatives against finite
//! differences, model files, and the structural check.

mod lie_derivatives;
mod linear;
mod model_files;
mod structural;
