//! The simulator: a shared immutable [`Model`], optionally a [`PrescribedMotion`] of the
//! body frame, the mutable [`State`] and private scratch, advanced by an adaptive Dormand-Prince integrator of `sailcore-ode` (`run`: 5(4), scipy's
//! RK45, or 8(5,3), scipy's DOP853) or by fixed steps for control loops (`step`).

use std::ops::ControlFlow;
use std::sync::Arc;

use nalgebra::Vector3;
use sailcore_ode::{Dop853, Dopri5, Lawson45, Num, OdeError, OdeSystem, Options, RhsError, Stepper};

use crate::dynamics::{self, invariants, Controls, Drive, Workspace};
use crate::layout::Layout;
use crate::error::CoreError;
use crate::interrupt::{Interrupt, InterruptHandle, POLL_EVALUATIONS};
use crate::modal_flow::ModalFlow;
use crate::model::Model;
use crate::prescribed::PrescribedMotion;

/// The state of a simulation: a plain value, cheap to copy, save and compare.
#[derive(Clone, Debug, PartialEq)]
pub struct State {
    /// Time t, s.
    pub t: f64,
    /// State vector (13 + 2n), layout of [`Layout`] (Eq. 52); with a prescribed motion its
    /// ω block holds the prescribed ω(t).
    pub y: Vec<f64>,
    /// Inputs held constant until changed.
    pub controls: Controls,
}

impl State {
    /// At rest at t = 0 in `layout`: O at the origin and still, identity attitude, undeformed,
    /// no inputs held (where [`Simulator::new`] starts).
    pub fn at_rest(layout: Layout) -> State {
        let mut y = vec![0.0; layout.dim()];
        y[layout.quaternion().start] = 1.0;
        State { t: 0.0, y, controls: Controls { modal_force: vec![0.0; layout.n_modes()], ..Default::default() } }
    }
}

/// Integrator settings of one `run` (scipy's names).
#[derive(Clone, Debug, PartialEq)]
pub struct RunOptions {
    pub rtol: f64,
    pub atol: f64,
    pub first_step: Option<f64>,
    pub max_step: f64,
    /// Largest number of accepted steps of one run.
    pub max_steps: usize,
    /// The adaptive integrator.
    pub method: Method,
    /// Largest memory of the samples a run without `t_eval` stores (one per accepted step),
    /// bytes; default [`MAX_BYTES`](crate::limits::MAX_BYTES) (2 GiB).  A run that reaches
    /// it stops with an integration error ("output limit reached ... give t_eval") and keeps
    /// every sample stored and the state reached, as the other limits do.
    pub max_stored_bytes: u64,
}

/// The adaptive integrator of a run (scipy's names).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Method {
    /// Dormand-Prince 5(4), scipy's `RK45` (MATLAB's ode45): the paper's integrator.
    #[default]
    Rk45,
    /// Dormand-Prince 8(5,3), scipy's `DOP853`: fewer evaluations at tight tolerances.
    Dop853,
    /// Lawson's integrating-factor Dormand-Prince 5(4) on the exact flow of the free-free
    /// elastic oscillators ([`ModalFlow`](crate::modal_flow::ModalFlow)): steps not limited
    /// by the highest mode when the nonlinear coupling is slow (docs/formulation.md).
    Lawson45,
}

impl Method {
    /// Parse "RK45" | "DOP853".
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "RK45" => Some(Self::Rk45),
            "DOP853" => Some(Self::Dop853),
            "LAWSON45" => Some(Self::Lawson45),
            _ => None,
        }
    }
    /// The name used in the APIs.
    pub fn name(self) -> &'static str {
        match self {
            Self::Rk45 => "RK45",
            Self::Dop853 => "DOP853",
            Self::Lawson45 => "LAWSON45",
        }
    }
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions { rtol: 1e-6, atol: 1e-9, first_step: None, max_step: f64::INFINITY, max_steps: 10_000_000, method: Method::Rk45, max_stored_bytes: crate::limits::MAX_BYTES }
    }
}

/// Samples of a run: shapes with T samples, n modes, P probes.
#[derive(Clone, Debug, Default)]
pub struct Trajectory {
    /// Times (T), s.
    pub t: Vec<f64>,
    /// States (T × (13 + 2n)), row-major; quaternions normalised.
    pub y: Vec<f64>,
    /// Energy T̃ + ½ qᵀKq (T), J.
    pub energy: Vec<f64>,
    /// Linear momentum (T × 3), inertial, N s.
    pub linear_momentum: Vec<f64>,
    /// Angular momentum about the inertial origin (T × 3), inertial, N m s.
    pub angular_momentum: Vec<f64>,
    /// Elastic displacement u_f of every probe (T × P × 3), body frame, m.
    pub probes: Vec<f64>,
    /// Largest |u_f| over every probe and sample (0 without probes or samples), m: with
    /// [`ModalBody::size`](crate::ModalBody::size) it tells whether the run left the
    /// small-deformation range of the modes ([`Trajectory::is_large_deformation`]).
    pub max_probe_displacement: f64,
    /// Held inputs of a recording ([`Simulator::start_recording`]), T × (6 + n): force (3,
    /// N) and torque (3, N m) at O, body frame, and the modal forces (n), those held over the
    /// step that ended at each sample (at the first: those held when recording started);
    /// empty for a run, whose inputs are held throughout.
    pub controls: Vec<f64>,
    /// Right-hand side evaluations, accepted steps, rejected steps of the run (of a
    /// recording: the evaluations of its fixed steps, and the steps).
    pub nfev: usize,
    pub nsteps: usize,
    pub nrejected: usize,
}

/// Probe displacements above this fraction of the body's size
/// ([`ModalBody::size`](crate::ModalBody::size)) are outside the small-deformation range the
/// modes describe ([`Trajectory::is_large_deformation`]).
pub const LARGE_DEFORMATION_RATIO: f64 = 0.05;

impl Trajectory {
    /// Whether the run went far outside the small-deformation range of the modes: the
    /// largest probe displacement exceeds [`LARGE_DEFORMATION_RATIO`] (5 %) of `body_size`
    /// (m, normally [`ModalBody::size`](crate::ModalBody::size) of the model's body).  The
    /// linear modes and, for the conventional formulation, the missing geometric stiffening
    /// make such results unphysical: a caller should warn.
    pub fn is_large_deformation(&self, body_size: f64) -> bool {
        self.max_probe_displacement > LARGE_DEFORMATION_RATIO * body_size
    }

