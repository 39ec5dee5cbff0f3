//! Reduced bases beyond the modes: static-correction shapes (residual flexibility) and the
//! nonlinear reduced body of implicit condensation and expansion (ICE, Hollkamp & Gordon
//! 2008).  docs/formulation.md §14 derives what is fitted; docs/validation.md holds the
//! evidence against the full model.
//!
//! All vectors live on the global dofs (n_dof, the hub's fixed ones zero); the mass `M` is
//! the lumped translational mass (rotations massless), as in [`crate::modes`].

use std::sync::Arc;
use std::time::Instant;

use faer::linalg::solvers::Solve;
use faer::Mat;
use nalgebra::{DMatrix, SymmetricEigen};
use sailcore_core::nonlinear::{monomials, permutations};
use sailcore_core::{LoadSpec, ModalBody, NodeRef, NonlinearData, PressureLaw};

use crate::assembly::Assembly;
use crate::error::{invalid, FeError, Result};
use crate::export;
use crate::loads;
use crate::model::Model;
use crate::modes::{align, prestressed_modes, ModeOptions, Modes};
use crate::params::SailParams;
use crate::sail;
use crate::statics::{Progress, Solver, StaticOptions};

/// One load pattern (n_dof, N) with the name it was asked for.
#[derive(Clone, Debug)]
pub struct Pattern {
    pub name: String,
    pub force: Vec<f64>,
}

/// The load patterns of the static-correction names of [`crate::AnalysisOptions`]:
/// `"pressure"` (uniform pressure along +z on the film), a probe name (a force along +z at
/// that node), `"inertia"` (the six rigid-acceleration patterns `M e_a` and `M (e_a × x)`,
/// a = x, y, z, at the positions `x = X + u`).
pub fn correction_patterns(model: &Model, u: &[f64], names: &[String]) -> Result<Vec<Pattern>> {
    let mut out = Vec::new();
    for (i, name) in names.iter().enumerate() {
        match name.as_str() {
            "pressure" => out.push(Pattern { name: name.clone(), force: loads::pressure(model, 1.0) }),
            "inertia" => {
                for (a, axis) in ["x", "y", "z"].iter().enumerate() {
                    let mut f = vec![0.0; model.n_dof];
                    let mut g = vec![0.0; model.n_dof];
                    for (n, &m) in model.mass.iter().enumerate() {
                        f[model.dof(n, a)] = m;
                        let x: [f64; 3] = std::array::from_fn(|c| model.nodes[n][c] + u[model.dof(n, c)]);
                        // e_a × x
                        let e = nalgebra::Vector3::ith(a, 1.0);
                        let r = e.cross(&nalgebra::Vector3::from(x));
                        for c in 0..3 {
                            g[model.dof(n, c)] = m * r[c];
                        }
                    }
                    out.push(Pattern { name: format!("inertia {axis}"), force: f });
                    out.push(Pattern { name: format!("inertia r{axis}"), force: g });
                }
            }
            probe => {
                let Some(node) = model.probe(probe) else {
                    let mut choices: Vec<&str> = vec!["pressure", "inertia"];
                    choices.extend(model.probes.iter().map(|p| p.0.as_str()));
                    return Err(invalid(&format!("static_correction[{i}]"), format!("one of {choices:?}"), format!("{probe:?}")));
                };
                let mut f = vec![0.0; model.n_dof];
                f[model.dof(node, 2)] = 1.0;
                out.push(Pattern { name: name.clone(), force: f });
            }
        }
    }
    Ok(out)
}

/// `y = K x` for the lower-stored symmetric free tangent `vals` (pattern of `asm`), x and y
/// on the free dofs.
fn sym_matvec(asm: &Assembly, vals: &[f64], x: &[f64]) -> Vec<f64> {
    let col_ptr = asm.symbolic.col_ptr();
    let row_idx = asm.symbolic.row_idx();
    let mut y = vec![0.0; x.len()];
    for j in 0..x.len() {
        for p in col_ptr[j]..col_ptr[j + 1] {
            let (i, v) = (row_idx[p], vals[p]);
            y[i] += v * x[j];
            if i != j {
                y[j] += v * x[i];
            }
        }
    }
    y
}

/// The free tangent at `u` (lower values) and its Cholesky factor.
struct Tangent {
    vals: Vec<f64>,
    llt: faer::sparse::linalg::solvers::Llt<usize, f64>,
}

fn tangent(model: &Model, solver: &mut Solver<'_>, u: &[f64]) -> Result<Tangent> {
    let mut vals = vec![0.0; solver.asm.nnz()];
    let mut f = vec![0.0; model.n_dof];
    solver.asm.evaluate(model, u, &mut f, Some(&mut vals));
    let a = solver.asm.matrix(vals.clone());
    let llt = solver.factor(&a).map_err(|message| FeError::Factorization { context: "the tangent of the static-correction solves".into(), message })?;
    Ok(Tangent { vals, llt })
}

fn solve_free(asm: &Assembly, t: &Tangent, f: &[f64], n_dof: usize) -> Vec<f64> {
    let mut x = Mat::from_fn(asm.n_free(), 1, |i, _| f[asm.free_dofs[i]]);
    t.llt.solve_in_place(x.as_mut());
    let mut out = vec![0.0; n_dof];
    for (i, &d) in asm.free_dofs.iter().enumerate() {
        out[d] = x[(i, 0)];
    }
    out
}

