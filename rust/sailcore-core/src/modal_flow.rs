//! The linear part of the equations of motion that [`Method::Lawson45`](crate::Method)
//! propagates exactly: the free-free elastic oscillators of the undeformed body at rest,
//! with the rigid-body reaction they drive (docs/formulation.md, "The Lawson integrator").
//!
//! Linearised about q = 0, q̇ = 0, ω = 0 at the attitude Λ₀ of the step's start, the mass
//! system (Eq. 26) under the elastic force −K q alone gives
//!
//! ```text
//! [a_b; ω̇; q̈] = −M₀⁻¹ [0; 0; K q]:   q̈ = −D K q,  [a_b; ω̇] = P q,
//! D = (M₀⁻¹)_ff = (I − B₀ᵀ A₆⁻¹ B₀)⁻¹,   P = −(M₀⁻¹)_rf K,
//! ```
//!
//! (B₀ = [G; C_r0], A₆ the rigid block of M₀): the elastic modes of the free body, whose
//! frequencies are above the hub-fixed Ω because the hub recoils.  With the kinematics
//! Ṙ_O = V, Λ̇ = ½ L(Λ₀)ᵀ ω, V̇ = A(Λ₀) a_b, the linear part is
//!
//! ```text
//! L = [[R, C], [0, F]],  rigid (R_O, Λ, V, ω), modal (q, q̇),
//! F = [[0, I], [−D K, 0]],  C: q ↦ (A₀ P_t q, P_r q),  R: (V, ω) ↦ (V, ½ L(Λ₀)ᵀ ω),  R² = 0.
//! ```
//!
//! D K = V diag(μ) V⁻¹ with V = L_D U from the symmetric eigenproblem of L_Dᵀ K L_D
//! (D = L_D L_Dᵀ): n uncoupled oscillators of frequency √μ_j.  Their flow and φ-functions
//! are closed forms in cos, sin, and since R² = 0 the flow of L is, for any τ,
//!
//! ```text
//! e^{τL} x = [x_r + τ R x_r + C (τφ1(τF) x_m) + R C (τ²φ2(τF) x_m);  e^{τF} x_m],
//! τφ1(τL) f = [τ f_r + τ²/2 R f_r + C (τ²φ2(τF) f_m) + R C (τ³φ3(τF) f_m);  τφ1(τF) f_m],
//! ```
//!
//! which [`ModalFlow::flow`] evaluates in O(n²) (two changes of basis).  With a prescribed
//! motion only q responds, to −K q: D = I, P = 0.  Damping, the geometric and pressure
//! stiffness, the gyroscopic terms, the attitude dependence within a step and everything
//! quadratic stay in the nonlinear remainder the integrator samples.

use nalgebra::{DMatrix, Matrix3};
use sailcore_ode::LinearFlow;

use crate::dynamics::{mass_matrix, Workspace};
use crate::layout::Layout;
use crate::scalar::attitude_matrix;
use crate::error::CoreError;
use crate::model::Model;

/// The exact flow of the linear part L of a model's equations (module docs).
#[derive(Clone, Debug)]
pub struct ModalFlow {
    lay: Layout,
    /// V and V⁻¹ (n × n, row-major): q = V η.
    v: Vec<f64>,
    v_inv: Vec<f64>,
    /// μ_j = ω_j² of the free-free oscillators (n).
    mu: Vec<f64>,
    /// P V (6 × n, row-major): (a_b, ω̇) per unit η.
    pv: Vec<f64>,
    /// P (6 × n) and D K (n × n), row-major, for `apply`.
    p: Vec<f64>,
    dk: Vec<f64>,
    /// A(Λ₀) and ½ L(Λ₀)ᵀ (4 × 3) of the current step.
    a0: Matrix3<f64>,
    g0: [[f64; 3]; 4],
    /// Scratch (n each): η, ζ, a, b, u1, u2.
    scratch: Vec<f64>,
    /// The oscillator coefficients of the last [`CACHED_TAUS`] step fractions τ (a step of
    /// LAWSON45 asks for twelve, a fixed step the same eleven every time): τ's bits, and
    /// `oscillator(μ_j, τ)` per mode (n), filled round-robin.
    taus: [u64; CACHED_TAUS],
    coefficients: Vec<[f64; 5]>,
    next_slot: usize,
}

