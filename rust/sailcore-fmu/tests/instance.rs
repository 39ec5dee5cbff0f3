//! The FMU instance without an importer: the resource round-trips the model exactly, a
//! co-simulation step is `Simulator::step_with`, the model-exchange derivatives are `rhs`
//! and the directional derivatives are its central differences; the C API refuses bad calls.

use std::sync::Arc;

use nalgebra::Vector3;
use sailcore_core::dynamics::rhs;
use sailcore_core::examples::skewed_cross;
use sailcore_core::{Controls, Drive, Formulation, Layout, LoadSpec, Model, NodeRef, PressureLaw, Simulator, Workspace};
use sailcore_fmu::variables::{VR_DERIVATIVE, VR_PROBE_FORCE, VR_STATE, VR_TORQUE};
use sailcore_fmu::{archive, Instance, Interface, Resource};

fn model() -> Model {
    let body = Arc::new(skewed_cross(3, 6, 20.0));
    let loads = [
        LoadSpec::SolarPressure { law: PressureLaw::Constant(9.12e-6), reference_pressure: 9.12e-6 },
        LoadSpec::PointForce { node: NodeRef::from("tip3"), force: Vector3::new(0.0, 0.0, 0.01), follower: true, scale: None },
    ];
    Model::new(body, Formulation::Foreshortening, &loads, None).unwrap().with_damping(&[0.01]).unwrap()
}

fn instance(interface: Interface, m: &Model) -> Instance {
    let a = archive(m, "sail", "sail").unwrap();
    let token = a.model_description.split("instantiationToken=\"").nth(1).unwrap().split('"').next().unwrap().to_string();
    Instance::new(interface, &a.resource, Some(&token)).unwrap()
}

#[test]
fn the_resource_rebuilds_the_model_exactly() {
    let m = model();
    let res = Resource::from_json(&Resource::from_model(&m).to_json()).unwrap();
    let again = res.model(&res.default_parameters().unwrap()).unwrap();
    assert_eq!(Resource::from_model(&again), Resource::from_model(&m));
    assert_eq!(again.damping(), m.damping());
    assert!(Resource::from_json("{}").is_err());
    let err = Resource::from_json(&Resource::from_model(&m).to_json().replace("sailcore-fmu-model", "other")).unwrap_err();
    assert!(err.to_string().contains("format"), "{err}");
}

#[test]
fn a_nonlinear_model_travels_with_its_terms() {
    let body = skewed_cross(3, 6, 20.0);
    let n = body.n_modes();
    // E symmetric in (k, l); B, A fully symmetric (t_{i..} = s Π (1 + 0.2 i_j)); one range infinite
    let expansion = (0..body.n_nodes() * 3 * n * n).map(|i| 1e-3 * (((i / (n * n)) % 5) as f64 - 2.0) * (1.0 + ((i % n) + (i / n) % n) as f64)).collect();
    let sym = |order: u32, s: f64| -> Vec<f64> {
        (0..n.pow(order)).map(|flat| (0..order).fold((flat, s), |(idx, p), _| (idx / n, p * (1.0 + 0.2 * (idx % n) as f64))).1).collect()
    };
    let data = sailcore_core::NonlinearData { expansion, quadratic: sym(3, 1e-3), cubic: sym(4, 1e-4), fitted_range: vec![1.0, f64::INFINITY, 2.0] };
    let body = Arc::new(body.with_nonlinear(data).unwrap());
    let m = Model::new(body, Formulation::Nonlinear, &[], None).unwrap();
    let res = Resource::from_json(&Resource::from_model(&m).to_json()).unwrap();
    let again = res.model(&res.default_parameters().unwrap()).unwrap();
    assert_eq!(again.integrals().formulation(), Formulation::Nonlinear);
    assert_eq!(again.body().nonlinear(), m.body().nonlinear());
}

