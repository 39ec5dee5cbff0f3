//! The simulator: a shared immutable [`Model`], the mutable [`State`] and private scratch,
//! advanced by an adaptive Dormand-Prince integrator of `sailcore-ode` (`run`: 5(4), scipy's
//! RK45, or 8(5,3), scipy's DOP853) or by fixed steps for control loops (`step`).

use std::ops::ControlFlow;
use std::sync::Arc;

use nalgebra::Vector3;
use sailcore_ode::{Dop853, Dopri5, ExplicitRk, OdeError, OdeSystem, Options, RhsError, RkMethod};

use crate::dynamics::{self, invariants, Controls, Layout, Workspace};
use crate::error::CoreError;
use crate::model::Model;

/// The state of a simulation: a plain value, cheap to copy, save and compare.
#[derive(Clone, Debug, PartialEq)]
pub struct State {
    /// Time t, s.
    pub t: f64,
    /// State vector (13 + 2n), layout of [`Layout`] (Eq. 52).
    pub y: Vec<f64>,
    /// Inputs held constant until changed.
    pub controls: Controls,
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
}

/// The adaptive integrator of a run (scipy's names).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Method {
    /// Dormand-Prince 5(4), scipy's `RK45` (MATLAB's ode45): the paper's integrator.
    #[default]
    Rk45,
    /// Dormand-Prince 8(5,3), scipy's `DOP853`: fewer evaluations at tight tolerances.
    Dop853,
}

impl Method {
    /// Parse "RK45" | "DOP853".
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "RK45" => Some(Self::Rk45),
            "DOP853" => Some(Self::Dop853),
            _ => None,
        }
    }
    /// The name used in the APIs.
    pub fn name(self) -> &'static str {
        match self {
            Self::Rk45 => "RK45",
            Self::Dop853 => "DOP853",
        }
    }
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions { rtol: 1e-6, atol: 1e-9, first_step: None, max_step: f64::INFINITY, max_steps: 10_000_000, method: Method::Rk45 }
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
    /// Right-hand side evaluations, accepted steps, rejected steps of the run.
    pub nfev: usize,
    pub nsteps: usize,
    pub nrejected: usize,
}

impl Trajectory {
    /// Reserve room for `samples` more samples of a state of `dim` values and `probes` probes.
    fn reserve(&mut self, samples: usize, dim: usize, probes: usize) {
        self.t.reserve(samples);
        self.y.reserve(samples * dim);
        self.energy.reserve(samples);
        self.linear_momentum.reserve(samples * 3);
        self.angular_momentum.reserve(samples * 3);
        self.probes.reserve(samples * probes * 3);
    }
}

/// How a run ended: `error` is `None` when `t_end` was reached; otherwise the trajectory
/// holds every sample up to the time reached and the simulator stands there.
#[derive(Debug)]
pub struct RunOutcome {
    pub trajectory: Trajectory,
    pub error: Option<CoreError>,
}

/// The ODE system handed to the integrator: model + workspace + held controls.
struct System<'a> {
    model: &'a Model,
    ws: &'a mut Workspace,
    controls: &'a Controls,
    failure: Option<CoreError>,
    /// Inertial position the integrated state is relative to: the integrator carries
    /// R_O − origin, so its error control and round-off see the displacement, not the
    /// 1.5e11 m distance to the sun (where one ulp of R_O is 3e-5 m).
    origin: Vector3<f64>,
    /// Absolute state handed to the right-hand side when the origin is not zero (13 + 2n).
    absolute: Vec<f64>,
}

impl OdeSystem for System<'_> {
    fn dim(&self) -> usize {
        self.model.state_dim()
    }
    #[inline]
    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<(), RhsError> {
        let y = if self.origin == Vector3::zeros() {
            y
        } else {
            self.absolute.copy_from_slice(y);
            for a in 0..3 {
                self.absolute[a] += self.origin[a];
            }
            &self.absolute
        };
        dynamics::rhs(self.model, self.ws, t, y, self.controls, dydt).map_err(|e| {
            let msg = e.to_string();
            self.failure = Some(e);
            RhsError::new(msg)
        })
    }
}

/// A simulator of one model.  Cheap to clone; clones share the model.
#[derive(Clone, Debug)]
pub struct Simulator {
    model: Arc<Model>,
    state: State,
    ws: Workspace,
    /// Scratch for output samples (13 + 2n).
    sample: Vec<f64>,
    fixed: Dopri5,
    /// Origin of the relative position being integrated during `run` (zero otherwise).
    origin: Vector3<f64>,
}

