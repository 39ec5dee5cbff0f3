//! The one mapping of core errors onto the Python exception tree (base: `SailcoreError`).

use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyValueError};
use pyo3::prelude::*;
use sailcore_core::CoreError;

create_exception!(sailcore._core, SailcoreError, PyException, "Base class of sailcore's numerical errors.");
create_exception!(
    sailcore._core,
    IntegrationError,
    SailcoreError,
    "The integrator failed; `.t` is the time reached and `.result` the samples up to it."
);
create_exception!(sailcore._core, SingularMassError, IntegrationError, "The mass matrix M(q) (Eq. 28) lost positive definiteness.");

/// Map a core error to a Python exception: bad input → ValueError (it names the field),
/// numerical failures → the SailcoreError tree.
pub fn to_py(err: CoreError) -> PyErr {
    match err {
        CoreError::InvalidInput { .. } => PyValueError::new_err(err.to_string()),
        CoreError::SingularMass { .. } => SingularMassError::new_err(err.to_string()),
        CoreError::Integration { .. } | CoreError::Callback { .. } => IntegrationError::new_err(err.to_string()),
    }
}

/// Time reached by a numerical failure.
pub fn time_of(err: &CoreError) -> Option<f64> {
    match err {
        CoreError::SingularMass { t } | CoreError::Integration { t, .. } | CoreError::Callback { t, .. } => Some(*t),
        CoreError::InvalidInput { .. } => None,
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("SailcoreError", py.get_type::<SailcoreError>())?;
    m.add("IntegrationError", py.get_type::<IntegrationError>())?;
    m.add("SingularMassError", py.get_type::<SingularMassError>())?;
    Ok(())
}
