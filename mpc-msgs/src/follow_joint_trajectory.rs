//! `control_msgs/action/FollowJointTrajectory`: the goal, result and feedback messages, and
//! the type hashes of the action and of the wrappers its services and topics carry
//! ([`action_hashes`]). ros2-client generates the wrappers themselves (`SendGoalRequest<G>`,
//! `GetResultResponse<R>`, `FeedbackMessage<F>`) around these types.

use super::control_msgs::{component_tolerance_def, joint_tolerance_def};
use super::multi_dof_trajectory::{joint_trajectory_deps, multi_dof_point_deps};
use super::{
    separator, Duration, Header, JointComponentTolerance, JointTolerance, JointTrajectory,
    JointTrajectoryPoint, MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint, RosMessage,
};
use crate::cdr::{CdrError, CdrReader, CdrWriter};
use serde::{Deserialize, Serialize};

/// The RIHS01 type hashes of the action and of its generated wrapper types, as rosidl
/// generates them for control_msgs 5.x (Jazzy), for the types without a struct here.
pub mod action_hashes {
    /// `control_msgs/action/FollowJointTrajectory`.
    pub const ACTION: &str =
        "RIHS01_738ebcb7a2d7cfa42f9f1001cc99ce3a4383d1cfe508015d9be8485e4b1c66f6";
    /// `FollowJointTrajectory_SendGoal_Request` (goal id and goal).
    pub const SEND_GOAL_REQUEST: &str =
        "RIHS01_179c93691f1f6d1d115881ff88c3917b7cc6eac2ba4bf56766cc7c4389e19ef1";
    /// `FollowJointTrajectory_SendGoal_Response` (accepted, stamp).
    pub const SEND_GOAL_RESPONSE: &str =
        "RIHS01_e6a48ba740ae254500129a877f0b071be8663a115da1a539b74599cc97921fbf";
    /// `FollowJointTrajectory_GetResult_Request` (goal id).
    pub const GET_RESULT_REQUEST: &str =
        "RIHS01_ecf7ea8463d3beec7084bca75216d0b01b87b6e1e4e09679bb26093041efcbe9";
    /// `FollowJointTrajectory_GetResult_Response` (status, result).
    pub const GET_RESULT_RESPONSE: &str =
        "RIHS01_08eefbaa146ce02ba45898d5e99160afd6c4c54a30d159aee0f2ca6035b1580f";
    /// `FollowJointTrajectory_FeedbackMessage` (goal id, feedback).
    pub const FEEDBACK_MESSAGE: &str =
        "RIHS01_80398fcb9674a79081a9906e2ccf0c804dd7cb15e22e362e606ee87186beab71";
}

/// `control_msgs/action/FollowJointTrajectory_Goal`: a trajectory and its tolerances.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct FollowJointTrajectoryGoal {
    /// The joint trajectory.
    pub trajectory: JointTrajectory,
    /// A multi-DOF trajectory (refused unless empty by controllers of single-DOF joints).
    pub multi_dof_trajectory: MultiDOFJointTrajectory,
    /// Per-joint tolerances while the trajectory runs.
    pub path_tolerance: Vec<JointTolerance>,
    /// Multi-DOF path tolerances.
    pub component_path_tolerance: Vec<JointComponentTolerance>,
    /// Per-joint tolerances at the end.
    pub goal_tolerance: Vec<JointTolerance>,
    /// Multi-DOF goal tolerances.
    pub component_goal_tolerance: Vec<JointComponentTolerance>,
    /// How long after the last point's time the goal tolerance may still be violated.
    pub goal_time_tolerance: Duration,
}

