//! DOP853 (`src/dop853.rs`): counts and values against `scipy.integrate.solve_ivp(method="DOP853")`,
//! dense output, convergence.
//!
//! The `Case` figures were printed by `python3 scripts/scipy_reference.py --rust DOP853`
//! (scipy 1.17.1, numpy 2.4.6): accepted steps and `nfev` from stepping
//! `scipy.integrate.DOP853` to the end, `nfev_t_eval` and the values from
//! `solve_ivp(..., t_eval=...)` (which pays 3 evaluations for the dense output of each step
//! holding an output time, as `integrate` does). `value_tol` is 1000 times the largest change
//! of scipy's own result under round-off-sized perturbations (see the script).

mod common;

use std::ops::ControlFlow;

use common::scipy::{check, Case};
use common::*;
use sailcore_ode::{Dop853, DormandPrince853, OdeError, Options, Stepper};

#[test]
fn decay_matches_scipy_dop853() {
    let cases = [
        Case {
            rtol: 1e-06,
            atol: 1e-09,
            nsteps: 12,
            nrejected: 0,
            nfev: 146,
            nfev_t_eval: 155,
            h_first: 0.1000124945346655,
            y_end: &[4.539996655757045e-05],
            y_eval: &[
                &[0.6065310107641046],
                &[0.36787893845264863],
                &[0.006737949082845904],
                &[4.539996655757045e-05],
            ],
            value_tol: 5.7e-09,
        },
        Case {
            rtol: 0.001,
            atol: 1e-06,
            nsteps: 6,
            nrejected: 0,
            nfev: 74,
            nfev_t_eval: 83,
            h_first: 0.2371669997771358,
            y_end: &[4.541326324323664e-05],
            y_eval: &[
                &[0.6065355691155628],
                &[0.3679540422140944],
                &[0.006739032767055127],
                &[4.541326324323664e-05],
            ],
            value_tol: 1.5e-09,
        },
        Case {
            rtol: 1e-10,
            atol: 1e-12,
            nsteps: 29,
            nrejected: 0,
            nfev: 350,
            nfev_t_eval: 362,
            h_first: 0.03166213320852404,
            y_end: &[4.5399929786524496e-05],
            y_eval: &[
                &[0.6065306597582956],
                &[0.3678794411746755],
                &[0.006737946998945054],
                &[4.5399929786524496e-05],
            ],
            value_tol: 1.3e-11,
        },
    ];
    for case in &cases {
        check::<DormandPrince853, _>(Decay, 10.0, &[1.0], &[0.5, 1.0, 5.0, 10.0], case);
    }
}

#[test]
fn van_der_pol_matches_scipy_dop853() {
    let cases = [
        Case {
            rtol: 1e-06,
            atol: 1e-09,
            nsteps: 120,
            nrejected: 22,
            nfev: 1706,
            nfev_t_eval: 1715,
            h_first: 0.0004997501249375313,
            y_end: &[-1.6012959773221438, 0.19832691087047155],
            y_eval: &[
                &[1.8694388537766955, -0.1482358800861187],
                &[-1.7611214764354217, 0.16489726799703294],
                &[-1.6012959773221438, 0.19832691087047155],
            ],
            value_tol: 3.3e-10,
        },
        Case {
            rtol: 0.001,
            atol: 1e-06,
            nsteps: 56,
            nrejected: 16,
            nfev: 866,
            nfev_t_eval: 875,
            h_first: 0.0004997501249375312,
            y_end: &[-1.6013225652827474, 0.19831022498838297],
            y_eval: &[
                &[1.8694428649016372, -0.1482836433043359],
                &[-1.7610634076605782, 0.1642775417312139],
                &[-1.6013225652827474, 0.19831022498838297],
            ],
            value_tol: 1.8e-08,
        },
        Case {
            rtol: 1e-10,
            atol: 1e-12,
            nsteps: 399,
            nrejected: 47,
            nfev: 5354,
            nfev_t_eval: 5363,
            h_first: 0.004975124378109453,
            y_end: &[-1.601296879512702, 0.19832667634641135],
            y_eval: &[
                &[1.8694388533931088, -0.1482358753768888],
                &[-1.7611216921713337, 0.16489720559054633],
                &[-1.601296879512702, 0.19832667634641135],
            ],
            value_tol: 9.4e-13,
        },
    ];
    for case in &cases {
        check::<DormandPrince853, _>(
            VanDerPol { mu: 5.0 },
            20.0,
            &[2.0, 0.0],
            &[1.0, 7.5, 20.0],
            case,
        );
    }
}

