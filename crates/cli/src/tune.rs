//! `sensor-search tune`: noise levels for the chaotic benchmarks from the
//! particle filter's innovations (the study's model-validation test).

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::Result;
use netobs::{CandidateRecord, TUNE_RUNS, TruthStart, TuneDocument, TuneRequest};

use crate::args::OutputArgs;
use crate::output::{self, cell};
use crate::setup::{self, cli_error, input_error};

#[derive(Debug, Clone, clap::Args)]
pub struct TuneArgs {
    /// The benchmarks config whose rows are tuned (default: the built-in configs/chaotic-benchmarks.toml).
    #[arg(long, value_name = "PATH")]
    pub config: Option<PathBuf>,
    /// Only this system's rows: rossler, lorenz, lorenz84, cord, chua.
    #[arg(long, value_name = "NAME")]
    pub system: Option<String>,
    /// Only the rows measuring this variable: x, y or z.
    #[arg(long, value_name = "VAR")]
    pub measure: Option<String>,
    /// Particles N_p (overrides the config).
    #[arg(long)]
    pub particles: Option<usize>,
    /// Filter runs per candidate pair.
    #[arg(long, help = format!("Filter runs per candidate pair [default: {TUNE_RUNS}]"))]
    pub runs: Option<u64>,
    /// Simulated time in seconds (overrides the config).
    #[arg(long)]
    pub horizon: Option<f64>,
    /// The seed every random draw derives from (overrides the config).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Where the truth starts: gaussian (x(0) ~ N(0, I)) or attractor (that draw integrated 100 s first).
    #[arg(long, value_enum, default_value_t = TuneRequest::default().start)]
    pub start: TruthStart,
    /// Candidate process variances, as factors on each row's Σ_w (comma-separated).
    #[arg(long, value_delimiter = ',', value_name = "F,F,..", default_values_t = TuneRequest::default().process_factors)]
    pub process_factors: Vec<f64>,
    /// Candidate measurement variances the filter assumes, as factors on each row's Σ_v (the
    /// sensors' noise stays the row's).
    #[arg(long, value_delimiter = ',', value_name = "F,F,..", default_values_t = TuneRequest::default().measurement_factors)]
    pub measurement_factors: Vec<f64>,
    /// Lags (in steps) of the Ljung–Box whiteness test.
    #[arg(long, default_value_t = TuneRequest::default().lags)]
    pub lags: usize,
    /// Steps per window of the weighted sum-squared residuals test.
    #[arg(long, default_value_t = TuneRequest::default().window)]
    pub window: usize,
    #[command(flatten)]
    pub output: OutputArgs,
}

pub fn run(args: &TuneArgs) -> Result<()> {
    if args.output.resume.is_some() {
        return Err(input_error(
            "tune cannot --resume (it keeps no journal); rerun it with --out",
        ));
    }
    let request = TuneRequest {
        config: args.config.clone(),
        system: args.system.clone(),
        measure: args.measure.clone(),
        particles: args.particles,
        runs: args.runs,
        horizon: args.horizon,
        seed: args.seed,
        start: args.start,
        process_factors: args.process_factors.clone(),
        measurement_factors: args.measurement_factors.clone(),
        lags: args.lags,
        window: args.window,
    };
    let bar = output::Bar(output::progress_bar(0, args.output.result.quiet, "filter runs"));
    let outcome = netobs::tune(&request, &setup::session(&args.output, &bar)).map_err(cli_error)?;
    bar.0.finish_and_clear();
    let dir = args.output.dir();
    if let Some(dir) = dir {
        netobs::report::write_tune(dir, &outcome.document, &outcome.tuned_config)?;
    }
    let json = netobs::to_json(&outcome.document)?;
    let csv = output::csv_bytes(&TuneDocument::CSV_COLUMNS, outcome.document.csv_rows())?;
    setup::write_results(&args.output.result, json.as_bytes(), &csv)?;
    if !args.output.result.prints_table() {
        return Ok(());
    }
    output::print(&table(&outcome.document, dir.map(|d| d.join("tuned.toml"))))
}

fn candidate_line(t: &mut String, label: &str, c: &CandidateRecord) {
    let _ = writeln!(
        t,
        "  {:<10} {:>9.3e} {:>9.3e}  {:>8} {:>7} {:>6} {:>9} {:>6}  {:>8} {:>9}  {:>8} {:>8}",
        label,
        c.process_variance,
        c.filter_measurement_variance,
        cell(c.mean_z, 2),
        cell(c.nis, 3),
        cell(c.lag1_autocorrelation, 3),
        cell(c.ljung_box, 1),
        cell(c.wssr_exceeded, 3),
        cell(c.misfit_ratio(), 2),
        c.p_value.map_or("-".to_string(), |p| format!("{p:.2e}")),
        cell(c.eta, 5),
        cell(c.eta_per_variable, 5),
    );
}

fn table(doc: &TuneDocument, tuned: Option<PathBuf>) -> String {
    let c = &doc.config;
    let mut t = String::new();
    let _ = writeln!(
        t,
        "noise tuning on {} · {} particles · {} runs per candidate · horizon {} s · seed {} · truth from {}",
        c.source,
        c.particles,
        c.runs,
        c.horizon,
        c.seed,
        c.start.name()
    );
    let _ = writeln!(
        t,
        "candidates: Σ_w × {:?}, the filter's Σ_v × {:?} (the sensors' noise stays the row's) · means over the runs \
         of z_m = √K·mean(ε), NIS = mean(ε²), ρ_1, Ljung–Box Q over {} lags, the fraction of {}-step windows whose \
         WSSR exceeds χ²'s 95 % quantile · J/dof = (z_m² + z_v² + Q)/(L + 2) summed over the runs (1 when \
         consistent), p its χ² p-value\n",
        c.process_factors, c.measurement_factors, c.lags, c.window
    );
    for r in &doc.rows {
        let _ = writeln!(
            t,
            "{} {} (Σ_w {}, sensors' Σ_v {}): {}",
            r.system,
            r.variable,
            r.process_variance,
            r.measurement_variance,
            match (r.proposal(), r.passes) {
                (None, _) => "every candidate diverged".to_string(),
                (Some(_), true) => "proposal passes (p ≥ 0.05)".to_string(),
                (Some(_), false) => "no candidate passes; the proposal fits best".to_string(),
            } + if r.on_edge { " (on the grid's edge)" } else { "" }
        );
        let _ = writeln!(
            t,
            "  {:<10} {:>9} {:>9}  {:>8} {:>7} {:>6} {:>9} {:>6}  {:>8} {:>9}  {:>8} {:>8}",
            "", "Σ_w", "Σ_v", "z_m", "NIS", "ρ_1", "Q", "WSSR>", "J/dof", "p", "eta", "eta/var"
        );
        let configured = r.candidates.iter().find(|k| {
            k.process_variance == r.process_variance && k.filter_measurement_variance == r.measurement_variance
        });
        if let Some(k) = configured {
            candidate_line(&mut t, "configured", k);
        }
        if let Some(p) = r.proposal() {
            candidate_line(&mut t, "proposed", p);
        }
    }
    match tuned {
        Some(path) => {
            let _ = writeln!(
                t,
                "\nthe benchmarks config with the proposals: {} (sensor-search benchmarks --config {})",
                path.display(),
                path.display()
            );
        }
        None => {
            let _ = writeln!(
                t,
                "\n--out DIR also writes the benchmarks config with the proposals (DIR/tuned.toml)"
            );
        }
    }
    let _ = writeln!(t, "{}", output::wall_time(&doc.timing));
    t
}
