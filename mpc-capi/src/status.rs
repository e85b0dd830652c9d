//! Status codes and the caller-owned message buffer.
//!
//! Every fallible call returns an [`MpcStatus`]; where it takes `err` / `err_len`, a
//! human-readable message naming what is wrong is written there (NUL-terminated, truncated to
//! the buffer at a UTF-8 character boundary). A null `err` or `err_len == 0` means "no message
//! wanted": nothing is formatted, which is what a real-time caller passes.

use mpc_controller::trajectory::TrajectoryError;
use mpc_controller::{ControllerError, ParameterError, ReferenceError, UpdateError};
use std::ffi::c_char;
use std::fmt::Display;

/// What a call did. `MPC_STATUS_OK` is 0; every other value is an error class, with the details
/// in the message buffer where the call takes one.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MpcStatus {
    /// Done.
    Ok = 0,
    /// A null pointer, a string that is not UTF-8, an array of the wrong length, a time, period
    /// or step out of range (negative or not finite; a zero step), or a parameter read as
    /// another type than its own.
    InvalidArgument = 1,
    /// The call is not allowed in the controller's current lifecycle state.
    WrongState = 2,
    /// A parameter value or the configuration is invalid (the message names the parameter).
    Config = 3,
    /// The solver could not be built.
    Solver = 4,
    /// A parameter change, a reference, a trajectory, a pose or a value handed to a lifecycle
    /// call (a non-finite state, a command outside the input limits) was refused; nothing
    /// changed.
    Refused = 5,
    /// `update` wrote a fallback command and reports an error (a non-finite state value, a
    /// solver that refused its input, or `max_consecutive_failures` reached): ros2_control's
    /// `return_type::ERROR`. From `mpc_plant_step`: the dynamics failed.
    UpdateError = 6,
    /// A panic inside the library was caught at the boundary. A call on a handle poisons the
    /// handle; a writer's, a parameter client's or a plant's call poisons nothing.
    Panic = 7,
    /// The handle is poisoned by an earlier panic: until `mpc_on_cleanup` or `mpc_on_error`
    /// succeeds it refuses configure, activate, update and the set-up calls; the other
    /// transitions, the queries, the writers, the parameter clients and `mpc_destroy` still
    /// work.
    Poisoned = 8,
    /// No such parameter (or it has no value), interface, diagnostics field, string item or
    /// plant joint; no estimator to read.
    NotFound = 9,
    /// An output buffer is too small: a string's `needed`, an array's `len` output (where the
    /// call has one) says how many it needs.
    BufferTooSmall = 10,
}

/// An error on its way to the caller: a status and its cause, formatted only when the caller
/// asked for a message (so an error on the real-time path allocates nothing).
pub(crate) struct Failure {
    pub(crate) status: MpcStatus,
    cause: Cause,
}

/// What went wrong, unformatted.
enum Cause {
    Controller(ControllerError),
    Parameter(ParameterError),
    Reference(ReferenceError),
    Update(UpdateError),
    Trajectory(TrajectoryError),
    Text(String),
    Static(&'static str),
}

impl Failure {
    /// A failure with a message built by the caller (cold paths only: it is already formatted).
    pub(crate) fn text(status: MpcStatus, message: impl Display) -> Self {
        Self {
            status,
            cause: Cause::Text(message.to_string()),
        }
    }

    /// A failure with a fixed message (allocation-free).
    pub(crate) fn fixed(status: MpcStatus, message: &'static str) -> Self {
        Self {
            status,
            cause: Cause::Static(message),
        }
    }

