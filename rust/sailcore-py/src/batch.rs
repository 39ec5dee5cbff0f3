//! `run_batch`: many independent runs of one simulator's model in parallel in Rust
//! (`sailcore_core::batch`), the GIL released for the whole batch.

use std::collections::HashMap;
use std::sync::Arc;

use numpy::PyArray2;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sailcore_core::batch::{run_batch_interruptible, thread_count, BatchOptions, BatchRun};
use sailcore_core::{Controls, CoreError, Model, Simulator, State};

use crate::convert::{count, read_array, read_vec3, Whole};
use crate::errors::{guarded, invalid, to_py};
use crate::signals::{progress_callback, watched, CancelToken};
use crate::model::{load_spec, PyModel};
use crate::simulator::{failure, run_options, PySimulator};
use crate::state::overwrite_from_dict;
use crate::trajectory::{warn_large_deformation, PyTrajectory};

/// Run B simulations of `simulator`'s model, each from `initial_states[i]` to `t_end[i]`.
///
/// `initial_states`: B dicts of `Simulator.set_state` fields (`t` included), each applied
/// on top of the simulator's current state, or a (B, 13 + 2n) array of state vectors
/// (blocks as `Model.state_layout`) at the simulator's time.  `controls`: None (the
/// simulator's held inputs) or B dicts with `force`, `torque` (3,) and `modal_force` (n,).
/// `models`: None or B entries, each None (the simulator's model) or a `Model` of that run
/// (other body, formulation, loads, table, damping); a run with a model of its own starts
/// from that model's rest state (t = 0, identity attitude, undeformed, no held inputs) with
/// its `initial_states` and `controls` entries on top.  `loads`: None or B entries, each
/// None or a sequence of SolarPressure/PointForce: the run's model (its own or the
/// simulator's) with these loads instead (integral constants, table and damping kept; one
/// model per distinct pair of model and loads object).
/// Returns B Trajectory objects; one whose run failed numerically has `.error` set.  A
/// rejected input raises at once (InputError with `.index`).  `n_threads = 0`: all cores
/// (`batch_thread_count` says how many a batch uses).  `progress`: a callable given the
/// fraction of all runs' simulated time done, called about every 20 ms from this thread.
#[pyfunction]
#[pyo3(signature = (simulator, initial_states, t_end, *, rtol=1e-6, atol=1e-9, t_eval=None, max_step=None, first_step=None, max_steps=None, method="RK45", controls=None, n_threads=Whole(0), models=None, loads=None, progress=None, cancel=None))]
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
    max_steps: Option<Whole>,
    method: &str,
    controls: Option<&Bound<'_, PyAny>>,
    n_threads: Whole,
    models: Option<&Bound<'_, PyAny>>,
    loads: Option<&Bound<'_, PyAny>>,
    progress: Option<&Bound<'_, PyAny>>,
    cancel: Option<PyRef<'_, CancelToken>>,
) -> PyResult<Vec<PyTrajectory>> {
    let progress = progress_callback(progress)?;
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
    let with_index = |i: usize, e: PyErr| -> PyErr {
        let _ = e.value(py).setattr("index", i);
        e
    };
    // Per-run models: their own (`models`), then other loads (`loads`); `None`: the batch's.
    fn per_run<'py>(name: &str, arg: Option<&Bound<'py, PyAny>>) -> PyResult<Option<Vec<Bound<'py, PyAny>>>> {
        arg.map(|a| {
            a.try_iter()
                .map_err(|_| invalid(name, "a sequence with one entry per run", a.get_type().name().map(|n| n.to_string()).unwrap_or_default()))?
                .collect::<PyResult<Vec<_>>>()
        })
        .transpose()
    }
    let own_models = per_run("models", models)?;
    let own_loads = per_run("loads", loads)?;
    let mut run_models: Vec<Option<Arc<Model>>> = Vec::new();
    if let Some(list) = &own_models {
        for (i, m) in list.iter().enumerate() {
            run_models.push(if m.is_none() {
                None
            } else {
                let m = m.cast::<PyModel>().map_err(|_| with_index(i, invalid(&format!("models[{i}]"), "a sailcore.Model or None", m.get_type().name().map(|n| n.to_string()).unwrap_or_default())))?;
                Some(m.get().inner.clone())
            });
        }
    }
    if let Some(list) = &own_loads {
        if own_models.is_some() && list.len() != run_models.len() {
            return Err(invalid("loads", &format!("{} entries (one per run, as models)", run_models.len()), list.len()));
        }
        run_models.resize(list.len(), None);
        // One model per distinct (model, loads object): runs that share them share the Arc.
        let mut made: HashMap<(usize, usize), Arc<Model>> = HashMap::new();
        for (i, (l, slot)) in list.iter().zip(run_models.iter_mut()).enumerate() {
            if l.is_none() {
                continue;
            }
            let base = slot.clone().unwrap_or_else(|| model.clone());
            let key = (Arc::as_ptr(&base) as usize, l.as_ptr() as usize);
            if let Some(m) = made.get(&key) {
                *slot = Some(m.clone());
                continue;
            }
            let handles: Vec<Bound<'_, PyAny>> = l.try_iter().map_err(|_| with_index(i, invalid(&format!("loads[{i}]"), "a sequence of SolarPressure/PointForce or None", l.get_type().name().map(|n| n.to_string()).unwrap_or_default())))?.collect::<PyResult<_>>()?;
            let specs = handles.iter().enumerate().map(|(j, h)| load_spec(j, h)).collect::<PyResult<Vec<_>>>().map_err(|e| with_index(i, e))?;
            // The core names `loads[j]...` of the run's list: `loads[i][j]...` here.
            let m = Arc::new(base.with_loads(&specs, base.stiffness_table().cloned()).map_err(|e| match e {
                CoreError::InvalidInput { field, expected, got } => {
                    let field = match field.strip_prefix("loads") {
                        Some(rest) => format!("loads[{i}]{rest}"),
                        None => format!("loads[{i}]: {field}"),
                    };
                    with_index(i, to_py(CoreError::InvalidInput { field, expected, got }))
                }
                e => with_index(i, to_py(e)),
            })?);
            made.insert(key, m.clone());
            *slot = Some(m);
        }
    }
    // The state a run starts from before its entries: the simulator's, or the rest state of
    // a model of its own (loads alone keep the simulator's state).
    let own_start = |i: usize| own_models.as_ref().is_some_and(|l| l.get(i).is_some_and(|m| !m.is_none()));
    let mut rest: HashMap<usize, State> = HashMap::new();
    let mut start = |i: usize| -> State {
        match run_models.get(i).and_then(Option::as_ref) {
            Some(m) if own_start(i) => rest.entry(Arc::as_ptr(m) as usize).or_insert_with(|| Simulator::new(m.clone()).state().clone()).clone(),
            _ => sim.state().clone(),
        }
    };
    // Initial states.
    let mut states: Vec<State> = Vec::new();
    if let Ok(arr) = initial_states.cast::<PyArray2<f64>>() {
        let dim = model.layout().dim();
        let (ys, shape) = read_array("initial_states", arr.as_any(), &[None, Some(dim)])?;
        for (i, row) in ys.chunks_exact(dim).take(shape[0]).enumerate() {
            states.push(State { y: row.to_vec(), ..start(i) });
        }
    } else {
        let items = initial_states.try_iter().map_err(|_| {
            invalid("initial_states", "a list of dicts of state fields or a (B, 13 + 2n) array", initial_states.repr().map(|r| r.to_string()).unwrap_or_default())
        })?;
        for (i, item) in items.enumerate() {
            let item = item?;
            let d = item.cast::<PyDict>().map_err(|_| with_index(i, invalid(&format!("initial_states[{i}]"), "a dict of state fields", item.get_type().name().map(|n| n.to_string()).unwrap_or_default())))?;
            let mut st = start(i);
            let layout = run_models.get(i).and_then(Option::as_ref).unwrap_or(&model).layout();
            overwrite_from_dict(&mut st, layout, &format!("initial_states[{i}]"), d).map_err(|e| with_index(i, e))?;
            states.push(st);
        }
    }
    let n_runs = states.len();
    if !run_models.is_empty() && run_models.len() != n_runs {
        let field = if own_models.is_some() { "models" } else { "loads" };
        return Err(invalid(field, &format!("{n_runs} entries (one per run)"), run_models.len()));
    }
    run_models.resize(n_runs, None);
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
            let n_modes = run_models[i].as_ref().unwrap_or(&model).n_modes();
            let mut held = Controls { modal_force: vec![0.0; n_modes], ..Controls::default() };
            for (k, v) in d.iter() {
                let key: String = k.extract()?;
                let field = format!("controls[{i}].{key}");
                match key.as_str() {
                    "force" => held.force = read_vec3(&field, &v).map_err(|e| with_index(i, e))?,
                    "torque" => held.torque = read_vec3(&field, &v).map_err(|e| with_index(i, e))?,
                    "modal_force" => held.modal_force = read_array(&field, &v, &[Some(n_modes)]).map_err(|e| with_index(i, e))?.0,
                    _ => return Err(with_index(i, invalid(&format!("controls[{i}]"), "keys among force, torque, modal_force", format!("{key:?}")))),
                }
            }
            st.controls = held;
        }
    }
    drop(sim);
    let runs: Vec<BatchRun> = states.into_iter().zip(t_ends).zip(run_models).map(|((state, t_end), model)| BatchRun { state, t_end, model }).collect();
    let t_eval = t_eval.map(|te| read_array("t_eval", te, &[None]).map(|v| v.0)).transpose()?;
    let options = BatchOptions { run: run_options(rtol, atol, max_step, first_step, max_steps, method)?, t_eval, n_threads };
    // Ctrl-C: the runs go on worker threads while this thread watches Python's signals.
    let cancel = cancel.as_deref();
    let (outcomes, raised) = guarded("run_batch", || Ok(watched(py, progress, cancel, |hook| run_batch_interruptible(&model, &runs, &options, Some(&hook)))))?;
    if let Some(raised) = raised {
        // Ctrl-C: the KeyboardInterrupt carries every run's samples up to where it stopped.
        let partial = outcomes
            .into_iter()
            .zip(&runs)
            .filter_map(|(o, run)| o.ok().map(|o| (o, run)))
            .map(|(o, run)| Py::new(py, PyTrajectory::new(o.trajectory, run.model.as_ref().unwrap_or(&model), None)))
            .collect::<PyResult<Vec<_>>>()?;
        raised.value(py).setattr("trajectories", partial)?;
        return Err(raised);
    }
    let mut out = Vec::with_capacity(n_runs);
    let model_of = |i: usize| runs[i].model.as_ref().unwrap_or(&model);
    if let Some((i, o)) = outcomes.iter().enumerate().find_map(|(i, o)| o.as_ref().ok().filter(|o| o.trajectory.is_large_deformation(model_of(i).body().size())).map(|o| (i, o))) {
        warn_large_deformation(py, &o.trajectory, model_of(i))?;
    }
    for (i, outcome) in outcomes.into_iter().enumerate() {
        match outcome {
            Ok(o) => {
                let err = o.error.map(|e| {
                    let err = failure(py, e, None);
                    let _ = err.value(py).setattr("index", i);
                    err.into_value(py).into_any()
                });
                out.push(PyTrajectory::new(o.trajectory, model_of(i), err));
            }
            Err(e) => return Err(with_index(i, to_py(e))),
        }
    }
    Ok(out)
}

/// The number of threads `run_batch(..., n_threads=n_threads)` uses for `n_runs` runs
/// (`n_threads = 0`: the machine's available parallelism; never more than the runs).
#[pyfunction]
#[pyo3(signature = (n_runs, n_threads=Whole(0)))]
fn batch_thread_count(n_runs: Whole, n_threads: Whole) -> PyResult<usize> {
    let n_runs = count("n_runs", n_runs, 0)?;
    let n_threads = count("n_threads", n_threads, 0)?;
    Ok(thread_count(&BatchOptions { n_threads, ..Default::default() }, n_runs))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(run_batch, m)?)?;
    m.add_function(wrap_pyfunction!(batch_thread_count, m)?)
}
