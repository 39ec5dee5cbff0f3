//! The nonlinear formulation (docs/formulation.md §14) against the two it generalises and
//! against its own conservation laws.

mod common;

use std::sync::Arc;

use sailcore_core::dynamics::rhs;
use sailcore_core::examples::skewed_cross;
use sailcore_core::{Controls, Drive, Formulation, LoadSpec, ModalBody, Model, NonlinearData, PressureLaw, RunOptions, Simulator, Workspace};

/// E = −H of the foreshortening path tree, node by node.
fn path_tree_expansion(body: &ModalBody) -> Vec<f64> {
    let n = body.n_modes();
    let ints = sailcore_core::ModalIntegrals::new(body, Formulation::Foreshortening);
    let nodes: Vec<usize> = (0..body.n_nodes()).collect();
    let mut e = vec![0.0; body.n_nodes() * 3 * n * n];
    for (i, terms) in ints.nodes_terms(body, &nodes).iter().enumerate() {
        for a in 0..3 {
            for kl in 0..n * n {
                e[(i * 3 + a) * n * n + kl] = -terms.h[a][kl];
            }
        }
    }
    e
}

fn symmetric_tensor(n: usize, order: u32, seed: f64) -> Vec<f64> {
    // t_{i...} = seed · Π (1 + 0.3 i_j) · (−1)^{Σ i}: symmetric under every permutation.
    let size = n.pow(order);
    (0..size)
        .map(|flat| {
            let mut idx = flat;
            let (mut prod, mut sum) = (1.0, 0);
            for _ in 0..order {
                let i = idx % n;
                idx /= n;
                prod *= 1.0 + 0.3 * i as f64;
                sum += i;
            }
            seed * prod * if sum % 2 == 0 { 1.0 } else { -1.0 }
        })
        .collect()
}

fn rhs_of(model: &Model, y: &[f64]) -> Vec<f64> {
    let mut ws = Workspace::new(model);
    let controls = Controls::default();
    let mut dydt = vec![0.0; y.len()];
    rhs(model, &mut ws, 0.3, y, &Drive::free(&controls), &mut dydt).unwrap();
    dydt
}

fn pressure() -> Vec<LoadSpec> {
    vec![LoadSpec::SolarPressure { law: PressureLaw::Constant(9.12e-6), reference_pressure: 9.12e-6 }]
}

#[test]
fn with_the_path_tree_expansion_and_no_polynomial_it_is_the_foreshortening_model() {
    let body = skewed_cross(4, 6, 20.0);
    let n = body.n_modes();
    let data = NonlinearData { expansion: path_tree_expansion(&body), quadratic: vec![0.0; n * n * n], cubic: vec![0.0; n.pow(4)], fitted_range: vec![f64::INFINITY; n] };
    let nl = Arc::new(body.with_nonlinear(data).unwrap());
    let fs = Model::new(Arc::new(body), Formulation::Foreshortening, &pressure(), None).unwrap();
    let nm = Model::new(nl, Formulation::Nonlinear, &pressure(), None).unwrap();
    let y = common::generic_state(&fs, 1.0, [10.0, -5.0, 2.0]);
    let (a, b) = (rhs_of(&fs, &y), rhs_of(&nm, &y));
    let scale = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for (i, (x, z)) in a.iter().zip(&b).enumerate() {
        assert!((x - z).abs() <= 1e-12 * scale, "component {i}: {x} vs {z}");
    }
}

#[test]
fn with_no_expansion_and_no_polynomial_it_is_the_conventional_model() {
    let body = skewed_cross(3, 5, 20.0);
    let n = body.n_modes();
    let data = NonlinearData { expansion: vec![0.0; body.n_nodes() * 3 * n * n], quadratic: vec![0.0; n * n * n], cubic: vec![0.0; n.pow(4)], fitted_range: vec![1.0; n] };
    let nl = Arc::new(body.with_nonlinear(data).unwrap());
    let cv = Model::new(Arc::new(body), Formulation::Conventional, &pressure(), None).unwrap();
    let nm = Model::new(nl, Formulation::Nonlinear, &pressure(), None).unwrap();
    let y = common::generic_state(&cv, 1.0, [1.0, 2.0, 3.0]);
    assert_eq!(rhs_of(&cv, &y), rhs_of(&nm, &y));
}

