//! The [`Graph`] type: arcs with weights and data, and their assembly from edges.
//!
//! The convention (METHOD.md §13): an arc j → i with weight w_ij means node i's equations
//! read node j, ẋ_i = F(x_i) + ρ Σ_j w_ij g(x_j, x_i) over the arcs into i. An
//! undirected edge {i, j} is the two arcs with one weight and one set of data, so an
//! undirected graph and its two-arc digraph are the same [`Graph`].

use std::collections::BTreeMap;
use std::fmt::Write as _;

use petgraph::graph::{NodeIndex, UnGraph};

use crate::{GraphSpec, MAX_NODES, TopologyError, shown};

/// An arc `source → target`: `target` reads `source` with `weight` (never 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arc {
    pub source: usize,
    pub target: usize,
    pub weight: f64,
}

/// Two opposite arcs between `a < b` with one weight and equal data: one undirected
/// coupling, which an antisymmetric or symmetric edge function evaluates once.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pair {
    pub a: usize,
    pub b: usize,
    pub weight: f64,
    /// Index of the arc b → a (into a) in [`Graph::arcs`]; the data of both arcs.
    pub arc: usize,
}

/// One edge or arc as read from an input, before assembly.
#[derive(Debug, Clone, PartialEq)]
pub struct EdgeInput {
    pub source: usize,
    pub target: usize,
    /// An undirected edge: the arcs both ways, with the same weight and data.
    pub undirected: bool,
    pub weight: f64,
    /// Values of the graph's edge attributes, in the order of [`GraphInputs::edge_attributes`]
    /// (`None`: the edge does not have it).
    pub attributes: Vec<Option<f64>>,
}

impl EdgeInput {
    /// An undirected edge of weight 1 without data.
    pub fn plain(u: usize, v: usize) -> Self {
        EdgeInput {
            source: u,
            target: v,
            undirected: true,
            weight: 1.0,
            attributes: Vec::new(),
        }
    }
}

/// Numeric values of one attribute per node or per arc (`None`: absent there).
pub type AttributeValues = Vec<Option<f64>>;

/// Everything a graph is made of, as read: nodes, edges and their data.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct GraphInputs {
    pub name: String,
    pub nodes: usize,
    pub edges: Vec<EdgeInput>,
    /// Names of the numeric edge attributes (the weight is not among them).
    pub edge_attributes: Vec<String>,
    /// Numeric node attributes, one value per node each.
    pub node_attributes: Vec<(String, AttributeValues)>,
    /// Node and edge attributes the input holds as text, which cannot be read as numbers.
    pub text_attributes: Vec<String>,
    /// Node labels (node `i` is `labels[i]`); `None`: nodes are 1..=n.
    pub labels: Option<Vec<String>>,
}

/// Why [`Graph::from_inputs`] refused an edge: its index in the input, the index of
/// an earlier edge it contradicts, and what is wrong.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct EdgeProblem {
    pub edge: usize,
    pub earlier: Option<usize>,
    pub reason: String,
}

/// An input edge that [`Graph::from_inputs`] dropped: a self-loop, or a repeat of
/// the earlier edge `earlier` with the same weight and data.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Dropped {
    pub edge: usize,
    pub earlier: Option<usize>,
    pub self_loop: bool,
}

/// A network on nodes `0..n` (user ids `1..=n`): weighted arcs with numeric data,
/// numeric node data, optional node labels.
///
/// Arcs are stored by target: node i's inputs are [`Graph::inputs`]`(i)`, first the
/// sources it shares a [`Pair`] with, ascending, then the other sources, ascending.
/// Every coupling sum in the workspace adds a node's inputs in that order.
#[derive(Debug, Clone)]
pub struct Graph {
    name: String,
    arcs: Vec<Arc>,
    /// Inputs of node `i` are `arcs[in_offsets[i]..in_offsets[i + 1]]`.
    in_offsets: Vec<usize>,
    /// Targets of the arcs out of node `i` (the nodes reading it), ascending:
    /// `out_adjacency[out_offsets[i]..out_offsets[i + 1]]`.
    out_offsets: Vec<usize>,
    out_adjacency: Vec<usize>,
    pairs: Vec<Pair>,
    /// Arcs without an equal opposite (indices into `arcs`), ordered by their ends'
    /// (smaller, larger) ids, the arc into the smaller first.
    lone_arcs: Vec<usize>,
    /// The undirected skeleton: pairs u < v joined by an arc either way, sorted.
    edges: Vec<(usize, usize)>,
    /// Skeleton neighbours of `i` are `adjacency[offsets[i]..offsets[i + 1]]`.
    offsets: Vec<usize>,
    adjacency: Vec<usize>,
    weighted: bool,
    edge_attributes: Vec<(String, AttributeValues)>,
    node_attributes: Vec<(String, AttributeValues)>,
    text_attributes: Vec<String>,
    warnings: Vec<String>,
    petgraph: UnGraph<(), ()>,
    labels: Option<Vec<String>>,
    /// How messages name nodes, where the caller's labels are not the graph's labels.
    display_names: Option<Vec<String>>,
}

