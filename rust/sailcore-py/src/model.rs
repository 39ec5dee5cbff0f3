//! `Model`: the frozen reduced model of one body (integral constants, loads, stiffness table,
//! damping), shared by any number of simulators; and the core description of a load handle.

use std::sync::Arc;

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use sailcore_core::{Formulation, LoadSpec, Model};

use crate::body::PyModalBody;
use crate::convert::{array, read_array};
use crate::errors::{guarded, invalid, to_py};
use crate::loads::{PyPointForce, PySolarPressure, PyStiffnessTable};

/// The frozen reduced model of one body: integral constants of a formulation, loads resolved
/// against the body, the load-dependent stiffness.  Shared by any number of simulators.
#[pyclass(name = "Model", module = "sailcore._core", frozen)]
pub struct PyModel {
    pub inner: Arc<Model>,
    body: Py<PyModalBody>,
    loads: Py<PyTuple>,
    stiffness_table: Option<Py<PyStiffnessTable>>,
}

/// The core description of a load handle.
pub(crate) fn load_spec(i: usize, load: &Bound<'_, PyAny>) -> PyResult<LoadSpec> {
    if let Ok(p) = load.cast::<PySolarPressure>() {
        return Ok(p.get().spec());
    }
    if let Ok(f) = load.cast::<PyPointForce>() {
        return Ok(f.get().spec());
    }
    let got = load.get_type().name().map(|n| n.to_string()).unwrap_or_default();
    Err(pyo3::exceptions::PyTypeError::new_err(format!("invalid loads[{i}]: expected SolarPressure or PointForce, got {got}")))
}

