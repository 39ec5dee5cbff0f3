//! Error paths (`src/error.rs`, `src/options.rs`): each carries the time reached.

mod common;

use std::ops::ControlFlow;

use common::*;
use sailcore_ode::{Atol, Dopri5, OdeError, OdeSystem, Options, RhsError, Stepper};

/// `y' = -y` whose right-hand side fails (a "singular mass matrix") after `t_fail`.
struct FailsAfter(f64);
impl OdeSystem for FailsAfter {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), RhsError> {
        if t > self.0 {
            return Err(RhsError::new("singular mass matrix"));
        }
        dy[0] = -y[0];
        Ok(())
    }
}

#[test]
fn rhs_failure_carries_the_time_reached_and_keeps_outputs() {
    let mut rk = Dopri5::new(1, Options::with_tol(1e-6, 1e-9)).unwrap();
    rk.init(0.0, &[1.0]).unwrap();
    let t_eval: Vec<f64> = (0..=10).map(|i| i as f64 * 0.1).collect();
    let mut kept = Vec::new();
    let e = rk
        .integrate(&mut FailsAfter(0.55), 1.0, &t_eval, |_, t, y| {
            kept.push((t, y[0]));
            ControlFlow::Continue(())
        })
        .unwrap_err();
    match &e.source {
        OdeError::RhsFailure { t, t_eval, message } => {
            assert_eq!(*t, e.t);
            assert!(*t <= 0.55 && *t_eval > 0.55, "{t} {t_eval}");
            assert_eq!(message, "singular mass matrix");
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(rk.t(), e.t);
    assert!(
        (rk.y()[0] - (-e.t).exp()).abs() < 1e-6,
        "t {} y {} exact {}",
        e.t,
        rk.y()[0],
        (-e.t).exp()
    );
    assert_eq!(e.n_output, kept.len());
    assert_eq!(kept.len(), t_eval.iter().filter(|t| **t <= e.t).count());
    assert!(kept.len() >= 5);
    for (t, y) in kept {
        assert!((y - (-t).exp()).abs() < 1e-6);
    }
    assert!(e.to_string().contains("singular mass matrix"));
    assert!(e.stats.nfev > 0);
}

/// `y' = sqrt(t_nan - t)`: NaN beyond `t_nan`.
struct NanAfter(f64);
impl OdeSystem for NanAfter {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, t: f64, _y: &[f64], dy: &mut [f64]) -> Result<(), RhsError> {
        dy[0] = (self.0 - t).sqrt();
        Ok(())
    }
}

#[test]
fn non_finite_state_carries_the_time_reached() {
    let mut rk = Dopri5::new(1, Options::with_tol(1e-6, 1e-9)).unwrap();
    rk.init(0.0, &[0.0]).unwrap();
    let e = rk
        .integrate(&mut NanAfter(0.5), 1.0, &[], |_, _, _| {
            ControlFlow::Continue(())
        })
        .unwrap_err();
    assert!(
        matches!(e.source, OdeError::NonFiniteState { t } if t == e.t),
        "{e}"
    );
    assert!(e.t <= 0.5 && e.t > 0.4, "{}", e.t);
    assert_eq!(rk.t(), e.t);

    // A non-finite derivative at the start.
    rk.init(1.0, &[0.0]).unwrap();
    let e = rk.step(&mut NanAfter(0.5)).unwrap_err();
    assert_eq!(e, OdeError::NonFiniteState { t: 1.0 });
    // A non-finite initial state.
    assert_eq!(
        rk.init(0.0, &[f64::NAN]),
        Err(OdeError::NonFiniteState { t: 0.0 })
    );
}

#[test]
fn time_running_off_to_infinity_is_an_error_not_a_hang() {
    // y' = 1 has zero error estimate: steps grow tenfold until t overflows.
    let mut rk = Dopri5::new(1, Options::default()).unwrap();
    let mut sys = sailcore_ode::FnSystem::new(1, |_t, _y: &[f64], d: &mut [f64]| d[0] = 1.0);
    rk.init(0.0, &[0.0]).unwrap();
    let e = (0..1000)
        .find_map(|_| rk.step(&mut sys).err())
        .expect("an error within 1000 steps");
    assert!(matches!(e, OdeError::NonFiniteState { .. }), "{e}");
}

/// `y' = y²`, `y(0) = 1`: blows up at `t = 1`.
struct BlowUp;
impl OdeSystem for BlowUp {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), RhsError> {
        dy[0] = y[0] * y[0];
        Ok(())
    }
}

