//! The study's table of the five 3-D chaotic systems. Per (system, measured
//! variable): δ_o along the truth and the quartiles of the filter's η under both
//! normalisations (METHOD.md §4: the norm's range, as the study's scripts, and each
//! variable's own range), then the variable ranking each measure implies.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Instant;

use netobs_dynamics::{ChaoticSystem, Model, SensorSet, TimeGrid, VarMask};
use netobs_filter::{
    EtaScore, Experiment, FilterConfig, FilterParams, MonteCarlo, Normalization, Precision, Ranges, Resampler,
};
use netobs_observability::global_delta_o;
use serde::{Deserialize, Serialize};

use crate::error::{Result, input, setting};
use crate::records::{Timing, VERSION, csv_number};
use crate::session::Session;
use crate::setup::{MAX_RUNS, read_input};

/// The committed table, built in so every front end works from any directory.
const DEFAULT_CONFIG: &str = include_str!("../../../configs/chaotic-benchmarks.toml");
const DEFAULT_SOURCE: &str = "configs/chaotic-benchmarks.toml (built in)";
/// A benchmark's variables, as rows name them.
pub(crate) const VARIABLES: [&str; 3] = ["x", "y", "z"];

/// The table to compute: a config (default: the built-in
/// configs/chaotic-benchmarks.toml) with some of its settings overridden.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BenchmarksRequest {
    /// A config file of settings and `[[row]]`s.
    pub config: Option<PathBuf>,
    pub particles: Option<usize>,
    pub runs: Option<u64>,
    pub horizon: Option<f64>,
    pub seed: Option<u64>,
    /// Only this system's rows: rossler, lorenz, lorenz84, cord, chua.
    pub system: Option<String>,
    /// f64 (the default, like the study) or f32 for the whole table; no `auto`,
    /// which could resolve differently row by row.
    pub precision: TablePrecision,
    /// Where the truth starts.
    pub start: TruthStart,
    /// Both noise variances of every row multiplied by this (default 1).
    pub noise_scale: Option<f64>,
}

/// Where a benchmark's truth starts (the filter starts there too, x̂(0) = x(0)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "kebab-case")]
pub enum TruthStart {
    /// x(0) ~ N(0, I) from the seed: the first seconds are a transient towards
    /// the attractor, inside η and the ranges that normalise it.
    #[default]
    Gaussian,
    /// The N(0, I) draw integrated for [`BURN_IN`] seconds first: x(0) is on the attractor.
    Attractor,
}

/// Seconds integrated from the N(0, I) draw before an on-attractor truth starts.
pub const BURN_IN: f64 = 100.0;

impl TruthStart {
    /// The start as the config record and `--start` name it.
    pub fn name(self) -> &'static str {
        match self {
            TruthStart::Gaussian => "gaussian",
            TruthStart::Attractor => "attractor",
        }
    }
}

/// One precision for the whole table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "kebab-case")]
pub enum TablePrecision {
    #[default]
    F64,
    F32,
}

/// The config file as written.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct ConfigFile {
    pub particles: usize,
    pub runs: u64,
    pub horizon: f64,
    pub transient: f64,
    pub stride: usize,
    pub seed: u64,
    pub threshold: f64,
    pub resample: String,
    #[serde(rename = "row")]
    pub rows: Vec<RowSpec>,
}

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RowSpec {
    pub system: String,
    pub variable: String,
    pub process_variance: f64,
    /// The sensors' noise variance, which the filter assumes too unless
    /// `filter_measurement_variance` is given.
    pub measurement_variance: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub filter_measurement_variance: Option<f64>,
}

/// Every setting actually used.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ConfigRecord {
    pub source: String,
    pub particles: usize,
    pub runs: u64,
    pub horizon: f64,
    pub transient: f64,
    pub stride: usize,
    pub seed: u64,
    pub threshold: f64,
    pub resample: String,
    pub normalize: String,
    pub precision: String,
    pub truth: String,
    pub start: TruthStart,
    pub noise_scale: f64,
    pub filter_model: String,
    pub system: Option<String>,
}

