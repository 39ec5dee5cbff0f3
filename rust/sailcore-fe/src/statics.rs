//! Geometrically nonlinear statics with the hub fixed.
//!
//! Newton's method with pseudo-transient continuation (Kelley & Keyes 1998): each correction
//! solves `(K_T + μ M) Δu = R(u)` with the lumped mass `M` and a regularisation `μ` (1/s²)
//! updated by switched evolution relaxation, `μ ← μ ‖R_k‖/‖R_{k−1}‖`, and set to zero once
//! small.  `μ M` changes only the iteration matrix, never the residual: a converged state is
//! an exact equilibrium of the true internal forces.  A backtracking line search on `‖R‖`
//! and adaptive load increments (halved on failure, grown after easy increments) make it
//! robust from the flat, stress-free, out-of-plane-singular start.

use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Llt, SymbolicLlt};
use faer::prelude::Reborrow;
use faer::{Mat, Side};

use sailcore_core::InterruptHandle;

use crate::assembly::{Assembly, Counts};
use crate::error::{FeError, Result};
use crate::model::Model;

/// Progress sink: receives one line per increment.
pub type Progress<'a> = Option<&'a (dyn Fn(&str) + Sync)>;

/// Solver settings.
#[derive(Clone, Copy, Debug)]
pub struct StaticOptions {
    /// Convergence: ‖R_free‖₂ ≤ `tolerance` (N).
    pub tolerance: f64,
    /// Newton iterations per increment before the increment is halved.
    pub max_iterations: usize,
    /// Initial continuation regularisation μ0, 1/s².
    pub initial_regularization: f64,
    /// μ below this (relative to μ0) is dropped: plain Newton.
    pub regularization_floor: f64,
    /// Initial number of load increments of a ramped step.
    pub increments: usize,
    /// Smallest increment as a fraction of the step.
    pub min_increment: f64,
}

impl Default for StaticOptions {
    fn default() -> Self {
        StaticOptions {
            tolerance: 1e-9,
            max_iterations: 40,
            initial_regularization: 1.0,
            regularization_floor: 1e-9,
            increments: 10,
            min_increment: 1e-4,
        }
    }
}

/// What one static step did.
#[derive(Clone, Debug, Default)]
pub struct StaticReport {
    /// Step name.
    pub step: String,
    /// Accepted load increments.
    pub increments: usize,
    /// Newton iterations in all (including failed increments).
    pub iterations: usize,
    /// Final ‖R_free‖₂, N.
    pub residual_norm: f64,
    /// Final ‖R_free‖∞, N.
    pub residual_max: f64,
    /// ‖F_ext,free‖₂ at the end of the step, N.
    pub load_norm: f64,
    /// Regularisation μ of the last accepted iteration (0: plain Newton).
    pub final_regularization: f64,
    /// Cable states at the solution.
    pub counts: Counts,
}

/// Scratch and factorisation shared by the Newton iterations.
pub struct Solver<'m> {
    model: &'m Model,
    /// The model's pattern.
    pub asm: &'m Assembly,
    symbolic: SymbolicLlt<usize>,
    mass_free: Vec<f64>,
    f_int: Vec<f64>,
    k_vals: Vec<f64>,
    /// Follower pressure of a step at load factor 1, Pa (0: none).
    pub follower_pressure: f64,
    follower_now: f64,
    /// Cancellation hook polled before every Newton iteration and every eigensolver
    /// (Lanczos) iteration; when it fires the step fails with [`FeError::Interrupted`].
    pub interrupt: Option<InterruptHandle>,
    /// Set by `equilibrate` when it stopped for the hook.
    interrupted: bool,
}

