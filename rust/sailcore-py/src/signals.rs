//! Ctrl-C during long work: the core's `Interrupt` hook, answered by Python's signal check.
//!
//! Python runs signal handlers (and raises `KeyboardInterrupt`) only on the main thread, so
//! there are two ways in: work that runs on the calling thread (`Simulator.run`, `step`,
//! the FE analysis) polls [`SignalCheck`] itself, which takes the GIL at most every 50 ms to
//! call `PyErr_CheckSignals`; work spread over worker threads (`run_batch`) runs on a scoped
//! thread while the calling thread watches the signals ([`watched`]) and raises an
//! `InterruptFlag`.  Either way the work stops at its next poll and keeps what it did; the
//! `KeyboardInterrupt` (or whatever the handler raised) is re-raised with the partial result.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use pyo3::prelude::*;
use sailcore_core::{Interrupt, InterruptFlag};

/// How often the signal check may take the GIL.
const SIGNAL_PERIOD: Duration = Duration::from_millis(50);

/// An `Interrupt` that asks Python whether a signal handler raised.
#[derive(Debug)]
pub struct SignalCheck {
    last: Mutex<Instant>,
    raised: Mutex<Option<PyErr>>,
}

impl SignalCheck {
    pub fn new() -> Arc<Self> {
        Arc::new(SignalCheck { last: Mutex::new(Instant::now()), raised: Mutex::new(None) })
    }
    /// The exception a signal handler raised since the last call, if any.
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
        match Python::attach(|py| py.check_signals()) {
            Ok(()) => false,
            Err(e) => {
                self.raised.lock().unwrap_or_else(|p| p.into_inner()).get_or_insert(e);
                true
            }
        }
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
/// GIL released) checks Python's signals every 20 ms and raises the flag on one, and wakes
/// as soon as the work ends.  Returns the work's value and the exception a signal handler
/// raised, if any; also stopped (with `KeyboardInterrupt("cancelled")`) when `cancel` is
/// raised by another thread.
pub fn watched<T: Send>(py: Python<'_>, cancel: Option<&CancelToken>, work: impl FnOnce(Arc<dyn Interrupt>) -> T + Send) -> (T, Option<PyErr>) {
    let flag = Arc::new(InterruptFlag::new());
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
                    if let Err(e) = Python::attach(|py| py.check_signals()) {
                        raised = Some(e);
                        flag.raise();
                    } else if cancel.is_some_and(|c| c.0.interrupted()) {
                        raised = Some(pyo3::exceptions::PyKeyboardInterrupt::new_err("cancelled"));
                        flag.raise();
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
