//! Graphs for networks of dynamical systems, built on petgraph.
//!
//! A [`Graph`] holds weighted arcs j → i (node i reads node j, METHOD.md §13) with
//! numeric node and edge data; an undirected edge is the two arcs with one weight.
//! Nodes are `0..n` internally; everything a user reads (edge lists, warnings,
//! error messages) numbers nodes `1..=n`. Graphs come from spec strings
//! ([`GraphSpec`], e.g. `chain15`, `er:100:0.05:7`, `dchain10`), from edge-list text
//! ([`Graph::from_edge_list_with`]), from GraphML, GML or networkx node-link JSON
//! text ([`Graph::from_file_text_with`], node ids kept as labels), from 0-based
//! edges ([`Graph::from_edges`]) or from edges with data ([`Graph::from_edge_inputs`]).
//! [`Structure`] is the influence graph's strongly connected components and the
//! structural minimum of sensor nodes.
//! This crate does no file IO: callers read files and hand the text in.
#![forbid(unsafe_code)]

mod edge_list;
mod error;
mod formats;
mod graph;
mod metrics;
mod spec;
mod structure;

pub use error::{TopologyError, shown};
pub use formats::GraphFormat;
pub use graph::{Arc, AttributeValues, Dropped, EdgeInput, EdgeProblem, Graph, GraphInputs, Pair};
pub use metrics::{DistanceMatrix, PathLength};
pub use spec::GraphSpec;
pub use structure::Structure;

/// Largest node count accepted from a spec, an edge list or [`Graph::from_edges`].
pub const MAX_NODES: usize = 1_000_000;

/// Largest (expected) edge count a [`GraphSpec`] may generate.
pub const MAX_EDGES: usize = 10_000_000;

/// How a graph file is read.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ReadOptions {
    /// Edge lists: each line is an arc `source target` (target reads source) rather
    /// than an undirected edge. Other formats say so themselves.
    pub directed: bool,
    /// The edge attribute read as the weight (`weight`; an edge list's third
    /// column); `None`: every weight is 1.
    pub weight: Option<String>,
}

impl Default for ReadOptions {
    fn default() -> Self {
        ReadOptions {
            directed: false,
            weight: Some("weight".into()),
        }
    }
}