#[test]
fn arenstorf_matches_scipy_dop853() {
    let cases = [
        Case {
            rtol: 1e-06,
            atol: 1e-09,
            nsteps: 79,
            nrejected: 32,
            nfev: 1334,
            nfev_t_eval: 1343,
            h_first: 4.4783795406436325e-06,
            y_end: &[
                0.9940132244114166,
                3.326935931325563e-05,
                0.00544214130587739,
                -1.9995083744754472,
            ],
            y_eval: &[
                &[
                    0.31328417543009024,
                    0.3480090909817033,
                    -1.0426173440421664,
                    0.6733870194338012,
                ],
                &[
                    0.02268355221854522,
                    0.8665372294081888,
                    -0.11774048897371689,
                    -0.4217871318757494,
                ],
                &[
                    -0.8398065152184764,
                    0.44681522529968587,
                    0.37374093638374406,
                    -0.14967980829123517,
                ],
            ],
            value_tol: 8.4e-07,
        },
        Case {
            rtol: 0.001,
            atol: 1e-06,
            nsteps: 41,
            nrejected: 15,
            nfev: 674,
            nfev_t_eval: 683,
            h_first: 4.478379540643632e-06,
            y_end: &[
                0.9929242811791289,
                -0.0028448378175470936,
                -0.5150297000109685,
                -1.993062915811424,
            ],
            y_eval: &[
                &[
                    0.313221379035436,
                    0.34801936849191406,
                    -1.042728465916661,
                    0.6734276556358317,
                ],
                &[
                    0.02284523390461389,
                    0.8664827801396053,
                    -0.11790270945615533,
                    -0.42181365220034994,
                ],
                &[
                    -0.8397195340470954,
                    0.44755736155338804,
                    0.37383487980827784,
                    -0.14945525282609404,
                ],
            ],
            value_tol: 3.9e-05,
        },
        Case {
            rtol: 1e-10,
            atol: 1e-12,
            nsteps: 211,
            nrejected: 65,
            nfev: 3314,
            nfev_t_eval: 3323,
            h_first: 4.44830525015589e-05,
            y_end: &[
                0.9940000013608462,
                4.469404089256198e-09,
                7.263937035380252e-07,
                -2.0015848944803993,
            ],
            y_eval: &[
                &[
                    0.31328459540895703,
                    0.3480089746776349,
                    -1.042616511818413,
                    0.6733841139630234,
                ],
                &[
                    0.022688783233488587,
                    0.8665401399844901,
                    -0.11773647881805427,
                    -0.4217858043686603,
                ],
                &[
                    -0.8398071663832553,
                    0.44683141584205477,
                    0.3737425356362394,
                    -0.14966964525506182,
                ],
            ],
            value_tol: 5.8e-06,
        },
    ];
    for case in &cases {
        check::<DormandPrince853, _>(
            Arenstorf,
            T_ARENSTORF,
            &Y0_ARENSTORF,
            &[1.0, 5.0, 10.0],
            case,
        );
    }
}

#[test]
fn dop853_error_scales_with_tolerance() {
    let w = 2.0;
    let mut errs = Vec::new();
    for rtol in [1e-5, 1e-8, 1e-11] {
        let opts = Options::with_tol(rtol, rtol * 1e-3);
        let (_, _, y) = solve::<DormandPrince853, _>(
            &mut Harmonic { omega: w },
            0.0,
            &[1.0, 0.0],
            10.0,
            &[],
            opts,
        );
        let e = harmonic_error(&y, w, 10.0);
        assert!(e < 100.0 * rtol, "error {e:e} at rtol {rtol:e}");
        errs.push(e);
    }
    assert!(
        errs[0] / errs[1] > 30.0 && errs[1] / errs[2] > 30.0,
        "{errs:?}"
    );
}

#[test]
fn dop853_dense_output_needs_preparing_and_is_accurate() {
    let w = 2.0;
    let mut sys = Harmonic { omega: w };
    let mut rk = Dop853::new(2, Options::with_tol(1e-10, 1e-10)).unwrap();
    rk.init(0.0, &[1.0, 0.0]).unwrap();
    rk.set_stop_time(5.0).unwrap();
    let mut out = [0.0; 2];
    let mut worst = 0.0f64;
    loop {
        let r = rk.step(&mut sys).unwrap();
        let t_mid = r.t_old + 0.37 * r.h;
        assert_eq!(
            rk.interpolate_into(t_mid, &mut out),
            Err(OdeError::DenseNotPrepared)
        );
        // The step ends need no preparation.
        rk.interpolate_into(r.t_new, &mut out).unwrap();
        let nfev = rk.stats().nfev;
        rk.prepare_dense(&mut sys).unwrap();
        rk.prepare_dense(&mut sys).unwrap();
        assert_eq!(rk.stats().nfev, nfev + 3, "three extra stages, once");
        for j in 1..10 {
            let t = r.t_old + j as f64 / 10.0 * r.h;
            rk.interpolate_into(t, &mut out).unwrap();
            worst = worst.max((out[0] - (w * t).cos()).abs());
        }
        if r.stop_reached {
            break;
        }
    }
    assert_eq!(rk.t(), 5.0);
    assert!(worst < 1e-8, "interpolation error {worst:e}");
}

#[test]
fn dop853_integrate_lands_on_t_end() {
    let mut rk = Dop853::new(4, Options::with_tol(1e-12, 1e-12)).unwrap();
    rk.init(0.0, &Y0_ARENSTORF).unwrap();
    let mut n = 0;
    rk.integrate(&mut Arenstorf, T_ARENSTORF, &[1.0, 2.0], |_, _, _| {
        n += 1;
        ControlFlow::Continue(())
    })
    .unwrap();
    assert_eq!(rk.t().to_bits(), T_ARENSTORF.to_bits());
    assert_eq!(n, 2);
    // The orbit is periodic: back at the start.
    for (a, b) in rk.y().iter().zip(&Y0_ARENSTORF) {
        assert!((a - b).abs() < 1e-6, "{a} vs {b}");
    }
}

fn fixed_error(n_steps: usize) -> f64 {
    let mut rk = Dop853::new(2, Options::default()).unwrap();
    let (w, t_end) = (1.0, 2.0);
    let mut y = [1.0, 0.0];
    rk.step_fixed_substeps(&mut Harmonic { omega: w }, 0.0, &mut y, t_end, n_steps)
        .unwrap();
    harmonic_error(&y, w, t_end)
}

#[test]
fn dop853_fixed_step_is_eighth_order() {
    let errs: Vec<f64> = [4, 8, 16].iter().map(|&n| fixed_error(n)).collect();
    for w in errs.windows(2) {
        let ratio = w[0] / w[1];
        eprintln!("DOP853 fixed-step error ratio {ratio:.1}");
        // 2^8 = 256 when h halves.
        assert!(
            (200.0..320.0).contains(&ratio),
            "error ratio {ratio} ({errs:?})"
        );
    }
}
