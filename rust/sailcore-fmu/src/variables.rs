//! The FMU's variables (one table: value reference, name, kind, size) and the
//! `modelDescription.xml` written from it.  The binary and the description read the same
//! table, so they cannot disagree.

use std::fmt::Write;

use sailcore_core::Layout;

use crate::resource::Resource;

/// Value reference of `time`.
pub const VR_TIME: u32 = 0;
/// Value references of the state blocks, in the order of [`Layout::FIELDS`]
/// (position, quaternion, q, velocity, omega, qdot): `VR_STATE + block`.
pub const VR_STATE: u32 = 1;
/// Value references of their derivatives: `VR_DERIVATIVE + block`.
pub const VR_DERIVATIVE: u32 = 11;
/// `torque` (3, body frame, N m).
pub const VR_TORQUE: u32 = 21;
/// `force` at O (3, body frame, N).
pub const VR_FORCE: u32 = 22;
/// `modal_force` (n).
pub const VR_MODAL_FORCE: u32 = 23;
/// `pressure` parameter (Pa).
pub const VR_PRESSURE: u32 = 31;
/// `damping` parameter (n).
pub const VR_DAMPING: u32 = 32;
/// `formulation` parameter (string).
pub const VR_FORMULATION: u32 = 33;
/// `substeps` parameter (co-simulation).
pub const VR_SUBSTEPS: u32 = 34;
/// Probe outputs: `VR_PROBE + k`, k in the model's probe order.
pub const VR_PROBE: u32 = 100;
/// Forces at the probe nodes (tip vanes) inputs: `VR_PROBE_FORCE + k`, k in the model's
/// probe order.
pub const VR_PROBE_FORCE: u32 = 100_000;

/// An input channel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Input {
    Torque,
    Force,
    ModalForce,
    /// The force at probe k's node (3, body frame, N; [`sailcore_core::Controls::probe_forces`]).
    ProbeForce(usize),
}

/// What a variable is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Time,
    /// A block of the state vector, its index in [`Layout::FIELDS`].
    State(usize),
    /// The derivative of that block.
    Derivative(usize),
    Input(Input),
    Pressure,
    Damping,
    Formulation,
    Substeps,
    /// The elastic displacement u_f of probe k (3, body frame, m).
    Probe(usize),
}

/// One variable of the FMU.
#[derive(Clone, Debug, PartialEq)]
pub struct Variable {
    pub vr: u32,
    pub name: String,
    pub kind: Kind,
    /// Number of scalar elements (1 for a scalar; the FMI 3.0 array's dimension otherwise).
    pub size: usize,
    /// Whether the variable is an FMI 3.0 array (has a `<Dimension>`).
    pub array: bool,
    pub description: &'static str,
}

const STATE_DESCRIPTIONS: [&str; 6] = [
    "R_O, position of the reference point O, inertial frame, m",
    "Euler parameters (l0, l1, l2, l3) of the attitude, body to inertial",
    "modal coordinates q",
    "velocity of O, inertial frame, m/s",
    "angular velocity, body frame, rad/s",
    "modal rates qdot",
];

