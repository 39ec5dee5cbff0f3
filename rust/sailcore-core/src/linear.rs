//! Linear models of the reduced model about a state: A, B, C, D of
//! δẋ = A δx + B δu, δy = C δx + D δu, with exact derivatives.
//!
//! The derivatives are those of the one right-hand side ([`dynamics::rhs_generic`]) evaluated in
//! forward-mode dual numbers (`num_dual::Dual64`), one direction at a time: exact to round-off,
//! no step size to choose (the tests hold them against central differences).
//!
//! # Coordinates (docs/formulation.md §7)
//!
//! The state of the linear model is minimal, 12 + 2n values:
//! `[δR_O (3, inertial), δθ (3, body), q (n), δṘ_O (3, inertial), δω (3, body), q̇ (n)]`,
//! the deviations from the nominal state x0.  The attitude deviation is the small rotation
//! vector of the body frame from the nominal one, Λ = Λ0 ⊗ (1, δθ/2), so that
//! δθ̇ = δω − ω0 × δθ to first order; the four Euler parameters and their unit-norm
//! constraint do not appear.  About a state that is not an equilibrium (spinning, or loaded
//! away from its static deflection) this is the instantaneous linearisation of the motion
//! relative to the nominal trajectory through x0; [`LinearModel::residual`] gives the
//! nominal accelerations so that a caller can tell.

use nalgebra::{DMatrix, Quaternion, Vector3};
use num_dual::Dual64;

use crate::dynamics::{self, Controls, Drive, Workspace};
use crate::error::CoreError;
use crate::loads::GeneralisedForce;
use crate::model::Model;

/// An input channel of a linear model.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum Input {
    /// Torque at O, body frame (3), N m.
    Torque,
    /// Force at O, body frame (3), N.
    Force,
    /// Force at a probe node, body frame (3), N (an actuator such as a tip vane).
    ProbeForce(String),
    /// Generalised modal forces (n).
    ModalForce,
}

/// An output channel of a linear model.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum Output {
    /// δR_O (3), inertial, m.
    Position,
    /// δθ, the small rotation vector of the attitude from the nominal one (3), body, rad.
    Attitude,
    /// q (n).
    Q,
    /// δṘ_O (3), inertial, m/s.
    Velocity,
    /// δω, body rates (3), rad/s.
    Omega,
    /// q̇ (n).
    Qdot,
    /// Elastic displacement u_f of a probe node (3), body frame, m.
    Probe(String),
}

const AXES: [&str; 3] = ["x", "y", "z"];

impl Input {
    /// Parse an input name: "torque", "force", "modal_force" or "force:PROBE".
    pub fn from_name(name: &str) -> Option<Input> {
        match name {
            "torque" => Some(Input::Torque),
            "force" => Some(Input::Force),
            "modal_force" => Some(Input::ModalForce),
            _ => name.strip_prefix("force:").filter(|p| !p.is_empty()).map(|p| Input::ProbeForce(p.to_string())),
        }
    }
    /// The names of this channel's columns.
    fn names(&self, n: usize) -> Vec<String> {
        match self {
            Input::Torque => AXES.iter().map(|a| format!("torque_{a}")).collect(),
            Input::Force => AXES.iter().map(|a| format!("force_{a}")).collect(),
            Input::ProbeForce(p) => AXES.iter().map(|a| format!("force:{p}_{a}")).collect(),
            Input::ModalForce => (1..=n).map(|k| format!("modal_force{k}")).collect(),
        }
    }
}

impl Output {
    /// Parse an output name: "position", "attitude", "q", "velocity", "omega", "qdot" or
    /// "probe:PROBE".
    pub fn from_name(name: &str) -> Option<Output> {
        match name {
            "position" => Some(Output::Position),
            "attitude" => Some(Output::Attitude),
            "q" => Some(Output::Q),
            "velocity" => Some(Output::Velocity),
            "omega" => Some(Output::Omega),
            "qdot" => Some(Output::Qdot),
            _ => name.strip_prefix("probe:").filter(|p| !p.is_empty()).map(|p| Output::Probe(p.to_string())),
        }
    }
    /// The names of this channel's rows.
    fn names(&self, n: usize) -> Vec<String> {
        match self {
            Output::Probe(p) => AXES.iter().map(|a| format!("probe:{p}_{a}")).collect(),
            other => {
                let block = MinimalLayout(n).block(other).expect("a state block");
                state_names(n)[block].to_vec()
            }
        }
    }
}

