//! From command-line arguments to checked library objects, plus the record of
//! every setting actually used (the `config` object of the JSON output).

use std::path::Path;
use std::sync::Arc;

use anyhow::{Context, Result};
use netobs_dynamics::{
    ChaoticSystem, CouplingVariable, Frequencies, KuramotoParams, Model, ModelSpec, NormalizeDefault, RosslerParams,
    TimeGrid, VarMask,
};
use netobs_filter::{
    COLLAPSED_NORM, Experiment, FilterConfig, FilterParams, Normalization, Precision, ProcessNoise, Resampler,
    collapsed_norms,
};
use netobs_search::{Objective, ObservabilityScorer, Racing};
use netobs_topology::{Graph, GraphSpec};
use serde::Serialize;

use crate::args::{DynamicsKind, FilterArgs, ModelArgs, NormalizeKind, PrecisionKind, ResampleKind};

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

pub use netobs_topology::shown;

/// The text of a file the user named (`what` says which: `config`, `edge list`).
/// A missing file, a directory or text that is not UTF-8 is an input error (exit
/// 2); any other failure to read is a runtime error (exit 1).
pub fn read_input(path: &Path, what: &str) -> Result<String> {
    let name = shown(&path.display().to_string());
    if path.is_dir() {
        return Err(input_error(format!("{what} `{name}` is a directory, not a file")));
    }
    let bytes = match std::fs::read(path) {
        Ok(bytes) => bytes,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(input_error(format!("{what} `{name}` does not exist")));
        }
        Err(e) => return Err(anyhow::Error::new(e).context(format!("cannot read {what} `{name}`"))),
    };
    String::from_utf8(bytes).map_err(|e| {
        input_error(format!(
            "{what} `{name}` is not UTF-8 text (invalid byte at offset {})",
            e.utf8_error().valid_up_to()
        ))
    })
}

/// Whether a `--graph` value that is no graph spec looks like a file name (it has
/// a directory part or an alphabetic extension), so a missing file says so.
fn looks_like_a_path(spec: &str) -> bool {
    let path = Path::new(spec);
    spec.contains(['/', '\\'])
        || (!spec.contains(':')
            && path
                .extension()
                .and_then(|e| e.to_str())
                .is_some_and(|e| !e.is_empty() && e.chars().all(|c| c.is_ascii_alphabetic())))
}

/// A generator spec, or else the path of an edge-list file.
pub fn load_graph(spec: &str) -> Result<Graph> {
    match GraphSpec::parse(spec) {
        Ok(parsed) => Ok(parsed.build()),
        Err(spec_error) => {
            let path = Path::new(spec);
            if path.exists() {
                let text = read_input(path, "edge list")?;
                Ok(Graph::from_edge_list(spec, &text)?)
            } else if looks_like_a_path(spec) {
                Err(input_error(format!(
                    "edge list `{}` does not exist (and it is not a graph spec such as chain15 or er:N:p:seed)",
                    shown(spec)
                )))
            } else {
                Err(spec_error.into())
            }
        }
    }
}

fn frequencies(choice: &str) -> Result<Frequencies> {
    Ok(match choice {
        "reference" => Frequencies::Reference,
        "sorted" => Frequencies::Sorted,
        "unimodal" => Frequencies::Unimodal,
        "random" => Frequencies::Random,
        list => Frequencies::Explicit(
            list.split(',')
                .map(|v| {
                    v.trim().parse::<f64>().map_err(|_| {
                        input_error(format!(
                            "--omega `{}`: `{}` is not a number (give reference, sorted, unimodal, random or v1,v2,…)",
                            shown(choice),
                            shown(v)
                        ))
                    })
                })
                .collect::<Result<_>>()?,
        ),
    })
}

/// The model, its graph, its time grid and the truth's initial state.
#[derive(Debug)]
pub struct ModelSetup {
    pub graph: Graph,
    pub model: Model,
    pub grid: TimeGrid,
    pub x0: Vec<f64>,
    pub record: ModelRecord,
}

impl ModelSetup {
    /// The variables a sensor measures unless --measure says otherwise:
    /// Kuramoto x, a model file's `measure`, else y.
    pub fn default_measure(&self) -> String {
        match &self.model {
            Model::Kuramoto(_) => "x".into(),
            Model::File(f) => f.spec().defaults().measure.clone(),
            Model::Rossler(_) | Model::Chaotic(_) => "y".into(),
        }
    }
}

