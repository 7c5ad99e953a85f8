//! Graph and dynamical heuristics of a sensor set (METHOD.md §6, §13).
//!
//! With d(i, s) the length of a shortest path i → … → s along the arcs (node i is
//! seen by sensor s through it; hops, or Σ 1/|w| with [`PathLength::Weighted`]) and
//! s(i) the sensor nearest to node i (ties broken by the smallest parameter
//! mismatch):
//! - path length (p-median) Σ_i min_s d(i, s); p-center max_i min_s d(i, s);
//! - dynamical mismatch Σ_i |θ_i − θ_{s(i)}|, θ the node parameter (ω or a);
//! - the sums of the sensors' closeness and degree centralities, toward the node
//!   (in-closeness, in-degree: what a sensor reads), and on a directed graph
//!   their out-forms too;
//! - the sink components of the influence graph the set misses (structurally
//!   unobservable unless none).
//!
//! A set that some node cannot reach gets no path length, p-center or mismatch.

use netobs_topology::{DistanceMatrix, Graph, PathLength, Structure};

/// Every heuristic of one set; lower is better for the first three, higher for
/// the centrality sums.
#[derive(Debug, Clone, PartialEq)]
pub struct HeuristicScores {
    pub path_length: Option<f64>,
    pub p_center: Option<f64>,
    pub dynamical_mismatch: Option<f64>,
    pub closeness: f64,
    pub degree: f64,
    /// Out-closeness and out-degree sums, on a directed graph only.
    pub out_closeness: Option<f64>,
    pub out_degree: Option<f64>,
    /// The sink components (numbered as [`Structure::sink_components`]) with no sensor.
    pub missed_sinks: Vec<usize>,
}

/// The graph quantities the heuristics need, computed once per graph.
#[derive(Debug, Clone)]
pub struct Heuristics {
    distances: DistanceMatrix,
    closeness: Vec<f64>,
    degree: Vec<f64>,
    /// Out-forms of the centralities, on a directed graph.
    out: Option<(Vec<f64>, Vec<f64>)>,
    structure: Structure,
    parameter: Option<Vec<f64>>,
}

impl Heuristics {
    /// `parameter` is θ_i per node, if the model has one; distances count hops.
    pub fn new(graph: &Graph, parameter: Option<&[f64]>) -> Self {
        Heuristics::with_length(graph, parameter, PathLength::Hops)
    }

    /// As [`Heuristics::new`], with path lengths counted as `length` says.
    pub fn with_length(graph: &Graph, parameter: Option<&[f64]>, length: PathLength) -> Self {
        Heuristics {
            distances: graph.distances(length),
            closeness: graph.closeness_centrality(),
            degree: graph.degree_centrality(),
            out: graph
                .is_directed()
                .then(|| (graph.out_closeness_centrality(), graph.out_degree_centrality())),
            structure: Structure::of(graph),
            parameter: parameter.map(<[f64]>::to_vec),
        }
    }

    pub fn distances(&self) -> &DistanceMatrix {
        &self.distances
    }

    /// The influence graph's components and sinks.
    pub fn structure(&self) -> &Structure {
        &self.structure
    }

    /// d(i, s) and |θ_i − θ_s| for the sensor s nearest to node i (ties to the
    /// smallest mismatch); `None` when node i has no path to a sensor.
    fn nearest(&self, i: usize, nodes: &[usize]) -> Option<(f64, f64)> {
        let mut best: Option<(f64, f64)> = None;
        for &s in nodes {
            let Some(d) = self.distances.get(i, s) else {
                continue;
            };
            let m = self.parameter.as_ref().map_or(0.0, |t| (t[i] - t[s]).abs());
            if best.is_none_or(|(bd, bm)| d < bd || (d == bd && m < bm)) {
                best = Some((d, m));
            }
        }
        best
    }

    /// How far the set `nodes` is from seeing every node: the nodes with no path
    /// to a sensor, and the total path length of the others (the path length
    /// itself when the first is 0).
    pub fn coverage(&self, nodes: &[usize]) -> (usize, f64) {
        let (mut unseen, mut total) = (0, 0.0);
        for i in 0..self.distances.n() {
            match self.nearest(i, nodes) {
                Some((d, _)) => total += d,
                None => unseen += 1,
            }
        }
        (unseen, total)
    }

