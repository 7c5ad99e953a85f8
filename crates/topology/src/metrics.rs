//! Shortest path lengths toward a node and centralities, on the arcs (METHOD.md §13:
//! node i is seen by a sensor s through a path i → … → s). On an undirected graph
//! every form is the usual undirected one.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use crate::Graph;

/// How the length of a path is counted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PathLength {
    /// Hops (arcs on the path).
    #[default]
    Hops,
    /// Σ 1/|w| over the arcs: a strong coupling is a short distance.
    Weighted,
}

impl PathLength {
    pub fn name(self) -> &'static str {
        match self {
            PathLength::Hops => "hops",
            PathLength::Weighted => "weighted",
        }
    }
}

/// All-pairs shortest path lengths of a graph, n × n: entry (i, j) is the length of
/// a shortest path i → … → j along the arcs.
#[derive(Debug, Clone, PartialEq)]
pub struct DistanceMatrix {
    n: usize,
    /// Row-major; infinite where j cannot be reached from i.
    dist: Vec<f64>,
}

impl DistanceMatrix {
    /// Number of nodes n.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Length d(i, j) of a shortest path i → … → j, `None` if there is none.
    /// Panics if `i` or `j` is not below `n()`.
    pub fn get(&self, i: usize, j: usize) -> Option<f64> {
        assert!(i < self.n && j < self.n, "node ({i}, {j}) out of range 0..{}", self.n);
        Some(self.dist[i * self.n + j]).filter(|d| d.is_finite())
    }
}

const UNREACHED: u32 = u32::MAX;

/// Breadth-first search from `source` along `next`: fills `dist` (length n) and
/// leaves the reached nodes in `order`, by nondecreasing distance.
fn bfs<I: Iterator<Item = usize>>(source: usize, dist: &mut [u32], order: &mut Vec<usize>, next: impl Fn(usize) -> I) {
    dist.fill(UNREACHED);
    order.clear();
    dist[source] = 0;
    order.push(source);
    let mut head = 0;
    while let Some(&v) = order.get(head) {
        head += 1;
        for w in next(v) {
            if dist[w] == UNREACHED {
                dist[w] = dist[v] + 1;
                order.push(w);
            }
        }
    }
}

