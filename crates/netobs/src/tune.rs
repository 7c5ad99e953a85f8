//! Noise tuning for the chaotic benchmarks, as the study did it: a model
//! validation test on the particle filter's innovations. Per (system, measured
//! variable), the filter runs with each pair on a grid of process variances Σ_w
//! and assumed measurement variances Σ_v (factors on the row's), against the
//! same data (the row's truth and sensors, whose noise stays the row's), and
//! [`InnovationTests`] score each pair's normalised innovations: zero mean, unit
//! variance (the weighted sum-squared residuals) and whiteness (Ljung–Box).
//! The pair with the smallest misfit per degree of freedom, summed over the runs,
//! is proposed; it "passes" when that sum is within χ²'s 95 % range.

use std::path::PathBuf;
use std::sync::atomic::Ordering;
use std::time::Instant;

use netobs_dynamics::{Model, SensorSet, VarMask};
use netobs_filter::{
    EtaScore, FilterParams, InnovationTests, MonteCarlo, Normalization, Ranges, RunOutcome, chi_squared_p_value,
};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::benchmarks::{
    BenchmarksRequest, ConfigFile, Plan, Row, TruthStart, VARIABLES, config_text, plan, row_experiment, truth_start,
};
use crate::error::{Error, Result, input, setting};
use crate::records::{Timing, VERSION, csv_number};
use crate::session::Session;

/// Filter runs per candidate unless a request says otherwise.
pub const TUNE_RUNS: u64 = 10;
/// Σ_w factors tried by default: three decades below the row's, one above.
pub const PROCESS_FACTORS: [f64; 5] = [0.001, 0.01, 0.1, 1.0, 10.0];
/// Σ_v factors tried by default (σ_v halved, kept, doubled).
pub const MEASUREMENT_FACTORS: [f64; 3] = [0.25, 1.0, 4.0];

/// Which rows to tune, and the grid and tests to tune them with.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TuneRequest {
    /// A benchmarks config (default: the built-in configs/chaotic-benchmarks.toml).
    pub config: Option<PathBuf>,
    /// Only this system's rows.
    pub system: Option<String>,
    /// Only this measured variable's rows: x, y or z.
    pub measure: Option<String>,
    pub particles: Option<usize>,
    /// Runs per candidate (default [`TUNE_RUNS`]).
    pub runs: Option<u64>,
    pub horizon: Option<f64>,
    pub seed: Option<u64>,
    pub start: TruthStart,
    /// Σ_w candidates as factors on each row's process variance.
    pub process_factors: Vec<f64>,
    /// Σ_v candidates (the filter's) as factors on each row's measurement variance.
    pub measurement_factors: Vec<f64>,
    /// Ljung–Box lags L, in steps.
    pub lags: usize,
    /// WSSR window W, in steps.
    pub window: usize,
}

impl Default for TuneRequest {
    fn default() -> Self {
        TuneRequest {
            config: None,
            system: None,
            measure: None,
            particles: None,
            runs: None,
            horizon: None,
            seed: None,
            start: TruthStart::Gaussian,
            process_factors: PROCESS_FACTORS.to_vec(),
            measurement_factors: MEASUREMENT_FACTORS.to_vec(),
            lags: 20,
            window: 100,
        }
    }
}

/// Every setting the tuning used.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TuneConfigRecord {
    pub source: String,
    pub particles: usize,
    pub runs: u64,
    pub horizon: f64,
    pub seed: u64,
    pub start: TruthStart,
    pub process_factors: Vec<f64>,
    pub measurement_factors: Vec<f64>,
    pub lags: usize,
    pub window: usize,
    pub filter_model: String,
}