/// Every model setting actually used.
#[derive(Debug, Clone, Serialize)]
pub struct ModelRecord {
    pub graph: String,
    pub dynamics: String,
    /// The model file (its name and text), for `--model`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub model_file: Option<ModelFileRecord>,
    /// ρ of the built-in networks (a model file's parameters are in its text).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub coupling: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub couple: Option<&'static str>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub omega: Option<String>,
    /// The node parameter's values (ω_i or a_i), node 1 first.
    pub node_parameter: Option<NodeParameterRecord>,
    pub horizon: f64,
    pub dt: f64,
    pub steps: usize,
    pub seed: u64,
}

#[derive(Debug, Clone, Serialize)]
pub struct NodeParameterRecord {
    pub name: String,
    pub values: Vec<f64>,
}

/// A model file as recorded: the path given and the text read, so a result
/// says exactly which equations produced it (and a resume refuses an edited file).
#[derive(Debug, Clone, Serialize)]
pub struct ModelFileRecord {
    pub path: String,
    pub source: String,
    /// `--param` settings, in the order given.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub params: Vec<(String, f64)>,
}

/// The model file `path`, parsed and compiled (a config with an inline
/// `[model]` table holds one too), with `--param NAME=VALUE` settings.
pub fn load_model_file(path: &Path, params: &[String]) -> Result<Arc<ModelSpec>> {
    let overrides = params
        .iter()
        .map(|p| {
            let parsed = p
                .split_once('=')
                .and_then(|(n, v)| Some((n.trim().to_string(), v.trim().parse::<f64>().ok()?)));
            parsed.ok_or_else(|| {
                input_error(format!(
                    "--param `{}`: expected NAME=VALUE with a number, e.g. rho=0.2",
                    shown(p)
                ))
            })
        })
        .collect::<Result<Vec<_>>>()?;
    let text = read_input(path, "model file")?;
    Ok(Arc::new(ModelSpec::parse_with(
        &path.display().to_string(),
        &text,
        &overrides,
    )?))
}

pub fn model_setup(args: &ModelArgs) -> Result<ModelSetup> {
    let (graph, model, default_dt, default_horizon, couple, omega) = if let Some(path) = &args.model {
        let spec = load_model_file(path, &args.params)?;
        let graph = match &args.graph {
            Some(g) => load_graph(g)?,
            None => Graph::from_edges(spec.name(), 1, &[])?,
        };
        let model = Model::File(spec.bind(&graph, args.seed)?);
        let d = spec.defaults();
        (graph, model, d.dt, d.horizon, None, None)
    } else if let Some(name) = &args.system {
        let system = ChaoticSystem::by_name(name)?;
        let graph = Graph::from_edges(name.as_str(), 1, &[])?;
        (graph, Model::Chaotic(system), system.default_step(), 200.0, None, None)
    } else {
        let spec = args.graph.as_deref().ok_or_else(|| {
            input_error("--graph is required (e.g. --graph chain15), or --system for a single system")
        })?;
        let graph = load_graph(spec)?;
        match args.dynamics {
            DynamicsKind::Kuramoto => {
                let params = KuramotoParams {
                    coupling: args.coupling,
                    frequencies: frequencies(&args.omega)?,
                };
                let model = Model::Kuramoto(params.check(&graph, args.seed)?);
                (graph, model, 0.1, 500.0, None, Some(args.omega.clone()))
            }
            DynamicsKind::Rossler => {
                let couple: CouplingVariable = args.couple.parse()?;
                let params = RosslerParams {
                    coupling: args.coupling,
                    couple,
                    ..RosslerParams::default()
                };
                let model = Model::Rossler(params.check(&graph)?);
                (graph, model, 0.01, 500.0, Some(couple.name()), None)
            }
        }
    };
    let dt = args.dt.unwrap_or(default_dt);
    let grid = TimeGrid::new(args.horizon.unwrap_or(default_horizon), dt)?;
    let x0 = model.initial_state(args.seed);
    let record = ModelRecord {
        graph: graph.name().to_string(),
        dynamics: model.name().to_string(),
        model_file: match &model {
            Model::File(f) => Some(ModelFileRecord {
                path: f.spec().file().to_string(),
                source: f.spec().source().to_string(),
                params: f.spec().overrides().to_vec(),
            }),
            _ => None,
        },
        coupling: match model {
            Model::Chaotic(_) => Some(0.0),
            Model::File(_) => None,
            Model::Kuramoto(_) | Model::Rossler(_) => Some(args.coupling),
        },
        couple,
        omega,
        node_parameter: model.node_parameter().map(|p| NodeParameterRecord {
            name: p.name.to_string(),
            values: p.values.to_vec(),
        }),
        horizon: grid.horizon(),
        dt,
        steps: grid.steps(),
        seed: args.seed,
    };
    Ok(ModelSetup {
        graph,
        model,
        grid,
        x0,
        record,
    })
}

