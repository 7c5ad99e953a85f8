use thiserror::Error;

/// Everything that can go wrong computing an observability measure.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ObservabilityError {
    /// A state, trajectory or pattern does not match the model's dimension.
    #[error("{what} has dimension {got}, the model has {expected} state variables")]
    Dimension {
        what: &'static str,
        expected: usize,
        got: usize,
    },
    /// No measured output was given.
    #[error("no measured state given")]
    NoOutputs,
    /// A measured state or a sparsity entry names a state that does not exist.
    #[error("state index {index} is out of range (the model has states 0..{dim})")]
    StateIndex { index: usize, dim: usize },
    /// An input or an intermediate result is infinite or NaN.
    #[error("{what} is not finite")]
    NonFinite { what: String },
    /// The sampling settings select no sample of the trajectory.
    #[error("no samples to average: {reason}")]
    Sampling { reason: String },
    /// faer's eigenvalue or singular value iteration did not converge.
    #[error("the {what} did not converge")]
    Decomposition { what: &'static str },
}

impl ObservabilityError {
    /// True when the request itself was wrong (fix the input and retry); false for
    /// numerical failures along the way.
    pub fn is_input_error(&self) -> bool {
        !matches!(
            self,
            ObservabilityError::NonFinite { .. } | ObservabilityError::Decomposition { .. }
        )
    }
}
