//! The one stepping interface every method implements ([`Stepper`]), and the one driver
//! built on it ([`Stepper::integrate`], [`Stepper::integrate_every_step`]).
//!
//! A method supplies its state (`init`, `t`, `y`, counters), one accepted step towards a
//! stop time it lands on exactly ([`step_until`](Stepper::step_until)), dense output over
//! that step ([`dense_output`](Stepper::dense_output), after
//! [`prepare_dense`](Stepper::prepare_dense) for methods with extra interpolation stages),
//! and fixed steps without error control ([`step_fixed_substeps`](Stepper::step_fixed_substeps))
//! for control loops.  The driver (end time, output times, every-step output, the step
//! limit and the error bookkeeping) is written once, here, for every method: the explicit
//! Runge-Kutta pairs ([`ExplicitRk`](crate::ExplicitRk)) and Lawson's integrating-factor
//! method ([`Lawson45`](crate::Lawson45)) alike.

use std::ops::ControlFlow;

use crate::error::{IntegrateError, OdeError};
use crate::options::Options;
use crate::stats::Stats;
use crate::system::OdeSystem;

/// What one accepted step did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepReport {
    /// Time at the start of the step.
    pub t_old: f64,
    /// Time at the end of the step (the new current time).
    pub t_new: f64,
    /// Step size used, `t_new - t_old`.
    pub h: f64,
    /// Rejected attempts before this step was accepted.
    pub n_rejected: usize,
    /// Scaled error norm of the accepted step (`< 1`).
    pub error_norm: f64,
    /// Right-hand side evaluations of this step (initial derivative and first-step
    /// selection included when they happened).
    pub nfev: usize,
    /// Whether the step ended exactly on the stop time (which is then cleared).
    pub stop_reached: bool,
}

/// How a successful [`integrate`](Stepper::integrate) call ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IntegrateStatus {
    /// `t_end` was reached exactly (scipy's status 0).
    Finished,
    /// The callback returned `ControlFlow::Break` (a terminal event, scipy's status 1);
    /// the integrator stands at the end of the step in which that output fell.
    Stopped,
}

/// Result of a successful [`integrate`](Stepper::integrate) call.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IntegrateOutcome {
    /// How it ended.
    pub status: IntegrateStatus,
    /// Time reached (`t_end` when finished).
    pub t: f64,
    /// Counters of this call.
    pub stats: Stats,
    /// Number of outputs delivered.
    pub n_output: usize,
}

/// An adaptive one-step integrator of `dy/dt = f(t, y)`: what the driver needs of a method.
///
/// Implementations own their state and scratch, sized once; nothing here allocates.
pub trait Stepper {
    /// The method's name in the APIs (scipy's where it has one): `"RK45"`, `"DOP853"`,
    /// `"LAWSON45"`.
    fn name(&self) -> &'static str;

    /// Number of state components `n`.
    fn dim(&self) -> usize;

    /// Starts (or restarts) at `(t0, y0)` (`y0` of shape `(n,)`, finite): clears the stop
    /// time, the counters and the last step; the first step size is selected again.
    fn init(&mut self, t0: f64, y0: &[f64]) -> Result<(), OdeError>;

    /// Whether [`init`](Self::init) has been called.
    fn is_initialised(&self) -> bool;

    /// Current time.
    fn t(&self) -> f64;

    /// Current state, shape `(n,)`.
    fn y(&self) -> &[f64];

    /// Counters since `init`.
    fn stats(&self) -> Stats;

    /// The options the integrator was built with.
    fn options(&self) -> &Options;

    /// Takes one accepted step (retrying with smaller steps after rejections) that never
    /// crosses `t_stop` (finite, `> t()`) and lands on it exactly, bit for bit; the report
    /// says whether it did.  Errors carry the time reached; the integrator still holds the
    /// last accepted state.
    fn step_until<S: OdeSystem>(&mut self, sys: &mut S, t_stop: f64) -> Result<StepReport, OdeError>;

    /// Forgets a pending stop time, if the method keeps one between steps.
    fn clear_stop_time(&mut self) {}

    /// Makes the dense output of the last step available (a no-op for methods whose
    /// interpolant needs no extra evaluations).
    fn prepare_dense<S: OdeSystem>(&mut self, _sys: &mut S) -> Result<(), OdeError> {
        Ok(())
    }

    /// The solution at `t` within the last step (`t == t()` before any step), from the
    /// dense output, in the integrator's scratch: copy what you keep.
    fn dense_output(&mut self, t: f64) -> Result<&[f64], OdeError>;

    /// `n_substeps` (≥ 1) equal steps of `h / n_substeps` without error control from
    /// `(t, y)` to `t + h`, updating `y` (shape `(n,)`) in place: the method's propagated
    /// solution.  Uses the integrator's scratch: the dense output of the last adaptive step
    /// is lost, and a method may need [`init`](Self::init) again before adaptive steps
    /// (see each implementation).
    fn step_fixed_substeps<S: OdeSystem>(&mut self, sys: &mut S, t: f64, y: &mut [f64], h: f64, n_substeps: usize) -> Result<(), OdeError>;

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
    /// At most `options().max_num_steps` steps are taken.  Stops early with
    /// [`IntegrateStatus::Stopped`] when the callback breaks. On failure the
    /// [`IntegrateError`] carries the time reached, this call's counters and how many
    /// outputs were delivered (all those at times `<=` the time reached), and the
    /// integrator holds the state at that time.
    fn integrate<S, F>(&mut self, sys: &mut S, t_end: f64, t_eval: &[f64], callback: F) -> Result<IntegrateOutcome, IntegrateError>
    where
        Self: Sized,
        S: OdeSystem,
        F: FnMut(usize, f64, &[f64]) -> ControlFlow<()>,
    {
        drive(self, sys, t_end, Output::At(t_eval), callback)
    }

