//! `sensor-search merge SHARD_DIR… --out DIR`: the shards of one ranking
//! (`rank --shard I/N --out SHARD_DIR`) joined into the result a single run gives.
//!
//! The checks and the merged journal (DIR/progress.jsonl) are `netobs::merge`'s.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use crate::args::ResultArgs;
use crate::setup::input_error;

#[derive(Debug, Clone, Args)]
pub struct MergeArgs {
    /// The shards' --out directories.
    #[arg(required = true, value_name = "SHARD_DIR")]
    pub shards: Vec<PathBuf>,
    /// Worker threads for the correlations (0 = every core); results do not depend on it.
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    // --out DIR is required: the merged progress.jsonl goes there with the results.
    #[command(flatten)]
    pub output: ResultArgs,
}

pub fn run(args: &MergeArgs) -> Result<()> {
    let Some(out) = &args.output.out else {
        return Err(input_error(
            "merge needs --out DIR: the merged progress.jsonl and the results go there",
        ));
    };
    crate::setup::check_result(&args.output, false)?;
    let output = crate::args::OutputArgs {
        threads: args.threads,
        result: ResultArgs {
            out: None,
            ..args.output.clone()
        },
        resume: Some(out.clone()),
    };
    crate::rank::execute(&output, false, |session| netobs::merge(&args.shards, out, session))
}
