//! `_core.Simulator`: the reduced model and its integrator.  Converts arrays, maps errors,
//! releases the GIL during runs; the physics lives in sailcore-core.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::{Arc, Mutex};

use nalgebra::Vector3;
use numpy::{PyArray1, PyArrayMethods, PyReadonlyArrayDyn};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sailcore_core::{
    Controls, CoreError, Formulation, LoadSpec, Method, Model, PrescribedMotion, PressureLaw, RunOptions, Simulator, State, StiffnessTable, Trajectory,
};

use crate::body::PyModalBody;
use crate::convert::{array, flat};
use crate::errors::{time_of, to_py, SailcoreError};

/// A prescribed reference motion given by Python callables t -> (3,) [and t -> (3,)].
#[derive(Debug)]
struct PyPrescribed {
    omega: Py<PyAny>,
    omega_dot: Option<Py<PyAny>>,
    /// Inertial acceleration of O, t -> (3,); O at rest when absent.
    acceleration: Option<Py<PyAny>>,
    /// The first Python exception raised by a callback, re-raised after the run.
    error: Mutex<Option<PyErr>>,
}

impl PyPrescribed {
    fn call(&self, f: &Py<PyAny>, t: f64, what: &str) -> Result<Vector3<f64>, CoreError> {
        Python::attach(|py| {
            let res = f.call1(py, (t,)).and_then(|v| v.extract::<Vec<f64>>(py));
            match res {
                Ok(v) if v.len() == 3 && v.iter().all(|x| x.is_finite()) => Ok(Vector3::new(v[0], v[1], v[2])),
                Ok(v) => Err(CoreError::Callback { t, message: format!("{what} must return 3 finite numbers, got {v:?}") }),
                Err(e) => {
                    let msg = e.to_string();
                    self.error.lock().unwrap().get_or_insert(e);
                    Err(CoreError::Callback { t, message: format!("{what} raised {msg}") })
                }
            }
        })
    }
}

impl PrescribedMotion for PyPrescribed {
    fn angular(&self, t: f64) -> Result<(Vector3<f64>, Vector3<f64>), CoreError> {
        let w = self.call(&self.omega, t, "prescribed_omega")?;
        let wd = match &self.omega_dot {
            Some(f) => self.call(f, t, "prescribed_omega_dot")?,
            None => {
                // Fourth-order central difference; error O(h⁴ ω⁽⁵⁾) with h = 1e-3 max(1, |t|).
                let h = 1e-3 * t.abs().max(1.0);
                let f = |s| self.call(&self.omega, s, "prescribed_omega");
                (f(t - 2.0 * h)? - 8.0 * f(t - h)? + 8.0 * f(t + h)? - f(t + 2.0 * h)?) / (12.0 * h)
            }
        };
        Ok((w, wd))
    }

    fn acceleration(&self, t: f64) -> Result<Vector3<f64>, CoreError> {
        match &self.acceleration {
            Some(f) => self.call(f, t, "prescribed_acceleration"),
            None => Ok(Vector3::zeros()),
        }
    }
}

fn vec3(name: &str, v: Option<Vec<f64>>) -> PyResult<Vector3<f64>> {
    match v {
        None => Ok(Vector3::zeros()),
        Some(v) if v.len() == 3 => Ok(Vector3::new(v[0], v[1], v[2])),
        Some(v) => Err(PyValueError::new_err(format!("invalid {name}: expected 3 values, got {}", v.len()))),
    }
}