    /// Scores the set of sensor nodes `nodes` (0-based).
    pub fn score(&self, nodes: &[usize]) -> HeuristicScores {
        let n = self.distances.n();
        let mut total = 0.0;
        let mut worst = 0.0_f64;
        let mut mismatch = 0.0;
        let mut reachable = true;
        for i in 0..n {
            match self.nearest(i, nodes) {
                Some((d, m)) => {
                    total += d;
                    worst = worst.max(d);
                    mismatch += m;
                }
                None => reachable = false,
            }
        }
        let sum = |values: &[f64]| nodes.iter().map(|&s| values[s]).sum();
        HeuristicScores {
            path_length: reachable.then_some(total),
            p_center: reachable.then_some(worst),
            dynamical_mismatch: (reachable && self.parameter.is_some()).then_some(mismatch),
            closeness: sum(&self.closeness),
            degree: sum(&self.degree),
            out_closeness: self.out.as_ref().map(|(c, _)| sum(c)),
            out_degree: self.out.as_ref().map(|(_, d)| sum(d)),
            missed_sinks: self.structure.missed_sinks(nodes),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chain_path_length_and_center() {
        let g = Graph::from_spec_str("chain15").unwrap();
        let h = Heuristics::new(&g, None);
        // Sensors 4 and 12 (1-based): node 8 is 4 hops from both, the farthest.
        let s = h.score(&[3, 11]);
        let expect: u32 = (1..=15u32).map(|i| i.abs_diff(4).min(i.abs_diff(12))).sum();
        assert_eq!(s.path_length, Some(f64::from(expect)));
        assert_eq!(s.p_center, Some(4.0));
        assert_eq!(h.score(&[0, 14]).path_length, Some(2.0 * 21.0 + 7.0));
        assert_eq!(s.dynamical_mismatch, None);
    }

    #[test]
    fn mismatch_uses_the_nearest_sensor_and_breaks_ties_by_mismatch() {
        let g = Graph::from_spec_str("chain3").unwrap();
        let theta = [1.0, 5.0, 2.0];
        let h = Heuristics::new(&g, Some(&theta));
        // Node 2 is at distance 1 from both sensors; |5 − 2| < |5 − 1|.
        assert_eq!(h.score(&[0, 2]).dynamical_mismatch, Some(3.0));
        assert_eq!(h.score(&[1]).dynamical_mismatch, Some(4.0 + 3.0));
    }

    #[test]
    fn directed_distances_run_toward_the_sensor() {
        // 1 → 2 → 3: node 3 sees both others, node 1 sees only itself.
        let options = netobs_topology::ReadOptions {
            directed: true,
            ..netobs_topology::ReadOptions::default()
        };
        let g = Graph::from_edge_list_with("d", "1 2\n2 3\n", &options).unwrap();
        let h = Heuristics::new(&g, None);
        let last = h.score(&[2]);
        assert_eq!((last.path_length, last.p_center), (Some(3.0), Some(2.0)));
        assert!(last.missed_sinks.is_empty());
        let first = h.score(&[0]);
        assert_eq!(first.path_length, None, "nodes 2 and 3 have no path to node 1");
        assert_eq!(first.missed_sinks, [0]);
        assert_eq!((first.degree, first.out_degree), (0.0, Some(0.5)));
        assert_eq!(last.degree, 0.5);
        assert!(
            Heuristics::new(&Graph::from_spec_str("chain3").unwrap(), None)
                .score(&[0])
                .out_degree
                .is_none()
        );
        // Weighted: node 2 – node 3 is strong (length 0.25), so from node 1 it is 1.25.
        let w = Graph::from_edge_list("w", "1 2\n2 3 4\n").unwrap();
        let h = Heuristics::with_length(&w, None, PathLength::Weighted);
        assert_eq!(h.score(&[0]).path_length, Some(1.0 + 1.25));
        assert_eq!(Heuristics::new(&w, None).score(&[0]).path_length, Some(3.0));
    }

    #[test]
    fn unreachable_nodes_leave_distance_scores_undefined() {
        let g = Graph::from_edge_list("two", "1 2\n3 4\n").unwrap();
        let h = Heuristics::new(&g, None);
        assert_eq!(h.score(&[0]).path_length, None);
        assert_eq!(h.score(&[0, 2]).path_length, Some(2.0));
    }
}
