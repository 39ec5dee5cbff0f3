//! `sailcore._core` functions of the FE crate: the sail model's analysis and the Table 3
//! procedure.  Converts the parameter dict and the results, maps errors, releases the GIL.

use numpy::PyArray1;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sailcore_fe::statics::StaticReport;
use sailcore_fe::stress::FilmStress;
use sailcore_fe::{AnalysisOptions, CornerPlacement, FeError, FilmLaw, FilmTiling, ReferenceState, SailParams, WrinkleTangent};

use crate::convert::array;
use crate::errors::{to_py, SailcoreError};

fn fe_err(e: FeError) -> PyErr {
    match e {
        FeError::InvalidParameter { .. } => PyValueError::new_err(e.to_string()),
        FeError::Body(c) => to_py(c),
        other => SailcoreError::new_err(other.to_string()),
    }
}

fn bad(field: &str, expected: &str, got: &Bound<'_, PyAny>) -> PyErr {
    PyValueError::new_err(format!("invalid {field}: expected {expected}, got {}", got.repr().map(|r| r.to_string()).unwrap_or_default()))
}

fn float(field: &str, v: &Bound<'_, PyAny>) -> PyResult<f64> {
    v.extract::<f64>().map_err(|_| bad(field, "a number", v))
}

fn count(field: &str, v: &Bound<'_, PyAny>) -> PyResult<usize> {
    v.extract::<usize>().map_err(|_| bad(field, "a non-negative integer", v))
}

fn choice<T: Copy>(field: &str, v: &Bound<'_, PyAny>, options: &[(&str, T)]) -> PyResult<T> {
    let names: Vec<&str> = options.iter().map(|o| o.0).collect();
    let s: String = v.extract().map_err(|_| bad(field, &format!("one of {names:?}"), v))?;
    options.iter().find(|o| o.0 == s).map(|o| o.1).ok_or_else(|| bad(field, &format!("one of {names:?}"), v))
}

const CORNERS: [(&str, CornerPlacement); 2] = [("centroid", CornerPlacement::Centroid), ("bisector", CornerPlacement::Bisector)];
const TILINGS: [(&str, FilmTiling); 2] = [("kites", FilmTiling::Kites), ("uniform", FilmTiling::Uniform)];
const LAWS: [(&str, FilmLaw); 2] = [("tension_field", FilmLaw::TensionField), ("linear", FilmLaw::Linear)];
const TANGENTS: [(&str, WrinkleTangent); 2] = [("spectral", WrinkleTangent::Spectral), ("projection", WrinkleTangent::Projection)];

