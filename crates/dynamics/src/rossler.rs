//! Rössler network (METHOD.md §2.2), three states (x_i, y_i, z_i) per node:
//! ẋ_i = −y_i − z_i, ẏ_i = x_i + a_i y_i, ż_i = b_i + z_i (x_i − c_i),
//! plus ρ Σ_j w_ij (v_j − v_i) over the arcs j → i on the coupled variable
//! v ∈ {x, y, z}.

use netobs_topology::Graph;

use crate::network::Adjacency;
use crate::{DynamicsError, Scalar, VectorField};

/// Which of a node's variables carries the diffusive coupling.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CouplingVariable {
    X,
    #[default]
    Y,
    Z,
}

impl CouplingVariable {
    pub fn index(self) -> usize {
        match self {
            CouplingVariable::X => 0,
            CouplingVariable::Y => 1,
            CouplingVariable::Z => 2,
        }
    }
    pub fn name(self) -> &'static str {
        ["x", "y", "z"][self.index()]
    }
}

impl std::str::FromStr for CouplingVariable {
    type Err = DynamicsError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "x" => Ok(CouplingVariable::X),
            "y" => Ok(CouplingVariable::Y),
            "z" => Ok(CouplingVariable::Z),
            _ => Err(DynamicsError::parameter("couple", s, "expected one of x, y, z")),
        }
    }
}

/// Unchecked Rössler-network settings.
#[derive(Debug, Clone, PartialEq)]
pub struct RosslerParams {
    /// Coupling strength ρ.
    pub coupling: f64,
    pub couple: CouplingVariable,
    /// a_i is spread evenly over this interval, node 1 getting the first end.
    pub a_range: (f64, f64),
    pub b: f64,
    pub c: f64,
}

impl Default for RosslerParams {
    fn default() -> Self {
        RosslerParams {
            coupling: 0.1,
            couple: CouplingVariable::Y,
            a_range: (0.388, 0.408),
            b: 2.0,
            c: 4.0,
        }
    }
}

impl RosslerParams {
    pub fn check(&self, graph: &Graph) -> Result<RosslerNetwork, DynamicsError> {
        for (field, v) in [
            ("coupling", self.coupling),
            ("a_min", self.a_range.0),
            ("a_max", self.a_range.1),
            ("b", self.b),
            ("c", self.c),
        ] {
            if !v.is_finite() {
                return Err(DynamicsError::parameter(field, v, "must be finite"));
            }
        }
        let n = graph.node_count();
        let (lo, hi) = self.a_range;
        let a = (0..n)
            .map(|i| {
                if n == 1 {
                    lo
                } else {
                    lo + (hi - lo) * i as f64 / (n - 1) as f64
                }
            })
            .collect();
        Ok(RosslerNetwork {
            a,
            b: self.b,
            c: self.c,
            coupling: self.coupling,
            couple: self.couple,
            adjacency: Adjacency::from_graph(graph),
        })
    }
}

/// A checked Rössler network.
#[derive(Debug, Clone, PartialEq)]
pub struct RosslerNetwork {
    a: Vec<f64>,
    b: f64,
    c: f64,
    coupling: f64,
    couple: CouplingVariable,
    adjacency: Adjacency,
}

impl RosslerNetwork {
    /// The node parameters a_i.
    pub fn a(&self) -> &[f64] {
        &self.a
    }
    pub fn couple(&self) -> CouplingVariable {
        self.couple
    }
}

impl VectorField for RosslerNetwork {
    fn dim(&self) -> usize {
        3 * self.a.len()
    }

    #[inline(always)]
    fn eval<S: Scalar>(&self, s: &[S], ds: &mut [S]) {
        let v = self.couple.index();
        for i in 0..self.a.len() {
            let (x, y, z) = (s[3 * i], s[3 * i + 1], s[3 * i + 2]);
            ds[3 * i] = -y - z;
            ds[3 * i + 1] = x + y.scale(self.a[i]);
            ds[3 * i + 2] = S::constant(self.b) + z * (x - S::constant(self.c));
            ds[3 * i + v] += self.adjacency.diffusion(i, s, 3, v).scale(self.coupling);
        }
    }
}
