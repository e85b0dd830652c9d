//! The reference channel: a handle another thread (a subscriber callback) or the real-time
//! thread itself (chained mode) writes setpoints or trajectories through.

use crate::handle::{doubles, guarded, report, MpcHandle};
use crate::status::MpcStatus;
use mpc_controller::ReferenceWriter;
use std::ffi::c_char;

/// A reference writer (opaque). `Send`: it may live on another thread than the controller;
/// writes take effect at the start of the next `mpc_update`. Valid across reconfigurations.
pub struct MpcReferenceWriter {
    writer: ReferenceWriter,
}

/// Makes a reference writer for the controller (null on a null handle). Free it with
/// `mpc_reference_writer_free`; it may outlive nothing: free it before `mpc_destroy`.
/// Allocates the writer (`O(1)`).
///
/// # Safety
/// `handle` null or live.
#[no_mangle]
pub unsafe extern "C" fn mpc_reference_writer_new(
    handle: *const MpcHandle,
) -> *mut MpcReferenceWriter {
    // SAFETY: by contract.
    match unsafe { handle.as_ref() } {
        Some(h) => Box::into_raw(Box::new(MpcReferenceWriter {
            writer: h.controller.reference_writer(),
        })),
        None => std::ptr::null_mut(),
    }
}

/// Frees a writer (null is ignored).
///
/// # Safety
/// `writer` null or from `mpc_reference_writer_new`, not used again.
#[no_mangle]
pub unsafe extern "C" fn mpc_reference_writer_free(writer: *mut MpcReferenceWriter) {
    if !writer.is_null() {
        // SAFETY: from Box::into_raw, by contract not used again.
        drop(unsafe { Box::from_raw(writer) });
    }
}

/// The shape a reference takes in the current configuration: `values_per_step` (nx, or ny
/// when `C_data` gives outputs and `output_reference: outputs`) and the horizon `N` (a preview
/// is `N·values_per_step` values). `MPC_STATUS_INVALID_ARGUMENT` for a null writer,
/// `MPC_STATUS_WRONG_STATE` before configure; the outputs are then untouched. Takes the
/// writer's lock (never taken by the real-time thread); no allocation.
///
/// # Safety
/// `writer` live; `values_per_step` and `horizon` null or one `size_t` each.
#[no_mangle]
pub unsafe extern "C" fn mpc_reference_dims(
    writer: *const MpcReferenceWriter,
    values_per_step: *mut usize,
    horizon: *mut usize,
) -> MpcStatus {
    // SAFETY: by contract.
    let Some(w) = (unsafe { writer.as_ref() }) else {
        return MpcStatus::InvalidArgument;
    };
    let Some((n, steps)) = w.writer.dims() else {
        return MpcStatus::WrongState;
    };
    // SAFETY: by contract, null or one value each.
    unsafe {
        if let Some(v) = values_per_step.as_mut() {
            *v = n;
        }
        if let Some(h) = horizon.as_mut() {
            *h = steps;
        }
    }
    MpcStatus::Ok
}

/// Publishes a reference: `nx` values (a setpoint, held over the horizon) or `N·nx` (a
/// preview, step-major: `r₁ … r_N`; with `reference_preview: false` only `r₁` is used) — `ny`
/// and `N·ny` for output references (`C_data` with `output_reference: outputs`; see
/// `mpc_reference_dims`), validated (length, finite values) — a refused one
/// changes nothing (`MPC_STATUS_REFUSED`, the message names the bad index;
/// `MPC_STATUS_WRONG_STATE` before configure; `MPC_STATUS_INVALID_ARGUMENT` for a null writer,
/// or null `values` with `len > 0`). Takes effect at the start of the next `mpc_update`.
/// Wait-free for the real-time thread, allocation-free here when `err` is null, `O(len)`;
/// takes the writer's lock, which writes from several threads and the lifecycle calls share
/// (never `mpc_update`).
///
/// # Safety
/// `writer` live; `values` `len` values; `err` null or `err_len` bytes.
#[no_mangle]
pub unsafe extern "C" fn mpc_reference_write(
    writer: *const MpcReferenceWriter,
    values: *const f64,
    len: usize,
    err: *mut c_char,
    err_len: usize,
) -> MpcStatus {
    let done = guarded(|| {
        // SAFETY: by contract.
        let w = unsafe { writer.as_ref() }.ok_or(crate::status::Failure::fixed(
            MpcStatus::InvalidArgument,
            "writer is null",
        ))?;
        let v = unsafe { doubles(values, len, "values is null") }?;
        Ok(w.writer.write(v)?)
    });
    match done {
        Ok(()) => MpcStatus::Ok,
        Err(f) => report(err, err_len, f),
    }
}