/// Three floats from a float64 array (read in place) or any sequence.
fn read3(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<[f64; 3]> {
    let bad = |got: String| PyValueError::new_err(format!("invalid {name}: expected 3 values, got {got}"));
    if let Ok(arr) = obj.cast::<PyArray1<f64>>() {
        let ro = arr.readonly();
        let a = ro.as_array();
        return match a.len() {
            3 => Ok([a[0], a[1], a[2]]),
            len => Err(bad(format!("{len}"))),
        };
    }
    obj.extract::<[f64; 3]>().map_err(|_| bad(obj.repr().map_or_else(|_| "?".into(), |r| r.to_string())))
}

#[pyclass(name = "Simulator", module = "sailcore._core")]
pub struct PySimulator {
    sim: Simulator,
    prescribed: Option<Arc<PyPrescribed>>,
}

pub(crate) fn trajectory_dict<'py>(py: Python<'py>, tr: Trajectory, dim: usize, n_probes: usize) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let t_len = tr.t.len();
    d.set_item("t", array(py, tr.t, &[t_len])?)?;
    d.set_item("y", array(py, tr.y, &[t_len, dim])?)?;
    d.set_item("energy", array(py, tr.energy, &[t_len])?)?;
    d.set_item("linear_momentum", array(py, tr.linear_momentum, &[t_len, 3])?)?;
    d.set_item("angular_momentum", array(py, tr.angular_momentum, &[t_len, 3])?)?;
    d.set_item("probes", array(py, tr.probes, &[t_len, n_probes, 3])?)?;
    d.set_item("nfev", tr.nfev)?;
    d.set_item("nsteps", tr.nsteps)?;
    d.set_item("nrejected", tr.nrejected)?;
    Ok(d)
}

/// Integrator settings from the Python arguments (`None`: the defaults); `method` is
/// "RK45" or "DOP853".
pub(crate) fn run_options(
    rtol: f64,
    atol: f64,
    max_step: Option<f64>,
    first_step: Option<f64>,
    max_steps: Option<usize>,
    method: &str,
) -> PyResult<RunOptions> {
    let method = Method::from_name(method)
        .ok_or_else(|| PyValueError::new_err(format!("invalid method: expected \"RK45\" or \"DOP853\", got {method:?}")))?;
    let defaults = RunOptions::default();
    Ok(RunOptions {
        rtol,
        atol,
        first_step,
        max_step: max_step.unwrap_or(f64::INFINITY),
        max_steps: max_steps.unwrap_or(defaults.max_steps),
        method,
    })
}

/// The Python exception of a run's numerical failure, with `.t` (time reached) set and the
/// callback's own exception, if one raised, as its cause.
pub(crate) fn run_error(py: Python<'_>, e: CoreError, cause: Option<PyErr>) -> PyErr {
    let t = time_of(&e);
    let py_err = to_py(e);
    if let Some(cb) = cause {
        py_err.set_cause(py, Some(cb));
    }
    if let Some(t) = t {
        let _ = py_err.value(py).setattr("t", t);
    }
    py_err
}

impl PySimulator {
    /// The core simulator (model, state, held controls).
    pub(crate) fn core(&self) -> &Simulator {
        &self.sim
    }

    fn take_callback_error(&self) -> Option<PyErr> {
        self.prescribed.as_ref().and_then(|p| p.error.lock().unwrap().take())
    }
}

