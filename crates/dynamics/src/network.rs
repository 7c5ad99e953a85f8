//! Diffusive coupling over an undirected, unweighted graph: Σ_j a_ij g(x_j, x_i).

use netobs_topology::Graph;

/// The adjacency a_ij in compressed sparse rows (neighbours of node i are
/// `nbrs[offsets[i]..offsets[i + 1]]`).
#[derive(Debug, Clone, PartialEq)]
pub struct Adjacency {
    offsets: Vec<usize>,
    nbrs: Vec<usize>,
}

impl Adjacency {
    pub fn from_graph(graph: &Graph) -> Self {
        let n = graph.node_count();
        let mut offsets = Vec::with_capacity(n + 1);
        let mut nbrs = Vec::new();
        offsets.push(0);
        for i in 0..n {
            nbrs.extend_from_slice(graph.neighbors(i));
            offsets.push(nbrs.len());
        }
        Adjacency { offsets, nbrs }
    }

    pub fn nodes(&self) -> usize {
        self.offsets.len() - 1
    }

    #[inline(always)]
    pub fn neighbors(&self, i: usize) -> &[usize] {
        &self.nbrs[self.offsets[i]..self.offsets[i + 1]]
    }
}
