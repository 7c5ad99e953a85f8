//! `OUT/progress.jsonl`: the journal of a run's finished blocks, so that an
//! interrupted run (Ctrl-C, SIGTERM, `kill -9`, a lost node) resumes where it
//! stopped and ends with the same numbers as an uninterrupted one.
//!
//! Line 1 is a [`Header`]: the command, its resolved settings (`config`, compared
//! on `--resume`), its arguments (for `merge`) and the shard. Every further line is
//! a [`Block`] — the outcomes of runs a..b of one sensor set — written, flushed
//! and fsync'd as the block finishes; a final `{"complete":true}` marks a run
//! that finished. A torn last line (a kill mid-write) is dropped on resume.

use std::collections::HashMap;
use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, Seek, SeekFrom, Write};
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use netobs_dynamics::{SensorSet, StateLayout};
use netobs_filter::{Degeneracy, RunOutcome};
use netobs_search::Journal;
use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::error::{Error, Result, input, setting};

/// The journal's file name inside a results directory.
pub const FILE: &str = "progress.jsonl";

/// Version of the line format; a journal of another format is refused.
const FORMAT: u32 = 1;

/// Line 1 of the journal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// The line format ([`FORMAT`]).
    pub netobs_progress: u32,
    /// The version of netobs that wrote it.
    pub version: String,
    /// The subcommand (`rank`, `greedy`, `eval`).
    pub command: String,
    /// The resolved settings; a resume must match them exactly.
    pub config: Value,
    /// The command's arguments with the output options cleared (`merge` reruns them).
    pub args: Value,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shard: Option<ShardRecord>,
}

impl Header {
    pub fn new(command: &str, config: Value, args: Value, shard: Option<ShardRecord>) -> Self {
        Header {
            netobs_progress: FORMAT,
            version: env!("CARGO_PKG_VERSION").into(),
            command: command.into(),
            config,
            args,
            shard,
        }
    }
}

/// Which slice of the candidate list a shard evaluated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct ShardRecord {
    /// 1-based.
    pub index: usize,
    pub count: usize,
    /// Candidates in the whole list.
    pub candidates: usize,
}

/// One finished block of runs.
#[derive(Debug, Serialize, Deserialize)]
struct Block {
    /// The set's label (`1,15`, or `1:xz,15:y`).
    set: String,
    /// Runs `[a, b)`.
    runs: [u64; 2],
    outcomes: Vec<OutcomeRecord>,
}

impl Block {
    /// The journal line of runs `runs` of set `set`.
    fn line(set: String, runs: [u64; 2], outcomes: &[RunOutcome]) -> serde_json::Result<String> {
        serde_json::to_string(&Block {
            set,
            runs,
            outcomes: outcomes.iter().map(OutcomeRecord::from).collect(),
        })
    }
}

#[derive(Debug, Serialize, Deserialize)]
struct OutcomeRecord {
    /// Bit patterns of the per-variable squared errors: exact, and safe for inf/NaN.
    squared_error_bits: Vec<u64>,
    steps: usize,
    diverged: bool,
    resamples: usize,
    /// Particle filter: bits of Σ_k N_eff,k / N_p.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    ess_fraction_sum_bits: Option<u64>,
    /// EnKF: bits of Σ_k Σ_v the analysis variance.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    variance_sum_bits: Option<u64>,
}

impl From<&RunOutcome> for OutcomeRecord {
    fn from(o: &RunOutcome) -> Self {
        let (ess, variance) = match o.degeneracy {
            Degeneracy::Weights { ess_fraction_sum } => (Some(ess_fraction_sum.to_bits()), None),
            Degeneracy::Spread { variance_sum } => (None, Some(variance_sum.to_bits())),
        };
        OutcomeRecord {
            squared_error_bits: o.squared_error.iter().map(|e| e.to_bits()).collect(),
            steps: o.steps,
            diverged: o.diverged,
            resamples: o.resamples,
            ess_fraction_sum_bits: ess,
            variance_sum_bits: variance,
        }
    }
}