    /// Memory of one sample of a state of `dim` values and `probes` probes, bytes.
    pub fn bytes_per_sample(dim: usize, probes: usize) -> u64 {
        crate::limits::f64_bytes(1, (dim + 7 + 3 * probes) as u64)
    }

    /// Reserve room for `samples` more samples of a state of `dim` values and `probes`
    /// probes, fallibly ([`CoreError::OutOfMemory`] instead of an abort).
    pub fn try_reserve(&mut self, samples: usize, dim: usize, probes: usize) -> Result<(), CoreError> {
        use crate::limits::try_reserve;
        let what = "the run's samples";
        try_reserve(&mut self.t, samples, what)?;
        try_reserve(&mut self.y, samples.saturating_mul(dim), what)?;
        try_reserve(&mut self.energy, samples, what)?;
        try_reserve(&mut self.linear_momentum, samples.saturating_mul(3), what)?;
        try_reserve(&mut self.angular_momentum, samples.saturating_mul(3), what)?;
        try_reserve(&mut self.probes, samples.saturating_mul(probes).saturating_mul(3), what)
    }
}

/// How a run ended: `error` is `None` when `t_end` was reached; otherwise the trajectory
/// holds every sample up to the time reached and the simulator stands there.
#[derive(Debug)]
pub struct RunOutcome {
    pub trajectory: Trajectory,
    pub error: Option<CoreError>,
}

/// Append the held inputs `[force, torque, modal_force]` to a recording.
fn push_controls(rec: &mut Trajectory, c: &Controls) {
    rec.controls.extend_from_slice(c.force.as_slice());
    rec.controls.extend_from_slice(c.torque.as_slice());
    rec.controls.extend_from_slice(&c.modal_force);
}

/// The ODE system handed to the integrator: the model, the simulator's workspace and what
/// drives the body (held controls, prescribed motion, origin of the position block).
struct System<'a> {
    model: &'a Model,
    ws: &'a mut Workspace,
    drive: Drive<'a>,
    /// The core error behind the integrator's `RhsError`, re-raised with the time reached.
    failure: Option<CoreError>,
    /// Cancellation hook, polled at evaluation 0 and every `POLL_EVALUATIONS` evaluations.
    interrupt: Option<&'a InterruptHandle>,
    /// Evaluations since the system was made.
    evals: usize,
    /// `(t0, t_end)` of a run, for the hook's progress (`None` for a fixed step).
    span: Option<(f64, f64)>,
}

impl<'a> System<'a> {
    fn new(model: &'a Model, ws: &'a mut Workspace, drive: Drive<'a>, interrupt: Option<&'a InterruptHandle>) -> Self {
        System { model, ws, drive, failure: None, interrupt, evals: 0, span: None }
    }
}

impl OdeSystem for System<'_> {
    fn dim(&self) -> usize {
        self.model.state_dim()
    }
    #[inline]
    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<(), RhsError> {
        if let Some(hook) = self.interrupt {
            if self.evals % POLL_EVALUATIONS == 0 {
                if let Some((t0, t1)) = self.span.filter(|(t0, t1)| t1 > t0) {
                    hook.progress(((t - t0) / (t1 - t0)).clamp(0.0, 1.0));
                }
            }
            if self.evals % POLL_EVALUATIONS == 0 && hook.interrupted() {
                // The time is replaced by the time reached (`CoreError::at_time`).
                self.failure = Some(CoreError::Interrupted { t });
                return Err(RhsError::new("interrupted"));
            }
        }
        self.evals += 1;
        dynamics::rhs(self.model, self.ws, t, y, &self.drive, dydt).map_err(|e| {
            let msg = e.to_string();
            self.failure = Some(e);
            RhsError::new(msg)
        })
    }
}

/// The integrators of [`Simulator::step`]: RK45's always, the others built when first
/// chosen ([`Simulator::set_step_method`]; LAWSON45's flow costs O((6 + n)³) once).
#[derive(Clone, Debug)]
struct FixedSteppers {
    method: Method,
    rk45: Dopri5,
    dop853: Option<Dop853>,
    lawson45: Option<Lawson45<ModalFlow>>,
}

/// A simulator of one model: the shared immutable model, an optional prescribed reference
/// motion, the state and private scratch sized once.  Cheap to clone; clones share the
/// model and the prescribed motion.
#[derive(Clone, Debug)]
pub struct Simulator {
    model: Arc<Model>,
    prescribed: Option<Arc<dyn PrescribedMotion>>,
    state: State,
    /// Scratch of the right-hand side and of the invariants.
    ws: Workspace,
    /// Scratch state (13 + 2n): a run's initial relative state, a fixed step's working copy.
    scratch: Vec<f64>,
    /// Scratch modal forces (n): the held ones a failing `step_with` restores.
    saved_modal: Vec<f64>,
    /// The fixed steps of [`step`](Self::step), by [`step_method`](Self::step_method).
    fixed: FixedSteppers,
    /// Cancellation hook of `run` and `step`.
    interrupt: Option<InterruptHandle>,
    /// The samples of a stepping run, while recording ([`start_recording`](Self::start_recording)).
    recording: Option<Trajectory>,
}

/// Scale Euler parameters (4) to unit norm (a zero quaternion is left alone).  Divides by
/// the largest |λ_i| first, so that neither 1e155 (whose squares overflow) nor 1e-170
/// (whose squares underflow) loses the direction.
fn normalise_quaternion(q: &mut [f64]) {
    let big = q.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if big > 0.0 && big.is_finite() {
        q.iter_mut().for_each(|v| *v /= big);
        let norm = q.iter().map(|v| v * v).sum::<f64>().sqrt();
        q.iter_mut().for_each(|v| *v /= norm);
    }
}

/// The core error of an integrator failure; a failure of the right-hand side (`failure`)
/// is re-raised with the time reached, not its stage time.
fn map_ode_error(e: OdeError, failure: Option<CoreError>) -> CoreError {
    if let Some(f) = failure {
        return match e.time_reached() {
            Some(t) => f.at_time(t),
            None => f,
        };
    }
    match e.time_reached() {
        Some(t) => CoreError::Integration { t, reason: e.to_string() },
        None => match e {
            OdeError::InvalidOption { field, expected, got } => CoreError::InvalidInput { field: field.to_string(), expected, got },
            other => CoreError::Integration { t: f64::NAN, reason: other.to_string() },
        },
    }
}