fn name_of<T: PartialEq + Copy>(options: &[(&'static str, T)], v: T) -> &'static str {
    options.iter().find(|o| o.1 == v).map(|o| o.0).unwrap_or("?")
}

/// The parameters as a flat dict (materials spelled `<part>_density|young|poisson`).
fn params_dict<'py>(py: Python<'py>, p: &SailParams) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("boom_length", p.boom_length)?;
    d.set_item("boom_radius", p.boom_radius)?;
    d.set_item("boom_thickness", p.boom_thickness)?;
    d.set_item("boom_elements", p.boom_elements)?;
    d.set_item("film_thickness", p.film_thickness)?;
    d.set_item("film_divisions", p.film_divisions)?;
    d.set_item("film_tiling", name_of(&TILINGS, p.film_tiling))?;
    d.set_item("film_law", name_of(&LAWS, p.film_law))?;
    d.set_item("wrinkle_tangent", name_of(&TANGENTS, p.wrinkle_tangent))?;
    d.set_item("residual_stiffness", p.residual_stiffness)?;
    d.set_item("cable_radius", p.cable_radius)?;
    d.set_item("hub_cable_length", p.hub_cable_length)?;
    d.set_item("tip_cable_length", p.tip_cable_length)?;
    d.set_item("hub_cable_stress", p.hub_cable_stress)?;
    d.set_item("tip_cable_stress", p.tip_cable_stress)?;
    d.set_item("corner_placement", name_of(&CORNERS, p.corner_placement))?;
    d.set_item("mast_length", p.mast_length)?;
    d.set_item("mast_radius", p.mast_radius)?;
    d.set_item("mast_thickness", p.mast_thickness)?;
    d.set_item("mast_elements", p.mast_elements)?;
    d.set_item("tip_mass", p.tip_mass)?;
    d.set_item("payload_mass", p.payload_mass)?;
    d.set_item("hub_mass", p.hub_mass)?;
    for (part, m) in [("boom", &p.boom_material), ("film", &p.film_material), ("cable", &p.cable_material), ("mast", &p.mast_material)] {
        d.set_item(format!("{part}_density"), m.density)?;
        d.set_item(format!("{part}_young"), m.young)?;
        d.set_item(format!("{part}_poisson"), m.poisson)?;
    }
    Ok(d)
}

fn parse_params(d: &Bound<'_, PyDict>) -> PyResult<SailParams> {
    let mut p = SailParams::default();
    for (k, v) in d.iter() {
        let key: String = k.extract()?;
        let f = key.as_str();
        match f {
            "boom_length" => p.boom_length = float(f, &v)?,
            "boom_radius" => p.boom_radius = float(f, &v)?,
            "boom_thickness" => p.boom_thickness = float(f, &v)?,
            "boom_elements" => p.boom_elements = count(f, &v)?,
            "film_thickness" => p.film_thickness = float(f, &v)?,
            "film_divisions" => p.film_divisions = count(f, &v)?,
            "film_tiling" => p.film_tiling = choice(f, &v, &TILINGS)?,
            "film_law" => p.film_law = choice(f, &v, &LAWS)?,
            "wrinkle_tangent" => p.wrinkle_tangent = choice(f, &v, &TANGENTS)?,
            "residual_stiffness" => p.residual_stiffness = float(f, &v)?,
            "cable_radius" => p.cable_radius = float(f, &v)?,
            "hub_cable_length" => p.hub_cable_length = float(f, &v)?,
            "tip_cable_length" => p.tip_cable_length = float(f, &v)?,
            "hub_cable_stress" => p.hub_cable_stress = float(f, &v)?,
            "tip_cable_stress" => p.tip_cable_stress = float(f, &v)?,
            "corner_placement" => p.corner_placement = choice(f, &v, &CORNERS)?,
            "mast_length" => p.mast_length = float(f, &v)?,
            "mast_radius" => p.mast_radius = float(f, &v)?,
            "mast_thickness" => p.mast_thickness = float(f, &v)?,
            "mast_elements" => p.mast_elements = count(f, &v)?,
            "tip_mass" => p.tip_mass = float(f, &v)?,
            "payload_mass" => p.payload_mass = float(f, &v)?,
            "hub_mass" => p.hub_mass = float(f, &v)?,
            _ => {
                let (part, prop) = f.split_once('_').unwrap_or(("", ""));
                let m = match part {
                    "boom" => &mut p.boom_material,
                    "film" => &mut p.film_material,
                    "cable" => &mut p.cable_material,
                    "mast" => &mut p.mast_material,
                    _ => return Err(PyTypeError::new_err(format!("unknown sail parameter {f:?}"))),
                };
                match prop {
                    "density" => m.density = float(f, &v)?,
                    "young" => m.young = float(f, &v)?,
                    "poisson" => m.poisson = float(f, &v)?,
                    _ => return Err(PyTypeError::new_err(format!("unknown sail parameter {f:?}"))),
                }
            }
        }
    }
    Ok(p)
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

fn stress_dict<'py>(py: Python<'py>, s: &FilmStress) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("min_von_mises", s.min_von_mises)?;
    d.set_item("max_von_mises", s.max_von_mises)?;
    d.set_item("min_principal", s.min_principal)?;
    d.set_item("taut", s.states[0])?;
    d.set_item("wrinkled", s.states[1])?;
    d.set_item("slack", s.states[2])?;
    Ok(d)
}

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

/// Default sail parameters as a dict.
#[pyfunction]
fn fe_default_parameters(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    params_dict(py, &SailParams::default())
}

