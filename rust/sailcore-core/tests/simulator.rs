//! Closed-form limits and conservation over long runs.

use std::sync::Arc;

use nalgebra::Vector3;
use sailcore_core::examples::{cantilever_exact_mode, rigid_axisymmetric, skewed_cross};
use sailcore_core::{Controls, CoreError, Formulation, Model, PrescribedMotion, RunOptions, Simulator, State};

fn free_spinning_state(sim: &Simulator) -> State {
    let n = sim.model().n_modes();
    let lay = sim.model().layout();
    let mut st = sim.state().clone();
    st.y[lay.omega()].copy_from_slice(&[0.01, -0.02, 0.05]);
    st.y[lay.velocity()].copy_from_slice(&[0.1, 0.0, -0.05]);
    for k in 0..n {
        st.y[lay.q()][k] = 0.2 / (1.0 + k as f64);
        st.y[lay.qdot()][k] = 0.01 * (k as f64 + 1.0);
    }
    st
}

fn drift(formulation: Formulation, rtol: f64, t_end: f64) -> (f64, f64, f64, usize) {
    let body = Arc::new(skewed_cross(4, 6, 20.0));
    let model = Arc::new(Model::new(body, formulation, &[], None).unwrap());
    let mut sim = Simulator::new(model);
    let st = free_spinning_state(&sim);
    sim.set_state(st).unwrap();
    let t_eval: Vec<f64> = (0..=100).map(|i| t_end * i as f64 / 100.0).collect();
    let out = sim.run(t_end, &RunOptions { rtol, atol: rtol * 1e-2, ..Default::default() }, Some(&t_eval)).unwrap();
    assert!(out.error.is_none());
    let tr = out.trajectory;
    let rel = |v: &[f64]| {
        let v0 = v[0];
        v.iter().map(|x| ((x - v0) / v0).abs()).fold(0.0, f64::max)
    };
    let norm3 = |v: &[f64]| -> Vec<f64> { v.chunks(3).map(|c| (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt()).collect() };
    let comp_drift = |v: &[f64]| {
        let n0 = norm3(&v[0..3])[0];
        v.chunks(3).map(|c| ((c[0] - v[0]).powi(2) + (c[1] - v[1]).powi(2) + (c[2] - v[2]).powi(2)).sqrt() / n0).fold(0.0, f64::max)
    };
    (rel(&tr.energy), comp_drift(&tr.linear_momentum), comp_drift(&tr.angular_momentum), tr.nsteps)
}

#[test]
fn conventional_free_body_conserves_energy_and_momenta_over_1000_s() {
    let (e, p, h, steps) = drift(Formulation::Conventional, 1e-10, 1000.0);
    println!("conventional: energy {e:e}, momentum {p:e}, angular momentum {h:e}, {steps} steps");
    assert!(e < 1e-9 && p < 1e-9 && h < 1e-9, "drift {e:e} {p:e} {h:e}");
}

#[test]
fn foreshortening_free_body_conserves_energy_and_momenta_over_1000_s() {
    // The truncated model is the Lagrangian of the truncated kinetic energy, so it conserves
    // its own energy and momenta to integrator accuracy (docs/formulation.md §5).
    let (e, p, h, steps) = drift(Formulation::Foreshortening, 1e-10, 1000.0);
    println!("foreshortening: energy {e:e}, momentum {p:e}, angular momentum {h:e}, {steps} steps");
    assert!(e < 1e-9 && p < 1e-9 && h < 1e-9, "drift {e:e} {p:e} {h:e}");
    // And the drift shrinks with the tolerance (it is the integrator's, not the model's).
    let (e_loose, ..) = drift(Formulation::Foreshortening, 1e-7, 1000.0);
    assert!(e_loose > 10.0 * e, "{e_loose:e} vs {e:e}");
}

#[test]
fn rigid_body_under_a_constant_force_moves_as_f_t2_over_2m() {
    let body = Arc::new(rigid_axisymmetric(100.0, 20.0, 30.0));
    let model = Arc::new(Model::new(body, Formulation::Conventional, &[], None).unwrap());
    let mut sim = Simulator::new(model);
    sim.set_controls(Controls { force: Vector3::new(0.0, 0.0, 0.5), ..Default::default() }).unwrap();
    let out = sim.run(100.0, &RunOptions { rtol: 1e-10, atol: 1e-12, ..Default::default() }, Some(&[50.0, 100.0])).unwrap();
    let tr = out.trajectory;
    let lay = sim.model().layout();
    for (i, &t) in tr.t.iter().enumerate() {
        let z = tr.y[i * lay.dim() + lay.position().start + 2];
        let exact = 0.5 * 0.5 / 100.0 * t * t;
        assert!((z - exact).abs() < 1e-9 * exact, "z({t}) = {z} vs {exact}");
    }
}

#[test]
fn torque_free_axisymmetric_body_precesses_as_the_closed_form() {
    let (it, ia) = (20.0, 30.0);
    let body = Arc::new(rigid_axisymmetric(100.0, it, ia));
    let model = Arc::new(Model::new(body, Formulation::Conventional, &[], None).unwrap());
    let lay = model.layout();
    let mut sim = Simulator::new(model);
    let mut st = sim.state().clone();
    let (w0, w3) = (0.03, 0.2);
    st.y[lay.omega()].copy_from_slice(&[w0, 0.0, w3]);
    sim.set_state(st).unwrap();
    let t_eval: Vec<f64> = (0..=50).map(|i| 10.0 * i as f64).collect();
    let tr = sim.run(500.0, &RunOptions { rtol: 1e-11, atol: 1e-13, ..Default::default() }, Some(&t_eval)).unwrap().trajectory;
    let lam = (ia - it) / it * w3; // body-frame precession rate: ω̇1 = −λω2, ω̇2 = λω1
    for (i, &t) in tr.t.iter().enumerate() {
        let w = &tr.y[i * lay.dim()..][lay.omega()];
        let (ex, ey) = (w0 * (lam * t).cos(), w0 * (lam * t).sin());
        assert!((w[0] - ex).abs() < 1e-9 && (w[1] - ey).abs() < 1e-9 && (w[2] - w3).abs() < 1e-12, "t = {t}: {w:?} vs ({ex}, {ey}, {w3})");
    }
}

#[derive(Debug)]
struct Spin {
    rate: f64,
    ramp: f64,
}

impl Spin {
    /// Kane's spin-up: Ω(t) = Ω_s/T (t − T/(2π) sin(2πt/T)) for t < T, then Ω_s; and Ω̇.
    fn rate_and_derivative(&self, t: f64) -> (f64, f64) {
        if t < self.ramp {
            let a = 2.0 * std::f64::consts::PI / self.ramp;
            (self.rate / self.ramp * (t - (a * t).sin() / a), self.rate / self.ramp * (1.0 - (a * t).cos()))
        } else {
            (self.rate, 0.0)
        }
    }
}

impl PrescribedMotion for Spin {
    fn omega(&self, t: f64) -> Result<Vector3<f64>, CoreError> {
        Ok(Vector3::new(0.0, 0.0, self.rate_and_derivative(t).0))
    }
    fn omega_dot(&self, t: f64) -> Option<Result<Vector3<f64>, CoreError>> {
        Some(Ok(Vector3::new(0.0, 0.0, self.rate_and_derivative(t).1)))
    }
}

#[test]
fn single_mode_with_the_frame_at_rest_is_a_harmonic_oscillator() {
    let omega = 0.7;
    let body = Arc::new(cantilever_exact_mode(31, 10.0, omega, 2));
    for formulation in [Formulation::Conventional, Formulation::Foreshortening] {
        let prescribed: Arc<dyn PrescribedMotion> = Arc::new(Spin { rate: 0.0, ramp: 1.0 });
        let model = Arc::new(Model::new(body.clone(), formulation, &[], None).unwrap());
        let lay = model.layout();
        let mut sim = Simulator::with_prescribed(model, prescribed).unwrap();
        let mut st = sim.state().clone();
        st.y[lay.q().start] = 0.3;
        sim.set_state(st).unwrap();
        let t_eval: Vec<f64> = (0..=40).map(|i| 2.5 * i as f64).collect();
        let tr = sim.run(100.0, &RunOptions { rtol: 1e-10, atol: 1e-12, ..Default::default() }, Some(&t_eval)).unwrap().trajectory;
        for (i, &t) in tr.t.iter().enumerate() {
            let q = tr.y[i * lay.dim() + lay.q().start];
            assert!((q - 0.3 * (omega * t).cos()).abs() < 1e-8, "{formulation:?} q({t}) = {q}");
        }
    }
}

#[test]
fn a_damped_single_mode_decays_as_the_closed_form() {
    // q̈ + 2ζΩ q̇ + Ω² q = 0, q(0) = q0, q̇(0) = 0:
    // q = q0 e^{−ζΩt} (cos Ω_d t + ζ/√(1−ζ²) sin Ω_d t), Ω_d = Ω √(1 − ζ²).
    let (omega, zeta, q0) = (0.7, 0.03, 0.3);
    let body = Arc::new(cantilever_exact_mode(31, 10.0, omega, 2));
    for formulation in [Formulation::Conventional, Formulation::Foreshortening] {
        let prescribed: Arc<dyn PrescribedMotion> = Arc::new(Spin { rate: 0.0, ramp: 1.0 });
        let model = Arc::new(Model::new(body.clone(), formulation, &[], None).unwrap().with_damping(&[zeta]).unwrap());
        assert_eq!(model.damping(), Some(&[zeta][..]));
        let lay = model.layout();
        let mut sim = Simulator::with_prescribed(model, prescribed).unwrap();
        let mut st = sim.state().clone();
        st.y[lay.q().start] = q0;
        sim.set_state(st).unwrap();
        let t_eval: Vec<f64> = (0..=40).map(|i| 2.5 * i as f64).collect();
        let tr = sim.run(100.0, &RunOptions { rtol: 1e-10, atol: 1e-12, ..Default::default() }, Some(&t_eval)).unwrap().trajectory;
        let wd = omega * (1.0 - zeta * zeta).sqrt();
        for (i, &t) in tr.t.iter().enumerate() {
            let q = tr.y[i * lay.dim() + lay.q().start];
            let exact = q0 * (-zeta * omega * t).exp() * ((wd * t).cos() + zeta / (1.0 - zeta * zeta).sqrt() * (wd * t).sin());
            assert!((q - exact).abs() < 1e-8, "{formulation:?} q({t}) = {q}, closed form {exact}");
        }
        // At t = 100 s the amplitude fell by e^{−ζΩt} = e^{−2.1}: the damping acts.
        assert!(tr.y[40 * lay.dim() + lay.q().start].abs() < 0.2 * q0);
    }
    // Bad ratios are named; zeros are the undamped model.
    let model = || Model::new(body.clone(), Formulation::Foreshortening, &[], None).unwrap();
    assert!(matches!(model().with_damping(&[-0.1]), Err(CoreError::InvalidInput { field, .. }) if field == "damping"));
    assert!(matches!(model().with_damping(&[0.1, 0.2]), Err(CoreError::InvalidInput { field, .. }) if field == "damping"));
    assert!(model().with_damping(&[0.0]).unwrap().damping().is_none());
}

#[test]
fn spin_up_diverges_without_foreshortening_and_stiffens_with_it() {
    // Beam along x bending along y, spun about z (normal to the bending plane) to twice its
    // first frequency: the conventional model loses stiffness, Ω² − ω² < 0, and diverges;
    // the foreshortening model gains ω² D_xx and, after the ramp, oscillates freely at
    // sqrt(Ω² + (κ − 1) ω²) with Southwell's coefficient κ = 1.19301 of the uniform
    // cantilever's first mode (in-plane bending: the centrifugal softening −ω² remains).
    let omega = 1.0;
    let rate = 2.0 * omega;
    let body = Arc::new(cantilever_exact_mode(61, 10.0, omega, 1));
    let t_eval: Vec<f64> = (0..=1200).map(|i| 0.05 * i as f64).collect();
    let mut peaks = Vec::new();
    let mut q_fs = Vec::new();
    for formulation in [Formulation::Conventional, Formulation::Foreshortening] {
        let prescribed: Arc<dyn PrescribedMotion> = Arc::new(Spin { rate, ramp: 15.0 });
        let model = Arc::new(Model::new(body.clone(), formulation, &[], None).unwrap());
        let lay = model.layout();
        let mut sim = Simulator::with_prescribed(model, prescribed).unwrap();
        let out = sim.run(60.0, &RunOptions { rtol: 1e-10, atol: 1e-13, ..Default::default() }, Some(&t_eval)).unwrap();
        assert!(out.error.is_none());
        let tr = out.trajectory;
        let tip = &tr.probes; // probes in name order: hub, tip
        peaks.push(tip.chunks(6).map(|c| c[4].abs()).fold(0.0, f64::max));
        q_fs = tr.y.chunks(lay.dim()).map(|y| y[lay.q().start]).collect();
    }
    println!("tip deflection peaks: conventional {:e} m, foreshortening {:e} m", peaks[0], peaks[1]);
    assert!(peaks[0] > 1e6 * peaks[1], "{peaks:?}");
    assert!(peaks[1] < 0.5 * 10.0, "bounded: {peaks:?}");
    // Zero crossings of q after the ramp give the stiffened frequency.
    let mut crossings = Vec::new();
    for i in 1..t_eval.len() {
        if t_eval[i] > 16.0 && q_fs[i - 1] * q_fs[i] < 0.0 {
            crossings.push(t_eval[i - 1] + 0.05 * q_fs[i - 1] / (q_fs[i - 1] - q_fs[i]));
        }
    }
    let half_period = (crossings.last().unwrap() - crossings[0]) / (crossings.len() - 1) as f64;
    let measured = std::f64::consts::PI / half_period;
    let expected = (omega * omega + (1.19301 - 1.0) * rate * rate).sqrt();
    println!("stiffened frequency {measured} rad/s, Southwell {expected} rad/s");
    assert!((measured / expected - 1.0).abs() < 3e-3, "{measured} vs {expected}");
}

#[test]
fn fixed_steps_converge_at_fifth_order_and_land_on_time() {
    let body = Arc::new(skewed_cross(3, 6, 20.0));
    let model = Arc::new(Model::new(body, Formulation::Foreshortening, &[], None).unwrap());
    let mut reference = Simulator::new(model.clone());
    let st = free_spinning_state(&reference);
    reference.set_state(st.clone()).unwrap();
    reference.run(20.0, &RunOptions { rtol: 1e-12, atol: 1e-14, ..Default::default() }, Some(&[20.0])).unwrap();
    let mut errs = Vec::new();
    for steps in [10usize, 20] {
        let mut sim = Simulator::new(model.clone());
        sim.set_state(st.clone()).unwrap();
        for _ in 0..steps {
            sim.step(20.0 / steps as f64, 1).unwrap();
        }
        assert!((sim.state().t - 20.0).abs() < 1e-12);
        let e = sim.state().y.iter().zip(&reference.state().y).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        errs.push(e);
    }
    let ratio = errs[0] / errs[1];
    assert!(ratio > 20.0 && ratio < 50.0, "fifth order: error ratio {ratio} ({errs:?})");
}

#[test]
fn a_failed_run_keeps_the_samples_and_the_time_reached() {
    let body = Arc::new(skewed_cross(3, 6, 20.0));
    let model = Arc::new(Model::new(body, Formulation::Conventional, &[], None).unwrap());
    let mut sim = Simulator::new(model);
    let st = free_spinning_state(&sim);
    sim.set_state(st).unwrap();
    let out = sim.run(100.0, &RunOptions { max_steps: 5, ..Default::default() }, None).unwrap();
    let err = out.error.expect("too many steps");
    match err {
        CoreError::Integration { t, .. } => {
            assert!(t > 0.0 && t < 100.0);
            assert_eq!(sim.state().t, t);
            assert_eq!(*out.trajectory.t.last().unwrap(), t);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn far_from_the_origin_the_displacement_is_integrated_to_full_precision() {
    // At 1.5e11 m one ulp of R_O is 3e-5 m and rtol·|R_O| is 1.5e5 m: the simulator must
    // integrate R_O − R_O(t0).  The same run at the origin and at 1 AU gives the same
    // displacement to round-off of the output only.
    let body = Arc::new(rigid_axisymmetric(100.0, 20.0, 30.0));
    let model = Arc::new(Model::new(body, Formulation::Conventional, &[], None).unwrap());
    let lay = model.layout();
    let mut disp = Vec::new();
    for z0 in [0.0, 1.5254e11] {
        let mut sim = Simulator::new(model.clone());
        let mut st = sim.state().clone();
        st.y[lay.position()][2] = z0;
        st.y[lay.omega()].copy_from_slice(&[0.001, 0.002, 0.03]);
        sim.set_state(st).unwrap();
        sim.set_controls(Controls { force: Vector3::new(0.01, 0.0, 0.5), ..Default::default() }).unwrap();
        let opts = RunOptions { rtol: 1e-8, atol: 1e-10, max_step: 0.02, ..Default::default() };
        let tr = sim.run(100.0, &opts, Some(&[100.0])).unwrap().trajectory;
        let (r, r_end) = (Vector3::from_column_slice(&tr.y[lay.position()]), Vector3::from_column_slice(&sim.state().y[lay.position()]));
        disp.push((r.x, r.y, r.z - z0, r_end.z - z0));
    }
    let (a, b) = (disp[0], disp[1]);
    assert!((a.0 - b.0).abs() < 1e-9 && (a.1 - b.1).abs() < 1e-9, "{a:?} {b:?}");
    // With the displacement integrated, only the output's own rounding remains: at most
    // half an ulp of 1.5e11 m (1.5e-5 m).  Integrating R_O itself accumulated 5e-5 m here
    // over 5000 steps, and grows with the number of steps.
    assert!((a.2 - b.2).abs() < 2e-5 && (a.3 - b.3).abs() < 2e-5, "z displacement {} vs {}", a.2, b.2);
}

#[test]
fn one_model_serves_a_free_and_a_prescribed_simulator() {
    // The prescribed motion belongs to the simulator: the shared model stays free for others.
    let body = Arc::new(cantilever_exact_mode(21, 10.0, 0.7, 2));
    let model = Arc::new(Model::new(body, Formulation::Foreshortening, &[], None).unwrap());
    let lay = model.layout();
    let spin: Arc<dyn PrescribedMotion> = Arc::new(Spin { rate: 0.5, ramp: 5.0 });
    let mut driven = Simulator::with_prescribed(model.clone(), spin.clone()).unwrap();
    assert!(Arc::ptr_eq(driven.prescribed().unwrap(), &spin));
    let mut free = Simulator::new(model.clone());
    assert!(free.prescribed().is_none());
    let start = {
        let mut st = free.state().clone();
        st.y[lay.q().start] = 0.2;
        st.y[lay.omega()].copy_from_slice(&[0.0, 0.0, 0.1]);
        st
    };
    free.set_state(start.clone()).unwrap();
    driven.set_state(start.clone()).unwrap();
    // set_state takes ω from the prescribed motion (zero at t = 0).
    assert_eq!(driven.state().y[lay.omega()], [0.0; 3]);
    let opts = RunOptions { rtol: 1e-10, atol: 1e-12, ..Default::default() };
    let out = driven.run(10.0, &opts, Some(&[5.0, 10.0])).unwrap();
    assert!(out.error.is_none());
    // The samples and the final state carry the prescribed ω, O stays at rest.
    assert_eq!(out.trajectory.y[lay.dim()..][lay.omega()], [0.0, 0.0, 0.5]);
    assert_eq!(driven.state().y[lay.omega()], [0.0, 0.0, 0.5]);
    assert_eq!(driven.state().y[lay.position()], [0.0; 3]);
    let free_run = free.run(10.0, &opts, Some(&[10.0])).unwrap().trajectory;
    let mut fresh = Simulator::new(model);
    fresh.set_state(start).unwrap();
    assert_eq!(fresh.run(10.0, &opts, Some(&[10.0])).unwrap().trajectory.y, free_run.y, "the model carries nothing of the prescribed run");
    assert_ne!(free.state().y[lay.omega()], driven.state().y[lay.omega()]);
}

/// Prescribed ω that fails after `t_fail` (a Python callback raising, say).
#[derive(Debug)]
struct FailsAfter {
    t_fail: f64,
}

impl PrescribedMotion for FailsAfter {
    fn omega(&self, t: f64) -> Result<Vector3<f64>, CoreError> {
        if t > self.t_fail {
            Err(CoreError::Callback { t, message: "no data".into() })
        } else {
            Ok(Vector3::new(0.0, 0.0, 0.01))
        }
    }
}

#[test]
fn a_failing_prescribed_motion_is_reported_and_leaves_the_state_unchanged() {
    let body = Arc::new(cantilever_exact_mode(21, 10.0, 0.7, 2));
    let model = Arc::new(Model::new(body, Formulation::Conventional, &[], None).unwrap());
    let err = Simulator::with_prescribed(model.clone(), Arc::new(FailsAfter { t_fail: -1.0 })).unwrap_err();
    assert!(matches!(err, CoreError::Callback { t, .. } if t == 0.0), "{err:?}");
    let mut sim = Simulator::with_prescribed(model.clone(), Arc::new(FailsAfter { t_fail: 5.0 })).unwrap();
    let before = sim.state().clone();
    let late = State { t: 6.0, ..before.clone() };
    assert!(matches!(sim.set_state(late), Err(CoreError::Callback { .. })));
    assert_eq!(sim.state(), &before);
    let bad_controls = State { controls: Controls { modal_force: vec![0.0; 5], ..Default::default() }, ..before.clone() };
    assert!(matches!(sim.set_state(bad_controls), Err(CoreError::InvalidInput { field, .. }) if field == "modal_force"));
    assert_eq!(sim.state(), &before);
    // Steps up to the last good time, then a step that would cross it fails as a whole.
    for _ in 0..4 {
        sim.step(1.0, 2).unwrap();
    }
    let at_4 = sim.state().clone();
    assert!(matches!(sim.step(2.0, 2), Err(CoreError::Callback { .. })));
    assert_eq!(sim.state(), &at_4);
    // A run reports the failure as its error (here the right-hand side's difference
    // stencil for ω̇ reaching past 5 s), with the samples before it, and stands at the time
    // reached, which is the error's time (not the stage time past 5 s).
    let out = sim.run(10.0, &RunOptions { max_step: 0.1, ..Default::default() }, Some(&[4.5, 9.0])).unwrap();
    let t_reached = sim.state().t;
    assert!(matches!(out.error, Some(CoreError::Callback { t, .. }) if t == t_reached), "{:?}", out.error);
    assert_eq!(out.trajectory.t, [4.5]);
    assert_eq!(out.trajectory.energy.len(), 1);
    assert!(sim.state().t > 4.5 && sim.state().t < 5.0, "{}", sim.state().t);
}

#[test]
fn a_failed_run_reports_the_time_the_simulator_and_the_trajectory_reached() {
    let body = Arc::new(cantilever_exact_mode(21, 10.0, 0.7, 2));
    let model = Arc::new(Model::new(body, Formulation::Conventional, &[], None).unwrap());
    let mut sim = Simulator::with_prescribed(model, Arc::new(FailsAfter { t_fail: 0.266 })).unwrap();
    let out = sim.run(3.0, &RunOptions { max_step: 0.05, ..Default::default() }, None).unwrap();
    let t = out.error.as_ref().and_then(CoreError::time_reached).expect("a failure");
    assert!(matches!(out.error, Some(CoreError::Callback { .. })), "{:?}", out.error);
    assert_eq!(t, sim.state().t);
    assert_eq!(t, *out.trajectory.t.last().unwrap());
    assert!(t <= 0.266 && t > 0.2, "{t}");
    // A failed step reports the time it started from, where the state stays.
    let before = sim.state().clone();
    let err = sim.step(1.0, 4).unwrap_err();
    assert_eq!(err.time_reached(), Some(before.t));
    assert_eq!(sim.state(), &before);
}