#[test]
fn the_polynomial_enters_the_modal_row_as_minus_its_gradient() {
    // With the frame at rest and no loads, q̈ = −g(q) exactly when C_t, C_r vanish: take the
    // difference of two models that differ only in the polynomial, which isolates −(B qq + A qqq)
    // after the mass system (M_f = I plus the rigid coupling) is undone by the linear one.
    let body = skewed_cross(3, 5, 20.0);
    let n = body.n_modes();
    let zero = NonlinearData { expansion: vec![0.0; body.n_nodes() * 3 * n * n], quadratic: vec![0.0; n * n * n], cubic: vec![0.0; n.pow(4)], fitted_range: vec![1.0; n] };
    let (b, a) = (symmetric_tensor(n, 3, 0.02), symmetric_tensor(n, 4, 0.05));
    let poly = NonlinearData { quadratic: b.clone(), cubic: a.clone(), ..zero.clone() };
    let m0 = Model::new(Arc::new(body.with_nonlinear(zero).unwrap()), Formulation::Nonlinear, &[], None).unwrap();
    let m1 = Model::new(Arc::new(body.with_nonlinear(poly).unwrap()), Formulation::Nonlinear, &[], None).unwrap();
    let lay = m0.layout();
    let mut y = vec![0.0; lay.dim()];
    y[lay.quaternion()][0] = 1.0;
    let q = [0.4, -0.3, 0.25];
    y[lay.q()].copy_from_slice(&q);
    let (d0, d1) = (rhs_of(&m0, &y), rhs_of(&m1, &y));
    // The generalised force difference δQ_f = −g_nl(q); the accelerations differ by M⁻¹ δQ.
    let mass = sailcore_core::dynamics::mass_matrix(&m0, &mut Workspace::new(&m0), &q);
    let dim = 6 + n;
    let mut g = vec![0.0; n];
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                g[i] += b[(i * n + j) * n + k] * q[j] * q[k];
                for l in 0..n {
                    g[i] += a[((i * n + j) * n + k) * n + l] * q[j] * q[k] * q[l];
                }
            }
        }
    }
    // acceleration difference vector x = [a_b; ω̇; q̈] differences; check M x = [0; 0; −g]
    let mut x = vec![0.0; dim];
    x[0..3].copy_from_slice(&(0..3).map(|i| d1[lay.velocity()][i] - d0[lay.velocity()][i]).collect::<Vec<_>>());
    x[3..6].copy_from_slice(&(0..3).map(|i| d1[lay.omega()][i] - d0[lay.omega()][i]).collect::<Vec<_>>());
    for k in 0..n {
        x[6 + k] = d1[lay.qdot()][k] - d0[lay.qdot()][k];
    }
    for r in 0..dim {
        let mx: f64 = (0..dim).map(|s| mass[r * dim + s] * x[s]).sum();
        let want = if r < 6 { 0.0 } else { -g[r - 6] };
        assert!((mx - want).abs() < 1e-10 * (1.0 + want.abs()), "row {r}: {mx} vs {want}");
    }
}

