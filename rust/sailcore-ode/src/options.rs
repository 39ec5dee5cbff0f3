//! Integrator options (scipy's names) and their validation.

use crate::error::OdeError;

/// Absolute tolerance: one value for every component, or one per component.
#[derive(Debug, Clone, PartialEq)]
pub enum Atol {
    /// The same `atol` for all `n` components.
    Scalar(f64),
    /// `atol` per component, shape `(n,)`.
    PerComponent(Vec<f64>),
}

impl From<f64> for Atol {
    fn from(a: f64) -> Self {
        Atol::Scalar(a)
    }
}

impl From<Vec<f64>> for Atol {
    fn from(a: Vec<f64>) -> Self {
        Atol::PerComponent(a)
    }
}

/// Options of an adaptive integrator; the defaults are scipy's `solve_ivp` defaults.
///
/// The local error estimate `err` (shape `(n,)`) of a step from `y` to `y_new` is accepted
/// when
///
/// ```text
/// ‖err‖ = sqrt( (1/n) Σ_i ( err_i / (atol_i + rtol · max(|y_i|, |y_new_i|)) )² ) < 1.
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// Relative tolerance, `> 0`. Values below `100 ε` are raised to `100 ε`, as scipy
    /// does. Default `1e-3`.
    pub rtol: f64,
    /// Absolute tolerance, `>= 0`, scalar or shape `(n,)`. Default `1e-6`.
    pub atol: Atol,
    /// First step size, `> 0`; `None` selects it automatically (Hairer, Nørsett & Wanner,
    /// *Solving ODEs I*, II.4, as scipy's `select_initial_step`). Default `None`.
    pub first_step: Option<f64>,
    /// Largest step size, `> 0` (may be infinite). Default `f64::INFINITY`.
    pub max_step: f64,
    /// Largest number of accepted steps in one call of
    /// [`integrate`](crate::Stepper::integrate), `>= 1`. Default `usize::MAX` (no limit,
    /// as scipy). The stepping API leaves the loop, and so the limit, to the caller.
    pub max_num_steps: usize,
    /// Largest automatically selected first step, `> 0` (may be infinite; ignored when
    /// `first_step` is given).  A caller that knows the system's fastest time scale (the
    /// highest modal frequency) bounds the heuristic with it: the heuristic sees only the
    /// initial derivatives and can pick a first step many periods long.  Default
    /// `f64::INFINITY`.
    pub first_step_limit: f64,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            rtol: 1e-3,
            atol: Atol::Scalar(1e-6),
            first_step: None,
            max_step: f64::INFINITY,
            max_num_steps: usize::MAX,
            first_step_limit: f64::INFINITY,
        }
    }
}

impl Options {
    /// Default options with the given tolerances.
    pub fn with_tol(rtol: f64, atol: impl Into<Atol>) -> Self {
        Self {
            rtol,
            atol: atol.into(),
            ..Self::default()
        }
    }

    /// Checks every field for a system of `n` components and returns `(rtol, atol)` with
    /// `rtol` raised to `100 ε` if below and `atol` expanded to shape `(n,)`.
    pub(crate) fn validate(&self, n: usize) -> Result<(f64, Vec<f64>), OdeError> {
        if !(self.rtol > 0.0 && self.rtol.is_finite()) {
            return Err(OdeError::invalid("rtol", "a finite value > 0", self.rtol));
        }
        let atol = match &self.atol {
            Atol::Scalar(a) => vec![*a; n],
            Atol::PerComponent(a) => {
                if a.len() != n {
                    return Err(OdeError::invalid(
                        "atol",
                        format!("a scalar or {n} values (one per component)"),
                        format!("{} values", a.len()),
                    ));
                }
                a.clone()
            }
        };
        if let Some(bad) = atol.iter().find(|a| !(**a >= 0.0 && a.is_finite())) {
            return Err(OdeError::invalid("atol", "finite values >= 0", bad));
        }
        if self.max_step.is_nan() || self.max_step <= 0.0 {
            return Err(OdeError::invalid("max_step", "> 0", self.max_step));
        }
        if let Some(h) = self.first_step {
            if !(h > 0.0 && h.is_finite()) {
                return Err(OdeError::invalid("first_step", "a finite value > 0", h));
            }
        }
        if self.first_step_limit.is_nan() || self.first_step_limit <= 0.0 {
            return Err(OdeError::invalid("first_step_limit", "> 0", self.first_step_limit));
        }
        if self.max_num_steps == 0 {
            return Err(OdeError::invalid("max_num_steps", ">= 1", 0));
        }
        Ok((self.rtol.max(100.0 * f64::EPSILON), atol))
    }
}
