//! `run_batch`: many independent runs in parallel in Rust (`sailcore_core::batch`), the GIL
//! released for the whole batch.  Each run is on a simulator's model or on one of its own,
//! with other loads if it names them (resolved by the core's `RunModels`), and starts from
//! the simulator's state or its own model's rest state, its entries on top.

use std::collections::HashMap;
use std::sync::Arc;

use numpy::PyArray2;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sailcore_core::batch::{run_batch_interruptible, thread_count, BatchOptions, BatchRun, RunModels};
use sailcore_core::{Controls, CoreError, LoadSpec, Model, RunOutcome, State};

use crate::convert::{count, read_array, read_vec3, Whole};
use crate::errors::{guarded, invalid, to_py};
use crate::model::{load_spec, PyModel};
use crate::options::PyRunOptions;
use crate::signals::{progress_callback, watched, CancelToken};
use crate::simulator::{failure, PySimulator};
use crate::state::overwrite_from_dict;
use crate::trajectory::{warn_large_deformation, PyTrajectory};

/// The error `e` of run `i`, with `.index` set.
fn at(py: Python<'_>, i: usize, e: PyErr) -> PyErr {
    let _ = e.value(py).setattr("index", i);
    e
}

fn type_name(v: &Bound<'_, PyAny>) -> String {
    v.get_type().name().map(|n| n.to_string()).unwrap_or_default()
}

/// A per-run argument's entries (`None`: not given).
fn per_run<'py>(name: &str, arg: Option<&Bound<'py, PyAny>>) -> PyResult<Option<Vec<Bound<'py, PyAny>>>> {
    arg.map(|a| a.try_iter().map_err(|_| invalid(name, "a sequence with one entry per run", type_name(a)))?.collect::<PyResult<Vec<_>>>())
        .transpose()
}

/// What the runs take when they name nothing of their own: the simulator's model and its
/// state (with its held inputs).
fn simulator_start(simulator: &PySimulator) -> PyResult<(Arc<Model>, State)> {
    if simulator.is_prescribed() {
        return Err(invalid(
            "simulator",
            "a simulator without a prescribed motion (its callbacks are Python functions, which cannot run in parallel); run those one after another with Simulator.run",
            "a prescribed one",
        ));
    }
    let sim = simulator.lock()?;
    Ok((sim.model().clone(), sim.state().clone()))
}

/// Each run's model of its own (`models[i]`), `None` where it takes the simulator's (refused
/// without a simulator).
fn own_models(py: Python<'_>, list: &[Bound<'_, PyAny>], simulator: bool) -> PyResult<Vec<Option<Arc<Model>>>> {
    let mut own = Vec::with_capacity(list.len());
    for (i, m) in list.iter().enumerate() {
        if m.is_none() && simulator {
            own.push(None);
            continue;
        }
        let expected = if simulator { "a sailcore.Model or None" } else { "a sailcore.Model (no simulator given)" };
        let m = m.cast::<PyModel>().map_err(|_| at(py, i, invalid(&format!("models[{i}]"), expected, type_name(m))))?;
        own.push(Some(m.get().inner.clone()));
    }
    Ok(own)
}

/// Each run's other loads (`loads[i]`, `None`: its model's): one core list per distinct
/// Python object, so that runs given the same object share one model (`RunModels`).
fn other_loads(py: Python<'_>, list: &[Bound<'_, PyAny>]) -> PyResult<Vec<Option<Arc<[LoadSpec]>>>> {
    let mut read: HashMap<usize, Arc<[LoadSpec]>> = HashMap::new();
    let mut loads = Vec::with_capacity(list.len());
    for (i, l) in list.iter().enumerate() {
        if l.is_none() {
            loads.push(None);
            continue;
        }
        if let Some(specs) = read.get(&(l.as_ptr() as usize)) {
            loads.push(Some(specs.clone()));
            continue;
        }
        let expected = "a sequence of SolarPressure/PointForce or None";
        let handles: Vec<Bound<'_, PyAny>> = l.try_iter().map_err(|_| at(py, i, invalid(&format!("loads[{i}]"), expected, type_name(l))))?.collect::<PyResult<_>>()?;
        let specs: Arc<[LoadSpec]> = handles.iter().enumerate().map(|(j, h)| load_spec(j, h)).collect::<PyResult<Vec<_>>>().map_err(|e| at(py, i, e))?.into();
        read.insert(l.as_ptr() as usize, specs.clone());
        loads.push(Some(specs));
    }
    Ok(loads)
}

