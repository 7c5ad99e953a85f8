//! Graph files from networkx and Gephi: GraphML (on roxmltree), GML and
//! networkx node-link JSON (on serde_json). Node ids become the graph's labels,
//! in file order; every edge must have weight 1 (the models couple each edge
//! with weight 1), directed graphs are refused, self-loops and repeated edges
//! are dropped with a warning as in an edge list.

use std::collections::HashMap;

use crate::{Graph, TopologyError, shown};

/// The format of a graph file, by its extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GraphFormat {
    /// `u v` per line, 1-based (any extension not below).
    EdgeList,
    /// `.graphml` (or `.xml`).
    GraphMl,
    /// `.gml`.
    Gml,
    /// `.json`: networkx `node_link_data`.
    NodeLink,
}

impl GraphFormat {
    /// The format a file name's extension names.
    pub fn of_name(name: &str) -> GraphFormat {
        let lower = name.to_ascii_lowercase();
        if lower.ends_with(".graphml") || lower.ends_with(".xml") {
            GraphFormat::GraphMl
        } else if lower.ends_with(".gml") {
            GraphFormat::Gml
        } else if lower.ends_with(".json") {
            GraphFormat::NodeLink
        } else {
            GraphFormat::EdgeList
        }
    }
}

impl Graph {
    /// A graph from the text of a file named `name`, in the format its extension names.
    pub fn from_file_text(name: impl Into<String>, text: &str) -> Result<Graph, TopologyError> {
        let name = name.into();
        match GraphFormat::of_name(&name) {
            GraphFormat::EdgeList => Graph::from_edge_list(name, text),
            GraphFormat::GraphMl => from_graphml(name, text),
            GraphFormat::Gml => from_gml(name, text),
            GraphFormat::NodeLink => from_node_link(name, text),
        }
    }
}

/// Nodes by label, in the order first declared, and edges between them.
struct Labelled {
    name: String,
    labels: Vec<String>,
    index: HashMap<String, usize>,
    edges: Vec<(usize, usize)>,
}

impl Labelled {
    fn new(name: String) -> Self {
        Labelled {
            name,
            labels: Vec::new(),
            index: HashMap::new(),
            edges: Vec::new(),
        }
    }

    /// Declares a node; a repeated id is an error.
    fn node(&mut self, label: String) -> Result<(), String> {
        if self.index.contains_key(&label) {
            return Err(format!("node `{}` is declared twice", shown(&label)));
        }
        self.index.insert(label.clone(), self.labels.len());
        self.labels.push(label);
        Ok(())
    }

    fn edge(&mut self, source: &str, target: &str) -> Result<(), String> {
        let find = |label: &str| {
            self.index
                .get(label)
                .copied()
                .ok_or_else(|| format!("edge names node `{}`, which is not declared", shown(label)))
        };
        let edge = (find(source)?, find(target)?);
        self.edges.push(edge);
        Ok(())
    }

    fn graph(self) -> Result<Graph, TopologyError> {
        if self.labels.is_empty() {
            return Err(TopologyError::Edges {
                name: self.name,
                reason: "no nodes".into(),
            });
        }
        let graph = Graph::from_edges(self.name, self.labels.len(), &self.edges)?;
        Ok(graph.with_labels(self.labels))
    }
}

/// An edge weight other than 1 is refused.
fn check_weight(value: &str) -> Result<(), String> {
    match value.trim().parse::<f64>() {
        Ok(1.0) => Ok(()),
        _ => Err(format!(
            "edge weight `{}`: netobs models unweighted coupling (every edge has weight 1), so weighted graphs are \
             refused",
            shown(value.trim())
        )),
    }
}

fn file_error(name: &str, line: usize, column: usize, reason: String) -> TopologyError {
    TopologyError::GraphFile {
        name: name.to_string(),
        line,
        column,
        reason,
    }
}

