//! The FMU's resource `resources/model.json`: everything a [`Model`] is built from (the
//! validated modal body, the formulation, the loads as given, the resolved stiffness table,
//! the damping), written from a model and read back by the FMU's binary.
//!
//! A plain JSON document (docs/integration.md lists its fields) so that other tools can read
//! or write it too.  Numbers are written in their shortest round-trip form, so the body the
//! FMU rebuilds has the very arrays of the model it came from.

use std::sync::Arc;

use nalgebra::Vector3;
use sailcore_core::{BodyData, CoreError, Formulation, LoadSpec, Model, ModalBody, NodeRef, PressureLaw, SolarScale, StiffnessTable};
use serde::{Deserialize, Serialize};

/// The `format` field of every resource.
pub const FORMAT: &str = "sailcore-fmu-model";
/// The `version` of the layout written here.
pub const VERSION: u32 = 1;

/// The modal body as its arrays (shapes as [`BodyData`]; `modes` and `rotations` flattened
/// row-major (n_nodes, 3, n_modes)).
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Body {
    pub nodes: Vec<[f64; 3]>,
    pub mass: Vec<f64>,
    pub modes: Vec<f64>,
    pub omega: Vec<f64>,
    pub rotations: Option<Vec<f64>>,
    pub area: Vec<f64>,
    pub normals: Vec<[f64; 3]>,
    pub probes: Vec<(String, usize)>,
    pub parents: Vec<Option<usize>>,
    /// The nonlinear terms of a body for the "nonlinear" formulation (absent for a linear body).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nonlinear: Option<Nonlinear>,
}

/// The nonlinear terms (`sailcore_core::NonlinearData`): E (n_nodes, 3, n, n), B (n, n, n),
/// A (n, n, n, n) flattened row-major; the fitted range per coordinate, `null` for no limit
/// (JSON has no infinity).
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Nonlinear {
    pub expansion: Vec<f64>,
    pub restoring_quadratic: Vec<f64>,
    pub restoring_cubic: Vec<f64>,
    pub fitted_range: Vec<Option<f64>>,
}

/// A pressure law (Eqs. 54-55).
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Law {
    /// Constant pressure, Pa.
    Constant(f64),
    /// Distance and attitude dependent, luminosity W, speed of light m/s.
    Varying { luminosity: f64, speed_of_light: f64 },
}

/// A node by index or probe name.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Node {
    Index(usize),
    Probe(String),
}

/// A point force's magnitude following a pressure law.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Scale {
    pub law: Law,
    pub reference_pressure: f64,
}

/// A load as [`LoadSpec`] gives it.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Load {
    SolarPressure { law: Law, reference_pressure: f64 },
    PointForce { node: Node, force: [f64; 3], follower: bool, scale: Option<Scale> },
}

/// The stiffness table ([`StiffnessTable`], its reference pressure resolved).
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Table {
    pub loads: Vec<f64>,
    pub frequencies_hz: Vec<f64>,
    pub n_columns: usize,
    pub reference_pressure: Option<f64>,
}

/// The whole resource.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Resource {
    /// Always [`FORMAT`].
    pub format: String,
    /// [`VERSION`] of the writer.
    pub version: u32,
    pub body: Body,
    /// "foreshortening" | "conventional".
    pub formulation: String,
    pub loads: Vec<Load>,
    pub stiffness_table: Option<Table>,
    /// Modal damping ratios (n), or `None` when undamped.
    pub damping: Option<Vec<f64>>,
}

/// What the FMU's parameters can change in the model before it is built.
#[derive(Clone, Debug, PartialEq)]
pub struct Parameters {
    /// The constant solar pressure level (Pa), when the model offers it as a parameter
    /// (see [`Resource::pressure_parameter`]); `None`: not offered.
    pub pressure: Option<f64>,
    /// Modal damping ratios (n).
    pub damping: Vec<f64>,
    pub formulation: Formulation,
    /// Fixed Dormand-Prince 5 steps per co-simulation step (≥ 1), as `Simulator.step`'s.
    pub substeps: u32,
}

impl From<PressureLaw> for Law {
    fn from(law: PressureLaw) -> Self {
        match law {
            PressureLaw::Constant(p) => Law::Constant(p),
            PressureLaw::Varying { luminosity, speed_of_light } => Law::Varying { luminosity, speed_of_light },
        }
    }
}

