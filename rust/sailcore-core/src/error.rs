//! The one error type of the core crate.
//!
//! Numbers in messages print compactly ([`Num`](sailcore_ode::Num)): `0.266` stays `0.266`,
//! `1e300` does not become 301 digits.

use sailcore_ode::{compact_numbers, Num};

/// Errors of the reduced model: bad input (named field, expected, received) or a numerical
/// failure (with the time reached).
///
/// The `t` of [`SingularMass`](Self::SingularMass), [`Callback`](Self::Callback),
/// [`Integration`](Self::Integration) and [`Interrupted`](Self::Interrupted) returned by
/// [`Simulator::run`](crate::Simulator::run) / [`step`](crate::Simulator::step) is the time
/// the simulator stands at afterwards (the time reached, s), never the stage time of the
/// failing right-hand-side evaluation.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CoreError {
    /// An argument is out of its domain.
    #[error("invalid {field}: expected {}, got {}", compact_numbers(.expected), compact_numbers(.got))]
    InvalidInput { field: String, expected: String, got: String },
    /// The mass system M(q) (Eq. 28) is singular or not positive definite.
    #[error("mass matrix not positive definite at t = {} s (q far outside the modal range?)", Num(*.t))]
    SingularMass { t: f64 },
    /// A user-supplied function (e.g. a prescribed angular velocity) failed.
    #[error("callback failed at t = {} s: {}", Num(*.t), compact_numbers(.message))]
    Callback { t: f64, message: String },
    /// The integrator failed (step-size underflow, non-finite state, too many steps).
    #[error("integration failed at t = {} s: {}", Num(*.t), compact_numbers(.reason))]
    Integration { t: f64, reason: String },
    /// The run or step was stopped by its [`Interrupt`](crate::Interrupt) hook at time `t`
    /// (s, the time reached); a run's trajectory holds every sample up to `t`, as for an
    /// integration failure.
    #[error("interrupted at t = {} s", Num(*.t))]
    Interrupted { t: f64 },
    /// A fallible allocation of `bytes` for `what` failed (see [`crate::limits`]).
    #[error("out of memory: {what} needs {} more", human_bytes(*.bytes))]
    OutOfMemory { what: String, bytes: u64 },
}

impl CoreError {
    /// The time reached (s) of a numerical failure or interruption; `None` for bad input.
    pub fn time_reached(&self) -> Option<f64> {
        match self {
            CoreError::InvalidInput { .. } | CoreError::OutOfMemory { .. } => None,
            CoreError::SingularMass { t } | CoreError::Callback { t, .. } | CoreError::Integration { t, .. } | CoreError::Interrupted { t } => Some(*t),
        }
    }

    /// The same error with its time (if it has one) set to `t_reached`, s.
    pub(crate) fn at_time(mut self, t_reached: f64) -> CoreError {
        match &mut self {
            CoreError::InvalidInput { .. } | CoreError::OutOfMemory { .. } => {}
            CoreError::SingularMass { t } | CoreError::Callback { t, .. } | CoreError::Integration { t, .. } | CoreError::Interrupted { t } => *t = t_reached,
        }
        self
    }
}

/// An [`CoreError::InvalidInput`] naming `field`, what it expected and what it got.
pub(crate) fn invalid_input(field: &str, expected: impl Into<String>, got: impl Into<String>) -> CoreError {
    CoreError::InvalidInput { field: field.to_string(), expected: expected.into(), got: got.into() }
}

/// `Ok` when `ok`, else an [`CoreError::InvalidInput`] naming `field`.
pub(crate) fn require(ok: bool, field: &str, expected: &str, got: impl std::fmt::Display) -> Result<(), CoreError> {
    if ok {
        Ok(())
    } else {
        Err(invalid_input(field, expected, got.to_string()))
    }
}

/// Run `f`, catching a panic: `Err(message)` with the panic's message (empty when its
/// payload is not text) instead of an unwind.  The one panic guard under every entry into
/// the core from outside Rust: the binding's `guarded` (a panic becomes Python's
/// `SailcoreError` "internal error ...") and the FMU's C functions (`fmi3Fatal`), where an
/// unwind across the boundary would abort the interpreter or the importer.  A panic is a
/// bug: the caller reports it as such; the state `f` touched is not trusted after it.
pub fn catch_panic<R>(f: impl FnOnce() -> R) -> Result<R, String> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)).map_err(|payload| {
        payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_default()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_print_numbers_compactly() {
        let e = CoreError::Integration { t: 1e300, reason: format!("bad value {}", -1e-300) };
        assert_eq!(e.to_string(), "integration failed at t = 1e300 s: bad value -1e-300");
        assert_eq!(CoreError::SingularMass { t: 0.266 }.to_string(), "mass matrix not positive definite at t = 0.266 s (q far outside the modal range?)");
        let e = CoreError::InvalidInput { field: "t_end".into(), expected: format!("a finite time >= t = {}", 1e300), got: format!("{}", 1e-300) };
        assert_eq!(e.to_string(), "invalid t_end: expected a finite time >= t = 1e300, got 1e-300");
        assert_eq!(CoreError::Interrupted { t: 2.5 }.to_string(), "interrupted at t = 2.5 s");
        assert_eq!(CoreError::Callback { t: 0.0, message: "boom".into() }.at_time(3.0).time_reached(), Some(3.0));
    }

    #[test]
    fn the_panic_guard_turns_a_panic_into_its_message_and_lets_the_caller_go_on() {
        assert_eq!(catch_panic(|| 7), Ok(7));
        assert_eq!(catch_panic(|| -> () { panic!("index out of bounds") }), Err("index out of bounds".to_string()));
        let k = 3;
        assert_eq!(catch_panic(|| -> () { panic!("mode {k} has no shape") }), Err("mode 3 has no shape".to_string()));
        // A payload that is not text: still caught, with no message.
        assert_eq!(catch_panic(|| -> () { std::panic::panic_any(42u8) }), Err(String::new()));
        // What the closure returns, an error included, passes through untouched.
        let r: Result<Result<(), CoreError>, String> = catch_panic(|| Err(CoreError::Interrupted { t: 1.0 }));
        assert_eq!(r, Ok(Err(CoreError::Interrupted { t: 1.0 })));
        // A real panic of the core's own arithmetic (a slice index past the end), not one
        // written for the test: caught the same way.
        let v = vec![1.0; 3];
        let i = v.len();
        let msg = catch_panic(|| v[i]).unwrap_err();
        assert!(msg.contains("index out of bounds") && msg.contains("len is 3"), "{msg}");
    }
}

/// `bytes` as a short human figure ("2.4 GB", "512 MB").
pub fn human_bytes(bytes: u64) -> String {
    let b = bytes as f64;
    if b >= 1e9 {
        format!("{:.1} GB", b / 1e9)
    } else if b >= 1e6 {
        format!("{:.1} MB", b / 1e6)
    } else {
        format!("{:.1} kB", b / 1e3)
    }
}
