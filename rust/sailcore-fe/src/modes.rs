//! Prestressed modes about an equilibrium: sparse shift-invert Lanczos on faer.
//!
//! With the lumped mass `M` (translations only; rotations massless) and a negative shift
//! `σ`, `K_T − σM` is SPD whenever `K_T` is positive semi-definite, so a sparse Cholesky
//! serves.  The symmetric operator `A = M^½ (K_T − σM)^{-1} M^½` has eigenvalues
//! `θ = 1/(ω² − σ)`; the largest are the lowest modes; massless dofs map to θ = 0.
//! Shapes follow as `φ = (K_T − σM)^{-1} M^½ y / θ`, so that `φᵀMφ = yᵀy = 1`.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, Ordering};

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::solvers::Solve;
use faer::matrix_free::eigen::{partial_self_adjoint_eigen, partial_self_adjoint_eigen_scratch, PartialEigenParams};
use faer::matrix_free::LinOp;
use faer::sparse::linalg::solvers::Llt;
use faer::{Col, Mat, MatMut, MatRef, Par};
use sailcore_core::InterruptHandle;

use crate::error::{FeError, Result};
use crate::model::Model;
use crate::statics::Solver;

/// Modes of the hub-fixed structure.
#[derive(Clone, Debug)]
pub struct Modes {
    /// Angular frequencies ω (n_modes), rad/s, ascending.
    pub omega: Vec<f64>,
    /// Mode shapes on all global dofs, mode-major: `shapes[k * n_dof + d]` (n_modes × n_dof);
    /// translations in m, rotations in rad, per unit modal coordinate.
    pub shapes: Vec<f64>,
    /// Number of global dofs.
    pub n_dof: usize,
}

impl Modes {
    /// Number of modes.
    pub fn n_modes(&self) -> usize {
        self.omega.len()
    }
    /// Shape of mode `k` (n_dof).
    pub fn shape(&self, k: usize) -> &[f64] {
        &self.shapes[k * self.n_dof..(k + 1) * self.n_dof]
    }
    /// Frequencies in Hz.
    pub fn frequencies_hz(&self) -> Vec<f64> {
        self.omega.iter().map(|w| w / (2.0 * std::f64::consts::PI)).collect()
    }
}

/// `A = M^½ (K − σM)^{-1} M^½` on the free dofs.  Polls the interrupt hook at every
/// application (one Lanczos iteration); once it fires, the application unwinds with the
/// [`Stop`] payload (`resume_unwind`: no panic message), which `prestressed_modes` catches
/// and turns into [`FeError::Interrupted`].
struct ShiftInvert {
    llt: Llt<usize, f64>,
    m_sqrt: Vec<f64>,
    interrupt: Option<InterruptHandle>,
    fired: AtomicBool,
}

/// The unwinding payload of an interrupted eigensolver.
struct Stop;

impl std::fmt::Debug for ShiftInvert {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ShiftInvert").field("n", &self.m_sqrt.len()).finish_non_exhaustive()
    }
}

impl LinOp<f64> for ShiftInvert {
    fn apply_scratch(&self, _rhs_ncols: usize, _par: Par) -> StackReq {
        StackReq::EMPTY
    }
    fn nrows(&self) -> usize {
        self.m_sqrt.len()
    }
    fn ncols(&self) -> usize {
        self.m_sqrt.len()
    }
    fn apply(&self, mut out: MatMut<'_, f64>, rhs: MatRef<'_, f64>, _par: Par, _stack: &mut MemStack) {
        if self.interrupt.as_ref().is_some_and(|h| h.interrupted()) {
            self.fired.store(true, Ordering::Relaxed);
            std::panic::resume_unwind(Box::new(Stop));
        }
        for j in 0..rhs.ncols() {
            for i in 0..rhs.nrows() {
                out[(i, j)] = self.m_sqrt[i] * rhs[(i, j)];
            }
        }
        self.llt.solve_in_place(out.as_mut());
        for j in 0..out.ncols() {
            for i in 0..out.nrows() {
                out[(i, j)] *= self.m_sqrt[i];
            }
        }
    }
    fn conj_apply(&self, out: MatMut<'_, f64>, rhs: MatRef<'_, f64>, par: Par, stack: &mut MemStack) {
        self.apply(out, rhs, par, stack)
    }
}

/// Settings of the eigensolver.
#[derive(Clone, Copy, Debug)]
pub struct ModeOptions {
    /// Shift frequency `f_σ` in Hz; the shift is `σ = −(2π f_σ)²`.
    pub shift_hz: f64,
    /// Extra pairs computed beyond the requested ones (for degenerate pairs).
    pub extra: usize,
    /// Krylov–Schur convergence tolerance.
    pub tolerance: f64,
    /// Seed of the start vector.
    pub seed: u64,
}

