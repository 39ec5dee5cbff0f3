//! Equations of motion of the reduced model (Eqs. 26-53): assemble the (6+n) mass system
//! M(q) and the right-hand side Q, solve, and add the Euler-parameter kinematics.
//!
//! # The state vector
//!
//! y (Eq. 52), length 13 + 2n for n modes; [`Layout`] is the one definition of the offsets:
//!
//! | block        | range               | frame, unit                          |
//! | ------------ | ------------------- | ------------------------------------ |
//! | `position`   | 0 .. 3              | R_O, inertial, m                     |
//! | `quaternion` | 3 .. 7              | Λ = (λ0, λ1, λ2, λ3), body → inertial |
//! | `q`          | 7 .. 7 + n          | modal coordinates (mass-normalised)  |
//! | `velocity`   | 7 + n .. 10 + n     | Ṙ_O, inertial, m/s                   |
//! | `omega`      | 10 + n .. 13 + n    | ω, body, rad/s                       |
//! | `qdot`       | 13 + n .. 13 + 2n   | q̇                                    |
//!
//! The translational unknown is a_b = Aᵀ R̈_O, the body components of O's inertial
//! acceleration (what the paper's Eq. 26 writes R̈_O); docs/formulation.md §4.

use std::ops::Range;

use nalgebra::{Matrix3, Vector3};

use crate::error::CoreError;
use crate::integrals::ModalIntegrals;
use crate::layout::Layout;
use crate::loads::{GeneralisedForce, LoadTerm};
use crate::model::Model;
use crate::pair_sums::{self, sum, PairSums};
use crate::prescribed::{self, PrescribedMotion};
use crate::scalar::attitude_matrix;
use crate::scalar::{c, cv, Real};

/// The 3-vector in `y[r]` (`r` a 3-long block of [`Layout`]).
#[inline(always)]
fn vec3_at<T: Real>(y: &[T], r: Range<usize>) -> Vector3<T> {
    let v = &y[r];
    Vector3::new(v[0], v[1], v[2])
}

/// Inputs held between control updates: a force and a torque at O (body frame, N and N m),
/// generalised modal forces (n) and forces at the probe nodes (actuators such as tip vanes).
#[derive(Clone, Debug, PartialEq)]
pub struct Controls<T: Real = f64> {
    pub force: Vector3<T>,
    pub torque: Vector3<T>,
    /// (n) or empty for none.
    pub modal_force: Vec<T>,
    /// Forces at the probe nodes (P, in [`Model::probe_terms`] order), body frame, N, not
    /// following the nodal rotation; or empty for none.  Each acts as a
    /// `PointForce { follower: false }` at its node (Eqs. 19-22 at the current q), the
    /// input `force:PROBE` of [`crate::linear`].
    pub probe_forces: Vec<Vector3<T>>,
}

impl<T: Real> Default for Controls<T> {
    fn default() -> Self {
        Controls { force: Vector3::zeros(), torque: Vector3::zeros(), modal_force: Vec::new(), probe_forces: Vec::new() }
    }
}

/// What drives one evaluation of [`rhs`] or [`invariants`] besides the model: the held
/// inputs, an optional prescribed reference motion and the origin of the position block.
/// The model holds neither: one model serves many simulators.
#[derive(Clone, Copy, Debug)]
pub struct Drive<'a, T: Real = f64> {
    /// Held force and torque at O and modal forces (not used by [`invariants`]).
    pub controls: &'a Controls<T>,
    /// A reference motion imposed on the body frame: ω, ω̇ and O's acceleration come from
    /// it (the ω block of y is not read) and only q responds (docs/formulation.md §6).
    /// `None`: free motion.
    pub prescribed: Option<&'a dyn PrescribedMotion>,
    /// Inertial position (m) the position block of y is measured from:
    /// R_O = `origin` + `y[position]`.  Zero for an absolute state; `Simulator::run`
    /// integrates R_O − R_O(t0), so that its error control and round-off see the
    /// displacement, not the 1.5e11 m distance to the sun (where one ulp of R_O is 3e-5 m).
    pub origin: Vector3<f64>,
}

impl<'a, T: Real> Drive<'a, T> {
    /// Free motion under `controls`, y absolute.
    pub fn free(controls: &'a Controls<T>) -> Self {
        Drive { controls, prescribed: None, origin: Vector3::zeros() }
    }
}

