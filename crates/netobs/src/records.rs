//! The parts of a result's JSON document that several commands share.

use std::collections::BTreeMap;

use netobs_dynamics::{SensorSet, StateLayout};
use netobs_filter::EtaScore;
use netobs_topology::Graph;
use serde::Serialize;

use crate::error::Result;

/// A document as the JSON every front end writes: pretty, with a final newline.
pub fn to_json<T: Serialize>(document: &T) -> Result<String> {
    let mut text = serde_json::to_string_pretty(document)?;
    text.push('\n');
    Ok(text)
}

/// The version that wrote a result.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

#[derive(Debug, Clone, Serialize)]
pub struct GraphRecord {
    pub spec: String,
    pub nodes: usize,
    pub edges: usize,
    pub components: usize,
    /// Node labels of a graph file, node 1 first.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub labels: Option<Vec<String>>,
}

impl GraphRecord {
    pub fn of(graph: &Graph) -> Self {
        GraphRecord {
            spec: graph.name().to_string(),
            nodes: graph.node_count(),
            edges: graph.edge_count(),
            components: graph.components(),
            labels: graph.labels().map(<[String]>::to_vec),
        }
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct Timing {
    pub wall_seconds: f64,
    pub threads: usize,
}

/// Sensor node ids (1-based) and the variables each measures.
pub fn sensors_and_variables(set: &SensorSet, layout: &StateLayout) -> (Vec<usize>, Vec<String>) {
    set.sensors()
        .iter()
        .map(|s| (s.node + 1, s.vars.letters(layout)))
        .unzip()
}

/// The labels of 1-based `sensors` on a graph with labels.
pub fn sensor_labels(sensors: &[usize], graph: &Graph) -> Option<Vec<String>> {
    graph
        .labels()
        .map(|labels| sensors.iter().map(|&s| labels[s - 1].clone()).collect())
}

/// A sensor set's η with its quartiles, per node and per variable.
#[derive(Debug, Clone, Serialize)]
pub struct EtaRecord {
    pub sensors: Vec<usize>,
    /// The sensors' labels, on a graph file's graph.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sensor_labels: Option<Vec<String>>,
    pub variables: Vec<String>,
    pub eta: Option<f64>,
    pub eta_q1: Option<f64>,
    pub eta_q3: Option<f64>,
    pub eta_nodes: Vec<f64>,
    pub eta_nodes_q1: Vec<f64>,
    pub eta_nodes_q3: Vec<f64>,
    pub eta_variables: BTreeMap<String, f64>,
    pub runs: usize,
    pub diverged: usize,
}

impl EtaRecord {
    pub fn of(set: &SensorSet, score: &EtaScore, layout: &StateLayout, graph: &Graph) -> Self {
        let (sensors, variables) = sensors_and_variables(set, layout);
        EtaRecord {
            sensor_labels: sensor_labels(&sensors, graph),
            sensors,
            variables,
            eta: score.eta,
            eta_q1: score.eta_q1,
            eta_q3: score.eta_q3,
            eta_nodes: score.nodes.iter().map(|q| q.median).collect(),
            eta_nodes_q1: score.nodes.iter().map(|q| q.q1).collect(),
            eta_nodes_q3: score.nodes.iter().map(|q| q.q3).collect(),
            eta_variables: score.variables.iter().cloned().collect(),
            runs: score.runs,
            diverged: score.diverged,
        }
    }
}

/// A warning when some of `score`'s runs diverged (they are left out of the medians).
pub fn divergence_warning(score: &EtaScore) -> Option<String> {
    (score.diverged > 0).then(|| {
        format!(
            "{} of {} runs diverged and are left out of the medians",
            score.diverged, score.runs
        )
    })
}
