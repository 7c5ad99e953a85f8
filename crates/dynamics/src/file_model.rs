//! A model file bound to a graph: the compiled network loop around the
//! interpreted node and edge programs.
//!
//! f runs in two passes. Each aggregate's node-side program (its one-ended
//! subexpressions) runs over blocks of nodes; then its edge program runs over
//! blocks of the graph's pairs of opposite arcs with one weight and data (one
//! evaluation per pair a < b, with `_i` = a and `_j` = b; two for a general
//! aggregate), then over blocks of its lone arcs j → i (one evaluation each,
//! `_i` = i, into i's sum only), its last operation adding each value into the
//! sums as it computes it, in that order (the graph's summing order, as every
//! built-in model's). Then the node program runs over blocks of nodes and
//! writes every variable's rate. Per-node parameters and the
//! arcs' quantities (weight, edge parameters) are bound here; scalars were folded
//! at compile time.

use std::sync::Arc;

use netobs_topology::Graph;
use rand_distr::{Distribution, Normal, Uniform};

use crate::error::shown;
use crate::modelfile::{Arrange, Initial, ModelSpec, Symmetry, Values};
use crate::program::{BLOCK, Loader, Program, Side, Sink, Source, SplitEdge};
use crate::stream::{Purpose, stream};
use crate::{DynamicsError, Scalar, StateLayout, VectorField};

/// A checked model-file network.
#[derive(Debug, Clone, PartialEq)]
pub struct FileModel {
    spec: Arc<ModelSpec>,
    nodes: usize,
    /// Per-node parameter p of node i at `parameters[p · N + i]`.
    parameters: Vec<f64>,
    /// Pairs of opposite arcs with one weight and data, (a, b) with a < b, in the
    /// graph's order: every a, every b, and the index of one of their arcs.
    pair_ends: [Vec<usize>; 2],
    pair_arcs: Vec<usize>,
    /// Lone arcs j → i, in the graph's order: every target i, every source j,
    /// and their indices.
    lone_ends: [Vec<usize>; 2],
    lone_arcs: Vec<usize>,
    /// A block of the index N: the spare slot after every aggregate's N sums.
    spare: Vec<usize>,
    /// Quantity k of arc a (0: weight, k ≥ 1: edge parameter k − 1) at
    /// `arc_values[k · arcs + a]`.
    arc_values: Vec<f64>,
    arcs: usize,
    /// Some arc's weight is not 1 (else the aggregates' unweighted programs run).
    weighted: bool,
    /// Registers of the largest program.
    registers: usize,
    /// Outputs of the largest node-side program.
    end_values: usize,
}

impl ModelSpec {
    /// Binds the model to `graph`: per-node parameters get their N values (draws
    /// from (seed, Parameters, name, N), or the graph's node attribute), edge
    /// parameters their arcs' attribute values.
    pub fn bind(self: &Arc<Self>, graph: &Graph, seed: u64) -> Result<FileModel, DynamicsError> {
        let n = graph.node_count();
        let mut parameters = Vec::with_capacity(self.parameters.len() * n);
        for p in &self.parameters {
            let values = match &p.values {
                Values::Attribute { name, default } => attribute_values(graph, name, *default, true),
                values => node_values(values, n, seed, &p.name),
            };
            let mut values =
                values.map_err(|reason| self.error_at(p.at, format!("parameter `{}`: {reason}", p.name)))?;
            match p.arrange {
                Arrange::AsGiven => {}
                Arrange::Sorted => values.sort_by(f64::total_cmp),
                Arrange::Unimodal => values = crate::kuramoto::unimodal(values),
            }
            parameters.extend(values);
        }
        let weighted = graph.is_weighted();
        let registers = self
            .aggregates
            .iter()
            .map(|a| a.programs(weighted))
            .flat_map(|p| [p.edge.registers(), p.ends.registers()])
            .chain([self.node_program.registers()])
            .max()
            .unwrap_or(0);
        let end_values = self
            .aggregates
            .iter()
            .map(|a| a.programs(weighted).ends.outputs().len())
            .max()
            .unwrap_or(0);
        let arcs = graph.arc_count();
        let mut arc_values = graph.arcs().iter().map(|a| a.weight).collect::<Vec<f64>>();
        for e in &self.edge_parameters {
            let values = attribute_values(graph, &e.attribute, e.default, false)
                .map_err(|reason| self.error_at(e.at, format!("edge parameter `{}`: {reason}", e.name)))?;
            arc_values.extend(values);
        }
        Ok(FileModel {
            spec: Arc::clone(self),
            nodes: n,
            parameters,
            pair_ends: [
                graph.pairs().iter().map(|p| p.a).collect(),
                graph.pairs().iter().map(|p| p.b).collect(),
            ],
            pair_arcs: graph.pairs().iter().map(|p| p.arc).collect(),
            lone_ends: [
                graph.lone_arcs().iter().map(|&a| graph.arcs()[a].target).collect(),
                graph.lone_arcs().iter().map(|&a| graph.arcs()[a].source).collect(),
            ],
            lone_arcs: graph.lone_arcs().to_vec(),
            spare: vec![n; BLOCK],
            arc_values,
            arcs,
            weighted,
            registers,
            end_values,
        })
    }
}

