use thiserror::Error;

/// Everything that can be wrong with a model, a sensor set or an integration request.
///
/// All variants are input errors: the caller can fix the input and retry.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum DynamicsError {
    /// A numeric parameter is outside its domain.
    #[error("{field} = {}: {reason}", shown(.value))]
    Parameter {
        field: &'static str,
        value: String,
        reason: String,
    },
    /// A sensor specification cannot be used.
    #[error("sensors `{}`: {reason}", shown(.spec))]
    Sensors { spec: String, reason: String },
    /// A model file cannot be used: where and why.
    #[error("model file `{}` line {line}, column {column}: {reason}", shown(.file))]
    ModelFile {
        file: String,
        line: usize,
        column: usize,
        reason: String,
    },
    /// A measured-variable specification (`y`, `xz`, …) cannot be used.
    #[error("measure `{}`: {reason}", shown(.spec))]
    Measure { spec: String, reason: String },
}

impl DynamicsError {
    pub(crate) fn parameter(field: &'static str, value: impl ToString, reason: impl Into<String>) -> Self {
        DynamicsError::Parameter {
            field,
            value: value.to_string(),
            reason: reason.into(),
        }
    }
}

pub(crate) use netobs_topology::shown;
