//! The stepping API and accuracy of `Dopri5` (`src/solver.rs`).

mod common;

use common::*;
use sailcore_ode::{Dopri5, DormandPrince54, OdeSystem, Options, RhsError};

/// Error at `t_end` of `y' = -y` and of the harmonic oscillator, for decreasing tolerances.
#[test]
fn error_scales_with_tolerance() {
    let tols = [1e-4, 1e-6, 1e-8, 1e-10];
    let mut decay_err = Vec::new();
    let mut osc_err = Vec::new();
    for &rtol in &tols {
        let opts = Options::with_tol(rtol, rtol * 1e-3);
        let (_, _, y) =
            solve::<DormandPrince54, _>(&mut Decay, 0.0, &[1.0], 5.0, &[], opts.clone());
        decay_err.push((y[0] - (-5.0f64).exp()).abs() / (-5.0f64).exp());
        let w = 2.0;
        let (_, _, y) = solve::<DormandPrince54, _>(
            &mut Harmonic { omega: w },
            0.0,
            &[1.0, 0.0],
            10.0,
            &[],
            opts,
        );
        osc_err.push(harmonic_error(&y, w, 10.0));
    }
    for (errs, name) in [(&decay_err, "decay"), (&osc_err, "oscillator")] {
        for (i, (&e, &rtol)) in errs.iter().zip(&tols).enumerate() {
            // Global error within a modest multiple of the tolerance...
            assert!(e < 100.0 * rtol, "{name}: error {e:e} at rtol {rtol:e}");
            // ...and shrinking by at least 10 for every factor 100 in the tolerance.
            if i > 0 {
                assert!(errs[i - 1] / e > 10.0, "{name}: {:e} -> {e:e}", errs[i - 1]);
            }
        }
    }
}

/// Energy of an eccentric (e = 0.6) Kepler orbit over 10 periods.
#[test]
fn kepler_energy_is_conserved_to_tolerance() {
    let e = 0.6f64;
    // Periapsis at (1 - e, 0), speed sqrt((1 + e)/(1 - e)); a = 1, period 2π.
    let y0 = [1.0 - e, 0.0, 0.0, ((1.0 + e) / (1.0 - e)).sqrt()];
    let e0 = kepler_energy(&y0);
    assert!((e0 + 0.5).abs() < 1e-15);
    let t_end = 20.0 * std::f64::consts::PI;
    let mut drift = Vec::new();
    for rtol in [1e-6, 1e-9, 1e-12] {
        let (_, _, y) = solve::<DormandPrince54, _>(
            &mut Kepler,
            0.0,
            &y0,
            t_end,
            &[],
            Options::with_tol(rtol, rtol),
        );
        drift.push((kepler_energy(&y) - e0).abs());
        // Back at periapsis after whole periods.
        assert!(
            (y[0] - y0[0]).abs() < 1e4 * rtol,
            "x {} at rtol {rtol:e}",
            y[0]
        );
    }
    assert!(
        drift[0] < 1e-4 && drift[1] < 1e-7 && drift[2] < 1e-10,
        "{drift:?}"
    );
    assert!(drift[0] > drift[1] && drift[1] > drift[2], "{drift:?}");
}

/// `y' = u` with a control `u` held between control updates.
struct Held {
    u: f64,
    calls: usize,
}
impl OdeSystem for Held {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, _t: f64, _y: &[f64], dy: &mut [f64]) -> Result<(), RhsError> {
        self.calls += 1;
        dy[0] = self.u;
        Ok(())
    }
}

#[test]
fn stop_times_are_hit_exactly_and_never_crossed() {
    let mut rk = Dopri5::new(2, Options::with_tol(1e-6, 1e-9)).unwrap();
    let mut sys = Harmonic { omega: 3.0 };
    rk.init(0.0, &[1.0, 0.0]).unwrap();
    let stops = [0.1 * 3.0, 1.0 / 3.0, 0.7, 2.0f64.sqrt(), 10.0 / 3.0];
    for &ts in &stops {
        rk.set_stop_time(ts).unwrap();
        loop {
            let r = rk.step(&mut sys).unwrap();
            assert!(r.t_new <= ts, "crossed the stop time {ts}: {}", r.t_new);
            assert_eq!(r.h, r.t_new - r.t_old);
            if r.stop_reached {
                assert_eq!(r.t_new.to_bits(), ts.to_bits());
                assert_eq!(rk.t().to_bits(), ts.to_bits());
                assert_eq!(rk.stop_time(), None);
                break;
            }
        }
    }
    let t = rk.t();
    assert!((rk.y()[0] - (3.0 * t).cos()).abs() < 1e-5);
}

