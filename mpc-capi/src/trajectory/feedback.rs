//! What the real-time side reports back about trajectories: the status (what runs, what
//! waits, how the latest ended) and the feedback's per-joint arrays (desired, actual,
//! error), copied into the caller's buffers without allocating — what an action server
//! publishes as feedback and result.

use super::{with_writer, MpcTrajectoryWriter};
use crate::status::{Failure, MpcStatus};
use mpc_controller::trajectory::{TrajectoryFeedback, TrajectoryOutcome};

/// How the latest ended trajectory ended.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MpcTrajectoryOutcome {
    /// No trajectory has ended yet.
    None = 0,
    /// Within the goal tolerance after its last point's time; its last point is held.
    Succeeded = 1,
    /// A joint left the path tolerance; the measured positions are held.
    PathToleranceViolated = 2,
    /// A joint still outside the goal tolerance after `goal_time`; the positions are held.
    GoalToleranceViolated = 3,
    /// A newer trajectory or reference took over.
    Replaced = 4,
    /// Cancelled (`mpc_trajectory_cancel`).
    Cancelled = 5,
}

/// The real-time side's latest trajectory state (`mpc_trajectory_status`).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct MpcTrajectoryStatus {
    /// The trajectory being executed (its id from `mpc_trajectory_set`), 0 = none.
    pub active_id: u64,
    /// A trajectory waiting for its start time, 0 = none.
    pub queued_id: u64,
    /// Holding (after a cancel, a violation, or the last point after success).
    pub holding: bool,
    /// The cycle's time minus the start of the trajectory in force, seconds.
    pub time_from_start_s: f64,
    /// The latest trajectory that ended, 0 = none.
    pub last_id: u64,
    /// How it ended.
    pub last_outcome: MpcTrajectoryOutcome,
    /// Its `FollowJointTrajectory` `error_code` (`Replaced`, `Cancelled`: `INVALID_GOAL`, as
    /// joint_trajectory_controller reports a preempted goal).
    pub last_error_code: i32,
    /// For a tolerance violation, the first joint outside, as its index in the `joints`
    /// parameter; −1 otherwise.
    pub last_joint: i32,
}

/// The caller's buffers for the feedback's per-joint values, each in the order of the
/// `joints` parameter (the controller's, whatever order the trajectory named them in). Each
/// pointer is null (skipped) or valid for `len` doubles; `len` must be at least the number of
/// joints (values beyond it are left alone).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct MpcTrajectoryFeedbackBuffers {
    /// Desired positions now (the trajectory sampled at this cycle, or the hold).
    pub desired_positions: *mut f64,
    /// Desired velocities now.
    pub desired_velocities: *mut f64,
    /// Desired accelerations now.
    pub desired_accelerations: *mut f64,
    /// Measured positions of the cycle.
    pub actual_positions: *mut f64,
    /// Measured velocities of the cycle.
    pub actual_velocities: *mut f64,
    /// Desired minus measured positions.
    pub error_positions: *mut f64,
    /// Desired minus measured velocities.
    pub error_velocities: *mut f64,
    /// Doubles each non-null pointer holds.
    pub len: usize,
}

fn outcome_of(o: Option<TrajectoryOutcome>) -> MpcTrajectoryOutcome {
    match o {
        None => MpcTrajectoryOutcome::None,
        Some(TrajectoryOutcome::Succeeded) => MpcTrajectoryOutcome::Succeeded,
        Some(TrajectoryOutcome::PathToleranceViolated { .. }) => {
            MpcTrajectoryOutcome::PathToleranceViolated
        }
        Some(TrajectoryOutcome::GoalToleranceViolated { .. }) => {
            MpcTrajectoryOutcome::GoalToleranceViolated
        }
        Some(TrajectoryOutcome::Replaced) => MpcTrajectoryOutcome::Replaced,
        Some(TrajectoryOutcome::Cancelled) => MpcTrajectoryOutcome::Cancelled,
    }
}

fn joint_of(o: Option<TrajectoryOutcome>) -> i32 {
    match o {
        Some(
            TrajectoryOutcome::PathToleranceViolated { joint }
            | TrajectoryOutcome::GoalToleranceViolated { joint },
        ) => i32::try_from(joint).unwrap_or(i32::MAX),
        _ => -1,
    }
}