/// One checked row of the table.
#[derive(Debug)]
pub(crate) struct Row {
    pub system: ChaoticSystem,
    pub variable: usize,
    pub process_variance: f64,
    /// The sensors' noise variance.
    pub measurement_variance: f64,
    /// What the filter assumes it is.
    pub filter_measurement_variance: f64,
    pub grid: TimeGrid,
    pub filter: FilterConfig,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RowRecord {
    pub system: String,
    pub variable: String,
    pub process_variance: f64,
    /// The sensors' noise variance.
    pub measurement_variance: f64,
    /// The measurement noise variance the filter assumes.
    pub filter_measurement_variance: f64,
    pub sigma_w: f64,
    pub sigma_v: f64,
    pub dt: f64,
    pub steps: usize,
    pub delta_o: f64,
    pub delta_o_svd: f64,
    pub resolvable: bool,
    pub svd_resolvable: bool,
    pub resolvable_fraction: f64,
    pub delta_o_samples: usize,
    /// η normalised by the range of the state's norm (the study's scripts).
    pub eta_q1: Option<f64>,
    pub eta: Option<f64>,
    pub eta_q3: Option<f64>,
    /// η as the mean over x, y, z of each variable's RMSE over its own range.
    pub eta_per_variable_q1: Option<f64>,
    pub eta_per_variable: Option<f64>,
    pub eta_per_variable_q3: Option<f64>,
    pub runs: usize,
    pub diverged: usize,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RankingRecord {
    pub delta_o: String,
    pub eta: String,
    pub agree: bool,
    pub eta_per_variable: String,
    pub agree_per_variable: bool,
}

/// The result document of the benchmarks table.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct BenchmarksDocument {
    pub config: ConfigRecord,
    pub rows: Vec<RowRecord>,
    pub rankings: BTreeMap<String, RankingRecord>,
    pub version: String,
    pub timing: Timing,
}

impl BenchmarksDocument {
    /// result.csv's header: one column per row field the table shows.
    pub const CSV_COLUMNS: [&'static str; 16] = [
        "system",
        "variable",
        "process_variance",
        "measurement_variance",
        "filter_measurement_variance",
        "delta_o",
        "delta_o_svd",
        "resolvable",
        "eta_q1",
        "eta",
        "eta_q3",
        "eta_per_variable_q1",
        "eta_per_variable",
        "eta_per_variable_q3",
        "runs",
        "diverged",
    ];

