//! Graph and dynamical heuristics of a sensor set (SPEC §6).
//!
//! With d(i, s) the shortest-path length and s(i) the sensor nearest to node i
//! (ties broken by the smallest parameter mismatch):
//! - path length (p-median) Σ_i min_s d(i, s); p-center max_i min_s d(i, s);
//! - dynamical mismatch Σ_i |θ_i − θ_{s(i)}|, θ the node parameter (ω or a);
//! - the sums of the sensors' closeness and degree centralities.
//!
//! A set that some node cannot reach gets no path length, p-center or mismatch.

use netobs_topology::{DistanceMatrix, Graph};

/// Every heuristic of one set; lower is better for the first three, higher for
/// the centrality sums.
#[derive(Debug, Clone, PartialEq)]
pub struct HeuristicScores {
    pub path_length: Option<f64>,
    pub p_center: Option<f64>,
    pub dynamical_mismatch: Option<f64>,
    pub closeness: f64,
    pub degree: f64,
}

/// The graph quantities the heuristics need, computed once per graph.
#[derive(Debug, Clone)]
pub struct Heuristics {
    distances: DistanceMatrix,
    closeness: Vec<f64>,
    degree: Vec<f64>,
    parameter: Option<Vec<f64>>,
}

impl Heuristics {
    /// `parameter` is θ_i per node, if the model has one.
    pub fn new(graph: &Graph, parameter: Option<&[f64]>) -> Self {
        Heuristics {
            distances: graph.shortest_paths(),
            closeness: graph.closeness_centrality(),
            degree: graph.degree_centrality(),
            parameter: parameter.map(<[f64]>::to_vec),
        }
    }

    pub fn distances(&self) -> &DistanceMatrix {
        &self.distances
    }

    /// Scores the set of sensor nodes `nodes` (0-based).
    pub fn score(&self, nodes: &[usize]) -> HeuristicScores {
        let n = self.distances.n();
        let mut total = 0u64;
        let mut worst = 0u32;
        let mut mismatch = 0.0;
        let mut reachable = true;
        for i in 0..n {
            let mut best: Option<(u32, f64)> = None;
            for &s in nodes {
                let Some(d) = self.distances.get(i, s) else {
                    continue;
                };
                let m = self.parameter.as_ref().map_or(0.0, |t| (t[i] - t[s]).abs());
                if best.is_none_or(|(bd, bm)| d < bd || (d == bd && m < bm)) {
                    best = Some((d, m));
                }
            }
            match best {
                Some((d, m)) => {
                    total += u64::from(d);
                    worst = worst.max(d);
                    mismatch += m;
                }
                None => reachable = false,
            }
        }
        HeuristicScores {
            path_length: reachable.then_some(total as f64),
            p_center: reachable.then_some(f64::from(worst)),
            dynamical_mismatch: (reachable && self.parameter.is_some()).then_some(mismatch),
            closeness: nodes.iter().map(|&s| self.closeness[s]).sum(),
            degree: nodes.iter().map(|&s| self.degree[s]).sum(),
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
    fn unreachable_nodes_leave_distance_scores_undefined() {
        let g = Graph::from_edge_list("two", "1 2\n3 4\n").unwrap();
        let h = Heuristics::new(&g, None);
        assert_eq!(h.score(&[0]).path_length, None);
        assert_eq!(h.score(&[0, 2]).path_length, Some(2.0));
    }
}