/// One (Σ_w, Σ_v) pair's tests, over the runs that did not diverge.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct CandidateRecord {
    pub process_variance: f64,
    /// The measurement variance the filter assumes.
    pub filter_measurement_variance: f64,
    pub runs: usize,
    pub diverged: usize,
    /// Means over the runs of z_m = √K ε̄, NIS, ρ_1, Ljung–Box Q and the WSSR windows' exceedance.
    pub mean_z: Option<f64>,
    pub nis: Option<f64>,
    pub lag1_autocorrelation: Option<f64>,
    pub ljung_box: Option<f64>,
    pub wssr_exceeded: Option<f64>,
    /// Σ_runs J and its χ² degrees of freedom Σ_runs (L + 2).
    pub misfit: Option<f64>,
    pub degrees_of_freedom: usize,
    /// P(χ² ≥ misfit); None when a run diverged (its innovations are cut short).
    pub p_value: Option<f64>,
    /// Median η over the runs under both normalisations.
    pub eta: Option<f64>,
    pub eta_per_variable: Option<f64>,
}

impl CandidateRecord {
    /// Misfit per degree of freedom (1 for a consistent filter), when known.
    pub fn misfit_ratio(&self) -> Option<f64> {
        self.misfit.map(|m| m / self.degrees_of_freedom as f64)
    }
}

/// One tuned row: its configured noise, every candidate, and the proposal.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TuneRowRecord {
    pub system: String,
    pub variable: String,
    pub process_variance: f64,
    /// The sensors' noise variance (the data's, which tuning leaves alone).
    pub measurement_variance: f64,
    pub candidates: Vec<CandidateRecord>,
    /// Index into `candidates` of the proposal (None when every candidate diverged).
    pub proposed: Option<usize>,
    /// The proposal's misfit lies within χ²'s 95 % range (p ≥ 0.05).
    pub passes: bool,
    /// The proposal has the grid's smallest or largest Σ_w or Σ_v, where a
    /// better fit may lie beyond the grid (when the grid has more than one).
    pub on_edge: bool,
}

impl TuneRowRecord {
    pub fn proposal(&self) -> Option<&CandidateRecord> {
        self.proposed.map(|i| &self.candidates[i])
    }
}

/// The result document of `tune`; [`TuneOutcome::tuned_config`] is the config
/// with the proposals in place.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TuneDocument {
    pub config: TuneConfigRecord,
    pub rows: Vec<TuneRowRecord>,
    pub version: String,
    pub timing: Timing,
}

impl TuneDocument {
    /// result.csv's header: a row's system, variable and noise, then one candidate's tests.
    pub const CSV_COLUMNS: [&'static str; 18] = [
        "system",
        "variable",
        "process_variance",
        "filter_measurement_variance",
        "measurement_variance",
        "proposed",
        "runs",
        "diverged",
        "mean_z",
        "nis",
        "lag1_autocorrelation",
        "ljung_box",
        "wssr_exceeded",
        "misfit",
        "degrees_of_freedom",
        "p_value",
        "eta",
        "eta_per_variable",
    ];

    /// result.csv's rows, one per candidate of every row, in [`Self::CSV_COLUMNS`]' order.
    pub fn csv_rows(&self) -> Vec<Vec<String>> {
        self.rows
            .iter()
            .flat_map(|r| {
                r.candidates.iter().enumerate().map(move |(i, c)| {
                    vec![
                        r.system.clone(),
                        r.variable.clone(),
                        csv_number(Some(c.process_variance)),
                        csv_number(Some(c.filter_measurement_variance)),
                        csv_number(Some(r.measurement_variance)),
                        (r.proposed == Some(i)).to_string(),
                        c.runs.to_string(),
                        c.diverged.to_string(),
                        csv_number(c.mean_z),
                        csv_number(c.nis),
                        csv_number(c.lag1_autocorrelation),
                        csv_number(c.ljung_box),
                        csv_number(c.wssr_exceeded),
                        csv_number(c.misfit),
                        c.degrees_of_freedom.to_string(),
                        csv_number(c.p_value),
                        csv_number(c.eta),
                        csv_number(c.eta_per_variable),
                    ]
                })
            })
            .collect()
    }
}

