//! Consistency of the equations of motion with the Lagrangian they come from.

use std::sync::Arc;

use nalgebra::Vector3;
use sailcore_core::dynamics::{invariants, mass_matrix, rhs};
use sailcore_core::fixtures::boom_cross;
use sailcore_core::{Controls, Formulation, Layout, LoadSpec, Model, Workspace};

fn state(model: &Model, scale: f64) -> Vec<f64> {
    let n = model.n_modes();
    let lay = Layout { n };
    let mut y = vec![0.0; lay.dim()];
    y[0..3].copy_from_slice(&[10.0, -5.0, 3.0]);
    let l = [0.9_f64, 0.2, -0.3, 0.1];
    let norm = l.iter().map(|v| v * v).sum::<f64>().sqrt();
    for i in 0..4 {
        y[3 + i] = l[i] / norm;
    }
    for k in 0..n {
        y[7 + k] = scale * (0.3 + 0.1 * k as f64) * if k % 2 == 0 { 1.0 } else { -1.0 };
        y[lay.qdot() + k] = scale * 0.05 * (1.0 + k as f64).sin();
    }
    y[lay.velocity()..lay.velocity() + 3].copy_from_slice(&[0.01, 0.02, -0.015]);
    y[lay.omega()..lay.omega() + 3].copy_from_slice(&[0.02, -0.01, 0.03]);
    y
}

/// d/dt of a function of the state along the flow, by a central difference.
fn rate(model: &Model, y: &[f64], f: impl Fn(&[f64]) -> f64) -> f64 {
    let mut ws = Workspace::new(model);
    let mut dy = vec![0.0; y.len()];
    rhs(model, &mut ws, 0.0, y, &Controls::default(), &mut dy).unwrap();
    let h = 1e-4;
    let yp: Vec<f64> = y.iter().zip(&dy).map(|(a, b)| a + h * b).collect();
    let ym: Vec<f64> = y.iter().zip(&dy).map(|(a, b)| a - h * b).collect();
    (f(&yp) - f(&ym)) / (2.0 * h)
}

#[test]
fn free_motion_conserves_energy_and_momenta_in_both_formulations() {
    let body = Arc::new(boom_cross(4, 6, 20.0));
    for formulation in [Formulation::Conventional, Formulation::Foreshortening] {
        let model = Model::new(body.clone(), formulation, &[], None, None).unwrap();
        let y = state(&model, 0.5);
        let inv = |y: &[f64]| {
            let mut ws = Workspace::new(&model);
            invariants(&model, &mut ws, 0.0, y, None).unwrap()
        };
        let e0 = inv(&y);
        // Power scale: kinetic energy over the fastest time scale in the state.
        let power_scale = e0.energy * 1.0;
        let de = rate(&model, &y, |y| inv(y).energy);
        assert!(de.abs() < 1e-7 * power_scale, "{formulation:?}: dE/dt = {de:e} (E = {:e})", e0.energy);
        for a in 0..3 {
            let dp = rate(&model, &y, |y| inv(y).linear_momentum[a]);
            let dh = rate(&model, &y, |y| inv(y).angular_momentum[a]);
            assert!(dp.abs() < 1e-7 * e0.linear_momentum.norm(), "{formulation:?}: dp/dt[{a}] = {dp:e}");
            assert!(dh.abs() < 1e-7 * e0.angular_momentum.norm(), "{formulation:?}: dh/dt[{a}] = {dh:e}");
        }
    }
}