fn from_graphml(name: String, text: &str) -> Result<Graph, TopologyError> {
    let doc = roxmltree::Document::parse(text).map_err(|e| {
        let pos = e.pos();
        file_error(&name, pos.row as usize, pos.col as usize, format!("not GraphML: {e}"))
    })?;
    let at = |node: roxmltree::Node<'_, '_>, reason: String| {
        let pos = doc.text_pos_at(node.range().start);
        file_error(&name, pos.row as usize, pos.col as usize, reason)
    };
    let root = doc.root_element();
    if root.tag_name().name() != "graphml" {
        return Err(at(
            root,
            format!("the root element is <{}>, not <graphml>", root.tag_name().name()),
        ));
    }
    let weight_keys: Vec<&str> = root
        .children()
        .filter(|n| n.has_tag_name("key") && n.attribute("attr.name") == Some("weight"))
        .filter_map(|n| n.attribute("id"))
        .collect();
    let mut graphs = root.children().filter(|n| n.has_tag_name("graph"));
    let graph = graphs.next().ok_or_else(|| at(root, "no <graph> element".into()))?;
    if let Some(second) = graphs.next() {
        return Err(at(
            second,
            "more than one <graph>; netobs reads one graph per file".into(),
        ));
    }
    let directed_default = graph.attribute("edgedefault") == Some("directed");
    let mut labelled = Labelled::new(name.clone());
    for child in graph.children().filter(roxmltree::Node::is_element) {
        match child.tag_name().name() {
            "node" => {
                let id = child
                    .attribute("id")
                    .ok_or_else(|| at(child, "<node> without an id".into()))?;
                if child.children().any(|n| n.has_tag_name("graph")) {
                    return Err(at(child, "nested graphs are not supported".into()));
                }
                labelled.node(id.to_string()).map_err(|r| at(child, r))?;
            }
            "edge" => {
                let directed = match child.attribute("directed") {
                    Some(d) => d == "true",
                    None => directed_default,
                };
                if directed {
                    return Err(at(
                        child,
                        "a directed edge; netobs couples nodes symmetrically (write the graph undirected)".into(),
                    ));
                }
                let (Some(source), Some(target)) = (child.attribute("source"), child.attribute("target")) else {
                    return Err(at(child, "<edge> without source and target".into()));
                };
                for data in child.children().filter(|n| n.has_tag_name("data")) {
                    if data.attribute("key").is_some_and(|k| weight_keys.contains(&k)) {
                        check_weight(data.text().unwrap_or("")).map_err(|r| at(data, r))?;
                    }
                }
                labelled.edge(source, target).map_err(|r| at(child, r))?;
            }
            "hyperedge" => return Err(at(child, "hyperedges are not supported".into())),
            _ => {}
        }
    }
    labelled.graph()
}

/// A list's scalar `key value` fields and the index of its `]`; or where and why it is malformed.
type ListFields = Result<(Vec<(String, String)>, usize), (usize, String)>;

/// One GML token with its position.
#[derive(Debug, Clone, PartialEq)]
enum Token {
    Key(String),
    Number(String),
    Text(String),
    Open,
    Close,
}