/// Scratch of the right-hand side, sized once from the model (no allocation per call).
#[derive(Clone, Debug)]
pub struct Workspace<T: Real = f64> {
    /// Columns of C_t (n) and C_r (n) at the current q.
    ct: Vec<Vector3<T>>,
    cr: Vec<Vector3<T>>,
    /// Q_f, then q̈ (n).
    qf: Vec<T>,
    /// Current K_f diagonal (n).
    k_diag: Vec<T>,
    /// Zeros (n): q̇ for callers that only need the mass terms.
    zeros: Vec<T>,
    /// The pair sums (`pair_sums.rs`), `[block of eight modes][sum][mode in the block]`.
    sums: Vec<T>,
    /// Run the pair sums' blocks backward next time: alternating, each evaluation starts
    /// on the pair constants the last one left in L1 (no result changes).
    backward: bool,
    /// Monomials q_j q_k (j ≤ k) and q_j q_k q_l (j ≤ k ≤ l) of the nonlinear restoring
    /// force (empty for the linear formulations).
    mono2: Vec<T>,
    mono3: Vec<T>,
    /// Quasi-static coordinates (empty without): the state at the root, the accelerations
    /// of one evaluation, the residual and its Newton matrix (m, m × m, m × m for the
    /// factors), the step (m).
    qs_y: Vec<f64>,
    qs_dy: Vec<f64>,
    qs_r: Vec<f64>,
    qs_jac: Vec<f64>,
    qs_step: Vec<f64>,
}

impl<T: Real> Workspace<T> {
    /// Scratch for `model` (the only allocation of the right-hand side's path).
    pub fn new(model: &Model) -> Self {
        let n = model.ints.n;
        Workspace {
            ct: vec![Vector3::zeros(); n],
            cr: vec![Vector3::zeros(); n],
            qf: vec![T::zero(); n],
            k_diag: model.k_base.iter().map(|&k| c(k)).collect(),
            zeros: vec![T::zero(); n],
            sums: vec![T::zero(); model.ints.pairs.output_len()],
            backward: false,
            mono2: vec![T::zero(); model.ints.restoring.as_ref().map_or(0, |r| r.scratch_len().0)],
            mono3: vec![T::zero(); model.ints.restoring.as_ref().map_or(0, |r| r.scratch_len().1)],
            qs_y: if model.quasi_static.is_empty() { Vec::new() } else { vec![0.0; model.state_dim()] },
            qs_dy: if model.quasi_static.is_empty() { Vec::new() } else { vec![0.0; model.state_dim()] },
            qs_r: vec![0.0; model.quasi_static.len()],
            qs_jac: vec![0.0; model.quasi_static.len() * model.quasi_static.len()],
            qs_step: vec![0.0; model.quasi_static.len()],
        }
    }
}

#[inline(always)]
fn sym_mul<T: Real>(m: &[T; 6], v: &Vector3<T>) -> Vector3<T> {
    Vector3::new(m[0] * v.x + m[3] * v.y + m[4] * v.z, m[3] * v.x + m[1] * v.y + m[5] * v.z, m[4] * v.x + m[5] * v.y + m[2] * v.z)
}

#[inline(always)]
fn sym_matrix<T: Real>(m: &[T; 6]) -> Matrix3<T> {
    Matrix3::new(m[0], m[3], m[4], m[3], m[1], m[5], m[4], m[5], m[2])
}

#[inline(always)]
fn v3<T: Real>(a: &[f64; 3]) -> Vector3<T> {
    Vector3::new(c(a[0]), c(a[1]), c(a[2]))
}

/// What one pass over the mode pairs yields besides the columns of C_t, C_r (left in the
/// workspace) and the modal right-hand side (in `ws.qf`).
struct ModalSums<T: Real> {
    /// S_f (Eq. 31), kg m.
    s: Vector3<T>,
    /// J_f (Eq. 34), kg m².
    j: Matrix3<T>,
    /// J̇_f ω, with J̇_f = Σ_k q̇_k (J1_k + 2 Σ_l q_l J2_kl).
    jdot_w: Vector3<T>,
    /// [q̇ᵀ C_a q̇]_a (Eq. 35).
    qd_c_qd: Vector3<T>,
    /// Ċ_r q̇ = Σ_kl q̇_k q̇_l X_kl (Eq. 36).
    crdot_qd: Vector3<T>,
    /// C_t q̇, C_r q̇.
    ct_qd: Vector3<T>,
    cr_qd: Vector3<T>,
    /// Σ A ρ × n per unit pressure: ar + Σ_k q_k (aphi_k + Σ_l q_l aquad_kl) (Eq. 20).
    pressure_torque: Vector3<T>,
}

