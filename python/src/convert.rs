//! Python values in, Rust values out: vectors and matrices checked for shape and dtype,
//! parameter values typed as the table declares them.
//!
//! Arrays: a numpy array must be `float64` (anything else is a `TypeError` naming the
//! argument and the dtype received: no silent casts of integers, booleans or `float32`) of
//! the expected shape (a `ValueError` with the shape expected and received). A C-contiguous
//! array is read in place; any other layout (a slice with a step, a transpose) is copied
//! once. A list or tuple of numbers is accepted too and converted.

use nalgebra::DMatrix;
use numpy::prelude::*;
use numpy::{dtype, PyArray1, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArray};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyFloat, PyInt, PyList, PyString, PyTuple};

/// The shape `(a, b, …)` as Python prints it.
pub(crate) fn shape_text(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        s => format!(
            "({})",
            s.iter()
                .map(usize::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// The numpy array behind `obj` after checking its dtype is float64; `None` when `obj` is
/// not a numpy array.
fn float64_array<'a, 'py>(
    obj: &'a Bound<'py, PyAny>,
    what: &str,
) -> PyResult<Option<&'a Bound<'py, PyUntypedArray>>> {
    let Ok(array) = obj.cast::<PyUntypedArray>() else {
        return Ok(None);
    };
    let dt = array.dtype();
    if !dt.is_equiv_to(&dtype::<f64>(obj.py())) {
        return Err(PyTypeError::new_err(format!(
            "{what}: expected a float64 array, got dtype {}; convert it with numpy.asarray({what}, dtype=numpy.float64)",
            dt.str()?
        )));
    }
    Ok(Some(array))
}

/// A vector argument: a 1-D float64 array (borrowed when C-contiguous) or a sequence of
/// numbers. `len`, when given, is the length required.
pub(crate) fn vector<'py>(
    obj: &Bound<'py, PyAny>,
    what: &str,
    len: Option<usize>,
) -> PyResult<Vec<f64>> {
    let values = match float64_array(obj, what)? {
        Some(array) => {
            if array.ndim() != 1 {
                return Err(PyValueError::new_err(format!(
                    "{what}: expected a 1-D array{}, got shape {}",
                    len.map(|n| format!(" of shape ({n},)")).unwrap_or_default(),
                    shape_text(array.shape())
                )));
            }
            let a: PyReadonlyArray1<'py, f64> = array.cast::<PyArray1<f64>>()?.readonly();
            match a.as_slice() {
                Ok(s) => s.to_vec(),
                Err(_) => a.as_array().iter().copied().collect(),
            }
        }
        None => sequence(obj, what)?,
    };
    if let Some(n) = len {
        if values.len() != n {
            return Err(PyValueError::new_err(format!(
                "{what}: expected shape ({n},), got ({},)",
                values.len()
            )));
        }
    }
    Ok(values)
}

/// A list or tuple of numbers (ints or floats) as floats.
fn sequence(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<f64>> {
    if !(obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>()) {
        return Err(PyTypeError::new_err(format!(
            "{what}: expected a float64 numpy array or a list of numbers, got {}",
            type_name(obj)
        )));
    }
    obj.try_iter()?
        .enumerate()
        .map(|(i, item)| {
            let item = item?;
            if item.is_instance_of::<PyBool>() {
                return Err(PyTypeError::new_err(format!(
                    "{what}[{i}]: expected a number, got a bool"
                )));
            }
            item.extract::<f64>().map_err(|_| {
                PyTypeError::new_err(format!(
                    "{what}[{i}]: expected a number, got {}",
                    type_name(&item)
                ))
            })
        })
        .collect()
}

/// Copies a vector argument of exactly `out.len()` values into `out` without allocating
/// when it is a float64 array (read in place when C-contiguous, element by element
/// otherwise): what `update()` needs before it releases the GIL, since another Python
/// thread could change the array while Rust reads it. A list is converted (allocates).
pub(crate) fn copy_vector_into(
    obj: &Bound<'_, PyAny>,
    what: &str,
    out: &mut [f64],
) -> PyResult<()> {
    let len = out.len();
    if let Some(array) = float64_array(obj, what)? {
        if array.ndim() == 1 && array.shape()[0] == len {
            let a = array.cast::<PyArray1<f64>>()?.readonly();
            match a.as_slice() {
                Ok(s) => out.copy_from_slice(s),
                Err(_) => out
                    .iter_mut()
                    .zip(a.as_array().iter())
                    .for_each(|(o, v)| *o = *v),
            }
            return Ok(());
        }
    }
    out.copy_from_slice(&vector(obj, what, Some(len))?);
    Ok(())
}

/// A matrix argument: a 2-D float64 array (or a list of rows) of `rows × cols`, either given
/// as `None` for "any"; every value finite.
pub(crate) fn matrix(
    obj: &Bound<'_, PyAny>,
    what: &str,
    rows: Option<usize>,
    cols: Option<usize>,
) -> PyResult<DMatrix<f64>> {
    let m = matrix_values(obj, what, rows, cols)?;
    if let Some(i) = m.iter().position(|x| !x.is_finite()) {
        let (r, c) = (i % m.nrows(), i / m.nrows());
        return Err(PyValueError::new_err(format!(
            "{what}[{r}, {c}] is not finite ({})",
            m[(r, c)]
        )));
    }
    Ok(m)
}

/// As [`matrix`], non-finite values passed through (for a caller whose own validation names
/// them better, e.g. a trajectory's point and joint).
pub(crate) fn matrix_values(
    obj: &Bound<'_, PyAny>,
    what: &str,
    rows: Option<usize>,
    cols: Option<usize>,
) -> PyResult<DMatrix<f64>> {
    let expected = || {
        let d = |n: Option<usize>| n.map_or("n".to_string(), |n| n.to_string());
        format!("({}, {})", d(rows), d(cols))
    };
    let m = match float64_array(obj, what)? {
        Some(array) if array.ndim() != 2 => {
            return Err(PyValueError::new_err(format!(
                "{what}: expected a 2-D array of shape {}, got shape {}",
                expected(),
                shape_text(array.shape())
            )));
        }
        Some(array) => {
            let a: PyReadonlyArray2<'_, f64> = array.cast::<numpy::PyArray2<f64>>()?.readonly();
            let v = a.as_array();
            DMatrix::from_fn(v.nrows(), v.ncols(), |r, c| v[(r, c)])
        }
        None => matrix_from_rows(obj, what)?,
    };
    let fits = rows.is_none_or(|r| r == m.nrows()) && cols.is_none_or(|c| c == m.ncols());
    if !fits {
        return Err(PyValueError::new_err(format!(
            "{what}: expected shape {}, got ({}, {})",
            expected(),
            m.nrows(),
            m.ncols()
        )));
    }
    Ok(m)
}

/// A list of rows, each a vector argument, all of one length.
fn matrix_from_rows(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<DMatrix<f64>> {
    let rows: Vec<Bound<'_, PyAny>> = obj
        .try_iter()
        .map_err(|_| {
            PyTypeError::new_err(format!(
                "{what}: expected a 2-D float64 numpy array, got {}",
                type_name(obj)
            ))
        })?
        .collect::<PyResult<_>>()?;
    let data: Vec<Vec<f64>> = rows
        .iter()
        .enumerate()
        .map(|(i, r)| vector(r, &format!("{what}[{i}]"), None))
        .collect::<PyResult<_>>()?;
    let ncols = data.first().map_or(0, Vec::len);
    if data.iter().any(|r| r.len() != ncols) {
        return Err(PyValueError::new_err(format!(
            "{what}: the rows have different lengths"
        )));
    }
    Ok(DMatrix::from_fn(data.len(), ncols, |r, c| data[r][c]))
}

/// A 2-D numpy array (row-major) of a nalgebra matrix.
pub(crate) fn matrix_out<'py>(
    py: Python<'py>,
    m: &DMatrix<f64>,
) -> Bound<'py, numpy::PyArray2<f64>> {
    let a = numpy::ndarray::Array2::from_shape_fn((m.nrows(), m.ncols()), |(r, c)| m[(r, c)]);
    a.into_pyarray(py)
}

/// A 2-D numpy array from `rows × cols` row-major values.
pub(crate) fn rows_out<'py>(
    py: Python<'py>,
    values: &[f64],
    rows: usize,
    cols: usize,
) -> Bound<'py, numpy::PyArray2<f64>> {
    let a = numpy::ndarray::Array2::from_shape_fn((rows, cols), |(r, c)| values[r * cols + c]);
    a.into_pyarray(py)
}

/// A 1-D numpy array.
pub(crate) fn vector_out<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, v)
}

/// The Python type's name, for messages.
pub(crate) fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "an object".to_string())
}

/// Whether `obj` is a Python string (so that a parameter's value can say it is one).
pub(crate) fn is_str(obj: &Bound<'_, PyAny>) -> bool {
    obj.is_instance_of::<PyString>()
}

/// Whether `obj` is a Python bool / int / float, in that order of checks (a bool is an int).
pub(crate) fn scalar_kind(obj: &Bound<'_, PyAny>) -> Option<ScalarKind> {
    if obj.is_instance_of::<PyBool>() {
        Some(ScalarKind::Bool)
    } else if obj.is_instance_of::<PyInt>() {
        Some(ScalarKind::Int)
    } else if obj.is_instance_of::<PyFloat>() {
        Some(ScalarKind::Float)
    } else {
        None
    }
}

/// A Python scalar's kind.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) enum ScalarKind {
    Bool,
    Int,
    Float,
}