/// The values of the graph's numeric node (`nodes`) or edge attribute `name`, one
/// per node or arc; `default` where one has none.
fn attribute_values(graph: &Graph, name: &str, default: Option<f64>, nodes: bool) -> Result<Vec<f64>, String> {
    let (kind, values, mut names) = if nodes {
        let names: Vec<&str> = graph.node_attribute_names().collect();
        ("node", graph.node_attribute(name), names)
    } else {
        let names: Vec<&str> = graph.edge_attribute_names().collect();
        ("edge", graph.edge_attribute(name), names)
    };
    let Some(values) = values else {
        if default.is_some() {
            return Ok(vec![
                default.unwrap_or_default();
                if nodes { graph.node_count() } else { graph.arc_count() }
            ]);
        }
        if graph.has_text_attribute(name) {
            return Err(format!(
                "the graph's {kind} attribute `{}` is text, not numbers",
                shown(name)
            ));
        }
        names.sort_unstable();
        let known = if names.is_empty() {
            format!("it has no numeric {kind} attributes")
        } else {
            format!("its numeric {kind} attributes: {}", names.join(", "))
        };
        return Err(format!("the graph has no {kind} attribute `{}` ({known})", shown(name)));
    };
    values
        .iter()
        .enumerate()
        .map(|(i, v)| {
            v.or(default).ok_or_else(|| {
                let which = if nodes {
                    format!("node {}", graph.node_name(i))
                } else {
                    let a = graph.arcs()[i];
                    format!("the arc {} → {}", graph.node_name(a.source), graph.node_name(a.target))
                };
                format!(
                    "{which} has no {kind} attribute `{}` (give the others a value, or a default)",
                    shown(name)
                )
            })
        })
        .collect()
}

/// The N values of one per-node parameter.
fn node_values(values: &Values, n: usize, seed: u64, name: &str) -> Result<Vec<f64>, String> {
    let draw = |dist: &dyn Fn(&mut rand_pcg::Pcg64) -> f64| {
        let mut rng = stream(seed, Purpose::Parameters, &[name_key(name), n as u64]);
        (0..n).map(|_| dist(&mut rng)).collect()
    };
    Ok(match values {
        Values::List(v) if v.len() == n => v.clone(),
        Values::List(v) => return Err(format!("{} values given, but the graph has {n} nodes", v.len())),
        Values::Linspace(a, b) => (0..n)
            .map(|i| {
                if n == 1 {
                    *a
                } else {
                    a + (b - a) * i as f64 / (n - 1) as f64
                }
            })
            .collect(),
        Values::Normal(m, s) => {
            let normal = Normal::new(*m, *s).expect("sd checked ≥ 0");
            draw(&|rng| normal.sample(rng))
        }
        Values::Uniform(lo, hi) if lo == hi => vec![*lo; n],
        Values::Uniform(lo, hi) => {
            let uniform = Uniform::new(*lo, *hi).expect("lo < hi");
            draw(&|rng| uniform.sample(rng))
        }
        Values::Reference { values, .. } if n <= values.len() => values[..n].to_vec(),
        Values::Reference { beyond, .. } => node_values(beyond, n, seed, name)?,
        Values::Attribute { .. } => unreachable!("bound from the graph"),
    })
}