impl From<OutcomeRecord> for RunOutcome {
    fn from(o: OutcomeRecord) -> Self {
        RunOutcome {
            squared_error: o.squared_error_bits.into_iter().map(f64::from_bits).collect(),
            steps: o.steps,
            diverged: o.diverged,
            resamples: o.resamples,
            degeneracy: match (o.variance_sum_bits, o.ess_fraction_sum_bits) {
                (Some(v), _) => Degeneracy::Spread {
                    variance_sum: f64::from_bits(v),
                },
                (None, e) => Degeneracy::Weights {
                    ess_fraction_sum: e.map_or(f64::NAN, f64::from_bits),
                },
            },
        }
    }
}

#[derive(Debug, Serialize, Deserialize)]
struct Complete {
    complete: bool,
}

type BlockKey = (String, u64, u64);

/// What a journal file holds.
#[derive(Debug)]
pub struct Recorded {
    pub header: Header,
    blocks: HashMap<BlockKey, Vec<RunOutcome>>,
    pub complete: bool,
    /// Bytes up to the end of the last whole header or block line (what a resume
    /// keeps: a torn last line and the end mark are dropped).
    blocks_end: u64,
}

impl Recorded {
    /// Reads `path`; a torn last line is ignored, any other bad line is an error.
    pub fn read(path: &Path) -> Result<Self> {
        let shown = path.display();
        let file = File::open(path).map_err(Error::io(format!("cannot read `{shown}`")))?;
        let mut reader = BufReader::new(file);
        let mut line = String::new();
        let mut blocks_end = 0u64;
        let mut header: Option<Header> = None;
        let mut blocks = HashMap::new();
        let mut complete = false;
        let mut number = 0usize;
        loop {
            line.clear();
            let read = reader
                .read_line(&mut line)
                .map_err(Error::io(format!("cannot read `{shown}`")))?;
            if read == 0 {
                break;
            }
            number += 1;
            if !line.ends_with('\n') {
                break; // torn by a kill mid-write: that block was never finished
            }
            let text = line.trim_end();
            let bad = |what: &str| input(format!("`{shown}` line {number}: {what}; not a netobs journal?"));
            match &header {
                None => {
                    let value: Value = serde_json::from_str(text).map_err(|_| bad("not JSON"))?;
                    let format = value.get("netobs_progress").and_then(Value::as_u64);
                    if format != Some(u64::from(FORMAT)) {
                        return Err(input(format!(
                            "`{shown}` was written by another version of netobs (journal format {}, this one \
                             reads {FORMAT}); rerun without {}",
                            format.map_or_else(|| "unknown".into(), |f| f.to_string()),
                            setting("resume")
                        )));
                    }
                    header = Some(serde_json::from_value(value).map_err(|_| bad("malformed header"))?);
                    blocks_end += read as u64;
                }
                Some(_) if text.starts_with("{\"complete\"") => {
                    let c: Complete = serde_json::from_str(text).map_err(|_| bad("malformed end mark"))?;
                    complete = c.complete;
                }
                Some(_) => {
                    let block: Block = serde_json::from_str(text).map_err(|_| bad("malformed block"))?;
                    let outcomes = block.outcomes.into_iter().map(RunOutcome::from).collect();
                    blocks.insert((block.set, block.runs[0], block.runs[1]), outcomes);
                    blocks_end += read as u64;
                }
            }
        }
        let header = header.ok_or_else(|| input(format!("`{shown}` is empty: nothing to resume")))?;
        Ok(Recorded {
            header,
            blocks,
            complete,
            blocks_end,
        })
    }

    pub fn blocks(&self) -> usize {
        self.blocks.len()
    }
}