#[pymethods]
impl PySimulator {
    /// `loads`: list of ("pressure", p, varying, luminosity, c) or ("point", node, (fx, fy, fz), follower).
    /// `stiffness_table`: (loads (L,), frequencies_hz (L, m), reference_pressure) or None.
    #[new]
    #[pyo3(signature = (body, formulation, loads, stiffness_table=None, prescribed_omega=None, prescribed_omega_dot=None, prescribed_acceleration=None))]
    fn new(
        body: &PyModalBody,
        formulation: &str,
        loads: Vec<Bound<'_, PyAny>>,
        stiffness_table: Option<(PyReadonlyArrayDyn<'_, f64>, PyReadonlyArrayDyn<'_, f64>, f64)>,
        prescribed_omega: Option<Py<PyAny>>,
        prescribed_omega_dot: Option<Py<PyAny>>,
        prescribed_acceleration: Option<Py<PyAny>>,
    ) -> PyResult<Self> {
        if prescribed_omega.is_none() && (prescribed_omega_dot.is_some() || prescribed_acceleration.is_some()) {
            return Err(PyValueError::new_err(
                "invalid prescribed_omega: expected a callable when prescribed_omega_dot or prescribed_acceleration is given, got None",
            ));
        }
        let formulation = Formulation::from_name(formulation).ok_or_else(|| {
            PyValueError::new_err(format!("invalid formulation: expected \"foreshortening\" or \"conventional\", got {formulation:?}"))
        })?;
        let mut specs = Vec::with_capacity(loads.len());
        for (i, load) in loads.iter().enumerate() {
            let kind: String = load.get_item(0)?.extract()?;
            match kind.as_str() {
                "pressure" => {
                    let (_, p, varying, lum, c): (String, f64, bool, f64, f64) = load.extract()?;
                    let law = if varying { PressureLaw::Varying { luminosity: lum, speed_of_light: c } } else { PressureLaw::Constant(p) };
                    specs.push(LoadSpec::SolarPressure(law));
                }
                "point" => {
                    let (_, node, f, follower): (String, usize, Vec<f64>, bool) = load.extract()?;
                    specs.push(LoadSpec::PointForce { node, force: vec3(&format!("loads[{i}].force"), Some(f))?, follower });
                }
                "solar_point" => {
                    let (_, node, f, follower, p, varying, lum, c): (String, usize, Vec<f64>, bool, f64, bool, f64, f64) = load.extract()?;
                    let law = if varying { PressureLaw::Varying { luminosity: lum, speed_of_light: c } } else { PressureLaw::Constant(p) };
                    let force = vec3(&format!("loads[{i}].force"), Some(f))?;
                    specs.push(LoadSpec::SolarPointForce { node, force, follower, law, reference_pressure: p });
                }
                other => return Err(PyValueError::new_err(format!("invalid loads[{i}]: unknown kind {other:?}"))),
            }
        }
        let table = match stiffness_table {
            None => None,
            Some((loads, freqs, reference_pressure)) => {
                let (loads, shape) = flat("stiffness_table.loads", &loads, &[None])?;
                let (frequencies_hz, fshape) = flat("stiffness_table.frequencies_hz", &freqs, &[Some(shape[0]), None])?;
                Some(StiffnessTable { loads, frequencies_hz, n_columns: fshape[1], reference_pressure })
            }
        };
        let prescribed = prescribed_omega.map(|omega| Arc::new(PyPrescribed {
            omega,
            omega_dot: prescribed_omega_dot,
            acceleration: prescribed_acceleration,
            error: Mutex::new(None),
        }));
        let dyn_prescribed = prescribed.clone().map(|p| p as Arc<dyn PrescribedMotion>);
        let model = Model::new(body.inner.clone(), formulation, &specs, table, dyn_prescribed).map_err(to_py)?;
        let mut out = PySimulator { sim: Simulator::new(Arc::new(model)), prescribed };
        // The initial ω comes from the prescribed motion; surface a failing callback now.
        let st = out.sim.state().clone();
        out.sim.set_state(st).map_err(|e| out.take_callback_error().unwrap_or_else(|| to_py(e)))?;
        Ok(out)
    }