/// One arc's weight and data while the graph is assembled.
#[derive(Debug, Clone, PartialEq)]
struct ArcData {
    weight: f64,
    attributes: Vec<Option<f64>>,
    /// The input edge that gave it.
    edge: usize,
}

impl ArcData {
    fn same(&self, other: &ArcData) -> bool {
        self.weight == other.weight && self.attributes == other.attributes
    }
}

impl Graph {
    /// Parses and builds a spec string such as `chain15`; the graph is named by the
    /// (trimmed) spec.
    pub fn from_spec_str(spec: &str) -> Result<Graph, TopologyError> {
        let parsed = GraphSpec::parse(spec)?;
        Ok(parsed.build_named(spec.trim().to_owned()))
    }

    /// An undirected, unweighted graph on `n ≥ 1` nodes from 0-based edges.
    /// Out-of-range ids are an error; self-loops and repeated edges are dropped with
    /// a warning each. Messages use 1-based node ids, as users see them.
    pub fn from_edges(name: impl Into<String>, n: usize, edges: &[(usize, usize)]) -> Result<Graph, TopologyError> {
        let inputs = GraphInputs {
            name: name.into(),
            nodes: n,
            edges: edges.iter().map(|&(u, v)| EdgeInput::plain(u, v)).collect(),
            ..GraphInputs::default()
        };
        Graph::from_edge_inputs(inputs)
    }

    /// [`Graph::from_inputs`] for edges handed over by a program: a refused edge is
    /// named by its position in the list (`edge 3 of 7`), warnings by its nodes.
    pub fn from_edge_inputs(inputs: GraphInputs) -> Result<Graph, TopologyError> {
        let name = inputs.name.clone();
        let count = inputs.edges.len();
        let undirected: Vec<bool> = inputs.edges.iter().map(|e| e.undirected).collect();
        let ends: Vec<(usize, usize)> = inputs.edges.iter().map(|e| (e.source, e.target)).collect();
        let labels = inputs.labels.clone();
        let node = |i: usize| match &labels {
            Some(labels) => format!("`{}`", shown(&labels[i])),
            None => (i + 1).to_string(),
        };
        let warn = |dropped: &Dropped| {
            let (s, t) = ends[dropped.edge];
            if dropped.self_loop {
                format!("graph `{}`: self-loop on node {} dropped", shown(&name), node(s))
            } else if undirected[dropped.edge] {
                format!(
                    "graph `{}`: duplicate edge {}–{} dropped",
                    shown(&name),
                    node(s.min(t)),
                    node(s.max(t))
                )
            } else {
                format!(
                    "graph `{}`: duplicate arc {}→{} dropped",
                    shown(&name),
                    node(s),
                    node(t)
                )
            }
        };
        Graph::from_inputs(inputs, &warn).map_err(|problem| match problem {
            Ok(problem) => {
                let earlier = problem.earlier.map_or(String::new(), |e| {
                    format!(
                        " (edge {} of {count} gave it first, edge {} again)",
                        e + 1,
                        problem.edge + 1
                    )
                });
                TopologyError::Edges {
                    name: name.clone(),
                    reason: format!("{}{earlier}", problem.reason),
                }
            }
            Err(whole) => whole,
        })
    }

