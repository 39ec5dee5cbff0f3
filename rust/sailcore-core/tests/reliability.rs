//! Reliability of the simulator's edges: atomic `step_with`, refused inputs that could not
//! finish, quaternion scaling, zero-frequency modes, interruption, large deformation.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

use nalgebra::Vector3;
use sailcore_core::batch::{run_batch, run_batch_interruptible, BatchOptions, BatchRun};
use sailcore_core::examples::{cantilever_exact_mode, skewed_cross};
use sailcore_core::{BodyData, CoreError, Formulation, Interrupt, ModalBody, Model, PrescribedMotion, RunOptions, Simulator, State};

fn model() -> Arc<Model> {
    Arc::new(Model::new(Arc::new(skewed_cross(3, 6, 20.0)), Formulation::Foreshortening, &[], None).unwrap())
}

/// Fires once it has been polled more than `k` times; counts the polls.
struct AfterPolls {
    k: usize,
    polls: AtomicUsize,
}

impl AfterPolls {
    fn new(k: usize) -> Arc<Self> {
        Arc::new(AfterPolls { k, polls: AtomicUsize::new(0) })
    }
}

impl Interrupt for AfterPolls {
    fn interrupted(&self) -> bool {
        self.polls.fetch_add(1, Ordering::Relaxed) >= self.k
    }
}

/// A prescribed motion that fails after `t_fail` s.
#[derive(Debug)]
struct FailsAfter(f64);

impl PrescribedMotion for FailsAfter {
    fn omega(&self, t: f64) -> Result<Vector3<f64>, CoreError> {
        if t > self.0 {
            Err(CoreError::Callback { t, message: "no data".into() })
        } else {
            Ok(Vector3::new(0.0, 0.0, 0.01))
        }
    }
}

#[test]
fn a_failing_step_with_keeps_the_previous_inputs_and_state() {
    let body = Arc::new(cantilever_exact_mode(21, 10.0, 0.7, 2));
    let model = Arc::new(Model::new(body, Formulation::Conventional, &[], None).unwrap());
    let mut sim = Simulator::with_prescribed(model, Arc::new(FailsAfter(1.5))).unwrap();
    sim.step_with(1.0, 2, Some(&[1.0, 2.0, 3.0]), None, Some(&[0.5])).unwrap();
    assert_eq!(sim.state().controls.force, Vector3::new(1.0, 2.0, 3.0));
    let before = sim.state().clone();
    let err = sim.step_with(1.0, 2, Some(&[9.0, 9.0, 9.0]), Some(&[7.0, 7.0, 7.0]), Some(&[8.0])).unwrap_err();
    assert!(matches!(err, CoreError::Callback { t, .. } if t == 1.0), "{err:?}");
    assert_eq!(sim.state(), &before, "inputs and state restored");
    // Bad inputs change nothing either.
    assert!(matches!(sim.step_with(0.1, 1, None, None, Some(&[1.0, 2.0])), Err(CoreError::InvalidInput { field, .. }) if field == "modal_force"));
    assert!(matches!(sim.step_with(0.1, 0, Some(&[1.0; 3]), None, None), Err(CoreError::InvalidInput { field, .. }) if field == "substeps"));
    assert_eq!(sim.state(), &before);
    // A successful one keeps its inputs.
    sim.step_with(0.25, 1, None, Some(&[0.0, 0.0, 1e-3]), None).unwrap();
    assert_eq!(sim.state().controls.torque, Vector3::new(0.0, 0.0, 1e-3));
    assert_eq!(sim.state().t, 1.25);
}

#[test]
fn zero_substeps_are_refused() {
    let mut sim = Simulator::new(model());
    let err = sim.step(0.1, 0).unwrap_err();
    assert!(matches!(&err, CoreError::InvalidInput { field, .. } if field == "substeps"), "{err:?}");
    assert_eq!(sim.state().t, 0.0);
}

#[test]
fn a_run_that_cannot_finish_within_max_steps_is_refused_up_front() {
    let mut sim = Simulator::new(model());
    let t0 = std::time::Instant::now();
    let err = sim.run(10.0, &RunOptions { max_step: 1e-300, ..Default::default() }, None).unwrap_err();
    assert!(t0.elapsed().as_secs_f64() < 1.0);
    let m = err.to_string();
    assert!(matches!(&err, CoreError::InvalidInput { field, .. } if field == "max_step"), "{err:?}");
    assert!(m.contains("1e-300") && m.len() < 300, "{m}");
    let err = sim.run(10.0, &RunOptions { max_step: 0.1, max_steps: 50, ..Default::default() }, None).unwrap_err();
    assert!(matches!(&err, CoreError::InvalidInput { field, .. } if field == "max_step"), "{err:?}");
    // Exactly enough is accepted.
    let out = sim.run(10.0, &RunOptions { max_step: 0.1, max_steps: 200, ..Default::default() }, Some(&[10.0])).unwrap();
    assert!(out.error.is_none(), "{:?}", out.error);
}