#[test]
fn a_free_nonlinear_body_conserves_energy_and_momenta() {
    let body = skewed_cross(3, 6, 20.0);
    let n = body.n_modes();
    let mut expansion = path_tree_expansion(&body);
    for (i, e) in expansion.iter_mut().enumerate() {
        *e += 1e-3 * ((i % 7) as f64 - 3.0) * if (i / (n * n)) % 3 == 2 { 1.0 } else { 0.5 };
    }
    // symmetrise in (k, l): the test data must be a valid expansion
    for blk in expansion.chunks_mut(n * n) {
        for k in 0..n {
            for l in 0..k {
                let m = 0.5 * (blk[k * n + l] + blk[l * n + k]);
                blk[k * n + l] = m;
                blk[l * n + k] = m;
            }
        }
    }
    let data = NonlinearData { expansion, quadratic: symmetric_tensor(n, 3, 0.01), cubic: symmetric_tensor(n, 4, 0.04), fitted_range: vec![f64::INFINITY; n] };
    let model = Arc::new(Model::new(Arc::new(body.with_nonlinear(data).unwrap()), Formulation::Nonlinear, &[], None).unwrap());
    let mut sim = Simulator::new(model.clone());
    let lay = model.layout();
    let mut st = sim.state().clone();
    st.y[lay.omega()].copy_from_slice(&[0.01, -0.02, 0.05]);
    st.y[lay.velocity()].copy_from_slice(&[0.1, 0.0, -0.05]);
    for k in 0..n {
        st.y[lay.q()][k] = 0.5 / (1.0 + k as f64);
    }
    sim.set_state(st).unwrap();
    let t_eval: Vec<f64> = (0..=50).map(|i| 500.0 * i as f64 / 50.0).collect();
    let out = sim.run(500.0, &RunOptions { rtol: 1e-10, atol: 1e-12, ..Default::default() }, Some(&t_eval)).unwrap();
    assert!(out.error.is_none());
    let tr = out.trajectory;
    let e0 = tr.energy[0];
    let drift = tr.energy.iter().map(|e| ((e - e0) / e0).abs()).fold(0.0, f64::max);
    assert!(drift < 1e-7, "energy drift {drift:e}");
    let h = &tr.angular_momentum;
    let h0 = (h[0] * h[0] + h[1] * h[1] + h[2] * h[2]).sqrt();
    let hdrift = h.chunks(3).map(|c| ((c[0] - h[0]).powi(2) + (c[1] - h[1]).powi(2) + (c[2] - h[2]).powi(2)).sqrt() / h0).fold(0.0, f64::max);
    assert!(hdrift < 1e-7, "angular momentum drift {hdrift:e}");
}

#[test]
fn the_nonlinear_formulation_needs_a_nonlinear_body_and_refuses_a_stiffness_table() {
    let body = Arc::new(skewed_cross(3, 5, 20.0));
    let err = Model::new(body.clone(), Formulation::Nonlinear, &[], None).unwrap_err().to_string();
    assert!(err.contains("formulation") && err.contains("nonlinear_body"), "{err}");
    assert_eq!(Formulation::from_name("nonlinear"), Some(Formulation::Nonlinear));
    let n = body.n_modes();
    let err = body.with_nonlinear(NonlinearData { expansion: vec![0.0; 5], quadratic: vec![0.0; n * n * n], cubic: vec![0.0; n.pow(4)], fitted_range: vec![1.0; n] }).unwrap_err().to_string();
    assert!(err.contains("expansion"), "{err}");
}

/// A nonlinear skewed cross with a small polynomial (the test data of the conservation test).
fn nonlinear_cross() -> ModalBody {
    let body = skewed_cross(3, 6, 20.0);
    let n = body.n_modes();
    let data = NonlinearData { expansion: path_tree_expansion(&body), quadratic: symmetric_tensor(n, 3, 0.01), cubic: symmetric_tensor(n, 4, 0.04), fitted_range: vec![0.5; n] };
    body.with_nonlinear(data).unwrap()
}