/// The modal part of the right-hand side: the O(n²) pair sums (`pair_sums.rs`, SIMD in
/// f64), then one pass over the modes for the deformation-dependent blocks of M(q)
/// (Eqs. 31-34), the velocity terms of Q (Eqs. 35-37) and the uniform-pressure terms
/// (Eqs. 19-21).  Leaves C_t, C_r in `ws.ct`, `ws.cr` and, in `ws.qf`,
/// `Q_f,k = F_k + p (bq_k − Σ_l bh_kl q_l) − K_k q_k + ½ ∂_k(ωᵀJω) + 2 Σ_l (ω·W_kl) q̇_l`
/// with `F` = `modal_force` (n, or empty) and `p` the total uniform pressure.
#[inline]
fn modal_pass<T: PairSums>(ints: &ModalIntegrals, ws: &mut Workspace<T>, q: &[T], qd: &[T], omega: &Vector3<T>, modal_force: &[T], p: T) -> ModalSums<T> {
    let n = ints.n;
    let (q, qd) = (&q[..n], &qd[..n]);
    T::pair_sums(&ints.pairs, q, qd, &mut ws.sums, ws.backward);
    ws.backward = !ws.backward;
    let (w0, w1, w2) = (omega.x, omega.y, omega.z);
    let (zero, half, two) = (T::zero(), c::<T>(0.5), c::<T>(2.0));
    // ωᵀ S ω = ww · S for a symmetric S stored as Sym3.
    let ww: [T; 6] = [w0 * w0, w1 * w1, w2 * w2, two * w0 * w1, two * w0 * w2, two * w1 * w2];
    let mut s = cv(&ints.s0);
    let mut j6 = [zero; 6];
    let mut jdot6 = [zero; 6];
    let mut qd_c_qd = Vector3::zeros();
    let mut crdot_qd = Vector3::zeros();
    let mut ct_qd = Vector3::zeros();
    let mut cr_qd = Vector3::zeros();
    let mut ptq = cv(&ints.ar);
    const PER_BLOCK: usize = pair_sums::SUMS * pair_sums::BLOCK;
    for (block, sums) in ws.sums.chunks_exact(PER_BLOCK).enumerate() {
        let sums: &[T; PER_BLOCK] = sums.try_into().expect("whole blocks");
        let first = block * pair_sums::BLOCK;
        for lane in 0..(n - first).min(pair_sums::BLOCK) {
            let k = first + lane;
            // Sum s of mode k (s in `pair_sums::sum`).
            let at = |s: usize| sums[s * pair_sums::BLOCK + lane];
            let vec3 = |s: usize| Vector3::new(at(s), at(s + 1), at(s + 2));
            let mc = &ints.modes[k];
            let (qk, qdk) = (q[k], qd[k]);
            // S_f = S_0 + G q − ½ [qᵀ C_a q]_a (Eq. 31); C_t = G − [qᵀ C_a]_a (Eq. 32);
            // C_r = C_r0 + Σ_l q_l X_kl (Eq. 33).
            let g = v3::<T>(&mc.g);
            let cq = vec3(sum::CQ);
            s += g * qk - cq * (half * qk);
            let ct = g - cq;
            let cr = v3::<T>(&mc.cr0) + vec3(sum::XQ);
            ws.ct[k] = ct;
            ws.cr[k] = cr;
            ct_qd += ct * qdk;
            cr_qd += cr * qdk;
            qd_c_qd += vec3(sum::CQD) * qdk;
            crdot_qd += vec3(sum::XQD) * qdk;
            ptq += (v3::<T>(&mc.aphi) + vec3(sum::AQ)) * qk;
            // J_f = J_0 + Σ q_k (J1_k + jq_k) (Eq. 34); J̇_f = Σ q̇_k (J1_k + 2 jq_k);
            // ½ ∂_k(ωᵀJω) = ω·(½ J1_k + jq_k) ω.
            let mut half_dj = zero;
            for e in 0..6 {
                let j1 = c::<T>(mc.j1[e]);
                let jq = at(sum::JQ + e);
                j6[e] += qk * (j1 + jq);
                jdot6[e] += qdk * (j1 + two * jq);
                half_dj += ww[e] * (half * j1 + jq);
            }
            let force = modal_force.get(k).copied().unwrap_or(zero);
            let wqd = vec3(sum::WQD);
            let gyro = two * (w0 * wqd.x + w1 * wqd.y + w2 * wqd.z);
            ws.qf[k] = force + p * (c::<T>(mc.bq) - at(sum::BHQ)) - ws.k_diag[k] * qk + half_dj + gyro;
        }
    }
    let j = ints.j0.map(c::<T>) + sym_matrix(&j6);
    let jdot_w = sym_mul(&jdot6, omega);
    ModalSums { s, j, jdot_w, qd_c_qd, crdot_qd, ct_qd, cr_qd, pressure_torque: ptq }
}

