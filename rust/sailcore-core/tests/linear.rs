//! The linear model of `linear.rs` against central differences of the f64 right-hand side,
//! the free-free frequencies of the mass system, and the inverse mass matrix.

mod common;

use std::sync::Arc;

use nalgebra::{DMatrix, Quaternion, Vector3};
use sailcore_core::dynamics::{mass_matrix, rhs};
use sailcore_core::examples::skewed_cross;
use sailcore_core::linear::{linearize, state_names};
use sailcore_core::{Controls, CoreError, Drive, Formulation, Input, LoadSpec, Model, NodeRef, Output, PressureLaw, Simulator, StiffnessTable, Workspace, PAPER_PRESSURE};

/// A state that is nowhere special, 1.5e11 m from the sun.
fn generic_state(model: &Model) -> Vec<f64> {
    common::generic_state(model, 1.0, [1.2e10, -3.0e9, 1.45e11])
}

/// Every load kind: a varying pressure that drives a stiffness table, a follower force and
/// a force scaled with the pressure; damping on top.
fn loaded_model(formulation: Formulation) -> Model {
    let body = Arc::new(skewed_cross(3, 6, 20.0));
    let varying = PressureLaw::Varying { luminosity: sailcore_core::SOLAR_LUMINOSITY, speed_of_light: sailcore_core::SPEED_OF_LIGHT };
    let loads = [
        LoadSpec::SolarPressure { law: varying, reference_pressure: PAPER_PRESSURE },
        LoadSpec::PointForce { node: NodeRef::from("tip2"), force: Vector3::new(0.0, 1e-3, 2e-3), follower: true, scale: None },
        LoadSpec::PointForce {
            node: NodeRef::from("tip3"),
            force: Vector3::new(1e-3, 0.0, 0.0),
            follower: false,
            scale: Some(sailcore_core::SolarScale { law: varying, reference_pressure: PAPER_PRESSURE }),
        },
    ];
    let table = StiffnessTable { loads: vec![0.0, 0.5, 1.0], frequencies_hz: vec![0.01, 0.02, 0.011, 0.022, 0.013, 0.025], n_columns: 2, reference_pressure: None };
    Model::new(body, formulation, &loads, Some(table)).unwrap().with_damping(&[0.02, 0.01, 0.05]).unwrap()
}

/// δẋ of the minimal coordinates at the state y0 ⊕ δ, by the nonlinear chart:
/// δθ = 2 vec(Λ0* ⊗ Λ), its rate 2 vec(Λ0* ⊗ Λ̇) + 2 vec(Λ̇0* ⊗ Λ) with Λ̇0 = ½ Λ0 ⊗ (0, ω0).
fn minimal_rate(model: &Model, y0: &[f64], delta: &[f64], controls: &Controls) -> Vec<f64> {
    let lay = model.layout();
    let n = model.n_modes();
    let mut y = y0.to_vec();
    for a in 0..3 {
        y[lay.position().start + a] += delta[a];
        y[lay.velocity().start + a] += delta[6 + n + a];
        y[lay.omega().start + a] += delta[9 + n + a];
    }
    for k in 0..n {
        y[lay.q().start + k] += delta[6 + k];
        y[lay.qdot().start + k] += delta[12 + n + k];
    }
    let l0 = Quaternion::new(y0[3], y0[4], y0[5], y0[6]);
    let theta = Vector3::new(delta[3], delta[4], delta[5]);
    let angle = theta.norm();
    let rot = if angle > 0.0 { Quaternion::from_parts((angle / 2.0).cos(), theta * ((angle / 2.0).sin() / angle)) } else { Quaternion::identity() };
    let l = l0 * rot;
    y[lay.quaternion()].copy_from_slice(&[l.w, l.i, l.j, l.k]);
    let mut ws = Workspace::new(model);
    let mut f = vec![0.0; y.len()];
    rhs(model, &mut ws, 0.0, &y, &Drive::free(controls), &mut f).unwrap();
    let q = lay.quaternion().start;
    let ldot = Quaternion::new(f[q], f[q + 1], f[q + 2], f[q + 3]);
    let w0 = Vector3::new(y0[lay.omega().start], y0[lay.omega().start + 1], y0[lay.omega().start + 2]);
    let l0dot = l0 * Quaternion::from_imag(w0) * 0.5;
    let theta_dot = (l0.conjugate() * ldot).imag() * 2.0 + (l0dot.conjugate() * l).imag() * 2.0;
    let mut out = vec![0.0; 12 + 2 * n];
    for a in 0..3 {
        out[a] = f[lay.position().start + a];
        out[3 + a] = theta_dot[a];
        out[6 + n + a] = f[lay.velocity().start + a];
        out[9 + n + a] = f[lay.omega().start + a];
    }
    for k in 0..n {
        out[6 + k] = f[lay.q().start + k];
        out[12 + n + k] = f[lay.qdot().start + k];
    }
    out
}