/// The spacing of f64 values at `t` (s): a step shorter than half of it leaves t unchanged.
fn ulp(t: f64) -> f64 {
    let a = t.abs();
    f64::from_bits(a.to_bits() + 1) - a
}

/// The first non-finite held input, named (`force`, `torque`, `modal_force`).
fn check_finite_controls(force: Option<&[f64]>, torque: Option<&[f64]>, modal_force: Option<&[f64]>) -> Result<(), CoreError> {
    for (field, values) in [("force", force), ("torque", torque), ("modal_force", modal_force)] {
        if let Some(i) = values.and_then(|v| v.iter().position(|x| !x.is_finite())) {
            let got = values.map_or(0.0, |v| v[i]);
            return Err(CoreError::InvalidInput { field: field.into(), expected: "finite values".into(), got: format!("{got} at index {i}") });
        }
    }
    Ok(())
}

fn quasi_static_lawson(model: &Model) -> CoreError {
    CoreError::InvalidInput {
        field: "method".into(),
        expected: "\"RK45\" or \"DOP853\" for a model with quasi-static coordinates (LAWSON45 would propagate them as oscillators)".into(),
        got: format!("\"LAWSON45\" with quasi_static = {:?}", model.quasi_static),
    }
}

/// Append the sample of the integrated state `y` (position relative to `origin`) at `t` to
/// `traj.t`, `traj.y`: absolute position, unit quaternion and, with a prescribed motion,
/// its ω(t) (the truth; the integrated copy only carries ω̇).  Allocates nothing within
/// the reserved capacity.
fn push_sample(traj: &mut Trajectory, lay: Layout, origin: &Vector3<f64>, prescribed: Option<&dyn PrescribedMotion>, t: f64, y: &[f64]) -> Result<(), CoreError> {
    let omega = prescribed.map(|p| p.omega(t)).transpose()?;
    let start = traj.y.len();
    traj.y.extend_from_slice(y);
    let sample = &mut traj.y[start..];
    for (r, o) in sample[lay.position()].iter_mut().zip(origin.iter()) {
        *r += o;
    }
    normalise_quaternion(&mut sample[lay.quaternion()]);
    if let Some(w) = omega {
        sample[lay.omega()].copy_from_slice(w.as_slice());
    }
    traj.t.push(t);
    Ok(())
}

/// Fill the derived outputs of every sample of `traj` (energy, momenta, probe
/// displacements) once the run is over, so that the integrator's path owns the workspace
/// alone.  The samples carry their (prescribed) ω, so no callback runs here.
fn fill_outputs(model: &Model, ws: &mut Workspace, traj: &mut Trajectory) {
    let lay = model.layout();
    let Trajectory { t, y, energy, linear_momentum, angular_momentum, probes, .. } = &mut *traj;
    let controls = Controls::default();
    let mut max_u2 = 0.0f64;
    for (&t, sample) in t.iter().zip(y.chunks_exact(lay.dim())) {
        let inv = invariants(model, ws, t, sample, &Drive::free(&controls), None).expect("a free state's invariants need no callback");
        energy.push(inv.energy);
        linear_momentum.extend_from_slice(inv.linear_momentum.as_slice());
        angular_momentum.extend_from_slice(inv.angular_momentum.as_slice());
        let q = &sample[lay.q()];
        for (_, node) in &model.probes {
            let u = node.displacement(q);
            max_u2 = max_u2.max(u.norm_squared());
            probes.extend_from_slice(u.as_slice());
        }
    }
    traj.max_probe_displacement = max_u2.sqrt();
}

impl Simulator {
    /// A simulator of free motion, checked: the body's rigid inertia must be regular
    /// ([`ModalBody::check_free_rigid_inertia`](crate::ModalBody::check_free_rigid_inertia)).
    pub fn try_new(model: Arc<Model>) -> Result<Self, CoreError> {
        model.body().check_free_rigid_inertia()?;
        Ok(Self::new(model))
    }

    /// A simulator of free motion at rest at t = 0: identity attitude, undeformed, O at the
    /// origin, no controls held.  Unchecked: a body whose masses lie on one line fails at
    /// the first evaluation with [`CoreError::SingularMass`] ([`try_new`](Self::try_new)
    /// refuses it up front).
    pub fn new(model: Arc<Model>) -> Self {
        let lay = model.layout();
        let ws = Workspace::new(&model);
        let rk45 = Dopri5::new(lay.dim(), Options::default()).expect("default options are valid");
        let fixed = FixedSteppers { method: Method::Rk45, rk45, dop853: None, lawson45: None };
        Simulator {
            state: State::at_rest(lay),
            model,
            prescribed: None,
            ws,
            scratch: vec![0.0; lay.dim()],
            saved_modal: vec![0.0; lay.n_modes()],
            fixed,
            interrupt: None,
            recording: None,
        }
    }

    /// A simulator whose body frame follows `motion` (only q responds), at rest at t = 0
    /// otherwise; ω is set from `motion` at t = 0, so a failing callback surfaces here.
    pub fn with_prescribed(model: Arc<Model>, motion: Arc<dyn PrescribedMotion>) -> Result<Self, CoreError> {
        let mut sim = Simulator::new(model);
        let w = motion.omega(0.0)?;
        let o = sim.model.layout().omega();
        sim.state.y[o].copy_from_slice(w.as_slice());
        sim.prescribed = Some(motion);
        Ok(sim)
    }

    /// The shared model.
    pub fn model(&self) -> &Arc<Model> {
        &self.model
    }
    /// The prescribed reference motion, if any.
    pub fn prescribed(&self) -> Option<&Arc<dyn PrescribedMotion>> {
        self.prescribed.as_ref()
    }
    /// The current state.
    pub fn state(&self) -> &State {
        &self.state
    }

    /// Install (or, with `None`, remove) the cancellation hook of [`run`](Self::run) and
    /// [`step`](Self::step): polled at the first right-hand-side evaluation of each call and
    /// then every [`POLL_EVALUATIONS`] evaluations; when it fires, `run` ends with
    /// `RunOutcome.error = Some(CoreError::Interrupted { t })` and the trajectory up to the
    /// time reached `t` (as an integration failure), `step` returns that error with the
    /// state unchanged.  Clones of the simulator share the hook.
    pub fn set_interrupt(&mut self, interrupt: Option<Arc<dyn Interrupt>>) {
        self.interrupt = interrupt.map(InterruptHandle);
    }

