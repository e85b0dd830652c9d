//! The real-time cycle, the interface lists and the diagnostics array.
//!
//! `mpc_update` is the one call of the real-time loop: after `mpc_on_activate` it allocates
//! nothing and takes no lock, with a solver whose solve allocates nothing (riccati,
//! activeset; not Clarabel, nor OSQP with `polish`) — the controller's own guarantee; the
//! boundary adds a null check and `catch_unwind`, neither of which allocates. Its errors carry
//! no message buffer: the error is kept and `mpc_last_update_error` formats it later, off the
//! real-time path.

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
/// the order of the command interfaces). `time_s` is the clock of joint trajectories (it
/// should grow by the period from call to call); `period_s` is accepted for ros2_control's
/// signature, the deadline being the expected period (`mpc_set_expected_period`).
/// `MPC_STATUS_OK`, or:
/// - `MPC_STATUS_UPDATE_ERROR`: a fallback command was written and the cycle is an error
///   (a non-finite state value, a solver that refused its input, or
///   `max_consecutive_failures` reached) — return ERROR to the controller manager;
/// - `MPC_STATUS_INVALID_ARGUMENT`: a null array, a negative or non-finite `time_s` /
///   `period_s`, or a `command_len` other than the command interfaces': nothing written; a
///   `state_len` other than the state interfaces': a fallback command written;
/// - `MPC_STATUS_WRONG_STATE`, `MPC_STATUS_POISONED`, `MPC_STATUS_PANIC`: nothing usable
///   written.
///
/// A failed solve is not an error: the fallback command is written and flagged in the
/// diagnostics. After activation no allocation and no lock, with a solver whose solve
/// allocates nothing (module docs); costs what `MpcController::update` costs (the solve, plus
/// the controller's `O(N·(nx + nu))` copies and checks).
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
/// last cycle succeeded), NUL-terminated into `buf`. `MPC_STATUS_INVALID_ARGUMENT` for a null
/// handle, `MPC_STATUS_BUFFER_TOO_SMALL` when the text and its NUL do not fit (nothing
/// written). Not real-time (it formats, allocating).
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

/// How many interfaces of `kind` there are (from the configured joints, or the `joints`
/// parameter before configure, read under the parameter lock; 0 on a null handle). Allocates
/// the names: not real-time.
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
/// `MPC_STATUS_INVALID_ARGUMENT` for a null handle, `MPC_STATUS_NOT_FOUND` past the last
/// interface, `MPC_STATUS_BUFFER_TOO_SMALL` when the name and its NUL do not fit; accepted on
/// a poisoned handle. Allocates the names, as `mpc_interface_count`: not real-time.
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

/// Length of the diagnostics array (`5 + 3·nx + nu + 15`, and `16 + nx + nu` instead of the
/// `15` with `estimator: kalman`), 0 before configure and for a null handle. No lock, no
/// allocation.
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
/// `MPC_STATUS_INVALID_ARGUMENT` for a null handle, `MPC_STATUS_WRONG_STATE` before configure,
/// `MPC_STATUS_BUFFER_TOO_SMALL` for a null or short `out` (nothing written); accepted on a
/// poisoned handle. Allocation-free, no lock, `O(len)`: call it on the real-time thread after
/// `mpc_update` and hand the values to a realtime publisher.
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
/// it (docs/diagnostics.md), NUL-terminated into `buf`; `needed` (may be null) receives the
/// size it needs. `MPC_STATUS_INVALID_ARGUMENT` for a null handle, `MPC_STATUS_WRONG_STATE`
/// before configure, `MPC_STATUS_NOT_FOUND` past the last field,
/// `MPC_STATUS_BUFFER_TOO_SMALL` when the name does not fit. Formats the name (allocates):
/// not real-time.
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
