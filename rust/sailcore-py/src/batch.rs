//! `_core.run_batch`: many independent runs of one simulator's model in parallel in Rust
//! (`sailcore_core::batch`), the GIL released for the whole batch.

use std::panic::{catch_unwind, AssertUnwindSafe};

use nalgebra::Vector3;
use numpy::PyReadonlyArrayDyn;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sailcore_core::batch::{run_batch as core_run_batch, BatchOptions, BatchRun};
use sailcore_core::{Controls, State};

use crate::convert::flat;
use crate::errors::{to_py, SailcoreError};
use crate::simulator::{run_error, run_options, trajectory_dict, PySimulator};

/// Held inputs of one run as Python passes them: (force (3,), torque (3,), modal_force (n,)).
type PyControls = (Vec<f64>, Vec<f64>, Vec<f64>);

/// Run `B` simulations of `simulator`'s model: initial times `t0` (B,), state vectors
/// `y0` (B, 13 + 2n), end times `t_end` (B,), and per run held controls
/// `controls[i] = (force (3,), torque (3,), modal_force (n,))` or, when None, the
/// simulator's own.  Returns, per run, (samples dict, error or None) as `Simulator.run`;
/// a rejected input raises at once with `.index` set.  `n_threads = 0`: all cores.
#[pyfunction]
#[pyo3(signature = (simulator, t0, y0, t_end, rtol, atol, t_eval=None, max_step=None, first_step=None, max_steps=None, controls=None, n_threads=0, method="RK45"))]
#[allow(clippy::too_many_arguments)]
fn run_batch<'py>(
    py: Python<'py>,
    simulator: PyRef<'py, PySimulator>,
    t0: Vec<f64>,
    y0: PyReadonlyArrayDyn<'py, f64>,
    t_end: Vec<f64>,
    rtol: f64,
    atol: f64,
    t_eval: Option<Vec<f64>>,
    max_step: Option<f64>,
    first_step: Option<f64>,
    max_steps: Option<usize>,
    controls: Option<Vec<PyControls>>,
    n_threads: usize,
    method: &str,
) -> PyResult<Vec<(Bound<'py, PyDict>, Option<PyErr>)>> {
    let sim = simulator.core();
    let model = sim.model().clone();
    if model.is_prescribed() {
        return Err(PyValueError::new_err(
            "invalid simulator: expected a model without a prescribed motion (prescribed_omega and \
             prescribed_acceleration are Python callbacks, which cannot run in parallel), got a prescribed one; \
             run those simulations one after another with Simulator.run",
        ));
    }
    let n_runs = t0.len();
    let dim = model.state_dim();
    let (ys, _) = flat("y0", &y0, &[Some(n_runs), Some(dim)])?;
    if t_end.len() != n_runs {
        return Err(PyValueError::new_err(format!("invalid t_end: expected {n_runs} values (one per run), got {}", t_end.len())));
    }
    if let Some(c) = &controls {
        if c.len() != n_runs {
            return Err(PyValueError::new_err(format!("invalid controls: expected {n_runs} entries (one per run), got {}", c.len())));
        }
    }
    let vec3 = |name: &str, i: usize, v: &[f64]| -> PyResult<Vector3<f64>> {
        match v.len() {
            3 => Ok(Vector3::new(v[0], v[1], v[2])),
            len => Err(PyValueError::new_err(format!("invalid controls[{i}].{name}: expected 3 values, got {len}"))),
        }
    };
    let mut runs = Vec::with_capacity(n_runs);
    for i in 0..n_runs {
        let held = match &controls {
            None => sim.state().controls.clone(),
            Some(c) => {
                let (f, tq, m) = &c[i];
                Controls { force: vec3("force", i, f)?, torque: vec3("torque", i, tq)?, modal_force: m.clone() }
            }
        };
        let y = ys[i * dim..(i + 1) * dim].to_vec();
        runs.push(BatchRun { state: State { t: t0[i], y, controls: held }, t_end: t_end[i] });
    }
    let options = BatchOptions { run: run_options(rtol, atol, max_step, first_step, max_steps, method)?, t_eval, n_threads };
    let outcomes = py.detach(|| catch_unwind(AssertUnwindSafe(|| core_run_batch(&model, &runs, &options))));
    let outcomes = outcomes.map_err(|_| SailcoreError::new_err("internal error: the Rust core panicked during run_batch (please report)"))?;
    let n_probes = model.probe_names().count();
    let mut out = Vec::with_capacity(n_runs);
    for (i, outcome) in outcomes.into_iter().enumerate() {
        match outcome {
            Ok(o) => {
                let err = o.error.map(|e| run_error(py, e, None));
                out.push((trajectory_dict(py, o.trajectory, dim, n_probes)?, err));
            }
            Err(e) => {
                let err = to_py(e);
                err.value(py).setattr("index", i)?;
                return Err(err);
            }
        }
    }
    Ok(out)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(run_batch, m)?)
}
