//! What a caller may set, with the study's defaults. Settings are plain data:
//! [`crate::Study::new`] checks them into a model, a truth and a filter before
//! any work starts. `None` means "the model's default" (see [`crate::Study`]).

use std::collections::BTreeMap;
use std::path::PathBuf;

use serde::{Deserialize, Serialize};

/// The built-in node dynamics of a network.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "kebab-case")]
pub enum Dynamics {
    #[default]
    Kuramoto,
    Rossler,
}

/// How a node's estimation error is normalised.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "kebab-case")]
pub enum Normalize {
    /// Each node's error by its own range Δx_i.
    PerNode,
    /// Every node's error by the largest Δx_i (the study's scripts).
    Global,
    /// Each variable's error by its own range, averaged over the node's variables
    /// (for nodes whose state norm barely moves, e.g. Stuart–Landau oscillators).
    PerVariable,
}

/// Precision of the particle states or ensemble members.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "kebab-case")]
pub enum PrecisionChoice {
    /// The default: f32 particles or members wherever f32 rounding stays below 1% of sigma_w
    /// along the truth, else f64.
    #[default]
    Auto,
    /// f64 particles or members.
    F64,
    /// f32 particles or members: the particle filter 1.7–2.0× faster end to end; η agrees with
    /// f64 within Monte Carlo error.
    F32,
}

/// The estimator behind η.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "kebab-case")]
pub enum Estimator {
    /// The bootstrap particle filter (the study's).
    #[default]
    Pf,
    /// The stochastic ensemble Kalman filter (`particles` members), for networks
    /// of hundreds of nodes.
    Enkf,
}

/// The particle filter's resampling scheme.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "kebab-case")]
pub enum Resample {
    #[default]
    Systematic,
    Multinomial,
    Stratified,
    Residual,
}

/// How path lengths are counted for the heuristics.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "kebab-case")]
pub enum Distance {
    /// Hops along the arcs.
    #[default]
    Hops,
    /// Σ 1/|w| along the arcs: strong couplings are short.
    Weighted,
}

/// A graph: a spec (`chain15`, `er:20:0.2:1`) or file name, or nodes and edges
/// given directly (0-based, e.g. from networkx).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum GraphInput {
    Spec(String),
    Edges(EdgesInput),
}

/// Nodes and edges given directly, with their data (METHOD.md §13): edge `(u, v)` is
/// the arc u → v (v reads u) when `directed`, else an undirected edge.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EdgesInput {
    pub name: String,
    pub nodes: usize,
    pub edges: Vec<(usize, usize)>,
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub directed: bool,
    /// One weight per edge (`None`: every weight 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub weights: Option<Vec<f64>>,
    /// Numeric node attributes, one value per node (`None`: the node has none).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub node_attributes: BTreeMap<String, Vec<Option<f64>>>,
    /// Numeric edge attributes, one value per edge.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub edge_attributes: BTreeMap<String, Vec<Option<f64>>>,
    /// How messages name each node (the caller's labels; results stay by number).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub names: Option<Vec<String>>,
}

impl From<&str> for GraphInput {
    fn from(spec: &str) -> Self {
        GraphInput::Spec(spec.to_string())
    }
}

/// The model and its truth.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ModelSettings {
    pub graph: Option<GraphInput>,
    /// An edge-list file lists arcs `source target` (target reads source) rather
    /// than undirected edges; other graph files say so themselves.
    pub directed: bool,
    /// The edge attribute of a graph file read as the weight (default `weight`; an
    /// edge list's third column).
    pub weight: Option<String>,
    /// Read every weight as 1.
    pub unweighted: bool,
    /// Path lengths of the heuristics: hops, or Σ 1/|w|.
    pub distance: Distance,
    /// A single chaotic benchmark instead of a network (rossler, lorenz, lorenz84, cord, chua).
    pub system: Option<String>,
    pub dynamics: Dynamics,
    /// A model file (docs/MODELS.md) instead of `dynamics`.
    pub model: Option<PathBuf>,
    /// Model-file parameters set to one value for every node, in order.
    pub params: Vec<(String, f64)>,
    /// Coupling strength ρ of the built-in networks.
    pub coupling: f64,
    /// Rössler: the variable that carries the coupling.
    pub couple: String,
    /// Kuramoto natural frequencies: reference, sorted, unimodal, random, or v1,v2,…
    pub omega: String,
    /// Simulated seconds (default: networks 500, single systems 200, a model file's own).
    pub horizon: Option<f64>,
    /// Integration and sampling step (default: Kuramoto 0.1, Rössler 0.01, systems as in the study, a model file's own).
    pub dt: Option<f64>,
    /// The seed every random draw derives from.
    pub seed: u64,
}

impl Default for ModelSettings {
    fn default() -> Self {
        ModelSettings {
            graph: None,
            directed: false,
            weight: None,
            unweighted: false,
            distance: Distance::Hops,
            system: None,
            dynamics: Dynamics::Kuramoto,
            model: None,
            params: Vec::new(),
            coupling: 0.1,
            couple: "y".into(),
            omega: "reference".into(),
            horizon: None,
            dt: None,
            seed: 0,
        }
    }
}

/// The particle filter and its Monte Carlo evaluation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FilterSettings {
    pub filter: Estimator,
    /// Variables measured at each sensor node (default: Kuramoto x, Rössler y, a model file's own).
    pub measure: Option<String>,
    pub particles: usize,
    /// Monte Carlo runs R per sensor set.
    pub runs: u64,
    /// σ_w: one value or one per node variable (default: Kuramoto 0.1, Rössler 0.01, a model file's own).
    pub sigma_w: Option<Vec<f64>>,
    /// σ_v (default 0.1, or a model file's own).
    pub sigma_v: Option<f64>,
    pub resample: Resample,
    /// Resample when N_eff < threshold · N_p.
    pub threshold: f64,
    /// Default per-node, or a model file's own.
    pub normalize: Option<Normalize>,
    pub precision: PrecisionChoice,
    /// EnKF: Gaspari–Cohn localisation half-width in hops (`None`: global).
    pub localize: Option<f64>,
    /// EnKF: multiplicative inflation of the forecast spread (1: none).
    pub inflation: f64,
}

