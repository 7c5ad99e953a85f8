//! The [`Graph`] type: construction from specs, edges and edge-list text.

use std::collections::HashMap;
use std::collections::HashSet;
use std::collections::hash_map::Entry;
use std::fmt::Write as _;

use petgraph::graph::{NodeIndex, UnGraph};

use crate::{GraphSpec, MAX_NODES, TopologyError, shown};

/// An undirected, unweighted simple graph on nodes `0..n` (user ids `1..=n`).
///
/// Edges are kept sorted with `u < v`; neighbour lists are precomputed in CSR form.
#[derive(Debug, Clone)]
pub struct Graph {
    name: String,
    edges: Vec<(usize, usize)>,
    /// Neighbours of `i` are `adjacency[offsets[i]..offsets[i + 1]]`.
    offsets: Vec<usize>,
    adjacency: Vec<usize>,
    warnings: Vec<String>,
    petgraph: UnGraph<(), ()>,
    /// Node labels from a graph file (node `i` is `labels[i]`); `None`: nodes are 1..=n.
    labels: Option<Vec<String>>,
}

impl Graph {
    /// Parses and builds a spec string such as `chain15`; the graph is named by the
    /// (trimmed) spec.
    pub fn from_spec_str(spec: &str) -> Result<Graph, TopologyError> {
        let parsed = GraphSpec::parse(spec)?;
        Ok(parsed.build_named(spec.trim().to_owned()))
    }

    /// A graph on `n ≥ 1` nodes from 0-based edges. Out-of-range ids are an error;
    /// self-loops and repeated edges are dropped with a warning each. Messages use
    /// 1-based node ids, as users see them.
    pub fn from_edges(name: impl Into<String>, n: usize, edges: &[(usize, usize)]) -> Result<Graph, TopologyError> {
        let name = name.into();
        let fail = |reason: String| TopologyError::Edges {
            name: name.clone(),
            reason,
        };
        if n == 0 {
            return Err(fail("a graph needs at least 1 node".into()));
        }
        if n > MAX_NODES {
            return Err(fail(format!("{n} nodes, more than {MAX_NODES} (the limit)")));
        }
        let mut seen = HashSet::new();
        let mut kept = Vec::with_capacity(edges.len());
        let mut warnings = Vec::new();
        for &(a, b) in edges {
            if a.max(b) >= n {
                return Err(fail(format!(
                    "edge {}–{} names node {}, but the graph has only {n} nodes",
                    a.saturating_add(1),
                    b.saturating_add(1),
                    a.max(b).saturating_add(1)
                )));
            }
            let edge = (a.min(b), a.max(b));
            if a == b {
                warnings.push(format!("graph `{}`: self-loop on node {} dropped", shown(&name), a + 1));
            } else if !seen.insert(edge) {
                warnings.push(format!(
                    "graph `{}`: duplicate edge {}–{} dropped",
                    shown(&name),
                    edge.0 + 1,
                    edge.1 + 1
                ));
            } else {
                kept.push(edge);
            }
        }
        Ok(Graph::assemble(name, n, kept, warnings))
    }

    /// A graph from edge-list text: one `u v` pair of 1-based node ids per line,
    /// whitespace-separated; `#` starts a comment (whole line or trailing); blank lines
    /// are ignored. n is the largest id, so ids that appear nowhere are isolated
    /// nodes. Self-loops and repeated edges are dropped with a warning each
    /// ([`Graph::warnings`]). Errors name the line and what is wrong; text without any
    /// edge, or with self-loops only, is an error too.
    pub fn from_edge_list(name: impl Into<String>, text: &str) -> Result<Graph, TopologyError> {
        let name = name.into();
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let mut first_line = HashMap::new();
        let mut edges = Vec::new();
        let mut warnings = Vec::new();
        let mut n = 0;
        for (index, raw) in text.lines().enumerate() {
            let line = index + 1;
            let content = raw.split_once('#').map_or(raw, |(before, _)| before).trim();
            if content.is_empty() {
                continue;
            }
            let (u, v) = parse_pair(content).map_err(|reason| TopologyError::EdgeListLine {
                name: name.clone(),
                line,
                reason,
            })?;
            n = n.max(u).max(v);
            if u == v {
                warnings.push(format!(
                    "edge list `{}` line {line}: self-loop `{}` dropped",
                    shown(&name),
                    shown(content)
                ));
                continue;
            }
            let edge = (u.min(v) - 1, u.max(v) - 1);
            match first_line.entry(edge) {
                Entry::Occupied(first) => warnings.push(format!(
                    "edge list `{}` line {line}: duplicate edge `{}` (first on line {}) dropped",
                    shown(&name),
                    shown(content),
                    first.get()
                )),
                Entry::Vacant(slot) => {
                    slot.insert(line);
                    edges.push(edge);
                }
            }
        }
        if n == 0 {
            return Err(TopologyError::EdgeList {
                name,
                reason: "no edges (the text is empty or holds only comments and blank lines)".into(),
            });
        }
        if edges.is_empty() {
            return Err(TopologyError::EdgeList {
                name,
                reason: "no edges left: every edge is a self-loop".into(),
            });
        }
        Ok(Graph::assemble(name, n, edges, warnings))
    }

