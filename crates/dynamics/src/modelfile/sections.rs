//! The model file's sections (names, parameters, edge parameters, aggregates,
//! equations, initial state, defaults) checked and compiled into a [`ModelSpec`].

use std::collections::HashMap;

use toml::Spanned;
use toml::de::{DeTable, DeValue};

use super::doc::{Doc, Value};
use super::lower::{FUNCTIONS, Scope, WEIGHT};
use super::symmetry::check_symmetry;
use super::{
    Aggregate, Arrange, EdgeParameterSpec, Initial, MAX_VARIABLES, ModelDefaults, ModelSpec, NodeParameterSpec,
    NormalizeDefault, Symmetry, Values,
};
use crate::DynamicsError;
use crate::error::shown;
use crate::expr;
use crate::program::{Builder, Id, Program};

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

impl Doc<'_> {
    pub(super) fn compile(&self, root: &DeTable<'_>, root_at: usize) -> Result<ModelSpec, DynamicsError> {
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
        let mut names = Names::default();
        let variables = self.variables(get("variables"), root_at, &mut names)?;
        let (mut scalars, mut parameters) = self.parameters(get("parameters"), &mut names)?;
        self.apply_overrides(&name, &mut scalars, &mut parameters)?;
        let edge_parameters = self.edge_parameters(get("edge_parameters"), &mut names)?;
        let declared = self.aggregate_declarations(get("aggregates"), &mut names)?;

        let aggregate_names: Vec<String> = declared.iter().map(|a| a.0.clone()).collect();
        let edge_names: Vec<String> = edge_parameters.iter().map(|e| e.name.clone()).collect();
        let parameter_names: Vec<String> = parameters.iter().map(|p| p.name.clone()).collect();
        let scope = Scope {
            edge: false,
            unit_weight: false,
            variables: &variables,
            parameters: &parameter_names,
            edge_parameters: &edge_names,
            scalars: &scalars,
            aggregates: &aggregate_names,
        };
        let aggregates = declared
            .iter()
            .map(|&(ref aname, sum, symmetry)| {
                let edge_scope = Scope { edge: true, ..scope };
                self.aggregate(aname, sum, symmetry, &edge_scope, &parameters, &edge_parameters)
            })
            .collect::<Result<Vec<_>, _>>()?;
        let node_program = self.equations(get("equations"), root_at, &scope)?;
        let initial = self.initial(get("initial"), &variables)?;
        let defaults = self.defaults(get("defaults"), &variables)?;
        let mismatch = self.mismatch(get("mismatch"), &parameters)?;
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

    /// `variables = [...]`: 1 to [`MAX_VARIABLES`] names, none ending in a digit.
    fn variables(
        &self,
        value: Option<&Value<'_>>,
        root_at: usize,
        names: &mut Names,
    ) -> Result<Vec<String>, DynamicsError> {
        let variables_value =
            value.ok_or_else(|| self.error(root_at, "no `variables` list (e.g. variables = [\"x\", \"y\"])"))?;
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
            names.claim(self, v, self.content_start(item), "variable")?;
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
        Ok(variables)
    }

    /// `[parameters]`: scalars (folded into the programs) and per-node parameters.
    fn parameters(&self, table: Option<&Value<'_>>, names: &mut Names) -> Result<Parameters, DynamicsError> {
        let mut scalars = Vec::new();
        let mut parameters = Vec::new();
        if let Some(table) = table {
            for (key, value) in sorted(self.table(table, "[parameters]")?) {
                let pname = key.get_ref().to_string();
                names.claim(self, &pname, key.span().start, "parameter")?;
                match self.parameter(&pname, value)? {
                    Parameter::Scalar(v) => scalars.push((pname, v)),
                    Parameter::PerNode(spec) => parameters.push(spec),
                }
            }
        }
        Ok((scalars, parameters))
    }

    /// The parameters set from outside the file (`--param NAME=VALUE`) over the file's values.
    fn apply_overrides(
        &self,
        name: &str,
        scalars: &mut [(String, f64)],
        parameters: &mut [NodeParameterSpec],
    ) -> Result<(), DynamicsError> {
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
                        shown(name),
                        known.join(", ")
                    ),
                ));
            }
        }
        Ok(())
    }

    /// `[edge_parameters]`: arc quantities from the graph's edge attributes.
    fn edge_parameters(
        &self,
        table: Option<&Value<'_>>,
        names: &mut Names,
    ) -> Result<Vec<EdgeParameterSpec>, DynamicsError> {
        let mut edge_parameters = Vec::new();
        if let Some(table) = table {
            for (key, value) in sorted(self.table(table, "[edge_parameters]")?) {
                let ename = key.get_ref().to_string();
                names.claim(self, &ename, key.span().start, "edge parameter")?;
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
        Ok(edge_parameters)
    }

    /// `[aggregates]`: each name with its `sum` expression and declared symmetry.
    fn aggregate_declarations<'a, 'i>(
        &self,
        table: Option<&'a Value<'i>>,
        names: &mut Names,
    ) -> Result<Vec<(String, &'a Value<'i>, Symmetry)>, DynamicsError> {
        let mut aggregate_decls = Vec::new();
        if let Some(table) = table {
            for (key, value) in sorted(self.table(table, "[aggregates]")?) {
                let aname = key.get_ref().to_string();
                names.claim(self, &aname, key.span().start, "aggregate")?;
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
        Ok(aggregate_decls)
    }

    /// One aggregate's sum compiled, its symmetry checked, its one-ended parts split off.
    fn aggregate(
        &self,
        aname: &str,
        sum: &Value<'_>,
        symmetry: Symmetry,
        scope: &Scope<'_>,
        parameters: &[NodeParameterSpec],
        edge_parameters: &[EdgeParameterSpec],
    ) -> Result<Aggregate, DynamicsError> {
        let what = format!("the sum of aggregate `{aname}`");
        let text = self.string(sum, &what)?;
        let base = self.content_start(sum);
        let e = expr::parse(text).map_err(|e| self.error(self.at(base, e.span.start), e.message))?;
        let mut b = Builder::default();
        let id = self.lower(&mut b, &e, scope, base)?;
        check_symmetry(
            &b.finish(&[id]),
            symmetry,
            scope.variables.len(),
            parameters,
            edge_parameters,
        )
        .map_err(|reason| self.error(base, format!("aggregate `{aname}`: {reason}")))?;
        let weighted = b.split_ends(id);
        // The same sum with `weight` = 1 folded in, for unweighted graphs; a sum
        // that folds to an error there (1 / (weight − 1)) keeps its general form.
        let mut unit = Builder::default();
        let unit_scope = Scope {
            unit_weight: true,
            ..*scope
        };
        let unweighted = match self.lower(&mut unit, &e, &unit_scope, base) {
            Ok(unit_id) => unit.split_ends(unit_id),
            Err(_) => weighted.clone(),
        };
        Ok(Aggregate {
            name: aname.to_string(),
            symmetry,
            weighted,
            unweighted,
        })
    }

    /// `[equations]`: one per variable, compiled into the node program.
    fn equations(
        &self,
        value: Option<&Value<'_>>,
        root_at: usize,
        scope: &Scope<'_>,
    ) -> Result<Program, DynamicsError> {
        let variables = scope.variables;
        let equations_value =
            value.ok_or_else(|| self.error(root_at, "no [equations] table (one expression per variable)"))?;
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
                    self.lower(&mut b, &e, scope, base)?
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
            .zip(variables)
            .map(|(o, v)| {
                o.ok_or_else(|| self.error(equations_value.span().start, format!("variable `{v}` has no equation")))
            })
            .collect::<Result<_, _>>()?;
        Ok(b.finish(&outputs))
    }

    /// `mismatch = "NAME"`: the per-node parameter the mismatch heuristic compares.
    fn mismatch(
        &self,
        value: Option<&Value<'_>>,
        parameters: &[NodeParameterSpec],
    ) -> Result<Option<usize>, DynamicsError> {
        let Some(m) = value else { return Ok(None) };
        let pname = self.string(m, "mismatch")?;
        match parameters.iter().position(|p| p.name == pname) {
            Some(i) => Ok(Some(i)),
            None => Err(self.error(
                self.content_start(m),
                format!("mismatch `{}` is not a per-node parameter of this model", shown(pname)),
            )),
        }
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
}

/// The names a model file has taken (variables, parameters, edge parameters,
/// aggregates): unique and not reserved.
#[derive(Default)]
struct Names(HashMap<String, &'static str>);

impl Names {
    fn claim(&mut self, doc: &Doc<'_>, name: &str, at: usize, kind: &'static str) -> Result<(), DynamicsError> {
        doc.check_name(name, at, kind)?;
        if let Some(previous) = self.0.insert(name.to_string(), kind) {
            return Err(doc.error(at, format!("`{}` is already a {previous}", shown(name))));
        }
        Ok(())
    }
}

/// A file's scalar parameters (name, value) and per-node parameters.
type Parameters = (Vec<(String, f64)>, Vec<NodeParameterSpec>);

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
