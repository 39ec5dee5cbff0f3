//! The adaptive integrator instance [`ExplicitRk`]: owns its state and scratch, steps one
//! accepted step at a time ([`step`](ExplicitRk::step)) and lands exactly on stop times.
//!
//! The algorithm is scipy's `RungeKutta._step_impl` (`scipy/integrate/_ivp/rk.py`) and
//! `select_initial_step` (`common.py`); see [`controller`](crate::controller).

use std::marker::PhantomData;

use crate::controller::{accept_factor, min_step, reject_factor, rms_ratio};
use crate::error::OdeError;
use crate::options::Options;
use crate::stats::Stats;
use crate::stepper::{StepReport, Stepper};
use crate::system::OdeSystem;
use crate::tableau::{combine, DormandPrince54, RkMethod};

/// Adaptive Dormand-Prince 5(4), scipy's `RK45`.
pub type Dopri5 = ExplicitRk<DormandPrince54>;

/// An explicit adaptive Runge-Kutta integrator for a method `M`, with its state and scratch.
///
/// Built once for a dimension `n` ([`new`](Self::new)); nothing is allocated afterwards.
/// Only forward integration (`t` increasing) is supported.
///
/// Life cycle: [`init`](Self::init) `(t0, y0)`; optionally
/// [`set_stop_time`](Self::set_stop_time); repeated [`step`](Self::step); between steps,
/// [`interpolate_into`](Self::interpolate_into) over the last step. The derivative at the
/// start and the first step size are computed lazily by the first `step` (they need the
/// system).
#[derive(Debug, Clone)]
pub struct ExplicitRk<M: RkMethod> {
    pub(crate) n: usize,
    pub(crate) rtol: f64,
    /// Absolute tolerance per component, shape `(n,)`.
    pub(crate) atol: Vec<f64>,
    pub(crate) options: Options,
    pub(crate) error_exponent: f64,

    pub(crate) t: f64,
    /// Current state, shape `(n,)`.
    pub(crate) y: Vec<f64>,
    pub(crate) t_old: f64,
    /// State at the start of the last step, shape `(n,)`.
    pub(crate) y_old: Vec<f64>,
    /// Step size proposed for the next attempt (`None`: select automatically).
    pub(crate) h_abs: Option<f64>,
    pub(crate) stop_time: Option<f64>,
    /// Absolute floor of the smallest step size, s: `ε |t_stop − t|` of the last stop
    /// time set (0 after `init`).  scipy's `10 |nextafter(t, ∞) − t|` alone is ~5e-323
    /// near t = 0, so a run from t = 0 whose steps underflow would otherwise creep on
    /// for ever; a step below one ulp of the span to integrate cannot make progress.
    /// Away from t = 0 (|t| ≥ span / 10) scipy's rule is the larger and governs.
    pub(crate) min_step_floor: f64,

    /// Stages, shape `(N_STAGES_EXTENDED, n)`, stage-major.
    pub(crate) k: Vec<f64>,
    /// Stage argument `y + h Σ a k`, shape `(n,)`.
    pub(crate) y_stage: Vec<f64>,
    /// Trial solution, shape `(n,)`.
    pub(crate) y_new: Vec<f64>,
    /// Error scale `atol + rtol max(|y|, |y_new|)`, shape `(n,)`.
    pub(crate) scale: Vec<f64>,
    /// Error-estimate scratch, shape `(2, n)`.
    pub(crate) err: Vec<f64>,

    pub(crate) initialised: bool,
    /// The derivative at `(t, y)` must be evaluated (start, or after a stop time).
    pub(crate) need_f: bool,
    /// `k`, `y_old` hold a valid last step for dense output.
    pub(crate) has_step: bool,
    /// The extra dense-output stages of the last step are computed.
    pub(crate) dense_ready: bool,
    pub(crate) stats: Stats,
    _method: PhantomData<M>,
}