#[test]
fn a_and_b_are_the_central_differences_of_the_right_hand_side_at_a_generic_state() {
    for formulation in [Formulation::Conventional, Formulation::Foreshortening] {
        let model = loaded_model(formulation);
        let n = model.n_modes();
        let y0 = generic_state(&model);
        let controls = Controls { force: Vector3::new(0.1, 0.0, -0.2), torque: Vector3::new(0.0, 0.3, 0.1), modal_force: vec![0.01, 0.0, -0.02], ..Default::default() };
        let inputs = [Input::Torque, Input::Force, Input::ProbeForce("tip1".into()), Input::ModalForce];
        let lin = linearize(&model, 0.0, &y0, &controls, &inputs, &[Output::Attitude]).unwrap();
        let dim = 12 + 2 * n;
        assert_eq!((lin.a.nrows(), lin.a.ncols(), lin.b.ncols()), (dim, dim, 9 + n));
        // Central differences with the step scaled to each coordinate; the position is at
        // 1e11 m, where the pressure varies over the distance itself.
        for j in 0..dim {
            let h = if j < 3 { 1e3 } else { 1e-5 };
            let mut d = vec![0.0; dim];
            d[j] = h;
            let fp = minimal_rate(&model, &y0, &d, &controls);
            d[j] = -h;
            let fm = minimal_rate(&model, &y0, &d, &controls);
            for i in 0..dim {
                let fd = (fp[i] - fm[i]) / (2.0 * h);
                let exact = lin.a[(i, j)];
                let scale = lin.a.row(i).amax().max(1e-300);
                assert!((fd - exact).abs() <= 1e-6 * scale + 1e-14, "{formulation:?} A[{}, {}]: exact {exact:e}, differences {fd:e}", lin.state_names[i], lin.state_names[j]);
            }
        }
        // B: the same for each input, by moving the held inputs.
        let zero = vec![0.0; dim];
        for (col, name) in lin.input_names.iter().enumerate() {
            let h = 1e-3;
            let moved = |s: f64| {
                let mut c = controls.clone();
                match col {
                    0..=2 => c.torque[col] += s * h,
                    3..=5 => c.force[col - 3] += s * h,
                    // A force at tip1: held against a PointForce load in the next test.
                    6..=8 => return None,
                    _ => c.modal_force[col - 9] += s * h,
                }
                Some(minimal_rate(&model, &y0, &zero, &c))
            };
            let (Some(fp), Some(fm)) = (moved(1.0), moved(-1.0)) else { continue };
            for i in 0..dim {
                let fd = (fp[i] - fm[i]) / (2.0 * h);
                assert!((fd - lin.b[(i, col)]).abs() <= 1e-7 * lin.b.column(col).amax() + 1e-15, "{formulation:?} B[{}, {name}]", lin.state_names[i]);
            }
        }
    }
}

#[test]
fn a_force_at_a_probe_acts_as_a_point_load_there() {
    // B's columns of "force:tip1" against a model with that force as a PointForce load.
    let body = Arc::new(skewed_cross(3, 6, 20.0));
    let y0 = {
        let m = Model::new(body.clone(), Formulation::Foreshortening, &[], None).unwrap();
        generic_state(&m)
    };
    let base = Model::new(body.clone(), Formulation::Foreshortening, &[], None).unwrap();
    let lin = linearize(&base, 0.0, &y0, &Controls::default(), &[Input::ProbeForce("tip1".into())], &[]).unwrap();
    let zero = vec![0.0; lin.a.nrows()];
    let free = minimal_rate(&base, &y0, &zero, &Controls::default());
    for axis in 0..3 {
        let mut f = Vector3::zeros();
        f[axis] = 1e-3;
        let loaded = Model::new(body.clone(), Formulation::Foreshortening, &[LoadSpec::PointForce { node: NodeRef::from("tip1"), force: f, follower: false, scale: None }], None).unwrap();
        let with = minimal_rate(&loaded, &y0, &zero, &Controls::default());
        for i in 0..zero.len() {
            let expected = (with[i] - free[i]) / 1e-3;
            assert!((expected - lin.b[(i, axis)]).abs() <= 1e-9 * lin.b.column(axis).amax(), "{} / {}", lin.state_names[i], lin.input_names[axis]);
        }
    }
}