/// Checked filter settings with what each sensor measures.
#[derive(Debug)]
pub struct FilterSetup {
    pub config: FilterConfig,
    pub measure: VarMask,
    pub runs: u64,
    pub normalization: Normalization,
    pub record: FilterRecord,
}

/// Every filter setting actually used.
#[derive(Debug, Clone, Serialize)]
pub struct FilterRecord {
    pub measure: String,
    pub particles: usize,
    pub runs: u64,
    pub sigma_w: SigmaRecord,
    pub sigma_v: f64,
    pub resample: &'static str,
    pub threshold: f64,
    pub normalize: &'static str,
    pub precision: &'static str,
}

pub fn precision(kind: PrecisionKind) -> Precision {
    match kind {
        PrecisionKind::Auto => Precision::Auto,
        PrecisionKind::F64 => Precision::F64,
        PrecisionKind::F32 => Precision::F32,
    }
}

/// σ_w as recorded: one number, or one per node variable.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum SigmaRecord {
    One(f64),
    PerVariable(std::collections::BTreeMap<String, f64>),
}

impl std::fmt::Display for SigmaRecord {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SigmaRecord::One(s) => write!(f, "{s}"),
            SigmaRecord::PerVariable(per) => {
                let parts: Vec<String> = per.iter().map(|(v, s)| format!("{v} {s}")).collect();
                f.write_str(&parts.join(", "))
            }
        }
    }
}

impl SigmaRecord {
    fn of(noise: ProcessNoise, layout: &netobs_dynamics::StateLayout) -> Self {
        match noise.single() {
            Some(s) => SigmaRecord::One(s),
            None => SigmaRecord::PerVariable(
                layout
                    .variables()
                    .iter()
                    .cloned()
                    .zip(noise.values().iter().copied())
                    .collect(),
            ),
        }
    }
}

pub fn filter_setup(args: &FilterArgs, model: &ModelSetup) -> Result<FilterSetup> {
    let setup = model;
    let model = &setup.model;
    let layout = model.layout();
    let measure_spec = args.measure.clone().unwrap_or_else(|| setup.default_measure());
    let measure = VarMask::parse(&measure_spec, &layout)?;
    check_runs(args.runs)?;
    let resampler = match args.resample {
        ResampleKind::Systematic => Resampler::Systematic,
        ResampleKind::Multinomial => Resampler::Multinomial,
        ResampleKind::Stratified => Resampler::Stratified,
        ResampleKind::Residual => Resampler::Residual,
    };
    let file_defaults = match model {
        Model::File(f) => Some(f.spec().defaults()),
        _ => None,
    };
    let normalization = match args.normalize {
        Some(NormalizeKind::PerNode) => Normalization::PerNode,
        Some(NormalizeKind::Global) => Normalization::Global,
        Some(NormalizeKind::PerVariable) => Normalization::PerVariable,
        None => match file_defaults.map(|d| d.normalize) {
            Some(NormalizeDefault::PerVariable) => Normalization::PerVariable,
            Some(NormalizeDefault::PerNode) | None => Normalization::PerNode,
        },
    };
    let sigma_w = match (&args.sigma_w, file_defaults) {
        (Some(given), _) => ProcessNoise::per_variable(given)?,
        (None, Some(d)) => ProcessNoise::per_variable(&d.sigma_w)?,
        (None, None) => ProcessNoise::from(match model {
            Model::Rossler(_) => 0.01,
            _ => 0.1,
        }),
    };
    let sigma_v = args.sigma_v.or(file_defaults.map(|d| d.sigma_v)).unwrap_or(0.1);
    let config = FilterParams {
        particles: args.particles,
        threshold: args.threshold,
        resampler,
        sigma_w,
        sigma_v,
        precision: precision(args.precision),
    }
    .check()?;
    let record = FilterRecord {
        measure: measure.letters(&layout),
        particles: config.particles(),
        runs: args.runs,
        sigma_w: SigmaRecord::of(sigma_w, &layout),
        sigma_v: config.sigma_v(),
        resample: resampler.name(),
        threshold: config.threshold(),
        normalize: normalization.name(),
        precision: config.precision().name(),
    };
    Ok(FilterSetup {
        config,
        measure,
        runs: args.runs,
        normalization,
        record,
    })
}

