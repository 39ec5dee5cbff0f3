//! Counters, with scipy's names.

/// Work counters. From [`stats`](crate::ExplicitRk::stats): since `init`; from
/// [`integrate`](crate::Stepper::integrate): of that call.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Stats {
    /// Number of right-hand side evaluations (scipy's `nfev`).
    pub nfev: usize,
    /// Number of accepted steps.
    pub nsteps: usize,
    /// Number of rejected step attempts.
    pub nrejected: usize,
}

impl Stats {
    /// Counters of `self` since `earlier`.
    pub fn since(&self, earlier: &Stats) -> Stats {
        Stats {
            nfev: self.nfev - earlier.nfev,
            nsteps: self.nsteps - earlier.nsteps,
            nrejected: self.nrejected - earlier.nrejected,
        }
    }
}