/// The variables of an FMU of a model with `n` modes and these probes; `pressure`: whether
/// the `pressure` parameter is offered.  Blocks of size zero (q, qdot, modal_force and
/// damping of a rigid body) are left out.
pub fn variables(n: usize, probes: &[String], pressure: bool) -> Vec<Variable> {
    let lay = Layout::new(n);
    let mut out = vec![Variable { vr: VR_TIME, name: "time".into(), kind: Kind::Time, size: 1, array: false, description: "simulation time, s" }];
    let blocks = lay.blocks();
    for (b, (name, range)) in blocks.iter().enumerate() {
        if !range.is_empty() {
            out.push(Variable { vr: VR_STATE + b as u32, name: (*name).into(), kind: Kind::State(b), size: range.len(), array: true, description: STATE_DESCRIPTIONS[b] });
        }
    }
    for (b, (name, range)) in blocks.iter().enumerate() {
        if !range.is_empty() {
            out.push(Variable {
                vr: VR_DERIVATIVE + b as u32,
                name: format!("der({name})"),
                kind: Kind::Derivative(b),
                size: range.len(),
                array: true,
                description: "time derivative of the state block",
            });
        }
    }
    out.push(Variable { vr: VR_TORQUE, name: "torque".into(), kind: Kind::Input(Input::Torque), size: 3, array: true, description: "torque at O, body frame, N m" });
    out.push(Variable { vr: VR_FORCE, name: "force".into(), kind: Kind::Input(Input::Force), size: 3, array: true, description: "force at O, body frame, N" });
    if n > 0 {
        out.push(Variable { vr: VR_MODAL_FORCE, name: "modal_force".into(), kind: Kind::Input(Input::ModalForce), size: n, array: true, description: "generalised modal forces" });
    }
    for (k, p) in probes.iter().enumerate() {
        out.push(Variable {
            vr: VR_PROBE_FORCE + k as u32,
            name: format!("force_{p}"),
            kind: Kind::Input(Input::ProbeForce(k)),
            size: 3,
            array: true,
            description: "force at the probe node (a tip vane), body frame, N; it does not follow the nodal rotation",
        });
    }
    if pressure {
        out.push(Variable { vr: VR_PRESSURE, name: "pressure".into(), kind: Kind::Pressure, size: 1, array: false, description: "constant solar pressure on the nodal areas along the body normals, Pa" });
    }
    if n > 0 {
        out.push(Variable { vr: VR_DAMPING, name: "damping".into(), kind: Kind::Damping, size: n, array: true, description: "modal damping ratios" });
    }
    out.push(Variable { vr: VR_FORMULATION, name: "formulation".into(), kind: Kind::Formulation, size: 1, array: false, description: "\"foreshortening\", \"conventional\" or \"nonlinear\" (a nonlinear body only)" });
    out.push(Variable { vr: VR_SUBSTEPS, name: "substeps".into(), kind: Kind::Substeps, size: 1, array: false, description: "fixed Dormand-Prince 5 steps per co-simulation step" });
    for (k, p) in probes.iter().enumerate() {
        out.push(Variable { vr: VR_PROBE + k as u32, name: format!("probe_{p}"), kind: Kind::Probe(k), size: 3, array: true, description: "elastic displacement u_f of the probe node, body frame, m" });
    }
    out
}

/// XML text with `& < > " '` escaped.
fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

fn join(values: &[f64]) -> String {
    values.iter().map(|v| format!("{v:?}")).collect::<Vec<_>>().join(" ")
}

/// The instantiation token of a resource: an FNV-1a hash of its JSON text, as the FMU's
/// binary checks it against the resource it reads.
pub fn instantiation_token(resource_json: &str) -> String {
    let mut h: u64 = 0xcbf29ce484222325;
    for b in resource_json.as_bytes() {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x100000001b3);
    }
    format!("{{sailcore-{h:016x}}}")
}

