//! `_core.ModalBody`: a validated, immutable lumped-mass modal body shared by simulators.

use std::collections::BTreeMap;
use std::sync::Arc;

use numpy::PyReadonlyArrayDyn;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use sailcore_core::{BodyData, ModalBody};

use crate::convert::{array, flat};
use crate::errors::to_py;

#[pyclass(name = "ModalBody", module = "sailcore._core", frozen)]
pub struct PyModalBody {
    pub inner: Arc<ModalBody>,
}

#[pymethods]
impl PyModalBody {
    #[new]
    #[pyo3(signature = (nodes, mass, modes, omega, *, rotations=None, area=None, normals=None, probes=None, parents=None, normalize=false))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        nodes: PyReadonlyArrayDyn<'_, f64>,
        mass: PyReadonlyArrayDyn<'_, f64>,
        modes: PyReadonlyArrayDyn<'_, f64>,
        omega: PyReadonlyArrayDyn<'_, f64>,
        rotations: Option<PyReadonlyArrayDyn<'_, f64>>,
        area: Option<PyReadonlyArrayDyn<'_, f64>>,
        normals: Option<PyReadonlyArrayDyn<'_, f64>>,
        probes: Option<BTreeMap<String, i64>>,
        parents: Option<Vec<i64>>,
        normalize: bool,
    ) -> PyResult<Self> {
        let (nodes, shape) = flat("nodes", &nodes, &[None, Some(3)])?;
        let n_nodes = shape[0];
        let (mass, _) = flat("mass", &mass, &[Some(n_nodes)])?;
        let (omega, shape) = flat("omega", &omega, &[None])?;
        let n_modes = shape[0];
        let (modes, _) = flat("modes", &modes, &[Some(n_nodes), Some(3), Some(n_modes)])?;
        let rotations = rotations.map(|r| flat("rotations", &r, &[Some(n_nodes), Some(3), Some(n_modes)]).map(|v| v.0)).transpose()?;
        let area = area.map(|a| flat("area", &a, &[Some(n_nodes)]).map(|v| v.0)).transpose()?;
        let normals = normals
            .map(|a| flat("normals", &a, &[Some(n_nodes), Some(3)]).map(|v| v.0.chunks(3).map(|c| [c[0], c[1], c[2]]).collect()))
            .transpose()?;
        let mut probe_list = Vec::new();
        for (name, idx) in probes.unwrap_or_default() {
            if idx < 0 {
                return Err(PyValueError::new_err(format!("invalid probes[{name:?}]: expected a node index >= 0, got {idx}")));
            }
            probe_list.push((name, idx as usize));
        }
        let parents = match parents {
            None => None,
            Some(p) => Some(
                p.iter()
                    .enumerate()
                    .map(|(i, &v)| match v {
                        -1 => Ok(None),
                        v if v >= 0 => Ok(Some(v as usize)),
                        v => Err(PyValueError::new_err(format!("invalid parents: expected -1 or a node index, got {v} at node {i}"))),
                    })
                    .collect::<PyResult<Vec<_>>>()?,
            ),
        };
        let data = BodyData {
            nodes: nodes.chunks(3).map(|c| [c[0], c[1], c[2]]).collect(),
            mass,
            modes,
            omega,
            rotations,
            area,
            normals,
            probes: probe_list,
            parents,
            normalize,
        };
        Ok(PyModalBody { inner: Arc::new(ModalBody::new(data).map_err(to_py)?) })
    }

    #[getter]
    fn n_modes(&self) -> usize {
        self.inner.n_modes()
    }
    #[getter]
    fn n_nodes(&self) -> usize {
        self.inner.n_nodes()
    }
    /// Translational modes (N, 3, n) as stored (after any normalisation).
    fn modes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        array(py, self.inner.modes_flat().to_vec(), &[self.inner.n_nodes(), 3, self.inner.n_modes()])
    }
    /// Nodal rotations (N, 3, n) or None.
    fn rotations<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.inner.rotations_flat().map(|r| array(py, r.to_vec(), &[self.inner.n_nodes(), 3, self.inner.n_modes()])).transpose()
    }
    /// Foreshortening path tree (N,), -1 at roots.
    fn parents(&self) -> Vec<i64> {
        self.inner.parents().iter().map(|p| p.map_or(-1, |v| v as i64)).collect()
    }
    /// (total mass kg, centre of mass (3,) m, inertia about O (3, 3) kg m²).
    fn mass_properties<'py>(&self, py: Python<'py>) -> PyResult<(f64, Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let p = self.inner.mass_properties();
        let inertia: Vec<f64> = (0..3).flat_map(|r| (0..3).map(move |c| p.inertia[(r, c)])).collect();
        Ok((p.total_mass, array(py, p.center_of_mass.as_slice().to_vec(), &[3])?, array(py, inertia, &[3, 3])?))
    }
    /// Modal mass matrix M_f (n, n) (Eq. 47).
    fn modal_mass<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let n = self.inner.n_modes();
        array(py, self.inner.modal_mass(), &[n, n])
    }
}