impl Graph {
    /// The nodes node `i` reads (sources of its inputs).
    fn sources(&self, i: usize) -> impl Iterator<Item = usize> + '_ {
        self.inputs(i).iter().map(|a| a.source)
    }

    /// All-pairs shortest path lengths along the arcs, counted as `length` says:
    /// a BFS (hops) or Dijkstra (1/|w|) from every node.
    pub fn distances(&self, length: PathLength) -> DistanceMatrix {
        match length {
            PathLength::Hops => self.shortest_paths(),
            PathLength::Weighted => self.weighted_shortest_paths(),
        }
    }

    /// All-pairs hop counts along the arcs by a BFS from every node: O(n·m) time,
    /// n² memory.
    pub fn shortest_paths(&self) -> DistanceMatrix {
        let n = self.node_count();
        let mut dist = vec![f64::INFINITY; n * n];
        let mut hops = vec![UNREACHED; n];
        let mut order = Vec::with_capacity(n);
        for (s, row) in dist.chunks_exact_mut(n).enumerate() {
            bfs(s, &mut hops, &mut order, |v| self.readers(v).iter().copied());
            for &v in &order {
                row[v] = f64::from(hops[v]);
            }
        }
        DistanceMatrix { n, dist }
    }

    /// All-pairs path lengths along the arcs with arc length 1/|w|, by Dijkstra.
    pub fn weighted_shortest_paths(&self) -> DistanceMatrix {
        let n = self.node_count();
        // Lengths of the arcs out of each node, by reader.
        let mut out: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n];
        for a in self.arcs() {
            out[a.source].push((a.target, 1.0 / a.weight.abs()));
        }
        let mut dist = vec![f64::INFINITY; n * n];
        let mut heap = BinaryHeap::new();
        for (s, row) in dist.chunks_exact_mut(n).enumerate() {
            row[s] = 0.0;
            heap.push(Reverse((Length(0.0), s)));
            while let Some(Reverse((Length(d), v))) = heap.pop() {
                if d > row[v] {
                    continue;
                }
                for &(w, length) in &out[v] {
                    let through = d + length;
                    if through < row[w] {
                        row[w] = through;
                        heap.push(Reverse((Length(through), w)));
                    }
                }
            }
        }
        DistanceMatrix { n, dist }
    }

    /// Hop counts on the undirected skeleton, n × n row-major, `u32::MAX` between
    /// components (the EnKF's localisation distance).
    pub fn skeleton_hops(&self) -> Vec<u32> {
        let n = self.node_count();
        let mut dist = vec![UNREACHED; n * n];
        let mut order = Vec::with_capacity(n);
        for (s, row) in dist.chunks_exact_mut(n).enumerate() {
            bfs(s, row, &mut order, |v| self.neighbors(v).iter().copied());
        }
        dist
    }

    /// In-degree centrality: the arcs into i (the nodes it reads) over n − 1 (0 when
    /// n = 1); the degree centrality on an undirected graph.
    pub fn degree_centrality(&self) -> Vec<f64> {
        let n = self.node_count();
        let scale = if n > 1 { 1.0 / (n - 1) as f64 } else { 0.0 };
        (0..n).map(|i| self.in_degree(i) as f64 * scale).collect()
    }

    /// Out-degree centrality: the arcs out of i (the nodes reading it) over n − 1.
    pub fn out_degree_centrality(&self) -> Vec<f64> {
        let n = self.node_count();
        let scale = if n > 1 { 1.0 / (n - 1) as f64 } else { 0.0 };
        (0..n).map(|i| self.out_degree(i) as f64 * scale).collect()
    }

    /// In-closeness in the Wasserman–Faust form, valid for graphs that are not
    /// strongly connected: C(i) = ((r − 1)/(n − 1)) · ((r − 1)/Σ_j d(j, i)), with r
    /// the number of nodes with a path to i (i included) and the sum over them; 0
    /// when r = 1. How near the network is to a sensor at i (networkx's closeness
    /// on a digraph); the closeness centrality on an undirected graph.
    pub fn closeness_centrality(&self) -> Vec<f64> {
        self.closeness(|v| self.sources(v))
    }

    /// Out-closeness: the same with the distances d(i, j) from i.
    pub fn out_closeness_centrality(&self) -> Vec<f64> {
        self.closeness(|v| self.readers(v).iter().copied())
    }

    fn closeness<I: Iterator<Item = usize>>(&self, next: impl Fn(usize) -> I + Copy) -> Vec<f64> {
        let n = self.node_count();
        let mut dist = vec![UNREACHED; n];
        let mut order = Vec::with_capacity(n);
        (0..n)
            .map(|s| {
                bfs(s, &mut dist, &mut order, next);
                let others = (order.len() - 1) as f64;
                if others == 0.0 {
                    return 0.0;
                }
                let total: u64 = order.iter().map(|&v| u64::from(dist[v])).sum();
                others / (n - 1) as f64 * others / total as f64
            })
            .collect()
    }

    /// Betweenness centrality by Brandes' algorithm along the arcs:
    /// B(v) = Σ_{s≠t, s,t≠v} σ_st(v)/σ_st / ((n − 1)(n − 2)), where σ_st counts the
    /// shortest paths s → … → t and σ_st(v) those through v (on an undirected graph
    /// each pair counts from both ends, which is the usual B over unordered pairs
    /// divided by (n − 1)(n − 2)/2). All 0 when n < 3. (petgraph 0.8 has no
    /// betweenness algorithm.)
    pub fn betweenness_centrality(&self) -> Vec<f64> {
        let n = self.node_count();
        let mut centrality = vec![0.0; n];
        if n < 3 {
            return centrality;
        }
        let mut dist = vec![UNREACHED; n];
        let mut order = Vec::with_capacity(n);
        let mut sigma = vec![0.0_f64; n];
        let mut delta = vec![0.0_f64; n];
        for s in 0..n {
            bfs(s, &mut dist, &mut order, |v| self.readers(v).iter().copied());
            // Path counts, in BFS order: σ_sw = Σ over predecessors v of σ_sv.
            for &w in &order {
                sigma[w] = if w == s {
                    1.0
                } else {
                    self.sources(w)
                        .filter(|&v| dist[v] != UNREACHED && dist[v] + 1 == dist[w])
                        .map(|v| sigma[v])
                        .sum()
                };
                delta[w] = 0.0;
            }
            // Dependencies, farthest first: δ_s(v) = Σ_w σ_sv/σ_sw · (1 + δ_s(w)).
            for &w in order.iter().rev() {
                for v in self.sources(w) {
                    if dist[v] != UNREACHED && dist[v] + 1 == dist[w] {
                        delta[v] += sigma[v] / sigma[w] * (1.0 + delta[w]);
                    }
                }
                if w != s {
                    centrality[w] += delta[w];
                }
            }
        }
        let scale = 1.0 / ((n - 1) * (n - 2)) as f64;
        centrality.iter_mut().for_each(|c| *c *= scale);
        centrality
    }
}