/// Why `current` cannot continue the run `recorded` describes (names the first
/// setting that differs), or `None` when they are the same run.
pub fn difference(recorded: &Header, current: &Header) -> Option<String> {
    if recorded.command != current.command {
        return Some(format!("a `{}` run, not `{}`", recorded.command, current.command));
    }
    if let Some(difference) = first_difference(&recorded.config, &current.config, "") {
        return Some(format!("different settings: {difference}"));
    }
    if recorded.shard != current.shard {
        let show = |s: &Option<ShardRecord>| s.map_or_else(|| "none".into(), |s| format!("{}/{}", s.index, s.count));
        return Some(format!(
            "shard {} recorded, this run is shard {}",
            show(&recorded.shard),
            show(&current.shard)
        ));
    }
    None
}

/// `key: recorded → current` for the first differing leaf, depth first.
fn first_difference(recorded: &Value, current: &Value, path: &str) -> Option<String> {
    match (recorded, current) {
        (Value::Object(a), Value::Object(b)) => {
            let mut keys: Vec<&String> = a.keys().chain(b.keys()).collect();
            keys.sort();
            keys.dedup();
            keys.into_iter().find_map(|k| {
                let sub = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                first_difference(a.get(k).unwrap_or(&Value::Null), b.get(k).unwrap_or(&Value::Null), &sub)
            })
        }
        (a, b) if a == b => None,
        (a, b) => Some(format!("{path} recorded {a}, now {b}")),
    }
}

/// The journal of one run: blocks recalled from an earlier attempt, and the
/// open file new blocks are appended to.
#[derive(Debug)]
pub struct JournalFile {
    path: PathBuf,
    layout: StateLayout,
    recalled: HashMap<BlockKey, Vec<RunOutcome>>,
    file: Mutex<File>,
    /// Refuse to record anything (merge: every block must come from a shard).
    recall_only: bool,
}

impl JournalFile {
    /// Opens `dir/progress.jsonl` for a run described by `header`. With `resume`
    /// the file must exist and match `header`; its blocks are recalled. Without,
    /// an unfinished journal is refused (it would be lost) and any other is replaced.
    pub fn open(dir: &Path, header: &Header, resume: bool, layout: &StateLayout) -> Result<Self> {
        let path = dir.join(FILE);
        let shown = dir.display();
        let cannot_write = || Error::io(format!("cannot write `{}`", path.display()));
        std::fs::create_dir_all(dir).map_err(Error::io(format!("cannot create directory `{shown}`")))?;
        let (recalled, mut file) = if resume {
            if !path.exists() {
                return Err(input(format!(
                    "{} {shown}: no {FILE} there, nothing to resume",
                    setting("resume")
                )));
            }
            let recorded = Recorded::read(&path)?;
            if let Some(why) = difference(&recorded.header, header) {
                return Err(input(format!(
                    "{} {shown}: {why}; give the recorded settings or use a new {}",
                    setting("resume"),
                    setting("out")
                )));
            }
            let file = OpenOptions::new().write(true).open(&path).map_err(cannot_write())?;
            // New blocks follow the last whole one.
            file.set_len(recorded.blocks_end).map_err(cannot_write())?;
            (recorded.blocks, file)
        } else {
            if path.exists()
                && let Ok(recorded) = Recorded::read(&path)
                && !recorded.complete
            {
                return Err(Error::Unfinished {
                    dir: dir.to_path_buf(),
                    blocks: recorded.blocks(),
                });
            }
            let mut file = File::create(&path).map_err(cannot_write())?;
            writeln!(file, "{}", serde_json::to_string(header)?)
                .and_then(|()| file.sync_data())
                .map_err(cannot_write())?;
            (HashMap::new(), file)
        };
        file.seek(SeekFrom::End(0)).map_err(cannot_write())?;
        Ok(JournalFile {
            path,
            layout: layout.clone(),
            recalled,
            file: Mutex::new(file),
            recall_only: false,
        })
    }