/// Right-hand side dy/dt of the state vector (Eq. 51) at time t (s).
///
/// `y`, `dydt`: (13 + 2n), [`Layout`] (the position block relative to `drive.origin`);
/// `drive.controls.modal_force`: (n) or empty.  With `drive.prescribed`, ω and ω̇ come from
/// the prescribed motion and only q responds.  Allocates nothing.
/// [`rhs_generic`] in `f64`.
/// With quasi-static coordinates ([`Model::with_quasi_static`]) their q_c is first solved
/// for ([`quasi_static_root`], from the q_c of `y`), and their rows of dy/dt are zero.
#[inline]
pub fn rhs(model: &Model, ws: &mut Workspace, t: f64, y: &[f64], drive: &Drive<'_>, dydt: &mut [f64]) -> Result<(), CoreError> {
    if model.quasi_static.is_empty() {
        return rhs_generic(model, ws, t, y, drive, dydt);
    }
    let mut root = std::mem::take(&mut ws.qs_y);
    root.copy_from_slice(y);
    let result = quasi_static_root(model, ws, t, &mut root, drive).and_then(|()| rhs_generic(model, ws, t, &root, drive, dydt));
    ws.qs_y = root;
    result?;
    let lay = model.layout();
    for &k in &model.quasi_static {
        dydt[lay.q().start + k] = 0.0;
        dydt[lay.qdot().start + k] = 0.0;
    }
    Ok(())
}

/// Largest Newton iterations of [`quasi_static_root`].
const QUASI_STATIC_ITERATIONS: usize = 30;

