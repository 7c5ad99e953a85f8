//! One sensor set: η_i per node with quartiles over the Monte Carlo runs.

use std::time::Instant;

use netobs_dynamics::{SensorSet, StateLayout};
use netobs_filter::{EtaScore, MonteCarlo, Ranges, RunOutcome};
use netobs_topology::{Structure, shown};
use serde::{Deserialize, Serialize};

use crate::convergence::{self, ConvergenceRecord};
use crate::error::{Result, input, setting};
use crate::greedy::one_based;
use crate::journal::Header;
use crate::records::{
    EtaRecord, GraphRecord, Timing, VERSION, csv_number, degeneracy_warning, divergence_warning, unobservable_warning,
};
use crate::session::Session;
use crate::settings::EvalRequest;
use crate::setup::{FilterRecord, FilterSetup, ModelRecord, ModelSetup, bound_scorer, experiment};

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct EvalConfig {
    #[serde(flatten)]
    pub model: ModelRecord,
    #[serde(flatten)]
    pub filter: FilterRecord,
}

/// The result document (`result.json` of `eval`).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct EvalDocument {
    #[serde(flatten)]
    pub eta: EtaRecord,
    /// η_i's smallest and largest value over the runs, node 1 first (the boxplot's whiskers).
    pub eta_nodes_min: Vec<f64>,
    pub eta_nodes_max: Vec<f64>,
    /// The sink components (1-based, as in the graph's `structure`) the set
    /// misses: structurally unobservable.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub missed_sinks: Vec<usize>,
    /// The information bound (bound-η, METHOD.md §14) and its per-node values, where computed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bound: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bound_nodes: Option<Vec<f64>>,
    /// bound-η / η: the filter's efficiency against the bound.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub efficiency: Option<f64>,
    /// The particle-count check (`converge`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub convergence: Option<ConvergenceRecord>,
    pub config: EvalConfig,
    pub graph: GraphRecord,
    /// The document's format ([`crate::report::SCHEMA`]).
    #[serde(default = "crate::report::schema_one")]
    pub schema: u32,
    pub version: String,
    pub timing: Timing,
}

impl EvalDocument {
    /// result.csv's columns: one row per node, with the bound where computed.
    pub fn csv_columns(&self) -> Vec<&str> {
        let parameter = self.config.model.node_parameter.as_ref();
        let mut columns = vec![
            "node",
            parameter.map_or("parameter", |p| p.name.as_str()),
            "eta",
            "q1",
            "q3",
            "measured",
        ];
        if self.bound_nodes.is_some() {
            columns.push("bound");
        }
        columns
    }

    /// result.csv's rows, node 1 first, cells as [`Self::csv_columns`] names them.
    pub fn csv_rows(&self) -> Vec<Vec<String>> {
        let parameter = self.config.model.node_parameter.as_ref();
        let e = &self.eta;
        (0..self.graph.nodes)
            .map(|i| {
                let mut row = vec![
                    self.node_name(i),
                    csv_number(parameter.map(|p| p.values[i])),
                    csv_number(e.eta_nodes.get(i).copied()),
                    csv_number(e.eta_nodes_q1.get(i).copied()),
                    csv_number(e.eta_nodes_q3.get(i).copied()),
                    e.sensors.contains(&(i + 1)).to_string(),
                ];
                if let Some(bound) = &self.bound_nodes {
                    row.push(csv_number(Some(bound[i])));
                }
                row
            })
            .collect()
    }

    /// Node `i` (from 0) as tables name it: its label, else its number.
    pub fn node_name(&self, i: usize) -> String {
        self.graph
            .labels
            .as_ref()
            .map_or_else(|| (i + 1).to_string(), |labels| labels[i].clone())
    }
}

/// An evaluated sensor set: the document, and what it was computed from.
#[derive(Debug)]
pub struct Evaluation {
    pub document: EvalDocument,
    pub set: SensorSet,
    pub score: EtaScore,
    /// Every run's outcome, run 0 first.
    pub outcomes: Vec<RunOutcome>,
    pub ranges: Ranges,
    pub layout: StateLayout,
    pub model: ModelSetup,
}

impl Evaluation {
    /// NRMSE_{i,r}: one row per run, one column per node (NaN for a diverged run).
    pub fn errors(&self) -> Vec<Vec<f64>> {
        let vars = self.layout.vars_per_node();
        self.outcomes
            .iter()
            .map(|o| {
                (0..self.layout.nodes())
                    .map(|i| {
                        if o.diverged {
                            f64::NAN
                        } else {
                            o.node_nrmse(i, vars, &self.ranges)
                        }
                    })
                    .collect()
            })
            .collect()
    }

