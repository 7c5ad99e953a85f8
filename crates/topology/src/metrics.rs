//! Shortest path lengths and centralities (unweighted, by breadth-first search).

use crate::Graph;

const UNREACHABLE: u32 = u32::MAX;

/// All-pairs shortest path lengths (hop counts) of a graph, n × n.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DistanceMatrix {
    n: usize,
    /// Row-major; `UNREACHABLE` marks pairs in different components.
    dist: Vec<u32>,
}

impl DistanceMatrix {
    /// Number of nodes n.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Length d(i, j) of a shortest path, `None` if j is unreachable from i.
    /// Panics if `i` or `j` is not below `n()`.
    pub fn get(&self, i: usize, j: usize) -> Option<u32> {
        assert!(i < self.n && j < self.n, "node ({i}, {j}) out of range 0..{}", self.n);
        Some(self.dist[i * self.n + j]).filter(|&d| d != UNREACHABLE)
    }
}

/// Breadth-first search from `source`: fills `dist` (length n) and leaves the reached
/// nodes in `order`, by nondecreasing distance.
fn bfs(graph: &Graph, source: usize, dist: &mut [u32], order: &mut Vec<usize>) {
    dist.fill(UNREACHABLE);
    order.clear();
    dist[source] = 0;
    order.push(source);
    let mut head = 0;
    while let Some(&v) = order.get(head) {
        head += 1;
        for &w in graph.neighbors(v) {
            if dist[w] == UNREACHABLE {
                dist[w] = dist[v] + 1;
                order.push(w);
            }
        }
    }
}

impl Graph {
    /// All-pairs shortest path lengths by a BFS from every node: O(n·m) time, n² memory.
    pub fn shortest_paths(&self) -> DistanceMatrix {
        let n = self.node_count();
        let mut dist = vec![UNREACHABLE; n * n];
        let mut order = Vec::with_capacity(n);
        for (s, row) in dist.chunks_exact_mut(n).enumerate() {
            bfs(self, s, row, &mut order);
        }
        DistanceMatrix { n, dist }
    }

    /// Degree centrality deg(i) / (n − 1) (0 when n = 1).
    pub fn degree_centrality(&self) -> Vec<f64> {
        let n = self.node_count();
        let scale = if n > 1 { 1.0 / (n - 1) as f64 } else { 0.0 };
        (0..n).map(|i| self.degree(i) as f64 * scale).collect()
    }

    /// Closeness centrality in the Wasserman–Faust form, valid for disconnected graphs:
    /// C(i) = ((r − 1)/(n − 1)) · ((r − 1)/Σ_j d(i, j)), with r the number of nodes
    /// reachable from i (i included) and the sum over them; 0 when r = 1.
    pub fn closeness_centrality(&self) -> Vec<f64> {
        let n = self.node_count();
        let mut dist = vec![UNREACHABLE; n];
        let mut order = Vec::with_capacity(n);
        (0..n)
            .map(|s| {
                bfs(self, s, &mut dist, &mut order);
                let others = (order.len() - 1) as f64;
                if others == 0.0 {
                    return 0.0;
                }
                let total: u64 = order.iter().map(|&v| u64::from(dist[v])).sum();
                others / (n - 1) as f64 * others / total as f64
            })
            .collect()
    }