fn gml_tokens(name: &str, text: &str) -> Result<Vec<(Token, usize, usize)>, TopologyError> {
    let mut tokens = Vec::new();
    let mut chars = text.char_indices().peekable();
    let (mut line, mut line_start) = (1, 0);
    while let Some(&(i, c)) = chars.peek() {
        let column = text[line_start..i].chars().count() + 1;
        match c {
            '\n' => {
                chars.next();
                line += 1;
                line_start = i + 1;
            }
            c if c.is_whitespace() => {
                chars.next();
            }
            '#' => {
                while chars.peek().is_some_and(|&(_, c)| c != '\n') {
                    chars.next();
                }
            }
            '[' | ']' => {
                chars.next();
                tokens.push((if c == '[' { Token::Open } else { Token::Close }, line, column));
            }
            '"' => {
                chars.next();
                let mut value = String::new();
                loop {
                    match chars.next() {
                        Some((_, '"')) => break,
                        Some((j, '\n')) => {
                            value.push('\n');
                            line += 1;
                            line_start = j + 1;
                        }
                        Some((_, c)) => value.push(c),
                        None => return Err(file_error(name, line, column, "a string is not closed".into())),
                    }
                }
                tokens.push((
                    Token::Text(value.replace("&quot;", "\"").replace("&amp;", "&")),
                    line,
                    column,
                ));
            }
            c if c.is_ascii_alphabetic() || c == '_' => {
                let mut key = String::new();
                while let Some(&(_, c)) = chars.peek().filter(|(_, c)| c.is_ascii_alphanumeric() || *c == '_') {
                    key.push(c);
                    chars.next();
                }
                tokens.push((Token::Key(key), line, column));
            }
            c if c.is_ascii_digit() || c == '-' || c == '+' || c == '.' => {
                let mut number = String::new();
                while let Some(&(_, c)) = chars
                    .peek()
                    .filter(|(_, c)| c.is_ascii_alphanumeric() || matches!(c, '-' | '+' | '.'))
                {
                    number.push(c);
                    chars.next();
                }
                tokens.push((Token::Number(number), line, column));
            }
            other => {
                return Err(file_error(
                    name,
                    line,
                    column,
                    format!("unexpected `{}`", shown(&other.to_string())),
                ));
            }
        }
    }
    Ok(tokens)
}

fn from_gml(name: String, text: &str) -> Result<Graph, TopologyError> {
    let tokens = gml_tokens(&name, text)?;
    let fail = |at: usize, reason: String| {
        let (line, column) = tokens.get(at).map_or((1, 1), |t| (t.1, t.2));
        file_error(&name, line, column, reason)
    };
    // graph [ (key value)* ]
    let start = tokens
        .iter()
        .position(|t| t.0 == Token::Key("graph".into()))
        .ok_or_else(|| fail(0, "no `graph [ … ]` list".into()))?;
    if tokens.get(start + 1).map(|t| &t.0) != Some(&Token::Open) {
        return Err(fail(start, "`graph` is not followed by `[`".into()));
    }
    let mut labelled = Labelled::new(name.clone());
    let mut node_labels: HashMap<String, String> = HashMap::new();
    let mut pending_edges: Vec<(String, String, usize)> = Vec::new();
    let mut at = start + 2;
    loop {
        let Some((token, _, _)) = tokens.get(at) else {
            return Err(fail(at.saturating_sub(1), "the graph list is not closed by `]`".into()));
        };
        match token {
            Token::Close => break,
            Token::Key(key) => {
                let value_at = at + 1;
                match (key.as_str(), tokens.get(value_at).map(|t| &t.0)) {
                    ("node" | "edge", Some(Token::Open)) => {
                        let (fields, end) = gml_list(&tokens, value_at + 1).map_err(|(i, r)| fail(i, r))?;
                        let get = |k: &str| fields.iter().find(|f| f.0 == k).map(|f| f.1.clone());
                        if key == "node" {
                            let id = get("id").ok_or_else(|| fail(at, "a node without an id".into()))?;
                            let label = get("label").unwrap_or_else(|| id.clone());
                            labelled.node(label.clone()).map_err(|r| fail(at, r))?;
                            node_labels.insert(id, label);
                        } else {
                            let (Some(source), Some(target)) = (get("source"), get("target")) else {
                                return Err(fail(at, "an edge without source and target".into()));
                            };
                            if let Some(weight) = get("weight") {
                                check_weight(&weight).map_err(|r| fail(at, r))?;
                            }
                            pending_edges.push((source, target, at));
                        }
                        at = end + 1;
                    }
                    ("directed", Some(Token::Number(v))) if v != "0" => {
                        return Err(fail(
                            at,
                            "a directed graph; netobs couples nodes symmetrically (write it undirected)".into(),
                        ));
                    }
                    (_, Some(Token::Open)) => {
                        let (_, end) = gml_list(&tokens, value_at + 1).map_err(|(i, r)| fail(i, r))?;
                        at = end + 1;
                    }
                    (_, Some(Token::Number(_) | Token::Text(_))) => at = value_at + 1,
                    _ => return Err(fail(at, format!("`{}` has no value", shown(key)))),
                }
            }
            _ => return Err(fail(at, "expected a key".into())),
        }
    }
    for (source, target, at) in pending_edges {
        let label = |id: &str| {
            node_labels
                .get(id)
                .cloned()
                .ok_or_else(|| fail(at, format!("edge names node `{}`, which is not declared", shown(id))))
        };
        let (s, t) = (label(&source)?, label(&target)?);
        labelled.edge(&s, &t).map_err(|r| fail(at, r))?;
    }
    labelled.graph()
}

