//! Many independent runs of one shared [`Model`] (parameter sweeps over initial states and
//! controls, Monte Carlo), in parallel on scoped threads.
//!
//! Each run gets its own [`Simulator`] (state + workspace) on the batch's immutable
//! `Arc<Model>`, or on a model of its own ([`BatchRun::model`]: other damping, stiffness
//! table or body, for sweeps), with other loads if it names them ([`BatchRun::loads`]);
//! [`RunModels`] resolves each run's model once, before any run starts.  Runs are in free
//! motion (a prescribed motion belongs to a simulator); threads take the next unstarted run from an atomic counter, longest
//! simulated span first, so long and short runs balance themselves, and keep their
//! simulator from run to run while the model stays the same.  Results come back in the order of the runs, whatever
//! thread ran them, and do not depend on the number of threads (each run is a pure
//! function of its inputs).

use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use crate::error::CoreError;
use crate::loads::LoadSpec;
use crate::model::Model;
use crate::interrupt::Interrupt;
use crate::simulator::{RunOptions, RunOutcome, Simulator, State, Trajectory};

/// One run of a batch: its initial state (t, y, held controls), its end time and, if it
/// differs from the batch's, its model and its loads.
#[derive(Clone, Debug)]
pub struct BatchRun {
    /// Initial state; validated as by [`Simulator::set_state`] against the run's model.
    pub state: State,
    /// End time, s (≥ `state.t`).
    pub t_end: f64,
    /// The run's own model (per-run loads, damping, stiffness table, body); `None`: the
    /// batch's.  Runs that share a model should share the `Arc` (a worker keeps its
    /// simulator while consecutive runs have the same `Arc`).
    pub model: Option<Arc<Model>>,
    /// Other loads in place of those of the run's model (its own or the batch's): the same
    /// integral constants, stiffness table and damping ([`Model::with_loads`]); `None`: the
    /// model's own.  Runs that share the `Arc` (and the model) share one model.
    pub loads: Option<Arc<[LoadSpec]>>,
}

impl BatchRun {
    /// A run on the batch's model.
    pub fn new(state: State, t_end: f64) -> Self {
        BatchRun { state, t_end, model: None, loads: None }
    }
}

/// The address of what an `Arc` points to, as a key (the `Arc`s are kept alive beside it).
fn address<T: ?Sized>(a: &Arc<T>) -> usize {
    Arc::as_ptr(a).cast::<()>() as usize
}

/// A pair of model and loads (kept alive, so that no address is reused) and the model made
/// of them.
type Made = (Arc<Model>, Arc<[LoadSpec]>, Arc<Model>);

/// The models of a batch's runs, resolved once per distinct pair of model and loads: a run's
/// own model (else the batch's) with its other loads ([`BatchRun::loads`]) through
/// [`Model::with_loads`] (the model's stiffness table kept).  Runs given the same `Arc`s get
/// the same `Arc<Model>`, so a worker keeps its simulator across them.
pub struct RunModels {
    batch: Arc<Model>,
    /// (model, loads) by their addresses.
    made: HashMap<(usize, usize), Made>,
}

impl RunModels {
    /// A resolver whose runs without a model of their own take `batch`.
    pub fn new(batch: Arc<Model>) -> Self {
        RunModels { batch, made: HashMap::new() }
    }

