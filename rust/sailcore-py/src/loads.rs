//! Loads and the load-dependent stiffness as typed handles holding the core's descriptions
//! (`LoadSpec`, `StiffnessTable`): `SolarPressure`, `PointForce`, `StiffnessTable`.

use nalgebra::Vector3;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict};
use sailcore_core::{LoadSpec, NodeRef, PressureLaw, SolarScale, StiffnessTable, PAPER_PRESSURE, SOLAR_LUMINOSITY, SPEED_OF_LIGHT};

use crate::convert::{array, read_array, read_vec3};
use crate::errors::{invalid, to_py};

fn non_negative(field: &str, v: f64) -> PyResult<f64> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(invalid(field, "a finite number >= 0", v))
    }
}

/// Solar pressure on the nodal areas along the nodal normals (body frame).
///
/// `varying=False`: the constant `pressure` (Pa).  `varying=True`: Eqs. 54-55 with the sun
/// at the inertial origin, p = 2 I_s / (4π c |R_O|²) (n_z · R_O/|R_O|), n_z the body z
/// axis; `pressure` is then the reference level that a stiffness table's load factor 1
/// stands for.
#[pyclass(name = "SolarPressure", module = "sailcore._core", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct PySolarPressure {
    pub pressure: f64,
    pub varying: bool,
    pub luminosity: f64,
    pub speed_of_light: f64,
}

impl PySolarPressure {
    pub fn law(&self) -> PressureLaw {
        if self.varying {
            PressureLaw::Varying { luminosity: self.luminosity, speed_of_light: self.speed_of_light }
        } else {
            PressureLaw::Constant(self.pressure)
        }
    }
    pub fn spec(&self) -> LoadSpec {
        LoadSpec::SolarPressure { law: self.law(), reference_pressure: self.pressure }
    }
    /// The handle of a core description (the inverse of `spec`).
    pub fn from_law(law: &PressureLaw, reference_pressure: f64) -> Self {
        match *law {
            PressureLaw::Constant(p) => PySolarPressure { pressure: p, varying: false, luminosity: SOLAR_LUMINOSITY, speed_of_light: SPEED_OF_LIGHT },
            PressureLaw::Varying { luminosity, speed_of_light } => {
                PySolarPressure { pressure: reference_pressure, varying: true, luminosity, speed_of_light }
            }
        }
    }
}

#[pymethods]
impl PySolarPressure {
    #[new]
    #[pyo3(signature = (pressure=PAPER_PRESSURE, *, varying=false, luminosity=SOLAR_LUMINOSITY, speed_of_light=SPEED_OF_LIGHT))]
    fn new(pressure: f64, varying: bool, luminosity: f64, speed_of_light: f64) -> PyResult<Self> {
        Ok(PySolarPressure {
            pressure: non_negative("SolarPressure.pressure", pressure)?,
            varying,
            luminosity: non_negative("SolarPressure.luminosity", luminosity)?,
            speed_of_light: if speed_of_light > 0.0 && speed_of_light.is_finite() {
                speed_of_light
            } else {
                return Err(invalid("SolarPressure.speed_of_light", "a finite speed > 0 m/s (Eq. 55 divides by it)", speed_of_light));
            },
        })
    }
    /// Pa: the constant level, or the reference level of the varying law.
    #[getter]
    fn pressure(&self) -> f64 {
        self.pressure
    }
    /// Whether the magnitude follows Eqs. 54-55.
    #[getter]
    fn varying(&self) -> bool {
        self.varying
    }
    /// Solar luminosity I_s of Eq. 55, W.
    #[getter]
    fn luminosity(&self) -> f64 {
        self.luminosity
    }
    /// Speed of light c of Eq. 55, m/s.
    #[getter]
    fn speed_of_light(&self) -> f64 {
        self.speed_of_light
    }
    /// The pressure (Pa) this law gives at a state: O at `position` (inertial, m) with the
    /// attitude `quaternion` (λ0..λ3) (Eqs. 54-55; the constant level when not varying).
    #[pyo3(signature = (position=None, quaternion=None))]
    fn pressure_at(&self, position: Option<&Bound<'_, PyAny>>, quaternion: Option<&Bound<'_, PyAny>>) -> PyResult<f64> {
        let position = position.map(|p| read_vec3("position", p)).transpose()?.unwrap_or_else(Vector3::zeros);
        let quaternion = match quaternion {
            None => [1.0, 0.0, 0.0, 0.0],
            Some(q) => {
                let (v, _) = read_array("quaternion", q, &[Some(4)])?;
                let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
                if !(norm.is_finite() && norm > 0.0) {
                    return Err(invalid("quaternion", "a finite non-zero quaternion", format!("{v:?}")));
                }
                [v[0], v[1], v[2], v[3]]
            }
        };
        Ok(self.law().at_state(&position, &quaternion))
    }
    fn __hash__(&self) -> u64 {
        use std::hash::{Hash, Hasher};
        let mut h = std::collections::hash_map::DefaultHasher::new();
        (self.pressure.to_bits(), self.varying, self.luminosity.to_bits(), self.speed_of_light.to_bits()).hash(&mut h);
        h.finish()
    }
    fn __repr__(&self) -> String {
        if self.varying {
            format!(
                "SolarPressure(pressure={:?}, varying=True, luminosity={:?}, speed_of_light={:?})",
                self.pressure, self.luminosity, self.speed_of_light
            )
        } else {
            format!("SolarPressure(pressure={:?})", self.pressure)
        }
    }
    fn __getnewargs_ex__<'py>(&self, py: Python<'py>) -> PyResult<((f64,), Bound<'py, PyDict>)> {
        let kwargs = PyDict::new(py);
        kwargs.set_item("varying", self.varying)?;
        kwargs.set_item("luminosity", self.luminosity)?;
        kwargs.set_item("speed_of_light", self.speed_of_light)?;
        Ok(((self.pressure,), kwargs))
    }
}

