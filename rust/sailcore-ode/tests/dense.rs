//! Dense output (`src/dense.rs`): accuracy between steps, exact ends, range checks.

mod common;

use common::*;
use sailcore_ode::{Dopri5, OdeError, Options};

#[test]
fn dense_output_is_accurate_between_steps() {
    let w = 2.0;
    for rtol in [1e-5, 1e-8, 1e-11] {
        let mut rk = Dopri5::new(2, Options::with_tol(rtol, rtol)).unwrap();
        rk.init(0.0, &[1.0, 0.0]).unwrap();
        rk.set_stop_time(10.0).unwrap();
        let mut out = [0.0; 2];
        let mut worst_local = 0.0f64;
        loop {
            let r = rk.step(&mut Harmonic { omega: w }).unwrap();
            // Compare the interpolant with the step's own solution end-point error: the
            // interpolation error inside a step must be of the same size as the global
            // error there, so measure against the closed form with the error at the step
            // ends removed linearly.
            let e0 = [r.t_old, r.t_new].map(|t| {
                rk.interpolate_into(t, &mut out).unwrap();
                out[0] - (w * t).cos()
            });
            for j in 1..10 {
                let x = j as f64 / 10.0;
                let t = r.t_old + x * r.h;
                rk.interpolate_into(t, &mut out).unwrap();
                let local = out[0] - (w * t).cos() - ((1.0 - x) * e0[0] + x * e0[1]);
                worst_local = worst_local.max(local.abs());
            }
            if r.stop_reached {
                break;
            }
        }
        // Quartic interpolant: O(h^5) local error, same order as the step's local error.
        assert!(
            worst_local < 10.0 * rtol,
            "rtol {rtol:e}: interpolation error {worst_local:e}"
        );
    }
}

#[test]
fn dense_output_is_exact_at_step_ends_and_continuous() {
    let mut rk = Dopri5::new(2, Options::with_tol(1e-6, 1e-9)).unwrap();
    let mut sys = VanDerPol { mu: 5.0 };
    rk.init(0.0, &[2.0, 0.0]).unwrap();
    let mut out = [0.0; 2];
    rk.interpolate_into(0.0, &mut out).unwrap();
    assert_eq!(out, [2.0, 0.0]);
    let mut prev_end = [2.0, 0.0];
    for _ in 0..50 {
        let r = rk.step(&mut sys).unwrap();
        rk.interpolate_into(r.t_old, &mut out).unwrap();
        assert_eq!(
            out, prev_end,
            "start of step equals the previous state bit for bit"
        );
        rk.interpolate_into(r.t_new, &mut out).unwrap();
        assert_eq!(out, rk.y());
        // The polynomial itself, just inside the end, is within round-off of y_new.
        let t_in = r.t_new - 1e-9 * r.h;
        rk.interpolate_into(t_in, &mut out).unwrap();
        for (a, b) in out.iter().zip(rk.y()) {
            assert!(
                (a - b).abs() < 1e-8 * (1.0 + b.abs()) + 1e-12 * r.h,
                "{a} vs {b}"
            );
        }
        prev_end.copy_from_slice(rk.y());
    }
}

#[test]
fn dense_output_refuses_times_outside_the_last_step() {
    let mut rk = Dopri5::new(1, Options::default()).unwrap();
    let mut out = [0.0];
    assert_eq!(
        rk.interpolate_into(0.0, &mut out),
        Err(OdeError::NotInitialised)
    );
    rk.init(0.0, &[1.0]).unwrap();
    assert!(matches!(
        rk.interpolate_into(0.1, &mut out),
        Err(OdeError::OutOfRange { .. })
    ));
    let r = rk.step(&mut Decay).unwrap();
    assert!(matches!(
        rk.interpolate_into(r.t_new * 1.5, &mut out),
        Err(OdeError::OutOfRange { .. })
    ));
    assert!(matches!(
        rk.interpolate_into(-1.0, &mut out),
        Err(OdeError::OutOfRange { .. })
    ));
    assert!(matches!(
        rk.interpolate_into(0.5 * r.t_new, &mut [0.0, 0.0]),
        Err(OdeError::InvalidOption { field: "out", .. })
    ));
    assert_eq!(rk.last_step(), Some((0.0, r.t_new)));
    assert!(rk.dense_available());
}
