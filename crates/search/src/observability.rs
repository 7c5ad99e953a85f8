//! Observability measures of a sensor set as scores (METHOD.md §5): δ_o averaged along
//! the truth, the Gramian's λ_min and log det, and structural observability.

use std::sync::OnceLock;

use netobs_dynamics::{SensorSet, StateLayout, Trajectory, VectorField};
use netobs_observability::{DependencyGraph, Gramian, global_delta_o, gramian, resolution};

use crate::SearchError;

/// The observability measures of one sensor set (higher is better for all).
#[derive(Debug, Clone, PartialEq)]
pub struct ObservabilityScores {
    /// Time-averaged δ_o (eigenvalue form).
    pub delta_o: f64,
    /// Whether `delta_o` is above what f64 resolves; if not it is noise.
    pub delta_o_resolvable: bool,
    pub gramian_lambda_min: f64,
    /// ln det W, `None` when W is singular to f64 precision.
    pub gramian_log_det: Option<f64>,
    pub structurally_observable: bool,
}

/// Computes [`ObservabilityScores`] along one truth trajectory.
#[derive(Debug)]
pub struct ObservabilityScorer<'a, F> {
    model: &'a F,
    truth: &'a Trajectory,
    layout: StateLayout,
    dependencies: DependencyGraph,
    transient_steps: usize,
    stride: usize,
    /// ε of [`Self::regularised_log_det`], computed on first use.
    log_det_floor: OnceLock<f64>,
}

impl<'a, F: VectorField> ObservabilityScorer<'a, F> {
    /// Samples from `transient_steps` on, every `stride`-th for δ_o; the Gramian
    /// sums every sample after the transient. Sparsity probes come from `seed`.
    pub fn new(
        model: &'a F,
        truth: &'a Trajectory,
        layout: StateLayout,
        transient_steps: usize,
        stride: usize,
        seed: u64,
    ) -> Result<Self, SearchError> {
        Ok(ObservabilityScorer {
            model,
            truth,
            layout,
            dependencies: DependencyGraph::from_field(model, seed)?,
            transient_steps,
            stride,
            log_det_floor: OnceLock::new(),
        })
    }

    pub fn score(&self, set: &SensorSet) -> Result<ObservabilityScores, SearchError> {
        let outputs = set.measured_states(&self.layout);
        let delta = global_delta_o(self.model, self.truth, &outputs, self.transient_steps, self.stride)?;
        let w = self.gramian(set)?;
        Ok(ObservabilityScores {
            delta_o: delta.delta_o,
            delta_o_resolvable: delta.resolvable,
            gramian_lambda_min: w.lambda_min,
            gramian_log_det: w.log_det,
            structurally_observable: self.dependencies.check(&outputs)?.is_observable(),
        })
    }

    /// The Gramian alone: δ_o needs Lie derivatives to order n − 1, which a network
    /// of many states does not resolve in f64, while the Gramian needs only the
    /// tangent map.
    pub fn gramian(&self, set: &SensorSet) -> Result<Gramian, SearchError> {
        let outputs = set.measured_states(&self.layout);
        Ok(gramian(
            self.model,
            self.truth,
            &outputs,
            self.transient_steps..self.truth.len(),
        )?)
    }

    /// ln det(W + εI) of the set, with one ε for every set of the truth:
    /// ε = [`resolution`](n) · λ_max(W_all), the rounding floor of the Gramian W_all
    /// of every state measured, so the sets' values compare and a singular W counts
    /// its unobservable directions at ln ε each.
    pub fn regularised_log_det(&self, set: &SensorSet) -> Result<f64, SearchError> {
        let epsilon = match self.log_det_floor.get() {
            Some(&e) => e,
            None => {
                let all: Vec<usize> = (0..self.layout.dim()).collect();
                let w = gramian(self.model, self.truth, &all, self.transient_steps..self.truth.len())?;
                *self.log_det_floor.get_or_init(|| resolution(all.len()) * w.lambda_max)
            }
        };
        Ok(self.gramian(set)?.regularised_log_det(epsilon))
    }
}

#[cfg(test)]
mod tests {
    use netobs_dynamics::VarMask;

    use super::*;
    use crate::testing::experiment;

    /// W adds over sensors, so with one ε per truth a sensor more never lowers
    /// ln det(W + εI); and ε keeps a singular W (one sensor of eight) finite.
    #[test]
    fn a_sensor_more_never_lowers_the_regularised_log_det() {
        for spec in ["er:8:0.4:1", "der:8:0.3:3", "ba:9:2:4"] {
            let (exp, _) = experiment(spec);
            let layout = exp.layout().clone();
            let scorer = ObservabilityScorer::new(exp.model(), exp.truth(), layout.clone(), 0, 10, 1).unwrap();
            let set = |nodes: &[usize]| SensorSet::new(nodes, VarMask::single(0), &layout).unwrap();
            let mut current = vec![0];
            let mut before = scorer.regularised_log_det(&set(&current)).unwrap();
            assert!(before.is_finite(), "{spec}");
            for add in [3, 5, 6] {
                current.push(add);
                let after = scorer.regularised_log_det(&set(&current)).unwrap();
                assert!(after > before, "{spec}: adding {} took {before} to {after}", add + 1);
                before = after;
            }
        }
    }
}
