//! Model files: node dynamics a user writes in TOML (METHOD.md §10, grammar in
//! docs/MODELS.md), parsed and compiled into a [`ModelSpec`] once.
//!
//! A node has state variables with one equation each, parameters (one value, one
//! per node, equidistant over an interval, a seeded draw, or a node attribute of
//! the graph) and named edge aggregates Σ_j g(x_j, x_i) over the arcs j → i, each
//! declared antisymmetric, symmetric or general; an edge expression reads the
//! arc's `weight` and edge parameters taken from the graph's edge attributes.
//! Every error names the file, line and column.

use std::collections::HashMap;

use rand::RngExt;
use rand_distr::{Distribution, Normal, Uniform};
use toml::Spanned;
use toml::de::{DeTable, DeValue};

use crate::DynamicsError;
use crate::error::shown;
use crate::expr::{self, BinaryOp, Expr, ExprKind};
use crate::program::{BLOCK, Binary, Builder, FoldError, Id, Loader, Program, Side, Source, Unary};
use crate::stream::seeded;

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

/// A named edge aggregate, compiled: `program` runs per edge, loading the
/// values `ends` computes once per node ([`Builder::split_ends`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Aggregate {
    pub name: String,
    pub symmetry: Symmetry,
    pub program: Program,
    pub ends: Program,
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
        self.aggregates.iter().any(|a| a.program.loads(Source::Edge(0)))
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

/// The text being parsed, for positions in errors.
struct Doc<'a> {
    file: &'a str,
    text: &'a str,
    /// Parameters set from outside the file (`--param NAME=VALUE`).
    overrides: &'a [(String, f64)],
}

type Value<'i> = Spanned<DeValue<'i>>;

const TOP_KEYS: &[&str] = &[
    "name",
    "description",
    "variables",
    "mismatch",
    "parameters",
    "edge_parameters",
    "aggregates",
    "equations",
    "initial",
    "defaults",
];
const FUNCTIONS: &[&str] = &["sin", "cos", "tan", "exp", "log", "sqrt", "tanh", "abs", "min", "max"];

/// The arc's weight in an edge expression.
const WEIGHT: &str = "weight";

