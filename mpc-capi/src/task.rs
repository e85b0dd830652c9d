//! Task space over the C ABI: a URDF link frame's pose tracked along the plan (mpc-task's
//! provider, handed to the controller at configure by [`ControllerTask`]), and the pose or
//! path it tracks, written through a [`MpcTaskWriter`] from any thread.
//!
//! Poses are positions in metres in the URDF's root frame and unit quaternions
//! `w, x, y, z` (scalar first, as Eigen's `Quaterniond(w, x, y, z)` constructor; ROS's
//! `geometry_msgs/Quaternion` is `x, y, z, w`: reorder).

use crate::handle::{
    c_str, doubles, guarded, lock_task as lock, report, require_unconfigured, with_handle,
    MpcHandle, SharedTask, WhenPoisoned,
};
use crate::status::{Failure, MpcStatus};
use model_urdf::{RigidBodyModel, UrdfModelSource};
use mpc_controller::MpcController;
use mpc_robot::SetupError;
use mpc_task::pose_task::{DEFAULT_ORIENTATION_WEIGHT, DEFAULT_POSITION_WEIGHT};
use mpc_task::{poses_from_values, ControllerTask, PoseTaskSpec, TaskError};
use std::ffi::c_char;
use std::sync::Arc;

/// The status class of a task error: a parameter the task owns or needs is `Config`, a
/// wrong length `InvalidArgument`, a bad value (non-finite, a non-unit quaternion, an unknown
/// frame) `Refused`.
fn task_failure(call: &str, e: TaskError) -> Failure {
    let status = match &e {
        TaskError::Parameter { .. } => MpcStatus::Config,
        TaskError::Dimension { .. } => MpcStatus::InvalidArgument,
        _ => MpcStatus::Refused,
    };
    Failure::text(status, format!("{call}: {e}"))
}

/// The robot of the handle's URDF, or `Config` naming the call when there is none.
fn robot(source: Option<&UrdfModelSource>, call: &str) -> Result<RigidBodyModel, Failure> {
    let Some(source) = source else {
        return Err(Failure::text(
            MpcStatus::Config,
            format!("{call} needs the prediction model from a URDF: call mpc_set_model_urdf first"),
        ));
    };
    RigidBodyModel::from_urdf_str(&source.urdf)
        .map_err(|e| Failure::text(MpcStatus::Config, format!("robot_description (URDF): {e}")))
}

/// Three weights from `p` (null: `default` for each).
///
/// # Safety
/// `p` null or valid for 3 reads.
unsafe fn weights(p: *const f64, default: f64) -> [f64; 3] {
    if p.is_null() {
        return [default; 3];
    }
    // SAFETY: non-null, three values by contract.
    let v = unsafe { std::slice::from_raw_parts(p, 3) };
    [v[0], v[1], v[2]]
}

/// Tracks the URDF link `frame`'s pose along the plan (task space): its position and
/// orientation error become the controller's outputs, linearised at every stage's planned
/// state each cycle (allocation-free), so the output cost is
/// `Σ_k |p(q_{k+1}) − p_ref,k|²_Wp + |log(R_ref,kᵀ R(q_{k+1}))|²_Wo`. `position_weight`
/// (1/m², world x, y, z) and `orientation_weight` (1/rad², the frame's axes) are 3 values
/// each, or null for the defaults 1e6 and 1e4. Needs the model from a URDF
/// (`mpc_set_model_urdf`, called first) and a solver that takes new terms every cycle
/// (`solver: riccati`, or `formulation: sparse`; configure refuses another with
/// `MPC_STATUS_CONFIG` naming `formulation`); `prediction_model: along_plan` follows the arm's
/// nonlinearity best.
///
/// The task owns the output cost: configure writes `C_data`, `W_diag`, `output_offset` and
/// `output_reference: outputs` for it and refuses (`MPC_STATUS_CONFIG`, naming it) a value of
/// the caller's in those or in `D_data`/`W_data`; `Q_diag` still weighs the state around 0
/// (give the positions 0 and the velocities a small weight). `mpc_on_activate` holds the
/// frame's pose at the state given; a task writer's `mpc_task_write_pose` /
/// `mpc_task_write_path` replace it (`mpc_task_writer_new`). Only
/// while unconfigured: `MPC_STATUS_WRONG_STATE` otherwise, `MPC_STATUS_CONFIG` without a URDF
/// or for one that does not parse, `MPC_STATUS_INVALID_ARGUMENT` for a null or non-UTF-8
/// `frame`, `MPC_STATUS_REFUSED` for an unknown frame (the message names the nearest links) or
/// a negative or non-finite weight (naming `position_weight[i]` / `orientation_weight[i]`),
/// `MPC_STATUS_POISONED`. Replaces a task given earlier. Parses the URDF and takes the task
/// lock; allocates: not real-time.
///
/// # Safety
/// `handle` live; `frame` NUL-terminated; each weight null or 3 values; `err` null or
/// `err_len` bytes.
#[no_mangle]
pub unsafe extern "C" fn mpc_set_task(
    handle: *mut MpcHandle,
    frame: *const c_char,
    position_weight: *const f64,
    orientation_weight: *const f64,
    err: *mut c_char,
    err_len: usize,
) -> MpcStatus {
    // SAFETY: forwarded contract.
    unsafe {
        with_handle(handle, err, err_len, WhenPoisoned::Refuse, |h| {
            require_unconfigured(h, "mpc_set_task: only while unconfigured")?;
            let spec = PoseTaskSpec {
                frame: c_str(frame, "frame")?.to_string(),
                position_weight: weights(position_weight, DEFAULT_POSITION_WEIGHT),
                orientation_weight: weights(orientation_weight, DEFAULT_ORIENTATION_WEIGHT),
            };
            let model = robot(h.urdf.as_ref(), "mpc_set_task")?;
            spec.frame_task(&model)
                .map_err(|e| task_failure("mpc_set_task", e))?;
            // A task given again keeps the record of what the earlier one wrote.
            ControllerTask::set_in(&mut lock(&h.task), spec);
            Ok(())
        })
    }
}