/// A body-frame force (N) at a probe name or node index; `follower=True` turns it with the
/// nodal rotation (needs the body's `rotations`).  With `solar=SolarPressure(...)` its
/// magnitude follows that pressure law relative to its reference level
/// (`force · p(t) / solar.pressure`): the tip-plate force of the long-term maneuver.
#[pyclass(name = "PointForce", module = "sailcore._core", frozen)]
#[derive(Clone)]
pub struct PyPointForce {
    pub node: NodeRef,
    pub force: Vector3<f64>,
    pub follower: bool,
    pub solar: Option<PySolarPressure>,
}

impl PyPointForce {
    pub fn spec(&self) -> LoadSpec {
        LoadSpec::PointForce {
            node: self.node.clone(),
            force: self.force,
            follower: self.follower,
            scale: self.solar.as_ref().map(|s| SolarScale { law: s.law(), reference_pressure: s.pressure }),
        }
    }
}

/// A probe name or a node index (bools and floats refused).
pub fn node_ref(field: &str, probe: &Bound<'_, PyAny>) -> PyResult<NodeRef> {
    if let Ok(name) = probe.extract::<String>() {
        return Ok(NodeRef::Probe(name));
    }
    if !probe.is_instance_of::<PyBool>() {
        if let Ok(i) = probe.extract::<i64>() {
            if i >= 0 {
                return Ok(NodeRef::Index(i as usize));
            }
        }
    }
    Err(invalid(field, "a probe name or a node index >= 0", probe.repr()?.to_string()))
}