#[test]
fn about_rest_the_flexible_eigenvalues_are_the_free_free_frequencies_and_b_is_the_inverse_mass() {
    let body = Arc::new(skewed_cross(4, 8, 30.0));
    let omega: Vec<f64> = body.omega().to_vec();
    let model = Model::new(body, Formulation::Foreshortening, &[], None).unwrap();
    let n = model.n_modes();
    let sim = Simulator::new(Arc::new(model.clone()));
    let lin = sim.linearize(None, &[Input::Torque, Input::Force, Input::ModalForce], &[Output::Attitude, Output::Omega, Output::Q]).unwrap();
    assert!(lin.residual.iter().all(|r| *r == 0.0), "rest is an equilibrium: {:?}", lin.residual);
    // Free-free frequencies: the flexible block of M(0) condensed on the rigid motion,
    // Ω² v = λ (I − Bᵀ M_rr⁻¹ B) v.
    let mut ws = Workspace::new(&model);
    let m = DMatrix::from_row_slice(6 + n, 6 + n, &mass_matrix(&model, &mut ws, &vec![0.0; n]));
    let m_rr = m.view((0, 0), (6, 6)).into_owned();
    let m_rf = m.view((0, 6), (6, n)).into_owned();
    let m_eff = DMatrix::identity(n, n) - m_rf.transpose() * m_rr.clone().try_inverse().unwrap() * &m_rf;
    let k = DMatrix::from_diagonal(&nalgebra::DVector::from_iterator(n, omega.iter().map(|w| w * w)));
    let mut expected: Vec<f64> = (m_eff.try_inverse().unwrap() * k).complex_eigenvalues().iter().map(|l| l.re.sqrt()).collect();
    expected.sort_by(f64::total_cmp);
    let mut found: Vec<f64> = lin.a.complex_eigenvalues().iter().filter(|l| l.im > 1e-9).map(|l| l.im).collect();
    found.sort_by(f64::total_cmp);
    assert_eq!(found.len(), n, "one oscillating pair per mode: {found:?}");
    for (f, e) in found.iter().zip(&expected) {
        assert!((f / e - 1.0).abs() < 1e-9, "free-free {e} vs eigenvalue {f}");
    }
    // They are above the hub-fixed frequencies (the rigid motion takes part).
    assert!(found.iter().zip(&omega).all(|(f, w)| *f >= *w * (1.0 - 1e-12)));
    // B's acceleration rows are the columns of M⁻¹ (velocities rows: zero).
    let minv = m.try_inverse().unwrap();
    let rows: Vec<usize> = (9 + n..12 + n).chain(6 + n..9 + n).chain(12 + n..12 + 2 * n).collect(); // ω̇, R̈ (body = inertial at rest), q̈
    let mass_order: Vec<usize> = (3..6).chain(0..3).chain(6..6 + n).collect();
    for (col, name) in lin.input_names.iter().enumerate() {
        let mcol = match col {
            0..=2 => 3 + col,
            3..=5 => col - 3,
            _ => 6 + col - 6,
        };
        for (r, mr) in rows.iter().zip(&mass_order) {
            assert!((lin.b[(*r, col)] - minv[(*mr, mcol)]).abs() < 1e-12 * minv.amax(), "B[{}, {name}]", lin.state_names[*r]);
        }
        for r in 0..6 + n {
            assert_eq!(lin.b[(r, col)], 0.0, "an input enters no velocity row");
        }
    }
    // C picks the named blocks.
    assert_eq!(lin.output_names[..3], ["attitude_x", "attitude_y", "attitude_z"]);
    assert_eq!(lin.c.nrows(), 6 + n);
    assert_eq!(lin.c[(0, 3)], 1.0);
    assert_eq!(lin.state_names, state_names(n));
}

