//! The parts of a result's JSON document that several commands share.
//!
//! Documents read back as they were written: an `Option` field that is always
//! written (`null` when undefined) is required on reading
//! (`deserialize_with = "Option::deserialize"`), so a renamed or missing field
//! is an error, not a silent "undefined"; one written only when present
//! (`skip_serializing_if`) is `None` when absent.

use std::collections::BTreeMap;

use netobs_dynamics::{SensorSet, StateLayout};
use netobs_filter::{EtaScore, OVERCONFIDENT_SPREAD_RATIO};
use netobs_topology::{Graph, Structure};
use serde::{Deserialize, Deserializer, Serialize};

use crate::error::{Result, setting};

/// A document as the JSON every front end writes: pretty, with a final newline.
pub fn to_json<T: Serialize>(document: &T) -> Result<String> {
    let mut text = serde_json::to_string_pretty(document)?;
    text.push('\n');
    Ok(text)
}

/// A field that is absent when not computed (`None`) and `null` when computed
/// but undefined (`Some(None)`), read back as written.
pub fn computed<'de, D: Deserializer<'de>, T: Deserialize<'de>>(
    d: D,
) -> std::result::Result<Option<Option<T>>, D::Error> {
    Option::<T>::deserialize(d).map(Some)
}

/// The version that wrote a result.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct GraphRecord {
    pub spec: String,
    pub nodes: usize,
    /// Edges of the undirected skeleton.
    pub edges: usize,
    /// Connected components of the skeleton.
    pub components: usize,
    /// Node labels of a graph file, node 1 first.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub labels: Option<Vec<String>>,
    /// Arcs (an undirected edge is two), on a directed graph.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub arcs: Option<usize>,
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub directed: bool,
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub weighted: bool,
    /// The influence graph's sink components, where a set can miss one (a directed
    /// graph, or more than one sink).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub structure: Option<StructureRecord>,
}

/// The structural minimum of sensor nodes (METHOD.md §13).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StructureRecord {
    /// Strongly connected components of the influence graph.
    pub components: usize,
    /// The sink components (no arc leaves them), 1-based nodes; sink k is the k-th.
    pub sink_components: Vec<Vec<usize>>,
    /// One sensor per sink component: the fewest that make the network
    /// structurally observable.
    pub minimum_sensors: usize,
    /// One smallest observable set: each sink's smallest node, 1-based.
    pub minimal_set: Vec<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub minimal_set_labels: Option<Vec<String>>,
}

impl StructureRecord {
    pub fn of(graph: &Graph) -> Self {
        let structure = Structure::of(graph);
        let one_based = |nodes: &[usize]| nodes.iter().map(|&i| i + 1).collect::<Vec<_>>();
        let minimal_set = one_based(&structure.minimal_set());
        StructureRecord {
            components: structure.components().len(),
            sink_components: structure.sink_components().map(one_based).collect(),
            minimum_sensors: structure.minimum_sensors(),
            minimal_set_labels: sensor_labels(&minimal_set, graph),
            minimal_set,
        }
    }
}

impl GraphRecord {
    pub fn of(graph: &Graph) -> Self {
        let structure = StructureRecord::of(graph);
        GraphRecord {
            spec: graph.name().to_string(),
            nodes: graph.node_count(),
            edges: graph.edge_count(),
            components: graph.components(),
            labels: graph.labels().map(<[String]>::to_vec),
            arcs: graph.is_directed().then(|| graph.arc_count()),
            directed: graph.is_directed(),
            weighted: graph.is_weighted(),
            structure: (graph.is_directed() || structure.minimum_sensors > 1).then_some(structure),
        }
    }
}

/// A warning when some sets miss a sink component of the influence graph (each
/// set's missed sinks, numbered from 0): those sets cannot see part of the
/// network, whatever their η. `what` names the sets.
pub fn unobservable_warning(missed: &[&[usize]], graph: &Graph, what: &str) -> Option<String> {
    let count = missed.iter().filter(|m| !m.is_empty()).count();
    if count == 0 {
        return None;
    }
    let structure = Structure::of(graph);
    let minimal: Vec<String> = structure.minimal_set().iter().map(|&i| graph.node_name(i)).collect();
    let which = if missed.len() == 1 {
        let sinks: Vec<String> = missed[0].iter().map(|k| (k + 1).to_string()).collect();
        format!(
            "the set misses sink component {} of the influence graph",
            sinks.join(", ")
        )
    } else {
        format!(
            "{count} of {} {what} miss a sink component of the influence graph",
            missed.len()
        )
    };
    Some(format!(
        "{which}: structurally unobservable (the nodes there reach no sensor), whatever η says; the minimum is {} \
         sensor node{}, one per sink component, e.g. {}",
        structure.minimum_sensors(),
        if structure.minimum_sensors() == 1 { "" } else { "s" },
        minimal.join(",")
    ))
}

