//! One FMU instance, in safe Rust: its parameters, state, inputs and the model built from
//! them; what the C functions of [`crate::ffi`] call.  Errors are messages for the
//! importer's log.

use std::sync::Arc;

use nalgebra::Vector3;
use num_dual::Dual64;
use sailcore_core::dynamics::{rhs, rhs_generic};
use sailcore_core::{Controls, Drive, Formulation, Layout, Model, Simulator, State, Workspace};

use crate::resource::{Parameters, Resource};
use crate::variables::{variables, Input, Kind, Variable};

/// Which interface the instance was instantiated for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interface {
    ModelExchange,
    CoSimulation,
}

/// The FMI 3.0 state of the instance (the states of the standard's state machine that this
/// FMU distinguishes).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    Instantiated,
    Initialization,
    Event,
    ContinuousTime,
    Step,
    Terminated,
}

/// What the model needs, built when the parameters are final.
struct Built {
    model: Arc<Model>,
    ws: Workspace,
    ws_dual: Workspace<Dual64>,
    /// Co-simulation only: the simulator that `doStep` advances (`Simulator.step`'s path).
    sim: Option<Simulator>,
}

/// One instance of the FMU.
pub struct Instance {
    pub interface: Interface,
    pub mode: Mode,
    resource: Resource,
    vars: Vec<Variable>,
    layout: Layout,
    start: Parameters,
    params: Parameters,
    /// Time, s.
    t: f64,
    /// State vector (13 + 2n), [`Layout`], position absolute.
    y: Vec<f64>,
    controls: Controls,
    built: Option<Built>,
    /// Scratch: derivatives (13 + 2n) and their dual twins.
    dydt: Vec<f64>,
    yd: Vec<Dual64>,
    fd: Vec<Dual64>,
    /// Whether `dydt` holds the derivatives of the current (t, y, inputs).
    dydt_fresh: bool,
}

type Fallible<T> = Result<T, String>;

impl Instance {
    /// A new instance of the model in `resource` (its JSON text), checked against the
    /// description's instantiation token.
    pub fn new(interface: Interface, resource_json: &str, token: Option<&str>) -> Fallible<Instance> {
        if let Some(token) = token {
            let expected = crate::variables::instantiation_token(resource_json);
            if token != expected {
                return Err(format!("instantiationToken {token:?} does not match resources/model.json ({expected}): the description and the resource come from different models"));
            }
        }
        let resource = Resource::from_json(resource_json).map_err(|e| e.to_string())?;
        let start = resource.default_parameters().map_err(|e| e.to_string())?;
        let n = resource.n_modes();
        let layout = Layout::new(n);
        let n_probes = resource.probe_names().len();
        let vars = variables(n, &resource.probe_names(), start.pressure.is_some());
        let mut inst = Instance {
            interface,
            mode: Mode::Instantiated,
            resource,
            vars,
            layout,
            params: start.clone(),
            start,
            t: 0.0,
            y: vec![0.0; layout.dim()],
            controls: Controls { modal_force: vec![0.0; n], probe_forces: vec![Vector3::zeros(); n_probes], ..Controls::default() },
            built: None,
            dydt: vec![0.0; layout.dim()],
            yd: vec![Dual64::from(0.0); layout.dim()],
            fd: vec![Dual64::from(0.0); layout.dim()],
            dydt_fresh: false,
        };
        inst.reset();
        Ok(inst)
    }

    /// Back to the state right after instantiation: start values everywhere.
    pub fn reset(&mut self) {
        self.mode = Mode::Instantiated;
        self.params = self.start.clone();
        self.t = 0.0;
        self.y.fill(0.0);
        self.y[self.layout.quaternion().start] = 1.0;
        self.controls.force.fill(0.0);
        self.controls.torque.fill(0.0);
        self.controls.modal_force.fill(0.0);
        self.controls.probe_forces.fill(Vector3::zeros());
        self.built = None;
        self.dydt_fresh = false;
    }

