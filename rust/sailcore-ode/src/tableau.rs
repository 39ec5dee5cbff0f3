//! Explicit Runge-Kutta methods as Butcher tableaus: the [`RkMethod`] trait and the
//! Dormand-Prince 5(4) pair, [`DormandPrince54`].
//!
//! Notation (Hairer, Nørsett & Wanner, *Solving ODEs I*, II.1): a step of size `h` from
//! `(t, y)` computes the stages
//!
//! ```text
//! k_0 = f(t, y),   k_s = f(t + c_s h, y + h Σ_{j<s} a_{sj} k_j),   s = 1 … S-1,
//! y_new = y + h Σ_{j<S} b_j k_j,   k_S = f(t + h, y_new)   (FSAL: k_S is the next k_0)
//! ```
//!
//! The stages are stored stage-major in one flat buffer `k` of shape
//! `(N_STAGES_EXTENDED, n)`: row `s` is `k[s*n .. (s+1)*n]`.

/// An explicit Runge-Kutta pair with local error estimate and dense output.
pub trait RkMethod {
    /// Name, e.g. `"RK45"` (scipy's name).
    const NAME: &'static str;
    /// Number of stages `S` of a step (the FSAL stage `k_S` excluded).
    const N_STAGES: usize;
    /// Rows of the stage buffer: `S + 1` (FSAL) plus the extra stages of dense output.
    const N_STAGES_EXTENDED: usize;
    /// Order of the propagated solution (5 for Dormand-Prince 5(4)).
    const ORDER: u32;
    /// Order `q` of the error estimator; the controller's exponent is `-1/(q+1)`.
    const ERROR_ESTIMATOR_ORDER: u32;
    /// Nodes `c`, shape `(S,)`, `c_0 = 0`.
    const C: &'static [f64];
    /// Coupling coefficients: `A[s]` has the `s` entries `a_{s0} … a_{s,s-1}`, `s < S`.
    const A: &'static [&'static [f64]];
    /// Weights `b` of the propagated solution, shape `(S,)`.
    const B: &'static [f64];
    /// Nodes of the extra dense-output stages `S+1 …`, shape `(N_STAGES_EXTENDED - S - 1,)`.
    const C_EXTRA: &'static [f64] = &[];
    /// Coupling of the extra dense-output stages; row `r` has `S + 1 + r` entries.
    const A_EXTRA: &'static [&'static [f64]] = &[];

    /// Scaled error norm of a step of size `h`.
    ///
    /// * `k`: stages, shape `(N_STAGES_EXTENDED, n)`, rows `0 ..= S` filled.
    /// * `scale`: `atol_i + rtol · max(|y_i|, |y_new_i|)`, shape `(n,)`.
    /// * `scratch`: free space, shape `(2, n)`.
    fn error_norm(k: &[f64], n: usize, h: f64, scale: &[f64], scratch: &mut [f64]) -> f64;

    /// Dense output at `t_old + x·h`, `x ∈ [0, 1]`, written into `out` (shape `(n,)`).
    ///
    /// * `k`: stages of the step, shape `(N_STAGES_EXTENDED, n)`, extra rows filled.
    /// * `y_old`, `y_new`: states at the ends of the step, shape `(n,)`.
    fn interpolate(
        k: &[f64],
        n: usize,
        h: f64,
        x: f64,
        y_old: &[f64],
        y_new: &[f64],
        out: &mut [f64],
    );
}

/// `out_i = Σ_j w_j k_{j,i}` over the rows `j` of `k` with weight `w_j ≠ 0`, summed in
/// order of `j` (`k`: shape `(≥ w.len(), n)`; `out`: shape `(n,)`).
#[inline]
pub(crate) fn combine(k: &[f64], n: usize, w: &[f64], out: &mut [f64]) {
    let mut rows = w.iter().enumerate().filter(|(_, wj)| **wj != 0.0);
    match rows.next() {
        Some((j, &wj)) => {
            for (o, kj) in out.iter_mut().zip(&k[j * n..(j + 1) * n]) {
                *o = wj * kj;
            }
        }
        None => out.fill(0.0),
    }
    for (j, &wj) in rows {
        for (o, kj) in out.iter_mut().zip(&k[j * n..(j + 1) * n]) {
            *o += wj * kj;
        }
    }
}

/// Dormand-Prince 5(4) with FSAL and Shampine's quartic dense output: scipy's `RK45`.
///
/// * Tableau: J. R. Dormand, P. J. Prince, "A family of embedded Runge-Kutta formulae",
///   J. Comput. Appl. Math. 6 (1980) 19–26 (Hairer, Nørsett & Wanner, *Solving ODEs I*,
///   Table II.5.2).
/// * Error estimate: `err = h Σ_{j≤6} e_j k_j` with `e = b − b̂` (7 entries, FSAL stage
///   included); error norm: RMS of `err_i / scale_i`.
/// * Dense output: L. F. Shampine, "Some practical Runge-Kutta formulas", Math. Comp. 46
///   (1986) 135–150, with the optimum `c_6` of that paper; the quartic
///   `y(t_old + x h) = y_old + h Σ_j k_j Σ_{m=1..4} P_{j,m} x^m`, matrix `P` (7 × 4) from
///   scipy's `rk.py`.
#[derive(Debug, Clone, Copy, Default)]
pub struct DormandPrince54;

