//! Step counts and values against `scipy.integrate.solve_ivp(method="RK45")`.
//!
//! The expected numbers were produced by `scripts/scipy_reference.py` with scipy 1.17.1 and
//! numpy 2.4.6 (stepping `scipy.integrate.RK45` to count accepted steps; rejected attempts
//! = (nfev − 2)/6 − nsteps; values from `solve_ivp(..., t_eval=...)`). Counts must agree
//! exactly; values to round-off (the summation order of numpy's dot products differs).

mod common;

use common::*;
use sailcore_ode::{Dopri5, DormandPrince54, OdeSystem, Options, Stats};

struct Case {
    rtol: f64,
    atol: f64,
    nsteps: usize,
    nrejected: usize,
    nfev: usize,
    h_first: f64,
    y_end: &'static [f64],
    y_eval: &'static [&'static [f64]],
    /// Largest relative difference allowed in the values: round-off amplified by the
    /// problem (for Arenstorf, scipy's own result moves by as much when `y0[0]` moves by
    /// one ulp: 2.8e-6 at rtol=1e-3, 2.7e-10 at rtol=1e-6, 6.2e-10 at rtol=1e-10).
    value_tol: f64,
}

fn check<S: OdeSystem>(mut sys: S, t_end: f64, y0: &[f64], t_eval: &[f64], case: &Case) {
    let value_tol = case.value_tol;
    let (out, stats, y_end) = solve::<DormandPrince54, _>(
        &mut sys,
        0.0,
        y0,
        t_end,
        t_eval,
        Options::with_tol(case.rtol, case.atol),
    );
    assert_eq!(
        stats,
        Stats {
            nfev: case.nfev,
            nsteps: case.nsteps,
            nrejected: case.nrejected
        },
        "counts at rtol={}, atol={}",
        case.rtol,
        case.atol
    );
    let mut rk = Dopri5::new(y0.len(), Options::with_tol(case.rtol, case.atol)).unwrap();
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
        "rtol={:e}: worst relative difference to scipy {worst:e}",
        case.rtol
    );
    assert!(
        worst <= value_tol,
        "values differ from scipy by {worst:e} > {value_tol:e}"
    );
}

#[test]
fn decay_matches_scipy_rk45() {
    let cases = [
        Case {
            rtol: 1e-6,
            atol: 1e-9,
            nsteps: 41,
            nrejected: 0,
            nfev: 248,
            h_first: 0.025123886079654528,
            y_end: &[4.5400222013949006e-05],
            y_eval: &[
                &[0.6065307357321924],
                &[0.36787948270521253],
                &[0.00673795399986199],
                &[4.540022201394901e-05],
            ],
            value_tol: 1e-13,
        },
        Case {
            rtol: 1e-3,
            atol: 1e-6,
            nsteps: 12,
            nrejected: 0,
            nfev: 74,
            h_first: 0.10001999200479661,
            y_end: &[4.572313833818495e-05],
            y_eval: &[
                &[0.6060720986459697],
                &[0.36814005359205815],
                &[0.006752204527440452],
                &[4.5723138338184904e-05],
            ],
            value_tol: 1e-13,
        },
        Case {
            rtol: 1e-10,
            atol: 1e-12,
            nsteps: 208,
            nrejected: 0,
            nfev: 1250,
            h_first: 0.003989002190136284,
            y_end: &[4.539992997058929e-05],
            y_eval: &[
                &[0.6065306597072972],
                &[0.36787944117370314],
                &[0.006737946999668968],
                &[4.539992997058929e-05],
            ],
            value_tol: 1e-13,
        },
    ];
    for case in &cases {
        check(Decay, 10.0, &[1.0], &[0.5, 1.0, 5.0, 10.0], case);
    }
}