/// Each run's model, resolved by the core (its own or `base`, with its other loads); a load
/// the model cannot take is named `loads[i][j]...` (the core names it `loads[j]...`).
fn resolve_models(py: Python<'_>, base: &Arc<Model>, own: &[Option<Arc<Model>>], loads: &[Option<Arc<[LoadSpec]>>], n_runs: usize) -> PyResult<Vec<Arc<Model>>> {
    let mut resolver = RunModels::new(base.clone());
    (0..n_runs)
        .map(|i| {
            let model = own.get(i).and_then(Option::as_ref);
            resolver.resolve(model, loads.get(i).and_then(Option::as_ref)).map_err(|e| match e {
                CoreError::InvalidInput { field, expected, got } => {
                    let field = match field.strip_prefix("loads") {
                        Some(rest) => format!("loads[{i}]{rest}"),
                        None => format!("loads[{i}]: {field}"),
                    };
                    at(py, i, to_py(CoreError::InvalidInput { field, expected, got }))
                }
                e => at(py, i, to_py(e)),
            })
        })
        .collect()
}

/// `initial_states` as given: B state vectors (a (B, dim) array) or B dicts of state fields.
enum Initial<'py> {
    Vectors(Vec<Vec<f64>>),
    Dicts(Vec<Bound<'py, PyAny>>),
}

impl<'py> Initial<'py> {
    /// Read `arg`; `dim`: the length of a state vector of the batch's model.
    fn read(arg: &Bound<'py, PyAny>, dim: usize) -> PyResult<Self> {
        if let Ok(arr) = arg.cast::<PyArray2<f64>>() {
            let (ys, _) = read_array("initial_states", arr.as_any(), &[None, Some(dim)])?;
            return Ok(Initial::Vectors(ys.chunks_exact(dim).map(<[f64]>::to_vec).collect()));
        }
        let items = arg
            .try_iter()
            .map_err(|_| invalid("initial_states", "a list of dicts of state fields or a (B, 13 + 2n) array", arg.repr().map(|r| r.to_string()).unwrap_or_default()))?;
        Ok(Initial::Dicts(items.collect::<PyResult<_>>()?))
    }
    fn len(&self) -> usize {
        match self {
            Initial::Vectors(v) => v.len(),
            Initial::Dicts(d) => d.len(),
        }
    }
    /// Each run's state: `starts[i]` with its entry on top (a vector replaces `y`).
    fn states(self, py: Python<'py>, starts: Vec<State>, models: &[Arc<Model>]) -> PyResult<Vec<State>> {
        match self {
            Initial::Vectors(ys) => Ok(ys.into_iter().zip(starts).map(|(y, start)| State { y, ..start }).collect()),
            Initial::Dicts(items) => items
                .iter()
                .zip(starts)
                .enumerate()
                .map(|(i, (item, mut st))| {
                    let d = item.cast::<PyDict>().map_err(|_| at(py, i, invalid(&format!("initial_states[{i}]"), "a dict of state fields", type_name(item))))?;
                    overwrite_from_dict(&mut st, models[i].layout(), &format!("initial_states[{i}]"), d).map_err(|e| at(py, i, e))?;
                    Ok(st)
                })
                .collect(),
        }
    }
}

/// The end time of every run: one for all, or (B,).
fn end_times(t_end: &Bound<'_, PyAny>, n_runs: usize) -> PyResult<Vec<f64>> {
    match t_end.extract::<f64>() {
        Ok(t) => Ok(vec![t; n_runs]),
        Err(_) => Ok(read_array("t_end", t_end, &[Some(n_runs)])?.0),
    }
}

