//! The command line (clap derive). Flag names are a contract; see README.md.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};
use netobs::{
    Distance, Dynamics, Estimator, EvalRequest, FilterSettings, GraphInput, ModelSettings, Normalize, PrecisionChoice,
    RacingSettings, RankRequest, Resample, WindowSettings,
};

use crate::setup::input_error;

/// Rank sensor sets of a dynamical network by how well a bootstrap particle
/// filter, fed only those sensors' noisy measurements, reconstructs the whole
/// network state (the normalised Monte Carlo error η; lower is better).
///
/// Without a subcommand it ranks every set of size --k, e.g.
///   sensor-search --graph chain15 --k 2
/// ranks all 105 sensor pairs of a 15-node chain of Kuramoto oscillators with the
/// study's settings and prints the table with path-length and dynamical-mismatch
/// heuristics and their rank correlations with η.
#[derive(Debug, Parser)]
#[command(
    name = "sensor-search",
    version,
    args_conflicts_with_subcommands = true,
    args_override_self = true,
    allow_negative_numbers = true
)]
#[command(
    after_help = "Nodes are numbered 1..N in all input and output. Graph specs: chainN, ringN, starN, \
completeN, gridRxC, er:N:p:seed, ba:N:m:seed, ws:N:k:beta:seed, the directed dchainN, dringN, \
der:N:p:seed, an edge-list file (`u v` or `u v weight` per line, 1-based, # comments; arcs u → v with \
--directed), or a GraphML (.graphml), GML (.gml) or networkx node-link JSON (.json) file, whose node ids \
are labels that --sensors takes and every output shows. An arc j → i with weight w means node i reads \
node j (docs/GRAPHS.md)."
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
    #[command(flatten)]
    pub rank: RankArgs,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Rank every sensor set of the given size(s) by η (the default command).
    #[command(allow_negative_numbers = true)]
    Rank(RankArgs),
    /// Evaluate one sensor set: η_i per node with quartiles (a boxplot's data).
    #[command(allow_negative_numbers = true)]
    Eval(EvalArgs),
    /// Simulate the truth trajectory and print it as CSV.
    #[command(allow_negative_numbers = true)]
    Simulate(SimulateArgs),
    /// The structural minimum of a graph: its sink components, the fewest sensor
    /// nodes that make it structurally observable, one such set, and the sinks a
    /// set (--sensors) misses.
    Structure(crate::structure::StructureArgs),
    /// The Lie-derivative observability coefficient δ_o (and the Gramian) of a sensor set.
    #[command(allow_negative_numbers = true)]
    Deltao(crate::deltao::DeltaoArgs),
    /// The study's table of the five chaotic benchmarks: δ_o and η quartiles per measured variable.
    #[command(allow_negative_numbers = true)]
    Benchmarks(crate::benchmarks::BenchmarksArgs),
    /// Propose a chaotic benchmark's noise levels σ_w, σ_v from the filter's innovations
    /// (zero mean, unit variance, whiteness), and write the benchmarks config that uses them.
    #[command(allow_negative_numbers = true)]
    Tune(crate::tune::TuneArgs),
    /// Write report.md for a results directory of rank or greedy (their --out writes it too).
    Report(crate::report::ReportArgs),
    /// Run an experiment file from configs/ (TOML); flags after `--` override its values.
    Run(crate::run::RunArgs),
    /// Greedy forward selection of k sensors for networks too large to enumerate.
    #[command(allow_negative_numbers = true)]
    Greedy(crate::greedy::GreedyArgs),
    /// One experiment over independent draws: are a ranking's conjectures (--k) or an
    /// intervention's effect (--sensors, --against) true beyond one draw?
    #[command(allow_negative_numbers = true)]
    Sweep(crate::sweep::SweepArgs),
    /// Join the --out directories of `rank --shard I/N` runs into the single-run result.
    Merge(crate::merge::MergeArgs),
    /// Write a Slurm job array (one `rank --shard` per task) and its merge step.
    #[command(allow_negative_numbers = true)]
    Slurm(crate::slurm::SlurmArgs),
}

