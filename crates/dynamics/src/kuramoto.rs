//! Kuramoto network: ẋ_i = ω_i + ρ Σ_j w_ij sin(x_j − x_i) over the arcs j → i
//! (METHOD.md §2.1, §13).

use netobs_topology::Graph;
use rand_distr::{Distribution, Normal};

use crate::stream::{Purpose, stream};
use crate::{DynamicsError, Scalar, VectorField};

/// The study's natural frequencies, used for N ≤ 15 unless another choice is made.
pub const REFERENCE_OMEGA: [f64; 15] = [
    1.01552909768905,
    0.964845255242351,
    1.02175765727282,
    1.04759202408593,
    1.03145553401186,
    1.00232118227177,
    0.991525174499286,
    1.02151864750354,
    0.962676618094108,
    0.974474944611283,
    0.960118509058552,
    1.00209740946814,
    1.03754952446796,
    1.04965678624317,
    1.01596094244534,
];

/// How the natural frequencies ω are chosen.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Frequencies {
    /// The reference draw for N ≤ 15, otherwise ω_i ~ N(1, 0.03²) from the seed.
    #[default]
    Reference,
    /// The default frequencies sorted ascending along the node order.
    Sorted,
    /// The default frequencies arranged unimodally: ascending to the largest in the
    /// middle node, then descending.
    Unimodal,
    /// ω_i ~ N(1, 0.03²) from the seed, whatever N.
    Random,
    /// Given explicitly, one per node.
    Explicit(Vec<f64>),
}

/// Unchecked Kuramoto settings; [`KuramotoParams::check`] turns them into a model.
#[derive(Debug, Clone, PartialEq)]
pub struct KuramotoParams {
    /// Coupling strength ρ.
    pub coupling: f64,
    pub frequencies: Frequencies,
}

impl Default for KuramotoParams {
    fn default() -> Self {
        KuramotoParams {
            coupling: 0.1,
            frequencies: Frequencies::Reference,
        }
    }
}

impl KuramotoParams {
    /// Validates the settings on `graph`; random frequencies come from `seed`.
    pub fn check(&self, graph: &Graph, seed: u64) -> Result<Kuramoto, DynamicsError> {
        let n = graph.node_count();
        if !self.coupling.is_finite() {
            return Err(DynamicsError::parameter("coupling", self.coupling, "must be finite"));
        }
        let omega = match &self.frequencies {
            Frequencies::Reference => default_omega(n, seed),
            Frequencies::Sorted => sorted(default_omega(n, seed)),
            Frequencies::Unimodal => unimodal(default_omega(n, seed)),
            Frequencies::Random => random_omega(n, seed),
            Frequencies::Explicit(w) => {
                if w.len() != n {
                    return Err(DynamicsError::parameter(
                        "omega",
                        format!("{} values", w.len()),
                        format!("the graph has {n} nodes, give one frequency per node"),
                    ));
                }
                if let Some(bad) = w.iter().find(|v| !v.is_finite()) {
                    return Err(DynamicsError::parameter("omega", bad, "frequencies must be finite"));
                }
                w.clone()
            }
        };
        // Contributions in summing order: every pair (both ends), then every lone
        // arc (its target only); a node's sum starts at its first and is finished
        // at its last.
        let pairs = graph.pairs();
        let lone: Vec<(usize, usize, f64)> = graph
            .lone_arcs()
            .iter()
            .map(|&a| {
                let arc = graph.arcs()[a];
                (arc.target, arc.source, arc.weight)
            })
            .collect();
        let (mut first, mut last) = (vec![None; n], vec![None; n]);
        let touches = pairs
            .iter()
            .enumerate()
            .flat_map(|(c, p)| [(p.a, c), (p.b, c)])
            .chain(lone.iter().enumerate().map(|(c, l)| (l.0, pairs.len() + c)));
        for (node, c) in touches {
            first[node].get_or_insert(c);
            last[node] = Some(c);
        }
        let end = |node: usize, c: usize| EdgeEnd {
            node,
            first: first[node] == Some(c),
            last: last[node] == Some(c),
            omega: omega[node],
        };
        let ends = pairs
            .iter()
            .enumerate()
            .map(|(c, p)| [end(p.a, c), end(p.b, c)])
            .collect();
        let arcs = lone
            .iter()
            .enumerate()
            .map(|(c, &(target, source, weight))| LoneArc {
                end: end(target, pairs.len() + c),
                source,
                weight,
            })
            .collect();
        let isolated = (0..n).filter(|&i| last[i].is_none()).collect();
        Ok(Kuramoto {
            omega,
            coupling: self.coupling,
            ends,
            weights: graph.is_weighted().then(|| pairs.iter().map(|p| p.weight).collect()),
            arcs,
            isolated,
        })
    }
}

