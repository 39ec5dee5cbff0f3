//! The model: body, integral constants, loads and stiffness law.  Immutable after
//! construction and shareable between simulators and threads; what varies per simulation
//! (the state, held controls, a prescribed reference motion) lives in the
//! [`Simulator`](crate::Simulator).

use std::sync::Arc;

use nalgebra::Vector3;

use crate::body::ModalBody;
use crate::layout::Layout;
use crate::error::CoreError;
use crate::integrals::{Formulation, ModalIntegrals, NodeTerms};
use crate::loads::{LoadSpec, LoadTerm, NodeRef, PressureLaw, SolarScale, StiffnessTable};

/// The immutable reduced model of one body.
#[derive(Debug, Clone)]
pub struct Model {
    pub(crate) body: Arc<ModalBody>,
    pub(crate) ints: Arc<ModalIntegrals>,
    /// The loads as given.
    pub(crate) specs: Vec<LoadSpec>,
    /// The loads resolved against the body, one per spec.
    pub(crate) loads: Vec<LoadTerm>,
    /// Ω² of the body (n), rad²/s².
    pub(crate) k_base: Vec<f64>,
    /// The load-dependent stiffness, if any.
    pub(crate) stiffness: Option<LoadStiffness>,
    /// Probe name and node terms, in the body's probe order.
    pub(crate) probes: Vec<(String, NodeTerms)>,
    /// Modal damping ratios ζ (n), or `None` for the undamped model (the paper's).
    pub(crate) damping: Option<Vec<f64>>,
    /// Coordinates kept quasi-static (their inertia dropped, docs/formulation.md §14,
    /// "Quasi-static corrections"), ascending; empty for none.
    pub(crate) quasi_static: Vec<usize>,
}

/// A stiffness table resolved against the loads.
#[derive(Debug, Clone)]
pub(crate) struct LoadStiffness {
    /// The table, its `reference_pressure` resolved (`Some`).
    pub table: StiffnessTable,
    /// Index into the loads of the solar pressure whose level drives the table (the first).
    pub pressure_load: usize,
    /// The pressure that load factor 1 stands for, Pa (> 0).
    pub reference_pressure: f64,
}

fn invalid(field: String, expected: impl Into<String>, got: impl Into<String>) -> CoreError {
    CoreError::InvalidInput { field, expected: expected.into(), got: got.into() }
}

fn check_law(field: String, law: &PressureLaw) -> Result<(), CoreError> {
    match law.check() {
        None => Ok(()),
        Some((expected, got)) => Err(invalid(field, expected, got)),
    }
}

/// The node a point force names on `body`, or an error naming `loads[idx].probe`.
fn resolve_node(body: &ModalBody, idx: usize, node: &NodeRef) -> Result<usize, CoreError> {
    node.resolve(body).ok_or_else(|| {
        let names: Vec<&str> = body.probes().keys().map(String::as_str).collect();
        let got = match node {
            NodeRef::Index(i) => format!("node index {i}"),
            NodeRef::Probe(name) => format!("{name:?}"),
        };
        invalid(format!("loads[{idx}].probe"), format!("a probe name ({}) or a node index < {}", names.join(", "), body.n_nodes()), got)
    })
}

/// Resolve a point force against the body (node terms extracted once, or taken from the
/// probes' when the node is a probe: extracting them walks the whole body).
#[allow(clippy::too_many_arguments)]
fn point_term(
    body: &ModalBody,
    ints: &ModalIntegrals,
    probes: &[(String, NodeTerms)],
    idx: usize,
    node: &NodeRef,
    force: &Vector3<f64>,
    follower: bool,
    scale: Option<SolarScale>,
) -> Result<LoadTerm, CoreError> {
    let node = resolve_node(body, idx, node)?;
    if force.iter().any(|v| !v.is_finite()) {
        return Err(invalid(format!("loads[{idx}].force"), "a finite force vector in N", format!("{:?}", force.as_slice())));
    }
    if follower && !body.has_rotations() && body.n_modes() > 0 {
        return Err(invalid(format!("loads[{idx}].follower"), "a body with nodal rotations (ModalBody rotations=...)", "a body without rotations"));
    }
    if let Some(SolarScale { law, reference_pressure }) = &scale {
        check_law(format!("loads[{idx}].scale.law"), law)?;
        if !(reference_pressure.is_finite() && *reference_pressure > 0.0) {
            return Err(invalid(format!("loads[{idx}].scale.reference_pressure"), "a positive pressure in Pa", reference_pressure.to_string()));
        }
    }
    // `probes` is in the order of `body.probes()` (Model::new builds it so).
    let terms = match body.probes().values().position(|&i| i == node) {
        Some(k) => probes[k].1.clone(),
        None => ints.node_terms(body, node),
    };
    Ok(LoadTerm::Point { node: terms, force: *force, follower, scale })
}

