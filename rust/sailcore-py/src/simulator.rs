//! `Model` (the frozen reduced model, shareable), `Simulator` (its mutable state, held
//! controls and prescribed motion) and `Trajectory` (the samples of a run).  The state's
//! layout comes from the core's `Layout`; the physics lives in sailcore-core.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, TryLockError};

use nalgebra::Vector3;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use sailcore_core::{
    CoreError, Formulation, Input, Interrupt, Layout, LoadSpec, Method, Model, Output, PrescribedMotion, RunOptions, Simulator, State, Trajectory,
};

use crate::body::PyModalBody;
use crate::convert::{array, count, frozen_array, read_array, read_vec3, Whole};
use crate::errors::{guarded, invalid, to_py, SailcoreError};
use crate::linear::PyLinearModel;
use crate::loads::{PyPointForce, PySolarPressure, PyStiffnessTable};
use crate::signals::{progress_callback, SignalCheck};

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
    /// a StiffnessTable or None (constant Ω).
    #[new]
    #[pyo3(signature = (body, *, formulation="foreshortening", loads=None, stiffness_table=None, damping=None))]
    fn new(
        py: Python<'_>,
        body: Bound<'_, PyModalBody>,
        formulation: &str,
        loads: Option<&Bound<'_, PyAny>>,
        stiffness_table: Option<Bound<'_, PyStiffnessTable>>,
        damping: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let formulation = Formulation::from_name(formulation)
            .ok_or_else(|| invalid("formulation", "\"foreshortening\", \"conventional\" or \"nonlinear\"", format!("{formulation:?}")))?;
        let handles: Vec<Bound<'_, PyAny>> = match loads {
            None => Vec::new(),
            Some(l) => l.try_iter()?.collect::<PyResult<_>>()?,
        };
        let specs = handles.iter().enumerate().map(|(i, l)| load_spec(i, l)).collect::<PyResult<Vec<_>>>()?;
        let table = stiffness_table.as_ref().map(|t| t.get().inner.clone());
        let mut inner = Model::new(body.get().inner.clone(), formulation, &specs, table).map_err(to_py)?;
        if let Some(d) = damping {
            let ratios = match d.extract::<f64>() {
                Ok(z) if !d.is_instance_of::<pyo3::types::PyBool>() => vec![z],
                _ => read_array("damping", d, &[None])?.0,
            };
            inner = inner.with_damping(&ratios).map_err(to_py)?;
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
    ) -> PyResult<(Bound<'py, PyAny>, (Py<PyModalBody>, &'static str, Py<PyTuple>, Option<Py<PyStiffnessTable>>, Option<Py<PyAny>>))> {
        let py = slf.py();
        let m = slf.get();
        Ok((py.import("sailcore._pickle")?.getattr("model")?, (m.body(py), m.formulation(), m.loads(py), m.stiffness_table(py), m.damping(py)?.map(Bound::unbind))))
    }
    fn __repr__(&self) -> String {
        format!("Model({}, n_modes={}, {} loads)", self.formulation(), self.inner.n_modes(), Python::attach(|py| self.loads.bind(py).len()))
    }
}

/// A prescribed reference motion given by Python callables t -> (3,).
#[derive(Debug)]
struct PyPrescribed {
    omega: Py<PyAny>,
    omega_dot: Option<Py<PyAny>>,
    /// Inertial acceleration of O, t -> (3,); O at rest when absent.
    acceleration: Option<Py<PyAny>>,
    /// The first Python exception raised by a callback, re-raised as the failure's cause.
    error: Mutex<Option<PyErr>>,
}

impl PyPrescribed {
    fn call(&self, f: &Py<PyAny>, t: f64, what: &str) -> Result<Vector3<f64>, CoreError> {
        Python::attach(|py| {
            let res = f.call1(py, (t,)).and_then(|v| read_vec3(&format!("{what}({t})"), v.bind(py)));
            res.map_err(|e| {
                let message = format!("{what} failed: {e}");
                self.error.lock().unwrap_or_else(|p| p.into_inner()).get_or_insert(e);
                CoreError::Callback { t, message }
            })
        })
    }
    fn take_error(&self) -> Option<PyErr> {
        self.error.lock().unwrap_or_else(|p| p.into_inner()).take()
    }
}