fn default_omega(n: usize, seed: u64) -> Vec<f64> {
    if n <= REFERENCE_OMEGA.len() {
        REFERENCE_OMEGA[..n].to_vec()
    } else {
        random_omega(n, seed)
    }
}

fn random_omega(n: usize, seed: u64) -> Vec<f64> {
    let mut rng = stream(seed, Purpose::Frequencies, &[n as u64]);
    let normal = Normal::new(1.0, 0.03).expect("valid normal");
    (0..n).map(|_| normal.sample(&mut rng)).collect()
}

fn sorted(mut w: Vec<f64>) -> Vec<f64> {
    w.sort_by(f64::total_cmp);
    w
}

/// Every other sorted value goes up the left half, the rest come down the right.
pub(crate) fn unimodal(w: Vec<f64>) -> Vec<f64> {
    let s = sorted(w);
    let up = s.iter().step_by(2).copied();
    let down: Vec<f64> = s.iter().skip(1).step_by(2).copied().collect();
    up.chain(down.into_iter().rev()).collect()
}

/// A checked Kuramoto network.
#[derive(Debug, Clone, PartialEq)]
pub struct Kuramoto {
    omega: Vec<f64>,
    coupling: f64,
    /// The two ends (a, b), a < b, of every pair of opposite arcs with one weight,
    /// in the graph's pair order.
    ends: Vec<[EdgeEnd; 2]>,
    /// The pairs' weights on a weighted graph (`None`: every weight is 1).
    weights: Option<Vec<f64>>,
    /// Arcs without an equal opposite, in the graph's order.
    arcs: Vec<LoneArc>,
    /// Nodes no arc enters.
    isolated: Vec<usize>,
}

impl Kuramoto {
    /// Natural frequencies ω_i.
    pub fn omega(&self) -> &[f64] {
        &self.omega
    }
    pub fn coupling(&self) -> f64 {
        self.coupling
    }
}

impl VectorField for Kuramoto {
    fn dim(&self) -> usize {
        self.omega.len()
    }

    /// One sine per pair of opposite arcs with one weight: s = w sin(x_b − x_a)
    /// pulls x_a by +s and x_b by −s, since sin is odd; then one per lone arc,
    /// into its target. A node's sum starts at its first contribution and its
    /// ẋ = ω + ρ Σ is formed at its last, so each edge loads and stores each of
    /// its ends once (a pass over the nodes of their own was vectorised by the
    /// compiler across nodes, with a gather and a scatter per lane, and cost as
    /// much as the sines). An unweighted graph multiplies by no weight.
    #[inline(always)]
    fn eval<S: Scalar>(&self, x: &[S], dx: &mut [S]) {
        let coupling = self.coupling;
        for &i in &self.isolated {
            dx[i] = EdgeEnd::finish(S::constant(0.0), self.omega[i], coupling);
        }
        match &self.weights {
            None => {
                for [a, b] in &self.ends {
                    let s = (x[b.node] - x[a.node]).sin();
                    a.add(dx, s, coupling);
                    b.add(dx, -s, coupling);
                }
            }
            Some(weights) => {
                for ([a, b], &w) in self.ends.iter().zip(weights) {
                    let s = (x[b.node] - x[a.node]).sin().scale(w);
                    a.add(dx, s, coupling);
                    b.add(dx, -s, coupling);
                }
            }
        }
        for LoneArc { end, source, weight } in &self.arcs {
            end.add(dx, (x[*source] - x[end.node]).sin().scale(*weight), coupling);
        }
    }
}

