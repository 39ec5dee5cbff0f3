//! Equations of motion of the reduced model (Eqs. 26-53): assemble the (6+n) mass system
//! M(q) and the right-hand side Q, solve, and add the Euler-parameter kinematics.
//!
//! State vector y (Eq. 52), length 13 + 2n:
//! `[R_O (3, inertial, m), Λ (4), q (n), Ṙ_O (3, inertial, m/s), ω (3, body, rad/s), q̇ (n)]`.
//! The translational unknown is a_b = Aᵀ R̈_O, the body components of O's inertial
//! acceleration (what the paper's Eq. 26 writes R̈_O); docs/formulation.md §4.

use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

use crate::error::CoreError;
use crate::loads::GeneralisedForce;
use crate::model::Model;

/// Offsets of the blocks of the state vector for n modes.
#[derive(Clone, Copy, Debug)]
pub struct Layout {
    pub n: usize,
}

impl Layout {
    pub const POSITION: usize = 0;
    pub const QUATERNION: usize = 3;
    pub const Q: usize = 7;
    #[inline]
    pub fn velocity(&self) -> usize {
        7 + self.n
    }
    #[inline]
    pub fn omega(&self) -> usize {
        10 + self.n
    }
    #[inline]
    pub fn qdot(&self) -> usize {
        13 + self.n
    }
    #[inline]
    pub fn dim(&self) -> usize {
        13 + 2 * self.n
    }
}

/// Inputs held between control updates: a force and a torque at O (body frame, N and N m)
/// and generalised modal forces (n).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Controls {
    pub force: Vector3<f64>,
    pub torque: Vector3<f64>,
    /// (n) or empty for none.
    pub modal_force: Vec<f64>,
}

/// Body→inertial rotation matrix A of unit Euler parameters (λ0, λ1, λ2, λ3).
#[inline]
pub fn attitude_matrix(l: &[f64]) -> Matrix3<f64> {
    let norm = (l[0] * l[0] + l[1] * l[1] + l[2] * l[2] + l[3] * l[3]).sqrt();
    let (l0, l1, l2, l3) = (l[0] / norm, l[1] / norm, l[2] / norm, l[3] / norm);
    Matrix3::new(
        l0 * l0 + l1 * l1 - l2 * l2 - l3 * l3,
        2.0 * (l1 * l2 - l0 * l3),
        2.0 * (l1 * l3 + l0 * l2),
        2.0 * (l1 * l2 + l0 * l3),
        l0 * l0 - l1 * l1 + l2 * l2 - l3 * l3,
        2.0 * (l2 * l3 - l0 * l1),
        2.0 * (l1 * l3 - l0 * l2),
        2.0 * (l2 * l3 + l0 * l1),
        l0 * l0 - l1 * l1 - l2 * l2 + l3 * l3,
    )
}

/// Scratch of the right-hand side, sized once from the model (no allocation per call).
#[derive(Clone, Debug)]
pub struct Workspace {
    /// C_a q (3 × n).
    cq: [Vec<f64>; 3],
    /// Σ_l q_l J2[k][l] (n).
    jq: Vec<Matrix3<f64>>,
    /// Columns of C_t (n) and C_r (n).
    ct: Vec<Vector3<f64>>,
    cr: Vec<Vector3<f64>>,
    /// Q_f, then q̈ (n).
    qf: Vec<f64>,
    /// Current K_f diagonal (n).
    k_diag: Vec<f64>,
}

impl Workspace {
    pub fn new(model: &Model) -> Self {
        let n = model.ints.n;
        Workspace {
            cq: [vec![0.0; n], vec![0.0; n], vec![0.0; n]],
            jq: vec![Matrix3::zeros(); n],
            ct: vec![Vector3::zeros(); n],
            cr: vec![Vector3::zeros(); n],
            qf: vec![0.0; n],
            k_diag: model.k_base.clone(),
        }
    }
}

/// The deformation-dependent blocks of M(q) (Eqs. 31-34), left in the workspace.
struct MassTerms {
    s: Vector3<f64>,
    j: Matrix3<f64>,
}