    /// result.csv's rows, one per (system, variable), in [`Self::CSV_COLUMNS`]' order.
    pub fn csv_rows(&self) -> Vec<Vec<String>> {
        self.rows
            .iter()
            .map(|r| {
                vec![
                    r.system.clone(),
                    r.variable.clone(),
                    csv_number(Some(r.process_variance)),
                    csv_number(Some(r.measurement_variance)),
                    csv_number(Some(r.filter_measurement_variance)),
                    csv_number(Some(r.delta_o)),
                    csv_number(Some(r.delta_o_svd)),
                    r.resolvable.to_string(),
                    csv_number(r.eta_q1),
                    csv_number(r.eta),
                    csv_number(r.eta_q3),
                    csv_number(r.eta_per_variable_q1),
                    csv_number(r.eta_per_variable),
                    csv_number(r.eta_per_variable_q3),
                    r.runs.to_string(),
                    r.diverged.to_string(),
                ]
            })
            .collect()
    }
}

/// Computes the table: every row's δ_o and η quartiles, then the rankings.
pub fn benchmarks(request: &BenchmarksRequest, session: &Session<'_>) -> Result<BenchmarksDocument> {
    let started = Instant::now();
    let (source, text) = config_text(request.config.as_deref())?;
    let Plan {
        record: config, rows, ..
    } = plan(request, source, &text, true)?;
    let monte_carlo = MonteCarlo::new(session.threads)?;
    session
        .progress
        .set_total((rows.len() as u64).saturating_mul(config.runs));
    let mut records = Vec::with_capacity(rows.len());
    for row in &rows {
        records.push(evaluate(row, &config, &monte_carlo, &|| session.progress.advance())?);
        let last = records.last().expect("just pushed");
        if last.diverged > 0 {
            (session.warn)(&format!(
                "{} {}: {} of {} runs diverged and are left out of the quartiles",
                last.system, last.variable, last.diverged, last.runs
            ));
        }
    }
    Ok(BenchmarksDocument {
        rankings: rankings(&records),
        config,
        rows: records,
        version: VERSION.into(),
        timing: Timing {
            wall_seconds: started.elapsed().as_secs_f64(),
            threads: monte_carlo.threads(),
        },
    })
}

/// A config as parsed, and checked with the request's overrides.
#[derive(Debug)]
pub(crate) struct Plan {
    pub file: ConfigFile,
    pub record: ConfigRecord,
    pub rows: Vec<Row>,
}

/// The config `source` of a request: the file it names, or the built-in table.
pub(crate) fn config_text(config: Option<&std::path::Path>) -> Result<(String, String)> {
    Ok(match config {
        Some(path) => (path.display().to_string(), read_input(path, "config")?),
        None => (DEFAULT_SOURCE.to_string(), DEFAULT_CONFIG.to_string()),
    })
}

/// Parses and checks the config with the command-line overrides, before any
/// work; `transient` and `stride` only where δ_o is computed (`delta_o`).
pub(crate) fn plan(args: &BenchmarksRequest, source: String, text: &str, delta_o: bool) -> Result<Plan> {
    let file: ConfigFile = toml::from_str(text).map_err(|e| {
        let line = e.span().map_or(String::new(), |s| {
            format!("line {}: ", text[..s.start].matches('\n').count() + 1)
        });
        input(format!("config `{source}`: {line}{}", e.message().replace('\n', " ")))
    })?;
    let precision = match args.precision {
        TablePrecision::F64 => Precision::F64,
        TablePrecision::F32 => Precision::F32,
    };
    let overridden = |key: &str| match key {
        "particles" => args.particles.is_some(),
        "runs" => args.runs.is_some(),
        "horizon" => args.horizon.is_some(),
        _ => false,
    };
    let name = |key: &str| {
        if overridden(key) {
            setting(key)
        } else {
            format!("config `{source}`: `{key}`")
        }
    };
    let particles = args.particles.unwrap_or(file.particles);
    let runs = args.runs.unwrap_or(file.runs);
    let horizon = args.horizon.unwrap_or(file.horizon);
    let seed = args.seed.unwrap_or(file.seed);
    let (transient, stride, threshold) = (file.transient, file.stride, file.threshold);
    let noise_scale = args.noise_scale.unwrap_or(1.0);
    if !(noise_scale.is_finite() && noise_scale > 0.0) {
        return Err(input(format!(
            "{} = {noise_scale}: must be a positive finite factor",
            setting("noise_scale")
        )));
    }
    if particles == 0 {
        return Err(input(format!("{} = 0: need at least one particle", name("particles"))));
    }
    if runs == 0 || runs > MAX_RUNS {
        return Err(input(format!(
            "{} = {runs}: need 1 to {} Monte Carlo runs",
            name("runs"),
            MAX_RUNS
        )));
    }
    if !(horizon.is_finite() && horizon > 0.0) {
        return Err(input(format!(
            "{} = {horizon}: must be a positive finite number of seconds",
            name("horizon")
        )));
    }
    if delta_o && !(transient.is_finite() && (0.0..horizon).contains(&transient)) {
        return Err(input(format!(
            "{} = {transient}: must be at least 0 and shorter than the horizon ({horizon} s)",
            name("transient")
        )));
    }
    if delta_o && stride == 0 {
        return Err(input(format!("{} = 0: must be at least 1", name("stride"))));
    }
    if !(0.0..=1.0).contains(&threshold) {
        return Err(input(format!(
            "{} = {threshold}: is a fraction of the particle count and must lie in [0, 1]",
            name("threshold")
        )));
    }
    let resampler = Resampler::by_name(&file.resample).ok_or_else(|| {
        input(format!(
            "{} = \"{}\": expected one of {}",
            name("resample"),
            file.resample,
            Resampler::NAMES.join(", ")
        ))
    })?;
    if file.rows.is_empty() {
        return Err(input(format!("config `{source}`: no [[row]] tables")));
    }
    let mut rows: Vec<Row> = Vec::with_capacity(file.rows.len());
    for (i, spec) in file.rows.iter().enumerate() {
        let at = format!("config `{source}`: row {}", i + 1);
        let system = ChaoticSystem::by_name(&spec.system).map_err(|e| input(format!("{at}: {e}")))?;
        let variable = VARIABLES.iter().position(|v| *v == spec.variable).ok_or_else(|| {
            input(format!(
                "{at}: variable = \"{}\": expected one of x, y, z",
                spec.variable
            ))
        })?;
        let at = format!("{at} ({} {})", system.name(), spec.variable);
        let filter_measurement_variance = spec.filter_measurement_variance.unwrap_or(spec.measurement_variance);
        for (key, v) in [
            ("process_variance", spec.process_variance),
            ("measurement_variance", spec.measurement_variance),
            ("filter_measurement_variance", filter_measurement_variance),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(input(format!("{at}: {key} = {v}: must be a positive finite number")));
            }
        }
        if rows.iter().any(|r| r.system == system && r.variable == variable) {
            return Err(input(format!(
                "{at}: the same system and variable appear in an earlier row"
            )));
        }
        let grid = TimeGrid::new(horizon, system.default_step()).map_err(|e| input(format!("{at}: {e}")))?;
        let filter = FilterParams {
            particles,
            threshold,
            resampler,
            sigma_w: (spec.process_variance * noise_scale).sqrt().into(),
            sigma_v: (filter_measurement_variance * noise_scale).sqrt(),
            precision,
            ..FilterParams::default()
        }
        .check()?;
        rows.push(Row {
            system,
            variable,
            process_variance: spec.process_variance * noise_scale,
            measurement_variance: spec.measurement_variance * noise_scale,
            filter_measurement_variance: filter_measurement_variance * noise_scale,
            grid,
            filter,
        });
    }
    let only = match &args.system {
        Some(wanted) => {
            let system = ChaoticSystem::by_name(wanted).map_err(|e| input(format!("{}: {e}", setting("system"))))?;
            rows.retain(|r| r.system.name() == system.name());
            if rows.is_empty() {
                return Err(input(format!(
                    "{} {wanted}: the config `{source}` has no rows for it",
                    setting("system")
                )));
            }
            Some(system.name())
        }
        None => None,
    };
    let record = ConfigRecord {
        source,
        particles,
        runs,
        horizon,
        transient,
        stride,
        seed,
        threshold,
        resample: resampler.name().into(),
        normalize: "per-node and per-variable".into(),
        precision: precision.name().into(),
        truth: "rk4".into(),
        start: args.start,
        noise_scale,
        filter_model: "euler".into(),
        system: only.map(Into::into),
    };
    Ok(Plan { file, record, rows })
}

