//! `sensor-search run CONFIG [-- FLAGS]`: an experiment file from `configs/`.
//!
//! A config names a subcommand and its settings, written with the command-line
//! flag names (`sigma_w` or `sigma-w`), plus optional `[[part]]` tables that
//! each override some settings (e.g. the four ω arrangements of one figure). Each
//! part runs as `sensor-search COMMAND --flag value … --out results/NAME/PART
//! FLAGS…`, parsed by the same clap definitions as the command line, so unknown
//! keys and wrong types get the command line's errors and later flags override
//! the config's values.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Args, Parser};
use serde::Deserialize;

use crate::args::Cli;
use crate::setup::input_error;

#[derive(Debug, Clone, Args)]
pub struct RunArgs {
    /// The experiment file.
    pub config: PathBuf,
    /// Results go to DIR/NAME (NAME: the config's `name`, else its file stem).
    #[arg(long, value_name = "DIR", default_value = "results")]
    pub results: PathBuf,
    /// Continue an interrupted run: parts that left a checkpoint (rank, greedy,
    /// eval) resume from it, the others run again.
    #[arg(long)]
    pub resume: bool,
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
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Part {
    name: String,
    #[serde(default)]
    settings: toml::Table,
}

const COMMANDS: [&str; 5] = ["rank", "eval", "greedy", "deltao", "benchmarks"];

/// Commands that keep a checkpoint in their --out directory.
const RESUMABLE: [&str; 3] = ["rank", "eval", "greedy"];

pub fn run(args: &RunArgs) -> Result<()> {
    let path = args.config.display().to_string();
    let text = std::fs::read_to_string(&args.config).with_context(|| format!("cannot read config `{path}`"))?;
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
    let file: ExperimentFile =
        toml::from_str(&text).map_err(|e| input_error(format!("config `{path}`: {}", e.message().trim())))?;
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
    for (part, settings) in parts {
        let mut out = args.results.join(&name);
        if let Some(part) = part {
            out = out.join(part);
        }
        let mut argv = vec!["sensor-search".to_string(), file.command.clone()];
        for (key, value) in &settings {
            argv.extend(flag(key, value).map_err(|e| input_error(format!("config `{path}`: {e}")))?);
        }
        let resumable = RESUMABLE.contains(&file.command.as_str()) && out.join(crate::checkpoint::FILE).is_file();
        argv.push(if args.resume && resumable { "--resume" } else { "--out" }.into());
        argv.push(out.display().to_string());
        argv.extend(args.overrides.iter().cloned());
        crate::dispatch(parse(&argv, &path, part)?)?;
    }
    Ok(())
}

/// Parses the words a config became; clap's first error line names the problem.
fn parse(argv: &[String], path: &str, part: Option<&str>) -> Result<Cli> {
    Cli::try_parse_from(argv).map_err(|e| {
        let message = e.to_string();
        let first = message
            .lines()
            .next()
            .unwrap_or("invalid settings")
            .trim_start_matches("error: ");
        input_error(format!(
            "config `{path}`{}: {first}",
            part.map_or(String::new(), |p| format!(" part `{p}`"))
        ))
    })
}

/// `key = value` as command-line words: `--key value`, `--flag` for true,
/// nothing for false, comma-joined arrays.
fn flag(key: &str, value: &toml::Value) -> Result<Vec<String>, String> {
    let name = format!("--{}", key.replace('_', "-"));
    let scalar = |v: &toml::Value| match v {
        toml::Value::String(s) => Ok(s.clone()),
        toml::Value::Integer(i) => Ok(i.to_string()),
        toml::Value::Float(f) => Ok(f.to_string()),
        _ => Err(format!("`{key}` must be a string, number, boolean or array of those")),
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
