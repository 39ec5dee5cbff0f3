//! The one error type of the FE crate.
//!
//! Every message says what failed and where (the parameter, the analysis step, the load
//! increment, the residual reached), since it reaches the user unchanged.  The binding maps
//! [`FeError::InvalidParameter`] to an input error, [`FeError::Body`] as the core's errors,
//! anything else to "structural analysis failed".

use thiserror::Error;

/// Everything that can go wrong while building or analysing the sail model.
#[derive(Debug, Error)]
pub enum FeError {
    /// A model or analysis parameter is unknown, of the wrong kind or out of its admissible
    /// range.
    #[error("invalid parameter `{field}`: expected {}, got {}", sailcore_core::compact_numbers(.expected), sailcore_core::compact_numbers(.got))]
    InvalidParameter {
        /// Parameter name as the user spells it (the Python keyword).
        field: String,
        /// What was expected.
        expected: String,
        /// What was received.
        got: String,
    },
    /// A nonlinear static step did not converge: the load increment was halved down to the
    /// smallest allowed and Newton still failed.
    #[error(
        "static step `{step}` did not converge: the increment from load factor {converged_load_factor:.4} to \
         {load_factor:.4} failed with residual {residual:.3e} N (tolerance {tolerance:.1e} N) after {iterations} \
         Newton iterations; the increment cannot be halved further"
    )]
    NoConvergence {
        /// Which step ("pretension", "pressure", "load 0.4").
        step: String,
        /// Load factor the failing increment aimed at.
        load_factor: f64,
        /// Last load factor reached in equilibrium.
        converged_load_factor: f64,
        /// Residual 2-norm reached on the failing increment, N.
        residual: f64,
        /// Convergence tolerance on the residual 2-norm, N.
        tolerance: f64,
        /// Newton iterations spent on the failing increment.
        iterations: usize,
    },
    /// A sparse factorisation failed.
    #[error("sparse factorisation failed in {context}: {}", sailcore_core::compact_numbers(.message))]
    Factorization {
        /// Which matrix, in which step.
        context: String,
        /// The solver's message.
        message: String,
    },
    /// The eigensolver returned fewer converged pairs than asked for.
    #[error("eigensolver converged only {converged} of the {requested} requested modes in {context}")]
    Eigen {
        /// Which eigenproblem, in which step.
        context: String,
        /// Converged pairs.
        converged: usize,
        /// Requested pairs.
        requested: usize,
    },
    /// The analysis was stopped by its [`Interrupt`](sailcore_core::Interrupt) hook
    /// (polled between Newton iterations and eigensolver iterations).
    #[error("structural analysis interrupted in {step}")]
    Interrupted {
        /// Which step ("pretension", "pressure", "modes of the loaded state").
        step: String,
    },
    /// The explicit transient analysis went unstable (a non-finite state or energy), or
    /// would need more steps than allowed.
    #[error("transient analysis failed at t = {t} s: {}", sailcore_core::compact_numbers(.message))]
    Transient {
        /// Time reached, s.
        t: f64,
        /// What happened and what to change.
        message: String,
    },
    /// The core rejected the exported modal body.
    #[error("the exported modal body was rejected by the core: {0}")]
    Body(#[from] sailcore_core::CoreError),
}

impl FeError {
    /// Name the analysis step a factorisation or eigensolver failure happened in (prefixed
    /// to its context); other errors already carry their step and are returned unchanged.
    pub fn in_step(self, step: &str) -> FeError {
        match self {
            FeError::Factorization { context, message } => FeError::Factorization { context: format!("{step}: {context}"), message },
            FeError::Eigen { context, converged, requested } => FeError::Eigen { context: format!("{step}: {context}"), converged, requested },
            FeError::Interrupted { step: inner } => FeError::Interrupted { step: format!("{step}: {inner}") },
            other => other,
        }
    }
}

/// Shorthand for the crate's results.
pub type Result<T> = std::result::Result<T, FeError>;

pub(crate) fn invalid(field: &str, expected: impl Into<String>, got: impl ToString) -> FeError {
    FeError::InvalidParameter { field: field.to_string(), expected: expected.into(), got: got.to_string() }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_say_what_failed_and_where() {
        let e = FeError::NoConvergence {
            step: "pressure".into(),
            load_factor: 0.25,
            converged_load_factor: 0.2,
            residual: 3.2e-4,
            tolerance: 1e-9,
            iterations: 40,
        };
        let m = e.to_string();
        for part in ["`pressure`", "0.2000", "0.2500", "3.200e-4 N", "1.0e-9 N", "40"] {
            assert!(m.contains(part), "{m}");
        }
        let e = FeError::Eigen { context: "shift-invert Lanczos".into(), converged: 2, requested: 3 }.in_step("modes of the loaded state");
        assert_eq!(e.to_string(), "eigensolver converged only 2 of the 3 requested modes in modes of the loaded state: shift-invert Lanczos");
        let e = FeError::Factorization { context: "K_T".into(), message: "not SPD".into() }.in_step("load 0.4");
        assert_eq!(e.to_string(), "sparse factorisation failed in load 0.4: K_T: not SPD");
        let e = invalid("boom_length", "a finite value > 0", -1.0);
        assert_eq!(e.to_string(), "invalid parameter `boom_length`: expected a finite value > 0, got -1");
        let e = invalid("boom_length", "a finite value > 0", -1e300);
        assert_eq!(e.to_string(), "invalid parameter `boom_length`: expected a finite value > 0, got -1e300");
        let e = FeError::NoConvergence { step: "p".into(), load_factor: 0.5, converged_load_factor: 0.25, residual: 1e300, tolerance: 1e-9, iterations: 3 };
        assert!(e.to_string().len() < 250, "{e}");
        assert_eq!(FeError::Interrupted { step: "pretension".into() }.to_string(), "structural analysis interrupted in pretension");
    }
}