/// Gives the (unconfigured) controller the task's provider and the output-cost parameters it
/// needs (configure's step after the URDF model, mpc-robot's rule). Refuses what
/// [`mpc_robot::give_task`] refuses, and a task whose URDF was removed since.
pub(crate) fn give_task(
    c: &mut MpcController,
    task: &mut ControllerTask,
    source: Option<&UrdfModelSource>,
) -> Result<(), Failure> {
    let model = robot(source, "mpc_set_task")?;
    let q0 = source.map_or(&[][..], |s| &s.linearize_at[..]);
    mpc_robot::give_task(c, task, model, q0).map_err(|e| setup_failure("mpc_set_task", e))
}

/// The status class of a setup error (`call` names the task's call in a task error): an
/// unset `dt` or a URDF model refused is `Config`; a controller error its own class.
pub(crate) fn setup_failure(call: &str, e: SetupError) -> Failure {
    match e {
        SetupError::DtNotSet => Failure::fixed(MpcStatus::Config, "dt: not set"),
        SetupError::Urdf(e) => Failure::text(MpcStatus::Config, e),
        SetupError::Controller(e) => e.into(),
        SetupError::Task(e) => task_failure(call, e),
    }
}

/// A writer of the task's pose or path (opaque). `Send`: it may live on another thread than
/// the controller (a subscriber callback); a pose written takes effect at the next
/// `mpc_update`. Valid across reconfigurations; free it with `mpc_task_writer_free` before
/// `mpc_destroy`.
pub struct MpcTaskWriter {
    task: SharedTask,
}

/// Makes a task writer for the controller (null on a null handle). It writes once a task is
/// configured (`mpc_set_task`, then `mpc_on_configure`). Allocates the writer (`O(1)`).
///
/// # Safety
/// `handle` null or live.
#[no_mangle]
pub unsafe extern "C" fn mpc_task_writer_new(handle: *const MpcHandle) -> *mut MpcTaskWriter {
    // SAFETY: by contract.
    match unsafe { handle.as_ref() } {
        Some(h) => Box::into_raw(Box::new(MpcTaskWriter {
            task: Arc::clone(&h.task),
        })),
        None => std::ptr::null_mut(),
    }
}

/// Frees a task writer (null is ignored).
///
/// # Safety
/// `writer` null or from `mpc_task_writer_new`, not used again.
#[no_mangle]
pub unsafe extern "C" fn mpc_task_writer_free(writer: *mut MpcTaskWriter) {
    if !writer.is_null() {
        // SAFETY: from Box::into_raw, by contract not used again.
        drop(unsafe { Box::from_raw(writer) });
    }
}