/// What `tune` returns: the document and the benchmarks config with each tuned
/// row's proposal in place (TOML; the other rows as they were).
#[derive(Debug, Clone)]
pub struct TuneOutcome {
    pub document: TuneDocument,
    pub tuned_config: String,
}

fn check_factors(name: &str, factors: &[f64]) -> Result<()> {
    if factors.is_empty() {
        return Err(input(format!("{}: give at least one factor", setting(name))));
    }
    if let Some(bad) = factors.iter().find(|f| !(f.is_finite() && **f > 0.0)) {
        return Err(input(format!(
            "{} {bad}: factors must be positive finite numbers",
            setting(name)
        )));
    }
    Ok(())
}

/// Runs the grid on every selected row and proposes each row's noise levels.
pub fn tune(request: &TuneRequest, session: &Session<'_>) -> Result<TuneOutcome> {
    let started = Instant::now();
    check_factors("process_factors", &request.process_factors)?;
    check_factors("measurement_factors", &request.measurement_factors)?;
    if request.lags == 0 {
        return Err(input(format!("{} 0: test at least one lag", setting("lags"))));
    }
    if request.window == 0 {
        return Err(input(format!(
            "{} 0: a window has at least one step",
            setting("window")
        )));
    }
    let measure = match &request.measure {
        Some(v) => Some(
            VARIABLES
                .iter()
                .position(|n| n == v)
                .ok_or_else(|| input(format!("{} {v}: expected one of x, y, z", setting("measure"))))?,
        ),
        None => None,
    };
    let (source, text) = config_text(request.config.as_deref())?;
    let benchmarks = BenchmarksRequest {
        config: request.config.clone(),
        particles: request.particles,
        runs: Some(request.runs.unwrap_or(TUNE_RUNS)),
        horizon: request.horizon,
        seed: request.seed,
        system: request.system.clone(),
        start: request.start,
        ..BenchmarksRequest::default()
    };
    let Plan {
        mut file,
        record,
        mut rows,
    } = plan(&benchmarks, source, &text, false)?;
    if let Some(v) = measure {
        rows.retain(|r| r.variable == v);
        if rows.is_empty() {
            return Err(input(format!(
                "{} {}: the config `{}` has no such rows{}",
                setting("measure"),
                VARIABLES[v],
                record.source,
                record.system.map_or(String::new(), |s| format!(" for {s}"))
            )));
        }
    }
    for row in &rows {
        let steps = row.grid.steps();
        if steps <= request.lags || steps < request.window {
            return Err(input(format!(
                "{} {} has {steps} steps: need more than {} = {} and at least {} = {}",
                row.system.name(),
                VARIABLES[row.variable],
                setting("lags"),
                request.lags,
                setting("window"),
                request.window
            )));
        }
    }
    let monte_carlo = MonteCarlo::new(session.threads)?;
    let candidates = request.process_factors.len() * request.measurement_factors.len();
    session
        .progress
        .set_total((rows.len() * candidates) as u64 * record.runs);
    let mut tuned = Vec::with_capacity(rows.len());
    for row in &rows {
        tuned.push(tune_row(row, request, record.runs, record.seed, &monte_carlo, session)?);
    }
    for (row, result) in rows.iter().zip(&tuned) {
        let Some(p) = result.proposal() else { continue };
        let spec = file
            .rows
            .iter_mut()
            .find(|s| s.system == row.system.name() && s.variable == VARIABLES[row.variable])
            .expect("every checked row comes from a spec");
        spec.process_variance = p.process_variance;
        spec.filter_measurement_variance = Some(p.filter_measurement_variance);
    }
    let document = TuneDocument {
        config: TuneConfigRecord {
            source: record.source,
            particles: record.particles,
            runs: record.runs,
            horizon: record.horizon,
            seed: record.seed,
            start: record.start,
            process_factors: request.process_factors.clone(),
            measurement_factors: request.measurement_factors.clone(),
            lags: request.lags,
            window: request.window,
            filter_model: record.filter_model,
        },
        rows: tuned,
        version: VERSION.into(),
        timing: Timing {
            wall_seconds: started.elapsed().as_secs_f64(),
            threads: monte_carlo.threads(),
        },
    };
    let tuned_config = tuned_config(&file, &document)?;
    Ok(TuneOutcome { document, tuned_config })
}

