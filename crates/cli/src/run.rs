//! `sensor-search run CONFIG [-- FLAGS]`: an experiment file from `configs/`.
//!
//! A config names a subcommand and its settings, written with the command-line
//! flag names (`sigma_w` or `sigma-w`), plus optional `[[part]]` tables that
//! each override some settings (e.g. the four ω arrangements of one figure). Each
//! part runs as `sensor-search COMMAND --flag value … --out results/NAME/PART
//! FLAGS…`, parsed by the same clap definitions as the command line, so unknown
//! keys and wrong types get the command line's errors and later flags override
//! the config's values. A config may hold its node model inline as a `[model]`
//! table (a model file's contents, docs/MODELS.md): each part then gets
//! `--model CONFIG`, which reads that table. The parts of a greedy config also
//! get one report.md and eta_vs_count.svg of them all in results/NAME.

use std::path::PathBuf;

use anyhow::Result;
use clap::{Args, Parser};
use serde::Deserialize;

use crate::args::Cli;
use crate::setup::{input_error, shown};

#[derive(Debug, Clone, Args)]
pub struct RunArgs {
    /// The experiment file.
    pub config: PathBuf,
    /// Results go to DIR/NAME (NAME: the config's `name`, else its file stem).
    #[arg(long, value_name = "DIR", default_value = "results")]
    pub results: PathBuf,
    /// Continue an interrupted run: parts that left a journal (rank, greedy,
    /// eval) resume from it, the others run again.
    #[arg(long)]
    pub resume: bool,
    /// Replace the results of a finished earlier run (a part's result.json,
    /// greedy.json or sweep.json); without it `run` refuses to overwrite them.
    #[arg(long, conflicts_with = "resume")]
    pub overwrite: bool,
    /// Flags that override the config, after `--` (e.g. `-- --runs 20 --quiet`).
    #[arg(last = true)]
    pub overrides: Vec<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ExperimentFile {
    name: Option<String>,
    command: String,
    #[serde(default)]
    settings: toml::Table,
    #[serde(default)]
    part: Vec<Part>,
    /// A model file held inline (read by `--model` from this same file).
    model: Option<toml::Table>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Part {
    name: String,
    #[serde(default)]
    settings: toml::Table,
}

const COMMANDS: [&str; 6] = ["rank", "eval", "greedy", "deltao", "benchmarks", "sweep"];

/// Commands that keep a journal in their --out directory (a sweep keeps
/// one per draw, the first in draw-01/).
const RESUMABLE: [&str; 4] = ["rank", "eval", "greedy", "sweep"];

/// The documents a finished part leaves in its directory.
const FINISHED: [&str; 3] = ["result.json", "greedy.json", "sweep.json"];

/// Refuses to write over a finished run's results (e.g. a committed results
/// folder) unless the user asked to resume or to overwrite.
fn guard(out: &std::path::Path, args: &RunArgs) -> Result<()> {
    if args.resume || args.overwrite {
        return Ok(());
    }
    match FINISHED.iter().find(|f| out.join(f).is_file()) {
        Some(file) => Err(input_error(format!(
            "`{}` holds the results of a finished run ({file}); pass --overwrite to replace them, \
             --resume to rerun from its journal, or --results DIR to write elsewhere",
            out.display()
        ))),
        None => Ok(()),
    }
}

pub fn run(args: &RunArgs) -> Result<()> {
    let path = args.config.display().to_string();
    let text = crate::setup::read_input(&args.config, "config")?;
    let name_of = |file_name: Option<&str>| {
        file_name.map(str::to_string).unwrap_or_else(|| {
            args.config
                .file_stem()
                .map_or_else(|| "experiment".into(), |s| s.to_string_lossy().into_owned())
        })
    };
    // A benchmark table (`[[row]]`s) is the benchmarks command's own config.
    if toml::from_str::<toml::Table>(&text).is_ok_and(|t| t.contains_key("row")) {
        let out = args.results.join(name_of(None));
        guard(&out, args)?;
        let mut argv = vec![
            "sensor-search".to_string(),
            "benchmarks".into(),
            "--config".into(),
            path.clone(),
        ];
        argv.extend(["--out".into(), out.display().to_string()]);
        argv.extend(args.overrides.iter().cloned());
        return crate::dispatch(parse(&argv, &path, None)?);
    }
    let file: ExperimentFile = toml::from_str(&text).map_err(|e| toml_error(&path, &text, &e))?;
    if !COMMANDS.contains(&file.command.as_str()) {
        return Err(input_error(format!(
            "config `{path}`: command `{}` is not one of {}",
            file.command,
            COMMANDS.join(", ")
        )));
    }
    let name = name_of(file.name.as_deref());
    let parts: Vec<(Option<&str>, toml::Table)> = if file.part.is_empty() {
        vec![(None, file.settings.clone())]
    } else {
        file.part
            .iter()
            .map(|p| {
                let mut merged = file.settings.clone();
                merged.extend(p.settings.clone());
                (Some(p.name.as_str()), merged)
            })
            .collect()
    };
    let out_of = |part: Option<&str>| {
        let dir = args.results.join(&name);
        part.map_or_else(|| dir.clone(), |p| dir.join(p))
    };
    for (part, _) in &parts {
        guard(&out_of(*part), args)?;
    }
    for (part, settings) in parts {
        let out = out_of(part);
        let mut argv = vec!["sensor-search".to_string(), file.command.clone()];
        if file.model.is_some() {
            if settings.contains_key("model") {
                return Err(input_error(format!(
                    "config `{path}` holds a [model] table and names a model file in its settings; keep one"
                )));
            }
            argv.extend(["--model".into(), path.clone()]);
        }
        for (key, value) in &settings {
            let words = flag(subcommand(&file.command), key, value).map_err(|e| {
                input_error(format!(
                    "config `{path}`{}: {e}",
                    part.map_or(String::new(), |p| format!(" part `{}`", shown(p)))
                ))
            })?;
            argv.extend(words);
        }
        let resumable = RESUMABLE.contains(&file.command.as_str())
            && (out.join(netobs::journal::FILE).is_file() || out.join("draw-01").is_dir());
        argv.push(if args.resume && resumable { "--resume" } else { "--out" }.into());
        argv.push(out.display().to_string());
        argv.extend(args.overrides.iter().cloned());
        crate::dispatch(parse(&argv, &path, part)?)?;
    }
    if file.command == "greedy" {
        netobs::report::write_greedy_parts(&args.results.join(&name))?;
    }
    Ok(())
}

/// A TOML or schema error with the line it is on and, when toml's message
/// leaves it out, the key: "config `x.toml` line 3: duplicate key `runs`".
fn toml_error(path: &str, text: &str, e: &toml::de::Error) -> anyhow::Error {
    let message = shown(e.message().trim());
    // A missing field's span is the table it is missing from: no line to give.
    let Some(span) = e
        .span()
        .filter(|s| s.start <= s.end && s.end <= text.len() && !message.starts_with("missing field"))
    else {
        return input_error(format!("config `{path}`: {message}"));
    };
    let line = text[..span.start].matches('\n').count() + 1;
    let line_start = text[..span.start].rfind('\n').map_or(0, |i| i + 1);
    let line_end = text[span.start..].find('\n').map_or(text.len(), |i| span.start + i);
    let before = &text[line_start..span.start];
    let spanned = &text[span.clone()];
    let after = text[span.end.min(line_end).max(span.start)..line_end].trim_start();
    // The span is the key itself (`runs = 1` twice), or a value after `key =`.
    let key = if spanned.trim().is_empty() || spanned.contains('\n') {
        None
    } else if before.contains('=') {
        before.split('=').next().map(str::trim).filter(|k| !k.is_empty())
    } else if after.starts_with('=') || after.starts_with('.') {
        Some(spanned.trim())
    } else {
        None
    };
    let text = match key.map(shown) {
        Some(key) if message.contains(&format!("`{key}`")) => message,
        Some(key) if !before.contains('=') => format!("{message} `{key}`"),
        Some(key) => format!("`{key}`: {message}"),
        None => message,
    };
    input_error(format!("config `{path}` line {line}: {text}"))
}

/// The clap definition of `command` (one of [`COMMANDS`]).
fn subcommand(command: &str) -> Option<clap::Command> {
    use clap::CommandFactory;
    Cli::command().find_subcommand(command).cloned()
}

/// Parses the words a config became; clap's error, as one line, names the problem.
fn parse(argv: &[String], path: &str, part: Option<&str>) -> Result<Cli> {
    Cli::try_parse_from(argv).map_err(|e| {
        use clap::error::ErrorKind;
        let what = match e.kind() {
            ErrorKind::DisplayHelp | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
                "`help` (or --help) asks for the help text, which a config cannot show; remove it".to_string()
            }
            ErrorKind::DisplayVersion => {
                "`version` (or --version) asks for the version, which a config cannot show; remove it".to_string()
            }
            _ => crate::setup::clap_message(&e),
        };
        input_error(format!(
            "config `{path}`{}: {what}",
            part.map_or(String::new(), |p| format!(" part `{}`", shown(p)))
        ))
    })
}

/// `key = value` as command-line words: `--key value`, `--flag` for true,
/// nothing for false, comma-joined arrays. `command` (the subcommand's clap
/// definition) tells switches, which take only true or false, from settings.
fn flag(command: Option<clap::Command>, key: &str, value: &toml::Value) -> Result<Vec<String>, String> {
    let long = key.replace('_', "-");
    let name = format!("--{long}");
    let shown_key = shown(key);
    if matches!(long.as_str(), "help" | "version") {
        return Err(format!(
            "`{shown_key}` is not a setting (it asks for the {long} text, which a config cannot show); remove it"
        ));
    }
    let takes_value = command.as_ref().and_then(|c| {
        c.get_arguments()
            .find(|a| a.get_long() == Some(long.as_str()))
            .map(|a| a.get_action().takes_values())
    });
    match (takes_value, value) {
        (Some(false), toml::Value::Boolean(_)) | (None, _) => {}
        (Some(false), other) => {
            return Err(format!(
                "`{shown_key}` is a switch: it must be true or false, not {}",
                shown(&other.to_string())
            ));
        }
        (Some(true), toml::Value::Boolean(b)) => {
            return Err(format!("`{shown_key}` takes a value, not {b}"));
        }
        (Some(true), _) => {}
    }
    let scalar = |v: &toml::Value| match v {
        toml::Value::String(s) => Ok(s.clone()),
        toml::Value::Integer(i) => Ok(i.to_string()),
        toml::Value::Float(f) => Ok(f.to_string()),
        _ => Err(format!(
            "`{shown_key}` must be a string, number, boolean or array of those"
        )),
    };
    Ok(match value {
        toml::Value::Boolean(true) => vec![name],
        toml::Value::Boolean(false) => Vec::new(),
        toml::Value::Array(items) => {
            let joined: Result<Vec<String>, String> = items.iter().map(scalar).collect();
            vec![name, joined?.join(",")]
        }
        v => vec![name, scalar(v)?],
    })
}