/// The model and its truth.
#[derive(Debug, Clone, Args)]
#[command(next_help_heading = "Network and node dynamics")]
pub struct ModelArgs {
    /// Graph spec, edge-list file, or GraphML/GML/node-link JSON file.
    #[arg(long, value_name = "SPEC", conflicts_with = "system")]
    pub graph: Option<String>,
    /// An edge-list file's lines are arcs `source target [weight]` (target reads
    /// source) rather than undirected edges.
    #[arg(long)]
    pub directed: bool,
    /// The edge attribute of a GraphML, GML or node-link file read as the weight
    /// (default: weight).
    #[arg(long, value_name = "ATTRIBUTE", conflicts_with = "unweighted")]
    pub weight: Option<String>,
    /// Read every weight as 1.
    #[arg(long)]
    pub unweighted: bool,
    /// Path lengths of the heuristics: hops along the arcs, or Σ 1/|w|.
    #[arg(long, value_enum, default_value_t = ModelSettings::default().distance)]
    pub distance: Distance,
    /// A single chaotic benchmark instead of a network: rossler, lorenz, lorenz84, cord, chua.
    #[arg(long, value_name = "NAME")]
    pub system: Option<String>,
    /// Node dynamics.
    #[arg(long, value_enum, default_value_t = ModelSettings::default().dynamics)]
    pub dynamics: Dynamics,
    /// Node dynamics from a model file (TOML, see docs/MODELS.md; e.g.
    /// configs/models/fitzhugh-nagumo.toml) instead of --dynamics; its
    /// [defaults] set dt, horizon, sigma_w, sigma_v, measure and normalize
    /// unless those flags are given.
    #[arg(long, value_name = "PATH", conflicts_with_all = ["system", "dynamics", "couple", "omega", "coupling"])]
    pub model: Option<PathBuf>,
    /// Set a model-file parameter to one value for every node, replacing the
    /// file's (repeat it, or NAME=VALUE,NAME=VALUE), e.g. --param rho=0.2.
    #[arg(
        long = "param",
        value_name = "NAME=VALUE",
        requires = "model",
        value_delimiter = ',',
        allow_hyphen_values = true
    )]
    pub params: Vec<String>,
    /// Coupling strength ρ.
    // allow_negative_numbers covers digits only: `-inf` must not read as `-i`, so
    // the model's check can say that it is not finite.
    #[arg(long, default_value_t = ModelSettings::default().coupling, allow_hyphen_values = true)]
    pub coupling: f64,
    /// Rössler: the variable that carries the coupling.
    #[arg(long, value_name = "x|y|z", default_value_t = ModelSettings::default().couple)]
    pub couple: String,
    /// Kuramoto natural frequencies: reference, sorted, unimodal, random, or v1,v2,…
    #[arg(long, value_name = "CHOICE", default_value_t = ModelSettings::default().omega, allow_hyphen_values = true)]
    pub omega: String,
    /// Simulated time in seconds (default: networks 500, single systems 200, a model file's own).
    #[arg(long)]
    pub horizon: Option<f64>,
    /// Integration and sampling step (default: Kuramoto 0.1, Rössler 0.01, systems as in the study, a model file's own).
    #[arg(long)]
    pub dt: Option<f64>,
    /// The seed every random draw derives from.
    #[arg(long, default_value_t = ModelSettings::default().seed)]
    pub seed: u64,
}