    /// The cancellation hook, if any.
    pub fn interrupt(&self) -> Option<&Arc<dyn Interrupt>> {
        self.interrupt.as_ref().map(|h| &h.0)
    }

    /// Replace the state (validated: length, finiteness, a non-zero quaternion, which is
    /// normalised; the controls as [`set_controls`](Self::set_controls)).  With a
    /// prescribed motion, ω is overwritten by the prescribed value.  On error nothing
    /// changes.  Takes the vectors over (no copy).
    pub fn set_state(&mut self, state: State) -> Result<(), CoreError> {
        self.replace_state(state, false)
    }

    /// Put back a state this simulator (or one of the same model) had, exactly: validated
    /// as [`set_state`](Self::set_state) but neither normalised nor overwritten by a
    /// prescribed ω, so that a checkpoint continues bit for bit.
    pub fn restore(&mut self, state: State) -> Result<(), CoreError> {
        self.replace_state(state, true)
    }

    fn replace_state(&mut self, mut state: State, exact: bool) -> Result<(), CoreError> {
        let lay = self.model.layout();
        let dim = lay.dim();
        if state.y.len() != dim {
            return Err(CoreError::InvalidInput { field: "state".into(), expected: format!("{dim} values"), got: format!("{}", state.y.len()) });
        }
        if let Some(i) = state.y.iter().position(|v| !v.is_finite()) {
            return Err(CoreError::InvalidInput { field: "state".into(), expected: "finite values".into(), got: format!("{} at index {i}", state.y[i]) });
        }
        if !state.t.is_finite() {
            return Err(CoreError::InvalidInput { field: "t".into(), expected: "a finite time".into(), got: state.t.to_string() });
        }
        let q_max = state.y[lay.quaternion()].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if !(q_max > 0.0) {
            return Err(CoreError::InvalidInput { field: "quaternion".into(), expected: "a non-zero quaternion".into(), got: "zero".into() });
        }
        let controls = self.checked_controls(state.controls)?;
        if !exact {
            if let Some(p) = &self.prescribed {
                let w = p.omega(state.t)?;
                state.y[lay.omega()].copy_from_slice(w.as_slice());
            }
            normalise_quaternion(&mut state.y[lay.quaternion()]);
        }
        self.state = State { t: state.t, y: state.y, controls };
        Ok(())
    }

    /// `controls` validated, with empty modal forces made zeros (n).
    fn checked_controls(&self, controls: Controls) -> Result<Controls, CoreError> {
        let n = self.model.n_modes();
        let modal = if controls.modal_force.is_empty() { vec![0.0; n] } else { controls.modal_force };
        if modal.len() != n {
            return Err(CoreError::InvalidInput { field: "modal_force".into(), expected: format!("{n} values"), got: format!("{}", modal.len()) });
        }
        check_finite_controls(Some(controls.force.as_slice()), Some(controls.torque.as_slice()), Some(&modal))?;
        self.check_probe_forces(controls.probe_forces.iter().flat_map(|f| f.iter().copied()), controls.probe_forces.len() * 3)?;
        Ok(Controls { force: controls.force, torque: controls.torque, modal_force: modal, probe_forces: controls.probe_forces })
    }

    /// `Ok` for `len` finite values, 3 per probe of the model (or none).
    fn check_probe_forces(&self, mut values: impl Iterator<Item = f64>, len: usize) -> Result<(), CoreError> {
        let p = self.model.probe_terms().len();
        if len != 0 && len != 3 * p {
            return Err(CoreError::InvalidInput {
                field: "probe_forces".into(),
                expected: format!("one force per probe ({p}: {}), or none", self.model.probe_names().collect::<Vec<_>>().join(", ")),
                got: format!("{}", len / 3),
            });
        }
        match values.position(|v| !v.is_finite()) {
            Some(i) => Err(CoreError::InvalidInput { field: "probe_forces".into(), expected: "finite forces in N".into(), got: format!("a non-finite value at element {i}") }),
            None => Ok(()),
        }
    }

    /// Hold forces at the probe nodes ([`Controls::probe_forces`]): `forces` (P, the probes
    /// in [`Model::probe_terms`] order, body frame, N, not following the nodal rotation) or
    /// empty for none.  Allocates nothing once as many forces have been held (the control
    /// loop's path, e.g. an FMU's tip-vane inputs); on error nothing changes.
    pub fn update_probe_forces(&mut self, forces: &[Vector3<f64>]) -> Result<(), CoreError> {
        self.check_probe_forces(forces.iter().flat_map(|f| f.iter().copied()), forces.len() * 3)?;
        let held = &mut self.state.controls.probe_forces;
        held.resize(forces.len(), Vector3::zeros());
        held.copy_from_slice(forces);
        Ok(())
    }

    /// Set the held inputs (force and torque at O, body frame, N and N m; modal forces (n),
    /// or empty for zeros).  On error nothing changes.
    pub fn set_controls(&mut self, controls: Controls) -> Result<(), CoreError> {
        self.state.controls = self.checked_controls(controls)?;
        Ok(())
    }

    /// Update some of the held inputs in place, allocating nothing (the control loop's
    /// path): the force and torque at O (body frame, N and N m) and the modal forces (n).
    /// Validated as [`set_controls`](Self::set_controls); on error nothing changes.
    pub fn update_controls(&mut self, force: Option<&[f64; 3]>, torque: Option<&[f64; 3]>, modal_force: Option<&[f64]>) -> Result<(), CoreError> {
        let n = self.model.n_modes();
        if let Some(m) = modal_force {
            if m.len() != n {
                return Err(CoreError::InvalidInput { field: "modal_force".into(), expected: format!("{n} values"), got: format!("{}", m.len()) });
            }
        }
        check_finite_controls(force.map(|f| &f[..]), torque.map(|f| &f[..]), modal_force)?;
        let c = &mut self.state.controls;
        if let Some(f) = force {
            c.force = Vector3::from(*f);
        }
        if let Some(tq) = torque {
            c.torque = Vector3::from(*tq);
        }
        if let Some(m) = modal_force {
            c.modal_force.copy_from_slice(m);
        }
        Ok(())
    }