impl Default for ModeOptions {
    fn default() -> Self {
        ModeOptions { shift_hz: 1e-3, extra: 6, tolerance: 1e-11, seed: 0x5a11_c0de }
    }
}

/// A deterministic pseudo-random start vector (splitmix64).
fn start_vector(n: usize, seed: u64) -> Col<f64> {
    let mut s = seed;
    Col::from_fn(n, |_| {
        s = s.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = s;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    })
}

/// The `n_modes` lowest modes of the tangent at `u` (n_dof), hub fixed.
///
/// `n_modes` is refused ([`FeError::InvalidParameter`]) above [`MAX_MODES`](crate::MAX_MODES)
/// (the dense projected eigenproblems of Krylov–Schur grow as (4 n_modes)³), when the
/// Krylov space it needs (4 (n_modes + extra), at least n_modes + extra + 2) would not be
/// smaller than the free dofs (faer's Krylov–Schur requires it), or when its workspace
/// exceeds [`MAX_BYTES`](crate::MAX_BYTES).  A panic inside the eigensolver is mapped to
/// [`FeError::Eigen`]; the solver's interrupt hook ([`Solver::interrupt`]) is polled at
/// every Lanczos iteration ([`FeError::Interrupted`]).
pub fn prestressed_modes(model: &Model, solver: &mut Solver<'_>, u: &[f64], n_modes: usize, opts: &ModeOptions) -> Result<Modes> {
    let n_free = solver.asm.n_free();
    if n_modes > crate::MAX_MODES {
        return Err(crate::error::invalid(
            "n_modes",
            format!("at most {} (the eigensolver's dense projected problem grows as (4 n_modes)^3; more would take minutes to hours)", crate::MAX_MODES),
            n_modes,
        ));
    }
    let sigma = -(2.0 * std::f64::consts::PI * opts.shift_hz).powi(2);
    let (a, _) = solver.tangent(u, -sigma);
    let llt = solver.factor(&a).map_err(|message| FeError::Factorization {
        context: format!(
            "the shifted tangent K_T − σM of the modal step, σ = −(2π·{} Hz)² (an eigenvalue below the shift: unstable or singular equilibrium)",
            opts.shift_hz
        ),
        message,
    })?;
    let dm = model.dof_mass();
    let m_sqrt: Vec<f64> = solver.asm.free_dofs.iter().map(|&d| dm[d].sqrt()).collect();
    let n_massive = m_sqrt.iter().filter(|m| **m > 0.0).count();
    let n_req = (n_modes + opts.extra).min(n_massive);
    if n_modes > n_req {
        return Err(crate::error::invalid("n_modes", format!("at most {n_massive} (the free degrees of freedom with mass)"), n_modes));
    }
    // Krylov–Schur needs n_req < min_dim < max_dim < n_free (faer panics on a Krylov space
    // as large as the problem).
    let max_dim = (4 * n_req).max(64).min(n_free.saturating_sub(1));
    let min_dim = (2 * n_req).max(32).min(max_dim.saturating_sub(1));
    if min_dim <= n_req {
        let most = n_free.saturating_sub(opts.extra + 3).min(n_massive.saturating_sub(opts.extra));
        return Err(crate::error::invalid(
            "n_modes",
            format!("at most {most} for this model ({n_free} free dofs: the eigensolver's Krylov space of n_modes + {} + 2 vectors must be smaller than the free dofs)", opts.extra),
            n_modes,
        ));
    }
    let workspace = 8.0 * n_free as f64 * (2 * max_dim + 2) as f64 + 8.0 * 3.0 * (max_dim as f64 + 1.0).powi(2);
    if workspace > crate::MAX_BYTES as f64 {
        return Err(crate::error::invalid(
            "n_modes",
            format!("fewer modes: the eigensolver's workspace must stay within {} GiB", crate::MAX_BYTES >> 30),
            format!("{n_modes}, which needs about {workspace:.3e} bytes"),
        ));
    }
    let op = ShiftInvert { llt, m_sqrt, interrupt: solver.interrupt.clone(), fired: AtomicBool::new(false) };
    if op.interrupt.as_ref().is_some_and(|h| h.interrupted()) {
        return Err(FeError::Interrupted { step: "the eigensolver".into() });
    }
    let params = PartialEigenParams { min_dim, max_dim, ..Default::default() };
    let mut vecs = Mat::<f64>::zeros(n_free, n_req);
    let mut vals = vec![0.0; n_req];
    let v0 = start_vector(n_free, opts.seed);
    // No panic of faer's eigensolver may escape: map it to FeError::Eigen.
    let solved = catch_unwind(AssertUnwindSafe(|| {
        let req = partial_self_adjoint_eigen_scratch(&op, n_req, Par::Seq, params);
        let mut buf = MemBuffer::new(req);
        partial_self_adjoint_eigen(vecs.as_mut(), &mut vals, &op, v0.as_ref(), opts.tolerance, Par::Seq, MemStack::new(&mut buf), params)
    }));
    if op.fired.load(Ordering::Relaxed) {
        return Err(FeError::Interrupted { step: "the eigensolver".into() });
    }
    let info = solved.map_err(|payload| {
        let detail = payload.downcast_ref::<&str>().map(|s| s.to_string()).or_else(|| payload.downcast_ref::<String>().cloned()).unwrap_or_default();
        FeError::Eigen {
            context: format!("shift-invert Lanczos (Krylov–Schur, Krylov space {min_dim}..{max_dim} of {n_free} free dofs): the eigensolver failed ({detail})"),
            converged: 0,
            requested: n_modes,
        }
    })?;
    if info.n_converged_eigen < n_modes {
        return Err(FeError::Eigen {
            context: format!("shift-invert Lanczos (Krylov–Schur) at tolerance {:.1e}, shift {} Hz", opts.tolerance, opts.shift_hz),
            converged: info.n_converged_eigen,
            requested: n_modes,
        });
    }
    let n_conv = info.n_converged_eigen.min(n_req);
    // φ = (K − σM)^{-1} M^½ y / θ
    let mut phi = Mat::from_fn(n_free, n_conv, |i, k| op.m_sqrt[i] * vecs[(i, k)]);
    op.llt.solve_in_place(phi.as_mut());
    let mut order: Vec<usize> = (0..n_conv).filter(|&k| vals[k] > 0.0).collect();
    order.sort_by(|&a, &b| vals[b].partial_cmp(&vals[a]).unwrap());
    order.truncate(n_modes);
    if order.len() < n_modes {
        return Err(FeError::Eigen {
            context: format!("shift-invert Lanczos (pairs at or below the shift {} Hz discarded)", opts.shift_hz),
            converged: order.len(),
            requested: n_modes,
        });
    }
    let n_dof = model.n_dof;
    let mut shapes = vec![0.0; n_modes * n_dof];
    let mut omega = Vec::with_capacity(n_modes);
    for (k, &j) in order.iter().enumerate() {
        let theta = vals[j];
        omega.push((sigma + 1.0 / theta).max(0.0).sqrt());
        let mut mm = 0.0;
        for (i, &d) in solver.asm.free_dofs.iter().enumerate() {
            let v = phi[(i, j)] / theta;
            shapes[k * n_dof + d] = v;
            mm += dm[d] * v * v;
        }
        // exact unit modal mass with the translational lumped mass
        let s = 1.0 / mm.sqrt();
        shapes[k * n_dof..(k + 1) * n_dof].iter_mut().for_each(|v| *v *= s);
    }
    Ok(Modes { omega, shapes, n_dof })
}

