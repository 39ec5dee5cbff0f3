//! numpy ⇄ Vec conversions with shape checks that name the argument.

use numpy::{PyArray1, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// Flatten a float array in C order after checking its shape against `expected`
/// (`None` = any length on that axis); returns the data and the actual shape.
pub fn flat(name: &str, arr: &PyReadonlyArrayDyn<'_, f64>, expected: &[Option<usize>]) -> PyResult<(Vec<f64>, Vec<usize>)> {
    let shape = arr.shape().to_vec();
    let ok = shape.len() == expected.len() && shape.iter().zip(expected).all(|(s, e)| e.is_none_or(|e| e == *s));
    if !ok {
        let exp: Vec<String> = expected.iter().map(|e| e.map_or("*".to_string(), |v| v.to_string())).collect();
        return Err(PyValueError::new_err(format!("invalid {name}: expected shape ({}), got {:?}", exp.join(", "), shape)));
    }
    Ok((arr.as_array().iter().copied().collect(), shape))
}

/// A C-order array of `shape` from a flat vector.
pub fn array<'py>(py: Python<'py>, data: Vec<f64>, shape: &[usize]) -> PyResult<Bound<'py, PyAny>> {
    let a = PyArray1::from_vec(py, data);
    Ok(a.reshape(shape.to_vec())?.into_any())
}