    /// Runs `0..runs` of each of `sets` as the file holds them now, if it holds
    /// them all (a result's sets taken from its journal rather than run again).
    pub(crate) fn runs_of_all(&self, sets: &[SensorSet], runs: u64) -> Result<Option<Vec<Vec<RunOutcome>>>> {
        let recorded = Recorded::read(&self.path)?;
        Ok(sets
            .iter()
            .map(|set| recorded.runs_of(set, &self.layout, runs))
            .collect())
    }

    /// Blocks recalled from the earlier attempt.
    pub fn recalled(&self) -> usize {
        self.recalled.len()
    }

    /// The journal file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Every block must be recalled; recording one is an error.
    pub fn recall_only(mut self) -> Self {
        self.recall_only = true;
        self
    }

    /// Marks the run finished.
    pub fn finish(&self) -> Result<()> {
        let line = serde_json::to_string(&Complete { complete: true })?;
        self.append(&line)
            .map_err(Error::io(format!("cannot write `{}`", self.path.display())))
    }

    fn append(&self, line: &str) -> std::io::Result<()> {
        let mut file = self
            .file
            .lock()
            .map_err(|_| std::io::Error::other("journal lock poisoned"))?;
        // One write per line, so a kill leaves at most a torn last line.
        let mut bytes = Vec::with_capacity(line.len() + 1);
        bytes.extend_from_slice(line.as_bytes());
        bytes.push(b'\n');
        file.write_all(&bytes)?;
        file.flush()?;
        file.sync_data()
    }
}

impl Journal for JournalFile {
    fn recall(&self, set: &SensorSet, runs: Range<u64>) -> Option<Vec<RunOutcome>> {
        self.recalled
            .get(&(set.label(&self.layout), runs.start, runs.end))
            .cloned()
    }

    fn record(&self, set: &SensorSet, runs: Range<u64>, outcomes: &[RunOutcome]) -> Result<(), String> {
        let label = set.label(&self.layout);
        if self.recall_only {
            return Err(format!(
                "no shard holds runs {}..{} of set {{{label}}}",
                runs.start, runs.end
            ));
        }
        let line = Block::line(label, [runs.start, runs.end], outcomes).map_err(|e| e.to_string())?;
        self.append(&line)
            .map_err(|e| format!("cannot write `{}`: {e}", self.path.display()))
    }
}

impl Recorded {
    /// The outcomes of runs `0..runs` of `set`, in order, if the journal's blocks
    /// of that set cover them without a gap.
    pub fn runs_of(&self, set: &SensorSet, layout: &StateLayout, runs: u64) -> Option<Vec<RunOutcome>> {
        let label = set.label(layout);
        let mut blocks: Vec<(&BlockKey, &Vec<RunOutcome>)> = self.blocks.iter().filter(|(k, _)| k.0 == label).collect();
        blocks.sort_by_key(|(k, _)| k.1);
        let mut outcomes = Vec::with_capacity(runs as usize);
        for ((_, start, end), block) in blocks {
            if *start != outcomes.len() as u64 || *end > runs {
                return None;
            }
            outcomes.extend(block.iter().cloned());
        }
        (outcomes.len() as u64 == runs).then_some(outcomes)
    }
}

/// Writes a journal holding `header` and every block of `sources` (the merge of
/// shards), for a resume that then runs nothing.
pub fn write_merged(dir: &Path, header: &Header, sources: &[Recorded]) -> Result<()> {
    let path = dir.join(FILE);
    std::fs::create_dir_all(dir).map_err(Error::io(format!("cannot create directory `{}`", dir.display())))?;
    let mut text = serde_json::to_string(header)?;
    text.push('\n');
    for source in sources {
        let mut keys: Vec<&BlockKey> = source.blocks.keys().collect();
        keys.sort();
        for key in keys {
            text.push_str(&Block::line(key.0.clone(), [key.1, key.2], &source.blocks[key])?);
            text.push('\n');
        }
    }
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    std::fs::write(&tmp, text).map_err(Error::io(format!("cannot write `{}`", path.display())))?;
    std::fs::rename(&tmp, &path).map_err(Error::io(format!("cannot write `{}`", path.display())))
}