/// The particle filter and its Monte Carlo evaluation.
#[derive(Debug, Clone, Args)]
#[command(next_help_heading = "Filter")]
pub struct FilterArgs {
    /// The estimator: the bootstrap particle filter, or the ensemble Kalman filter
    /// (stochastic, perturbed observations) for networks of hundreds of nodes.
    #[arg(long, value_enum, default_value_t = FilterSettings::default().filter)]
    pub filter: Estimator,
    /// Variables measured at each sensor node, e.g. y, xz, xyz, or names joined by + (v+w)
    /// (default: Kuramoto x, Rössler y, a model file's own).
    #[arg(long, value_name = "VARS")]
    pub measure: Option<String>,
    /// Particles N_p (the EnKF's ensemble members).
    #[arg(long, default_value_t = FilterSettings::default().particles)]
    pub particles: usize,
    /// Monte Carlo runs R per sensor set.
    #[arg(long, default_value_t = FilterSettings::default().runs)]
    pub runs: u64,
    /// Process-noise standard deviation σ_w, one value or one per node variable
    /// (v1,v2,…) (default: Kuramoto 0.1, Rössler 0.01, a model file's own).
    #[arg(long, value_delimiter = ',', num_args = 1)]
    pub sigma_w: Option<Vec<f64>>,
    /// Measurement-noise standard deviation σ_v (default 0.1, or a model file's own).
    #[arg(long)]
    pub sigma_v: Option<f64>,
    /// Resampling scheme.
    #[arg(long, value_enum, default_value_t = FilterSettings::default().resample)]
    pub resample: Resample,
    /// Resample when N_eff < threshold · N_p.
    #[arg(long, default_value_t = FilterSettings::default().threshold)]
    pub threshold: f64,
    /// Error normalisation (default per-node, or a model file's own).
    #[arg(long, value_enum)]
    pub normalize: Option<Normalize>,
    /// Precision of the particle states or ensemble members (weights, the EnKF's
    /// analysis, truth and errors stay f64); `auto` is f32 where f32 resolves σ_w.
    #[arg(long, value_enum, default_value_t = FilterSettings::default().precision)]
    pub precision: PrecisionChoice,
    /// EnKF: localise the gain by a Gaspari–Cohn taper over hop distance, half-width
    /// R hops (weight 1 at a sensor, 0.21 at R hops, 0 from 2R) (default: global).
    #[arg(long, value_name = "R")]
    pub localize: Option<f64>,
    /// EnKF: multiply the forecast anomalies by this factor ≥ 1 each step.
    #[arg(long, default_value_t = FilterSettings::default().inflation)]
    pub inflation: f64,
}

/// The part of the truth the observability measures use (rank, greedy, deltao).
#[derive(Debug, Clone, Args)]
#[command(next_help_heading = "Observability window (δ_o, Gramian)")]
pub struct WindowArgs {
    /// Seconds dropped before averaging δ_o and summing the Gramian (default: 20% of the horizon).
    #[arg(long)]
    pub transient: Option<f64>,
    /// δ_o averages every this many samples.
    #[arg(long, default_value_t = WindowSettings::default().stride)]
    pub stride: usize,
}

/// Adaptive Monte Carlo (racing), shared by rank and greedy.
#[derive(Debug, Clone, Args)]
#[command(next_help_heading = "Racing")]
pub struct RacingArgs {
    /// Racing: the best this many candidates always get the full --runs (default: rank 10, greedy 3).
    #[arg(long)]
    pub keep: Option<usize>,
    /// Racing: a candidate is dropped once each of the --keep leaders beats it over the full --runs
    /// at level (1 − confidence)/keep, judged on Pólya-urn completions of the runs (docs/PERFORMANCE.md, "Racing").
    #[arg(long, default_value_t = RacingSettings::default().confidence)]
    pub confidence: f64,
    /// Racing: runs per round between decisions.
    #[arg(long, default_value_t = RacingSettings::default().round)]
    pub round: u64,
    /// No racing: every candidate gets the full --runs.
    #[arg(long)]
    pub fixed_runs: bool,
}

/// Where results go and how the run looks.
#[derive(Debug, Clone, Args)]
#[command(next_help_heading = "Run (threads, resume)")]
pub struct OutputArgs {
    /// Worker threads (0 = every core); results do not depend on it.
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    #[command(flatten)]
    pub result: ResultArgs,
    /// Continue the interrupted run whose --out was DIR, with the same settings:
    /// what its progress.jsonl holds is not run again.
    #[arg(long, value_name = "DIR", conflicts_with = "out")]
    pub resume: Option<PathBuf>,
}