    /// The model of a run given `model` (its own, `None`: the batch's) and `loads` (other
    /// loads, `None`: the model's).  A load the model cannot take (a probe it lacks, ...) is
    /// an [`CoreError::InvalidInput`] naming it `loads[j]...`.
    pub fn resolve(&mut self, model: Option<&Arc<Model>>, loads: Option<&Arc<[LoadSpec]>>) -> Result<Arc<Model>, CoreError> {
        let base = model.unwrap_or(&self.batch);
        let Some(loads) = loads else { return Ok(base.clone()) };
        let key = (address(base), address(loads));
        if let Some((_, _, made)) = self.made.get(&key) {
            return Ok(made.clone());
        }
        let made = Arc::new(base.with_loads(loads, base.stiffness_table().cloned())?);
        self.made.insert(key, (base.clone(), loads.clone(), made.clone()));
        Ok(made)
    }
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

/// Run every `runs[i]` on its model (`model` when it has none of its own, with its loads
/// if it has other loads: [`RunModels`]) and return its outcome at index `i`: `Err` when the
/// run's input was rejected (bad loads, state, t_end, t_eval), `Ok` with the trajectory (and
/// `error` set on a numerical failure, as [`Simulator::run`]) otherwise.
///
/// Runs execute in parallel on [`thread_count`] threads: the caller's and scoped ones.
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
    // Every run's model, resolved before any run starts (one model per distinct pair).
    let mut resolver = RunModels::new(model.clone());
    let models: Vec<Result<Arc<Model>, CoreError>> = runs.iter().map(|r| resolver.resolve(r.model.as_ref(), r.loads.as_ref())).collect();
    let slots: Vec<Mutex<Option<Result<RunOutcome, CoreError>>>> = (0..n_runs).map(|_| Mutex::new(None)).collect();
    // Longest runs first (by simulated time, the best guess of their cost before running
    // them), so that no long run is left alone at the end: the counter hands out `order`.
    let mut order: Vec<usize> = (0..n_runs).collect();
    order.sort_by(|&a, &b| {
        let span = |i: usize| runs[i].t_end - runs[i].state.t;
        span(b).total_cmp(&span(a)) // a total order even with NaN (rejected later, per run)
    });
    let next = AtomicUsize::new(0);
    let progress = interrupt.map(|hook| Arc::new(BatchProgress::new(hook.clone(), runs)));
    let worker = || {
        // One simulator per thread, re-used from run to run while the model stays the same
        // (its workspace is sized once).
        let mut sim: Option<Simulator> = None;
        loop {
            let k = next.fetch_add(1, Ordering::Relaxed);
            if k >= n_runs {
                break;
            }
            let i = order[k];
            let run = &runs[i];
            let run_model = match &models[i] {
                Ok(m) => m,
                Err(e) => {
                    // rejected: done, as far as the batch's progress goes
                    if let Some(p) = &progress {
                        RunProgress { batch: p.clone(), index: i }.progress(1.0);
                    }
                    *slots[i].lock().unwrap_or_else(|e| e.into_inner()) = Some(Err(e.clone()));
                    continue;
                }
            };
            let sim = match &mut sim {
                Some(s) if Arc::ptr_eq(s.model(), run_model) => s,
                slot => slot.insert(Simulator::new(run_model.clone())),
            };
            // The run's hook: the batch's, with its progress weighted into the batch's.
            let run_hook = progress.as_ref().map(|p| Arc::new(RunProgress { batch: p.clone(), index: i }));
            sim.set_interrupt(run_hook.clone().map(|h| h as Arc<dyn Interrupt>));
            if interrupt.is_some_and(|h| h.interrupted()) {
                let error = Some(CoreError::Interrupted { t: run.state.t });
                *slots[i].lock().unwrap_or_else(|e| e.into_inner()) = Some(Ok(RunOutcome { trajectory: Trajectory::default(), error }));
                continue;
            }
            let outcome = sim
                .set_state(run.state.clone())
                .and_then(|()| sim.run(run.t_end, &options.run, options.t_eval.as_deref()));
            if let Some(h) = &run_hook {
                h.progress(1.0);
            }
            *slots[i].lock().unwrap_or_else(|e| e.into_inner()) = Some(outcome);
        }
    };
    let n_threads = thread_count(options, n_runs);
    // The caller's thread is one of the workers: n_threads - 1 are spawned.
    std::thread::scope(|scope| {
        for _ in 1..n_threads {
            scope.spawn(worker);
        }
        worker();
    });
    slots
        .into_iter()
        .map(|slot| slot.into_inner().unwrap_or_else(|e| e.into_inner()).expect("every run was taken by a worker"))
        .collect()
}

/// Fixed-point unit of [`BatchProgress`]: the whole batch is `PROGRESS_SCALE`.
const PROGRESS_SCALE: f64 = (1u64 << 52) as f64;

/// The progress of a batch, summed over its runs in O(1) per report: each run's share of
/// the simulated time of all runs (equal shares when none spans any time), in fixed point.
struct BatchProgress {
    hook: Arc<dyn Interrupt>,
    /// The share of each run (sums to 1).
    weights: Vec<f64>,
    /// What each run reported last, fixed point.
    done: Vec<AtomicU64>,
    /// Their sum, fixed point.
    total: AtomicU64,
}

