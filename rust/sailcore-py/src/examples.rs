//! The example bodies of `sailcore_core::examples` (one builder each, shared with the Rust
//! tests and the benches) as `ModalBody` handles.

use std::sync::Arc;

use pyo3::prelude::*;
use sailcore_core::examples::{self, BoomCross, CantileverBeam};

use crate::body::PyModalBody;
use crate::errors::{guarded, invalid, to_py};

fn axis(field: &str, name: &str) -> PyResult<usize> {
    match name {
        "x" => Ok(0),
        "y" => Ok(1),
        "z" => Ok(2),
        other => Err(invalid(field, "one of 'x', 'y', 'z'", format!("{other:?}"))),
    }
}

/// Four Euler-Bernoulli cantilever booms along +x, +y, -x, -y from a hub, with a rigid mast
/// and payload (defaults: the paper's booms, tip plates, stowage and payload); hub-fixed
/// beam modes.  See `sailcore.examples.boom_cross`.
#[pyfunction]
#[pyo3(signature = (*, boom_length=106.0, n_elements=6, ei=None, mass_per_length=None, tip_mass=0.58, hub_mass=54.84, payload_mass=228.0, mast_length=2.0, n_modes=3, in_plane=false, ei_in_plane=None, sail_area=None))]
#[allow(clippy::too_many_arguments)]
fn example_boom_cross(
    boom_length: f64,
    n_elements: usize,
    ei: Option<f64>,
    mass_per_length: Option<f64>,
    tip_mass: f64,
    hub_mass: f64,
    payload_mass: f64,
    mast_length: f64,
    n_modes: usize,
    in_plane: bool,
    ei_in_plane: Option<f64>,
    sail_area: Option<f64>,
) -> PyResult<PyModalBody> {
    let p = BoomCross { boom_length, n_elements, ei, mass_per_length, tip_mass, hub_mass, payload_mass, mast_length, n_modes, in_plane, ei_in_plane, sail_area };
    Ok(PyModalBody::new_handle(Arc::new(examples::boom_cross(&p).map_err(to_py)?)))
}

/// A uniform Euler-Bernoulli cantilever from O along `axis`, bending along `bending`, with
/// FE modes.  See `sailcore.examples.cantilever_beam`.
#[pyfunction]
#[pyo3(signature = (*, length=10.0, n_elements=20, ei=1.0e4, mass_per_length=1.0, n_modes=3, axis="x", bending="z", tip_mass=0.0, hub_mass=0.0, cross_mass=0.0, cross_half_width=1.0))]
#[allow(clippy::too_many_arguments)]
fn example_cantilever_beam(
    length: f64,
    n_elements: usize,
    ei: f64,
    mass_per_length: f64,
    n_modes: usize,
    axis: &str,
    bending: &str,
    tip_mass: f64,
    hub_mass: f64,
    cross_mass: f64,
    cross_half_width: f64,
) -> PyResult<PyModalBody> {
    let p = CantileverBeam {
        length,
        n_elements,
        ei,
        mass_per_length,
        n_modes,
        axis: self::axis("axis", axis)?,
        bending: self::axis("bending", bending)?,
        tip_mass,
        hub_mass,
        cross_mass,
        cross_half_width,
    };
    Ok(PyModalBody::new_handle(Arc::new(examples::cantilever_beam(&p).map_err(to_py)?)))
}

/// The synthetic skewed four-boom body of the Rust tests and benches (no term vanishes by
/// symmetry).
#[pyfunction]
#[pyo3(signature = (n_modes=3, per_boom=8, length=30.0))]
fn example_skewed_cross(n_modes: usize, per_boom: usize, length: f64) -> PyResult<PyModalBody> {
    let body = guarded("example_skewed_cross", || examples::try_skewed_cross(n_modes, per_boom, length).map_err(to_py))?;
    Ok(PyModalBody::new_handle(Arc::new(body)))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(example_boom_cross, m)?)?;
    m.add_function(wrap_pyfunction!(example_cantilever_beam, m)?)?;
    m.add_function(wrap_pyfunction!(example_skewed_cross, m)?)?;
    Ok(())
}