#[pymethods]
impl PyPointForce {
    #[new]
    #[pyo3(signature = (probe, force=None, *, follower=false, solar=None))]
    fn new(probe: &Bound<'_, PyAny>, force: Option<&Bound<'_, PyAny>>, follower: bool, solar: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let node = node_ref("PointForce.probe", probe)?;
        let force = force.map(|f| read_vec3("PointForce.force", f)).transpose()?.unwrap_or_else(Vector3::zeros);
        let solar = match solar {
            None => None,
            Some(s) => {
                let s = s.cast::<PySolarPressure>().map_err(|_| {
                    let got = s.get_type().name().map(|n| n.to_string()).unwrap_or_default();
                    pyo3::exceptions::PyTypeError::new_err(format!("invalid PointForce.solar: expected a SolarPressure or None, got {got}"))
                })?;
                let s = s.get().clone();
                if !(s.pressure > 0.0) {
                    return Err(invalid("PointForce.solar.pressure", "a reference level > 0 Pa", s.pressure));
                }
                Some(s)
            }
        };
        Ok(PyPointForce { node, force, follower, solar })
    }
    /// The probe name or node index the force acts at.
    #[getter]
    fn probe<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(match &self.node {
            NodeRef::Probe(name) => name.into_pyobject(py)?.into_any(),
            NodeRef::Index(i) => i.into_pyobject(py)?.into_any(),
        })
    }
    /// Body-frame force (3,) N (a tuple).
    #[getter]
    fn force(&self) -> (f64, f64, f64) {
        (self.force.x, self.force.y, self.force.z)
    }
    /// Whether the force turns with the nodal rotation.
    #[getter]
    fn follower(&self) -> bool {
        self.follower
    }
    /// The pressure law scaling the magnitude, or None.
    #[getter]
    fn solar(&self) -> Option<PySolarPressure> {
        self.solar.clone()
    }
    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other.cast::<PyPointForce>().is_ok_and(|o| {
            let o = o.get();
            o.node == self.node && o.force == self.force && o.follower == self.follower && o.solar == self.solar
        })
    }
    fn __getnewargs_ex__<'py>(&self, py: Python<'py>) -> PyResult<((Bound<'py, PyAny>, (f64, f64, f64)), Bound<'py, PyDict>)> {
        let kwargs = PyDict::new(py);
        kwargs.set_item("follower", self.follower)?;
        kwargs.set_item("solar", self.solar.clone())?;
        Ok(((self.probe(py)?, self.force()), kwargs))
    }
    fn __repr__(&self) -> String {
        let probe = match &self.node {
            NodeRef::Probe(n) => format!("{n:?}"),
            NodeRef::Index(i) => i.to_string(),
        };
        let mut s = format!("PointForce({probe}, force=({:?}, {:?}, {:?})", self.force.x, self.force.y, self.force.z);
        if self.follower {
            s.push_str(", follower=True");
        }
        if let Some(solar) = &self.solar {
            s.push_str(&format!(", solar={}", solar.__repr__()));
        }
        s + ")"
    }
}

/// Modal frequencies against the pressure load (the form of Table 3): `loads` (L,) load
/// factors, multiples of `reference_pressure` (strictly increasing); `frequencies_hz`
/// (L, m) frequencies of modes 0..m-1, Hz; `reference_pressure` (Pa) that load factor 1
/// stands for, None: the simulator's SolarPressure level.  Makes K_f follow the pressure
/// by Lagrange interpolation (Sec. IV.C).
#[pyclass(name = "StiffnessTable", module = "sailcore._core", frozen)]
#[derive(Clone)]
pub struct PyStiffnessTable {
    pub inner: StiffnessTable,
}

#[pymethods]
impl PyStiffnessTable {
    #[new]
    #[pyo3(signature = (loads, frequencies_hz, reference_pressure=None))]
    fn new(loads: &Bound<'_, PyAny>, frequencies_hz: &Bound<'_, PyAny>, reference_pressure: Option<f64>) -> PyResult<Self> {
        let (loads, shape) = read_array("stiffness_table.loads", loads, &[None])?;
        let l = shape[0];
        let (frequencies_hz, n_columns) = match read_array("stiffness_table.frequencies_hz", frequencies_hz, &[Some(l), None]) {
            Ok((f, s)) => (f, s[1]),
            Err(e) => match read_array("stiffness_table.frequencies_hz", frequencies_hz, &[Some(l)]) {
                Ok((f, _)) => (f, 1),
                Err(_) => return Err(e),
            },
        };
        let inner = StiffnessTable { loads, frequencies_hz, n_columns, reference_pressure };
        inner.validate(n_columns).map_err(to_py)?;
        Ok(PyStiffnessTable { inner })
    }
    /// Table 3 of Li, Ma & Wang (mode 1; modes 2 and 3 share a column), at 9.12e-6 Pa.
    #[staticmethod]
    fn paper_table_3() -> Self {
        PyStiffnessTable { inner: StiffnessTable::paper_table_3() }
    }
    /// Load factors (L,).
    #[getter]
    fn loads<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        array(py, self.inner.loads.clone(), &[self.inner.loads.len()])
    }
    /// Frequencies (L, m), Hz.
    #[getter]
    fn frequencies_hz<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        array(py, self.inner.frequencies_hz.clone(), &[self.inner.loads.len(), self.inner.n_columns])
    }
    /// Pa that load factor 1 stands for (None: the simulator's SolarPressure level).
    #[getter]
    fn reference_pressure(&self) -> Option<f64> {
        self.inner.reference_pressure
    }
    fn __getnewargs__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>, Option<f64>)> {
        Ok((self.loads(py)?, self.frequencies_hz(py)?, self.inner.reference_pressure))
    }
    fn __repr__(&self) -> String {
        format!(
            "StiffnessTable(loads={:?}, {} modes, reference_pressure={:?})",
            self.inner.loads, self.inner.n_columns, self.inner.reference_pressure
        )
    }
}
