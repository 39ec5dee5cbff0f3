//! Lawson's integrating-factor Dormand-Prince 5(4) ([`Lawson45`]) for systems
//! `y' = f(t, y) = L y + N(t, y)` whose linear part `L` has an exactly known flow
//! ([`LinearFlow`]): stiff but linear oscillators under a slow nonlinear coupling.
//!
//! # The method
//!
//! At the start of a step (t_n, y_n, f_n = f(t_n, y_n)) the flow may re-choose L
//! ([`LinearFlow::prepare`]); L is then held over the step.  With the affine part
//! `c = f_n − L y_n`, the exact change of variables
//!
//! ```text
//! y(t_n + s) = y_n + s φ1(sL) f_n + e^{sL} z(s),   z(0) = 0,
//! z'(s) = e^{−sL} Ñ(y(t_n + s)),   Ñ(y) = f(y) − f_n − L (y − y_n)
//! ```
//!
//! (the first two terms are the exact flow of `y' = L y + c`) is integrated by the
//! Dormand-Prince 5(4) pair of [`DormandPrince54`] in z, and mapped back (Lawson 1967,
//! "generalized Runge-Kutta processes"; with the affine shift, the first "stiff" order
//! condition holds: a constant forcing is integrated exactly whatever h ‖L‖).  Because the
//! change of variables is exact, the classical order is 5, with the embedded order-4
//! estimate and the 4th-order dense output of Dormand-Prince carried over; the error
//! constants depend on z's derivatives, which are of the size of the nonlinear remainder
//! Ñ, not of ‖L‖.  So the oscillators of L need not be resolved: the step is set by how
//! fast and how large the nonlinear part is.  Where Ñ is as large as the linear part, the
//! method is an RK45 that costs more per step.
//!
//! Step-size control, tolerances and counters are those of [`ExplicitRk`](crate::ExplicitRk)
//! (scipy's), applied to the error `e^{hL} h Σ E_j K_j` of y.  Six evaluations of f per
//! accepted step (FSAL), and thirteen applications of the flow.

use std::ops::ControlFlow;

use crate::controller::{accept_factor, min_step, reject_factor, rms_ratio};
use crate::driver::{IntegrateOutcome, IntegrateStatus};
use crate::error::{IntegrateError, OdeError};
use crate::options::Options;
use crate::solver::check_initial;
use crate::stats::Stats;
use crate::system::OdeSystem;
use crate::tableau::{combine, DormandPrince54, RkMethod};

/// The linear part L of `y' = L y + N(t, y)`, with its exact flow.
pub trait LinearFlow {
    /// Choose L for the step starting at (t, y) (it is held fixed over the step and its
    /// dense output); called once per step, before its trials.
    fn prepare(&mut self, t: f64, y: &[f64]);
    /// `out = L x`.
    fn apply(&self, x: &[f64], out: &mut [f64]);
    /// `out = e^{τL} x + τ φ1(τL) f` (with `f = None`: `e^{τL} x`), τ of either sign: the
    /// state at τ of `y' = L y + f` (f constant) from `y(0) = x`.  `φ1(z) = (e^z − 1)/z`.
    fn flow(&mut self, tau: f64, x: &[f64], f: Option<&[f64]>, out: &mut [f64]);
}

const STAGES: usize = 7;

/// The Lawson Dormand-Prince 5(4) integrator (see the module docs): owns its state and
/// scratch, sized once.
#[derive(Debug, Clone)]
pub struct Lawson45 {
    n: usize,
    rtol: f64,
    atol: Vec<f64>,
    options: Options,
    t: f64,
    y: Vec<f64>,
    /// f(t, y) at the current state, valid when `have_f`.
    f: Vec<f64>,
    have_f: bool,
    t_old: f64,
    y_old: Vec<f64>,
    f_old: Vec<f64>,
    h_old: f64,
    h_abs: Option<f64>,
    /// K_j = e^{−c_j hL} Ñ_j (7 × n), in the frame of the step's start.
    k: Vec<f64>,
    z: Vec<f64>,
    stage: Vec<f64>,
    fs: Vec<f64>,
    tmp: Vec<f64>,
    y_new: Vec<f64>,
    scale: Vec<f64>,
    stats: Stats,
    initialised: bool,
}

