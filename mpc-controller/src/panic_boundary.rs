//! The boundary to a foreign caller (C, C++, Python): a panic inside the controller is caught
//! there and turned into an error value, never unwound into the caller's frames (undefined
//! behaviour through a C ABI; an abort of the interpreter through Python).
//!
//! The bindings (`mpc-capi`, the Python package) wrap every call into the controller in
//! [`catch_panic`] and, when it reports a panic, mark their handle poisoned: the controller's
//! invariants may be broken half-way through a cycle, so it refuses updates until a cleanup
//! or error transition has rebuilt it.
//!
//! ```
//! use mpc_controller::panic_boundary::catch_panic;
//! assert_eq!(catch_panic(|| 2 + 2), Ok(4));
//! let caught = catch_panic(|| -> i32 { panic!("index out of range") }).unwrap_err();
//! assert_eq!(caught.message, "index out of range");
//! ```

use std::any::Any;
use std::panic::{catch_unwind, AssertUnwindSafe};

/// A panic caught at the boundary, with its message.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{message}")]
pub struct CaughtPanic {
    /// The panic's message (its `&str` or `String` payload), or a note that it had none.
    pub message: String,
}

/// Runs `f`; a panic inside it becomes `Err` with the panic's message. The caller must treat
/// whatever `f` was changing as possibly inconsistent (the closure is asserted unwind-safe:
/// the bindings poison their handle instead). Costs nothing on the path without a panic: no
/// allocation, no lock (real-time safe around `update()`); the message is formatted only when
/// a panic was caught. A build with `panic = "abort"` catches nothing: the process aborts.
pub fn catch_panic<T>(f: impl FnOnce() -> T) -> Result<T, CaughtPanic> {
    catch_unwind(AssertUnwindSafe(f)).map_err(|payload| CaughtPanic {
        message: panic_text(payload.as_ref()),
    })
}

fn panic_text(payload: &(dyn Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "(a panic without a message)".to_string()
    }
}
