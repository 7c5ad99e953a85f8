//! Model files: node dynamics a user writes in TOML (METHOD.md §10, grammar in
//! docs/MODELS.md), parsed and compiled into a [`ModelSpec`] once.
//!
//! A node has state variables with one equation each, parameters (one value, one
//! per node, equidistant over an interval, a seeded draw, or a node attribute of
//! the graph) and named edge aggregates Σ_j g(x_j, x_i) over the arcs j → i, each
//! declared antisymmetric, symmetric or general; an edge expression reads the
//! arc's `weight` and edge parameters taken from the graph's edge attributes.
//! Every error names the file, line and column.
//!
//! This module holds the compiled model's types; `doc` reads the TOML with its
//! spans, `sections` checks and compiles each section, `lower` turns expressions
//! into programs and `symmetry` checks an aggregate's declared symmetry.

mod doc;
mod lower;
mod sections;
mod symmetry;

use toml::de::DeTable;

use crate::DynamicsError;
use crate::error::shown;
use crate::program::{Program, Source, SplitEdge};
use doc::Doc;

/// Most variables a node may have (a sensor's variable mask is one byte).
pub const MAX_VARIABLES: usize = 8;

/// How one edge's g feeds its two ends.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Symmetry {
    /// g(a, b) = −g(b, a): evaluated once per edge, added at one end, subtracted at the other.
    Antisymmetric,
    /// g(a, b) = g(b, a): evaluated once per edge, added at both ends.
    Symmetric,
    /// Evaluated in both directions.
    General,
}

impl Symmetry {
    pub fn name(self) -> &'static str {
        match self {
            Symmetry::Antisymmetric => "antisymmetric",
            Symmetry::Symmetric => "symmetric",
            Symmetry::General => "general",
        }
    }
}

/// A named edge aggregate, compiled twice: for graphs with arc weights, and
/// with `weight` = 1 folded in (no load, no product: what a compiled model does
/// on an unweighted graph, with the same bits). Each is an edge program run per
/// edge and the node-side program whose values it loads ([`Builder::split_ends`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Aggregate {
    pub name: String,
    pub symmetry: Symmetry,
    pub weighted: SplitEdge,
    pub unweighted: SplitEdge,
}

impl Aggregate {
    /// The programs for a graph that is weighted or not.
    pub fn programs(&self, weighted: bool) -> &SplitEdge {
        if weighted { &self.weighted } else { &self.unweighted }
    }
}

/// How a per-node parameter gets its N values.
#[derive(Debug, Clone, PartialEq)]
pub enum Values {
    /// One value per node, given.
    List(Vec<f64>),
    /// N equidistant values from the first to the second (node 1 gets the first).
    Linspace(f64, f64),
    /// Seeded draws N(mean, sd²).
    Normal(f64, f64),
    /// Seeded draws U(lo, hi).
    Uniform(f64, f64),
    /// The first N of `values` when N ≤ their count, else draws from `beyond`.
    Reference { values: Vec<f64>, beyond: Box<Values> },
    /// The graph's numeric node attribute `name`; `default` where a node has none.
    Attribute { name: String, default: Option<f64> },
}

/// An optional rearrangement of a per-node parameter's values.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Arrange {
    AsGiven,
    /// Ascending along the node order.
    Sorted,
    /// Ascending to the largest in the middle node, then descending.
    Unimodal,
}

/// A parameter with one value per node.
#[derive(Debug, Clone, PartialEq)]
pub struct NodeParameterSpec {
    pub name: String,
    pub values: Values,
    pub arrange: Arrange,
    /// Where the values are written, for errors found once N is known.
    pub(crate) at: Position,
}

/// A quantity of each arc read from the graph's edge attribute `attribute`
/// (`default` where an arc has none).
#[derive(Debug, Clone, PartialEq)]
pub struct EdgeParameterSpec {
    pub name: String,
    pub attribute: String,
    pub default: Option<f64>,
    pub(crate) at: Position,
}

/// The distribution of one variable's initial value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Initial {
    Fixed(f64),
    Normal(f64, f64),
    Uniform(f64, f64),
}

/// Which normalisation of the per-node error suits the model (METHOD.md §4).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NormalizeDefault {
    /// By the range of the node's state norm (one variable: its range).
    PerNode,
    /// Mean over the node's variables of each one's RMSE over its own range.
    PerVariable,
}

