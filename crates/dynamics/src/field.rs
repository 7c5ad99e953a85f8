//! The vector-field abstraction ẋ = f(x) and how its state is laid out over nodes.

use std::sync::Arc;

use crate::Scalar;

/// A continuous-time vector field ẋ = f(x), written once for every [`Scalar`].
///
/// `eval` is the required in-place form; [`VectorField::eval_alloc`] is the
/// allocating convenience built on it.
pub trait VectorField: Send + Sync {
    /// Number of state variables n.
    fn dim(&self) -> usize;

    /// Writes f(x) into `dx` (both of length [`VectorField::dim`]).
    fn eval<S: Scalar>(&self, x: &[S], dx: &mut [S]);

    /// f(x) into `dx` with `scratch` as working memory, for models that need
    /// some (a model file's registers and sums; compiled models ignore it). A
    /// caller that evaluates repeatedly keeps one `scratch` so nothing is
    /// allocated per call; [`VectorField::eval`] of such a model allocates it.
    #[inline(always)]
    fn eval_with<S: Scalar>(&self, x: &[S], dx: &mut [S], scratch: &mut Vec<S>) {
        let _ = scratch;
        self.eval(x, dx);
    }

    /// f(x) as a new vector.
    fn eval_alloc<S: Scalar>(&self, x: &[S]) -> Vec<S> {
        let mut dx = vec![S::constant(0.0); self.dim()];
        self.eval(x, &mut dx);
        dx
    }
}

/// How the state vector is split into nodes: state index = node · vars + variable.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StateLayout {
    nodes: usize,
    variables: Arc<[String]>,
}

impl StateLayout {
    pub fn new(nodes: usize, variables: &[&str]) -> Self {
        Self::with_names(nodes, variables.iter().map(|v| v.to_string()).collect())
    }
    pub fn with_names(nodes: usize, variables: Vec<String>) -> Self {
        StateLayout {
            nodes,
            variables: variables.into(),
        }
    }
    pub fn nodes(&self) -> usize {
        self.nodes
    }
    /// Variables per node, e.g. `["x"]` (Kuramoto) or `["x", "y", "z"]` (Rössler).
    pub fn variables(&self) -> &[String] {
        &self.variables
    }
    pub fn vars_per_node(&self) -> usize {
        self.variables.len()
    }
    pub fn dim(&self) -> usize {
        self.nodes * self.variables.len()
    }
    /// Index of variable `var` of node `node` (both 0-based).
    pub fn index(&self, node: usize, var: usize) -> usize {
        node * self.variables.len() + var
    }
    /// User-facing state names: `x1..xN`, or `x1,y1,z1,…`; a single node has no suffix.
    pub fn state_names(&self) -> Vec<String> {
        let mut names = Vec::with_capacity(self.dim());
        for node in 0..self.nodes {
            for var in self.variables.iter() {
                if self.nodes == 1 {
                    names.push(var.clone());
                } else {
                    names.push(format!("{var}{}", node + 1));
                }
            }
        }
        names
    }
}
