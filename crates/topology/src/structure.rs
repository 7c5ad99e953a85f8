//! Structural observability of a network (METHOD.md §13): the strongly connected
//! components of the influence graph and the sink components a sensor set must meet.
//!
//! Information flows along the arcs j → i (node i reads node j), so a sensor at s
//! sees the nodes with a path to s. A sink component (an SCC no arc leaves) is seen
//! only from inside itself: a set that misses one is structurally unobservable
//! (Lin 1974; Liu, Slotine & Barabási, PNAS 2013). When every node has dynamics of
//! its own (each f_i depends on x_i, as in every netobs model), meeting every sink
//! component is also enough, so the minimum number of sensor nodes is the number of
//! sink components.

use petgraph::algo::tarjan_scc;
use petgraph::graph::{DiGraph, NodeIndex};

use crate::Graph;

/// The influence graph's strongly connected components and which are sinks.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Structure {
    /// Each component's nodes ascending; components ordered by their smallest node.
    components: Vec<Vec<usize>>,
    /// The component of each node.
    component_of: Vec<usize>,
    /// Indices of the sink components, ascending.
    sinks: Vec<usize>,
}

impl Structure {
    /// The components of `graph`'s arcs (an undirected graph: its connected components,
    /// every one a sink).
    pub fn of(graph: &Graph) -> Structure {
        Structure::from_arcs(graph.node_count(), graph.arcs().iter().map(|a| (a.source, a.target)))
    }

    /// The components of the arcs `(source, target)` on nodes `0..n` (each below n).
    pub fn from_arcs(n: usize, arcs: impl IntoIterator<Item = (usize, usize)> + Clone) -> Structure {
        let mut influence = DiGraph::<(), ()>::with_capacity(n, 0);
        for _ in 0..n {
            influence.add_node(());
        }
        for (source, target) in arcs.clone() {
            influence.add_edge(NodeIndex::new(source), NodeIndex::new(target), ());
        }
        let mut components: Vec<Vec<usize>> = tarjan_scc(&influence)
            .into_iter()
            .map(|c| {
                let mut c: Vec<usize> = c.into_iter().map(NodeIndex::index).collect();
                c.sort_unstable();
                c
            })
            .collect();
        components.sort_unstable_by_key(|c| c[0]);
        let mut component_of = vec![0; n];
        for (c, members) in components.iter().enumerate() {
            for &i in members {
                component_of[i] = c;
            }
        }
        let mut sink = vec![true; components.len()];
        for (source, target) in arcs {
            if component_of[source] != component_of[target] {
                sink[component_of[source]] = false;
            }
        }
        Structure {
            sinks: (0..components.len()).filter(|&c| sink[c]).collect(),
            components,
            component_of,
        }
    }

    /// Every strongly connected component, nodes ascending, by smallest node.
    pub fn components(&self) -> &[Vec<usize>] {
        &self.components
    }

    /// The component node `i` belongs to (an index into [`Structure::components`]).
    pub fn component_of(&self, i: usize) -> usize {
        self.component_of[i]
    }

    /// The sink components, by smallest node; sink `k` is the k-th of them.
    pub fn sink_components(&self) -> impl Iterator<Item = &[usize]> {
        self.sinks.iter().map(|&c| self.components[c].as_slice())
    }

    /// The fewest sensor nodes that make the network structurally observable: one
    /// per sink component.
    pub fn minimum_sensors(&self) -> usize {
        self.sinks.len()
    }

    /// One smallest observable set: the smallest node of every sink component.
    pub fn minimal_set(&self) -> Vec<usize> {
        self.sink_components().map(|c| c[0]).collect()
    }

    /// The sink components (by their number k, as in [`Structure::sink_components`])
    /// that no node of `nodes` lies in; empty when the set is structurally observable.
    pub fn missed_sinks(&self, nodes: &[usize]) -> Vec<usize> {
        self.sinks
            .iter()
            .enumerate()
            .filter(|&(_, &c)| !nodes.iter().any(|&i| self.component_of[i] == c))
            .map(|(k, _)| k)
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ReadOptions;

    fn directed(text: &str) -> Graph {
        let options = ReadOptions {
            directed: true,
            ..ReadOptions::default()
        };
        Graph::from_edge_list_with("d", text, &options).unwrap()
    }

    #[test]
    fn a_directed_chain_needs_its_last_node_and_reversed_its_first() {
        let forward = Structure::of(&directed("1 2\n2 3\n3 4\n"));
        assert_eq!(forward.components().len(), 4);
        assert_eq!(forward.minimum_sensors(), 1);
        assert_eq!(forward.minimal_set(), [3]);
        assert_eq!(forward.missed_sinks(&[0]), [0]);
        assert!(forward.missed_sinks(&[3]).is_empty());
        let backward = Structure::of(&directed("2 1\n3 2\n4 3\n"));
        assert_eq!(backward.minimal_set(), [0]);
        assert!(backward.missed_sinks(&[0]).is_empty());
    }

    #[test]
    fn undirected_components_are_each_a_sink() {
        let g = Graph::from_edge_list("two", "1 2\n2 3\n4 5\n").unwrap();
        let s = Structure::of(&g);
        assert_eq!(s.components(), [vec![0, 1, 2], vec![3, 4]]);
        assert_eq!(s.minimum_sensors(), 2);
        assert_eq!(s.minimal_set(), [0, 3]);
        assert_eq!(s.missed_sinks(&[1]), [1]);
        let chain = Structure::of(&Graph::from_spec_str("chain15").unwrap());
        assert_eq!((chain.minimum_sensors(), chain.missed_sinks(&[7]).len()), (1, 0));
    }

    #[test]
    fn two_sinks_fed_by_one_cycle() {
        // A 3-cycle 1 → 2 → 3 → 1 feeds node 4 and the pair 5 ⇄ 6; node 7 is isolated.
        let g = directed("1 2\n2 3\n3 1\n3 4\n1 5\n5 6\n6 5\n7 7\n");
        let s = Structure::of(&g);
        let sinks: Vec<&[usize]> = s.sink_components().collect();
        assert_eq!(sinks, [&[3][..], &[4, 5], &[6]]);
        assert_eq!(s.minimum_sensors(), 3);
        assert_eq!(s.minimal_set(), [3, 4, 6]);
        assert_eq!(s.missed_sinks(&[0, 5]), [0, 2]);
        assert_eq!(s.component_of(1), s.component_of(2));
    }
}
