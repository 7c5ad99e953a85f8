//! The structural minimum of a network (METHOD.md §13): the influence graph's sink
//! components, the fewest sensor nodes that make it structurally observable, one
//! such set, and which sinks a given set misses. Only the graph is needed.

use serde::{Deserialize, Serialize};

use crate::error::{Result, input, setting};
use crate::greedy::one_based;
use crate::records::{GraphRecord, StructureRecord, VERSION, sensor_labels};
use crate::session::Session;
use crate::settings::ModelSettings;
use crate::setup::{graph, numbered_sensors};
use netobs_topology::{Graph, Structure, shown};

/// The structure of one graph, and optionally of one sensor set on it.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StructureRequest {
    /// The graph and how it is read (the other model settings are not used).
    pub model: ModelSettings,
    /// Sensor nodes, 1-based or by label, e.g. `1,15`.
    pub sensors: Option<String>,
}

/// A sensor set against the sink components.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SetStructureRecord {
    pub sensors: Vec<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sensor_labels: Option<Vec<String>>,
    /// The sink components (1-based) the set misses.
    pub missed_sinks: Vec<usize>,
    pub structurally_observable: bool,
}

/// The result document of `structure`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct StructureDocument {
    pub graph: GraphRecord,
    pub structure: StructureRecord,
    /// In- and out-degree of every node, node 1 first (arcs into it: the nodes it reads).
    pub in_degree: Vec<usize>,
    pub out_degree: Vec<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub set: Option<SetStructureRecord>,
    pub version: String,
}

impl StructureDocument {
    /// result.csv's header (its rows are one per node).
    pub const CSV_COLUMNS: [&'static str; 5] = ["node", "label", "in_degree", "out_degree", "sink"];

    /// result.csv's rows, node 1 first: its number, its graph file's label (or
    /// empty), its degrees and the number of its sink component (or empty).
    pub fn csv_rows(&self) -> Vec<Vec<String>> {
        let sinks = &self.structure.sink_components;
        (0..self.graph.nodes)
            .map(|i| {
                let sink = sinks.iter().position(|c| c.contains(&(i + 1)));
                vec![
                    (i + 1).to_string(),
                    self.graph.labels.as_ref().map_or_else(String::new, |l| l[i].clone()),
                    self.in_degree[i].to_string(),
                    self.out_degree[i].to_string(),
                    sink.map_or_else(String::new, |k| (k + 1).to_string()),
                ]
            })
            .collect()
    }
}

/// The structure document, and the graph it describes.
#[derive(Debug)]
pub struct StructureOutcome {
    pub document: StructureDocument,
    pub graph: Graph,
}

/// The sink components and structural minimum of `request`'s graph.
pub fn structure(request: &StructureRequest, session: &Session<'_>) -> Result<StructureOutcome> {
    let given = request.model.graph.as_ref().ok_or(crate::Error::Missing {
        setting: "graph",
        example: "chain15",
        instead: None,
    })?;
    let graph = graph(given, &request.model)?;
    session.warn_all(graph.warnings());
    let n = graph.node_count();
    let set = request
        .sensors
        .as_deref()
        .map(|spec| {
            let nodes = sensor_nodes(spec, &graph)?;
            let missed = Structure::of(&graph).missed_sinks(&nodes);
            let sensors = one_based(&nodes);
            Ok::<_, crate::Error>(SetStructureRecord {
                sensor_labels: sensor_labels(&sensors, &graph),
                sensors,
                structurally_observable: missed.is_empty(),
                missed_sinks: one_based(&missed),
            })
        })
        .transpose()?;
    let document = StructureDocument {
        graph: GraphRecord::of(&graph),
        structure: StructureRecord::of(&graph),
        in_degree: (0..n).map(|i| graph.in_degree(i)).collect(),
        out_degree: (0..n).map(|i| graph.out_degree(i)).collect(),
        set,
        version: VERSION.into(),
    };
    Ok(StructureOutcome { document, graph })
}

/// The 0-based nodes of a sensor spec (`1,15`, labels on a graph file's graph;
/// measured variables after `:` are ignored here).
fn sensor_nodes(spec: &str, graph: &Graph) -> Result<Vec<usize>> {
    let numbered = match graph.labels() {
        Some(labels) => numbered_sensors(spec, labels)?,
        None => spec.to_string(),
    };
    let n = graph.node_count();
    let mut nodes: Vec<usize> = numbered
        .split(',')
        .map(|item| {
            let node = item.split(':').next().unwrap_or("").trim();
            match node.parse::<usize>() {
                Ok(i) if (1..=n).contains(&i) => Ok(i - 1),
                _ => Err(input(format!(
                    "{} `{}`: `{}` is not a node (nodes are 1..{n})",
                    setting("sensors"),
                    shown(spec),
                    shown(node)
                ))),
            }
        })
        .collect::<Result<_>>()?;
    nodes.sort_unstable();
    nodes.dedup();
    Ok(nodes)
}