#[test]
fn step_size_underflow_near_t_zero_ends_a_run_quickly() {
    // (t_end − t)/max_step = 1e17 steps passes a huge max_steps; max_step is below
    // ε (t_end − t) = 2.2e-21 s, so the integrator's absolute step floor ends the run at
    // once instead of after minutes (scipy's 10 ulp(t) is ~1e-322 at t = 0).
    let mut sim = Simulator::new(model());
    let t0 = std::time::Instant::now();
    let out = sim.run(1e-5, &RunOptions { max_step: 1e-22, max_steps: usize::MAX, ..Default::default() }, None).unwrap();
    assert!(t0.elapsed().as_secs_f64() < 1.0);
    assert!(matches!(&out.error, Some(CoreError::Integration { reason, .. }) if reason.contains("step size")), "{:?}", out.error);
    assert_eq!(out.error.as_ref().unwrap().time_reached(), Some(sim.state().t));
}

#[test]
fn huge_quaternions_are_normalised_without_overflow() {
    let model = model();
    let lay = model.layout();
    let mut sim = Simulator::new(model);
    for (big, expect) in [(1e155, std::f64::consts::FRAC_1_SQRT_2), (1e300, std::f64::consts::FRAC_1_SQRT_2), (1e-170, std::f64::consts::FRAC_1_SQRT_2)] {
        let mut st = sim.state().clone();
        st.y[lay.quaternion()].copy_from_slice(&[big, big, 0.0, 0.0]);
        sim.set_state(st).unwrap();
        let q = &sim.state().y[lay.quaternion()];
        assert!((q[0] - expect).abs() < 1e-15 && (q[1] - expect).abs() < 1e-15 && q[2] == 0.0 && q[3] == 0.0, "{big:e}: {q:?}");
    }
    let mut st = sim.state().clone();
    st.y[lay.quaternion()].copy_from_slice(&[0.0; 4]);
    assert!(matches!(sim.set_state(st), Err(CoreError::InvalidInput { field, .. }) if field == "quaternion"));
}

#[test]
fn zero_frequency_modes_are_refused() {
    let body = skewed_cross(3, 6, 20.0);
    let mut data = BodyData {
        nodes: body.nodes().iter().map(|r| [r.x, r.y, r.z]).collect(),
        mass: body.mass().to_vec(),
        modes: body.modes_flat().to_vec(),
        omega: body.omega().to_vec(),
        ..Default::default()
    };
    assert!(ModalBody::new(data.clone()).is_ok());
    data.omega[1] = 0.0;
    let err = ModalBody::new(data).unwrap_err();
    let m = err.to_string();
    assert!(matches!(&err, CoreError::InvalidInput { field, .. } if field == "omega"), "{err:?}");
    assert!(m.contains("mode 1") && m.contains("rigid-body mode") && m.contains("singular"), "{m}");
}

#[test]
fn an_interrupted_run_keeps_its_trajectory_as_a_failure_does() {
    let model = model();
    let options = RunOptions { max_step: 0.05, ..Default::default() };
    for t_eval in [None, Some((0..=100).map(f64::from).collect::<Vec<_>>())] {
        let mut sim = Simulator::new(model.clone());
        let mut st = sim.state().clone();
        st.y[model.layout().q().start] = 0.05;
        sim.set_state(st).unwrap();
        let hook = AfterPolls::new(3);
        sim.set_interrupt(Some(hook.clone()));
        let out = sim.run(100.0, &options, t_eval.as_deref()).unwrap();
        let t = sim.state().t;
        assert!(matches!(out.error, Some(CoreError::Interrupted { t: te }) if te == t), "{:?}", out.error);
        assert_eq!(hook.polls.load(Ordering::Relaxed), 4, "stopped at the 4th poll");
        // 3 polls passed: at least 3 * 256 evaluations, about 128 steps of 0.05 s.
        assert!(t > 5.0 && t < 100.0, "{t}");
        let tr = &out.trajectory;
        assert_eq!(tr.energy.len(), tr.t.len());
        match &t_eval {
            None => assert_eq!(*tr.t.last().unwrap(), t),
            Some(te) => assert_eq!(tr.t.len(), te.iter().filter(|x| **x <= t).count()),
        }
        assert_eq!(out.error.unwrap().to_string(), format!("interrupted at t = {} s", sailcore_core::Num(t)));
        // Removing the hook lets the run go on from there.
        sim.set_interrupt(None);
        let out = sim.run(100.0, &options, None).unwrap();
        assert!(out.error.is_none());
    }
}