impl Default for FilterSettings {
    fn default() -> Self {
        FilterSettings {
            filter: Estimator::Pf,
            measure: None,
            particles: 500,
            runs: 100,
            sigma_w: None,
            sigma_v: None,
            resample: Resample::Systematic,
            threshold: 0.5,
            normalize: None,
            precision: PrecisionChoice::Auto,
            localize: None,
            inflation: 1.0,
        }
    }
}

/// The part of the truth the observability measures use.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WindowSettings {
    /// Seconds dropped before averaging δ_o and summing the Gramian (default: 20% of the horizon).
    pub transient: Option<f64>,
    /// δ_o averages every this many samples.
    pub stride: usize,
}

impl Default for WindowSettings {
    fn default() -> Self {
        WindowSettings {
            transient: None,
            stride: 10,
        }
    }
}

/// Adaptive Monte Carlo (racing).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RacingSettings {
    /// The best this many candidates always get the full runs (default: rank 10, greedy 3).
    pub keep: Option<usize>,
    /// A candidate is dropped once each of the `keep` leaders beats it over the full runs, each claim at level (1 − confidence)/keep.
    pub confidence: f64,
    /// Runs per round between decisions.
    pub round: u64,
    /// No racing: every candidate gets the full runs.
    pub fixed_runs: bool,
}

impl Default for RacingSettings {
    fn default() -> Self {
        RacingSettings {
            keep: None,
            confidence: 0.99,
            round: 5,
            fixed_runs: false,
        }
    }
}

/// Evaluate one sensor set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EvalRequest {
    pub model: ModelSettings,
    pub filter: FilterSettings,
    /// Sensor nodes, 1-based, e.g. `1,15` or `1:xz,15:y` (a single system may leave it out).
    pub sensors: Option<String>,
    /// `eta` (the filter's runs), or `bound` (the information bound alone, no runs).
    pub score: String,
    /// The information bound beside η: `None` computes it when it is cheap.
    pub bound: Option<bool>,
    /// Also run the set with 4 × the particles on the same runs and judge whether η has converged.
    pub converge: bool,
}

impl Default for EvalRequest {
    fn default() -> Self {
        EvalRequest {
            model: ModelSettings::default(),
            filter: FilterSettings::default(),
            sensors: None,
            score: "eta".into(),
            bound: None,
            converge: false,
        }
    }
}

/// Rank every sensor set of the given size(s).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RankRequest {
    pub model: ModelSettings,
    pub filter: FilterSettings,
    /// Set size: K, a range A..B, or all.
    pub k: Option<String>,
    /// Bootstrap replicates for the correlations' confidence intervals.
    pub bootstrap: usize,
    /// Order by: eta, deltao, gramian, gramian-logdet, path-length, mismatch or
    /// bound (the information bound, no filter runs).
    pub score: String,
    /// Also compute δ_o, the Gramian and structural observability of every set.
    pub observability: bool,
    /// The information bound beside η: `None` computes it when it is cheap.
    pub bound: Option<bool>,
    /// Also run the best `keep` sets with 4 × the particles on the same runs and
    /// judge whether η has converged.
    pub converge: bool,
    pub window: WindowSettings,
    pub racing: RacingSettings,
    /// Evaluate only slice I of N (`I/N`) of the candidate list (needs fixed runs).
    pub shard: Option<String>,
}

impl Default for RankRequest {
    fn default() -> Self {
        RankRequest {
            model: ModelSettings::default(),
            filter: FilterSettings::default(),
            k: None,
            bootstrap: 1000,
            score: "eta".into(),
            observability: false,
            bound: None,
            converge: false,
            window: WindowSettings::default(),
            racing: RacingSettings::default(),
            shard: None,
        }
    }
}

/// Greedy forward selection of k sensors.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GreedyRequest {
    pub model: ModelSettings,
    pub filter: FilterSettings,
    /// Sensors to choose, 1..N.
    pub k: usize,
    /// Each step adds the node that best improves this score.
    pub score: String,
    /// Score only the M unused nodes that leave the fewest nodes without a path to
    /// a sensor, then lower the total path length most.
    pub shortlist: Option<usize>,
    /// η steps from the third on skip candidates whose CELF bound (the gain they
    /// showed at an earlier step) cannot beat the best found (assumes gains only
    /// shrink as the set grows).
    pub lazy: bool,
    /// Also run every step's chosen set with 4 × the particles on the same runs
    /// and judge whether η has converged.
    pub converge: bool,
    pub window: WindowSettings,
    pub racing: RacingSettings,
}

impl Default for GreedyRequest {
    fn default() -> Self {
        GreedyRequest {
            model: ModelSettings::default(),
            filter: FilterSettings::default(),
            k: 1,
            score: "eta".into(),
            shortlist: None,
            lazy: true,
            converge: false,
            window: WindowSettings::default(),
            racing: RacingSettings::default(),
        }
    }
}

/// δ_o, the Gramian and the structural check of one sensor set.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DeltaoRequest {
    pub model: ModelSettings,
    /// Variables measured at each sensor node (the model's default when `None`).
    pub measure: Option<String>,
    pub sensors: Option<String>,
    pub window: WindowSettings,
}
