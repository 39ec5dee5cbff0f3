//! `SquareSail` (the parametric structural model of sailcore-fe) and `StructuralResult`
//! (its analysis: the very `ModalBody` the FE crate built, with its figures).  Converts the
//! parameters through the crate's one named table, maps errors, releases the GIL.

use std::sync::Arc;

use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict};
use sailcore_fe::statics::StaticReport;
use sailcore_fe::stress::FilmStress;
use sailcore_fe::{Analysis, AnalysisOptions, ParamValue, ReferenceState, SailParams, TransientOptions, PAPER_PRESSURE};

use crate::body::{PyMassProperties, PyModalBody};
use crate::convert::{array, count, frozen_array, read_array, read_vec3, Whole};
use crate::errors::{guarded, invalid, to_py};
use crate::loads::PyStiffnessTable;
use crate::signals::SignalCheck;
use crate::simulator::{load_spec, PyTrajectory};
use sailcore_core::{Interrupt, LoadSpec, PressureLaw};

fn param_to_py<'py>(py: Python<'py>, v: ParamValue) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        ParamValue::Float(x) => x.into_pyobject(py)?.into_any(),
        ParamValue::Count(n) => n.into_pyobject(py)?.into_any(),
        ParamValue::Choice(s) => s.into_pyobject(py)?.into_any(),
    })
}

/// A Python value as the kind of parameter `name` is (floats for dimensions, whole numbers
/// for counts, one of the names for choices); bools are refused everywhere.
fn param_from_py(name: &str, v: &Bound<'_, PyAny>) -> PyResult<ParamValue> {
    let kind = SailParams::default().get(name).ok_or_else(|| PyTypeError::new_err(format!("SquareSail got an unknown parameter {name:?}; known: {:?}", SailParams::names())))?;
    let got = || v.repr().map(|r| r.to_string()).unwrap_or_default();
    if v.is_instance_of::<PyBool>() {
        return Err(invalid(name, "a number or a name, not a bool", got()));
    }
    match kind {
        ParamValue::Float(_) => v.extract::<f64>().map(ParamValue::Float).map_err(|_| invalid(name, "a number", got())),
        ParamValue::Count(_) => v.extract::<usize>().map(ParamValue::Count).map_err(|_| invalid(name, "a whole number >= 0", got())),
        ParamValue::Choice(_) => {
            let choices = SailParams::choices(name).unwrap_or(&[]);
            let s: String = v.extract().map_err(|_| invalid(name, &format!("one of {choices:?}"), got()))?;
            choices.iter().find(|c| **c == s).map(|c| ParamValue::Choice(c)).ok_or_else(|| invalid(name, &format!("one of {choices:?}"), got()))
        }
    }
}

fn params_dict<'py>(py: Python<'py>, p: &SailParams) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for name in SailParams::names() {
        d.set_item(*name, param_to_py(py, p.get(name).expect("a listed name"))?)?;
    }
    Ok(d)
}

/// Progress lines on stderr when `verbose`.
fn progress_sink(verbose: bool) -> Option<&'static (dyn Fn(&str) + Sync)> {
    fn say(s: &str) {
        eprintln!("sailcore.structure: {s}");
    }
    if verbose {
        Some(&say)
    } else {
        None
    }
}

/// The parametric five-point connected square sail (defaults: Li, Ma & Wang 2011, Sec. III).
///
/// Every dimension (m), material (`<part>_density` kg/m³, `<part>_young` Pa,
/// `<part>_poisson` for part in boom, film, cable, mast), prestress (Pa), point mass (kg)
/// and mesh density is a keyword; `SquareSail.defaults()` lists them.  Choices:
/// `corner_placement` "centroid" | "bisector", `film_tiling` "kites" | "uniform",
/// `film_law` "tension_field" | "linear", `wrinkle_tangent` "spectral" | "projection".
/// Unknown keywords raise TypeError; bad values raise InputError naming the field.
#[pyclass(name = "SquareSail", module = "sailcore._core", frozen)]
pub struct PySquareSail {
    params: SailParams,
}

#[pymethods]
impl PySquareSail {
    #[new]
    #[pyo3(signature = (**parameters))]
    fn new(parameters: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let mut params = SailParams::default();
        if let Some(d) = parameters {
            let unknown: Vec<String> =
                d.keys().iter().filter_map(|k| k.extract::<String>().ok()).filter(|k| !SailParams::names().contains(&k.as_str())).collect();
            if !unknown.is_empty() {
                return Err(PyTypeError::new_err(format!("SquareSail got unknown parameters {unknown:?}; known: {:?}", SailParams::names())));
            }
            for (k, v) in d.iter() {
                let name: String = k.extract()?;
                params.set(&name, param_from_py(&name, &v)?).map_err(to_py)?;
            }
        }
        Ok(PySquareSail { params })
    }