#[test]
fn an_interrupted_step_fails_as_a_whole() {
    let mut sim = Simulator::new(model());
    sim.step(0.5, 2).unwrap();
    let before = sim.state().clone();
    let hook = AfterPolls::new(2);
    sim.set_interrupt(Some(hook.clone()));
    // 10 000 substeps = 60 000 evaluations: polled at 0, 256, 512 -> fires at the 3rd poll.
    let err = sim.step(1.0, 10_000).unwrap_err();
    assert_eq!(err, CoreError::Interrupted { t: 0.5 });
    assert_eq!(hook.polls.load(Ordering::Relaxed), 3);
    assert_eq!(sim.state(), &before);
    // A short step polls once per call.
    let hook = AfterPolls::new(1);
    sim.set_interrupt(Some(hook));
    sim.step(0.1, 1).unwrap();
    assert!(matches!(sim.step(0.1, 1), Err(CoreError::Interrupted { .. })));
}

#[test]
fn an_interrupted_batch_reports_every_remaining_run_as_interrupted() {
    let model = model();
    let lay = model.layout();
    let runs: Vec<BatchRun> = (0..6)
        .map(|i| {
            let mut y = vec![0.0; lay.dim()];
            y[lay.quaternion().start] = 1.0;
            y[lay.q().start] = 0.01 * f64::from(i);
            BatchRun::new(State { t: 0.0, y, controls: Default::default() }, 50.0)
        })
        .collect();
    let options = BatchOptions { run: RunOptions { max_step: 0.05, ..Default::default() }, t_eval: None, n_threads: 2 };
    let plain = run_batch(&model, &runs, &options);
    assert!(plain.iter().all(|o| o.as_ref().is_ok_and(|o| o.error.is_none())));
    let hook: Arc<dyn Interrupt> = AfterPolls::new(5);
    let out = run_batch_interruptible(&model, &runs, &options, Some(&hook));
    assert_eq!(out.len(), runs.len());
    let mut interrupted = 0;
    for o in &out {
        let o = o.as_ref().unwrap();
        if let Some(e) = &o.error {
            // A run interrupted while running ends at its last sample; one never started
            // has no samples and reports its initial time.
            let t_last = o.trajectory.t.last().copied().unwrap_or(0.0);
            assert!(matches!(e, CoreError::Interrupted { t } if *t == t_last), "{e:?}");
            interrupted += 1;
        }
    }
    assert!(interrupted >= runs.len() - 2, "{interrupted} of {} interrupted", runs.len());
}