/// Resolve the stiffness table against the loads: the one place where a table without a
/// reference pressure of its own takes that of the first solar pressure load.
fn resolve_stiffness(mut table: StiffnessTable, loads: &[LoadSpec], n_modes: usize) -> Result<LoadStiffness, CoreError> {
    table.validate(n_modes)?;
    let first_pressure = loads.iter().enumerate().find_map(|(idx, spec)| match spec {
        LoadSpec::SolarPressure { reference_pressure, .. } => Some((idx, *reference_pressure)),
        LoadSpec::PointForce { .. } => None,
    });
    let Some((pressure_load, load_reference)) = first_pressure else {
        return Err(invalid("stiffness_table".into(), "a SolarPressure load whose level drives the table", "no SolarPressure among the loads"));
    };
    let reference_pressure = match table.reference_pressure {
        Some(p) => p,
        None if load_reference > 0.0 => load_reference,
        None => {
            return Err(invalid(
                format!("loads[{pressure_load}].reference_pressure"),
                "a positive pressure in Pa (the stiffness table has no reference_pressure, so its load factor 1 stands for this load's)",
                load_reference.to_string(),
            ))
        }
    };
    table.reference_pressure = Some(reference_pressure);
    Ok(LoadStiffness { table, pressure_load, reference_pressure })
}

/// Resolve the loads and the stiffness table against the body, its integral constants and
/// its probes' node terms (shared by [`Model::new`] and [`Model::with_loads`]).
fn resolve_loads(
    body: &ModalBody,
    ints: &ModalIntegrals,
    probes: &[(String, NodeTerms)],
    loads: &[LoadSpec],
    stiffness_table: Option<StiffnessTable>,
) -> Result<(Vec<LoadTerm>, Option<LoadStiffness>), CoreError> {
    let mut terms = Vec::with_capacity(loads.len());
    for (idx, spec) in loads.iter().enumerate() {
        match spec {
            LoadSpec::SolarPressure { law, reference_pressure } => {
                check_law(format!("loads[{idx}].law"), law)?;
                if !(reference_pressure.is_finite() && *reference_pressure >= 0.0) {
                    return Err(invalid(format!("loads[{idx}].reference_pressure"), "a finite pressure >= 0 Pa", reference_pressure.to_string()));
                }
                // A pressure acts on the nodal areas: on a body without any it would do nothing.
                let zero_law = matches!(law, PressureLaw::Constant(p) if *p == 0.0);
                if !zero_law && body.area().iter().all(|&a| a == 0.0) {
                    return Err(invalid(
                        format!("loads[{idx}]"),
                        "a body with pressure areas for a SolarPressure (ModalBody(..., area=...)): the pressure acts on the nodal areas",
                        format!("a body whose area is 0 at all {} nodes (the load would do nothing)", body.n_nodes()),
                    ));
                }
                terms.push(LoadTerm::Pressure(*law));
            }
            LoadSpec::PointForce { node, force, follower, scale } => {
                terms.push(point_term(body, ints, probes, idx, node, force, *follower, *scale)?);
            }
        }
    }
    let stiffness = stiffness_table.map(|t| resolve_stiffness(t, loads, body.n_modes())).transpose()?;
    Ok((terms, stiffness))
}

