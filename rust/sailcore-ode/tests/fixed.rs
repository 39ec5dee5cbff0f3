//! Fixed-step steps (`src/fixed.rs`): order of convergence, substeps.

mod common;

use common::*;
use sailcore_ode::{Dopri5, Options};

fn global_error(n_steps: usize) -> f64 {
    let mut rk = Dopri5::new(2, Options::default()).unwrap();
    let (w, t_end) = (1.0, 2.0);
    let mut y = [1.0, 0.0];
    let h = t_end / n_steps as f64;
    for i in 0..n_steps {
        rk.step_fixed(&mut Harmonic { omega: w }, i as f64 * h, &mut y, h)
            .unwrap();
    }
    harmonic_error(&y, w, t_end)
}

#[test]
fn fixed_step_is_fifth_order() {
    let errs: Vec<f64> = [10, 20, 40, 80].iter().map(|&n| global_error(n)).collect();
    for w in errs.windows(2) {
        let ratio = w[0] / w[1];
        eprintln!("fixed-step error ratio {ratio:.2}");
        // 2^5 = 32 when h halves.
        assert!(
            (28.0..37.0).contains(&ratio),
            "error ratio {ratio} ({errs:?})"
        );
    }
}

#[test]
fn substeps_equal_repeated_steps() {
    let mut rk = Dopri5::new(2, Options::default()).unwrap();
    let mut sys = VanDerPol { mu: 1.0 };
    let mut a = [2.0, 0.0];
    rk.step_fixed_substeps(&mut sys, 0.0, &mut a, 0.4, 4)
        .unwrap();
    let mut b = [2.0, 0.0];
    for i in 0..4 {
        rk.step_fixed(&mut sys, i as f64 * 0.1, &mut b, 0.1)
            .unwrap();
    }
    assert_eq!(a, b);
    assert_eq!(rk.stats().nfev, 2 * 4 * 6);
    assert!(rk
        .step_fixed_substeps(&mut sys, 0.0, &mut a, 0.4, 0)
        .is_err());
}

#[test]
fn fixed_steps_leave_the_adaptive_state_alone() {
    let mut rk = Dopri5::new(1, Options::with_tol(1e-8, 1e-10)).unwrap();
    rk.init(0.0, &[1.0]).unwrap();
    rk.set_stop_time(1.0).unwrap();
    let r = rk.step(&mut Decay).unwrap();
    let mut y = [5.0];
    rk.step_fixed(&mut Decay, 7.0, &mut y, 0.1).unwrap();
    assert_eq!(rk.t(), r.t_new);
    assert!(!rk.dense_available());
    while !rk.step(&mut Decay).unwrap().stop_reached {}
    assert!((rk.y()[0] - (-1.0f64).exp()).abs() < 1e-8);
    assert!((y[0] - 5.0 * (-0.1f64).exp()).abs() < 1e-8);
}
