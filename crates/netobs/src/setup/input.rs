//! The caller's inputs read: files (UTF-8 text, named in errors), graphs from a
//! spec, a file or handed-over edges and data.

use std::path::Path;

use netobs_topology::{EdgeInput, Graph, GraphFormat, GraphInputs, GraphSpec, ReadOptions, shown};

use crate::error::{Error, Result, input, setting};
use crate::settings::{EdgesInput, GraphInput, ModelSettings};

/// The text of a file the caller named (`what` says which: `model file`, `edge list`).
/// A missing file, a directory or text that is not UTF-8 is an input error; any
/// other failure to read is an I/O error.
pub fn read_input(path: &Path, what: &str) -> Result<String> {
    let name = shown(&path.display().to_string());
    if path.is_dir() {
        return Err(input(format!("{what} `{name}` is a directory, not a file")));
    }
    let bytes = match std::fs::read(path) {
        Ok(bytes) => bytes,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(input(format!("{what} `{name}` does not exist")));
        }
        Err(e) => return Err(Error::io(format!("cannot read {what} `{name}`"))(e)),
    };
    String::from_utf8(bytes).map_err(|e| {
        input(format!(
            "{what} `{name}` is not UTF-8 text (invalid byte at offset {})",
            e.utf8_error().valid_up_to()
        ))
    })
}

/// Whether a graph value that is no graph spec looks like a file name (it has a
/// directory part or an alphabetic extension), so a missing file says so.
fn looks_like_a_path(spec: &str) -> bool {
    let path = Path::new(spec);
    spec.contains(['/', '\\'])
        || (!spec.contains(':')
            && path
                .extension()
                .and_then(|e| e.to_str())
                .is_some_and(|e| !e.is_empty() && e.chars().all(|c| c.is_ascii_alphabetic())))
}

/// A generator spec, or else the path of a graph file: GraphML, GML or
/// networkx node-link JSON by extension (node ids become labels), else an edge
/// list; `options` say how a file is read.
pub fn load_graph(spec: &str, options: &ReadOptions) -> Result<Graph> {
    match GraphSpec::parse(spec) {
        Ok(parsed) => {
            if options.directed {
                return Err(input(format!(
                    "{} applies to edge-list files; `{}` is a generator (the directed ones are dchainN, dringN and \
                     der:N:p:seed)",
                    setting("directed"),
                    shown(spec.trim())
                )));
            }
            Ok(parsed.build())
        }
        Err(spec_error) => {
            let path = Path::new(spec);
            let what = match GraphFormat::of_name(spec) {
                GraphFormat::EdgeList => "edge list",
                GraphFormat::GraphMl | GraphFormat::Gml | GraphFormat::NodeLink => "graph file",
            };
            if path.exists() {
                let text = read_input(path, what)?;
                Ok(Graph::from_file_text_with(spec, &text, options)?)
            } else if looks_like_a_path(spec) {
                Err(input(format!(
                    "{what} `{}` does not exist (and it is not a graph spec such as chain15 or er:N:p:seed)",
                    shown(spec)
                )))
            } else {
                Err(spec_error.into())
            }
        }
    }
}

/// How the settings say a graph file is read.
fn read_options(args: &ModelSettings) -> Result<ReadOptions> {
    if args.unweighted && args.weight.is_some() {
        return Err(input(format!(
            "{} and {} contradict each other: give one",
            setting("weight"),
            setting("unweighted")
        )));
    }
    Ok(ReadOptions {
        directed: args.directed,
        weight: if args.unweighted {
            None
        } else {
            Some(args.weight.clone().unwrap_or_else(|| "weight".into()))
        },
    })
}

/// The graph a [`GraphInput`] describes, read as `args` say.
pub fn graph(input: &GraphInput, args: &ModelSettings) -> Result<Graph> {
    match input {
        GraphInput::Spec(spec) => load_graph(spec, &read_options(args)?),
        GraphInput::Edges(edges) => edges_graph(edges, args.unweighted),
    }
}

/// A graph from nodes and edges given directly, with their data.
fn edges_graph(given: &EdgesInput, unweighted: bool) -> Result<Graph> {
    let bad = |reason: String| input(format!("graph `{}`: {reason}", shown(&given.name)));
    let count = given.edges.len();
    if let Some(w) = given.weights.as_ref().filter(|w| w.len() != count) {
        return Err(bad(format!("{} weights for {count} edges", w.len())));
    }
    if let Some((name, v)) = given.edge_attributes.iter().find(|(_, v)| v.len() != count) {
        return Err(bad(format!(
            "edge attribute `{}` has {} values for {count} edges",
            shown(name),
            v.len()
        )));
    }
    let names: Vec<String> = given.edge_attributes.keys().cloned().collect();
    let edges = given
        .edges
        .iter()
        .enumerate()
        .map(|(e, &(source, target))| EdgeInput {
            source,
            target,
            undirected: !given.directed,
            weight: match &given.weights {
                Some(w) if !unweighted => w[e],
                _ => 1.0,
            },
            attributes: given.edge_attributes.values().map(|v| v[e]).collect(),
        })
        .collect();
    let inputs = GraphInputs {
        name: given.name.clone(),
        nodes: given.nodes,
        edges,
        edge_attributes: names,
        node_attributes: given
            .node_attributes
            .iter()
            .map(|(k, v)| (k.clone(), v.clone()))
            .collect(),
        text_attributes: Vec::new(),
        labels: None,
    };
    let graph = Graph::from_edge_inputs(inputs)?;
    Ok(match &given.names {
        Some(names) if names.len() == graph.node_count() => graph.with_display_names(names.clone()),
        Some(names) => return Err(bad(format!("{} names for {} nodes", names.len(), graph.node_count()))),
        None => graph,
    })
}
