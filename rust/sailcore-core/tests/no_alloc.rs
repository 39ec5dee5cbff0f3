//! The simulator allocates nothing after construction on the control loop's path (`step`,
//! `update_controls`, `invariants`), and a `run` with `t_eval` allocates a fixed number of
//! times whatever its number of steps; counted by a global allocator (per thread, so the
//! other tests of this binary running in parallel do not count).

use std::sync::Arc;

use nalgebra::Vector3;
use sailcore_ode::alloc_count::{count, Counting};
use sailcore_core::examples::skewed_cross;
use sailcore_core::{
    CoreError, Formulation, LoadSpec, Model, PrescribedMotion, PressureLaw, RunOptions, Simulator, SolarScale, StiffnessTable, PAPER_PRESSURE,
    SOLAR_LUMINOSITY, SPEED_OF_LIGHT,
};

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Every load kind at once: a varying pressure (Eqs. 54-55) driving a stiffness table, a
/// follower force and a point force scaled by the pressure law.
fn loaded_model() -> Arc<Model> {
    let body = Arc::new(skewed_cross(4, 6, 20.0));
    let law = PressureLaw::Varying { luminosity: SOLAR_LUMINOSITY, speed_of_light: SPEED_OF_LIGHT };
    let f0: Vec<f64> = body.omega().iter().map(|w| w / (2.0 * std::f64::consts::PI)).collect();
    let table = StiffnessTable {
        loads: vec![0.0, 0.5, 1.0],
        frequencies_hz: [1.0, 1.05, 1.1].iter().flat_map(|s| [s * f0[0], s * f0[1]]).collect(),
        n_columns: 2,
        reference_pressure: None,
    };
    let loads = [
        LoadSpec::SolarPressure { law, reference_pressure: PAPER_PRESSURE },
        LoadSpec::PointForce { node: "tip3".into(), force: Vector3::new(0.0, 0.0, 0.01), follower: true, scale: None },
        LoadSpec::PointForce { node: "tip1".into(), force: Vector3::new(0.0, 0.0, 0.02), follower: false, scale: Some(SolarScale { law, reference_pressure: PAPER_PRESSURE }) },
    ];
    Arc::new(Model::new(body, Formulation::Foreshortening, &loads, Some(table)).unwrap())
}

/// A simulator at 1 AU, tilted, deformed and spinning.
fn simulator(model: &Arc<Model>) -> Simulator {
    let lay = model.layout();
    let mut sim = Simulator::new(model.clone());
    let mut st = sim.state().clone();
    st.y[lay.position()].copy_from_slice(&[1e9, -2e9, 1.5254e11]);
    st.y[lay.quaternion()].copy_from_slice(&[0.98, 0.1, -0.15, 0.05]);
    st.y[lay.q()].copy_from_slice(&[0.05, -0.02, 0.01, 0.03]);
    st.y[lay.omega()].copy_from_slice(&[1e-3, -2e-3, 5e-3]);
    sim.set_state(st).unwrap();
    sim
}

#[test]
fn step_update_controls_and_invariants_allocate_nothing() {
    let model = loaded_model();
    let mut sim = simulator(&model);
    let (n, ()) = count(|| {
        for _ in 0..50 {
            sim.step(0.5, 2).unwrap();
        }
    });
    assert_eq!(n, 0, "allocations in 50 steps without controls");
    let (n, ()) = count(|| sim.update_controls(Some(&[1e-3, 0.0, -2e-3]), Some(&[0.0, 1e-2, 0.0]), Some(&[1e-3, 0.0, 0.0, -1e-3])).unwrap());
    assert_eq!(n, 0, "allocations in update_controls");
    let (n, ()) = count(|| {
        for i in 0..50 {
            sim.update_controls(Some(&[1e-3 * i as f64, 0.0, 0.0]), None, None).unwrap();
            sim.step(0.5, 1).unwrap();
        }
    });
    assert_eq!(n, 0, "allocations in 50 steps with controls held and updated");
    let (n, inv) = count(|| sim.invariants().unwrap());
    assert_eq!(n, 0, "allocations in invariants");
    assert!(inv.energy.is_finite());
    // A rejected update allocates its message only, and changes nothing.
    let held = sim.state().controls.clone();
    assert!(sim.update_controls(Some(&[f64::NAN, 0.0, 0.0]), None, None).is_err());
    assert_eq!(sim.state().controls, held);
}

#[test]
fn step_with_allocates_nothing_even_with_an_interrupt_hook() {
    let model = loaded_model();
    let mut sim = simulator(&model);
    sim.set_interrupt(Some(Arc::new(sailcore_core::InterruptFlag::new())));
    let (n, ()) = count(|| {
        for i in 0..50 {
            let f = [1e-3 * i as f64, 0.0, 0.0];
            let m = [1e-3, 0.0, 0.0, -1e-3 * i as f64];
            sim.step_with(0.5, 300, Some(&f), Some(&[0.0, 1e-2, 0.0]), Some(&m)).unwrap();
            sim.step_with(0.5, 1, None, None, None).unwrap();
        }
    });
    assert_eq!(n, 0, "allocations in 100 step_with calls");
    assert_eq!(sim.state().controls.modal_force, [1e-3, 0.0, 0.0, -49e-3]);
}

/// A steady spin-up given with its derivative.
#[derive(Debug)]
struct Ramp;

impl PrescribedMotion for Ramp {
    fn omega(&self, t: f64) -> Result<Vector3<f64>, CoreError> {
        Ok(Vector3::new(0.0, 0.0, 1e-3 * t))
    }
    fn omega_dot(&self, _t: f64) -> Option<Result<Vector3<f64>, CoreError>> {
        Some(Ok(Vector3::new(0.0, 0.0, 1e-3)))
    }
}

#[test]
fn a_prescribed_step_allocates_nothing() {
    let model = loaded_model();
    let lay = model.layout();
    let mut sim = Simulator::with_prescribed(model, Arc::new(Ramp)).unwrap();
    // At 1 AU: the model's varying loads are refused at the sun (|R_O| = 0, issue 21).
    let mut st = sim.state().clone();
    st.y[lay.position()].copy_from_slice(&[0.0, 0.0, 1.5254e11]);
    sim.set_state(st).unwrap();
    let (n, ()) = count(|| {
        for _ in 0..50 {
            sim.step(0.5, 2).unwrap();
        }
    });
    assert_eq!(n, 0, "allocations in 50 prescribed steps");
}

#[test]
fn a_run_with_t_eval_allocates_the_same_whatever_its_number_of_steps() {
    let model = loaded_model();
    let options = RunOptions { rtol: 1e-9, atol: 1e-12, ..Default::default() };
    let run = |t_end: f64| {
        let mut sim = simulator(&model);
        sim.update_controls(Some(&[1e-3, 0.0, 0.0]), None, None).unwrap();
        let t_eval: Vec<f64> = (0..=10).map(|i| t_end * f64::from(i) / 10.0).collect();
        let (n, out) = count(|| sim.run(t_end, &options, Some(&t_eval)).unwrap());
        assert!(out.error.is_none());
        assert_eq!(out.trajectory.t, t_eval);
        (n, out.trajectory.nsteps)
    };
    let (short, short_steps) = run(10.0);
    let (long, long_steps) = run(1000.0);
    println!("run with 11 samples: {short} allocations in {short_steps} steps, {long} in {long_steps} steps");
    assert!(long_steps > 10 * short_steps, "{short_steps} vs {long_steps} steps");
    assert_eq!(short, long, "allocations of a run depend on its number of steps");
}
