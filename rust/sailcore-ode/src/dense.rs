//! Dense output over the last accepted step, evaluated in place.
//!
//! For Dormand-Prince 5(4) it is Shampine's (1986) quartic, free (it uses the step's own
//! stages); for DOP853 the 7th-order interpolant needs three more stages, computed once per
//! step by [`prepare_dense`](ExplicitRk::prepare_dense).

use crate::error::OdeError;
use crate::solver::{Arg, ExplicitRk};
use crate::system::OdeSystem;
use crate::tableau::RkMethod;

impl<M: RkMethod> ExplicitRk<M> {
    /// Computes the extra dense-output stages of the last step, once (a no-op for methods
    /// without them, such as Dormand-Prince 5(4), and when already done).
    pub fn prepare_dense<S: OdeSystem>(&mut self, sys: &mut S) -> Result<(), OdeError> {
        if self.dense_ready || !self.has_step {
            return Ok(());
        }
        let n = self.n;
        let h = self.t - self.t_old;
        // The stages start from y_old: swap it into y's place for `form_stage`.
        std::mem::swap(&mut self.y, &mut self.y_old);
        let mut result = Ok(());
        for (r, (a, c)) in M::A_EXTRA.iter().zip(M::C_EXTRA).enumerate() {
            self.form_stage(Arg::Y, h, a);
            let row = M::N_STAGES + 1 + r;
            self.stats.nfev += 1;
            if let Err(e) = sys.rhs(
                self.t_old + c * h,
                &self.y_stage,
                &mut self.k[row * n..(row + 1) * n],
            ) {
                result = Err(OdeError::RhsFailure {
                    t: self.t,
                    t_eval: self.t_old + c * h,
                    message: e.message,
                });
                break;
            }
        }
        std::mem::swap(&mut self.y, &mut self.y_old);
        result?;
        self.dense_ready = true;
        Ok(())
    }

    /// Whether [`interpolate_into`](Self::interpolate_into) can be called now.
    pub fn dense_available(&self) -> bool {
        self.has_step && self.dense_ready
    }

    /// Writes the dense-output solution at `t` into `out` (shape `(n,)`), allocating nothing.
    ///
    /// `t` must lie in the last step `[t_old, t_new]`; at its ends the stored states are
    /// copied exactly. Before any step only `t == t()` is allowed.
    pub fn interpolate_into(&self, t: f64, out: &mut [f64]) -> Result<(), OdeError> {
        if !self.initialised {
            return Err(OdeError::NotInitialised);
        }
        if out.len() != self.n {
            return Err(OdeError::invalid(
                "out",
                format!("{} values", self.n),
                format!("{} values", out.len()),
            ));
        }
        if t == self.t {
            out.copy_from_slice(&self.y);
            return Ok(());
        }
        if !(self.has_step && t >= self.t_old && t <= self.t) {
            return Err(OdeError::OutOfRange {
                t,
                t_old: self.t_old,
                t_new: self.t,
            });
        }
        if t == self.t_old {
            out.copy_from_slice(&self.y_old);
            return Ok(());
        }
        if !self.dense_ready {
            return Err(OdeError::DenseNotPrepared);
        }
        let h = self.t - self.t_old;
        let x = (t - self.t_old) / h;
        M::interpolate(&self.k, self.n, h, x, &self.y_old, &self.y, out);
        Ok(())
    }

    /// The interval `(t_old, t_new)` of the last step, while its dense output is held.
    pub fn last_step(&self) -> Option<(f64, f64)> {
        self.has_step.then_some((self.t_old, self.t))
    }
}
