//! The errors of task outputs and rows: each names the field or argument at fault.

use model_urdf::{DynamicsError, UrdfError};
use thiserror::Error;

/// Bad task definitions, references or arguments.
///
/// The per-cycle paths ([`FrameTask::linearize`](crate::FrameTask::linearize),
/// [`CartesianRows::linearize`](crate::CartesianRows::linearize),
/// [`TaskWorkspace::set_state`](crate::TaskWorkspace::set_state) and `set_positions`) only
/// return the variants whose fields are `'static` or `Copy` ([`Dimension`](Self::Dimension),
/// [`NonFinite`](Self::NonFinite), [`Kinematics`](Self::Kinematics)), so failing allocates
/// nothing either.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TaskError {
    /// A frame name that is not a link of the URDF.
    #[error("`{field}`: {source}")]
    UnknownFrame {
        /// The field that named it.
        field: String,
        /// The lookup's error, with the nearest link names.
        source: UrdfError,
    },
    /// A reference orientation that is not a unit quaternion.
    #[error(
        "`{field}` must be a unit quaternion [w, x, y, z]; its norm is {norm} (normalise it first)"
    )]
    NonUnitQuaternion {
        /// The field.
        field: String,
        /// Its norm.
        norm: f64,
    },
    /// A value that must be finite is not (or a weight is negative).
    #[error("`{field}[{index}]` = {value} is invalid: it must be {expected}")]
    InvalidValue {
        /// The field.
        field: String,
        /// The first bad entry.
        index: usize,
        /// Its value.
        value: f64,
        /// What it must be.
        expected: &'static str,
    },
    /// A half-space whose normal is the zero vector (it bounds nothing).
    #[error("`{field}` is the zero vector: a half-space needs a non-zero normal")]
    ZeroNormal {
        /// The field.
        field: String,
    },
    /// A task with no outputs or rows.
    #[error("`{field}` is empty: give at least one {expected}")]
    Empty {
        /// The field.
        field: String,
        /// What it needs.
        expected: &'static str,
    },
    /// An argument of the wrong size.
    #[error("`{argument}` must be {expected}, got {got}")]
    Dimension {
        /// The argument.
        argument: &'static str,
        /// The size expected (`rows x cols` or a length).
        expected: Size,
        /// The size given.
        got: Size,
    },
    /// A state entry that is not finite.
    #[error("`{argument}[{index}]` is not finite ({value})")]
    NonFinite {
        /// The argument.
        argument: &'static str,
        /// The first bad entry.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// General terms that cannot hold a provider's task terms (setup time).
    #[error("`{field}` must be {expected}")]
    Structure {
        /// The general-terms field.
        field: String,
        /// What it must be.
        expected: String,
    },
    /// A controller parameter a pose task needs or owns
    /// ([`ControllerTask::parameters`](crate::ControllerTask::parameters)).
    #[error("{message}")]
    Parameter {
        /// The parameter.
        name: &'static str,
        /// What is wrong with it and what to do, starting with its name.
        message: String,
    },
    /// The kinematics refused the call.
    #[error("kinematics: {0}")]
    Kinematics(#[from] DynamicsError),
}

/// A length or a matrix shape, for [`TaskError::Dimension`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Size {
    /// A slice length.
    Len(usize),
    /// A matrix shape.
    Shape(usize, usize),
}

impl std::fmt::Display for Size {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Size::Len(n) => write!(f, "of length {n}"),
            Size::Shape(r, c) => write!(f, "{r} x {c}"),
        }
    }
}

/// Checks that every entry of `values` is finite (`non_negative`: and `≥ 0`).
pub(crate) fn check_values(
    field: &str,
    values: &[f64],
    non_negative: bool,
) -> Result<(), TaskError> {
    let bad = |v: f64| !v.is_finite() || (non_negative && v < 0.0);
    match values.iter().position(|&v| bad(v)) {
        Some(index) => Err(TaskError::InvalidValue {
            field: field.to_owned(),
            index,
            value: values[index],
            expected: if non_negative {
                "finite and non-negative"
            } else {
                "finite"
            },
        }),
        None => Ok(()),
    }
}

/// Checks a matrix argument's shape (per-cycle path: allocates nothing).
pub(crate) fn check_shape(
    argument: &'static str,
    m: &nalgebra::DMatrix<f64>,
    rows: usize,
    cols: usize,
) -> Result<(), TaskError> {
    if m.shape() != (rows, cols) {
        return Err(TaskError::Dimension {
            argument,
            expected: Size::Shape(rows, cols),
            got: Size::Shape(m.nrows(), m.ncols()),
        });
    }
    Ok(())
}

/// Checks a slice argument's length (per-cycle path: allocates nothing).
pub(crate) fn check_len(argument: &'static str, s: &[f64], n: usize) -> Result<(), TaskError> {
    if s.len() != n {
        return Err(TaskError::Dimension {
            argument,
            expected: Size::Len(n),
            got: Size::Len(s.len()),
        });
    }
    Ok(())
}
