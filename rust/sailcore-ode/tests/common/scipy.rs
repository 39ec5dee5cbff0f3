//! Comparison with scipy's figures (see `scripts/scipy_reference.py`).

use super::solve;
use sailcore_ode::{ExplicitRk, OdeSystem, Options, RkMethod, Stats};

/// scipy's figures for one problem, method and tolerance pair.
pub struct Case {
    pub rtol: f64,
    pub atol: f64,
    pub nsteps: usize,
    pub nrejected: usize,
    pub nfev: usize,
    /// `nfev` of `solve_ivp` with `t_eval` (DOP853 spends 3 more per step holding an output).
    pub nfev_t_eval: usize,
    pub h_first: f64,
    pub y_end: &'static [f64],
    pub y_eval: &'static [&'static [f64]],
    /// Largest relative difference allowed in the values: round-off amplified by the
    /// problem (for Arenstorf, scipy's own result moves by as much when `y0[0]` moves by
    /// one ulp: 2.8e-6 at rtol=1e-3, 2.7e-10 at rtol=1e-6, 6.2e-10 at rtol=1e-10).
    pub value_tol: f64,
}

/// Runs method `M` on `sys` as scipy did and compares counts (exactly), the first step and
/// the values (to `case.value_tol`).
pub fn check<M: RkMethod, S: OdeSystem>(
    mut sys: S,
    t_end: f64,
    y0: &[f64],
    t_eval: &[f64],
    case: &Case,
) {
    let opts = Options::with_tol(case.rtol, case.atol);
    let expected = |nfev| Stats {
        nfev,
        nsteps: case.nsteps,
        nrejected: case.nrejected,
    };
    let (_, stats, _) = solve::<M, _>(&mut sys, 0.0, y0, t_end, &[], opts.clone());
    assert_eq!(
        stats,
        expected(case.nfev),
        "{} counts at rtol={:e}",
        M::NAME,
        case.rtol
    );
    let (out, stats, y_end) = solve::<M, _>(&mut sys, 0.0, y0, t_end, t_eval, opts.clone());
    assert_eq!(
        stats,
        expected(case.nfev_t_eval),
        "{} counts with t_eval at rtol={:e}",
        M::NAME,
        case.rtol
    );

    let mut rk = ExplicitRk::<M>::new(y0.len(), opts).unwrap();
    rk.init(0.0, y0).unwrap();
    rk.set_stop_time(t_end).unwrap();
    let first = rk.step(&mut sys).unwrap();
    assert!(
        (first.h - case.h_first).abs() <= 1e-14 * case.h_first,
        "h_first {} vs {}",
        first.h,
        case.h_first
    );

    let mut worst = 0.0f64;
    for (a, b) in y_end.iter().zip(case.y_end) {
        worst = worst.max((a - b).abs() / (1.0 + b.abs()));
    }
    assert_eq!(out.len(), case.y_eval.len());
    for (row, exp) in out.iter().zip(case.y_eval) {
        for (a, b) in row.iter().zip(exp.iter()) {
            worst = worst.max((a - b).abs() / (1.0 + b.abs()));
        }
    }
    eprintln!(
        "{} rtol={:e}: worst relative difference to scipy {worst:e}",
        M::NAME,
        case.rtol
    );
    assert!(
        worst <= case.value_tol,
        "values differ from scipy by {worst:e} > {:e}",
        case.value_tol
    );
}
