//! Method::Lawson45 against a tight RK45 reference on the same runs (issue 13, item 2):
//! the four-boom cross with in-plane modes under the paper's solar pressure, translational
//! (maneuver 1) and with a follower tip force (maneuver 2, rotating).

use std::sync::Arc;

use nalgebra::Vector3;
use sailcore_core::examples::{boom_cross, BoomCross};
use sailcore_core::{CoreError, Formulation, LoadSpec, Method, Model, PrescribedMotion, PressureLaw, RunOptions, Simulator, PAPER_PRESSURE};

fn cross_model(n_modes: usize, tip_force: bool) -> Arc<Model> {
    let body = Arc::new(boom_cross(&BoomCross { n_modes, in_plane: true, ..Default::default() }).unwrap());
    let mut loads = vec![LoadSpec::SolarPressure { law: PressureLaw::Constant(PAPER_PRESSURE), reference_pressure: PAPER_PRESSURE }];
    if tip_force {
        loads.push(LoadSpec::PointForce { node: "tip3".into(), force: Vector3::new(0.0, 0.0, 0.01), follower: true, scale: None });
    }
    Arc::new(Model::new(body, Formulation::Foreshortening, &loads, None).unwrap())
}

/// Final state, nfev of a run from rest to `t_end` with output at `t_eval`.
fn run(model: &Arc<Model>, method: Method, rtol: f64, t_end: f64, t_eval: &[f64]) -> (Vec<f64>, usize) {
    let mut sim = Simulator::new(model.clone());
    let out = sim.run(t_end, &RunOptions { rtol, atol: rtol * 1e-2, method, ..RunOptions::default() }, Some(t_eval)).unwrap();
    assert!(out.error.is_none(), "{:?}", out.error);
    (out.trajectory.y, out.trajectory.nfev)
}

/// Largest error of q relative to max |q_ref|, and of the (unit) quaternion, over samples.
fn errors(model: &Model, y: &[f64], y_ref: &[f64]) -> (f64, f64) {
    let lay = model.layout();
    let (mut dq, mut qmax, mut dl) = (0.0f64, 0.0f64, 0.0f64);
    for (s, r) in y.chunks_exact(lay.dim()).zip(y_ref.chunks_exact(lay.dim())) {
        for i in lay.q() {
            dq = dq.max((s[i] - r[i]).abs());
            qmax = qmax.max(r[i].abs());
        }
        for i in lay.quaternion() {
            dl = dl.max((s[i] - r[i]).abs());
        }
    }
    (dq / qmax, dl)
}

#[test]
fn lawson45_matches_a_tight_rk45_reference_with_fewer_evaluations() {
    for (n, tip_force, t_end) in [(10, false, 1000.0), (6, true, 300.0)] {
        let model = cross_model(n, tip_force);
        let t_eval: Vec<f64> = (1..=10).map(|i| t_end * i as f64 / 10.0).collect();
        let (y_ref, _) = run(&model, Method::Rk45, 1e-12, t_end, &t_eval);
        let (y_rk, nfev_rk) = run(&model, Method::Rk45, 1e-8, t_end, &t_eval);
        let (y_l, nfev_l) = run(&model, Method::Lawson45, 1e-8, t_end, &t_eval);
        let (eq, el) = errors(&model, &y_l, &y_ref);
        let (eq_rk, el_rk) = errors(&model, &y_rk, &y_ref);
        eprintln!("n = {n}, tip force {tip_force}: Lawson45 nfev {nfev_l}, err q {eq:.2e}, quaternion {el:.2e}; RK45 nfev {nfev_rk}, err q {eq_rk:.2e}, quaternion {el_rk:.2e}");
        assert!(eq <= 1e-6 && el <= 1e-6, "n = {n}: q {eq:e}, quaternion {el:e}");
        assert!(nfev_l < nfev_rk, "n = {n}: {nfev_l} >= {nfev_rk}");
    }
}

/// A spin-up about z with a push of O: ω = (0, 0, 0.02 tanh(t/50)), a = (1e-4, 0, 2e-4) m/s².
#[derive(Debug)]
struct SpinUp;

impl PrescribedMotion for SpinUp {
    fn omega(&self, t: f64) -> Result<Vector3<f64>, CoreError> {
        Ok(Vector3::new(0.0, 0.0, 0.02 * (t / 50.0).tanh()))
    }
    fn omega_dot(&self, t: f64) -> Option<Result<Vector3<f64>, CoreError>> {
        let c = (t / 50.0).cosh();
        Some(Ok(Vector3::new(0.0, 0.0, 0.02 / (50.0 * c * c))))
    }
    fn acceleration(&self, _t: f64) -> Result<Vector3<f64>, CoreError> {
        Ok(Vector3::new(1e-4, 0.0, 2e-4))
    }
}

