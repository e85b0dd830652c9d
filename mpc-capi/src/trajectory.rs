//! Joint trajectories (`trajectory_msgs/JointTrajectory`, as a `FollowJointTrajectory` action
//! server or a `~/joint_trajectory` subscriber receives them): joints by name, points with
//! positions, velocities, accelerations and `time_from_start`, sampled by the controller
//! along its prediction grid (mpc-controller's module `trajectory`). Refusals carry the
//! action's `error_code`; a goal's tolerances in [`MpcTrajectoryTolerances`]; what the
//! real-time side reports back (status, desired/actual/error arrays) in module `feedback`.

mod feedback;
mod tolerance;

pub use feedback::*;
pub use tolerance::*;

use crate::handle::{c_str, doubles, guarded, report, MpcHandle};
use crate::status::{Failure, MpcStatus};
use mpc_controller::trajectory::{
    JointTrajectory, TrajectoryErrorCode, TrajectoryHandle, TrajectoryPoint,
};
use std::ffi::c_char;
use std::time::Duration;

/// A trajectory writer (opaque). `Send`: it may live on another thread than the controller
/// (an action server's); a trajectory takes effect at the next `mpc_update`. Valid across
/// reconfigurations; free it with `mpc_trajectory_writer_free` before `mpc_destroy`.
pub struct MpcTrajectoryWriter {
    handle: TrajectoryHandle,
}

/// One point of a trajectory, as `trajectory_msgs/JointTrajectoryPoint` without efforts (the
/// MPC decides the effort). Each array holds one value per joint name of the call, in that
/// order; `velocities` and `accelerations` may be null with length 0 (not given).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct MpcTrajectoryPoint {
    /// Positions (rad or m), one per joint name.
    pub positions: *const f64,
    /// Values at `positions`.
    pub positions_len: usize,
    /// Velocities, one per joint name, or null and 0.
    pub velocities: *const f64,
    /// Values at `velocities`.
    pub velocities_len: usize,
    /// Accelerations, one per joint name, or null and 0 (needs velocities).
    pub accelerations: *const f64,
    /// Values at `accelerations`.
    pub accelerations_len: usize,
    /// When the point is to be reached after the trajectory's start, seconds (≥ 0, strictly
    /// increasing over the points).
    pub time_from_start_s: f64,
}

/// `SUCCESSFUL`, the first of `control_msgs/action/FollowJointTrajectory`'s `error_code`
/// values: a trajectory accepted, or one that ended within its goal tolerance.
pub const MPC_TRAJECTORY_SUCCESSFUL: i32 = 0;
/// `INVALID_GOAL`: a point or the trajectory as a whole is malformed (the message says which).
pub const MPC_TRAJECTORY_INVALID_GOAL: i32 = -1;
/// `INVALID_JOINTS`: an unknown, repeated or missing joint name.
pub const MPC_TRAJECTORY_INVALID_JOINTS: i32 = -2;
/// `OLD_HEADER_TIMESTAMP`: a trajectory with a start time that ends before the controller's
/// time (the last update's).
pub const MPC_TRAJECTORY_OLD_HEADER_TIMESTAMP: i32 = -3;
/// `PATH_TOLERANCE_VIOLATED` (an outcome, not a refusal).
pub const MPC_TRAJECTORY_PATH_TOLERANCE_VIOLATED: i32 = -4;
/// `GOAL_TOLERANCE_VIOLATED` (an outcome, not a refusal).
pub const MPC_TRAJECTORY_GOAL_TOLERANCE_VIOLATED: i32 = -5;

/// Makes a trajectory writer for the controller (null on a null handle). Free it with
/// `mpc_trajectory_writer_free` before `mpc_destroy`. Allocates the writer (`O(1)`).
///
/// # Safety
/// `handle` null or live.
#[no_mangle]
pub unsafe extern "C" fn mpc_trajectory_writer_new(
    handle: *const MpcHandle,
) -> *mut MpcTrajectoryWriter {
    // SAFETY: by contract.
    match unsafe { handle.as_ref() } {
        Some(h) => Box::into_raw(Box::new(MpcTrajectoryWriter {
            handle: h.controller.trajectory_handle(),
        })),
        None => std::ptr::null_mut(),
    }
}

