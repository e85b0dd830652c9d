//! The opaque handle and the boundary every call goes through: null checks, the poisoned
//! state, and mpc-controller's `catch_panic`, so that no panic ever unwinds into C or C++.

use crate::status::{wants_message, write_message, Failure, MpcStatus};
use mpc_controller::panic_boundary::catch_panic;
use mpc_controller::{LifecycleState, MpcController, UpdateError};
use mpc_task::ControllerTask;
use std::ffi::{c_char, CStr};
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};

/// The controller behind the C ABI. Opaque to C: created by `mpc_create`, freed by
/// `mpc_destroy`, used from one thread at a time (the controller manager's), like a
/// ros2_control controller object.
pub struct MpcHandle {
    pub(crate) controller: MpcController,
    /// The URDF the prediction model is built from at configure, if one was given.
    pub(crate) urdf: Option<model_urdf::UrdfModelSource>,
    /// The frame pose tracked along the plan (`mpc_set_task`), built at configure, shared
    /// with the task writers.
    pub(crate) task: SharedTask,
    /// Set when a panic was caught; cleared by a successful cleanup or error transition.
    pub(crate) poisoned: bool,
    /// The last error `mpc_update` returned, kept so that `mpc_last_update_error` can format
    /// it later, off the real-time path.
    pub(crate) last_update_error: Option<UpdateError>,
    /// Test-only: the next guarded call panics.
    #[cfg(feature = "fault-injection")]
    pub(crate) panic_next: bool,
}

impl MpcHandle {
    pub(crate) fn new(controller: MpcController) -> Self {
        Self {
            controller,
            urdf: None,
            task: Default::default(),
            poisoned: false,
            last_update_error: None,
            #[cfg(feature = "fault-injection")]
            panic_next: false,
        }
    }
}

/// The task as the handle and its writers share it: set, built and held by the handle's calls
/// (setup time), written by task writers (`MpcTaskWriter`) from any thread. The real-time
/// `mpc_update` never takes the lock (the provider reads its path through a wait-free buffer).
pub(crate) type SharedTask = Arc<Mutex<Option<ControllerTask>>>;

/// The shared task, locked (a panic caught while it was held leaves it usable: every change
/// to it is whole or not made).
pub(crate) fn lock_task(task: &SharedTask) -> MutexGuard<'_, Option<ControllerTask>> {
    task.lock().unwrap_or_else(PoisonError::into_inner)
}

/// Whether a call is accepted on a poisoned handle.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) enum WhenPoisoned {
    Refuse,
    Allow,
}

/// `Ok` while `h`'s controller is unconfigured, else `WrongState` with `message` (a set-up
/// call that only a controller before `mpc_configure` takes).
pub(crate) fn require_unconfigured(h: &MpcHandle, message: &'static str) -> Result<(), Failure> {
    if h.controller.state() == LifecycleState::Unconfigured {
        Ok(())
    } else {
        Err(Failure::fixed(MpcStatus::WrongState, message))
    }
}

/// Runs `f` on the handle behind `handle` with the boundary's rules: a null handle is
/// `InvalidArgument`, a poisoned handle refuses unless `poisoned` allows the call, a panic is
/// caught (the handle becomes poisoned) and reported as `Panic`; an error's message goes to
/// `err` when the caller gave a buffer.
///
/// # Safety
/// `handle` is null or a live pointer from `mpc_create`, not used concurrently; `err` is null
/// or valid for `err_len` bytes.
pub(crate) unsafe fn with_handle(
    handle: *mut MpcHandle,
    err: *mut c_char,
    err_len: usize,
    poisoned: WhenPoisoned,
    f: impl FnOnce(&mut MpcHandle) -> Result<(), Failure>,
) -> MpcStatus {
    // SAFETY: the caller guarantees `handle` is null or live and not aliased.
    let Some(h) = (unsafe { handle.as_mut() }) else {
        return report(
            err,
            err_len,
            Failure::fixed(MpcStatus::InvalidArgument, "handle is null"),
        );
    };
    if h.poisoned && poisoned == WhenPoisoned::Refuse {
        return report(
            err,
            err_len,
            Failure::fixed(
                MpcStatus::Poisoned,
                "the controller is poisoned by an earlier panic; call mpc_on_cleanup or mpc_on_error first",
            ),
        );
    }
    let outcome = catch_panic(|| {
        #[cfg(feature = "fault-injection")]
        if std::mem::take(&mut h.panic_next) {
            panic!("fault injection: mpc_debug_inject_panic");
        }
        f(h)
    });
    match outcome {
        Ok(Ok(())) => MpcStatus::Ok,
        Ok(Err(failure)) => report(err, err_len, failure),
        Err(what) => {
            h.poisoned = true;
            report(
                err,
                err_len,
                Failure::text(
                    MpcStatus::Panic,
                    format!("panic inside mpc-capi (the controller is now poisoned): {what}"),
                ),
            )
        }
    }
}