/// Simulates the truth and pairs it with the filter; the record then names the
/// precision the runs use (what `auto` resolved to).
pub fn experiment(model: &ModelSetup, filter: &mut FilterSetup) -> Result<Experiment<Model>> {
    let experiment = Experiment::new(
        model.model.clone(),
        model.model.layout(),
        &model.x0,
        model.grid,
        filter.config,
        model.record.seed,
    )?;
    filter.record.precision = experiment.precision().name();
    warn_collapsed_norms(&experiment, filter.normalization);
    Ok(experiment)
}

/// Warns when a node's state norm barely moves beside its variables (an
/// oscillator on a circle): dividing by the norm's range then inflates η.
fn warn_collapsed_norms(experiment: &Experiment<Model>, normalization: Normalization) {
    let nodes = collapsed_norms(experiment.truth(), experiment.layout(), normalization);
    if nodes.is_empty() {
        return;
    }
    let shown: Vec<String> = nodes.iter().take(8).map(|i| (i + 1).to_string()).collect();
    let more = if nodes.len() > 8 {
        format!(" and {} more", nodes.len() - 8)
    } else {
        String::new()
    };
    crate::output::warn(&format!(
        "the state norm of node{} {}{more} ranges over less than {}% of its variables' ranges (second half of the truth), so --normalize {} divides by a near-constant and inflates η; --normalize per-variable divides each variable's error by its own range",
        if nodes.len() == 1 { "" } else { "s" },
        shown.join(", "),
        COLLAPSED_NORM * 100.0,
        normalization.name()
    ));
}

/// Warnings about the graph on stderr (dropped edges, several components).
pub fn report_graph(graph: &Graph) {
    for w in graph.warnings() {
        crate::output::warn(w);
    }
    if !graph.is_connected() {
        crate::output::warn(&format!(
            "graph `{}` is disconnected ({} components)",
            graph.name(),
            graph.components()
        ));
    }
}

/// Writes the JSON and CSV results where `--json`, `--csv` and `--out DIR` ask
/// (DIR/STEM.json, DIR/STEM.csv).
pub fn write_results(args: &crate::args::OutputArgs, stem: &str, json: &[u8], csv: &[u8]) -> Result<()> {
    if let Some(dir) = args.dir() {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create directory `{}`", dir.display()))?;
        crate::output::write_to(&dir.join(format!("{stem}.json")), json)?;
        crate::output::write_to(&dir.join(format!("{stem}.csv")), csv)?;
    }
    if let Some(path) = &args.json {
        crate::output::write_to(path, json)?;
    }
    if let Some(path) = &args.csv {
        crate::output::write_to(path, csv)?;
    }
    Ok(())
}

/// True when `--json -` or `--csv -` claims stdout for machine output.
pub fn stdout_taken(args: &crate::args::OutputArgs) -> bool {
    [&args.json, &args.csv]
        .into_iter()
        .flatten()
        .any(|p| crate::output::is_stdout(p))
}

/// `--sensors`, which a single system (one node) may leave out.
pub fn sensor_spec(given: Option<&str>, model: &ModelSetup) -> Result<String> {
    match given {
        Some(spec) => Ok(spec.to_string()),
        None if model.graph.node_count() == 1 => Ok("1".into()),
        None => Err(input_error("--sensors is required (e.g. --sensors 1,15)")),
    }
}

/// `--transient` in seconds, default 20% of the horizon; must leave samples.
pub fn transient(given: Option<f64>, model: &ModelSetup) -> Result<f64> {
    let horizon = model.grid.horizon();
    let transient = given.unwrap_or(0.2 * horizon);
    if transient.is_finite() && (0.0..horizon).contains(&transient) {
        Ok(transient)
    } else {
        Err(input_error(format!(
            "--transient {transient}: must lie in [0, horizon = {horizon})"
        )))
    }
}