/// Frees a writer (null is ignored).
///
/// # Safety
/// `writer` null or from `mpc_trajectory_writer_new`, not used again.
#[no_mangle]
pub unsafe extern "C" fn mpc_trajectory_writer_free(writer: *mut MpcTrajectoryWriter) {
    if !writer.is_null() {
        // SAFETY: from Box::into_raw, by contract not used again.
        drop(unsafe { Box::from_raw(writer) });
    }
}

/// Runs `f` on the writer behind `writer` inside the panic boundary (as `with_handle` does for
/// handles): a null writer is `InvalidArgument`, a panic is `Panic`.
///
/// # Safety
/// `writer` null or live.
unsafe fn with_writer<T>(
    writer: *const MpcTrajectoryWriter,
    f: impl FnOnce(&MpcTrajectoryWriter) -> Result<T, Failure>,
) -> Result<T, Failure> {
    guarded(|| {
        // SAFETY: by contract.
        let w = unsafe { writer.as_ref() }
            .ok_or(Failure::fixed(MpcStatus::InvalidArgument, "writer is null"))?;
        f(w)
    })
}

/// A refusal with its `FollowJointTrajectory` code.
struct Refusal {
    failure: Failure,
    code: i32,
}

impl Refusal {
    fn invalid_goal(message: String) -> Self {
        Self {
            failure: Failure::text(MpcStatus::Refused, message),
            code: MPC_TRAJECTORY_INVALID_GOAL,
        }
    }
    /// A malformed argument (a null array, a name that is not UTF-8): `INVALID_GOAL`.
    fn argument(failure: Failure) -> Self {
        Self {
            failure,
            code: MPC_TRAJECTORY_INVALID_GOAL,
        }
    }
}

fn seconds(what: &str, s: f64) -> Result<Duration, Refusal> {
    Duration::try_from_secs_f64(s).map_err(|_| {
        Refusal::invalid_goal(format!(
            "trajectory rejected: {what} is {s} s, not a finite duration >= 0"
        ))
    })
}

/// Copies the caller's trajectory into the controller's message type (this allocates: not a
/// real-time call).
///
/// # Safety
/// As [`mpc_trajectory_set`].
unsafe fn read_trajectory(
    joint_names: *const *const c_char,
    joint_count: usize,
    points: *const MpcTrajectoryPoint,
    point_count: usize,
    start_time_s: f64,
) -> Result<JointTrajectory, Refusal> {
    let argument = Refusal::argument;
    let mut names = Vec::with_capacity(joint_count);
    if joint_count > 0 && joint_names.is_null() {
        return Err(argument(Failure::fixed(
            MpcStatus::InvalidArgument,
            "joint_names is null",
        )));
    }
    for i in 0..joint_count {
        // SAFETY: `joint_count` strings by contract.
        let name = unsafe { c_str(*joint_names.add(i), "joint_names[i]") }.map_err(argument)?;
        names.push(name.to_string());
    }
    // SAFETY: `point_count` points by contract (null only with 0).
    let given = unsafe { point_slice(points, point_count) }.map_err(argument)?;
    let mut out = Vec::with_capacity(point_count);
    for (i, p) in given.iter().enumerate() {
        let array = |ptr, len, what| {
            // SAFETY: by contract each array is null or valid for its length.
            unsafe { doubles(ptr, len, what) }.map(<[f64]>::to_vec)
        };
        out.push(TrajectoryPoint {
            positions: array(p.positions, p.positions_len, "points[i].positions is null")
                .map_err(argument)?,
            velocities: array(
                p.velocities,
                p.velocities_len,
                "points[i].velocities is null",
            )
            .map_err(argument)?,
            accelerations: array(
                p.accelerations,
                p.accelerations_len,
                "points[i].accelerations is null",
            )
            .map_err(argument)?,
            time_from_start: seconds(&format!("points[{i}].time_from_start"), p.time_from_start_s)?,
        });
    }
    Ok(JointTrajectory {
        joint_names: names,
        points: out,
        start_time: seconds("start_time", start_time_s)?,
    })
}

