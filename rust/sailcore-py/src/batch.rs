//! `run_batch`: many independent runs of one simulator's model in parallel in Rust
//! (`sailcore_core::batch`), the GIL released for the whole batch.

use numpy::PyArray2;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sailcore_core::batch::{run_batch_interruptible, BatchOptions, BatchRun};
use sailcore_core::{Controls, State};

use crate::convert::{count, read_array, read_vec3};
use crate::errors::{guarded, invalid, to_py};
use crate::signals::watched;
use crate::simulator::{failure, run_options, warn_large_deformation, PySimulator, PyTrajectory};

const STATE_FIELDS: [&str; 7] = ["t", "position", "velocity", "quaternion", "omega", "q", "qdot"];

/// Run B simulations of `simulator`'s model, each from `initial_states[i]` to `t_end[i]`.
///
/// `initial_states`: B dicts of `Simulator.set_state` fields (`t` included), each applied
/// on top of the simulator's current state, or a (B, 13 + 2n) array of state vectors
/// (blocks as `Model.state_layout`) at the simulator's time.  `controls`: None (the
/// simulator's held inputs) or B dicts with `force`, `torque` (3,) and `modal_force` (n,).
/// Returns B Trajectory objects; one whose run failed numerically has `.error` set.  A
/// rejected input raises at once (InputError with `.index`).  `n_threads = 0`: all cores.
#[pyfunction]
#[pyo3(signature = (simulator, initial_states, t_end, *, rtol=1e-6, atol=1e-9, t_eval=None, max_step=None, first_step=None, max_steps=None, method="RK45", controls=None, n_threads=0))]
#[allow(clippy::too_many_arguments)]
fn run_batch(
    py: Python<'_>,
    simulator: PyRef<'_, PySimulator>,
    initial_states: &Bound<'_, PyAny>,
    t_end: &Bound<'_, PyAny>,
    rtol: f64,
    atol: f64,
    t_eval: Option<&Bound<'_, PyAny>>,
    max_step: Option<f64>,
    first_step: Option<f64>,
    max_steps: Option<i128>,
    method: &str,
    controls: Option<&Bound<'_, PyAny>>,
    n_threads: i128,
) -> PyResult<Vec<PyTrajectory>> {
    let max_steps = max_steps.map(|m| count("max_steps", m, 1)).transpose()?;
    let n_threads = count("n_threads", n_threads, 0)?;
    if simulator.is_prescribed() {
        return Err(invalid(
            "simulator",
            "a simulator without a prescribed motion (its callbacks are Python functions, which cannot run in parallel); run those one after another with Simulator.run",
            "a prescribed one",
        ));
    }
    let sim = simulator.lock()?;
    let model = sim.model().clone();
    let layout = model.layout();
    let dim = layout.dim();
    let with_index = |i: usize, e: PyErr| -> PyErr {
        let _ = e.value(py).setattr("index", i);
        e
    };
    // Initial states.
    let mut states: Vec<State> = Vec::new();
    if let Ok(arr) = initial_states.cast::<PyArray2<f64>>() {
        let (ys, shape) = read_array("initial_states", arr.as_any(), &[None, Some(dim)])?;
        for row in ys.chunks_exact(dim).take(shape[0]) {
            states.push(State { t: sim.state().t, y: row.to_vec(), controls: sim.state().controls.clone() });
        }
    } else {
        let items = initial_states.try_iter().map_err(|_| {
            invalid("initial_states", "a list of dicts of state fields or a (B, 13 + 2n) array", initial_states.repr().map(|r| r.to_string()).unwrap_or_default())
        })?;
        for (i, item) in items.enumerate() {
            let item = item?;
            let d = item.cast::<PyDict>().map_err(|_| with_index(i, invalid(&format!("initial_states[{i}]"), "a dict of state fields", item.get_type().name().map(|n| n.to_string()).unwrap_or_default())))?;
            let mut st = sim.state().clone();
            for (k, v) in d.iter() {
                let key: String = k.extract()?;
                if !STATE_FIELDS.contains(&key.as_str()) {
                    return Err(with_index(i, invalid(&format!("initial_states[{i}]"), &format!("fields among {STATE_FIELDS:?}"), format!("{key:?}"))));
                }
                let field = format!("initial_states[{i}].{key}");
                if key == "t" {
                    st.t = v.extract::<f64>().map_err(|_| with_index(i, invalid(&field, "a time in s", v.repr().map(|r| r.to_string()).unwrap_or_default())))?;
                    continue;
                }
                let r = layout.range(&key).expect("a layout field");
                let (vals, _) = read_array(&field, &v, &[Some(r.len())]).map_err(|e| with_index(i, e))?;
                st.y[r].copy_from_slice(&vals);
            }
            states.push(st);
        }
    }
    let n_runs = states.len();
    // End times.
    let t_ends: Vec<f64> = match t_end.extract::<f64>() {
        Ok(t) => vec![t; n_runs],
        Err(_) => {
            let (v, _) = read_array("t_end", t_end, &[Some(n_runs)])?;
            v
        }
    };
    // Held inputs.
    if let Some(c) = controls {
        let list: Vec<Bound<'_, PyAny>> = c.try_iter()?.collect::<PyResult<_>>()?;
        if list.len() != n_runs {
            return Err(invalid("controls", &format!("{n_runs} entries (one per run)"), list.len()));
        }
        for (i, (item, st)) in list.iter().zip(states.iter_mut()).enumerate() {
            let d = item.cast::<PyDict>().map_err(|_| with_index(i, invalid(&format!("controls[{i}]"), "a dict with keys force, torque, modal_force", item.repr().map(|r| r.to_string()).unwrap_or_default())))?;
            let mut held = Controls { modal_force: vec![0.0; model.n_modes()], ..Controls::default() };
            for (k, v) in d.iter() {
                let key: String = k.extract()?;
                let field = format!("controls[{i}].{key}");
                match key.as_str() {
                    "force" => held.force = read_vec3(&field, &v).map_err(|e| with_index(i, e))?,
                    "torque" => held.torque = read_vec3(&field, &v).map_err(|e| with_index(i, e))?,
                    "modal_force" => held.modal_force = read_array(&field, &v, &[Some(model.n_modes())]).map_err(|e| with_index(i, e))?.0,
                    _ => return Err(with_index(i, invalid(&format!("controls[{i}]"), "keys among force, torque, modal_force", format!("{key:?}")))),
                }
            }
            st.controls = held;
        }
    }
    drop(sim);
    let runs: Vec<BatchRun> = states.into_iter().zip(t_ends).map(|(state, t_end)| BatchRun { state, t_end }).collect();
    let t_eval = t_eval.map(|te| read_array("t_eval", te, &[None]).map(|v| v.0)).transpose()?;
    let options = BatchOptions { run: run_options(rtol, atol, max_step, first_step, max_steps, method)?, t_eval, n_threads };
    // Ctrl-C: the runs go on worker threads while this thread watches Python's signals.
    let (outcomes, raised) = guarded("run_batch", || Ok(watched(py, |hook| run_batch_interruptible(&model, &runs, &options, Some(&hook)))))?;
    if let Some(raised) = raised {
        // Ctrl-C: the KeyboardInterrupt carries every run's samples up to where it stopped.
        let partial = outcomes
            .into_iter()
            .filter_map(Result::ok)
            .map(|o| Py::new(py, PyTrajectory::new(o.trajectory, &model, None)))
            .collect::<PyResult<Vec<_>>>()?;
        raised.value(py).setattr("trajectories", partial)?;
        return Err(raised);
    }
    let mut out = Vec::with_capacity(n_runs);
    if let Some(o) = outcomes.iter().flatten().find(|o| o.trajectory.is_large_deformation(model.body().size())) {
        warn_large_deformation(py, &o.trajectory, &model)?;
    }
    for (i, outcome) in outcomes.into_iter().enumerate() {
        match outcome {
            Ok(o) => {
                let err = o.error.map(|e| {
                    let err = failure(py, e, None);
                    let _ = err.value(py).setattr("index", i);
                    err.into_value(py).into_any()
                });
                out.push(PyTrajectory::new(o.trajectory, &model, err));
            }
            Err(e) => return Err(with_index(i, to_py(e))),
        }
    }
    Ok(out)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(run_batch, m)?)
}
