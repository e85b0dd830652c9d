//! Error types. Solver *outcomes* (infeasible, max iterations, …) are not errors: they are
//! reported as a typed [`SolverStatus`](crate::solver::SolverStatus). Errors are for misuse and
//! bad input: a wrong dimension, an invalid setting, a malformed configuration.

use thiserror::Error;

/// A configuration problem, naming the parameter and what was expected.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("parameter `{field}`: {message}")]
pub struct ConfigError {
    /// The parameter name as written in the YAML (e.g. `Q_diag`, `state_lower[2]`).
    pub field: String,
    /// What is wrong and what shape is expected.
    pub message: String,
}

impl ConfigError {
    /// Creates an error for `field`.
    pub fn new(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            message: message.into(),
        }
    }
}

/// A model whose matrices are inconsistent or non-finite.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ModelError {
    /// A matrix has the wrong shape.
    #[error("{name} must be {expected_rows}x{expected_cols}, got {rows}x{cols}")]
    Shape {
        /// Matrix name (`A`, `B`, `c`).
        name: &'static str,
        /// Expected rows.
        expected_rows: usize,
        /// Expected columns.
        expected_cols: usize,
        /// Actual rows.
        rows: usize,
        /// Actual columns.
        cols: usize,
    },
    /// A matrix contains NaN or infinity.
    #[error("{name} contains a non-finite value at ({row}, {col})")]
    NonFinite {
        /// Matrix name.
        name: &'static str,
        /// Row of the first bad entry.
        row: usize,
        /// Column of the first bad entry.
        col: usize,
    },
    /// A model with no states or no inputs.
    #[error("a model needs at least one state and one input (nx = {nx}, nu = {nu})")]
    Empty {
        /// States.
        nx: usize,
        /// Inputs.
        nu: usize,
    },
    /// A [`Linearizer`](crate::model::Linearizer) could not linearise at the point it was
    /// given (a non-finite state or input, a singular mass matrix, a non-finite result).
    #[error("linearisation failed: {what}")]
    Linearization {
        /// What failed, as a static message (the real-time path does not format strings).
        what: &'static str,
    },
}

/// Misuse of a QP backend: wrong dimensions, invalid settings, a sparsity change.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SolverError {
    /// A vector or matrix has the wrong size.
    #[error("{what}: expected length {expected}, got {got}")]
    Dimension {
        /// What was passed (`q`, `l`, `P values`, …).
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// A setting is out of range.
    #[error("solver setting `{field}`: {message}")]
    InvalidSetting {
        /// Setting name.
        field: &'static str,
        /// What is wrong.
        message: String,
    },
    /// The problem data is invalid (lower > upper, NaN, not convex, pattern changed, …).
    #[error("invalid problem data: {0}")]
    InvalidData(String),
    /// The backend itself failed to set up (e.g. factorisation of a non-convex Hessian).
    #[error("backend `{backend}` setup failed: {message}")]
    Setup {
        /// Backend name.
        backend: &'static str,
        /// Backend message.
        message: String,
    },
    /// A solver was asked for that cannot be set up here (not compiled in, or not a QP
    /// backend where one is needed). The message names the solver and says what to do, e.g.
    /// which cargo feature to enable.
    #[error("{0}")]
    Unavailable(String),
}
