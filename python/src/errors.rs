//! The exceptions of `rust_mpc` and how the Rust errors become them.
//!
//! | Rust error | Python exception |
//! |---|---|
//! | a parameter refused or invalid (`ConfigError`, `ParameterError`) | `ParameterError(ValueError)`, `.parameter` = the field |
//! | a call in the wrong lifecycle state, a solver that cannot be built | `MpcError(RuntimeError)` |
//! | `update()` wrote a fallback command and reports an error | `UpdateError(MpcError)`, `.command` = that command |
//! | a panic caught at the boundary; a later call the poisoned controller refuses (crate docs) | `PanicError(MpcError)` |
//! | a joint trajectory refused (`TrajectoryError`) | `TrajectoryError(ValueError)`, `.code` / `.code_name` = the `FollowJointTrajectory` result, `.field`, `.point`, `.joint` |
//! | a value of the wrong shape or length, a non-finite value | `ValueError` |
//! | an array of the wrong dtype, an argument of the wrong type | `TypeError` |
//! | a file that cannot be read or written (a URDF; `simulate`'s bag or run folder) | `OSError` |

use mpc_controller::{ControllerError, ParameterError as RustParameterError, ReferenceError};
use mpc_traits::ConfigError;
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

create_exception!(
    rust_mpc,
    ParameterError,
    PyValueError,
    "A parameter (or the configuration it is part of) was refused; nothing changed. `.parameter` names the field as written in the parameter table or YAML (e.g. `Q_diag`, `state_lower[2]`, `joints`)."
);
create_exception!(
    rust_mpc,
    TrajectoryError,
    PyValueError,
    "A joint trajectory was refused; what was in force stays. `.code` is the `FollowJointTrajectory` result code (an int: -1 INVALID_GOAL, -2 INVALID_JOINTS, -3 OLD_HEADER_TIMESTAMP), `.code_name` its name, `.field` the argument at fault (`joint_names[i]`, `times`, `positions`, `velocities`, `accelerations`, `start_time`, `goal_time`, or a tolerance such as `path_tolerance[1].velocity`), `.point` the point's index and `.joint` the joint's name where they apply (else None)."
);
create_exception!(
    rust_mpc,
    MpcError,
    PyRuntimeError,
    "A controller call failed: the wrong lifecycle state, or a solver that could not be built."
);
create_exception!(
    rust_mpc,
    UpdateError,
    MpcError,
    "`update()` wrote a fallback (hold) command and reports an error, as ros2_control's return_type::ERROR: a non-finite state value, or `max_consecutive_failures` reached. `.command` holds the command written."
);
create_exception!(
    rust_mpc,
    PanicError,
    MpcError,
    "A panic inside the Rust library was caught; the controller is poisoned and refuses every call but cleanup() and error() (which clear it) until then."
);

/// A `ParameterError` whose `.parameter` is `field`.
pub(crate) fn parameter_error(py: Python<'_>, field: &str, message: String) -> PyErr {
    let err = ParameterError::new_err(message);
    // Setting an attribute on a fresh exception instance cannot fail but for memory.
    let _ = err.value(py).setattr("parameter", field);
    err
}

/// A configuration error as a `ParameterError` naming its field.
pub(crate) fn config_error(py: Python<'_>, e: ConfigError) -> PyErr {
    let text = e.to_string();
    parameter_error(py, &e.field, text)
}

/// A controller error as the exception of its class (see the module table).
pub(crate) fn controller_error(py: Python<'_>, e: ControllerError) -> PyErr {
    match e {
        ControllerError::Config(c) => config_error(py, c),
        ControllerError::Parameter(p) => refused_parameter(py, p),
        ControllerError::Length { .. }
        | ControllerError::NonFinite { .. }
        | ControllerError::CommandOutOfLimits { .. } => PyValueError::new_err(e.to_string()),
        ControllerError::Reference(r) => reference_error(r),
        other => MpcError::new_err(other.to_string()),
    }
}

/// A refused parameter change as a `ParameterError` naming the parameter.
pub(crate) fn refused_parameter(py: Python<'_>, e: RustParameterError) -> PyErr {
    let text = e.to_string();
    match e {
        RustParameterError::Invalid(c) => parameter_error(py, &c.field, text),
        RustParameterError::Unknown(name)
        | RustParameterError::NotDeclared { name, .. }
        | RustParameterError::NeedsReconfigure { name, .. } => parameter_error(py, &name, text),
    }
}

/// A refused reference: `MpcError` when not configured, else `ValueError` (length, value).
pub(crate) fn reference_error(e: ReferenceError) -> PyErr {
    match e {
        ReferenceError::NotConfigured => MpcError::new_err(e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    }
}

/// Registers the exception classes on the module.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("ParameterError", py.get_type::<ParameterError>())?;
    m.add("MpcError", py.get_type::<MpcError>())?;
    m.add("TrajectoryError", py.get_type::<TrajectoryError>())?;
    m.add("UpdateError", py.get_type::<UpdateError>())?;
    m.add("PanicError", py.get_type::<PanicError>())?;
    Ok(())
}
