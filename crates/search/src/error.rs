use thiserror::Error;

/// What can stop a search: a bad request (see [`SearchError::is_input_error`]),
/// an interrupt, or a journal that could not be written.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SearchError {
    #[error("k `{spec}`: {reason}")]
    Size { spec: String, reason: String },
    #[error("{field} = {value}: {reason}")]
    Racing {
        field: &'static str,
        value: String,
        reason: String,
    },
    /// A stop was requested; finished work is in the journal.
    #[error("interrupted")]
    Interrupted,
    /// The journal could not keep a finished block.
    #[error("journal: {0}")]
    Journal(String),
    #[error(transparent)]
    Filter(#[from] netobs_filter::FilterError),
    #[error(transparent)]
    Dynamics(#[from] netobs_dynamics::DynamicsError),
    #[error(transparent)]
    Observability(#[from] netobs_observability::ObservabilityError),
}

impl SearchError {
    /// True when the request itself is wrong (the user can fix the input); false
    /// for an interrupt or a failed journal write, after which `--resume` continues.
    pub fn is_input_error(&self) -> bool {
        match self {
            SearchError::Size { .. } | SearchError::Racing { .. } | SearchError::Dynamics(_) => true,
            SearchError::Interrupted | SearchError::Journal(_) => false,
            SearchError::Filter(e) => e.is_input_error(),
            SearchError::Observability(e) => e.is_input_error(),
        }
    }
}
