//! Graphs for networks of dynamical systems, built on petgraph.
//!
//! A [`Graph`] is undirected and unweighted with nodes `0..n` internally; everything a
//! user reads (edge lists, warnings, error messages) numbers nodes `1..=n`. Graphs come
//! from spec strings ([`GraphSpec`], e.g. `chain15`, `er:100:0.05:7`), from edge-list
//! text ([`Graph::from_edge_list`]), from GraphML, GML or networkx node-link JSON
//! text ([`Graph::from_file_text`], node ids kept as labels) or from 0-based edges
//! ([`Graph::from_edges`]).
//! This crate does no file IO: callers read files and hand the text in.
#![forbid(unsafe_code)]

mod error;
mod formats;
mod graph;
mod metrics;
mod spec;

pub use error::{TopologyError, shown};
pub use formats::GraphFormat;
pub use graph::Graph;
pub use metrics::DistanceMatrix;
pub use spec::GraphSpec;

/// Largest node count accepted from a spec, an edge list or [`Graph::from_edges`].
pub const MAX_NODES: usize = 1_000_000;

/// Largest (expected) edge count a [`GraphSpec`] may generate.
pub const MAX_EDGES: usize = 10_000_000;