impl<M: RkMethod> ExplicitRk<M> {
    /// An integrator for systems of `n` components (`n >= 1`) with the given options.
    pub fn new(n: usize, options: Options) -> Result<Self, OdeError> {
        if n == 0 {
            return Err(OdeError::invalid("n", ">= 1", 0));
        }
        let (rtol, atol) = options.validate(n)?;
        Ok(Self {
            n,
            rtol,
            atol,
            options,
            error_exponent: -1.0 / (M::ERROR_ESTIMATOR_ORDER as f64 + 1.0),
            t: 0.0,
            y: vec![0.0; n],
            t_old: 0.0,
            y_old: vec![0.0; n],
            h_abs: None,
            stop_time: None,
            min_step_floor: 0.0,
            k: vec![0.0; M::N_STAGES_EXTENDED * n],
            y_stage: vec![0.0; n],
            y_new: vec![0.0; n],
            scale: vec![0.0; n],
            err: vec![0.0; 2 * n],
            initialised: false,
            need_f: true,
            has_step: false,
            dense_ready: false,
            stats: Stats::default(),
            _method: PhantomData,
        })
    }

    /// Starts (or restarts) at `(t0, y0)`: clears the stop time, the counters and the last
    /// step; the first step size is selected again (or taken from `first_step`).
    ///
    /// * `y0`: initial state, shape `(n,)`, finite.
    pub fn init(&mut self, t0: f64, y0: &[f64]) -> Result<(), OdeError> {
        check_initial(self.n, t0, y0)?;
        self.t = t0;
        self.t_old = t0;
        self.y.copy_from_slice(y0);
        self.h_abs = self.options.first_step;
        self.stop_time = None;
        self.min_step_floor = 0.0;
        self.initialised = true;
        self.need_f = true;
        self.has_step = false;
        self.dense_ready = false;
        self.stats = Stats::default();
        Ok(())
    }

    /// Makes the next steps land exactly on `t_stop` (bit for bit) and never cross it; the
    /// step that reaches it reports `stop_reached` and clears it. The next step then starts
    /// afresh from a re-evaluated derivative, so the right-hand side may jump at `t_stop`
    /// (a control update). A step shortened to land on `t_stop` does not shrink the next
    /// one: the next attempt uses the larger of the controller's proposal and the size the
    /// shortened step would have had. Requires `t_stop > t`.
    pub fn set_stop_time(&mut self, t_stop: f64) -> Result<(), OdeError> {
        if !self.initialised {
            return Err(OdeError::NotInitialised);
        }
        if !(t_stop > self.t && t_stop.is_finite()) {
            return Err(OdeError::invalid(
                "t_stop",
                format!("a finite time > t = {}", self.t),
                t_stop,
            ));
        }
        self.set_stop_unchecked(t_stop);
        Ok(())
    }

    /// Sets the stop time (`> t`, finite, checked by the caller) and the floor of the
    /// smallest step from the span to it.
    pub(crate) fn set_stop_unchecked(&mut self, t_stop: f64) {
        self.stop_time = Some(t_stop);
        self.min_step_floor = f64::EPSILON * (t_stop - self.t).abs();
    }

    /// Removes the stop time, if any.
    pub fn clear_stop_time(&mut self) {
        self.stop_time = None;
    }

    /// The pending stop time.
    pub fn stop_time(&self) -> Option<f64> {
        self.stop_time
    }

    /// Makes the next step re-evaluate the derivative at `(t, y)` instead of reusing the
    /// FSAL stage: call it after changing the system's parameters between steps.
    pub fn mark_rhs_changed(&mut self) {
        self.need_f = true;
    }

    /// Number of state components `n`.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// Current time.
    pub fn t(&self) -> f64 {
        self.t
    }

    /// Current state, shape `(n,)`.
    pub fn y(&self) -> &[f64] {
        &self.y
    }

    /// Start of the last accepted step (`t` before any step).
    pub fn t_old(&self) -> f64 {
        self.t_old
    }

    /// Step size the next attempt will use (before clipping to `max_step` and the stop
    /// time); `None` until it is selected by the first step.
    pub fn next_step_size(&self) -> Option<f64> {
        self.h_abs
    }

    /// Counters since `init`.
    pub fn stats(&self) -> Stats {
        self.stats
    }

    /// The options the integrator was built with.
    pub fn options(&self) -> &Options {
        &self.options
    }

    /// Evaluates `f(t_eval, y_arg)` into row `row` of `k`, mapping failures.
    #[inline]
    pub(crate) fn eval<S: OdeSystem>(
        &mut self,
        sys: &mut S,
        t_eval: f64,
        arg: Arg,
        row: usize,
    ) -> Result<(), OdeError> {
        let n = self.n;
        let y = match arg {
            Arg::Y => &self.y,
            Arg::Stage => &self.y_stage,
            Arg::YNew => &self.y_new,
        };
        self.stats.nfev += 1;
        sys.rhs(t_eval, y, &mut self.k[row * n..(row + 1) * n])
            .map_err(|e| OdeError::RhsFailure {
                t: self.t,
                t_eval,
                message: e.message,
            })
    }