    /// Number of continuous states, 13 + 2n.
    pub fn n_states(&self) -> usize {
        self.layout.dim()
    }

    fn variable(&self, vr: u32) -> Fallible<&Variable> {
        self.vars.iter().find(|v| v.vr == vr).ok_or_else(|| format!("unknown value reference {vr}"))
    }

    /// Build the model (once the parameters are final, or whenever it is needed first).
    fn built(&mut self) -> Fallible<&mut Built> {
        if self.built.is_none() {
            let model = Arc::new(self.resource.model(&self.params).map_err(|e| e.to_string())?);
            let ws = Workspace::new(&model);
            let ws_dual = Workspace::new(&model);
            self.built = Some(Built { model, ws, ws_dual, sim: None });
        }
        Ok(self.built.as_mut().expect("built just now"))
    }

    pub fn enter_initialization(&mut self, start_time: f64) -> Fallible<()> {
        if self.mode != Mode::Instantiated {
            return Err(format!("called in mode {:?}", self.mode));
        }
        if !start_time.is_finite() {
            return Err(format!("startTime must be finite, got {start_time}"));
        }
        self.t = start_time;
        self.mode = Mode::Initialization;
        Ok(())
    }

    pub fn exit_initialization(&mut self) -> Fallible<()> {
        if self.mode != Mode::Initialization {
            return Err(format!("called in mode {:?}", self.mode));
        }
        let (t, y, controls, substeps) = (self.t, self.y.clone(), self.controls.clone(), self.params.substeps);
        let interface = self.interface;
        let built = self.built()?;
        if interface == Interface::CoSimulation {
            if substeps == 0 {
                return Err("invalid substeps: expected a number of substeps >= 1, got 0".into());
            }
            let mut sim = Simulator::try_new(built.model.clone()).map_err(|e| e.to_string())?;
            sim.set_state(State { t, y, controls }).map_err(|e| e.to_string())?;
            built.sim = Some(sim);
        }
        self.mode = match interface {
            Interface::ModelExchange => Mode::Event,
            Interface::CoSimulation => Mode::Step,
        };
        Ok(())
    }

    pub fn set_mode(&mut self, mode: Mode) -> Fallible<()> {
        let ok = match mode {
            Mode::Event | Mode::ContinuousTime => self.interface == Interface::ModelExchange && matches!(self.mode, Mode::Event | Mode::ContinuousTime),
            Mode::Step => self.interface == Interface::CoSimulation && matches!(self.mode, Mode::Step | Mode::Event),
            Mode::Terminated => true,
            _ => false,
        };
        if !ok {
            return Err(format!("cannot go from {:?} to {mode:?} in {:?}", self.mode, self.interface));
        }
        self.mode = mode;
        Ok(())
    }

    /// Whether a variable may be set now (FMI 3.0: parameters and exact start values before
    /// initialization ends; inputs in every mode but `Terminated`).
    fn check_settable(&self, v: &Variable) -> Fallible<()> {
        let before_end = matches!(self.mode, Mode::Instantiated | Mode::Initialization);
        let ok = match v.kind {
            Kind::Input(_) => self.mode != Mode::Terminated,
            Kind::State(_) | Kind::Pressure | Kind::Damping | Kind::Formulation | Kind::Substeps => before_end,
            Kind::Time | Kind::Derivative(_) | Kind::Probe(_) => false,
        };
        if ok {
            Ok(())
        } else {
            Err(format!("variable {} cannot be set in mode {:?}", v.name, self.mode))
        }
    }

