//! Fixed-step explicit Runge-Kutta steps for control loops: the method's propagated
//! solution (5th order for Dormand-Prince 5(4)), no error control, using the integrator's
//! scratch.
//!
//! A step of size `h` costs `S` evaluations (6 for Dormand-Prince 5(4)); the global error is
//! `O(h^p)` with `p` = [`RkMethod::ORDER`].

use crate::error::OdeError;
use crate::solver::ExplicitRk;
use crate::system::OdeSystem;
use crate::tableau::{combine, RkMethod};

impl<M: RkMethod> ExplicitRk<M> {
    /// One explicit step of exactly `h` from `(t, y)`, updating `y` (shape `(n,)`) in place.
    ///
    /// Independent of `init` and of the adaptive state (`t()`, `y()` are untouched), but it
    /// uses the stage scratch, so the dense output of the last adaptive step is lost.
    /// Counts in [`stats`](Self::stats)`.nfev`.
    ///
    /// ```
    /// use sailcore_ode::{Dopri5, FnSystem, Options};
    ///
    /// let mut sys = FnSystem::new(1, |_t, y: &[f64], dy: &mut [f64]| dy[0] = -y[0]);
    /// let mut rk = Dopri5::new(1, Options::default())?;
    /// let mut y = [1.0];
    /// rk.step_fixed(&mut sys, 0.0, &mut y, 0.1)?; // one 5th-order step, 6 evaluations
    /// assert!((y[0] - (-0.1f64).exp()).abs() < 1e-9);
    /// # Ok::<(), sailcore_ode::OdeError>(())
    /// ```
    pub fn step_fixed<S: OdeSystem>(
        &mut self,
        sys: &mut S,
        t: f64,
        y: &mut [f64],
        h: f64,
    ) -> Result<(), OdeError> {
        self.check_fixed(sys, y, h)?;
        self.fixed_step_unchecked(sys, t, y, h)
    }

    /// `n_substeps` equal explicit steps of `h / n_substeps` from `(t, y)` to `t + h`,
    /// updating `y` (shape `(n,)`) in place. See [`step_fixed`](Self::step_fixed).
    pub fn step_fixed_substeps<S: OdeSystem>(
        &mut self,
        sys: &mut S,
        t: f64,
        y: &mut [f64],
        h: f64,
        n_substeps: usize,
    ) -> Result<(), OdeError> {
        if n_substeps == 0 {
            return Err(OdeError::invalid("n_substeps", ">= 1", 0));
        }
        self.check_fixed(sys, y, h)?;
        let hs = h / n_substeps as f64;
        for i in 0..n_substeps {
            self.fixed_step_unchecked(sys, t + i as f64 * hs, y, hs)?;
        }
        Ok(())
    }

    fn check_fixed<S: OdeSystem>(&mut self, sys: &S, y: &[f64], h: f64) -> Result<(), OdeError> {
        check_fixed_args(self.n, sys.dim(), y.len(), h)?;
        // The stage scratch is about to be overwritten; the FSAL row is kept.
        self.has_step = false;
        self.dense_ready = false;
        Ok(())
    }

    fn fixed_step_unchecked<S: OdeSystem>(
        &mut self,
        sys: &mut S,
        t: f64,
        y: &mut [f64],
        h: f64,
    ) -> Result<(), OdeError> {
        let n = self.n;
        let map = |e: crate::error::RhsError, t_eval: f64| OdeError::RhsFailure {
            t,
            t_eval,
            message: e.message,
        };
        self.stats.nfev += 1;
        sys.rhs(t, y, &mut self.k[..n]).map_err(|e| map(e, t))?;
        for s in 1..M::N_STAGES {
            combine(&self.k, n, M::A[s], &mut self.y_stage);
            for (st, yi) in self.y_stage.iter_mut().zip(y.iter()) {
                *st = yi + *st * h;
            }
            let ts = t + M::C[s] * h;
            self.stats.nfev += 1;
            sys.rhs(ts, &self.y_stage, &mut self.k[s * n..(s + 1) * n])
                .map_err(|e| map(e, ts))?;
        }
        combine(&self.k, n, M::B, &mut self.y_stage);
        for (yi, d) in y.iter_mut().zip(&self.y_stage) {
            *yi += h * d;
        }
        if y.iter().any(|v| !v.is_finite()) {
            return Err(OdeError::NonFiniteState { t });
        }
        Ok(())
    }
}

/// The arguments of a fixed step of any [`Stepper`](crate::Stepper) of dimension `n`: the
/// system's and the state's dimension, and a finite step `h`.
pub(crate) fn check_fixed_args(n: usize, sys_dim: usize, y_len: usize, h: f64) -> Result<(), OdeError> {
    if sys_dim != n {
        return Err(OdeError::invalid("sys.dim()", format!("{n}"), sys_dim));
    }
    if y_len != n {
        return Err(OdeError::invalid("y", format!("{n} values"), format!("{y_len} values")));
    }
    if !h.is_finite() {
        return Err(OdeError::invalid("h", "a finite step", h));
    }
    Ok(())
}