fn mass_terms(model: &Model, ws: &mut Workspace, q: &[f64]) -> MassTerms {
    let ints = &model.ints;
    let n = ints.n;
    // S_f = S_0 + G q − ½ [qᵀ C_a q]_a (Eq. 31); C_t = G − [qᵀ C_a]_a (Eq. 32).
    let mut s = ints.s0;
    for a in 0..3 {
        let c = &ints.c[a];
        let mut quad = 0.0;
        for k in 0..n {
            let mut v = 0.0;
            for l in 0..n {
                v += c[k * n + l] * q[l];
            }
            ws.cq[a][k] = v;
            quad += q[k] * v;
        }
        s[a] -= 0.5 * quad;
    }
    for k in 0..n {
        s += ints.g[k] * q[k];
        ws.ct[k] = ints.g[k] - Vector3::new(ws.cq[0][k], ws.cq[1][k], ws.cq[2][k]);
    }
    // J_f = J_0 + Σ q_k (J1_k + Σ_l q_l J2_kl) (Eq. 34); C_r = C_r0 + Σ_l q_l X_kl (Eq. 33).
    let mut j = ints.j0;
    for k in 0..n {
        let mut jk = Matrix3::zeros();
        let mut crk = ints.cr0[k];
        for l in 0..n {
            jk += ints.j2[k * n + l] * q[l];
            crk += ints.x[k * n + l] * q[l];
        }
        ws.jq[k] = jk;
        ws.cr[k] = crk;
        j += (ints.j1[k] + jk) * q[k];
    }
    MassTerms { s, j }
}

/// Right-hand side dy/dt of the state vector (Eq. 51).
///
/// `y`, `dydt`: (13 + 2n); `controls.modal_force`: (n) or empty.
pub fn rhs(model: &Model, ws: &mut Workspace, t: f64, y: &[f64], controls: &Controls, dydt: &mut [f64]) -> Result<(), CoreError> {
    let ints = &model.ints;
    let n = ints.n;
    let lay = Layout { n };
    let lam = &y[Layout::QUATERNION..Layout::QUATERNION + 4];
    let a = attitude_matrix(lam);
    let pos = Vector3::new(y[0], y[1], y[2]);
    let q = &y[Layout::Q..Layout::Q + n];
    let qd = &y[lay.qdot()..lay.qdot() + n];
    let (omega, prescribed) = match &model.prescribed {
        Some(p) => {
            let (w, wd) = p.angular(t)?;
            let acc = p.acceleration(t)?;
            (w, Some((wd, acc)))
        }
        None => (Vector3::new(y[lay.omega()], y[lay.omega() + 1], y[lay.omega() + 2]), None),
    };

    let MassTerms { s, j } = mass_terms(model, ws, q);

    // Generalised external forces (Eqs. 19-21) and the held controls.
    let mut gf = GeneralisedForce { force: controls.force, torque: controls.torque, modal: &mut ws.qf };
    for v in gf.modal.iter_mut() {
        *v = 0.0;
    }
    if !controls.modal_force.is_empty() {
        gf.modal.copy_from_slice(&controls.modal_force);
    }
    let mut load_pressure = None;
    for (idx, load) in model.loads.iter().enumerate() {
        let p = load.accumulate(ints, &a, &pos, q, &mut gf);
        if Some(idx) == model.pressure_load {
            load_pressure = p;
        }
    }
    let (force, torque) = (gf.force, gf.torque);
    if let (Some(table), Some(p)) = (&model.table, load_pressure) {
        table.interpolate_into(p / table.reference_pressure, &mut ws.k_diag);
    }

    // Velocity-dependent terms.  C_t q̇, C_r q̇, Ċ_t q̇ = −[q̇ᵀ C_a q̇], J̇, Ċ_r q̇.
    let mut ct_qd = Vector3::zeros();
    let mut cr_qd = Vector3::zeros();
    let mut jdot = Matrix3::zeros();
    let mut crdot_qd = Vector3::zeros();
    for k in 0..n {
        ct_qd += ws.ct[k] * qd[k];
        cr_qd += ws.cr[k] * qd[k];
        jdot += (ints.j1[k] + 2.0 * ws.jq[k]) * qd[k];
        let mut xk = Vector3::zeros();
        for l in 0..n {
            xk += ints.x[k * n + l] * qd[l];
        }
        crdot_qd += xk * qd[k];
    }
    let mut qd_c_qd = Vector3::zeros();
    for a_ in 0..3 {
        let c = &ints.c[a_];
        let mut v = 0.0;
        for k in 0..n {
            let mut row = 0.0;
            for l in 0..n {
                row += c[k * n + l] * qd[l];
            }
            v += qd[k] * row;
        }
        qd_c_qd[a_] = v;
    }

    // Q_t (Eq. 35), Q_r (Eq. 36) in the body frame.
    let jw = j * omega;
    let q_t = force + qd_c_qd - omega.cross(&omega.cross(&s)) - 2.0 * omega.cross(&ct_qd);
    let q_r = torque - omega.cross(&jw) - jdot * omega - crdot_qd - omega.cross(&cr_qd);
    // Q_f (Eq. 37, generalised): F_f − K q + ½ ∂(ωᵀJω)/∂q + 2 Σ_l ω·W_kl q̇_l.
    for k in 0..n {
        let half_dj = 0.5 * omega.dot(&(ints.j1[k] * omega)) + omega.dot(&(ws.jq[k] * omega));
        let mut wq = Vector3::zeros();
        for l in 0..n {
            wq += ints.w[k * n + l] * qd[l];
        }
        ws.qf[k] += -ws.k_diag[k] * q[k] + half_dj + 2.0 * omega.dot(&wq);
    }

    let (acc_b, omega_dot) = match prescribed {
        Some((wd, acc_inertial)) => {
            // Only q responds: q̈ = Q_f − C_tᵀ a_b − C_rᵀ ω̇ (M_f = I).
            let acc_b = a.transpose() * acc_inertial;
            for k in 0..n {
                ws.qf[k] -= ws.ct[k].dot(&acc_b) + ws.cr[k].dot(&wd);
            }
            (acc_b, wd)
        }
        None => solve_mass_system(ints.mass, &s, &j, ws, q_t, q_r, t)?,
    };

    // Kinematics (Eqs. 49-53): Ṙ_O, Λ̇ = ½ Lᵀ ω, q̇; then the accelerations.
    dydt[0..3].copy_from_slice(&y[lay.velocity()..lay.velocity() + 3]);
    let (l0, l1, l2, l3) = (lam[0], lam[1], lam[2], lam[3]);
    let (w1, w2, w3) = (omega.x, omega.y, omega.z);
    dydt[3] = 0.5 * (-l1 * w1 - l2 * w2 - l3 * w3);
    dydt[4] = 0.5 * (l0 * w1 - l3 * w2 + l2 * w3);
    dydt[5] = 0.5 * (l3 * w1 + l0 * w2 - l1 * w3);
    dydt[6] = 0.5 * (-l2 * w1 + l1 * w2 + l0 * w3);
    dydt[Layout::Q..Layout::Q + n].copy_from_slice(qd);
    let acc = a * acc_b;
    dydt[lay.velocity()..lay.velocity() + 3].copy_from_slice(acc.as_slice());
    dydt[lay.omega()..lay.omega() + 3].copy_from_slice(omega_dot.as_slice());
    dydt[lay.qdot()..lay.qdot() + n].copy_from_slice(&ws.qf);
    Ok(())
}