impl PrescribedMotion for PyPrescribed {
    fn omega(&self, t: f64) -> Result<Vector3<f64>, CoreError> {
        self.call(&self.omega, t, "prescribed_omega")
    }
    fn omega_dot(&self, t: f64) -> Option<Result<Vector3<f64>, CoreError>> {
        self.omega_dot.as_ref().map(|f| self.call(f, t, "prescribed_omega_dot"))
    }
    fn acceleration(&self, t: f64) -> Result<Vector3<f64>, CoreError> {
        match &self.acceleration {
            Some(f) => self.call(f, t, "prescribed_acceleration"),
            None => Ok(Vector3::zeros()),
        }
    }
}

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

/// Integrator settings from the Python arguments (`None`: the defaults).
pub(crate) fn run_options(
    rtol: f64,
    atol: f64,
    max_step: Option<f64>,
    first_step: Option<f64>,
    max_steps: Option<usize>,
    method: &str,
) -> PyResult<RunOptions> {
    for (field, v) in [("rtol", rtol), ("atol", atol)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(invalid(field, "a finite tolerance > 0", v));
        }
    }
    let method = Method::from_name(method).ok_or_else(|| invalid("method", "\"RK45\", \"DOP853\" or \"LAWSON45\"", format!("{method:?}")))?;
    let defaults = RunOptions::default();
    Ok(RunOptions {
        rtol,
        atol,
        first_step,
        max_step: max_step.unwrap_or(f64::INFINITY),
        max_steps: max_steps.unwrap_or(defaults.max_steps),
        method,
        ..defaults
    })
}

/// The Python exception of a run's numerical failure (`.t` set by the error map), with a
/// callback's own exception as its cause.
pub(crate) fn failure(py: Python<'_>, e: CoreError, cause: Option<PyErr>) -> PyErr {
    // A callback that raised KeyboardInterrupt, SystemExit or another BaseException that is
    // not an Exception: that exception itself, unchanged (`except IntegrationError` must not
    // swallow a Ctrl-C that arrived inside the callback).
    if let Some(raised) = cause.as_ref().filter(|c| !c.is_instance_of::<pyo3::exceptions::PyException>(py)) {
        let raised = raised.clone_ref(py);
        if let Some(t) = e.time_reached() {
            let _ = raised.value(py).setattr("t", t);
        }
        return raised;
    }
    let err = to_py(e);
    if let Some(cb) = cause {
        err.set_cause(py, Some(cb));
    }
    err
}

/// The mutable side of a simulation: state, held controls, private scratch, and the
/// prescribed reference motion if any, over a shared frozen `Model`.
///
/// One simulator is used by one thread at a time: a call while another thread's call on the
/// same simulator is under way (a `run` releases the GIL) raises `SailcoreError` at once
/// instead of waiting (waiting could deadlock on the GIL).  Simulators of one `Model` are
/// independent and may run in parallel.
#[pyclass(name = "Simulator", module = "sailcore._core", frozen)]
pub struct PySimulator {
    inner: Mutex<Simulator>,
    model: Py<PyModel>,
    prescribed: Option<Arc<PyPrescribed>>,
    /// Ctrl-C: the core's interrupt hook of this simulator.
    signals: Arc<SignalCheck>,
    /// Whether this simulator warned about a large deformation already (once is enough).
    warned: AtomicBool,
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

/// The (3,) or (n,) block `r` of `y` as a new array.
fn block<'py>(py: Python<'py>, y: &[f64], r: std::ops::Range<usize>) -> Bound<'py, PyAny> {
    PyArray1::from_slice(py, &y[r]).into_any()
}