impl BatchProgress {
    fn new(hook: Arc<dyn Interrupt>, runs: &[BatchRun]) -> Self {
        let spans: Vec<f64> = runs.iter().map(|r| (r.t_end - r.state.t).max(0.0)).map(|s| if s.is_finite() { s } else { 0.0 }).collect();
        let sum: f64 = spans.iter().sum();
        let weights = if sum > 0.0 { spans.iter().map(|s| s / sum).collect() } else { vec![1.0 / runs.len().max(1) as f64; runs.len()] };
        BatchProgress { hook, weights, done: runs.iter().map(|_| AtomicU64::new(0)).collect(), total: AtomicU64::new(0) }
    }
}

/// The hook one run of a batch polls: the batch's hook, its progress weighted by the run's
/// share.
struct RunProgress {
    batch: Arc<BatchProgress>,
    index: usize,
}

impl Interrupt for RunProgress {
    fn interrupted(&self) -> bool {
        self.batch.hook.interrupted()
    }
    fn progress(&self, fraction: f64) {
        let b = &self.batch;
        let new = (b.weights[self.index] * fraction.clamp(0.0, 1.0) * PROGRESS_SCALE) as u64;
        let old = b.done[self.index].swap(new, Ordering::Relaxed);
        // wrapping: a run may report less than before (a rejected step's stage times)
        let total = b.total.fetch_add(new.wrapping_sub(old), Ordering::Relaxed).wrapping_add(new.wrapping_sub(old));
        b.hook.progress((total as f64 / PROGRESS_SCALE).min(1.0));
    }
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
                BatchRun::new(State { t: 0.0, y, controls }, 10.0 + i as f64)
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
    fn runs_with_models_of_their_own_equal_serial_runs_on_those_models() {
        // Per-run loads (with_loads shares the integrals), damping and another body (other
        // n_modes, so another state size) in one batch, interleaved so that workers switch
        // models; every run is bit-identical to a serial run on a model built from scratch.
        let base = model();
        let pressure = |p: f64| LoadSpec::SolarPressure { law: PressureLaw::Constant(p), reference_pressure: PAPER_PRESSURE };
        let tip = LoadSpec::PointForce { node: "tip3".into(), force: nalgebra::Vector3::new(0.0, 0.0, 0.01), follower: true, scale: None };
        let body = base.body().clone();
        let fresh = |loads: &[LoadSpec]| Arc::new(Model::new(body.clone(), Formulation::Foreshortening, loads, None).unwrap());
        let half = Arc::new(base.with_loads(&[pressure(0.5 * PAPER_PRESSURE), tip.clone()], None).unwrap());
        let damped = Arc::new(fresh(&[pressure(PAPER_PRESSURE)]).as_ref().clone().with_damping(&[0.02]).unwrap());
        let other = Arc::new(Model::new(Arc::new(skewed_cross(2, 4, 10.0)), Formulation::Conventional, &[pressure(2.0 * PAPER_PRESSURE)], None).unwrap());
        let at_rest = |m: &Model, q0: f64| {
            let lay = m.layout();
            let mut y = vec![0.0; lay.dim()];
            y[lay.quaternion().start] = 1.0;
            y[lay.q().start] = q0;
            State { t: 0.0, y, controls: Controls { modal_force: vec![0.0; m.n_modes()], ..Controls::default() } }
        };
        let mut runs = Vec::new();
        for i in 0..3 {
            let q0 = 0.01 * i as f64;
            runs.push(BatchRun::new(at_rest(&base, q0), 20.0));
            runs.push(BatchRun { model: Some(half.clone()), ..BatchRun::new(at_rest(&half, q0), 20.0) });
            runs.push(BatchRun { model: Some(other.clone()), ..BatchRun::new(at_rest(&other, q0), 20.0) });
            runs.push(BatchRun { model: Some(damped.clone()), ..BatchRun::new(at_rest(&damped, q0), 20.0) });
        }
        // The references: models built by Model::new (so with_loads must equal it).
        let half_fresh = fresh(&[pressure(0.5 * PAPER_PRESSURE), tip]);
        let options = BatchOptions { run: RunOptions { rtol: 1e-8, atol: 1e-10, ..Default::default() }, t_eval: None, n_threads: 2 };
        let serial: Vec<Vec<f64>> = runs
            .iter()
            .map(|r| {
                let m = match &r.model {
                    Some(m) if Arc::ptr_eq(m, &half) => half_fresh.clone(),
                    Some(m) => m.clone(),
                    None => base.clone(),
                };
                let mut sim = Simulator::new(m);
                sim.set_state(r.state.clone()).unwrap();
                sim.run(r.t_end, &options.run, None).unwrap().trajectory.y
            })
            .collect();
        let out = run_batch(&base, &runs, &options);
        for (i, o) in out.into_iter().enumerate() {
            assert_eq!(o.unwrap().trajectory.y, serial[i], "run {i}");
        }
        // The models differ where they should: half the pressure moves less than the base.
        let (y_base, y_half) = (&serial[0], &serial[1]);
        assert_ne!(y_base, y_half);
        assert_eq!(half.loads().len(), 2);
        assert_eq!(damped.damping(), Some(&[0.02; 3][..]));
        assert!(half.damping().is_none());
        // A run's state is checked against its own model.
        let bad = vec![BatchRun { model: Some(other.clone()), ..BatchRun::new(at_rest(&base, 0.0), 1.0) }];
        assert!(matches!(&run_batch(&base, &bad, &options)[0], Err(CoreError::InvalidInput { field, .. }) if field == "state"));
    }

