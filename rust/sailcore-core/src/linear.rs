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

use std::ops::Range;

use nalgebra::{DMatrix, Quaternion, Vector3};
use num_dual::Dual64;

use crate::dynamics::{self, Controls, Drive, Workspace};
use crate::error::CoreError;
use crate::integrals::NodeTerms;
use crate::layout::Layout;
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
    /// The number of this channel's columns: n for the modal forces, else 3.
    fn width(&self, n: usize) -> usize {
        match self {
            Input::ModalForce => n,
            _ => 3,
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

/// Offsets of the minimal state `[δR_O, δθ, q, δṘ_O, δω, q̇]` (12 + 2n, module docs): the
/// only place they are written, as [`Layout`](crate::Layout) is for the full state.
#[derive(Clone, Copy, Debug)]
struct MinimalLayout(usize);

impl MinimalLayout {
    /// δR_O (3).
    fn position(self) -> Range<usize> {
        0..3
    }
    /// δθ (3).
    fn attitude(self) -> Range<usize> {
        3..6
    }
    /// q (n).
    fn q(self) -> Range<usize> {
        6..6 + self.0
    }
    /// δṘ_O (3).
    fn velocity(self) -> Range<usize> {
        6 + self.0..9 + self.0
    }
    /// δω (3).
    fn omega(self) -> Range<usize> {
        9 + self.0..12 + self.0
    }
    /// q̇ (n).
    fn qdot(self) -> Range<usize> {
        12 + self.0..12 + 2 * self.0
    }
    /// Length of the minimal state, 12 + 2n.
    fn dim(self) -> usize {
        12 + 2 * self.0
    }
    /// The rows of a state output; `None` for a probe.
    fn block(self, output: &Output) -> Option<Range<usize>> {
        Some(match output {
            Output::Position => self.position(),
            Output::Attitude => self.attitude(),
            Output::Q => self.q(),
            Output::Velocity => self.velocity(),
            Output::Omega => self.omega(),
            Output::Qdot => self.qdot(),
            Output::Probe(_) => return None,
        })
    }
    /// The blocks the minimal and the full state ([`Layout`]) share, value for value: every
    /// block but the attitude, as (minimal, full) ranges of the same length.
    fn shared_blocks(self, lay: Layout) -> [(Range<usize>, Range<usize>); 5] {
        [(self.position(), lay.position()), (self.q(), lay.q()), (self.velocity(), lay.velocity()), (self.omega(), lay.omega()), (self.qdot(), lay.qdot())]
    }
}

/// Names of the minimal state's entries: "position_x", "attitude_x", "q1", "velocity_x",
/// "omega_x", "qdot1", ...
pub fn state_names(n: usize) -> Vec<String> {
    let mut names = Vec::with_capacity(MinimalLayout(n).dim());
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
    if !model.quasi_static.is_empty() {
        return Err(CoreError::InvalidInput {
            field: "quasi_static".into(),
            expected: "a model without quasi-static coordinates for linearize (the derivatives are those of the dynamic right-hand side)".into(),
            got: format!("quasi_static = {:?}", model.quasi_static),
        });
    }
    check_state(model.layout(), y0)?;
    // Validate every channel before computing anything.
    for input in inputs {
        if let Input::ProbeForce(p) = input {
            probe_node(model, "inputs", p)?;
        }
    }
    for output in outputs {
        if let Output::Probe(p) = output {
            probe_node(model, "outputs", p)?;
        }
    }
    let mut eval = DualRhs::new(model, t, y0, controls);
    let a = eval.a_matrix()?;
    // The nominal accelerations: the real parts of the last evaluation (every one has them).
    let residual = eval.residual();
    let (b, input_names) = eval.b_matrix(inputs)?;
    let (c, output_names) = c_matrix(model, &y0[model.layout().q()], outputs)?;
    let d = DMatrix::zeros(c.nrows(), b.ncols());
    Ok(LinearModel { a, b, c, d, state_names: state_names(model.n_modes()), input_names, output_names, residual, dt: None })
}

/// `y0` has the length of `lay` and finite values.
fn check_state(lay: Layout, y0: &[f64]) -> Result<(), CoreError> {
    if y0.len() != lay.dim() {
        return Err(CoreError::InvalidInput { field: "state".into(), expected: format!("{} values", lay.dim()), got: format!("{}", y0.len()) });
    }
    if let Some(i) = y0.iter().position(|v| !v.is_finite()) {
        return Err(CoreError::InvalidInput { field: "state".into(), expected: "finite values".into(), got: format!("{} at index {i}", y0[i]) });
    }
    Ok(())
}

/// The node terms of the probe `name`; an unknown name is an error on `field`.
fn probe_node<'m>(model: &'m Model, field: &str, name: &str) -> Result<&'m NodeTerms, CoreError> {
    model.probes.iter().find(|(p, _)| p == name).map(|(_, node)| node).ok_or_else(|| CoreError::InvalidInput {
        field: field.into(),
        expected: format!("a probe of the body ({})", model.probe_names().collect::<Vec<_>>().join(", ")),
        got: name.to_string(),
    })
}