/// Offsets of the minimal state `[δR_O, δθ, q, δṘ_O, δω, q̇]` (12 + 2n).
#[derive(Clone, Copy, Debug)]
struct MinimalLayout(usize);

impl MinimalLayout {
    fn dim(self) -> usize {
        12 + 2 * self.0
    }
    fn block(self, output: &Output) -> Option<std::ops::Range<usize>> {
        let n = self.0;
        Some(match output {
            Output::Position => 0..3,
            Output::Attitude => 3..6,
            Output::Q => 6..6 + n,
            Output::Velocity => 6 + n..9 + n,
            Output::Omega => 9 + n..12 + n,
            Output::Qdot => 12 + n..12 + 2 * n,
            Output::Probe(_) => return None,
        })
    }
}

/// Names of the minimal state's entries: "position_x", "attitude_x", "q1", "velocity_x",
/// "omega_x", "qdot1", ...
pub fn state_names(n: usize) -> Vec<String> {
    let mut names = Vec::with_capacity(12 + 2 * n);
    for block in ["position", "attitude"] {
        names.extend(AXES.iter().map(|a| format!("{block}_{a}")));
    }
    names.extend((1..=n).map(|k| format!("q{k}")));
    for block in ["velocity", "omega"] {
        names.extend(AXES.iter().map(|a| format!("{block}_{a}")));
    }
    names.extend((1..=n).map(|k| format!("qdot{k}")));
    names
}

/// A linear model: δẋ = A δx + B δu, δy = C δx + D δu, matrices column-major
/// (nalgebra), with a name for every row and column.
#[derive(Clone, Debug)]
pub struct LinearModel {
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub c: DMatrix<f64>,
    pub d: DMatrix<f64>,
    pub state_names: Vec<String>,
    pub input_names: Vec<String>,
    pub output_names: Vec<String>,
    /// The nominal accelerations at x0, `[R̈_O (3, inertial), ω̇ (3, body), q̈ (n)]`: zero
    /// at an equilibrium (or a steady spin); otherwise A is the instantaneous linearisation
    /// about a moving state.
    pub residual: Vec<f64>,
    /// `None` for the continuous model; `Some(dt)` (s) for a sampled one,
    /// x[k+1] = A x[k] + B u[k], y[k] = C x[k] + D u[k] ([`LinearModel::discretize`]).
    pub dt: Option<f64>,
}

/// How [`LinearModel::discretize`] samples a continuous model.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Discretization {
    /// Zero-order hold: the input held constant over each sample (exact for a piecewise-
    /// constant input, as `Simulator.step` applies it): `[[A_d, B_d], [0, I]] =
    /// exp([[A, B], [0, 0]] dt)`, C and D unchanged.
    ZeroOrderHold,
    /// Tustin's bilinear map s = (2/dt)(z − 1)/(z + 1) (scipy's `bilinear`, α = ½).
    Tustin,
}

impl Discretization {
    /// Parse "zoh" | "tustin" (also "bilinear").
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "zoh" => Some(Self::ZeroOrderHold),
            "tustin" | "bilinear" => Some(Self::Tustin),
            _ => None,
        }
    }
}