    /// Betweenness centrality by Brandes' algorithm:
    /// B(v) = Σ_{s<t, s,t≠v} σ_st(v)/σ_st, normalised by (n − 1)(n − 2)/2, where σ_st
    /// counts shortest s–t paths and σ_st(v) those through v. All 0 when n < 3.
    /// (petgraph 0.8 has no betweenness algorithm.)
    pub fn betweenness_centrality(&self) -> Vec<f64> {
        let n = self.node_count();
        let mut centrality = vec![0.0; n];
        if n < 3 {
            return centrality;
        }
        let mut dist = vec![UNREACHABLE; n];
        let mut order = Vec::with_capacity(n);
        let mut sigma = vec![0.0_f64; n];
        let mut delta = vec![0.0_f64; n];
        for s in 0..n {
            bfs(self, s, &mut dist, &mut order);
            // Path counts, in BFS order: σ_sw = Σ over predecessors v of σ_sv.
            for &w in &order {
                sigma[w] = if w == s {
                    1.0
                } else {
                    self.neighbors(w)
                        .iter()
                        .filter(|&&v| dist[v] + 1 == dist[w])
                        .map(|&v| sigma[v])
                        .sum()
                };
                delta[w] = 0.0;
            }
            // Dependencies, farthest first: δ_s(v) = Σ_w σ_sv/σ_sw · (1 + δ_s(w)).
            // Every neighbour of a reached node is reached, so `dist` is finite here.
            for &w in order.iter().rev() {
                for &v in self.neighbors(w) {
                    if dist[v] + 1 == dist[w] {
                        delta[v] += sigma[v] / sigma[w] * (1.0 + delta[w]);
                    }
                }
                if w != s {
                    centrality[w] += delta[w];
                }
            }
        }
        // Each unordered pair was counted from both ends: halve, then divide by
        // (n − 1)(n − 2)/2.
        let scale = 1.0 / ((n - 1) * (n - 2)) as f64;
        centrality.iter_mut().for_each(|c| *c *= scale);
        centrality
    }
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::*;

    fn g(spec: &str) -> Graph {
        Graph::from_spec_str(spec).unwrap()
    }

    fn assert_close(actual: &[f64], expected: &[f64]) {
        assert_eq!(actual.len(), expected.len());
        for (i, (a, e)) in actual.iter().zip(expected).enumerate() {
            assert!((a - e).abs() < 1e-12, "node {i}: {a} vs {e} ({actual:?})");
        }
    }

    #[test]
    fn chain_distances_are_index_differences() {
        let d = g("chain9").shortest_paths();
        assert_eq!(d.n(), 9);
        for i in 0..9 {
            for j in 0..9 {
                assert_eq!(d.get(i, j), Some(i.abs_diff(j) as u32));
            }
        }
    }

    #[test]
    fn ring_distances_wrap_around() {
        for n in [3_usize, 8, 11] {
            let d = g(&format!("ring{n}")).shortest_paths();
            for i in 0..n {
                for j in 0..n {
                    let k = i.abs_diff(j);
                    assert_eq!(d.get(i, j), Some(k.min(n - k) as u32), "ring{n} ({i}, {j})");
                }
            }
        }
    }

    #[test]
    fn grid_distances_are_manhattan() {
        let d = g("grid3x4").shortest_paths();
        for a in 0_usize..12 {
            for b in 0..12 {
                let manhattan = (a / 4).abs_diff(b / 4) + (a % 4).abs_diff(b % 4);
                assert_eq!(d.get(a, b), Some(manhattan as u32));
            }
        }
    }

    #[test]
    fn disconnected_graph_has_unreachable_pairs() {
        // Path 1–2–3 and edge 4–5.
        let two = Graph::from_edge_list("two.txt", "1 2\n2 3\n4 5\n").unwrap();
        assert_eq!(two.components(), 2);
        let d = two.shortest_paths();
        assert_eq!(d.get(0, 2), Some(2));
        assert_eq!(d.get(3, 4), Some(1));
        assert_eq!(d.get(0, 3), None);
        assert_eq!(d.get(4, 1), None);
        // Closeness: node 1 reaches r = 3 with Σd = 3 → (2/4)(2/3); node 2: (2/4)(2/2);
        // nodes 4, 5: (1/4)(1/1).
        assert_close(&two.closeness_centrality(), &[1.0 / 3.0, 0.5, 1.0 / 3.0, 0.25, 0.25]);
        // Node 2 lies on the 1–3 path; 6 pairs in all.
        assert_close(&two.betweenness_centrality(), &[0.0, 1.0 / 6.0, 0.0, 0.0, 0.0]);
    }

    #[test]
    fn isolated_node_scores_zero() {
        let g = Graph::from_edges("iso", 3, &[(0, 1)]).unwrap();
        assert_eq!(g.shortest_paths().get(2, 2), Some(0));
        assert_eq!(g.shortest_paths().get(2, 0), None);
        assert_close(&g.closeness_centrality(), &[0.5, 0.5, 0.0]);
        assert_close(&g.degree_centrality(), &[0.5, 0.5, 0.0]);
        assert_close(&g.betweenness_centrality(), &[0.0, 0.0, 0.0]);
    }