/// The truth's initial state of a row's system: the seed's N(0, I) draw, moved
/// onto the attractor for [`TruthStart::Attractor`].
pub(crate) fn truth_start(model: &Model, seed: u64, start: TruthStart, dt: f64) -> Result<Vec<f64>> {
    let drawn = model.initial_state(seed);
    Ok(match start {
        TruthStart::Attractor => {
            let burn_in = TimeGrid::new(BURN_IN, dt).map_err(|e| input(e.to_string()))?;
            let path = netobs_dynamics::simulate(model, &drawn, burn_in);
            path.state(path.len() - 1).to_vec()
        }
        TruthStart::Gaussian => drawn,
    })
}

/// A row's experiment: its system's truth from `x0` and the row's filter, fed
/// by sensors with the row's noise.
pub(crate) fn row_experiment(row: &Row, filter: FilterConfig, x0: &[f64], seed: u64) -> Result<Experiment<Model>> {
    let model = Model::Chaotic(row.system);
    let layout = model.layout();
    Ok(Experiment::new(model, layout, x0, row.grid, filter, seed)?
        .with_sensor_noise(row.measurement_variance.sqrt())?)
}

/// δ_o and the η quartiles of one row.
fn evaluate(row: &Row, config: &ConfigRecord, monte_carlo: &MonteCarlo, done: &(dyn Fn() + Sync)) -> Result<RowRecord> {
    let model = Model::Chaotic(row.system);
    let layout = model.layout();
    let x0 = truth_start(&model, config.seed, config.start, row.grid.dt())?;
    let experiment = row_experiment(row, row.filter, &x0, config.seed)?;
    let set = SensorSet::new(&[0], VarMask::single(row.variable), &layout)?;
    let outcomes = monte_carlo.evaluate(&experiment, std::slice::from_ref(&set), 0..config.runs, done);
    let score = |normalization| -> Result<EtaScore> {
        let ranges = Ranges::of(experiment.truth(), &layout, normalization)?;
        Ok(EtaScore::from_runs(&outcomes[0], &layout, &ranges))
    };
    let (score, per_variable) = (score(Normalization::PerNode)?, score(Normalization::PerVariable)?);
    let dt = row.grid.dt();
    let transient_steps = (config.transient / dt).round() as usize;
    let delta = monte_carlo.install(|| {
        global_delta_o(
            experiment.model(),
            experiment.truth(),
            &[row.variable],
            transient_steps,
            config.stride,
        )
    })?;
    let (node, node_per_variable) = (score.nodes.first(), per_variable.nodes.first());
    Ok(RowRecord {
        system: row.system.name().into(),
        variable: VARIABLES[row.variable].into(),
        process_variance: row.process_variance,
        measurement_variance: row.measurement_variance,
        filter_measurement_variance: row.filter_measurement_variance,
        sigma_w: row.filter.sigma_w().values()[0],
        sigma_v: row.filter.sigma_v(),
        dt,
        steps: row.grid.steps(),
        delta_o: delta.delta_o,
        delta_o_svd: delta.delta_o_svd,
        resolvable: delta.resolvable,
        svd_resolvable: delta.svd_resolvable,
        resolvable_fraction: delta.resolvable_fraction,
        delta_o_samples: delta.samples,
        eta_q1: node.map(|q| q.q1),
        eta: node.map(|q| q.median),
        eta_q3: node.map(|q| q.q3),
        eta_per_variable_q1: node_per_variable.map(|q| q.q1),
        eta_per_variable: node_per_variable.map(|q| q.median),
        eta_per_variable_q3: node_per_variable.map(|q| q.q3),
        runs: score.runs,
        diverged: score.diverged,
    })
}