    /// The paper's parameters {name: value}.
    #[staticmethod]
    fn defaults(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
        params_dict(py, &SailParams::default())
    }

    /// The parameters of this sail {name: value} (a copy).
    #[getter]
    fn parameters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        params_dict(py, &self.params)
    }

    /// Pretension, then `pressure` (Pa, dead load along +z on the film, or along the current
    /// film normal with `follower`; with `inertia_relief` plus the free sail's rigid-body
    /// acceleration as a body force), then the `n_modes` lowest prestressed hub-fixed
    /// modes.  `reference` picks the body's nodal positions r_f: "pretensioned" (the flat
    /// pretensioned sail, the paper's transient start and Table 2's inertia) or "loaded"
    /// (the pressure-deformed equilibrium the modes are taken about).  `verbose` reports
    /// progress on stderr.
    #[pyo3(signature = (pressure=PAPER_PRESSURE, n_modes=Whole(10), *, inertia_relief=false, follower=false, verbose=false, reference="pretensioned"))]
    #[allow(clippy::too_many_arguments)]
    fn analyze(
        &self,
        py: Python<'_>,
        pressure: f64,
        n_modes: Whole,
        inertia_relief: bool,
        follower: bool,
        verbose: bool,
        reference: &str,
    ) -> PyResult<PyStructuralResult> {
        let n_modes = count("n_modes", n_modes, 1)?;
        let reference = match reference {
            "pretensioned" => ReferenceState::Pretensioned,
            "loaded" => ReferenceState::Loaded,
            other => return Err(invalid("reference", "\"pretensioned\" or \"loaded\"", format!("{other:?}"))),
        };
        let opts = AnalysisOptions { pressure, n_modes, inertia_relief, follower, reference, ..Default::default() };
        let params = &self.params;
        let signals = SignalCheck::new();
        let hook: Arc<dyn Interrupt> = signals.clone();
        let analysis = py
            .detach(|| guarded("SquareSail.analyze", || Ok(sailcore_fe::analyze_interruptible(params, &opts, progress_sink(verbose), Some(hook)))))?
            .map_err(|e| signals.take().unwrap_or_else(|| to_py(e)))?;
        PyStructuralResult::new(py, analysis, self.params.clone())
    }

    /// The full nonlinear FE model of the free sail in time (explicit central differences,
    /// corotational beams, total-Lagrangian membranes and cables), started at rest from the
    /// pretensioned equilibrium, no damping, to `t_end` (s).  `loads`: the reduced model's
    /// SolarPressure/PointForce handles (pressure on the current film normals at the level
    /// of Eqs. 54-55 from the hub's own attitude and position; a follower force turns with
    /// its node).  `t_eval`: sample times (default 1001 equally spaced).  `dt` (s): the
    /// largest step (default `safety` × the stable step); `mass_scaling` (s): a target step
    /// reached by adding mass where a node limits it; `rotary_inertia`: factor on the beam
    /// nodes' lumped rotary inertia; `position`, `velocity`, `omega`: the hub's initial
    /// inertial position and velocity and a rigid initial spin (rad/s).  Returns a
    /// `sailcore.Result` on the reduced model's terms (no modal coordinates; formulation
    /// "full"; the body frame is the hub node's triad) with `.report`, a dict of the step,
    /// stable step, steps, added and total mass, starting residual, seconds, and per sample
    /// the loads' work and impulse and the strain energy.
    #[pyo3(signature = (t_end, *, loads=None, t_eval=None, dt=None, safety=0.8, mass_scaling=None, rotary_inertia=1.0, position=None, velocity=None, omega=None, max_steps=None, verbose=false))]
    #[allow(clippy::too_many_arguments)]
    fn transient<'py>(
        &self,
        py: Python<'py>,
        t_end: f64,
        loads: Option<&Bound<'py, PyAny>>,
        t_eval: Option<&Bound<'py, PyAny>>,
        dt: Option<f64>,
        safety: f64,
        mass_scaling: Option<f64>,
        rotary_inertia: f64,
        position: Option<&Bound<'py, PyAny>>,
        velocity: Option<&Bound<'py, PyAny>>,
        omega: Option<&Bound<'py, PyAny>>,
        max_steps: Option<Whole>,
        verbose: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let specs = match loads {
            None => Vec::new(),
            Some(l) => l.try_iter()?.enumerate().map(|(i, h)| load_spec(i, &h?)).collect::<PyResult<Vec<_>>>()?,
        };
        let t_eval = t_eval.map(|t| read_array("t_eval", t, &[None]).map(|a| a.0)).transpose()?;
        if let Some(te) = &t_eval {
            // The samples are stored on the reduced model's terms (13 rigid states, about 6 probes).
            let per = sailcore_core::Trajectory::bytes_per_sample(13, 6);
            sailcore_core::limits::check_bytes("t_eval", format!("{} samples", sailcore_core::limits::count(te.len() as u64)), per.saturating_mul(te.len() as u64))
                .map_err(to_py)?;
        }
        let vec3 = |field: &str, v: Option<&Bound<'py, PyAny>>| -> PyResult<[f64; 3]> { Ok(v.map(|v| read_vec3(field, v)).transpose()?.map(|v| v.into()).unwrap_or([0.0; 3])) };
        let defaults = TransientOptions::default();
        let opts = TransientOptions {
            dt,
            safety,
            mass_scaling,
            rotary_inertia,
            position: vec3("position", position)?,
            velocity: vec3("velocity", velocity)?,
            omega: vec3("omega", omega)?,
            max_steps: max_steps.map(|m| count("max_steps", m, 1)).transpose()?.unwrap_or(defaults.max_steps),
        };
        let varying = specs.iter().any(|l| match l {
            LoadSpec::SolarPressure { law, .. } => matches!(law, PressureLaw::Varying { .. }),
            LoadSpec::PointForce { scale, .. } => scale.is_some_and(|s| matches!(s.law, PressureLaw::Varying { .. })),
        });
        if varying && opts.position == [0.0; 3] {
            return Err(invalid(
                "position",
                "the sail away from the sun for a varying load (Eq. 55, the sun at the inertial origin), e.g. position=(0, 0, 1.5254e11)",
                "(0, 0, 0) m: at zero distance the law is singular",
            ));
        }
        let params = &self.params;
        let signals = SignalCheck::new();
        let hook: Arc<dyn Interrupt> = signals.clone();
        let run = py
            .detach(|| {
                guarded("SquareSail.transient", || {
                    Ok(sailcore_fe::transient(params, &specs, t_end, t_eval.as_deref(), &opts, progress_sink(verbose), Some(hook)))
                })
            })?
            .map_err(|e| signals.take().unwrap_or_else(|| to_py(e)))?;
        let r = &run.report;
        let n = r.work.len();
        let report = PyDict::new(py);
        report.set_item("dt", r.dt)?;
        report.set_item("stable_step", r.stable_step)?;
        report.set_item("steps", r.steps)?;
        report.set_item("added_mass", r.added_mass)?;
        report.set_item("total_mass", r.total_mass)?;
        report.set_item("equilibrium_residual", r.equilibrium_residual)?;
        report.set_item("seconds", r.seconds)?;
        report.set_item("work", array(py, r.work.clone(), &[n])?)?;
        report.set_item("impulse", array(py, r.impulse.clone(), &[n, 3])?)?;
        report.set_item("strain_energy", array(py, r.strain_energy.clone(), &[n])?)?;
        let trajectory = Py::new(py, PyTrajectory::from_parts(run.trajectory, sailcore_core::Layout::new(0), run.probe_names))?;
        let result = py.import("sailcore.result")?.getattr("Result")?.call_method1("_from_trajectory", (trajectory, "full"))?;
        result.setattr("report", report)?;
        Ok(result)
    }

    /// The Table 3 procedure: frequencies of the first `n_modes` modes at each load factor
    /// (multiples of `pressure`, ascending), with pseudo inertia relief by default.  Returns
    /// the StiffnessTable the simulator's load-dependent stiffness uses.
    #[pyo3(signature = (loads=None, inertia_relief=true, *, n_modes=Whole(3), pressure=PAPER_PRESSURE, verbose=false))]
    fn frequency_table(
        &self,
        py: Python<'_>,
        loads: Option<&Bound<'_, PyAny>>,
        inertia_relief: bool,
        n_modes: Whole,
        pressure: f64,
        verbose: bool,
    ) -> PyResult<PyStiffnessTable> {
        let n_modes = count("n_modes", n_modes, 1)?;
        let loads = match loads {
            None => vec![0.0, 0.2, 0.4, 0.6, 0.8, 1.0],
            Some(l) => read_array("loads", l, &[None])?.0,
        };
        let params = &self.params;
        let signals = SignalCheck::new();
        let hook: Arc<dyn Interrupt> = signals.clone();
        let rows = py
            .detach(|| {
                guarded("SquareSail.frequency_table", || {
                    Ok(sailcore_fe::frequency_table_interruptible(params, &loads, pressure, n_modes, inertia_relief, progress_sink(verbose), Some(hook)))
                })
            })?
            .map_err(|e| signals.take().unwrap_or_else(|| to_py(e)))?;
        let table = sailcore_core::StiffnessTable {
            loads: rows.iter().map(|r| r.load).collect(),
            frequencies_hz: rows.iter().flat_map(|r| r.frequencies_hz.iter().copied()).collect(),
            n_columns: n_modes,
            reference_pressure: Some(pressure),
        };
        table.validate(n_modes).map_err(to_py)?;
        Ok(PyStiffnessTable { inner: table })
    }

    /// The CalculiX input deck (`.inp` text) of this sail and of the analysis `analyze` runs:
    /// the cable pretension and the `pressure` step (Pa, dead along +z), both nonlinear, then
    /// the `n_modes` lowest prestressed modes (`sailcore_fe::calculix`; `docs/formats.md`).
    #[pyo3(signature = (pressure=PAPER_PRESSURE, n_modes=Whole(10)))]
    fn calculix_deck(&self, pressure: f64, n_modes: Whole) -> PyResult<String> {
        let n_modes = count("n_modes", n_modes, 1)?;
        sailcore_fe::calculix_deck(&self.params, &sailcore_fe::DeckOptions { pressure, n_modes }).map_err(to_py)
    }

    fn __repr__(&self) -> String {
        let defaults = SailParams::default();
        let changed: Vec<String> = SailParams::names()
            .iter()
            .filter(|n| self.params.get(n) != defaults.get(n))
            .map(|n| format!("{n}={}", Python::attach(|py| param_to_py(py, self.params.get(n).unwrap()).and_then(|v| Ok(v.repr()?.to_string())).unwrap_or_default())))
            .collect();
        format!("SquareSail({})", changed.join(", "))
    }
}

