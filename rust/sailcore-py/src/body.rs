//! `ModalBody`: the one handle of a validated, immutable lumped-mass modal body (an `Arc`
//! of the core's `ModalBody`), shared by models, simulators and the FE analysis that made
//! it.  Its arrays are read-only copies; its files are written by `sailcore.io`.

use std::sync::Arc;

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyType};
use sailcore_core::{BodyData, Connectivity, MassProperties, ModalBody, PathTreeGuess};

use crate::convert::{frozen_array, read_array};
use crate::errors::{guarded, invalid, to_py};

/// Lumped-mass modal data of one flexible body (Li, Ma & Wang 2011, Sec. II), validated and
/// frozen: the model every simulator of the body shares.
///
/// Body frame Oxyz, relative to the reference point O, SI units.
///
/// Parameters
/// ----------
/// nodes : (N, 3) array
///     Node positions r_f, m.
/// mass : (N,) array
///     Lumped masses, kg.
/// modes : (N, 3, n) array
///     Translational mode shapes, normalised to unit modal mass (the sum over nodes of
///     m_i φ_ik · φ_il is δ_kl), so q is in m kg^0.5.
/// omega : (n,) array
///     Circular frequencies of the modes, rad/s (hub fixed, prestressed).
/// rotations : (N, 3, n) array, optional
///     Nodal rotation vectors per unit q, as FE programs give them (θx = ∂w/∂y,
///     θy = -∂w/∂x for a deflection w along z); follower forces need them.
/// area : (N,) array, optional
///     Area carried by each node for the solar pressure, m² (default 0).
/// normals : (N, 3) array, optional
///     Unit normals the pressure acts along (default +z).
/// probes : dict, optional
///     Name -> node index of the nodes results report ("hub", "tip1".."tip4").
/// parents : (N,) array, optional
///     The foreshortening path tree: parents[i] is the node before i on its path from O
///     (-1 for a root, where the shortening is zero); the foreshortening formulation sums
///     each segment's second-order shortening along these paths (Eqs. 10-12 generalised,
///     docs/formulation.md §2).  Default: the root is the "hub" probe (or the node nearest
///     O) and every other node's parent is its nearest node strictly closer to the root;
///     the FE sail passes its element paths.
/// normalize : bool
///     Scale each mode to unit modal mass on these lumped masses (for shapes normalised
///     otherwise); the frequencies are kept.
/// orthonormalize : bool
///     Re-solve modes that are not orthonormal on the lumped masses (modes of another
///     program's consistent mass matrix) as the Ritz problem in their span;
///     ``frequency_shift`` reports the change of each frequency (a UserWarning above 1 %)
///     and ``given_omega`` keeps the frequencies given.
/// connectivity : dict, optional
///     The mesh for viewers: {"film": (k, 3), "beams": (k, 2), "cables": (k, 2)} node
///     indices.
///
/// Bad input raises InputError (a ValueError) naming the array and what is wrong.
/// ``save(path)`` and ``ModalBody.load(path)`` write and read ``.npz``; ``sailcore.load``
/// reads it too.
#[pyclass(name = "ModalBody", module = "sailcore._core", frozen)]
pub struct PyModalBody {
    pub inner: Arc<ModalBody>,
}

/// Rigid-body mass properties of the lumped masses (`ModalBody.mass_properties`).
#[pyclass(name = "MassProperties", module = "sailcore._core", frozen)]
pub struct PyMassProperties {
    inner: MassProperties,
}

#[pymethods]
impl PyMassProperties {
    /// Total mass, kg.
    #[getter]
    fn total_mass(&self) -> f64 {
        self.inner.total_mass
    }
    /// Centre of mass in Oxyz (3,), m.
    #[getter]
    fn center_of_mass<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        frozen_array(py, self.inner.center_of_mass.as_slice(), &[3])
    }
    /// Inertia tensor about O (3, 3), kg m².
    #[getter]
    fn inertia<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        frozen_array(py, &row_major(&self.inner.inertia), &[3, 3])
    }
    fn __repr__(&self) -> String {
        let c = self.inner.center_of_mass;
        let j = self.inner.inertia;
        format!(
            "MassProperties(total_mass={:.6} kg, center_of_mass=({:.6}, {:.6}, {:.6}) m, diag(inertia)=({:.6e}, {:.6e}, {:.6e}) kg m²)",
            self.inner.total_mass, c.x, c.y, c.z, j[(0, 0)], j[(1, 1)], j[(2, 2)]
        )
    }
}

