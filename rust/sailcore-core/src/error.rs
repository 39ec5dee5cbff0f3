//! The one error type of the core crate.

/// Errors of the reduced model: bad input (named field, expected, received) or a numerical
/// failure (with the time reached).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CoreError {
    /// An argument is out of its domain.
    #[error("invalid {field}: expected {expected}, got {got}")]
    InvalidInput { field: String, expected: String, got: String },
    /// The mass system M(q) (Eq. 28) is singular or not positive definite.
    #[error("mass matrix not positive definite at t = {t} s (q far outside the modal range?)")]
    SingularMass { t: f64 },
    /// A user-supplied function (e.g. a prescribed angular velocity) failed.
    #[error("callback failed at t = {t} s: {message}")]
    Callback { t: f64, message: String },
    /// The integrator failed (step-size underflow, non-finite state, too many steps).
    #[error("integration failed at t = {t} s: {reason}")]
    Integration { t: f64, reason: String },
}