/// The held inputs of every run from `controls` (B dicts with `force`, `torque`, `modal_force`),
/// in place of those of its start.
fn hold_controls(py: Python<'_>, controls: &Bound<'_, PyAny>, states: &mut [State], models: &[Arc<Model>]) -> PyResult<()> {
    let list: Vec<Bound<'_, PyAny>> = controls.try_iter()?.collect::<PyResult<_>>()?;
    if list.len() != states.len() {
        return Err(invalid("controls", &format!("{} entries (one per run)", states.len()), list.len()));
    }
    for (i, (item, st)) in list.iter().zip(states.iter_mut()).enumerate() {
        let d = item.cast::<PyDict>().map_err(|_| at(py, i, invalid(&format!("controls[{i}]"), "a dict with keys force, torque, modal_force", item.repr().map(|r| r.to_string()).unwrap_or_default())))?;
        let n_modes = models[i].n_modes();
        let mut held = Controls { modal_force: vec![0.0; n_modes], ..Controls::default() };
        for (k, v) in d.iter() {
            let key: String = k.extract()?;
            let field = format!("controls[{i}].{key}");
            match key.as_str() {
                "force" => held.force = read_vec3(&field, &v).map_err(|e| at(py, i, e))?,
                "torque" => held.torque = read_vec3(&field, &v).map_err(|e| at(py, i, e))?,
                "modal_force" => held.modal_force = read_array(&field, &v, &[Some(n_modes)]).map_err(|e| at(py, i, e))?.0,
                _ => return Err(at(py, i, invalid(&format!("controls[{i}]"), "keys among force, torque, modal_force", format!("{key:?}")))),
            }
        }
        st.controls = held;
    }
    Ok(())
}

/// The runs' outcomes as Trajectory objects (a numerical failure in `.error`, with
/// `.index`); a rejected run raises, naming its index.  Warns once about a large deformation.
fn trajectories(py: Python<'_>, outcomes: Vec<Result<RunOutcome, CoreError>>, models: &[Arc<Model>]) -> PyResult<Vec<PyTrajectory>> {
    let large = outcomes.iter().enumerate().find_map(|(i, o)| o.as_ref().ok().filter(|o| o.trajectory.is_large_deformation(models[i].body().size())).map(|o| (i, o)));
    if let Some((i, o)) = large {
        warn_large_deformation(py, &o.trajectory, &models[i])?;
    }
    let mut out = Vec::with_capacity(outcomes.len());
    for (i, outcome) in outcomes.into_iter().enumerate() {
        let o = outcome.map_err(|e| at(py, i, to_py(e)))?;
        let err = o.error.map(|e| at(py, i, failure(py, e, None)).into_value(py).into_any());
        out.push(PyTrajectory::new(o.trajectory, &models[i], err));
    }
    Ok(out)
}

/// Ctrl-C (or a cancelled token): the `KeyboardInterrupt` `raised`, carrying every run's
/// samples up to where it stopped (`.trajectories`).
fn interrupted(py: Python<'_>, raised: PyErr, outcomes: Vec<Result<RunOutcome, CoreError>>, models: &[Arc<Model>]) -> PyErr {
    let partial = outcomes
        .into_iter()
        .zip(models)
        .filter_map(|(o, m)| o.ok().map(|o| (o, m)))
        .map(|(o, m)| Py::new(py, PyTrajectory::new(o.trajectory, m, None)))
        .collect::<PyResult<Vec<_>>>();
    match partial.and_then(|p| raised.value(py).setattr("trajectories", p)) {
        Ok(()) => raised,
        Err(e) => e,
    }
}