/// A finite path length, ordered for the heap.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Length(f64);

impl Eq for Length {}

impl PartialOrd for Length {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Length {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&other.0)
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
                assert_eq!(d.get(i, j), Some(i.abs_diff(j) as f64));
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
                    assert_eq!(d.get(i, j), Some(k.min(n - k) as f64), "ring{n} ({i}, {j})");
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
                assert_eq!(d.get(a, b), Some(manhattan as f64));
            }
        }
    }

    #[test]
    fn disconnected_graph_has_unreachable_pairs() {
        // Path 1–2–3 and edge 4–5.
        let two = Graph::from_edge_list("two.txt", "1 2\n2 3\n4 5\n").unwrap();
        assert_eq!(two.components(), 2);
        let d = two.shortest_paths();
        assert_eq!(d.get(0, 2), Some(2.0));
        assert_eq!(d.get(3, 4), Some(1.0));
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
        assert_eq!(g.shortest_paths().get(2, 2), Some(0.0));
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

    fn directed(text: &str) -> Graph {
        let options = crate::ReadOptions {
            directed: true,
            ..crate::ReadOptions::default()
        };
        Graph::from_edge_list_with("d", text, &options).unwrap()
    }

    #[test]
    fn directed_distances_run_along_the_arcs() {
        // 1 → 2 → 3 → 4: node 1 reaches everyone, node 4 no one.
        let chain = directed("1 2\n2 3\n3 4\n");
        let d = chain.shortest_paths();
        assert_eq!(d.get(0, 3), Some(3.0));
        assert_eq!(d.get(3, 0), None);
        assert_eq!(d.get(2, 2), Some(0.0));
        // In-closeness: node 4 is reached by 3 nodes at Σd = 6 → (3/3)(3/6); node 1 by none.
        assert_close(
            &chain.closeness_centrality(),
            &[0.0, 1.0 / 3.0 * 1.0, 2.0 / 3.0 * 2.0 / 3.0, 0.5],
        );
        assert_close(
            &chain.out_closeness_centrality(),
            &[0.5, 2.0 / 3.0 * 2.0 / 3.0, 1.0 / 3.0, 0.0],
        );
        assert_close(&chain.degree_centrality(), &[0.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0]);
        assert_close(&chain.out_degree_centrality(), &[1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0, 0.0]);
        // Ordered pairs (1, 3), (1, 4) pass node 2; (1, 4), (2, 4) pass node 3; of 3·2 = 6.
        assert_close(&chain.betweenness_centrality(), &[0.0, 2.0 / 6.0, 2.0 / 6.0, 0.0]);
        // The undirected skeleton is the chain.
        let hops = chain.skeleton_hops();
        assert_eq!((hops[3], hops[3 * 4]), (3, 3));
    }

    #[test]
    fn weighted_distances_add_inverse_weights() {
        // 1 – 2 strong (w 4), 2 – 3 weak (w 0.5), 1 – 3 w −1: the path 1–2–3 is 0.25 + 2.
        let g = Graph::from_edge_list("w", "1 2 4\n2 3 0.5\n1 3 -1\n").unwrap();
        let d = g.distances(PathLength::Weighted);
        assert_eq!(d.get(0, 1), Some(0.25));
        assert_eq!(d.get(0, 2), Some(1.0));
        assert_eq!(d.get(1, 2), Some(1.25));
        assert_eq!(g.distances(PathLength::Hops).get(1, 2), Some(1.0));
        let d = directed("1 2 2\n").distances(PathLength::Weighted);
        assert_eq!((d.get(0, 1), d.get(1, 0)), (Some(0.5), None));
    }

    /// An undirected graph and its two-arc digraph have the same metrics, bit for bit.
    #[test]
    fn both_arcs_give_the_undirected_metrics() {
        let text = "1 2\n2 3\n3 4\n4 1\n2 5\n";
        let arcs: String = text
            .lines()
            .flat_map(|l| {
                let (u, v) = l.split_once(' ').unwrap();
                [format!("{u} {v}\n"), format!("{v} {u}\n")]
            })
            .collect();
        let (u, d) = (Graph::from_edge_list("u", text).unwrap(), directed(&arcs));
        assert!(!d.is_directed());
        assert_eq!(u.shortest_paths(), d.shortest_paths());
        assert_eq!(u.closeness_centrality(), d.closeness_centrality());
        assert_eq!(u.closeness_centrality(), u.out_closeness_centrality());
        assert_eq!(u.betweenness_centrality(), d.betweenness_centrality());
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
                if d.get(w, t).is_some_and(|dw| dw + 1.0 == d.get(v, t).unwrap()) {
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
