//! The errors of lifecycle calls ([`ControllerError`]) and of `update()` ([`UpdateError`]).
//!
//! Kept apart from [`lifecycle`](crate::lifecycle) (the states), which the parameter machinery
//! in [`tuning`](crate::tuning) needs: a refused parameter is one of the errors here, so the
//! errors depend on both and neither depends back.

use crate::lifecycle::{AllowedStates, LifecycleState};
use crate::reference::ReferenceError;
use mpc_traits::{ConfigError, SolverError};
use thiserror::Error;

/// A formulation's or the structured solver's build error, kept as the same variant.
impl From<mpc_condense::BuildError> for ControllerError {
    fn from(e: mpc_condense::BuildError) -> Self {
        match e {
            mpc_condense::BuildError::Config(c) => Self::Config(c),
            mpc_condense::BuildError::Solver(s) => Self::Solver(s),
        }
    }
}

/// A lifecycle call that failed. The controller stays in the state it was in (except where
/// the method says otherwise); nothing is half-built.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ControllerError {
    /// The call is not allowed in the current state.
    #[error("`{call}` is not allowed while the controller is {current}; it requires the controller to be {required}")]
    WrongState {
        /// The method called.
        call: &'static str,
        /// The state the controller is in.
        current: LifecycleState,
        /// The states in which the call is allowed.
        required: AllowedStates,
    },
    /// A parameter value or the configuration is invalid (names the parameter).
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// A parameter change was refused.
    #[error(transparent)]
    Parameter(#[from] crate::tuning::ParameterError),
    /// The solver could not be built (a backend not compiled in, a setup failure, sizes that
    /// do not match the configuration).
    #[error("building the MPC solver failed: {0}")]
    Solver(#[from] SolverError),
    /// A slice handed to a lifecycle call has the wrong length.
    #[error("{what}: expected {expected} values, got {got}")]
    Length {
        /// What was passed.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// The command `u₋₁` given to `on_activate` is outside the input limits. It is not
    /// clamped: a command the actuator is not allowed to have means the caller's picture of the
    /// hardware is wrong, and the rate constraint would start from a point the limits exclude.
    #[error("on_activate: current command u[{index}] = {value} is outside the input limits [{lower}, {upper}] (input_lower/input_upper); pass the actual command, or None for 0 if 0 is within the limits")]
    CommandOutOfLimits {
        /// Input index.
        index: usize,
        /// The value given (or 0 when none was given).
        value: f64,
        /// `input_lower[index]`.
        lower: f64,
        /// `input_upper[index]`.
        upper: f64,
    },
    /// A value handed to a lifecycle call is NaN or infinite.
    #[error("{what}[{index}] is not finite ({value})")]
    NonFinite {
        /// What was passed.
        what: &'static str,
        /// Index of the first bad value.
        index: usize,
        /// The value.
        value: f64,
    },
    /// A reference was refused. No method of [`MpcController`](crate::MpcController) returns
    /// it (`on_activate` sets the reference itself); it lets a caller fold a
    /// [`ReferenceError`] into a `ControllerError` (`From`).
    #[error(transparent)]
    Reference(#[from] ReferenceError),
}

/// Why `update()` could not run a normal cycle. Allocation-free (all fields are `Copy`), so it
/// can be created on the real-time thread.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
pub enum UpdateError {
    /// `update()` outside the active state.
    #[error("`update` is not allowed while the controller is {current}; it requires the controller to be active")]
    WrongState {
        /// The state the controller is in.
        current: LifecycleState,
    },
    /// A loaned interface slice has the wrong length: for `command` nothing was written; for
    /// `state` a fallback command was written (diagnostics: hold flag).
    #[error("{which} interfaces: expected {expected} values (as the interface configuration), got {got}")]
    InterfaceLength {
        /// `"state"` or `"command"`.
        which: &'static str,
        /// Expected length.
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// A state interface value is NaN or infinite; a fallback command was written
    /// (diagnostics: hold flag).
    #[error("state interface {index} is not finite; a hold command was written")]
    NonFiniteState {
        /// Index in the state vector.
        index: usize,
    },
    /// The solver refused its input (a bug: the controller validates before calling); a
    /// fallback command was written.
    #[error("the MPC solver refused the cycle's input; a hold command was written")]
    SolverMisuse,
    /// `max_consecutive_failures` cycles in a row had no usable solve: the controller gives
    /// up, so that a controller manager can hand over to a fallback controller. The fallback
    /// command of this cycle was written; every further failed cycle reports this again, and
    /// the first usable solve ends it.
    #[error("{count} consecutive cycles without a usable solve (max_consecutive_failures = {limit}); a fallback command was written")]
    ConsecutiveFailures {
        /// Failed cycles in a row so far.
        count: u64,
        /// The configured limit.
        limit: u32,
    },
}