/// Variables best first, e.g. `y > x = z`; those without a value (δ_o below what f64
/// resolves, every run diverged) tie last.
fn order(items: &[(&str, Option<f64>)], larger_is_better: bool) -> String {
    let mut sorted = items.to_vec();
    sorted.sort_by(|a, b| match (a.1, b.1) {
        (Some(x), Some(y)) if larger_is_better => y.total_cmp(&x),
        (Some(x), Some(y)) => x.total_cmp(&y),
        (a, b) => b.is_some().cmp(&a.is_some()),
    });
    let mut text = String::new();
    for (i, (name, value)) in sorted.iter().enumerate() {
        if i > 0 {
            text.push_str(if *value == sorted[i - 1].1 { " = " } else { " > " });
        }
        text.push_str(name);
    }
    text
}

/// Per system, the ranking δ_o (larger = more observable) and η (smaller = better) imply.
fn rankings(rows: &[RowRecord]) -> BTreeMap<String, RankingRecord> {
    let mut by_system: BTreeMap<&str, Vec<&RowRecord>> = BTreeMap::new();
    for r in rows {
        by_system.entry(&r.system).or_default().push(r);
    }
    by_system
        .into_iter()
        .map(|(system, rows)| {
            let delta: Vec<_> = rows
                .iter()
                .map(|r| (r.variable.as_str(), r.resolvable.then_some(r.delta_o)))
                .collect();
            let eta: Vec<_> = rows.iter().map(|r| (r.variable.as_str(), r.eta)).collect();
            let per_variable: Vec<_> = rows.iter().map(|r| (r.variable.as_str(), r.eta_per_variable)).collect();
            let (delta_o, eta, eta_per_variable) =
                (order(&delta, true), order(&eta, false), order(&per_variable, false));
            let record = RankingRecord {
                agree: delta_o == eta,
                agree_per_variable: delta_o == eta_per_variable,
                delta_o,
                eta,
                eta_per_variable,
            };
            (system.to_string(), record)
        })
        .collect()
}