/// Put the quasi-static coordinates of `y` at their root: q̇_c = 0 and q_c such that the
/// full model's q̈_c vanishes, i.e. the c rows of the mass system (Eq. 26) with q̈_c = 0,
/// `Q_f,c(q) − C_t,cᵀ a_b − C_r,cᵀ ω̇ = 0`: the restoring force g_c(q) (§14) balances the
/// applied and inertial forces, the rigid and dynamic accelerations being those of the
/// system without q̈_c (docs/formulation.md §14, "Quasi-static corrections").  Newton from
/// the q_c of `y`, the matrix by forward differences (step 1e-7 of each coordinate's
/// fitted range, or of 1 where that is not finite), to a step below 1e-12 of it.  Does nothing without quasi-static
/// coordinates.  Allocates nothing.
pub fn quasi_static_root(model: &Model, ws: &mut Workspace, t: f64, y: &mut [f64], drive: &Drive<'_>) -> Result<(), CoreError> {
    let qs = &model.quasi_static;
    let m = qs.len();
    if m == 0 {
        return Ok(());
    }
    let lay = model.layout();
    let fitted = model.body.nonlinear().expect("quasi-static coordinates need a nonlinear body (Model::with_quasi_static)").fitted_range();
    // The scale of coordinate k: its fitted range, or 1 where the range is not finite.
    let scale = |k: usize| if fitted[k].is_finite() && fitted[k] > 0.0 { fitted[k] } else { 1.0 };
    for &k in qs {
        y[lay.qdot().start + k] = 0.0;
    }
    let (mut dy, mut r, mut jac, mut step) =
        (std::mem::take(&mut ws.qs_dy), std::mem::take(&mut ws.qs_r), std::mem::take(&mut ws.qs_jac), std::mem::take(&mut ws.qs_step));
    let acc = lay.qdot().start;
    let mut result = Err(CoreError::Integration { t, reason: String::new() });
    'newton: for _ in 0..QUASI_STATIC_ITERATIONS {
        if let Err(e) = rhs_generic(model, ws, t, y, drive, &mut dy) {
            result = Err(e);
            break;
        }
        for (ri, &k) in r.iter_mut().zip(qs) {
            *ri = dy[acc + k];
        }
        for (j, &kj) in qs.iter().enumerate() {
            let h = 1e-7 * scale(kj);
            let old = y[lay.q().start + kj];
            y[lay.q().start + kj] = old + h;
            let e = rhs_generic(model, ws, t, y, drive, &mut dy);
            y[lay.q().start + kj] = old;
            if let Err(e) = e {
                result = Err(e);
                break 'newton;
            }
            for (i, &ki) in qs.iter().enumerate() {
                jac[i * m + j] = (dy[acc + ki] - r[i]) / h;
            }
        }
        // The step: jac step = r by Gaussian elimination with partial pivoting (m ≤ n).
        step.copy_from_slice(&r);
        for col in 0..m {
            let pivot = (col..m).max_by(|&a, &b| jac[a * m + col].abs().total_cmp(&jac[b * m + col].abs())).unwrap_or(col);
            if !(jac[pivot * m + col].abs() > 0.0) || !jac[pivot * m + col].is_finite() {
                result = Err(CoreError::Integration { t, reason: format!("the quasi-static coordinates {qs:?} have a singular Newton matrix (their restoring force does not depend on them)") });
                break 'newton;
            }
            if pivot != col {
                for c in 0..m {
                    jac.swap(col * m + c, pivot * m + c);
                }
                step.swap(col, pivot);
            }
            for row in col + 1..m {
                let f = jac[row * m + col] / jac[col * m + col];
                for c in col..m {
                    jac[row * m + c] -= f * jac[col * m + c];
                }
                step[row] -= f * step[col];
            }
        }
        for row in (0..m).rev() {
            let mut v = step[row];
            for c in row + 1..m {
                v -= jac[row * m + c] * step[c];
            }
            step[row] = v / jac[row * m + row];
        }
        let mut converged = true;
        for (&k, &d) in qs.iter().zip(step.iter()) {
            y[lay.q().start + k] -= d;
            converged &= d.abs() <= 1e-12 * scale(k);
        }
        if !y[lay.q()].iter().all(|v| v.is_finite()) {
            break;
        }
        if converged {
            result = Ok(());
            break;
        }
    }
    if let Err(CoreError::Integration { reason, .. }) = &mut result {
        if reason.is_empty() {
            *reason = format!(
                "the quasi-static coordinates {qs:?} found no root in {QUASI_STATIC_ITERATIONS} Newton iterations (q = {:?}; their restoring force may have no equilibrium for these loads)",
                &y[lay.q()]
            );
        }
    }
    (ws.qs_dy, ws.qs_r, ws.qs_jac, ws.qs_step) = (dy, r, jac, step);
    result
}

/// The held probe forces of the controls as point forces at their nodes (Eqs. 19-22 at the
/// current q): their Ψᵀ f added to `modal`, their resultant force and torque at O returned.
/// Out of line and apart from the loads' accumulator: written inline, its call with that
/// accumulator cost every evaluation, probe forces or not, about 35 instructions of
/// `rhs_generic`'s code (docs/performance.md, "Against the round's start").
#[inline(never)]
fn probe_force_terms<T: Real>(model: &Model, n: usize, q: &[T], forces: &[Vector3<T>], modal: &mut [T]) -> (Vector3<T>, Vector3<T>) {
    let mut out = GeneralisedForce { force: Vector3::zeros(), torque: Vector3::zeros(), modal };
    for ((_, node), f) in model.probe_terms().iter().zip(forces) {
        node.generalised_force(n, q, *f, false, &mut out);
    }
    (out.force, out.torque)
}

