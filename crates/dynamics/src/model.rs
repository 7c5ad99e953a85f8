//! The closed set of models the tool runs, dispatched once per evaluation.

use rand_distr::{Distribution, StandardNormal, Uniform};

use crate::stream::{Purpose, stream};
use crate::{ChaoticSystem, FileModel, Kuramoto, RosslerNetwork, Scalar, StateLayout, VectorField};

/// Any model: a network of oscillators, a single chaotic system, or a network
/// whose node dynamics come from a model file.
#[derive(Debug, Clone, PartialEq)]
pub enum Model {
    Kuramoto(Kuramoto),
    Rossler(RosslerNetwork),
    Chaotic(ChaoticSystem),
    File(FileModel),
}

/// The node parameter that differs across nodes (ω for Kuramoto, a for Rössler,
/// a model file's `mismatch`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NodeParameter<'a> {
    pub name: &'a str,
    pub values: &'a [f64],
}

impl Model {
    /// `kuramoto`, `rossler`, the chaotic system's name, or the model file's.
    pub fn name(&self) -> &str {
        match self {
            Model::Kuramoto(_) => "kuramoto",
            Model::Rossler(_) => "rossler",
            Model::Chaotic(s) => s.name(),
            Model::File(f) => f.spec().name(),
        }
    }

    pub fn layout(&self) -> StateLayout {
        match self {
            Model::Kuramoto(k) => StateLayout::new(k.dim(), &["x"]),
            Model::Rossler(r) => StateLayout::new(r.a().len(), &["x", "y", "z"]),
            Model::Chaotic(_) => StateLayout::new(1, &["x", "y", "z"]),
            Model::File(f) => f.layout(),
        }
    }

    pub fn node_parameter(&self) -> Option<NodeParameter<'_>> {
        match self {
            Model::Kuramoto(k) => Some(NodeParameter {
                name: "omega",
                values: k.omega(),
            }),
            Model::Rossler(r) => Some(NodeParameter {
                name: "a",
                values: r.a(),
            }),
            Model::Chaotic(_) => None,
            Model::File(f) => f.mismatch().map(|(name, values)| NodeParameter { name, values }),
        }
    }

    /// Random initial state from the seed's truth stream: Kuramoto phases
    /// U(−π, π), a model file's declared distributions, every other model N(0, I).
    pub fn initial_state(&self, seed: u64) -> Vec<f64> {
        if let Model::File(f) = self {
            return f.initial_state(seed);
        }
        let mut rng = stream(seed, Purpose::Truth, &[0]);
        match self {
            Model::Kuramoto(k) => {
                let u = Uniform::new(-std::f64::consts::PI, std::f64::consts::PI).expect("valid range");
                (0..k.dim()).map(|_| u.sample(&mut rng)).collect()
            }
            _ => (0..self.dim()).map(|_| StandardNormal.sample(&mut rng)).collect(),
        }
    }
}

impl VectorField for Model {
    fn dim(&self) -> usize {
        match self {
            Model::Kuramoto(k) => k.dim(),
            Model::Rossler(r) => r.dim(),
            Model::Chaotic(s) => s.dim(),
            Model::File(f) => f.dim(),
        }
    }

    #[inline(always)]
    fn eval<S: Scalar>(&self, x: &[S], dx: &mut [S]) {
        match self {
            Model::Kuramoto(k) => k.eval(x, dx),
            Model::Rossler(r) => r.eval(x, dx),
            Model::Chaotic(s) => s.eval(x, dx),
            Model::File(f) => f.eval(x, dx),
        }
    }

    #[inline(always)]
    fn eval_with<S: Scalar>(&self, x: &[S], dx: &mut [S], scratch: &mut Vec<S>) {
        match self {
            Model::Kuramoto(k) => k.eval(x, dx),
            Model::Rossler(r) => r.eval(x, dx),
            Model::Chaotic(s) => s.eval(x, dx),
            Model::File(f) => f.eval_with(x, dx, scratch),
        }
    }
}