/// The right-hand side in dual numbers about (t, y0, controls): one evaluation per column
/// of A and B, the state moved along a direction of the minimal coordinates or the inputs
/// along a generalised force, the derivative of δẋ read back in minimal coordinates.
struct DualRhs<'a> {
    model: &'a Model,
    t: f64,
    y0: &'a [f64],
    lay: Layout,
    ml: MinimalLayout,
    /// The nominal attitude Λ0, normalised.
    l0: Quaternion<f64>,
    /// The nominal body rates ω0 (3), rad/s.
    omega0: Vector3<f64>,
    ws: Workspace<Dual64>,
    /// The dual state (13 + 2n) and its rate.
    yd: Vec<Dual64>,
    fd: Vec<Dual64>,
    /// The held inputs, their derivative parts the input direction of a B column.
    controls_d: Controls<Dual64>,
}

impl<'a> DualRhs<'a> {
    fn new(model: &'a Model, t: f64, y0: &'a [f64], controls: &Controls) -> Self {
        let n = model.n_modes();
        let lay = model.layout();
        let mut l0 = quat(&y0[lay.quaternion()]);
        l0 /= l0.norm();
        let omega0 = Vector3::new(y0[lay.omega().start], y0[lay.omega().start + 1], y0[lay.omega().start + 2]);
        let controls_d: Controls<Dual64> = Controls {
            force: controls.force.map(|v| dual(v, 0.0)),
            torque: controls.torque.map(|v| dual(v, 0.0)),
            modal_force: (0..n).map(|k| dual(controls.modal_force.get(k).copied().unwrap_or(0.0), 0.0)).collect(),
            probe_forces: controls.probe_forces.iter().map(|f| f.map(|v| dual(v, 0.0))).collect(),
        };
        DualRhs {
            model,
            t,
            y0,
            lay,
            ml: MinimalLayout(n),
            l0,
            omega0,
            ws: Workspace::new(model),
            yd: vec![dual(0.0, 0.0); lay.dim()],
            fd: vec![dual(0.0, 0.0); lay.dim()],
            controls_d,
        }
    }

    /// The dual state: y0 moved along the minimal direction `dx` (12 + 2n; `None`: not at
    /// all), the attitude as Λ = Λ0 ⊗ (1, δθ/2), so dΛ = ½ Λ0 ⊗ (0, δθ).  Returns dΛ.
    fn load_state(&mut self, dx: Option<&[f64]>) -> Quaternion<f64> {
        let dx_or_zero = |i: usize| dx.map_or(0.0, |d| d[i]);
        for (v, &y) in self.yd.iter_mut().zip(self.y0) {
            *v = dual(y, 0.0);
        }
        for (minimal, full) in self.ml.shared_blocks(self.lay) {
            for (i, j) in minimal.zip(full) {
                self.yd[j].eps = dx_or_zero(i);
            }
        }
        let th = self.ml.attitude().start;
        let dtheta = Vector3::new(dx_or_zero(th), dx_or_zero(th + 1), dx_or_zero(th + 2));
        let dl = self.l0 * Quaternion::from_imag(dtheta) * 0.5;
        let ql = self.lay.quaternion().start;
        for (i, v) in [self.l0.w, self.l0.i, self.l0.j, self.l0.k].into_iter().enumerate() {
            self.yd[ql + i] = dual(v, [dl.w, dl.i, dl.j, dl.k][i]);
        }
        dl
    }

    /// The derivative of the rate `fd` in minimal coordinates into `col` (12 + 2n), dΛ the
    /// attitude direction of [`load_state`](Self::load_state):
    /// δθ̇ = 2 vec(Λ0* ⊗ dΛ̇) − vec((0, ω0) ⊗ Λ0* ⊗ dΛ)  (docs/formulation.md §7).
    fn minimal_rate(&self, dl: Quaternion<f64>, col: &mut [f64]) {
        let (fd, ql) = (&self.fd, self.lay.quaternion().start);
        let dldot = Quaternion::new(fd[ql].eps, fd[ql + 1].eps, fd[ql + 2].eps, fd[ql + 3].eps);
        let conj = self.l0.conjugate();
        let dtheta_dot = (conj * dldot).imag() * 2.0 - (Quaternion::from_imag(self.omega0) * conj * dl).imag();
        for (a, i) in self.ml.attitude().enumerate() {
            col[i] = dtheta_dot[a];
        }
        for (minimal, full) in self.ml.shared_blocks(self.lay) {
            for (i, j) in minimal.zip(full) {
                col[i] = fd[j].eps;
            }
        }
    }

    /// One dual evaluation: the state along `dx` (see [`load_state`](Self::load_state)) and
    /// the inputs along the derivative parts of `controls_d`; the derivative of δẋ into `col`.
    fn column(&mut self, dx: Option<&[f64]>, col: &mut [f64]) -> Result<(), CoreError> {
        let dl = self.load_state(dx);
        dynamics::rhs_generic(self.model, &mut self.ws, self.t, &self.yd, &Drive::free(&self.controls_d), &mut self.fd)?;
        self.minimal_rate(dl, col);
        Ok(())
    }