#[test]
fn quasi_static_coordinates_sit_at_the_root_of_their_rows_at_every_sample() {
    // docs/formulation.md §14, "Quasi-static corrections": at every sample q̇_c = 0 and the
    // dynamic model's q̈_c at that state vanishes; the other coordinates move.
    let body = Arc::new(nonlinear_cross());
    let n = body.n_modes();
    let loads = vec![
        LoadSpec::SolarPressure { law: PressureLaw::Constant(9.12e-4), reference_pressure: 9.12e-4 },
        LoadSpec::PointForce { node: sailcore_core::NodeRef::Index(5), force: nalgebra::Vector3::new(0.0, 0.0, 0.05), follower: false, scale: None },
    ];
    let dynamic = Model::new(body.clone(), Formulation::Nonlinear, &loads, None).unwrap();
    let qs = vec![1, 2];
    let model = Arc::new(dynamic.clone().with_quasi_static(&qs).unwrap());
    assert_eq!(model.quasi_static(), &qs[..]);
    let lay = model.layout();
    let mut sim = Simulator::new(model.clone());
    let mut st = sim.state().clone();
    st.y[lay.omega()].copy_from_slice(&[0.0, 0.01, 0.02]);
    sim.set_state(st).unwrap();
    let t_eval: Vec<f64> = (0..=40).map(|i| 200.0 * i as f64 / 40.0).collect();
    let out = sim.run(200.0, &RunOptions { rtol: 1e-9, atol: 1e-12, ..Default::default() }, Some(&t_eval)).unwrap();
    assert!(out.error.is_none(), "{:?}", out.error);
    let tr = out.trajectory;
    let (mut largest_q, mut largest_acc, mut largest_qc) = (0.0f64, 0.0f64, 0.0f64);
    for sample in tr.y.chunks_exact(lay.dim()) {
        let dydt = rhs_of(&dynamic, sample);
        for k in 0..n {
            let acc = dydt[lay.qdot().start + k].abs();
            if qs.contains(&k) {
                assert_eq!(sample[lay.qdot().start + k], 0.0);
                largest_qc = largest_qc.max(acc);
                largest_q = largest_q.max(sample[lay.q().start + k].abs());
            } else {
                largest_acc = largest_acc.max(acc);
            }
        }
    }
    assert!(largest_q > 1e-6, "the quasi-static coordinates stayed at {largest_q:e}");
    assert!(largest_acc > 1e-8, "the dynamic coordinates did not move ({largest_acc:e})");
    assert!(largest_qc < 1e-9 * largest_acc, "q̈_c at the samples {largest_qc:e} against {largest_acc:e} of the dynamic coordinates");
    // The simulator's state is at the root too, and the run continues from it.
    let y = sim.state().y.clone();
    assert!(rhs_of(&dynamic, &y)[lay.qdot().start + 1].abs() < 1e-9 * largest_acc);
    // Without quasi-static coordinates the model is the dynamic one, bit for bit.
    let same = dynamic.clone().with_quasi_static(&[]).unwrap();
    assert_eq!(rhs_of(&same, &y), rhs_of(&dynamic, &y));
}

#[test]
fn quasi_static_coordinates_are_refused_where_they_have_no_meaning() {
    let body = Arc::new(nonlinear_cross());
    let n = body.n_modes();
    let field = |e: sailcore_core::CoreError| match e {
        sailcore_core::CoreError::InvalidInput { field, .. } => field,
        other => panic!("not an input error: {other}"),
    };
    let linear = Model::new(body.clone(), Formulation::Conventional, &[], None).unwrap();
    assert_eq!(field(linear.with_quasi_static(&[1]).unwrap_err()), "quasi_static");
    let model = Model::new(body.clone(), Formulation::Nonlinear, &pressure(), None).unwrap();
    for bad in [vec![n], vec![1, 1], (0..n).collect::<Vec<_>>()] {
        let err = model.clone().with_quasi_static(&bad).unwrap_err();
        assert!(err.to_string().contains("quasi_static"), "{err}");
    }
    let model = Arc::new(model.with_quasi_static(&[2]).unwrap());
    let mut sim = Simulator::new(model.clone());
    assert_eq!(field(sim.set_step_method(sailcore_core::Method::Lawson45).unwrap_err()), "method");
    let opts = RunOptions { method: sailcore_core::Method::Lawson45, ..Default::default() };
    assert_eq!(field(sim.run(1.0, &opts, None).unwrap_err()), "method");
    assert_eq!(field(sim.linearize(None, &[], &[]).unwrap_err()), "quasi_static");
    // The fixed step roots the state it reaches.
    sim.step(5.0, 10).unwrap();
    let lay = model.layout();
    assert!(sim.state().y[lay.q().start + 2] != 0.0);
    assert_eq!(sim.state().y[lay.qdot().start + 2], 0.0);
}
