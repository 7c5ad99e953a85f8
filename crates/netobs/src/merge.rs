//! The shards of one ranking (`rank` with a shard, each journalled in its own
//! directory) joined into the result a single run gives.
//!
//! The merge checks that the shards are the N slices of one configuration, each
//! exactly once and each finished, writes their blocks into one journal and
//! reruns the ranking from it, computing nothing (a missing block is an error).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::error::{Result, input, setting};
use crate::journal::{self, Header, Recorded};
use crate::rank::{RankOutcome, rank_recalled};
use crate::session::Session;
use crate::settings::RankRequest;

/// Merges the shards journalled in `shards` into `out`'s journal and ranks from
/// it; `session`'s journal and resume are replaced by `out`.
pub fn merge(shards: &[PathBuf], out: &Path, session: &Session<'_>) -> Result<RankOutcome> {
    let request = merge_journals(shards, out)?;
    rank_recalled(
        &request,
        &Session {
            journal: Some(out),
            resume: true,
            ..*session
        },
    )
}

/// Checks the shards, writes their blocks into `out`'s journal and returns the
/// request they were started with.
fn merge_journals(shards: &[PathBuf], out: &Path) -> Result<RankRequest> {
    let Some(first_dir) = shards.first() else {
        return Err(input("merge needs the shards' directories"));
    };
    let mut recorded: Vec<Recorded> = Vec::with_capacity(shards.len());
    for dir in shards {
        let path = dir.join(journal::FILE);
        if !path.is_file() {
            return Err(input(format!(
                "{}: no {} there; not the {} directory of a `rank {}` run",
                dir.display(),
                journal::FILE,
                setting("out"),
                setting("shard")
            )));
        }
        recorded.push(Recorded::read(&path)?);
    }
    let first = &recorded[0];
    let Some(first_shard) = first.header.shard else {
        return Err(not_a_shard(first_dir));
    };
    let unsharded = |h: &Header| Header {
        shard: None,
        ..h.clone()
    };
    let mut by_index: BTreeMap<usize, &PathBuf> = BTreeMap::new();
    for (dir, shard_recorded) in shards.iter().zip(&recorded) {
        let shown = dir.display();
        let header = &shard_recorded.header;
        let Some(shard) = header.shard else {
            return Err(not_a_shard(dir));
        };
        if header.command != "rank" || shard.count != first_shard.count || shard.candidates != first_shard.candidates {
            return Err(input(format!(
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
        if let Some(why) = journal::difference(&unsharded(&first.header), &unsharded(header)) {
            return Err(input(format!(
                "{shown} is not a shard of the ranking in {}: {why}",
                first_dir.display()
            )));
        }
        if header.args != first.header.args {
            return Err(input(format!(
                "{shown} and {} were started with different arguments",
                first_dir.display()
            )));
        }
        if let Some(other) = by_index.insert(shard.index, dir) {
            return Err(input(format!(
                "{} and {shown} are both shard {}/{}",
                other.display(),
                shard.index,
                shard.count
            )));
        }
        if !shard_recorded.complete {
            return Err(input(format!(
                "shard {}/{} in {shown} is unfinished ({} blocks); finish it with its command and {} {shown}",
                shard.index,
                shard.count,
                shard_recorded.blocks(),
                setting("resume")
            )));
        }
    }
    let missing: Vec<String> = (1..=first_shard.count)
        .filter(|i| !by_index.contains_key(i))
        .map(|i| format!("{i}/{}", first_shard.count))
        .collect();
    if !missing.is_empty() {
        return Err(input(format!("shards missing: {}", missing.join(", "))));
    }
    let header = Header::new("rank", first.header.config.clone(), first.header.args.clone(), None);
    journal::write_merged(out, &header, &recorded)?;
    serde_json::from_value(header.args)
        .map_err(|e| input(format!("the shards' recorded arguments cannot be read: {e}")))
}

fn not_a_shard(dir: &Path) -> crate::Error {
    input(format!(
        "{} is not a shard (ran without {})",
        dir.display(),
        setting("shard")
    ))
}