impl Model {
    /// Build the model: integral constants for `formulation`, loads resolved against the
    /// body (probe names and node indices checked, node terms extracted once), and the
    /// stiffness table, if any, resolved against the loads.
    ///
    /// Errors (`InvalidInput`, naming the field): a node or probe the body does not have
    /// (`loads[i].probe`), a non-finite force, a follower force on a body without rotations,
    /// a pressure law or reference pressure out of its domain, a malformed table, a table
    /// without a `SolarPressure` load to drive it.
    pub fn new(body: Arc<ModalBody>, formulation: Formulation, loads: &[LoadSpec], stiffness_table: Option<StiffnessTable>) -> Result<Self, CoreError> {
        if formulation == Formulation::Nonlinear {
            if body.nonlinear().is_none() {
                return Err(invalid(
                    "formulation".into(),
                    "a body with nonlinear terms for \"nonlinear\" (SquareSail.nonlinear_body or default_sail(nonlinear=True)); \"conventional\" or \"foreshortening\" for this body",
                    "\"nonlinear\" with a linear modal body",
                ));
            }
            if stiffness_table.is_some() {
                return Err(invalid(
                    "stiffness_table".into(),
                    "None with the nonlinear formulation (its polynomial restoring force already carries the load-dependent stiffness)",
                    "a table",
                ));
            }
        }
        let ints = Arc::new(ModalIntegrals::new(&body, formulation));
        let nodes: Vec<usize> = body.probes().values().copied().collect();
        let probes: Vec<(String, NodeTerms)> = body.probes().keys().cloned().zip(ints.nodes_terms(&body, &nodes)).collect();
        let (terms, stiffness) = resolve_loads(&body, &ints, &probes, loads, stiffness_table)?;
        let k_base = body.omega().iter().map(|w| w * w).collect();
        Ok(Model { body, ints, specs: loads.to_vec(), loads: terms, k_base, stiffness, probes, damping: None, quasi_static: Vec::new() })
    }

    /// This model with other loads and stiffness table (its body, formulation, integral
    /// constants and damping kept): what a sweep over loads builds for each run without
    /// computing the integrals again.  Errors as [`Model::new`].
    pub fn with_loads(&self, loads: &[LoadSpec], stiffness_table: Option<StiffnessTable>) -> Result<Model, CoreError> {
        let (terms, stiffness) = resolve_loads(&self.body, &self.ints, &self.probes, loads, stiffness_table)?;
        Ok(Model { specs: loads.to_vec(), loads: terms, stiffness, ..self.clone() })
    }


    /// Whether a load follows the varying law of Eqs. 54-55 (a pressure 1/|R_O|²).
    pub fn has_varying_load(&self) -> bool {
        self.specs.iter().any(|l| match l {
            LoadSpec::SolarPressure { law, .. } => matches!(law, PressureLaw::Varying { .. }),
            LoadSpec::PointForce { scale, .. } => matches!(scale, Some(SolarScale { law: PressureLaw::Varying { .. }, .. })),
        })
    }

