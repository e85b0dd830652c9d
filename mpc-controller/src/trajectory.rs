//! Joint trajectories (`trajectory_msgs/JointTrajectory`, a `FollowJointTrajectory` goal)
//! with joint_trajectory_controller's rules, sampled onto the prediction grid every cycle, so
//! the MPC sees the trajectory ahead over its whole horizon.
//!
//! ```
//! use mpc_controller::trajectory::{JointTrajectory, TrajectoryPoint};
//! use mpc_controller::{LoanedInterfaces, MpcController};
//! use std::time::Duration;
//!
//! let mut c = MpcController::new();
//! c.on_init().unwrap();
//! c.load_parameters_yaml(r#"
//! joints: [j1]
//! solver: clarabel
//! prediction_horizon: 10
//! A_data: [1.0, 0.01, 0.0, 1.0]
//! B_data: [0.00005, 0.01]
//! Q_diag: [1000.0, 1.0]
//! R_diag: [0.01]
//! input_lower: [-20.0]
//! input_upper: [20.0]
//! "#, None).unwrap();
//! c.on_configure().unwrap();
//! let handle = c.trajectory_handle(); // Send + Sync: for an action server's thread
//! let mut x = [0.0, 0.0];
//! c.on_activate(&x, None).unwrap();
//! let point = |q: f64, s: f64| TrajectoryPoint {
//!     positions: vec![q],
//!     velocities: vec![0.0],
//!     time_from_start: Duration::from_secs_f64(s),
//!     ..Default::default()
//! };
//! let id = handle.set_trajectory(&JointTrajectory {
//!     joint_names: vec!["j1".into()],
//!     points: vec![point(0.2, 0.5), point(0.5, 1.0)],
//!     start_time: Duration::ZERO, // now
//! }).unwrap();
//! let mut u = [0.0];
//! for k in 0..200 {
//!     let time = Duration::from_millis(10 * k);
//!     let io = LoanedInterfaces { state: &x, command: &mut u };
//!     c.update(time, Duration::from_millis(10), io);
//!     x = [x[0] + 0.01 * x[1] + 0.00005 * u[0], x[1] + 0.01 * u[0]];
//! }
//! let fb = handle.feedback().unwrap();
//! assert_eq!(fb.last_outcome.map(|(i, o)| (i, o.error_code().code())), Some((id, 0)));
//! assert!((x[0] - 0.5).abs() < 0.01);
//! ```
//!
//! # The contract
//!
//! - **Shape** ([`JointTrajectory`]): joint names (the controller's `joints`, any order;
//!   with `allow_partial_joints_goal` a subset — the joints not named hold their reference at
//!   the trajectory's start), points with one position per name, velocities and
//!   accelerations optional (one per name or none; accelerations need velocities),
//!   `time_from_start` strictly increasing, the last point at rest, every value finite, at
//!   most `trajectory_max_points` points. A refusal ([`TrajectoryError`]) names the point
//!   and the field and maps to `FollowJointTrajectory`'s result codes
//!   ([`TrajectoryError::error_code`]); what was in force stays.
//! - **Time**: the controller's clock is the `time` argument of
//!   [`update`](crate::MpcController::update). `start_time` zero means the first `update()`
//!   that takes the trajectory; a trajectory that ends before the last cycle's time is
//!   refused (`OLD_HEADER_TIMESTAMP`).
//! - **Replacement** (joint_trajectory_controller's rule): a new trajectory replaces the
//!   remainder of the one in force from its start time. Starting now, it takes over at
//!   once; starting later, the one in force goes on until then and the new one waits (the
//!   prediction grid already sees it), starting from the old one's desired state at that
//!   time. One trajectory waits at a time: one starting after a waiting one is refused
//!   ([`TrajectoryError::QueueFull`]); so is one starting after a predecessor the real-time
//!   side has not taken yet ([`TrajectoryError::Busy`], within one cycle of the previous
//!   write). A raw reference written after a trajectory
//!   ([`ReferenceWriter`](crate::ReferenceWriter)) replaces it, and the other way round: the
//!   newer wins.
//! - **Sampling** (`interpolation_method`): before the first point, the segment from the
//!   state at the trajectory's start (measured, or with `interpolate_from_desired_state`
//!   the reference in force); between points the spline of the derivatives both ends give
//!   (`splines`: linear, cubic or quintic, module [`spline`]) or the next point's values
//!   (`none`); after the last point its positions at rest. Stage `k` of the horizon gets the
//!   sample at `t + T + k·dt` (`T` the expected period: the reference module's grid) as its
//!   reference state `[q1, v1, q2, v2, …]` — the state layout the `joints` parameter fixes.
//! - **Cancel** ([`TrajectoryHandle::cancel`]): hold the positions measured in the cycle
//!   that takes it, at rest.
//! - **Tolerances** ([`TrajectoryTolerances`], joint_trajectory_controller's semantics):
//!   the path tolerance from the start to the last point's time (and at the first sample),
//!   then the goal tolerance; all joints within it = `Succeeded`; still outside
//!   `goal_time` after the last point's time = `GoalToleranceViolated`; a path violation
//!   = `PathToleranceViolated`. On a violation the controller holds the measured positions.
//!   Evaluated in `update()`, read with [`TrajectoryHandle::feedback`].
//! - **Cost**: writing validates and copies into preallocated storage on the caller's
//!   thread; `update()` takes it wait-free and samples `N·joints` spline values
//!   (`O(log points)` each), allocation-free (tests/alloc_free.rs).
//!
//! Trajectories need joints (`joints` non-empty, state `[q, q̇]` per joint) and a
//! state-space reference (no output-space `C_data` reference); otherwise
//! [`TrajectoryError::Unavailable`].