    /// As [`integrate`](Self::integrate), with output at the starting state and after
    /// every accepted step (`callback(i, t_i, y_i)`, `i = 0` the start): the states the
    /// integrator computed, no interpolation.
    fn integrate_every_step<S, F>(&mut self, sys: &mut S, t_end: f64, callback: F) -> Result<IntegrateOutcome, IntegrateError>
    where
        Self: Sized,
        S: OdeSystem,
        F: FnMut(usize, f64, &[f64]) -> ControlFlow<()>,
    {
        drive(self, sys, t_end, Output::EveryStep, callback)
    }
}

/// Where a driven integration delivers its output.
#[derive(Clone, Copy)]
enum Output<'a> {
    /// At these times, by dense output.
    At(&'a [f64]),
    /// At the start and after every accepted step.
    EveryStep,
}

/// The driver of [`Stepper::integrate`] and [`Stepper::integrate_every_step`].
fn drive<T, S, F>(rk: &mut T, sys: &mut S, t_end: f64, output: Output<'_>, mut callback: F) -> Result<IntegrateOutcome, IntegrateError>
where
    T: Stepper,
    S: OdeSystem,
    F: FnMut(usize, f64, &[f64]) -> ControlFlow<()>,
{
    let start = rk.stats();
    let fail = |e: OdeError, rk: &T, n_output: usize| IntegrateError { t: e.time_reached().unwrap_or(rk.t()), source: e, stats: rk.stats().since(&start), n_output };
    if !rk.is_initialised() {
        return Err(fail(OdeError::NotInitialised, rk, 0));
    }
    if let Err(e) = check_end_and_output_times(rk.t(), t_end, output) {
        return Err(fail(e, rk, 0));
    }
    let mut n_out = 0;
    let mut status = IntegrateStatus::Finished;
    // Outputs at the starting time need no step.
    if deliver(rk, output, &mut n_out, &mut callback).is_break() {
        status = IntegrateStatus::Stopped;
    }
    if rk.t() < t_end && status == IntegrateStatus::Finished {
        // t_end replaces any pending stop time (and sets the smallest step from its span).
        rk.clear_stop_time();
        let max_steps = rk.options().max_num_steps;
        let mut n_steps = 0usize;
        loop {
            if n_steps == max_steps {
                rk.clear_stop_time();
                return Err(fail(OdeError::TooManySteps { t: rk.t(), max_num_steps: n_steps }, rk, n_out));
            }
            let report = match rk.step_until(sys, t_end) {
                Ok(r) => r,
                Err(e) => {
                    rk.clear_stop_time();
                    return Err(fail(e, rk, n_out));
                }
            };
            n_steps += 1;
            // Every-step output is the step's own end state: no dense output to prepare.
            let pending = match output {
                Output::At(t_eval) => n_out < t_eval.len() && t_eval[n_out] <= rk.t(),
                Output::EveryStep => true,
            };
            if pending {
                if matches!(output, Output::At(_)) {
                    if let Err(e) = rk.prepare_dense(sys) {
                        rk.clear_stop_time();
                        return Err(fail(e, rk, n_out));
                    }
                }
                if deliver(rk, output, &mut n_out, &mut callback).is_break() {
                    rk.clear_stop_time();
                    status = IntegrateStatus::Stopped;
                    break;
                }
            }
            if report.stop_reached {
                break;
            }
        }
    }
    Ok(IntegrateOutcome { status, t: rk.t(), stats: rk.stats().since(&start), n_output: n_out })
}

/// `t_end` finite and `>= t`; output times non-decreasing within `[t, t_end]`.
fn check_end_and_output_times(t: f64, t_end: f64, output: Output<'_>) -> Result<(), OdeError> {
    if !(t_end >= t && t_end.is_finite()) {
        return Err(OdeError::invalid("t_end", format!("a finite time >= t = {t}"), t_end));
    }
    if let Output::At(t_eval) = output {
        if let Some(bad) = t_eval.iter().find(|te| !(**te >= t && **te <= t_end)) {
            return Err(OdeError::invalid("t_eval", format!("times within [{t}, {t_end}]"), bad));
        }
        if t_eval.windows(2).any(|w| w[1] < w[0]) {
            return Err(OdeError::invalid("t_eval", "non-decreasing times", "an unsorted sequence"));
        }
    }
    Ok(())
}

/// Calls back for every pending output time `<= t()` (the dense output is ready), or, for
/// every-step output, once at the current state.
fn deliver<T: Stepper, F>(rk: &mut T, output: Output<'_>, n_out: &mut usize, callback: &mut F) -> ControlFlow<()>
where
    F: FnMut(usize, f64, &[f64]) -> ControlFlow<()>,
{
    match output {
        Output::At(t_eval) => {
            while *n_out < t_eval.len() && t_eval[*n_out] <= rk.t() {
                let te = t_eval[*n_out];
                let y = rk.dense_output(te).expect("output time lies in the last step");
                *n_out += 1;
                callback(*n_out - 1, te, y)?;
            }
            ControlFlow::Continue(())
        }
        Output::EveryStep => {
            *n_out += 1;
            let t = rk.t();
            callback(*n_out - 1, t, rk.y())
        }
    }
}
