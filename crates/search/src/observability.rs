//! Observability measures of a sensor set as scores (SPEC §5): δ_o averaged along
//! the truth, the Gramian's λ_min and log det, and structural observability.

use netobs_dynamics::{SensorSet, StateLayout, Trajectory, VectorField};
use netobs_observability::{DependencyGraph, global_delta_o, gramian};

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
        })
    }

    pub fn score(&self, set: &SensorSet) -> Result<ObservabilityScores, SearchError> {
        let outputs = set.measured_states(&self.layout);
        let delta = global_delta_o(self.model, self.truth, &outputs, self.transient_steps, self.stride)?;
        let w = gramian(self.model, self.truth, &outputs, self.transient_steps..self.truth.len())?;
        Ok(ObservabilityScores {
            delta_o: delta.delta_o,
            delta_o_resolvable: delta.resolvable,
            gramian_lambda_min: w.lambda_min,
            gramian_log_det: w.log_det,
            structurally_observable: self.dependencies.check(&outputs)?.is_observable(),
        })
    }
}
