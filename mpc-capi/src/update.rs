//! The real-time cycle, the interface lists and the diagnostics array.
//!
//! `mpc_update` is the one call of the real-time loop: after `mpc_on_activate` it allocates
//! nothing and takes no lock (the controller's own guarantee; the boundary adds a null check
//! and `catch_unwind`, neither of which allocates). Its errors carry no message buffer: the
//! error is kept and `mpc_last_update_error` formats it later, off the real-time path.

use crate::handle::{copy_out_str, with_handle, MpcHandle, WhenPoisoned};
use crate::status::{Failure, MpcStatus};
use mpc_controller::{LoanedInterfaces, MpcController};
use std::ffi::c_char;
use std::time::Duration;

fn seconds(what: &'static str, s: f64) -> Result<Duration, Failure> {
    Duration::try_from_secs_f64(s).map_err(|_| Failure::fixed(MpcStatus::InvalidArgument, what))
}

/// One control cycle (ros2_control's `update(time, period)`): reads `state` (`state_len`
/// values, in the order of the state interfaces), writes `command` (`command_len` values, in
/// the order of the command interfaces). `MPC_STATUS_OK`, or:
/// - `MPC_STATUS_UPDATE_ERROR`: a fallback command was written and the cycle is an error
///   (a non-finite state value, or `max_consecutive_failures` reached) — return ERROR to the
///   controller manager;
/// - `MPC_STATUS_INVALID_ARGUMENT`: a null array or a wrong length; nothing written;
/// - `MPC_STATUS_WRONG_STATE`, `MPC_STATUS_POISONED`, `MPC_STATUS_PANIC`: nothing usable
///   written.
///
/// A failed solve is not an error: the fallback command is written and flagged in the
/// diagnostics. Allocation-free after activation.
///
/// # Safety
/// `handle` live and used by this thread only; `state` valid for `state_len` reads;
/// `command` valid for `command_len` writes.
#[no_mangle]
pub unsafe extern "C" fn mpc_update(
    handle: *mut MpcHandle,
    time_s: f64,
    period_s: f64,
    state: *const f64,
    state_len: usize,
    command: *mut f64,
    command_len: usize,
) -> MpcStatus {
    let null = std::ptr::null_mut();
    // SAFETY: forwarded contract; no message buffer.
    unsafe {
        with_handle(handle, null, 0, WhenPoisoned::Refuse, |h| {
            if state.is_null() || command.is_null() {
                return Err(Failure::fixed(
                    MpcStatus::InvalidArgument,
                    "state or command is null",
                ));
            }
            let time = seconds("time_s is negative or not finite", time_s)?;
            let period = seconds("period_s is negative or not finite", period_s)?;
            let io = LoanedInterfaces {
                state: std::slice::from_raw_parts(state, state_len),
                command: std::slice::from_raw_parts_mut(command, command_len),
            };
            match h.controller.try_update(time, period, io) {
                Ok(_) => {
                    h.last_update_error = None;
                    Ok(())
                }
                Err(e) => {
                    h.last_update_error = Some(e);
                    Err(e.into())
                }
            }
        })
    }
}

/// Formats the error of the last `mpc_update` that failed with an update error (empty when the
/// last cycle succeeded). Not real-time (it formats).
///
/// # Safety
/// `handle` live; `buf` null or `len` bytes.
#[no_mangle]
pub unsafe extern "C" fn mpc_last_update_error(
    handle: *const MpcHandle,
    buf: *mut c_char,
    len: usize,
) -> MpcStatus {
    // SAFETY: by contract.
    let Some(h) = (unsafe { handle.as_ref() }) else {
        return MpcStatus::InvalidArgument;
    };
    let text = h
        .last_update_error
        .map(|e| e.to_string())
        .unwrap_or_default();
    // SAFETY: by contract.
    match unsafe { copy_out_str(&text, buf, len, std::ptr::null_mut()) } {
        Ok(()) => MpcStatus::Ok,
        Err(f) => f.status,
    }
}

/// Which interface list a query is about.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MpcInterfaceKind {
    /// State interfaces the controller reads (`<joint>/position`, `<joint>/velocity`).
    State = 0,
    /// Command interfaces it writes (`<joint>/effort`).
    Command = 1,
    /// Reference interfaces it exports for chaining (`<joint>/position`, `<joint>/velocity`,
    /// prefixed by the controller's name in ros2_control): one per state, the setpoint.
    Reference = 2,
}