    /// Read Float64 variables into `values` (their elements one after the other).
    pub fn get_f64(&mut self, vrs: &[u32], values: &mut [f64]) -> Fallible<()> {
        let total: usize = vrs.iter().map(|&vr| self.variable(vr).map(|v| v.size)).sum::<Fallible<usize>>()?;
        if total != values.len() {
            return Err(format!("{} values for {} elements", values.len(), total));
        }
        let mut at = 0;
        for &vr in vrs {
            let (kind, size) = self.variable(vr).map(|v| (v.kind, v.size))?;
            let out = &mut values[at..at + size];
            at += size;
            match kind {
                Kind::Time => out[0] = self.t,
                Kind::State(b) => out.copy_from_slice(&self.y[self.layout.blocks()[b].1.clone()]),
                Kind::Derivative(b) => {
                    self.derivatives()?;
                    out.copy_from_slice(&self.dydt[self.layout.blocks()[b].1.clone()]);
                }
                Kind::Input(Input::Torque) => out.copy_from_slice(self.controls.torque.as_slice()),
                Kind::Input(Input::Force) => out.copy_from_slice(self.controls.force.as_slice()),
                Kind::Input(Input::ModalForce) => out.copy_from_slice(&self.controls.modal_force),
                Kind::Input(Input::ProbeForce(k)) => out.copy_from_slice(self.controls.probe_forces[k].as_slice()),
                Kind::Pressure => out[0] = self.params.pressure.unwrap_or(0.0),
                Kind::Damping => out.copy_from_slice(&self.params.damping),
                Kind::Probe(k) => {
                    self.built()?;
                    let model = &self.built.as_ref().expect("built just now").model;
                    let u = model.probe_terms()[k].1.displacement(&self.y[self.layout.q()]);
                    out.copy_from_slice(u.as_slice());
                }
                Kind::Formulation | Kind::Substeps => return Err(format!("variable {} is not a Float64", self.variable(vr)?.name)),
            }
        }
        Ok(())
    }

    /// Set Float64 variables from `values`.
    pub fn set_f64(&mut self, vrs: &[u32], values: &[f64]) -> Fallible<()> {
        let total: usize = vrs.iter().map(|&vr| self.variable(vr).map(|v| v.size)).sum::<Fallible<usize>>()?;
        if total != values.len() {
            return Err(format!("{} values for {} elements", values.len(), total));
        }
        let mut at = 0;
        for &vr in vrs {
            let v = self.variable(vr)?;
            self.check_settable(v)?;
            let (kind, size) = (v.kind, v.size);
            let val = &values[at..at + size];
            at += size;
            if let Some(i) = val.iter().position(|x| !x.is_finite()) {
                return Err(format!("invalid {}: expected finite values, got {} at element {i}", v.name, val[i]));
            }
            match kind {
                Kind::State(b) => {
                    let r = self.layout.blocks()[b].1.clone();
                    self.y[r].copy_from_slice(val);
                }
                Kind::Input(Input::Torque) => self.controls.torque.copy_from_slice(val),
                Kind::Input(Input::Force) => self.controls.force.copy_from_slice(val),
                Kind::Input(Input::ModalForce) => self.controls.modal_force.copy_from_slice(val),
                Kind::Input(Input::ProbeForce(k)) => self.controls.probe_forces[k].copy_from_slice(val),
                Kind::Pressure => {
                    self.params.pressure = Some(val[0]);
                    self.built = None;
                }
                Kind::Damping => {
                    self.params.damping.copy_from_slice(val);
                    self.built = None;
                }
                _ => return Err(format!("variable {} is not a settable Float64", self.variable(vr)?.name)),
            }
        }
        self.dydt_fresh = false;
        Ok(())
    }