/// The number of step fractions τ whose oscillator coefficients [`ModalFlow`] keeps.
const CACHED_TAUS: usize = 16;

/// `out = M x` for a row-major (rows × x.len()) matrix.  Four rows at a time, each summed
/// in its own order from the left (the same sums as one row at a time, bit for bit), so
/// that four independent chains of adds hide the latency of one.
#[inline]
fn matvec(m: &[f64], x: &[f64], out: &mut [f64]) {
    let cols = x.len();
    let mut rows = m.chunks_exact(4 * cols);
    let mut outs = out.chunks_exact_mut(4);
    for (o, four) in (&mut outs).zip(&mut rows) {
        let (r0, rest) = four.split_at(cols);
        let (r1, rest) = rest.split_at(cols);
        let (r2, r3) = rest.split_at(cols);
        let mut acc = [-0.0f64; 4];
        for j in 0..cols {
            let xj = x[j];
            acc[0] += r0[j] * xj;
            acc[1] += r1[j] * xj;
            acc[2] += r2[j] * xj;
            acc[3] += r3[j] * xj;
        }
        o.copy_from_slice(&acc);
    }
    for (o, row) in outs.into_remainder().iter_mut().zip(rows.remainder().chunks_exact(cols)) {
        *o = row.iter().zip(x).map(|(a, b)| a * b).sum();
    }
}

/// The coefficients of one oscillator of frequency² `mu` over τ: (cos θ, S1, C2, S3, C4)
/// with θ = √mu τ, S1 = sin θ/ω, C2 = (1 − cos θ)/ω², S3 = (θ − sin θ)/ω³,
/// C4 = (θ²/2 − 1 + cos θ)/ω⁴ (τ, τ²/2, τ³/6, τ⁴/24 as ω → 0); their series below |θ| = 1.
#[inline]
fn oscillator(mu: f64, tau: f64) -> [f64; 5] {
    let w = mu.max(0.0).sqrt();
    let th = w * tau;
    let (s, c) = th.sin_cos();
    if th.abs() >= 1.0 {
        let w2 = w * w;
        let half = (0.5 * th).sin() / w;
        [c, s / w, 2.0 * half * half, (th - s) / (w2 * w), (0.5 * th * th - 1.0 + c) / (w2 * w2)]
    } else {
        // Σ_k (−θ²)^k / (2k + m)!, m = 1..4, to 12 terms (θ^24/24! < 1e-23).
        let x = -th * th;
        let mut out = [c, 0.0, 0.0, 0.0, 0.0];
        let mut fact = [1.0, 2.0, 6.0, 24.0]; // m! for m = 1..4
        let mut pow = 1.0;
        for k in 0..12 {
            for m in 0..4 {
                out[m + 1] += pow / fact[m];
            }
            pow *= x;
            for (m, f) in fact.iter_mut().enumerate() {
                let j = (2 * k + m + 1) as f64;
                *f *= (j + 1.0) * (j + 2.0);
            }
        }
        let mut tp = tau;
        for v in &mut out[1..] {
            *v *= tp;
            tp *= tau;
        }
        out
    }
}