/// The right-hand side of Eq. 51 in any scalar [`Real`]: `f64` for simulation ([`rhs`]), a
/// dual number for its exact derivatives (the Jacobians of [`crate::linear`]).  The one
/// definition of the equations of motion.
pub fn rhs_generic<T: PairSums>(model: &Model, ws: &mut Workspace<T>, t: f64, y: &[T], drive: &Drive<'_, T>, dydt: &mut [T]) -> Result<(), CoreError> {
    let ints = &model.ints;
    let n = ints.n;
    let lay = Layout::new(n);
    let lam = &y[lay.quaternion()];
    let a = attitude_matrix(lam);
    let pos = cv::<T>(&drive.origin) + vec3_at(y, lay.position());
    let q = &y[lay.q()];
    let qd = &y[lay.qdot()];
    let controls = drive.controls;
    let (omega, prescribed) = match drive.prescribed {
        Some(p) => {
            let (w, wd) = prescribed::angular(p, t)?;
            let acc = p.acceleration(t)?;
            (cv(&w), Some((cv(&wd), cv(&acc))))
        }
        None => (vec3_at(y, lay.omega()), None),
    };

    // Uniform solar pressure (Eqs. 54-55): its level, which also drives the stiffness table
    // (the first pressure load); its generalised forces come out of the modal pass.
    let mut pressure = T::zero();
    for (idx, load) in model.loads.iter().enumerate() {
        if let LoadTerm::Pressure(law) = load {
            let p = law.pressure(&a, &pos);
            if let Some(st) = &model.stiffness {
                if st.pressure_load == idx {
                    // Eq. 54 turns negative when the back of the film is lit; the film is loaded (and
                    // stiffened) by the magnitude.
                    st.table.interpolate_into(p.abs() / c(st.reference_pressure), &mut ws.k_diag);
                }
            }
            pressure += p;
        }
    }

    let ModalSums { s, j, jdot_w, qd_c_qd, crdot_qd, ct_qd, cr_qd, pressure_torque } =
        modal_pass(ints, ws, q, qd, &omega, &controls.modal_force, pressure);
    // Nonlinear formulation: the restoring force g(q) = ∂V/∂q beyond its linear part
    // Ω² q (docs/formulation.md §14).
    if let Some(r) = &ints.restoring {
        r.subtract(q, &mut ws.mono2, &mut ws.mono3, &mut ws.qf);
    }
    // Modal viscous damping (not in the paper): −2 ζ_k Ω_k q̇_k with the current Ω_k.
    if let Some(zeta) = &model.damping {
        for ((f, &z), (&k, &v)) in ws.qf.iter_mut().zip(zeta).zip(ws.k_diag.iter().zip(qd)) {
            *f -= c::<T>(2.0 * z) * k.sqrt() * v;
        }
    }

    // Generalised external forces (Eqs. 19-21): pressure, point forces, held controls.
    let mut gf = GeneralisedForce {
        force: controls.force + cv::<T>(&ints.a0) * pressure,
        torque: controls.torque + pressure_torque * pressure,
        modal: &mut ws.qf,
    };
    for load in &model.loads {
        load.accumulate(ints, &a, &pos, q, &mut gf);
    }
    // Held forces at the probe nodes (tip vanes): point forces of the controls.
    if !controls.probe_forces.is_empty() {
        let (probe_force, probe_torque) = probe_force_terms(model, n, q, &controls.probe_forces, &mut *gf.modal);
        gf.force += probe_force;
        gf.torque += probe_torque;
    }
    let (force, torque) = (gf.force, gf.torque);

    // Q_t (Eq. 35), Q_r (Eq. 36) in the body frame.
    let jw = j * omega;
    let q_t = force + qd_c_qd - omega.cross(&omega.cross(&s)) - omega.cross(&ct_qd) * c::<T>(2.0);
    let q_r = torque - omega.cross(&jw) - jdot_w - crdot_qd - omega.cross(&cr_qd);

    let (acc_b, omega_dot) = match prescribed {
        Some((wd, acc_inertial)) => {
            // Only q responds: q̈ = Q_f − C_tᵀ a_b − C_rᵀ ω̇ (M_f = I).
            let acc_b = a.transpose() * acc_inertial;
            for ((f, ct), cr) in ws.qf.iter_mut().zip(&ws.ct).zip(&ws.cr) {
                *f -= ct.dot(&acc_b) + cr.dot(&wd);
            }
            (acc_b, wd)
        }
        None => solve_mass_system(ints.mass, &s, &j, ws, q_t, q_r, t)?,
    };

    // Kinematics (Eqs. 49-53): Ṙ_O, Λ̇ = ½ Lᵀ ω, q̇; then the accelerations.
    dydt[lay.position()].copy_from_slice(&y[lay.velocity()]);
    let (l0, l1, l2, l3) = (lam[0], lam[1], lam[2], lam[3]);
    let (w1, w2, w3) = (omega.x, omega.y, omega.z);
    let dlam = &mut dydt[lay.quaternion()];
    let half = c::<T>(0.5);
    dlam[0] = half * (-l1 * w1 - l2 * w2 - l3 * w3);
    dlam[1] = half * (l0 * w1 - l3 * w2 + l2 * w3);
    dlam[2] = half * (l3 * w1 + l0 * w2 - l1 * w3);
    dlam[3] = half * (-l2 * w1 + l1 * w2 + l0 * w3);
    let acc = a * acc_b;
    dydt[lay.velocity()].copy_from_slice(acc.as_slice());
    dydt[lay.omega()].copy_from_slice(omega_dot.as_slice());
    // q̇ and q̈ in one loop: n is small, and a call to the library's memcpy per block (what
    // `copy_from_slice` of a run-time length becomes) costs more than the copy.
    let (head, ddq) = dydt.split_at_mut(lay.qdot().start);
    let (dq, ddq) = (&mut head[lay.q()], &mut ddq[..n]);
    for ((dq, ddq), (&qd, &qf)) in dq.iter_mut().zip(ddq.iter_mut()).zip(qd.iter().zip(&ws.qf)) {
        *dq = qd;
        *ddq = qf;
    }
    Ok(())
}