    /// The message, formatted now.
    pub(crate) fn message(&self) -> String {
        match &self.cause {
            Cause::Controller(e) => e.to_string(),
            Cause::Parameter(e) => e.to_string(),
            Cause::Reference(e) => e.to_string(),
            Cause::Update(e) => e.to_string(),
            Cause::Trajectory(e) => e.to_string(),
            Cause::Text(s) => s.clone(),
            Cause::Static(s) => (*s).to_string(),
        }
    }
}

/// The status class of a controller error.
pub(crate) fn controller_status(e: &ControllerError) -> MpcStatus {
    match e {
        ControllerError::WrongState { .. } => MpcStatus::WrongState,
        ControllerError::Config(_) => MpcStatus::Config,
        ControllerError::Parameter(p) => parameter_status(p),
        ControllerError::Solver(_) => MpcStatus::Solver,
        ControllerError::Length { .. } => MpcStatus::InvalidArgument,
        _ => MpcStatus::Refused,
    }
}

/// The status class of a refused parameter change.
pub(crate) fn parameter_status(e: &ParameterError) -> MpcStatus {
    match e {
        ParameterError::Unknown(_) => MpcStatus::NotFound,
        ParameterError::NotDeclared { .. } => MpcStatus::WrongState,
        _ => MpcStatus::Refused,
    }
}

impl From<ControllerError> for Failure {
    fn from(e: ControllerError) -> Self {
        Self {
            status: controller_status(&e),
            cause: Cause::Controller(e),
        }
    }
}

impl From<ParameterError> for Failure {
    fn from(e: ParameterError) -> Self {
        Self {
            status: parameter_status(&e),
            cause: Cause::Parameter(e),
        }
    }
}

impl From<ReferenceError> for Failure {
    fn from(e: ReferenceError) -> Self {
        let status = match e {
            ReferenceError::NotConfigured => MpcStatus::WrongState,
            _ => MpcStatus::Refused,
        };
        Self {
            status,
            cause: Cause::Reference(e),
        }
    }
}

impl From<TrajectoryError> for Failure {
    fn from(e: TrajectoryError) -> Self {
        let status = match e {
            TrajectoryError::NotConfigured => MpcStatus::WrongState,
            _ => MpcStatus::Refused,
        };
        Self {
            status,
            cause: Cause::Trajectory(e),
        }
    }
}

impl From<UpdateError> for Failure {
    fn from(e: UpdateError) -> Self {
        let status = match e {
            UpdateError::WrongState { .. } => MpcStatus::WrongState,
            UpdateError::InterfaceLength { .. } => MpcStatus::InvalidArgument,
            _ => MpcStatus::UpdateError,
        };
        Self {
            status,
            cause: Cause::Update(e),
        }
    }
}

/// Writes `message` into the caller's buffer: truncated at a character boundary to
/// `len - 1` bytes and NUL-terminated. Nothing when `buf` is null or `len` is 0.
///
/// # Safety
/// `buf` is null or valid for `len` bytes of writes.
pub(crate) unsafe fn write_message(buf: *mut c_char, len: usize, message: &str) {
    if buf.is_null() || len == 0 {
        return;
    }
    let mut n = message.len().min(len - 1);
    while !message.is_char_boundary(n) {
        n -= 1;
    }
    // SAFETY: the caller guarantees `len` writable bytes at `buf`; n + 1 <= len.
    unsafe {
        std::ptr::copy_nonoverlapping(message.as_ptr(), buf.cast::<u8>(), n);
        *buf.add(n) = 0;
    }
}

/// True when the caller wants a message.
pub(crate) fn wants_message(buf: *mut c_char, len: usize) -> bool {
    !buf.is_null() && len > 0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_are_truncated_at_a_character_boundary_and_terminated() {
        let mut buf = [1 as c_char; 6];
        // "ab€" is 5 bytes; only 5 fit with the NUL, so it fits exactly.
        unsafe { write_message(buf.as_mut_ptr(), buf.len(), "ab€cd") };
        let bytes: Vec<u8> = buf.iter().map(|&c| c as u8).collect();
        assert_eq!(&bytes[..6], b"ab\xe2\x82\xac\0");
        let mut small = [1 as c_char; 4];
        unsafe { write_message(small.as_mut_ptr(), small.len(), "ab€") };
        assert_eq!(
            small[2], 0,
            "the euro sign does not fit and is dropped whole"
        );
        unsafe { write_message(std::ptr::null_mut(), 10, "ignored") };
    }
}
