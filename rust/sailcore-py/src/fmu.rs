//! FMUs of a model: the text files from `sailcore-fmu` and the FMU binary, built with this
//! extension (`build.rs`) and embedded in it.  Python zips them (`sailcore.fmu.build`).

use pyo3::prelude::*;
use pyo3::types::PyBytes;

use crate::errors::{guarded, to_py};
use crate::model::PyModel;

/// The FMU binary (the `sailcore-fmu` cdylib for this platform).
static BINARY: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/sailcore_fmu_binary"));

/// `(modelDescription.xml, resources/model.json, binary path in the archive, binary)` of an
/// FMU of `model` whose binary is called `model_identifier`.
#[pyfunction]
fn fmu_archive<'py>(py: Python<'py>, model: &PyModel, model_identifier: &str, model_name: &str) -> PyResult<(String, String, String, Bound<'py, PyBytes>)> {
    let inner = model.inner.clone();
    let a = guarded("fmu_archive", || py.detach(|| sailcore_fmu::archive(&inner, model_identifier, model_name)).map_err(to_py))?;
    Ok((a.model_description, a.resource, a.binary_path, PyBytes::new(py, BINARY)))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(fmu_archive, m)?)
}
