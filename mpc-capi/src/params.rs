//! Parameters for ROS parameter callbacks: list and describe the table, get values, set them
//! through the controller's validated setter (any parameter while unconfigured; `Q_diag`,
//! `R_diag`, `S_diag` and the estimator's `estimator_*_noise` covariances live while
//! configured, applied at the next cycle; anything else refused with the transitions it
//! needs).
//!
//! The calls go through an [`MpcParameters`] handle, which may live on the executor thread that
//! runs the parameter callbacks while the controller runs on the real-time thread. The getters,
//! the setters and `mpc_param_describe` take the parameter lock (never taken by `mpc_update`;
//! a configure or a retune holds it) and may allocate: none is for the real-time thread. Only
//! the setters take a message buffer.

use crate::handle::{c_str, copy_out_str, guarded, report, MpcHandle};
use crate::status::{Failure, MpcStatus};
use mpc_config::params::{descriptor, ParamType, ParamValue, Reload, PARAMETERS};
use mpc_controller::{ParameterHandle, ParameterInfo};
use std::ffi::c_char;

/// A parameter client (opaque, `Send + Sync`): free it with `mpc_parameters_free` before
/// `mpc_destroy`.
pub struct MpcParameters {
    handle: ParameterHandle,
}

/// A parameter's type, as ROS 2's `rcl_interfaces/ParameterType`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MpcParamType {
    /// bool (ROS type 1).
    Bool = 1,
    /// int64 (2).
    Integer = 2,
    /// double (3).
    Double = 3,
    /// string (4).
    String = 4,
    /// int64[] (7).
    IntegerArray = 7,
    /// double[] (8).
    DoubleArray = 8,
    /// string[] (9).
    StringArray = 9,
}

impl From<ParamType> for MpcParamType {
    fn from(t: ParamType) -> Self {
        match t {
            ParamType::Bool => Self::Bool,
            ParamType::Integer => Self::Integer,
            ParamType::Double => Self::Double,
            ParamType::String => Self::String,
            ParamType::IntegerArray => Self::IntegerArray,
            ParamType::DoubleArray => Self::DoubleArray,
            ParamType::StringArray => Self::StringArray,
        }
    }
}

/// What `mpc_param_describe` reports besides the name and description.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct MpcParamDescription {
    /// The type.
    pub ty: MpcParamType,
    /// Changeable while active (a live weight or noise covariance); otherwise it needs
    /// reconfigure.
    pub live: bool,
    /// A set would be refused in the current state (ROS 2's `read_only` hint).
    pub read_only_now: bool,
    /// The parameter has a value (a required one without a default may not).
    pub has_value: bool,
}

/// Makes a parameter client for the controller (null on a null handle). Allocates the client
/// (`O(1)`).
///
/// # Safety
/// `handle` null or live.
#[no_mangle]
pub unsafe extern "C" fn mpc_parameters_new(handle: *const MpcHandle) -> *mut MpcParameters {
    // SAFETY: by contract.
    match unsafe { handle.as_ref() } {
        Some(h) => Box::into_raw(Box::new(MpcParameters {
            handle: h.controller.parameter_handle(),
        })),
        None => std::ptr::null_mut(),
    }
}

/// Frees a parameter client (null is ignored).
///
/// # Safety
/// `params` null or from `mpc_parameters_new`, not used again.
#[no_mangle]
pub unsafe extern "C" fn mpc_parameters_free(params: *mut MpcParameters) {
    if !params.is_null() {
        // SAFETY: from Box::into_raw, not used again by contract.
        drop(unsafe { Box::from_raw(params) });
    }
}

/// Number of declared parameters (the table in docs/configuration.md). `O(1)`, no lock.
#[no_mangle]
pub extern "C" fn mpc_param_count() -> usize {
    PARAMETERS.len()
}