#[test]
fn a_cosimulation_step_is_the_simulators_step() {
    let m = model();
    let mut inst = instance(Interface::CoSimulation, &m);
    inst.enter_initialization(0.0).unwrap();
    inst.exit_initialization().unwrap();
    inst.set_f64(&[VR_TORQUE], &[0.0, 0.2, 0.0]).unwrap();
    let mut sim = Simulator::new(Arc::new(m));
    for _ in 0..10 {
        inst.do_step(0.5).unwrap();
        sim.step_with(0.5, 1, None, Some(&[0.0, 0.2, 0.0]), None).unwrap();
    }
    assert_eq!(inst.continuous_states(), sim.state().y.as_slice());
    // A state cannot be set once initialised; an unknown reference is named.
    assert!(inst.set_f64(&[VR_STATE], &[1.0, 2.0, 3.0]).unwrap_err().contains("cannot be set"));
    assert!(inst.set_f64(&[9999], &[1.0]).unwrap_err().contains("9999"));
}

#[test]
fn derivatives_are_rhs_and_directional_derivatives_its_differences() {
    let m = model();
    let mut inst = instance(Interface::ModelExchange, &m);
    inst.enter_initialization(0.0).unwrap();
    inst.exit_initialization().unwrap();
    let dim = inst.n_states();
    let mut y: Vec<f64> = inst.continuous_states().to_vec();
    for (i, v) in y.iter_mut().enumerate() {
        *v += 0.01 * (i as f64 + 1.0).sin();
    }
    inst.set_continuous_states(&y).unwrap();
    inst.set_f64(&[VR_TORQUE], &[0.1, -0.2, 0.3]).unwrap();
    let controls = Controls { torque: Vector3::new(0.1, -0.2, 0.3), modal_force: vec![0.0; 3], ..Controls::default() };
    let mut ws = Workspace::new(&m);
    let f = |y: &[f64], ws: &mut Workspace| {
        let mut d = vec![0.0; y.len()];
        rhs(&m, ws, 0.0, y, &Drive::free(&controls), &mut d).unwrap();
        d
    };
    assert_eq!(inst.derivatives().unwrap(), f(&y, &mut ws).as_slice());
    let states: Vec<u32> = (0..6).map(|b| VR_STATE + b).collect();
    let ders: Vec<u32> = (0..6).map(|b| VR_DERIVATIVE + b).collect();
    let seed: Vec<f64> = (0..dim).map(|i| (0.3 * i as f64).cos()).collect();
    let mut got = vec![0.0; dim];
    inst.directional_derivative(&ders, &states, &seed, &mut got).unwrap();
    let h = 1e-6;
    let plus: Vec<f64> = y.iter().zip(&seed).map(|(y, s)| y + h * s).collect();
    let minus: Vec<f64> = y.iter().zip(&seed).map(|(y, s)| y - h * s).collect();
    let (fp, fm) = (f(&plus, &mut ws), f(&minus, &mut ws));
    let scale = got.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    for i in 0..dim {
        assert!((got[i] - (fp[i] - fm[i]) / (2.0 * h)).abs() <= 1e-6 * scale, "element {i}: {} vs {}", got[i], (fp[i] - fm[i]) / (2.0 * h));
    }
    let mut short = vec![0.0; 2];
    assert!(inst.directional_derivative(&ders, &states, &seed, &mut short).unwrap_err().contains("sensitivities"));
}

#[test]
fn a_wrong_token_or_identifier_is_refused() {
    let m = model();
    let a = archive(&m, "sail", "sail").unwrap();
    let err = Instance::new(Interface::ModelExchange, &a.resource, Some("{other}")).err().unwrap();
    assert!(err.contains("instantiationToken"), "{err}");
    assert!(archive(&m, "1sail", "x").is_err());
    assert!(archive(&m, "sa-il", "x").is_err());
    assert!(a.binary_path.starts_with("binaries/") && a.binary_path.contains("/sail"));
}

/// The probe index of `name` in the model's probe order.
fn probe_index(m: &Model, name: &str) -> usize {
    m.probe_names().position(|p| p == name).unwrap()
}

