//! The state estimator's output (`estimator: kalman`): what offset-free MPC fed the solver.
//!
//! The estimator is configured by parameters like the rest of the controller (`estimator`,
//! `disturbance`, and the live `estimator_*_noise` arrays, through `mpc_create`'s YAML or
//! [`MpcParameters`](crate::MpcParameters)); this module reads its last estimate back.

use crate::handle::{with_handle, MpcHandle, WhenPoisoned};
use crate::status::{Failure, MpcStatus};
use std::ffi::c_char;

/// Copies the last cycle's estimate: the estimated state `x̂` (nx values, what the MPC was
/// given; its velocities are the filtered ones) into `state` and the estimated disturbance `d̂`
/// (nu values: an effort per input with `disturbance: input`, an offset per joint position with
/// `output`, zeros with `none`) into `disturbance`. Either array may be null with length 0 to
/// skip it. Refuses, writing nothing: `MPC_STATUS_INVALID_ARGUMENT` for a null handle or a null
/// array with a non-zero length, `MPC_STATUS_WRONG_STATE` before configure,
/// `MPC_STATUS_NOT_FOUND` without an estimator (`estimator: none`),
/// `MPC_STATUS_BUFFER_TOO_SMALL` for an array shorter than its block. Accepted on a poisoned
/// handle. Allocation-free, no lock, `O(nx + nu)`: callable on the real-time thread after
/// `mpc_update`. Before the first update after activation the values are those of the last
/// cycle run (zeros after configure).
///
/// # Safety
/// `handle` live; `state` null or valid for `state_len` writes; `disturbance` null or valid
/// for `disturbance_len` writes.
#[no_mangle]
pub unsafe extern "C" fn mpc_estimate_copy(
    handle: *mut MpcHandle,
    state: *mut f64,
    state_len: usize,
    disturbance: *mut f64,
    disturbance_len: usize,
) -> MpcStatus {
    let no_message: *mut c_char = std::ptr::null_mut();
    // SAFETY: forwarded contract.
    unsafe {
        with_handle(handle, no_message, 0, WhenPoisoned::Allow, |h| {
            let d = h
                .controller
                .diagnostics()
                .ok_or(Failure::fixed(MpcStatus::WrongState, "not configured"))?;
            let layout = d.layout();
            if !layout.has_estimate() {
                return Err(Failure::fixed(MpcStatus::NotFound, "estimator: none"));
            }
            let values = d.as_slice();
            let blocks = [
                (state, state_len, layout.estimated_state()),
                (disturbance, disturbance_len, layout.disturbance()),
            ];
            for (out, len, range) in &blocks {
                if !out.is_null() && *len < range.len() {
                    return Err(Failure::fixed(MpcStatus::BufferTooSmall, "estimate"));
                }
                if out.is_null() && *len != 0 {
                    return Err(Failure::fixed(MpcStatus::InvalidArgument, "estimate"));
                }
            }
            for (out, _, range) in blocks {
                if !out.is_null() {
                    std::slice::from_raw_parts_mut(out, range.len())
                        .copy_from_slice(&values[range]);
                }
            }
            Ok(())
        })
    }
}
