//! The dynamics' integration tests, one binary: the built-in models, model files
//! against them, and proptest fuzzing of the graph specs and model-file parser.

mod fuzz;
mod fuzz_model_files;
mod model_files;
mod models;