/// The scalar `key value` fields of a list starting at `at` (just after `[`), and
/// the index of its `]`; nested lists are skipped.
fn gml_list(tokens: &[(Token, usize, usize)], mut at: usize) -> ListFields {
    let mut fields = Vec::new();
    loop {
        match tokens.get(at).map(|t| &t.0) {
            None => return Err((at.saturating_sub(1), "a list is not closed by `]`".into())),
            Some(Token::Close) => return Ok((fields, at)),
            Some(Token::Key(key)) => match tokens.get(at + 1).map(|t| &t.0) {
                Some(Token::Number(v) | Token::Text(v)) => {
                    fields.push((key.clone(), v.clone()));
                    at += 2;
                }
                Some(Token::Open) => at = gml_list(tokens, at + 2)?.1 + 1,
                _ => return Err((at, format!("`{}` has no value", shown(key)))),
            },
            Some(_) => return Err((at, "expected a key".into())),
        }
    }
}

fn from_node_link(name: String, text: &str) -> Result<Graph, TopologyError> {
    use serde_json::Value;
    let value: Value = serde_json::from_str(text).map_err(|e| {
        let what = e.to_string();
        let what = what.split(" at line ").next().unwrap_or_default();
        file_error(&name, e.line(), e.column().max(1), format!("not JSON: {what}"))
    })?;
    let whole = |reason: String| TopologyError::Edges {
        name: name.clone(),
        reason,
    };
    if value.get("directed").and_then(Value::as_bool) == Some(true) {
        return Err(whole(
            "a directed graph (\"directed\": true); netobs couples nodes symmetrically".into(),
        ));
    }
    let id = |v: &Value| match v {
        Value::String(s) => s.clone(),
        other => other.to_string(),
    };
    let nodes = value
        .get("nodes")
        .and_then(Value::as_array)
        .ok_or_else(|| whole("no \"nodes\" list: not networkx node-link JSON".into()))?;
    let mut labelled = Labelled::new(name.clone());
    for (i, node) in nodes.iter().enumerate() {
        let label = node
            .get("id")
            .map(id)
            .ok_or_else(|| whole(format!("nodes[{i}] has no \"id\"")))?;
        labelled.node(label).map_err(|r| whole(format!("nodes[{i}]: {r}")))?;
    }
    let links = value
        .get("links")
        .or_else(|| value.get("edges"))
        .and_then(Value::as_array)
        .ok_or_else(|| whole("no \"links\" (or \"edges\") list: not networkx node-link JSON".into()))?;
    for (i, link) in links.iter().enumerate() {
        let (Some(source), Some(target)) = (link.get("source"), link.get("target")) else {
            return Err(whole(format!("links[{i}] has no \"source\" and \"target\"")));
        };
        if let Some(weight) = link.get("weight") {
            check_weight(&weight.to_string()).map_err(|r| whole(format!("links[{i}]: {r}")))?;
        }
        labelled
            .edge(&id(source), &id(target))
            .map_err(|r| whole(format!("links[{i}]: {r}")))?;
    }
    labelled.graph()
}

#[cfg(test)]
mod tests {
    use super::*;

    const PATH5_GRAPHML: &str = r#"<?xml version='1.0' encoding='utf-8'?>
<graphml xmlns="http://graphml.graphdrawing.org/xmlns">
  <key id="d0" for="edge" attr.name="weight" attr.type="double" />
  <graph edgedefault="undirected">
    <node id="a" /><node id="b" /><node id="c" /><node id="d" /><node id="e" />
    <edge source="a" target="b" /><edge source="b" target="c"><data key="d0">1.0</data></edge>
    <edge source="c" target="d" /><edge source="d" target="e" />
  </graph>
</graphml>
"#;