impl Lawson45 {
    /// An integrator of a system of dimension `n` with `options` (validated as for
    /// [`ExplicitRk::new`](crate::ExplicitRk::new)).
    pub fn new(n: usize, options: Options) -> Result<Self, OdeError> {
        if n == 0 {
            return Err(OdeError::invalid("n", ">= 1", 0));
        }
        let (rtol, atol) = options.validate(n)?;
        let v = || vec![0.0; n];
        Ok(Lawson45 {
            n,
            rtol,
            atol,
            options,
            t: 0.0,
            y: v(),
            f: v(),
            have_f: false,
            t_old: 0.0,
            y_old: v(),
            f_old: v(),
            h_old: 0.0,
            h_abs: None,
            k: vec![0.0; STAGES * n],
            z: v(),
            stage: v(),
            fs: v(),
            tmp: v(),
            y_new: v(),
            scale: v(),
            stats: Stats::default(),
            initialised: false,
        })
    }

    /// Start at (t0, y0).
    pub fn init(&mut self, t0: f64, y0: &[f64]) -> Result<(), OdeError> {
        check_initial(self.n, t0, y0)?;
        self.t = t0;
        self.t_old = t0;
        self.y.copy_from_slice(y0);
        self.h_abs = self.options.first_step;
        self.have_f = false;
        self.stats = Stats::default();
        self.initialised = true;
        Ok(())
    }

    /// Current time.
    pub fn t(&self) -> f64 {
        self.t
    }
    /// Current state.
    pub fn y(&self) -> &[f64] {
        &self.y
    }
    /// Counters since `init`.
    pub fn stats(&self) -> Stats {
        self.stats
    }

    fn eval<S: OdeSystem>(&mut self, sys: &mut S, t_eval: f64, which: Which) -> Result<(), OdeError> {
        self.stats.nfev += 1;
        let (y, out) = match which {
            Which::Y => (&self.y, &mut self.f),
            Which::Stage => (&self.stage, &mut self.fs),
        };
        sys.rhs(t_eval, y, out).map_err(|e| OdeError::RhsFailure { t: self.t, t_eval, message: e.message })
    }

    /// A first step as scipy's first guess `0.01 ‖y‖ / ‖f‖` (1e-6 when either is tiny),
    /// without its second evaluation: the controller grows it tenfold per step.
    fn first_step(&mut self, interval: f64) -> f64 {
        for ((s, a), y) in self.scale.iter_mut().zip(&self.atol).zip(&self.y) {
            *s = a + y.abs() * self.rtol;
        }
        let d0 = rms_ratio(self.y.iter().copied(), &self.scale);
        let d1 = rms_ratio(self.f.iter().copied(), &self.scale);
        let h0 = if d0 < 1e-5 || d1 < 1e-5 { 1e-6 } else { 0.01 * d0 / d1 };
        h0.min(interval).min(self.options.max_step)
    }

    /// One trial step of size h from (t, y): fills `y_new`, `k`, `fs` (= f(y_new)) and
    /// returns the scaled error norm.
    fn trial<S: OdeSystem, L: LinearFlow>(&mut self, sys: &mut S, flow: &mut L, h: f64) -> Result<f64, OdeError> {
        let n = self.n;
        let t = self.t;
        let a_rows = DormandPrince54::A;
        self.k[..n].fill(0.0); // K_1 = Ñ(y_n) = 0
        for s in 1..STAGES {
            let (c, weights): (f64, &[f64]) = if s < DormandPrince54::N_STAGES { (DormandPrince54::C[s], a_rows[s]) } else { (1.0, DormandPrince54::B) };
            combine(&self.k, n, weights, &mut self.z);
            self.z.iter_mut().for_each(|v| *v *= h);
            // Y_s = y_n + c h φ1(c h L) f_n + e^{c h L} z.
            flow.flow(c * h, &self.z, Some(&self.f), &mut self.stage);
            for (st, y) in self.stage.iter_mut().zip(&self.y) {
                *st += y;
            }
            if s == STAGES - 1 {
                self.y_new.copy_from_slice(&self.stage);
            }
            self.eval(sys, t + c * h, Which::Stage)?;
            // Ñ_s = f(Y_s) − f_n − L (Y_s − y_n); K_s = e^{−c h L} Ñ_s.
            for (d, y) in self.stage.iter_mut().zip(&self.y) {
                *d -= y;
            }
            flow.apply(&self.stage, &mut self.tmp);
            for ((d, fs), (f, l)) in self.stage.iter_mut().zip(&self.fs).zip(self.f.iter().zip(&self.tmp)) {
                *d = fs - f - l;
            }
            flow.flow(-c * h, &self.stage, None, &mut self.k[s * n..(s + 1) * n]);
        }
        // Error e^{hL} h Σ E_j K_j, scaled as scipy.
        combine(&self.k, n, &DormandPrince54::E, &mut self.z);
        self.z.iter_mut().for_each(|v| *v *= h);
        flow.flow(h, &self.z, None, &mut self.tmp);
        for (((s, a), y), yn) in self.scale.iter_mut().zip(&self.atol).zip(&self.y).zip(&self.y_new) {
            *s = a + y.abs().max(yn.abs()) * self.rtol;
        }
        Ok(rms_ratio(self.tmp.iter().copied(), &self.scale))
    }