    /// Integrate adaptively from the current state to exactly `t_end` (≥ t), with output at
    /// `t_eval` (sorted, within [t, t_end]) or, when `None`, at the start and at every
    /// accepted step.  The simulator is left at the final state (or at the time reached).
    ///
    /// Copies nothing per step: the integrator carries R_O − R_O(t) (see [`Drive::origin`])
    /// on the simulator's own workspace.  With `t_eval`, the output arrays are reserved up
    /// front, so the allocations of a run do not depend on its number of steps.
    pub fn run(&mut self, t_end: f64, options: &RunOptions, t_eval: Option<&[f64]>) -> Result<RunOutcome, CoreError> {
        let t0 = self.state.t;
        if !(t_end.is_finite() && t_end >= t0) {
            return Err(CoreError::InvalidInput { field: "t_end".into(), expected: format!("a finite time >= t = {t0}"), got: t_end.to_string() });
        }
        self.model.check_sun_distance(&self.state.y[self.model.layout().position()])?;
        // Tolerances that accept any error (scenario rtol = 1e292, atol = 1e308 ran "fine").
        if options.rtol > 1.0 {
            return Err(CoreError::InvalidInput { field: "rtol".into(), expected: "a relative tolerance <= 1 (above 1 any error passes)".into(), got: Num(options.rtol).to_string() });
        }
        if options.atol >= 1.0 {
            return Err(CoreError::InvalidInput {
                field: "atol".into(),
                expected: "an absolute tolerance < 1 (the quaternion's components are at most 1: atol >= 1 accepts any attitude)".into(),
                got: Num(options.atol).to_string(),
            });
        }
        if let Some(te) = t_eval {
            let per = Trajectory::bytes_per_sample(self.model.state_dim(), self.model.probes.len());
            crate::limits::check_bytes("t_eval", format!("{} samples", crate::limits::count(te.len() as u64)), per.saturating_mul(te.len() as u64))?;
        }
        // A run that cannot reach t_end within max_steps steps of at most max_step would
        // only burn time until max_steps ends it: refuse it up front.
        let min_steps_needed = (t_end - t0) / options.max_step;
        if options.max_step > 0.0 && min_steps_needed > options.max_steps as f64 {
            return Err(CoreError::InvalidInput {
                field: "max_step".into(),
                expected: format!("a step size >= (t_end - t) / max_steps = {} s (t_end - t = {} s, max_steps = {})", Num((t_end - t0) / options.max_steps as f64), Num(t_end - t0), options.max_steps),
                got: format!("{} s, which needs at least {} steps", Num(options.max_step), Num(min_steps_needed.ceil())),
            });
        }
        let dim = self.model.state_dim();
        let opts = Options {
            rtol: options.rtol,
            atol: options.atol.into(),
            first_step: options.first_step,
            max_step: options.max_step,
            max_num_steps: options.max_steps.max(1),
            // The heuristic first step sees only the initial derivatives: from rest it can
            // span many periods of a stiff mode, whose first trial step then throws q far
            // out of range (SingularMass at t = 0).  A tenth of the shortest period bounds it.
            first_step_limit: self.first_step_limit(),
        };
        match options.method {
            Method::Rk45 => self.run_method(Dopri5::new(dim, opts).map_err(|e| map_ode_error(e, None))?, t_end, t_eval, options.max_stored_bytes),
            Method::Dop853 => self.run_method(Dop853::new(dim, opts).map_err(|e| map_ode_error(e, None))?, t_end, t_eval, options.max_stored_bytes),
            Method::Lawson45 => {
                self.lawson_allowed()?;
                let flow = ModalFlow::new(&self.model, &mut self.ws, self.prescribed.is_some())?;
                self.run_method(Lawson45::new(dim, opts, flow).map_err(|e| map_ode_error(e, None))?, t_end, t_eval, options.max_stored_bytes)
            }
        }
    }

    /// A tenth of the shortest modal period, s (2π / (10 max Ω_k)); infinite without modes.
    fn first_step_limit(&self) -> f64 {
        let w = self.model.body().omega().iter().fold(0.0f64, |a, &w| a.max(w));
        if w > 0.0 {
            std::f64::consts::TAU / (10.0 * w)
        } else {
            f64::INFINITY
        }
    }

