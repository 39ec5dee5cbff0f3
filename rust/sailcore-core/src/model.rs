//! The model: body, integral constants, loads, stiffness law and (optionally) a prescribed
//! reference motion.  Immutable after construction and shareable between simulators.

use std::fmt::Debug;
use std::sync::Arc;

use nalgebra::Vector3;

use crate::body::ModalBody;
use crate::error::CoreError;
use crate::integrals::{Formulation, ModalIntegrals, NodeTerms};
use crate::loads::{LoadSpec, LoadTerm, PressureLaw, StiffnessTable};

/// A reference motion imposed on the body frame: only q responds (Sec. "prescribed_omega").
pub trait PrescribedMotion: Send + Sync + Debug {
    /// Body-frame angular velocity ω (rad/s) and its derivative ω̇ (rad/s²) at time t.
    fn angular(&self, t: f64) -> Result<(Vector3<f64>, Vector3<f64>), CoreError>;
    /// Inertial acceleration of O (m/s²) at t; O stays at rest by default.
    fn acceleration(&self, _t: f64) -> Result<Vector3<f64>, CoreError> {
        Ok(Vector3::zeros())
    }
}

/// The immutable reduced model of one body.
#[derive(Debug, Clone)]
pub struct Model {
    pub(crate) body: Arc<ModalBody>,
    pub(crate) ints: ModalIntegrals,
    pub(crate) loads: Vec<LoadTerm>,
    /// Ω² of the body (n), rad²/s².
    pub(crate) k_base: Vec<f64>,
    pub(crate) table: Option<StiffnessTable>,
    pub(crate) prescribed: Option<Arc<dyn PrescribedMotion>>,
    /// Probe name and node terms, in the body's probe order.
    pub(crate) probes: Vec<(String, NodeTerms)>,
    /// Index into `loads` of the solar pressure that drives the stiffness table.
    pub(crate) pressure_load: Option<usize>,
}

/// Resolve a point force against the body (node terms extracted once).
fn point_term(
    body: &ModalBody,
    ints: &ModalIntegrals,
    idx: usize,
    node: usize,
    force: &Vector3<f64>,
    follower: bool,
    scale: Option<(PressureLaw, f64)>,
) -> Result<LoadTerm, CoreError> {
    if node >= body.n_nodes() {
        return Err(CoreError::InvalidInput {
            field: format!("loads[{idx}].node"),
            expected: format!("a node index < {}", body.n_nodes()),
            got: node.to_string(),
        });
    }
    if force.iter().any(|v| !v.is_finite()) {
        return Err(CoreError::InvalidInput {
            field: format!("loads[{idx}].force"),
            expected: "a finite force vector in N".into(),
            got: format!("{:?}", force.as_slice()),
        });
    }
    if follower && !body.has_rotations() && body.n_modes() > 0 {
        return Err(CoreError::InvalidInput {
            field: format!("loads[{idx}].follower"),
            expected: "a body with nodal rotations (ModalBody rotations=...)".into(),
            got: "a body without rotations".into(),
        });
    }
    Ok(LoadTerm::Point { node: ints.node_terms(body, node), force: *force, follower, scale })
}

impl Model {
    /// Build the model: integral constants for `formulation`, loads resolved to node terms.
    pub fn new(
        body: Arc<ModalBody>,
        formulation: Formulation,
        loads: &[LoadSpec],
        stiffness_table: Option<StiffnessTable>,
        prescribed: Option<Arc<dyn PrescribedMotion>>,
    ) -> Result<Self, CoreError> {
        let ints = ModalIntegrals::new(&body, formulation);
        let n = body.n_modes();
        let mut terms = Vec::with_capacity(loads.len());
        let mut pressure_load = None;
        for (idx, spec) in loads.iter().enumerate() {
            match spec {
                LoadSpec::SolarPressure(law) => {
                    if pressure_load.is_none() {
                        pressure_load = Some(idx);
                    }
                    terms.push(LoadTerm::Pressure(*law));
                }
                LoadSpec::PointForce { node, force, follower } => {
                    terms.push(point_term(&body, &ints, idx, *node, force, *follower, None)?);
                }
                LoadSpec::SolarPointForce { node, force, follower, law, reference_pressure } => {
                    if !(reference_pressure.is_finite() && *reference_pressure > 0.0) {
                        return Err(CoreError::InvalidInput {
                            field: format!("loads[{idx}].reference_pressure"),
                            expected: "a positive pressure in Pa".into(),
                            got: reference_pressure.to_string(),
                        });
                    }
                    terms.push(point_term(&body, &ints, idx, *node, force, *follower, Some((*law, *reference_pressure)))?);
                }
            }
        }
        if let Some(t) = &stiffness_table {
            t.validate(n)?;
            if pressure_load.is_none() {
                return Err(CoreError::InvalidInput {
                    field: "stiffness_table".into(),
                    expected: "a SolarPressure load whose level drives the table".into(),
                    got: "no SolarPressure among the loads".into(),
                });
            }
        }
        let probes = body.probes().iter().map(|(name, &i)| (name.clone(), ints.node_terms(&body, i))).collect();
        let k_base = body.omega().iter().map(|w| w * w).collect();
        Ok(Model { body, ints, loads: terms, k_base, table: stiffness_table, prescribed, probes, pressure_load })
    }

    /// The body this model was built from.
    pub fn body(&self) -> &Arc<ModalBody> {
        &self.body
    }
    /// The integral constants.
    pub fn integrals(&self) -> &ModalIntegrals {
        &self.ints
    }
    /// Number of modes n.
    pub fn n_modes(&self) -> usize {
        self.ints.n
    }
    /// Length of the state vector, 13 + 2n (Eq. 52).
    pub fn state_dim(&self) -> usize {
        13 + 2 * self.ints.n
    }
    /// Whether the reference motion is prescribed.
    pub fn is_prescribed(&self) -> bool {
        self.prescribed.is_some()
    }
    /// The prescribed motion, if any.
    pub fn prescribed(&self) -> Option<&Arc<dyn PrescribedMotion>> {
        self.prescribed.as_ref()
    }
    /// Probe names in output order.
    pub fn probe_names(&self) -> impl Iterator<Item = &str> {
        self.probes.iter().map(|(n, _)| n.as_str())
    }
}
