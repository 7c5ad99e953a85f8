//! The folders of the commands whose result is one table: result.json (the
//! document) and result.csv (its rows) for `benchmarks`, `tune`, `deltao` and
//! `structure`, tune's tuned.toml (the benchmarks config with the proposals),
//! and `simulate`'s trajectory.json and trajectory.csv.

use std::path::Path;

use super::{csv_bytes, write_document, write_file};
use crate::benchmarks::BenchmarksDocument;
use crate::deltao::DeltaoDocument;
use crate::error::Result;
use crate::simulate::Simulation;
use crate::structure::StructureDocument;
use crate::tune::TuneDocument;

/// Writes the benchmarks table's folder in `dir`.
pub fn write_benchmarks(dir: &Path, doc: &BenchmarksDocument) -> Result<()> {
    write_document(
        dir,
        "result",
        doc,
        &csv_bytes(&BenchmarksDocument::CSV_COLUMNS, doc.csv_rows())?,
    )
}

/// Writes the noise tuning's folder in `dir`, with `tuned_config` as tuned.toml.
pub fn write_tune(dir: &Path, doc: &TuneDocument, tuned_config: &str) -> Result<()> {
    write_document(
        dir,
        "result",
        doc,
        &csv_bytes(&TuneDocument::CSV_COLUMNS, doc.csv_rows())?,
    )?;
    write_file(&dir.join("tuned.toml"), tuned_config.as_bytes())
}

/// Writes δ_o's folder in `dir`.
pub fn write_deltao(dir: &Path, doc: &DeltaoDocument) -> Result<()> {
    write_document(
        dir,
        "result",
        doc,
        &csv_bytes(&DeltaoDocument::CSV_COLUMNS, doc.csv_rows())?,
    )
}

/// Writes the structural check's folder in `dir`.
pub fn write_structure(dir: &Path, doc: &StructureDocument) -> Result<()> {
    write_document(
        dir,
        "result",
        doc,
        &csv_bytes(&StructureDocument::CSV_COLUMNS, doc.csv_rows())?,
    )
}

/// Writes the trajectory's folder in `dir`.
pub fn write_simulation(dir: &Path, simulation: &Simulation) -> Result<()> {
    write_document(
        dir,
        "trajectory",
        simulation,
        &csv_bytes(&simulation.csv_columns(), simulation.csv_rows())?,
    )
}
