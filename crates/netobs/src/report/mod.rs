//! A result folder, rendered from its document by the one code path every front
//! end calls: `NAME.json` (the document), `NAME.csv` (its table), the SVG figures
//! and report.md. Every command's `--out DIR`, Python's `out=DIR` and
//! `sensor-search report DIR` (which reads the document back, typed) write it here.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use netobs_topology::shown;
use serde::de::DeserializeOwned;

use crate::error::{Error, Result, input};
use crate::greedy::GreedyDocument;
use crate::rank::RankDocument;
use crate::records::{EtaRecord, VERSION, to_json};

mod eval;
mod greedy;
pub mod plots;
mod rank;
mod sweep;
mod tables;

pub use eval::write_eval;
pub use greedy::{greedy_parts, write_greedy, write_greedy_parts};
pub use rank::write_rank;
pub use sweep::{
    changes, intervention_csv, short_name, sweep_csv, sweep_statistics, vary_name, write_intervention, write_sweep,
};
pub use tables::{write_benchmarks, write_deltao, write_simulation, write_structure, write_tune};

/// The format of the result documents this version writes and reads. A document
/// without `schema` is of format 1.
pub const SCHEMA: u32 = 1;

/// `SCHEMA`, for a document that does not record it.
pub(crate) fn schema_one() -> u32 {
    1
}

/// A results folder's document, read back.
#[derive(Debug)]
pub enum Folder {
    Rank(Box<RankDocument>),
    Greedy(Box<GreedyDocument>),
    /// Greedy searches in the subdirectories (the parts of a `run` config), by name.
    GreedyParts(Vec<(String, GreedyDocument)>),
}

impl Folder {
    /// The document in `dir`: result.json (a ranking), else greedy.json, else
    /// two or more subdirectories with greedy.json. A file that is not JSON,
    /// another program's JSON or a document of another schema is refused,
    /// naming the file and the first field that does not fit.
    pub fn read(dir: &Path) -> Result<Folder> {
        let name = shown(&dir.display().to_string());
        if !dir.exists() {
            return Err(input(format!(
                "`{name}` does not exist (give the --out directory of a ranking)"
            )));
        }
        if !dir.is_dir() {
            return Err(input(format!(
                "`{name}` is not a directory (give the --out directory of a ranking)"
            )));
        }
        let result = dir.join("result.json");
        if result.exists() {
            return Ok(Folder::Rank(Box::new(read_document(&result, "rank")?)));
        }
        let greedy = dir.join("greedy.json");
        if greedy.is_file() {
            return Ok(Folder::Greedy(Box::new(read_document(&greedy, "greedy")?)));
        }
        let parts = greedy_parts(dir)?;
        if parts.len() >= 2 {
            return Ok(Folder::GreedyParts(parts));
        }
        Err(input(format!(
            "`{}` does not exist: is `{name}` the --out directory of a ranking?",
            shown(&result.display().to_string())
        )))
    }

    /// Writes DIR/report.md from the document.
    pub fn write_report(&self, dir: &Path) -> Result<()> {
        match self {
            Folder::Rank(doc) => rank::write_report(dir, doc),
            Folder::Greedy(doc) => greedy::write_report(dir, doc),
            Folder::GreedyParts(parts) => greedy::write_parts_report(dir, parts),
        }
    }
}

/// The document of `command` (`rank` or `greedy`) in the file `path`.
pub(crate) fn read_document<T: DeserializeOwned>(path: &Path, command: &str) -> Result<T> {
    let name = shown(&path.display().to_string());
    let text = std::fs::read(path).map_err(|cause| Error::Io {
        context: format!("cannot read `{name}`"),
        cause,
    })?;
    let value: serde_json::Value =
        serde_json::from_slice(&text).map_err(|e| input(format!("`{name}` is not JSON: {e}")))?;
    let table = if command == "greedy" { "steps" } else { "sets" };
    if !value.get(table).is_some_and(serde_json::Value::is_array) {
        let file = path
            .file_name()
            .map_or_else(String::new, |f| f.to_string_lossy().into_owned());
        if value.get("sensors").is_some() && value.get("eta").is_some() {
            return Err(input(format!(
                "`{name}` is an evaluation of one set (`eval`): report reads rankings and greedy searches"
            )));
        }
        return Err(input(format!("{file} has no `{table}`: is it a {command} result?")));
    }
    let ours = format!("sensor-search {VERSION} (schema {SCHEMA})");
    let written_by = match value.get("version").and_then(|v| v.as_str()) {
        Some(v) => format!("sensor-search {}", shown(v)),
        None => "a program that records no `version`".into(),
    };
    let schema = value.get("schema").map_or(Some(1), serde_json::Value::as_u64);
    if schema != Some(u64::from(SCHEMA)) {
        let theirs = value
            .get("schema")
            .map_or_else(String::new, |s| format!(" (schema {s})"));
        return Err(input(format!(
            "`{name}` was written by {written_by}{theirs}; this is {ours}: rerun the {command} to report on it"
        )));
    }
    serde_path_to_error::deserialize(value).map_err(|e| {
        let at = match e.path().to_string().as_str() {
            "." => String::new(),
            path => format!(" at `{path}`"),
        };
        input(format!(
            "`{name}` is not a {command} result of {ours}: {}{at} (written by {written_by}); rerun the {command} \
             to report on it",
            e.inner()
        ))
    })
}

