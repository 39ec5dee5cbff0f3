//! States from Python: the blocks of a state named as `Simulator.state`'s keys (the core's
//! `Layout::FIELDS` and `t`), given as keywords (`set_state`) or as a dict (`linearize`'s
//! `state`, `run_batch`'s `initial_states`); one reader for all of them.

use pyo3::prelude::*;
use pyo3::types::PyDict;
use sailcore_core::{Layout, State};

use crate::convert::read_array;
use crate::errors::invalid;

/// Replace the blocks of `st` named in `values` (checked: shape and finite) and its time.
/// `prefix` names the argument the values came in (`""` for keywords): a bad `q` of
/// `initial_states[2]` is reported as `initial_states[2].q`.
pub(crate) fn overwrite(
    st: &mut State,
    layout: Layout,
    prefix: &str,
    t: Option<f64>,
    values: &[(&str, &Bound<'_, PyAny>)],
) -> PyResult<()> {
    for (name, v) in values {
        let field = if prefix.is_empty() {
            (*name).to_string()
        } else {
            format!("{prefix}.{name}")
        };
        let r = layout.range(name).expect("a field of the layout");
        let (vals, _) = read_array(&field, v, &[Some(r.len())])?;
        if let Some(i) = vals.iter().position(|x| !x.is_finite()) {
            return Err(invalid(
                &field,
                "finite values",
                format!("{:e} at index {i}", vals[i]),
            ));
        }
        st.y[r].copy_from_slice(&vals);
    }
    if let Some(t) = t {
        st.t = t;
    }
    Ok(())
}

/// Replace the blocks of `st` given in the dict `d` (keys `t` and the layout's fields, as
/// `Simulator.state`), as [`overwrite`]; `name` is the argument's, for the messages.
pub(crate) fn overwrite_from_dict(
    st: &mut State,
    layout: Layout,
    name: &str,
    d: &Bound<'_, PyDict>,
) -> PyResult<()> {
    let repr = |v: &Bound<'_, PyAny>| v.repr().map(|r| r.to_string()).unwrap_or_default();
    let mut t = None;
    let mut values: Vec<(&str, Bound<'_, PyAny>)> = Vec::new();
    for (k, v) in d.iter() {
        let key: String = k
            .extract()
            .map_err(|_| invalid(name, "a dict with str keys", repr(&k)))?;
        match Layout::FIELDS.iter().find(|f| **f == key) {
            Some(field) => values.push((field, v)),
            None if key == "t" => {
                t = Some(
                    v.extract::<f64>()
                        .map_err(|_| invalid(&format!("{name}.t"), "a time in s", repr(&v)))?,
                )
            }
            None => {
                return Err(invalid(
                    name,
                    &format!("keys among t, {}", Layout::FIELDS.join(", ")),
                    format!("{key:?}"),
                ))
            }
        }
    }
    let values: Vec<(&str, &Bound<'_, PyAny>)> = values.iter().map(|(k, v)| (*k, v)).collect();
    overwrite(st, layout, name, t, &values)
}