/// Solve M [a_b; ω̇; q̈] = [Q_t; Q_r; Q_f] (Eq. 26) by the Schur complement on the rigid
/// block: with M_f = I (Eq. 47), (A₆ − B Bᵀ) x = Q₆ − B Q_f, q̈ = Q_f − Bᵀ x, where
/// B = [C_t; C_r] (6 × n).  O(n) work plus a 6 × 6 Cholesky.  q̈ is left in `ws.qf`.
fn solve_mass_system(
    mass: f64,
    s: &Vector3<f64>,
    j: &Matrix3<f64>,
    ws: &mut Workspace,
    q_t: Vector3<f64>,
    q_r: Vector3<f64>,
    t: f64,
) -> Result<(Vector3<f64>, Vector3<f64>), CoreError> {
    let st = s.cross_matrix();
    let mut m6 = Matrix6::zeros();
    m6.fixed_view_mut::<3, 3>(0, 0).copy_from(&(Matrix3::identity() * mass));
    m6.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-st));
    m6.fixed_view_mut::<3, 3>(3, 0).copy_from(&st);
    m6.fixed_view_mut::<3, 3>(3, 3).copy_from(j);
    let mut rhs6 = Vector6::new(q_t.x, q_t.y, q_t.z, q_r.x, q_r.y, q_r.z);
    for k in 0..ws.qf.len() {
        let b = Vector6::new(ws.ct[k].x, ws.ct[k].y, ws.ct[k].z, ws.cr[k].x, ws.cr[k].y, ws.cr[k].z);
        m6 -= b * b.transpose();
        rhs6 -= b * ws.qf[k];
    }
    let chol = m6.cholesky().ok_or(CoreError::SingularMass { t })?;
    let x = chol.solve(&rhs6);
    for k in 0..ws.qf.len() {
        let b = Vector6::new(ws.ct[k].x, ws.ct[k].y, ws.ct[k].z, ws.cr[k].x, ws.cr[k].y, ws.cr[k].z);
        ws.qf[k] -= b.dot(&x);
    }
    Ok((Vector3::new(x[0], x[1], x[2]), Vector3::new(x[3], x[4], x[5])))
}