    #[test]
    fn star_hub_carries_every_path() {
        let s = g("star6");
        let mut expected = vec![0.0; 6];
        expected[0] = 1.0;
        assert_close(&s.betweenness_centrality(), &expected);
        let mut degree = vec![0.2; 6];
        degree[0] = 1.0;
        assert_close(&s.degree_centrality(), &degree);
        // Leaves: distances 1 + 2·4 = 9 → 5/9.
        let mut closeness = vec![5.0 / 9.0; 6];
        closeness[0] = 1.0;
        assert_close(&s.closeness_centrality(), &closeness);
    }

    #[test]
    fn chain5_centralities_by_hand() {
        let c = g("chain5");
        // Σd: node 1 → 1+2+3+4 = 10, node 2 → 1+1+2+3 = 7, node 3 → 2+1+1+2 = 6; C = 4/Σd.
        assert_close(&c.closeness_centrality(), &[0.4, 4.0 / 7.0, 2.0 / 3.0, 4.0 / 7.0, 0.4]);
        // Node 2 is inside 3 of the 6 pairs avoiding it, node 3 inside 4.
        assert_close(&c.betweenness_centrality(), &[0.0, 0.5, 2.0 / 3.0, 0.5, 0.0]);
        assert_close(&c.degree_centrality(), &[0.25, 0.5, 0.5, 0.5, 0.25]);
    }

    #[test]
    fn betweenness_splits_over_equal_paths() {
        // In a 4-cycle, the two opposite pairs each have 2 shortest paths, one through
        // each of the other nodes: B = (1/2)/3.
        assert_close(&g("ring4").betweenness_centrality(), &[1.0 / 6.0; 4]);
        assert_close(&g("complete5").betweenness_centrality(), &[0.0; 5]);
        assert_close(&g("chain2").betweenness_centrality(), &[0.0; 2]);
        assert_close(&g("chain1").closeness_centrality(), &[0.0]);
        assert_close(&g("chain1").degree_centrality(), &[0.0]);
    }

    /// Betweenness by enumerating every shortest path (tiny graphs only).
    fn betweenness_by_enumeration(g: &Graph) -> Vec<f64> {
        fn walk(g: &Graph, d: &DistanceMatrix, t: usize, path: &mut Vec<usize>, out: &mut Vec<Vec<usize>>) {
            let v = *path.last().unwrap();
            if v == t {
                out.push(path.clone());
                return;
            }
            for &w in g.neighbors(v) {
                if d.get(w, t).is_some_and(|dw| dw + 1 == d.get(v, t).unwrap()) {
                    path.push(w);
                    walk(g, d, t, path, out);
                    path.pop();
                }
            }
        }
        let n = g.node_count();
        let d = g.shortest_paths();
        let mut b = vec![0.0; n];
        for s in 0..n {
            for t in s + 1..n {
                if d.get(s, t).is_none() {
                    continue;
                }
                let mut paths = Vec::new();
                walk(g, &d, t, &mut vec![s], &mut paths);
                for p in &paths {
                    for &v in &p[1..p.len() - 1] {
                        b[v] += 1.0 / paths.len() as f64;
                    }
                }
            }
        }
        let pairs = ((n - 1) * (n - 2)) as f64 / 2.0;
        b.iter().map(|x| x / pairs).collect()
    }

    proptest! {
        #[test]
        fn brandes_matches_path_enumeration(
            n in 3_usize..9,
            raw in proptest::collection::vec((0_usize..9, 0_usize..9), 0..20),
        ) {
            let edges: Vec<_> = raw.iter().map(|&(a, b)| (a % n, b % n)).collect();
            let g = Graph::from_edges("random", n, &edges).unwrap();
            let fast = g.betweenness_centrality();
            let slow = betweenness_by_enumeration(&g);
            for (f, s) in fast.iter().zip(&slow) {
                prop_assert!((f - s).abs() < 1e-12, "{:?} vs {:?}", fast, slow);
            }
        }
    }
}