/// Extremes of the film's Cauchy stress over its elements (constant-strain triangles).
#[pyclass(name = "FilmStress", module = "sailcore._core", frozen)]
pub struct PyFilmStress {
    /// Pa.
    #[pyo3(get)]
    min_von_mises: f64,
    /// Pa.
    #[pyo3(get)]
    max_von_mises: f64,
    /// Pa; ≥ 0 up to rounding with the tension-field law.
    #[pyo3(get)]
    min_principal: f64,
    /// Number of biaxially stressed elements.
    #[pyo3(get)]
    taut: usize,
    /// Number of uniaxially stressed (wrinkled) elements.
    #[pyo3(get)]
    wrinkled: usize,
    /// Number of stress-free elements.
    #[pyo3(get)]
    slack: usize,
}

impl From<&FilmStress> for PyFilmStress {
    fn from(s: &FilmStress) -> Self {
        PyFilmStress {
            min_von_mises: s.min_von_mises,
            max_von_mises: s.max_von_mises,
            min_principal: s.min_principal,
            taut: s.states[0],
            wrinkled: s.states[1],
            slack: s.states[2],
        }
    }
}

#[pymethods]
impl PyFilmStress {
    fn __repr__(&self) -> String {
        format!(
            "FilmStress(min_von_mises={:.6} Pa, max_von_mises={:.6} Pa, taut={}, wrinkled={}, slack={})",
            self.min_von_mises, self.max_von_mises, self.taut, self.wrinkled, self.slack
        )
    }
}

