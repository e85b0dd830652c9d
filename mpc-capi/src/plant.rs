//! A simulated arm for closing a loop through the C ABI without hardware: any URDF's rigid-body
//! dynamics (model-urdf's forward dynamics: the mass matrix and its Cholesky factor),
//! integrated with RK4 under a constant effort — what a ros2_control hardware component
//! simulating the robot needs. Costs are in `n` joints, `b` moving bodies and the depth
//! `d ≤ b` of their tree (model-urdf's terms).

use crate::handle::{c_str, copy_out_str, guarded, report};
use crate::status::{Failure, MpcStatus};
use model_urdf::{rk4_step, RigidBodyModel, Rk4Workspace};
use std::ffi::c_char;

/// A simulated arm (opaque): the URDF's model and its integration storage. Used by one thread
/// at a time; free it with `mpc_plant_destroy`.
pub struct MpcPlant {
    model: RigidBodyModel,
    ws: Rk4Workspace,
    q: Vec<f64>,
    qd: Vec<f64>,
}

/// Makes a plant from a URDF string (e.g. `robot_description`): its movable joints, in chain
/// order, are the plant's (`mpc_plant_joint_name`). Returns null on error, with the message in
/// `err`: a null or non-UTF-8 `urdf`, a URDF refused (naming the element at fault), a caught
/// panic. Allocates: not real-time.
///
/// # Safety
/// `urdf` NUL-terminated; `err` null or valid for `err_len` bytes.
#[no_mangle]
pub unsafe extern "C" fn mpc_plant_create(
    urdf: *const c_char,
    err: *mut c_char,
    err_len: usize,
) -> *mut MpcPlant {
    let made = guarded(|| {
        // SAFETY: forwarded contract.
        let text = unsafe { c_str(urdf, "urdf") }?;
        let model = RigidBodyModel::from_urdf_str(text).map_err(|e| {
            Failure::text(MpcStatus::Config, format!("robot_description (URDF): {e}"))
        })?;
        let n = model.dof();
        Ok(Box::new(MpcPlant {
            ws: Rk4Workspace::new(&model),
            q: vec![0.0; n],
            qd: vec![0.0; n],
            model,
        }))
    });
    match made {
        Ok(p) => Box::into_raw(p),
        Err(f) => {
            report(err, err_len, f);
            std::ptr::null_mut()
        }
    }
}

/// Frees a plant (null is ignored).
///
/// # Safety
/// `plant` null or from `mpc_plant_create`, not used again.
#[no_mangle]
pub unsafe extern "C" fn mpc_plant_destroy(plant: *mut MpcPlant) {
    if !plant.is_null() {
        // SAFETY: from Box::into_raw, by contract not used again.
        drop(unsafe { Box::from_raw(plant) });
    }
}

/// The plant's degrees of freedom `n` (its movable joints; 0 for a null plant). Its state is
/// `2n` values interleaved per joint, `[q₁, q̇₁, q₂, q̇₂, …]` — the controller's state interface
/// order — and its input `n` efforts. `O(1)`, no allocation.
///
/// # Safety
/// `plant` null or live.
#[no_mangle]
pub unsafe extern "C" fn mpc_plant_dof(plant: *const MpcPlant) -> usize {
    // SAFETY: by contract.
    unsafe { plant.as_ref() }.map_or(0, |p| p.model.dof())
}

/// The name of joint `index` (chain order), NUL-terminated into `buf`; `needed` (may be null)
/// receives the size it needs. `MPC_STATUS_INVALID_ARGUMENT` for a null plant,
/// `MPC_STATUS_NOT_FOUND` past the last joint, `MPC_STATUS_BUFFER_TOO_SMALL` when the name and
/// its NUL do not fit. Allocates the names, `O(n)`.
///
/// # Safety
/// `plant` live; `buf` null or `len` bytes; `needed` null or one `size_t`.
#[no_mangle]
pub unsafe extern "C" fn mpc_plant_joint_name(
    plant: *const MpcPlant,
    index: usize,
    buf: *mut c_char,
    len: usize,
    needed: *mut usize,
) -> MpcStatus {
    let done = guarded(|| {
        // SAFETY: by contract.
        let p = unsafe { plant.as_ref() }
            .ok_or(Failure::fixed(MpcStatus::InvalidArgument, "plant is null"))?;
        let names = p.model.chain().joint_names();
        let name = names
            .get(index)
            .ok_or(Failure::fixed(MpcStatus::NotFound, "no such joint"))?;
        // SAFETY: forwarded contract.
        unsafe { copy_out_str(name, buf, len, needed) }
    });
    match done {
        Ok(()) => MpcStatus::Ok,
        Err(f) => f.status,
    }
}

/// Advances the state `x` (`x_len = 2n` values, interleaved, updated in place) by `h` seconds
/// under the constant efforts `u` (`u_len = n`), with one RK4 step of the URDF's forward
/// dynamics (call it several times for sub-steps). `MPC_STATUS_INVALID_ARGUMENT` for a null
/// array, a wrong length, or `h` not positive and finite; `MPC_STATUS_UPDATE_ERROR` when the
/// dynamics fail (a non-finite state or effort, a mass matrix that is not positive definite).
/// On error `x` is unchanged. Four forward dynamics, `O(b d + n³)`; allocation-free, no lock:
/// a hardware component's `write()` may call it.
///
/// # Safety
/// `plant` live and used by this thread only; `x` valid for `x_len` reads and writes; `u`
/// valid for `u_len` reads.
#[no_mangle]
pub unsafe extern "C" fn mpc_plant_step(
    plant: *mut MpcPlant,
    x: *mut f64,
    x_len: usize,
    u: *const f64,
    u_len: usize,
    h: f64,
) -> MpcStatus {
    let done = guarded(|| {
        // SAFETY: by contract.
        let p = unsafe { plant.as_mut() }
            .ok_or(Failure::fixed(MpcStatus::InvalidArgument, "plant is null"))?;
        let n = p.model.dof();
        if x.is_null() || u.is_null() || x_len != 2 * n || u_len != n {
            return Err(Failure::fixed(MpcStatus::InvalidArgument, "x or u"));
        }
        if !(h > 0.0 && h.is_finite()) {
            return Err(Failure::fixed(MpcStatus::InvalidArgument, "h"));
        }
        // SAFETY: non-null and of the lengths checked, by contract.
        let (x, u) = unsafe {
            (
                std::slice::from_raw_parts_mut(x, x_len),
                std::slice::from_raw_parts(u, u_len),
            )
        };
        for j in 0..n {
            p.q[j] = x[2 * j];
            p.qd[j] = x[2 * j + 1];
        }
        rk4_step(&p.model, &mut p.ws, &mut p.q, &mut p.qd, u, h)
            .map_err(|_| Failure::fixed(MpcStatus::UpdateError, "dynamics"))?;
        for j in 0..n {
            x[2 * j] = p.q[j];
            x[2 * j + 1] = p.qd[j];
        }
        Ok(())
    });
    match done {
        Ok(()) => MpcStatus::Ok,
        Err(f) => f.status,
    }
}