#[test]
fn rhs_may_jump_at_a_stop_time() {
    // u = 1 on [0, 1), u = -1 on [1, 2]: y(2) = 0, exactly representable by any RK step.
    let mut sys = Held { u: 1.0, calls: 0 };
    let mut rk = Dopri5::new(1, Options::with_tol(1e-8, 1e-10)).unwrap();
    rk.init(0.0, &[0.0]).unwrap();
    rk.set_stop_time(1.0).unwrap();
    while !rk.step(&mut sys).unwrap().stop_reached {}
    assert_eq!(rk.t(), 1.0);
    assert!((rk.y()[0] - 1.0).abs() < 1e-14);
    sys.u = -1.0;
    rk.set_stop_time(2.0).unwrap();
    let calls = sys.calls;
    let first = rk.step(&mut sys).unwrap();
    // A fresh start: the derivative at t = 1 is re-evaluated (1 + 6 evaluations).
    assert_eq!(first.nfev, 7);
    assert_eq!(sys.calls - calls, 7);
    let mut reached = first.stop_reached;
    while !reached {
        reached = rk.step(&mut sys).unwrap().stop_reached;
    }
    assert_eq!(rk.t(), 2.0);
    assert!(rk.y()[0].abs() < 1e-13, "{}", rk.y()[0]);
    // Without a stop time, steps reuse the FSAL stage: 6 evaluations each.
    let r = rk.step(&mut sys).unwrap();
    assert_eq!(r.nfev, 7);
    let r = rk.step(&mut sys).unwrap();
    assert_eq!(r.nfev, 6 * (1 + r.n_rejected));
}

#[test]
fn step_reports_add_up_to_the_counters() {
    let mut rk = Dopri5::new(2, Options::with_tol(1e-6, 1e-9)).unwrap();
    let mut sys = VanDerPol { mu: 5.0 };
    rk.init(0.0, &[2.0, 0.0]).unwrap();
    rk.set_stop_time(20.0).unwrap();
    let (mut nfev, mut nrej, mut nsteps) = (0, 0, 0);
    loop {
        let r = rk.step(&mut sys).unwrap();
        assert!(r.error_norm < 1.0 && r.h > 0.0);
        nfev += r.nfev;
        nrej += r.n_rejected;
        nsteps += 1;
        if r.stop_reached {
            break;
        }
    }
    let s = rk.stats();
    assert_eq!((s.nfev, s.nrejected, s.nsteps), (nfev, nrej, nsteps));
    // Same as the scipy figures (tests/scipy_counts.rs).
    assert_eq!((s.nsteps, s.nrejected, s.nfev), (312, 38, 2102));
}

#[test]
fn max_step_and_first_step_are_honoured() {
    let opts = Options {
        max_step: 0.01,
        first_step: Some(1e-3),
        ..Options::with_tol(1e-3, 1e-6)
    };
    let mut rk = Dopri5::new(1, opts).unwrap();
    rk.init(0.0, &[1.0]).unwrap();
    let r = rk.step(&mut Decay).unwrap();
    assert_eq!(r.h, 1e-3);
    for _ in 0..20 {
        let r = rk.step(&mut Decay).unwrap();
        // h = (t + h_abs) - t, as scipy: within round-off of max_step.
        assert!(r.h <= 0.01 * (1.0 + 1e-12), "{}", r.h);
    }
    // Growth is at most MAX_FACTOR = 10 per step: 1e-3 -> at most 1e-2.
    assert!(rk.t() > 0.1);
}

#[test]
fn init_restarts_counters_and_state() {
    let mut rk = Dopri5::new(1, Options::default()).unwrap();
    rk.init(0.0, &[1.0]).unwrap();
    rk.step(&mut Decay).unwrap();
    rk.init(5.0, &[2.0]).unwrap();
    assert_eq!(rk.stats().nfev, 0);
    assert_eq!((rk.t(), rk.y()[0]), (5.0, 2.0));
    assert_eq!(rk.next_step_size(), None);
    let r = rk.step(&mut Decay).unwrap();
    assert_eq!(r.t_old, 5.0);
    assert_eq!(r.nfev, 2 + 6 * (1 + r.n_rejected));
}

#[test]
fn a_sliver_step_to_a_stop_time_does_not_shrink_the_next_step() {
    let mut rk = Dopri5::new(2, Options::with_tol(1e-6, 1e-9)).unwrap();
    let mut sys = Harmonic { omega: 1.0 };
    rk.init(0.0, &[1.0, 0.0]).unwrap();
    for _ in 0..5 {
        rk.step(&mut sys).unwrap();
    }
    let h_natural = rk.next_step_size().unwrap();
    let sliver = rk.t() + 1e-9 * h_natural;
    rk.set_stop_time(sliver).unwrap();
    let r = rk.step(&mut sys).unwrap();
    assert!(r.stop_reached && r.t_new == sliver);
    assert!(
        rk.next_step_size().unwrap() >= h_natural,
        "{:?} < {h_natural}",
        rk.next_step_size()
    );
    let r = rk.step(&mut sys).unwrap();
    assert!(r.h > 0.5 * h_natural, "{} vs {h_natural}", r.h);
}