impl LinearModel {
    /// The model sampled at `dt` (s, finite, > 0) by `method`, with the same state, input and
    /// output names and residual.  A model that is already discrete is refused.
    pub fn discretize(&self, dt: f64, method: Discretization) -> Result<LinearModel, CoreError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(CoreError::InvalidInput { field: "dt".into(), expected: "a finite sample time > 0 s".into(), got: crate::Num(dt).to_string() });
        }
        if let Some(old) = self.dt {
            return Err(CoreError::InvalidInput { field: "dt".into(), expected: "a continuous model to discretize".into(), got: format!("a model already sampled at dt = {}", crate::Num(old)) });
        }
        let (nx, nu) = (self.a.nrows(), self.b.ncols());
        let (a, b, c, d) = match method {
            Discretization::ZeroOrderHold => {
                let mut m = DMatrix::zeros(nx + nu, nx + nu);
                m.view_mut((0, 0), (nx, nx)).copy_from(&(&self.a * dt));
                m.view_mut((0, nx), (nx, nu)).copy_from(&(&self.b * dt));
                let e = m.exp();
                (e.view((0, 0), (nx, nx)).into_owned(), e.view((0, nx), (nx, nu)).into_owned(), self.c.clone(), self.d.clone())
            }
            Discretization::Tustin => {
                let half = &self.a * (0.5 * dt);
                let eye = DMatrix::<f64>::identity(nx, nx);
                let lu = (&eye - &half).lu();
                let singular = || CoreError::InvalidInput {
                    field: "dt".into(),
                    expected: "a sample time at which I − A dt/2 is invertible (no eigenvalue of A at 2/dt)".into(),
                    got: crate::Num(dt).to_string(),
                };
                let ad = lu.solve(&(&eye + &half)).ok_or_else(singular)?;
                let bd = lu.solve(&(&self.b * dt)).ok_or_else(singular)?;
                // C (I − A dt/2)⁻¹ and D + ½ C B_d.
                let inv = lu.try_inverse().ok_or_else(singular)?;
                let dd = &self.d + (&self.c * &bd) * 0.5;
                (ad, bd, &self.c * inv, dd)
            }
        };
        Ok(LinearModel { a, b, c, d, dt: Some(dt), ..self.clone() })
    }
}

/// Dual number with real part `re` and derivative `eps`.
#[inline]
fn dual(re: f64, eps: f64) -> Dual64 {
    Dual64::new(re, eps)
}

/// q ⊗ p of Euler parameters (λ0, λ1, λ2, λ3) in nalgebra's order (w, i, j, k).
fn quat(l: &[f64]) -> Quaternion<f64> {
    Quaternion::new(l[0], l[1], l[2], l[3])
}