/// A parameter's name as a stream id (FNV-1a), so its draws do not depend on
/// where it is written in the file.
fn name_key(name: &str) -> u64 {
    name.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

impl FileModel {
    pub fn spec(&self) -> &ModelSpec {
        &self.spec
    }

    pub fn layout(&self) -> StateLayout {
        StateLayout::with_names(self.nodes, self.spec.variables.clone())
    }

    /// The values of per-node parameter `p`, node 1 first.
    #[inline(always)]
    pub fn parameter(&self, p: usize) -> &[f64] {
        &self.parameters[p * self.nodes..(p + 1) * self.nodes]
    }

    /// The mismatch heuristic's parameter: its name and values.
    pub fn mismatch(&self) -> Option<(&str, &[f64])> {
        self.spec
            .mismatch
            .map(|p| (self.spec.parameters[p].name.as_str(), self.parameter(p)))
    }

    /// The truth's initial state from (seed, Truth): node by node, each variable
    /// from its declared distribution (a fixed value draws nothing).
    pub fn initial_state(&self, seed: u64) -> Vec<f64> {
        let mut rng = stream(seed, Purpose::Truth, &[0]);
        let mut x = Vec::with_capacity(self.dim());
        for _ in 0..self.nodes {
            for init in &self.spec.initial {
                x.push(match *init {
                    Initial::Fixed(v) => v,
                    Initial::Normal(m, s) => Normal::new(m, s).expect("sd checked ≥ 0").sample(&mut rng),
                    Initial::Uniform(lo, hi) => Uniform::new(lo, hi).expect("lo < hi checked").sample(&mut rng),
                });
            }
        }
        x
    }

    fn scratch_len(&self) -> usize {
        self.registers * BLOCK + self.spec.aggregates.len() * (self.nodes + 1) + self.end_values * self.nodes
    }
}

/// Loads for a block of edges, given by the nodes at their `_i` ends (`own`)
/// and `_j` ends (`neighbour`), and their arcs' indices. Node-side value k of
/// node i is at `ends[k · N + i]`.
struct EdgeBlock<'a, S> {
    x: &'a [S],
    ends: &'a [S],
    own: &'a [usize],
    neighbour: &'a [usize],
    arcs: &'a [usize],
    model: &'a FileModel,
}

impl<'a, S> EdgeBlock<'a, S> {
    /// The block's nodes at one end.
    #[inline(always)]
    fn nodes(&self, side: Side) -> &'a [usize] {
        side.pick(self.own, self.neighbour)
    }
}

impl<S: Scalar> Loader<S> for EdgeBlock<'_, S> {
    #[inline(always)]
    fn load(&self, source: Source, out: &mut [S]) {
        let vars = self.model.spec.variables.len();
        match source {
            Source::Var(v, side) => {
                for (o, &i) in out.iter_mut().zip(self.nodes(side)) {
                    *o = self.x[i * vars + v];
                }
            }
            Source::Difference {
                minuend,
                subtrahend,
                side,
            } => {
                let ends = self.nodes(side).iter().zip(self.nodes(side.other()));
                for (o, (&i, &j)) in out.iter_mut().zip(ends) {
                    *o = self.x[i * vars + minuend] - self.x[j * vars + subtrahend];
                }
            }
            Source::Param(p, side) => {
                let values = self.model.parameter(p);
                for (o, &i) in out.iter_mut().zip(self.nodes(side)) {
                    *o = S::constant(values[i]);
                }
            }
            Source::Edge(k) => {
                let values = &self.model.arc_values[k * self.model.arcs..(k + 1) * self.model.arcs];
                for (o, &a) in out.iter_mut().zip(self.arcs) {
                    *o = S::constant(values[a]);
                }
            }
            Source::End(k, side) => {
                let values = &self.ends[k * self.model.nodes..(k + 1) * self.model.nodes];
                for (o, &i) in out.iter_mut().zip(self.nodes(side)) {
                    *o = values[i];
                }
            }
            Source::Aggregate(_) => unreachable!("edge programs read no aggregates"),
        }
    }
}