#[test]
fn momentum_balance_with_a_follower_force_and_pressure() {
    // d p/dt = A Σ f (inertial), d h/dt = Σ R_i × A f_i about the inertial origin.
    let body = Arc::new(boom_cross(3, 6, 20.0));
    let tip = body.probe("tip3").unwrap();
    let f0 = Vector3::new(0.0, 0.0, 0.01);
    let loads = [LoadSpec::PointForce { node: tip, force: f0, follower: true }];
    for formulation in [Formulation::Conventional, Formulation::Foreshortening] {
        let model = Model::new(body.clone(), formulation, &loads, None, None).unwrap();
        let y = state(&model, 0.5);
        let inv = |y: &[f64]| {
            let mut ws = Workspace::new(&model);
            invariants(&model, &mut ws, 0.0, y, None).unwrap()
        };
        let a = sailcore_core::dynamics::attitude_matrix(&y[3..7]);
        let n = model.n_modes();
        let q = &y[7..7 + n];
        let terms = model.integrals().node_terms(&body, tip);
        let mut theta = Vector3::zeros();
        for k in 0..n {
            theta += terms.theta[k] * q[k];
        }
        let rot = nalgebra::Rotation3::new(theta).into_inner();
        let f_inertial = a * rot * f0;
        let r_node = Vector3::new(y[0], y[1], y[2]) + a * (terms.r + terms.displacement(q));
        let torque = r_node.cross(&f_inertial);
        for ax in 0..3 {
            let dp = rate(&model, &y, |y| inv(y).linear_momentum[ax]);
            let dh = rate(&model, &y, |y| inv(y).angular_momentum[ax]);
            assert!((dp - f_inertial[ax]).abs() < 1e-8 * f0.norm(), "{formulation:?} dp[{ax}] {dp:e} vs {:e}", f_inertial[ax]);
            assert!((dh - torque[ax]).abs() < 1e-8 * torque.norm(), "{formulation:?} dh[{ax}] {dh:e} vs {:e}", torque[ax]);
        }
    }
}

/// Add one node's share of the exact mass matrix: its velocity is V_b + ω × ρ + Ψ q̇ =
/// [I, −ρ̃, Ψ] v, so it adds m Jᵀ J to M ((6 + n) × (6 + n), row-major).
fn add_nodal_mass(m: &mut [f64], mass: f64, rho: Vector3<f64>, psi: &[Vector3<f64>]) {
    let d = 6 + psi.len();
    let mut jac = vec![[0.0; 3]; d];
    let rt = -rho.cross_matrix();
    for r in 0..3 {
        jac[r][r] = 1.0;
        for c in 0..3 {
            jac[3 + c][r] = rt[(r, c)];
        }
        for (k, p) in psi.iter().enumerate() {
            jac[6 + k][r] = p[r];
        }
    }
    for a in 0..d {
        for b in 0..d {
            m[a * d + b] += mass * (0..3).map(|r| jac[a][r] * jac[b][r]).sum::<f64>();
        }
    }
}

#[test]
fn conventional_mass_matrix_equals_the_nodal_sum() {
    let body = Arc::new(boom_cross(3, 5, 20.0));
    let model = Model::new(body.clone(), Formulation::Conventional, &[], None, None).unwrap();
    let n = 3;
    let d = 6 + n;
    let q = [0.4, -0.7, 0.2];
    let mut ws = Workspace::new(&model);
    let m = mass_matrix(&model, &mut ws, &q);
    let mut exact = vec![0.0; d * d];
    for i in 0..body.n_nodes() {
        let mut rho = body.node(i);
        let psi: Vec<Vector3<f64>> = (0..n).map(|k| body.mode(i, k)).collect();
        for k in 0..n {
            rho += psi[k] * q[k];
        }
        add_nodal_mass(&mut exact, body.mass()[i], rho, &psi);
    }
    let scale = exact.iter().fold(0.0_f64, |s, v| s.max(v.abs()));
    for idx in 0..d * d {
        assert!((m[idx] - exact[idx]).abs() < 1e-12 * scale, "entry {idx}: {} vs {}", m[idx], exact[idx]);
    }
}

