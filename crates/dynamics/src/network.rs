//! Diffusive coupling over a graph's arcs: Σ_j w_ij g(x_j, x_i) over the arcs
//! j → i (METHOD.md §13), in the graph's summing order.

use netobs_topology::Graph;

use crate::Scalar;

/// The arcs into each node in compressed sparse rows: node i reads
/// `sources[offsets[i]..offsets[i + 1]]` with the weights at the same places.
#[derive(Debug, Clone, PartialEq)]
pub struct Adjacency {
    offsets: Vec<usize>,
    sources: Vec<usize>,
    /// `None` on an unweighted graph (every weight 1).
    weights: Option<Vec<f64>>,
}

impl Adjacency {
    pub fn from_graph(graph: &Graph) -> Self {
        let n = graph.node_count();
        let mut offsets = Vec::with_capacity(n + 1);
        offsets.push(0);
        for i in 0..n {
            offsets.push(offsets[i] + graph.in_degree(i));
        }
        Adjacency {
            offsets,
            sources: graph.arcs().iter().map(|a| a.source).collect(),
            weights: graph
                .is_weighted()
                .then(|| graph.arcs().iter().map(|a| a.weight).collect()),
        }
    }

    pub fn nodes(&self) -> usize {
        self.offsets.len() - 1
    }

    /// The nodes node `i` reads, in summing order.
    #[inline(always)]
    pub fn sources(&self, i: usize) -> &[usize] {
        &self.sources[self.offsets[i]..self.offsets[i + 1]]
    }

    /// The weights of node `i`'s arcs (`None`: all 1), beside [`Adjacency::sources`].
    #[inline(always)]
    pub fn weights(&self, i: usize) -> Option<&[f64]> {
        self.weights.as_ref().map(|w| &w[self.offsets[i]..self.offsets[i + 1]])
    }

    /// Σ_j w_ij (v_j − v_i) over the arcs into node i, where node j's v is
    /// `state[stride · j + offset]`; the weight is left out where it is 1.
    #[inline(always)]
    pub fn diffusion<S: Scalar>(&self, i: usize, state: &[S], stride: usize, offset: usize) -> S {
        let own = state[stride * i + offset];
        let mut pull = S::constant(0.0);
        match self.weights(i) {
            None => {
                for &j in self.sources(i) {
                    pull += state[stride * j + offset] - own;
                }
            }
            Some(weights) => {
                for (&j, &w) in self.sources(i).iter().zip(weights) {
                    pull += (state[stride * j + offset] - own).scale(w);
                }
            }
        }
        pull
    }
}
