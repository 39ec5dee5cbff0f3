//! The one map of Rust errors onto the Python exception tree, and the one panic guard.
//!
//! ```text
//! Exception
//! └── SailcoreError                 base of everything sailcore raises
//!     ├── InputError (+ ValueError)  a bad argument; the message names the field
//!     ├── IntegrationError           the integrator failed; `.t` is the time reached
//!     │   └── SingularMassError      M(q) (Eq. 28) lost positive definiteness
//!     └── StructuralError            the FE analysis (statics or modes) failed
//! ```
//! `InputError` is also a `ValueError`, so `except ValueError` keeps working for bad input.


use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple, PyType};
use sailcore_core::CoreError;
use sailcore_fe::FeError;

create_exception!(sailcore._core, SailcoreError, PyException, "Base class of everything sailcore raises.");
create_exception!(
    sailcore._core,
    IntegrationError,
    SailcoreError,
    "The integrator failed; `.t` is the time reached and `.result` the samples up to it."
);
create_exception!(sailcore._core, SingularMassError, IntegrationError, "The mass matrix M(q) (Eq. 28) lost positive definiteness.");
create_exception!(
    sailcore._core,
    StructuralError,
    SailcoreError,
    "The structural (FE) analysis failed: a static step did not converge or the eigensolver failed."
);

/// `InputError(SailcoreError, ValueError)`, made at module initialisation (two bases).
static INPUT_ERROR: PyOnceLock<Py<PyType>> = PyOnceLock::new();

fn input_error_type(py: Python<'_>) -> PyResult<&Bound<'_, PyType>> {
    let ty = INPUT_ERROR.get_or_try_init(py, || -> PyResult<Py<PyType>> {
        let bases = PyTuple::new(py, [py.get_type::<SailcoreError>(), py.get_type::<PyValueError>()])?;
        let attrs = PyDict::new(py);
        attrs.set_item("__module__", "sailcore._core")?;
        attrs.set_item("__doc__", "A bad argument (also a ValueError); the message names the field, the expected and the received.")?;
        let ty = py.import("builtins")?.getattr("type")?.call1(("InputError", bases, attrs))?;
        Ok(ty.cast_into::<PyType>()?.unbind())
    })?;
    Ok(ty.bind(py))
}

/// A bad argument: `InputError` with "invalid {field}: expected {expected}, got {got}".
pub fn input_error(message: impl Into<String>) -> PyErr {
    // Numbers print compactly (Rust's `{}` writes 1e300 with 301 digits).
    let message = sailcore_core::compact_numbers(&message.into());
    Python::attach(|py| match input_error_type(py) {
        Ok(ty) => PyErr::from_type(ty.clone(), message),
        Err(e) => e,
    })
}

/// "invalid {field}: expected {expected}, got {got}" as an `InputError`.
pub fn invalid(field: &str, expected: &str, got: impl std::fmt::Display) -> PyErr {
    input_error(format!("invalid {field}: expected {expected}, got {got}"))
}

/// Every Rust error of sailcore, as the binding meets them.
pub enum Failure {
    Core(CoreError),
    Fe(FeError),
}

impl From<CoreError> for Failure {
    fn from(e: CoreError) -> Self {
        Failure::Core(e)
    }
}
impl From<FeError> for Failure {
    fn from(e: FeError) -> Self {
        Failure::Fe(e)
    }
}

/// The map: bad input → `InputError`, numerical failures → the `SailcoreError` tree, with
/// `.t` set on integration failures.
pub fn to_py(err: impl Into<Failure>) -> PyErr {
    match err.into() {
        Failure::Core(e) => {
            let message = e.to_string();
            let (py_err, t) = match e {
                CoreError::InvalidInput { .. } => (input_error(message), None),
                CoreError::SingularMass { t } => (SingularMassError::new_err(message), Some(t)),
                CoreError::Integration { t, .. } | CoreError::Callback { t, .. } => (IntegrationError::new_err(message), Some(t)),
                CoreError::Interrupted { t } => (pyo3::exceptions::PyKeyboardInterrupt::new_err(message), Some(t)),
                CoreError::OutOfMemory { .. } => (pyo3::exceptions::PyMemoryError::new_err(message), None),
            };
            if let Some(t) = t {
                Python::attach(|py| {
                    let _ = py_err.value(py).setattr("t", t);
                });
            }
            py_err
        }
        Failure::Fe(FeError::Body(c)) => to_py(c),
        Failure::Fe(e @ FeError::InvalidParameter { .. }) => input_error(e.to_string()),
        Failure::Fe(e) => StructuralError::new_err(e.to_string()),
    }
}

/// Run `f`, turning a Rust panic into `SailcoreError` ("internal error ... during {what}"):
/// the one guard of every call that enters the core ([`sailcore_core::catch_panic`], tested
/// there; the binding only names the call).
pub fn guarded<T>(what: &str, f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    sailcore_core::catch_panic(f).unwrap_or_else(|detail| Err(SailcoreError::new_err(format!("internal error: the Rust core panicked during {what} ({detail}); please report"))))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("SailcoreError", py.get_type::<SailcoreError>())?;
    m.add("InputError", input_error_type(py)?)?;
    m.add("IntegrationError", py.get_type::<IntegrationError>())?;
    m.add("SingularMassError", py.get_type::<SingularMassError>())?;
    m.add("StructuralError", py.get_type::<StructuralError>())?;
    Ok(())
}