    /// Assembles a graph from what an input holds. Zero weights are no arc; NaN and
    /// ±∞ weights are refused. Self-loops are dropped, and so is an arc given again
    /// with the same weight and data, each with the warning `warn` words; an arc
    /// given again with other data is refused (netobs never sums parallel edges: a
    /// multigraph must be merged by its owner). Node attributes must have one value
    /// per node.
    ///
    /// `Err(Ok(problem))` names the refused edge; `Err(Err(e))` is about the whole graph.
    pub fn from_inputs(
        inputs: GraphInputs,
        warn: &dyn Fn(&Dropped) -> String,
    ) -> Result<Graph, Result<EdgeProblem, TopologyError>> {
        let GraphInputs {
            name,
            nodes: n,
            edges,
            edge_attributes,
            node_attributes,
            text_attributes,
            labels,
        } = inputs;
        let whole = |reason: String| {
            Err(TopologyError::Edges {
                name: name.clone(),
                reason,
            })
        };
        if n == 0 {
            return Err(whole("a graph needs at least 1 node".into()));
        }
        if n > MAX_NODES {
            return Err(whole(format!("{n} nodes, more than {MAX_NODES} (the limit)")));
        }
        if let Some((attribute, values)) = node_attributes.iter().find(|(_, v)| v.len() != n) {
            return Err(whole(format!(
                "node attribute `{}` has {} values for {n} nodes",
                shown(attribute),
                values.len()
            )));
        }
        if let Some((attribute, _)) = node_attributes
            .iter()
            .find(|(_, v)| v.iter().flatten().any(|x| !x.is_finite()))
        {
            return Err(whole(format!(
                "node attribute `{}` has a value that is not a finite number",
                shown(attribute)
            )));
        }
        if let Some(labels) = labels.as_ref().filter(|l| l.len() != n) {
            return Err(whole(format!("{} labels for {n} nodes", labels.len())));
        }
        let node = |i: usize| match &labels {
            Some(labels) => format!("`{}`", shown(&labels[i])),
            None => (i + 1).to_string(),
        };
        let problem =
            |edge: usize, earlier: Option<usize>, reason: String| Err(Ok(EdgeProblem { edge, earlier, reason }));
        let mut arcs: BTreeMap<(usize, usize), ArcData> = BTreeMap::new();
        let mut warnings = Vec::new();
        for (e, input) in edges.iter().enumerate() {
            let (s, t) = (input.source, input.target);
            if s.max(t) >= n {
                return problem(
                    e,
                    None,
                    format!(
                        "edge {}–{} names node {}, but the graph has only {n} nodes",
                        s.saturating_add(1),
                        t.saturating_add(1),
                        s.max(t).saturating_add(1)
                    ),
                );
            }
            let link = if input.undirected { "–" } else { "→" };
            let this = || format!("edge {}{link}{}", node(s), node(t));
            if !input.weight.is_finite() {
                return problem(
                    e,
                    None,
                    format!("{}: weight {} is not a finite number", this(), input.weight),
                );
            }
            if let Some((a, bad)) = input
                .attributes
                .iter()
                .enumerate()
                .find_map(|(a, v)| v.filter(|v| !v.is_finite()).map(|v| (a, v)))
            {
                let attribute = edge_attributes.get(a).map_or("?", String::as_str);
                return problem(
                    e,
                    None,
                    format!(
                        "{}: attribute `{}` = {bad} is not a finite number",
                        this(),
                        shown(attribute)
                    ),
                );
            }
            if input.attributes.len() > edge_attributes.len() {
                return problem(
                    e,
                    None,
                    format!(
                        "{}: {} attribute values for {} edge attributes",
                        this(),
                        input.attributes.len(),
                        edge_attributes.len()
                    ),
                );
            }
            if s == t {
                warnings.push(warn(&Dropped {
                    edge: e,
                    earlier: None,
                    self_loop: true,
                }));
                continue;
            }
            if input.weight == 0.0 {
                continue;
            }
            let mut attributes = input.attributes.clone();
            attributes.resize(edge_attributes.len(), None);
            let data = ArcData {
                weight: input.weight,
                attributes,
                edge: e,
            };
            let ends: &[(usize, usize)] = if input.undirected { &[(s, t), (t, s)] } else { &[(s, t)] };
            let mut earlier = None;
            let mut added = false;
            for &arc in ends {
                match arcs.get(&arc) {
                    Some(first) if first.same(&data) => earlier = Some(first.edge),
                    Some(first) => {
                        let differs = if first.weight == data.weight {
                            "other edge data".to_string()
                        } else {
                            format!("weight {} where it first had {}", data.weight, first.weight)
                        };
                        let by_direction =
                            input.undirected && edges[first.edge].undirected && edges[first.edge].source != s;
                        let hint = if by_direction {
                            "; weights that differ by direction make a directed graph (read it as directed)"
                        } else {
                            "; netobs does not sum parallel edges: merge them first"
                        };
                        return problem(
                            e,
                            Some(first.edge),
                            format!("{} is given again with {differs}{hint}", this()),
                        );
                    }
                    None => {
                        arcs.insert(arc, data.clone());
                        added = true;
                    }
                }
            }
            if !added {
                warnings.push(warn(&Dropped {
                    edge: e,
                    earlier,
                    self_loop: false,
                }));
            }
        }
        Ok(Graph::assemble(
            name,
            n,
            arcs,
            edge_attributes,
            node_attributes,
            text_attributes,
            labels,
            warnings,
        ))
    }