/// Runs `f` without a handle (creation), catching panics.
pub(crate) fn guarded<T>(f: impl FnOnce() -> Result<T, Failure>) -> Result<T, Failure> {
    catch_panic(f).unwrap_or_else(|what| {
        Err(Failure::text(
            MpcStatus::Panic,
            format!("panic inside mpc-capi: {what}"),
        ))
    })
}

/// Writes the failure's message when wanted and returns its status.
pub(crate) fn report(err: *mut c_char, err_len: usize, failure: Failure) -> MpcStatus {
    if wants_message(err, err_len) {
        // SAFETY: `with_handle`'s / the exported function's caller guarantees the buffer.
        unsafe { write_message(err, err_len, &failure.message()) };
    }
    failure.status
}

/// A caller's NUL-terminated UTF-8 string; `what` names the argument in the error.
///
/// # Safety
/// `s` is null or a valid NUL-terminated string that outlives the returned borrow.
pub(crate) unsafe fn c_str<'a>(s: *const c_char, what: &'static str) -> Result<&'a str, Failure> {
    if s.is_null() {
        return Err(Failure::text(
            MpcStatus::InvalidArgument,
            format!("{what} is null"),
        ));
    }
    // SAFETY: non-null and NUL-terminated by the caller's contract.
    unsafe { CStr::from_ptr(s) }.to_str().map_err(|e| {
        Failure::text(
            MpcStatus::InvalidArgument,
            format!("{what} is not UTF-8: {e}"),
        )
    })
}

/// A caller's optional string: null is `None`.
///
/// # Safety
/// As [`c_str`].
pub(crate) unsafe fn opt_c_str<'a>(
    s: *const c_char,
    what: &'static str,
) -> Result<Option<&'a str>, Failure> {
    if s.is_null() {
        Ok(None)
    } else {
        // SAFETY: forwarded contract.
        unsafe { c_str(s, what) }.map(Some)
    }
}

/// A caller's array of `len` doubles; null is allowed only for `len == 0`.
///
/// # Safety
/// `p` is null or valid for `len` reads.
pub(crate) unsafe fn doubles<'a>(
    p: *const f64,
    len: usize,
    what: &'static str,
) -> Result<&'a [f64], Failure> {
    if len == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        return Err(Failure::fixed(MpcStatus::InvalidArgument, what));
    }
    // SAFETY: non-null, `len` readable values by contract.
    Ok(unsafe { std::slice::from_raw_parts(p, len) })
}

/// Copies `text` into the caller's buffer (NUL-terminated); `BufferTooSmall` when it does not
/// fit whole, with the needed size in the message. `needed`, when not null, receives
/// `text.len() + 1` either way.
///
/// # Safety
/// `buf` is null or valid for `len` bytes; `needed` is null or valid for one write.
pub(crate) unsafe fn copy_out_str(
    text: &str,
    buf: *mut c_char,
    len: usize,
    needed: *mut usize,
) -> Result<(), Failure> {
    if !needed.is_null() {
        // SAFETY: by contract.
        unsafe { *needed = text.len() + 1 };
    }
    if buf.is_null() || len < text.len() + 1 {
        return Err(Failure::text(
            MpcStatus::BufferTooSmall,
            format!("the text needs {} bytes with its NUL", text.len() + 1),
        ));
    }
    // SAFETY: `len` bytes writable and the text with its NUL fits.
    unsafe { write_message(buf, len, text) };
    Ok(())
}
