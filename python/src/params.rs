//! Parameter values between Python and the parameter table: a Python value becomes a
//! [`ParamValue`] by its own type (then the table's coercion, the same as for YAML, decides
//! whether it fits the declared type), and back.
//!
//! | Python | parameter value |
//! |---|---|
//! | `bool` | bool |
//! | `int` (or anything with `__index__`, e.g. `numpy.int64`) | integer |
//! | `float` (or `numpy.float64`) | double |
//! | `str` | string |
//! | list/tuple of ints; an integer numpy array | integer[] |
//! | list/tuple of numbers; a float numpy array of any shape (row-major, so a 2-D `A` can be given as it is) | double[] |
//! | list/tuple of str | string[] |
//! | an empty list | an empty array of the declared type |

use crate::convert::{is_str, scalar_kind, type_name, ScalarKind};
use crate::errors::parameter_error;
use mpc_config::params::ParamValue;
use numpy::prelude::*;
use numpy::PyUntypedArray;
use pyo3::prelude::*;
use pyo3::types::{PyList, PyTuple};
use pyo3::IntoPyObjectExt;

/// The parameter value of a Python value, for the parameter `name` (named in every error).
pub(crate) fn from_python(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<ParamValue> {
    let py = obj.py();
    let refuse = |what: String| parameter_error(py, name, format!("{name}: {what}"));
    if let Some(kind) = scalar_kind(obj) {
        return Ok(match kind {
            ScalarKind::Bool => ParamValue::Bool(obj.extract()?),
            ScalarKind::Int => ParamValue::Integer(
                obj.extract()
                    .map_err(|_| refuse("the integer does not fit in 64 bits".to_string()))?,
            ),
            ScalarKind::Float => ParamValue::Double(obj.extract()?),
        });
    }
    if is_str(obj) {
        return Ok(ParamValue::String(obj.extract()?));
    }
    if let Ok(array) = obj.cast::<PyUntypedArray>() {
        return array_value(name, array);
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let items: Vec<Bound<'_, PyAny>> = obj.try_iter()?.collect::<PyResult<_>>()?;
        return list_value(name, &items);
    }
    // numpy scalars and other numbers.
    if obj.hasattr("__index__")? {
        return Ok(ParamValue::Integer(obj.extract()?));
    }
    if let Ok(v) = obj.extract::<f64>() {
        return Ok(ParamValue::Double(v));
    }
    Err(refuse(format!(
        "expected a bool, a number, a string or a list of them, got {}",
        type_name(obj)
    )))
}

fn array_value(name: &str, array: &Bound<'_, PyUntypedArray>) -> PyResult<ParamValue> {
    let py = array.py();
    // `ravel()` is row-major (C order): a 2-D `A` becomes A_data as the table writes it.
    let flat = array.call_method0("ravel")?.call_method0("tolist")?;
    let kind = array.dtype().kind();
    match kind {
        b'i' | b'u' => Ok(ParamValue::IntegerArray(flat.extract()?)),
        b'f' => Ok(ParamValue::DoubleArray(flat.extract()?)),
        b'U' => Ok(ParamValue::StringArray(flat.extract()?)),
        _ => Err(parameter_error(
            py,
            name,
            format!(
                "{name}: expected a numeric or string array, got dtype {}",
                array.dtype().str()?
            ),
        )),
    }
}

/// A list's value: all strings, all ints, or all numbers (an empty list is an empty integer
/// list, which the table's coercion turns into an empty array of the declared type).
fn list_value(name: &str, items: &[Bound<'_, PyAny>]) -> PyResult<ParamValue> {
    if !items.is_empty() && items.iter().all(is_str) {
        return Ok(ParamValue::StringArray(
            items.iter().map(|i| i.extract()).collect::<PyResult<_>>()?,
        ));
    }
    if items
        .iter()
        .all(|i| scalar_kind(i) == Some(ScalarKind::Int))
    {
        return Ok(ParamValue::IntegerArray(extract_all(items)?));
    }
    match items.iter().position(|i| !is_number(i)) {
        None => Ok(ParamValue::DoubleArray(extract_all(items)?)),
        Some(i) => Err(parameter_error(
            items[i].py(),
            name,
            format!(
                "{name}[{i}]: list elements must all be numbers or all be strings, got {}",
                type_name(&items[i])
            ),
        )),
    }
}

fn extract_all<T: for<'a, 'py> FromPyObject<'a, 'py>>(
    items: &[Bound<'_, PyAny>],
) -> PyResult<Vec<T>> {
    items
        .iter()
        .map(|i| i.extract().map_err(Into::into))
        .collect()
}

/// An int or a float (a numpy scalar included), not a bool and not a string.
fn is_number(obj: &Bound<'_, PyAny>) -> bool {
    match scalar_kind(obj) {
        Some(ScalarKind::Int | ScalarKind::Float) => true,
        Some(ScalarKind::Bool) => false,
        None => !is_str(obj) && obj.extract::<f64>().is_ok(),
    }
}

/// A parameter value as a Python value (arrays as lists, as YAML would read them).
pub(crate) fn to_python<'py>(py: Python<'py>, v: &ParamValue) -> PyResult<Bound<'py, PyAny>> {
    match v {
        ParamValue::Bool(b) => b.into_bound_py_any(py),
        ParamValue::Integer(i) => i.into_bound_py_any(py),
        ParamValue::Double(d) => d.into_bound_py_any(py),
        ParamValue::String(s) => s.into_bound_py_any(py),
        ParamValue::IntegerArray(a) => a.into_bound_py_any(py),
        ParamValue::DoubleArray(a) => a.into_bound_py_any(py),
        ParamValue::StringArray(a) => a.into_bound_py_any(py),
    }
}

/// The controller's parameter table: one dict per parameter, in documentation order, with
/// `name`, `type` (`bool`, `integer`, `double`, `string`, `integer[]`, `double[]`,
/// `string[]`), `default` (its YAML text, None for a required parameter), `live` (changeable
/// while active) and `description`.
#[pyfunction]
pub fn parameter_table(py: Python<'_>) -> PyResult<Vec<Bound<'_, pyo3::types::PyDict>>> {
    use mpc_config::params::{ParamType, Reload, PARAMETERS};
    PARAMETERS
        .iter()
        .map(|d| {
            let entry = pyo3::types::PyDict::new(py);
            let ty = match d.ty {
                ParamType::Bool => "bool",
                ParamType::Integer => "integer",
                ParamType::Double => "double",
                ParamType::String => "string",
                ParamType::IntegerArray => "integer[]",
                ParamType::DoubleArray => "double[]",
                ParamType::StringArray => "string[]",
            };
            entry.set_item("name", d.name)?;
            entry.set_item("type", ty)?;
            entry.set_item("default", d.default)?;
            entry.set_item("live", d.reload == Reload::Live)?;
            entry.set_item("description", d.description)?;
            Ok(entry)
        })
        .collect()
}
