//! numpy ⇄ Rust conversions with shape checks that name the argument.

use nalgebra::Vector3;
use numpy::{PyArray1, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyAnyMethods;

use crate::errors::invalid;

fn describe(obj: &Bound<'_, PyAny>) -> String {
    let repr = obj.repr().map(|r| r.to_string()).unwrap_or_else(|_| "?".into());
    if repr.chars().count() > 80 {
        format!("{}…", repr.chars().take(80).collect::<String>())
    } else {
        repr
    }
}

/// Read any array-like of real numbers (float64 arrays in place, anything else through
/// `numpy.asarray`) after checking its shape against `expected` (`None`: any length on that
/// axis); returns the values in C order and the actual shape.  Complex, boolean, string and
/// object arrays are refused, naming `field`.
pub fn read_array(field: &str, obj: &Bound<'_, PyAny>, expected: &[Option<usize>]) -> PyResult<(Vec<f64>, Vec<usize>)> {
    let shape_text = || expected.iter().map(|e| e.map_or("*".to_string(), |v| v.to_string())).collect::<Vec<_>>().join(", ");
    let check = |shape: &[usize]| -> PyResult<()> {
        let ok = shape.len() == expected.len() && shape.iter().zip(expected).all(|(s, e)| e.is_none_or(|e| e == *s));
        if ok {
            Ok(())
        } else {
            Err(invalid(field, &format!("shape ({})", shape_text()), format!("shape {shape:?}")))
        }
    };
    if let Ok(arr) = obj.cast::<PyArrayDyn<f64>>() {
        let ro = arr.readonly();
        check(ro.shape())?;
        return Ok((ro.as_array().iter().copied().collect(), ro.shape().to_vec()));
    }
    let py = obj.py();
    let np = py.import("numpy")?;
    let arr = np
        .call_method1("asarray", (obj,))
        .map_err(|_| invalid(field, &format!("an array of real numbers of shape ({})", shape_text()), describe(obj)))?;
    let kind: String = arr.getattr("dtype")?.getattr("kind")?.extract()?;
    if !matches!(kind.as_str(), "i" | "u" | "f") {
        return Err(invalid(field, &format!("an array of real numbers of shape ({})", shape_text()), describe(obj)));
    }
    let arr = np.call_method1("ascontiguousarray", (arr, "float64"))?;
    let arr = arr.cast_into::<PyArrayDyn<f64>>()?;
    let ro = arr.readonly();
    check(ro.shape())?;
    Ok((ro.as_array().iter().copied().collect(), ro.shape().to_vec()))
}

/// Three finite numbers (float64 arrays are read in place: the control loop's path).
pub fn read_vec3(field: &str, obj: &Bound<'_, PyAny>) -> PyResult<Vector3<f64>> {
    let v = if let Ok(arr) = obj.cast::<PyArray1<f64>>() {
        if arr.len() != 3 {
            return Err(invalid(field, "3 values", format!("{} values", arr.len())));
        }
        // SAFETY: three values are copied out at once while this thread holds the GIL and no
        // Python code runs, so nothing can write the array during the read; this skips
        // rust-numpy's borrow tracking, a third of a control step's binding cost
        // (docs/performance.md).  A strided array falls back to the checked path.
        match unsafe { arr.as_slice() } {
            Ok(a) => Vector3::new(a[0], a[1], a[2]),
            Err(_) => {
                let ro = arr.readonly();
                let a = ro.as_array();
                Vector3::new(a[0], a[1], a[2])
            }
        }
    } else if let Ok(a) = obj.extract::<[f64; 3]>() {
        Vector3::from(a)
    } else {
        let (v, _) = read_array(field, obj, &[Some(3)])?;
        Vector3::new(v[0], v[1], v[2])
    };
    if v.iter().any(|x| !x.is_finite()) {
        return Err(invalid(field, "3 finite numbers", format!("{:?}", v.as_slice())));
    }
    Ok(v)
}

/// A C-order float64 array of `shape` from a flat vector.
pub fn array<'py>(py: Python<'py>, data: Vec<f64>, shape: &[usize]) -> PyResult<Bound<'py, PyAny>> {
    let a = PyArray1::from_vec(py, data);
    Ok(a.reshape(shape.to_vec())?.into_any())
}

/// A read-only C-order float64 array of `shape` from a flat slice (a copy).
pub fn frozen_array<'py>(py: Python<'py>, data: &[f64], shape: &[usize]) -> PyResult<Bound<'py, PyAny>> {
    let a = array(py, data.to_vec(), shape)?;
    let kwargs = pyo3::types::PyDict::new(py);
    kwargs.set_item("write", false)?;
    a.call_method("setflags", (), Some(&kwargs))?;
    Ok(a)
}

/// A Python int argument that is not a bool (`substeps=True` would otherwise count as 1):
/// `TypeError` for a bool, the `i128` extraction's error for anything else.
#[derive(Clone, Copy, Debug)]
pub struct Whole(pub i128);

impl<'a, 'py> FromPyObject<'a, 'py> for Whole {
    type Error = PyErr;
    fn extract(obj: pyo3::Borrowed<'a, 'py, PyAny>) -> Result<Self, Self::Error> {
        if obj.is_instance_of::<pyo3::types::PyBool>() {
            return Err(pyo3::exceptions::PyTypeError::new_err("expected an integer, got bool"));
        }
        Ok(Whole(obj.extract::<i128>()?))
    }
}

/// A count or index ≥ `min` given as a Python int (floats and bools are refused by the
/// extraction already; negative values would be an `OverflowError` for `usize`):
/// `InputError` naming `field` otherwise.
pub fn count(field: &str, value: Whole, min: i128) -> PyResult<usize> {
    let value = value.0;
    if value >= min {
        // Beyond the machine's range means "no limit" (e.g. max_steps = 2**70).
        Ok(usize::try_from(value).unwrap_or(usize::MAX))
    } else {
        Err(invalid(field, &format!("a whole number >= {min}"), value))
    }
}