/// d'Alembert by nodes: with the accelerations of the reduced model, the inertial forces of
/// the nodes balance the loads exactly for the conventional (linear) formulation.
#[test]
fn conventional_accelerations_satisfy_nodal_dalembert() {
    let body = Arc::new(boom_cross(4, 6, 20.0));
    let tip = body.probe("tip1").unwrap();
    let f0 = Vector3::new(0.001, 0.0, 0.01);
    let loads = [LoadSpec::PointForce { node: tip, force: f0, follower: false }];
    let model = Model::new(body.clone(), Formulation::Conventional, &loads, None, None).unwrap();
    let n = model.n_modes();
    let lay = Layout { n };
    let y = state(&model, 0.5);
    let mut ws = Workspace::new(&model);
    let mut dy = vec![0.0; y.len()];
    rhs(&model, &mut ws, 0.0, &y, &Controls::default(), &mut dy).unwrap();
    let a = sailcore_core::dynamics::attitude_matrix(&y[3..7]);
    let acc_b = a.transpose() * Vector3::new(dy[lay.velocity()], dy[lay.velocity() + 1], dy[lay.velocity() + 2]);
    let w = Vector3::from_column_slice(&y[lay.omega()..lay.omega() + 3]);
    let wd = Vector3::from_column_slice(&dy[lay.omega()..lay.omega() + 3]);
    let q = &y[7..7 + n];
    let qd = &y[lay.qdot()..lay.qdot() + n];
    let qdd = &dy[lay.qdot()..lay.qdot() + n];
    let mut f_res = -f0;
    let mut t_res = Vector3::zeros();
    let mut q_res: Vec<f64> = (0..n).map(|k| body.omega()[k].powi(2) * q[k]).collect();
    let mut scale = 0.0_f64;
    for i in 0..body.n_nodes() {
        let (mut rho, mut u1, mut u2) = (body.node(i), Vector3::zeros(), Vector3::zeros());
        for k in 0..n {
            rho += body.mode(i, k) * q[k];
            u1 += body.mode(i, k) * qd[k];
            u2 += body.mode(i, k) * qdd[k];
        }
        // Eq. 3 in the body frame.
        let acc = acc_b + wd.cross(&rho) + w.cross(&w.cross(&rho)) + 2.0 * w.cross(&u1) + u2;
        let m = body.mass()[i];
        f_res += m * acc;
        t_res += m * rho.cross(&acc);
        for k in 0..n {
            q_res[k] += m * body.mode(i, k).dot(&acc);
        }
        scale = scale.max(m * (w.cross(&w.cross(&rho))).norm());
        if i == tip {
            t_res -= rho.cross(&f0);
            for k in 0..n {
                q_res[k] -= body.mode(i, k).dot(&f0);
            }
        }
    }
    assert!(f_res.norm() < 1e-10 * scale, "force residual {f_res:?}");
    assert!(t_res.norm() < 1e-10 * scale * 20.0, "torque residual {t_res:?}");
    for k in 0..n {
        assert!(q_res[k].abs() < 1e-10 * scale, "modal residual {k}: {:e}", q_res[k]);
    }
}

/// The truncated foreshortening mass matrix agrees with the exact nodal one to the orders
/// the truncation keeps: S_f, C_t exact; C_r to O(q); J_f to O(q²) (docs/formulation.md §3).
#[test]
fn foreshortening_mass_matrix_truncation_orders() {
    let body = Arc::new(boom_cross(3, 6, 20.0));
    let model = Model::new(body.clone(), Formulation::Foreshortening, &[], None, None).unwrap();
    let n = 3;
    let d = 6 + n;
    let terms: Vec<_> = (0..body.n_nodes()).map(|i| model.integrals().node_terms(&body, i)).collect();
    let exact = |q: &[f64]| {
        let mut m = vec![0.0; d * d];
        for (i, t) in terms.iter().enumerate() {
            let rho = t.r + t.displacement(q);
            let mut psi = vec![Vector3::zeros(); n];
            for k in 0..n {
                psi[k] = t.phi[k];
                for a in 0..3 {
                    psi[k][a] -= (0..n).map(|l| t.h[a][k * n + l] * q[l]).sum::<f64>();
                }
            }
            add_nodal_mass(&mut m, body.mass()[i], rho, &psi);
        }
        m
    };
    let block_err = |eps: f64| {
        let q: Vec<f64> = [0.6, -0.4, 0.8].iter().map(|v| v * eps).collect();
        let mut ws = Workspace::new(&model);
        let mt = mass_matrix(&model, &mut ws, &q);
        let me = exact(&q);
        let err = |rows: std::ops::Range<usize>, cols: std::ops::Range<usize>| {
            let mut e = 0.0_f64;
            for r in rows {
                for c in cols.clone() {
                    e = e.max((mt[r * d + c] - me[r * d + c]).abs());
                }
            }
            e
        };
        (err(0..3, 3..6), err(0..3, 6..d), err(3..6, 3..6), err(3..6, 6..d))
    };
    let (s1, ct1, j1, cr1) = block_err(0.2);
    let (s2, ct2, j2, cr2) = block_err(0.1);
    assert!(s1 < 1e-10 && s2 < 1e-10, "S_f is exact: {s1:e} {s2:e}");
    assert!(ct1 < 1e-10 && ct2 < 1e-10, "C_t is exact: {ct1:e} {ct2:e}");
    assert!(cr1 > 1e-9, "C_r truncation visible: {cr1:e}");
    assert!((cr1 / cr2) > 3.5 && (cr1 / cr2) < 4.5, "C_r error is O(q^2): {cr1:e} -> {cr2:e}");
    assert!((j1 / j2) > 7.0 && (j1 / j2) < 17.0, "J_f error is O(q^3): {j1:e} -> {j2:e}");
}