impl Doc<'_> {
    fn position(&self, offset: usize) -> Position {
        let offset = offset.min(self.text.len());
        let before = &self.text[..offset];
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        Position {
            line: before.matches('\n').count() + 1,
            column: before[line_start..].chars().count() + 1,
        }
    }

    fn error(&self, offset: usize, reason: impl Into<String>) -> DynamicsError {
        let at = self.position(offset);
        DynamicsError::ModelFile {
            file: self.file.to_string(),
            line: at.line,
            column: at.column,
            reason: reason.into(),
        }
    }

    /// Offset of a string value's first character of content (past its quotes).
    fn content_start(&self, value: &Value<'_>) -> usize {
        let start = value.span().start;
        let rest = &self.text[start.min(self.text.len())..];
        if rest.starts_with("\"\"\"") || rest.starts_with("'''") {
            let after = &rest[3..];
            start
                + 3
                + if after.starts_with("\r\n") {
                    2
                } else {
                    usize::from(after.starts_with('\n'))
                }
        } else if rest.starts_with('"') || rest.starts_with('\'') {
            start + 1
        } else {
            start
        }
    }

    /// Offset in the file of byte `offset` of the content of the string value
    /// whose content starts at `base`: in a basic string an escape (`\t`,
    /// `\u00e9`) or a line-ending backslash is longer in the file than in the value.
    fn at(&self, base: usize, offset: usize) -> usize {
        let base = base.min(self.text.len());
        let basic = self.text[..base].trim_end_matches(['\n', '\r']).ends_with('"');
        if !basic {
            return base + offset;
        }
        let raw = &self.text.as_bytes()[base..];
        let (mut i, mut decoded) = (0, 0);
        while i < raw.len() {
            let escape = raw[i] == b'\\';
            if escape && matches!(raw.get(i + 1), Some(b' ' | b'\t' | b'\r' | b'\n')) {
                // A line-ending backslash: it and the blanks after it are not in the value.
                i += 1;
                while i < raw.len() && matches!(raw[i], b' ' | b'\t' | b'\r' | b'\n') {
                    i += 1;
                }
                continue;
            }
            if decoded >= offset {
                break;
            }
            if !escape {
                // Bytes outside escapes are the value's bytes.
                i += 1;
                decoded += 1;
                continue;
            }
            let digits = match raw.get(i + 1) {
                Some(b'x') => 2,
                Some(b'u') => 4,
                Some(b'U') => 8,
                _ => 0,
            };
            let hex = std::str::from_utf8(&raw[(i + 2).min(raw.len())..(i + 2 + digits).min(raw.len())]).unwrap_or("");
            let width = u32::from_str_radix(hex, 16)
                .ok()
                .and_then(char::from_u32)
                .map_or(1, char::len_utf8);
            i += 2 + digits;
            decoded += if digits == 0 { 1 } else { width };
        }
        while !self.text.is_char_boundary((base + i).min(self.text.len())) {
            i += 1;
        }
        (base + i).min(self.text.len())
    }

    fn table<'a, 'i>(&self, value: &'a Value<'i>, what: &str) -> Result<&'a DeTable<'i>, DynamicsError> {
        match value.get_ref() {
            DeValue::Table(t) => Ok(t),
            _ => Err(self.error(value.span().start, format!("{what} must be a table"))),
        }
    }

    fn string<'a>(&self, value: &'a Value<'_>, what: &str) -> Result<&'a str, DynamicsError> {
        match value.get_ref() {
            DeValue::String(s) => Ok(s),
            _ => Err(self.error(value.span().start, format!("{what} must be a string"))),
        }
    }

    /// Rejects keys of `table` outside `allowed`.
    fn known_keys(&self, table: &DeTable<'_>, allowed: &[&str], what: &str) -> Result<(), DynamicsError> {
        for key in table.keys() {
            if !allowed.contains(&key.get_ref().as_ref()) {
                return Err(self.error(
                    key.span().start,
                    format!(
                        "unknown key `{}` in {what} (expected one of {})",
                        shown(key.get_ref()),
                        allowed.join(", ")
                    ),
                ));
            }
        }
        Ok(())
    }

    /// A number: a TOML integer or float, or a string holding a constant
    /// expression (`"pi / 2"`, `"8/3"`); it must be finite.
    fn number(&self, value: &Value<'_>, what: &str) -> Result<f64, DynamicsError> {
        let at = value.span().start;
        let v = match value.get_ref() {
            DeValue::Integer(i) => i64::from_str_radix(i.as_str(), i.radix()).map(|v| v as f64).ok(),
            DeValue::Float(f) => f.as_str().parse::<f64>().ok(),
            DeValue::String(s) => {
                let base = self.content_start(value);
                let e = expr::parse(s).map_err(|e| self.error(self.at(base, e.span.start), e.message))?;
                let mut b = Builder::default();
                let id = self.lower(&mut b, &e, &Scope::constants(), base)?;
                match b.constant_of(id) {
                    Some(c) => Some(c),
                    None => return Err(self.error(base, format!("{what} must be a constant expression"))),
                }
            }
            _ => return Err(self.error(at, format!("{what} must be a number"))),
        };
        match v {
            Some(v) if v.is_finite() => Ok(v),
            _ => Err(self.error(at, format!("{what} must be a finite number"))),
        }
    }

    fn numbers(&self, value: &Value<'_>, what: &str) -> Result<Vec<f64>, DynamicsError> {
        match value.get_ref() {
            DeValue::Array(items) => items.iter().map(|v| self.number(v, what)).collect(),
            _ => Err(self.error(value.span().start, format!("{what} must be a list of numbers"))),
        }
    }

    fn pair(&self, value: &Value<'_>, what: &str) -> Result<(f64, f64), DynamicsError> {
        let v = self.numbers(value, what)?;
        match v[..] {
            [a, b] => Ok((a, b)),
            _ => Err(self.error(
                value.span().start,
                format!("{what} must be two numbers, [first, second]; got {}", v.len()),
            )),
        }
    }

    /// `normal = [mean, sd]` with sd ≥ 0.
    fn normal(&self, value: &Value<'_>, what: &str) -> Result<(f64, f64), DynamicsError> {
        let (m, s) = self.pair(value, &format!("{what}.normal"))?;
        if s < 0.0 {
            return Err(self.error(value.span().start, format!("{what}: a standard deviation must be ≥ 0")));
        }
        Ok((m, s))
    }

    /// `uniform = [lo, hi]` with lo ≤ hi and a finite width.
    fn uniform(&self, value: &Value<'_>, what: &str) -> Result<(f64, f64), DynamicsError> {
        let (lo, hi) = self.pair(value, &format!("{what}.uniform"))?;
        if lo > hi {
            return Err(self.error(value.span().start, format!("{what}: uniform needs lo ≤ hi")));
        }
        if !(hi - lo).is_finite() {
            return Err(self.error(
                value.span().start,
                format!("{what}: uniform [lo, hi] is too wide (hi − lo overflows)"),
            ));
        }
        Ok((lo, hi))
    }

    fn compile(&self, root: &DeTable<'_>, root_at: usize) -> Result<ModelSpec, DynamicsError> {
        self.known_keys(root, TOP_KEYS, "the model file")?;
        let get = |key: &str| root.get(key);
        let name = match get("name") {
            Some(v) => self.string(v, "name")?.to_string(),
            None => std::path::Path::new(self.file)
                .file_stem()
                .map_or_else(|| "model".into(), |s| s.to_string_lossy().into_owned()),
        };
        if let Some(d) = get("description") {
            self.string(d, "description")?;
        }

        // Names: variables, parameters, aggregates, unique and not reserved.
        let mut taken: HashMap<String, &'static str> = HashMap::new();
        let mut claim = |name: &str, at: usize, kind: &'static str| -> Result<(), DynamicsError> {
            self.check_name(name, at, kind)?;
            if let Some(previous) = taken.insert(name.to_string(), kind) {
                return Err(self.error(at, format!("`{}` is already a {previous}", shown(name))));
            }
            Ok(())
        };
        let variables_value = get("variables")
            .ok_or_else(|| self.error(root_at, "no `variables` list (e.g. variables = [\"x\", \"y\"])"))?;
        let DeValue::Array(items) = variables_value.get_ref() else {
            return Err(self.error(variables_value.span().start, "`variables` must be a list of names"));
        };
        if items.is_empty() || items.len() > MAX_VARIABLES {
            return Err(self.error(
                variables_value.span().start,
                format!("a node needs 1 to {MAX_VARIABLES} variables, not {}", items.len()),
            ));
        }
        let mut variables = Vec::new();
        for item in items.iter() {
            let v = self.string(item, "a variable name")?;
            claim(v, self.content_start(item), "variable")?;
            if v.ends_with(|c: char| c.is_ascii_digit()) {
                return Err(self.error(
                    self.content_start(item),
                    format!(
                        "variable name `{v}` ends in a digit, which the node number follows in state names (x1, x2, …)"
                    ),
                ));
            }
            variables.push(v.to_string());
        }

        // Parameters: scalars fold into the programs; the rest are per node.
        let mut scalars = Vec::new();
        let mut parameters = Vec::new();
        if let Some(table) = get("parameters") {
            for (key, value) in sorted(self.table(table, "[parameters]")?) {
                let pname = key.get_ref().to_string();
                claim(&pname, key.span().start, "parameter")?;
                match self.parameter(&pname, value)? {
                    Parameter::Scalar(v) => scalars.push((pname, v)),
                    Parameter::PerNode(spec) => parameters.push(spec),
                }
            }
        }
        for (pname, value) in self.overrides {
            if !value.is_finite() {
                return Err(DynamicsError::parameter(
                    "param",
                    format!("{}={value}", shown(pname)),
                    "must be finite",
                ));
            }
            if let Some(scalar) = scalars.iter_mut().find(|(n, _)| n == pname) {
                scalar.1 = *value;
            } else if let Some(p) = parameters.iter_mut().find(|p| &p.name == pname) {
                p.values = Values::Linspace(*value, *value);
                p.arrange = Arrange::AsGiven;
            } else {
                let known: Vec<&str> = scalars
                    .iter()
                    .map(|(n, _)| n.as_str())
                    .chain(parameters.iter().map(|p| p.name.as_str()))
                    .collect();
                return Err(DynamicsError::parameter(
                    "param",
                    shown(pname),
                    format!(
                        "model `{}` has no such parameter (its parameters: {})",
                        shown(&name),
                        known.join(", ")
                    ),
                ));
            }
        }

        // Edge parameters: arc quantities from the graph's edge attributes.
        let mut edge_parameters = Vec::new();
        if let Some(table) = get("edge_parameters") {
            for (key, value) in sorted(self.table(table, "[edge_parameters]")?) {
                let ename = key.get_ref().to_string();
                claim(&ename, key.span().start, "edge parameter")?;
                let what = format!("edge parameter `{ename}`");
                let t = self.table(value, &what)?;
                self.known_keys(t, &["attribute", "default"], &what)?;
                let attribute = match t.get("attribute") {
                    Some(a) => self.string(a, &format!("{what}.attribute"))?.to_string(),
                    None => {
                        return Err(self.error(
                            value.span().start,
                            format!("{what} needs attribute = \"NAME\", the graph's edge attribute it reads"),
                        ));
                    }
                };
                let default = t
                    .get("default")
                    .map(|d| self.number(d, &format!("{what}.default")))
                    .transpose()?;
                edge_parameters.push(EdgeParameterSpec {
                    name: ename,
                    attribute,
                    default,
                    at: self.position(value.span().start),
                });
            }
        }

        // Aggregates.
        let mut aggregate_decls = Vec::new();
        if let Some(table) = get("aggregates") {
            for (key, value) in sorted(self.table(table, "[aggregates]")?) {
                let aname = key.get_ref().to_string();
                claim(&aname, key.span().start, "aggregate")?;
                let what = format!("aggregate `{aname}`");
                let t = self.table(value, &what)?;
                self.known_keys(t, &["sum", "symmetry"], &what)?;
                let sum = t
                    .get("sum")
                    .ok_or_else(|| self.error(value.span().start, format!("{what} has no `sum` expression")))?;
                let symmetry = match t.get("symmetry") {
                    None => {
                        return Err(self.error(
                            value.span().start,
                            format!("{what} needs symmetry = \"antisymmetric\", \"symmetric\" or \"general\""),
                        ));
                    }
                    Some(s) => match self.string(s, "symmetry")? {
                        "antisymmetric" => Symmetry::Antisymmetric,
                        "symmetric" => Symmetry::Symmetric,
                        "general" => Symmetry::General,
                        other => {
                            return Err(self.error(
                                self.content_start(s),
                                format!(
                                    "symmetry `{}`: expected \"antisymmetric\", \"symmetric\" or \"general\"",
                                    shown(other)
                                ),
                            ));
                        }
                    },
                };
                aggregate_decls.push((aname, sum, symmetry));
            }
        }
        let aggregate_names: Vec<String> = aggregate_decls.iter().map(|a| a.0.clone()).collect();
        let edge_names: Vec<String> = edge_parameters.iter().map(|e| e.name.clone()).collect();
        let scope = Scope {
            edge: false,
            variables: &variables,
            parameters: &parameters.iter().map(|p| p.name.clone()).collect::<Vec<_>>(),
            edge_parameters: &edge_names,
            scalars: &scalars,
            aggregates: &aggregate_names,
        };

        let mut aggregates = Vec::new();
        for (aname, sum, symmetry) in &aggregate_decls {
            let what = format!("the sum of aggregate `{aname}`");
            let text = self.string(sum, &what)?;
            let base = self.content_start(sum);
            let e = expr::parse(text).map_err(|e| self.error(self.at(base, e.span.start), e.message))?;
            let mut b = Builder::default();
            let id = self.lower(&mut b, &e, &Scope { edge: true, ..scope }, base)?;
            check_symmetry(
                &b.finish(&[id]),
                *symmetry,
                variables.len(),
                &parameters,
                &edge_parameters,
            )
            .map_err(|reason| self.error(base, format!("aggregate `{aname}`: {reason}")))?;
            let split = b.split_ends(id);
            aggregates.push(Aggregate {
                name: aname.clone(),
                symmetry: *symmetry,
                program: split.edge,
                ends: split.ends,
            });
        }

        // Equations, one per variable.
        let equations_value = get("equations")
            .ok_or_else(|| self.error(root_at, "no [equations] table (one expression per variable)"))?;
        let equations = self.table(equations_value, "[equations]")?;
        let mut b = Builder::default();
        let mut outputs = vec![None; variables.len()];
        for (key, value) in sorted(equations) {
            let Some(v) = variables.iter().position(|n| n == key.get_ref().as_ref()) else {
                return Err(self.error(
                    key.span().start,
                    format!(
                        "equation for `{}`, which is not a variable (variables: {})",
                        shown(key.get_ref()),
                        variables.join(", ")
                    ),
                ));
            };
            let what = format!("the equation of `{}`", key.get_ref());
            outputs[v] = Some(match value.get_ref() {
                DeValue::String(text) => {
                    let base = self.content_start(value);
                    let e = expr::parse(text).map_err(|e| self.error(self.at(base, e.span.start), e.message))?;
                    self.lower(&mut b, &e, &scope, base)?
                }
                DeValue::Integer(_) | DeValue::Float(_) => b.constant(self.number(value, &what)?),
                _ => {
                    return Err(self.error(
                        value.span().start,
                        format!("{what} must be an expression (a string) or a number"),
                    ));
                }
            });
        }
        let outputs: Vec<Id> = outputs
            .iter()
            .zip(&variables)
            .map(|(o, v)| {
                o.ok_or_else(|| self.error(equations_value.span().start, format!("variable `{v}` has no equation")))
            })
            .collect::<Result<_, _>>()?;
        let node_program = b.finish(&outputs);

        let initial = self.initial(get("initial"), &variables)?;
        let defaults = self.defaults(get("defaults"), &variables)?;
        let mismatch = match get("mismatch") {
            None => None,
            Some(m) => {
                let pname = self.string(m, "mismatch")?;
                match parameters.iter().position(|p| p.name == pname) {
                    Some(i) => Some(i),
                    None => {
                        return Err(self.error(
                            self.content_start(m),
                            format!("mismatch `{}` is not a per-node parameter of this model", shown(pname)),
                        ));
                    }
                }
            }
        };
        Ok(ModelSpec {
            file: self.file.to_string(),
            name,
            source: self.text.to_string(),
            variables,
            parameters,
            edge_parameters,
            scalars,
            aggregates,
            node_program,
            initial,
            defaults,
            mismatch,
            overrides: self.overrides.to_vec(),
        })
    }

    fn check_name(&self, name: &str, at: usize, kind: &str) -> Result<(), DynamicsError> {
        let valid = name.chars().next().is_some_and(|c| c.is_ascii_alphabetic())
            && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
        if !valid {
            return Err(self.error(
                at,
                format!(
                    "{kind} name `{}` must start with a letter and hold only letters, digits and _",
                    shown(name)
                ),
            ));
        }
        if name == "pi" || FUNCTIONS.contains(&name) {
            return Err(self.error(at, format!("`{name}` is reserved and cannot name a {kind}")));
        }
        if name == WEIGHT {
            return Err(self.error(
                at,
                format!("`{WEIGHT}` is reserved (an edge expression's arc weight) and cannot name a {kind}"),
            ));
        }
        if name.ends_with("_i") || name.ends_with("_j") {
            return Err(self.error(
                at,
                format!("{kind} name `{name}` ends in _i or _j, which edge expressions use for the two ends"),
            ));
        }
        Ok(())
    }

    fn parameter(&self, name: &str, value: &Value<'_>) -> Result<Parameter, DynamicsError> {
        let at = self.position(value.span().start);
        let what = format!("parameter `{name}`");
        let per_node = |values: Values, arrange: Arrange| {
            Parameter::PerNode(NodeParameterSpec {
                name: name.to_string(),
                values,
                arrange,
                at,
            })
        };
        match value.get_ref() {
            DeValue::Array(_) => Ok(per_node(Values::List(self.numbers(value, &what)?), Arrange::AsGiven)),
            DeValue::Table(t) => {
                self.known_keys(
                    t,
                    &[
                        "linspace",
                        "normal",
                        "uniform",
                        "reference",
                        "arrange",
                        "attribute",
                        "default",
                    ],
                    &what,
                )?;
                let arrange = match t.get("arrange") {
                    None => Arrange::AsGiven,
                    Some(a) => match self.string(a, "arrange")? {
                        "sorted" => Arrange::Sorted,
                        "unimodal" => Arrange::Unimodal,
                        other => {
                            return Err(self.error(
                                self.content_start(a),
                                format!("arrange `{}`: expected \"sorted\" or \"unimodal\"", shown(other)),
                            ));
                        }
                    },
                };
                if let Some(a) = t.get("attribute") {
                    if let Some((key, _)) = t
                        .iter()
                        .find(|(k, _)| !matches!(k.get_ref().as_ref(), "attribute" | "default" | "arrange"))
                    {
                        return Err(self.error(
                            key.span().start,
                            format!(
                                "{what} reads a node attribute, so it takes no `{}`",
                                shown(key.get_ref())
                            ),
                        ));
                    }
                    let name = self.string(a, &format!("{what}.attribute"))?.to_string();
                    let default = t
                        .get("default")
                        .map(|d| self.number(d, &format!("{what}.default")))
                        .transpose()?;
                    return Ok(per_node(Values::Attribute { name, default }, arrange));
                }
                if let Some(d) = t.get("default") {
                    return Err(self.error(
                        d.span().start,
                        format!("{what}: `default` goes with `attribute` (the value for nodes without it)"),
                    ));
                }
                let mut draws = Vec::new();
                for (key, v) in sorted(t) {
                    let form = key.get_ref().as_ref();
                    let values = match form {
                        "linspace" => {
                            let (a, b) = self.pair(v, &format!("{what}.linspace"))?;
                            if !(b - a).is_finite() {
                                return Err(self.error(
                                    v.span().start,
                                    format!("{what}: linspace [first, second] is too wide (second − first overflows)"),
                                ));
                            }
                            Values::Linspace(a, b)
                        }
                        "normal" => {
                            let (m, s) = self.normal(v, &what)?;
                            Values::Normal(m, s)
                        }
                        "uniform" => {
                            let (lo, hi) = self.uniform(v, &what)?;
                            Values::Uniform(lo, hi)
                        }
                        "reference" => Values::List(self.numbers(v, &format!("{what}.reference"))?),
                        _ => continue,
                    };
                    draws.push((form, values));
                }
                let reference = draws.iter().position(|(f, _)| *f == "reference");
                let values = match (reference, draws.len()) {
                    (None, 1) => draws.pop().map(|d| d.1),
                    (Some(r), 2) => {
                        let Values::List(values) = draws.remove(r).1 else {
                            unreachable!("reference is a list")
                        };
                        let beyond = draws.pop().map(|d| d.1).filter(|d| !matches!(d, Values::Linspace(..)));
                        beyond.map(|beyond| Values::Reference {
                            values,
                            beyond: Box::new(beyond),
                        })
                    }
                    _ => None,
                };
                let values = values.ok_or_else(|| {
                    self.error(
                        value.span().start,
                        format!(
                            "{what} needs exactly one of linspace, normal, uniform (or reference with normal or uniform for N beyond it)"
                        ),
                    )
                })?;
                Ok(per_node(values, arrange))
            }
            _ => Ok(Parameter::Scalar(self.number(value, &what)?)),
        }
    }

    fn initial(&self, table: Option<&Value<'_>>, variables: &[String]) -> Result<Vec<Initial>, DynamicsError> {
        let mut initial = vec![Initial::Normal(0.0, 1.0); variables.len()];
        let Some(table) = table else { return Ok(initial) };
        for (key, value) in sorted(self.table(table, "[initial]")?) {
            let Some(v) = variables.iter().position(|n| n == key.get_ref().as_ref()) else {
                return Err(self.error(
                    key.span().start,
                    format!("[initial] `{}` is not a variable", shown(key.get_ref())),
                ));
            };
            let what = format!("initial `{}`", key.get_ref());
            initial[v] = match value.get_ref() {
                DeValue::Table(t) => {
                    self.known_keys(t, &["normal", "uniform"], &what)?;
                    match (t.get("normal"), t.get("uniform")) {
                        (Some(n), None) => {
                            let (m, s) = self.normal(n, &what)?;
                            Initial::Normal(m, s)
                        }
                        (None, Some(u)) => {
                            let (lo, hi) = self.uniform(u, &what)?;
                            if lo == hi {
                                Initial::Fixed(lo)
                            } else {
                                Initial::Uniform(lo, hi)
                            }
                        }
                        _ => {
                            return Err(self.error(
                                value.span().start,
                                format!("{what} needs one of normal = [mean, sd] or uniform = [lo, hi]"),
                            ));
                        }
                    }
                }
                _ => Initial::Fixed(self.number(value, &what)?),
            };
        }
        Ok(initial)
    }

    fn defaults(&self, table: Option<&Value<'_>>, variables: &[String]) -> Result<ModelDefaults, DynamicsError> {
        let mut d = ModelDefaults {
            dt: 0.01,
            horizon: 500.0,
            sigma_w: vec![0.1; variables.len()],
            sigma_v: 0.1,
            measure: variables[0].clone(),
            normalize: NormalizeDefault::PerNode,
        };
        let Some(table) = table else { return Ok(d) };
        let t = self.table(table, "[defaults]")?;
        self.known_keys(
            t,
            &["dt", "horizon", "sigma_w", "sigma_v", "measure", "normalize"],
            "[defaults]",
        )?;
        let positive = |v: &Value<'_>, what: &str| -> Result<f64, DynamicsError> {
            let x = self.number(v, what)?;
            if x > 0.0 {
                Ok(x)
            } else {
                Err(self.error(v.span().start, format!("{what} must be positive")))
            }
        };
        if let Some(v) = t.get("dt") {
            d.dt = positive(v, "dt")?;
        }
        if let Some(v) = t.get("horizon") {
            d.horizon = positive(v, "horizon")?;
        }
        if let Some(v) = t.get("sigma_v") {
            d.sigma_v = positive(v, "sigma_v")?;
        }
        if let Some(v) = t.get("sigma_w") {
            match v.get_ref() {
                DeValue::Table(per) => {
                    for (key, value) in per.iter() {
                        let Some(i) = variables.iter().position(|n| n == key.get_ref().as_ref()) else {
                            return Err(self.error(
                                key.span().start,
                                format!("sigma_w `{}` is not a variable", shown(key.get_ref())),
                            ));
                        };
                        d.sigma_w[i] = positive(value, &format!("sigma_w.{}", key.get_ref()))?;
                    }
                    if let Some(missing) = variables.iter().find(|n| !per.contains_key(n.as_str())) {
                        return Err(self.error(v.span().start, format!("sigma_w gives no value for `{missing}`")));
                    }
                }
                _ => d.sigma_w.fill(positive(v, "sigma_w")?),
            }
        }
        if let Some(v) = t.get("measure") {
            d.measure = self.string(v, "measure")?.to_string();
            let layout = crate::StateLayout::with_names(1, variables.to_vec());
            crate::VarMask::parse(&d.measure, &layout).map_err(|e| self.error(self.content_start(v), e.to_string()))?;
        }
        if let Some(v) = t.get("normalize") {
            d.normalize = match self.string(v, "normalize")? {
                "per-node" => NormalizeDefault::PerNode,
                "per-variable" => NormalizeDefault::PerVariable,
                other => {
                    return Err(self.error(
                        self.content_start(v),
                        format!(
                            "normalize `{}`: expected \"per-node\" or \"per-variable\"",
                            shown(other)
                        ),
                    ));
                }
            };
        }
        Ok(d)
    }

    /// Lowers a parsed expression into `b`; `base` is the offset of the
    /// expression's text in the file.
    fn lower(&self, b: &mut Builder, e: &Expr, scope: &Scope<'_>, base: usize) -> Result<Id, DynamicsError> {
        let at = |span: &expr::Span| self.at(base, span.start);
        let fold = |r: Result<Id, FoldError>| r.map_err(|f| self.error(self.at(base, f.span.start), f.message));
        match &e.kind {
            ExprKind::Number(v) => Ok(b.constant(*v)),
            ExprKind::Name(name) => scope
                .resolve(name)
                .map(|r| r.into_id(b))
                .map_err(|m| self.error(at(&e.span), m)),
            ExprKind::Neg(a) => {
                let a = self.lower(b, a, scope, base)?;
                fold(b.unary(Unary::Neg, a, &e.span))
            }
            ExprKind::Binary(BinaryOp::Pow, a, r) => {
                let a = self.lower(b, a, scope, base)?;
                let rid = self.lower(b, r, scope, base)?;
                let Some(exponent) = b.constant_of(rid) else {
                    return Err(self.error(at(&r.span), "an exponent must be a constant"));
                };
                fold(b.power(a, exponent, &e.span))
            }
            ExprKind::Binary(op, x, y) => {
                let x = self.lower(b, x, scope, base)?;
                let y = self.lower(b, y, scope, base)?;
                let op = match op {
                    BinaryOp::Add => Binary::Add,
                    BinaryOp::Sub => Binary::Sub,
                    BinaryOp::Mul => Binary::Mul,
                    BinaryOp::Div => Binary::Div,
                    BinaryOp::Pow => unreachable!("handled above"),
                };
                fold(b.binary(op, x, y, &e.span))
            }
            ExprKind::Call(name, args) => {
                let unary = match name.as_str() {
                    "sin" => Some(Unary::Sin),
                    "cos" => Some(Unary::Cos),
                    "tan" => Some(Unary::Tan),
                    "exp" => Some(Unary::Exp),
                    "log" => Some(Unary::Ln),
                    "sqrt" => Some(Unary::Sqrt),
                    "tanh" => Some(Unary::Tanh),
                    "abs" => Some(Unary::Abs),
                    "min" | "max" => None,
                    other => {
                        return Err(self.error(
                            at(&e.span),
                            format!("unknown function `{other}` (functions: {})", FUNCTIONS.join(", ")),
                        ));
                    }
                };
                let ids = args
                    .iter()
                    .map(|a| self.lower(b, a, scope, base))
                    .collect::<Result<Vec<_>, _>>()?;
                match unary {
                    Some(op) if ids.len() == 1 => fold(b.unary(op, ids[0], &e.span)),
                    Some(_) => Err(self.error(at(&e.span), format!("`{name}` takes one argument, not {}", ids.len()))),
                    None if ids.len() < 2 => {
                        Err(self.error(at(&e.span), format!("`{name}` takes two or more arguments")))
                    }
                    None => {
                        let op = if name == "min" { Binary::Min } else { Binary::Max };
                        let mut acc = ids[0];
                        for &next in &ids[1..] {
                            acc = fold(b.binary(op, acc, next, &e.span))?;
                        }
                        Ok(acc)
                    }
                }
            }
        }
    }
}

