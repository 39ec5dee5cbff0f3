//! A reference motion imposed on the body frame (docs/formulation.md §6): ω(t), ω̇(t) and
//! the inertial acceleration of O are given, and only q responds (the modal row of Eq. 26).
//!
//! A prescribed motion belongs to a [`Simulator`](crate::Simulator), not to the
//! [`Model`](crate::Model): the model stays a plain immutable value, shareable by many
//! simulators and by the batch runner, with no user callback inside it.

use std::fmt::Debug;

use nalgebra::Vector3;

use crate::error::CoreError;

/// A reference motion imposed on the body frame.
///
/// `Send + Sync` so that a simulator holding one can move between threads; a Python
/// callback implements it in the binding.
pub trait PrescribedMotion: Send + Sync + Debug {
    /// Body-frame angular velocity ω(t), rad/s.
    fn omega(&self, t: f64) -> Result<Vector3<f64>, CoreError>;
    /// ω̇(t), rad/s²; `None` (the default): the core differentiates `omega` (see [`angular`]).
    fn omega_dot(&self, _t: f64) -> Option<Result<Vector3<f64>, CoreError>> {
        None
    }
    /// Inertial acceleration of O, m/s²; O at rest by default.
    fn acceleration(&self, _t: f64) -> Result<Vector3<f64>, CoreError> {
        Ok(Vector3::zeros())
    }
}

/// (ω(t), ω̇(t)) of `p`, body frame, rad/s and rad/s²: ω̇ from
/// [`omega_dot`](PrescribedMotion::omega_dot) when it is given, else by the fourth-order
/// central difference
///
/// ω̇(t) ≈ (ω(t − 2h) − 8 ω(t − h) + 8 ω(t + h) − ω(t + 2h)) / (12 h),  h = 10⁻³ max(1, |t|),
///
/// whose error is O(h⁴ ω⁽⁵⁾) (four more calls of `omega`).
pub fn angular(p: &dyn PrescribedMotion, t: f64) -> Result<(Vector3<f64>, Vector3<f64>), CoreError> {
    let w = p.omega(t)?;
    let wd = match p.omega_dot(t) {
        Some(wd) => wd?,
        None => {
            let h = 1e-3 * t.abs().max(1.0);
            (p.omega(t - 2.0 * h)? - 8.0 * p.omega(t - h)? + 8.0 * p.omega(t + h)? - p.omega(t + 2.0 * h)?) / (12.0 * h)
        }
    };
    Ok((w, wd))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ω = (sin t, cos 2t, ½ t²) without a derivative, and with the exact one.
    #[derive(Debug)]
    struct Analytic {
        exact_derivative: bool,
    }

    fn exact(t: f64) -> (Vector3<f64>, Vector3<f64>) {
        (Vector3::new(t.sin(), (2.0 * t).cos(), 0.5 * t * t), Vector3::new(t.cos(), -2.0 * (2.0 * t).sin(), t))
    }

    impl PrescribedMotion for Analytic {
        fn omega(&self, t: f64) -> Result<Vector3<f64>, CoreError> {
            Ok(exact(t).0)
        }
        fn omega_dot(&self, t: f64) -> Option<Result<Vector3<f64>, CoreError>> {
            self.exact_derivative.then(|| Ok(exact(t).1))
        }
    }

    #[test]
    fn the_central_difference_matches_the_exact_derivative_to_fourth_order() {
        let differentiated = Analytic { exact_derivative: false };
        for t in [0.0, 0.3, -1.7, 12.5, 400.0] {
            let (w, wd) = angular(&differentiated, t).unwrap();
            let (w_exact, wd_exact) = exact(t);
            assert_eq!(w, w_exact);
            // Truncation (h⁴/30 ω⁽⁵⁾, |ω⁽⁵⁾| ≤ 32) plus round-off (ε |ω| / h).
            let h = 1e-3 * t.abs().max(1.0);
            let tol = 32.0 * h.powi(4) / 30.0 + 1e-15 * (1.0 + 0.5 * t * t) / h;
            assert!((wd - wd_exact).amax() < tol, "t = {t}: {wd:?} vs {wd_exact:?} (tol {tol:e})");
        }
        // Given a derivative, the core uses it as is.
        let given = Analytic { exact_derivative: true };
        assert_eq!(angular(&given, 0.3).unwrap(), exact(0.3));
        // And O stays at rest by default.
        assert_eq!(given.acceleration(1.0).unwrap(), Vector3::zeros());
    }

    #[derive(Debug)]
    struct Failing;

    impl PrescribedMotion for Failing {
        fn omega(&self, t: f64) -> Result<Vector3<f64>, CoreError> {
            if t > 1.0 {
                Err(CoreError::Callback { t, message: "out of range".into() })
            } else {
                Ok(Vector3::zeros())
            }
        }
    }

    #[test]
    fn a_failing_callback_is_reported_with_its_time() {
        // The difference stencil at t = 0.999 reaches t + 2h = 1.001.
        assert!(matches!(angular(&Failing, 0.999), Err(CoreError::Callback { t, .. }) if t > 1.0));
        assert!(angular(&Failing, 0.5).is_ok());
    }
}