/// Writes `bytes` to `path` through a temporary file beside it, so an
/// interrupted write never leaves half a file.
pub(crate) fn write_file(path: &Path, bytes: &[u8]) -> Result<()> {
    let io = |what: &str, path: &Path| {
        let context = format!("cannot {what} `{}`", path.display());
        move |cause| Error::Io { context, cause }
    };
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(io("create directory", dir))?;
    }
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    std::fs::write(&tmp, bytes).map_err(io("write", &tmp))?;
    std::fs::rename(&tmp, path).map_err(io("write", path))
}

/// A table as CSV: the header, then the rows.
pub fn csv_bytes(header: &[&str], rows: impl IntoIterator<Item = Vec<String>>) -> Result<Vec<u8>> {
    let encode = |e: csv::Error| Error::Render(format!("cannot encode CSV: {e}"));
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(header).map_err(encode)?;
    for row in rows {
        w.write_record(&row).map_err(encode)?;
    }
    w.into_inner()
        .map_err(|e| Error::Render(format!("cannot encode CSV: {}", e.error())))
}

/// Writes DIR/NAME.json and DIR/NAME.csv.
fn write_document<T: serde::Serialize>(dir: &Path, name: &str, document: &T, csv: &[u8]) -> Result<()> {
    write_file(&dir.join(format!("{name}.json")), to_json(document)?.as_bytes())?;
    write_file(&dir.join(format!("{name}.csv")), csv)
}

/// A "Figures" section linking every SVG in `dir`.
fn figures(dir: &Path, md: &mut String) {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .map(|entries| {
            entries
                .filter_map(|e| e.ok()?.file_name().into_string().ok())
                .filter(|n| n.ends_with(".svg"))
                .collect()
        })
        .unwrap_or_default();
    names.sort();
    if !names.is_empty() {
        let _ = writeln!(md, "\n## Figures\n");
        for p in names {
            let _ = writeln!(md, "- [{p}]({p})");
        }
    }
}

/// `500 f32 particles · up to 100 runs · horizon 500 s · seed 0` (an EnKF's
/// members with their localisation and inflation).
fn filter_settings(model: &crate::setup::ModelRecord, filter: &crate::setup::FilterRecord) -> String {
    let ensemble = match (filter.localize, filter.inflation) {
        (None, None) => String::new(),
        (None, inflation) => format!(" (global, inflation {})", number(inflation)),
        (hops, inflation) => format!(
            " (localised over {} hops, inflation {})",
            number(hops),
            number(inflation)
        ),
    };
    format!(
        "{}{ensemble} · up to {} runs · horizon {} s · seed {}",
        particles(filter.particles, &filter.precision, &filter.filter),
        filter.runs,
        number(Some(model.horizon)),
        model.seed
    )
}

/// `500 particles`, `500 f32 particles` when the particles are f32, or `EnKF of 100 members`.
pub fn particles(count: impl std::fmt::Display, precision: &str, filter: &str) -> String {
    if filter == "enkf" {
        format!("EnKF of {count} members")
    } else if precision == "f32" {
        format!("{count} f32 particles")
    } else {
        format!("{count} particles")
    }
}

/// The set as figures label it: `1,15`, `1:xz,15:y` when the sensors measure
/// different variables, or the graph file's labels.
fn set_label(e: &EtaRecord) -> String {
    if let Some(labels) = &e.sensor_labels {
        return labels.join(",");
    }
    let uniform = e.variables.windows(2).all(|w| w[0] == w[1]);
    let names: Vec<String> = e
        .sensors
        .iter()
        .zip(&e.variables)
        .map(|(id, v)| if uniform { id.to_string() } else { format!("{id}:{v}") })
        .collect();
    names.join(",")
}

/// A number to `decimals` decimals, or `-`.
fn cell(value: Option<f64>, decimals: usize) -> String {
    value.map_or_else(|| "-".into(), |v| format!("{v:.decimals$}"))
}

/// A number to 5 decimals, or `-`.
fn num(v: Option<f64>) -> String {
    v.map_or_else(|| "-".into(), |x| format!("{x:.5}"))
}

/// A set's sensors as `{1, 15}` (labels on a graph file's graph).
fn sensors(ids: &[usize], labels: Option<&[String]>) -> String {
    let names: Vec<String> = match labels {
        Some(labels) => labels.to_vec(),
        None => ids.iter().map(usize::to_string).collect(),
    };
    format!("{{{}}}", names.join(", "))
}

/// A number as the document writes it (`500.0`), or `-`.
fn number(v: Option<f64>) -> String {
    v.and_then(|x| serde_json::to_string(&x).ok())
        .unwrap_or_else(|| "-".into())
}