enum Parameter {
    Scalar(f64),
    PerNode(NodeParameterSpec),
}

/// A table's entries in the order they are written.
fn sorted<'a, 'i>(table: &'a DeTable<'i>) -> Vec<(&'a Spanned<std::borrow::Cow<'i, str>>, &'a Value<'i>)> {
    let mut entries: Vec<_> = table.iter().collect();
    entries.sort_by_key(|(k, _)| k.span().start);
    entries
}

/// What names mean in one expression.
#[derive(Clone, Copy)]
struct Scope<'a> {
    /// An edge expression (ends `_i`, `_j`) rather than a node equation.
    edge: bool,
    variables: &'a [String],
    parameters: &'a [String],
    edge_parameters: &'a [String],
    scalars: &'a [(String, f64)],
    aggregates: &'a [String],
}

enum Resolved {
    Constant(f64),
    Load(Source),
}

impl Resolved {
    fn into_id(self, b: &mut Builder) -> Id {
        match self {
            Resolved::Constant(c) => b.constant(c),
            Resolved::Load(s) => b.load(s),
        }
    }
}

impl Scope<'_> {
    fn constants() -> Scope<'static> {
        Scope {
            edge: false,
            variables: &[],
            parameters: &[],
            edge_parameters: &[],
            scalars: &[],
            aggregates: &[],
        }
    }

    fn resolve(&self, name: &str) -> Result<Resolved, String> {
        if name == "pi" {
            return Ok(Resolved::Constant(std::f64::consts::PI));
        }
        if let Some((_, v)) = self.scalars.iter().find(|(n, _)| n == name) {
            return Ok(Resolved::Constant(*v));
        }
        let var = |n: &str| self.variables.iter().position(|v| v == n);
        let param = |n: &str| self.parameters.iter().position(|p| p == n);
        let end = name
            .strip_suffix("_i")
            .map(|n| (n, Side::Own))
            .or_else(|| name.strip_suffix("_j").map(|n| (n, Side::Neighbour)));
        if let Some((base, _)) = end.filter(|(b, _)| self.scalars.iter().any(|(n, _)| n == b)) {
            return Err(format!(
                "`{base}` is one value for every node, so it has no ends: write `{base}`, not `{name}`"
            ));
        }
        let edge_quantity = if name == WEIGHT {
            Some(0)
        } else {
            self.edge_parameters.iter().position(|e| e == name).map(|k| k + 1)
        };
        if self.edge {
            if let Some(k) = edge_quantity {
                return Ok(Resolved::Load(Source::Edge(k)));
            }
            if let Some((base, side)) = end {
                if let Some(v) = var(base) {
                    return Ok(Resolved::Load(Source::Var(v, side)));
                }
                if let Some(p) = param(base) {
                    return Ok(Resolved::Load(Source::Param(p, side)));
                }
            }
            if var(name).is_some() || param(name).is_some() {
                return Err(format!(
                    "an edge expression reads `{name}` at one end: write {name}_i (this node) or {name}_j (the neighbour)"
                ));
            }
            if self.aggregates.iter().any(|a| a == name) {
                return Err(format!("aggregate `{name}` cannot be used inside an edge expression"));
            }
        } else {
            if edge_quantity.is_some() && !self.variables.is_empty() {
                return Err(format!(
                    "`{name}` is a quantity of an arc, which only an aggregate's sum reads (a node equation reads the aggregate)"
                ));
            }
            if let Some(v) = var(name) {
                return Ok(Resolved::Load(Source::Var(v, Side::Own)));
            }
            if let Some(p) = param(name) {
                return Ok(Resolved::Load(Source::Param(p, Side::Own)));
            }
            if let Some(a) = self.aggregates.iter().position(|a| a == name) {
                return Ok(Resolved::Load(Source::Aggregate(a)));
            }
            if let Some((base, _)) = end.filter(|(b, _)| var(b).is_some() || param(b).is_some()) {
                return Err(format!(
                    "`{name}` reads one end of an edge, which only an aggregate's sum can; a node equation reads `{base}`"
                ));
            }
        }
        let mut known: Vec<&str> = self.variables.iter().map(String::as_str).collect();
        known.extend(self.parameters.iter().map(String::as_str));
        known.extend(self.scalars.iter().map(|(n, _)| n.as_str()));
        if self.edge {
            known.push(WEIGHT);
            known.extend(self.edge_parameters.iter().map(String::as_str));
        } else {
            known.extend(self.aggregates.iter().map(String::as_str));
        }
        known.push("pi");
        Err(if self.variables.is_empty() {
            format!("unknown name `{name}` (a constant may use numbers, pi and functions)")
        } else if self.edge {
            format!(
                "unknown name `{name}` (an edge expression reads variables and parameters as name_i or name_j, the arc's weight and edge parameters by name; names: {})",
                known.join(", ")
            )
        } else {
            format!("unknown name `{name}` (names: {})", known.join(", "))
        })
    }
}