#[test]
fn lawson45_follows_a_prescribed_motion_as_rk45_at_rtol_1e_12() {
    let model = cross_model(6, false);
    let t_end = 200.0;
    let t_eval: Vec<f64> = (1..=8).map(|i| t_end * i as f64 / 8.0).collect();
    let run = |method: Method, rtol: f64| {
        let mut sim = Simulator::with_prescribed(model.clone(), Arc::new(SpinUp)).unwrap();
        let out = sim.run(t_end, &RunOptions { rtol, atol: rtol * 1e-2, method, ..RunOptions::default() }, Some(&t_eval)).unwrap();
        assert!(out.error.is_none(), "{:?}", out.error);
        (out.trajectory.y, out.trajectory.nfev)
    };
    let (y_ref, _) = run(Method::Rk45, 1e-12);
    let (y_rk, nfev_rk) = run(Method::Rk45, 1e-8);
    let (y_l, nfev_l) = run(Method::Lawson45, 1e-8);
    let (eq, el) = errors(&model, &y_l, &y_ref);
    let (eq_rk, _) = errors(&model, &y_rk, &y_ref);
    eprintln!("prescribed spin-up, n = 6: Lawson45 nfev {nfev_l}, err q {eq:.2e}, quaternion {el:.2e}; RK45 nfev {nfev_rk}, err q {eq_rk:.2e}");
    assert!(eq <= 1e-6 && el <= 1e-6, "q {eq:e}, quaternion {el:e}");
    assert!(nfev_l < nfev_rk, "{nfev_l} >= {nfev_rk}");
}

/// Fixed LAWSON45 steps of a control loop (`set_step_method`, issue 24 item 1): 10⁵ steps
/// of 0.1 s at n = 20 (modes to 1 Hz) agree with a tight adaptive run to 1e-8 of the range of
/// q and of the attitude (free vibration under the pressure, spinning, a small torque held);
/// RK45 steps of the same loop
/// are far less accurate (they resolve the highest mode at h Ω = 0.6 with 6 evaluations).
#[test]
fn fixed_lawson45_steps_of_a_control_loop_agree_with_a_tight_run() {
    let model = cross_model(20, false);
    let w_max = model.body().omega().iter().fold(0.0f64, |a, &w| a.max(w));
    let (dt, n_steps) = (0.1, 100_000);
    let mut start = Simulator::new(model.clone());
    let lay = model.layout();
    let mut st = start.state().clone();
    st.y[lay.omega()].copy_from_slice(&[1e-3, -2e-3, 5e-3]);
    st.y[lay.q().start] = 0.05;
    st.y[lay.q().start + 7] = -0.02;
    start.set_state(st).unwrap();
    start.update_controls(None, Some(&[0.0, 2e-5, 0.0]), None).unwrap();
    let mut reference = start.clone();
    let t_end = dt * n_steps as f64;
    let grid: Vec<f64> = (0..=n_steps / 1000).map(|k| k as f64 * 1000.0 * dt).collect();
    let out = reference.run(t_end, &RunOptions { rtol: 1e-12, atol: 1e-14, method: Method::Lawson45, ..RunOptions::default() }, Some(&grid)).unwrap();
    assert!(out.error.is_none(), "{:?}", out.error);
    // (the first `steps` of the loop, against the reference's samples up to there)
    let stepped = |method, steps: usize| {
        let mut sim = start.clone();
        sim.set_step_method(method).unwrap();
        assert_eq!(sim.step_method(), method);
        let mut y = sim.state().y.clone();
        for k in 1..=steps {
            sim.step(dt, 1).unwrap();
            if k % 1000 == 0 {
                y.extend_from_slice(&sim.state().y);
            }
        }
        errors(&model, &y, &out.trajectory.y)
    };
    let (dq, dl) = stepped(Method::Lawson45, n_steps);
    let (dq5, dl5) = stepped(Method::Rk45, n_steps / 10);
    eprintln!("{n_steps} steps of {dt} s, n = 20, h Ω_max = {:.2}: LAWSON45 q {dq:e} of its range, quaternion {dl:e}; RK45 (a tenth of the steps) q {dq5:e}, quaternion {dl5:e}", dt * w_max);
    assert!(dq < 1e-8 && dl < 1e-8, "q {dq:e}, quaternion {dl:e}");
    assert!(dq5 > 10.0 * dq, "RK45 {dq5:e} against LAWSON45 {dq:e}");
}