/// `modelDescription.xml` of the FMU of `resource` (model exchange and co-simulation, one
/// binary `model_identifier`).
pub fn model_description(resource: &Resource, model_identifier: &str, model_name: &str, token: &str) -> Result<String, sailcore_core::CoreError> {
    let params = resource.default_parameters()?;
    let n = resource.n_modes();
    let probes = resource.probe_names();
    let vars = variables(n, &probes, params.pressure.is_some());
    let mut x = String::new();
    let id = escape(model_identifier);
    let w = &mut x;
    writeln!(w, r#"<?xml version="1.0" encoding="UTF-8"?>"#).unwrap();
    writeln!(
        w,
        r#"<fmiModelDescription fmiVersion="3.0" modelName="{}" instantiationToken="{}" description="sailcore reduced floating-frame model of a flexible body (Li, Ma &amp; Wang 2011), {n} modes, {} formulation" generationTool="sailcore {}" variableNamingConvention="flat">"#,
        escape(model_name),
        escape(token),
        escape(&resource.formulation),
        env!("CARGO_PKG_VERSION"),
    )
    .unwrap();
    writeln!(w, r#"  <ModelExchange modelIdentifier="{id}" providesDirectionalDerivatives="true" needsCompletedIntegratorStep="false"/>"#).unwrap();
    writeln!(w, r#"  <CoSimulation modelIdentifier="{id}" canHandleVariableCommunicationStepSize="true" providesDirectionalDerivatives="true"/>"#).unwrap();
    writeln!(w, r#"  <DefaultExperiment startTime="0" stopTime="100" stepSize="0.1"/>"#).unwrap();
    writeln!(w, "  <ModelVariables>").unwrap();
    for v in &vars {
        let name = escape(&v.name);
        let desc = escape(v.description);
        let vr = v.vr;
        let dim = if v.array { format!("<Dimension start=\"{}\"/>", v.size) } else { String::new() };
        let line = match v.kind {
            Kind::Time => format!(r#"<Float64 name="{name}" valueReference="{vr}" causality="independent" variability="continuous" description="{desc}"/>"#),
            Kind::State(b) => {
                let mut start = vec![0.0; v.size];
                if b == 1 {
                    start[0] = 1.0;
                }
                format!(r#"<Float64 name="{name}" valueReference="{vr}" causality="output" variability="continuous" initial="exact" start="{}" description="{desc}">{dim}</Float64>"#, join(&start))
            }
            Kind::Derivative(b) => {
                format!(r#"<Float64 name="{name}" valueReference="{vr}" causality="local" variability="continuous" derivative="{}" description="{desc}">{dim}</Float64>"#, VR_STATE + b as u32)
            }
            Kind::Input(_) => {
                format!(r#"<Float64 name="{name}" valueReference="{vr}" causality="input" variability="continuous" start="{}" description="{desc}">{dim}</Float64>"#, join(&vec![0.0; v.size]))
            }
            Kind::Pressure => format!(
                r#"<Float64 name="{name}" valueReference="{vr}" causality="parameter" variability="fixed" start="{:?}" description="{desc}"/>"#,
                params.pressure.unwrap_or(0.0)
            ),
            Kind::Damping => {
                format!(r#"<Float64 name="{name}" valueReference="{vr}" causality="parameter" variability="fixed" start="{}" description="{desc}">{dim}</Float64>"#, join(&params.damping))
            }
            Kind::Formulation => format!(
                r#"<String name="{name}" valueReference="{vr}" causality="parameter" variability="fixed" description="{desc}"><Start value="{}"/></String>"#,
                escape(params.formulation.name())
            ),
            Kind::Substeps => format!(r#"<UInt32 name="{name}" valueReference="{vr}" causality="parameter" variability="fixed" start="1" description="{desc}"/>"#),
            Kind::Probe(_) => format!(r#"<Float64 name="{name}" valueReference="{vr}" causality="output" variability="continuous" description="{desc}">{dim}</Float64>"#),
        };
        writeln!(w, "    {line}").unwrap();
    }
    writeln!(w, "  </ModelVariables>").unwrap();
    writeln!(w, "  <ModelStructure>").unwrap();
    for v in vars.iter().filter(|v| matches!(v.kind, Kind::State(_) | Kind::Probe(_))) {
        writeln!(w, r#"    <Output valueReference="{}"/>"#, v.vr).unwrap();
    }
    for v in vars.iter().filter(|v| matches!(v.kind, Kind::Derivative(_))) {
        writeln!(w, r#"    <ContinuousStateDerivative valueReference="{}"/>"#, v.vr).unwrap();
    }
    for v in vars.iter().filter(|v| matches!(v.kind, Kind::Derivative(_) | Kind::Probe(_))) {
        writeln!(w, r#"    <InitialUnknown valueReference="{}"/>"#, v.vr).unwrap();
    }
    writeln!(w, "  </ModelStructure>").unwrap();
    writeln!(w, "</fmiModelDescription>").unwrap();
    Ok(x)
}

/// The FMI 3.0 platform tuple of the target this crate is compiled for
/// (`binaries/<tuple>/`), e.g. "x86_64-linux".
pub fn platform_tuple() -> &'static str {
    match (std::env::consts::ARCH, std::env::consts::OS) {
        ("x86_64", "linux") => "x86_64-linux",
        ("aarch64", "linux") => "aarch64-linux",
        ("x86_64", "macos") => "x86_64-darwin",
        ("aarch64", "macos") => "aarch64-darwin",
        ("x86_64", "windows") => "x86_64-windows",
        ("x86", "windows") => "x86-windows",
        ("aarch64", "windows") => "aarch64-windows",
        ("x86", "linux") => "x86-linux",
        _ => "unknown",
    }
}

/// The shared-library suffix of that platform (".so", ".dylib", ".dll").
pub fn library_suffix() -> &'static str {
    std::env::consts::DLL_SUFFIX
}
