//! `LinearModel`: the core's linear model (`sailcore_core::linear`) as read-only numpy
//! arrays with the names of every row and column, and its conversion to python-control.

use nalgebra::DMatrix;
use numpy::PyArray2;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sailcore_core::{Discretization, LinearModel};

use crate::convert::frozen_array;
use crate::errors::{guarded, invalid, to_py};

/// δẋ = A δx + B δu, δy = C δx + D δu about a state of the reduced model, with exact
/// derivatives (docs/formulation.md §7).  States: `[δposition (3, inertial), δattitude
/// (small rotation vector, 3, body), q (n), δvelocity (3), δomega (3, body), qdot (n)]`.
#[pyclass(name = "LinearModel", module = "sailcore._core", frozen)]
pub struct PyLinearModel {
    a: Py<PyArray2<f64>>,
    b: Py<PyArray2<f64>>,
    c: Py<PyArray2<f64>>,
    d: Py<PyArray2<f64>>,
    state_names: Vec<String>,
    input_names: Vec<String>,
    output_names: Vec<String>,
    residual: Vec<f64>,
    /// The core's model, kept for `discretize`.
    core: LinearModel,
}

/// A read-only (rows × cols) float64 array of a column-major nalgebra matrix.
fn frozen_matrix(py: Python<'_>, m: &DMatrix<f64>) -> PyResult<Py<PyArray2<f64>>> {
    let row_major = m.transpose();
    Ok(frozen_array(py, row_major.as_slice(), &[m.nrows(), m.ncols()])?.cast_into::<PyArray2<f64>>()?.unbind())
}

impl PyLinearModel {
    pub fn new(py: Python<'_>, lin: LinearModel) -> PyResult<Self> {
        Ok(PyLinearModel {
            a: frozen_matrix(py, &lin.a)?,
            b: frozen_matrix(py, &lin.b)?,
            c: frozen_matrix(py, &lin.c)?,
            d: frozen_matrix(py, &lin.d)?,
            state_names: lin.state_names.clone(),
            input_names: lin.input_names.clone(),
            output_names: lin.output_names.clone(),
            residual: lin.residual.clone(),
            core: lin,
        })
    }
}

#[pymethods]
impl PyLinearModel {
    /// State matrix (12 + 2n, 12 + 2n), read-only.
    #[getter(A)]
    fn a(&self, py: Python<'_>) -> Py<PyArray2<f64>> {
        self.a.clone_ref(py)
    }
    /// Input matrix (12 + 2n, inputs), read-only.
    #[getter(B)]
    fn b(&self, py: Python<'_>) -> Py<PyArray2<f64>> {
        self.b.clone_ref(py)
    }
    /// Output matrix (outputs, 12 + 2n), read-only.
    #[getter(C)]
    fn c(&self, py: Python<'_>) -> Py<PyArray2<f64>> {
        self.c.clone_ref(py)
    }
    /// Feedthrough (outputs, inputs): zero for the outputs offered, read-only.
    #[getter(D)]
    fn d(&self, py: Python<'_>) -> Py<PyArray2<f64>> {
        self.d.clone_ref(py)
    }
    /// Names of the states, in the order of the rows of A (e.g. "position_x", "attitude_y", "q1").
    #[getter]
    fn state_names(&self) -> Vec<String> {
        self.state_names.clone()
    }
    /// Names of the inputs, in the order of the columns of B (e.g. "torque_x").
    #[getter]
    fn input_names(&self) -> Vec<String> {
        self.input_names.clone()
    }
    /// Names of the outputs, in the order of the rows of C (e.g. "attitude_x", "omega_z").
    #[getter]
    fn output_names(&self) -> Vec<String> {
        self.output_names.clone()
    }
    /// The nominal accelerations `[R̈_O (3, inertial), ω̇ (3, body), q̈ (n)]` at the state
    /// linearised about: zero at an equilibrium; otherwise A is the instantaneous
    /// linearisation about a moving state.
    #[getter]
    fn residual(&self) -> Vec<f64> {
        self.residual.clone()
    }
    /// Whether the state linearised about is an equilibrium: every nominal acceleration
    /// below `tol` (in its own units).
    #[pyo3(signature = (tol=1e-12))]
    fn is_equilibrium(&self, tol: f64) -> bool {
        self.residual.iter().all(|r| r.abs() <= tol)
    }
    /// Sample time (s) of a discrete model; `None` for the continuous one.
    #[getter]
    fn dt(&self) -> Option<f64> {
        self.core.dt
    }
    /// The model sampled at `dt` (s) by `method` ("zoh": the input held over each sample,
    /// as `Simulator.step` holds it; "tustin"/"bilinear"), with the same state, input and
    /// output names: x[k+1] = A x[k] + B u[k], y[k] = C x[k] + D u[k].
    #[pyo3(signature = (dt, method="zoh"))]
    fn discretize(&self, py: Python<'_>, dt: f64, method: &str) -> PyResult<PyLinearModel> {
        let m = Discretization::from_name(method).ok_or_else(|| invalid("method", "\"zoh\", \"tustin\" or \"bilinear\"", format!("{method:?}")))?;
        let lin = guarded("discretize", || py.detach(|| self.core.discretize(dt, m)).map_err(to_py))?;
        PyLinearModel::new(py, lin)
    }
    /// The model as a `control.StateSpace` with the state, input and output names, and
    /// `dt` for a discrete model (python-control must be installed:
    /// `pip install 'sailcore[control]'`).
    fn to_statespace<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let control = py.import("control").map_err(|e| {
            let err = pyo3::exceptions::PyImportError::new_err("LinearModel.to_statespace needs python-control: pip install 'sailcore[control]'");
            err.set_cause(py, Some(e));
            err
        })?;
        let kwargs = PyDict::new(py);
        kwargs.set_item("states", self.state_names.clone())?;
        kwargs.set_item("inputs", self.input_names.clone())?;
        kwargs.set_item("outputs", self.output_names.clone())?;
        let np = py.import("numpy")?;
        let copy = |m: &Py<PyArray2<f64>>| np.call_method1("array", (m.clone_ref(py),));
        let (a, b, c, d) = (copy(&self.a)?, copy(&self.b)?, copy(&self.c)?, copy(&self.d)?);
        match self.core.dt {
            Some(dt) => control.call_method("ss", (a, b, c, d, dt), Some(&kwargs)),
            None => control.call_method("ss", (a, b, c, d), Some(&kwargs)),
        }
    }
    fn __repr__(&self) -> String {
        let dt = self.core.dt.map_or(String::new(), |dt| format!(", dt={dt}"));
        format!("LinearModel(states={}, inputs={:?}, outputs={:?}{dt})", self.state_names.len(), self.input_names, self.output_names)
    }
}
