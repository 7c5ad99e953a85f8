//! `sensor-search benchmarks`: the study's table of the five 3-D chaotic systems.
//! Per (system, measured variable): δ_o along the truth and the quartiles of the
//! filter's η, then the variable ranking each measure implies.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::Result;
use netobs_dynamics::{ChaoticSystem, Model, SensorSet, TimeGrid, VarMask};
use netobs_filter::{
    EtaScore, Experiment, FilterConfig, FilterParams, MonteCarlo, Normalization, Precision, Ranges, Resampler,
};
use netobs_observability::global_delta_o;
use serde::{Deserialize, Serialize};

use crate::args::OutputArgs;
use crate::output::{self, cell, csv_number};
use crate::setup::{self, input_error};
use netobs::Timing;

/// The committed table, built in so the binary works from any directory.
const DEFAULT_CONFIG: &str = include_str!("../../../configs/chaotic-benchmarks.toml");
const DEFAULT_SOURCE: &str = "configs/chaotic-benchmarks.toml (built in)";
const VARIABLES: [&str; 3] = ["x", "y", "z"];

#[derive(Debug, Clone, clap::Args)]
pub struct BenchmarksArgs {
    /// The table's settings and rows (default: the built-in configs/chaotic-benchmarks.toml).
    #[arg(long, value_name = "PATH")]
    pub config: Option<PathBuf>,
    /// Particles N_p (overrides the config).
    #[arg(long)]
    pub particles: Option<usize>,
    /// Monte Carlo runs per row (overrides the config).
    #[arg(long)]
    pub runs: Option<u64>,
    /// Simulated time in seconds (overrides the config).
    #[arg(long)]
    pub horizon: Option<f64>,
    /// The seed every random draw derives from (overrides the config).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Only this system's rows: rossler, lorenz, lorenz84, cord, chua.
    #[arg(long, value_name = "NAME")]
    pub system: Option<String>,
    /// Precision of the particle states (weights, truth and errors stay f64).
    #[arg(long, value_enum, default_value_t = TablePrecision::F64)]
    pub precision: TablePrecision,
    #[command(flatten)]
    pub output: OutputArgs,
}

/// One precision for the whole table, f64 by default like the study; no `auto`,
/// which could resolve differently row by row.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum TablePrecision {
    F64,
    F32,
}

/// The config file as written.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ConfigFile {
    particles: usize,
    runs: u64,
    horizon: f64,
    transient: f64,
    stride: usize,
    seed: u64,
    threshold: f64,
    resample: String,
    #[serde(rename = "row")]
    rows: Vec<RowSpec>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RowSpec {
    system: String,
    variable: String,
    process_variance: f64,
    measurement_variance: f64,
}

/// Every setting actually used.
#[derive(Debug, Serialize)]
struct ConfigRecord {
    source: String,
    particles: usize,
    runs: u64,
    horizon: f64,
    transient: f64,
    stride: usize,
    seed: u64,
    threshold: f64,
    resample: &'static str,
    normalize: &'static str,
    precision: &'static str,
    truth: &'static str,
    filter_model: &'static str,
    system: Option<&'static str>,
}

/// One checked row of the table.
#[derive(Debug)]
struct Row {
    system: ChaoticSystem,
    variable: usize,
    process_variance: f64,
    measurement_variance: f64,
    grid: TimeGrid,
    filter: FilterConfig,
}

#[derive(Debug, Serialize)]
struct RowRecord {
    system: &'static str,
    variable: &'static str,
    process_variance: f64,
    measurement_variance: f64,
    sigma_w: f64,
    sigma_v: f64,
    dt: f64,
    steps: usize,
    delta_o: f64,
    delta_o_svd: f64,
    resolvable: bool,
    svd_resolvable: bool,
    resolvable_fraction: f64,
    delta_o_samples: usize,
    eta_q1: Option<f64>,
    eta: Option<f64>,
    eta_q3: Option<f64>,
    runs: usize,
    diverged: usize,
}

#[derive(Debug, Serialize)]
struct RankingRecord {
    delta_o: String,
    eta: String,
    agree: bool,
}