    #[test]
    fn per_run_loads_resolve_once_per_pair_and_equal_models_built_with_them() {
        // Runs naming other loads run on `with_loads` models, one per distinct (model, loads)
        // pair of `Arc`s, bit-identical to serial runs on models built by Model::new; a load
        // the model cannot take rejects that run alone, at its index.
        let base = model();
        let pressure = |p: f64| LoadSpec::SolarPressure { law: PressureLaw::Constant(p), reference_pressure: PAPER_PRESSURE };
        let tip = LoadSpec::PointForce { node: "tip3".into(), force: nalgebra::Vector3::new(0.0, 0.0, 0.01), follower: true, scale: None };
        let half: Arc<[LoadSpec]> = vec![pressure(0.5 * PAPER_PRESSURE), tip.clone()].into();
        let double: Arc<[LoadSpec]> = vec![pressure(2.0 * PAPER_PRESSURE)].into();
        let bad: Arc<[LoadSpec]> = vec![LoadSpec::PointForce { node: "tip9".into(), force: nalgebra::Vector3::z(), follower: false, scale: None }].into();
        let damped = Arc::new(base.as_ref().clone().with_damping(&[0.02]).unwrap());
        let mut runs = runs(&base, 5);
        runs[1].loads = Some(half.clone());
        runs[2].loads = Some(half.clone());
        runs[3] = BatchRun { model: Some(damped.clone()), loads: Some(double.clone()), ..runs[3].clone() };
        runs[4].loads = Some(bad.clone());
        let options = BatchOptions { run: RunOptions { rtol: 1e-8, atol: 1e-10, ..Default::default() }, t_eval: None, n_threads: 2 };
        let fresh = |loads: &[LoadSpec], damping: Option<&[f64]>| {
            let m = Model::new(base.body().clone(), Formulation::Foreshortening, loads, None).unwrap();
            Arc::new(match damping {
                Some(z) => m.with_damping(z).unwrap(),
                None => m,
            })
        };
        let references = [base.clone(), fresh(&half, None), fresh(&half, None), fresh(&double, Some(&[0.02]))];
        let out = run_batch(&base, &runs, &options);
        for (i, m) in references.iter().enumerate() {
            let mut sim = Simulator::new(m.clone());
            sim.set_state(runs[i].state.clone()).unwrap();
            let serial = sim.run(runs[i].t_end, &options.run, None).unwrap().trajectory.y;
            assert_eq!(out[i].as_ref().unwrap().trajectory.y, serial, "run {i}");
        }
        assert!(matches!(&out[4], Err(CoreError::InvalidInput { field, .. }) if field == "loads[0].probe"));
        // One model per pair: the same Arcs give the same model, another pair another.
        let mut resolver = RunModels::new(base.clone());
        let a = resolver.resolve(None, Some(&half)).unwrap();
        assert!(Arc::ptr_eq(&a, &resolver.resolve(Some(&base), Some(&half)).unwrap()));
        assert!(!Arc::ptr_eq(&a, &resolver.resolve(Some(&damped), Some(&half)).unwrap()));
        let copy: Arc<[LoadSpec]> = half.to_vec().into();
        assert!(!Arc::ptr_eq(&a, &resolver.resolve(None, Some(&copy)).unwrap()));
        assert!(Arc::ptr_eq(&resolver.resolve(None, None).unwrap(), &base));
        assert!(Arc::ptr_eq(&resolver.resolve(Some(&damped), None).unwrap(), &damped));
        assert_eq!(resolver.resolve(Some(&damped), Some(&half)).unwrap().damping(), Some(&[0.02; 3][..]));
    }