/// Solve M [a_b; ω̇; q̈] = [Q_t; Q_r; Q_f] (Eq. 26) by the Schur complement on the rigid
/// block: with M_f = I (Eq. 47), (A₆ − B Bᵀ) x = Q₆ − B Q_f, q̈ = Q_f − Bᵀ x, where
/// B = [C_t; C_r] (6 × n).  O(n) work plus the 6 × 6 solve.  q̈ is left in `ws.qf`.
fn solve_mass_system<T: Real>(
    mass: f64,
    s: &Vector3<T>,
    j: &Matrix3<T>,
    ws: &mut Workspace<T>,
    q_t: Vector3<T>,
    q_r: Vector3<T>,
    t: f64,
) -> Result<(Vector3<T>, Vector3<T>), CoreError> {
    // A₆ (Eq. 28, rigid block), then A₆ − Σ_k b_k b_kᵀ and Q₆ − Σ_k b_k Q_f,k.
    // Σ_k b_k b_kᵀ by 3 × 3 blocks (C_t C_tᵀ, C_r C_tᵀ, C_r C_rᵀ) and Σ_k b_k Q_f,k.
    let (mut tt, mut rt, mut rr) = (Matrix3::zeros(), Matrix3::zeros(), Matrix3::zeros());
    let (mut bt, mut br) = (Vector3::zeros(), Vector3::zeros());
    for ((ct, cr), &f) in ws.ct.iter().zip(&ws.cr).zip(&ws.qf) {
        tt += ct * ct.transpose();
        rt += cr * ct.transpose();
        rr += cr * cr.transpose();
        bt += ct * f;
        br += cr * f;
    }
    // The 6 × 6 system [[A, Bᵀ], [B, C]] [x_t; x_r] = [r_t; r_r] with A = m I − C_t C_tᵀ,
    // B = S̃ − C_r C_tᵀ, C = J − C_r C_rᵀ, by block elimination: A and its Schur complement
    // S = C − B A⁻¹ Bᵀ are inverted in closed form (nalgebra's 3 × 3 `try_inverse`, one
    // division each).  M is positive definite exactly when A and S are, which Sylvester's
    // criterion decides from their leading minors (the 6 × 6 Cholesky's rule, and its
    // error).  Faster than that Cholesky at small n, whose six square roots and divisions
    // run one after the other (docs/performance.md).
    let a = Matrix3::from_diagonal_element(c(mass)) - tt;
    let b = s.cross_matrix() - rt;
    let a_inv = positive_definite_inverse(&a).ok_or(CoreError::SingularMass { t })?;
    let a_inv_bt = a_inv * b.transpose();
    let schur = j - rr - b * a_inv_bt;
    let s_inv = positive_definite_inverse(&schur).ok_or(CoreError::SingularMass { t })?;
    let a_inv_rt = a_inv * (q_t - bt);
    // x_r = S⁻¹ (r_r − B A⁻¹ r_t), x_t = A⁻¹ r_t − A⁻¹ Bᵀ x_r.
    let xr = s_inv * (q_r - br - b * a_inv_rt);
    let xt = a_inv_rt - a_inv_bt * xr;
    for ((ct, cr), f) in ws.ct.iter().zip(&ws.cr).zip(ws.qf.iter_mut()) {
        *f -= ct.dot(&xt) + cr.dot(&xr);
    }
    Ok((xt, xr))
}

