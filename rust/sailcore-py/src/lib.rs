//! `sailcore._core`: the thin pyo3 layer over sailcore-core (and sailcore-fe).  It converts
//! arrays, maps errors onto one exception tree and releases the GIL; nothing else.

use pyo3::prelude::*;

mod batch;
mod body;
mod convert;
mod errors;
mod fe;
mod simulator;

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register(m)?;
    m.add_class::<body::PyModalBody>()?;
    m.add_class::<simulator::PySimulator>()?;
    fe::register(m)?;
    batch::register(m)?;
    Ok(())
}
