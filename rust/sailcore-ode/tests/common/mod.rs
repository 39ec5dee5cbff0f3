//! Test problems shared by the integration tests.
#![allow(dead_code, clippy::excessive_precision)]

pub mod scipy;

use std::ops::ControlFlow;

use sailcore_ode::{ExplicitRk, OdeSystem, Options, RhsError, RkMethod, Stats, Stepper};

/// `y' = -y`.
pub struct Decay;
impl OdeSystem for Decay {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), RhsError> {
        dy[0] = -y[0];
        Ok(())
    }
}

/// Harmonic oscillator `x'' = -ω² x`, state `(x, v)`.
pub struct Harmonic {
    pub omega: f64,
}
impl OdeSystem for Harmonic {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), RhsError> {
        dy[0] = y[1];
        dy[1] = -self.omega * self.omega * y[0];
        Ok(())
    }
}

/// Van der Pol oscillator with parameter `mu`, state `(x, x')`.
pub struct VanDerPol {
    pub mu: f64,
}
impl OdeSystem for VanDerPol {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), RhsError> {
        dy[0] = y[1];
        dy[1] = self.mu * (1.0 - y[0] * y[0]) * y[1] - y[0];
        Ok(())
    }
}

/// Restricted three-body (Arenstorf orbit), Hairer, Nørsett & Wanner, I, eq. (0.1),
/// written as in `scripts/scipy_reference.py` so the floating-point operations match.
pub struct Arenstorf;
pub const MU: f64 = 0.012277471;
pub const T_ARENSTORF: f64 = 17.0652165601579625588917206249;
pub const Y0_ARENSTORF: [f64; 4] = [0.994, 0.0, 0.0, -2.00158510637908252240537862224];
impl OdeSystem for Arenstorf {
    fn dim(&self) -> usize {
        4
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), RhsError> {
        let (x, v, vx, vy) = (y[0], y[1], y[2], y[3]);
        let d1 = ((x + MU).powi(2) + v.powi(2)).powf(1.5);
        let d2 = ((x - 1.0 + MU).powi(2) + v.powi(2)).powf(1.5);
        dy[0] = vx;
        dy[1] = vy;
        dy[2] = x + 2.0 * vy - (1.0 - MU) * (x + MU) / d1 - MU * (x - 1.0 + MU) / d2;
        dy[3] = v - 2.0 * vx - (1.0 - MU) * v / d1 - MU * v / d2;
        Ok(())
    }
}

/// Kepler problem `r'' = -r/|r|³` (μ = 1), state `(x, y, vx, vy)`.
pub struct Kepler;
impl OdeSystem for Kepler {
    fn dim(&self) -> usize {
        4
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), RhsError> {
        let r3 = (y[0] * y[0] + y[1] * y[1]).powf(1.5);
        dy[0] = y[2];
        dy[1] = y[3];
        dy[2] = -y[0] / r3;
        dy[3] = -y[1] / r3;
        Ok(())
    }
}

/// Largest error of the state `(x, v)` of [`Harmonic`] started at `(1, 0)`, at time `t`.
pub fn harmonic_error(y: &[f64], omega: f64, t: f64) -> f64 {
    (y[0] - (omega * t).cos())
        .abs()
        .max((y[1] + omega * (omega * t).sin()).abs())
}

/// Kepler energy `|v|²/2 − 1/|r|`.
pub fn kepler_energy(y: &[f64]) -> f64 {
    0.5 * (y[2] * y[2] + y[3] * y[3]) - 1.0 / (y[0] * y[0] + y[1] * y[1]).sqrt()
}

/// Integrates to `t_end` with outputs at `t_eval`; returns (outputs, stats, final state).
pub fn solve<M: RkMethod, S: OdeSystem>(
    sys: &mut S,
    t0: f64,
    y0: &[f64],
    t_end: f64,
    t_eval: &[f64],
    options: Options,
) -> (Vec<Vec<f64>>, Stats, Vec<f64>) {
    let mut rk = ExplicitRk::<M>::new(y0.len(), options).unwrap();
    rk.init(t0, y0).unwrap();
    let mut out = Vec::new();
    let outcome = rk
        .integrate(sys, t_end, t_eval, |_, _, y| {
            out.push(y.to_vec());
            ControlFlow::Continue(())
        })
        .unwrap();
    assert_eq!(rk.t(), t_end);
    (out, outcome.stats, rk.y().to_vec())
}
