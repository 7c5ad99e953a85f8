//! The information bound as a score (METHOD.md §14): a sensor set's bound-η, the
//! posterior Cramér–Rao bound of the filter's own model along the truth,
//! normalised as η is, per node and as the mean over nodes.
//!
//! Node i's bound is √(Σ_k tr P_k,i / K) / Δx_i (P_k,i the node's block of the
//! bound's covariance, Δx_i its range), the error of node i that no estimator of
//! the model can beat in root mean square over runs; η takes medians over runs,
//! so bound-η / η, the filter's efficiency, is at most about 1.

use netobs_dynamics::{SensorSet, StateLayout, VectorField};
use netobs_filter::{Experiment, Normalization, Ranges, node_nrmse};
use netobs_observability::{Linearisation, bound_cost, information_bound};

use crate::SearchError;

/// A set's bound, per node and as their mean.
#[derive(Debug, Clone, PartialEq)]
pub struct BoundScore {
    pub eta: f64,
    pub nodes: Vec<f64>,
}

/// The bound of any sensor set along one experiment's truth: the Jacobians are
/// computed once, each set costs one Riccati recursion.
#[derive(Debug, Clone)]
pub struct BoundScorer {
    lin: Linearisation,
    sigma_w: Vec<f64>,
    sigma_v: f64,
    layout: StateLayout,
    ranges: Ranges,
}

/// Flop-equivalents of one Jacobian entry per gradient lane in the AD of f, as a
/// model file's interpreter spends them (about 40 at 2 Gflop/s: 558 states of
/// FitzHugh–Nagumo on the C. elegans connectome, 1000 steps in 95 s on the 2-core
/// AVX-512 EPYC); the built-in models spend fewer, so for them the estimate errs high.
const AD_FLOPS_PER_TERM: f64 = 40.0;

impl BoundScorer {
    /// The scorer of `experiment`'s model, truth, σ_w and σ_v, normalised as `normalization`.
    pub fn new<F: VectorField>(experiment: &Experiment<F>, normalization: Normalization) -> Result<Self, SearchError> {
        let layout = experiment.layout().clone();
        let noise = experiment.filter().sigma_w();
        Ok(BoundScorer {
            lin: Linearisation::along(experiment.model(), experiment.truth())?,
            sigma_w: (0..layout.dim()).map(|v| noise.of_state(v)).collect(),
            sigma_v: experiment.filter().sigma_v(),
            ranges: Ranges::of(experiment.truth(), &layout, normalization)?,
            layout,
        })
    }

    /// Flops of one set of `measured` states.
    pub fn cost(&self, measured: usize) -> f64 {
        bound_cost(&self.lin, measured)
    }

    /// Flops of the bound of `sets` sets of `measured` states each on `experiment`
    /// before any is computed (the Jacobians along the truth included), and the
    /// bytes the Jacobians take, from the sparsity of the Jacobian at the truth's
    /// first state. A Jacobian by forward-mode AD costs n gradient lanes through
    /// every term of f, counted as about 40 · n · nnz(J) flops per step.
    pub fn estimate<F: VectorField>(
        experiment: &Experiment<F>,
        sets: usize,
        measured: usize,
    ) -> Result<(f64, f64), SearchError> {
        let truth = experiment.truth();
        let dim = experiment.layout().dim();
        let jac = netobs_observability::jacobian(experiment.model(), truth.state(0))?;
        let nnz = (0..dim * dim).filter(|&e| jac[(e / dim, e % dim)] != 0.0).count() as f64;
        let n = dim as f64;
        let steps = truth.len().saturating_sub(1) as f64;
        let per_set = steps * (4.0 * n * nnz + 2.0 * n * n * measured as f64 + 4.0 * n * n);
        Ok((
            steps * n * (AD_FLOPS_PER_TERM * nnz + n) + sets as f64 * per_set,
            steps * (16.0 * nnz + 8.0 * n),
        ))
    }

    pub fn score(&self, set: &SensorSet) -> Result<BoundScore, SearchError> {
        let sums = information_bound(
            &self.lin,
            &self.sigma_w,
            self.sigma_v,
            &set.measured_states(&self.layout),
        )?;
        let vars = self.layout.vars_per_node();
        let nodes: Vec<f64> = (0..self.layout.nodes())
            .map(|i| node_nrmse(&sums, self.lin.steps(), i, vars, &self.ranges))
            .collect();
        Ok(BoundScore {
            eta: nodes.iter().sum::<f64>() / nodes.len() as f64,
            nodes,
        })
    }
}

#[cfg(test)]
mod tests {
    use netobs_dynamics::{SensorSet, VarMask};

    use super::*;
    use crate::testing::experiment;

    /// More information never hurts: on random graphs (directed ones too) adding a
    /// sensor never raises any node's bound, and lowers the new sensor's own.
    #[test]
    fn a_sensor_more_never_raises_the_bound() {
        for spec in ["er:8:0.4:1", "er:8:0.4:2", "der:8:0.3:3", "ba:9:2:4", "der:7:0.5:5"] {
            let (exp, _) = experiment(spec);
            let scorer = BoundScorer::new(&exp, Normalization::PerNode).unwrap();
            let layout = exp.layout().clone();
            let set = |nodes: &[usize]| SensorSet::new(nodes, VarMask::single(0), &layout).unwrap();
            let mut current: Vec<usize> = vec![0];
            let mut before = scorer.score(&set(&current)).unwrap();
            for add in [3, 5, 6] {
                current.push(add);
                let after = scorer.score(&set(&current)).unwrap();
                for (i, (a, b)) in after.nodes.iter().zip(&before.nodes).enumerate() {
                    assert!(
                        a <= &(b * (1.0 + 1e-12)),
                        "{spec}: node {} rose {b} → {a} adding {}",
                        i + 1,
                        add + 1
                    );
                }
                assert!(
                    after.nodes[add] < before.nodes[add],
                    "{spec}: the new sensor {}",
                    add + 1
                );
                assert!(after.eta < before.eta);
                before = after;
            }
        }
    }
}