    /// The model's node parameter (ω_i or a_i) by name, if it has one.
    pub fn node_parameter(&self) -> Option<(&str, &[f64])> {
        self.model.model.node_parameter().map(|p| (p.name, p.values))
    }
}

/// Runs per journal block: what an interrupt can cost at most, per worker.
const BLOCK_RUNS: u64 = 10;

/// Evaluates `request.sensors` over `request.filter.runs` Monte Carlo runs.
pub fn evaluate(request: &EvalRequest, session: &Session<'_>) -> Result<Evaluation> {
    let started = Instant::now();
    let model = ModelSetup::new(&request.model)?;
    let mut filter = FilterSetup::new(&request.filter, &model)?;
    let layout = model.model.layout();
    let set = model.sensor_set(request.sensors.as_deref(), filter.measure)?;
    session.warn_all(&model.graph_warnings());
    let missed = Structure::of(&model.graph).missed_sinks(&set.nodes());
    if let Some(warning) = unobservable_warning(&[&missed], &model.graph, "sets") {
        (session.warn)(&warning);
    }
    let experiment = experiment(&model, &mut filter, session.warn)?;
    let ranges = Ranges::of(experiment.truth(), &layout, filter.normalization)?;
    let by_bound = match request.score.as_str() {
        "eta" => false,
        "bound" => true,
        other => {
            return Err(input(format!(
                "{} `{}`: eval scores by eta or bound",
                setting("score"),
                shown(other)
            )));
        }
    };
    let bound = bound_scorer(
        &experiment,
        filter.normalization,
        1,
        set.measured_states(&layout).len(),
        by_bound,
        request.bound,
    )?
    .map(|scorer| scorer.score(&set))
    .transpose()?;
    let runs = if by_bound { 0 } else { filter.runs };
    let monte_carlo = MonteCarlo::new(session.threads)?;
    let config = EvalConfig {
        model: model.record.clone(),
        filter: filter.record.clone(),
    };
    let header = Header::new(
        "eval",
        serde_json::json!({ "config": &config, "sensors": set.label(&layout) }),
        serde_json::Value::Null,
        None,
    );
    let journal = session.open_journal(&header, &layout)?;
    session.progress.set_total(runs);
    let control = session.control(session.progress, &journal);
    // Blocks of BLOCK_RUNS runs, so an interrupt keeps what finished.
    let mut outcomes = Vec::with_capacity(runs as usize);
    for start in (0..runs).step_by(BLOCK_RUNS as usize) {
        let block = start..(start + BLOCK_RUNS).min(runs);
        let done = netobs_search::evaluate(&experiment, &monte_carlo, std::slice::from_ref(&set), block, control)
            .map_err(|e| session.error(e))?;
        outcomes.extend(done.into_iter().flatten());
    }
    if let Some(journal) = &journal {
        journal.finish()?;
    }
    let score = EtaScore::from_runs(&outcomes, &layout, &ranges);
    let convergence = (request.converge && runs > 0)
        .then(|| {
            convergence::check(
                &model,
                &request.filter,
                &filter,
                &ranges,
                std::slice::from_ref(&set),
                convergence::Base::Runs(vec![outcomes.clone()]),
                1000,
                session,
            )
        })
        .transpose()?;
    for warning in [
        divergence_warning(&score),
        degeneracy_warning([&score], filter.config.particles(), layout.dim(), "sets"),
    ]
    .into_iter()
    .flatten()
    {
        (session.warn)(&warning);
    }
    let document = EvalDocument {
        eta: EtaRecord::of(&set, &score, &layout, &model.graph),
        eta_nodes_min: score.nodes.iter().map(|q| q.min).collect(),
        eta_nodes_max: score.nodes.iter().map(|q| q.max).collect(),
        missed_sinks: one_based(&missed),
        efficiency: bound.as_ref().zip(score.eta).map(|(b, eta)| b.eta / eta),
        bound: bound.as_ref().map(|b| b.eta),
        bound_nodes: bound.map(|b| b.nodes),
        convergence,
        config,
        graph: GraphRecord::of(&model.graph),
        schema: crate::report::SCHEMA,
        version: VERSION.into(),
        timing: Timing {
            wall_seconds: started.elapsed().as_secs_f64(),
            threads: monte_carlo.threads(),
        },
    };
    Ok(Evaluation {
        document,
        set,
        score,
        outcomes,
        ranges,
        layout,
        model,
    })
}