    /// [`run`](Self::run) with the validated inputs and a fresh integrator.  Borrows the
    /// simulator's fields disjointly: the integrator's system holds the model, the
    /// workspace and the drive; the output callback only appends samples.  Output arrays
    /// are reserved for `t_eval` up front and filled in place; with every-step output they
    /// grow with the steps.
    fn run_method<I: Stepper>(&mut self, mut rk: I, t_end: f64, t_eval: Option<&[f64]>, max_stored_bytes: u64) -> Result<RunOutcome, CoreError> {
        let t0 = self.state.t;
        let lay = self.model.layout();
        let probes = self.model.probes.len();
        let mut traj = Trajectory::default();
        if let Some(te) = t_eval {
            traj.try_reserve(te.len(), lay.dim(), probes)?;
        }
        // Without t_eval every accepted step is stored: at most `max_stored_bytes` of samples
        // (at least the first sample, so that the state reached is always recorded).
        let per_sample = Trajectory::bytes_per_sample(lay.dim(), probes);
        let max_stored = ((max_stored_bytes / per_sample) as usize).max(1);
        // The integrator carries R_O − origin (Drive::origin).
        let origin = Vector3::from_column_slice(&self.state.y[lay.position()]);
        self.scratch.copy_from_slice(&self.state.y);
        self.scratch[lay.position()].fill(0.0);
        rk.init(t0, &self.scratch).map_err(|e| map_ode_error(e, None))?;
        let prescribed = self.prescribed.as_deref();
        let mut sys = System::new(&self.model, &mut self.ws, Drive { controls: &self.state.controls, prescribed, origin }, self.interrupt.as_ref());
        sys.span = Some((t0, t_end));
        // A failure of the output (a prescribed ω that cannot be evaluated, the output
        // limit, memory) ends the run as the callback's Break.
        let mut sample_err = None;
        let result = match t_eval {
            Some(te) => rk.integrate(&mut sys, t_end, te, |_, t, y| match push_sample(&mut traj, lay, &origin, prescribed, t, y) {
                Ok(()) => ControlFlow::Continue(()),
                Err(e) => {
                    sample_err = Some(e);
                    ControlFlow::Break(())
                }
            }),
            None => rk.integrate_every_step(&mut sys, t_end, |_, t, y| {
                let stored = if traj.t.len() == traj.t.capacity() {
                    let more = traj.t.len().max(64).min(max_stored.saturating_sub(traj.t.len())).max(1);
                    traj.try_reserve(more, lay.dim(), probes)
                } else {
                    Ok(())
                };
                match stored.and_then(|()| push_sample(&mut traj, lay, &origin, prescribed, t, y)) {
                    Err(e) => {
                        sample_err = Some(e);
                        ControlFlow::Break(())
                    }
                    Ok(()) if traj.t.len() >= max_stored && t < t_end => {
                        sample_err = Some(CoreError::Integration {
                            t,
                            reason: format!(
                                "output limit reached: {} samples stored without t_eval, about {} at {} bytes each (the limit is {}); give t_eval to store fewer samples",
                                traj.t.len(),
                                crate::error::human_bytes((traj.t.len() as u64).saturating_mul(per_sample)),
                                per_sample,
                                crate::error::human_bytes(max_stored_bytes)
                            ),
                        });
                        ControlFlow::Break(())
                    }
                    Ok(()) => ControlFlow::Continue(()),
                }
            }),
        };
        let failure = sys.failure.take();
        let (stats, mut error) = match result {
            Ok(out) => (out.stats, sample_err),
            Err(e) => (e.stats, Some(map_ode_error(e.source, failure))),
        };
        (traj.nfev, traj.nsteps, traj.nrejected) = (stats.nfev, stats.nsteps, stats.nrejected);
        if let Err(e) = self.quasi_static_samples(&mut traj) {
            error.get_or_insert(e);
        }
        fill_outputs(&self.model, &mut self.ws, &mut traj);
        self.state.t = rk.t();
        self.state.y.copy_from_slice(rk.y());
        for (r, o) in self.state.y[lay.position()].iter_mut().zip(origin.iter()) {
            *r += o;
        }
        normalise_quaternion(&mut self.state.y[lay.quaternion()]);
        if let Some(p) = &self.prescribed {
            match p.omega(self.state.t) {
                Ok(w) => self.state.y[lay.omega()].copy_from_slice(w.as_slice()),
                Err(e) => {
                    error.get_or_insert(e);
                }
            }
        }
        if !self.model.quasi_static.is_empty() {
            let drive = Drive { controls: &self.state.controls, prescribed: self.prescribed.as_deref(), origin: Vector3::zeros() };
            if let Err(e) = dynamics::quasi_static_root(&self.model, &mut self.ws, self.state.t, &mut self.state.y, &drive) {
                error.get_or_insert(e);
            }
        }
        // Every failure reports the time the simulator (and the trajectory) reached.
        let error = error.map(|e| e.at_time(self.state.t));
        Ok(RunOutcome { trajectory: traj, error })
    }

    /// The method of [`step`](Self::step) from now on: RK45 (the default; Dormand-Prince 5,
    /// six evaluations a substep), DOP853 (order 8, twelve) or LAWSON45 (Lawson's
    /// Dormand-Prince 5 on the exact flow of the free-free elastic oscillators, six
    /// evaluations and eleven flows a substep: no stability limit from the highest mode,
    /// docs/formulation.md, "The Lawson integrator").  Builds that method's integrator the
    /// first time (LAWSON45: the flow of the model's linear part, O((6 + n)³) once); the
    /// state is untouched.
    pub fn set_step_method(&mut self, method: Method) -> Result<(), CoreError> {
        let dim = self.model.state_dim();
        let f = &mut self.fixed;
        match method {
            Method::Rk45 => {}
            Method::Dop853 if f.dop853.is_none() => f.dop853 = Some(Dop853::new(dim, Options::default()).map_err(|e| map_ode_error(e, None))?),
            Method::Lawson45 if f.lawson45.is_none() => {
                if !self.model.quasi_static.is_empty() {
                    return Err(quasi_static_lawson(&self.model));
                }
                let flow = ModalFlow::new(&self.model, &mut self.ws, self.prescribed.is_some())?;
                f.lawson45 = Some(Lawson45::new(dim, Options::default(), flow).map_err(|e| map_ode_error(e, None))?);
            }
            _ => {}
        }
        f.method = method;
        Ok(())
    }

    /// The method of [`step`](Self::step) ([`set_step_method`](Self::set_step_method)).
    pub fn step_method(&self) -> Method {
        self.fixed.method
    }