/// Describes parameter `index` (0 ≤ index < `mpc_param_count()`): its name and description
/// into the caller's buffers (either may be null to skip it), the rest into `out` (null:
/// skipped). `MPC_STATUS_INVALID_ARGUMENT` for a null `params`, `MPC_STATUS_NOT_FOUND` for an
/// index past the table, `MPC_STATUS_BUFFER_TOO_SMALL` when the name or description does not
/// fit whole (`out` and the name may be written by then). Lists the table under the lock:
/// `O(parameters)`.
///
/// # Safety
/// `params` live; `out` valid for one write; buffers null or of the given sizes.
#[no_mangle]
pub unsafe extern "C" fn mpc_param_describe(
    params: *const MpcParameters,
    index: usize,
    out: *mut MpcParamDescription,
    name: *mut c_char,
    name_len: usize,
    description: *mut c_char,
    description_len: usize,
) -> MpcStatus {
    call(params, std::ptr::null_mut(), 0, |p| {
        let d = PARAMETERS.get(index).ok_or(Failure::fixed(
            MpcStatus::NotFound,
            "no such parameter index",
        ))?;
        let info = p
            .handle
            .list()
            .into_iter()
            .find(|i| i.descriptor.name == d.name);
        let (value, read_only_now) =
            info.map_or((None, false), |i: ParameterInfo| (i.value, i.read_only_now));
        // SAFETY: by contract.
        unsafe {
            if let Some(out) = out.as_mut() {
                *out = MpcParamDescription {
                    ty: d.ty.into(),
                    live: d.reload == Reload::Live,
                    read_only_now,
                    has_value: value.is_some(),
                };
            }
            if !name.is_null() {
                copy_out_str(d.name, name, name_len, std::ptr::null_mut())?;
            }
            if !description.is_null() {
                copy_out_str(
                    d.description,
                    description,
                    description_len,
                    std::ptr::null_mut(),
                )?;
            }
        }
        Ok(())
    })
}

/// Runs `f` on the client behind `params`, catching panics.
fn call(
    params: *const MpcParameters,
    err: *mut c_char,
    err_len: usize,
    f: impl FnOnce(&MpcParameters) -> Result<(), Failure>,
) -> MpcStatus {
    let done = guarded(|| {
        // SAFETY: the exported functions' callers guarantee `params` null or live.
        let p = unsafe { params.as_ref() }
            .ok_or(Failure::fixed(MpcStatus::InvalidArgument, "params is null"))?;
        f(p)
    });
    match done {
        Ok(()) => MpcStatus::Ok,
        Err(e) => report(err, err_len, e),
    }
}

/// The current value of `name`, or why there is none.
fn value(p: &MpcParameters, name: &str) -> Result<ParamValue, Failure> {
    if descriptor(name).is_none() {
        return Err(Failure::text(
            MpcStatus::NotFound,
            format!("parameter `{name}`: unknown parameter"),
        ));
    }
    p.handle.get(name).ok_or_else(|| {
        Failure::text(
            MpcStatus::NotFound,
            format!("parameter `{name}` has no value (a required parameter not set yet)"),
        )
    })
}

fn wrong_type(name: &str, asked: &str, v: &ParamValue) -> Failure {
    Failure::text(
        MpcStatus::InvalidArgument,
        format!(
            "parameter `{name}` is of type {:?}, not {asked}",
            v.param_type()
        ),
    )
}

/// Reads a scalar parameter through `pick` (which says whether the value has the asked type).
fn get_scalar<T>(
    params: *const MpcParameters,
    name: *const c_char,
    out: *mut T,
    asked: &'static str,
    pick: impl FnOnce(&ParamValue) -> Option<T>,
) -> MpcStatus {
    call(params, std::ptr::null_mut(), 0, |p| {
        // SAFETY: the exported getters' callers guarantee `name`.
        let name = unsafe { c_str(name, "name") }?;
        let v = value(p, name)?;
        let x = pick(&v).ok_or_else(|| wrong_type(name, asked, &v))?;
        // SAFETY: the exported getters' callers guarantee `out` null or writable.
        let out = unsafe { out.as_mut() }
            .ok_or(Failure::fixed(MpcStatus::InvalidArgument, "out is null"))?;
        *out = x;
        Ok(())
    })
}