mod channel;
mod message;
mod points;
pub(crate) mod runtime;
pub mod spline;

pub use channel::TrajectoryHandle;
pub(crate) use channel::{channel, TrajectoryShared};
pub use message::{
    JointTolerance, JointTrajectory, PointField, TrajectoryError, TrajectoryErrorCode,
    TrajectoryPoint, TrajectoryTolerances,
};

/// Names one trajectory written with [`TrajectoryHandle::set_trajectory`] (increasing).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct TrajectoryId(pub u64);

/// How a trajectory ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TrajectoryOutcome {
    /// Within the goal tolerance after its last point's time (`SUCCESSFUL`); its last point
    /// is held.
    Succeeded,
    /// A joint left the path tolerance (`PATH_TOLERANCE_VIOLATED`); the measured positions
    /// are held.
    PathToleranceViolated {
        /// The first joint outside, in controller order.
        joint: usize,
    },
    /// A joint still outside the goal tolerance `goal_time` after the last point's time
    /// (`GOAL_TOLERANCE_VIOLATED`); the measured positions are held.
    GoalToleranceViolated {
        /// The first joint outside, in controller order.
        joint: usize,
    },
    /// A newer trajectory or reference took over before it ended.
    Replaced,
    /// Cancelled ([`TrajectoryHandle::cancel`]).
    Cancelled,
}

impl TrajectoryOutcome {
    /// The `FollowJointTrajectory` result code (`Replaced` and `Cancelled`: `INVALID_GOAL`,
    /// which joint_trajectory_controller gives a preempted goal; an action server reports a
    /// cancel as cancelled, not with a code).
    pub fn error_code(self) -> TrajectoryErrorCode {
        match self {
            Self::Succeeded => TrajectoryErrorCode::Successful,
            Self::PathToleranceViolated { .. } => TrajectoryErrorCode::PathToleranceViolated,
            Self::GoalToleranceViolated { .. } => TrajectoryErrorCode::GoalToleranceViolated,
            Self::Replaced | Self::Cancelled => TrajectoryErrorCode::InvalidGoal,
        }
    }
}

/// What the real-time side publishes every cycle that reads a valid state: an action
/// server's feedback and `~/controller_state`. Per joint, in the controller's joint order
/// ([`TrajectoryHandle::joints`]). With no trajectory (or hold) in force the desired values
/// are the reference's first stage, accelerations 0.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TrajectoryFeedback {
    /// The cycle's `time` (s).
    pub time: f64,
    /// The trajectory being executed (tolerances checked, no outcome yet).
    pub active: Option<TrajectoryId>,
    /// A trajectory waiting for its start time.
    pub queued: Option<TrajectoryId>,
    /// Holding (a cancel, a violation, or the last point after success).
    pub holding: bool,
    /// `time` minus the start of the trajectory in force (s; 0 with none in force).
    pub time_from_start: f64,
    /// The latest trajectory that ended, and how.
    pub last_outcome: Option<(TrajectoryId, TrajectoryOutcome)>,
    /// Desired positions now.
    pub desired_positions: Vec<f64>,
    /// Desired velocities now.
    pub desired_velocities: Vec<f64>,
    /// Desired accelerations now.
    pub desired_accelerations: Vec<f64>,
    /// Measured positions.
    pub actual_positions: Vec<f64>,
    /// Measured velocities.
    pub actual_velocities: Vec<f64>,
    /// Desired minus measured positions.
    pub error_positions: Vec<f64>,
    /// Desired minus measured velocities.
    pub error_velocities: Vec<f64>,
}

impl TrajectoryFeedback {
    pub(crate) fn new(n: usize) -> Self {
        Self {
            desired_positions: vec![0.0; n],
            desired_velocities: vec![0.0; n],
            desired_accelerations: vec![0.0; n],
            actual_positions: vec![0.0; n],
            actual_velocities: vec![0.0; n],
            error_positions: vec![0.0; n],
            error_velocities: vec![0.0; n],
            ..Default::default()
        }
    }
}