#[test]
fn a_probe_output_is_the_mode_shape_at_the_node_and_bad_channels_are_named() {
    let body = Arc::new(skewed_cross(3, 6, 20.0));
    let tip = body.probe("tip1").unwrap();
    let model = Model::new(body.clone(), Formulation::Conventional, &[], None).unwrap();
    let sim = Simulator::new(Arc::new(model));
    let lin = sim.linearize(None, &[], &[Output::Probe("tip1".into())]).unwrap();
    for k in 0..3 {
        let phi = body.mode(tip, k);
        for a in 0..3 {
            assert_eq!(lin.c[(a, 6 + k)], phi[a], "probe row {a}, mode {k}");
        }
    }
    assert_eq!(lin.output_names, ["probe:tip1_x", "probe:tip1_y", "probe:tip1_z"]);
    let err = sim.linearize(None, &[Input::ProbeForce("tip9".into())], &[]).unwrap_err();
    assert!(matches!(&err, CoreError::InvalidInput { field, got, .. } if field == "inputs" && got == "tip9"), "{err}");
    let err = sim.linearize(None, &[], &[Output::Probe("nowhere".into())]).unwrap_err();
    assert!(err.to_string().contains("tip1"), "lists the probes: {err}");
    assert_eq!(Input::from_name("force:tip2"), Some(Input::ProbeForce("tip2".into())));
    assert_eq!(Output::from_name("probe:"), None);
}

#[test]
fn discretized_models_keep_their_names_and_step_the_continuous_one() {
    use sailcore_core::Discretization;
    let body = Arc::new(skewed_cross(3, 6, 20.0));
    let model = Model::new(body, Formulation::Foreshortening, &[], None).unwrap();
    let sim = Simulator::new(Arc::new(model));
    let lin = sim.linearize(None, &[Input::Torque], &[Output::Attitude, Output::Probe("tip1".into())]).unwrap();
    let dim = lin.a.nrows();
    let dt = 0.5;
    let zoh = lin.discretize(dt, Discretization::ZeroOrderHold).unwrap();
    assert_eq!(zoh.dt, Some(dt));
    assert_eq!((&zoh.state_names, &zoh.input_names, &zoh.output_names), (&lin.state_names, &lin.input_names, &lin.output_names));
    assert_eq!((&zoh.c, &zoh.d), (&lin.c, &lin.d));
    // ZOH is exact for a held input: integrate ẋ = A x + B u over dt in fine RK4 steps.
    let u = nalgebra::DVector::from_vec(vec![0.3, -0.2, 0.1]);
    let mut x = nalgebra::DVector::from_fn(dim, |i, _| 1e-3 * (i as f64 + 1.0).sin());
    let x0 = x.clone();
    let f = |x: &nalgebra::DVector<f64>| &lin.a * x + &lin.b * &u;
    let h = dt / 2000.0;
    for _ in 0..2000 {
        let k1 = f(&x);
        let k2 = f(&(&x + &k1 * (h / 2.0)));
        let k3 = f(&(&x + &k2 * (h / 2.0)));
        let k4 = f(&(&x + &k3 * h));
        x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
    }
    let stepped = &zoh.a * &x0 + &zoh.b * &u;
    assert!((&stepped - &x).amax() <= 1e-10 * x.amax(), "{}", (&stepped - &x).amax());
    // Tustin agrees with ZOH to second order in dt on A (they part at (A dt)³/12).
    let small = 1e-3;
    let (z, t) = (lin.discretize(small, Discretization::ZeroOrderHold).unwrap(), lin.discretize(small, Discretization::Tustin).unwrap());
    let scale = (small * lin.a.norm()).powi(3);
    assert!((&z.a - &t.a).norm() <= scale, "{} vs {scale}", (&z.a - &t.a).norm());
    assert!((&z.a - &t.a).norm() > 0.0);
    // Refused: a bad dt, a model already sampled.
    for bad in [0.0, -1.0, f64::NAN] {
        assert!(matches!(lin.discretize(bad, Discretization::Tustin), Err(CoreError::InvalidInput { field, .. }) if field == "dt"));
    }
    assert!(matches!(zoh.discretize(dt, Discretization::ZeroOrderHold), Err(CoreError::InvalidInput { expected, .. }) if expected.contains("continuous")));
    assert_eq!(Discretization::from_name("bilinear"), Some(Discretization::Tustin));
    assert_eq!(Discretization::from_name("euler"), None);
}
