//! Ctrl-C during long work: the core's `Interrupt` hook, answered by Python's signal check.
//!
//! Python runs signal handlers (and raises `KeyboardInterrupt`) only on the main thread, so
//! there are two ways in: work that runs on the calling thread (`Simulator.run`, `step`,
//! the FE analysis) polls [`SignalCheck`] itself, which takes the GIL at most every 50 ms to
//! call `PyErr_CheckSignals`; work spread over worker threads (`run_batch`) runs on a scoped
//! thread while the calling thread watches the signals ([`watched`]) and raises an
//! `InterruptFlag`.  Either way the work stops at its next poll and keeps what it did; the
//! `KeyboardInterrupt` (or whatever the handler raised) is re-raised with the partial result.
//!
//! Progress rides on the same hook: the core reports the fraction done just before each poll
//! ([`Interrupt::progress`], an atomic store), and whenever the hook takes the GIL for the
//! signal check it also calls the Python progress callback, if one is set, with the last
//! fraction (NaN while none is known).  An exception raised by the callback stops the work
//! like a signal handler's.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use pyo3::prelude::*;
use sailcore_core::{Interrupt, InterruptFlag};

/// How often the signal check may take the GIL.
const SIGNAL_PERIOD: Duration = Duration::from_millis(50);

/// The last fraction reported through a hook (f64 bits; NaN: none yet).
#[derive(Debug)]
struct Fraction(AtomicU64);

impl Fraction {
    fn new() -> Self {
        Fraction(AtomicU64::new(f64::NAN.to_bits()))
    }
    fn set(&self, f: f64) {
        self.0.store(f.to_bits(), Ordering::Relaxed);
    }
    fn get(&self) -> f64 {
        f64::from_bits(self.0.load(Ordering::Relaxed))
    }
}

/// `progress` when it is a callable (`None` for None); a `TypeError` naming the argument
/// for anything else.
pub fn progress_callback<'a, 'py>(progress: Option<&'a Bound<'py, PyAny>>) -> PyResult<Option<&'a Bound<'py, PyAny>>> {
    match progress {
        Some(p) if p.is_none() => Ok(None),
        Some(p) if !p.is_callable() => Err(pyo3::exceptions::PyTypeError::new_err(format!("invalid progress: expected a callable f(fraction) or None, got {}", p.get_type().name()?))),
        other => Ok(other),
    }
}

/// Call the progress callback (if any) with `fraction`, then Python's signal check.
fn check(py: Python<'_>, callback: Option<&Py<PyAny>>, fraction: f64) -> PyResult<()> {
    if let Some(cb) = callback {
        cb.call1(py, (fraction,))?;
    }
    py.check_signals()
}

/// An `Interrupt` that asks Python whether a signal handler raised (and hands the progress
/// to the Python callback set by [`set_callback`](Self::set_callback)).
#[derive(Debug)]
pub struct SignalCheck {
    last: Mutex<Instant>,
    raised: Mutex<Option<PyErr>>,
    fraction: Fraction,
    callback: Mutex<Option<Py<PyAny>>>,
}

impl SignalCheck {
    pub fn new() -> Arc<Self> {
        Arc::new(SignalCheck { last: Mutex::new(Instant::now()), raised: Mutex::new(None), fraction: Fraction::new(), callback: Mutex::new(None) })
    }
    /// A hook whose progress goes to `callback(fraction)` (`None`: nowhere).
    pub fn with_callback(callback: Option<&Bound<'_, PyAny>>) -> Arc<Self> {
        let s = Self::new();
        s.set_callback(callback);
        s
    }
    /// Send the progress to `callback(fraction)` from now on (`None`: nowhere); the
    /// fraction starts unknown again.
    pub fn set_callback(&self, callback: Option<&Bound<'_, PyAny>>) {
        *self.callback.lock().unwrap_or_else(|p| p.into_inner()) = callback.filter(|c| !c.is_none()).map(|c| c.clone().unbind());
        self.fraction.set(f64::NAN);
    }
    /// The exception a signal handler (or the progress callback) raised since the last
    /// call, if any.
    pub fn take(&self) -> Option<PyErr> {
        self.raised.lock().unwrap_or_else(|p| p.into_inner()).take()
    }
}

