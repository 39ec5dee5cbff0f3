//! The `integrate` driver (`src/stepper.rs`).

mod common;

use std::ops::ControlFlow;

use common::*;
use sailcore_ode::{Dopri5, IntegrateStatus, OdeError, OdeSystem, Options, RhsError, Stepper};

#[test]
fn outputs_arrive_in_order_at_the_requested_times() {
    let mut rk = Dopri5::new(2, Options::with_tol(1e-9, 1e-12)).unwrap();
    rk.init(0.0, &[1.0, 0.0]).unwrap();
    let t_eval: Vec<f64> = (0..=100).map(|i| i as f64 * 0.1).collect();
    let mut got = Vec::new();
    let out = rk
        .integrate(&mut Harmonic { omega: 1.0 }, 10.0, &t_eval, |i, t, y| {
            got.push((i, t, y[0]));
            ControlFlow::Continue(())
        })
        .unwrap();
    assert_eq!(out.status, IntegrateStatus::Finished);
    assert_eq!(out.n_output, 101);
    assert_eq!(rk.t(), 10.0);
    assert_eq!(out.t, 10.0);
    for (k, &(i, t, x)) in got.iter().enumerate() {
        assert_eq!((i, t), (k, t_eval[k]));
        assert!((x - t.cos()).abs() < 1e-8, "t = {t}: {x}");
    }
    assert_eq!(got[0].2, 1.0);
    assert_eq!(got[100].2, rk.y()[0]);
}

#[test]
fn outputs_never_shorten_steps() {
    let run = |t_eval: &[f64]| {
        let mut rk = Dopri5::new(2, Options::with_tol(1e-6, 1e-9)).unwrap();
        rk.init(0.0, &[2.0, 0.0]).unwrap();
        let mut last = [0.0; 2];
        let out = rk
            .integrate(&mut VanDerPol { mu: 5.0 }, 20.0, t_eval, |_, _, y| {
                last.copy_from_slice(y);
                ControlFlow::Continue(())
            })
            .unwrap();
        (out.stats, rk.y().to_vec())
    };
    let dense: Vec<f64> = (0..=2000).map(|i| i as f64 * 0.01).collect();
    let (s_none, y_none) = run(&[]);
    let (s_dense, y_dense) = run(&dense);
    assert_eq!(s_none, s_dense);
    assert_eq!(y_none, y_dense);
    assert_eq!((s_none.nsteps, s_none.nfev), (312, 2102));
}

#[test]
fn callback_break_is_a_status() {
    let mut rk = Dopri5::new(1, Options::with_tol(1e-8, 1e-10)).unwrap();
    rk.init(0.0, &[1.0]).unwrap();
    let t_eval = [0.5, 1.0, 1.5, 2.0];
    let out = rk
        .integrate(&mut Decay, 2.0, &t_eval, |_, _, y| {
            if y[0] < 0.5 {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        })
        .unwrap();
    assert_eq!(out.status, IntegrateStatus::Stopped);
    assert_eq!(out.n_output, 2); // 0.5 (0.61) and 1.0 (0.37, breaks)
    assert!(rk.t() >= 1.0 && rk.t() < 2.0);
    assert_eq!(rk.stop_time(), None);
}

/// `y' = u`, `u` a held control.
struct Held(f64);
impl OdeSystem for Held {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, _t: f64, _y: &[f64], dy: &mut [f64]) -> Result<(), RhsError> {
        dy[0] = self.0;
        Ok(())
    }
}

#[test]
fn chained_calls_follow_control_updates() {
    // A bang-bang control updated every 0.1 s: y is piecewise linear, any RK method exact.
    let mut rk = Dopri5::new(1, Options::with_tol(1e-9, 1e-12)).unwrap();
    rk.init(0.0, &[0.0]).unwrap();
    let mut sys = Held(0.0);
    let mut exact = 0.0;
    for k in 0..20 {
        let u = if k % 2 == 0 { 1.0 } else { -0.5 };
        sys.0 = u;
        let t_next = (k + 1) as f64 * 0.1;
        exact += u * (t_next - rk.t());
        let mid = [0.5 * (rk.t() + t_next)];
        let mut y_mid = 0.0;
        rk.integrate(&mut sys, t_next, &mid, |_, _, y| {
            y_mid = y[0];
            ControlFlow::Continue(())
        })
        .unwrap();
        assert_eq!(rk.t(), t_next);
        assert!((rk.y()[0] - exact).abs() < 1e-13, "k = {k}");
        assert!(
            (y_mid - (exact - u * (t_next - mid[0]))).abs() < 1e-13,
            "k = {k}: {y_mid}"
        );
    }
}