    /// A (12 + 2n square): one column per unit direction of the minimal state.
    fn a_matrix(&mut self) -> Result<DMatrix<f64>, CoreError> {
        let dim = self.ml.dim();
        let mut a = DMatrix::zeros(dim, dim);
        let mut col = vec![0.0; dim];
        let mut dx = vec![0.0; dim];
        for j in 0..dim {
            dx.fill(0.0);
            dx[j] = 1.0;
            self.column(Some(&dx), &mut col)?;
            a.column_mut(j).copy_from_slice(&col);
        }
        Ok(a)
    }

    /// The real parts of the accelerations of the last evaluation,
    /// `[R̈_O (3), ω̇ (3), q̈ (n)]` ([`LinearModel::residual`]).
    fn residual(&self) -> Vec<f64> {
        let lay = self.lay;
        lay.velocity().chain(lay.omega()).chain(lay.qdot()).map(|i| self.fd[i].re).collect()
    }

    /// B (12 + 2n × inputs) and its column names: each input column is a generalised force
    /// (F_t, F_r, F_f) at O and in the modes ([`generalised_input`]).
    fn b_matrix(&mut self, inputs: &[Input]) -> Result<(DMatrix<f64>, Vec<String>), CoreError> {
        let (n, y0) = (self.ml.0, self.y0);
        let q0 = &y0[self.lay.q()];
        let mut col = vec![0.0; self.ml.dim()];
        let mut input_names = Vec::new();
        let mut b_cols: Vec<Vec<f64>> = Vec::new();
        for input in inputs {
            input_names.extend(input.names(n));
            for e in 0..input.width(n) {
                let (force, torque, modal) = generalised_input(self.model, input, e, q0)?;
                for a in 0..3 {
                    self.controls_d.force[a].eps = force[a];
                    self.controls_d.torque[a].eps = torque[a];
                }
                for k in 0..n {
                    self.controls_d.modal_force[k].eps = modal[k];
                }
                self.column(None, &mut col)?;
                b_cols.push(col.clone());
            }
        }
        for a in 0..3 {
            self.controls_d.force[a].eps = 0.0;
            self.controls_d.torque[a].eps = 0.0;
        }
        for f in &mut self.controls_d.modal_force {
            f.eps = 0.0;
        }
        let b = DMatrix::from_fn(self.ml.dim(), b_cols.len(), |r, c| b_cols[c][r]);
        Ok((b, input_names))
    }
}

/// The generalised force (F_t (3), F_r (3), F_f (n)) of the unit input `e` of `input` at
/// the modal coordinates `q0`.
fn generalised_input(model: &Model, input: &Input, e: usize, q0: &[f64]) -> Result<(Vector3<f64>, Vector3<f64>, Vec<f64>), CoreError> {
    let n = model.n_modes();
    let (mut force, mut torque, mut modal) = (Vector3::zeros(), Vector3::zeros(), vec![0.0; n]);
    match input {
        Input::Torque => torque[e] = 1.0,
        Input::Force => force[e] = 1.0,
        Input::ModalForce => modal[e] = 1.0,
        Input::ProbeForce(p) => {
            // A force at the node: its generalised force at q0 (Eqs. 19-22), exact because
            // it is linear in the force.
            let node = probe_node(model, "inputs", p)?;
            let mut unit = Vector3::zeros();
            unit[e] = 1.0;
            let mut gf = GeneralisedForce { force, torque, modal: &mut modal };
            node.generalised_force(n, q0, unit, false, &mut gf);
            (force, torque) = (gf.force, gf.torque);
        }
    }
    Ok((force, torque, modal))
}

/// C (outputs × 12 + 2n) and its row names: state blocks are rows of the identity; a
/// probe's rows are [`probe_rows`].
fn c_matrix(model: &Model, q0: &[f64], outputs: &[Output]) -> Result<(DMatrix<f64>, Vec<String>), CoreError> {
    let n = model.n_modes();
    let ml = MinimalLayout(n);
    let dim = ml.dim();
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
                c_rows.extend(probe_rows(ml, probe_node(model, "outputs", p)?, q0));
            }
        }
    }
    let c = DMatrix::from_fn(c_rows.len(), dim, |r, col| c_rows[r][col]);
    Ok((c, output_names))
}

/// The three rows (12 + 2n each) of a probe's displacement u_f (Eq. 10) at `q0`,
/// differentiated along each q direction: Φ − [q0ᵀ H^a]_a in the foreshortening formulation.
fn probe_rows(ml: MinimalLayout, node: &NodeTerms, q0: &[f64]) -> Vec<Vec<f64>> {
    let mut rows = vec![vec![0.0; ml.dim()]; 3];
    let mut qd: Vec<Dual64> = q0.iter().map(|&v| dual(v, 0.0)).collect();
    for (k, col) in ml.q().enumerate() {
        qd[k].eps = 1.0;
        let u = node.displacement(&qd);
        qd[k].eps = 0.0;
        for (a, row) in rows.iter_mut().enumerate() {
            row[col] = u[a].eps;
        }
    }
    rows
}
