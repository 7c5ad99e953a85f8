//! `sensor-search slurm --shards N -- RANK_ARGS…`: a ranking too large for one
//! machine as a Slurm job array. Writes DIR/shards.sbatch (task I runs
//! `rank RANK_ARGS --fixed-runs --shard I/N --out DIR/shard-I`, or `--resume` when
//! a requeued task finds its journal), DIR/merge.sbatch (`merge` of all shards
//! into DIR/merged) and DIR/submit.sh, which submits the array and the merge with
//! `--dependency=afterok` on it.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::{Args, Parser};

use crate::args::{Cli, Command};
use crate::output::shell_quote;
use crate::setup::input_error;

#[derive(Debug, Clone, Args)]
pub struct SlurmArgs {
    /// Number of array tasks (slices of the candidate list).
    #[arg(long)]
    pub shards: usize,
    /// Where the scripts, the shards' outputs, logs/ and merged/ go.
    #[arg(long, value_name = "DIR", default_value = "slurm")]
    pub dir: PathBuf,
    /// Slurm partition (default: the cluster's default).
    #[arg(long)]
    pub partition: Option<String>,
    /// Wall-time limit of each task, as sbatch takes it.
    #[arg(long, default_value = "01:00:00")]
    pub time: String,
    /// CPUs per task (the rank's --threads).
    #[arg(long, default_value_t = 2)]
    pub cpus_per_task: usize,
    /// Memory per task, as sbatch takes it (default: the cluster's default).
    #[arg(long)]
    pub mem: Option<String>,
    /// The sensor-search the tasks run (default: this one).
    #[arg(long, value_name = "PATH")]
    pub binary: Option<PathBuf>,
    /// The ranking, as `sensor-search rank` takes it, after `--`.
    #[arg(last = true, required = true, value_name = "RANK_ARGS")]
    pub rank: Vec<String>,
}

/// Flags the scripts set themselves.
const RESERVED: [&str; 6] = ["--out", "--resume", "--shard", "--json", "--csv", "--threads"];

pub fn run(args: &SlurmArgs) -> Result<()> {
    if args.shards == 0 {
        return Err(input_error("--shards 0: need at least one shard"));
    }
    if args.cpus_per_task == 0 {
        return Err(input_error("--cpus-per-task 0: need at least one CPU"));
    }
    for flag in &args.rank {
        let name = flag.split('=').next().unwrap_or(flag);
        if RESERVED.contains(&name) {
            return Err(input_error(format!(
                "{name} is set by the generated scripts; leave it out of the rank arguments"
            )));
        }
    }
    let mut rank = args.rank.clone();
    if !rank.iter().any(|a| a == "--fixed-runs") {
        rank.push("--fixed-runs".into());
    }
    // The same parser as the command line: a bad flag is refused now, not in the queue.
    let argv = ["sensor-search".to_string(), "rank".to_string()]
        .into_iter()
        .chain(rank.iter().cloned());
    match Cli::try_parse_from(argv) {
        Ok(Cli {
            command: Some(Command::Rank(_)),
            ..
        }) => {}
        Ok(_) => return Err(input_error("the arguments after -- must be a ranking")),
        Err(e) => {
            let first = e.to_string().lines().next().unwrap_or_default().to_string();
            return Err(input_error(format!(
                "rank arguments: {}",
                first.trim_start_matches("error: ")
            )));
        }
    }
    std::fs::create_dir_all(args.dir.join("logs"))
        .with_context(|| format!("cannot create directory `{}`", args.dir.display()))?;
    let dir = args
        .dir
        .canonicalize()
        .with_context(|| format!("cannot resolve `{}`", args.dir.display()))?;
    let binary = match &args.binary {
        Some(b) => b.clone(),
        None => std::env::current_exe().context("cannot find this executable")?,
    };
    let scripts = Scripts {
        dir: &dir,
        binary: &binary,
        rank: &rank,
        args,
    };
    crate::output::write_to(&dir.join("shards.sbatch"), scripts.shards().as_bytes())?;
    crate::output::write_to(&dir.join("merge.sbatch"), scripts.merge().as_bytes())?;
    let submit = dir.join("submit.sh");
    crate::output::write_to(&submit, scripts.submit().as_bytes())?;
    crate::output::print(&format!(
        "wrote {0}/shards.sbatch (array 1-{1}), {0}/merge.sbatch and {0}/submit.sh\nsubmit with: sh {2}\n\
         the merged ranking lands in {0}/merged/\n",
        dir.display(),
        args.shards,
        submit.display()
    ))
}

struct Scripts<'a> {
    dir: &'a Path,
    binary: &'a Path,
    rank: &'a [String],
    args: &'a SlurmArgs,
}

impl Scripts<'_> {
    fn directives(&self, name: &str, log: &str) -> String {
        let mut s = format!(
            "#!/bin/bash\n#SBATCH --job-name={name}\n#SBATCH --cpus-per-task={}\n#SBATCH --time={}\n\
             #SBATCH --output={}/logs/{log}\n",
            self.args.cpus_per_task,
            self.args.time,
            self.dir.display()
        );
        if let Some(p) = &self.args.partition {
            let _ = writeln!(s, "#SBATCH --partition={p}");
        }
        if let Some(m) = &self.args.mem {
            let _ = writeln!(s, "#SBATCH --mem={m}");
        }
        s
    }

    fn shards(&self) -> String {
        let n = self.args.shards;
        let mut s = self.directives("netobs-rank", "shard-%a.out");
        let _ = write!(
            s,
            "#SBATCH --array=1-{n}\n#SBATCH --requeue\nset -euo pipefail\n\
             out={dir}/shard-$SLURM_ARRAY_TASK_ID\n\
             # A requeued task continues from its journal.\n\
             if [ -f \"$out/progress.jsonl\" ]; then where=--resume; else where=--out; fi\n\
             exec {bin} rank {args} --shard \"$SLURM_ARRAY_TASK_ID/{n}\" --threads {cpus} --quiet \"$where\" \"$out\"\n",
            dir = shell_quote(&self.dir.display().to_string()),
            bin = shell_quote(&self.binary.display().to_string()),
            args = self.rank.iter().map(|a| shell_quote(a)).collect::<Vec<_>>().join(" "),
            cpus = self.args.cpus_per_task,
        );
        s
    }

    fn merge(&self) -> String {
        let mut s = self.directives("netobs-merge", "merge.out");
        let shards: Vec<String> = (1..=self.args.shards)
            .map(|i| shell_quote(&self.dir.join(format!("shard-{i}")).display().to_string()))
            .collect();
        let _ = write!(
            s,
            "set -euo pipefail\nexec {} merge {} --out {} --threads {} --quiet\n",
            shell_quote(&self.binary.display().to_string()),
            shards.join(" "),
            shell_quote(&self.dir.join("merged").display().to_string()),
            self.args.cpus_per_task
        );
        s
    }

    fn submit(&self) -> String {
        format!(
            "#!/bin/sh\n# Submits the shard array, then the merge once every shard succeeded.\nset -eu\n\
             cd {dir}\n\
             array=$(sbatch --parsable shards.sbatch)\narray=${{array%%;*}}\n\
             merge=$(sbatch --parsable --dependency=afterok:$array merge.sbatch)\nmerge=${{merge%%;*}}\n\
             echo \"shards: job $array (array 1-{n}); merge: job $merge; result: {dir}/merged/\"\n",
            dir = shell_quote(&self.dir.display().to_string()),
            n = self.args.shards
        )
    }
}