/// Run B simulations, each from `initial_states[i]` to `t_end[i]` with `options` (a
/// RunOptions, shared by all runs; None: its defaults).
///
/// `simulator`: the model and the state of the runs that name no model of their own (a
/// simulator without a prescribed motion; its state is not changed), or None when `models`
/// names every run's.  `initial_states`: B dicts of `Simulator.set_state` fields (`t`
/// included), each applied on top of the run's start, or a (B, 13 + 2n) array of state
/// vectors (blocks as `Model.state_layout`) at the start's time.  `controls`: None (the
/// start's held inputs) or B dicts with `force`, `torque` (3,) and `modal_force` (n,).
/// `models`: None or B entries, each None (the simulator's model) or a `Model` of that run
/// (other body, formulation, loads, table, damping); a run with a model of its own starts
/// from that model's rest state (t = 0, identity attitude, undeformed, no held inputs) with
/// its `initial_states` and `controls` entries on top.  `loads`: None or B entries, each
/// None or a sequence of SolarPressure/PointForce: the run's model (its own or the
/// simulator's) with these loads instead (integral constants, table and damping kept; one
/// model per distinct pair of model and loads object).
/// Returns B Trajectory objects; one whose run failed numerically has `.error` set.  A
/// rejected input raises (InputError with `.index`).  `n_threads = 0`: all cores
/// (`batch_thread_count` says how many a batch uses).  `progress`: a callable given the
/// fraction of all runs' simulated time done, called about every 20 ms from this thread.
#[pyfunction]
#[pyo3(signature = (simulator, initial_states, t_end, options=None, *, controls=None, n_threads=Whole(0), models=None, loads=None, progress=None, cancel=None))]
#[allow(clippy::too_many_arguments)]
fn run_batch(
    py: Python<'_>,
    simulator: Option<PyRef<'_, PySimulator>>,
    initial_states: &Bound<'_, PyAny>,
    t_end: &Bound<'_, PyAny>,
    options: Option<PyRef<'_, PyRunOptions>>,
    controls: Option<&Bound<'_, PyAny>>,
    n_threads: Whole,
    models: Option<&Bound<'_, PyAny>>,
    loads: Option<&Bound<'_, PyAny>>,
    progress: Option<&Bound<'_, PyAny>>,
    cancel: Option<PyRef<'_, CancelToken>>,
) -> PyResult<Vec<PyTrajectory>> {
    let progress = progress_callback(progress)?;
    let n_threads = count("n_threads", n_threads, 0)?;
    let start = simulator.as_deref().map(simulator_start).transpose()?;
    // What each run names of its own: a model, other loads.
    let own = match per_run("models", models)? {
        Some(list) => Some(own_models(py, &list, start.is_some())?),
        None if start.is_none() => return Err(invalid("models", "a Model for every run when no simulator is given", "None")),
        None => None,
    };
    let other = per_run("loads", loads)?.map(|list| other_loads(py, &list)).transpose()?;
    if let (Some(own), Some(other)) = (&own, &other) {
        if own.len() != other.len() {
            return Err(invalid("loads", &format!("{} entries (one per run, as models)", own.len()), other.len()));
        }
    }
    let (own, other) = (own.unwrap_or_default(), other.unwrap_or_default());
    // The batch's model: the simulator's, else the first run's (every run has its own).
    let base = match (&start, own.first()) {
        (Some((m, _)), _) => m.clone(),
        (None, Some(Some(m))) => m.clone(),
        // no simulator and no model: nothing to run, or nothing to run it on
        _ if initial_states.len().is_ok_and(|n| n == 0) => return Ok(Vec::new()),
        _ => return Err(invalid("models", "a Model for every run when no simulator is given", "no models")),
    };
    let given = own.len().max(other.len());
    let run_models = resolve_models(py, &base, &own, &other, given)?;
    let initial = Initial::read(initial_states, base.layout().dim())?;
    let n_runs = initial.len();
    if (given > 0 || start.is_none()) && given != n_runs {
        let field = if !own.is_empty() || start.is_none() { "models" } else { "loads" };
        return Err(invalid(field, &format!("{n_runs} entries (one per run)"), given));
    }
    let run_models = if given == 0 { vec![base.clone(); n_runs] } else { run_models };
    // Where each run starts: its own model's rest state, else the simulator's.
    let starts: Vec<State> = (0..n_runs)
        .map(|i| match (own.get(i).and_then(Option::as_ref), &start) {
            (Some(m), _) => State::at_rest(m.layout()),
            (None, Some((_, state))) => state.clone(),
            (None, None) => unreachable!("without a simulator every run has a model"),
        })
        .collect();
    let mut states = initial.states(py, starts, &run_models)?;
    let t_ends = end_times(t_end, n_runs)?;
    if let Some(c) = controls {
        hold_controls(py, c, &mut states, &run_models)?;
    }
    let runs: Vec<BatchRun> = states.into_iter().zip(t_ends).zip(&run_models).map(|((state, t_end), m)| BatchRun { model: Some(m.clone()), ..BatchRun::new(state, t_end) }).collect();
    let options = options.as_deref().cloned().unwrap_or_default();
    let options = BatchOptions { run: options.run, t_eval: options.t_eval, n_threads };
    // Ctrl-C: the runs go on worker threads while this thread watches Python's signals.
    let cancel = cancel.as_deref();
    let (outcomes, raised) = guarded("run_batch", || Ok(watched(py, progress, cancel, |hook| run_batch_interruptible(&base, &runs, &options, Some(&hook)))))?;
    match raised {
        Some(raised) => Err(interrupted(py, raised, outcomes, &run_models)),
        None => trajectories(py, outcomes, &run_models),
    }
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