/// Loads for the block of nodes `start..start + out.len()`.
struct NodeBlock<'a, S> {
    x: &'a [S],
    sums: &'a [S],
    start: usize,
    model: &'a FileModel,
}

impl<S: Scalar> Loader<S> for NodeBlock<'_, S> {
    #[inline(always)]
    fn load(&self, source: Source, out: &mut [S]) {
        let (vars, n, start) = (self.model.spec.variables.len(), self.model.nodes, self.start);
        match source {
            Source::Var(v, _) => {
                for (t, o) in out.iter_mut().enumerate() {
                    *o = self.x[(start + t) * vars + v];
                }
            }
            Source::Param(p, _) => {
                let values = &self.model.parameter(p)[start..];
                for (o, &value) in out.iter_mut().zip(values) {
                    // One broadcast per node: without the hint LLVM vectorises this
                    // loop across nodes for f64 batches into eight scatters per
                    // eight nodes (the model file's Kuramoto f64 run 1.1× slower).
                    *o = S::constant(std::hint::black_box(value));
                }
            }
            Source::Aggregate(a) => {
                let at = a * (n + 1) + start;
                out.copy_from_slice(&self.sums[at..at + out.len()]);
            }
            Source::Edge(_) | Source::End(..) | Source::Difference { .. } => {
                unreachable!("node programs read no arc quantities")
            }
        }
    }
}

/// One evaluation of an edge program over a block: the nodes at its `_i` ends
/// and `_j` ends, its arcs, and where its values go ([`EdgeSums`]).
struct EdgeEvaluation<'a> {
    own: &'a [usize],
    neighbour: &'a [usize],
    arcs: &'a [usize],
    fed: &'a [usize],
    sign: f64,
}

/// Adds an edge block's value g at element t into the sum of node `own[t]`
/// and `sign` · g into the sum at `fed[t]`: the neighbour's, with −1 for an
/// antisymmetric aggregate's pair and +1 for a symmetric one's (exact: the bits
/// of subtracting or adding g), or the aggregate's spare slot for an
/// evaluation that feeds its own end only.
struct EdgeSums<'a, S> {
    sum: &'a mut [S],
    own: &'a [usize],
    fed: &'a [usize],
    sign: f64,
}

impl<S: Scalar> Sink<S> for EdgeSums<'_, S> {
    #[inline(always)]
    fn put(&mut self, t: usize, g: S) {
        self.sum[self.own[t]] += g;
        self.sum[self.fed[t]] += g.scale(self.sign);
    }
}

impl FileModel {
    /// The node-side values of `program` (an aggregate's) at every node into
    /// `ends` (value k of node i at `ends[k · N + i]`); nothing when its edge
    /// program has none.
    #[inline(always)]
    fn node_side_values<S: Scalar>(&self, program: &Program, x: &[S], regs: &mut [[S; BLOCK]], ends: &mut [S]) {
        let n = self.nodes;
        if program.outputs().is_empty() {
            return;
        }
        for start in (0..n).step_by(BLOCK) {
            let count = BLOCK.min(n - start);
            let loader = NodeBlock {
                x,
                sums: &[],
                start,
                model: self,
            };
            program.run(regs, count, &loader);
            for (k, &r) in program.outputs().iter().enumerate() {
                ends[k * n + start..k * n + start + count].copy_from_slice(&regs[r][..count]);
            }
        }
    }
}

