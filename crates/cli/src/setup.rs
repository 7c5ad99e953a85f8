//! The command line's side of a request: the netobs library's errors in flag
//! terms, the session (progress bar, journal directory, interrupt flag) and
//! where results are written.

use std::path::Path;

use anyhow::{Context, Result};
use netobs::Session;

pub use netobs::engine::shown;
pub use netobs::setup::{MAX_RUNS, read_input};

/// A problem with the user's input that no library check covers (exit code 2).
#[derive(Debug)]
pub struct InputError(pub String);

impl std::fmt::Display for InputError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for InputError {}

pub fn input_error(msg: impl Into<String>) -> anyhow::Error {
    InputError(msg.into()).into()
}

/// A setting's flag: `sigma_w` → `--sigma-w`, `params` → `--param`.
pub fn flag(setting: &str) -> String {
    match setting {
        "params" => "--param".into(),
        other => format!("--{}", other.replace('_', "-")),
    }
}

/// A library error in the command line's terms: settings named by their flags,
/// an interrupt or an unfinished journal with the command that resumes it.
pub fn cli_error(e: netobs::Error) -> anyhow::Error {
    match e {
        netobs::Error::Interrupted { journal } => {
            crate::interrupt::Interrupted::new(journal.as_deref().and_then(Path::parent)).into()
        }
        netobs::Error::Unfinished { ref dir, .. } => input_error(e.render(&flag, &|setting, value| {
            format!("{} {value}: {}", flag(setting), crate::interrupt::resume_command(dir))
        })),
        input @ (netobs::Error::Missing { .. } | netobs::Error::Input(_)) => {
            input_error(input.render(&flag, &|setting, value| format!("{} {value}", flag(setting))))
        }
        other => other.into(),
    }
}

/// `--runs` within 1..=[`MAX_RUNS`].
pub fn check_runs(runs: u64) -> Result<()> {
    netobs::setup::check_runs(runs).map_err(cli_error)
}

/// `--bootstrap` within the library's range of replicates.
pub fn check_bootstrap(bootstrap: usize) -> Result<()> {
    netobs::setup::check_bootstrap(bootstrap).map_err(cli_error)
}

/// The session of a command with `output`'s threads and journal directory,
/// reporting to `bar`; warnings go to stderr, Ctrl-C stops it.
pub fn session<'a>(output: &'a crate::args::OutputArgs, bar: &'a crate::output::Bar) -> Session<'a> {
    Session {
        threads: output.threads,
        journal: output.dir(),
        resume: output.resume.is_some(),
        progress: bar,
        stop: crate::interrupt::flag(),
        warn: &warn,
    }
}

/// A library warning on stderr, settings named by their flags.
fn warn(text: &str) {
    crate::output::warn(&netobs::render_names(text, &flag));
}

/// A session without a journal or a progress bar (δ_o, simulate).
pub fn plain_session() -> Session<'static> {
    Session {
        warn: &warn,
        ..Session::quiet()
    }
}

/// Writes the JSON and CSV results where `--json` and `--csv` ask (the results
/// folder of `--out` is `netobs::report`'s).
pub fn write_results(args: &crate::args::ResultArgs, json: &[u8], csv: &[u8]) -> Result<()> {
    if let Some(path) = &args.json {
        crate::output::write_to(path, json)?;
    }
    if let Some(path) = &args.csv {
        crate::output::write_to(path, csv)?;
    }
    Ok(())
}

/// The checks of `rank` that come before any work: the bootstrap count, then
/// that every output can be written.
pub fn preflight_rank(args: &crate::args::RankArgs) -> Result<()> {
    check_bootstrap(args.bootstrap)?;
    check_output(&args.output)
}

/// [`check_result`] of a command that may also `--resume DIR`; a resume
/// directory that does not exist is left to the command's own check.
pub fn check_output(args: &crate::args::OutputArgs) -> Result<()> {
    if let Some(dir) = args.resume.as_ref().filter(|d| d.is_dir()) {
        probe_dir(dir)?;
    }
    check_result(&args.result, args.resume.is_some())
}

/// Before the work starts, not after it (when the results would be lost):
/// refuses `--quiet` with nowhere to keep the result (`kept_elsewhere`: a
/// directory other than `--out` receives it), and finds an unwritable `--out`,
/// `--json` or `--csv` by creating the directory (or the file's) and writing
/// a probe file where the results will go.
pub fn check_result(args: &crate::args::ResultArgs, kept_elsewhere: bool) -> Result<()> {
    if args.quiet && args.json.is_none() && args.csv.is_none() && args.out.is_none() && !kept_elsewhere {
        return Err(input_error(
            "--quiet prints nothing, so the result would be lost: add --json PATH, --csv PATH or --out DIR",
        ));
    }
    if let Some(dir) = &args.out {
        probe_dir(dir)?;
    }
    for path in [&args.json, &args.csv]
        .into_iter()
        .flatten()
        .filter(|p| !crate::output::is_stdout(p))
    {
        if crate::output::is_device(path) {
            std::fs::OpenOptions::new()
                .write(true)
                .open(path)
                .with_context(|| format!("cannot write `{}`", path.display()))?;
            continue;
        }
        if path.is_dir() {
            return Err(input_error(format!(
                "cannot write `{}`: it is a directory",
                path.display()
            )));
        }
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).with_context(|| format!("cannot create directory `{}`", dir.display()))?;
        }
        // The temporary file `output::write_to` renames into place.
        let mut tmp = path.as_os_str().to_owned();
        tmp.push(".tmp");
        probe(Path::new(&tmp))?;
    }
    Ok(())
}

fn probe_dir(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create directory `{}`", dir.display()))?;
    probe(&dir.join(format!(".sensor-search-probe-{}.tmp", std::process::id())))
}

fn probe(path: &Path) -> Result<()> {
    std::fs::write(path, b"").with_context(|| format!("cannot write `{}`", path.display()))?;
    std::fs::remove_file(path).with_context(|| format!("cannot remove `{}`", path.display()))
}

/// clap's error as one line, without `error: `: its first line, the indented
/// lines that belong to it (possible values, missing arguments) and its tips;
/// the usage block and the `--help` hint are left out, user text is escaped.
pub fn clap_message(e: &clap::Error) -> String {
    use clap::error::{ContextKind, ContextValue};
    let mut text = e.to_string();
    for kind in [ContextKind::InvalidValue, ContextKind::InvalidArg] {
        if let Some(ContextValue::String(raw)) = e.get(kind) {
            let escaped = shown(raw);
            if &escaped != raw {
                text = text.replace(raw.as_str(), &escaped);
            }
        }
    }
    let mut lines = text.lines();
    let mut message = lines
        .next()
        .unwrap_or("invalid arguments")
        .trim_start_matches("error: ")
        .trim_end()
        .to_string();
    let (mut attached, mut tips) = (Vec::new(), Vec::new());
    let mut first_block = true;
    for line in lines {
        let line = line.trim();
        if line.is_empty() {
            first_block = false;
        } else if line.starts_with("Usage:") || line.starts_with("For more information") {
            break;
        } else if let Some(tip) = line.strip_prefix("tip:") {
            tips.push(tip.trim().to_string());
        } else if first_block {
            attached.push(line.to_string());
        }
    }
    if !attached.is_empty() {
        // A list after a colon (missing arguments) is joined by commas.
        let joiner = if message.ends_with(':') { ", " } else { " " };
        message = format!("{message} {}", attached.join(joiner));
    }
    if !tips.is_empty() {
        message = format!("{message} (tip: {})", tips.join("; "));
    }
    shown(&message)
}
