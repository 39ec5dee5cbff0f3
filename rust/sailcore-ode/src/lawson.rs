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

use crate::controller::{accept_factor, min_step, reject_factor, rms_ratio};
use crate::error::OdeError;
use crate::fixed::check_fixed_args;
use crate::options::Options;
use crate::solver::check_initial;
use crate::stats::Stats;
use crate::stepper::{StepReport, Stepper};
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

/// The Lawson Dormand-Prince 5(4) integrator (see the module docs) of a system whose linear
/// part is `L`: owns the flow, its state and scratch, sized once.
#[derive(Debug, Clone)]
pub struct Lawson45<L: LinearFlow> {
    flow: L,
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
    /// The dense output handed out by [`Stepper::dense_output`].
    dense: Vec<f64>,
    stats: Stats,
    initialised: bool,
}

impl<L: LinearFlow> Lawson45<L> {
    /// An integrator of a system of dimension `n` whose linear part has the exact flow
    /// `flow`, with `options` (validated as for [`ExplicitRk::new`](crate::ExplicitRk::new)).
    pub fn new(n: usize, options: Options, flow: L) -> Result<Self, OdeError> {
        if n == 0 {
            return Err(OdeError::invalid("n", ">= 1", 0));
        }
        let (rtol, atol) = options.validate(n)?;
        let v = || vec![0.0; n];
        Ok(Lawson45 {
            flow,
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
            dense: v(),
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
    /// The flow of the linear part.
    pub fn flow(&self) -> &L {
        &self.flow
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

    /// One trial step of size h from (t, y): fills `y_new` and, with `estimate`, `k`, `fs`
    /// (= f(y_new)) and returns the scaled error norm (without: 0, after five evaluations
    /// and eleven flows).
    fn trial<S: OdeSystem>(&mut self, sys: &mut S, h: f64, estimate: bool) -> Result<f64, OdeError> {
        let n = self.n;
        let t = self.t;
        let a_rows = DormandPrince54::A;
        self.k[..n].fill(0.0); // K_1 = Ñ(y_n) = 0
        for s in 1..STAGES {
            let (c, weights): (f64, &[f64]) = if s < DormandPrince54::N_STAGES { (DormandPrince54::C[s], a_rows[s]) } else { (1.0, DormandPrince54::B) };
            combine(&self.k, n, weights, &mut self.z);
            self.z.iter_mut().for_each(|v| *v *= h);
            // Y_s = y_n + c h φ1(c h L) f_n + e^{c h L} z.
            self.flow.flow(c * h, &self.z, Some(&self.f), &mut self.stage);
            for (st, y) in self.stage.iter_mut().zip(&self.y) {
                *st += y;
            }
            if s == STAGES - 1 {
                self.y_new.copy_from_slice(&self.stage);
                if !estimate {
                    // f(y_new) only serves the error estimate and the next step's FSAL,
                    // which a fixed step (new inputs at the next) does not use.
                    return Ok(0.0);
                }
            }
            self.eval(sys, t + c * h, Which::Stage)?;
            // Ñ_s = f(Y_s) − f_n − L (Y_s − y_n); K_s = e^{−c h L} Ñ_s.
            for (d, y) in self.stage.iter_mut().zip(&self.y) {
                *d -= y;
            }
            self.flow.apply(&self.stage, &mut self.tmp);
            for ((d, fs), (f, l)) in self.stage.iter_mut().zip(&self.fs).zip(self.f.iter().zip(&self.tmp)) {
                *d = fs - f - l;
            }
            self.flow.flow(-c * h, &self.stage, None, &mut self.k[s * n..(s + 1) * n]);
        }
        if !estimate {
            return Ok(0.0);
        }
        // Error e^{hL} h Σ E_j K_j, scaled as scipy.
        combine(&self.k, n, &DormandPrince54::E, &mut self.z);
        self.z.iter_mut().for_each(|v| *v *= h);
        self.flow.flow(h, &self.z, None, &mut self.tmp);
        for (((s, a), y), yn) in self.scale.iter_mut().zip(&self.atol).zip(&self.y).zip(&self.y_new) {
            *s = a + y.abs().max(yn.abs()) * self.rtol;
        }
        Ok(rms_ratio(self.tmp.iter().copied(), &self.scale))
    }

    /// One accepted step towards `t_stop` (landing on it exactly when reached).
    fn step_toward<S: OdeSystem>(&mut self, sys: &mut S, t_stop: f64) -> Result<StepReport, OdeError> {
        if !self.initialised {
            return Err(OdeError::NotInitialised);
        }
        let t = self.t;
        if !(t_stop > t && t_stop.is_finite()) {
            return Err(OdeError::invalid("t_stop", format!("a finite time > t = {t}"), t_stop));
        }
        let nfev0 = self.stats.nfev;
        if !self.have_f {
            self.eval(sys, t, Which::Y)?;
            if self.f.iter().any(|v| !v.is_finite()) {
                return Err(OdeError::NonFiniteState { t });
            }
            self.have_f = true;
        }
        self.flow.prepare(t, &self.y);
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
            let error_norm = self.trial(sys, h, true)?;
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
                return Ok(StepReport { t_old: t, t_new, h, n_rejected, error_norm, nfev: self.stats.nfev - nfev0, stop_reached });
            }
            h_abs = h * reject_factor(error_norm, error_exponent);
            n_rejected += 1;
            self.stats.nrejected += 1;
        }
    }

    /// The dense output at `t` within the last step: `y_old + θh φ1(θhL) f_old +
    /// e^{θhL} z(θ)` with Dormand-Prince's 4th-order continuous extension z(θ).  Uses the
    /// L of the last step: call before the next step.
    pub fn interpolate_into(&mut self, t: f64, out: &mut [f64]) -> Result<(), OdeError> {
        if !self.initialised {
            return Err(OdeError::NotInitialised);
        }
        if t == self.t {
            out.copy_from_slice(&self.y);
            return Ok(());
        }
        if !(self.stats.nsteps > 0 && t >= self.t_old && t <= self.t) {
            return Err(OdeError::OutOfRange { t, t_old: self.t_old, t_new: self.t });
        }
        let n = self.n;
        let h = self.h_old;
        let x = (t - self.t_old) / h;
        let mut w = [0.0; STAGES];
        for (wj, p) in w.iter_mut().zip(&DormandPrince54::P) {
            *wj = h * x * (p[0] + x * (p[1] + x * (p[2] + x * p[3])));
        }
        combine(&self.k, n, &w, &mut self.z);
        self.flow.flow(x * h, &self.z, Some(&self.f_old), out);
        for (o, y) in out.iter_mut().zip(&self.y_old) {
            *o += y;
        }
        Ok(())
    }

    /// One step of exactly `h` without error control from `(t, y)`: the Lawson method's
    /// propagated (5th-order) solution, the flow prepared at `(t, y)`.
    fn fixed_step<S: OdeSystem>(&mut self, sys: &mut S, t: f64, y: &mut [f64], h: f64) -> Result<(), OdeError> {
        self.t = t;
        self.y.copy_from_slice(y);
        self.eval(sys, t, Which::Y)?;
        self.flow.prepare(t, &self.y);
        self.trial(sys, h, false)?;
        if self.y_new.iter().any(|v| !v.is_finite()) {
            return Err(OdeError::NonFiniteState { t });
        }
        y.copy_from_slice(&self.y_new);
        Ok(())
    }
}

impl<L: LinearFlow> Stepper for Lawson45<L> {
    fn name(&self) -> &'static str {
        "LAWSON45"
    }
    fn dim(&self) -> usize {
        self.n
    }
    fn init(&mut self, t0: f64, y0: &[f64]) -> Result<(), OdeError> {
        Lawson45::init(self, t0, y0)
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
    fn step_until<S: OdeSystem>(&mut self, sys: &mut S, t_stop: f64) -> Result<StepReport, OdeError> {
        self.step_toward(sys, t_stop)
    }
    fn dense_output(&mut self, t: f64) -> Result<&[f64], OdeError> {
        let mut out = std::mem::take(&mut self.dense);
        let result = self.interpolate_into(t, &mut out);
        self.dense = out;
        result.map(|()| &self.dense[..])
    }
    /// Uses the adaptive state as scratch: call [`init`](Stepper::init) before adaptive
    /// steps again.  Six evaluations (as a fixed RK45 substep) and eleven applications of
    /// the flow per substep.
    fn step_fixed_substeps<S: OdeSystem>(&mut self, sys: &mut S, t: f64, y: &mut [f64], h: f64, n_substeps: usize) -> Result<(), OdeError> {
        if n_substeps == 0 {
            return Err(OdeError::invalid("n_substeps", ">= 1", 0));
        }
        check_fixed_args(self.n, sys.dim(), y.len(), h)?;
        self.initialised = false;
        self.have_f = false;
        let hs = h / n_substeps as f64;
        for i in 0..n_substeps {
            self.fixed_step(sys, t + i as f64 * hs, y, hs)?;
        }
        Ok(())
    }
}

#[derive(Clone, Copy)]
enum Which {
    Y,
    Stage,
}

#[cfg(test)]
mod tests {
    use std::ops::ControlFlow;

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
        let mut rk = Lawson45::new(2, Options::with_tol(1e-10, 1e-12), Oscillator { w }).unwrap();
        rk.init(0.0, &[0.0, 0.0]).unwrap();
        let mut got = Vec::new();
        let out = rk.integrate(&mut sys, 100.0, &[37.3, 100.0], |_, _, y| {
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
            let mut rk = Lawson45::new(2, opts, Oscillator { w }).unwrap();
            rk.init(0.0, &y0).unwrap();
            let mut got = Vec::new();
            rk.integrate(&mut FnSystem::new(2, f), 20.0, &[20.0], |_, _, y| {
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
        let mut rk = Lawson45::new(2, Options::with_tol(1e-9, 1e-12), Oscillator { w }).unwrap();
        rk.init(0.0, &y0).unwrap();
        let mut got = Vec::new();
        rk.integrate(&mut FnSystem::new(2, f), 20.0, &[7.0, 20.0], |_, _, y| {
            got.push(y[0]);
            ControlFlow::Continue(())
        })
        .unwrap();
        for (g, r) in got.iter().zip(&yref) {
            assert!((g - r).abs() < 1e-7 * 0.05, "{g} vs {r}");
        }
    }
}
