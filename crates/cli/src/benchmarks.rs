//! `sensor-search benchmarks`: the study's table of the five 3-D chaotic systems.
//! Per (system, measured variable): δ_o along the truth and the quartiles of the
//! filter's η, then the variable ranking each measure implies.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::Result;
use netobs::{BenchmarksDocument, BenchmarksRequest, TablePrecision, TruthStart};

use crate::args::OutputArgs;
use crate::output::{self, cell};
use crate::setup::{self, cli_error, input_error};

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
    #[arg(long, value_enum, default_value_t = BenchmarksRequest::default().precision)]
    pub precision: TablePrecision,
    /// Where the truth starts: gaussian (x(0) ~ N(0, I), with the transient towards the attractor
    /// inside η), or attractor (that draw integrated for 100 s first).
    #[arg(long, value_enum, default_value_t = BenchmarksRequest::default().start)]
    pub start: TruthStart,
    /// Multiply both noise variances of every row by this factor (default 1).
    #[arg(long, value_name = "FACTOR")]
    pub noise_scale: Option<f64>,
    #[command(flatten)]
    pub output: OutputArgs,
}

pub fn run(args: &BenchmarksArgs) -> Result<()> {
    if args.output.resume.is_some() {
        return Err(input_error(
            "benchmarks cannot --resume (it keeps no journal); rerun it with --out",
        ));
    }
    let request = BenchmarksRequest {
        config: args.config.clone(),
        particles: args.particles,
        runs: args.runs,
        horizon: args.horizon,
        seed: args.seed,
        system: args.system.clone(),
        precision: args.precision,
        start: args.start,
        noise_scale: args.noise_scale,
    };
    let bar = output::Bar(output::progress_bar(0, args.output.result.quiet, "filter runs"));
    let document = netobs::benchmarks(&request, &setup::session(&args.output, &bar)).map_err(cli_error)?;
    bar.0.finish_and_clear();
    if let Some(dir) = args.output.dir() {
        netobs::report::write_benchmarks(dir, &document)?;
    }
    let json = netobs::to_json(&document)?;
    let csv = output::csv_bytes(&BenchmarksDocument::CSV_COLUMNS, document.csv_rows())?;
    setup::write_results(&args.output.result, json.as_bytes(), &csv)?;
    if !args.output.result.prints_table() {
        return Ok(());
    }
    output::print(&table(&document))
}

fn table(doc: &BenchmarksDocument) -> String {
    let c = &doc.config;
    let mut t = String::new();
    let _ = writeln!(
        t,
        "chaotic benchmarks from {} · {} · {} runs · horizon {} s · seed {} · truth starts {} · noise variances ×{}",
        c.source,
        output::particles(c.particles, &c.precision, "pf"),
        c.runs,
        c.horizon,
        c.seed,
        if c.start == TruthStart::Attractor {
            "on the attractor"
        } else {
            "from N(0, I)"
        },
        c.noise_scale
    );
    let _ = writeln!(
        t,
        "Σ_w: the filter's process variance · Σ_v: the sensors' noise variance, filter Σ_v what the filter assumes\n\
         δ_o: mean after {} s, sampled every {} steps · η: Q1, Q2, Q3 of node 1 over the runs (Euler filter, RK4 \
         truth), normalised by the range of the state's norm (as the study's scripts) and, per variable, by each \
         variable's own range (the mean over x, y, z)\n",
        c.transient, c.stride
    );
    let _ = writeln!(
        t,
        "{:<9} {:>3} {:>9} {:>7} {:>9}  {:>10} {:>11} {:>10}  {:>8} {:>8} {:>8}  {:>8} {:>8} {:>8}  {:>8}",
        "system",
        "var",
        "Σ_w",
        "Σ_v",
        "filter Σ_v",
        "delta_o",
        "delta_o_svd",
        "resolvable",
        "eta_q1",
        "eta_q2",
        "eta_q3",
        "var_q1",
        "var_q2",
        "var_q3",
        "diverged"
    );
    for r in &doc.rows {
        let _ = writeln!(
            t,
            "{:<9} {:>3} {:>9} {:>7} {:>9}  {:>10.3e} {:>11.3e} {:>10}  {:>8} {:>8} {:>8}  {:>8} {:>8} {:>8}  {:>8}",
            r.system,
            r.variable,
            format!("{:.3e}", r.process_variance),
            r.measurement_variance,
            format!("{:.3e}", r.filter_measurement_variance),
            r.delta_o,
            r.delta_o_svd,
            if r.resolvable { "yes" } else { "no" },
            cell(r.eta_q1, 5),
            cell(r.eta, 5),
            cell(r.eta_q3, 5),
            cell(r.eta_per_variable_q1, 5),
            cell(r.eta_per_variable, 5),
            cell(r.eta_per_variable_q3, 5),
            r.diverged
        );
    }
    let _ = writeln!(
        t,
        "\nvariable ranking implied by each measure (delta_o: larger first; eta: smaller error first; eta/var: per \
         variable)"
    );
    let mut seen = Vec::new();
    for r in &doc.rows {
        if seen.contains(&r.system.as_str()) {
            continue;
        }
        seen.push(r.system.as_str());
        let k = &doc.rankings[&r.system];
        let _ = writeln!(
            t,
            "{:<9} delta_o: {:<9}   eta: {:<9} {:<8}   eta/var: {:<9} {}",
            r.system,
            k.delta_o,
            k.eta,
            if k.agree { "agree" } else { "disagree" },
            k.eta_per_variable,
            if k.agree_per_variable { "agree" } else { "disagree" }
        );
    }
    let _ = writeln!(t, "\n{}", output::wall_time(&doc.timing));
    t
}
