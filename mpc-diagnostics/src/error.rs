//! The error of a diagnostics array that does not describe itself consistently.

use thiserror::Error;

/// A diagnostics array that does not describe itself consistently.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum DiagnosticsError {
    /// Fewer than two entries: no header.
    #[error("diagnostics array of length {len} has no nx/nu header")]
    TooShort {
        /// Length received.
        len: usize,
    },
    /// nx or nu is not a finite non-negative integer below 10⁶.
    #[error("diagnostics header nx = {nx}, nu = {nu} is not a pair of non-negative integers")]
    BadHeader {
        /// Header nx value.
        nx: f64,
        /// Header nu value.
        nu: f64,
    },
    /// Length disagrees with the header.
    #[error("diagnostics with nx = {nx}, nu = {nu} must have {expected} values, got {got}")]
    LengthMismatch {
        /// nx from the header.
        nx: usize,
        /// nu from the header.
        nu: usize,
        /// Expected length.
        expected: usize,
        /// Actual length.
        got: usize,
    },
}
