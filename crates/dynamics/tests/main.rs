//! The dynamics' integration tests, one binary: the built-in models, model files
//! against them, and proptest fuzzing of the sensor and flag parsers and of the
//! model-file parser.

mod fuzz;
mod fuzz_model_files;
mod model_files;
mod models;