impl From<Law> for PressureLaw {
    fn from(law: Law) -> Self {
        match law {
            Law::Constant(p) => PressureLaw::Constant(p),
            Law::Varying { luminosity, speed_of_light } => PressureLaw::Varying { luminosity, speed_of_light },
        }
    }
}

impl From<&LoadSpec> for Load {
    fn from(spec: &LoadSpec) -> Self {
        match spec {
            LoadSpec::SolarPressure { law, reference_pressure } => Load::SolarPressure { law: (*law).into(), reference_pressure: *reference_pressure },
            LoadSpec::PointForce { node, force, follower, scale } => Load::PointForce {
                node: match node {
                    NodeRef::Index(i) => Node::Index(*i),
                    NodeRef::Probe(p) => Node::Probe(p.clone()),
                },
                force: [force.x, force.y, force.z],
                follower: *follower,
                scale: scale.map(|s| Scale { law: s.law.into(), reference_pressure: s.reference_pressure }),
            },
        }
    }
}

impl From<&Load> for LoadSpec {
    fn from(load: &Load) -> Self {
        match load {
            Load::SolarPressure { law, reference_pressure } => LoadSpec::SolarPressure { law: (*law).into(), reference_pressure: *reference_pressure },
            Load::PointForce { node, force, follower, scale } => LoadSpec::PointForce {
                node: match node {
                    Node::Index(i) => NodeRef::Index(*i),
                    Node::Probe(p) => NodeRef::Probe(p.clone()),
                },
                force: Vector3::from(*force),
                follower: *follower,
                scale: scale.map(|s| SolarScale { law: s.law.into(), reference_pressure: s.reference_pressure }),
            },
        }
    }
}

fn invalid(field: &str, expected: impl Into<String>, got: impl Into<String>) -> CoreError {
    CoreError::InvalidInput { field: field.into(), expected: expected.into(), got: got.into() }
}

impl Resource {
    /// The resource of `model` (its validated body, so the FMU rebuilds it unchanged).
    pub fn from_model(model: &Model) -> Resource {
        let b = model.body();
        let (n_nodes, n) = (b.n_nodes(), b.n_modes());
        let body = Body {
            nodes: b.nodes().iter().map(|r| [r.x, r.y, r.z]).collect(),
            mass: b.mass().to_vec(),
            modes: b.modes_flat().to_vec(),
            omega: b.omega().to_vec(),
            rotations: b.rotations_flat().map(<[f64]>::to_vec),
            area: b.area().to_vec(),
            normals: b.normals().iter().map(|v| [v.x, v.y, v.z]).collect(),
            probes: b.probes().iter().map(|(k, v)| (k.clone(), *v)).collect(),
            parents: b.parents().to_vec(),
            nonlinear: b.nonlinear().map(|t| Nonlinear {
                expansion: t.expansion_flat().to_vec(),
                restoring_quadratic: t.quadratic_flat().to_vec(),
                restoring_cubic: t.cubic_flat().to_vec(),
                fitted_range: t.fitted_range().iter().map(|r| r.is_finite().then_some(*r)).collect(),
            }),
        };
        debug_assert_eq!(body.modes.len(), n_nodes * 3 * n);
        let stiffness_table = model.stiffness_table().map(|t| Table {
            loads: t.loads.clone(),
            frequencies_hz: t.frequencies_hz.clone(),
            n_columns: t.n_columns,
            reference_pressure: t.reference_pressure,
        });
        Resource {
            format: FORMAT.into(),
            version: VERSION,
            body,
            formulation: model.integrals().formulation().name().into(),
            loads: model.loads().iter().map(Load::from).collect(),
            stiffness_table,
            damping: model.damping().map(<[f64]>::to_vec),
        }
    }