/// The racing settings, `None` with `--fixed-runs`; `default_keep` when `--keep` is not given.
pub fn racing(args: &crate::args::RacingArgs, default_keep: usize) -> Result<Option<Racing>> {
    if args.fixed_runs {
        return Ok(None);
    }
    Ok(Some(
        Racing {
            keep: args.keep.unwrap_or(default_keep),
            confidence: args.confidence,
            round: args.round,
        }
        .check()?,
    ))
}

/// Racing settings as recorded in the JSON `config`.
#[derive(Debug, Clone, Serialize)]
pub struct RacingRecord {
    pub keep: usize,
    pub confidence: f64,
    pub round: u64,
}

impl From<Racing> for RacingRecord {
    fn from(r: Racing) -> Self {
        RacingRecord {
            keep: r.keep,
            confidence: r.confidence,
            round: r.round,
        }
    }
}

/// `--score NAME` as an [`Objective`].
pub fn objective(name: &str) -> Result<Objective> {
    Objective::by_name(name).ok_or_else(|| {
        input_error(format!(
            "--score `{name}`: expected one of {}",
            Objective::NAMES.join(", ")
        ))
    })
}

/// δ_o, Gramian and structural scores along `experiment`'s truth, after `transient` seconds.
pub fn observability_scorer<'a>(
    experiment: &'a Experiment<Model>,
    model: &ModelSetup,
    transient: f64,
    stride: usize,
) -> Result<ObservabilityScorer<'a, Model>> {
    let steps = (transient / model.grid.dt()).round() as usize;
    Ok(ObservabilityScorer::new(
        experiment.model(),
        experiment.truth(),
        experiment.layout().clone(),
        steps,
        stride,
        model.record.seed,
    )?)
}

/// The most Monte Carlo runs per set (`--runs`): far beyond any study's 100, and
/// small enough that runs × sets never overflows a counter.
pub const MAX_RUNS: u64 = 1_000_000;

/// `--runs`: at least one, at most [`MAX_RUNS`].
pub fn check_runs(runs: u64) -> Result<()> {
    if runs == 0 {
        return Err(input_error("--runs = 0: need at least one Monte Carlo run"));
    }
    if runs > MAX_RUNS {
        return Err(input_error(format!(
            "--runs = {runs}: the limit is {MAX_RUNS} Monte Carlo runs per set"
        )));
    }
    Ok(())
}

/// The fewest and most bootstrap replicates (`--bootstrap`) a 95% interval is
/// computed from: fewer than 10 put the 2.5% and 97.5% points on the extremes
/// of a handful of draws (0 collapses every interval to [ρ, ρ]).
pub const BOOTSTRAP_REPLICATES: std::ops::RangeInclusive<usize> = 10..=1_000_000;

/// `--bootstrap` within [`BOOTSTRAP_REPLICATES`].
pub fn check_bootstrap(bootstrap: usize) -> Result<()> {
    if BOOTSTRAP_REPLICATES.contains(&bootstrap) {
        Ok(())
    } else {
        Err(input_error(format!(
            "--bootstrap {bootstrap}: the confidence intervals need {} to {} bootstrap replicates (default 1000)",
            BOOTSTRAP_REPLICATES.start(),
            BOOTSTRAP_REPLICATES.end()
        )))
    }
}

/// The checks of `rank` that come before any work: the bootstrap count, then
/// that every output can be written.
pub fn preflight_rank(args: &crate::args::RankArgs) -> Result<()> {
    check_bootstrap(args.bootstrap)?;
    check_output(&args.output)
}

/// Finds an unwritable `--out`, `--json` or `--csv` before the work starts, not
/// after it (when the results would be lost): creates the directory (or the
/// file's), writes a probe file where the results will go and removes it. A
/// `--resume` directory that does not exist is left to the command's own check.
pub fn check_output(args: &crate::args::OutputArgs) -> Result<()> {
    if let Some(dir) = &args.out {
        probe_dir(dir)?;
    }
    if let Some(dir) = args.resume.as_ref().filter(|d| d.is_dir()) {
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
