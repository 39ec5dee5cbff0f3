//! Step-size control, as scipy's `RungeKutta._step_impl` (Hairer, Nørsett & Wanner,
//! *Solving ODEs I*, II.4, "Automatic step size control").
//!
//! With `‖err‖` the scaled RMS error of a step of size `h` and `q` the order of the error
//! estimator (4 for Dormand-Prince 5(4), 7 for DOP853), the next step is
//!
//! ```text
//! h_next = h · clamp(SAFETY · ‖err‖^(-1/(q+1)), MIN_FACTOR, MAX_FACTOR)
//! ```
//!
//! with the factor taken as `MAX_FACTOR` when `‖err‖ = 0`, and at most 1 after a rejection
//! within the same step (no increase right after a failure). A step is accepted when
//! `‖err‖ < 1`.

/// Safety factor on the asymptotic step-size estimate.
pub const SAFETY: f64 = 0.9;
/// Smallest factor by which a step may shrink.
pub const MIN_FACTOR: f64 = 0.2;
/// Largest factor by which a step may grow.
pub const MAX_FACTOR: f64 = 10.0;

/// Factor for the next step after an accepted one (`error_norm < 1`).
#[inline]
pub(crate) fn accept_factor(error_norm: f64, error_exponent: f64, rejected: bool) -> f64 {
    let factor = if error_norm == 0.0 {
        MAX_FACTOR
    } else {
        MAX_FACTOR.min(SAFETY * error_norm.powf(error_exponent))
    };
    if rejected {
        factor.min(1.0)
    } else {
        factor
    }
}

/// Factor for the retry after a rejected attempt (`error_norm >= 1` or NaN).
#[inline]
pub(crate) fn reject_factor(error_norm: f64, error_exponent: f64) -> f64 {
    // `f64::max` ignores a NaN operand, as Python's `max(MIN_FACTOR, nan)` does.
    MIN_FACTOR.max(SAFETY * error_norm.powf(error_exponent))
}

/// The next representable `f64` above `t` (`f64::next_up`, not in the crate's MSRV).
#[inline]
pub(crate) fn next_up(t: f64) -> f64 {
    if t.is_nan() || t == f64::INFINITY {
        return t;
    }
    if t == 0.0 {
        return f64::from_bits(1);
    }
    let bits = t.to_bits();
    f64::from_bits(if t > 0.0 { bits + 1 } else { bits - 1 })
}

/// Smallest allowed step at `t`: `10 · |nextafter(t, +∞) − t|`, as scipy.
#[inline]
pub(crate) fn min_step(t: f64) -> f64 {
    10.0 * (next_up(t) - t).abs()
}

/// RMS norm `sqrt(Σ x_i²) / sqrt(n)` of `x_i = num_i / den_i` (scipy's `norm`).
#[inline]
pub(crate) fn rms_ratio(num: impl Iterator<Item = f64>, den: &[f64]) -> f64 {
    let sum: f64 = num.zip(den).map(|(a, b)| (a / b) * (a / b)).sum();
    sum.sqrt() / (den.len() as f64).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn factors_follow_scipy() {
        let e = -0.2;
        assert_eq!(accept_factor(0.0, e, false), MAX_FACTOR);
        assert_eq!(accept_factor(0.0, e, true), 1.0);
        assert!((accept_factor(0.5, e, false) - 0.9 * 0.5f64.powf(-0.2)).abs() < 1e-15);
        assert_eq!(reject_factor(1e9, e), MIN_FACTOR);
        assert_eq!(reject_factor(f64::NAN, e), MIN_FACTOR);
        assert!((reject_factor(1.5, e) - 0.9 * 1.5f64.powf(-0.2)).abs() < 1e-15);
    }

    #[test]
    fn next_up_is_one_ulp() {
        assert_eq!(next_up(1.0), 1.0 + f64::EPSILON);
        assert_eq!(next_up(-1.0), -1.0 + f64::EPSILON / 2.0);
        assert_eq!(next_up(0.0), f64::from_bits(1));
        assert_eq!(min_step(1.0), 10.0 * f64::EPSILON);
    }
}
