//! The crate's error type.

/// Why a graph could not be made. Every message is one line and names its source.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum TopologyError {
    /// A graph spec string is malformed or its parameters are out of range.
    #[error("graph spec `{}`: {reason}", .spec.escape_debug())]
    Spec {
        /// The spec as given (trimmed).
        spec: String,
        /// What is wrong.
        reason: String,
    },
    /// One line of an edge list is wrong.
    #[error("edge list `{name}` line {line}: {reason}")]
    EdgeListLine {
        /// The edge list's name (usually its path).
        name: String,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        reason: String,
    },
    /// An edge list as a whole is unusable (no edges at all, only self-loops).
    #[error("edge list `{name}`: {reason}")]
    EdgeList {
        /// The edge list's name (usually its path).
        name: String,
        /// What is wrong.
        reason: String,
    },
    /// Edges handed to [`crate::Graph::from_edges`] are invalid.
    #[error("graph `{name}`: {reason}")]
    Edges {
        /// The graph's name.
        name: String,
        /// What is wrong.
        reason: String,
    },
}
