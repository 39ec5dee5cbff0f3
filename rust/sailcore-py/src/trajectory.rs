//! `Trajectory`: the samples of one run as arrays, and the warning of a run that left the
//! small-deformation range of the modes.

use pyo3::prelude::*;
use sailcore_core::{Layout, Model, Trajectory};

use crate::convert::{array, frozen_array};

/// The samples of one run (shapes with T samples, n modes, P probes).  `error` is None
/// when the run reached its end time, else the exception that stopped it.
#[pyclass(name = "Trajectory", module = "sailcore._core", frozen)]
pub struct PyTrajectory {
    inner: Trajectory,
    layout: Layout,
    probe_names: Vec<String>,
    error: Option<Py<PyAny>>,
}

impl PyTrajectory {
    pub fn new(inner: Trajectory, model: &Model, error: Option<Py<PyAny>>) -> Self {
        PyTrajectory { inner, layout: model.layout(), probe_names: model.probe_names().map(str::to_string).collect(), error }
    }
    /// A trajectory of another model on the same terms (the full FE transient: its layout
    /// and probe names).
    pub fn from_parts(inner: Trajectory, layout: Layout, probe_names: Vec<String>) -> Self {
        PyTrajectory { inner, layout, probe_names, error: None }
    }
    /// Columns `range` of the (T, dim) state samples.
    fn block<'py>(&self, py: Python<'py>, field: &str) -> PyResult<Bound<'py, PyAny>> {
        let r = self.layout.range(field).expect("a field of the layout");
        let dim = self.layout.dim();
        let t_len = self.inner.t.len();
        let mut out = Vec::with_capacity(t_len * r.len());
        for row in self.inner.y.chunks_exact(dim) {
            out.extend_from_slice(&row[r.clone()]);
        }
        array(py, out, &[t_len, r.len()])
    }
}

#[pymethods]
impl PyTrajectory {
    /// Times (T,), s.
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        array(py, self.inner.t.clone(), &[self.inner.t.len()])
    }
    /// Position of O (T, 3), inertial, m.
    #[getter]
    fn position<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.block(py, "position")
    }
    /// Velocity of O (T, 3), inertial, m/s.
    #[getter]
    fn velocity<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.block(py, "velocity")
    }
    /// Attitude (T, 4), Euler parameters (λ0, λ1, λ2, λ3), body → inertial.
    #[getter]
    fn quaternion<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.block(py, "quaternion")
    }
    /// Angular velocity (T, 3), body frame, rad/s.
    #[getter]
    fn omega<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.block(py, "omega")
    }
    /// Modal coordinates (T, n).
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.block(py, "q")
    }
    /// Modal velocities (T, n), 1/s.
    #[getter]
    fn qdot<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.block(py, "qdot")
    }
    /// Energy (T,), J.
    #[getter]
    fn energy<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        array(py, self.inner.energy.clone(), &[self.inner.t.len()])
    }
    /// Linear momentum (T, 3), inertial, N s.
    #[getter]
    fn linear_momentum<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        array(py, self.inner.linear_momentum.clone(), &[self.inner.t.len(), 3])
    }
    /// Angular momentum about the inertial origin (T, 3), inertial, N m s.
    #[getter]
    fn angular_momentum<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        array(py, self.inner.angular_momentum.clone(), &[self.inner.t.len(), 3])
    }
    /// Elastic displacements u_f of every probe (T, P, 3), body frame, m.
    #[getter]
    fn probes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        array(py, self.inner.probes.clone(), &[self.inner.t.len(), self.probe_names.len(), 3])
    }
    /// Probe names (P), the order of `probes`.
    #[getter]
    fn probe_names(&self) -> Vec<String> {
        self.probe_names.clone()
    }
    /// Held inputs of a recording (T, 6 + n): force (3, N), torque (3, N m) at O in the
    /// body frame and the modal forces (n); None for a run (its inputs are held throughout).
    #[getter]
    fn controls<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        let c = &self.inner.controls;
        if c.is_empty() {
            return Ok(None);
        }
        let width = 6 + self.layout.n_modes();
        Ok(Some(frozen_array(py, c, &[c.len() / width, width])?))
    }
    #[getter]
    fn nfev(&self) -> usize {
        self.inner.nfev
    }
    #[getter]
    fn nsteps(&self) -> usize {
        self.inner.nsteps
    }
    #[getter]
    fn nrejected(&self) -> usize {
        self.inner.nrejected
    }
    /// None when the run reached its end time, else the exception that stopped it.
    #[getter]
    fn error(&self, py: Python<'_>) -> Option<Py<PyAny>> {
        self.error.as_ref().map(|e| e.clone_ref(py))
    }
    fn __len__(&self) -> usize {
        self.inner.t.len()
    }
}

/// Warn (`RuntimeWarning`) that a trajectory left the small-deformation range of the modes.
pub(crate) fn warn_large_deformation(py: Python<'_>, tr: &Trajectory, model: &Model) -> PyResult<()> {
    let size = model.body().size();
    if !tr.is_large_deformation(size) {
        return Ok(());
    }
    let formulation = model.integrals().formulation().name();
    let hint = if formulation == "conventional" { "; the conventional formulation has no geometric stiffening: try formulation='foreshortening'" } else { "" };
    let message = sailcore_core::compact_numbers(&format!(
        "a probe moved {:.4} m, {:.0} % of the body's size ({:.4} m), far outside the small-deformation range of the modes ({formulation} formulation){hint}",
        tr.max_probe_displacement,
        100.0 * tr.max_probe_displacement / size,
        size
    ));
    let category = py.get_type::<pyo3::exceptions::PyRuntimeWarning>();
    let message = std::ffi::CString::new(message).unwrap_or_default();
    PyErr::warn(py, &category, &message, 2)
}