impl ModalFlow {
    /// The linear part of `model`'s equations (of free motion, or, with `prescribed`, of
    /// the modal response to a prescribed motion), at the identity attitude until
    /// [`prepare`](LinearFlow::prepare).  O((6 + n)³) once.
    pub fn new(model: &Model, ws: &mut Workspace, prescribed: bool) -> Result<Self, CoreError> {
        let n = model.n_modes();
        let lay = model.layout();
        let k = &model.k_base;
        let (d, p) = if prescribed {
            (DMatrix::identity(n, n), DMatrix::zeros(6, n))
        } else {
            let dim = 6 + n;
            let m0 = DMatrix::from_row_slice(dim, dim, &mass_matrix(model, ws, &vec![0.0; n]));
            let minv = m0.cholesky().ok_or(CoreError::SingularMass { t: f64::NAN })?.inverse();
            let d = minv.view((6, 6), (n, n)).into_owned();
            let p = -minv.view((0, 6), (6, n)) * DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(k));
            (d, p)
        };
        let ld = d.clone().cholesky().ok_or(CoreError::SingularMass { t: f64::NAN })?.l();
        let sym = ld.transpose() * DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(k)) * &ld;
        let eig = sym.symmetric_eigen();
        let v = &ld * &eig.eigenvectors;
        let ld_inv = ld.clone().try_inverse().ok_or(CoreError::SingularMass { t: f64::NAN })?;
        let v_inv = eig.eigenvectors.transpose() * ld_inv;
        let dk = &d * DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(k));
        let pv = &p * &v;
        let rows = |m: &DMatrix<f64>| m.transpose().as_slice().to_vec();
        Ok(ModalFlow {
            lay,
            v: rows(&v),
            v_inv: rows(&v_inv),
            mu: eig.eigenvalues.iter().map(|m| m.max(0.0)).collect(),
            pv: rows(&pv),
            p: rows(&p),
            dk: rows(&dk),
            a0: Matrix3::identity(),
            g0: [[0.0, 0.0, 0.0], [0.5, 0.0, 0.0], [0.0, 0.5, 0.0], [0.0, 0.0, 0.5]],
            scratch: vec![0.0; 6 * n],
            // NaN's bits: no τ matches until filled
            taus: [f64::NAN.to_bits(); CACHED_TAUS],
            coefficients: vec![[0.0; 5]; CACHED_TAUS * n],
            next_slot: 0,
        })
    }

    /// The cache slot holding `oscillator(μ_j, τ)` of every mode (n): found, or computed
    /// into the oldest slot (the same values either way).
    fn cached_slot(&mut self, tau: f64) -> usize {
        let n = self.mu.len();
        let slot = match self.taus.iter().position(|&b| b == tau.to_bits()) {
            Some(slot) => slot,
            None => {
                let slot = self.next_slot;
                self.next_slot = (slot + 1) % CACHED_TAUS;
                self.taus[slot] = tau.to_bits();
                for (c, &mu) in self.coefficients[slot * n..(slot + 1) * n].iter_mut().zip(&self.mu) {
                    *c = oscillator(mu, tau);
                }
                slot
            }
        };
        slot
    }

    /// The free-free frequencies √μ_j (rad/s) of the linear part, ascending.
    pub fn frequencies(&self) -> Vec<f64> {
        let mut w: Vec<f64> = self.mu.iter().map(|m| m.sqrt()).collect();
        w.sort_by(f64::total_cmp);
        w
    }
}

impl LinearFlow for ModalFlow {
    fn prepare(&mut self, _t: f64, y: &[f64]) {
        let l = &y[self.lay.quaternion()];
        self.a0 = attitude_matrix(l);
        let h = |v: f64| 0.5 * v;
        self.g0 = [[h(-l[1]), h(-l[2]), h(-l[3])], [h(l[0]), h(-l[3]), h(l[2])], [h(l[3]), h(l[0]), h(-l[1])], [h(-l[2]), h(l[1]), h(l[0])]];
    }

    fn apply(&self, x: &[f64], out: &mut [f64]) {
        let lay = self.lay;
        let (xv, xw) = (&x[lay.velocity()], &x[lay.omega()]);
        out[lay.position()].copy_from_slice(xv);
        for (o, g) in out[lay.quaternion()].iter_mut().zip(&self.g0) {
            *o = g[0] * xw[0] + g[1] * xw[1] + g[2] * xw[2];
        }
        let q = &x[lay.q()];
        let mut pq = [0.0; 6];
        matvec(&self.p, q, &mut pq);
        let acc = self.a0 * nalgebra::Vector3::new(pq[0], pq[1], pq[2]);
        out[lay.velocity()].copy_from_slice(acc.as_slice());
        out[lay.omega()].copy_from_slice(&pq[3..]);
        let (head, qdd) = out.split_at_mut(lay.qdot().start);
        head[lay.q()].copy_from_slice(&x[lay.qdot()]);
        matvec(&self.dk, q, qdd);
        qdd.iter_mut().for_each(|v| *v = -*v);
    }

