//! Dormand-Prince 8(5,3), scipy's `DOP853`, with its 7th-order dense output.
//!
//! * Method: Hairer, Nørsett & Wanner, *Solving ODEs I*, II.10 (the code DOP853): 12 stages
//!   of order 8, FSAL, coefficients in [`dop853_coefficients`](crate::dop853_coefficients).
//! * Error estimate (ibid., II.10, as in the code DOP853): with `ẽ5 = Σ_j e5_j k_j / scale` and
//!   `ẽ3 = Σ_j e3_j k_j / scale` (13 weights each, FSAL stage included),
//!
//!   ```text
//!   ‖err‖ = |h| · ‖ẽ5‖² / sqrt( n (‖ẽ5‖² + 0.01 ‖ẽ3‖²) )
//!   ```
//!
//!   which behaves like an order-7 estimate; the controller exponent is `-1/8`.
//! * Dense output: three more stages (13 … 15) give a degree-7 polynomial in
//!   `x = (t − t_old)/h`, evaluated Horner-like in `x` and `1 − x` as scipy's
//!   `Dop853DenseOutput`:
//!   `F_0 = Δy`, `F_1 = h f_old − Δy`, `F_2 = 2Δy − h (f_new + f_old)`,
//!   `F_{3+m} = h Σ_s D_{ms} k_s` (`m < 4`),
//!   `y = y_old + x(F_0 + (1−x)(F_1 + x(F_2 + (1−x)(F_3 + x(F_4 + (1−x)(F_5 + x F_6))))))`.

use crate::dop853_coefficients as coef;
use crate::solver::ExplicitRk;
use crate::tableau::{combine, RkMethod};

/// Adaptive Dormand-Prince 8(5,3), scipy's `DOP853`, for tight tolerances.
pub type Dop853 = ExplicitRk<DormandPrince853>;

/// The DOP853 method (see the [module docs](self)).
#[derive(Debug, Clone, Copy, Default)]
pub struct DormandPrince853;

impl RkMethod for DormandPrince853 {
    const NAME: &'static str = "DOP853";
    const N_STAGES: usize = 12;
    const N_STAGES_EXTENDED: usize = 16;
    const ORDER: u32 = 8;
    const ERROR_ESTIMATOR_ORDER: u32 = 7;
    const C: &'static [f64] = &coef::C;
    const A: &'static [&'static [f64]] = &coef::A;
    const B: &'static [f64] = &coef::B;
    const C_EXTRA: &'static [f64] = &coef::C_EXTRA;
    const A_EXTRA: &'static [&'static [f64]] = &coef::A_EXTRA;

    #[inline]
    fn error_norm(k: &[f64], n: usize, h: f64, scale: &[f64], scratch: &mut [f64]) -> f64 {
        let (err5, err3) = scratch.split_at_mut(n);
        combine(k, n, &coef::E5, err5);
        combine(k, n, &coef::E3, &mut err3[..n]);
        let (mut e5_2, mut e3_2) = (0.0, 0.0);
        for ((e5, e3), s) in err5.iter().zip(err3.iter()).zip(scale) {
            let (e5, e3) = (e5 / s, e3 / s);
            e5_2 += e5 * e5;
            e3_2 += e3 * e3;
        }
        if e5_2 == 0.0 && e3_2 == 0.0 {
            return 0.0;
        }
        let denom = e5_2 + 0.01 * e3_2;
        h.abs() * e5_2 / (denom * n as f64).sqrt()
    }

    #[inline]
    fn interpolate(
        k: &[f64],
        n: usize,
        h: f64,
        x: f64,
        y_old: &[f64],
        y_new: &[f64],
        out: &mut [f64],
    ) {
        for (i, o) in out.iter_mut().enumerate() {
            let dy = y_new[i] - y_old[i];
            let f_old = k[i];
            let f_new = k[12 * n + i];
            let mut f = [0.0; 7];
            f[0] = dy;
            f[1] = h * f_old - dy;
            f[2] = 2.0 * dy - h * (f_new + f_old);
            for (m, dm) in coef::D.iter().enumerate() {
                let mut acc = 0.0;
                for (s, d) in dm.iter().enumerate() {
                    acc += d * k[s * n + i];
                }
                f[3 + m] = h * acc;
            }
            let mut y = 0.0;
            for (r, fr) in f.iter().rev().enumerate() {
                y += fr;
                y *= if r % 2 == 0 { x } else { 1.0 - x };
            }
            *o = y + y_old[i];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tableau::tests::check_consistency;

    #[test]
    fn dop853_tableau_is_consistent() {
        check_consistency::<DormandPrince853>(1e-13);
        assert!(coef::E5.iter().sum::<f64>().abs() < 1e-13);
    }
}
