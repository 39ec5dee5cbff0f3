//! Consistency of the equations of motion with the Lagrangian they come from.

mod common;

use std::sync::Arc;

use nalgebra::Vector3;
use sailcore_core::dynamics::{invariants, mass_matrix, rhs};
use sailcore_core::examples::skewed_cross;
use sailcore_core::{Controls, CoreError, Drive, Formulation, LoadSpec, Model, NodeRef, PrescribedMotion, PressureLaw, SolarScale, Workspace, PAPER_PRESSURE};

fn state(model: &Model, scale: f64) -> Vec<f64> {
    common::generic_state(model, scale, [10.0, -5.0, 3.0])
}

/// d/dt of a function of the state along the flow, by a central difference.
fn rate(model: &Model, y: &[f64], f: impl Fn(&[f64]) -> f64) -> f64 {
    let mut ws = Workspace::new(model);
    let mut dy = vec![0.0; y.len()];
    rhs(model, &mut ws, 0.0, y, &Drive::free(&Controls::default()), &mut dy).unwrap();
    let h = 1e-4;
    let yp: Vec<f64> = y.iter().zip(&dy).map(|(a, b)| a + h * b).collect();
    let ym: Vec<f64> = y.iter().zip(&dy).map(|(a, b)| a - h * b).collect();
    (f(&yp) - f(&ym)) / (2.0 * h)
}