/// Replace the blocks of `st` named in `values` (checked: shape and finite), and its time.
fn overwrite(st: &mut State, layout: Layout, t: Option<f64>, values: &[(&str, Option<&Bound<'_, PyAny>>)]) -> PyResult<()> {
    for (name, value) in values {
        if let Some(v) = value {
            let r = layout.range(name).expect("a field of the layout");
            let (vals, _) = read_array(name, v, &[Some(r.len())])?;
            if let Some(i) = vals.iter().position(|x| !x.is_finite()) {
                return Err(invalid(name, "finite values", format!("{:e} at index {i}", vals[i])));
            }
            st.y[r].copy_from_slice(&vals);
        }
    }
    if let Some(t) = t {
        st.t = t;
    }
    Ok(())
}

impl PySimulator {
    /// The block `field` of the current state as a new array.
    fn current<'py>(&self, py: Python<'py>, field: &str) -> PyResult<Bound<'py, PyAny>> {
        let sim = self.lock()?;
        let r = sim.model().layout().range(field).expect("a field of the layout");
        Ok(block(py, &sim.state().y, r))
    }

    /// The core simulator, for this thread alone; `SailcoreError` when another thread is in
    /// a call on it.
    pub(crate) fn lock(&self) -> PyResult<MutexGuard<'_, Simulator>> {
        match self.inner.try_lock() {
            Ok(g) => Ok(g),
            Err(TryLockError::Poisoned(p)) => Ok(p.into_inner()),
            Err(TryLockError::WouldBlock) => Err(SailcoreError::new_err(
                "this Simulator is in use by another thread: use one Simulator per thread (simulators may share a Model)",
            )),
        }
    }
    pub(crate) fn is_prescribed(&self) -> bool {
        self.prescribed.is_some()
    }
    /// A run's failure as a Python one, the callback's exception (if one raised) as its cause.
    fn error(&self, py: Python<'_>, e: CoreError) -> PyErr {
        failure(py, e, self.prescribed.as_ref().and_then(|p| p.take_error()))
    }
    /// Outside a run (construction, set_state, step, invariants): a signal handler's
    /// exception (Ctrl-C) or the callback's own when one raised, else the mapped core error.
    fn callback_or(&self, e: CoreError) -> PyErr {
        if matches!(e, CoreError::Interrupted { .. }) {
            if let Some(raised) = self.signals.take() {
                return raised;
            }
        }
        self.prescribed.as_ref().and_then(|p| p.take_error()).unwrap_or_else(|| to_py(e))
    }
    /// Update the held inputs in place (no allocation for float64 arrays).
    fn hold(
        sim: &mut Simulator,
        force: Option<&Bound<'_, PyAny>>,
        torque: Option<&Bound<'_, PyAny>>,
        modal_force: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let force = force.map(|f| read_vec3("force", f)).transpose()?.map(|v| [v.x, v.y, v.z]);
        let torque = torque.map(|f| read_vec3("torque", f)).transpose()?.map(|v| [v.x, v.y, v.z]);
        let res = match modal_force {
            None => sim.update_controls(force.as_ref(), torque.as_ref(), None),
            Some(m) => match m.cast::<PyArray1<f64>>().ok().map(|a| a.readonly()) {
                Some(ro) if ro.as_slice().is_ok() => sim.update_controls(force.as_ref(), torque.as_ref(), ro.as_slice().ok()),
                _ => {
                    let (v, _) = read_array("modal_force", m, &[None])?;
                    sim.update_controls(force.as_ref(), torque.as_ref(), Some(&v))
                }
            },
        };
        res.map_err(to_py)
    }
}

#[pymethods]
impl PySimulator {
    /// A simulator of `model` at rest at t = 0 (identity attitude, undeformed, O at the
    /// origin).  `prescribed_omega` (t -> (3,) body-frame rad/s) drives the reference frame
    /// and only q responds; `prescribed_omega_dot` gives its derivative (else the core
    /// differentiates it); `prescribed_acceleration` (t -> (3,) inertial m/s²) moves O.
    #[new]
    #[pyo3(signature = (model, *, prescribed_omega=None, prescribed_omega_dot=None, prescribed_acceleration=None))]
    fn new(
        model: Bound<'_, PyModel>,
        prescribed_omega: Option<Bound<'_, PyAny>>,
        prescribed_omega_dot: Option<Bound<'_, PyAny>>,
        prescribed_acceleration: Option<Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        for (name, f) in [("prescribed_omega", &prescribed_omega), ("prescribed_omega_dot", &prescribed_omega_dot), ("prescribed_acceleration", &prescribed_acceleration)] {
            if let Some(f) = f {
                if !f.is_callable() {
                    return Err(pyo3::exceptions::PyTypeError::new_err(format!("invalid {name}: expected a callable t -> (3,), got {}", f.get_type().name()?)));
                }
            }
        }
        if prescribed_omega.is_none() && (prescribed_omega_dot.is_some() || prescribed_acceleration.is_some()) {
            return Err(invalid("prescribed_omega", "a callable when prescribed_omega_dot or prescribed_acceleration is given", "None"));
        }
        let core_model = model.get().inner.clone();
        let (mut sim, prescribed) = match prescribed_omega {
            None => (Simulator::try_new(core_model).map_err(to_py)?, None),
            Some(omega) => {
                let p = Arc::new(PyPrescribed {
                    omega: omega.unbind(),
                    omega_dot: prescribed_omega_dot.map(Bound::unbind),
                    acceleration: prescribed_acceleration.map(Bound::unbind),
                    error: Mutex::new(None),
                });
                let motion: Arc<dyn PrescribedMotion> = p.clone();
                let sim = Simulator::with_prescribed(core_model, motion).map_err(|e| p.take_error().unwrap_or_else(|| to_py(e)))?;
                (sim, Some(p))
            }
        };
        let signals = SignalCheck::new();
        let hook: Arc<dyn Interrupt> = signals.clone();
        sim.set_interrupt(Some(hook));
        Ok(PySimulator { inner: Mutex::new(sim), model: model.unbind(), prescribed, signals, warned: AtomicBool::new(false) })
    }