#[test]
fn large_deformation_is_flagged_from_the_probe_displacements() {
    let body = Arc::new(cantilever_exact_mode(21, 10.0, 0.7, 2));
    let size = body.size();
    assert_eq!(size, 10.0);
    let model = Arc::new(Model::new(body, Formulation::Conventional, &[], None).unwrap());
    let lay = model.layout();
    let run = |q0: f64| {
        let mut sim = Simulator::new(model.clone());
        let mut st = sim.state().clone();
        st.y[lay.q().start] = q0;
        sim.set_state(st).unwrap();
        let out = sim.run(1.0, &RunOptions::default(), Some(&[0.0, 0.5, 1.0])).unwrap();
        let tr = out.trajectory;
        let largest = tr.probes.chunks(3).map(|u| (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt()).fold(0.0, f64::max);
        assert_eq!(tr.max_probe_displacement, largest);
        tr
    };
    let small = run(1e-3);
    assert!(small.max_probe_displacement > 0.0 && !small.is_large_deformation(size));
    // The samples start at t = 0, so the largest displacement grows with q0 at least in
    // proportion: twice the threshold's q0 is flagged.
    let large = run(1e-3 * 2.0 * sailcore_core::simulator::LARGE_DEFORMATION_RATIO * size / small.max_probe_displacement);
    assert!(large.is_large_deformation(size), "{} vs {}", large.max_probe_displacement, size);
}

#[test]
fn a_run_without_t_eval_stops_at_its_stored_bytes_cap_and_keeps_what_it_stored() {
    // The 2 GiB default takes millions of steps to reach; the same code path with a cap of
    // 50 samples' worth.  Every accepted step is stored: the run stops at the 50th sample.
    let model = model();
    let per_sample = sailcore_core::Trajectory::bytes_per_sample(model.state_dim(), model.probe_terms().len());
    let options = RunOptions { max_step: 0.05, max_stored_bytes: 50 * per_sample, ..Default::default() };
    assert_eq!(RunOptions::default().max_stored_bytes, sailcore_core::limits::MAX_BYTES);
    let mut sim = Simulator::new(model.clone());
    sim.set_controls(sailcore_core::Controls { torque: Vector3::new(0.0, 0.0, 1e-3), ..Default::default() }).unwrap();
    let out = sim.run(10.0, &options, None).unwrap();
    let err = out.error.expect("the cap ends the run before t_end = 10 s (200 steps of 0.05 s)");
    let msg = err.to_string();
    assert!(matches!(&err, CoreError::Integration { .. }), "{err:?}");
    assert!(msg.contains("output limit reached") && msg.contains("50 samples") && msg.contains("give t_eval"), "{msg}");
    // The estimate and the limit, in bytes of the samples stored.
    let estimate = sailcore_core::error::human_bytes(50 * per_sample);
    assert!(msg.contains(&format!("about {estimate} at {per_sample} bytes each")) && msg.contains(&format!("the limit is {estimate}")), "{msg}");
    // Nothing computed is lost: the 50 samples, the outputs of each, and the state reached.
    let traj = &out.trajectory;
    assert_eq!(traj.t.len(), 50);
    assert_eq!(traj.energy.len(), 50);
    assert_eq!(traj.y.len(), 50 * model.state_dim());
    let t_reached = *traj.t.last().unwrap();
    assert!(t_reached > 0.0 && t_reached < 10.0);
    assert_eq!(sim.state().t, t_reached);
    assert_eq!(err.time_reached(), Some(t_reached));
    assert_eq!(&traj.y[49 * model.state_dim()..], &sim.state().y[..], "the last sample is the state the simulator stands at");
    // The run goes on from there, as after any other limit, and the same steps with t_eval
    // are not capped (their samples were estimated up front).
    let rest = sim.run(10.0, &options, Some(&[10.0])).unwrap();
    assert!(rest.error.is_none(), "{:?}", rest.error);
    assert_eq!(sim.state().t, 10.0);
}

#[test]
fn held_probe_forces_are_point_forces_at_the_probes_and_bad_ones_are_refused() {
    let body = Arc::new(skewed_cross(3, 6, 20.0));
    let bare = Arc::new(Model::new(body.clone(), Formulation::Foreshortening, &[], None).unwrap());
    let f = Vector3::new(0.0, 1e-3, 0.02);
    let point = sailcore_core::LoadSpec::PointForce { node: sailcore_core::NodeRef::from("tip2"), force: f, follower: false, scale: None };
    let loaded = Arc::new(Model::new(body, Formulation::Foreshortening, &[point], None).unwrap());
    let k = bare.probe_names().position(|p| p == "tip2").unwrap();
    let mut forces = vec![Vector3::zeros(); bare.probe_terms().len()];
    forces[k] = f;
    let (mut a, mut b) = (Simulator::new(bare.clone()), Simulator::new(loaded));
    a.update_probe_forces(&forces).unwrap();
    let options = RunOptions { rtol: 1e-10, atol: 1e-13, ..Default::default() };
    a.run(30.0, &options, Some(&[30.0])).unwrap();
    b.run(30.0, &options, Some(&[30.0])).unwrap();
    let scale = b.state().y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for (x, y) in a.state().y.iter().zip(&b.state().y) {
        assert!((x - y).abs() <= 1e-12 * scale, "{x} vs {y}");
    }
    // One force per probe, finite; a refusal names the field and changes nothing.
    let before = a.state().clone();
    let err = a.update_probe_forces(&forces[..1]).unwrap_err();
    assert!(matches!(&err, CoreError::InvalidInput { field, .. } if field == "probe_forces") && err.to_string().contains("tip2"), "{err}");
    let mut bad = forces.clone();
    bad[0].x = f64::INFINITY;
    assert!(matches!(a.update_probe_forces(&bad), Err(CoreError::InvalidInput { field, .. }) if field == "probe_forces"));
    assert_eq!(a.state(), &before);
    a.update_probe_forces(&[]).unwrap();
    assert!(a.state().controls.probe_forces.is_empty());
}