    /// One accepted step towards `t_stop` (landing on it exactly when reached); returns
    /// whether it was reached.
    pub fn step<S: OdeSystem, L: LinearFlow>(&mut self, sys: &mut S, flow: &mut L, t_stop: f64) -> Result<bool, OdeError> {
        if !self.initialised {
            return Err(OdeError::NotInitialised);
        }
        let t = self.t;
        if !self.have_f {
            self.eval(sys, t, Which::Y)?;
            if self.f.iter().any(|v| !v.is_finite()) {
                return Err(OdeError::NonFiniteState { t });
            }
            self.have_f = true;
        }
        flow.prepare(t, &self.y);
        let mut h_abs = match self.h_abs {
            Some(h) => h,
            None => self.first_step(t_stop - t),
        };
        let min_step = min_step(t).max(f64::EPSILON * (t_stop - t).abs());
        h_abs = h_abs.min(self.options.max_step).max(min_step);
        let error_exponent = -1.0 / (DormandPrince54::ERROR_ESTIMATOR_ORDER as f64 + 1.0);
        let mut n_rejected = 0;
        loop {
            if h_abs < min_step {
                return Err(OdeError::StepSizeTooSmall { t, h: h_abs });
            }
            let h_unclipped = h_abs;
            let (t_new, stop_reached) = if t + h_abs >= t_stop { (t_stop, true) } else { (t + h_abs, false) };
            let h = t_new - t;
            let error_norm = self.trial(sys, flow, h)?;
            if error_norm < 1.0 {
                if self.y_new.iter().chain(&self.fs).any(|v| !v.is_finite()) {
                    return Err(OdeError::NonFiniteState { t });
                }
                h_abs = h * accept_factor(error_norm, error_exponent, n_rejected > 0);
                if stop_reached {
                    h_abs = h_abs.max(h_unclipped);
                }
                std::mem::swap(&mut self.y_old, &mut self.y);
                std::mem::swap(&mut self.y, &mut self.y_new);
                std::mem::swap(&mut self.f_old, &mut self.f);
                std::mem::swap(&mut self.f, &mut self.fs);
                self.t_old = t;
                self.t = t_new;
                self.h_old = h;
                self.h_abs = Some(h_abs);
                self.stats.nsteps += 1;
                return Ok(stop_reached);
            }
            h_abs = h * reject_factor(error_norm, error_exponent);
            n_rejected += 1;
            self.stats.nrejected += 1;
        }
    }

    /// The dense output at `t` within the last step: `y_old + θh φ1(θhL) f_old +
    /// e^{θhL} z(θ)` with Dormand-Prince's 4th-order continuous extension z(θ).  Uses the
    /// L of the last step: call before the next step.
    pub fn interpolate_into<L: LinearFlow>(&mut self, flow: &mut L, t: f64, out: &mut [f64]) -> Result<(), OdeError> {
        if !(t >= self.t_old && t <= self.t) {
            return Err(OdeError::OutOfRange { t, t_old: self.t_old, t_new: self.t });
        }
        if t == self.t {
            out.copy_from_slice(&self.y);
            return Ok(());
        }
        let n = self.n;
        let h = self.h_old;
        let x = (t - self.t_old) / h;
        let mut w = [0.0; STAGES];
        for (wj, p) in w.iter_mut().zip(&DormandPrince54::P) {
            *wj = h * x * (p[0] + x * (p[1] + x * (p[2] + x * p[3])));
        }
        combine(&self.k, n, &w, &mut self.z);
        flow.flow(x * h, &self.z, Some(&self.f_old), out);
        for (o, y) in out.iter_mut().zip(&self.y_old) {
            *o += y;
        }
        Ok(())
    }