impl PyMassProperties {
    /// The mass properties of a core body.
    pub fn of(body: &ModalBody) -> Self {
        PyMassProperties { inner: body.mass_properties() }
    }
}

fn row_major(m: &nalgebra::Matrix3<f64>) -> Vec<f64> {
    (0..3).flat_map(|r| (0..3).map(move |c| m[(r, c)])).collect()
}

impl PyModalBody {
    pub fn new_handle(inner: Arc<ModalBody>) -> Self {
        PyModalBody { inner }
    }
}

/// Node index of a probe given as a name or an index.
pub fn probe_node(body: &ModalBody, probe: &Bound<'_, PyAny>) -> PyResult<usize> {
    if let Ok(name) = probe.extract::<String>() {
        let names: Vec<&String> = body.probes().keys().collect();
        return body.probe(&name).ok_or_else(|| invalid("probe", &format!("one of {names:?} or a node index"), format!("{name:?}")));
    }
    if probe.is_instance_of::<pyo3::types::PyBool>() {
        return Err(invalid("probe", "a probe name or a node index", "a bool"));
    }
    match probe.extract::<i64>() {
        Ok(i) if i >= 0 && (i as usize) < body.n_nodes() => Ok(i as usize),
        Ok(i) => Err(invalid("probe", &format!("a node index in [0, {})", body.n_nodes()), i)),
        Err(_) => Err(invalid("probe", "a probe name or a node index", probe.repr()?.to_string())),
    }
}

fn index_list(field: &str, obj: &Bound<'_, PyAny>) -> PyResult<Vec<i64>> {
    let (values, _) = read_array(field, obj, &[None])?;
    values
        .iter()
        .enumerate()
        .map(|(i, &v)| if v.fract() == 0.0 && v.abs() < 9e15 { Ok(v as i64) } else { Err(invalid(field, "integer node indices", format!("{v} at {i}"))) })
        .collect()
}

/// Cells of one kind: an (k, `width`) array of integer node indices >= 0 (an empty
/// sequence for none); the core checks them against the nodes.
fn cells<const W: usize>(field: &str, obj: &Bound<'_, PyAny>) -> PyResult<Vec<[usize; W]>> {
    if obj.len().ok() == Some(0) {
        return Ok(Vec::new());
    }
    let (values, _) = read_array(field, obj, &[None, Some(W)])?;
    let mut out = Vec::with_capacity(values.len() / W);
    for (c, chunk) in values.chunks(W).enumerate() {
        let mut cell = [0usize; W];
        for (slot, &v) in cell.iter_mut().zip(chunk) {
            if !(v.fract() == 0.0 && (0.0..9e15).contains(&v)) {
                return Err(invalid(field, "integer node indices >= 0", format!("{v} in cell {c}")));
            }
            *slot = v as usize;
        }
        out.push(cell);
    }
    Ok(out)
}

/// The core connectivity of a `{"film": (k, 3), "beams": (k, 2), "cables": (k, 2)}` dict
/// (any subset of the keys).
fn read_connectivity(obj: &Bound<'_, PyAny>) -> PyResult<Connectivity> {
    let d = obj.cast::<PyDict>().map_err(|_| invalid("connectivity", "a dict with keys \"film\", \"beams\", \"cables\"", obj.get_type().name().map(|n| n.to_string()).unwrap_or_default()))?;
    let mut c = Connectivity::default();
    for (key, value) in d.iter() {
        let key: String = key.extract().map_err(|_| invalid("connectivity", "string keys", key.repr().map(|r| r.to_string()).unwrap_or_default()))?;
        let field = format!("connectivity[{key:?}]");
        match key.as_str() {
            "film" => c.film = cells::<3>(&field, &value)?,
            "beams" => c.beams = cells::<2>(&field, &value)?,
            "cables" => c.cables = cells::<2>(&field, &value)?,
            _ => return Err(invalid("connectivity", "keys \"film\", \"beams\", \"cables\"", format!("{key:?}"))),
        }
    }
    Ok(c)
}