    /// The shared frozen model.
    #[getter]
    fn model(&self, py: Python<'_>) -> Py<PyModel> {
        self.model.clone_ref(py)
    }
    #[getter]
    fn n_modes(&self) -> usize {
        self.model.get().inner.n_modes()
    }
    #[getter]
    fn formulation(&self) -> &'static str {
        self.model.get().inner.integrals().formulation().name()
    }
    #[getter]
    fn probe_names(&self) -> Vec<String> {
        self.model.get().inner.probe_names().map(str::to_string).collect()
    }
    /// Whether the reference motion is prescribed.
    #[getter]
    fn prescribed(&self) -> bool {
        self.prescribed.is_some()
    }
    /// Current time, s.
    #[getter]
    fn t(&self) -> PyResult<f64> {
        Ok(self.lock()?.state().t)
    }

    /// The current state: `t`, `position`, `velocity` (inertial), `quaternion`, `omega`
    /// (body), `q`, `qdot` (new arrays).
    #[getter]
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let sim = self.lock()?;
        let st = sim.state();
        let d = PyDict::new(py);
        d.set_item("t", st.t)?;
        for (name, r) in sim.model().layout().blocks() {
            d.set_item(name, block(py, &st.y, r))?;
        }
        Ok(d)
    }

    /// Set any subset of the state (the rest keep their values); the quaternion is
    /// normalised; with a prescribed motion ω is the prescribed one.  On error nothing
    /// changes.
    #[pyo3(signature = (*, t=None, position=None, velocity=None, quaternion=None, omega=None, q=None, qdot=None))]
    #[allow(clippy::too_many_arguments)]
    fn set_state(
        &self,
        t: Option<f64>,
        position: Option<&Bound<'_, PyAny>>,
        velocity: Option<&Bound<'_, PyAny>>,
        quaternion: Option<&Bound<'_, PyAny>>,
        omega: Option<&Bound<'_, PyAny>>,
        q: Option<&Bound<'_, PyAny>>,
        qdot: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let mut sim = self.lock()?;
        let mut st = sim.state().clone();
        let values = [("position", position), ("velocity", velocity), ("quaternion", quaternion), ("omega", omega), ("q", q), ("qdot", qdot)];
        overwrite(&mut st, sim.model().layout(), t, &values)?;
        sim.set_state(st).map_err(|e| self.callback_or(e))
    }

    /// The linear model about the current state, or about it with the blocks of `state`
    /// (a dict of any of `t`, `position`, `velocity`, `quaternion`, `omega`, `q`, `qdot`, as
    /// `Simulator.state`) replaced.  `inputs`: "torque", "force" (at O, body frame),
    /// "force:PROBE" (at a probe node, body frame), "modal_force"; `outputs`: "attitude",
    /// "omega", "position", "velocity", "q", "qdot", "probe:PROBE".  Exact derivatives.
    #[pyo3(signature = (inputs, outputs, state=None))]
    fn linearize(&self, py: Python<'_>, inputs: Vec<String>, outputs: Vec<String>, state: Option<&Bound<'_, PyDict>>) -> PyResult<PyLinearModel> {
        let ins = inputs
            .iter()
            .map(|name| Input::from_name(name).ok_or_else(|| invalid("inputs", "\"torque\", \"force\", \"force:PROBE\" or \"modal_force\"", format!("{name:?}"))))
            .collect::<PyResult<Vec<_>>>()?;
        let outs = outputs
            .iter()
            .map(|name| {
                Output::from_name(name).ok_or_else(|| invalid("outputs", "\"attitude\", \"omega\", \"position\", \"velocity\", \"q\", \"qdot\" or \"probe:PROBE\"", format!("{name:?}")))
            })
            .collect::<PyResult<Vec<_>>>()?;
        let sim = self.lock()?;
        let lin = match state {
            None => guarded("linearize", || Ok(sim.linearize(None, &ins, &outs)))?,
            Some(d) => {
                let mut st = sim.state().clone();
                let mut t = None;
                let mut values: Vec<(&str, Option<&Bound<'_, PyAny>>)> = Vec::new();
                let mut items = Vec::new();
                for (k, v) in d.iter() {
                    let key: String = k.extract().map_err(|_| invalid("state", "a dict with str keys", k.repr().map(|r| r.to_string()).unwrap_or_default()))?;
                    items.push((key, v));
                }
                for (key, v) in &items {
                    match key.as_str() {
                        "t" => t = Some(v.extract::<f64>().map_err(|_| invalid("state.t", "a time in s", v.repr().map(|r| r.to_string()).unwrap_or_default()))?),
                        name if Layout::FIELDS.contains(&name) => values.push((Layout::FIELDS.iter().find(|f| **f == name).expect("a field"), Some(v))),
                        other => return Err(invalid("state", "keys among t, position, quaternion, q, velocity, omega, qdot", format!("{other:?}"))),
                    }
                }
                overwrite(&mut st, sim.model().layout(), t, &values)?;
                let lay = sim.model().layout();
                let norm = st.y[lay.quaternion()].iter().map(|v| v * v).sum::<f64>().sqrt();
                if !(norm > 0.0) {
                    return Err(invalid("state.quaternion", "a nonzero quaternion", "zero"));
                }
                guarded("linearize", || Ok(sim.linearize(Some(&st), &ins, &outs)))?
            }
        }
        .map_err(to_py)?;
        PyLinearModel::new(py, lin)
    }

    /// O's position, inertial, m (3,), of the current state (a new array).
    #[getter]
    fn position<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.current(py, "position")
    }
    /// O's velocity, inertial, m/s (3,).
    #[getter]
    fn velocity<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.current(py, "velocity")
    }
    /// Euler parameters (λ0, λ1, λ2, λ3) of the attitude, body → inertial (4,).
    #[getter]
    fn quaternion<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.current(py, "quaternion")
    }
    /// Body rates ω, body frame, rad/s (3,).
    #[getter]
    fn omega<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.current(py, "omega")
    }
    /// Modal coordinates q (n,).
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.current(py, "q")
    }
    /// Modal rates q̇ (n,).
    #[getter]
    fn qdot<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.current(py, "qdot")
    }
    /// Elastic displacement u_f (3,) of the probe `name` in the current state, body frame,
    /// m (Eq. 10): what a strain or laser sensor at that node reads.
    fn probe<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        let sim = self.lock()?;
        match sim.probe_displacement(name) {
            Some(u) => Ok(PyArray1::from_slice(py, u.as_slice()).into_any()),
            None => Err(invalid("name", &format!("a probe of the body ({})", sim.model().probe_names().collect::<Vec<_>>().join(", ")), format!("{name:?}"))),
        }
    }

    /// Record every state from now on (the current one, then one per `step`); a recording
    /// already going on starts over.
    fn start_recording(&self) -> PyResult<()> {
        self.lock()?.start_recording();
        Ok(())
    }
    /// Stop recording; the recorded states as a Trajectory (None when not recording).
    fn stop_recording(&self) -> PyResult<Option<PyTrajectory>> {
        let mut sim = self.lock()?;
        let model = sim.model().clone();
        Ok(sim.stop_recording().map(|tr| PyTrajectory::new(tr, &model, None)))
    }
    /// Whether `step`s are being recorded.
    #[getter]
    fn recording(&self) -> PyResult<bool> {
        Ok(self.lock()?.is_recording())
    }

    /// The held inputs: `force`, `torque` (3,) at O, body frame (N, N m), `modal_force` (n,).
    #[getter]
    fn controls<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let sim = self.lock()?;
        let c = &sim.state().controls;
        let d = PyDict::new(py);
        d.set_item("force", PyArray1::from_slice(py, c.force.as_slice()))?;
        d.set_item("torque", PyArray1::from_slice(py, c.torque.as_slice()))?;
        d.set_item("modal_force", PyArray1::from_slice(py, &c.modal_force))?;
        Ok(d)
    }

    /// Hold a force and a torque at O (body frame, N and N m) and modal forces (n,) until
    /// changed; inputs not given keep their values.  On error nothing changes.
    #[pyo3(signature = (*, force=None, torque=None, modal_force=None))]
    fn set_controls(&self, force: Option<&Bound<'_, PyAny>>, torque: Option<&Bound<'_, PyAny>>, modal_force: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        Self::hold(&mut *self.lock()?, force, torque, modal_force)
    }

    /// Hold forces at the probe nodes (P, 3) in the model's probe order (body frame, N, not
    /// following the nodal rotation; `Simulator.set_probe_forces`), or (0, 3) for none.
    fn _set_probe_forces(&self, forces: &Bound<'_, PyAny>) -> PyResult<()> {
        let (v, _) = read_array("probe_forces", forces, &[None, Some(3)])?;
        let f: Vec<Vector3<f64>> = v.chunks_exact(3).map(|c| Vector3::new(c[0], c[1], c[2])).collect();
        self.lock()?.update_probe_forces(&f).map_err(to_py)
    }

    /// The held forces at the probe nodes (P, 3), or (0, 3) when none are held.
    fn _probe_forces<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let sim = self.lock()?;
        let f = &sim.state().controls.probe_forces;
        array(py, f.iter().flat_map(|v| [v.x, v.y, v.z]).collect(), &[f.len(), 3])
    }

    /// Integrate adaptively from the current state to exactly `t_end`; returns the
    /// Trajectory.  A numerical failure raises IntegrationError with `.t` (time reached)
    /// and `.trajectory` (the samples up to it); the simulator stays there.  `progress`: a
    /// callable given the fraction of `[t, t_end]` done (NaN before the first report),
    /// called from this thread about every 50 ms while the run lasts (the interrupt poll's
    /// hook); an exception it raises stops the run like Ctrl-C.
    #[pyo3(signature = (t_end, *, rtol=1e-6, atol=1e-9, t_eval=None, max_step=None, first_step=None, max_steps=None, method="RK45", progress=None))]
    #[allow(clippy::too_many_arguments)]
    fn run(
        &self,
        py: Python<'_>,
        t_end: f64,
        rtol: f64,
        atol: f64,
        t_eval: Option<&Bound<'_, PyAny>>,
        max_step: Option<f64>,
        first_step: Option<f64>,
        max_steps: Option<Whole>,
        method: &str,
        progress: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyTrajectory> {
        let max_steps = max_steps.map(|m| count("max_steps", m, 1)).transpose()?;
        let options = run_options(rtol, atol, max_step, first_step, max_steps, method)?;
        let t_eval = t_eval.map(|te| read_array("t_eval", te, &[None]).map(|v| v.0)).transpose()?;
        let progress = progress_callback(progress)?;
        let mut guard = self.lock()?;
        // set under the simulator's lock, with the GIL held: no run is polling the hook now
        self.signals.set_callback(progress);
        let sim = &mut *guard;
        let outcome = py.detach(|| guarded("run", || Ok(sim.run(t_end, &options, t_eval.as_deref()))));
        self.signals.set_callback(None);
        let outcome = outcome?.map_err(to_py)?;
        let model = guard.model().clone();
        drop(guard);
        if outcome.trajectory.is_large_deformation(model.body().size()) && !self.warned.swap(true, Ordering::Relaxed) {
            warn_large_deformation(py, &outcome.trajectory, &model)?;
        }
        match outcome.error {
            None => Ok(PyTrajectory::new(outcome.trajectory, &model, None)),
            Some(e) => {
                let t = e.time_reached();
                let err = match (&e, self.signals.take()) {
                    // Ctrl-C: the KeyboardInterrupt itself, with the time and samples reached.
                    (CoreError::Interrupted { .. }, Some(raised)) => {
                        if let Some(t) = t {
                            raised.value(py).setattr("t", t)?;
                        }
                        raised
                    }
                    _ => self.error(py, e),
                };
                let tr = Py::new(py, PyTrajectory::new(outcome.trajectory, &model, None))?;
                err.value(py).setattr("trajectory", tr)?;
                Err(err)
            }
        }
    }

    /// Advance exactly `dt` with `substeps` fixed Dormand-Prince 5 steps, the controls held;
    /// any of `force`, `torque` (3,) and `modal_force` (n,) given are held from now on (the
    /// control loop's path: float64 arrays are read in place, nothing is allocated).
    #[pyo3(signature = (dt, substeps=Whole(1), force=None, torque=None, modal_force=None))]
    fn step(
        &self,
        dt: f64,
        substeps: Whole,
        force: Option<&Bound<'_, PyAny>>,
        torque: Option<&Bound<'_, PyAny>>,
        modal_force: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let substeps = count("substeps", substeps, 1)?;
        let mut guard = self.lock()?;
        let sim = &mut *guard;
        if force.is_none() && torque.is_none() && modal_force.is_none() {
            return guarded("step", || Ok(sim.step(dt, substeps)))?.map_err(|e| self.callback_or(e));
        }
        // New inputs are held only if the step succeeds (`step_with` restores them).
        let force = force.map(|f| read_vec3("force", f)).transpose()?.map(|v| [v.x, v.y, v.z]);
        let torque = torque.map(|f| read_vec3("torque", f)).transpose()?.map(|v| [v.x, v.y, v.z]);
        let res = match modal_force {
            None => guarded("step", || Ok(sim.step_with(dt, substeps, force.as_ref(), torque.as_ref(), None)))?,
            Some(m) => match m.cast::<PyArray1<f64>>().ok().map(|a| a.readonly()) {
                Some(ro) if ro.as_slice().is_ok() => {
                    let slice = ro.as_slice().ok();
                    guarded("step", || Ok(sim.step_with(dt, substeps, force.as_ref(), torque.as_ref(), slice)))?
                }
                _ => {
                    let (v, _) = read_array("modal_force", m, &[None])?;
                    guarded("step", || Ok(sim.step_with(dt, substeps, force.as_ref(), torque.as_ref(), Some(&v))))?
                }
            },
        };
        res.map_err(|e| self.callback_or(e))
    }

    /// Energy (J) and linear / angular momentum (inertial; about the inertial origin) of
    /// the current state.
    fn invariants<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let inv = self.lock()?.invariants().map_err(|e| self.callback_or(e))?;
        let d = PyDict::new(py);
        d.set_item("energy", inv.energy)?;
        d.set_item("linear_momentum", PyArray1::from_slice(py, inv.linear_momentum.as_slice()))?;
        d.set_item("angular_momentum", PyArray1::from_slice(py, inv.angular_momentum.as_slice()))?;
        Ok(d)
    }

    /// (t, state vector (13 + 2n,) exactly, force (3,), torque (3,), modal_force (n,)):
    /// what `Simulator.checkpoint` keeps.
    #[allow(clippy::type_complexity)]
    fn _snapshot(&self) -> PyResult<(f64, Vec<f64>, [f64; 3], [f64; 3], Vec<f64>)> {
        let sim = self.lock()?;
        let st = sim.state();
        let c = &st.controls;
        Ok((st.t, st.y.clone(), [c.force.x, c.force.y, c.force.z], [c.torque.x, c.torque.y, c.torque.z], c.modal_force.clone()))
    }

    /// Put back a `_snapshot` exactly (no normalisation: the run goes on bit for bit).
    fn _restore(&self, t: f64, y: Vec<f64>, force: [f64; 3], torque: [f64; 3], modal_force: Vec<f64>) -> PyResult<()> {
        let controls = sailcore_core::Controls { force: force.into(), torque: torque.into(), modal_force, ..Default::default() };
        self.lock()?.restore(sailcore_core::State { t, y, controls }).map_err(|e| self.callback_or(e))
    }

    fn __repr__(&self) -> String {
        let t = self.lock().map(|s| format!("{}", s.state().t)).unwrap_or_else(|_| "busy".into());
        format!("Simulator({}, n_modes={}, t={t})", self.formulation(), self.n_modes())
    }
}