    /// Builds the storage from clean edges (`u < v < n`, no repeats, any order).
    pub(crate) fn assemble(name: String, n: usize, mut edges: Vec<(usize, usize)>, warnings: Vec<String>) -> Graph {
        edges.sort_unstable();
        let mut offsets = vec![0; n + 1];
        for &(u, v) in &edges {
            offsets[u + 1] += 1;
            offsets[v + 1] += 1;
        }
        for i in 0..n {
            offsets[i + 1] += offsets[i];
        }
        // With edges sorted, node x first receives its smaller neighbours (from edges
        // (u, x), in order of u) and then its larger ones (from (x, v), in order of v),
        // so every neighbour list comes out sorted.
        let mut fill = offsets[..n].to_vec();
        let mut adjacency = vec![0; 2 * edges.len()];
        for &(u, v) in &edges {
            adjacency[fill[u]] = v;
            fill[u] += 1;
            adjacency[fill[v]] = u;
            fill[v] += 1;
        }
        let mut petgraph = UnGraph::with_capacity(n, edges.len());
        for _ in 0..n {
            petgraph.add_node(());
        }
        for &(u, v) in &edges {
            petgraph.add_edge(NodeIndex::new(u), NodeIndex::new(v), ());
        }
        Graph {
            name,
            edges,
            offsets,
            adjacency,
            warnings,
            petgraph,
            labels: None,
        }
    }

    /// The same graph with node `i` labelled `labels[i]` (one label per node).
    pub fn with_labels(mut self, labels: Vec<String>) -> Graph {
        debug_assert_eq!(labels.len(), self.node_count());
        self.labels = Some(labels);
        self
    }

    /// Node labels from a graph file, node 0 first; `None` when nodes are just 1..=n.
    pub fn labels(&self) -> Option<&[String]> {
        self.labels.as_deref()
    }

    /// How a user names node `i`: its label, else its 1-based number.
    pub fn node_name(&self, i: usize) -> String {
        match &self.labels {
            Some(labels) => labels[i].clone(),
            None => (i + 1).to_string(),
        }
    }

    /// The graph's name (spec string or edge-list name).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Number of nodes n.
    pub fn node_count(&self) -> usize {
        self.offsets.len() - 1
    }

    /// Number of edges.
    pub fn edge_count(&self) -> usize {
        self.edges.len()
    }

    /// All edges, 0-based, each with `u < v`, sorted.
    pub fn edges(&self) -> &[(usize, usize)] {
        &self.edges
    }

    /// Sorted neighbours of node `i`. Panics if `i >= node_count()`.
    pub fn neighbors(&self, i: usize) -> &[usize] {
        &self.adjacency[self.offsets[i]..self.offsets[i + 1]]
    }

    /// Degree of node `i`. Panics if `i >= node_count()`.
    pub fn degree(&self, i: usize) -> usize {
        self.offsets[i + 1] - self.offsets[i]
    }

    /// Warnings collected while building (dropped self-loops and repeated edges).
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// Number of connected components (isolated nodes count as components).
    pub fn components(&self) -> usize {
        petgraph::algo::connected_components(&self.petgraph)
    }

    /// Whether the graph has a single component.
    pub fn is_connected(&self) -> bool {
        self.components() == 1
    }

    /// The same graph as a petgraph `UnGraph`, node `i` at `NodeIndex::new(i)`.
    pub fn petgraph(&self) -> &UnGraph<(), ()> {
        &self.petgraph
    }

    /// Edge-list text (1-based, one `u v` per line after a `#` header) that
    /// [`Graph::from_edge_list`] reads back to the same edges. Isolated nodes above the
    /// largest id in an edge are not represented.
    pub fn to_edge_list(&self) -> String {
        let mut out = format!(
            "# {}: {} nodes, {} edges, 1-based node ids\n",
            self.name.replace(['\r', '\n'], " "),
            self.node_count(),
            self.edge_count()
        );
        for &(u, v) in &self.edges {
            writeln!(out, "{} {}", u + 1, v + 1).expect("writing to a String cannot fail");
        }
        out
    }
}