impl OutputArgs {
    /// The results directory: --out, or the --resume one.
    pub fn dir(&self) -> Option<&std::path::Path> {
        self.result.out.as_deref().or(self.resume.as_deref())
    }
}

/// Where a result goes; every command that writes one takes these.
#[derive(Debug, Clone, Args)]
#[command(next_help_heading = "Output")]
pub struct ResultArgs {
    /// Quiet: no progress bar and no printed table (warnings still go to
    /// stderr); needs --json, --csv or --out to keep the result.
    #[arg(long)]
    pub quiet: bool,
    /// Write the JSON result here (`-` = stdout, and no table).
    #[arg(long, value_name = "PATH")]
    pub json: Option<PathBuf>,
    /// Write the CSV table here (`-` = stdout, and no table).
    #[arg(long, value_name = "PATH")]
    pub csv: Option<PathBuf>,
    /// Write the result files into this directory: result.json and result.csv
    /// (greedy.json and greedy.csv for greedy, trajectory.* for simulate), with
    /// the plots, report.md and the journal progress.jsonl where the command
    /// makes them.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

impl ResultArgs {
    /// Whether the human-readable table goes to stdout: not with --quiet, and
    /// not when --json - or --csv - takes stdout.
    pub fn prints_table(&self) -> bool {
        !self.quiet
            && ![&self.json, &self.csv]
                .into_iter()
                .flatten()
                .any(|p| crate::output::is_stdout(p))
    }
}

#[derive(Debug, Clone, Args)]
pub struct RankArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    #[command(flatten)]
    pub filter: FilterArgs,
    /// Set size: K, a range A..B, or all.
    #[arg(long, value_name = "K")]
    pub k: Option<String>,
    /// Bootstrap replicates for the 95% intervals: the correlations', each set's η and its paired
    /// comparison with the best set.
    #[arg(long, default_value_t = RankRequest::default().bootstrap)]
    pub bootstrap: usize,
    /// Order by: eta, deltao, gramian (λ_min), gramian-logdet, path-length, mismatch
    /// (η is computed beside them) or bound (the information bound, no filter runs).
    #[arg(long, value_name = "SCORE", default_value_t = RankRequest::default().score)]
    pub score: String,
    /// Also compute δ_o, the Gramian and structural observability of every set
    /// (implied by --score deltao|gramian).
    #[arg(long)]
    pub observability: bool,
    #[command(flatten)]
    pub bound: BoundArgs,
    /// Run the best --keep sets (default 10) again with 4 × the particles on the
    /// same runs and say whether η has converged (docs/FILTERS.md).
    #[arg(long)]
    pub converge: bool,
    /// Draw η on a log scale in ranked.svg (for rankings that span decades).
    #[arg(long)]
    pub log_scale: bool,
    #[command(flatten)]
    pub window: WindowArgs,
    #[command(flatten)]
    pub racing: RacingArgs,
    /// Evaluate only slice I of N of the candidate list (1 ≤ I ≤ N; needs
    /// --fixed-runs); `sensor-search merge` joins the N slices' --out directories.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    #[command(flatten)]
    pub output: OutputArgs,
}

/// The information bound beside η (METHOD.md §14), shared by rank and eval.
#[derive(Debug, Clone, Args)]
#[command(next_help_heading = "Information bound")]
pub struct BoundArgs {
    /// Compute the information bound beside η even where it is not cheap (by
    /// default it is computed when it costs a few seconds at most).
    #[arg(long, conflicts_with = "no_bound")]
    pub bound: bool,
    /// Leave the information bound out.
    #[arg(long)]
    pub no_bound: bool,
}

impl BoundArgs {
    pub fn setting(&self) -> Option<bool> {
        match (self.bound, self.no_bound) {
            (true, _) => Some(true),
            (_, true) => Some(false),
            _ => None,
        }
    }
}