    /// The formulation's name (the one String variable).
    pub fn formulation(&self, vr: u32) -> Fallible<&'static str> {
        match self.variable(vr)?.kind {
            Kind::Formulation => Ok(self.params.formulation.name()),
            _ => Err(format!("value reference {vr} is not a String")),
        }
    }

    pub fn set_formulation(&mut self, vr: u32, name: &str) -> Fallible<()> {
        let v = self.variable(vr)?.clone();
        if v.kind != Kind::Formulation {
            return Err(format!("value reference {vr} is not a String"));
        }
        self.check_settable(&v)?;
        self.params.formulation = Formulation::from_name(name).ok_or_else(|| format!("invalid formulation: expected \"foreshortening\", \"conventional\" or \"nonlinear\", got {name:?}"))?;
        self.built = None;
        self.dydt_fresh = false;
        Ok(())
    }

    pub fn substeps(&self, vr: u32) -> Fallible<u32> {
        match self.variable(vr)?.kind {
            Kind::Substeps => Ok(self.params.substeps),
            _ => Err(format!("value reference {vr} is not a UInt32")),
        }
    }

    pub fn set_substeps(&mut self, vr: u32, value: u32) -> Fallible<()> {
        let v = self.variable(vr)?.clone();
        if v.kind != Kind::Substeps {
            return Err(format!("value reference {vr} is not a UInt32"));
        }
        self.check_settable(&v)?;
        if value == 0 {
            return Err("invalid substeps: expected a number of substeps >= 1, got 0".into());
        }
        self.params.substeps = value;
        Ok(())
    }

    // Model exchange.

    pub fn set_time(&mut self, t: f64) -> Fallible<()> {
        if !t.is_finite() {
            return Err(format!("time must be finite, got {t}"));
        }
        self.t = t;
        self.dydt_fresh = false;
        Ok(())
    }

    pub fn continuous_states(&self) -> &[f64] {
        &self.y
    }

    pub fn set_continuous_states(&mut self, x: &[f64]) -> Fallible<()> {
        if x.len() != self.y.len() {
            return Err(format!("{} states given, the model has {}", x.len(), self.y.len()));
        }
        self.y.copy_from_slice(x);
        self.dydt_fresh = false;
        Ok(())
    }

    /// The derivatives of the continuous states at (t, y, inputs) (the core's `rhs`).
    pub fn derivatives(&mut self) -> Fallible<&[f64]> {
        if !self.dydt_fresh {
            self.built()?;
            let b = self.built.as_mut().expect("built just now");
            // Zero vane inputs are no forces (as in do_step): set aside for the evaluation,
            // which then skips the probe-force terms; nothing is allocated.
            let idle = self.controls.probe_forces.iter().all(|f| *f == Vector3::zeros());
            let vanes = if idle { std::mem::take(&mut self.controls.probe_forces) } else { Vec::new() };
            let result = rhs(&b.model, &mut b.ws, self.t, &self.y, &Drive::free(&self.controls), &mut self.dydt);
            if idle {
                self.controls.probe_forces = vanes;
            }
            result.map_err(|e| e.to_string())?;
            self.dydt_fresh = true;
        }
        Ok(&self.dydt)
    }

    // Co-simulation.

    /// Advance from the current communication point by `h` (s): `Simulator.step(h,
    /// substeps=...)` with the inputs held.
    pub fn do_step(&mut self, h: f64) -> Fallible<()> {
        if self.mode != Mode::Step {
            return Err(format!("called in mode {:?}", self.mode));
        }
        let substeps = self.params.substeps as usize;
        let c = &self.controls;
        let sim = self.built.as_mut().and_then(|b| b.sim.as_mut()).ok_or("called before fmi3ExitInitializationMode")?;
        let modal = if c.modal_force.is_empty() { None } else { Some(c.modal_force.as_slice()) };
        // Vane inputs all zero are no forces at all: the right-hand side then skips the
        // probe-force terms (5 nodes x 6 evaluations of a step would double its cost).
        let vanes: &[Vector3<f64>] = if c.probe_forces.iter().any(|f| *f != Vector3::zeros()) { &c.probe_forces } else { &[] };
        sim.update_probe_forces(vanes).map_err(|e| e.to_string())?;
        sim.step_with(h, substeps, Some(&c.force.into()), Some(&c.torque.into()), modal).map_err(|e| e.to_string())?;
        let st = sim.state();
        self.t = st.t;
        self.y.copy_from_slice(&st.y);
        self.dydt_fresh = false;
        Ok(())
    }

    /// Directional derivatives: `sensitivity = ∂unknowns/∂knowns · seed` at the current
    /// (t, y, inputs), exact (one evaluation of the right-hand side in dual numbers).
    /// Knowns: states and inputs; unknowns: state derivatives, states and probe outputs.
    pub fn directional_derivative(&mut self, unknowns: &[u32], knowns: &[u32], seed: &[f64], sensitivity: &mut [f64]) -> Fallible<()> {
        let n_seed: usize = knowns.iter().map(|&vr| self.variable(vr).map(|v| v.size)).sum::<Fallible<usize>>()?;
        let n_sens: usize = unknowns.iter().map(|&vr| self.variable(vr).map(|v| v.size)).sum::<Fallible<usize>>()?;
        if n_seed != seed.len() || n_sens != sensitivity.len() {
            return Err(format!("{} seeds for {n_seed} known elements, {} sensitivities for {n_sens} unknown elements", seed.len(), sensitivity.len()));
        }
        let lay = self.layout;
        for (v, y) in self.yd.iter_mut().zip(&self.y) {
            *v = Dual64::from(*y);
        }
        let mut controls: Controls<Dual64> = Controls {
            force: self.controls.force.map(Dual64::from),
            torque: self.controls.torque.map(Dual64::from),
            modal_force: self.controls.modal_force.iter().map(|&v| Dual64::from(v)).collect(),
            probe_forces: self.controls.probe_forces.iter().map(|f| f.map(Dual64::from)).collect(),
        };
        let mut at = 0;
        for &vr in knowns {
            let v = self.variable(vr)?.clone();
            let s = &seed[at..at + v.size];
            at += v.size;
            let target: &mut [Dual64] = match v.kind {
                Kind::State(b) => &mut self.yd[lay.blocks()[b].1.clone()],
                Kind::Input(Input::Torque) => controls.torque.as_mut_slice(),
                Kind::Input(Input::Force) => controls.force.as_mut_slice(),
                Kind::Input(Input::ModalForce) => &mut controls.modal_force,
                Kind::Input(Input::ProbeForce(k)) => controls.probe_forces[k].as_mut_slice(),
                _ => return Err(format!("known {} is not a state or an input", v.name)),
            };
            for (d, s) in target.iter_mut().zip(s) {
                d.eps += *s;
            }
        }
        let need_rhs = unknowns.iter().any(|&vr| matches!(self.variable(vr).map(|v| v.kind), Ok(Kind::Derivative(_))));
        let t = self.t;
        self.built()?;
        let built = self.built.as_mut().expect("built just now");
        let model = built.model.clone();
        if need_rhs {
            rhs_generic(&model, &mut built.ws_dual, t, &self.yd, &Drive::free(&controls), &mut self.fd).map_err(|e| e.to_string())?;
        }
        let mut at = 0;
        for &vr in unknowns {
            let v = self.variable(vr)?.clone();
            let out = &mut sensitivity[at..at + v.size];
            at += v.size;
            match v.kind {
                Kind::Derivative(b) => {
                    for (o, d) in out.iter_mut().zip(&self.fd[lay.blocks()[b].1.clone()]) {
                        *o = d.eps;
                    }
                }
                Kind::State(b) => {
                    for (o, d) in out.iter_mut().zip(&self.yd[lay.blocks()[b].1.clone()]) {
                        *o = d.eps;
                    }
                }
                Kind::Probe(k) => {
                    let u = model.probe_terms()[k].1.displacement(&self.yd[lay.q()]);
                    for (o, d) in out.iter_mut().zip(u.iter()) {
                        *o = d.eps;
                    }
                }
                _ => return Err(format!("unknown {} is not a derivative or an output", v.name)),
            }
        }
        Ok(())
    }
}