#[test]
fn a_tip_vane_input_is_a_point_force_at_its_probe() {
    // The FMU of the model without the tip force, its input force_tip1 held at F, steps as
    // the simulator of the model with PointForce("tip1", F, follower = false).
    let body = Arc::new(skewed_cross(3, 6, 20.0));
    let pressure = LoadSpec::SolarPressure { law: PressureLaw::Constant(9.12e-6), reference_pressure: 9.12e-6 };
    let bare = Model::new(body.clone(), Formulation::Foreshortening, std::slice::from_ref(&pressure), None).unwrap();
    let f = Vector3::new(2e-3, -1e-3, 0.01);
    let loaded = Model::new(body, Formulation::Foreshortening, &[pressure, LoadSpec::PointForce { node: NodeRef::from("tip1"), force: f, follower: false, scale: None }], None).unwrap();
    let mut inst = instance(Interface::CoSimulation, &bare);
    inst.enter_initialization(0.0).unwrap();
    inst.exit_initialization().unwrap();
    let vr = VR_PROBE_FORCE + probe_index(&bare, "tip1") as u32;
    inst.set_f64(&[vr], f.as_slice()).unwrap();
    let mut got = [0.0; 3];
    inst.get_f64(&[vr], &mut got).unwrap();
    assert_eq!(got, [f.x, f.y, f.z]);
    let mut sim = Simulator::new(Arc::new(loaded));
    for _ in 0..40 {
        inst.do_step(0.5).unwrap();
        sim.step(0.5, 1).unwrap();
    }
    let want = &sim.state().y;
    let scale = want.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    for (i, (a, b)) in inst.continuous_states().iter().zip(want).enumerate() {
        assert!((a - b).abs() <= 1e-13 * scale, "element {i}: {a} vs {b}");
    }
    assert!(want[Layout::new(3).q()].iter().any(|q| q.abs() > 1e-4), "the vane force deforms the body");
    // Not finite: refused and named.
    assert!(inst.set_f64(&[vr], &[0.0, f64::NAN, 0.0]).unwrap_err().contains("force_tip1"));
}

#[test]
fn tip_vane_columns_of_the_directional_derivatives_are_linearizes_b() {
    let m = model();
    let n = m.n_modes();
    let mut inst = instance(Interface::ModelExchange, &m);
    inst.enter_initialization(0.0).unwrap();
    inst.exit_initialization().unwrap();
    let mut y: Vec<f64> = inst.continuous_states().to_vec();
    let lay = Layout::new(n);
    for (i, v) in y[lay.q()].iter_mut().enumerate() {
        *v = 0.2 * (i as f64 + 1.0).sin();
    }
    y[lay.omega()].copy_from_slice(&[0.01, -0.02, 0.015]);
    inst.set_continuous_states(&y).unwrap();
    let k = probe_index(&m, "tip2");
    let held = [1e-3, 2e-3, -5e-3];
    inst.set_f64(&[VR_PROBE_FORCE + k as u32], &held).unwrap();
    // linearize's B of force:tip2: the derivative of the minimal-coordinate rates, whose
    // velocity, ω and q̇ rows are the FMU's der(velocity), der(omega), der(qdot).
    let mut controls = Controls { modal_force: vec![0.0; n], probe_forces: vec![Vector3::zeros(); m.probe_terms().len()], ..Controls::default() };
    controls.probe_forces[k] = Vector3::from(held);
    let lin = sailcore_core::linear::linearize(&m, 0.0, &y, &controls, &[sailcore_core::Input::ProbeForce("tip2".into())], &[sailcore_core::Output::Omega]).unwrap();
    let ders = [VR_DERIVATIVE + 3, VR_DERIVATIVE + 4, VR_DERIVATIVE + 5];
    for e in 0..3 {
        let mut seed = [0.0; 3];
        seed[e] = 1.0;
        let mut got = vec![0.0; 6 + n];
        inst.directional_derivative(&ders, &[VR_PROBE_FORCE + k as u32], &seed, &mut got).unwrap();
        // Minimal layout [δR, δθ, q, δv, δω, q̇]: rows 6+n.. are δv, δω, q̇.
        let col = lin.b.column(e);
        let want: Vec<f64> = (6 + n..12 + 2 * n).map(|r| col[r]).collect();
        let scale = want.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        assert!(scale > 0.0);
        for (i, (a, b)) in got.iter().zip(&want).enumerate() {
            assert!((a - b).abs() <= 1e-12 * scale, "axis {e}, row {i}: {a} vs {b}");
        }
    }
}
