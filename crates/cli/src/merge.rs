//! `sensor-search merge SHARD_DIR… --out DIR`: the shards of one ranking
//! (`rank --shard I/N --out SHARD_DIR`) joined into the result a single run gives.
//!
//! Every shard's journal holds the outcomes of its slice; the merge checks that
//! the shards are the N slices of one configuration, each exactly once and each
//! finished, writes their blocks into DIR/progress.jsonl and reruns the ranking
//! from it, computing nothing (a missing block is an error).

use std::collections::BTreeMap;
use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use netobs::RankRequest;
use netobs::journal::{self, Header, Recorded};

use crate::args::ResultArgs;
use crate::setup::{cli_error, input_error};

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
    let mut shards: Vec<(PathBuf, Recorded)> = Vec::with_capacity(args.shards.len());
    for dir in &args.shards {
        let path = dir.join(journal::FILE);
        if !path.is_file() {
            return Err(input_error(format!(
                "{}: no {} there; not the --out directory of a `rank --shard` run",
                dir.display(),
                journal::FILE
            )));
        }
        shards.push((dir.clone(), Recorded::read(&path).map_err(cli_error)?));
    }
    let (first_dir, first) = &shards[0];
    let Some(first_shard) = first.header.shard else {
        return Err(input_error(format!(
            "{} is not a shard (ran without --shard)",
            first_dir.display()
        )));
    };
    let mut by_index: BTreeMap<usize, &PathBuf> = BTreeMap::new();
    for (dir, recorded) in &shards {
        let shown = dir.display();
        let header = &recorded.header;
        let Some(shard) = header.shard else {
            return Err(input_error(format!("{shown} is not a shard (ran without --shard)")));
        };
        if header.command != "rank" || shard.count != first_shard.count || shard.candidates != first_shard.candidates {
            return Err(input_error(format!(
                "{shown} is shard {}/{} of {} candidates, {} is shard {}/{} of {}: not one ranking",
                shard.index,
                shard.count,
                shard.candidates,
                first_dir.display(),
                first_shard.index,
                first_shard.count,
                first_shard.candidates
            )));
        }
        let unsharded = |h: &Header| Header {
            shard: None,
            ..h.clone()
        };
        if let Some(why) = journal::difference(&unsharded(&first.header), &unsharded(header)) {
            return Err(input_error(format!(
                "{shown} is not a shard of the ranking in {}: {why}",
                first_dir.display()
            )));
        }
        if header.args != first.header.args {
            return Err(input_error(format!(
                "{shown} and {} were started with different arguments",
                first_dir.display()
            )));
        }
        if let Some(other) = by_index.insert(shard.index, dir) {
            return Err(input_error(format!(
                "{} and {shown} are both shard {}/{}",
                other.display(),
                shard.index,
                shard.count
            )));
        }
        if !recorded.complete {
            return Err(input_error(format!(
                "shard {}/{} in {shown} is unfinished ({} blocks); finish it with its command and --resume {shown}",
                shard.index,
                shard.count,
                recorded.blocks()
            )));
        }
    }
    let missing: Vec<String> = (1..=first_shard.count)
        .filter(|i| !by_index.contains_key(i))
        .map(|i| format!("{i}/{}", first_shard.count))
        .collect();
    if !missing.is_empty() {
        return Err(input_error(format!("shards missing: {}", missing.join(", "))));
    }

    let header = Header::new("rank", first.header.config.clone(), first.header.args.clone(), None);
    let recorded: Vec<Recorded> = shards.into_iter().map(|(_, r)| r).collect();
    journal::write_merged(out, &header, &recorded).map_err(cli_error)?;
    let request: RankRequest = serde_json::from_value(header.args.clone())
        .map_err(|e| input_error(format!("the shards' recorded arguments cannot be read: {e}")))?;
    let output = crate::args::OutputArgs {
        threads: args.threads,
        result: ResultArgs {
            out: None,
            ..args.output.clone()
        },
        resume: Some(out.clone()),
    };
    crate::rank::run_recalled(&request, &output)
}
