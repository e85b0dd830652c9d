//! A `FollowJointTrajectory` goal's tolerances (`path_tolerance`, `goal_tolerance`,
//! `goal_time_tolerance`) as the C caller hands them, copied into the controller's type.

use super::{seconds, Refusal};
use crate::handle::c_str;
use crate::status::{Failure, MpcStatus};
use mpc_controller::trajectory::{JointTolerance, TrajectoryTolerances};
use std::ffi::c_char;

/// The tolerance of one joint, as `control_msgs/JointTolerance`: for each of position,
/// velocity and acceleration, `> 0` bounds `|desired − actual|`, `0` or `−1` means none (any
/// other negative value, or a non-finite one, is refused naming the field).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct MpcJointTolerance {
    /// The joint, by a name of the `joints` parameter (NUL-terminated UTF-8).
    pub name: *const c_char,
    /// Position bound (rad or m), or 0 / −1: none.
    pub position: f64,
    /// Velocity bound, or 0 / −1: none.
    pub velocity: f64,
    /// Acceleration bound, or 0 / −1: none (the measured acceleration is not read, so its
    /// error counts as zero).
    pub acceleration: f64,
}

/// A goal's tolerances. Joints not listed have none; all empty with `goal_time_tolerance_s`
/// 0 checks nothing (the trajectory ends `SUCCESSFUL` at its last point's time).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct MpcTrajectoryTolerances {
    /// Checked from the start until the last point's time (`PATH_TOLERANCE_VIOLATED`); null
    /// with `path_len` 0: none.
    pub path: *const MpcJointTolerance,
    /// Entries at `path`.
    pub path_len: usize,
    /// Checked from the last point's time on: all within ends the trajectory `SUCCESSFUL`;
    /// null with `goal_len` 0: none.
    pub goal: *const MpcJointTolerance,
    /// Entries at `goal`.
    pub goal_len: usize,
    /// How long after the last point's time the goal tolerance may still be outside
    /// (`GOAL_TOLERANCE_VIOLATED` after it), seconds ≥ 0; 0 = wait indefinitely, as
    /// joint_trajectory_controller does.
    pub goal_time_tolerance_s: f64,
}

/// Copies the caller's tolerances (null = none) into the controller's type. Allocates: not a
/// real-time call. The values themselves are checked by the controller.
///
/// # Safety
/// `tolerances` null or valid, its arrays null (with 0) or valid for their lengths, each
/// name a NUL-terminated string.
pub(super) unsafe fn read_tolerances(
    tolerances: *const MpcTrajectoryTolerances,
) -> Result<TrajectoryTolerances, Refusal> {
    // SAFETY: by contract.
    let Some(t) = (unsafe { tolerances.as_ref() }) else {
        return Ok(TrajectoryTolerances::default());
    };
    Ok(TrajectoryTolerances {
        // SAFETY: forwarded contract.
        path: unsafe { joint_tolerances(t.path, t.path_len, "path_tolerance") }?,
        // SAFETY: forwarded contract.
        goal: unsafe { joint_tolerances(t.goal, t.goal_len, "goal_tolerance") }?,
        goal_time: seconds("goal_time_tolerance", t.goal_time_tolerance_s)?,
    })
}

/// # Safety
/// `entries` null (with `len == 0`) or valid for `len` reads, each name NUL-terminated.
unsafe fn joint_tolerances(
    entries: *const MpcJointTolerance,
    len: usize,
    field: &'static str,
) -> Result<Vec<JointTolerance>, Refusal> {
    if len == 0 {
        return Ok(Vec::new());
    }
    if entries.is_null() {
        return Err(Refusal::argument(Failure::text(
            MpcStatus::InvalidArgument,
            format!("{field} is null with {len} entries"),
        )));
    }
    // SAFETY: non-null and `len` entries by contract.
    let given = unsafe { std::slice::from_raw_parts(entries, len) };
    let mut out = Vec::with_capacity(len);
    for (i, e) in given.iter().enumerate() {
        // SAFETY: a NUL-terminated string or null by contract.
        let name = unsafe { c_str(e.name, "name") }.map_err(|f| {
            Refusal::argument(Failure::text(
                f.status,
                format!("{field}[{i}].{}", f.message()),
            ))
        })?;
        out.push(JointTolerance {
            name: name.to_string(),
            position: e.position,
            velocity: e.velocity,
            acceleration: e.acceleration,
        });
    }
    Ok(out)
}