/// The settings a model file suggests; the command line can override each.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelDefaults {
    pub dt: f64,
    pub horizon: f64,
    /// σ_w per node variable.
    pub sigma_w: Vec<f64>,
    pub sigma_v: f64,
    /// The measured variables, as a sensor spec (`x`, `xz`, `v+w`).
    pub measure: String,
    pub normalize: NormalizeDefault,
}

/// A file line and column (both 1-based).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Position {
    pub line: usize,
    pub column: usize,
}

/// A parsed and compiled model file, not yet bound to a graph.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelSpec {
    pub(crate) file: String,
    pub(crate) name: String,
    pub(crate) source: String,
    pub(crate) variables: Vec<String>,
    pub(crate) parameters: Vec<NodeParameterSpec>,
    pub(crate) edge_parameters: Vec<EdgeParameterSpec>,
    pub(crate) scalars: Vec<(String, f64)>,
    pub(crate) aggregates: Vec<Aggregate>,
    /// One output per variable, in variable order.
    pub(crate) node_program: Program,
    pub(crate) initial: Vec<Initial>,
    pub(crate) defaults: ModelDefaults,
    /// Index into `parameters` of the parameter the mismatch heuristic compares.
    pub(crate) mismatch: Option<usize>,
    /// The parameters set from outside the file, as given.
    pub(crate) overrides: Vec<(String, f64)>,
}

impl ModelSpec {
    /// The model's name (`name =`, else the file's stem).
    pub fn name(&self) -> &str {
        &self.name
    }
    /// The file as named by the user.
    pub fn file(&self) -> &str {
        &self.file
    }
    /// The file's text, as read.
    pub fn source(&self) -> &str {
        &self.source
    }
    pub fn variables(&self) -> &[String] {
        &self.variables
    }
    pub fn defaults(&self) -> &ModelDefaults {
        &self.defaults
    }
    /// The parameters set from outside the file (`--param`), as given.
    pub fn overrides(&self) -> &[(String, f64)] {
        &self.overrides
    }
    /// The scalar parameters and their values.
    pub fn scalars(&self) -> &[(String, f64)] {
        &self.scalars
    }
    pub fn parameters(&self) -> &[NodeParameterSpec] {
        &self.parameters
    }
    pub fn edge_parameters(&self) -> &[EdgeParameterSpec] {
        &self.edge_parameters
    }
    /// Whether some aggregate reads the arcs' weight.
    pub fn reads_weight(&self) -> bool {
        self.aggregates.iter().any(|a| a.weighted.edge.loads(Source::Edge(0)))
    }
    pub fn aggregates(&self) -> &[Aggregate] {
        &self.aggregates
    }

    pub(crate) fn error_at(&self, at: Position, reason: impl Into<String>) -> DynamicsError {
        DynamicsError::ModelFile {
            file: self.file.clone(),
            line: at.line,
            column: at.column,
            reason: reason.into(),
        }
    }

    /// Parses and compiles the model file `file` (the name errors show) with
    /// contents `text`; an experiment config (it has `command`) may hold the
    /// model inline as its `[model]` table.
    pub fn parse(file: &str, text: &str) -> Result<ModelSpec, DynamicsError> {
        Self::parse_with(file, text, &[])
    }

    /// [`ModelSpec::parse`] with some parameters set to one value for every
    /// node, replacing what the file says (a sweep without one file per value).
    pub fn parse_with(file: &str, text: &str, overrides: &[(String, f64)]) -> Result<ModelSpec, DynamicsError> {
        let doc = Doc { file, text, overrides };
        let root = DeTable::parse(text).map_err(|e| {
            let at = e.span().map_or(0, |s| s.start);
            let mut message = e.message().lines().next().unwrap_or("invalid TOML").trim().to_string();
            // toml's "duplicate key" names no key; its span is the key.
            let key = e.span().and_then(|s| text.get(s)).map(str::trim);
            if let Some(key) = key.filter(|k| message == "duplicate key" && !k.is_empty() && !k.contains('\n')) {
                message = format!("duplicate key `{key}`");
            }
            doc.error(at, format!("invalid TOML: {}", shown(&message)))
        })?;
        let table = root.get_ref();
        match table.get("model") {
            Some(inline) if table.contains_key("command") => {
                doc.compile(doc.table(inline, "[model]")?, inline.span().start)
            }
            _ => doc.compile(table, root.span().start),
        }
    }
}