/// A bool parameter's value into `out`. `MPC_STATUS_INVALID_ARGUMENT` for a null `params`,
/// `name` or `out`, a name that is not UTF-8 or a parameter of another type;
/// `MPC_STATUS_NOT_FOUND` for an unknown name or a parameter without a value. The other
/// scalar getters refuse alike.
///
/// # Safety
/// `params` live; `name` NUL-terminated; `out` one writable value.
#[no_mangle]
pub unsafe extern "C" fn mpc_param_get_bool(
    params: *const MpcParameters,
    name: *const c_char,
    out: *mut bool,
) -> MpcStatus {
    get_scalar(params, name, out, "bool", |v| match v {
        ParamValue::Bool(b) => Some(*b),
        _ => None,
    })
}

/// An integer parameter's value into `out`.
///
/// # Safety
/// `params` live; `name` NUL-terminated; `out` one writable value.
#[no_mangle]
pub unsafe extern "C" fn mpc_param_get_integer(
    params: *const MpcParameters,
    name: *const c_char,
    out: *mut i64,
) -> MpcStatus {
    get_scalar(params, name, out, "integer", |v| match v {
        ParamValue::Integer(i) => Some(*i),
        _ => None,
    })
}

/// A double parameter's value into `out`.
///
/// # Safety
/// `params` live; `name` NUL-terminated; `out` one writable value.
#[no_mangle]
pub unsafe extern "C" fn mpc_param_get_double(
    params: *const MpcParameters,
    name: *const c_char,
    out: *mut f64,
) -> MpcStatus {
    get_scalar(params, name, out, "double", |v| match v {
        ParamValue::Double(d) => Some(*d),
        _ => None,
    })
}

/// Reads an array parameter through `pick` into the caller's array.
fn get_array<T: Copy>(
    params: *const MpcParameters,
    name: *const c_char,
    out: *mut T,
    capacity: usize,
    len: *mut usize,
    asked: &'static str,
    pick: impl FnOnce(&ParamValue) -> Option<&[T]>,
) -> MpcStatus {
    call(params, std::ptr::null_mut(), 0, |p| {
        // SAFETY: the exported getters' callers guarantee `name`.
        let name = unsafe { c_str(name, "name") }?;
        let v = value(p, name)?;
        let items = pick(&v).ok_or_else(|| wrong_type(name, asked, &v))?;
        // SAFETY: the exported getters' callers guarantee `out`, `capacity`, `len`.
        unsafe { copy_out_slice(items, out, capacity, len) }
    })
}

/// A double-array parameter's values into `out` (`capacity` values); `len` (not null)
/// receives the array's length, and `BufferTooSmall` means it exceeds `capacity` (call with
/// capacity 0 to ask for the length). Refuses as `mpc_param_get_bool` otherwise; an integer
/// array is not read as doubles.
///
/// # Safety
/// `params` live; `name` NUL-terminated; `out` null or `capacity` writable values; `len` null
/// or one writable `size_t`.
#[no_mangle]
pub unsafe extern "C" fn mpc_param_get_double_array(
    params: *const MpcParameters,
    name: *const c_char,
    out: *mut f64,
    capacity: usize,
    len: *mut usize,
) -> MpcStatus {
    get_array(params, name, out, capacity, len, "double[]", |v| match v {
        ParamValue::DoubleArray(d) => Some(d.as_slice()),
        _ => None,
    })
}

/// An integer-array parameter's values, as `mpc_param_get_double_array`.
///
/// # Safety
/// As `mpc_param_get_double_array`.
#[no_mangle]
pub unsafe extern "C" fn mpc_param_get_integer_array(
    params: *const MpcParameters,
    name: *const c_char,
    out: *mut i64,
    capacity: usize,
    len: *mut usize,
) -> MpcStatus {
    get_array(params, name, out, capacity, len, "integer[]", |v| match v {
        ParamValue::IntegerArray(d) => Some(d.as_slice()),
        _ => None,
    })
}

/// Copies `v` to `out` after writing its length to `len`.
///
/// # Safety
/// `out` null or `capacity` writable values; `len` null or one writable `size_t`.
unsafe fn copy_out_slice<T: Copy>(
    v: &[T],
    out: *mut T,
    capacity: usize,
    len: *mut usize,
) -> Result<(), Failure> {
    // SAFETY: by contract.
    unsafe {
        if let Some(len) = len.as_mut() {
            *len = v.len();
        }
        if v.len() > capacity || (out.is_null() && !v.is_empty()) {
            return Err(Failure::text(
                MpcStatus::BufferTooSmall,
                format!("needs {} values", v.len()),
            ));
        }
        if !v.is_empty() {
            std::slice::from_raw_parts_mut(out, v.len()).copy_from_slice(v);
        }
    }
    Ok(())
}