fn normalise_quaternion(y: &mut [f64]) {
    let q = &mut y[Layout::QUATERNION..Layout::QUATERNION + 4];
    let norm = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    if norm > 0.0 {
        q.iter_mut().for_each(|v| *v /= norm);
    }
}

fn map_ode_error(e: OdeError, failure: Option<CoreError>) -> CoreError {
    if let Some(f) = failure {
        return f;
    }
    match e.time_reached() {
        Some(t) => CoreError::Integration { t, reason: e.to_string() },
        None => match e {
            OdeError::InvalidOption { field, expected, got } => CoreError::InvalidInput { field: field.to_string(), expected, got },
            other => CoreError::Integration { t: f64::NAN, reason: other.to_string() },
        },
    }
}

impl Simulator {
    /// A simulator at rest at t = 0: identity attitude, undeformed, O at the origin.
    pub fn new(model: Arc<Model>) -> Self {
        let dim = model.state_dim();
        let mut y = vec![0.0; dim];
        y[Layout::QUATERNION] = 1.0;
        let n = model.n_modes();
        let ws = Workspace::new(&model);
        let fixed = Dopri5::new(dim, Options::default()).expect("default options are valid");
        let mut sim = Simulator {
            state: State { t: 0.0, y, controls: Controls { modal_force: vec![0.0; n], ..Default::default() } },
            model,
            ws,
            sample: vec![0.0; dim],
            fixed,
            origin: Vector3::zeros(),
        };
        sim.sync_prescribed().ok();
        sim
    }

    /// The shared model.
    pub fn model(&self) -> &Arc<Model> {
        &self.model
    }
    /// The current state.
    pub fn state(&self) -> &State {
        &self.state
    }

    /// Replace the state (validated: length, finiteness, a non-zero quaternion, which is
    /// normalised).  With a prescribed motion, ω is overwritten by the prescribed value.
    pub fn set_state(&mut self, state: State) -> Result<(), CoreError> {
        let dim = self.model.state_dim();
        if state.y.len() != dim {
            return Err(CoreError::InvalidInput { field: "state".into(), expected: format!("{dim} values"), got: format!("{}", state.y.len()) });
        }
        if let Some(i) = state.y.iter().position(|v| !v.is_finite()) {
            return Err(CoreError::InvalidInput { field: "state".into(), expected: "finite values".into(), got: format!("{} at index {i}", state.y[i]) });
        }
        if !state.t.is_finite() {
            return Err(CoreError::InvalidInput { field: "t".into(), expected: "a finite time".into(), got: state.t.to_string() });
        }
        let qn: f64 = state.y[3..7].iter().map(|v| v * v).sum();
        if !(qn > 0.0) {
            return Err(CoreError::InvalidInput { field: "quaternion".into(), expected: "a non-zero quaternion".into(), got: "zero".into() });
        }
        self.set_controls(state.controls.clone())?;
        let previous = std::mem::replace(&mut self.state.y, state.y);
        let previous_t = std::mem::replace(&mut self.state.t, state.t);
        normalise_quaternion(&mut self.state.y);
        if let Err(e) = self.sync_prescribed() {
            self.state.y = previous;
            self.state.t = previous_t;
            return Err(e);
        }
        Ok(())
    }