impl Interrupt for SignalCheck {
    fn interrupted(&self) -> bool {
        {
            let mut last = self.last.lock().unwrap_or_else(|p| p.into_inner());
            if last.elapsed() < SIGNAL_PERIOD {
                return false;
            }
            *last = Instant::now();
        }
        let callback = self.callback.lock().unwrap_or_else(|p| p.into_inner());
        match Python::attach(|py| check(py, callback.as_ref(), self.fraction.get())) {
            Ok(()) => false,
            Err(e) => {
                self.raised.lock().unwrap_or_else(|p| p.into_inner()).get_or_insert(e);
                true
            }
        }
    }
    fn progress(&self, fraction: f64) {
        self.fraction.set(fraction);
    }
}

/// The hook of [`watched`] work: a flag the watching thread raises, and the last progress.
#[derive(Debug)]
struct WatchFlag {
    raised: AtomicBool,
    fraction: Fraction,
}

impl Interrupt for WatchFlag {
    fn interrupted(&self) -> bool {
        self.raised.load(Ordering::Relaxed)
    }
    fn progress(&self, fraction: f64) {
        self.fraction.set(fraction);
    }
}

/// A cancellation flag shared between the thread that waits for work on worker threads
/// (a sweep's chunks on a `ThreadPoolExecutor`) and that work: Python delivers Ctrl-C only
/// to the main thread, so the waiting thread calls `cancel()` and every `run_batch` given
/// this token stops at its next poll with `KeyboardInterrupt`.
#[pyclass(name = "CancelToken", module = "sailcore._core", frozen)]
#[derive(Debug, Default)]
pub struct CancelToken(pub Arc<InterruptFlag>);

#[pymethods]
impl CancelToken {
    #[new]
    fn py_new() -> Self {
        CancelToken::default()
    }
    /// Stop the work given this token (at its next poll, within about 20 ms).
    fn cancel(&self) {
        self.0.raise();
    }
    /// Whether `cancel` was called.
    #[getter]
    fn cancelled(&self) -> bool {
        self.0.interrupted()
    }
}

/// Run `work` on a scoped thread with an interrupt flag it polls, while this thread (the
/// GIL released) checks Python's signals every 20 ms (calling `callback(fraction)` first,
/// when given) and raises the flag on one, and wakes as soon as the work ends.  Returns the
/// work's value and the exception a signal handler (or the callback) raised, if any; also
/// stopped (with `KeyboardInterrupt("cancelled")`) when `cancel` is raised by another thread.
pub fn watched<T: Send>(
    py: Python<'_>,
    callback: Option<&Bound<'_, PyAny>>,
    cancel: Option<&CancelToken>,
    work: impl FnOnce(Arc<dyn Interrupt>) -> T + Send,
) -> (T, Option<PyErr>) {
    let callback: Option<Py<PyAny>> = callback.filter(|c| !c.is_none()).map(|c| c.clone().unbind());
    let flag = Arc::new(WatchFlag { raised: AtomicBool::new(false), fraction: Fraction::new() });
    let hook: Arc<dyn Interrupt> = flag.clone();
    // The work wakes this thread when it is done: the call's wall time is the work's, not
    // rounded up to the next 20 ms tick.
    let done = AtomicBool::new(false);
    py.detach(|| {
        std::thread::scope(|scope| {
            let watcher = std::thread::current();
            let done_ref = &done;
            let handle = scope.spawn(move || {
                let value = work(hook);
                done_ref.store(true, Ordering::Release);
                watcher.unpark();
                value
            });
            let mut raised = None;
            while !done.load(Ordering::Acquire) && !handle.is_finished() {
                std::thread::park_timeout(Duration::from_millis(20));
                if raised.is_none() {
                    if let Err(e) = Python::attach(|py| check(py, callback.as_ref(), flag.fraction.get())) {
                        raised = Some(e);
                        flag.raised.store(true, Ordering::Relaxed);
                    } else if cancel.is_some_and(|c| c.0.interrupted()) {
                        raised = Some(pyo3::exceptions::PyKeyboardInterrupt::new_err("cancelled"));
                        flag.raised.store(true, Ordering::Relaxed);
                    }
                }
            }
            let value = match handle.join() {
                Ok(v) => v,
                Err(payload) => std::panic::resume_unwind(payload),
            };
            (value, raised)
        })
    })
}