#[pymethods]
impl PyModel {
    /// `formulation`: "foreshortening" (Eqs. 4-12, geometric stiffening) or
    /// "conventional"; `loads`: SolarPressure and PointForce handles; `stiffness_table`:
    /// a StiffnessTable or None (constant Ω); `quasi_static`: indices of coordinates kept
    /// quasi-static (nonlinear formulation only; docs/formulation.md §14).
    #[new]
    #[pyo3(signature = (body, *, formulation="foreshortening", loads=None, stiffness_table=None, damping=None, quasi_static=None))]
    fn new(
        py: Python<'_>,
        body: Bound<'_, PyModalBody>,
        formulation: &str,
        loads: Option<&Bound<'_, PyAny>>,
        stiffness_table: Option<Bound<'_, PyStiffnessTable>>,
        damping: Option<&Bound<'_, PyAny>>,
        quasi_static: Option<Vec<usize>>,
    ) -> PyResult<Self> {
        let formulation = Formulation::from_name(formulation)
            .ok_or_else(|| invalid("formulation", "\"foreshortening\", \"conventional\" or \"nonlinear\"", format!("{formulation:?}")))?;
        let handles: Vec<Bound<'_, PyAny>> = match loads {
            None => Vec::new(),
            Some(l) => l.try_iter()?.collect::<PyResult<_>>()?,
        };
        let specs = handles.iter().enumerate().map(|(i, l)| load_spec(i, l)).collect::<PyResult<Vec<_>>>()?;
        let table = stiffness_table.as_ref().map(|t| t.get().inner.clone());
        let mut inner = guarded("Model", || Ok(Model::new(body.get().inner.clone(), formulation, &specs, table)))?.map_err(to_py)?;
        if let Some(d) = damping {
            let ratios = match d.extract::<f64>() {
                Ok(z) if !d.is_instance_of::<pyo3::types::PyBool>() => vec![z],
                _ => read_array("damping", d, &[None])?.0,
            };
            inner = guarded("Model", || Ok(inner.with_damping(&ratios)))?.map_err(to_py)?;
        }
        if let Some(qs) = quasi_static {
            inner = guarded("Model", || Ok(inner.with_quasi_static(&qs)))?.map_err(to_py)?;
        }
        Ok(PyModel {
            inner: Arc::new(inner),
            body: body.unbind(),
            loads: PyTuple::new(py, handles)?.unbind(),
            stiffness_table: stiffness_table.map(Bound::unbind),
        })
    }
    /// The body (the very handle given).
    #[getter]
    fn body(&self, py: Python<'_>) -> Py<PyModalBody> {
        self.body.clone_ref(py)
    }
    /// "foreshortening" or "conventional".
    #[getter]
    fn formulation(&self) -> &'static str {
        self.inner.integrals().formulation().name()
    }
    /// The load handles, as given.
    #[getter]
    fn loads(&self, py: Python<'_>) -> Py<PyTuple> {
        self.loads.clone_ref(py)
    }
    /// The stiffness table as given, or None.
    #[getter]
    fn stiffness_table(&self, py: Python<'_>) -> Option<Py<PyStiffnessTable>> {
        self.stiffness_table.as_ref().map(|t| t.clone_ref(py))
    }
    /// Pa that the stiffness table's load factor 1 stands for, as the model resolved it
    /// (the table's own, else the first SolarPressure's level); None without a table.
    #[getter]
    fn stiffness_reference_pressure(&self) -> Option<f64> {
        self.inner.stiffness_table().and_then(|t| t.reference_pressure)
    }
    /// Number of modes n.
    #[getter]
    fn n_modes(&self) -> usize {
        self.inner.n_modes()
    }
    /// Modal damping ratios ζ (n,), or None when undamped.
    #[getter]
    fn damping<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.inner.damping().map(|z| array(py, z.to_vec(), &[z.len()])).transpose()
    }
    /// The quasi-static coordinates (ascending indices), or None.
    #[getter]
    fn quasi_static(&self) -> Option<Vec<usize>> {
        let qs = self.inner.quasi_static();
        (!qs.is_empty()).then(|| qs.to_vec())
    }
    /// Probe names in output order.
    #[getter]
    fn probe_names(&self) -> Vec<String> {
        self.inner.probe_names().map(str::to_string).collect()
    }
    /// The state vector's blocks {name: (start, stop)} (Eq. 52), from the core's Layout.
    #[getter]
    fn state_layout<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (name, r) in self.inner.layout().blocks() {
            d.set_item(name, (r.start, r.end))?;
        }
        Ok(d)
    }
    /// Elastic displacements u_f (Eq. 10, with this model's formulation) of every node,
    /// body frame, m: (N, 3) for modal coordinates `q` (n,), (T, N, 3) for (T, n).  The
    /// field the probes sample, for all nodes (viewers draw the deformed body with it).
    fn nodal_displacements<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let n = self.inner.n_modes();
        let ndim: usize = py.import("numpy")?.call_method1("ndim", (q,))?.extract()?;
        let expected: &[Option<usize>] = if ndim == 1 { &[Some(n)] } else { &[None, Some(n)] };
        let (values, shape) = read_array("q", q, expected)?;
        if let Some(i) = values.iter().position(|v| !v.is_finite()) {
            return Err(invalid("q", "finite modal coordinates", format!("{} at {i}", values[i])));
        }
        let body = self.inner.body();
        let states = if ndim == 1 { 1 } else { shape[0] } as u64;
        sailcore_core::limits::check_bytes(
            "q",
            format!("{} states of {} nodes", sailcore_core::limits::count(states), body.n_nodes()),
            sailcore_core::limits::f64_bytes(states.saturating_mul(body.n_nodes() as u64), 3),
        )
        .map_err(to_py)?;
        let u = py.detach(|| self.inner.integrals().nodal_displacements(body, &values));
        let n_nodes = body.n_nodes();
        if ndim == 1 {
            array(py, u, &[n_nodes, 3])
        } else {
            array(py, u, &[shape[0], n_nodes, 3])
        }
    }
    /// Pickle as body, formulation, loads and stiffness table (`sailcore._pickle.model`).
    #[allow(clippy::type_complexity)]
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, (Py<PyModalBody>, &'static str, Py<PyTuple>, Option<Py<PyStiffnessTable>>, Option<Py<PyAny>>, Option<Vec<usize>>))> {
        let py = slf.py();
        let m = slf.get();
        Ok((py.import("sailcore._pickle")?.getattr("model")?, (m.body(py), m.formulation(), m.loads(py), m.stiffness_table(py), m.damping(py)?.map(Bound::unbind), m.quasi_static())))
    }
    fn __repr__(&self) -> String {
        format!("Model({}, n_modes={}, {} loads)", self.formulation(), self.inner.n_modes(), Python::attach(|py| self.loads.bind(py).len()))
    }
}
