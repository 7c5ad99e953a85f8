use thiserror::Error;

/// What can be wrong with a search request; all are input errors.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SearchError {
    #[error("--k `{spec}`: {reason}")]
    Size { spec: String, reason: String },
    #[error("{field} = {value}: {reason}")]
    Racing {
        field: &'static str,
        value: String,
        reason: String,
    },
    #[error(transparent)]
    Filter(#[from] netobs_filter::FilterError),
    #[error(transparent)]
    Dynamics(#[from] netobs_dynamics::DynamicsError),
    #[error(transparent)]
    Observability(#[from] netobs_observability::ObservabilityError),
}