impl RosMessage for FollowJointTrajectoryGoal {
    const TYPE_NAME: &'static str = "control_msgs/action/FollowJointTrajectory_Goal";
    const DEFINITION: &'static str = concat!(
        "trajectory_msgs/JointTrajectory trajectory\n",
        "trajectory_msgs/MultiDOFJointTrajectory multi_dof_trajectory\n",
        "JointTolerance[] path_tolerance\nJointComponentTolerance[] component_path_tolerance\n",
        "JointTolerance[] goal_tolerance\nJointComponentTolerance[] component_goal_tolerance\n",
        "builtin_interfaces/Duration goal_time_tolerance\n",
        separator!(),
        "MSG: trajectory_msgs/JointTrajectory\n",
        "std_msgs/Header header\nstring[] joint_names\nJointTrajectoryPoint[] points\n",
        separator!(),
        joint_trajectory_deps!(),
        separator!(),
        "MSG: trajectory_msgs/MultiDOFJointTrajectory\n",
        "std_msgs/Header header\nstring[] joint_names\nMultiDOFJointTrajectoryPoint[] points\n",
        separator!(),
        multi_dof_point_deps!(),
        separator!(),
        "MSG: control_msgs/JointTolerance\n",
        joint_tolerance_def!(),
        separator!(),
        "MSG: control_msgs/JointComponentTolerance\n",
        component_tolerance_def!()
    );
    const TYPE_HASH: &'static str =
        "RIHS01_8a9060704b269608f5a340934cc26e66869dd14bdac29e2e7fd9ec8b9882d205";

    fn write_fields(&self, w: &mut CdrWriter<'_>) -> Result<(), CdrError> {
        self.trajectory.write_fields(w)?;
        self.multi_dof_trajectory.write_fields(w)?;
        write_tolerances(w, "path_tolerance", &self.path_tolerance)?;
        write_tolerances(
            w,
            "component_path_tolerance",
            &self.component_path_tolerance,
        )?;
        write_tolerances(w, "goal_tolerance", &self.goal_tolerance)?;
        write_tolerances(
            w,
            "component_goal_tolerance",
            &self.component_goal_tolerance,
        )?;
        self.goal_time_tolerance.write(w);
        Ok(())
    }

    fn read_fields(&mut self, r: &mut CdrReader<'_>) -> Result<(), CdrError> {
        self.trajectory.read_fields(r)?;
        self.multi_dof_trajectory.read_fields(r)?;
        let joint = JointTolerance::MIN_SIZE;
        let component = JointComponentTolerance::MIN_SIZE;
        r.sequence_into("path_tolerance", joint, &mut self.path_tolerance, |r, t| {
            t.read_fields(r)
        })?;
        r.sequence_into(
            "component_path_tolerance",
            component,
            &mut self.component_path_tolerance,
            |r, t| t.read_fields(r),
        )?;
        r.sequence_into("goal_tolerance", joint, &mut self.goal_tolerance, |r, t| {
            t.read_fields(r)
        })?;
        r.sequence_into(
            "component_goal_tolerance",
            component,
            &mut self.component_goal_tolerance,
            |r, t| t.read_fields(r),
        )?;
        self.goal_time_tolerance = Duration::read(r)?;
        Ok(())
    }
}

fn write_tolerances<T: RosMessage>(
    w: &mut CdrWriter<'_>,
    field: &'static str,
    tolerances: &[T],
) -> Result<(), CdrError> {
    w.sequence_len(field, tolerances.len())?;
    for t in tolerances {
        t.write_fields(w)?;
    }
    Ok(())
}

/// `control_msgs/action/FollowJointTrajectory_Result`: a code (the constants) and a message.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct FollowJointTrajectoryResult {
    /// [`SUCCESSFUL`](Self::SUCCESSFUL) or one of the failure codes.
    pub error_code: i32,
    /// Why, for a failure.
    pub error_string: String,
}

impl FollowJointTrajectoryResult {
    /// `SUCCESSFUL`.
    pub const SUCCESSFUL: i32 = 0;
    /// `INVALID_GOAL`.
    pub const INVALID_GOAL: i32 = -1;
    /// `INVALID_JOINTS`.
    pub const INVALID_JOINTS: i32 = -2;
    /// `OLD_HEADER_TIMESTAMP`.
    pub const OLD_HEADER_TIMESTAMP: i32 = -3;
    /// `PATH_TOLERANCE_VIOLATED`.
    pub const PATH_TOLERANCE_VIOLATED: i32 = -4;
    /// `GOAL_TOLERANCE_VIOLATED`.
    pub const GOAL_TOLERANCE_VIOLATED: i32 = -5;
}

