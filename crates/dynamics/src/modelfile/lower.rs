//! Expressions lowered into a program: what each name means in a node equation
//! or an edge expression, and the operations it becomes.

use super::doc::Doc;
use crate::DynamicsError;
use crate::expr::{self, BinaryOp, Expr, ExprKind};
use crate::program::{Binary, Builder, FoldError, Id, Side, Source, Unary};

pub(super) const FUNCTIONS: &[&str] = &["sin", "cos", "tan", "exp", "log", "sqrt", "tanh", "abs", "min", "max"];

/// The arc's weight in an edge expression.
pub(super) const WEIGHT: &str = "weight";

impl Doc<'_> {
    /// Lowers a parsed expression into `b`; `base` is the offset of the
    /// expression's text in the file.
    pub(super) fn lower(&self, b: &mut Builder, e: &Expr, scope: &Scope<'_>, base: usize) -> Result<Id, DynamicsError> {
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

/// What names mean in one expression.
#[derive(Clone, Copy)]
pub(super) struct Scope<'a> {
    /// An edge expression (ends `_i`, `_j`) rather than a node equation.
    pub(super) edge: bool,
    /// `weight` is the constant 1 (an edge expression compiled for unweighted graphs).
    pub(super) unit_weight: bool,
    pub(super) variables: &'a [String],
    pub(super) parameters: &'a [String],
    pub(super) edge_parameters: &'a [String],
    pub(super) scalars: &'a [(String, f64)],
    pub(super) aggregates: &'a [String],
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
    pub(super) fn constants() -> Scope<'static> {
        Scope {
            edge: false,
            unit_weight: false,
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
            if edge_quantity == Some(0) && self.unit_weight {
                return Ok(Resolved::Constant(1.0));
            }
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