impl DormandPrince54 {
    /// `e = b − b̂`, shape `(7,)`.
    pub const E: [f64; 7] = [
        -71.0 / 57600.0,
        0.0,
        71.0 / 16695.0,
        -71.0 / 1920.0,
        17253.0 / 339200.0,
        -22.0 / 525.0,
        1.0 / 40.0,
    ];
    /// Dense-output matrix `P`, shape `(7, 4)`: the coefficient of `x^(m+1)` for stage `j`.
    pub const P: [[f64; 4]; 7] = [
        [
            1.0,
            -8048581381.0 / 2820520608.0,
            8663915743.0 / 2820520608.0,
            -12715105075.0 / 11282082432.0,
        ],
        [0.0, 0.0, 0.0, 0.0],
        [
            0.0,
            131558114200.0 / 32700410799.0,
            -68118460800.0 / 10900136933.0,
            87487479700.0 / 32700410799.0,
        ],
        [
            0.0,
            -1754552775.0 / 470086768.0,
            14199869525.0 / 1410260304.0,
            -10690763975.0 / 1880347072.0,
        ],
        [
            0.0,
            127303824393.0 / 49829197408.0,
            -318862633887.0 / 49829197408.0,
            701980252875.0 / 199316789632.0,
        ],
        [
            0.0,
            -282668133.0 / 205662961.0,
            2019193451.0 / 616988883.0,
            -1453857185.0 / 822651844.0,
        ],
        [
            0.0,
            40617522.0 / 29380423.0,
            -110615467.0 / 29380423.0,
            69997945.0 / 29380423.0,
        ],
    ];
}

impl RkMethod for DormandPrince54 {
    const NAME: &'static str = "RK45";
    const N_STAGES: usize = 6;
    const N_STAGES_EXTENDED: usize = 7;
    const ORDER: u32 = 5;
    const ERROR_ESTIMATOR_ORDER: u32 = 4;
    const C: &'static [f64] = &[0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0];
    const A: &'static [&'static [f64]] = &[
        &[],
        &[1.0 / 5.0],
        &[3.0 / 40.0, 9.0 / 40.0],
        &[44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0],
        &[
            19372.0 / 6561.0,
            -25360.0 / 2187.0,
            64448.0 / 6561.0,
            -212.0 / 729.0,
        ],
        &[
            9017.0 / 3168.0,
            -355.0 / 33.0,
            46732.0 / 5247.0,
            49.0 / 176.0,
            -5103.0 / 18656.0,
        ],
    ];
    const B: &'static [f64] = &[
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ];

    #[inline]
    fn error_norm(k: &[f64], n: usize, h: f64, scale: &[f64], scratch: &mut [f64]) -> f64 {
        let err = &mut scratch[..n];
        combine(k, n, &Self::E, err);
        let mut sum = 0.0;
        for (e, s) in err.iter().zip(scale) {
            let r = e * h / s;
            sum += r * r;
        }
        sum.sqrt() / (n as f64).sqrt()
    }

    #[inline]
    fn interpolate(
        k: &[f64],
        n: usize,
        h: f64,
        x: f64,
        y_old: &[f64],
        _y_new: &[f64],
        out: &mut [f64],
    ) {
        let p = [x, x * x, x * x * x, x * x * x * x];
        let mut w = [0.0; 7];
        for (wj, pj) in w.iter_mut().zip(&Self::P) {
            *wj = h * (pj[0] * p[0] + pj[1] * p[1] + pj[2] * p[2] + pj[3] * p[3]);
        }
        combine(k, n, &w, out);
        for (o, y0) in out.iter_mut().zip(y_old) {
            *o += y0;
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    pub(crate) fn check_consistency<M: RkMethod>(tol: f64) {
        assert_eq!(M::A.len(), M::N_STAGES);
        assert_eq!(M::C.len(), M::N_STAGES);
        assert_eq!(M::B.len(), M::N_STAGES);
        assert!((M::B.iter().sum::<f64>() - 1.0).abs() < tol, "Σ b = 1");
        for (s, row) in M::A.iter().enumerate() {
            assert_eq!(row.len(), s);
            assert!(
                (row.iter().sum::<f64>() - M::C[s]).abs() < tol,
                "row sum {s} = c_s"
            );
        }
        for (r, row) in M::A_EXTRA.iter().enumerate() {
            assert_eq!(row.len(), M::N_STAGES + 1 + r);
            assert!(
                (row.iter().sum::<f64>() - M::C_EXTRA[r]).abs() < tol,
                "extra row {r}"
            );
        }
        assert_eq!(M::N_STAGES_EXTENDED, M::N_STAGES + 1 + M::C_EXTRA.len());
    }

    #[test]
    fn dp54_tableau_is_consistent() {
        check_consistency::<DormandPrince54>(1e-14);
        // Σ e = 0 (both weights sum to 1); P rows sum to b at x = 1 (continuity).
        assert!(DormandPrince54::E.iter().sum::<f64>().abs() < 1e-15);
        for (j, pj) in DormandPrince54::P.iter().enumerate() {
            let bj = if j < 6 { DormandPrince54::B[j] } else { 0.0 };
            assert!((pj.iter().sum::<f64>() - bj).abs() < 1e-12, "P row {j}");
        }
    }
}