    /// An undirected unweighted graph from clean edges (`u < v < n`, no repeats).
    pub(crate) fn from_clean_edges(name: String, n: usize, edges: Vec<(usize, usize)>) -> Graph {
        Graph::from_clean_arcs(name, n, edges.iter().flat_map(|&(u, v)| [(u, v), (v, u)]))
    }

    /// An unweighted graph from clean arcs (`u ≠ v`, both below n, no repeats).
    pub(crate) fn from_clean_arcs(name: String, n: usize, arcs: impl IntoIterator<Item = (usize, usize)>) -> Graph {
        let data = |edge| ArcData {
            weight: 1.0,
            attributes: Vec::new(),
            edge,
        };
        let arcs = arcs.into_iter().enumerate().map(|(e, arc)| (arc, data(e))).collect();
        Graph::assemble(name, n, arcs, Vec::new(), Vec::new(), Vec::new(), None, Vec::new())
    }

    /// Builds the storage from clean arcs keyed by (source, target).
    fn assemble(
        name: String,
        n: usize,
        arcs: BTreeMap<(usize, usize), ArcData>,
        edge_attribute_names: Vec<String>,
        node_attributes: Vec<(String, AttributeValues)>,
        text_attributes: Vec<String>,
        labels: Option<Vec<String>>,
        warnings: Vec<String>,
    ) -> Graph {
        let paired = |&(s, t): &(usize, usize), data: &ArcData| arcs.get(&(t, s)).is_some_and(|o| o.same(data));
        // Inputs by target: paired sources ascending, then lone sources ascending.
        let mut by_target: Vec<(usize, bool, usize)> = arcs
            .iter()
            .map(|(&(s, t), data)| (t, !paired(&(s, t), data), s))
            .collect();
        by_target.sort_unstable();
        let mut in_offsets = vec![0; n + 1];
        let mut index = BTreeMap::new();
        let mut stored = Vec::with_capacity(by_target.len());
        let mut edge_values: Vec<AttributeValues> =
            vec![Vec::with_capacity(by_target.len()); edge_attribute_names.len()];
        for &(t, _, s) in &by_target {
            in_offsets[t + 1] += 1;
            let data = &arcs[&(s, t)];
            index.insert((s, t), stored.len());
            stored.push(Arc {
                source: s,
                target: t,
                weight: data.weight,
            });
            for (values, &value) in edge_values.iter_mut().zip(&data.attributes) {
                values.push(value);
            }
        }
        for i in 0..n {
            in_offsets[i + 1] += in_offsets[i];
        }
        let mut pairs = Vec::new();
        let mut lone: Vec<(usize, usize, bool, usize)> = Vec::new();
        for (&(s, t), data) in &arcs {
            if paired(&(s, t), data) {
                if t < s {
                    pairs.push(Pair {
                        a: t,
                        b: s,
                        weight: data.weight,
                        arc: index[&(s, t)],
                    });
                }
            } else {
                lone.push((s.min(t), s.max(t), t != s.min(t), index[&(s, t)]));
            }
        }
        pairs.sort_unstable_by_key(|p| (p.a, p.b));
        lone.sort_unstable();
        let mut edges: Vec<(usize, usize)> = arcs.keys().map(|&(s, t)| (s.min(t), s.max(t))).collect();
        edges.sort_unstable();
        edges.dedup();
        let (offsets, adjacency) = csr(n, edges.iter().flat_map(|&(u, v)| [(u, v), (v, u)]));
        let (out_offsets, out_adjacency) = csr(n, arcs.keys().copied());
        let mut petgraph = UnGraph::with_capacity(n, edges.len());
        for _ in 0..n {
            petgraph.add_node(());
        }
        for &(u, v) in &edges {
            petgraph.add_edge(NodeIndex::new(u), NodeIndex::new(v), ());
        }
        let mut node_attributes = node_attributes;
        node_attributes.sort_by(|a, b| a.0.cmp(&b.0));
        Graph {
            name,
            weighted: stored.iter().any(|a| a.weight != 1.0),
            arcs: stored,
            in_offsets,
            out_offsets,
            out_adjacency,
            pairs,
            lone_arcs: lone.into_iter().map(|l| l.3).collect(),
            edges,
            offsets,
            adjacency,
            edge_attributes: edge_attribute_names.into_iter().zip(edge_values).collect(),
            node_attributes,
            text_attributes,
            warnings,
            petgraph,
            labels,
            display_names: None,
        }
    }