    #[test]
    fn a_batch_reports_its_progress_through_the_interrupt_hook() {
        // Each run's share of [t0, t_end] is weighted by its span and summed: the batch ends at 1.
        struct Record(Mutex<Vec<f64>>);
        impl Interrupt for Record {
            fn interrupted(&self) -> bool {
                false
            }
            fn progress(&self, fraction: f64) {
                self.0.lock().unwrap().push(fraction);
            }
        }
        let model = model();
        let mut runs = runs(&model, 3);
        runs[0].t_end = 60.0;
        let hook = Arc::new(Record(Mutex::new(Vec::new())));
        let dyn_hook: Arc<dyn Interrupt> = hook.clone();
        let options = BatchOptions { run: RunOptions::default(), t_eval: None, n_threads: 2 };
        let out = run_batch_interruptible(&model, &runs, &options, Some(&dyn_hook));
        assert!(out.iter().all(|o| o.as_ref().is_ok_and(|o| o.error.is_none())));
        let seen = hook.0.lock().unwrap();
        assert!(seen.len() > runs.len(), "only {} reports", seen.len());
        assert!(seen.iter().all(|f| (0.0..=1.0).contains(f)));
        assert!(seen.iter().any(|f| *f > 0.05 && *f < 0.95), "no report in between: {seen:?}");
        let last = seen.iter().cloned().fold(0.0, f64::max);
        assert!((last - 1.0).abs() < 1e-12, "ended at {last}");
    }

    #[test]
    fn the_longest_runs_start_first_and_the_results_stay_in_order() {
        // Results come back in input order, each equal to a run on its own, whatever order
        // the runs started in.
        let model = model();
        let mut runs = runs(&model, 4);
        runs[1].t_end = 40.0;
        runs[3].state.t = 5.0;
        runs[3].t_end = f64::NAN; // rejected, at its index
        let options = BatchOptions { run: RunOptions::default(), t_eval: None, n_threads: 1 };
        let out = run_batch(&model, &runs, &options);
        for i in 0..3 {
            let mut sim = Simulator::new(model.clone());
            sim.set_state(runs[i].state.clone()).unwrap();
            assert_eq!(out[i].as_ref().unwrap().trajectory.y, sim.run(runs[i].t_end, &options.run, None).unwrap().trajectory.y, "run {i}");
        }
        assert!(matches!(&out[3], Err(CoreError::InvalidInput { field, .. }) if field == "t_end"));
        // Which run starts first: a hook that lets the first run begin and stops everything at
        // its next poll (the runs not started come back empty).
        struct AfterFirst(AtomicUsize);
        impl Interrupt for AfterFirst {
            fn interrupted(&self) -> bool {
                self.0.fetch_add(1, Ordering::Relaxed) >= 1
            }
        }
        let hook: Arc<dyn Interrupt> = Arc::new(AfterFirst(AtomicUsize::new(0)));
        runs[3].t_end = 30.0;
        let out = run_batch_interruptible(&model, &runs, &options, Some(&hook));
        let started: Vec<bool> = out.iter().map(|o| !o.as_ref().unwrap().trajectory.t.is_empty()).collect();
        assert_eq!(started, [false, true, false, false], "the longest span (run 1, 40 s) first");
    }

    #[test]
    fn with_loads_keeps_the_damping_and_checks_the_loads() {
        let damped = model().as_ref().clone().with_damping(&[0.1]).unwrap();
        let moved = damped.with_loads(&[], None).unwrap();
        assert_eq!(moved.damping(), damped.damping());
        assert!(moved.loads().is_empty());
        let bad = LoadSpec::PointForce { node: "tip9".into(), force: nalgebra::Vector3::z(), follower: false, scale: None };
        assert!(matches!(damped.with_loads(&[bad], None), Err(CoreError::InvalidInput { field, .. }) if field == "loads[0].probe"));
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
