//! `sailcore._core`: the thin pyo3 layer over sailcore-core and sailcore-fe.  It hands out
//! typed handles of the core's objects (ModalBody, loads, Model, Simulator, Trajectory,
//! SquareSail, StructuralResult), converts arrays, maps errors onto one exception tree and
//! releases the GIL; the physics stays in the Rust crates.

use pyo3::prelude::*;

mod batch;
mod body;
mod convert;
mod errors;
mod examples;
mod fe;
mod fmu;
mod linear;
mod loads;
mod model;
mod options;
mod signals;
mod simulator;
mod state;
mod trajectory;

/// Body → inertial rotation matrices A (T, 3, 3) of unit Euler parameters (T, 4)
/// (λ0, λ1, λ2, λ3) — the core's own attitude matrix, for plots and post-processing.
#[pyfunction]
fn attitude_matrices<'py>(py: Python<'py>, quaternions: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    let (q, shape) = convert::read_array("quaternions", quaternions, &[None, Some(4)])?;
    let mut out = Vec::with_capacity(shape[0] * 9);
    for l in q.chunks_exact(4) {
        let a = sailcore_core::scalar::attitude_matrix(l);
        for r in 0..3 {
            for c in 0..3 {
                out.push(a[(r, c)]);
            }
        }
    }
    convert::array(py, out, &[shape[0], 3, 3])
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register(m)?;
    m.add("PAPER_PRESSURE", sailcore_core::PAPER_PRESSURE)?;
    m.add("SOLAR_LUMINOSITY", sailcore_core::SOLAR_LUMINOSITY)?;
    m.add("SPEED_OF_LIGHT", sailcore_core::SPEED_OF_LIGHT)?;
    m.add_class::<body::PyModalBody>()?;
    m.add_class::<body::PyMassProperties>()?;
    m.add_class::<loads::PySolarPressure>()?;
    m.add_class::<loads::PyPointForce>()?;
    m.add_class::<loads::PyStiffnessTable>()?;
    m.add_class::<model::PyModel>()?;
    m.add_class::<options::PyRunOptions>()?;
    m.add_class::<simulator::PySimulator>()?;
    m.add_class::<trajectory::PyTrajectory>()?;
    m.add_class::<linear::PyLinearModel>()?;
    m.add_class::<signals::CancelToken>()?;
    m.add_function(wrap_pyfunction!(attitude_matrices, m)?)?;
    fe::register(m)?;
    batch::register(m)?;
    examples::register(m)?;
    fmu::register(m)?;
    Ok(())
}