/// # Safety
/// `points` null (with `count == 0`) or valid for `count` reads.
unsafe fn point_slice<'a>(
    points: *const MpcTrajectoryPoint,
    count: usize,
) -> Result<&'a [MpcTrajectoryPoint], Failure> {
    if count == 0 {
        return Ok(&[]);
    }
    if points.is_null() {
        return Err(Failure::fixed(MpcStatus::InvalidArgument, "points is null"));
    }
    // SAFETY: non-null and `count` points by contract.
    Ok(unsafe { std::slice::from_raw_parts(points, count) })
}

/// Hands a joint trajectory to the controller (`MpcController::trajectory_handle`'s
/// `set_trajectory`): `joint_count` joint names (the `joints` parameter's names, in any order;
/// all of them unless `allow_partial_joints_goal`), `point_count` points, and `start_time_s`
/// on the clock of `mpc_update`'s `time_s` (0 = at the next update, "now"). It replaces what
/// is in force from its start; the last point is held after it. No tolerances: it ends
/// `SUCCEEDED` at its last point's time (`mpc_trajectory_set_with_tolerances` with null
/// tolerances). Returns and refuses as that function does.
///
/// # Safety
/// As `mpc_trajectory_set_with_tolerances`.
#[no_mangle]
pub unsafe extern "C" fn mpc_trajectory_set(
    writer: *const MpcTrajectoryWriter,
    joint_names: *const *const c_char,
    joint_count: usize,
    points: *const MpcTrajectoryPoint,
    point_count: usize,
    start_time_s: f64,
    id: *mut u64,
    error_code: *mut i32,
    err: *mut c_char,
    err_len: usize,
) -> MpcStatus {
    // SAFETY: forwarded contract.
    unsafe {
        mpc_trajectory_set_with_tolerances(
            writer,
            joint_names,
            joint_count,
            points,
            point_count,
            start_time_s,
            std::ptr::null(),
            id,
            error_code,
            err,
            err_len,
        )
    }
}