#[test]
fn bad_output_times_name_the_field() {
    let mut rk = Dopri5::new(1, Options::default()).unwrap();
    let e = rk
        .integrate(&mut Decay, 1.0, &[], |_, _, _| ControlFlow::Continue(()))
        .unwrap_err();
    assert_eq!(e.source, OdeError::NotInitialised);
    rk.init(0.0, &[1.0]).unwrap();
    for (t_end, t_eval) in [
        (1.0, vec![0.5, 0.2]),
        (1.0, vec![1.5]),
        (1.0, vec![-0.1]),
        (1.0, vec![f64::NAN]),
    ] {
        let e = rk
            .integrate(&mut Decay, t_end, &t_eval, |_, _, _| {
                ControlFlow::Continue(())
            })
            .unwrap_err();
        assert!(
            matches!(
                e.source,
                OdeError::InvalidOption {
                    field: "t_eval",
                    ..
                }
            ),
            "{e}"
        );
    }
    let e = rk
        .integrate(&mut Decay, -1.0, &[], |_, _, _| ControlFlow::Continue(()))
        .unwrap_err();
    assert!(matches!(
        e.source,
        OdeError::InvalidOption { field: "t_end", .. }
    ));
    // t_end == t: nothing to do, outputs at t delivered.
    let mut n = 0;
    let out = rk.integrate(&mut Decay, 0.0, &[0.0], |_, _, _| {
        n += 1;
        ControlFlow::Continue(())
    });
    assert_eq!(out.unwrap().stats.nfev, 0);
    assert_eq!(n, 1);
}

#[test]
fn too_many_steps_keeps_the_partial_result() {
    let opts = Options {
        max_num_steps: 5,
        ..Options::with_tol(1e-6, 1e-9)
    };
    let mut rk = Dopri5::new(2, opts).unwrap();
    rk.init(0.0, &[2.0, 0.0]).unwrap();
    let t_eval: Vec<f64> = (0..=200).map(|i| i as f64 * 0.1).collect();
    let mut kept = Vec::new();
    let e = rk
        .integrate(&mut VanDerPol { mu: 5.0 }, 20.0, &t_eval, |_, t, y| {
            kept.push((t, y.to_vec()));
            ControlFlow::Continue(())
        })
        .unwrap_err();
    assert_eq!(
        e.source,
        OdeError::TooManySteps {
            t: e.t,
            max_num_steps: 5
        }
    );
    assert_eq!(e.t, rk.t());
    assert_eq!(e.stats.nsteps, 5);
    assert_eq!(e.n_output, kept.len());
    assert!(kept.iter().all(|(t, _)| *t <= e.t));
    assert_eq!(kept.len(), t_eval.iter().filter(|t| **t <= e.t).count());
    // The caller may go on from where it stopped.
    let out = rk.integrate(&mut VanDerPol { mu: 5.0 }, 0.5, &[], |_, _, _| {
        ControlFlow::Continue(())
    });
    assert!(
        out.is_ok()
            || matches!(out, Err(ref e) if matches!(e.source, OdeError::TooManySteps { .. }))
    );
}

#[test]
fn the_automatic_first_step_respects_first_step_limit() {
    let first = |limit: f64| {
        let opts = Options { first_step_limit: limit, ..Options::with_tol(1e-6, 1e-9) };
        let mut rk = Dopri5::new(2, opts).unwrap();
        rk.init(0.0, &[2.0, 0.0]).unwrap();
        rk.step(&mut VanDerPol { mu: 5.0 }).unwrap().h
    };
    let free = first(f64::INFINITY);
    assert!(free > 1e-4, "{free}");
    assert!(first(1e-4) <= 1e-4);
}
