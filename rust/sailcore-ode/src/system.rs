//! The system of ordinary differential equations `dy/dt = f(t, y)`.

use crate::error::RhsError;

/// A first-order system `dy/dt = f(t, y)` with a state of `dim()` components.
///
/// The integrators are generic over it (static dispatch in the inner loop). `rhs` takes
/// `&mut self` so that a system may keep its own scratch (e.g. a mass-matrix factorisation)
/// and allocate nothing per call.
pub trait OdeSystem {
    /// Number of state components `n`.
    fn dim(&self) -> usize;

    /// Writes `f(t, y)` into `dydt`.
    ///
    /// * `y`: state, shape `(n,)`.
    /// * `dydt`: derivative, shape `(n,)`; every component must be written.
    ///
    /// Returns an error if the derivative cannot be evaluated (e.g. a singular mass matrix);
    /// the integrator stops with [`OdeError::RhsFailure`](crate::OdeError::RhsFailure).
    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<(), RhsError>;
}

impl<S: OdeSystem + ?Sized> OdeSystem for &mut S {
    fn dim(&self) -> usize {
        (**self).dim()
    }
    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<(), RhsError> {
        (**self).rhs(t, y, dydt)
    }
}

/// Wraps a closure `FnMut(t, y, dydt)` of a given dimension as an [`OdeSystem`] that never
/// fails; handy in tests and examples.
pub struct FnSystem<F> {
    dim: usize,
    f: F,
}

impl<F: FnMut(f64, &[f64], &mut [f64])> FnSystem<F> {
    /// A system of `dim` components with right-hand side `f`.
    pub fn new(dim: usize, f: F) -> Self {
        Self { dim, f }
    }
}

impl<F: FnMut(f64, &[f64], &mut [f64])> OdeSystem for FnSystem<F> {
    fn dim(&self) -> usize {
        self.dim
    }
    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<(), RhsError> {
        (self.f)(t, y, dydt);
        Ok(())
    }
}