/// Linearise `model` about the free-motion state `y0` (13 + 2n, [`Layout`], position
/// absolute) with the inputs `controls` held (their nominal values), at time `t` (s).
///
/// Columns of B in the order of `inputs`, rows of C in the order of `outputs`; D is zero
/// (no output listed here feeds an input through).  Probe names are resolved against the
/// model's probes; an unknown name is an [`CoreError::InvalidInput`] naming the channel.
pub fn linearize(model: &Model, t: f64, y0: &[f64], controls: &Controls, inputs: &[Input], outputs: &[Output]) -> Result<LinearModel, CoreError> {
    let n = model.n_modes();
    let lay = model.layout();
    if !model.quasi_static.is_empty() {
        return Err(CoreError::InvalidInput {
            field: "quasi_static".into(),
            expected: "a model without quasi-static coordinates for linearize (the derivatives are those of the dynamic right-hand side)".into(),
            got: format!("quasi_static = {:?}", model.quasi_static),
        });
    }
    if y0.len() != lay.dim() {
        return Err(CoreError::InvalidInput { field: "state".into(), expected: format!("{} values", lay.dim()), got: format!("{}", y0.len()) });
    }
    if let Some(i) = y0.iter().position(|v| !v.is_finite()) {
        return Err(CoreError::InvalidInput { field: "state".into(), expected: "finite values".into(), got: format!("{} at index {i}", y0[i]) });
    }
    let probe = |field: &str, name: &str| {
        model.probes.iter().find(|(p, _)| p == name).map(|(_, node)| node).ok_or_else(|| CoreError::InvalidInput {
            field: field.into(),
            expected: format!("a probe of the body ({})", model.probe_names().collect::<Vec<_>>().join(", ")),
            got: name.to_string(),
        })
    };
    // Validate every channel before computing anything.
    for input in inputs {
        if let Input::ProbeForce(p) = input {
            probe("inputs", p)?;
        }
    }
    for output in outputs {
        if let Output::Probe(p) = output {
            probe("outputs", p)?;
        }
    }

    let ml = MinimalLayout(n);
    let dim = ml.dim();
    let mut l0 = quat(&y0[lay.quaternion()]);
    l0 /= l0.norm();
    let omega0 = Vector3::new(y0[lay.omega().start], y0[lay.omega().start + 1], y0[lay.omega().start + 2]);
    let mut ws: Workspace<Dual64> = Workspace::new(model);
    let mut yd = vec![dual(0.0, 0.0); lay.dim()];
    let mut fd = vec![dual(0.0, 0.0); lay.dim()];
    let mut controls_d: Controls<Dual64> = Controls {
        force: controls.force.map(|v| dual(v, 0.0)),
        torque: controls.torque.map(|v| dual(v, 0.0)),
        modal_force: (0..n).map(|k| dual(controls.modal_force.get(k).copied().unwrap_or(0.0), 0.0)).collect(),
        probe_forces: controls.probe_forces.iter().map(|f| f.map(|v| dual(v, 0.0))).collect(),
    };

    // One dual evaluation: y0 moved along the minimal direction `dx` (dim) and the inputs
    // along `du` (applied to `controls_d` by the caller); the derivative of δẋ into `col`.
    let mut column = |yd: &mut [Dual64], fd: &mut [Dual64], controls_d: &Controls<Dual64>, dx: Option<&[f64]>, col: &mut [f64]| -> Result<(), CoreError> {
        let dx_or_zero = |i: usize| dx.map_or(0.0, |d| d[i]);
        for (i, v) in yd.iter_mut().enumerate() {
            *v = dual(y0[i], 0.0);
        }
        for a in 0..3 {
            yd[lay.position().start + a].eps = dx_or_zero(a);
            yd[lay.velocity().start + a].eps = dx_or_zero(6 + n + a);
            yd[lay.omega().start + a].eps = dx_or_zero(9 + n + a);
        }
        for k in 0..n {
            yd[lay.q().start + k].eps = dx_or_zero(6 + k);
            yd[lay.qdot().start + k].eps = dx_or_zero(12 + n + k);
        }
        // Λ = Λ0 ⊗ (1, δθ/2): dΛ = ½ Λ0 ⊗ (0, δθ).
        let dtheta = Vector3::new(dx_or_zero(3), dx_or_zero(4), dx_or_zero(5));
        let dl = l0 * Quaternion::from_imag(dtheta) * 0.5;
        let ql = lay.quaternion().start;
        for (i, v) in [l0.w, l0.i, l0.j, l0.k].into_iter().enumerate() {
            yd[ql + i] = dual(v, [dl.w, dl.i, dl.j, dl.k][i]);
        }
        dynamics::rhs_generic(model, &mut ws, t, yd, &Drive::free(controls_d), fd)?;
        // δθ̇ = 2 vec(Λ0* ⊗ dΛ̇) − vec((0, ω0) ⊗ Λ0* ⊗ dΛ)  (docs/formulation.md §7).
        let dldot = Quaternion::new(fd[ql].eps, fd[ql + 1].eps, fd[ql + 2].eps, fd[ql + 3].eps);
        let conj = l0.conjugate();
        let dtheta_dot = (conj * dldot).imag() * 2.0 - (Quaternion::from_imag(omega0) * conj * dl).imag();
        for a in 0..3 {
            col[a] = fd[lay.position().start + a].eps;
            col[3 + a] = dtheta_dot[a];
            col[6 + n + a] = fd[lay.velocity().start + a].eps;
            col[9 + n + a] = fd[lay.omega().start + a].eps;
        }
        for k in 0..n {
            col[6 + k] = fd[lay.q().start + k].eps;
            col[12 + n + k] = fd[lay.qdot().start + k].eps;
        }
        Ok(())
    };

    let mut a = DMatrix::zeros(dim, dim);
    let mut col = vec![0.0; dim];
    let mut dx = vec![0.0; dim];
    for j in 0..dim {
        dx.fill(0.0);
        dx[j] = 1.0;
        column(&mut yd, &mut fd, &controls_d, Some(&dx), &mut col)?;
        a.column_mut(j).copy_from_slice(&col);
    }
    // The nominal accelerations: the real parts of the last evaluation (every one has them).
    let residual: Vec<f64> = lay.velocity().chain(lay.omega()).chain(lay.qdot()).map(|i| fd[i].re).collect();

    // B: each input column is a generalised force (F_t, F_r, F_f) at O and in the modes.
    let q0 = &y0[lay.q()];
    let mut input_names = Vec::new();
    let mut b_cols: Vec<Vec<f64>> = Vec::new();
    for input in inputs {
        input_names.extend(input.names(n));
        let width = match input {
            Input::ModalForce => n,
            _ => 3,
        };
        for e in 0..width {
            let (mut force, mut torque, mut modal) = (Vector3::zeros(), Vector3::zeros(), vec![0.0; n]);
            match input {
                Input::Torque => torque[e] = 1.0,
                Input::Force => force[e] = 1.0,
                Input::ModalForce => modal[e] = 1.0,
                Input::ProbeForce(p) => {
                    // A force at the node: its generalised force at q0 (Eqs. 19-22), exact
                    // because it is linear in the force.
                    let node = probe("inputs", p)?;
                    let mut unit = Vector3::zeros();
                    unit[e] = 1.0;
                    let mut gf = GeneralisedForce { force, torque, modal: &mut modal };
                    node.generalised_force(n, q0, unit, false, &mut gf);
                    (force, torque) = (gf.force, gf.torque);
                }
            }
            for a in 0..3 {
                controls_d.force[a].eps = force[a];
                controls_d.torque[a].eps = torque[a];
            }
            for k in 0..n {
                controls_d.modal_force[k].eps = modal[k];
            }
            column(&mut yd, &mut fd, &controls_d, None, &mut col)?;
            b_cols.push(col.clone());
        }
    }
    for a in 0..3 {
        controls_d.force[a].eps = 0.0;
        controls_d.torque[a].eps = 0.0;
    }
    let b = DMatrix::from_fn(dim, b_cols.len(), |r, c| b_cols[c][r]);

    // C: state blocks are rows of the identity; a probe's displacement is differentiated
    // along each q direction (Φ − [q0ᵀ H^a]_a in the foreshortening formulation).
    let mut output_names = Vec::new();
    let mut c_rows: Vec<Vec<f64>> = Vec::new();
    for output in outputs {
        output_names.extend(output.names(n));
        match ml.block(output) {
            Some(block) => {
                for r in block {
                    let mut row = vec![0.0; dim];
                    row[r] = 1.0;
                    c_rows.push(row);
                }
            }
            None => {
                let Output::Probe(p) = output else { unreachable!("only probes are not state blocks") };
                let node = probe("outputs", p)?;
                let mut rows = vec![vec![0.0; dim]; 3];
                let mut qd: Vec<Dual64> = q0.iter().map(|&v| dual(v, 0.0)).collect();
                for k in 0..n {
                    qd[k].eps = 1.0;
                    let u = node.displacement(&qd);
                    qd[k].eps = 0.0;
                    for (a, row) in rows.iter_mut().enumerate() {
                        row[6 + k] = u[a].eps;
                    }
                }
                c_rows.extend(rows);
            }
        }
    }
    let c = DMatrix::from_fn(c_rows.len(), dim, |r, col| c_rows[r][col]);
    let d = DMatrix::zeros(c_rows.len(), b_cols.len());
    Ok(LinearModel { a, b, c, d, state_names: state_names(n), input_names, output_names, residual, dt: None })
}