    fn flow(&mut self, tau: f64, x: &[f64], f: Option<&[f64]>, out: &mut [f64]) {
        let lay = self.lay;
        let n = lay.n_modes();
        let slot = self.cached_slot(tau);
        let coefficients = &self.coefficients[slot * n..(slot + 1) * n];
        let (eta, rest) = self.scratch.split_at_mut(n);
        let (zeta, rest) = rest.split_at_mut(n);
        let (fa, rest) = rest.split_at_mut(n);
        let (fb, rest) = rest.split_at_mut(n);
        let (u1, u2) = rest.split_at_mut(n);
        matvec(&self.v_inv, &x[lay.q()], eta);
        matvec(&self.v_inv, &x[lay.qdot()], zeta);
        if let Some(f) = f {
            matvec(&self.v_inv, &f[lay.q()], fa);
            matvec(&self.v_inv, &f[lay.qdot()], fb);
        } else {
            fa.fill(0.0);
            fb.fill(0.0);
        }
        for j in 0..n {
            let mu = self.mu[j];
            let [c0, s1, c2, s3, c4] = coefficients[j];
            let (e, z, a, b) = (eta[j], zeta[j], fa[j], fb[j]);
            u1[j] = s1 * e + c2 * z + c2 * a + s3 * b;
            u2[j] = c2 * e + s3 * z + s3 * a + c4 * b;
            eta[j] = c0 * e + s1 * z + s1 * a + c2 * b;
            zeta[j] = -mu * s1 * e + c0 * z - mu * c2 * a + s1 * b;
        }
        matvec(&self.v, eta, &mut out[lay.q()]);
        matvec(&self.v, zeta, &mut out[lay.qdot()]);
        let (mut c1, mut c2) = ([0.0; 6], [0.0; 6]);
        matvec(&self.pv, u1, &mut c1);
        matvec(&self.pv, u2, &mut c2);
        let a0 = &self.a0;
        let vel1 = a0 * nalgebra::Vector3::new(c1[0], c1[1], c1[2]);
        let vel2 = a0 * nalgebra::Vector3::new(c2[0], c2[1], c2[2]);
        let zero = [0.0; 13];
        let (fr_pos, fr_quat, fr_vel, fr_w): (&[f64], &[f64], &[f64], &[f64]) = match f {
            Some(f) => (&f[lay.position()], &f[lay.quaternion()], &f[lay.velocity()], &f[lay.omega()]),
            None => (&zero[..3], &zero[..4], &zero[..3], &zero[..3]),
        };
        let (xp, xq, xv, xw) = (&x[lay.position()], &x[lay.quaternion()], &x[lay.velocity()], &x[lay.omega()]);
        let half_t2 = 0.5 * tau * tau;
        // ω-like vector the quaternion rate acts on: τ x_ω + τ²/2 f_ω + (P_r τ²φ2 ...).
        let mut wq = [0.0; 3];
        for a in 0..3 {
            out[lay.velocity().start + a] = xv[a] + tau * fr_vel[a] + vel1[a];
            out[lay.omega().start + a] = xw[a] + tau * fr_w[a] + c1[3 + a];
            out[lay.position().start + a] = xp[a] + tau * xv[a] + tau * fr_pos[a] + half_t2 * fr_vel[a] + vel2[a];
            wq[a] = tau * xw[a] + half_t2 * fr_w[a] + c2[3 + a];
        }
        for (i, g) in self.g0.iter().enumerate() {
            out[lay.quaternion().start + i] = xq[i] + tau * fr_quat[i] + g[0] * wq[0] + g[1] * wq[1] + g[2] * wq[2];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::ops::ControlFlow;
    use std::sync::Arc;

    use crate::examples::{boom_cross, BoomCross};
    use crate::{Formulation, LoadSpec, PressureLaw, PAPER_PRESSURE};
    use sailcore_ode::{Dopri5, FnSystem, Options, Stepper};

    #[test]
    fn the_closed_form_flow_is_the_flow_of_apply_for_either_sign_of_tau() {
        let body = Arc::new(boom_cross(&BoomCross { n_modes: 5, in_plane: true, ..Default::default() }).unwrap());
        let loads = [LoadSpec::SolarPressure { law: PressureLaw::Constant(PAPER_PRESSURE), reference_pressure: PAPER_PRESSURE }];
        let model = Model::new(body, Formulation::Foreshortening, &loads, None).unwrap();
        let mut ws = Workspace::new(&model);
        let dim = model.state_dim();
        for prescribed in [false, true] {
            let mut flow = ModalFlow::new(&model, &mut ws, prescribed).unwrap();
            // The free-free frequencies lie above the hub-fixed ones (the hub recoils).
            if !prescribed {
                let hub_fixed: Vec<f64> = model.k_base.iter().map(|k| k.sqrt()).collect();
                for (w, w0) in flow.frequencies().iter().zip(&hub_fixed) {
                    assert!(*w >= *w0 * (1.0 - 1e-12), "{w} < {w0}");
                }
            }
            let mut y = vec![0.0; dim];
            let quat = [0.9, 0.3, -0.2, 0.25];
            let norm = quat.iter().map(|v| v * v).sum::<f64>().sqrt();
            y[3..7].iter_mut().zip(quat).for_each(|(o, v)| *o = v / norm);
            flow.prepare(0.0, &y);
            let x: Vec<f64> = (0..dim).map(|i| ((i * 7919) % 13) as f64 / 13.0 - 0.4).collect();
            let f: Vec<f64> = (0..dim).map(|i| ((i * 104729) % 11) as f64 / 11.0 - 0.5).collect();
            for tau in [7.3, -3.1, 0.05] {
                let mut got = vec![0.0; dim];
                flow.flow(tau, &x, Some(&f), &mut got);
                let lin = flow.clone();
                let sign = tau.signum();
                let mut sys = FnSystem::new(dim, |_t, y: &[f64], dy: &mut [f64]| {
                    lin.apply(y, dy);
                    for (d, fi) in dy.iter_mut().zip(&f) {
                        *d = sign * (*d + fi);
                    }
                });
                let mut rk = Dopri5::new(dim, Options::with_tol(1e-13, 1e-15)).unwrap();
                rk.init(0.0, &x).unwrap();
                let mut want = vec![0.0; dim];
                rk.integrate(&mut sys, tau.abs(), &[tau.abs()], |_, _, y| {
                    want.copy_from_slice(y);
                    ControlFlow::Continue(())
                })
                .unwrap();
                let scale = want.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                for (i, (g, w)) in got.iter().zip(&want).enumerate() {
                    assert!((g - w).abs() <= 1e-10 * scale, "prescribed {prescribed}, tau {tau}, component {i}: {g} vs {w}");
                }
            }
        }
    }

    #[test]
    fn the_oscillator_coefficients_are_continuous_at_the_series_switch_and_right_for_small_and_zero_frequency() {
        for &tau in &[0.7f64, -0.7, 3.0] {
            // Just below the switch the series must equal the closed forms (which lose at
            // most ~2 digits at |θ| = 1).
            let w = 0.999 / tau.abs();
            let th = w * tau;
            let closed = [th.cos(), th.sin() / w, (1.0 - th.cos()) / (w * w), (th - th.sin()) / w.powi(3), (0.5 * th * th - 1.0 + th.cos()) / w.powi(4)];
            let series = oscillator(w * w, tau);
            for (a, b) in series.iter().zip(&closed) {
                assert!((a - b).abs() <= 1e-13 * b.abs(), "{series:?} vs {closed:?}");
            }
            let zero = oscillator(0.0, tau);
            let expect = [1.0, tau, tau * tau / 2.0, tau.powi(3) / 6.0, tau.powi(4) / 24.0];
            for (a, b) in zero.iter().zip(&expect) {
                assert!((a - b).abs() <= 1e-15 * b.abs());
            }
        }
    }
}
