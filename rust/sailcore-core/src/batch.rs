//! Many independent runs of one shared [`Model`] (parameter sweeps over initial states and
//! controls, Monte Carlo), in parallel on scoped threads.
//!
//! Each run gets its own [`Simulator`] (state + workspace) on the one immutable
//! `Arc<Model>`, in free motion (a prescribed motion belongs to a simulator); threads take the next unstarted run from an atomic counter, so long and
//! short runs balance themselves.  Results come back in the order of the runs, whatever
//! thread ran them, and do not depend on the number of threads (each run is a pure
//! function of its inputs).

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use crate::error::CoreError;
use crate::model::Model;
use crate::interrupt::Interrupt;
use crate::simulator::{RunOptions, RunOutcome, Simulator, State, Trajectory};

/// One run of a batch: its initial state (t, y, held controls) and its end time.
#[derive(Clone, Debug, PartialEq)]
pub struct BatchRun {
    /// Initial state; validated as by [`Simulator::set_state`].
    pub state: State,
    /// End time, s (≥ `state.t`).
    pub t_end: f64,
}

/// Settings shared by every run of a batch.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BatchOptions {
    /// Integrator settings of every run.
    pub run: RunOptions,
    /// Output times of every run (sorted); `None`: the start and every accepted step.
    pub t_eval: Option<Vec<f64>>,
    /// Worker threads; `0` = `std::thread::available_parallelism()`.  Never more than runs.
    pub n_threads: usize,
}

/// Number of worker threads `options.n_threads` resolves to for `n_runs` runs.
pub fn thread_count(options: &BatchOptions, n_runs: usize) -> usize {
    let wanted = if options.n_threads == 0 {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        options.n_threads
    };
    wanted.min(n_runs).max(1)
}

/// Run every `runs[i]` on `model` and return its outcome at index `i`: `Err` when the
/// run's input was rejected (bad state, t_end, t_eval), `Ok` with the trajectory (and
/// `error` set on a numerical failure, as [`Simulator::run`]) otherwise.
///
/// Runs execute in parallel on [`thread_count`] scoped threads; the caller's thread waits.
pub fn run_batch(model: &Arc<Model>, runs: &[BatchRun], options: &BatchOptions) -> Vec<Result<RunOutcome, CoreError>> {
    run_batch_interruptible(model, runs, options, None)
}

/// [`run_batch`] with a cancellation hook: every run polls `interrupt` as
/// [`Simulator::set_interrupt`] describes.  Once it fires, the running runs end with
/// `error = Some(CoreError::Interrupted { t })` and their trajectories up to `t`, and the
/// runs not yet started come back at once as `Ok` outcomes with an empty trajectory and
/// `Interrupted { t: state.t }` (their initial time), so every index still has an outcome.
pub fn run_batch_interruptible(model: &Arc<Model>, runs: &[BatchRun], options: &BatchOptions, interrupt: Option<&Arc<dyn Interrupt>>) -> Vec<Result<RunOutcome, CoreError>> {
    let n_runs = runs.len();
    let slots: Vec<Mutex<Option<Result<RunOutcome, CoreError>>>> = (0..n_runs).map(|_| Mutex::new(None)).collect();
    let next = AtomicUsize::new(0);
    let worker = || {
        // One simulator per thread, re-used from run to run (its workspace is sized once).
        let mut sim = Simulator::new(model.clone());
        sim.set_interrupt(interrupt.cloned());
        loop {
            let i = next.fetch_add(1, Ordering::Relaxed);
            if i >= n_runs {
                break;
            }
            let run = &runs[i];
            if interrupt.is_some_and(|h| h.interrupted()) {
                let error = Some(CoreError::Interrupted { t: run.state.t });
                *slots[i].lock().unwrap_or_else(|e| e.into_inner()) = Some(Ok(RunOutcome { trajectory: Trajectory::default(), error }));
                continue;
            }
            let outcome = sim
                .set_state(run.state.clone())
                .and_then(|()| sim.run(run.t_end, &options.run, options.t_eval.as_deref()));
            *slots[i].lock().unwrap_or_else(|e| e.into_inner()) = Some(outcome);
        }
    };
    let n_threads = thread_count(options, n_runs);
    if n_threads == 1 {
        worker();
    } else {
        std::thread::scope(|scope| {
            for _ in 0..n_threads {
                scope.spawn(worker);
            }
        });
    }
    slots
        .into_iter()
        .map(|slot| slot.into_inner().unwrap_or_else(|e| e.into_inner()).expect("every run was taken by a worker"))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::examples::skewed_cross;
    use crate::{Controls, Formulation, LoadSpec, PressureLaw, PAPER_PRESSURE};

    fn model() -> Arc<Model> {
        let loads = [LoadSpec::SolarPressure { law: PressureLaw::Constant(PAPER_PRESSURE), reference_pressure: PAPER_PRESSURE }];
        Arc::new(Model::new(Arc::new(skewed_cross(3, 6, 20.0)), Formulation::Foreshortening, &loads, None).unwrap())
    }

    fn runs(model: &Model, count: usize) -> Vec<BatchRun> {
        (0..count)
            .map(|i| {
                let lay = model.layout();
                let mut y = vec![0.0; lay.dim()];
                y[lay.quaternion().start] = 1.0;
                y[lay.q().start] = 0.01 * i as f64;
                let controls = Controls { torque: nalgebra::Vector3::new(0.0, 0.0, 1e-3 * i as f64), ..Controls::default() };
                BatchRun { state: State { t: 0.0, y, controls }, t_end: 10.0 + i as f64 }
            })
            .collect()
    }

    #[test]
    fn batch_equals_serial_runs_in_order_for_any_thread_count() {
        let model = model();
        let runs = runs(&model, 7);
        let options = |n_threads| BatchOptions { run: RunOptions { rtol: 1e-8, atol: 1e-10, ..Default::default() }, t_eval: None, n_threads };
        let serial: Vec<Vec<f64>> = runs
            .iter()
            .map(|r| {
                let mut sim = Simulator::new(model.clone());
                sim.set_state(r.state.clone()).unwrap();
                sim.run(r.t_end, &options(1).run, None).unwrap().trajectory.y
            })
            .collect();
        for n_threads in [1, 2, 3, 0] {
            let out = run_batch(&model, &runs, &options(n_threads));
            assert_eq!(out.len(), runs.len());
            for (i, o) in out.into_iter().enumerate() {
                let o = o.unwrap();
                assert!(o.error.is_none());
                assert_eq!(o.trajectory.y, serial[i], "run {i}, {n_threads} threads: bit-identical to a serial run");
                assert_eq!(*o.trajectory.t.last().unwrap(), runs[i].t_end);
            }
        }
    }

    #[test]
    fn a_rejected_run_is_reported_at_its_index_and_the_others_complete() {
        let model = model();
        let mut runs = runs(&model, 3);
        runs[1].t_end = -1.0;
        runs[2].state.y.pop();
        let out = run_batch(&model, &runs, &BatchOptions { t_eval: Some(vec![0.0, 5.0]), n_threads: 2, ..Default::default() });
        assert!(out[0].as_ref().is_ok_and(|o| o.trajectory.t == [0.0, 5.0]));
        assert!(matches!(&out[1], Err(CoreError::InvalidInput { field, .. }) if field == "t_end"));
        assert!(matches!(&out[2], Err(CoreError::InvalidInput { field, .. }) if field == "state"));
        assert!(run_batch(&model, &[], &BatchOptions::default()).is_empty());
    }
}