    /// Advance exactly `dt` (s, finite, > 0) with `substeps` (≥ 1) fixed steps of the
    /// [`step_method`](Self::step_method) (no error control), the controls held.  Allocates nothing.  On failure the
    /// state is left unchanged and the error's `t` is the state's time.  Polls the
    /// [`set_interrupt`](Self::set_interrupt) hook (at the first evaluation and every
    /// [`POLL_EVALUATIONS`] evaluations): an interrupted step is a failed step
    /// ([`CoreError::Interrupted`]).
    pub fn step(&mut self, dt: f64, substeps: usize) -> Result<(), CoreError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(CoreError::InvalidInput { field: "dt".into(), expected: "a finite step > 0 s".into(), got: Num(dt).to_string() });
        }
        if substeps == 0 {
            return Err(CoreError::InvalidInput { field: "substeps".into(), expected: "a number of substeps >= 1".into(), got: "0".into() });
        }
        if substeps > crate::limits::MAX_SUBSTEPS {
            return Err(CoreError::InvalidInput {
                field: "substeps".into(),
                expected: format!("at most {} substeps per step (a run's default max_steps; use run for long spans)", crate::limits::MAX_SUBSTEPS),
                got: crate::limits::count(substeps as u64),
            });
        }
        self.model.check_sun_distance(&self.state.y[self.model.layout().position()])?;
        let t = self.state.t;
        if t + dt == t {
            return Err(CoreError::InvalidInput {
                field: "dt".into(),
                expected: format!("a step that moves t = {} s (the spacing of floats there is {} s)", Num(t), Num(ulp(t))),
                got: format!("{} s", Num(dt)),
            });
        }
        self.step_unchecked(dt, substeps).map_err(|e| self.blame_the_step(e.at_time(t), dt, substeps))
    }

    /// LAWSON45 propagates every elastic oscillator exactly, quasi-static ones included:
    /// refused for a model with quasi-static coordinates.
    fn lawson_allowed(&self) -> Result<(), CoreError> {
        if self.model.quasi_static.is_empty() {
            Ok(())
        } else {
            Err(quasi_static_lawson(&self.model))
        }
    }

    /// Put the quasi-static coordinates of every sample of `traj` (absolute states) at
    /// their root ([`dynamics::quasi_static_root`]): the integrated state carries q_c only
    /// as the Newton iteration's starting point.
    fn quasi_static_samples(&mut self, traj: &mut Trajectory) -> Result<(), CoreError> {
        if self.model.quasi_static.is_empty() {
            return Ok(());
        }
        let dim = self.model.state_dim();
        let drive = Drive { controls: &self.state.controls, prescribed: self.prescribed.as_deref(), origin: Vector3::zeros() };
        for (&t, sample) in traj.t.iter().zip(traj.y.chunks_exact_mut(dim)) {
            dynamics::quasi_static_root(&self.model, &mut self.ws, t, sample, &drive)?;
        }
        Ok(())
    }

    /// A fixed step longer than the explicit method's stability limit for the highest mode
    /// (|h Ω| ≲ 3.3 for Dormand-Prince 5 on the imaginary axis) throws q out of range: the
    /// failure names the step, not the modal range.
    fn blame_the_step(&self, e: CoreError, dt: f64, substeps: usize) -> CoreError {
        let h = dt / substeps as f64;
        let w = self.model.body().omega().iter().fold(0.0f64, |a, &w| a.max(w));
        if self.fixed.method == Method::Lawson45 {
            // The elastic oscillators are propagated exactly: no stability limit of theirs.
            return e;
        }
        match e {
            CoreError::SingularMass { t } | CoreError::Integration { t, .. } if h * w > 3.0 => CoreError::Integration {
                t,
                reason: format!(
                    "the fixed substep dt/substeps = {} s is beyond the stability limit of the highest mode ({} rad/s: about 3/Omega = {} s); use substeps >= {} or a smaller dt",
                    Num(h),
                    Num(w),
                    Num(3.0 / w),
                    Num((dt * w / 3.0).ceil())
                ),
            },
            other => other,
        }
    }

    fn step_unchecked(&mut self, dt: f64, substeps: usize) -> Result<(), CoreError> {
        let lay = self.model.layout();
        self.scratch.copy_from_slice(&self.state.y);
        let drive = Drive { controls: &self.state.controls, prescribed: self.prescribed.as_deref(), origin: Vector3::zeros() };
        let mut sys = System::new(&self.model, &mut self.ws, drive, self.interrupt.as_ref());
        let t = self.state.t;
        let f = &mut self.fixed;
        let res = match f.method {
            Method::Rk45 => f.rk45.step_fixed_substeps(&mut sys, t, &mut self.scratch, dt, substeps),
            Method::Dop853 => f.dop853.as_mut().expect("built by set_step_method").step_fixed_substeps(&mut sys, t, &mut self.scratch, dt, substeps),
            Method::Lawson45 => f.lawson45.as_mut().expect("built by set_step_method").step_fixed_substeps(&mut sys, t, &mut self.scratch, dt, substeps),
        };
        if let Err(e) = res {
            return Err(map_ode_error(e, sys.failure.take()));
        }
        let evals = sys.evals;
        if self.scratch.iter().any(|v| !v.is_finite()) {
            return Err(CoreError::Integration { t, reason: "non-finite state after the step".into() });
        }
        let t_new = t + dt;
        if let Some(p) = &self.prescribed {
            let w = p.omega(t_new)?;
            self.scratch[lay.omega()].copy_from_slice(w.as_slice());
        }
        normalise_quaternion(&mut self.scratch[lay.quaternion()]);
        if !self.model.quasi_static.is_empty() {
            let drive = Drive { controls: &self.state.controls, prescribed: self.prescribed.as_deref(), origin: Vector3::zeros() };
            dynamics::quasi_static_root(&self.model, &mut self.ws, t_new, &mut self.scratch, &drive)?;
        }
        std::mem::swap(&mut self.state.y, &mut self.scratch);
        self.state.t = t_new;
        if let Some(rec) = &mut self.recording {
            // The state is the truth already (unit quaternion, prescribed ω): no callback.
            push_sample(rec, lay, &Vector3::zeros(), None, t_new, &self.state.y)?;
            push_controls(rec, &self.state.controls);
            rec.nfev += evals;
        }
        Ok(())
    }

    /// Record every state from now on: the current one, then the state after each
    /// successful [`step`](Self::step) or [`step_with`](Self::step_with) (a `run` returns
    /// its own trajectory and is not recorded).  A recording already going on starts over.
    pub fn start_recording(&mut self) {
        let lay = self.model.layout();
        let mut rec = Trajectory::default();
        let _ = rec.try_reserve(1024, lay.dim(), self.model.probes.len());
        push_sample(&mut rec, lay, &Vector3::zeros(), None, self.state.t, &self.state.y).expect("no callback runs for a stored state");
        rec.controls.reserve(1024 * (6 + self.model.n_modes()));
        push_controls(&mut rec, &self.state.controls);
        self.recording = Some(rec);
    }

    /// Whether states are being recorded.
    pub fn is_recording(&self) -> bool {
        self.recording.is_some()
    }

    /// Stop recording and return the recorded states as a [`Trajectory`] (energy, momenta
    /// and probe displacements filled in; `nsteps` the steps taken, each its own sample;
    /// `nfev` the right-hand side evaluations of those steps; `controls` the held inputs),
    /// or `None` when not recording.
    pub fn stop_recording(&mut self) -> Option<Trajectory> {
        let mut rec = self.recording.take()?;
        rec.nsteps = rec.t.len().saturating_sub(1);
        fill_outputs(&self.model, &mut self.ws, &mut rec);
        Some(rec)
    }

    /// Elastic displacement u_f (body frame, m) of the probe `name` in the current state
    /// (Eq. 10), or `None` if the body has no such probe.  Allocates nothing.
    pub fn probe_displacement(&self, name: &str) -> Option<Vector3<f64>> {
        let (_, node) = self.model.probes.iter().find(|(p, _)| p == name)?;
        Some(node.displacement(&self.state.y[self.model.layout().q()]))
    }

    /// [`update_controls`](Self::update_controls) then [`step`](Self::step), atomically:
    /// the given inputs (force and torque at O, body frame, N and N m; modal forces (n);
    /// `None` keeps the held value) are held for the step and kept after it; if the inputs
    /// are invalid or the step fails, the previous held inputs and the state are left as
    /// they were.  Allocates nothing.
    pub fn step_with(&mut self, dt: f64, substeps: usize, force: Option<&[f64; 3]>, torque: Option<&[f64; 3]>, modal_force: Option<&[f64]>) -> Result<(), CoreError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(CoreError::InvalidInput { field: "dt".into(), expected: "a finite step > 0 s".into(), got: Num(dt).to_string() });
        }
        if substeps == 0 {
            return Err(CoreError::InvalidInput { field: "substeps".into(), expected: "a number of substeps >= 1".into(), got: "0".into() });
        }
        let (force0, torque0) = (self.state.controls.force, self.state.controls.torque);
        if modal_force.is_some() {
            self.saved_modal.copy_from_slice(&self.state.controls.modal_force);
        }
        self.update_controls(force, torque, modal_force)?;
        let result = self.step(dt, substeps);
        if result.is_err() {
            let c = &mut self.state.controls;
            c.force = force0;
            c.torque = torque0;
            if modal_force.is_some() {
                c.modal_force.copy_from_slice(&self.saved_modal);
            }
        }
        result
    }

    /// The linear model about `state` (the current state when `None`), its held inputs at
    /// their nominal values: A, B, C, D in the minimal coordinates of [`crate::linear`], with
    /// exact derivatives.  Free motion only: a simulator with a prescribed reference motion
    /// is refused.
    pub fn linearize(&self, state: Option<&State>, inputs: &[crate::linear::Input], outputs: &[crate::linear::Output]) -> Result<crate::linear::LinearModel, CoreError> {
        if self.prescribed.is_some() {
            return Err(CoreError::InvalidInput {
                field: "linearize".into(),
                expected: "a simulator of free motion".into(),
                got: "a simulator with a prescribed reference motion".into(),
            });
        }
        let state = state.unwrap_or(&self.state);
        crate::linear::linearize(&self.model, state.t, &state.y, &state.controls, inputs, outputs)
    }

    /// Energy and momenta of the current state (strain energy with the body's constant Ω²).
    pub fn invariants(&mut self) -> Result<dynamics::Invariants, CoreError> {
        let drive = Drive { controls: &self.state.controls, prescribed: self.prescribed.as_deref(), origin: Vector3::zeros() };
        invariants(&self.model, &mut self.ws, self.state.t, &self.state.y, &drive, None)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::examples::skewed_cross;
    use crate::{Formulation, LoadSpec, PressureLaw, PAPER_PRESSURE};

    #[test]
    fn absurd_substeps_and_steps_that_cannot_move_t_are_refused_and_leave_the_state() {
        let mut sim = Simulator::new(Arc::new(Model::new(Arc::new(crate::examples::skewed_cross(3, 4, 30.0)), crate::Formulation::Foreshortening, &[], None).unwrap()));
        let field = |e: CoreError| match e {
            CoreError::InvalidInput { field, .. } => field,
            other => panic!("not an input error: {other}"),
        };
        assert_eq!(field(sim.step(0.1, usize::MAX).unwrap_err()), "substeps");
        assert_eq!(field(sim.step(0.1, crate::limits::MAX_SUBSTEPS + 1).unwrap_err()), "substeps");
        let mut st = sim.state().clone();
        st.t = 1e17;
        sim.set_state(st.clone()).unwrap();
        assert_eq!(field(sim.step(0.5, 1).unwrap_err()), "dt");
        assert_eq!(sim.state().y, st.y);
        sim.step(32.0, 1).unwrap();
        assert_eq!(sim.state().t, 1e17 + 32.0);
        // t_eval whose samples would exceed the cap: refused before anything is allocated.
        let mut sim = Simulator::new(sim.model().clone());
        let t_eval = vec![0.0; 100_000_000];
        assert_eq!(field(sim.run(1.0, &RunOptions::default(), Some(&t_eval)).unwrap_err()), "t_eval");
    }

    #[test]
    fn dop853_gives_the_rk45_answer_with_fewer_evaluations_and_t_eval_does_not_change_the_steps() {
        let loads = [LoadSpec::SolarPressure { law: PressureLaw::Constant(PAPER_PRESSURE), reference_pressure: PAPER_PRESSURE }];
        let model = Arc::new(Model::new(Arc::new(skewed_cross(3, 8, 30.0)), Formulation::Foreshortening, &loads, None).unwrap());
        let run = |method, t_eval: Option<&[f64]>| {
            let mut sim = Simulator::new(model.clone());
            let mut st = sim.state().clone();
            st.y[model.layout().q().start] = 0.05;
            sim.set_state(st).unwrap();
            let out = sim.run(200.0, &RunOptions { rtol: 1e-10, atol: 1e-12, method, ..Default::default() }, t_eval).unwrap();
            assert!(out.error.is_none());
            (sim.state().y.clone(), out.trajectory)
        };
        let (y5, tr5) = run(Method::Rk45, Some(&[200.0]));
        let (y8, tr8) = run(Method::Dop853, Some(&[200.0]));
        let scale = y5.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        let diff = y5.iter().zip(&y8).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(diff < 1e-7 * scale, "RK45 and DOP853 differ by {diff:e}");
        assert!(tr8.nfev < tr5.nfev / 2, "nfev DOP853 {} vs RK45 {}", tr8.nfev, tr5.nfev);
        // Dense output: 201 samples cost no extra step and give the same end state.
        let grid: Vec<f64> = (0..=200).map(f64::from).collect();
        let (y5d, tr5d) = run(Method::Rk45, Some(&grid));
        assert_eq!((tr5d.nsteps, tr5d.nfev), (tr5.nsteps, tr5.nfev));
        assert_eq!(y5d, y5);
        assert_eq!(tr5d.t, grid);
        let (_, tr8d) = run(Method::Dop853, Some(&grid));
        assert_eq!(tr8d.nsteps, tr8.nsteps, "DOP853's dense stages add evaluations, never steps");
    }
}