#[derive(Debug, Serialize)]
struct BenchmarksDocument {
    config: ConfigRecord,
    rows: Vec<RowRecord>,
    rankings: BTreeMap<&'static str, RankingRecord>,
    version: &'static str,
    timing: Timing,
}

pub fn run(args: &BenchmarksArgs) -> Result<()> {
    let started = Instant::now();
    if args.output.resume.is_some() {
        return Err(input_error(
            "benchmarks cannot --resume (it keeps no checkpoint); rerun it with --out",
        ));
    }
    let (source, text) = match &args.config {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .map_err(|e| input_error(format!("cannot read config `{}`: {e}", path.display())))?;
            (path.display().to_string(), text)
        }
        None => (DEFAULT_SOURCE.to_string(), DEFAULT_CONFIG.to_string()),
    };
    let (config, rows) = plan(args, source, &text)?;
    let monte_carlo = MonteCarlo::new(args.output.threads)?;
    let bar = output::progress_bar(
        (rows.len() as u64).saturating_mul(config.runs),
        args.output.quiet,
        "filter runs",
    );
    let mut records = Vec::with_capacity(rows.len());
    for row in &rows {
        let name = row.system.name();
        let variable = VARIABLES[row.variable];
        bar.set_message(format!("{name} {variable}"));
        records.push(evaluate(row, &config, &monte_carlo, &|| bar.inc(1))?);
        let last = records.last().expect("just pushed");
        if last.diverged > 0 {
            output::warn(&format!(
                "{name} {variable}: {} of {} runs diverged and are left out of the quartiles",
                last.diverged, last.runs
            ));
        }
    }
    bar.finish_and_clear();
    let document = BenchmarksDocument {
        rankings: rankings(&records),
        config,
        rows: records,
        version: env!("CARGO_PKG_VERSION"),
        timing: Timing {
            wall_seconds: started.elapsed().as_secs_f64(),
            threads: monte_carlo.threads(),
        },
    };
    let json = output::json_bytes(&document)?;
    let csv = table_csv(&document.rows)?;
    crate::setup::write_results(&args.output, "result", &json, &csv)?;
    if crate::setup::stdout_taken(&args.output) {
        return Ok(());
    }
    output::print(&table(&document))
}