#[test]
fn free_motion_conserves_energy_and_momenta_in_both_formulations() {
    let body = Arc::new(skewed_cross(4, 6, 20.0));
    for formulation in [Formulation::Conventional, Formulation::Foreshortening] {
        let model = Model::new(body.clone(), formulation, &[], None).unwrap();
        let y = state(&model, 0.5);
        let inv = |y: &[f64]| {
            let mut ws = Workspace::new(&model);
            invariants(&model, &mut ws, 0.0, y, &Drive::free(&Controls::default()), None).unwrap()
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
    let body = Arc::new(skewed_cross(3, 6, 20.0));
    let tip = body.probe("tip3").unwrap();
    let f0 = Vector3::new(0.0, 0.0, 0.01);
    let loads = [LoadSpec::PointForce { node: NodeRef::Index(tip), force: f0, follower: true, scale: None }];
    for formulation in [Formulation::Conventional, Formulation::Foreshortening] {
        let model = Model::new(body.clone(), formulation, &loads, None).unwrap();
        let y = state(&model, 0.5);
        let inv = |y: &[f64]| {
            let mut ws = Workspace::new(&model);
            invariants(&model, &mut ws, 0.0, y, &Drive::free(&Controls::default()), None).unwrap()
        };
        let lay = model.layout();
        let a = sailcore_core::scalar::attitude_matrix(&y[lay.quaternion()]);
        let n = model.n_modes();
        let q = &y[lay.q()];
        let terms = model.integrals().node_terms(&body, tip);
        let mut theta = Vector3::zeros();
        for k in 0..n {
            theta += terms.theta[k] * q[k];
        }
        let rot = nalgebra::Rotation3::new(theta).into_inner();
        let f_inertial = a * rot * f0;
        let r_node = Vector3::from_column_slice(&y[lay.position()]) + a * (terms.r + terms.displacement(q));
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
    let body = Arc::new(skewed_cross(3, 5, 20.0));
    let model = Model::new(body.clone(), Formulation::Conventional, &[], None).unwrap();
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
    let body = Arc::new(skewed_cross(4, 6, 20.0));
    let tip = body.probe("tip1").unwrap();
    let f0 = Vector3::new(0.001, 0.0, 0.01);
    let loads = [LoadSpec::PointForce { node: "tip1".into(), force: f0, follower: false, scale: None }];
    let model = Model::new(body.clone(), Formulation::Conventional, &loads, None).unwrap();
    let n = model.n_modes();
    let lay = model.layout();
    let y = state(&model, 0.5);
    let mut ws = Workspace::new(&model);
    let mut dy = vec![0.0; y.len()];
    rhs(&model, &mut ws, 0.0, &y, &Drive::free(&Controls::default()), &mut dy).unwrap();
    let a = sailcore_core::scalar::attitude_matrix(&y[lay.quaternion()]);
    let acc_b = a.transpose() * Vector3::from_column_slice(&dy[lay.velocity()]);
    let w = Vector3::from_column_slice(&y[lay.omega()]);
    let wd = Vector3::from_column_slice(&dy[lay.omega()]);
    let q = &y[lay.q()];
    let qd = &y[lay.qdot()];
    let qdd = &dy[lay.qdot()];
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
    let body = Arc::new(skewed_cross(3, 6, 20.0));
    let model = Model::new(body.clone(), Formulation::Foreshortening, &[], None).unwrap();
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
    use sailcore_core::StiffnessTable;
    let body = Arc::new(skewed_cross(2, 6, 20.0));
    let f0: Vec<f64> = body.omega().iter().map(|w| w / (2.0 * std::f64::consts::PI)).collect();
    let table = |rows: [f64; 2]| StiffnessTable {
        loads: vec![0.0, 1.0],
        frequencies_hz: vec![rows[0] * f0[0], rows[0] * f0[1], rows[1] * f0[0], rows[1] * f0[1]],
        n_columns: 2,
        reference_pressure: Some(1e-5),
    };
    let qdd = |p: f64, rows: [f64; 2]| {
        let loads = [LoadSpec::SolarPressure { law: PressureLaw::Constant(p), reference_pressure: p.abs() }];
        let model = Model::new(body.clone(), Formulation::Foreshortening, &loads, Some(table(rows))).unwrap();
        let lay = model.layout();
        let mut y = vec![0.0; lay.dim()];
        y[lay.quaternion().start] = 1.0;
        y[lay.q().start] = 0.3;
        let mut ws = Workspace::new(&model);
        let mut dy = vec![0.0; lay.dim()];
        rhs(&model, &mut ws, 0.0, &y, &Drive::free(&Controls::default()), &mut dy).unwrap();
        dy[lay.qdot()].to_vec()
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
    let body = Arc::new(skewed_cross(3, 6, 20.0));
    let model = Model::new(body, Formulation::Foreshortening, &[], None).unwrap();
    let lay = model.layout();
    let mut seen_error = false;
    for scale in [0.1, 1.0, 3.0, 10.0, 30.0, 100.0] {
        let mut y = vec![0.0; lay.dim()];
        y[lay.quaternion().start] = 1.0;
        y[lay.q()].copy_from_slice(&[scale, -0.5 * scale, 0.8 * scale]);
        let mut ws = Workspace::new(&model);
        let m = mass_matrix(&model, &mut ws, &y[lay.q()]);
        let m = nalgebra::DMatrix::from_row_slice(9, 9, &m);
        let min_eig = m.clone().symmetric_eigen().eigenvalues.min();
        let mut dy = vec![0.0; lay.dim()];
        match rhs(&model, &mut ws, 2.5, &y, &Drive::free(&Controls::default()), &mut dy) {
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

/// The position block may be measured from `Drive::origin` (what `Simulator::run`
/// integrates): origin + relative position gives the derivative of the absolute state, bit
/// for bit, with loads that depend on R_O (Eq. 54 and a tip force following it).
#[test]
fn a_relative_position_and_its_origin_are_the_absolute_state() {
    let body = Arc::new(skewed_cross(3, 6, 20.0));
    let law = PressureLaw::Varying { luminosity: sailcore_core::SOLAR_LUMINOSITY, speed_of_light: sailcore_core::SPEED_OF_LIGHT };
    let loads = [
        LoadSpec::SolarPressure { law, reference_pressure: PAPER_PRESSURE },
        LoadSpec::PointForce { node: "tip2".into(), force: Vector3::new(0.0, 0.0, 0.01), follower: true, scale: Some(SolarScale { law, reference_pressure: PAPER_PRESSURE }) },
    ];
    let model = Model::new(body, Formulation::Foreshortening, &loads, None).unwrap();
    let lay = model.layout();
    let origin = Vector3::new(0.0, 0.0, 1.5254e11);
    let relative = state(&model, 0.5);
    let mut absolute = relative.clone();
    for (a, o) in absolute[lay.position()].iter_mut().zip(origin.iter()) {
        *a += o; // exact: integers below 2^53
    }
    let controls = Controls { force: Vector3::new(1e-3, 0.0, 0.0), ..Controls::default() };
    let mut ws = Workspace::new(&model);
    let (mut d_abs, mut d_rel) = (vec![0.0; lay.dim()], vec![0.0; lay.dim()]);
    rhs(&model, &mut ws, 0.0, &absolute, &Drive::free(&controls), &mut d_abs).unwrap();
    rhs(&model, &mut ws, 0.0, &relative, &Drive { origin, ..Drive::free(&controls) }, &mut d_rel).unwrap();
    assert_eq!(d_abs, d_rel);
    let p = sailcore_core::dynamics::invariants(&model, &mut ws, 0.0, &absolute, &Drive::free(&controls), None).unwrap();
    let q = sailcore_core::dynamics::invariants(&model, &mut ws, 0.0, &relative, &Drive { origin, ..Drive::free(&controls) }, None).unwrap();
    assert_eq!(p, q);
    // The pressure does act: at 1 AU tilted, the tip force and film load move q̈.
    let mut d_near = vec![0.0; lay.dim()];
    rhs(&model, &mut ws, 0.0, &relative, &Drive::free(&controls), &mut d_near).unwrap();
    assert_ne!(d_near[lay.qdot()], d_rel[lay.qdot()]);
}

/// A steady spin with O accelerating, given with its derivative.
#[derive(Debug)]
struct SpinAndPush;

impl PrescribedMotion for SpinAndPush {
    fn omega(&self, t: f64) -> Result<Vector3<f64>, CoreError> {
        Ok(Vector3::new(0.0, 0.01 * t, 0.05))
    }
    fn omega_dot(&self, _t: f64) -> Option<Result<Vector3<f64>, CoreError>> {
        Some(Ok(Vector3::new(0.0, 0.01, 0.0)))
    }
    fn acceleration(&self, _t: f64) -> Result<Vector3<f64>, CoreError> {
        Ok(Vector3::new(1e-3, -2e-3, 0.0))
    }
}

/// With a prescribed motion the rigid rows are not solved: ω̇ and R̈_O are the prescribed
/// ones, Λ̇ uses the prescribed ω (the ω block of y is not read), and only q responds:
/// q̈ = Q_f − C_tᵀ a_b − C_rᵀ ω̇ (the modal row of Eq. 26 with M_f = I).
#[test]
fn a_prescribed_motion_drives_the_frame_and_only_q_responds() {
    let body = Arc::new(skewed_cross(3, 6, 20.0));
    let model = Model::new(body, Formulation::Foreshortening, &[], None).unwrap();
    let lay = model.layout();
    let t = 2.0;
    let mut y = state(&model, 0.5);
    let controls = Controls::default();
    let drive = Drive { prescribed: Some(&SpinAndPush), ..Drive::free(&controls) };
    let mut ws = Workspace::new(&model);
    let mut dy = vec![0.0; lay.dim()];
    rhs(&model, &mut ws, t, &y, &drive, &mut dy).unwrap();
    assert_eq!(dy[lay.omega()], [0.0, 0.01, 0.0]);
    let a = sailcore_core::scalar::attitude_matrix(&y[lay.quaternion()]);
    let acc = Vector3::from_column_slice(&dy[lay.velocity()]);
    assert!((acc - Vector3::new(1e-3, -2e-3, 0.0)).norm() < 1e-18, "{acc:?}");
    // The ω block of y does not matter; with it set to the prescribed ω, the free rhs's
    // kinematics (Λ̇) agree.
    let mut other = y.clone();
    other[lay.omega()].copy_from_slice(&[1.0, 2.0, 3.0]);
    let mut dy_other = vec![0.0; lay.dim()];
    rhs(&model, &mut ws, t, &other, &drive, &mut dy_other).unwrap();
    assert_eq!(dy, dy_other);
    y[lay.omega()].copy_from_slice(SpinAndPush.omega(t).unwrap().as_slice());
    let mut dy_free = vec![0.0; lay.dim()];
    rhs(&model, &mut ws, t, &y, &Drive::free(&controls), &mut dy_free).unwrap();
    assert_eq!(dy[lay.quaternion()], dy_free[lay.quaternion()]);
    // The modal row of M v̇ = Q with the prescribed accelerations: with the free solution's
    // accelerations replaced by the prescribed ones, q̈ changes by C_tᵀ Δa_b + C_rᵀ Δω̇.
    let m = mass_matrix(&model, &mut ws, &y[lay.q()]);
    let d = 6 + lay.n_modes();
    let acc_b_free = a.transpose() * Vector3::from_column_slice(&dy_free[lay.velocity()]);
    let acc_b = a.transpose() * acc;
    let delta: Vec<f64> = (acc_b_free - acc_b).iter().chain((Vector3::from_column_slice(&dy_free[lay.omega()]) - Vector3::new(0.0, 0.01, 0.0)).iter()).copied().collect();
    for k in 0..lay.n_modes() {
        let coupling: f64 = (0..6).map(|c| m[(6 + k) * d + c] * delta[c]).sum();
        let expected = dy_free[lay.qdot()][k] + coupling;
        assert!((dy[lay.qdot()][k] - expected).abs() < 1e-12 * (1.0 + expected.abs()), "mode {k}: {} vs {expected}", dy[lay.qdot()][k]);
    }
}