/// The config as TOML with a header saying where its noise levels come from.
fn tuned_config(file: &ConfigFile, document: &TuneDocument) -> Result<String> {
    let body = toml::to_string(file).map_err(|e| input(format!("the tuned config: {e}")))?;
    let c = &document.config;
    let tuned: Vec<String> = document
        .rows
        .iter()
        .filter(|r| r.proposed.is_some())
        .map(|r| format!("{} {}", r.system, r.variable))
        .collect();
    Ok(format!(
        "# The chaotic benchmarks with noise levels proposed by `sensor-search tune` from {}\n\
         # ({} runs of {} particles per candidate, {} s, seed {}, truth from {}; Ljung-Box over {} lags, WSSR\n\
         # windows of {} steps) for: {}.\n\
         # measurement_variance is the sensors' noise; filter_measurement_variance what the filter assumes.\n\
         #   sensor-search benchmarks --config THIS_FILE\n\n{body}",
        c.source,
        c.runs,
        c.particles,
        c.horizon,
        c.seed,
        c.start.name(),
        c.lags,
        c.window,
        tuned.join(", ")
    ))
}

/// Every candidate of one row, the runs of all of them spread over the pool.
fn tune_row(
    row: &Row,
    request: &TuneRequest,
    runs: u64,
    seed: u64,
    monte_carlo: &MonteCarlo,
    session: &Session<'_>,
) -> Result<TuneRowRecord> {
    let model = Model::Chaotic(row.system);
    let layout = model.layout();
    let x0 = truth_start(&model, seed, request.start, row.grid.dt())?;
    let set = SensorSet::new(&[0], VarMask::single(row.variable), &layout)?;
    let mut experiments = Vec::new();
    for &pf in &request.process_factors {
        for &mf in &request.measurement_factors {
            let filter = FilterParams {
                sigma_w: (row.process_variance * pf).sqrt().into(),
                sigma_v: (row.filter_measurement_variance * mf).sqrt(),
                ..filter_params(row)
            }
            .check()?;
            experiments.push((row.process_variance * pf, row.filter_measurement_variance * mf, {
                row_experiment(row, filter, &x0, seed)?
            }));
        }
    }
    let items: Vec<(usize, u64)> = (0..experiments.len())
        .flat_map(|c| (0..runs).map(move |r| (c, r)))
        .collect();
    let results: Vec<Option<(RunOutcome, Option<InnovationTests>)>> = monte_carlo.install(|| {
        items
            .par_iter()
            .map(|&(c, r)| {
                if session.stop.load(Ordering::Relaxed) {
                    return None;
                }
                let (outcome, innovations) = experiments[c]
                    .2
                    .run_with_innovations(&set, r)
                    .expect("tuning runs the particle filter");
                let tests = (!outcome.diverged)
                    .then(|| InnovationTests::of(&innovations, request.lags, request.window))
                    .flatten();
                session.progress.advance();
                Some((outcome, tests))
            })
            .collect()
    });
    if results.iter().any(Option::is_none) {
        return Err(Error::Interrupted { journal: None });
    }
    let (outcomes, tests): (Vec<RunOutcome>, Vec<Option<InnovationTests>>) = results.into_iter().flatten().unzip();
    let ranges = |normalization| Ranges::of(experiments[0].2.truth(), &layout, normalization);
    let (per_node, per_variable) = (ranges(Normalization::PerNode)?, ranges(Normalization::PerVariable)?);
    let runs = runs as usize;
    let candidates: Vec<CandidateRecord> = experiments
        .iter()
        .zip(outcomes.chunks(runs).zip(tests.chunks(runs)))
        .map(
            |((process_variance, filter_measurement_variance, _), (outcomes, tests))| {
                let tests: Vec<&InnovationTests> = tests.iter().flatten().collect();
                let eta = |ranges| {
                    EtaScore::from_runs(outcomes, &layout, ranges)
                        .nodes
                        .first()
                        .map(|q| q.median)
                };
                candidate(
                    *process_variance,
                    *filter_measurement_variance,
                    &tests,
                    runs,
                    request,
                    eta(&per_node),
                    eta(&per_variable),
                )
            },
        )
        .collect();
    let proposed = candidates
        .iter()
        .enumerate()
        .filter_map(|(i, c)| c.misfit_ratio().map(|m| (i, m)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(i, _)| i);
    let passes = proposed.is_some_and(|i| candidates[i].p_value.is_some_and(|p| p >= 0.05));
    let edge = |factors: &[f64], at: usize| {
        let extreme = |pick: fn(f64, f64) -> f64| factors.iter().copied().reduce(pick).expect("checked non-empty");
        factors.len() > 1 && (factors[at] == extreme(f64::min) || factors[at] == extreme(f64::max))
    };
    let per_process = request.measurement_factors.len();
    let on_edge = proposed.is_some_and(|i| {
        edge(&request.process_factors, i / per_process) || edge(&request.measurement_factors, i % per_process)
    });
    if on_edge {
        (session.warn)(&format!(
            "{} {}: the proposal lies on the edge of the grid; a better fit may lie beyond it (widen {} or {})",
            row.system.name(),
            VARIABLES[row.variable],
            setting("process_factors"),
            setting("measurement_factors")
        ));
    }
    Ok(TuneRowRecord {
        system: row.system.name().into(),
        variable: VARIABLES[row.variable].into(),
        process_variance: row.process_variance,
        measurement_variance: row.measurement_variance,
        candidates,
        proposed,
        passes,
        on_edge,
    })
}

/// The row's filter settings apart from its noise levels.
fn filter_params(row: &Row) -> FilterParams {
    FilterParams {
        particles: row.filter.particles(),
        threshold: row.filter.threshold(),
        resampler: row.filter.resampler(),
        precision: row.filter.precision(),
        ..FilterParams::default()
    }
}

/// One candidate's record from its runs' tests (`tests` holds the runs that did
/// not diverge, of `runs`).
fn candidate(
    process_variance: f64,
    filter_measurement_variance: f64,
    tests: &[&InnovationTests],
    runs: usize,
    request: &TuneRequest,
    eta: Option<f64>,
    eta_per_variable: Option<f64>,
) -> CandidateRecord {
    let mean = |f: &dyn Fn(&InnovationTests) -> f64| {
        (!tests.is_empty()).then(|| tests.iter().map(|t| f(t)).sum::<f64>() / tests.len() as f64)
    };
    let complete = tests.len() == runs;
    let misfit: f64 = tests.iter().map(|t| t.misfit()).sum();
    let degrees_of_freedom = runs * (request.lags + 2);
    CandidateRecord {
        process_variance,
        filter_measurement_variance,
        runs,
        diverged: runs - tests.len(),
        mean_z: mean(&|t| t.mean_z()),
        nis: mean(&|t| t.nis),
        lag1_autocorrelation: mean(&|t| t.autocorrelation[0]),
        ljung_box: mean(&|t| t.ljung_box),
        wssr_exceeded: mean(&|t| t.wssr_exceeded),
        misfit: complete.then_some(misfit),
        degrees_of_freedom,
        p_value: complete.then(|| chi_squared_p_value(misfit, degrees_of_freedom)),
        eta,
        eta_per_variable,
    }
}