#[test]
fn step_size_underflow_at_a_singularity() {
    let mut rk = Dopri5::new(1, Options::with_tol(1e-6, 1e-9)).unwrap();
    rk.init(0.0, &[1.0]).unwrap();
    let e = rk
        .integrate(&mut BlowUp, 2.0, &[], |_, _, _| ControlFlow::Continue(()))
        .unwrap_err();
    match e.source {
        OdeError::StepSizeTooSmall { t, h } => {
            assert_eq!(t, e.t);
            assert!(
                h < 10.0 * f64::EPSILON * t.abs().max(1e-300) * 1.01,
                "h {h:e}"
            );
            assert!((t - 1.0).abs() < 1e-3, "t = {t}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn invalid_options_name_the_field() {
    let field = |opts: Options, n: usize| match Dopri5::new(n, opts) {
        Err(OdeError::InvalidOption { field, .. }) => field,
        other => panic!("{other:?}"),
    };
    let d = Options::default;
    assert_eq!(field(Options { rtol: 0.0, ..d() }, 1), "rtol");
    assert_eq!(
        field(
            Options {
                rtol: f64::NAN,
                ..d()
            },
            1
        ),
        "rtol"
    );
    assert_eq!(
        field(
            Options {
                atol: Atol::Scalar(-1.0),
                ..d()
            },
            1
        ),
        "atol"
    );
    assert_eq!(
        field(
            Options {
                atol: Atol::PerComponent(vec![1e-6]),
                ..d()
            },
            2
        ),
        "atol"
    );
    assert_eq!(
        field(
            Options {
                max_step: 0.0,
                ..d()
            },
            1
        ),
        "max_step"
    );
    assert_eq!(field(Options { first_step_limit: 0.0, ..d() }, 1), "first_step_limit");
    assert_eq!(field(Options { first_step_limit: f64::NAN, ..d() }, 1), "first_step_limit");
    assert_eq!(
        field(
            Options {
                first_step: Some(-1.0),
                ..d()
            },
            1
        ),
        "first_step"
    );
    assert_eq!(
        field(
            Options {
                max_num_steps: 0,
                ..d()
            },
            1
        ),
        "max_num_steps"
    );
    assert_eq!(field(d(), 0), "n");
    match Dopri5::new(1, Options { rtol: -1.0, ..d() }) {
        Err(e) => assert_eq!(
            e.to_string(),
            "invalid `rtol`: expected a finite value > 0, got -1"
        ),
        Ok(_) => panic!(),
    }
    // Per-component atol of the right length is accepted; tiny rtol raised as scipy.
    assert!(Dopri5::new(
        2,
        Options {
            atol: vec![1e-6, 1e-3].into(),
            rtol: 1e-20,
            ..d()
        }
    )
    .is_ok());

    let mut rk = Dopri5::new(2, d()).unwrap();
    assert_eq!(
        rk.step(&mut Harmonic { omega: 1.0 }),
        Err(OdeError::NotInitialised)
    );
    assert!(matches!(
        rk.init(0.0, &[1.0]),
        Err(OdeError::InvalidOption { field: "y0", .. })
    ));
    rk.init(1.0, &[1.0, 0.0]).unwrap();
    assert!(matches!(
        rk.set_stop_time(1.0),
        Err(OdeError::InvalidOption {
            field: "t_stop",
            ..
        })
    ));
    assert!(matches!(
        rk.step(&mut Decay),
        Err(OdeError::InvalidOption {
            field: "sys.dim()",
            ..
        })
    ));
}

#[test]
fn per_component_atol_is_used() {
    // Component 1 has a huge atol: its error is ignored, so fewer steps than uniform atol.
    let run = |atol: Atol| {
        let mut rk = Dopri5::new(
            2,
            Options {
                rtol: 1e-12,
                atol,
                ..Options::default()
            },
        )
        .unwrap();
        rk.init(0.0, &[1.0, 0.0]).unwrap();
        rk.integrate(&mut Harmonic { omega: 1.0 }, 5.0, &[], |_, _, _| {
            ControlFlow::Continue(())
        })
        .unwrap()
        .stats
    };
    let tight = run(Atol::Scalar(1e-12));
    let loose = run(Atol::PerComponent(vec![1e-12, 1e3]));
    assert!(loose.nsteps < tight.nsteps, "{loose:?} vs {tight:?}");
}

/// `y' = -y`, failing on its `fail_at`-th call only.
struct FailsOnce {
    calls: usize,
    fail_at: usize,
}
impl OdeSystem for FailsOnce {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), RhsError> {
        self.calls += 1;
        if self.calls == self.fail_at {
            return Err(RhsError::new("transient"));
        }
        dy[0] = -y[0];
        Ok(())
    }
}

#[test]
fn a_step_can_be_retried_after_an_rhs_failure() {
    // Fail in the first-step selection (call 2) and inside a later step (call 40): the
    // retry starts from the held state and derivative and gives the undisturbed result.
    for fail_at in [2, 40] {
        let mut rk = Dopri5::new(1, Options::with_tol(1e-8, 1e-10)).unwrap();
        rk.init(0.0, &[1.0]).unwrap();
        rk.set_stop_time(1.0).unwrap();
        let mut sys = FailsOnce { calls: 0, fail_at };
        let mut failures = 0;
        loop {
            match rk.step(&mut sys) {
                Ok(r) if r.stop_reached => break,
                Ok(_) => {}
                Err(OdeError::RhsFailure { t, .. }) => {
                    assert_eq!(t, rk.t());
                    failures += 1;
                }
                Err(e) => panic!("{e}"),
            }
        }
        assert_eq!(failures, 1);
        assert!(
            (rk.y()[0] - (-1.0f64).exp()).abs() < 1e-8,
            "fail_at {fail_at}: {}",
            rk.y()[0]
        );
    }
}

/// `y' = -y`, always fine.
struct Decay;
impl OdeSystem for Decay {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), RhsError> {
        dy[0] = -y[0];
        Ok(())
    }
}

#[test]
fn step_size_underflow_fires_near_t_zero() {
    // max_step far below ε of the span: scipy's 10 ulp(0) ~ 5e-323 would let this run
    // for 1e300 steps; with the absolute floor ε |t_end − t0| the first step is raised to
    // the floor (scipy's clipping order) and the second, clipped to max_step, fails.
    let opts = Options { max_step: 1e-300, ..Options::with_tol(1e-6, 1e-9) };
    let mut rk = Dopri5::new(1, opts).unwrap();
    rk.init(0.0, &[1.0]).unwrap();
    let e = rk.integrate(&mut Decay, 1.0, &[], |_, _, _| ControlFlow::Continue(())).unwrap_err();
    assert!(matches!(e.source, OdeError::StepSizeTooSmall { t, h } if t <= 1e-15 && h == 1e-300), "{:?}", e.source);
    assert!(e.t <= 1e-15);
    assert!(e.stats.nsteps <= 1);
    // The message prints its numbers compactly.
    let m = e.source.to_string();
    assert!(m.contains("1e-300") && m.len() < 100, "{m}");
    // The stepping API with a stop time has the same floor; without one, scipy's rule.
    rk.init(0.0, &[1.0]).unwrap();
    rk.set_stop_time(1.0).unwrap();
    let r = rk.step(&mut Decay).and_then(|_| rk.step(&mut Decay));
    assert!(matches!(r, Err(OdeError::StepSizeTooSmall { .. })), "{r:?}");
    rk.init(0.0, &[1.0]).unwrap();
    assert!(rk.step(&mut Decay).is_ok());
}

#[test]
fn huge_values_print_compactly_in_messages() {
    let e = Dopri5::new(1, Options { max_step: -1e300, ..Options::default() }).unwrap_err();
    assert_eq!(e.to_string(), "invalid `max_step`: expected > 0, got -1e300");
    let e = OdeError::TooManySteps { t: 1e300, max_num_steps: 10 };
    assert_eq!(e.to_string(), "too many steps: 10 steps taken, t = 1e300 reached");
    let e = OdeError::RhsFailure { t: 0.266, t_eval: 2.199, message: format!("bad value {}", 1e-300) };
    assert_eq!(e.to_string(), "right-hand side failed at t = 2.199 (time reached 0.266): bad value 1e-300");
}