/// A string parameter's value, NUL-terminated into `buf`; `needed` (may be null) receives the
/// size it needs. For a string-array parameter, `item` picks the element (and `count`, when
/// not null, receives the number of elements); for a string parameter `item` must be 0.
/// Refuses as `mpc_param_get_bool`, and with `MPC_STATUS_NOT_FOUND` an `item` past the last
/// element (`count` is written first), `MPC_STATUS_BUFFER_TOO_SMALL` a string that does not
/// fit with its NUL.
///
/// # Safety
/// `params` live; `name` NUL-terminated; `buf` null or `len` bytes; `needed`, `count` null or
/// one writable `size_t`.
#[no_mangle]
pub unsafe extern "C" fn mpc_param_get_string(
    params: *const MpcParameters,
    name: *const c_char,
    item: usize,
    buf: *mut c_char,
    len: usize,
    needed: *mut usize,
    count: *mut usize,
) -> MpcStatus {
    call(params, std::ptr::null_mut(), 0, |p| {
        // SAFETY: by contract.
        let name = unsafe { c_str(name, "name") }?;
        let items = match value(p, name)? {
            ParamValue::String(s) => vec![s],
            ParamValue::StringArray(v) => v,
            v => return Err(wrong_type(name, "string or string[]", &v)),
        };
        // SAFETY: by contract.
        unsafe {
            if let Some(count) = count.as_mut() {
                *count = items.len();
            }
        }
        let Some(s) = items.get(item) else {
            return Err(Failure::fixed(MpcStatus::NotFound, "no such item"));
        };
        // SAFETY: by contract.
        unsafe { copy_out_str(s, buf, len, needed) }
    })
}

/// Sets `name` to `value` through the validated setter; on error nothing changed and `err`
/// names the parameter and the reason.
fn set(
    params: *const MpcParameters,
    name: *const c_char,
    err: *mut c_char,
    err_len: usize,
    value: impl FnOnce() -> Result<ParamValue, Failure>,
) -> MpcStatus {
    call(params, err, err_len, |p| {
        // SAFETY: the exported functions' callers guarantee `name`.
        let name = unsafe { c_str(name, "name") }?;
        Ok(p.handle.try_set(name, value()?)?)
    })
}

/// Sets a bool parameter through the validated setter; on error nothing changed and `err`
/// names the parameter and the reason: `MPC_STATUS_INVALID_ARGUMENT` for a null `params` or
/// `name` or a name that is not UTF-8, `MPC_STATUS_NOT_FOUND` for an unknown name,
/// `MPC_STATUS_REFUSED` for a value the parameter cannot take or a parameter that cannot
/// change in this state (the message says which transitions it needs),
/// `MPC_STATUS_WRONG_STATE` after shutdown. The other setters refuse alike. Not real-time: a
/// live retune runs the solver's tuner (Hessian, DARE) or the Kalman design on this thread.
///
/// # Safety
/// `params` live; `name` NUL-terminated; `err` null or `err_len` bytes.
#[no_mangle]
pub unsafe extern "C" fn mpc_param_set_bool(
    params: *const MpcParameters,
    name: *const c_char,
    value: bool,
    err: *mut c_char,
    err_len: usize,
) -> MpcStatus {
    set(params, name, err, err_len, || Ok(ParamValue::Bool(value)))
}

/// Sets an integer parameter through the validated setter.
///
/// # Safety
/// `params` live; `name` NUL-terminated; `err` null or `err_len` bytes.
#[no_mangle]
pub unsafe extern "C" fn mpc_param_set_integer(
    params: *const MpcParameters,
    name: *const c_char,
    value: i64,
    err: *mut c_char,
    err_len: usize,
) -> MpcStatus {
    set(params, name, err, err_len, || {
        Ok(ParamValue::Integer(value))
    })
}

