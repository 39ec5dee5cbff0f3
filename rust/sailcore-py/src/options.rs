//! `RunOptions`: the integrator settings of a run (`Simulator.run`, `run_batch`, `sweep`),
//! read and checked once where Python builds them and handed across the binding as one
//! object.

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use sailcore_core::{Method, RunOptions};

use crate::convert::{count, read_array, Whole};
use crate::errors::invalid;

/// An integrator's name ("RK45", "DOP853", "LAWSON45").
pub(crate) fn parse_method(method: &str) -> PyResult<Method> {
    Method::from_name(method).ok_or_else(|| invalid("method", "\"RK45\", \"DOP853\" or \"LAWSON45\"", format!("{method:?}")))
}

/// The settings of a run, frozen: tolerances, output times, step limits and method, each
/// checked when it is built (the error names the keyword); what depends on the run itself
/// (`t_end`, the state, the samples `t_eval` makes) is checked by the run.
#[pyclass(name = "RunOptions", module = "sailcore._core", frozen)]
#[derive(Clone, Debug, Default)]
pub struct PyRunOptions {
    /// The core's settings of one run.
    pub run: RunOptions,
    /// Output times (`None`: the start and every accepted step).
    pub t_eval: Option<Vec<f64>>,
    /// `max_step` and `max_steps` as given (`None`: no limit, the core's default).
    max_step: Option<f64>,
    max_steps: Option<usize>,
}

#[pymethods]
impl PyRunOptions {
    /// `rtol`, `atol`: finite tolerances > 0; `t_eval`: output times (1-D) or None;
    /// `max_step`, `first_step` (s) or None; `max_steps` (>= 1) or None; `method`: "RK45",
    /// "DOP853" or "LAWSON45".  As `Simulator.run`'s keywords.
    #[new]
    #[pyo3(signature = (*, rtol=1e-6, atol=1e-9, t_eval=None, max_step=None, first_step=None, max_steps=None, method="RK45"))]
    fn new(
        rtol: f64,
        atol: f64,
        t_eval: Option<&Bound<'_, PyAny>>,
        max_step: Option<f64>,
        first_step: Option<f64>,
        max_steps: Option<Whole>,
        method: &str,
    ) -> PyResult<Self> {
        let max_steps = max_steps.map(|m| count("max_steps", m, 1)).transpose()?;
        for (field, v) in [("rtol", rtol), ("atol", atol)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(invalid(field, "a finite tolerance > 0", v));
            }
        }
        let method = parse_method(method)?;
        let t_eval = t_eval.map(|te| read_array("t_eval", te, &[None]).map(|v| v.0)).transpose()?;
        let defaults = RunOptions::default();
        let run = RunOptions {
            rtol,
            atol,
            first_step,
            max_step: max_step.unwrap_or(f64::INFINITY),
            max_steps: max_steps.unwrap_or(defaults.max_steps),
            method,
            ..defaults
        };
        Ok(PyRunOptions { run, t_eval, max_step, max_steps })
    }
    #[getter]
    fn rtol(&self) -> f64 {
        self.run.rtol
    }
    #[getter]
    fn atol(&self) -> f64 {
        self.run.atol
    }
    /// The output times (a new array), or None.
    #[getter]
    fn t_eval<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.t_eval.as_ref().map(|t| PyArray1::from_slice(py, t))
    }
    #[getter]
    fn max_step(&self) -> Option<f64> {
        self.max_step
    }
    #[getter]
    fn first_step(&self) -> Option<f64> {
        self.run.first_step
    }
    #[getter]
    fn max_steps(&self) -> Option<usize> {
        self.max_steps
    }
    #[getter]
    fn method(&self) -> &'static str {
        self.run.method.name()
    }
    /// Pickle as its keywords (`sailcore._pickle.run_options`): a sweep ships them to its
    /// executor's workers.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let args = (self.rtol(), self.atol(), self.t_eval(py), self.max_step, self.run.first_step, self.max_steps, self.method());
        Ok((py.import("sailcore._pickle")?.getattr("run_options")?, args.into_pyobject(py)?))
    }
    fn __repr__(&self) -> String {
        let show = |v: Option<String>| v.unwrap_or_else(|| "None".into());
        let t_eval = self.t_eval.as_ref().map(|t| format!("<{} times>", t.len()));
        format!(
            "RunOptions(rtol={}, atol={}, t_eval={}, max_step={}, first_step={}, max_steps={}, method={:?})",
            self.run.rtol,
            self.run.atol,
            show(t_eval),
            show(self.max_step.map(|v| v.to_string())),
            show(self.run.first_step.map(|v| v.to_string())),
            show(self.max_steps.map(|v| v.to_string())),
            self.method()
        )
    }
}