    #[getter]
    fn n_modes(&self) -> usize {
        self.sim.model().n_modes()
    }
    #[getter]
    fn formulation(&self) -> &'static str {
        self.sim.model().integrals().formulation().name()
    }
    #[getter]
    fn probe_names(&self) -> Vec<String> {
        self.sim.model().probe_names().map(str::to_string).collect()
    }
    #[getter]
    fn prescribed(&self) -> bool {
        self.sim.model().is_prescribed()
    }

    /// (t, y (13 + 2n,)) of the current state.
    fn get_state<'py>(&self, py: Python<'py>) -> PyResult<(f64, Bound<'py, PyAny>)> {
        let st = self.sim.state();
        Ok((st.t, array(py, st.y.clone(), &[st.y.len()])?))
    }

    /// Replace t and the state vector; the controls are kept.
    fn set_state(&mut self, t: f64, y: Vec<f64>) -> PyResult<()> {
        let controls = self.sim.state().controls.clone();
        self.sim.set_state(State { t, y, controls }).map_err(|e| self.take_callback_error().unwrap_or_else(|| to_py(e)))
    }

    /// Hold a force and torque at O (body frame) and modal forces until changed.
    #[pyo3(signature = (force=None, torque=None, modal_force=None))]
    fn set_controls(&mut self, force: Option<Vec<f64>>, torque: Option<Vec<f64>>, modal_force: Option<Vec<f64>>) -> PyResult<()> {
        let old = self.sim.state().controls.clone();
        let controls = Controls {
            force: if force.is_some() { vec3("force", force)? } else { old.force },
            torque: if torque.is_some() { vec3("torque", torque)? } else { old.torque },
            modal_force: modal_force.unwrap_or(old.modal_force),
        };
        self.sim.set_controls(controls).map_err(to_py)
    }

    /// Integrate to `t_end`; returns (samples dict, error message or None, time reached).
    #[pyo3(signature = (t_end, rtol, atol, t_eval=None, max_step=None, first_step=None, max_steps=None, method="RK45"))]
    #[allow(clippy::too_many_arguments)]
    fn run<'py>(
        &mut self,
        py: Python<'py>,
        t_end: f64,
        rtol: f64,
        atol: f64,
        t_eval: Option<Vec<f64>>,
        max_step: Option<f64>,
        first_step: Option<f64>,
        max_steps: Option<usize>,
        method: &str,
    ) -> PyResult<(Bound<'py, PyDict>, Option<PyErr>)> {
        let options = run_options(rtol, atol, max_step, first_step, max_steps, method)?;
        let sim = &mut self.sim;
        let outcome = py.detach(|| catch_unwind(AssertUnwindSafe(|| sim.run(t_end, &options, t_eval.as_deref()))));
        let outcome = match outcome {
            Ok(r) => r.map_err(to_py)?,
            Err(_) => return Err(SailcoreError::new_err("internal error: the Rust core panicked during run (please report)")),
        };
        let dim = self.sim.model().state_dim();
        let n_probes = self.sim.model().probe_names().count();
        let err = outcome.error.map(|e| run_error(py, e, self.take_callback_error()));
        Ok((trajectory_dict(py, outcome.trajectory, dim, n_probes)?, err))
    }

    /// Advance exactly `dt` with `substeps` fixed DP5 steps, the controls held; any of
    /// `force`, `torque` (3,) and `modal_force` (n,) given are held from now on.  The
    /// control loop's path: float64 arrays are read in place, nothing is allocated.
    #[pyo3(signature = (dt, substeps=1, force=None, torque=None, modal_force=None))]
    fn step(
        &mut self,
        dt: f64,
        substeps: usize,
        force: Option<&Bound<'_, PyAny>>,
        torque: Option<&Bound<'_, PyAny>>,
        modal_force: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        if force.is_some() || torque.is_some() || modal_force.is_some() {
            let force = force.map(|f| read3("force", f)).transpose()?;
            let torque = torque.map(|f| read3("torque", f)).transpose()?;
            let res = match modal_force {
                None => self.sim.update_controls(force.as_ref(), torque.as_ref(), None),
                Some(m) => match m.cast::<PyArray1<f64>>() {
                    Ok(arr) => {
                        let ro = arr.readonly();
                        match ro.as_slice() {
                            Ok(slice) => self.sim.update_controls(force.as_ref(), torque.as_ref(), Some(slice)),
                            Err(_) => self.sim.update_controls(force.as_ref(), torque.as_ref(), Some(&ro.as_array().to_vec())),
                        }
                    }
                    Err(_) => {
                        let v: Vec<f64> = m.extract().map_err(|_| PyValueError::new_err("invalid modal_force: expected a sequence of floats"))?;
                        self.sim.update_controls(force.as_ref(), torque.as_ref(), Some(&v))
                    }
                },
            };
            res.map_err(to_py)?;
        }
        let res = catch_unwind(AssertUnwindSafe(|| self.sim.step(dt, substeps)));
        match res {
            Ok(r) => r.map_err(|e| self.take_callback_error().unwrap_or_else(|| to_py(e))),
            Err(_) => Err(SailcoreError::new_err("internal error: the Rust core panicked during step (please report)")),
        }
    }

    /// (energy J, linear momentum (3,), angular momentum (3,)) of the current state.
    fn invariants<'py>(&mut self, py: Python<'py>) -> PyResult<(f64, Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let inv = self.sim.invariants().map_err(to_py)?;
        Ok((inv.energy, array(py, inv.linear_momentum.as_slice().to_vec(), &[3])?, array(py, inv.angular_momentum.as_slice().to_vec(), &[3])?))
    }
}