    /// `y_stage = base + h Σ_j a_j k_j` (scipy's `y + np.dot(K[:s].T, a) * h`).
    #[inline]
    pub(crate) fn form_stage(&mut self, base: Arg, h: f64, a: &[f64]) {
        combine(&self.k, self.n, a, &mut self.y_stage);
        let y = match base {
            Arg::Y => &self.y,
            Arg::YNew => &self.y_new,
            Arg::Stage => unreachable!("stage base"),
        };
        for (s, yi) in self.y_stage.iter_mut().zip(y) {
            *s = yi + *s * h;
        }
    }

    /// Stages `1 .. S` from `(t, y)` with `k_0` in row 0, then `y_new` (not `k_S`).
    pub(crate) fn rk_stages<S: OdeSystem>(
        &mut self,
        sys: &mut S,
        t: f64,
        h: f64,
    ) -> Result<(), OdeError> {
        for s in 1..M::N_STAGES {
            self.form_stage(Arg::Y, h, M::A[s]);
            self.eval(sys, t + M::C[s] * h, Arg::Stage, s)?;
        }
        combine(&self.k, self.n, M::B, &mut self.y_new);
        for (yn, yi) in self.y_new.iter_mut().zip(&self.y) {
            *yn = yi + h * *yn;
        }
        Ok(())
    }

    /// Hairer, Nørsett & Wanner, *Solving ODEs I*, II.4 ("Starting step size"), as scipy's
    /// `select_initial_step`: `k` row 0 holds `f(t, y)`; uses `y_new` and row 1 as scratch.
    fn select_initial_step<S: OdeSystem>(&mut self, sys: &mut S) -> Result<f64, OdeError> {
        let n = self.n;
        let interval_length = self.stop_time.map_or(f64::INFINITY, |ts| ts - self.t);
        for ((s, a), y) in self.scale.iter_mut().zip(&self.atol).zip(&self.y) {
            *s = a + y.abs() * self.rtol;
        }
        let d0 = rms_ratio(self.y.iter().copied(), &self.scale);
        let d1 = rms_ratio(self.k[..n].iter().copied(), &self.scale);
        let mut h0 = if d0 < 1e-5 || d1 < 1e-5 {
            1e-6
        } else {
            0.01 * d0 / d1
        };
        h0 = h0.min(interval_length);
        for ((y1, y), f0) in self.y_new.iter_mut().zip(&self.y).zip(&self.k[..n]) {
            *y1 = y + h0 * f0;
        }
        self.eval(sys, self.t + h0, Arg::YNew, 1)?;
        let (f0, f1) = self.k.split_at(n);
        let d2 = rms_ratio(f1[..n].iter().zip(f0).map(|(a, b)| a - b), &self.scale) / h0;
        let h1 = if d1 <= 1e-15 && d2 <= 1e-15 {
            (h0 * 1e-3).max(1e-6)
        } else {
            (0.01 / d1.max(d2)).powf(1.0 / (M::ERROR_ESTIMATOR_ORDER as f64 + 1.0))
        };
        Ok((100.0 * h0)
            .min(h1)
            .min(interval_length)
            .min(self.options.max_step)
            .min(self.options.first_step_limit))
    }

    /// Takes one accepted step (retrying with smaller steps after rejections) and reports
    /// it. Never crosses the stop time; lands on it exactly.
    ///
    /// Errors carry the time reached; the integrator then still holds the last accepted
    /// state at that time (dense output of the last step is no longer available), and a
    /// further `step` would retry from it.
    pub fn step<S: OdeSystem>(&mut self, sys: &mut S) -> Result<StepReport, OdeError> {
        if !self.initialised {
            return Err(OdeError::NotInitialised);
        }
        if sys.dim() != self.n {
            return Err(OdeError::invalid(
                "sys.dim()",
                format!("{}", self.n),
                sys.dim(),
            ));
        }
        let nfev0 = self.stats.nfev;
        let t = self.t;
        self.first_stage(sys, t)?;
        let min_step = min_step(t).max(self.min_step_floor);
        let mut h_abs = match self.first_attempt_size(sys, min_step) {
            Ok(h) => h,
            Err(e) => return self.fail(e),
        };
        let mut n_rejected = 0;
        let mut trial_nonfinite = false;
        loop {
            if h_abs < min_step {
                return self.fail(if trial_nonfinite {
                    OdeError::NonFiniteState { t }
                } else {
                    OdeError::StepSizeTooSmall { t, h: h_abs }
                });
            }
            let trial = match self.attempt(sys, t, h_abs) {
                Ok(trial) => trial,
                Err(e) => return self.fail(e),
            };
            let error_norm = self.trial_error_norm(trial.h);
            if error_norm < 1.0 {
                if self.y_new.iter().any(|v| !v.is_finite()) {
                    return self.fail(OdeError::NonFiniteState { t });
                }
                return Ok(self.accept(t, trial, error_norm, n_rejected, nfev0));
            }
            trial_nonfinite = !error_norm.is_finite();
            h_abs = trial.h.abs() * reject_factor(error_norm, self.error_exponent);
            n_rejected += 1;
            self.stats.nrejected += 1;
        }
    }