/// Checks and publishes poses from `3·n` positions and `4·n` quaternions (`n` is 1, or the
/// horizon for a path) through `writer`, with the message in `err`.
///
/// # Safety
/// As the exported callers: `writer` null or live, `positions` null or `positions_len`
/// values, `quaternions` null or `quaternions_len` values, `err` null or `err_len` bytes.
#[allow(clippy::too_many_arguments)]
unsafe fn write(
    writer: *const MpcTaskWriter,
    call: &'static str,
    names: (&'static str, &'static str),
    (positions, positions_len): (*const f64, usize),
    (quaternions, quaternions_len): (*const f64, usize),
    path: bool,
    err: *mut c_char,
    err_len: usize,
) -> MpcStatus {
    let done = guarded(|| {
        // SAFETY: by contract.
        let w = unsafe { writer.as_ref() }
            .ok_or(Failure::fixed(MpcStatus::InvalidArgument, "writer is null"))?;
        let mut task = lock(&w.task);
        let live = task
            .as_mut()
            .and_then(ControllerTask::live)
            .ok_or_else(|| {
                Failure::text(
                    MpcStatus::WrongState,
                    format!("{call}: no task configured (mpc_set_task, then mpc_on_configure)"),
                )
            })?;
        let n = if path { live.horizon() } else { 1 };
        let null = |what: &str| {
            Failure::text(
                MpcStatus::InvalidArgument,
                format!("{call}: {what} is null"),
            )
        };
        if positions.is_null() {
            return Err(null(names.0));
        }
        if quaternions.is_null() {
            return Err(null(names.1));
        }
        for (name, len, width) in [(names.0, positions_len, 3), (names.1, quaternions_len, 4)] {
            if len != width * n {
                return Err(Failure::text(
                    MpcStatus::InvalidArgument,
                    format!(
                        "{call}: {name} must hold {} values ({width} per pose, {n} poses), got {len}",
                        width * n
                    ),
                ));
            }
        }
        // SAFETY: non-null with the lengths checked, by the caller's contract.
        let (p, q) = unsafe {
            (
                doubles(positions, positions_len, "positions")?,
                doubles(quaternions, quaternions_len, "quaternions")?,
            )
        };
        let poses = poses_from_values(names.0, p, names.1, q).map_err(|e| task_failure(call, e))?;
        live.publish(&poses).map_err(|e| task_failure(call, e))
    });
    match done {
        Ok(()) => MpcStatus::Ok,
        Err(f) => report(err, err_len, f),
    }
}

/// The pose the `mpc_set_task` frame tracks at every stage from the next `mpc_update`:
/// `position` 3 values (m, the URDF's root frame), `quaternion` 4 values `w, x, y, z`, unit
/// to within 1e-6. `MPC_STATUS_INVALID_ARGUMENT` for a null writer or array (naming it),
/// `MPC_STATUS_REFUSED` for a non-finite value or a quaternion that is not unit (naming
/// `position` or `quaternion`; nothing changes), `MPC_STATUS_WRONG_STATE` before a task is
/// configured. Not real time (validates and allocates on the caller's thread under the task
/// lock, which serialises writers on several threads and which `mpc_on_activate` and the
/// set-up calls take too); the hand-over to `mpc_update` is wait-free, `O(N)`.
///
/// # Safety
/// `writer` null or live; `position` null or 3 values; `quaternion` null or 4 values; `err`
/// null or `err_len` bytes.
#[no_mangle]
pub unsafe extern "C" fn mpc_task_write_pose(
    writer: *const MpcTaskWriter,
    position: *const f64,
    quaternion: *const f64,
    err: *mut c_char,
    err_len: usize,
) -> MpcStatus {
    let names = ("position", "quaternion");
    let call = "mpc_task_write_pose";
    // SAFETY: forwarded contract.
    unsafe {
        write(
            writer,
            call,
            names,
            (position, 3),
            (quaternion, 4),
            false,
            err,
            err_len,
        )
    }
}

/// A path of poses for the `mpc_set_task` frame, one per stage, in force from the next
/// `mpc_update`: pose `k` is for the state `x_{k+1}`, at the prediction grid's time
/// `t + T + k·dt` (`t` the next update's time, `T` the control period). `positions` holds
/// `3·N` values (`x, y, z` per pose, m), `quaternions` `4·N` (`w, x, y, z` per pose), `N`
/// the horizon (`mpc_reference_dims`). Refusals as `mpc_task_write_pose`, a length other than
/// `3·N` / `4·N` too (`MPC_STATUS_INVALID_ARGUMENT`), naming the pose (`quaternions[3]`).
///
/// # Safety
/// `writer` null or live; `positions` null or `positions_len` values; `quaternions` null or
/// `quaternions_len` values; `err` null or `err_len` bytes.
#[no_mangle]
pub unsafe extern "C" fn mpc_task_write_path(
    writer: *const MpcTaskWriter,
    positions: *const f64,
    positions_len: usize,
    quaternions: *const f64,
    quaternions_len: usize,
    err: *mut c_char,
    err_len: usize,
) -> MpcStatus {
    let names = ("positions", "quaternions");
    let call = "mpc_task_write_path";
    // SAFETY: forwarded contract.
    unsafe {
        write(
            writer,
            call,
            names,
            (positions, positions_len),
            (quaternions, quaternions_len),
            true,
            err,
            err_len,
        )
    }
}
