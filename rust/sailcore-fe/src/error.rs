//! The one error type of the FE crate.

use thiserror::Error;

/// Everything that can go wrong while building or analysing the sail model.
#[derive(Debug, Error)]
pub enum FeError {
    /// A model or analysis parameter is out of its admissible range.
    #[error("invalid parameter `{field}`: expected {expected}, got {got}")]
    InvalidParameter {
        /// Parameter name as the user spells it (the Python keyword).
        field: String,
        /// What was expected.
        expected: String,
        /// What was received.
        got: String,
    },
    /// The nonlinear static solution did not converge.
    #[error("static step `{step}` did not converge at load factor {load_factor}: residual {residual:.3e} N after {iterations} iterations")]
    NoConvergence {
        /// Which step ("pretension", "pressure").
        step: String,
        /// Load factor of the increment that failed.
        load_factor: f64,
        /// Residual 2-norm reached, N.
        residual: f64,
        /// Newton iterations spent on the failing increment.
        iterations: usize,
    },
    /// A sparse factorisation failed (the shifted tangent is not positive definite).
    #[error("sparse factorisation failed in {context}: {message}")]
    Factorization {
        /// Where it happened.
        context: String,
        /// The solver's message.
        message: String,
    },
    /// The eigensolver returned fewer converged pairs than asked for.
    #[error("eigensolver converged {converged} of {requested} modes")]
    Eigen {
        /// Converged pairs.
        converged: usize,
        /// Requested pairs.
        requested: usize,
    },
    /// The core rejected the exported modal body.
    #[error("modal body rejected by the core: {0}")]
    Body(#[from] sailcore_core::CoreError),
}

/// Shorthand for the crate's results.
pub type Result<T> = std::result::Result<T, FeError>;

pub(crate) fn invalid(field: &str, expected: impl Into<String>, got: impl ToString) -> FeError {
    FeError::InvalidParameter { field: field.to_string(), expected: expected.into(), got: got.to_string() }
}