#[derive(Debug, Clone, Serialize, Deserialize)]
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
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct EtaRecord {
    pub sensors: Vec<usize>,
    /// The sensors' labels, on a graph file's graph.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sensor_labels: Option<Vec<String>>,
    pub variables: Vec<String>,
    #[serde(deserialize_with = "Option::deserialize")]
    pub eta: Option<f64>,
    #[serde(deserialize_with = "Option::deserialize")]
    pub eta_q1: Option<f64>,
    #[serde(deserialize_with = "Option::deserialize")]
    pub eta_q3: Option<f64>,
    pub eta_nodes: Vec<f64>,
    pub eta_nodes_q1: Vec<f64>,
    pub eta_nodes_q3: Vec<f64>,
    pub eta_variables: BTreeMap<String, f64>,
    pub runs: usize,
    pub diverged: usize,
    #[serde(flatten)]
    pub health: HealthRecord,
}

/// How well the filter's sample represented the posterior: the particle filter's
/// median over runs of the mean N_eff / N_p, or the EnKF's median spread-to-error
/// ratio.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct HealthRecord {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ess_fraction: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub spread_ratio: Option<f64>,
}

impl HealthRecord {
    /// The CSV column and JSON field of the filter's health: `ess_fraction`
    /// (particle filter) or `spread_ratio` (EnKF).
    pub fn column(filter: &str) -> &'static str {
        if filter == "enkf" {
            "spread_ratio"
        } else {
            "ess_fraction"
        }
    }

    /// The value of whichever health measure the filter has.
    pub fn value(&self) -> Option<f64> {
        self.ess_fraction.or(self.spread_ratio)
    }

    pub fn of(score: &EtaScore) -> Self {
        HealthRecord {
            ess_fraction: score.ess_fraction,
            spread_ratio: score.spread_ratio,
        }
    }
}

/// A warning when the filter degenerated on some of `scores` (`what` names
/// them, e.g. "sets"): η there measures the filter's failure more than the
/// sensors. `particles` is N_p and `states` the state dimension.
pub fn degeneracy_warning<'a>(
    scores: impl IntoIterator<Item = &'a EtaScore>,
    particles: usize,
    states: usize,
    what: &str,
) -> Option<String> {
    let scores: Vec<&EtaScore> = scores.into_iter().collect();
    let of = |count: usize| {
        if scores.len() == 1 {
            String::new()
        } else {
            format!(" on {count} of {} {what}", scores.len())
        }
    };
    let lowest = |values: &[f64]| values.iter().copied().fold(f64::INFINITY, f64::min);
    let collapsed: Vec<f64> = scores
        .iter()
        .filter(|s| s.collapsed(particles, states))
        .filter_map(|s| s.ess_fraction)
        .collect();
    if !collapsed.is_empty() {
        let fewest = lowest(&collapsed) * particles as f64;
        return Some(format!(
            "the particle filter collapsed{}: median N_eff down to {fewest:.1} of {particles} particles, fewer than \
             the {states} state variables, so η there measures the filter's failure more than the sensors; use more \
             particles or the ensemble Kalman filter ({} enkf)",
            of(collapsed.len()),
            setting("filter")
        ));
    }
    let overconfident: Vec<f64> = scores
        .iter()
        .filter(|s| s.overconfident())
        .filter_map(|s| s.spread_ratio)
        .collect();
    (!overconfident.is_empty()).then(|| {
        format!(
            "the ensemble Kalman filter is overconfident{}: median spread/error down to {:.3} (below \
             {OVERCONFIDENT_SPREAD_RATIO}), so it undervalues the measurements; localise ({}), or raise {}",
            of(overconfident.len()),
            lowest(&overconfident),
            setting("localize"),
            setting("particles")
        )
    })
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
            health: HealthRecord::of(score),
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

/// A number for a CSV cell (shortest round-trip form), empty when undefined.
pub fn csv_number(value: Option<f64>) -> String {
    value.map_or_else(String::new, |v| v.to_string())
}