/// The inverse of a symmetric 3 × 3 matrix if it is positive definite (Sylvester's criterion:
/// its leading principal minors are positive), else `None`.
#[inline]
fn positive_definite_inverse<T: Real>(m: &Matrix3<T>) -> Option<Matrix3<T>> {
    let minor2 = m[(0, 0)] * m[(1, 1)] - m[(0, 1)] * m[(1, 0)];
    if !(m[(0, 0)] > T::zero() && minor2 > T::zero() && m.determinant() > T::zero()) {
        return None;
    }
    m.try_inverse()
}

/// The blocks S_f, J_f of M(q) (Eqs. 31, 34); C_t, C_r are left in the workspace.
fn mass_terms(model: &Model, ws: &mut Workspace, q: &[f64], qd: Option<&[f64]>) -> ModalSums<f64> {
    let zeros = std::mem::take(&mut ws.zeros);
    let sums = modal_pass(&model.ints, ws, q, qd.unwrap_or(&zeros), &Vector3::zeros(), &[], 0.0);
    ws.zeros = zeros;
    sums
}

/// The (6+n) × (6+n) mass matrix M(q) of Eq. 28, row-major, for diagnostics and tests
/// (the right-hand side never forms it).
pub fn mass_matrix(model: &Model, ws: &mut Workspace, q: &[f64]) -> Vec<f64> {
    let n = model.ints.n;
    let d = 6 + n;
    let ModalSums { s, j, .. } = mass_terms(model, ws, q, None);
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

/// Energy and momenta of a state (docs/formulation.md §5) at time t (s): `y` (13 + 2n) as
/// for [`rhs`] (position relative to `drive.origin`; ω from `drive.prescribed` when given;
/// the controls do not enter).  Uses the body's constant Ω² for the strain energy unless
/// `k_diag` (n) is given.  Allocates nothing.
pub fn invariants(model: &Model, ws: &mut Workspace, t: f64, y: &[f64], drive: &Drive<'_>, k_diag: Option<&[f64]>) -> Result<Invariants, CoreError> {
    let lay = model.layout();
    let a = attitude_matrix(&y[lay.quaternion()]);
    let pos = drive.origin + vec3_at(y, lay.position());
    let vel = vec3_at(y, lay.velocity());
    let omega = match drive.prescribed {
        Some(p) => p.omega(t)?,
        None => vec3_at(y, lay.omega()),
    };
    let q = &y[lay.q()];
    let qd = &y[lay.qdot()];
    let ModalSums { s, j, ct_qd, cr_qd, .. } = mass_terms(model, ws, q, Some(qd));
    let vb = a.transpose() * vel;
    // P = ∂T/∂V_b, H = ∂T/∂ω (body components).
    let p = model.ints.mass * vb + omega.cross(&s) + ct_qd;
    let h = s.cross(&vb) + j * omega + cr_qd;
    let qd2: f64 = qd.iter().map(|v| v * v).sum();
    let kinetic = 0.5 * (vb.dot(&p) + omega.dot(&h) + vb.dot(&ct_qd) + omega.dot(&cr_qd) + qd2);
    // ½ vᵀ M v = ½ (V_b·P + ω·H + q̇·(C_tᵀV_b + C_rᵀω + q̇)); the V_b·C_t q̇ and ω·C_r q̇
    // cross terms appear once in P, H and once in the flexible row.
    let kd = k_diag.unwrap_or(&model.k_base);
    let mut strain: f64 = kd.iter().zip(q).map(|(k, qk)| 0.5 * k * qk * qk).sum();
    if let Some(r) = &model.ints.restoring {
        strain += r.energy(q);
    }
    let lin = a * p;
    Ok(Invariants { energy: kinetic + strain, linear_momentum: lin, angular_momentum: pos.cross(&lin) + a * h })
}