/// Fix the arbitrary basis of (near-)degenerate pairs and the signs, deterministically:
/// within a pair, the first mode gets no z motion at `tip_b` (it bends the boom pair through
/// `tip_a`, as Fig. 3 of the paper), the second none at `tip_a`; then each mode is signed so
/// that its largest z translation among the tips (or, failing that, its largest entry) is
/// positive.
pub fn align(model: &Model, modes: &mut Modes, tips: &[usize], rel_gap: f64) {
    let n_dof = modes.n_dof;
    let zdof: Vec<usize> = tips.iter().map(|&t| model.dof(t, 2)).collect();
    let mut k = 0;
    while k + 1 < modes.n_modes() {
        let (w0, w1) = (modes.omega[k], modes.omega[k + 1]);
        if (w1 - w0).abs() <= rel_gap * w1.max(1e-300) && zdof.len() >= 2 {
            let a0 = modes.shapes[k * n_dof + zdof[1]];
            let a1 = modes.shapes[(k + 1) * n_dof + zdof[1]];
            let r = (a0 * a0 + a1 * a1).sqrt();
            if r > 0.0 {
                let (c, s) = (a1 / r, -a0 / r);
                for d in 0..n_dof {
                    let (p, q) = (modes.shapes[k * n_dof + d], modes.shapes[(k + 1) * n_dof + d]);
                    modes.shapes[k * n_dof + d] = c * p + s * q;
                    modes.shapes[(k + 1) * n_dof + d] = -s * p + c * q;
                }
            }
            k += 2;
        } else {
            k += 1;
        }
    }
    for k in 0..modes.n_modes() {
        let shape = &modes.shapes[k * n_dof..(k + 1) * n_dof];
        let mut best = 0.0f64;
        for &d in &zdof {
            if shape[d].abs() > best.abs() + 1e-9 * best.abs().max(1e-300) {
                best = shape[d];
            }
        }
        let scale = shape.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        if best.abs() < 1e-6 * scale {
            best = shape.iter().fold(0.0f64, |a, &v| if v.abs() > a.abs() { v } else { a });
        }
        if best < 0.0 {
            modes.shapes[k * n_dof..(k + 1) * n_dof].iter_mut().for_each(|v| *v = -*v);
        }
    }
}