/// One edge's values for the load-time checks: both ends' variables and
/// per-node parameters, and the arc's quantities (weight, edge parameters).
struct PairLoader<'a> {
    own: &'a [f64],
    neighbour: &'a [f64],
    own_params: &'a [f64],
    neighbour_params: &'a [f64],
    edge: &'a [f64],
}

impl Loader<f64> for PairLoader<'_> {
    fn load(&self, source: Source, out: &mut [f64]) {
        let v = match source {
            Source::Var(v, Side::Own) => self.own[v],
            Source::Var(v, Side::Neighbour) => self.neighbour[v],
            Source::Param(p, Side::Own) => self.own_params[p],
            Source::Param(p, Side::Neighbour) => self.neighbour_params[p],
            Source::Edge(k) => self.edge[k],
            Source::Aggregate(_) => unreachable!("edge programs read no aggregates"),
            Source::End(..) => unreachable!("checked before the split"),
        };
        out.fill(v);
    }
}

/// Checks numerically that g has the declared symmetry: at 64 random pairs of
/// ends (variables U(−2, 2), parameters drawn as declared) with one arc's
/// quantities (weight and edge parameters U(−2, 2), or an edge parameter's
/// default) for both directions, g(x_j, x_i) and g(x_i, x_j) must agree
/// (symmetric) or cancel (antisymmetric) to 1e-9 relative; pairs where g is not
/// finite are skipped.
fn check_symmetry(
    program: &Program,
    symmetry: Symmetry,
    vars: usize,
    parameters: &[NodeParameterSpec],
    edge_parameters: &[EdgeParameterSpec],
) -> Result<(), String> {
    let sign = match symmetry {
        Symmetry::General => return Ok(()),
        Symmetry::Antisymmetric => -1.0,
        Symmetry::Symmetric => 1.0,
    };
    let mut rng = seeded(0x5e11_7e57);
    let mut regs = vec![[0.0; BLOCK]; program.registers()];
    let out = program.outputs()[0];
    let eval = |loader: &PairLoader<'_>, regs: &mut Vec<[f64; BLOCK]>| {
        program.run(regs, 1, loader);
        regs[out][0]
    };
    for _ in 0..64 {
        let mut draw_state = || (0..vars).map(|_| rng.random_range(-2.0..2.0)).collect::<Vec<f64>>();
        let (a, b) = (draw_state(), draw_state());
        let pa: Vec<f64> = parameters.iter().map(|p| sample_one(&p.values, &mut rng)).collect();
        let pb: Vec<f64> = parameters.iter().map(|p| sample_one(&p.values, &mut rng)).collect();
        let mut edge = vec![rng.random_range(-2.0..2.0)];
        edge.extend(
            edge_parameters
                .iter()
                .map(|e| e.default.unwrap_or_else(|| rng.random_range(-2.0..2.0))),
        );
        let forward = eval(
            &PairLoader {
                own: &a,
                neighbour: &b,
                own_params: &pa,
                neighbour_params: &pb,
                edge: &edge,
            },
            &mut regs,
        );
        let backward = eval(
            &PairLoader {
                own: &b,
                neighbour: &a,
                own_params: &pb,
                neighbour_params: &pa,
                edge: &edge,
            },
            &mut regs,
        );
        if !(forward.is_finite() && backward.is_finite()) {
            continue;
        }
        let tolerance = 1e-9 * (1.0 + forward.abs() + backward.abs());
        if (forward - sign * backward).abs() > tolerance {
            // At this point the other symmetry may hold; suggest it, else general.
            let other = if (forward + sign * backward).abs() <= tolerance {
                if sign < 0.0 {
                    Symmetry::Symmetric
                } else {
                    Symmetry::Antisymmetric
                }
            } else {
                Symmetry::General
            };
            return Err(format!(
                "declared {} but g(x_j, x_i) = {forward:.6} and g(x_i, x_j) = {backward:.6} at x_i = {a:.3?}, x_j = {b:.3?} (declare symmetry = \"{}\")",
                symmetry.name(),
                other.name()
            ));
        }
    }
    Ok(())
}

/// One value as a per-node parameter could take it (for the checks above).
fn sample_one(values: &Values, rng: &mut impl rand::Rng) -> f64 {
    match values {
        Values::List(v) | Values::Reference { values: v, .. } if !v.is_empty() => v[rng.random_range(0..v.len())],
        Values::List(_) | Values::Reference { .. } => 0.0,
        Values::Linspace(a, b) | Values::Uniform(a, b) => {
            let (lo, hi) = (a.min(*b), a.max(*b));
            if lo == hi {
                lo
            } else {
                Uniform::new(lo, hi).expect("lo < hi").sample(rng)
            }
        }
        Values::Normal(m, s) => Normal::new(*m, *s).expect("sd ≥ 0").sample(rng),
        Values::Attribute { default: Some(d), .. } => *d,
        Values::Attribute { default: None, .. } => rng.random_range(-2.0..2.0),
    }
}