/// A read-only (k, W) int64 array of cells.
pub(crate) fn cell_array<'py, const W: usize>(py: Python<'py>, cells: &[[usize; W]]) -> PyResult<Bound<'py, PyAny>> {
    let flat: Vec<i64> = cells.iter().flatten().map(|&i| i as i64).collect();
    let a = numpy::PyArray1::from_vec(py, flat).into_any().call_method1("reshape", ((cells.len(), W),))?;
    let kwargs = PyDict::new(py);
    kwargs.set_item("write", false)?;
    a.call_method("setflags", (), Some(&kwargs))?;
    Ok(a)
}

#[pymethods]
impl PyModalBody {
    /// Validate the lumped-mass modal data of one flexible body (body frame Oxyz, SI units)
    /// and build it: `nodes` (N, 3) m, `mass` (N,) kg, `modes` (N, 3, n) mass-normalised
    /// translational shapes, `omega` (n,) rad/s; optional `rotations` (N, 3, n), `area`
    /// (N,) m², `normals` (N, 3), `probes` {name: node}, `parents` (N,) path tree (-1 at a
    /// root), `normalize` (scale each mode to unit modal mass), `orthonormalize` (re-solve
    /// modes that are not orthonormal on the lumped masses as the Ritz problem in their span;
    /// `frequency_shift` reports the change, a `UserWarning` when above 1 %), `connectivity`
    /// (the mesh for viewers: {"film": (k, 3), "beams": (k, 2), "cables": (k, 2)} node indices).
    /// A body for the "nonlinear" formulation also takes `expansion` (N, 3, n, n), the second
    /// derivatives of the displacement (u = Φ q + ½ qᵀ E q), `restoring_quadratic` (n, n, n)
    /// and `restoring_cubic` (n, n, n, n), the fully symmetric B and A of the restoring force
    /// g_i = Ω_i² q_i + B_ijk q_j q_k + A_ijkl q_j q_k q_l, and `fitted_range` (n,), the largest
    /// |q_k| its fit sampled (default: no limit); `SquareSail.nonlinear_body` builds them.
    #[new]
    #[pyo3(signature = (nodes, mass, modes, omega, *, rotations=None, area=None, normals=None, probes=None, parents=None, normalize=false, orthonormalize=false, connectivity=None, expansion=None, restoring_quadratic=None, restoring_cubic=None, fitted_range=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        nodes: &Bound<'_, PyAny>,
        mass: &Bound<'_, PyAny>,
        modes: &Bound<'_, PyAny>,
        omega: &Bound<'_, PyAny>,
        rotations: Option<&Bound<'_, PyAny>>,
        area: Option<&Bound<'_, PyAny>>,
        normals: Option<&Bound<'_, PyAny>>,
        probes: Option<&Bound<'_, PyDict>>,
        parents: Option<&Bound<'_, PyAny>>,
        normalize: bool,
        orthonormalize: bool,
        connectivity: Option<&Bound<'_, PyAny>>,
        expansion: Option<&Bound<'_, PyAny>>,
        restoring_quadratic: Option<&Bound<'_, PyAny>>,
        restoring_cubic: Option<&Bound<'_, PyAny>>,
        fitted_range: Option<&Bound<'_, PyAny>>,
        py: Python<'_>,
    ) -> PyResult<Self> {
        let (nodes, shape) = read_array("nodes", nodes, &[None, Some(3)])?;
        let n_nodes = shape[0];
        let (mass, _) = read_array("mass", mass, &[Some(n_nodes)])?;
        let omega = if omega.extract::<f64>().is_ok() && !omega.hasattr("__len__")? {
            vec![omega.extract::<f64>()?]
        } else {
            read_array("omega", omega, &[None])?.0
        };
        let n_modes = omega.len();
        // The modes' column count is what the other arrays must match: a wrong-length
        // omega is blamed on omega, not on modes.
        let (modes, modes_shape) = read_array("modes", modes, &[Some(n_nodes), Some(3), None])?;
        if modes_shape[2] != n_modes {
            return Err(invalid("omega", &format!("{} frequencies, one per mode (modes has shape ({n_nodes}, 3, {}))", modes_shape[2], modes_shape[2]), format!("{n_modes} values")));
        }
        let rotations = rotations.map(|r| read_array("rotations", r, &[Some(n_nodes), Some(3), Some(n_modes)]).map(|v| v.0)).transpose()?;
        let area = area.map(|a| read_array("area", a, &[Some(n_nodes)]).map(|v| v.0)).transpose()?;
        let normals =
            normals.map(|a| read_array("normals", a, &[Some(n_nodes), Some(3)]).map(|v| v.0.chunks(3).map(|c| [c[0], c[1], c[2]]).collect())).transpose()?;
        let mut probe_list = Vec::new();
        if let Some(p) = probes {
            for (name, idx) in p.iter() {
                let name: String = name.extract().map_err(|_| invalid("probes", "string names", name.repr().map(|r| r.to_string()).unwrap_or_default()))?;
                let field = format!("probes[{name:?}]");
                if idx.is_instance_of::<pyo3::types::PyBool>() {
                    return Err(invalid(&field, "a node index >= 0", "a bool"));
                }
                let i: i64 = idx.extract().map_err(|_| invalid(&field, "a node index >= 0", idx.repr().map(|r| r.to_string()).unwrap_or_default()))?;
                if i < 0 {
                    return Err(invalid(&field, "a node index >= 0", i));
                }
                probe_list.push((name, i as usize));
            }
        }
        let parents = match parents {
            None => None,
            Some(p) => Some(
                index_list("parents", p)?
                    .iter()
                    .enumerate()
                    .map(|(i, &v)| match v {
                        -1 => Ok(None),
                        v if v >= 0 => Ok(Some(v as usize)),
                        v => Err(invalid("parents", "-1 or a node index", format!("{v} at node {i}"))),
                    })
                    .collect::<PyResult<Vec<_>>>()?,
            ),
        };
        let connectivity = connectivity.filter(|c| !c.is_none()).map(read_connectivity).transpose()?;
        let nonlinear = match (expansion, restoring_quadratic, restoring_cubic) {
            (None, None, None) if fitted_range.is_none() => None,
            (Some(e), Some(b), Some(a)) => {
                let n = n_modes;
                Some(sailcore_core::NonlinearData {
                    expansion: read_array("expansion", e, &[Some(n_nodes), Some(3), Some(n), Some(n)])?.0,
                    quadratic: read_array("restoring_quadratic", b, &[Some(n), Some(n), Some(n)])?.0,
                    cubic: read_array("restoring_cubic", a, &[Some(n), Some(n), Some(n), Some(n)])?.0,
                    fitted_range: match fitted_range {
                        None => vec![f64::INFINITY; n],
                        Some(r) => read_array("fitted_range", r, &[Some(n)])?.0,
                    },
                })
            }
            _ => {
                let missing: Vec<&str> = [("expansion", expansion.is_none()), ("restoring_quadratic", restoring_quadratic.is_none()), ("restoring_cubic", restoring_cubic.is_none())]
                    .iter()
                    .filter(|(_, m)| *m)
                    .map(|(n, _)| *n)
                    .collect();
                return Err(invalid(missing[0], "expansion, restoring_quadratic and restoring_cubic together (the nonlinear terms of one fit)", format!("no {}", missing.join(", "))));
            }
        };
        let data = BodyData {
            connectivity,
            nodes: nodes.chunks(3).map(|c| [c[0], c[1], c[2]]).collect(),
            mass,
            modes,
            omega,
            rotations,
            area,
            normals,
            probes: probe_list,
            parents,
            normalize,
            orthonormalize,
            nonlinear,
        };
        let body = guarded("ModalBody", || Ok(ModalBody::new(data)))?.map_err(to_py)?;
        if let Some(o) = body.orthonormalization() {
            let (k, worst) = o.frequency_shift.iter().enumerate().fold((0, 0.0f64), |a, (k, s)| if s.abs() > a.1.abs() { (k, *s) } else { a });
            if worst.abs() > sailcore_core::body::FREQUENCY_SHIFT_WARNING {
                let message = sailcore_core::compact_numbers(&format!(
                    "orthonormalize: the Ritz solve on the lumped masses moved mode {k}'s frequency by {:+.3} % (from {:.6} to {:.6} rad/s); the given modes are far from eigenvectors of the lumped-mass problem (see ModalBody.frequency_shift)",
                    100.0 * worst,
                    o.given_omega[k],
                    body.omega()[k]
                ));
                let category = py.get_type::<pyo3::exceptions::PyUserWarning>();
                PyErr::warn(py, &category, &std::ffi::CString::new(message).unwrap_or_default(), 1)?;
            }
        }
        Ok(PyModalBody { inner: Arc::new(body) })
    }

    /// Number of modes n.
    #[getter]
    fn n_modes(&self) -> usize {
        self.inner.n_modes()
    }
    /// Number of nodes N.
    #[getter]
    fn n_nodes(&self) -> usize {
        self.inner.n_nodes()
    }
    /// Undeformed nodal positions r_f (N, 3), body frame, m.
    #[getter]
    fn nodes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let flat: Vec<f64> = self.inner.nodes().iter().flat_map(|v| [v.x, v.y, v.z]).collect();
        frozen_array(py, &flat, &[self.inner.n_nodes(), 3])
    }
    /// Lumped nodal masses (N,), kg.
    #[getter]
    fn mass<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        frozen_array(py, self.inner.mass(), &[self.inner.n_nodes()])
    }
    /// Translational mode shapes Φ (N, 3, n), m per unit q, as stored (after any normalisation).
    #[getter]
    fn modes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        frozen_array(py, self.inner.modes_flat(), &[self.inner.n_nodes(), 3, self.inner.n_modes()])
    }
    /// Nodal rotation vectors per unit q (N, 3, n), rad, or None.
    #[getter]
    fn rotations<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.inner.rotations_flat().map(|r| frozen_array(py, r, &[self.inner.n_nodes(), 3, self.inner.n_modes()])).transpose()
    }
    /// Modal angular frequencies Ω (n,), rad/s.
    #[getter]
    fn omega<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        frozen_array(py, self.inner.omega(), &[self.inner.n_modes()])
    }
    /// Modal frequencies Ω/2π (n,), Hz.
    #[getter]
    fn frequencies_hz<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let f: Vec<f64> = self.inner.omega().iter().map(|w| w / std::f64::consts::TAU).collect();
        frozen_array(py, &f, &[self.inner.n_modes()])
    }
    /// Relative frequency change (Ω_ritz − Ω_given) / Ω_given of each mode (n,), sorted
    /// ascending, when built with `orthonormalize=True`; None otherwise.
    #[getter]
    fn frequency_shift<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.inner.orthonormalization().map(|o| frozen_array(py, &o.frequency_shift, &[self.inner.n_modes()])).transpose()
    }
    /// The frequencies as given (n,), rad/s, sorted ascending, when built with
    /// `orthonormalize=True`; None otherwise.
    #[getter]
    fn given_omega<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.inner.orthonormalization().map(|o| frozen_array(py, &o.given_omega, &[self.inner.n_modes()])).transpose()
    }
    /// Area carried by each node for pressure (N,), m².
    #[getter]
    fn area<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        frozen_array(py, self.inner.area(), &[self.inner.n_nodes()])
    }
    /// Unit nodal normals (N, 3), body frame.
    #[getter]
    fn normals<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let flat: Vec<f64> = self.inner.normals().iter().flat_map(|v| [v.x, v.y, v.z]).collect();
        frozen_array(py, &flat, &[self.inner.n_nodes(), 3])
    }
    /// Named nodes {name: node index} (a copy).
    #[getter]
    fn probes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (name, i) in self.inner.probes() {
            d.set_item(name, *i)?;
        }
        Ok(d)
    }
    /// Foreshortening path tree (N,) int64, -1 at roots.
    #[getter]
    fn parents<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let p: Vec<i64> = self.inner.parents().iter().map(|p| p.map_or(-1, |v| v as i64)).collect();
        let a = numpy::PyArray1::from_vec(py, p).into_any();
        let kwargs = PyDict::new(py);
        kwargs.set_item("write", false)?;
        a.call_method("setflags", (), Some(&kwargs))?;
        Ok(a)
    }
    /// How the path tree was guessed when the body was built without `parents`: "mesh"
    /// (shortest paths from the hub along the connectivity's edges) or "geometry" (the
    /// nearest-node tree, with no connectivity reaching every node); None when `parents`
    /// were given.  A foreshortening `Simulator` on a guessed tree warns
    /// (`sailcore.GuessedPathTreeWarning`).  Files and pickles keep it.
    #[getter]
    fn parents_guessed(&self) -> Option<&'static str> {
        self.inner.parents_guess().map(PathTreeGuess::name)
    }
    /// The mesh for viewers, {"film": (k, 3), "beams": (k, 2), "cables": (k, 2)} int64
    /// node indices (read-only), or None when the body was built without it.
    #[getter]
    fn connectivity<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(c) = self.inner.connectivity() else { return Ok(None) };
        let d = PyDict::new(py);
        d.set_item("film", cell_array(py, &c.film)?)?;
        d.set_item("beams", cell_array(py, &c.beams)?)?;
        d.set_item("cables", cell_array(py, &c.cables)?)?;
        Ok(Some(d))
    }
    /// Whether the body carries the nonlinear terms of the "nonlinear" formulation.
    #[getter]
    fn is_nonlinear(&self) -> bool {
        self.inner.nonlinear().is_some()
    }
    /// Second derivatives of the elastic displacement E (N, 3, n, n), m per unit q²
    /// (u = Φ q + ½ qᵀ E q), or None for a linear body.
    #[getter]
    fn expansion<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        let (n_nodes, n) = (self.inner.n_nodes(), self.inner.n_modes());
        self.inner.nonlinear().map(|t| frozen_array(py, t.expansion_flat(), &[n_nodes, 3, n, n])).transpose()
    }
    /// B (n, n, n) of the restoring force g_i = Ω_i² q_i + B_ijk q_j q_k + A_ijkl q_j q_k q_l,
    /// or None for a linear body.
    #[getter]
    fn restoring_quadratic<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        let n = self.inner.n_modes();
        self.inner.nonlinear().map(|t| frozen_array(py, t.quadratic_flat(), &[n, n, n])).transpose()
    }
    /// A (n, n, n, n) of the restoring force, or None for a linear body.
    #[getter]
    fn restoring_cubic<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        let n = self.inner.n_modes();
        self.inner.nonlinear().map(|t| frozen_array(py, t.cubic_flat(), &[n, n, n, n])).transpose()
    }
    /// The largest |q_k| the nonlinear fit sampled (n,), or None for a linear body.
    #[getter]
    fn fitted_range<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.inner.nonlinear().map(|t| frozen_array(py, t.fitted_range(), &[self.inner.n_modes()])).transpose()
    }
    /// Rigid-body mass properties (total mass, centre of mass, inertia about O).
    #[getter]
    fn mass_properties(&self) -> PyMassProperties {
        PyMassProperties::of(&self.inner)
    }
    /// Total mass, kg.
    #[getter]
    fn total_mass(&self) -> f64 {
        self.inner.mass_properties().total_mass
    }
    /// Centre of mass in Oxyz (3,), m.
    #[getter]
    fn center_of_mass<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        frozen_array(py, self.inner.mass_properties().center_of_mass.as_slice(), &[3])
    }
    /// Inertia tensor about O (3, 3), kg m².
    #[getter]
    fn inertia<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        frozen_array(py, &row_major(&self.inner.mass_properties().inertia), &[3, 3])
    }
    /// Modal mass matrix Σ m Φᵀ Φ (n, n) (Eq. 47).
    #[getter]
    fn modal_mass<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let n = self.inner.n_modes();
        frozen_array(py, &self.inner.modal_mass(), &[n, n])
    }
    /// Node index of a probe name or a node index.
    fn probe_index(&self, probe: &Bound<'_, PyAny>) -> PyResult<usize> {
        probe_node(&self.inner, probe)
    }
    /// Write the body to an `.npz` file (`sailcore.io.save_body`).
    fn save(slf: &Bound<'_, Self>, path: &Bound<'_, PyAny>) -> PyResult<()> {
        slf.py().import("sailcore.io")?.call_method1("save_body", (slf, path))?;
        Ok(())
    }
    /// Read a body written by `save` (`sailcore.io.load_body`).
    #[classmethod]
    fn load<'py>(cls: &Bound<'py, PyType>, path: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        cls.py().import("sailcore.io")?.call_method1("load_body", (path,))
    }
    /// Pickle as the constructor arrays (`sailcore._pickle.body`; validated again on load).
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (Bound<'py, PyDict>,))> {
        let py = slf.py();
        let b = slf.get();
        let d = PyDict::new(py);
        d.set_item("nodes", b.nodes(py)?)?;
        d.set_item("mass", b.mass(py)?)?;
        d.set_item("modes", b.modes(py)?)?;
        d.set_item("omega", b.omega(py)?)?;
        d.set_item("rotations", b.rotations(py)?)?;
        d.set_item("area", b.area(py)?)?;
        d.set_item("normals", b.normals(py)?)?;
        d.set_item("probes", b.probes(py)?)?;
        d.set_item("parents", b.parents(py)?)?;
        d.set_item("connectivity", b.connectivity(py)?)?;
        if b.inner.nonlinear().is_some() {
            d.set_item("expansion", b.expansion(py)?)?;
            d.set_item("restoring_quadratic", b.restoring_quadratic(py)?)?;
            d.set_item("restoring_cubic", b.restoring_cubic(py)?)?;
            d.set_item("fitted_range", b.fitted_range(py)?)?;
        }
        if let Some(g) = b.given_omega(py)? {
            d.set_item("given_omega", g)?; // frequency_shift survives (issue 21)
        }
        if let Some(how) = b.parents_guessed() {
            d.set_item("parents_guessed", how)?; // the tree is given back, still a guess
        }
        Ok((py.import("sailcore._pickle")?.getattr("body")?, (d,)))
    }
    /// This body with the report of an earlier Ritz solve (`given_omega`, rad/s, ascending):
    /// how a pickle or a file restores `given_omega` and `frequency_shift`.
    fn _with_given_omega(&self, given_omega: &Bound<'_, PyAny>) -> PyResult<PyModalBody> {
        let (g, _) = read_array("given_omega", given_omega, &[Some(self.inner.n_modes())])?;
        let body = (*self.inner).clone().with_given_omega(g).map_err(to_py)?;
        Ok(PyModalBody::new_handle(Arc::new(body)))
    }
    /// This body with its path tree marked as guessed ("mesh" or "geometry") or, with
    /// None, as given: how a pickle or a file restores `parents_guessed`.
    #[pyo3(signature = (how))]
    fn _with_parents_guessed(&self, how: Option<&str>) -> PyResult<PyModalBody> {
        let guess = how.map(|h| PathTreeGuess::from_name(h).ok_or_else(|| invalid("parents_guessed", "\"mesh\", \"geometry\" or None", format!("{h:?}")))).transpose()?;
        Ok(PyModalBody::new_handle(Arc::new((*self.inner).clone().with_parents_guess(guess))))
    }
    fn __repr__(&self) -> String {
        format!(
            "ModalBody(n_nodes={}, n_modes={}, total_mass={:.6} kg{})",
            self.inner.n_nodes(),
            self.inner.n_modes(),
            self.inner.mass_properties().total_mass,
            if self.inner.nonlinear().is_some() { ", nonlinear" } else { "" }
        )
    }
}