/// Reads the two 1-based ids of a non-empty, comment-free edge-list line.
fn parse_pair(content: &str) -> Result<(usize, usize), String> {
    let fields: Vec<&str> = content.split_whitespace().collect();
    let content = shown(content);
    let [u, v] = fields[..] else {
        return Err(format!(
            "`{content}` is not a pair of node ids (expected 2 fields `u v`, found {})",
            fields.len()
        ));
    };
    let id = |token: &str| -> Result<usize, String> {
        if !token.bytes().all(|b| b.is_ascii_digit()) {
            return Err(format!(
                "`{content}` is not a pair of node ids (`{}` is not a positive integer)",
                shown(token)
            ));
        }
        match token.parse::<usize>() {
            Ok(0) => Err("node id 0 (ids are 1-based)".into()),
            Ok(id) if id <= MAX_NODES => Ok(id),
            _ => Err(format!("node id {token} exceeds the limit of {MAX_NODES} nodes")),
        }
    };
    Ok((id(u)?, id(v)?))
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::*;

    fn list_err(text: &str) -> String {
        Graph::from_edge_list("g.txt", text).unwrap_err().to_string()
    }

    #[test]
    fn edge_list_reads_comments_blanks_and_one_based_ids() {
        let text = "\u{feff}# a triangle and a tail\n\n1 2\n2\t3   # trailing\n  3 1\n\n4 3#x\n# end\n";
        let g = Graph::from_edge_list("g.txt", text).unwrap();
        assert_eq!(g.name(), "g.txt");
        assert_eq!(g.node_count(), 4);
        assert_eq!(g.edges(), [(0, 1), (0, 2), (1, 2), (2, 3)]);
        assert_eq!(g.neighbors(2), [0, 1, 3]);
        assert_eq!(g.degree(3), 1);
        assert!(g.warnings().is_empty());
        assert!(g.is_connected());
        assert_eq!(g.petgraph().node_count(), 4);
        assert_eq!(g.petgraph().edge_count(), 4);
    }

    #[test]
    fn edge_list_warns_about_self_loops_and_duplicates() {
        let g = Graph::from_edge_list("g.txt", "1 2\r\n3 3\r\n2 1\r\n2 3\r\n1 2\r\n").unwrap();
        assert_eq!(g.edges(), [(0, 1), (1, 2)]);
        assert_eq!(
            g.warnings(),
            [
                "edge list `g.txt` line 2: self-loop `3 3` dropped",
                "edge list `g.txt` line 3: duplicate edge `2 1` (first on line 1) dropped",
                "edge list `g.txt` line 5: duplicate edge `1 2` (first on line 1) dropped",
            ]
        );
        // A node mentioned only in a self-loop still exists, isolated.
        let g = Graph::from_edge_list("h", "1 2\n5 5\n").unwrap();
        assert_eq!((g.node_count(), g.edge_count(), g.components()), (5, 1, 4));
    }

    #[test]
    fn edge_list_errors_name_the_line_and_the_problem() {
        let cases = [
            (
                "1 2\na b\n",
                "edge list `g.txt` line 2: `a b` is not a pair of node ids",
            ),
            (
                "1 2\n2 x\n",
                "line 2: `2 x` is not a pair of node ids (`x` is not a positive integer)",
            ),
            ("1 2\n\n# c\n3 -1\n", "line 4: `3 -1` is not a pair of node ids"),
            ("1 2\n2 3.0\n", "line 2: `2 3.0` is not a pair"),
            (
                "1 2 3\n",
                "line 1: `1 2 3` is not a pair of node ids (expected 2 fields `u v`, found 3)",
            ),
            (
                "1 2\n7  # one id\n",
                "line 2: `7` is not a pair of node ids (expected 2 fields `u v`, found 1)",
            ),
            ("1,2\n", "line 1: `1,2` is not a pair"),
            (
                "1 2\n2 3\n0 1\n",
                "edge list `g.txt` line 3: node id 0 (ids are 1-based)",
            ),
            ("1 0\n", "line 1: node id 0 (ids are 1-based)"),
            (
                "1 2000000\n",
                "line 1: node id 2000000 exceeds the limit of 1000000 nodes",
            ),
            (
                "1 99999999999999999999999\n",
                "line 1: node id 99999999999999999999999 exceeds",
            ),
            ("", "edge list `g.txt`: no edges (the text is empty"),
            (
                "\n  \n# only a comment\n",
                "edge list `g.txt`: no edges (the text is empty",
            ),
            (
                "1 1\n2 2 # loop\n",
                "edge list `g.txt`: no edges left: every edge is a self-loop",
            ),
        ];
        for (text, expected) in cases {
            let msg = list_err(text);
            assert!(msg.contains(expected), "{text:?}: got {msg:?}");
            assert!(!msg.contains('\n'), "{text:?}: {msg:?}");
        }
    }

    #[test]
    fn messages_stay_one_line_whatever_the_text_or_name() {
        // A lone CR or a Unicode line separator inside a line, a newline in the name.
        assert_eq!(
            list_err("1 2\n1\r2 x\n"),
            "edge list `g.txt` line 2: `1\\r2 x` is not a pair of node ids (expected 2 fields `u v`, found 3)"
        );
        assert_eq!(
            list_err("a\u{2028}b\n"),
            "edge list `g.txt` line 1: `a\\u{2028}b` is not a pair of node ids (`a` is not a positive integer)"
        );
        let err = Graph::from_edge_list("two\nlines.txt", "").unwrap_err().to_string();
        assert!(err.starts_with("edge list `two\\nlines.txt`: no edges"), "{err}");
        let g = Graph::from_edge_list("n\n", "1 2\n2 2\x0b\n").unwrap();
        assert_eq!(g.warnings(), ["edge list `n\\n` line 2: self-loop `2 2` dropped"]);
        let g = Graph::from_edges("a\rb", 2, &[(0, 1), (1, 1)]).unwrap();
        assert_eq!(g.warnings(), ["graph `a\\rb`: self-loop on node 2 dropped"]);
    }

    #[test]
    fn from_edges_checks_range_and_cleans_edges() {
        let g = Graph::from_edges("e", 4, &[(2, 1), (0, 1), (1, 2), (3, 3), (1, 0)]).unwrap();
        assert_eq!(g.edges(), [(0, 1), (1, 2)]);
        assert_eq!(g.node_count(), 4);
        assert_eq!(g.components(), 2);
        assert_eq!(
            g.warnings(),
            [
                "graph `e`: duplicate edge 2–3 dropped",
                "graph `e`: self-loop on node 4 dropped",
                "graph `e`: duplicate edge 1–2 dropped",
            ]
        );
        let err = Graph::from_edges("e", 3, &[(0, 1), (1, 3)]).unwrap_err();
        assert_eq!(
            err.to_string(),
            "graph `e`: edge 2–4 names node 4, but the graph has only 3 nodes"
        );
        let err = Graph::from_edges("e", 0, &[]).unwrap_err();
        assert_eq!(err.to_string(), "graph `e`: a graph needs at least 1 node");
        assert!(Graph::from_edges("e", MAX_NODES + 1, &[]).is_err());
        let lone = Graph::from_edges("lone", 1, &[]).unwrap();
        assert_eq!((lone.node_count(), lone.edge_count()), (1, 0));
        assert!(lone.is_connected());
    }

    #[test]
    fn two_components_are_reported() {
        let g = Graph::from_edge_list("two.txt", "1 2\n2 3\n4 5\n").unwrap();
        assert_eq!(g.components(), 2);
        assert!(!g.is_connected());
    }

    #[test]
    fn edge_list_header_and_format() {
        let g = Graph::from_spec_str("chain3").unwrap();
        assert_eq!(
            g.to_edge_list(),
            "# chain3: 3 nodes, 2 edges, 1-based node ids\n1 2\n2 3\n"
        );
        let odd = Graph::from_edges("two\nlines", 2, &[(0, 1)]).unwrap();
        assert_eq!(odd.to_edge_list().lines().count(), 2);
    }

    proptest! {
        #[test]
        fn edge_list_round_trips(
            n in 2_usize..40,
            raw in proptest::collection::vec((0_usize..40, 0_usize..40), 1..120),
        ) {
            let mut edges: Vec<(usize, usize)> =
                raw.iter().map(|&(a, b)| (a % n, b % n)).collect();
            // Ensure at least one real edge so the list is readable.
            edges.push((0, n - 1));
            let g = Graph::from_edges("p", n, &edges).unwrap();

            // Invariants of the storage.
            let mut expected: Vec<_> = edges
                .iter()
                .filter(|(a, b)| a != b)
                .map(|&(a, b)| (a.min(b), a.max(b)))
                .collect();
            expected.sort_unstable();
            expected.dedup();
            prop_assert_eq!(g.edges(), &expected[..]);
            prop_assert_eq!(
                g.warnings().len(),
                edges.len() - expected.len()
            );
            let degree_sum: usize = (0..n).map(|i| g.degree(i)).sum();
            prop_assert_eq!(degree_sum, 2 * g.edge_count());
            for i in 0..n {
                let nb = g.neighbors(i);
                prop_assert!(nb.windows(2).all(|w| w[0] < w[1]));
                for &j in nb {
                    prop_assert!(g.neighbors(j).contains(&i));
                }
            }

            let back = Graph::from_edge_list("p", &g.to_edge_list()).unwrap();
            prop_assert_eq!(back.edges(), g.edges());
            prop_assert_eq!(back.node_count(), n);
            prop_assert!(back.warnings().is_empty());
        }
    }
}