/// An arc without an equal opposite: its target's end, its source, its weight.
#[derive(Debug, Clone, Copy, PartialEq)]
struct LoneArc {
    end: EdgeEnd,
    source: usize,
    weight: f64,
}

/// One end of an edge: its node, whether the edge is the node's first and
/// last in edge order, and the node's ω (read where its ẋ is formed).
#[derive(Debug, Clone, Copy, PartialEq)]
struct EdgeEnd {
    node: usize,
    first: bool,
    last: bool,
    omega: f64,
}

impl EdgeEnd {
    /// Adds the edge's contribution `s` to the node's running sum in `dx` (which
    /// it starts at the node's first edge) and forms ẋ = ω + ρ Σ at its last.
    /// A function, not a closure of `eval`: an outlined closure is compiled for
    /// the baseline CPU, outside the filter step's AVX-512 or AVX2 version.
    #[inline(always)]
    fn add<S: Scalar>(&self, dx: &mut [S], s: S, coupling: f64) {
        let sum = if self.first { S::constant(0.0) } else { dx[self.node] } + s;
        dx[self.node] = if self.last {
            Self::finish(sum, self.omega, coupling)
        } else {
            sum
        };
    }

    /// ẋ = ω + ρ Σ.
    #[inline(always)]
    fn finish<S: Scalar>(sum: S, omega: f64, coupling: f64) -> S {
        S::constant(omega) + sum.scale(coupling)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unimodal_peaks_in_the_middle() {
        let w = unimodal(vec![5.0, 1.0, 4.0, 2.0, 3.0]);
        assert_eq!(w, vec![1.0, 3.0, 5.0, 4.0, 2.0]);
        let w = unimodal(vec![1.0, 2.0, 3.0, 4.0]);
        assert_eq!(w, vec![1.0, 3.0, 4.0, 2.0]);
    }

    #[test]
    fn reference_frequencies_for_small_networks_random_for_large() {
        let g = Graph::from_spec_str("chain4").unwrap();
        let k = KuramotoParams::default().check(&g, 1).unwrap();
        assert_eq!(k.omega(), &REFERENCE_OMEGA[..4]);
        let g = Graph::from_spec_str("chain40").unwrap();
        let a = KuramotoParams::default().check(&g, 1).unwrap();
        let b = KuramotoParams::default().check(&g, 2).unwrap();
        assert_ne!(a.omega(), b.omega());
        let mean = a.omega().iter().sum::<f64>() / 40.0;
        assert!((mean - 1.0).abs() < 0.03, "mean {mean}");
    }

    /// The one-pass eval gives exactly the bits of the plain two passes (sum the
    /// edge sines, then ω + ρ Σ for every node), isolated nodes included.
    #[test]
    fn eval_equals_the_two_pass_formula_bit_for_bit() {
        let text = "1 2\n2 3\n1 3\n4 6\n";
        let g = Graph::from_edge_list("test", text).unwrap();
        let k = KuramotoParams {
            coupling: 0.37,
            frequencies: Frequencies::Explicit(vec![1.0, 0.9, 1.1, 1.2, 0.8, 1.05]),
        }
        .check(&g, 0)
        .unwrap();
        let x = [0.3, -1.2, 2.5, 0.1, 7.0, -0.4];
        let mut two_pass = [0.0; 6];
        for &(i, j) in g.edges() {
            let s = (x[j] - x[i]).sin();
            two_pass[i] += s;
            two_pass[j] -= s;
        }
        for (d, w) in two_pass.iter_mut().zip(k.omega()) {
            *d = w + 0.37 * *d;
        }
        let got = k.eval_alloc(&x);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&got), bits(&two_pass));
        assert_eq!(got[4], 0.8, "node 5 has no edges");
    }

    #[test]
    fn explicit_frequencies_must_match_node_count() {
        let g = Graph::from_spec_str("chain3").unwrap();
        let p = KuramotoParams {
            frequencies: Frequencies::Explicit(vec![1.0, 2.0]),
            ..KuramotoParams::default()
        };
        let err = p.check(&g, 0).unwrap_err().to_string();
        assert!(err.contains("omega") && err.contains("3 nodes"), "{err}");
    }
}