/// The (6+n) × (6+n) mass matrix M(q) of Eq. 28, row-major, for diagnostics and tests
/// (the right-hand side never forms it).
pub fn mass_matrix(model: &Model, ws: &mut Workspace, q: &[f64]) -> Vec<f64> {
    let n = model.ints.n;
    let d = 6 + n;
    let MassTerms { s, j } = mass_terms(model, ws, q);
    let st = s.cross_matrix();
    let mut m = vec![0.0; d * d];
    for r in 0..3 {
        m[r * d + r] = model.ints.mass;
        for c in 0..3 {
            m[r * d + 3 + c] = -st[(r, c)];
            m[(3 + r) * d + c] = st[(r, c)];
            m[(3 + r) * d + 3 + c] = j[(r, c)];
        }
    }
    for k in 0..n {
        for r in 0..3 {
            m[r * d + 6 + k] = ws.ct[k][r];
            m[(6 + k) * d + r] = ws.ct[k][r];
            m[(3 + r) * d + 6 + k] = ws.cr[k][r];
            m[(6 + k) * d + 3 + r] = ws.cr[k][r];
        }
        m[(6 + k) * d + 6 + k] = 1.0;
    }
    m
}

/// Conserved quantities of a state: energy T̃ + ½ qᵀ K q (J), linear momentum (N s) and
/// angular momentum about the inertial origin (N m s), both inertial.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Invariants {
    pub energy: f64,
    pub linear_momentum: Vector3<f64>,
    pub angular_momentum: Vector3<f64>,
}

/// Energy and momenta of a state (docs/formulation.md §5).  Uses the body's constant Ω²
/// for the strain energy unless `k_diag` (n) is given.
pub fn invariants(model: &Model, ws: &mut Workspace, t: f64, y: &[f64], k_diag: Option<&[f64]>) -> Result<Invariants, CoreError> {
    let n = model.ints.n;
    let lay = Layout { n };
    let a = attitude_matrix(&y[3..7]);
    let pos = Vector3::new(y[0], y[1], y[2]);
    let vel = Vector3::new(y[lay.velocity()], y[lay.velocity() + 1], y[lay.velocity() + 2]);
    let omega = match &model.prescribed {
        Some(p) => p.angular(t)?.0,
        None => Vector3::new(y[lay.omega()], y[lay.omega() + 1], y[lay.omega() + 2]),
    };
    let q = &y[Layout::Q..Layout::Q + n];
    let qd = &y[lay.qdot()..lay.qdot() + n];
    let MassTerms { s, j } = mass_terms(model, ws, q);
    let vb = a.transpose() * vel;
    let mut ct_qd = Vector3::zeros();
    let mut cr_qd = Vector3::zeros();
    for k in 0..n {
        ct_qd += ws.ct[k] * qd[k];
        cr_qd += ws.cr[k] * qd[k];
    }
    // P = ∂T/∂V_b, H = ∂T/∂ω (body components).
    let p = model.ints.mass * vb + omega.cross(&s) + ct_qd;
    let h = s.cross(&vb) + j * omega + cr_qd;
    let qd2: f64 = qd.iter().map(|v| v * v).sum();
    let kinetic = 0.5 * (vb.dot(&p) + omega.dot(&h) + vb.dot(&ct_qd) + omega.dot(&cr_qd) + qd2);
    // ½ vᵀ M v = ½ (V_b·P + ω·H + q̇·(C_tᵀV_b + C_rᵀω + q̇)); the V_b·C_t q̇ and ω·C_r q̇
    // cross terms appear once in P, H and once in the flexible row.
    let kd = k_diag.unwrap_or(&model.k_base);
    let strain: f64 = (0..n).map(|k| 0.5 * kd[k] * q[k] * q[k]).sum();
    let lin = a * p;
    Ok(Invariants { energy: kinetic + strain, linear_momentum: lin, angular_momentum: pos.cross(&lin) + a * h })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn attitude_matrix_is_a_rotation_and_matches_the_axis_angle_form() {
        let angle: f64 = 0.7;
        let axis = Vector3::new(1.0, -2.0, 0.5).normalize();
        let l = [(angle / 2.0).cos(), axis.x * (angle / 2.0).sin(), axis.y * (angle / 2.0).sin(), axis.z * (angle / 2.0).sin()];
        let a = attitude_matrix(&l);
        let r = nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), angle);
        assert!((a - r.into_inner()).norm() < 1e-14);
    }
}