/// Parses and checks the config with the command-line overrides, before any work.
fn plan(args: &BenchmarksArgs, source: String, text: &str) -> Result<(ConfigRecord, Vec<Row>)> {
    let file: ConfigFile = toml::from_str(text).map_err(|e| {
        let line = e.span().map_or(String::new(), |s| {
            format!("line {}: ", text[..s.start].matches('\n').count() + 1)
        });
        input_error(format!("config `{source}`: {line}{}", e.message().replace('\n', " ")))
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
            format!("--{key}")
        } else {
            format!("config `{source}`: `{key}`")
        }
    };
    let particles = args.particles.unwrap_or(file.particles);
    let runs = args.runs.unwrap_or(file.runs);
    let horizon = args.horizon.unwrap_or(file.horizon);
    let seed = args.seed.unwrap_or(file.seed);
    let (transient, stride, threshold) = (file.transient, file.stride, file.threshold);
    if particles == 0 {
        return Err(input_error(format!(
            "{} = 0: need at least one particle",
            name("particles")
        )));
    }
    if runs == 0 || runs > setup::MAX_RUNS {
        return Err(input_error(format!(
            "{} = {runs}: need 1 to {} Monte Carlo runs",
            name("runs"),
            setup::MAX_RUNS
        )));
    }
    if !(horizon.is_finite() && horizon > 0.0) {
        return Err(input_error(format!(
            "{} = {horizon}: must be a positive finite number of seconds",
            name("horizon")
        )));
    }
    if !(transient.is_finite() && (0.0..horizon).contains(&transient)) {
        return Err(input_error(format!(
            "{} = {transient}: must be at least 0 and shorter than the horizon ({horizon} s)",
            name("transient")
        )));
    }
    if stride == 0 {
        return Err(input_error(format!("{} = 0: must be at least 1", name("stride"))));
    }
    if !(0.0..=1.0).contains(&threshold) {
        return Err(input_error(format!(
            "{} = {threshold}: is a fraction of the particle count and must lie in [0, 1]",
            name("threshold")
        )));
    }
    let resampler = Resampler::by_name(&file.resample).ok_or_else(|| {
        input_error(format!(
            "{} = \"{}\": expected one of {}",
            name("resample"),
            file.resample,
            Resampler::NAMES.join(", ")
        ))
    })?;
    if file.rows.is_empty() {
        return Err(input_error(format!("config `{source}`: no [[row]] tables")));
    }
    let mut rows: Vec<Row> = Vec::with_capacity(file.rows.len());
    for (i, spec) in file.rows.iter().enumerate() {
        let at = format!("config `{source}`: row {}", i + 1);
        let system = ChaoticSystem::by_name(&spec.system).map_err(|e| input_error(format!("{at}: {e}")))?;
        let variable = VARIABLES.iter().position(|v| *v == spec.variable).ok_or_else(|| {
            input_error(format!(
                "{at}: variable = \"{}\": expected one of x, y, z",
                spec.variable
            ))
        })?;
        let at = format!("{at} ({} {})", system.name(), spec.variable);
        for (key, v) in [
            ("process_variance", spec.process_variance),
            ("measurement_variance", spec.measurement_variance),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(input_error(format!(
                    "{at}: {key} = {v}: must be a positive finite number"
                )));
            }
        }
        if rows.iter().any(|r| r.system == system && r.variable == variable) {
            return Err(input_error(format!(
                "{at}: the same system and variable appear in an earlier row"
            )));
        }
        let grid = TimeGrid::new(horizon, system.default_step()).map_err(|e| input_error(format!("{at}: {e}")))?;
        let filter = FilterParams {
            particles,
            threshold,
            resampler,
            sigma_w: spec.process_variance.sqrt().into(),
            sigma_v: spec.measurement_variance.sqrt(),
            precision,
        }
        .check()?;
        rows.push(Row {
            system,
            variable,
            process_variance: spec.process_variance,
            measurement_variance: spec.measurement_variance,
            grid,
            filter,
        });
    }
    let only = match &args.system {
        Some(wanted) => {
            let system = ChaoticSystem::by_name(wanted).map_err(|e| input_error(format!("--system: {e}")))?;
            rows.retain(|r| r.system.name() == system.name());
            if rows.is_empty() {
                return Err(input_error(format!(
                    "--system {wanted}: the config `{source}` has no rows for it"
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
        resample: resampler.name(),
        normalize: Normalization::PerNode.name(),
        precision: precision.name(),
        truth: "rk4",
        filter_model: "euler",
        system: only,
    };
    Ok((record, rows))
}

/// δ_o and the η quartiles of one row.
fn evaluate(row: &Row, config: &ConfigRecord, monte_carlo: &MonteCarlo, done: &(dyn Fn() + Sync)) -> Result<RowRecord> {
    let model = Model::Chaotic(row.system);
    let layout = model.layout();
    let x0 = model.initial_state(config.seed);
    let experiment = Experiment::new(model, layout.clone(), &x0, row.grid, row.filter, config.seed)?;
    let set = SensorSet::new(&[0], VarMask::single(row.variable), &layout)?;
    let ranges = Ranges::of(experiment.truth(), &layout, Normalization::PerNode)?;
    let outcomes = monte_carlo.evaluate(&experiment, std::slice::from_ref(&set), 0..config.runs, done);
    let score = EtaScore::from_runs(&outcomes[0], &layout, &ranges);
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
    let node = score.nodes.first();
    Ok(RowRecord {
        system: row.system.name(),
        variable: VARIABLES[row.variable],
        process_variance: row.process_variance,
        measurement_variance: row.measurement_variance,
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
        runs: score.runs,
        diverged: score.diverged,
    })
}

/// Variables best first, e.g. `y > x = z`; those without a value (δ_o below what f64
/// resolves, every run diverged) tie last.
fn order(items: &[(&'static str, Option<f64>)], larger_is_better: bool) -> String {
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
fn rankings(rows: &[RowRecord]) -> BTreeMap<&'static str, RankingRecord> {
    let mut by_system: BTreeMap<&'static str, Vec<&RowRecord>> = BTreeMap::new();
    for r in rows {
        by_system.entry(r.system).or_default().push(r);
    }
    by_system
        .into_iter()
        .map(|(system, rows)| {
            let delta: Vec<_> = rows
                .iter()
                .map(|r| (r.variable, r.resolvable.then_some(r.delta_o)))
                .collect();
            let eta: Vec<_> = rows.iter().map(|r| (r.variable, r.eta)).collect();
            let (delta_o, eta) = (order(&delta, true), order(&eta, false));
            let agree = delta_o == eta;
            (system, RankingRecord { delta_o, eta, agree })
        })
        .collect()
}

fn table_csv(rows: &[RowRecord]) -> Result<Vec<u8>> {
    output::csv_bytes(
        &[
            "system",
            "variable",
            "process_variance",
            "measurement_variance",
            "delta_o",
            "delta_o_svd",
            "resolvable",
            "eta_q1",
            "eta",
            "eta_q3",
            "runs",
            "diverged",
        ],
        rows.iter().map(|r| {
            vec![
                r.system.to_string(),
                r.variable.to_string(),
                csv_number(Some(r.process_variance)),
                csv_number(Some(r.measurement_variance)),
                csv_number(Some(r.delta_o)),
                csv_number(Some(r.delta_o_svd)),
                r.resolvable.to_string(),
                csv_number(r.eta_q1),
                csv_number(r.eta),
                csv_number(r.eta_q3),
                r.runs.to_string(),
                r.diverged.to_string(),
            ]
        }),
    )
}

fn table(doc: &BenchmarksDocument) -> String {
    let c = &doc.config;
    let mut t = String::new();
    let _ = writeln!(
        t,
        "chaotic benchmarks from {} · {} · {} runs · horizon {} s · seed {}",
        c.source,
        output::particles(c.particles, c.precision),
        c.runs,
        c.horizon,
        c.seed
    );
    let _ = writeln!(
        t,
        "δ_o: mean after {} s, sampled every {} steps · η: Q1, Q2, Q3 of node 1 over the runs (Euler filter, RK4 truth)\n",
        c.transient, c.stride
    );
    let _ = writeln!(
        t,
        "{:<9} {:>3} {:>7} {:>7}  {:>10} {:>11} {:>10}  {:>8} {:>8} {:>8}  {:>8}",
        "system", "var", "Σ_w", "Σ_v", "delta_o", "delta_o_svd", "resolvable", "eta_q1", "eta_q2", "eta_q3", "diverged"
    );
    for r in &doc.rows {
        let _ = writeln!(
            t,
            "{:<9} {:>3} {:>7} {:>7}  {:>10.3e} {:>11.3e} {:>10}  {:>8} {:>8} {:>8}  {:>8}",
            r.system,
            r.variable,
            r.process_variance,
            r.measurement_variance,
            r.delta_o,
            r.delta_o_svd,
            if r.resolvable { "yes" } else { "no" },
            cell(r.eta_q1, 5),
            cell(r.eta, 5),
            cell(r.eta_q3, 5),
            r.diverged
        );
    }
    let _ = writeln!(
        t,
        "\nvariable ranking implied by each measure (delta_o: larger first; eta: smaller error first)"
    );
    let mut seen = Vec::new();
    for r in &doc.rows {
        if seen.contains(&r.system) {
            continue;
        }
        seen.push(r.system);
        let k = &doc.rankings[r.system];
        let _ = writeln!(
            t,
            "{:<9} delta_o: {:<9}   eta: {:<9}   {}",
            r.system,
            k.delta_o,
            k.eta,
            if k.agree { "agree" } else { "disagree" }
        );
    }
    let _ = writeln!(
        t,
        "\nwall time {:.1} s on {} threads",
        doc.timing.wall_seconds, doc.timing.threads
    );
    t
}