    /// `k_0 = f(t, y)` into row 0: fresh (at the start, after a stop time or a change of
    /// the right-hand side), or the FSAL stage of the last step; the last step's dense
    /// output is no longer valid afterwards.
    fn first_stage<S: OdeSystem>(&mut self, sys: &mut S, t: f64) -> Result<(), OdeError> {
        let n = self.n;
        if self.need_f {
            self.has_step = false;
            self.eval(sys, t, Arg::Y, 0)?;
            if self.k[..n].iter().any(|v| !v.is_finite()) {
                return Err(OdeError::NonFiniteState { t });
            }
            self.need_f = false;
        } else {
            let fsal = M::N_STAGES * n;
            self.k.copy_within(fsal..fsal + n, 0);
        }
        self.has_step = false;
        self.dense_ready = false;
        Ok(())
    }

    /// The size of the first attempt: the proposal of the last step (or, before the first
    /// step, [`select_initial_step`](Self::select_initial_step)'s, kept), clipped to
    /// `[min_step, max_step]`.
    fn first_attempt_size<S: OdeSystem>(&mut self, sys: &mut S, min_step: f64) -> Result<f64, OdeError> {
        let mut h_abs = match self.h_abs {
            Some(h) => h,
            None => {
                let h = self.select_initial_step(sys)?;
                self.h_abs = Some(h);
                h
            }
        };
        let max_step = self.options.max_step;
        if h_abs > max_step {
            h_abs = max_step;
        } else if h_abs < min_step {
            h_abs = min_step;
        }
        Ok(h_abs)
    }

    /// One trial step of size `h_abs` from `(t, y)`, cut to land on the stop time: the
    /// stages, `y_new` and `f(t_new, y_new)` (the FSAL row, `k_S`).
    fn attempt<S: OdeSystem>(&mut self, sys: &mut S, t: f64, h_abs: f64) -> Result<Trial, OdeError> {
        let mut t_new = t + h_abs;
        let mut stop_reached = false;
        if let Some(ts) = self.stop_time {
            if t_new >= ts {
                t_new = ts;
                stop_reached = true;
            }
        }
        if !t_new.is_finite() {
            return Err(OdeError::NonFiniteState { t });
        }
        let h = t_new - t;
        self.rk_stages(sys, t, h)?;
        self.eval(sys, t_new, Arg::YNew, M::N_STAGES)?;
        Ok(Trial { t_new, h, h_unclipped: h_abs, stop_reached })
    }

    /// The scaled error norm of the trial step of size `h`, with the scale
    /// `atol + rtol max(|y|, |y_new|)`.
    fn trial_error_norm(&mut self, h: f64) -> f64 {
        for (((s, a), y), yn) in self
            .scale
            .iter_mut()
            .zip(&self.atol)
            .zip(&self.y)
            .zip(&self.y_new)
        {
            *s = a + y.abs().max(yn.abs()) * self.rtol;
        }
        M::error_norm(&self.k, self.n, h, &self.scale, &mut self.err)
    }

