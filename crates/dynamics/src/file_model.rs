//! A model file bound to a graph: the compiled network loop around the
//! interpreted node and edge programs.
//!
//! f runs in two passes. Each aggregate's edge program runs over blocks of edges
//! (one evaluation per undirected edge i < j, with `_i` = i and `_j` = j; two for a
//! general aggregate), and its values are added into the ends' sums in edge order.
//! Then the node program runs over blocks of nodes and writes every variable's
//! rate. Per-node parameters are bound here; scalars were folded at compile time.

use std::sync::Arc;

use netobs_topology::Graph;
use rand_distr::{Distribution, Normal, Uniform};

use crate::modelfile::{Arrange, Initial, ModelSpec, Symmetry, Values};
use crate::program::{BLOCK, Loader, Side, Source};
use crate::stream::{Purpose, stream};
use crate::{DynamicsError, Scalar, StateLayout, VectorField};

/// A checked model-file network.
#[derive(Debug, Clone, PartialEq)]
pub struct FileModel {
    spec: Arc<ModelSpec>,
    nodes: usize,
    /// Per-node parameter p of node i at `parameters[p · N + i]`.
    parameters: Vec<f64>,
    /// Undirected edges (i, j), i < j, in the graph's order.
    edges: Vec<(usize, usize)>,
    /// Registers of the largest program.
    registers: usize,
}

impl ModelSpec {
    /// Binds the model to `graph`: per-node parameters get their N values (draws
    /// from (seed, Parameters, name, N)).
    pub fn bind(self: &Arc<Self>, graph: &Graph, seed: u64) -> Result<FileModel, DynamicsError> {
        let n = graph.node_count();
        let mut parameters = Vec::with_capacity(self.parameters.len() * n);
        for p in &self.parameters {
            let mut values = node_values(&p.values, n, seed, &p.name)
                .map_err(|reason| self.error_at(p.at, format!("parameter `{}`: {reason}", p.name)))?;
            match p.arrange {
                Arrange::AsGiven => {}
                Arrange::Sorted => values.sort_by(f64::total_cmp),
                Arrange::Unimodal => values = crate::kuramoto::unimodal(values),
            }
            parameters.extend(values);
        }
        let registers = self
            .aggregates
            .iter()
            .map(|a| a.program.registers())
            .chain([self.node_program.registers()])
            .max()
            .unwrap_or(0);
        Ok(FileModel {
            spec: Arc::clone(self),
            nodes: n,
            parameters,
            edges: graph.edges().to_vec(),
            registers,
        })
    }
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
        self.registers * BLOCK + self.spec.aggregates.len() * self.nodes
    }
}

/// Loads for a block of edges; `flip` swaps which end is `_i`.
struct EdgeBlock<'a, S> {
    x: &'a [S],
    edges: &'a [(usize, usize)],
    flip: bool,
    model: &'a FileModel,
}

impl<S: Scalar> Loader<S> for EdgeBlock<'_, S> {
    #[inline(always)]
    fn load(&self, source: Source, out: &mut [S]) {
        let vars = self.model.spec.variables.len();
        let end = |&(i, j): &(usize, usize), side: Side| match (side == Side::Own) != self.flip {
            true => i,
            false => j,
        };
        match source {
            Source::Var(v, side) => {
                for (o, e) in out.iter_mut().zip(self.edges) {
                    *o = self.x[end(e, side) * vars + v];
                }
            }
            Source::Param(p, side) => {
                let values = self.model.parameter(p);
                for (o, e) in out.iter_mut().zip(self.edges) {
                    *o = S::constant(values[end(e, side)]);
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
                    *o = S::constant(value);
                }
            }
            Source::Aggregate(a) => out.copy_from_slice(&self.sums[a * n + start..a * n + start + out.len()]),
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

    /// `scratch` holds the registers and the aggregates' sums; it is sized on
    /// first use and reused, never cleared (only the sums are zeroed per call).
    #[inline(always)]
    fn eval_with<S: Scalar>(&self, x: &[S], dx: &mut [S], scratch: &mut Vec<S>) {
        let len = self.scratch_len();
        if scratch.len() != len {
            scratch.resize(len, S::constant(0.0));
        }
        let (registers, sums) = scratch.split_at_mut(self.registers * BLOCK);
        let (regs, _) = registers.as_chunks_mut::<BLOCK>();
        sums.fill(S::constant(0.0));
        let n = self.nodes;
        for (a, aggregate) in self.spec.aggregates.iter().enumerate() {
            let sum = &mut sums[a * n..(a + 1) * n];
            let out = aggregate.program.outputs()[0];
            for block in self.edges.chunks(BLOCK) {
                let loader = |flip| EdgeBlock {
                    x,
                    edges: block,
                    flip,
                    model: self,
                };
                aggregate.program.run(regs, block.len(), &loader(false));
                let g = &regs[out];
                match aggregate.symmetry {
                    Symmetry::Antisymmetric => {
                        for (&(i, j), &g) in block.iter().zip(g) {
                            sum[i] += g;
                            sum[j] -= g;
                        }
                    }
                    Symmetry::Symmetric => {
                        for (&(i, j), &g) in block.iter().zip(g) {
                            sum[i] += g;
                            sum[j] += g;
                        }
                    }
                    Symmetry::General => {
                        for (&(i, _), &g) in block.iter().zip(g) {
                            sum[i] += g;
                        }
                        aggregate.program.run(regs, block.len(), &loader(true));
                        for (&(_, j), &g) in block.iter().zip(&regs[out]) {
                            sum[j] += g;
                        }
                    }
                }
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