    /// Integrate to exactly `t_end`, calling `callback(i, t, y)` at each time of `t_eval`
    /// (sorted, within [t, t_end]) from the dense output; as
    /// [`ExplicitRk::integrate`](crate::ExplicitRk::integrate).
    pub fn integrate<S, L, F>(&mut self, sys: &mut S, flow: &mut L, t_end: f64, t_eval: &[f64], mut callback: F) -> Result<IntegrateOutcome, IntegrateError>
    where
        S: OdeSystem,
        L: LinearFlow,
        F: FnMut(usize, f64, &[f64]) -> ControlFlow<()>,
    {
        let start = self.stats;
        let fail = |e: OdeError, this: &Self, n_output: usize| IntegrateError { t: e.time_reached().unwrap_or(this.t), source: e, stats: this.stats.since(&start), n_output };
        if !self.initialised {
            return Err(fail(OdeError::NotInitialised, self, 0));
        }
        if !(t_end >= self.t && t_end.is_finite()) {
            return Err(fail(OdeError::invalid("t_end", format!("a finite time >= t = {}", self.t), t_end), self, 0));
        }
        if t_eval.iter().any(|te| !(*te >= self.t && *te <= t_end)) || t_eval.windows(2).any(|w| w[1] < w[0]) {
            return Err(fail(OdeError::invalid("t_eval", format!("non-decreasing times in [{}, {}]", self.t, t_end), "other times"), self, 0));
        }
        let mut out = vec![0.0; self.n];
        let mut i = 0;
        let mut status = IntegrateStatus::Finished;
        let mut deliver = |this: &mut Self, flow: &mut L, i: &mut usize| -> ControlFlow<()> {
            while *i < t_eval.len() && t_eval[*i] <= this.t {
                let te = t_eval[*i];
                if te == this.t || this.stats.nsteps == 0 {
                    out.copy_from_slice(&this.y);
                } else {
                    this.interpolate_into(flow, te, &mut out).expect("an output time within the last step");
                }
                *i += 1;
                callback(*i - 1, te, &out)?;
            }
            ControlFlow::Continue(())
        };
        if deliver(self, flow, &mut i).is_break() {
            status = IntegrateStatus::Stopped;
        }
        let mut n_steps = 0usize;
        while status == IntegrateStatus::Finished && self.t < t_end {
            if n_steps == self.options.max_num_steps {
                return Err(fail(OdeError::TooManySteps { t: self.t, max_num_steps: n_steps }, self, i));
            }
            if let Err(e) = self.step(sys, flow, t_end) {
                return Err(fail(e, self, i));
            }
            n_steps += 1;
            if deliver(self, flow, &mut i).is_break() {
                status = IntegrateStatus::Stopped;
            }
        }
        Ok(IntegrateOutcome { status, t: self.t, stats: self.stats.since(&start), n_output: i })
    }
}

#[derive(Clone, Copy)]
enum Which {
    Y,
    Stage,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::system::FnSystem;

    /// x'' = −w² x + ε x³ + F as (x, v); L the oscillator, flow in closed form.
    struct Oscillator {
        w: f64,
    }
    impl LinearFlow for Oscillator {
        fn prepare(&mut self, _t: f64, _y: &[f64]) {}
        fn apply(&self, x: &[f64], out: &mut [f64]) {
            out[0] = x[1];
            out[1] = -self.w * self.w * x[0];
        }
        fn flow(&mut self, tau: f64, x: &[f64], f: Option<&[f64]>, out: &mut [f64]) {
            let (w, th) = (self.w, self.w * tau);
            let (s, c) = th.sin_cos();
            out[0] = c * x[0] + s / w * x[1];
            out[1] = -w * s * x[0] + c * x[1];
            if let Some(f) = f {
                let s1 = s / w;
                let c2 = (1.0 - c) / (w * w);
                out[0] += s1 * f[0] + c2 * f[1];
                out[1] += (c - 1.0) * f[0] + s1 * f[1];
            }
        }
    }

