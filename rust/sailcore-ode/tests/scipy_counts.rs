//! Step counts and values against `scipy.integrate.solve_ivp(method="RK45")`.
//!
//! The `Case` figures were printed by `python3 scripts/scipy_reference.py --rust RK45`
//! (scipy 1.17.1, numpy 2.4.6): accepted steps and `nfev` from stepping
//! `scipy.integrate.RK45` to the end (rejected attempts = (nfev − 2)/6 − nsteps), values from
//! `solve_ivp(..., t_eval=...)`. Counts and the first step must agree exactly; values to
//! `value_tol`, 1000 times the largest change of scipy's own result under round-off-sized
//! perturbations (the summation order of numpy's dot products differs from ours; the
//! Arenstorf orbit amplifies round-off enormously near its close approach at the end).

mod common;

use common::scipy::{check, Case};
use common::*;
use sailcore_ode::DormandPrince54;

#[test]
fn decay_matches_scipy_rk45() {
    let cases = [
        Case {
            rtol: 1e-06,
            atol: 1e-09,
            nsteps: 41,
            nrejected: 0,
            nfev: 248,
            nfev_t_eval: 248,
            h_first: 0.025123886079654528,
            y_end: &[4.5400222013949006e-05],
            y_eval: &[
                &[0.6065307357321924],
                &[0.36787948270521253],
                &[0.00673795399986199],
                &[4.540022201394901e-05],
            ],
            value_tol: 1.7e-12,
        },
        Case {
            rtol: 0.001,
            atol: 1e-06,
            nsteps: 12,
            nrejected: 0,
            nfev: 74,
            nfev_t_eval: 74,
            h_first: 0.10001999200479661,
            y_end: &[4.572313833818495e-05],
            y_eval: &[
                &[0.6060720986459697],
                &[0.36814005359205815],
                &[0.006752204527440452],
                &[4.5723138338184904e-05],
            ],
            value_tol: 4.0e-11,
        },
        Case {
            rtol: 1e-10,
            atol: 1e-12,
            nsteps: 208,
            nrejected: 0,
            nfev: 1250,
            nfev_t_eval: 1250,
            h_first: 0.003989002190136284,
            y_end: &[4.539992997058929e-05],
            y_eval: &[
                &[0.6065306597072972],
                &[0.36787944117370314],
                &[0.006737946999668968],
                &[4.539992997058929e-05],
            ],
            value_tol: 2.8e-13,
        },
    ];
    for case in &cases {
        check::<DormandPrince54, _>(Decay, 10.0, &[1.0], &[0.5, 1.0, 5.0, 10.0], case);
    }
}

#[test]
fn van_der_pol_matches_scipy_rk45() {
    let cases = [
        Case {
            rtol: 1e-06,
            atol: 1e-09,
            nsteps: 312,
            nrejected: 38,
            nfev: 2102,
            nfev_t_eval: 2102,
            h_first: 0.0004997501249375313,
            y_end: &[-1.6012957307373856, 0.19832702665878968],
            y_eval: &[
                &[1.8694388598578355, -0.14823595682079152],
                &[-1.7611213728728095, 0.16489734801707395],
                &[-1.6012957307373856, 0.19832702665878968],
            ],
            value_tol: 1.3e-12,
        },
        Case {
            rtol: 0.001,
            atol: 1e-06,
            nsteps: 96,
            nrejected: 21,
            nfev: 704,
            nfev_t_eval: 704,
            h_first: 0.0004997501249375312,
            y_end: &[-1.5948219926178886, 0.20003222384533714],
            y_eval: &[
                &[1.8694359801510914, -0.14820532989432614],
                &[-1.7563187613253788, 0.16579115101204703],
                &[-1.5948219926178886, 0.20003222384533714],
            ],
            value_tol: 9.5e-08,
        },
        Case {
            rtol: 1e-10,
            atol: 1e-12,
            nsteps: 1835,
            nrejected: 20,
            nfev: 11132,
            nfev_t_eval: 11132,
            h_first: 0.0008603570937049058,
            y_end: &[-1.6012968794462603, 0.19832667637017456],
            y_eval: &[
                &[1.8694388533931876, -0.14823587537777644],
                &[-1.761121692154841, 0.1648972055991082],
                &[-1.6012968794462603, 0.19832667637017456],
            ],
            value_tol: 3.3e-12,
        },
    ];
    for case in &cases {
        check::<DormandPrince54, _>(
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
            rtol: 1e-06,
            atol: 1e-09,
            nsteps: 179,
            nrejected: 39,
            nfev: 1310,
            nfev_t_eval: 1310,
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
            value_tol: 3.0e-07,
        },
        Case {
            rtol: 0.001,
            atol: 1e-06,
            nsteps: 76,
            nrejected: 31,
            nfev: 644,
            nfev_t_eval: 644,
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
            value_tol: 3.5e-03,
        },
        Case {
            rtol: 1e-10,
            atol: 1e-12,
            nsteps: 1095,
            nrejected: 5,
            nfev: 6602,
            nfev_t_eval: 6602,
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
            value_tol: 5.0e-07,
        },
    ];
    for case in &cases {
        check::<DormandPrince54, _>(
            Arenstorf,
            T_ARENSTORF,
            &Y0_ARENSTORF,
            &[1.0, 5.0, 10.0],
            case,
        );
    }
}
