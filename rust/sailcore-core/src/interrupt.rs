//! Cancellation of long work: a hook polled cheaply by the simulator, the batch runner and
//! the FE analysis.

use std::fmt;
use std::sync::Arc;

/// A cancellation hook: long work polls [`interrupted`](Self::interrupted) now and then
/// (the simulator every [`POLL_EVALUATIONS`] right-hand-side evaluations, the FE analysis
/// between Newton and eigensolver iterations) and, once it returns `true`, stops with
/// [`CoreError::Interrupted`](crate::CoreError::Interrupted) (or the FE crate's
/// `FeError::Interrupted`), keeping what was done.  Must be cheap (an atomic load, a
/// signal check) and may be polled from several threads at once.
pub trait Interrupt: Send + Sync {
    /// `true` to stop the work.
    fn interrupted(&self) -> bool;

    /// The work has done `fraction` (0 to 1) of what it was asked: told just before each
    /// poll of [`interrupted`](Self::interrupted) by work that knows its extent (a
    /// simulator's `run`: the share of `[t0, t_end]` reached; a batch: the share of all its
    /// runs' simulated time; the FE transient: `t / t_end`).  Progress travels through the
    /// same hook as cancellation, so long work costs one hook, polled at one place.  Must be
    /// cheap (an atomic store); the default ignores it.
    fn progress(&self, _fraction: f64) {}
}

/// The simulator polls its hook at the first right-hand-side evaluation of each `run` or
/// `step` and then once every this many evaluations (~40 Dormand-Prince 5 steps).
pub const POLL_EVALUATIONS: usize = 256;

/// A shared hook as the simulator and the batch runner keep it (`Debug` for the holders).
#[derive(Clone)]
pub struct InterruptHandle(pub Arc<dyn Interrupt>);

impl InterruptHandle {
    /// Poll the hook.
    #[inline]
    pub fn interrupted(&self) -> bool {
        self.0.interrupted()
    }
    /// Report progress (see [`Interrupt::progress`]).
    #[inline]
    pub fn progress(&self, fraction: f64) {
        self.0.progress(fraction)
    }
}

impl fmt::Debug for InterruptHandle {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("InterruptHandle(..)")
    }
}

/// An [`Interrupt`] that never fires.
#[derive(Clone, Copy, Debug, Default)]
pub struct Never;

impl Interrupt for Never {
    fn interrupted(&self) -> bool {
        false
    }
}

/// An [`Interrupt`] set from another thread (e.g. a Ctrl-C handler).
#[derive(Debug, Default)]
pub struct InterruptFlag(std::sync::atomic::AtomicBool);

impl InterruptFlag {
    /// A flag not yet raised.
    pub fn new() -> Self {
        Self::default()
    }
    /// Raise the flag: the work polling it stops at its next poll.
    pub fn raise(&self) {
        self.0.store(true, std::sync::atomic::Ordering::Relaxed);
    }
    /// Lower the flag again.
    pub fn clear(&self) {
        self.0.store(false, std::sync::atomic::Ordering::Relaxed);
    }
}

impl Interrupt for InterruptFlag {
    fn interrupted(&self) -> bool {
        self.0.load(std::sync::atomic::Ordering::Relaxed)
    }
}