    /// `Ok` unless a varying load (Eqs. 54-55, the sun at the inertial origin) meets the
    /// reference point O at `position` (inertial, m) at zero distance from the sun, where
    /// the law is singular (1/|R_O|²) and evaluates to nothing: the error names the field
    /// `position` and the distance.
    pub fn check_sun_distance(&self, position: &[f64]) -> Result<(), CoreError> {
        let r = position.iter().map(|x| x * x).sum::<f64>().sqrt();
        if r == 0.0 && self.has_varying_load() {
            return Err(invalid(
                "position".into(),
                "the sail away from the sun for a varying load (Eq. 55: p = 2 I_s / (4 pi c |R_O|^2), the sun at the inertial origin): set_state(position=...) at, e.g., 1.5254e11 m",
                format!("|R_O| = {r} m (the load would be singular; it would act as zero)"),
            ));
        }
        Ok(())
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
    /// The layout of the state vector (Eq. 52).
    pub fn layout(&self) -> Layout {
        Layout::new(self.ints.n)
    }
    /// Length of the state vector, 13 + 2n (Eq. 52).
    pub fn state_dim(&self) -> usize {
        self.layout().dim()
    }
    /// The loads, as given to [`Model::new`].
    pub fn loads(&self) -> &[LoadSpec] {
        &self.specs
    }
    /// The model with modal viscous damping: ratio ζ_k of critical per mode, one value for
    /// all modes or one per mode.  The modal equations gain −2 ζ_k Ω_k q̇_k, with Ω_k the
    /// current frequency (the stiffness table's when the model has one); rigid-body motion is
    /// not damped.  All zeros is the undamped model.  ζ must be finite and ≥ 0.
    pub fn with_damping(mut self, ratios: &[f64]) -> Result<Model, CoreError> {
        let n = self.n_modes();
        let zeta: Vec<f64> = match ratios.len() {
            1 => vec![ratios[0]; n],
            len if len == n => ratios.to_vec(),
            len => {
                return Err(CoreError::InvalidInput {
                    field: "damping".into(),
                    expected: format!("one ratio or {n} (one per mode)"),
                    got: format!("{len} values"),
                })
            }
        };
        if let Some(z) = zeta.iter().find(|z| !(z.is_finite() && **z >= 0.0)) {
            return Err(CoreError::InvalidInput { field: "damping".into(), expected: "finite ratios >= 0".into(), got: crate::Num(*z).to_string() });
        }
        self.damping = if zeta.iter().all(|z| *z == 0.0) { None } else { Some(zeta) };
        Ok(self)
    }
    /// The model with the coordinates `coords` (indices < n, distinct) quasi-static: no
    /// kinetic energy of their own (q̇_c = q̈_c = 0), q_c at every evaluation the root of
    /// their rows of the mass system (docs/formulation.md §14, "Quasi-static corrections").
    /// Only for the nonlinear formulation (whose body knows its fitted range, the Newton
    /// iteration's scale).  Empty: none (the default).
    pub fn with_quasi_static(mut self, coords: &[usize]) -> Result<Model, CoreError> {
        let n = self.ints.n;
        if coords.is_empty() {
            self.quasi_static = Vec::new();
            return Ok(self);
        }
        if self.ints.formulation != Formulation::Nonlinear || self.body.nonlinear().is_none() {
            return Err(invalid("quasi_static".into(), "no coordinates (None) except with the nonlinear formulation", format!("{coords:?} with a linear formulation")));
        }
        let mut sorted = coords.to_vec();
        sorted.sort_unstable();
        sorted.dedup();
        if sorted.len() != coords.len() || sorted.iter().any(|&k| k >= n) {
            return Err(invalid("quasi_static".into(), format!("distinct coordinate indices < {n}"), format!("{coords:?}")));
        }
        if sorted.len() == n {
            return Err(invalid("quasi_static".into(), format!("fewer than all {n} coordinates (at least one must stay dynamic)"), format!("{coords:?}")));
        }
        self.quasi_static = sorted;
        Ok(self)
    }

    /// The quasi-static coordinates (ascending), empty for none.
    pub fn quasi_static(&self) -> &[usize] {
        &self.quasi_static
    }

    /// Modal damping ratios ζ (n), or `None` when undamped.
    pub fn damping(&self) -> Option<&[f64]> {
        self.damping.as_deref()
    }
    /// The stiffness table, its `reference_pressure` resolved (always `Some`).
    pub fn stiffness_table(&self) -> Option<&StiffnessTable> {
        self.stiffness.as_ref().map(|s| &s.table)
    }
    /// Probe names in output order.
    pub fn probe_names(&self) -> impl Iterator<Item = &str> {
        self.probes.iter().map(|(n, _)| n.as_str())
    }
    /// The probes' names and node terms (u_f of each probe node in any scalar, through
    /// [`NodeTerms::displacement`]), in output order.
    pub fn probe_terms(&self) -> &[(String, NodeTerms)] {
        &self.probes
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::examples::skewed_cross;
    use crate::loads::PAPER_PRESSURE;

    fn body() -> Arc<ModalBody> {
        Arc::new(skewed_cross(2, 4, 10.0))
    }

    fn table(reference_pressure: Option<f64>) -> StiffnessTable {
        StiffnessTable { loads: vec![0.0, 1.0], frequencies_hz: vec![0.01, 0.02], n_columns: 1, reference_pressure }
    }

    #[test]
    fn nodes_by_probe_name_and_index_resolve_to_the_same_load() {
        let body = body();
        let tip = body.probe("tip2").unwrap();
        let force = Vector3::new(0.0, 0.0, 0.01);
        let by = |node: NodeRef| {
            let loads = [LoadSpec::PointForce { node, force, follower: true, scale: None }];
            Model::new(body.clone(), Formulation::Foreshortening, &loads, None)
        };
        let (a, b) = (by("tip2".into()).unwrap(), by(tip.into()).unwrap());
        assert_eq!(format!("{:?}", a.loads), format!("{:?}", b.loads));
        // The specs come back as given.
        assert!(matches!(&a.loads()[0], LoadSpec::PointForce { node: NodeRef::Probe(p), .. } if p == "tip2"));
        for (node, got) in [(NodeRef::from("tip9"), "\"tip9\""), (NodeRef::Index(body.n_nodes()), "node index")] {
            match by(node) {
                Err(CoreError::InvalidInput { field, expected, got: g }) => {
                    assert_eq!(field, "loads[0].probe");
                    assert!(expected.contains("hub, tip1, tip2, tip3, tip4"), "{expected}");
                    assert!(g.contains(got), "{g}");
                }
                other => panic!("{other:?}"),
            }
        }
    }

    #[test]
    fn a_point_force_at_a_probe_takes_the_probe_terms_and_elsewhere_its_own() {
        let body = body();
        let tip = body.probe("tip2").unwrap();
        let plain = (0..body.n_nodes()).find(|i| !body.probes().values().any(|p| p == i)).unwrap();
        for node in [tip, plain] {
            let loads = [LoadSpec::PointForce { node: node.into(), force: Vector3::z(), follower: false, scale: None }];
            let model = Model::new(body.clone(), Formulation::Foreshortening, &loads, None).unwrap();
            let expected = model.ints.node_terms(&body, node);
            match &model.loads[0] {
                LoadTerm::Point { node: terms, .. } => assert_eq!(format!("{terms:?}"), format!("{expected:?}"), "node {node}"),
                other => panic!("{other:?}"),
            }
            // with_loads resolves them the same way.
            let again = model.with_loads(&loads, None).unwrap();
            assert_eq!(format!("{:?}", again.loads), format!("{:?}", model.loads));
        }
    }

    #[test]
    fn a_table_without_a_reference_takes_the_first_solar_pressure_level() {
        let body = body();
        let pressure = |p: f64, reference: f64| LoadSpec::SolarPressure { law: PressureLaw::Constant(p), reference_pressure: reference };
        let loads = [pressure(0.5 * PAPER_PRESSURE, PAPER_PRESSURE), pressure(1e-6, 2e-6)];
        let model = Model::new(body.clone(), Formulation::Foreshortening, &loads, Some(table(None))).unwrap();
        assert_eq!(model.stiffness_table().unwrap().reference_pressure, Some(PAPER_PRESSURE));
        let st = model.stiffness.as_ref().unwrap();
        assert_eq!((st.pressure_load, st.reference_pressure), (0, PAPER_PRESSURE));
        // A reference of its own wins.
        let model = Model::new(body.clone(), Formulation::Foreshortening, &loads, Some(table(Some(3e-6)))).unwrap();
        assert_eq!(model.stiffness_table().unwrap().reference_pressure, Some(3e-6));
        // No level to take: named errors.
        let err = Model::new(body.clone(), Formulation::Foreshortening, &[pressure(0.0, 0.0)], Some(table(None))).unwrap_err();
        assert!(matches!(&err, CoreError::InvalidInput { field, .. } if field == "loads[0].reference_pressure"), "{err}");
        let err = Model::new(body.clone(), Formulation::Foreshortening, &[], Some(table(None))).unwrap_err();
        assert!(matches!(&err, CoreError::InvalidInput { field, .. } if field == "stiffness_table"), "{err}");
        assert!(Model::new(body, Formulation::Foreshortening, &loads, None).unwrap().stiffness_table().is_none());
    }

    #[test]
    fn bad_laws_and_scales_are_rejected_with_their_field() {
        let body = body();
        let bad_law = PressureLaw::Varying { luminosity: 4e26, speed_of_light: 0.0 };
        let cases = [
            (LoadSpec::SolarPressure { law: bad_law, reference_pressure: 1e-5 }, "loads[0].law"),
            (LoadSpec::SolarPressure { law: PressureLaw::Constant(f64::NAN), reference_pressure: 1e-5 }, "loads[0].law"),
            (LoadSpec::SolarPressure { law: PressureLaw::Constant(1e-5), reference_pressure: -1.0 }, "loads[0].reference_pressure"),
            (
                LoadSpec::PointForce {
                    node: "tip1".into(),
                    force: Vector3::z(),
                    follower: false,
                    scale: Some(SolarScale { law: PressureLaw::Constant(1e-5), reference_pressure: 0.0 }),
                },
                "loads[0].scale.reference_pressure",
            ),
            (
                LoadSpec::PointForce { node: "tip1".into(), force: Vector3::z(), follower: false, scale: Some(SolarScale { law: bad_law, reference_pressure: 1e-5 }) },
                "loads[0].scale.law",
            ),
            (LoadSpec::PointForce { node: "tip1".into(), force: Vector3::new(f64::INFINITY, 0.0, 0.0), follower: false, scale: None }, "loads[0].force"),
        ];
        for (spec, expected_field) in cases {
            match Model::new(body.clone(), Formulation::Conventional, std::slice::from_ref(&spec), None) {
                Err(CoreError::InvalidInput { field, .. }) => assert_eq!(field, expected_field, "{spec:?}"),
                other => panic!("{spec:?}: {other:?}"),
            }
        }
    }
}
