//! The trajectory as a caller hands it (joint names, points), its errors with the result
//! codes of `control_msgs/action/FollowJointTrajectory`, and its tolerances.

use std::fmt;
use std::time::Duration;
use thiserror::Error;

/// A joint trajectory, as `trajectory_msgs/JointTrajectory`: the joints it moves, by name, in
/// any order, and its points.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct JointTrajectory {
    /// The joints, by the names of the controller's `joints` parameter, in the order of every
    /// point's values. All of them, or a subset with `allow_partial_joints_goal`.
    pub joint_names: Vec<String>,
    /// The points, `time_from_start` strictly increasing.
    pub points: Vec<TrajectoryPoint>,
    /// When the trajectory starts, on the clock of the `time` argument of
    /// [`update`](crate::MpcController::update) (the header stamp); zero = at the first
    /// `update()` that takes it ("now").
    pub start_time: Duration,
}

/// One point, as `trajectory_msgs/JointTrajectoryPoint` (without efforts: the MPC decides
/// the effort).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TrajectoryPoint {
    /// One position per joint name (rad or m).
    pub positions: Vec<f64>,
    /// One velocity per joint name, or empty (not given).
    pub velocities: Vec<f64>,
    /// One acceleration per joint name, or empty (not given; needs velocities).
    pub accelerations: Vec<f64>,
    /// When the point is to be reached, after the trajectory's start.
    pub time_from_start: Duration,
}

/// The tolerance of one joint, as `control_msgs/JointTolerance`: for each of position,
/// velocity and acceleration, `> 0` a bound on `|desired − actual|`, `0` or `−1` none.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct JointTolerance {
    /// The joint, by name.
    pub name: String,
    /// Position bound (> 0), or 0 / −1: none.
    pub position: f64,
    /// Velocity bound (> 0), or 0 / −1: none.
    pub velocity: f64,
    /// Acceleration bound (> 0), or 0 / −1: none. The measured acceleration is not read
    /// (no acceleration state interface), so its error counts as zero.
    pub acceleration: f64,
}

/// The tolerances of one trajectory, as a `FollowJointTrajectory` goal carries them. Joints
/// not listed have none; the default (all empty, zero) checks nothing and ends the trajectory
/// `Succeeded` once its last point's time has passed.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TrajectoryTolerances {
    /// Checked from the start until the last point's time (`PATH_TOLERANCE_VIOLATED`).
    pub path: Vec<JointTolerance>,
    /// Checked from the last point's time on: all within = `SUCCESSFUL`.
    pub goal: Vec<JointTolerance>,
    /// How long after the last point's time the goal tolerance may still be outside
    /// (`GOAL_TOLERANCE_VIOLATED` after it); zero = wait indefinitely (as
    /// joint_trajectory_controller).
    pub goal_time: Duration,
}

/// The result codes of `control_msgs/action/FollowJointTrajectory` (`error_code`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(i32)]
pub enum TrajectoryErrorCode {
    /// `SUCCESSFUL`.
    Successful = 0,
    /// `INVALID_GOAL`.
    InvalidGoal = -1,
    /// `INVALID_JOINTS`.
    InvalidJoints = -2,
    /// `OLD_HEADER_TIMESTAMP`.
    OldHeaderTimestamp = -3,
    /// `PATH_TOLERANCE_VIOLATED`.
    PathToleranceViolated = -4,
    /// `GOAL_TOLERANCE_VIOLATED`.
    GoalToleranceViolated = -5,
}

impl TrajectoryErrorCode {
    /// The `int32` of the message.
    pub fn code(self) -> i32 {
        self as i32
    }
}

/// Which values of a point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PointField {
    /// `positions`.
    Positions,
    /// `velocities`.
    Velocities,
    /// `accelerations`.
    Accelerations,
}

impl fmt::Display for PointField {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Positions => "positions",
            Self::Velocities => "velocities",
            Self::Accelerations => "accelerations",
        })
    }
}