impl VectorField for FileModel {
    fn dim(&self) -> usize {
        self.nodes * self.spec.variables.len()
    }

    fn eval<S: Scalar>(&self, x: &[S], dx: &mut [S]) {
        self.eval_with(x, dx, &mut Vec::new());
    }

    /// `scratch` holds the registers and the aggregates' sums (N and a spare
    /// slot each); it is sized on first use and reused, never cleared (only the
    /// sums are zeroed per call).
    #[inline(always)]
    fn eval_with<S: Scalar>(&self, x: &[S], dx: &mut [S], scratch: &mut Vec<S>) {
        let len = self.scratch_len();
        if scratch.len() != len {
            scratch.resize(len, S::constant(0.0));
        }
        let n = self.nodes;
        let (registers, rest) = scratch.split_at_mut(self.registers * BLOCK);
        let (regs, _) = registers.as_chunks_mut::<BLOCK>();
        let (sums, ends) = rest.split_at_mut(self.spec.aggregates.len() * (n + 1));
        sums.fill(S::constant(0.0));
        for (a, aggregate) in self.spec.aggregates.iter().enumerate() {
            let SplitEdge {
                edge: program,
                ends: end_program,
            } = aggregate.programs(self.weighted);
            self.node_side_values(end_program, x, regs, ends);
            let ends = &*ends;
            let sum = &mut sums[a * (n + 1)..(a + 1) * (n + 1)];
            // Every evaluation in summing order: each block of pairs (a, b) once,
            // or for a general aggregate once from each end, then each block of
            // lone arcs.
            let spare = &self.spare[..];
            let [a_ends, b_ends] = &self.pair_ends;
            let pairs = a_ends
                .chunks(BLOCK)
                .zip(b_ends.chunks(BLOCK))
                .zip(self.pair_arcs.chunks(BLOCK));
            let pair_evaluations = pairs.flat_map(|((a_block, b_block), arcs)| {
                let both_ends = |sign| EdgeEvaluation {
                    own: a_block,
                    neighbour: b_block,
                    arcs,
                    fed: b_block,
                    sign,
                };
                let own_end = |own, neighbour| EdgeEvaluation {
                    own,
                    neighbour,
                    arcs,
                    fed: spare,
                    sign: 1.0,
                };
                let (first, second) = match aggregate.symmetry {
                    Symmetry::Antisymmetric => (both_ends(-1.0), None),
                    Symmetry::Symmetric => (both_ends(1.0), None),
                    Symmetry::General => (own_end(a_block, b_block), Some(own_end(b_block, a_block))),
                };
                std::iter::once(first).chain(second)
            });
            let [targets, sources] = &self.lone_ends;
            let lone = targets
                .chunks(BLOCK)
                .zip(sources.chunks(BLOCK))
                .zip(self.lone_arcs.chunks(BLOCK));
            let lone_evaluations = lone.map(|((own, neighbour), arcs)| EdgeEvaluation {
                own,
                neighbour,
                arcs,
                fed: spare,
                sign: 1.0,
            });
            for e in pair_evaluations.chain(lone_evaluations) {
                let loader = EdgeBlock {
                    x,
                    ends,
                    own: e.own,
                    neighbour: e.neighbour,
                    arcs: e.arcs,
                    model: self,
                };
                let mut sums = EdgeSums {
                    sum,
                    own: e.own,
                    fed: e.fed,
                    sign: e.sign,
                };
                program.run_into(regs, e.own.len(), &loader, &mut sums);
            }
        }
        let vars = self.spec.variables.len();
        let program = &self.spec.node_program;
        for start in (0..n).step_by(BLOCK) {
            let count = BLOCK.min(n - start);
            let loader = NodeBlock {
                x,
                sums,
                start,
                model: self,
            };
            program.run(regs, count, &loader);
            for (v, &r) in program.outputs().iter().enumerate() {
                for (t, &rate) in regs[r][..count].iter().enumerate() {
                    dx[(start + t) * vars + v] = rate;
                }
            }
        }
    }
}