    /// Accepts the trial step from `t`: the next step's size, `y_new` becomes `y` (the old
    /// one kept for dense output), the counters; a stop time reached is cleared.
    fn accept(&mut self, t: f64, trial: Trial, error_norm: f64, n_rejected: usize, nfev0: usize) -> StepReport {
        let Trial { t_new, h, h_unclipped, stop_reached } = trial;
        let mut h_abs = h.abs() * accept_factor(error_norm, self.error_exponent, n_rejected > 0);
        if stop_reached {
            // A step shortened to land on the stop time says little about the next one:
            // do not let a sliver step shrink it.
            h_abs = h_abs.max(h_unclipped);
        }
        std::mem::swap(&mut self.y_old, &mut self.y);
        std::mem::swap(&mut self.y, &mut self.y_new);
        self.t_old = t;
        self.t = t_new;
        self.h_abs = Some(h_abs);
        self.stats.nsteps += 1;
        // Dense output over the step: ready now unless the method has extra stages
        // ([`prepare_dense`](Self::prepare_dense) computes them on demand).
        self.has_step = true;
        self.dense_ready = M::C_EXTRA.is_empty();
        if stop_reached {
            self.stop_time = None;
            self.need_f = true;
        }
        StepReport { t_old: t, t_new, h, n_rejected, error_norm, nfev: self.stats.nfev - nfev0, stop_reached }
    }
}

/// One trial step of [`ExplicitRk::step`]: its end, its size, the size before it was cut to
/// land on the stop time, and whether it was.
#[derive(Clone, Copy)]
struct Trial {
    t_new: f64,
    h: f64,
    h_unclipped: f64,
    stop_reached: bool,
}

impl<M: RkMethod> Stepper for ExplicitRk<M> {
    fn name(&self) -> &'static str {
        M::NAME
    }
    fn dim(&self) -> usize {
        self.n
    }
    fn init(&mut self, t0: f64, y0: &[f64]) -> Result<(), OdeError> {
        ExplicitRk::init(self, t0, y0)
    }
    fn is_initialised(&self) -> bool {
        self.initialised
    }
    fn t(&self) -> f64 {
        self.t
    }
    fn y(&self) -> &[f64] {
        &self.y
    }
    fn stats(&self) -> Stats {
        self.stats
    }
    fn options(&self) -> &Options {
        &self.options
    }
    /// Sets `t_stop` as the stop time unless it is the pending one, then
    /// [`step`](ExplicitRk::step)s.
    fn step_until<S: OdeSystem>(&mut self, sys: &mut S, t_stop: f64) -> Result<StepReport, OdeError> {
        if self.stop_time != Some(t_stop) {
            self.set_stop_time(t_stop)?;
        }
        self.step(sys)
    }
    fn clear_stop_time(&mut self) {
        self.stop_time = None;
    }
    fn prepare_dense<S: OdeSystem>(&mut self, sys: &mut S) -> Result<(), OdeError> {
        ExplicitRk::prepare_dense(self, sys)
    }
    /// [`interpolate_into`](ExplicitRk::interpolate_into) the stage scratch (free between
    /// steps).
    fn dense_output(&mut self, t: f64) -> Result<&[f64], OdeError> {
        let mut out = std::mem::take(&mut self.y_stage);
        let result = self.interpolate_into(t, &mut out);
        self.y_stage = out;
        result.map(|()| &self.y_stage[..])
    }
    /// Leaves the adaptive state (`t()`, `y()`) untouched.
    fn step_fixed_substeps<S: OdeSystem>(&mut self, sys: &mut S, t: f64, y: &mut [f64], h: f64, n_substeps: usize) -> Result<(), OdeError> {
        ExplicitRk::step_fixed_substeps(self, sys, t, y, h, n_substeps)
    }
}

impl<M: RkMethod> ExplicitRk<M> {
    /// Ends a failed step: puts `k_0 = f(t, y)` (row 0, still valid) into the FSAL row, so
    /// that a retry starts from it, and returns the error.
    fn fail(&mut self, e: OdeError) -> Result<StepReport, OdeError> {
        let n = self.n;
        self.k.copy_within(0..n, M::N_STAGES * n);
        Err(e)
    }
}

/// The checks of an initial state (t0, y0) for a system of dimension `n`: its length, a
/// finite time, finite values.
pub(crate) fn check_initial(n: usize, t0: f64, y0: &[f64]) -> Result<(), OdeError> {
    if y0.len() != n {
        return Err(OdeError::invalid("y0", format!("{n} values"), format!("{} values", y0.len())));
    }
    if !t0.is_finite() {
        return Err(OdeError::invalid("t0", "a finite time", t0));
    }
    if y0.iter().any(|v| !v.is_finite()) {
        return Err(OdeError::NonFiniteState { t: t0 });
    }
    Ok(())
}

/// Which buffer a stage argument is read from.
#[derive(Clone, Copy)]
pub(crate) enum Arg {
    Y,
    Stage,
    YNew,
}