#[test]
fn van_der_pol_matches_scipy_rk45() {
    let cases = [
        Case {
            rtol: 1e-6,
            atol: 1e-9,
            nsteps: 312,
            nrejected: 38,
            nfev: 2102,
            h_first: 0.0004997501249375313,
            y_end: &[-1.6012957307373856, 0.19832702665878968],
            y_eval: &[
                &[1.8694388598578355, -0.14823595682079152],
                &[-1.7611213728728095, 0.16489734801707395],
                &[-1.6012957307373856, 0.19832702665878968],
            ],
            value_tol: 1e-13,
        },
        Case {
            rtol: 1e-3,
            atol: 1e-6,
            nsteps: 96,
            nrejected: 21,
            nfev: 704,
            h_first: 0.0004997501249375312,
            y_end: &[-1.5948219926178886, 0.20003222384533714],
            y_eval: &[
                &[1.8694359801510914, -0.14820532989432614],
                &[-1.7563187613253788, 0.16579115101204703],
                &[-1.5948219926178886, 0.20003222384533714],
            ],
            value_tol: 1e-9,
        },
        Case {
            rtol: 1e-10,
            atol: 1e-12,
            nsteps: 1835,
            nrejected: 20,
            nfev: 11132,
            h_first: 0.0008603570937049058,
            y_end: &[-1.6012968794462603, 0.19832667637017456],
            y_eval: &[
                &[1.8694388533931876, -0.14823587537777644],
                &[-1.761121692154841, 0.1648972055991082],
                &[-1.6012968794462603, 0.19832667637017456],
            ],
            value_tol: 1e-13,
        },
    ];
    for case in &cases {
        check(
            VanDerPol { mu: 5.0 },
            20.0,
            &[2.0, 0.0],
            &[1.0, 7.5, 20.0],
            case,
        );
    }
}

#[test]
fn arenstorf_matches_scipy_rk45() {
    let cases = [
        Case {
            rtol: 1e-6,
            atol: 1e-9,
            nsteps: 179,
            nrejected: 39,
            nfev: 1310,
            h_first: 4.4783795406436325e-06,
            y_end: &[
                0.9940357806347659,
                0.00010603468233424414,
                0.01716508023994215,
                -1.99582786095967,
            ],
            y_eval: &[
                &[
                    0.31327680738687136,
                    0.3480102307260857,
                    -1.0426343186106681,
                    0.673381813880155,
                ],
                &[
                    0.022677897732639077,
                    0.8665343871772323,
                    -0.11774240554337055,
                    -0.42179335416859276,
                ],
                &[
                    -0.8398064034023004,
                    0.44679182277643137,
                    0.37374385432344587,
                    -0.14969284447670694,
                ],
            ],
            value_tol: 2e-9,
        },
        Case {
            rtol: 1e-3,
            atol: 1e-6,
            nsteps: 76,
            nrejected: 31,
            nfev: 644,
            h_first: 4.478379540643632e-06,
            y_end: &[
                0.9740004991974325,
                0.008854917769408591,
                -1.1119300845693099,
                0.569829931474784,
            ],
            y_eval: &[
                &[
                    0.31198354712391224,
                    0.3487974011800817,
                    -1.0437955996864314,
                    0.6731345606181656,
                ],
                &[
                    0.012246225641579412,
                    0.8623148622424336,
                    -0.12406545468721258,
                    -0.42213943675266696,
                ],
                &[
                    -0.8413825352773012,
                    0.43739595075788124,
                    0.3683923751228837,
                    -0.15324521145761455,
                ],
            ],
            value_tol: 2e-5,
        },
        Case {
            rtol: 1e-10,
            atol: 1e-12,
            nsteps: 1095,
            nrejected: 5,
            nfev: 6602,
            h_first: 4.44830525015589e-05,
            y_end: &[
                0.9939999985151851,
                -3.7173046792024185e-09,
                -6.096801560499104e-07,
                -2.0015853375870942,
            ],
            y_eval: &[
                &[
                    0.3132845952077215,
                    0.3480089747287534,
                    -1.0426165121327586,
                    0.6733841139685148,
                ],
                &[
                    0.022688784279100833,
                    0.8665401404527708,
                    -0.11773647822429821,
                    -0.4217858042162514,
                ],
                &[
                    -0.8398071663632726,
                    0.4468314190560304,
                    0.37374253599011864,
                    -0.14966964355350804,
                ],
            ],
            value_tol: 2e-9,
        },
    ];
    for case in &cases {
        check(
            Arenstorf,
            T_ARENSTORF,
            &Y0_ARENSTORF,
            &[1.0, 5.0, 10.0],
            case,
        );
    }
}