/// `R_free = (F_ext − F_int)` on free dofs.
fn residual(asm: &Assembly, f_ext: &[f64], f_int: &[f64], r: &mut [f64]) {
    for (i, &d) in asm.free_dofs.iter().enumerate() {
        r[i] = f_ext[d] - f_int[d];
    }
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

impl<'m> Solver<'m> {
    /// Symbolic factorisation of the pattern (AMD ordering), done once.
    pub fn new(model: &'m Model, asm: &'m Assembly) -> Result<Self> {
        let symbolic = SymbolicLlt::try_new(asm.symbolic.rb(), Side::Lower)
            .map_err(|e| FeError::Factorization { context: "the symbolic Cholesky analysis of the tangent's sparsity pattern (model set-up)".into(), message: format!("{e:?}") })?;
        let dm = model.dof_mass();
        let mass_free = asm.free_dofs.iter().map(|&d| dm[d]).collect();
        Ok(Solver {
            model,
            asm,
            symbolic,
            mass_free,
            f_int: vec![0.0; model.n_dof],
            k_vals: vec![0.0; asm.nnz()],
            follower_pressure: 0.0,
            follower_now: 0.0,
            interrupt: None,
            interrupted: false,
        })
    }

    /// Tangent on the free dofs at `u`, plus `shift · M` on the diagonal.
    pub fn tangent(&mut self, u: &[f64], shift: f64) -> (faer::sparse::SparseColMat<usize, f64>, Counts) {
        let counts = self.asm.evaluate(self.model, u, &mut self.f_int, Some(&mut self.k_vals));
        let mut vals = self.k_vals.clone();
        for (i, &p) in self.asm.diag.iter().enumerate() {
            vals[p] += shift * self.mass_free[i];
        }
        (self.asm.matrix(vals), counts)
    }

    /// Cholesky factor of a matrix with the model's pattern.
    pub fn factor(&self, a: &faer::sparse::SparseColMat<usize, f64>) -> std::result::Result<Llt<usize, f64>, String> {
        Llt::try_new_with_symbolic(self.symbolic.clone(), a.rb(), Side::Lower).map_err(|e| format!("{e:?}"))
    }

    /// Residual at `u` for external load `f_ext` (n_dof) into `r` (n_free); returns its norm.
    fn residual_at(&mut self, u: &[f64], f_ext: &[f64], r: &mut [f64]) -> (f64, Counts) {
        let counts = self.asm.evaluate(self.model, u, &mut self.f_int, None);
        if self.follower_now != 0.0 {
            // a follower pressure is an external force: subtract it from the internal one
            let f = crate::loads::follower_pressure(self.model, u, self.follower_now);
            self.f_int.iter_mut().zip(f).for_each(|(a, b)| *a -= b);
        }
        residual(self.asm, f_ext, &self.f_int, r);
        (norm(r), counts)
    }

    /// Newton–PTC iterations at a fixed load; `Ok(iterations)` once converged.
    fn equilibrate(&mut self, u: &mut [f64], f_ext: &[f64], opts: &StaticOptions, mu: &mut f64) -> std::result::Result<usize, (usize, f64)> {
        let n_free = self.asm.n_free();
        let mut r = vec![0.0; n_free];
        let mut r_trial = vec![0.0; n_free];
        let mut u_trial = u.to_vec();
        let (mut r_norm, _) = self.residual_at(u, f_ext, &mut r);
        for it in 0..opts.max_iterations {
            if r_norm <= opts.tolerance {
                return Ok(it);
            }
            if self.interrupt.as_ref().is_some_and(|h| h.interrupted()) {
                self.interrupted = true;
                return Err((it, r_norm));
            }
            // factor K_T + μM, raising μ until it is positive definite
            let mut attempts = 0;
            let llt = loop {
                let (a, _) = self.tangent(u, *mu);
                match self.factor(&a) {
                    Ok(l) => break l,
                    Err(_) if attempts < 12 => {
                        *mu = (*mu * 10.0).max(opts.initial_regularization * 1e-6);
                        attempts += 1;
                    }
                    Err(_) => return Err((it, r_norm)),
                }
            };
            let mut du = Mat::from_fn(n_free, 1, |i, _| r[i]);
            llt.solve_in_place(du.as_mut());
            // line search on the total potential: the directional derivative
            // s(α) = R(u + αΔ)·Δ must fall to a fraction of s(0) (Crisfield's criterion);
            // ‖R‖ itself is a poor merit here, where in-plane stiffness exceeds the
            // out-of-plane one by 1e8
            let s0: f64 = (0..n_free).map(|i| r[i] * du[(i, 0)]).sum();
            let eval = |alpha: f64, this: &mut Self, u_trial: &mut Vec<f64>, r_trial: &mut Vec<f64>| {
                u_trial.copy_from_slice(u);
                for (i, &d) in this.asm.free_dofs.iter().enumerate() {
                    u_trial[d] += alpha * du[(i, 0)];
                }
                let (t, _) = this.residual_at(u_trial, f_ext, r_trial);
                let s: f64 = (0..n_free).map(|i| r_trial[i] * du[(i, 0)]).sum();
                (t, s)
            };
            let (mut alpha, mut accepted) = (1.0, false);
            let (mut t, mut s1) = eval(1.0, self, &mut u_trial, &mut r_trial);
            if s0 > 0.0 && t.is_finite() {
                // bracket [lo, hi] with s(lo) > 0 > s(hi): regula falsi (Illinois)
                let (mut lo, mut s_lo, mut hi, mut s_hi) = (0.0, s0, 1.0, s1);
                for _ in 0..8 {
                    if s1.abs() <= 0.5 * s0 || s1 > 0.0 && alpha == 1.0 {
                        accepted = true;
                        break;
                    }
                    let next = (lo * s_hi - hi * s_lo) / (s_hi - s_lo);
                    alpha = next.clamp(0.05, 1.0);
                    (t, s1) = eval(alpha, self, &mut u_trial, &mut r_trial);
                    if !t.is_finite() {
                        break;
                    }
                    if s1 > 0.0 {
                        lo = alpha;
                        s_lo = s1;
                        s_hi *= 0.5;
                    } else {
                        hi = alpha;
                        s_hi = s1;
                        s_lo *= 0.5;
                    }
                }
                accepted = accepted || (t.is_finite() && s1.abs() < s0);
            }
            if accepted {
                u.copy_from_slice(&u_trial);
                std::mem::swap(&mut r, &mut r_trial);
                let ratio = t / r_norm;
                r_norm = t;
                // switched evolution relaxation (faster on full steps), then drop μ once
                // negligible; a damped step signals nonlinearity: keep more μ
                *mu *= if alpha == 1.0 { ratio.min(0.5) } else { 2.0 };
                if *mu < opts.regularization_floor * opts.initial_regularization {
                    *mu = 0.0;
                }
            }
            if !accepted {
                // no decrease along this direction: more continuation
                *mu = (*mu * 10.0).max(opts.initial_regularization);
            }
        }
        if r_norm <= opts.tolerance {
            Ok(opts.max_iterations)
        } else {
            Err((opts.max_iterations, r_norm))
        }
    }

    /// Solve the step `F_ext = f_base + λ f_load` for λ ramped from `lambda0` to 1, starting
    /// from `u` (updated in place).  `increments == 1` applies the load at once.
    #[allow(clippy::too_many_arguments)]
    pub fn solve_step(
        &mut self,
        step: &str,
        u: &mut [f64],
        f_base: &[f64],
        f_load: &[f64],
        lambda0: f64,
        opts: &StaticOptions,
        progress: Progress<'_>,
    ) -> Result<StaticReport> {
        let mut report = StaticReport { step: step.to_string(), ..Default::default() };
        let n_dof = self.model.n_dof;
        let mut f_ext = vec![0.0; n_dof];
        let mut lambda = lambda0;
        let mut dl = (1.0 - lambda0) / opts.increments.max(1) as f64;
        if dl <= 0.0 {
            dl = 1.0;
        }
        let mut mu = opts.initial_regularization;
        let mut u_saved = u.to_vec();
        loop {
            let target = (lambda + dl).min(1.0);
            for d in 0..n_dof {
                f_ext[d] = f_base[d] + target * f_load[d];
            }
            self.follower_now = target * self.follower_pressure;
            let mut mu_inc = mu.max(opts.initial_regularization * 1e-3);
            match self.equilibrate(u, &f_ext, opts, &mut mu_inc) {
                Ok(it) => {
                    report.iterations += it;
                    report.increments += 1;
                    lambda = target;
                    mu = mu_inc;
                    u_saved.copy_from_slice(u);
                    if let Some(p) = progress {
                        p(&format!("{step}: load factor {lambda:.4} converged in {it} iterations"));
                    }
                    if lambda >= 1.0 {
                        break;
                    }
                    if it <= 6 {
                        dl *= 1.5;
                    }
                }
                Err((it, res)) => {
                    report.iterations += it;
                    u.copy_from_slice(&u_saved);
                    if std::mem::take(&mut self.interrupted) {
                        return Err(FeError::Interrupted { step: format!("{step} (at load factor {lambda:.4}, equilibrium kept)") });
                    }
                    dl *= 0.5;
                    if let Some(p) = progress {
                        p(&format!("{step}: increment to {target:.4} failed (residual {res:.2e} N), halving"));
                    }
                    if dl < opts.min_increment {
                        return Err(FeError::NoConvergence {
                            step: step.into(),
                            load_factor: target,
                            converged_load_factor: lambda,
                            residual: res,
                            tolerance: opts.tolerance,
                            iterations: it,
                        });
                    }
                }
            }
        }
        let mut r = vec![0.0; self.asm.n_free()];
        let (rn, counts) = self.residual_at(u, &f_ext, &mut r);
        report.residual_norm = rn;
        report.residual_max = r.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        report.load_norm = norm(&self.asm.free_dofs.iter().map(|&d| f_ext[d]).collect::<Vec<_>>());
        report.final_regularization = mu;
        report.counts = counts;
        Ok(report)
    }
}