fn report_dict<'py>(py: Python<'py>, r: &StaticReport) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("residual_norm", r.residual_norm)?;
    d.set_item("residual_max", r.residual_max)?;
    d.set_item("load_norm", r.load_norm)?;
    d.set_item("iterations", r.iterations)?;
    d.set_item("increments", r.increments)?;
    d.set_item("final_regularization", r.final_regularization)?;
    d.set_item("slack_cables", r.counts.slack_cables)?;
    Ok(d)
}

/// Outcome of `SquareSail.analyze`: `body` (the ModalBody: modes about the final
/// equilibrium, nodes at the chosen reference equilibrium), `frequencies_hz` (n,),
/// `max_deflection` (m, film along z), `max_boom_rotation` (rad), `acceleration` (m/s²,
/// the free sail's rigid-body acceleration under the pressure), `mass_properties`,
/// `stress_pretension`, `stress_loaded` (FilmStress), `statics` (per step: residual norm
/// and max, load norm, iterations, increments, slack cables), `residual_norms`, `timings`
/// (s: build, pretension, pressure, modes, export), `reference_nodes` (N, 3) flat
/// stress-free positions, `parameters`.
#[pyclass(name = "StructuralResult", module = "sailcore._core", frozen)]
pub struct PyStructuralResult {
    body: Py<PyModalBody>,
    analysis: Analysis,
    params: SailParams,
}