#[derive(Debug, Clone, Args)]
pub struct EvalArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    #[command(flatten)]
    pub filter: FilterArgs,
    /// Sensor nodes, e.g. 1,15 (or with variables, 1:xz,15:y); a single system has node 1.
    #[arg(long, value_name = "NODES")]
    pub sensors: Option<String>,
    /// eta (the filter's Monte Carlo runs), or bound: the information bound alone, no runs.
    #[arg(long, value_name = "SCORE", default_value_t = EvalRequest::default().score)]
    pub score: String,
    #[command(flatten)]
    pub bound: BoundArgs,
    /// Run the set again with 4 × the particles on the same runs and say whether
    /// η has converged (docs/FILTERS.md).
    #[arg(long)]
    pub converge: bool,
    #[command(flatten)]
    pub output: OutputArgs,
}

#[derive(Debug, Clone, Args)]
pub struct SimulateArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    // The trajectory goes to stdout as CSV unless --json, --csv or --out says where.
    #[command(flatten)]
    pub output: ResultArgs,
}

impl ModelArgs {
    /// The library's settings; `--param NAME=VALUE` is parsed here.
    pub fn settings(&self) -> anyhow::Result<ModelSettings> {
        let params = self
            .params
            .iter()
            .map(|p| {
                let parsed = p
                    .split_once('=')
                    .and_then(|(n, v)| Some((n.trim().to_string(), v.trim().parse::<f64>().ok()?)));
                parsed.ok_or_else(|| {
                    input_error(format!(
                        "--param `{}`: expected NAME=VALUE with a number, e.g. rho=0.2",
                        netobs::engine::shown(p)
                    ))
                })
            })
            .collect::<anyhow::Result<Vec<_>>>()?;
        Ok(ModelSettings {
            graph: self.graph.as_deref().map(GraphInput::from),
            directed: self.directed,
            weight: self.weight.clone(),
            unweighted: self.unweighted,
            distance: self.distance,
            system: self.system.clone(),
            dynamics: self.dynamics,
            model: self.model.clone(),
            params,
            coupling: self.coupling,
            couple: self.couple.clone(),
            omega: self.omega.clone(),
            horizon: self.horizon,
            dt: self.dt,
            seed: self.seed,
        })
    }
}

impl FilterArgs {
    pub fn settings(&self) -> FilterSettings {
        FilterSettings {
            measure: self.measure.clone(),
            particles: self.particles,
            runs: self.runs,
            sigma_w: self.sigma_w.clone(),
            sigma_v: self.sigma_v,
            resample: self.resample,
            threshold: self.threshold,
            normalize: self.normalize,
            precision: self.precision,
            filter: self.filter,
            localize: self.localize,
            inflation: self.inflation,
        }
    }
}

impl WindowArgs {
    pub fn settings(&self) -> WindowSettings {
        WindowSettings {
            transient: self.transient,
            stride: self.stride,
        }
    }
}

impl RacingArgs {
    pub fn settings(&self) -> RacingSettings {
        RacingSettings {
            keep: self.keep,
            confidence: self.confidence,
            round: self.round,
            fixed_runs: self.fixed_runs,
        }
    }
}

impl RankArgs {
    pub fn request(&self) -> anyhow::Result<RankRequest> {
        Ok(RankRequest {
            model: self.model.settings()?,
            filter: self.filter.settings(),
            k: self.k.clone(),
            bootstrap: self.bootstrap,
            score: self.score.clone(),
            observability: self.observability,
            bound: self.bound.setting(),
            converge: self.converge,
            window: self.window.settings(),
            racing: self.racing.settings(),
            shard: self.shard.clone(),
        })
    }
}

impl EvalArgs {
    pub fn request(&self) -> anyhow::Result<EvalRequest> {
        Ok(EvalRequest {
            model: self.model.settings()?,
            filter: self.filter.settings(),
            sensors: self.sensors.clone(),
            score: self.score.clone(),
            bound: self.bound.setting(),
            converge: self.converge,
        })
    }
}