    /// The JSON text of the resource.
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).expect("a resource of plain numbers and strings always serialises")
    }

    /// Read a resource; a malformed document, another format or a newer version is an
    /// [`CoreError::InvalidInput`] naming `resources/model.json`.
    pub fn from_json(text: &str) -> Result<Resource, CoreError> {
        let res: Resource = serde_json::from_str(text).map_err(|e| invalid("resources/model.json", format!("a {FORMAT} document"), e.to_string()))?;
        if res.format != FORMAT {
            return Err(invalid("resources/model.json format", FORMAT, format!("{:?}", res.format)));
        }
        if res.version > VERSION {
            return Err(invalid("resources/model.json version", format!("<= {VERSION}"), res.version.to_string()));
        }
        Ok(res)
    }

    /// Number of modes n.
    pub fn n_modes(&self) -> usize {
        self.body.omega.len()
    }

    /// Probe names, in output order (the body's, sorted).
    pub fn probe_names(&self) -> Vec<String> {
        let mut names: Vec<String> = self.body.probes.iter().map(|(p, _)| p.clone()).collect();
        names.sort();
        names
    }

    /// The start value of the `pressure` parameter, if the model offers one: the level of its
    /// one constant `SolarPressure` load, or 0 when it has none (a value > 0 then adds one).
    /// A model with a varying law or several pressure loads offers none.
    pub fn pressure_parameter(&self) -> Option<f64> {
        let pressures: Vec<&Law> = self
            .loads
            .iter()
            .filter_map(|l| match l {
                Load::SolarPressure { law, .. } => Some(law),
                Load::PointForce { .. } => None,
            })
            .collect();
        match pressures.as_slice() {
            [] => Some(0.0),
            [Law::Constant(p)] => Some(*p),
            _ => None,
        }
    }

    /// The parameters' start values: the model's own.
    pub fn default_parameters(&self) -> Result<Parameters, CoreError> {
        let formulation = Formulation::from_name(&self.formulation)
            .ok_or_else(|| invalid("resources/model.json formulation", "\"foreshortening\", \"conventional\" or \"nonlinear\"", format!("{:?}", self.formulation)))?;
        Ok(Parameters { pressure: self.pressure_parameter(), damping: self.damping.clone().unwrap_or_else(|| vec![0.0; self.n_modes()]), formulation, substeps: 1 })
    }

    /// The model with `params` applied (the core validates everything, errors naming the
    /// field).
    pub fn model(&self, params: &Parameters) -> Result<Model, CoreError> {
        let b = &self.body;
        let data = BodyData {
            nodes: b.nodes.clone(),
            mass: b.mass.clone(),
            modes: b.modes.clone(),
            omega: b.omega.clone(),
            rotations: b.rotations.clone(),
            area: Some(b.area.clone()),
            normals: Some(b.normals.clone()),
            probes: b.probes.clone(),
            parents: Some(b.parents.clone()),
            nonlinear: b.nonlinear.as_ref().map(|t| sailcore_core::NonlinearData {
                expansion: t.expansion.clone(),
                quadratic: t.restoring_quadratic.clone(),
                cubic: t.restoring_cubic.clone(),
                fitted_range: t.fitted_range.iter().map(|r| r.unwrap_or(f64::INFINITY)).collect(),
            }),
            ..BodyData::default()
        };
        let body = Arc::new(ModalBody::new(data)?);
        let mut loads: Vec<LoadSpec> = self.loads.iter().map(LoadSpec::from).collect();
        if let Some(p) = params.pressure {
            if !(p.is_finite() && p >= 0.0) {
                return Err(invalid("pressure", "a finite pressure >= 0 Pa", sailcore_core::Num(p).to_string()));
            }
            if self.pressure_parameter().is_none() {
                return Err(invalid("pressure", "a model with one constant SolarPressure load or none", "a varying or several pressure loads"));
            }
            match loads.iter_mut().find(|l| matches!(l, LoadSpec::SolarPressure { .. })) {
                Some(LoadSpec::SolarPressure { law, reference_pressure }) => {
                    *law = PressureLaw::Constant(p);
                    *reference_pressure = p;
                }
                _ if p > 0.0 => loads.push(LoadSpec::SolarPressure { law: PressureLaw::Constant(p), reference_pressure: p }),
                _ => {}
            }
        }
        let table = self.stiffness_table.as_ref().map(|t| StiffnessTable {
            loads: t.loads.clone(),
            frequencies_hz: t.frequencies_hz.clone(),
            n_columns: t.n_columns,
            reference_pressure: t.reference_pressure,
        });
        let model = Model::new(body, params.formulation, &loads, table)?;
        if params.damping.is_empty() {
            Ok(model)
        } else {
            model.with_damping(&params.damping)
        }
    }
}