fn m_dot(mass: &[f64], a: &[f64], b: &[f64]) -> f64 {
    mass.iter().zip(a).zip(b).map(|((m, x), y)| m * x * y).sum()
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// `modes` (of the tangent at `u`) extended by the static responses `K_T(u)⁻¹ f` of
/// `patterns`, M-orthonormalised against the modes and each other (a response already in
/// their span is dropped), then re-solved as the Ritz problem `Vᵀ K V x = ω² x` in the span:
/// the returned basis is K- and M-orthogonal, the modes first, unchanged (to round-off),
/// then the correction coordinates in ascending Ritz frequency.  Returns the names of the
/// corrections kept.
pub fn add_static_corrections(model: &Model, solver: &mut Solver<'_>, u: &[f64], modes: &mut Modes, patterns: &[Pattern]) -> Result<Vec<String>> {
    if patterns.is_empty() {
        return Ok(Vec::new());
    }
    let n_dof = model.n_dof;
    let mass = model.dof_mass();
    let t = tangent(model, solver, u)?;
    let mut basis: Vec<Vec<f64>> = (0..modes.n_modes()).map(|k| modes.shape(k).to_vec()).collect();
    let n_kept = basis.len();
    let mut names = Vec::new();
    for p in patterns {
        let mut psi = solve_free(solver.asm, &t, &p.force, n_dof);
        let norm0 = m_dot(&mass, &psi, &psi).sqrt();
        for _ in 0..2 {
            for b in &basis {
                let c = m_dot(&mass, b, &psi);
                psi.iter_mut().zip(b).for_each(|(x, y)| *x -= c * y);
            }
        }
        let norm = m_dot(&mass, &psi, &psi).sqrt();
        if !(norm > 1e-6 * norm0) {
            continue; // already in the span (or massless)
        }
        psi.iter_mut().for_each(|x| *x /= norm);
        basis.push(psi);
        names.push(p.name.clone());
    }
    let extra = basis.len() - n_kept;
    if extra == 0 {
        return Ok(names);
    }
    // Ritz on the corrections (the modes are K-orthogonal to them: Φᵀ K ψ = Ω² Φᵀ M ψ = 0).
    let free = |v: &[f64]| -> Vec<f64> { solver.asm.free_dofs.iter().map(|&d| v[d]).collect() };
    let kv: Vec<Vec<f64>> = basis[n_kept..].iter().map(|v| sym_matvec(solver.asm, &t.vals, &free(v))).collect();
    let kr = DMatrix::from_fn(extra, extra, |i, j| {
        let vj = free(&basis[n_kept + j]);
        0.5 * (kv[i].iter().zip(&vj).map(|(a, b)| a * b).sum::<f64>() + {
            let vi = free(&basis[n_kept + i]);
            kv[j].iter().zip(&vi).map(|(a, b)| a * b).sum::<f64>()
        })
    });
    let eig = SymmetricEigen::new(kr);
    let mut order: Vec<usize> = (0..extra).collect();
    order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    let mut shapes = modes.shapes.clone();
    let mut omega = modes.omega.clone();
    let mut kept_names = Vec::new();
    for &j in &order {
        let lam = eig.eigenvalues[j];
        if !(lam > 0.0) {
            return Err(FeError::Factorization { context: "the static corrections' Ritz problem".into(), message: format!("a non-positive eigenvalue {lam:e} (the tangent is not positive definite)") });
        }
        let mut v = vec![0.0; n_dof];
        for c in 0..extra {
            let w = eig.eigenvectors[(c, j)];
            v.iter_mut().zip(&basis[n_kept + c]).for_each(|(x, y)| *x += w * y);
        }
        shapes.extend_from_slice(&v);
        omega.push(lam.sqrt());
        // name a Ritz vector after the correction it is mostly made of
        let main = (0..extra).max_by(|&a, &b| eig.eigenvectors[(a, j)].abs().total_cmp(&eig.eigenvectors[(b, j)].abs())).unwrap_or(0);
        kept_names.push(names[main].clone());
    }
    modes.shapes = shapes;
    modes.omega = omega;
    Ok(kept_names)
}

/// Settings of [`nonlinear_body`].
#[derive(Clone, Debug)]
pub struct NonlinearOptions {
    /// Modes of the pretensioned, hub-fixed sail kept as coordinates (besides the static
    /// corrections of the loads).
    pub n_modes: usize,
    /// Add the rigid z-acceleration (inertia relief) correction when a pressure is among the
    /// loads: the free sail's acceleration under the pressure loads it like a pressure on its
    /// masses.
    pub inertia_correction: bool,
    /// Add, for each point force, the rigid angular-acceleration pattern `M (a × x)` about
    /// the axis a of its torque about the hub (the rotational inertia relief it drives).
    pub rotational_inertia_correction: bool,
    /// The fit's reach: load cases go to `amplitude` times the reference loads (their
    /// linear modal response), since a dynamic response overshoots its static one about
    /// twice.
    pub amplitude: f64,
    /// Each coordinate is sampled to at least this fraction of the largest coordinate's
    /// sampled displacement (so coordinates the reference loads barely excite still have a
    /// fitted range).
    pub floor: f64,
    /// Apply only modal load patterns, `M V f` (the dual of q = Vᵀ M u): every static
    /// solution is then a point of the condensed manifold (the other dofs at their energy
    /// minimum for the given q) and the restoring force is f itself; the loads' own patterns
    /// enter through their projection `M V Vᵀ F`.  With `false`, the loads' patterns and
    /// `K V a` are applied as they are.
    pub modal_patterns: bool,
    /// Keep only the modes that the loads (and their corrections) excite: of the `n_modes`
    /// lowest (a degenerate pair cut by `n_modes` completed and aligned with the tips
    /// first), those whose linear response to every pattern is below 1e-6 of the largest
    /// are dropped (the paper's tip-3 force drives the tilt about y, never the one about x).
    pub excited_modes_only: bool,
    /// Add, with a pressure among the loads, the static response to equal forces along z at
    /// the four boom tips (the symmetric boom-tip shape: the booms' own bending under the
    /// film's pull at their tips, which the pressure and its mode leave out).
    pub boom_tip_correction: bool,
    /// Combined rays: each load other than the pressure (±) on top of the pressure
    /// at 1 and 2 × its level, in five steps to `amplitude` × its level, so the couplings are
    /// fitted where the loads act together.
    pub combined_rays: bool,
    /// Static solver of the load cases.
    pub statics: StaticOptions,
    /// Eigensolver of the modes.
    pub modes: ModeOptions,
}

impl Default for NonlinearOptions {
    fn default() -> Self {
        NonlinearOptions {
            n_modes: 3,
            inertia_correction: true,
            rotational_inertia_correction: true,
            amplitude: 2.5,
            floor: 0.2,
            modal_patterns: false,
            excited_modes_only: true,
            boom_tip_correction: false,
            combined_rays: true,
            statics: StaticOptions { increments: 1, initial_regularization: 1e-5, ..Default::default() },
            modes: ModeOptions::default(),
        }
    }
}

/// One static solution of the fit: its load (n_dof), displacement from the pretensioned
/// state (n_dof) and modal coordinates q = Vᵀ M u (n).
#[derive(Clone, Debug)]
pub struct Sample {
    pub case: String,
    pub force: Vec<f64>,
    pub u: Vec<f64>,
    pub q: Vec<f64>,
}

/// What [`nonlinear_body`] produced.
#[derive(Clone, Debug)]
pub struct NonlinearFit {
    /// The body: the pretensioned sail's nodes, the basis, its Ritz frequencies, the
    /// expansion, the restoring force and the fitted range.
    pub body: Arc<ModalBody>,
    /// What each coordinate is: "mode 1", ..., or the correction it stands for.
    pub coordinates: Vec<String>,
    /// The static solutions the fit used.
    pub samples: Vec<Sample>,
    /// RMS over the samples of the restoring-force fit's residual, relative to the RMS of
    /// the modal forces.
    pub force_residual: f64,
    /// RMS of the expansion's residual over the translational dofs, relative to the RMS of
    /// the displacements.
    pub expansion_residual: f64,
    /// Wall-clock seconds: modes and corrections, static solves, fit.
    pub timings: [f64; 3],
}

/// The reference level of each load as an n_dof pattern (pressure along +z on the film at
/// its constant or reference level; point forces as given, follower or not).
pub fn load_patterns(model: &Model, loads_: &[LoadSpec]) -> Result<Vec<Pattern>> {
    loads_
        .iter()
        .enumerate()
        .map(|(i, l)| match l {
            LoadSpec::SolarPressure { law, reference_pressure } => {
                let p = match law {
                    PressureLaw::Constant(p) => *p,
                    PressureLaw::Varying { .. } => *reference_pressure,
                };
                if !(p.is_finite() && p != 0.0) {
                    return Err(invalid(&format!("loads[{i}].pressure"), "a finite, non-zero pressure (Pa) to fit over", p));
                }
                Ok(Pattern { name: "pressure".into(), force: loads::pressure(model, p) })
            }
            LoadSpec::PointForce { node, force, .. } => {
                let index = match node {
                    NodeRef::Index(k) if *k < model.n_nodes() => *k,
                    NodeRef::Probe(name) => model.probe(name).ok_or_else(|| invalid(&format!("loads[{i}].probe"), format!("one of {:?}", model.probes.iter().map(|p| &p.0).collect::<Vec<_>>()), format!("{name:?}")))?,
                    NodeRef::Index(k) => return Err(invalid(&format!("loads[{i}].node"), format!("a node index < {}", model.n_nodes()), k)),
                };
                if !(force.iter().all(|v| v.is_finite()) && force.norm() > 0.0) {
                    return Err(invalid(&format!("loads[{i}].force"), "a finite, non-zero force in N to fit over", format!("{force:?}")));
                }
                let mut f = vec![0.0; model.n_dof];
                for a in 0..3 {
                    f[model.dof(index, a)] = force[a];
                }
                let name = match node {
                    NodeRef::Probe(p) => p.clone(),
                    NodeRef::Index(k) => format!("node {k}"),
                };
                Ok(Pattern { name, force: f })
            }
        })
        .collect()
}

fn monomial(q: &[f64], m: &[usize]) -> f64 {
    m.iter().map(|&i| q[i]).product()
}

/// ∂(q^m)/∂q_i.
fn monomial_derivative(q: &[f64], m: &[usize], i: usize) -> f64 {
    let mut total = 0.0;
    for p in 0..m.len() {
        if m[p] == i {
            total += m.iter().enumerate().filter(|&(r, _)| r != p).map(|(_, &j)| q[j]).product::<f64>();
        }
    }
    total
}

/// Number of distinct orderings of a sorted index tuple.
fn orderings(m: &[usize]) -> f64 {
    permutations(m).len() as f64
}

/// Least squares `min ‖A x − b‖` by SVD (tiny singular values dropped), x per column of b.
fn least_squares(a: &DMatrix<f64>, b: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    let svd = a.clone().svd(true, true);
    let smax = svd.singular_values.iter().fold(0.0f64, |m, v| m.max(*v));
    svd.solve(b, 1e-12 * smax).map_err(|e| FeError::Factorization { context: "the least-squares fit of the nonlinear body".into(), message: e.to_string() })
}

/// The modes of the nonlinear body's basis: the `n_modes` lowest hub-fixed modes of the
/// pretensioned state `u0` (one more when `n_modes` cuts a degenerate pair, so that the
/// pair is aligned with the tips before any is chosen), without those that no pattern
/// excites when `opts.excited_modes_only` (linear response `|φᵀ F| / ω²` times the mode's
/// largest displacement below 1e-6 of the largest over modes and patterns).  Returns the
/// modes and their names ("mode k", k counted among all modes).
fn excited_modes(model: &Model, solver: &mut Solver<'_>, u0: &[f64], opts: &NonlinearOptions, patterns: &[Pattern]) -> Result<(Modes, Vec<String>)> {
    let n_ask = opts.n_modes + 1;
    let mut all = prestressed_modes(model, solver, u0, n_ask, &opts.modes).map_err(|e| e.in_step("modes of the pretensioned state"))?;
    let tips: Vec<usize> = (1..=4).filter_map(|i| model.probe(&format!("tip{i}"))).collect();
    let rel_gap = 1e-6;
    align(model, &mut all, &tips, rel_gap);
    let last = opts.n_modes - 1;
    let (w0, w1) = (all.omega[last], all.omega[last + 1]);
    let mut keep: Vec<usize> = (0..opts.n_modes).collect();
    if (w1 - w0).abs() <= rel_gap * w1 {
        keep.push(last + 1);
    }
    if opts.excited_modes_only {
        let mass = model.dof_mass();
        let response = |k: usize| -> f64 {
            let shape = all.shape(k);
            let largest = shape.iter().zip(&mass).filter(|(_, m)| **m > 0.0).fold(0.0f64, |a, (v, _)| a.max(v.abs()));
            patterns.iter().map(|p| (dot(shape, &p.force) / (all.omega[k] * all.omega[k])).abs() * largest).fold(0.0, f64::max)
        };
        let r: Vec<f64> = keep.iter().map(|&k| response(k)).collect();
        let top = r.iter().cloned().fold(0.0, f64::max);
        let excited: Vec<usize> = keep.iter().zip(&r).filter(|(_, &v)| v > 1e-6 * top).map(|(&k, _)| k).collect();
        if !excited.is_empty() {
            keep = excited;
        }
    } else {
        keep.truncate(opts.n_modes);
    }
    let n_dof = all.n_dof;
    let modes = Modes {
        omega: keep.iter().map(|&k| all.omega[k]).collect(),
        shapes: keep.iter().flat_map(|&k| all.shapes[k * n_dof..(k + 1) * n_dof].iter().copied()).collect(),
        n_dof,
    };
    Ok((modes, keep.iter().map(|k| format!("mode {}", k + 1)).collect()))
}

/// The nonlinear reduced body of the pretensioned sail for `loads_` (their patterns at
/// their reference levels, and the range of the fit): ICE (module docs, docs/formulation.md
/// §14).
///
/// 1. Pretension; the `n_modes` lowest hub-fixed modes of the flat pretensioned sail, plus
///    the static corrections of the loads (and, with a pressure, the rigid z-acceleration),
///    as one K- and M-orthogonal basis V (n coordinates); q = 0 is the pretensioned state.
/// 2. Static solutions with the hub fixed (Newton, continued along rays): each load alone at
///    ± `amplitude` × its level in five steps; `K V a` (whose linear response is exactly
///    q = a) along each coordinate and each pair of coordinates, to ± the range the loads
///    reach; and each coordinate's pattern on top of the pressure at 1 and 2 × its level.
/// 3. q_s = Vᵀ M u_s; the expansion `u = V q + ½ qᵀ E q` on every dof by least squares on
///    the residuals `u_s − V q_s` (so Vᵀ M E = 0 exactly);
/// 4. the restoring force `g = ∂V/∂q` with V's quadratic part ½ Ω² q² fixed and its cubic and
///    quartic monomials fitted by least squares to `Ψ(q_s)ᵀ F_s`, Ψ = ∂u/∂q: at a state on
///    the manifold the internal force balances F_s, and `Ψᵀ f_int` is the gradient of the
///    strain energy along it.
pub fn nonlinear_body(params: &SailParams, loads_: &[LoadSpec], opts: &NonlinearOptions, progress: Progress<'_>, interrupt: Option<Arc<dyn sailcore_core::Interrupt>>) -> Result<NonlinearFit> {
    if opts.n_modes == 0 || opts.n_modes > 12 {
        return Err(invalid("n_modes", "1 to 12 bending modes (the fit's unknowns grow as n^4)", opts.n_modes));
    }
    if !(opts.amplitude.is_finite() && opts.amplitude > 0.0) {
        return Err(invalid("amplitude", "a finite multiple > 0 of the reference loads", opts.amplitude));
    }
    if loads_.is_empty() {
        return Err(invalid("loads", "at least one load whose pattern and level the fit spans", "none"));
    }
    let t0 = Instant::now();
    let model = sail::build(params)?;
    let asm = Assembly::new(&model);
    let mut solver = Solver::new(&model, &asm)?;
    solver.interrupt = interrupt.map(sailcore_core::InterruptHandle);
    let n_dof = model.n_dof;
    let zero = vec![0.0; n_dof];
    let mut u0 = zero.clone();
    let pre = StaticOptions { increments: 1, initial_regularization: 1.0, ..Default::default() };
    solver.solve_step("pretension", &mut u0, &zero, &zero, 0.0, &pre, progress)?;

    // 1. the basis: the loads' patterns and their corrections first, since they choose the modes
    let patterns = load_patterns(&model, loads_)?;
    let has_pressure = patterns.iter().any(|p| p.name == "pressure");
    let hub: [f64; 3] = std::array::from_fn(|c| model.nodes[model.hub][c] + u0[model.dof(model.hub, c)]);
    let x = |n: usize| nalgebra::Vector3::from_fn(|c, _| model.nodes[n][c] + u0[model.dof(n, c)] - hub[c]);
    let mut corrections = patterns.clone();
    if opts.inertia_correction && has_pressure {
        let mut f = vec![0.0; n_dof];
        for (n, &m) in model.mass.iter().enumerate() {
            f[model.dof(n, 2)] = -m;
        }
        corrections.push(Pattern { name: "inertia z".into(), force: f });
    }
    if opts.boom_tip_correction && has_pressure {
        let mut f = vec![0.0; n_dof];
        for tip in (1..=4).filter_map(|i| model.probe(&format!("tip{i}"))) {
            f[model.dof(tip, 2)] = 1.0;
        }
        corrections.push(Pattern { name: "boom tips".into(), force: f });
    }
    if opts.rotational_inertia_correction {
        // the free sail's angular acceleration under each point force's torque about the hub
        // loads it like a body force m (α × x): its pattern for the unit axis of that torque
        for p in patterns.iter().filter(|p| p.name != "pressure") {
            let mut torque = nalgebra::Vector3::zeros();
            for n in 0..model.n_nodes() {
                torque += x(n).cross(&nalgebra::Vector3::from_fn(|c, _| p.force[model.dof(n, c)]));
            }
            let Some(axis) = torque.try_normalize(1e-300) else { continue };
            let mut f = vec![0.0; n_dof];
            for (n, &m) in model.mass.iter().enumerate() {
                let g = axis.cross(&x(n)) * m;
                for c in 0..3 {
                    f[model.dof(n, c)] = g[c];
                }
            }
            corrections.push(Pattern { name: format!("inertia rotation ({})", p.name), force: f });
        }
    }
    let (mut modes, mut coordinates) = excited_modes(&model, &mut solver, &u0, opts, &corrections)?;
    coordinates.extend(add_static_corrections(&model, &mut solver, &u0, &mut modes, &corrections)?);
    let n = modes.n_modes();
    let mass = model.dof_mass();
    let project = |u: &[f64]| -> Vec<f64> { (0..n).map(|k| m_dot(&mass, modes.shape(k), u)).collect() };
    let t_basis = t0.elapsed().as_secs_f64();
    if let Some(p) = progress {
        p(&format!("nonlinear body: {n} coordinates {coordinates:?}, Ritz frequencies {:?} Hz", modes.frequencies_hz()));
    }

    // 2. the load cases
    let t1 = Instant::now();
    let t = tangent(&model, &mut solver, &u0)?;
    let free = |v: &[f64]| -> Vec<f64> { asm.free_dofs.iter().map(|&d| v[d]).collect() };
    // K V e_k on all dofs (the pattern whose linear response is mode k at unit amplitude)
    let kv: Vec<Vec<f64>> = (0..n)
        .map(|k| {
            if opts.modal_patterns {
                // M V Ω²: for an eigenvector exactly K V
                return modes.shape(k).iter().zip(&mass).map(|(v, m)| m * v * modes.omega[k] * modes.omega[k]).collect();
            }
            let y = sym_matvec(&asm, &t.vals, &free(modes.shape(k)));
            let mut out = vec![0.0; n_dof];
            for (i, &d) in asm.free_dofs.iter().enumerate() {
                out[d] = y[i];
            }
            out
        })
        .collect();
    drop(t);
    // the linear response of each load, and the range each coordinate is sampled to
    let omega2: Vec<f64> = modes.omega.iter().map(|w| w * w).collect();
    let max_disp = |k: usize| modes.shape(k).iter().enumerate().filter(|(d, _)| mass[*d] > 0.0).fold(0.0f64, |m, (_, v)| m.max(v.abs()));
    let mut reach = vec![0.0f64; n];
    for p in &patterns {
        for k in 0..n {
            let qk = dot(modes.shape(k), &p.force) / omega2[k];
            reach[k] = reach[k].max(opts.amplitude * qk.abs());
        }
    }
    let largest = (0..n).map(|k| reach[k] * max_disp(k)).fold(0.0f64, f64::max);
    for k in 0..n {
        reach[k] = reach[k].max(opts.floor * largest / max_disp(k).max(1e-300));
    }

    let mut samples: Vec<Sample> = Vec::new();
    let ray = |name: &str, direction: &[f64], base: Option<&(Vec<f64>, Vec<f64>)>, levels: &[f64], solver: &mut Solver<'_>, samples: &mut Vec<Sample>| -> Result<Vec<(Vec<f64>, Vec<f64>)>> {
        let (f_base, mut u) = match base {
            Some((f, u)) => (f.clone(), u.clone()),
            None => (zero.clone(), u0.clone()),
        };
        let mut out = Vec::new();
        let mut prev = 0.0;
        for &s in levels {
            let f_load: Vec<f64> = direction.iter().map(|v| v * s).collect();
            solver.solve_step(name, &mut u, &f_base, &f_load, prev / s, &opts.statics, None)?;
            prev = s;
            let force: Vec<f64> = f_base.iter().zip(&f_load).map(|(a, b)| a + b).collect();
            let du: Vec<f64> = u.iter().zip(&u0).map(|(a, b)| a - b).collect();
            let q = project(&du);
            samples.push(Sample { case: format!("{name} x{s}"), force: force.clone(), u: du, q });
            out.push((force, u.clone()));
        }
        Ok(out)
    };
    let levels5: Vec<f64> = (1..=5).map(|i| opts.amplitude * i as f64 / 5.0).collect();
    let mut pressure_states = Vec::new();
    let applied = |p: &Pattern| -> Vec<f64> {
        if !opts.modal_patterns {
            return p.force.clone();
        }
        let mut f = vec![0.0; n_dof];
        for k in 0..n {
            let fk = dot(modes.shape(k), &p.force);
            f.iter_mut().zip(modes.shape(k)).zip(&mass).for_each(|((x, v), m)| *x += fk * m * v);
        }
        f
    };
    for p in &patterns {
        let force = applied(p);
        for sign in [1.0, -1.0] {
            let dir: Vec<f64> = force.iter().map(|v| sign * v).collect();
            let states = ray(&format!("{} {}", p.name, if sign > 0.0 { "+" } else { "-" }), &dir, None, &levels5, &mut solver, &mut samples)?;
            if p.name == "pressure" && sign > 0.0 {
                // the states nearest 1 and 2 × the reference level (levels 2 and 4 of 5 at
                // amplitude 2.5), distinct
                for want in [1.0, 2.0] {
                    let i = (0..levels5.len()).min_by(|&a, &b| (levels5[a] - want).abs().total_cmp(&(levels5[b] - want).abs())).unwrap_or(0);
                    if !pressure_states.iter().any(|(f, _): &(Vec<f64>, Vec<f64>)| f == &states[i].0) {
                        pressure_states.push(states[i].clone());
                    }
                }
            }
        }
    }
    if opts.combined_rays {
        // the other loads on top of the pressure, where the maneuvers apply them
        for base in &pressure_states {
            for p in patterns.iter().filter(|p| p.name != "pressure") {
                let force = applied(p);
                for sign in [1.0, -1.0] {
                    let dir: Vec<f64> = force.iter().map(|v| sign * v).collect();
                    ray(&format!("pressure and {} {}", p.name, if sign > 0.0 { "+" } else { "-" }), &dir, Some(base), &levels5, &mut solver, &mut samples)?;
                }
            }
        }
    }
    if let Some(p) = progress {
        p(&format!("nonlinear body: {} load-path solutions", samples.len()));
    }
    let dir_of = |a: &[f64]| -> Vec<f64> {
        let mut f = vec![0.0; n_dof];
        for (k, &ak) in a.iter().enumerate() {
            if ak != 0.0 {
                f.iter_mut().zip(&kv[k]).for_each(|(x, y)| *x += ak * y);
            }
        }
        f
    };
    for k in 0..n {
        for sign in [1.0, -1.0] {
            let mut a = vec![0.0; n];
            a[k] = sign * reach[k];
            ray(&format!("coordinate {k} {}", if sign > 0.0 { "+" } else { "-" }), &dir_of(&a), None, &[0.5, 1.0], &mut solver, &mut samples)?;
        }
    }
    for k in 0..n {
        for l in k + 1..n {
            for (sk, sl) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
                let mut a = vec![0.0; n];
                a[k] = sk * reach[k] * 0.7;
                a[l] = sl * reach[l] * 0.7;
                ray(&format!("coordinates {k},{l}"), &dir_of(&a), None, &[1.0], &mut solver, &mut samples)?;
            }
        }
    }
    for base in &pressure_states {
        for k in 0..n {
            for sign in [1.0, -1.0] {
                let mut a = vec![0.0; n];
                a[k] = sign * 0.5 * reach[k];
                ray(&format!("pressure and coordinate {k}"), &dir_of(&a), Some(base), &[1.0], &mut solver, &mut samples)?;
            }
        }
    }
    let t_solves = t1.elapsed().as_secs_f64();
    if let Some(p) = progress {
        p(&format!("nonlinear body: {} static solutions in {t_solves:.1} s", samples.len()));
    }

    // 3. the expansion on every dof
    let t2 = Instant::now();
    let pairs = monomials(n, 2);
    let n_s = samples.len();
    let design = DMatrix::from_fn(n_s, pairs.len(), |s, p| monomial(&samples[s].q, &pairs[p]));
    let residual = DMatrix::from_fn(n_s, n_dof, |s, d| {
        let smp = &samples[s];
        smp.u[d] - (0..n).map(|k| modes.shape(k)[d] * smp.q[k]).sum::<f64>()
    });
    let coef = least_squares(&design, &residual)?; // (pairs × n_dof): u_res ≈ Σ_p coef_p m_p
    // E_jk = coef (j < k), E_jj = 2 coef (jj): ½ qᵀ E q = Σ_{j≤k} coef_jk q_j q_k
    let mut e_dof = vec![0.0; n_dof * n * n];
    for (p, m) in pairs.iter().enumerate() {
        let (j, k) = (m[0], m[1]);
        for d in 0..n_dof {
            let c = coef[(p, d)];
            if j == k {
                e_dof[(d * n + j) * n + j] = 2.0 * c;
            } else {
                e_dof[(d * n + j) * n + k] = c;
                e_dof[(d * n + k) * n + j] = c;
            }
        }
    }
    let fitted = &design * &coef;
    let (mut num, mut den) = (0.0, 0.0);
    for s in 0..n_s {
        for d in (0..n_dof).filter(|&d| mass[d] > 0.0) {
            num += (fitted[(s, d)] - residual[(s, d)]).powi(2);
            den += samples[s].u[d].powi(2);
        }
    }
    let expansion_residual = (num / den.max(1e-300)).sqrt();

    // 4. the restoring force: g_i(q_s) = Σ_d Ψ_d,i(q_s) F_s,d, Ψ_d,i = V_d,i + Σ_l E_d,il q_l
    let cubic = monomials(n, 3);
    let quartic = monomials(n, 4);
    let unknowns = cubic.len() + quartic.len();
    let mut target = Vec::with_capacity(n_s * n);
    for smp in &samples {
        for i in 0..n {
            let mut g = 0.0;
            for d in 0..n_dof {
                let f = smp.force[d];
                if f == 0.0 {
                    continue;
                }
                let mut psi = modes.shape(i)[d];
                for l in 0..n {
                    psi += e_dof[(d * n + i) * n + l] * smp.q[l];
                }
                g += psi * f;
            }
            target.push(g);
        }
    }
    let scale: Vec<f64> = (0..n).map(|i| 1.0 / (omega2[i] * reach[i])).collect();
    let a = DMatrix::from_fn(n_s * n, unknowns, |row, col| {
        let (s, i) = (row / n, row % n);
        let q = &samples[s].q;
        let m = if col < cubic.len() { &cubic[col] } else { &quartic[col - cubic.len()] };
        scale[i] * monomial_derivative(q, m, i)
    });
    let b = DMatrix::from_fn(n_s * n, 1, |row, _| {
        let (s, i) = (row / n, row % n);
        scale[i] * (target[row] - omega2[i] * samples[s].q[i])
    });
    let v = least_squares(&a, &b)?;
    let fit = &a * &v;
    let force_residual = ((&fit - &b).norm_squared() / DMatrix::from_fn(n_s * n, 1, |row, _| scale[row % n] * target[row]).norm_squared().max(1e-300)).sqrt();
    // V_3 = Σ v_α q^α = ⅓ Σ B qqq: B at every ordering of α is 3 v_α / orderings(α); A likewise with 4.
    let mut quadratic = vec![0.0; n * n * n];
    for (c, m) in cubic.iter().enumerate() {
        let val = 3.0 * v[(c, 0)] / orderings(m);
        for p in permutations(m) {
            quadratic[(p[0] * n + p[1]) * n + p[2]] = val;
        }
    }
    let mut cubic_t = vec![0.0; n * n * n * n];
    for (c, m) in quartic.iter().enumerate() {
        let val = 4.0 * v[(cubic.len() + c, 0)] / orderings(m);
        for p in permutations(m) {
            cubic_t[((p[0] * n + p[1]) * n + p[2]) * n + p[3]] = val;
        }
    }
    let fitted_range: Vec<f64> = (0..n).map(|k| samples.iter().fold(0.0f64, |m, s| m.max(s.q[k].abs()))).collect();

    // the body: nodes and modes of the pretensioned state, E on the translations
    let mut expansion = vec![0.0; model.n_nodes() * 3 * n * n];
    for node in 0..model.n_nodes() {
        for a in 0..3 {
            let d = model.dof(node, a);
            expansion[(node * 3 + a) * n * n..(node * 3 + a + 1) * n * n].copy_from_slice(&e_dof[d * n * n..(d + 1) * n * n]);
        }
    }
    let mut data = export::body_data(&model, &u0, &u0, &modes);
    data.nonlinear = Some(NonlinearData { expansion, quadratic, cubic: cubic_t, fitted_range });
    let body = Arc::new(ModalBody::new(data)?);
    let t_fit = t2.elapsed().as_secs_f64();
    if let Some(p) = progress {
        p(&format!("nonlinear body: fit residuals {force_residual:.2e} (forces), {expansion_residual:.2e} (displacements) in {t_fit:.1} s"));
    }
    Ok(NonlinearFit { body, coordinates, samples, force_residual, expansion_residual, timings: [t_basis, t_solves, t_fit] })
}