    /// Set the held inputs (force and torque at O, body frame; modal forces (n)).
    pub fn set_controls(&mut self, controls: Controls) -> Result<(), CoreError> {
        let n = self.model.n_modes();
        let modal = if controls.modal_force.is_empty() { vec![0.0; n] } else { controls.modal_force };
        if modal.len() != n {
            return Err(CoreError::InvalidInput { field: "modal_force".into(), expected: format!("{n} values"), got: format!("{}", modal.len()) });
        }
        if controls.force.iter().chain(controls.torque.iter()).chain(modal.iter()).any(|v| !v.is_finite()) {
            return Err(CoreError::InvalidInput { field: "controls".into(), expected: "finite values".into(), got: "a non-finite value".into() });
        }
        self.state.controls = Controls { force: controls.force, torque: controls.torque, modal_force: modal };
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
        let mut all = force.into_iter().flatten().chain(torque.into_iter().flatten()).chain(modal_force.into_iter().flatten());
        if all.any(|v| !v.is_finite()) {
            return Err(CoreError::InvalidInput { field: "controls".into(), expected: "finite values".into(), got: "a non-finite value".into() });
        }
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

    fn sync_prescribed(&mut self) -> Result<(), CoreError> {
        if let Some(p) = self.model.prescribed() {
            let (w, _) = p.angular(self.state.t)?;
            let o = Layout { n: self.model.n_modes() }.omega();
            self.state.y[o..o + 3].copy_from_slice(w.as_slice());
        }
        Ok(())
    }

    fn record(&mut self, traj: &mut Trajectory, t: f64, y: &[f64]) -> Result<(), CoreError> {
        self.sample.copy_from_slice(y);
        for a in 0..3 {
            self.sample[a] += self.origin[a];
        }
        normalise_quaternion(&mut self.sample);
        if let Some(p) = self.model.prescribed() {
            // The prescribed ω is the truth; the integrated copy only carries ω̇.
            let (w, _) = p.angular(t)?;
            let o = Layout { n: self.model.n_modes() }.omega();
            self.sample[o..o + 3].copy_from_slice(w.as_slice());
        }
        let inv = invariants(&self.model, &mut self.ws, t, &self.sample, None)?;
        traj.t.push(t);
        traj.y.extend_from_slice(&self.sample);
        traj.energy.push(inv.energy);
        traj.linear_momentum.extend_from_slice(inv.linear_momentum.as_slice());
        traj.angular_momentum.extend_from_slice(inv.angular_momentum.as_slice());
        let n = self.model.n_modes();
        let q = &self.sample[Layout::Q..Layout::Q + n];
        for (_, node) in &self.model.probes {
            let u: Vector3<f64> = node.displacement(q);
            traj.probes.extend_from_slice(u.as_slice());
        }
        Ok(())
    }

    /// Integrate adaptively from the current state to exactly `t_end` (≥ t), with output at
    /// `t_eval` (sorted, within [t, t_end]) or, when `None`, at the start and at every
    /// accepted step.  The simulator is left at the final state (or at the time reached).
    pub fn run(&mut self, t_end: f64, options: &RunOptions, t_eval: Option<&[f64]>) -> Result<RunOutcome, CoreError> {
        let t0 = self.state.t;
        if !(t_end.is_finite() && t_end >= t0) {
            return Err(CoreError::InvalidInput { field: "t_end".into(), expected: format!("a finite time >= t = {t0}"), got: t_end.to_string() });
        }
        if let Some(te) = t_eval {
            if te.windows(2).any(|w| w[1] < w[0]) {
                return Err(CoreError::InvalidInput { field: "t_eval".into(), expected: "non-decreasing times".into(), got: "an unsorted array".into() });
            }
            if let (Some(&a), Some(&b)) = (te.first(), te.last()) {
                if a < t0 || b > t_end || !a.is_finite() || !b.is_finite() {
                    return Err(CoreError::InvalidInput { field: "t_eval".into(), expected: format!("times within [{t0}, {t_end}]"), got: format!("[{a}, {b}]") });
                }
            }
        }
        let dim = self.model.state_dim();
        let opts = Options {
            rtol: options.rtol,
            atol: options.atol.into(),
            first_step: options.first_step,
            max_step: options.max_step,
            max_num_steps: options.max_steps.max(1),
        };
        match options.method {
            Method::Rk45 => self.run_method(Dopri5::new(dim, opts).map_err(|e| map_ode_error(e, None))?, t_end, options, t_eval),
            Method::Dop853 => self.run_method(Dop853::new(dim, opts).map_err(|e| map_ode_error(e, None))?, t_end, options, t_eval),
        }
    }

    /// [`run`](Self::run) with the validated inputs and a fresh integrator.  Output arrays
    /// are reserved for `t_eval` up front and filled in place from the dense output (one
    /// sample buffer, no allocation per sample); with every-step output they grow with the
    /// steps.
    fn run_method<M: RkMethod>(&mut self, mut rk: ExplicitRk<M>, t_end: f64, options: &RunOptions, t_eval: Option<&[f64]>) -> Result<RunOutcome, CoreError> {
        let t0 = self.state.t;
        let mut traj = Trajectory::default();
        if let Some(te) = t_eval {
            traj.reserve(te.len(), self.model.state_dim(), self.model.probes.len());
        }
        let y0 = self.state.y.clone();
        let origin = Vector3::new(y0[0], y0[1], y0[2]);
        let mut y_rel = y0.clone();
        y_rel[0..3].fill(0.0);
        rk.init(t0, &y_rel).map_err(|e| map_ode_error(e, None))?;
        let model = self.model.clone();
        let controls = self.state.controls.clone();
        let mut ws = self.ws.clone();
        let mut sys = System { model: &model, ws: &mut ws, controls: &controls, failure: None, origin, absolute: y0.clone() };
        self.origin = origin;
        let mut error = None;
        match t_eval {
            Some(te) => {
                let mut record_err = None;
                let result = rk.integrate(&mut sys, t_end, te, |_, t, y| match self.record(&mut traj, t, y) {
                    Ok(()) => ControlFlow::Continue(()),
                    Err(e) => {
                        record_err = Some(e);
                        ControlFlow::Break(())
                    }
                });
                let failure = sys.failure.take();
                match result {
                    Ok(out) => {
                        traj.nfev = out.stats.nfev;
                        traj.nsteps = out.stats.nsteps;
                        traj.nrejected = out.stats.nrejected;
                    }
                    Err(e) => {
                        traj.nfev = e.stats.nfev;
                        traj.nsteps = e.stats.nsteps;
                        traj.nrejected = e.stats.nrejected;
                        error = Some(map_ode_error(e.source, failure));
                    }
                }
                if error.is_none() {
                    error = record_err;
                }
            }
            None => {
                if let Err(e) = self.record(&mut traj, t0, &y_rel) {
                    error = Some(e);
                }
                if t_end > t0 {
                    rk.set_stop_time(t_end).map_err(|e| map_ode_error(e, None))?;
                }
                let mut t = t0;
                let mut steps = 0usize;
                while t < t_end && error.is_none() {
                    if steps >= options.max_steps {
                        error = Some(CoreError::Integration { t, reason: format!("too many steps: {steps} taken") });
                        break;
                    }
                    match rk.step(&mut sys) {
                        Ok(rep) => {
                            t = rep.t_new;
                            steps += 1;
                            if let Err(e) = self.record(&mut traj, t, rk.y()) {
                                error = Some(e);
                                break;
                            }
                            if rep.stop_reached {
                                break;
                            }
                        }
                        Err(e) => {
                            error = Some(map_ode_error(e, sys.failure.take()));
                            break;
                        }
                    }
                }
                let st = rk.stats();
                traj.nfev = st.nfev;
                traj.nsteps = st.nsteps;
                traj.nrejected = st.nrejected;
            }
        }
        self.state.t = rk.t();
        self.state.y.copy_from_slice(rk.y());
        for a in 0..3 {
            self.state.y[a] += origin[a];
        }
        self.origin = Vector3::zeros();
        normalise_quaternion(&mut self.state.y);
        if let Err(e) = self.sync_prescribed() {
            error.get_or_insert(e);
        }
        Ok(RunOutcome { trajectory: traj, error })
    }

    /// Advance exactly `dt` with `substeps` fixed Dormand-Prince 5 steps (no error control),
    /// the controls held.  On failure the state is left unchanged.
    pub fn step(&mut self, dt: f64, substeps: usize) -> Result<(), CoreError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(CoreError::InvalidInput { field: "dt".into(), expected: "a finite step > 0 s".into(), got: dt.to_string() });
        }
        self.sample.copy_from_slice(&self.state.y);
        let mut sys = System {
            model: &self.model,
            ws: &mut self.ws,
            controls: &self.state.controls,
            failure: None,
            origin: Vector3::zeros(),
            absolute: Vec::new(),
        };
        let t = self.state.t;
        let res = self.fixed.step_fixed_substeps(&mut sys, t, &mut self.sample, dt, substeps.max(1));
        if let Err(e) = res {
            return Err(map_ode_error(e, sys.failure.take()));
        }
        if self.sample.iter().any(|v| !v.is_finite()) {
            return Err(CoreError::Integration { t, reason: "non-finite state after the step".into() });
        }
        self.state.y.copy_from_slice(&self.sample);
        normalise_quaternion(&mut self.state.y);
        self.state.t = t + dt;
        self.sync_prescribed()
    }

    /// Energy and momenta of the current state.
    pub fn invariants(&mut self) -> Result<dynamics::Invariants, CoreError> {
        let y = self.state.y.clone();
        invariants(&self.model, &mut self.ws, self.state.t, &y, None)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixtures::boom_cross;
    use crate::{Formulation, LoadSpec, PressureLaw};

    #[test]
    fn dop853_gives_the_rk45_answer_with_fewer_evaluations_and_t_eval_does_not_change_the_steps() {
        let loads = [LoadSpec::SolarPressure(PressureLaw::Constant(9.12e-6))];
        let model = Arc::new(Model::new(Arc::new(boom_cross(3, 8, 30.0)), Formulation::Foreshortening, &loads, None, None).unwrap());
        let run = |method, t_eval: Option<&[f64]>| {
            let mut sim = Simulator::new(model.clone());
            let mut st = sim.state().clone();
            st.y[7] = 0.05;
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