/// Hands a joint trajectory to the controller with a `FollowJointTrajectory` goal's
/// tolerances (`tolerances` null: none, as `mpc_trajectory_set`): the path tolerance is
/// checked every cycle until the last point's time (a joint outside ends it
/// `PATH_TOLERANCE_VIOLATED`), the goal tolerance from then on (all within: `SUCCESSFUL`;
/// still outside `goal_time_tolerance_s` later: `GOAL_TOLERANCE_VIOLATED`); on a violation
/// the controller holds the measured positions. The outcome is read with
/// `mpc_trajectory_status`.
///
/// `MPC_STATUS_OK` with its id in `id` (may be null), or a refusal — nothing changes — with
/// the `FollowJointTrajectory` code in `error_code` (may be null; `MPC_TRAJECTORY_SUCCESSFUL`
/// on success) and the message, naming the point, field and joint at fault, in `err`:
/// `MPC_STATUS_REFUSED` (a bad trajectory or tolerance: `INVALID_JOINTS`, `INVALID_GOAL`,
/// `OLD_HEADER_TIMESTAMP`; a negative or non-finite time is `INVALID_GOAL`; a tolerance of an
/// unknown joint, negative other than −1 or not finite is `INVALID_GOAL` naming e.g.
/// `path_tolerance[1].velocity`; trajectories unavailable in this configuration, or one that
/// cannot wait for its start yet — retry after a cycle — are `INVALID_GOAL` too),
/// `MPC_STATUS_WRONG_STATE` (not configured), `MPC_STATUS_INVALID_ARGUMENT` (a null writer, a
/// null array with a non-zero length, a null or non-UTF-8 name; code `INVALID_GOAL`). Not
/// real-time: it copies the points (allocating), `O(points·joints + joints²)` with
/// `O(tolerances·joints)`, and takes the writer's lock, which the real-time thread never
/// takes.
///
/// # Safety
/// `writer` null or live; `joint_names` null (with 0) or `joint_count` NUL-terminated strings;
/// `points` null (with 0) or `point_count` points whose arrays are null (with 0) or valid for
/// their lengths; `tolerances` null or valid, its arrays null (with 0) or valid for their
/// lengths and each name NUL-terminated; `id` null or one `uint64_t`; `error_code` null or one
/// `int32_t`; `err` null or `err_len` bytes.
#[no_mangle]
#[allow(clippy::too_many_arguments)] // the C signature: arrays with their lengths
pub unsafe extern "C" fn mpc_trajectory_set_with_tolerances(
    writer: *const MpcTrajectoryWriter,
    joint_names: *const *const c_char,
    joint_count: usize,
    points: *const MpcTrajectoryPoint,
    point_count: usize,
    start_time_s: f64,
    tolerances: *const MpcTrajectoryTolerances,
    id: *mut u64,
    error_code: *mut i32,
    err: *mut c_char,
    err_len: usize,
) -> MpcStatus {
    // SAFETY: forwarded contract.
    let done = unsafe {
        with_writer(writer, |w| {
            let trajectory =
                read_trajectory(joint_names, joint_count, points, point_count, start_time_s);
            Ok(trajectory.and_then(|t| {
                let tolerances = read_tolerances(tolerances)?;
                w.handle
                    .set_trajectory_with_tolerances(&t, &tolerances)
                    .map_err(|e| Refusal {
                        code: e.error_code().code(),
                        failure: e.into(),
                    })
            }))
        })
    };
    let (status, code, new_id) = match done {
        Ok(Ok(new_id)) => (MpcStatus::Ok, MPC_TRAJECTORY_SUCCESSFUL, new_id.0),
        Ok(Err(refusal)) => (report(err, err_len, refusal.failure), refusal.code, 0),
        Err(f) => (report(err, err_len, f), MPC_TRAJECTORY_INVALID_GOAL, 0),
    };
    // SAFETY: by contract, null or one value each.
    unsafe {
        if let Some(c) = error_code.as_mut() {
            *c = code;
        }
        if let Some(i) = id.as_mut() {
            *i = new_id;
        }
    }
    status
}

/// Stops the trajectory in force (and a waiting one): the controller holds the measured
/// positions of the cycle that takes the cancel, at rest; its outcome becomes `Cancelled`.
/// `MPC_STATUS_INVALID_ARGUMENT` for a null writer, `MPC_STATUS_WRONG_STATE` when not
/// configured, `MPC_STATUS_REFUSED` when trajectories are unavailable in this configuration.
/// No allocation (but for an error's message in `err`); takes the writer's lock: not for the
/// real-time thread.
///
/// # Safety
/// `writer` null or live; `err` null or `err_len` bytes.
#[no_mangle]
pub unsafe extern "C" fn mpc_trajectory_cancel(
    writer: *const MpcTrajectoryWriter,
    err: *mut c_char,
    err_len: usize,
) -> MpcStatus {
    // SAFETY: forwarded contract.
    let done = unsafe { with_writer(writer, |w| Ok(w.handle.cancel()?)) };
    match done {
        Ok(()) => MpcStatus::Ok,
        Err(f) => report(err, err_len, f),
    }
}

// The exported codes are the message's.
const _: () = {
    assert!(TrajectoryErrorCode::InvalidJoints as i32 == MPC_TRAJECTORY_INVALID_JOINTS);
    assert!(TrajectoryErrorCode::InvalidGoal as i32 == MPC_TRAJECTORY_INVALID_GOAL);
    assert!(TrajectoryErrorCode::OldHeaderTimestamp as i32 == MPC_TRAJECTORY_OLD_HEADER_TIMESTAMP);
    assert!(
        TrajectoryErrorCode::PathToleranceViolated as i32 == MPC_TRAJECTORY_PATH_TOLERANCE_VIOLATED
    );
    assert!(
        TrajectoryErrorCode::GoalToleranceViolated as i32 == MPC_TRAJECTORY_GOAL_TOLERANCE_VIOLATED
    );
    assert!(TrajectoryErrorCode::Successful as i32 == MPC_TRAJECTORY_SUCCESSFUL);
};