fn interface_names(c: &MpcController, kind: MpcInterfaceKind) -> Vec<String> {
    match kind {
        MpcInterfaceKind::State | MpcInterfaceKind::Reference => {
            c.state_interface_configuration().names
        }
        MpcInterfaceKind::Command => c.command_interface_configuration().names,
    }
}

/// How many interfaces of `kind` there are (from the `joints` parameter; 0 on a null handle).
///
/// # Safety
/// `handle` null or live.
#[no_mangle]
pub unsafe extern "C" fn mpc_interface_count(
    handle: *const MpcHandle,
    kind: MpcInterfaceKind,
) -> usize {
    // SAFETY: by contract.
    unsafe { handle.as_ref() }.map_or(0, |h| interface_names(&h.controller, kind).len())
}

/// The name of interface `index` of `kind` (e.g. `joint1/position`), NUL-terminated into
/// `buf`. `needed` (may be null) receives the size the name needs.
///
/// # Safety
/// `handle` live; `buf` null or `len` bytes; `needed` null or one `size_t`.
#[no_mangle]
pub unsafe extern "C" fn mpc_interface_name(
    handle: *mut MpcHandle,
    kind: MpcInterfaceKind,
    index: usize,
    buf: *mut c_char,
    len: usize,
    needed: *mut usize,
) -> MpcStatus {
    // SAFETY: forwarded contract.
    unsafe {
        with_handle(handle, std::ptr::null_mut(), 0, WhenPoisoned::Allow, |h| {
            let names = interface_names(&h.controller, kind);
            let name = names
                .get(index)
                .ok_or(Failure::fixed(MpcStatus::NotFound, "no such interface"))?;
            copy_out_str(name, buf, len, needed)
        })
    }
}

/// Length of the diagnostics array (`5 + 3·nx + nu + 15`), 0 before configure.
///
/// # Safety
/// `handle` null or live.
#[no_mangle]
pub unsafe extern "C" fn mpc_diagnostics_len(handle: *const MpcHandle) -> usize {
    // SAFETY: by contract.
    unsafe { handle.as_ref() }
        .and_then(|h| h.controller.diagnostics())
        .map_or(0, |d| d.as_slice().len())
}

/// Copies the last cycle's diagnostics into `out` (`len` ≥ `mpc_diagnostics_len`).
/// Allocation-free: call it on the real-time thread after `mpc_update` and hand the values to
/// a realtime publisher.
///
/// # Safety
/// `handle` live; `out` valid for `len` writes.
#[no_mangle]
pub unsafe extern "C" fn mpc_diagnostics_copy(
    handle: *mut MpcHandle,
    out: *mut f64,
    len: usize,
) -> MpcStatus {
    // SAFETY: forwarded contract.
    unsafe {
        with_handle(handle, std::ptr::null_mut(), 0, WhenPoisoned::Allow, |h| {
            let d = h
                .controller
                .diagnostics()
                .ok_or(Failure::fixed(MpcStatus::WrongState, "not configured"))?;
            let d = d.as_slice();
            if out.is_null() || len < d.len() {
                return Err(Failure::fixed(MpcStatus::BufferTooSmall, "out"));
            }
            std::slice::from_raw_parts_mut(out, d.len()).copy_from_slice(d);
            Ok(())
        })
    }
}

/// The name of diagnostics field `index` (e.g. `x[2]`, `objective`), as the layout describes
/// it (docs/diagnostics.md). Needs a configured controller.
///
/// # Safety
/// `handle` live; `buf` null or `len` bytes; `needed` null or one `size_t`.
#[no_mangle]
pub unsafe extern "C" fn mpc_diagnostics_field_name(
    handle: *mut MpcHandle,
    index: usize,
    buf: *mut c_char,
    len: usize,
    needed: *mut usize,
) -> MpcStatus {
    // SAFETY: forwarded contract.
    unsafe {
        with_handle(handle, std::ptr::null_mut(), 0, WhenPoisoned::Allow, |h| {
            let d = h
                .controller
                .diagnostics()
                .ok_or(Failure::fixed(MpcStatus::WrongState, "not configured"))?;
            let name = d
                .layout()
                .field_name(index)
                .ok_or(Failure::fixed(MpcStatus::NotFound, "no such field"))?;
            copy_out_str(&name, buf, len, needed)
        })
    }
}
