use thiserror::Error;

/// What can stop a filter or a Monte Carlo evaluation from starting.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum FilterError {
    /// A setting is outside its domain; fix the input and retry.
    #[error("{field} = {value}: {reason}")]
    Parameter {
        field: &'static str,
        value: String,
        reason: String,
    },
    /// The truth of a node does not vary, so its error cannot be normalised by its range.
    #[error(
        "the true state of node {node} is constant over the horizon, so per-node normalisation is undefined; use normalize = global"
    )]
    ConstantTruth { node: usize },
    /// The worker pool could not be built (a resource problem, not an input error).
    #[error("cannot start {threads} worker threads: {reason}")]
    ThreadPool { threads: usize, reason: String },
}

impl FilterError {
    pub(crate) fn parameter(field: &'static str, value: impl ToString, reason: impl Into<String>) -> Self {
        FilterError::Parameter {
            field,
            value: value.to_string(),
            reason: reason.into(),
        }
    }

    /// True when changing the input can fix it.
    pub fn is_input_error(&self) -> bool {
        !matches!(self, FilterError::ThreadPool { .. })
    }
}