    /// The same graph with node `i` labelled `labels[i]` (one label per node).
    pub fn with_labels(mut self, labels: Vec<String>) -> Graph {
        debug_assert_eq!(labels.len(), self.node_count());
        self.labels = Some(labels);
        self
    }

    /// The same graph with messages naming node `i` as `names[i]` (the caller's own
    /// labels, where they are not the graph's labels).
    pub fn with_display_names(mut self, names: Vec<String>) -> Graph {
        debug_assert_eq!(names.len(), self.node_count());
        self.display_names = Some(names);
        self
    }

    /// Node labels from a graph file, node 0 first; `None` when nodes are just 1..=n.
    pub fn labels(&self) -> Option<&[String]> {
        self.labels.as_deref()
    }

    /// How a user names node `i`: its label, else its 1-based number.
    pub fn node_name(&self, i: usize) -> String {
        match (&self.display_names, &self.labels) {
            (Some(names), _) | (None, Some(names)) => names[i].clone(),
            (None, None) => (i + 1).to_string(),
        }
    }

    /// The graph's name (spec string or edge-list name).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Number of nodes n.
    pub fn node_count(&self) -> usize {
        self.in_offsets.len() - 1
    }

    /// Number of arcs (an undirected edge is two).
    pub fn arc_count(&self) -> usize {
        self.arcs.len()
    }

    /// Number of edges of the undirected skeleton.
    pub fn edge_count(&self) -> usize {
        self.edges.len()
    }

    /// Every arc, grouped by target (see [`Graph::inputs`]).
    pub fn arcs(&self) -> &[Arc] {
        &self.arcs
    }

    /// The arcs into node `i` (the nodes it reads) in the workspace's summing
    /// order: paired sources ascending, then lone sources ascending.
    pub fn inputs(&self, i: usize) -> &[Arc] {
        &self.arcs[self.in_offsets[i]..self.in_offsets[i + 1]]
    }

    /// Index in [`Graph::arcs`] of the first input of node `i`.
    pub fn first_input(&self, i: usize) -> usize {
        self.in_offsets[i]
    }

    /// The nodes that read node `i` (targets of its arcs), ascending.
    pub fn readers(&self, i: usize) -> &[usize] {
        &self.out_adjacency[self.out_offsets[i]..self.out_offsets[i + 1]]
    }

    /// Opposite arcs with one weight and equal data, ordered by (a, b).
    pub fn pairs(&self) -> &[Pair] {
        &self.pairs
    }

    /// Arcs without an equal opposite, as indices into [`Graph::arcs`].
    pub fn lone_arcs(&self) -> &[usize] {
        &self.lone_arcs
    }

    /// Some arc has no opposite with the same weight and data.
    pub fn is_directed(&self) -> bool {
        !self.lone_arcs.is_empty()
    }

    /// Some arc has a weight other than 1.
    pub fn is_weighted(&self) -> bool {
        self.weighted
    }

    /// The undirected skeleton's edges, 0-based, each with `u < v`, sorted.
    pub fn edges(&self) -> &[(usize, usize)] {
        &self.edges
    }

    /// Sorted neighbours of node `i` in the undirected skeleton.
    pub fn neighbors(&self, i: usize) -> &[usize] {
        &self.adjacency[self.offsets[i]..self.offsets[i + 1]]
    }