/// Why a trajectory (or a cancel) was refused. Nothing changes: what was in force stays.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TrajectoryError {
    /// The controller is not configured.
    #[error("trajectory rejected: the controller is not configured yet")]
    NotConfigured,
    /// This configuration takes no trajectories.
    #[error("trajectory rejected: {reason}")]
    Unavailable {
        /// Why (no joints, output-space reference, `trajectory_max_points: 0`).
        reason: &'static str,
    },
    /// `joint_names` is empty.
    #[error("trajectory rejected: joint_names is empty")]
    NoJoints,
    /// `points` is empty.
    #[error("trajectory rejected: it has no points")]
    NoPoints,
    /// More points than `trajectory_max_points`.
    #[error("trajectory rejected: {got} points, but trajectory_max_points is {capacity}")]
    TooManyPoints {
        /// Points given.
        got: usize,
        /// The capacity.
        capacity: usize,
    },
    /// A name that is not one of the controller's joints.
    #[error("trajectory rejected: joint_names[{index}] `{name}` is not one of the controller's joints ({known})")]
    UnknownJoint {
        /// Index in `joint_names`.
        index: usize,
        /// The name.
        name: String,
        /// The controller's joints, comma-separated.
        known: String,
    },
    /// A name listed twice.
    #[error("trajectory rejected: joint_names[{index}] `{name}` is listed twice")]
    DuplicateJoint {
        /// Index of the second occurrence.
        index: usize,
        /// The name.
        name: String,
    },
    /// Not every joint, and partial goals are not allowed.
    #[error(
        "trajectory rejected: joints {missing} are missing (allow_partial_joints_goal is false)"
    )]
    MissingJoints {
        /// The missing joints, comma-separated.
        missing: String,
    },
    /// A field of a point with the wrong number of values.
    #[error("trajectory rejected: points[{point}].{field} has {got} values, expected {expected} (one per joint name{})", if *.field == PointField::Positions { "" } else { ", or none" })]
    WrongLength {
        /// Point index.
        point: usize,
        /// The field.
        field: PointField,
        /// Values expected (the number of joint names).
        expected: usize,
        /// Values given.
        got: usize,
    },
    /// A NaN or infinite value.
    #[error("trajectory rejected: points[{point}].{field}[{index}] (joint `{joint}`) is not finite ({value})")]
    NonFinite {
        /// Point index.
        point: usize,
        /// The field.
        field: PointField,
        /// Index in the field (the joint name's index).
        index: usize,
        /// The joint.
        joint: String,
        /// The value.
        value: f64,
    },
    /// Accelerations without velocities: no spline has that form.
    #[error("trajectory rejected: points[{point}] gives accelerations without velocities")]
    AccelerationsWithoutVelocities {
        /// Point index.
        point: usize,
    },
    /// `time_from_start` not strictly increasing.
    #[error("trajectory rejected: points[{point}].time_from_start ({time:?}) is not after points[{}].time_from_start ({previous:?})", .point - 1)]
    NonMonotonic {
        /// Point index.
        point: usize,
        /// The previous point's time.
        previous: Duration,
        /// This point's time.
        time: Duration,
    },
    /// The last point moves: the hold after the end would jump.
    #[error(
        "trajectory rejected: the last point's velocity of joint `{joint}` is {value}, not zero"
    )]
    NonZeroFinalVelocity {
        /// The joint.
        joint: String,
        /// The velocity.
        value: f64,
    },
    /// A start time given and the whole trajectory before the controller's current time.
    #[error("trajectory rejected: it starts at {start:?} and ends at {end:?}, before the controller's time {now:?}")]
    EndsInThePast {
        /// Start time.
        start: Duration,
        /// Start time plus the last point's time.
        end: Duration,
        /// The controller's time (last `update()`).
        now: Duration,
    },
    /// A tolerance that is negative (other than −1), not finite, or of an unknown joint.
    #[error("trajectory rejected: {field}: {message}")]
    InvalidTolerance {
        /// E.g. `path_tolerance[1].velocity`.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// The previous trajectory has not reached `update()` yet and this one would not replace
    /// it whole (a later start); retry after a cycle.
    #[error("trajectory rejected: the previous trajectory has not been taken by update() yet and this one starts after it; retry after one control cycle")]
    Busy,
    /// A trajectory with a later start is already waiting for its start time: one waits at a
    /// time.
    #[error("trajectory rejected: a trajectory waits to start at {queued:?}; this one starts later ({start:?}) and only one trajectory may wait at a time")]
    QueueFull {
        /// The waiting trajectory's start.
        queued: Duration,
        /// This one's start.
        start: Duration,
    },
}

impl TrajectoryError {
    /// The `FollowJointTrajectory` result code for this refusal (`INVALID_JOINTS` for joint
    /// names, `OLD_HEADER_TIMESTAMP` for a trajectory in the past, else `INVALID_GOAL`).
    pub fn error_code(&self) -> TrajectoryErrorCode {
        match self {
            Self::NoJoints
            | Self::UnknownJoint { .. }
            | Self::DuplicateJoint { .. }
            | Self::MissingJoints { .. } => TrajectoryErrorCode::InvalidJoints,
            Self::EndsInThePast { .. } => TrajectoryErrorCode::OldHeaderTimestamp,
            _ => TrajectoryErrorCode::InvalidGoal,
        }
    }
}