fn status_of(f: &TrajectoryFeedback) -> MpcTrajectoryStatus {
    let last = f.last_outcome;
    let outcome = last.map(|(_, o)| o);
    MpcTrajectoryStatus {
        active_id: f.active.map_or(0, |i| i.0),
        queued_id: f.queued.map_or(0, |i| i.0),
        holding: f.holding,
        time_from_start_s: f.time_from_start,
        last_id: last.map_or(0, |(i, _)| i.0),
        last_outcome: outcome_of(outcome),
        last_error_code: outcome
            .map_or(super::MPC_TRAJECTORY_SUCCESSFUL, |o| o.error_code().code()),
        last_joint: joint_of(outcome),
    }
}

/// The real-time side's latest trajectory state into `out`: what runs, what waits, and how
/// the latest ended trajectory ended with its `FollowJointTrajectory` code — what an action
/// server reports as feedback and result. `MPC_STATUS_INVALID_ARGUMENT` for a null writer or
/// `out`, `MPC_STATUS_WRONG_STATE` when not configured or trajectories are unavailable.
/// Allocation-free (the writer's lock, never taken by the real-time thread).
///
/// # Safety
/// `writer` null or live; `out` null or valid for one write.
#[no_mangle]
pub unsafe extern "C" fn mpc_trajectory_status(
    writer: *const MpcTrajectoryWriter,
    out: *mut MpcTrajectoryStatus,
) -> MpcStatus {
    // SAFETY: forwarded contract.
    unsafe { mpc_trajectory_feedback_copy(writer, out, std::ptr::null()) }
}

/// The latest feedback of the real-time side, from one cycle: its status into `status` (null:
/// skipped) and its per-joint arrays into the caller's `buffers` (null: skipped; each null
/// array inside skipped). Refuses, writing nothing: `MPC_STATUS_INVALID_ARGUMENT` for a null
/// writer or for `status` and `buffers` both null, `MPC_STATUS_WRONG_STATE` when not
/// configured or trajectories are unavailable, `MPC_STATUS_BUFFER_TOO_SMALL` when
/// `buffers->len` is less than the number of joints. Before the first update after configure
/// the arrays are zeros. Allocation-free, O(joints); takes the writer's lock, which the
/// real-time thread never takes (call it from a feedback timer, not from `update()`).
///
/// # Safety
/// `writer` null or live; `status` null or valid for one write; `buffers` null or valid, each
/// of its non-null arrays valid for `len` writes.
#[no_mangle]
pub unsafe extern "C" fn mpc_trajectory_feedback_copy(
    writer: *const MpcTrajectoryWriter,
    status: *mut MpcTrajectoryStatus,
    buffers: *const MpcTrajectoryFeedbackBuffers,
) -> MpcStatus {
    // SAFETY: by contract.
    let buffers = unsafe { buffers.as_ref() };
    if status.is_null() && buffers.is_none() {
        return MpcStatus::InvalidArgument;
    }
    let copy = |w: &MpcTrajectoryWriter| {
        w.handle
            .with_feedback(|f| {
                if let Some(b) = buffers {
                    // SAFETY: forwarded contract.
                    unsafe { copy_arrays(f, b) }?;
                }
                // SAFETY: null or one writable value by contract.
                if let Some(s) = unsafe { status.as_mut() } {
                    *s = status_of(f);
                }
                Ok(())
            })
            .unwrap_or_else(|| {
                Err(Failure::fixed(
                    MpcStatus::WrongState,
                    "not configured, or trajectories are unavailable",
                ))
            })
    };
    // SAFETY: forwarded contract.
    let done = unsafe { with_writer(writer, copy) };
    match done {
        Ok(()) => MpcStatus::Ok,
        Err(f) => f.status,
    }
}

/// # Safety
/// Each non-null array of `b` is valid for `b.len` writes.
unsafe fn copy_arrays(
    f: &TrajectoryFeedback,
    b: &MpcTrajectoryFeedbackBuffers,
) -> Result<(), Failure> {
    let n = f.desired_positions.len();
    if b.len < n {
        return Err(Failure::fixed(
            MpcStatus::BufferTooSmall,
            "feedback buffers hold fewer values than the controller has joints",
        ));
    }
    let pairs = [
        (b.desired_positions, &f.desired_positions),
        (b.desired_velocities, &f.desired_velocities),
        (b.desired_accelerations, &f.desired_accelerations),
        (b.actual_positions, &f.actual_positions),
        (b.actual_velocities, &f.actual_velocities),
        (b.error_positions, &f.error_positions),
        (b.error_velocities, &f.error_velocities),
    ];
    for (out, values) in pairs {
        if !out.is_null() {
            // SAFETY: non-null and valid for `b.len ≥ n` writes by contract.
            unsafe { std::slice::from_raw_parts_mut(out, n) }.copy_from_slice(values);
        }
    }
    Ok(())
}