impl RosMessage for FollowJointTrajectoryResult {
    const TYPE_NAME: &'static str = "control_msgs/action/FollowJointTrajectory_Result";
    const DEFINITION: &'static str = "int32 error_code\nint32 SUCCESSFUL=0\nint32 INVALID_GOAL=-1\nint32 INVALID_JOINTS=-2\nint32 OLD_HEADER_TIMESTAMP=-3\nint32 PATH_TOLERANCE_VIOLATED=-4\nint32 GOAL_TOLERANCE_VIOLATED=-5\nstring error_string\n";
    const TYPE_HASH: &'static str =
        "RIHS01_8002e99ed2c14c6faa522f2a93c26d744c5982f254f9e98ff9c6f19789bdb220";

    fn write_fields(&self, w: &mut CdrWriter<'_>) -> Result<(), CdrError> {
        w.i32(self.error_code);
        w.string("error_string", &self.error_string)
    }

    fn read_fields(&mut self, r: &mut CdrReader<'_>) -> Result<(), CdrError> {
        self.error_code = r.i32("error_code")?;
        r.string_into("error_string", &mut self.error_string)
    }
}

/// `control_msgs/action/FollowJointTrajectory_Feedback`: desired, actual and error per joint.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct FollowJointTrajectoryFeedback {
    /// The control cycle's time.
    pub header: Header,
    /// The joints, in the order of the points' values.
    pub joint_names: Vec<String>,
    /// The desired state.
    pub desired: JointTrajectoryPoint,
    /// The measured state.
    pub actual: JointTrajectoryPoint,
    /// Desired minus measured.
    pub error: JointTrajectoryPoint,
    /// Multi-DOF joints (none here).
    pub multi_dof_joint_names: Vec<String>,
    /// Multi-DOF desired.
    pub multi_dof_desired: MultiDOFJointTrajectoryPoint,
    /// Multi-DOF actual.
    pub multi_dof_actual: MultiDOFJointTrajectoryPoint,
    /// Multi-DOF error.
    pub multi_dof_error: MultiDOFJointTrajectoryPoint,
}

impl RosMessage for FollowJointTrajectoryFeedback {
    const TYPE_NAME: &'static str = "control_msgs/action/FollowJointTrajectory_Feedback";
    const DEFINITION: &'static str = concat!(
        "std_msgs/Header header\nstring[] joint_names\n",
        "trajectory_msgs/JointTrajectoryPoint desired\ntrajectory_msgs/JointTrajectoryPoint actual\n",
        "trajectory_msgs/JointTrajectoryPoint error\nstring[] multi_dof_joint_names\n",
        "trajectory_msgs/MultiDOFJointTrajectoryPoint multi_dof_desired\n",
        "trajectory_msgs/MultiDOFJointTrajectoryPoint multi_dof_actual\n",
        "trajectory_msgs/MultiDOFJointTrajectoryPoint multi_dof_error\n",
        separator!(),
        joint_trajectory_deps!(),
        separator!(),
        multi_dof_point_deps!()
    );
    const TYPE_HASH: &'static str =
        "RIHS01_3fd0aaecf71725121ae1ff7f01098a5e0da581e672be18a6b2c286cb43d96b49";

    fn write_fields(&self, w: &mut CdrWriter<'_>) -> Result<(), CdrError> {
        self.header.write(w)?;
        w.string_sequence("joint_names", &self.joint_names)?;
        for p in [&self.desired, &self.actual, &self.error] {
            p.write(w)?;
        }
        w.string_sequence("multi_dof_joint_names", &self.multi_dof_joint_names)?;
        for p in [
            &self.multi_dof_desired,
            &self.multi_dof_actual,
            &self.multi_dof_error,
        ] {
            p.write_fields(w)?;
        }
        Ok(())
    }

    fn read_fields(&mut self, r: &mut CdrReader<'_>) -> Result<(), CdrError> {
        self.header.read_into(r)?;
        r.string_sequence_into("joint_names", &mut self.joint_names)?;
        for p in [&mut self.desired, &mut self.actual, &mut self.error] {
            p.read_into(r)?;
        }
        r.string_sequence_into("multi_dof_joint_names", &mut self.multi_dof_joint_names)?;
        for p in [
            &mut self.multi_dof_desired,
            &mut self.multi_dof_actual,
            &mut self.multi_dof_error,
        ] {
            p.read_fields(r)?;
        }
        Ok(())
    }
}
