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