/// Sets a double parameter through the validated setter.
///
/// # Safety
/// `params` live; `name` NUL-terminated; `err` null or `err_len` bytes.
#[no_mangle]
pub unsafe extern "C" fn mpc_param_set_double(
    params: *const MpcParameters,
    name: *const c_char,
    value: f64,
    err: *mut c_char,
    err_len: usize,
) -> MpcStatus {
    set(params, name, err, err_len, || Ok(ParamValue::Double(value)))
}

/// A caller's array as a parameter value.
///
/// # Safety
/// `values` null (with `len` 0) or `len` readable values.
unsafe fn array_value<T: Copy>(
    values: *const T,
    len: usize,
    wrap: fn(Vec<T>) -> ParamValue,
) -> Result<ParamValue, Failure> {
    if len == 0 {
        return Ok(wrap(Vec::new()));
    }
    if values.is_null() {
        return Err(Failure::fixed(MpcStatus::InvalidArgument, "values is null"));
    }
    // SAFETY: by contract.
    Ok(wrap(
        unsafe { std::slice::from_raw_parts(values, len) }.to_vec(),
    ))
}

/// Sets a double-array parameter (e.g. a live `Q_diag` retune: validated, the Hessian rebuilt
/// on this thread, applied at the next cycle). Refuses as `mpc_param_set_bool`, and a null
/// `values` with `len > 0` (`MPC_STATUS_INVALID_ARGUMENT`).
///
/// # Safety
/// `params` live; `name` NUL-terminated; `values` null (with `len` 0) or `len` values; `err`
/// null or `err_len` bytes.
#[no_mangle]
pub unsafe extern "C" fn mpc_param_set_double_array(
    params: *const MpcParameters,
    name: *const c_char,
    values: *const f64,
    len: usize,
    err: *mut c_char,
    err_len: usize,
) -> MpcStatus {
    // SAFETY: forwarded contract.
    set(params, name, err, err_len, || unsafe {
        array_value(values, len, ParamValue::DoubleArray)
    })
}

/// Sets an integer-array parameter.
///
/// # Safety
/// As `mpc_param_set_double_array`.
#[no_mangle]
pub unsafe extern "C" fn mpc_param_set_integer_array(
    params: *const MpcParameters,
    name: *const c_char,
    values: *const i64,
    len: usize,
    err: *mut c_char,
    err_len: usize,
) -> MpcStatus {
    // SAFETY: forwarded contract.
    set(params, name, err, err_len, || unsafe {
        array_value(values, len, ParamValue::IntegerArray)
    })
}

/// Sets a string parameter (`count` = 1 with `values[0]`, and `array` false) or a string-array
/// parameter (`array` true, `count` strings). Refuses as `mpc_param_set_bool`, and with
/// `MPC_STATUS_INVALID_ARGUMENT` a null `values` with `count > 0`, a null or non-UTF-8 string,
/// a `count` other than 1 without `array`.
///
/// # Safety
/// `params` live; `name` NUL-terminated; `values` null (with `count` 0) or `count`
/// NUL-terminated strings; `err` null or `err_len` bytes.
#[no_mangle]
pub unsafe extern "C" fn mpc_param_set_string(
    params: *const MpcParameters,
    name: *const c_char,
    values: *const *const c_char,
    count: usize,
    array: bool,
    err: *mut c_char,
    err_len: usize,
) -> MpcStatus {
    set(params, name, err, err_len, || {
        if count > 0 && values.is_null() {
            return Err(Failure::fixed(MpcStatus::InvalidArgument, "values is null"));
        }
        let mut items = Vec::with_capacity(count);
        for i in 0..count {
            // SAFETY: `count` readable pointers, each a NUL-terminated string, by contract.
            items.push(unsafe { c_str(*values.add(i), "values[i]") }?.to_string());
        }
        if array {
            return Ok(ParamValue::StringArray(items));
        }
        match <[String; 1]>::try_from(items) {
            Ok([s]) => Ok(ParamValue::String(s)),
            Err(_) => Err(Failure::fixed(
                MpcStatus::InvalidArgument,
                "a string parameter takes exactly one value (count = 1)",
            )),
        }
    })
}
