//! `Simulator`: the mutable side of a simulation (its state, held controls and prescribed
//! motion) over a shared `Model`.  The state's layout comes from the core's `Layout`; the
//! physics lives in sailcore-core.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, TryLockError};

use nalgebra::Vector3;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sailcore_core::{CoreError, Input, Interrupt, Output, PrescribedMotion, Simulator};

use crate::convert::{array, count, read_array, read_vec3, Whole};
use crate::errors::{guarded, invalid, to_py, SailcoreError};
use crate::linear::PyLinearModel;
use crate::model::PyModel;
use crate::options::{parse_method, PyRunOptions};
use crate::signals::{progress_callback, SignalCheck};
use crate::state::{overwrite, overwrite_from_dict};
use crate::trajectory::{warn_large_deformation, PyTrajectory};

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

/// The (3,) or (n,) block `r` of `y` as a new array.
fn block<'py>(py: Python<'py>, y: &[f64], r: std::ops::Range<usize>) -> Bound<'py, PyAny> {
    PyArray1::from_slice(py, &y[r]).into_any()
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
        let given = [("position", position), ("velocity", velocity), ("quaternion", quaternion), ("omega", omega), ("q", q), ("qdot", qdot)];
        let values: Vec<(&str, &Bound<'_, PyAny>)> = given.iter().filter_map(|(k, v)| v.map(|v| (*k, v))).collect();
        overwrite(&mut st, sim.model().layout(), "", t, &values)?;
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
                overwrite_from_dict(&mut st, sim.model().layout(), "state", d)?;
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

    /// Integrate adaptively from the current state to exactly `t_end` with `options` (a
    /// RunOptions; None: its defaults); returns the Trajectory.  A numerical failure raises IntegrationError with `.t` (time reached)
    /// and `.trajectory` (the samples up to it); the simulator stays there.  `progress`: a
    /// callable given the fraction of `[t, t_end]` done (NaN before the first report),
    /// called from this thread about every 50 ms while the run lasts (the interrupt poll's
    /// hook); an exception it raises stops the run like Ctrl-C.
    #[pyo3(signature = (t_end, options=None, *, progress=None))]
    fn run(&self, py: Python<'_>, t_end: f64, options: Option<PyRef<'_, PyRunOptions>>, progress: Option<&Bound<'_, PyAny>>) -> PyResult<PyTrajectory> {
        let defaults;
        let options = match &options {
            Some(o) => &**o,
            None => {
                defaults = PyRunOptions::default();
                &defaults
            }
        };
        let (t_eval, options) = (options.t_eval.as_deref(), &options.run);
        let progress = progress_callback(progress)?;
        let mut guard = self.lock()?;
        // set under the simulator's lock, with the GIL held: no run is polling the hook now
        self.signals.set_callback(progress);
        let sim = &mut *guard;
        let outcome = py.detach(|| guarded("run", || Ok(sim.run(t_end, options, t_eval))));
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
    /// `method`: "RK45", "DOP853" or "LAWSON45", the method of this step and of the next
    /// ones (`None`: the one in use, RK45 at first).
    #[pyo3(signature = (dt, substeps=Whole(1), force=None, torque=None, modal_force=None, method=None))]
    fn step(
        &self,
        dt: f64,
        substeps: Whole,
        force: Option<&Bound<'_, PyAny>>,
        torque: Option<&Bound<'_, PyAny>>,
        modal_force: Option<&Bound<'_, PyAny>>,
        method: Option<&str>,
    ) -> PyResult<()> {
        let substeps = count("substeps", substeps, 1)?;
        let method = method.map(parse_method).transpose()?;
        let mut guard = self.lock()?;
        let sim = &mut *guard;
        if let Some(m) = method.filter(|m| *m != sim.step_method()) {
            guarded("step", || Ok(sim.set_step_method(m)))?.map_err(|e| self.callback_or(e))?;
        }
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

    /// The method of `step` ("RK45" until set or a step asks for another).
    #[getter]
    fn get_step_method(&self) -> PyResult<&'static str> {
        Ok(self.lock()?.step_method().name())
    }

    /// Set the method of the next steps (the state is untouched).
    #[setter]
    fn set_step_method(&self, method: &str) -> PyResult<()> {
        let method = parse_method(method)?;
        let mut sim = self.lock()?;
        guarded("step_method", || Ok(sim.set_step_method(method)))?.map_err(|e| self.callback_or(e))
    }

    fn __repr__(&self) -> String {
        let t = self.lock().map(|s| format!("{}", s.state().t)).unwrap_or_else(|_| "busy".into());
        format!("Simulator({}, n_modes={}, t={t})", self.formulation(), self.n_modes())
    }
}
