//! `sensor-search report DIR`: report.md again from the document in DIR (a
//! ranking's result.json, a greedy search's greedy.json, or the greedy searches
//! in DIR's subdirectories), read back typed ([`netobs::report::Folder`]).

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use crate::setup::cli_error;

#[derive(Debug, Clone, Args)]
pub struct ReportArgs {
    /// A results directory written by `rank --out` (result.json) or `greedy --out` (greedy.json),
    /// or one whose subdirectories are greedy searches (the parts of a `run` config).
    pub dir: PathBuf,
}

pub fn run(args: &ReportArgs) -> Result<()> {
    let folder = netobs::report::Folder::read(&args.dir).map_err(cli_error)?;
    folder.write_report(&args.dir).map_err(cli_error)
}