    /// Degree of node `i` in the undirected skeleton.
    pub fn degree(&self, i: usize) -> usize {
        self.offsets[i + 1] - self.offsets[i]
    }

    /// Number of arcs into node `i`.
    pub fn in_degree(&self, i: usize) -> usize {
        self.in_offsets[i + 1] - self.in_offsets[i]
    }

    /// Number of arcs out of node `i`.
    pub fn out_degree(&self, i: usize) -> usize {
        self.out_offsets[i + 1] - self.out_offsets[i]
    }

    /// The numeric node attribute `name`, one value per node.
    pub fn node_attribute(&self, name: &str) -> Option<&[Option<f64>]> {
        self.node_attributes
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_slice())
    }

    /// Names of the numeric node attributes, sorted.
    pub fn node_attribute_names(&self) -> impl Iterator<Item = &str> {
        self.node_attributes.iter().map(|(n, _)| n.as_str())
    }

    /// The numeric edge attribute `name`, one value per arc (in [`Graph::arcs`] order).
    pub fn edge_attribute(&self, name: &str) -> Option<&[Option<f64>]> {
        self.edge_attributes
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_slice())
    }

    /// Names of the numeric edge attributes, in the input's order.
    pub fn edge_attribute_names(&self) -> impl Iterator<Item = &str> {
        self.edge_attributes.iter().map(|(n, _)| n.as_str())
    }

    /// Whether the input held attribute `name` as text rather than numbers.
    pub fn has_text_attribute(&self, name: &str) -> bool {
        self.text_attributes.iter().any(|n| n == name)
    }

    /// Warnings collected while building (dropped self-loops and repeated edges).
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// Number of connected components of the skeleton (isolated nodes count).
    pub fn components(&self) -> usize {
        petgraph::algo::connected_components(&self.petgraph)
    }

    /// Whether the skeleton has a single component.
    pub fn is_connected(&self) -> bool {
        self.components() == 1
    }

    /// The undirected skeleton as a petgraph `UnGraph`, node `i` at `NodeIndex::new(i)`.
    pub fn petgraph(&self) -> &UnGraph<(), ()> {
        &self.petgraph
    }

    /// Edge-list text (1-based, after a `#` header) that [`Graph::from_edge_list`]
    /// reads back to the same graph: `u v` per undirected edge, with a weight column
    /// when the graph is weighted; a directed graph lists every arc `source target`
    /// (read it with `directed`). Edge attributes are not written. Isolated nodes
    /// above the largest id in an edge are not represented.
    pub fn to_edge_list(&self) -> String {
        let kind = if self.is_directed() { "arcs" } else { "edges" };
        let count = if self.is_directed() {
            self.arc_count()
        } else {
            self.edge_count()
        };
        let mut out = format!(
            "# {}: {} nodes, {count} {kind}, 1-based node ids{}\n",
            self.name.replace(['\r', '\n'], " "),
            self.node_count(),
            if self.is_directed() {
                ", source target (directed)"
            } else {
                ""
            }
        );
        let mut line = |u: usize, v: usize, w: f64| {
            if self.weighted {
                writeln!(out, "{} {} {w:?}", u + 1, v + 1)
            } else {
                writeln!(out, "{} {}", u + 1, v + 1)
            }
            .expect("writing to a String cannot fail");
        };
        if self.is_directed() {
            let mut arcs: Vec<&Arc> = self.arcs.iter().collect();
            arcs.sort_by_key(|a| (a.source, a.target));
            for a in arcs {
                line(a.source, a.target, a.weight);
            }
        } else {
            for p in &self.pairs {
                line(p.a, p.b, p.weight);
            }
        }
        out
    }
}

/// Compressed sparse rows of `(row, column)` entries, columns ascending per row.
fn csr(n: usize, entries: impl Iterator<Item = (usize, usize)>) -> (Vec<usize>, Vec<usize>) {
    let mut entries: Vec<(usize, usize)> = entries.collect();
    entries.sort_unstable();
    let mut offsets = vec![0; n + 1];
    for &(r, _) in &entries {
        offsets[r + 1] += 1;
    }
    for i in 0..n {
        offsets[i + 1] += offsets[i];
    }
    (offsets, entries.into_iter().map(|(_, c)| c).collect())
}