    const PATH5_GML: &str = "graph [\n  node [\n    id 0\n    label \"a\"\n  ]\n  node [ id 1 label \"b\" ]\n  node [ id 2 label \"c\" ]\n  node [ id 3 label \"d\" ]\n  node [ id 4 label \"e\" ]\n  edge [ source 0 target 1 ]\n  edge [ source 1 target 2 weight 1 ]\n  edge [ source 2 target 3 ]\n  edge [ source 3 target 4 ]\n]\n";

    const PATH5_JSON: &str = r#"{"directed": false, "multigraph": false, "graph": {},
 "nodes": [{"id": "a"}, {"id": "b"}, {"id": "c"}, {"id": "d"}, {"id": "e"}],
 "edges": [{"source": "a", "target": "b"}, {"source": "b", "target": "c", "weight": 1},
           {"source": "c", "target": "d"}, {"source": "d", "target": "e"}]}"#;

    fn chain5_with_labels(graph: &Graph) {
        let chain = Graph::from_spec_str("chain5").unwrap();
        assert_eq!(graph.edges(), chain.edges());
        assert_eq!(graph.labels(), Some(&["a", "b", "c", "d", "e"].map(String::from)[..]));
    }

    #[test]
    fn every_format_reads_the_same_chain_with_its_labels() {
        chain5_with_labels(&Graph::from_file_text("p.graphml", PATH5_GRAPHML).unwrap());
        chain5_with_labels(&Graph::from_file_text("p.gml", PATH5_GML).unwrap());
        chain5_with_labels(&Graph::from_file_text("p.json", PATH5_JSON).unwrap());
    }

    fn message(name: &str, text: &str) -> String {
        Graph::from_file_text(name, text).unwrap_err().to_string()
    }

    #[test]
    fn weights_direction_and_bad_text_are_refused_with_positions() {
        let weighted = PATH5_GRAPHML.replace(">1.0<", ">2.5<");
        assert_eq!(
            message("w.graphml", &weighted),
            "graph file `w.graphml` line 6, column 63: edge weight `2.5`: netobs models unweighted coupling (every \
             edge has weight 1), so weighted graphs are refused"
        );
        let directed = PATH5_GRAPHML.replace("undirected", "directed");
        assert!(message("d.graphml", &directed).contains("line 6, column 5: a directed edge"));
        assert_eq!(
            message("x.graphml", "<graphml><graph>"),
            "graph file `x.graphml` line 1, column 1: not GraphML: the root node was opened but never closed"
        );
        let unknown = PATH5_GML.replace("source 3 target 4", "source 3 target 9");
        assert!(message("u.gml", &unknown).contains("line 13, column 3: edge names node `9`, which is not declared"));
        assert!(message("g.gml", "graph [ directed 1 ]").contains("line 1, column 9: a directed graph"));
        assert!(message("g.gml", "graph [ node [ id 0 ]").contains("line 1, column 21: the graph list is not closed"));
        assert!(message("w.gml", &PATH5_GML.replace("weight 1", "weight 3")).contains("edge weight `3`"));
        assert_eq!(
            message("j.json", "{\"nodes\": ["),
            "graph file `j.json` line 1, column 11: not JSON: EOF while parsing a list"
        );
        assert!(
            message("j.json", &PATH5_JSON.replace("\"weight\": 1", "\"weight\": 0.5"))
                .contains("links[1]: edge weight `0.5`")
        );
        assert!(message("j.json", &PATH5_JSON.replace("false, \"multi", "true, \"multi")).contains("a directed graph"));
        assert!(
            message("j.json", r#"{"nodes": [{"id": 1}, {"id": 1}], "links": []}"#)
                .contains("nodes[1]: node `1` is declared twice")
        );
    }
}