/// The modal restoring force g(q) of the FE's own statics with the modal amplitudes
/// prescribed, at each of `points` (each n values, m kg^½): the second route to the
/// polynomial of [`nonlinear_body`] (STEP with the in-plane motion condensed, docs/formulation.md §14).
///
/// With the hub fixed and the constraint `Cᵀ (u − u0) = q`, C = M Φ (n_dof × n, the body's
/// translational modes on the lumped masses), the equilibrium `f_int(u) = C λ` is solved by
/// Newton on the bordered system (`Δλ = S⁻¹ (R2 − Cᵀ K⁻¹ R1)`, `S = Cᵀ K⁻¹ C`), continued
/// from the pretensioned state u0 in `steps` equal steps of q.  The multipliers are the
/// modal force: on the manifold u(q) of the body (Φᵀ M E = 0), `Ψᵀ f_int = Ψᵀ M Φ λ = λ`.
/// `body` must be a body of this sail's mesh whose q = 0 is the pretensioned state (from
/// [`nonlinear_body`]).
pub fn condensed_restoring_force(params: &SailParams, body: &ModalBody, points: &[Vec<f64>], steps: usize) -> Result<Vec<Vec<f64>>> {
    let model = sail::build(params)?;
    if body.n_nodes() != model.n_nodes() {
        return Err(invalid("body", format!("a body of this sail's mesh ({} nodes)", model.n_nodes()), format!("{} nodes", body.n_nodes())));
    }
    let n = body.n_modes();
    if let Some((i, p)) = points.iter().enumerate().find(|(_, p)| p.len() != n || p.iter().any(|v| !v.is_finite())) {
        return Err(invalid(&format!("q[{i}]"), format!("{n} finite modal amplitudes"), format!("{p:?}")));
    }
    let asm = Assembly::new(&model);
    let mut solver = Solver::new(&model, &asm)?;
    let n_dof = model.n_dof;
    let zero = vec![0.0; n_dof];
    let mut u0 = zero.clone();
    let pre = StaticOptions { increments: 1, initial_regularization: 1.0, ..Default::default() };
    solver.solve_step("pretension", &mut u0, &zero, &zero, 0.0, &pre, None)?;
    let n_free = asm.n_free();
    // C on the free dofs (n columns)
    let c: Vec<Vec<f64>> = (0..n)
        .map(|k| {
            let mut col = vec![0.0; n_dof];
            for i in 0..model.n_nodes() {
                let phi = body.mode(i, k);
                for a in 0..3 {
                    col[model.dof(i, a)] = model.mass[i] * phi[a];
                }
            }
            asm.free_dofs.iter().map(|&d| col[d]).collect()
        })
        .collect();
    let tol = StaticOptions::default().tolerance;
    let mut out = Vec::with_capacity(points.len());
    let mut f_int = vec![0.0; n_dof];
    let mut vals = vec![0.0; asm.nnz()];
    for (pi, point) in points.iter().enumerate() {
        let mut u = u0.clone();
        let mut lambda = vec![0.0; n];
        for step in 1..=steps.max(1) {
            let target: Vec<f64> = point.iter().map(|v| v * step as f64 / steps.max(1) as f64).collect();
            let (mut converged, mut last_residual) = (false, f64::NAN);
            for _ in 0..40 {
                asm.evaluate(&model, &u, &mut f_int, Some(&mut vals));
                let r1: Vec<f64> = (0..n_free).map(|i| (0..n).map(|k| c[k][i] * lambda[k]).sum::<f64>() - f_int[asm.free_dofs[i]]).collect();
                let r2: Vec<f64> = (0..n).map(|k| target[k] - asm.free_dofs.iter().enumerate().map(|(i, &d)| c[k][i] * (u[d] - u0[d])).sum::<f64>()).collect();
                let r1n = r1.iter().map(|v| v * v).sum::<f64>().sqrt();
                last_residual = r1n;
                let r2n = r2.iter().zip(&target).map(|(r, t)| (r / t.abs().max(1.0)).powi(2)).sum::<f64>().sqrt();
                if r1n <= tol && r2n <= 1e-12 {
                    converged = true;
                    break;
                }
                let a = asm.matrix(vals.clone());
                let llt = solver.factor(&a).map_err(|message| FeError::Factorization { context: format!("the condensed statics at q[{pi}]"), message })?;
                let mut rhs = Mat::from_fn(n_free, n + 1, |i, j| if j == 0 { r1[i] } else { c[j - 1][i] });
                llt.solve_in_place(rhs.as_mut());
                // S = Cᵀ K⁻¹ C, b = R2 − Cᵀ K⁻¹ R1
                let s_mat = DMatrix::from_fn(n, n, |k, l| (0..n_free).map(|i| c[k][i] * rhs[(i, l + 1)]).sum::<f64>());
                let b = DMatrix::from_fn(n, 1, |k, _| r2[k] - (0..n_free).map(|i| c[k][i] * rhs[(i, 0)]).sum::<f64>());
                let dl = s_mat.lu().solve(&b).ok_or_else(|| FeError::Factorization { context: format!("the condensed statics at q[{pi}]"), message: "singular constraint matrix Cᵀ K⁻¹ C".into() })?;
                for (i, &d) in asm.free_dofs.iter().enumerate() {
                    u[d] += rhs[(i, 0)] + (0..n).map(|k| rhs[(i, k + 1)] * dl[(k, 0)]).sum::<f64>();
                }
                for k in 0..n {
                    lambda[k] += dl[(k, 0)];
                }
            }
            if !converged {
                return Err(FeError::NoConvergence {
                    step: format!("condensed statics at q[{pi}]"),
                    load_factor: step as f64 / steps.max(1) as f64,
                    converged_load_factor: (step - 1) as f64 / steps.max(1) as f64,
                    residual: last_residual,
                    tolerance: tol,
                    iterations: 40,
                });
            }
        }
        out.push(lambda);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orderings_count_the_distinct_permutations() {
        for (m, want) in [(vec![0, 0, 0], 1.0), (vec![0, 1, 1], 3.0), (vec![0, 1, 2], 6.0), (vec![1, 1, 2, 2], 6.0), (vec![0, 1, 2, 3], 24.0), (vec![2, 2, 2, 5], 4.0)] {
            assert_eq!(orderings(&m), want, "{m:?}");
        }
    }

    #[test]
    fn monomial_derivatives_match_finite_differences() {
        let q = [0.3, -0.7, 1.1];
        for m in monomials(3, 4) {
            for i in 0..3 {
                let h = 1e-6;
                let (mut a, mut b) = (q, q);
                a[i] += h;
                b[i] -= h;
                let fd = (monomial(&a, &m) - monomial(&b, &m)) / (2.0 * h);
                assert!((fd - monomial_derivative(&q, &m, i)).abs() < 1e-8);
            }
        }
    }
}