/// The load-dependent stiffness follows the magnitude of the pressure: a film lit from the
/// back (Eq. 54 negative) is stiffened as much as one lit from the front.
#[test]
fn stiffness_table_uses_the_pressure_magnitude() {
    use sailcore_core::{PressureLaw, StiffnessTable};
    let body = Arc::new(boom_cross(2, 6, 20.0));
    let f0: Vec<f64> = body.omega().iter().map(|w| w / (2.0 * std::f64::consts::PI)).collect();
    let table = |rows: [f64; 2]| StiffnessTable {
        loads: vec![0.0, 1.0],
        frequencies_hz: vec![rows[0] * f0[0], rows[0] * f0[1], rows[1] * f0[0], rows[1] * f0[1]],
        n_columns: 2,
        reference_pressure: 1e-5,
    };
    let qdd = |p: f64, rows: [f64; 2]| {
        let loads = [LoadSpec::SolarPressure(PressureLaw::Constant(p))];
        let model = Model::new(body.clone(), Formulation::Foreshortening, &loads, Some(table(rows)), None).unwrap();
        let lay = Layout { n: 2 };
        let mut y = vec![0.0; lay.dim()];
        y[3] = 1.0;
        y[7] = 0.3;
        let mut ws = Workspace::new(&model);
        let mut dy = vec![0.0; lay.dim()];
        rhs(&model, &mut ws, 0.0, &y, &Controls::default(), &mut dy).unwrap();
        dy[lay.qdot()..].to_vec()
    };
    let front = qdd(1e-5, [1.0, 2.0]);
    let back = qdd(-1e-5, [1.0, 2.0]);
    let unloaded_stiff = qdd(0.0, [2.0, 2.0]);
    for k in 0..2 {
        let sum = front[k] + back[k];
        assert!((sum - 2.0 * unloaded_stiff[k]).abs() < 1e-12 * unloaded_stiff[k].abs(), "mode {k}: {sum} vs {}", 2.0 * unloaded_stiff[k]);
    }
}

/// Far outside the modal range the truncated M(q) loses positive definiteness; the
/// right-hand side reports it as SingularMass exactly when M has a non-positive eigenvalue.
#[test]
fn an_indefinite_mass_matrix_is_reported_not_solved() {
    use sailcore_core::CoreError;
    let body = Arc::new(boom_cross(3, 6, 20.0));
    let model = Model::new(body, Formulation::Foreshortening, &[], None, None).unwrap();
    let lay = Layout { n: 3 };
    let mut seen_error = false;
    for scale in [0.1, 1.0, 3.0, 10.0, 30.0, 100.0] {
        let mut y = vec![0.0; lay.dim()];
        y[3] = 1.0;
        y[7..10].copy_from_slice(&[scale, -0.5 * scale, 0.8 * scale]);
        let mut ws = Workspace::new(&model);
        let m = mass_matrix(&model, &mut ws, &y[7..10]);
        let m = nalgebra::DMatrix::from_row_slice(9, 9, &m);
        let min_eig = m.clone().symmetric_eigen().eigenvalues.min();
        let mut dy = vec![0.0; lay.dim()];
        match rhs(&model, &mut ws, 2.5, &y, &Controls::default(), &mut dy) {
            Ok(()) => assert!(min_eig > 0.0, "solved an indefinite M at scale {scale} (λ_min {min_eig})"),
            Err(CoreError::SingularMass { t }) => {
                assert_eq!(t, 2.5);
                assert!(min_eig <= 1e-9 * m.norm(), "rejected a definite M at scale {scale} (λ_min {min_eig})");
                seen_error = true;
            }
            Err(other) => panic!("{other:?}"),
        }
    }
    assert!(seen_error, "some scale must make the truncated M indefinite");
}