    #[test]
    fn a_forced_linear_oscillator_is_integrated_exactly_in_one_step_size_of_many_periods() {
        // x'' = −w² x + F: with N = F constant, Ñ = 0 and the method is exact.
        let (w, force) = (50.0, 3.0);
        let mut sys = FnSystem::new(2, move |_t, y: &[f64], dy: &mut [f64]| {
            dy[0] = y[1];
            dy[1] = -w * w * y[0] + force;
        });
        let mut rk = Lawson45::new(2, Options::with_tol(1e-10, 1e-12)).unwrap();
        rk.init(0.0, &[0.0, 0.0]).unwrap();
        let mut flow = Oscillator { w };
        let mut got = Vec::new();
        let out = rk.integrate(&mut sys, &mut flow, 100.0, &[37.3, 100.0], |_, _, y| {
            got.push(y[0]);
            ControlFlow::Continue(())
        });
        let stats = out.unwrap().stats;
        let exact = |t: f64| force / (w * w) * (1.0 - (w * t).cos());
        assert!((got[0] - exact(37.3)).abs() < 1e-13, "{} vs {}", got[0], exact(37.3));
        assert!((got[1] - exact(100.0)).abs() < 1e-13);
        // 100 s is 800 periods: an explicit RK45 needs thousands of steps.
        assert!(stats.nsteps < 20, "{stats:?}");
    }

    #[test]
    fn a_weakly_nonlinear_oscillator_matches_a_tight_rk45_reference_and_converges_at_order_five() {
        let (w, eps) = (20.0, 5.0);
        let f = move |_t: f64, y: &[f64], dy: &mut [f64]| {
            dy[0] = y[1];
            dy[1] = -w * w * y[0] + eps * y[0].powi(3) + 0.1 * (0.3 * _t).sin();
        };
        let y0 = [0.05, 0.0];
        let mut reference = crate::Dopri5::new(2, Options::with_tol(1e-13, 1e-15)).unwrap();
        reference.init(0.0, &y0).unwrap();
        let mut yref = Vec::new();
        reference
            .integrate(&mut FnSystem::new(2, f), 20.0, &[7.0, 20.0], |_, _, y| {
                yref.push(y[0]);
                ControlFlow::Continue(())
            })
            .unwrap();
        let mut errs = Vec::new();
        for h in [0.05, 0.025] {
            let opts = Options { first_step: Some(h), max_step: h, ..Options::with_tol(1.0, 1.0) };
            let mut rk = Lawson45::new(2, opts).unwrap();
            rk.init(0.0, &y0).unwrap();
            let mut got = Vec::new();
            rk.integrate(&mut FnSystem::new(2, f), &mut Oscillator { w }, 20.0, &[20.0], |_, _, y| {
                got.push(y[0]);
                ControlFlow::Continue(())
            })
            .unwrap();
            errs.push((got[0] - yref[1]).abs());
        }
        // Order 5 at least (h ω = 1 and 0.5; at h ω = 2..4 the error of this strongly
        // nonlinear case is not yet asymptotic).
        let order = (errs[0] / errs[1]).log2();
        assert!(order > 4.5 && order < 8.0, "errors {errs:?}, order {order}");
        // Adaptive at rtol 1e-9: the global error after 64 periods within 1e-7 of the
        // amplitude (measured 3.3e-8).
        let mut rk = Lawson45::new(2, Options::with_tol(1e-9, 1e-12)).unwrap();
        rk.init(0.0, &y0).unwrap();
        let mut got = Vec::new();
        rk.integrate(&mut FnSystem::new(2, f), &mut Oscillator { w }, 20.0, &[7.0, 20.0], |_, _, y| {
            got.push(y[0]);
            ControlFlow::Continue(())
        })
        .unwrap();
        for (g, r) in got.iter().zip(&yref) {
            assert!((g - r).abs() < 1e-7 * 0.05, "{g} vs {r}");
        }
    }
}
