//! The [`integrate`](ExplicitRk::integrate) driver: steps to an end time, delivering the
//! solution at requested times by dense output (steps are never shortened for output).

use std::ops::ControlFlow;

use crate::error::{IntegrateError, OdeError};
use crate::solver::ExplicitRk;
use crate::stats::Stats;
use crate::system::OdeSystem;
use crate::tableau::RkMethod;

/// How a successful [`integrate`](ExplicitRk::integrate) call ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IntegrateStatus {
    /// `t_end` was reached exactly (scipy's status 0).
    Finished,
    /// The callback returned `ControlFlow::Break` (a terminal event, scipy's status 1);
    /// the integrator stands at the end of the step in which that output fell.
    Stopped,
}

/// Result of a successful [`integrate`](ExplicitRk::integrate) call.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IntegrateOutcome {
    /// How it ended.
    pub status: IntegrateStatus,
    /// Time reached (`t_end` when finished).
    pub t: f64,
    /// Counters of this call.
    pub stats: Stats,
    /// Number of `t_eval` points delivered.
    pub n_output: usize,
}

impl<M: RkMethod> ExplicitRk<M> {
    /// Integrates from the current `(t, y)` to exactly `t_end`, calling
    /// `callback(i, t_eval[i], y(t_eval[i]))` once for each output time, in order, as soon
    /// as the step covering it is accepted. `y` is a borrowed slice of shape `(n,)` into
    /// the integrator's scratch: copy what you keep. Output memory is the caller's, bounded
    /// by `t_eval`.
    ///
    /// * `t_end`: end time, `>= t()`; it becomes the stop time (any previous one is
    ///   replaced), so the last step lands on it bit for bit and the right-hand side may jump
    ///   there before the next call.
    /// * `t_eval`: output times, shape `(n_eval,)`, non-decreasing, in `[t(), t_end]`.
    ///
    /// Stops early with [`IntegrateStatus::Stopped`] when the callback breaks. On failure
    /// the [`IntegrateError`] carries the time reached, this call's counters and how many
    /// outputs were delivered (all those at times `<=` the time reached), and the
    /// integrator holds the state at that time.
    pub fn integrate<S, F>(
        &mut self,
        sys: &mut S,
        t_end: f64,
        t_eval: &[f64],
        mut callback: F,
    ) -> Result<IntegrateOutcome, IntegrateError>
    where
        S: OdeSystem,
        F: FnMut(usize, f64, &[f64]) -> ControlFlow<()>,
    {
        let start = self.stats;
        let fail = |e: OdeError, this: &Self, n_output: usize| IntegrateError {
            t: e.time_reached().unwrap_or(this.t),
            source: e,
            stats: this.stats.since(&start),
            n_output,
        };
        if !self.initialised {
            return Err(fail(OdeError::NotInitialised, self, 0));
        }
        if let Err(e) = self.check_eval_times(t_end, t_eval) {
            return Err(fail(e, self, 0));
        }
        let mut i_eval = 0;
        let mut status = IntegrateStatus::Finished;
        // Outputs at the starting time need no step.
        if deliver(self, t_eval, &mut i_eval, &mut callback).is_break() {
            status = IntegrateStatus::Stopped;
        }
        if self.t < t_end && status == IntegrateStatus::Finished {
            self.set_stop_unchecked(t_end);
            let mut n_steps = 0usize;
            loop {
                if n_steps == self.options.max_num_steps {
                    self.stop_time = None;
                    let e = OdeError::TooManySteps {
                        t: self.t,
                        max_num_steps: n_steps,
                    };
                    return Err(fail(e, self, i_eval));
                }
                let report = match self.step(sys) {
                    Ok(r) => r,
                    Err(e) => {
                        self.stop_time = None;
                        return Err(fail(e, self, i_eval));
                    }
                };
                n_steps += 1;
                if i_eval < t_eval.len() && t_eval[i_eval] <= self.t {
                    if let Err(e) = self.prepare_dense(sys) {
                        self.stop_time = None;
                        return Err(fail(e, self, i_eval));
                    }
                    if deliver(self, t_eval, &mut i_eval, &mut callback).is_break() {
                        self.stop_time = None;
                        status = IntegrateStatus::Stopped;
                        break;
                    }
                }
                if report.stop_reached {
                    break;
                }
            }
        }
        Ok(IntegrateOutcome {
            status,
            t: self.t,
            stats: self.stats.since(&start),
            n_output: i_eval,
        })
    }

    fn check_eval_times(&self, t_end: f64, t_eval: &[f64]) -> Result<(), OdeError> {
        if !(t_end >= self.t && t_end.is_finite()) {
            return Err(OdeError::invalid(
                "t_end",
                format!("a finite time >= t = {}", self.t),
                t_end,
            ));
        }
        if let Some(bad) = t_eval.iter().find(|te| !(**te >= self.t && **te <= t_end)) {
            return Err(OdeError::invalid(
                "t_eval",
                format!("times in [{}, {}]", self.t, t_end),
                bad,
            ));
        }
        if t_eval.windows(2).any(|w| w[1] < w[0]) {
            return Err(OdeError::invalid(
                "t_eval",
                "non-decreasing times",
                "an unsorted sequence",
            ));
        }
        Ok(())
    }
}

/// Calls back for every pending output time `<= t()`; the dense output is ready.
fn deliver<M: RkMethod, F>(
    rk: &mut ExplicitRk<M>,
    t_eval: &[f64],
    i_eval: &mut usize,
    callback: &mut F,
) -> ControlFlow<()>
where
    F: FnMut(usize, f64, &[f64]) -> ControlFlow<()>,
{
    // y_stage is free between steps: use it as the output buffer.
    let mut out = std::mem::take(&mut rk.y_stage);
    let mut flow = ControlFlow::Continue(());
    while *i_eval < t_eval.len() && t_eval[*i_eval] <= rk.t {
        let te = t_eval[*i_eval];
        rk.interpolate_into(te, &mut out)
            .expect("output time lies in the last step");
        *i_eval += 1;
        flow = callback(*i_eval - 1, te, &out);
        if flow.is_break() {
            break;
        }
    }
    rk.y_stage = out;
    flow
}