/// Run build, pretension, pressure and modes; returns a dict of arrays and figures.
#[pyfunction]
#[pyo3(signature = (params, pressure, n_modes, inertia_relief=false, follower=false, verbose=false, reference="pretensioned"))]
#[allow(clippy::too_many_arguments)]
fn fe_analyze<'py>(
    py: Python<'py>,
    params: &Bound<'py, PyDict>,
    pressure: f64,
    n_modes: usize,
    inertia_relief: bool,
    follower: bool,
    verbose: bool,
    reference: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let p = parse_params(params)?;
    let reference = match reference {
        "pretensioned" => ReferenceState::Pretensioned,
        "loaded" => ReferenceState::Loaded,
        other => {
            return Err(PyValueError::new_err(format!("invalid reference: expected \"pretensioned\" or \"loaded\", got {other:?}")))
        }
    };
    let opts = AnalysisOptions { pressure, n_modes, inertia_relief, follower, reference, ..Default::default() };
    let a = py.detach(|| sailcore_fe::analyze(&p, &opts, progress_sink(verbose))).map_err(fe_err)?;
    let u_reference = match reference {
        ReferenceState::Pretensioned => &a.u_pretension,
        ReferenceState::Loaded => &a.u,
    };
    let data = sailcore_fe::export::body_data(&a.model, u_reference, &a.u, &a.modes);
    let n = data.nodes.len();
    let k = data.omega.len();
    let d = PyDict::new(py);
    d.set_item("nodes", array(py, data.nodes.iter().flatten().copied().collect(), &[n, 3])?)?;
    d.set_item("mass", array(py, data.mass, &[n])?)?;
    d.set_item("modes", array(py, data.modes, &[n, 3, k])?)?;
    d.set_item("omega", array(py, data.omega, &[k])?)?;
    d.set_item("rotations", array(py, data.rotations.unwrap_or_default(), &[n, 3, k])?)?;
    d.set_item("area", array(py, data.area.unwrap_or_default(), &[n])?)?;
    d.set_item("normals", array(py, data.normals.unwrap_or_default().iter().flatten().copied().collect(), &[n, 3])?)?;
    let probes = PyDict::new(py);
    for (name, i) in &data.probes {
        probes.set_item(name, *i)?;
    }
    d.set_item("probes", probes)?;
    let parents: Vec<i64> = data.parents.unwrap_or_default().iter().map(|p| p.map_or(-1, |v| v as i64)).collect();
    d.set_item("parents", PyArray1::from_vec(py, parents))?;
    let reference: Vec<f64> = a.model.nodes.iter().flatten().copied().collect();
    d.set_item("reference_nodes", array(py, reference, &[n, 3])?)?;
    d.set_item("max_deflection", a.max_deflection)?;
    d.set_item("max_boom_rotation", a.max_boom_rotation)?;
    d.set_item("acceleration", a.acceleration)?;
    d.set_item("pretension", report_dict(py, &a.pretension)?)?;
    d.set_item("loading", report_dict(py, &a.loading)?)?;
    d.set_item("stress_pretension", stress_dict(py, &a.stress_pretension)?)?;
    d.set_item("stress_loaded", stress_dict(py, &a.stress_loaded)?)?;
    let mp = PyDict::new(py);
    mp.set_item("total_mass", a.mass_properties.total_mass)?;
    mp.set_item("center_of_mass", array(py, a.mass_properties.center_of_mass.to_vec(), &[3])?)?;
    mp.set_item("inertia", array(py, a.mass_properties.inertia.iter().flatten().copied().collect(), &[3, 3])?)?;
    d.set_item("mass_properties", mp)?;
    let t = PyDict::new(py);
    t.set_item("build", a.timings.build)?;
    t.set_item("pretension", a.timings.pretension)?;
    t.set_item("pressure", a.timings.pressure)?;
    t.set_item("modes", a.timings.modes)?;
    t.set_item("export", a.timings.export)?;
    d.set_item("timings", t)?;
    d.set_item("parameters", params_dict(py, &p)?)?;
    Ok(d)
}

/// The Table 3 procedure; returns a dict with `loads` (L,), `frequencies_hz` (L, n),
/// `max_deflection` (L,), `residual_norm` (L,).
#[pyfunction]
#[pyo3(signature = (params, loads, pressure, n_modes, inertia_relief=true, verbose=false))]
fn fe_frequency_table<'py>(
    py: Python<'py>,
    params: &Bound<'py, PyDict>,
    loads: Vec<f64>,
    pressure: f64,
    n_modes: usize,
    inertia_relief: bool,
    verbose: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let p = parse_params(params)?;
    let rows = py
        .detach(|| sailcore_fe::frequency_table(&p, &loads, pressure, n_modes, inertia_relief, progress_sink(verbose)))
        .map_err(fe_err)?;
    let l = rows.len();
    let d = PyDict::new(py);
    d.set_item("loads", array(py, rows.iter().map(|r| r.load).collect(), &[l])?)?;
    d.set_item("frequencies_hz", array(py, rows.iter().flat_map(|r| r.frequencies_hz.clone()).collect(), &[l, n_modes])?)?;
    d.set_item("max_deflection", array(py, rows.iter().map(|r| r.max_deflection).collect(), &[l])?)?;
    d.set_item("residual_norm", array(py, rows.iter().map(|r| r.residual_norm).collect(), &[l])?)?;
    Ok(d)
}

/// Add the FE functions to `sailcore._core`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(fe_default_parameters, m)?)?;
    m.add_function(wrap_pyfunction!(fe_analyze, m)?)?;
    m.add_function(wrap_pyfunction!(fe_frequency_table, m)?)?;
    Ok(())
}