impl PyStructuralResult {
    fn new(py: Python<'_>, analysis: Analysis, params: SailParams) -> PyResult<Self> {
        let body = Py::new(py, PyModalBody::new_handle(Arc::clone(&analysis.body)))?;
        Ok(PyStructuralResult { body, analysis, params })
    }
}

#[pymethods]
impl PyStructuralResult {
    /// The modal body the analysis built (the one handle: no copy, no second validation).
    #[getter]
    fn body(&self, py: Python<'_>) -> Py<PyModalBody> {
        self.body.clone_ref(py)
    }
    /// Modal frequencies (n,), Hz.
    #[getter]
    fn frequencies_hz<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let f: Vec<f64> = self.analysis.body.omega().iter().map(|w| w / std::f64::consts::TAU).collect();
        frozen_array(py, &f, &[f.len()])
    }
    /// Largest film displacement along z, m.
    #[getter]
    fn max_deflection(&self) -> f64 {
        self.analysis.max_deflection
    }
    /// Largest boom rotation, rad.
    #[getter]
    fn max_boom_rotation(&self) -> f64 {
        self.analysis.max_boom_rotation
    }
    /// Rigid-body acceleration of the free sail under the pressure, m/s².
    #[getter]
    fn acceleration(&self) -> f64 {
        self.analysis.acceleration
    }
    /// Mass properties of the body (total mass, centre of mass, inertia about O).
    #[getter]
    fn mass_properties(&self) -> PyMassProperties {
        PyMassProperties::of(&self.analysis.body)
    }
    /// Film stress after pretension.
    #[getter]
    fn stress_pretension(&self) -> PyFilmStress {
        PyFilmStress::from(&self.analysis.stress_pretension)
    }
    /// Film stress at the final state.
    #[getter]
    fn stress_loaded(&self) -> PyFilmStress {
        PyFilmStress::from(&self.analysis.stress_loaded)
    }
    /// (after pretension, after pressure) minimum von Mises stress, Pa: the paper's
    /// 6854 Pa / 10,030 Pa.
    #[getter]
    fn min_von_mises(&self) -> (f64, f64) {
        (self.analysis.stress_pretension.min_von_mises, self.analysis.stress_loaded.min_von_mises)
    }
    /// Per static step ("pretension", "pressure"): residual norm and max (N), load norm,
    /// iterations, increments, final regularisation, slack cables.
    #[getter]
    fn statics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("pretension", report_dict(py, &self.analysis.pretension)?)?;
        d.set_item("pressure", report_dict(py, &self.analysis.loading)?)?;
        Ok(d)
    }
    /// {"pretension": ‖R‖₂, "pressure": ‖R‖₂} in N on the free dofs.
    #[getter]
    fn residual_norms<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("pretension", self.analysis.pretension.residual_norm)?;
        d.set_item("pressure", self.analysis.loading.residual_norm)?;
        Ok(d)
    }
    /// Wall-clock split in s: build, pretension, pressure, modes, export.
    #[getter]
    fn timings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let t = &self.analysis.timings;
        let d = PyDict::new(py);
        d.set_item("build", t.build)?;
        d.set_item("pretension", t.pretension)?;
        d.set_item("pressure", t.pressure)?;
        d.set_item("modes", t.modes)?;
        d.set_item("export", t.export)?;
        Ok(d)
    }
    /// Flat, stress-free node positions (N, 3), m.
    #[getter]
    fn reference_nodes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let flat: Vec<f64> = self.analysis.model.nodes.iter().flat_map(|p| [p[0], p[1], p[2]]).collect();
        frozen_array(py, &flat, &[self.analysis.model.nodes.len(), 3])
    }
    /// The sail's parameters {name: value}.
    #[getter]
    fn parameters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        params_dict(py, &self.params)
    }
    fn __repr__(&self) -> String {
        let f: Vec<String> = self.analysis.body.omega().iter().take(3).map(|w| format!("{:.6}", w / std::f64::consts::TAU)).collect();
        let (a, b) = self.min_von_mises();
        format!(
            "StructuralResult(f=[{}, ...] Hz, max_deflection={:.4} m, min_von_mises={a:.0}/{b:.0} Pa)",
            f.join(", "),
            self.analysis.max_deflection
        )
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySquareSail>()?;
    m.add_class::<PyStructuralResult>()?;
    m.add_class::<PyFilmStress>()?;
    Ok(())
}
