//! The end-to-end tests, one binary driving the built `sensor-search`: the
//! commands and their output (cli), bad input and its one-line errors (errors,
//! one test per row of docs/ERRORS.md), model files end to end (model_files),
//! interrupt, resume, shards and merge (resume), and sweeps (sweep).

mod cli;
mod errors;
mod model_files;
mod resume;
mod sweep;
