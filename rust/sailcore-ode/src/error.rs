//! The crate's one error enum, [`OdeError`], the failure type of a right-hand side,
//! [`RhsError`], and the error of the [`integrate`](crate::Stepper::integrate) driver,
//! [`IntegrateError`], which keeps the time reached and the counters.
//!
//! Normal termination (the end time reached, a callback asking to stop) is a status
//! ([`IntegrateStatus`](crate::IntegrateStatus)), never an error.

use crate::num::{compact_numbers, Num};
use crate::stats::Stats;

/// A failure of the system's right-hand side, e.g. a singular mass matrix.
///
/// The integrator turns it into [`OdeError::RhsFailure`] with the time reached.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{message}")]
pub struct RhsError {
    /// What went wrong, for a person.
    pub message: String,
}

impl RhsError {
    /// An error with the given message.
    pub fn new(message: impl Into<String>) -> Self {
        Self {
            message: message.into(),
        }
    }
}

/// Everything that can go wrong in this crate.
///
/// Numerical failures carry `t`, the time of the last accepted state (the time reached):
/// the state held by the integrator is the one at `t`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OdeError {
    /// The step size fell below `10 * ulp(t)` (scipy's `TOO_SMALL_STEP`), or below `ε` times the span
    /// to the stop time (an absolute floor that also works near t = 0): the problem is
    /// stiff, singular, or the tolerances cannot be met in floating point.
    #[error("required step size {} is less than spacing between numbers at t = {}", Num(*.h), Num(*.t))]
    StepSizeTooSmall {
        /// Time reached.
        t: f64,
        /// The step size that was too small.
        h: f64,
    },
    /// A state or derivative became NaN or infinite.
    #[error("non-finite state or derivative at t = {}", Num(*.t))]
    NonFiniteState {
        /// Time reached.
        t: f64,
    },
    /// The driver took `max_num_steps` accepted steps without reaching the end time.
    #[error("too many steps: {max_num_steps} steps taken, t = {} reached", Num(*.t))]
    TooManySteps {
        /// Time reached.
        t: f64,
        /// The limit that was hit.
        max_num_steps: usize,
    },
    /// The right-hand side returned an error.
    #[error("right-hand side failed at t = {} (time reached {}): {}", Num(*.t_eval), Num(*.t), compact_numbers(.message))]
    RhsFailure {
        /// Time reached (last accepted state).
        t: f64,
        /// Time at which the right-hand side was evaluated when it failed (a stage time,
        /// between `t` and the end of the attempted step).
        t_eval: f64,
        /// The right-hand side's message.
        message: String,
    },
    /// An option or argument is out of its domain; names the field.
    #[error("invalid `{field}`: expected {}, got {}", compact_numbers(.expected), compact_numbers(.got))]
    InvalidOption {
        /// The field or argument name, e.g. `"rtol"`.
        field: &'static str,
        /// What was expected, e.g. `"> 0"`.
        expected: String,
        /// What was received.
        got: String,
    },
    /// `step`, `integrate` or `interpolate_into` called before `init`.
    #[error("integrator not initialised: call init(t0, y0) first")]
    NotInitialised,
    /// Interpolation requested outside the last step `[t_old, t_new]`.
    #[error("t = {} outside the last step [{}, {}]", Num(*.t), Num(*.t_old), Num(*.t_new))]
    OutOfRange {
        /// Requested time.
        t: f64,
        /// Start of the last step.
        t_old: f64,
        /// End of the last step.
        t_new: f64,
    },
    /// Dense output of a method with extra interpolation stages (DOP853) was requested
    /// before [`prepare_dense`](crate::ExplicitRk::prepare_dense) was called for the step.
    #[error("dense output not prepared for the last step: call prepare_dense(sys) first")]
    DenseNotPrepared,
}

impl OdeError {
    pub(crate) fn invalid(
        field: &'static str,
        expected: impl Into<String>,
        got: impl ToString,
    ) -> Self {
        Self::InvalidOption {
            field,
            expected: expected.into(),
            got: got.to_string(),
        }
    }

    /// The time reached, for the numerical failures; `None` for usage errors.
    pub fn time_reached(&self) -> Option<f64> {
        match self {
            Self::StepSizeTooSmall { t, .. }
            | Self::NonFiniteState { t }
            | Self::TooManySteps { t, .. }
            | Self::RhsFailure { t, .. } => Some(*t),
            _ => None,
        }
    }
}

/// Failure of the [`integrate`](crate::Stepper::integrate) driver: the error, the time
/// reached and what had been done. Every output at a `t_eval` point `<= t` was delivered to
/// the callback before the failure (`n_output` of them), so the caller keeps a valid partial
/// result; the integrator still holds the state at `t`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{source} (after {n_output} outputs)")]
pub struct IntegrateError {
    /// What went wrong.
    #[source]
    pub source: OdeError,
    /// Time reached (last accepted state).
    pub t: f64,
    /// Counters of this call up to the failure.
    pub stats: Stats,
    /// Number of `t_eval` points delivered before the failure.
    pub n_output: usize,
}
