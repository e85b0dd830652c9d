//! `ros2_client::Message` for the message types (feature `ros2-client`), so that ros2-client
//! publishes and subscribes them directly; it serialises them with their serde derives.

use crate::{Float64MultiArray, JointState, JointTrajectory, Path, PoseStamped};
use ros2_client::{Message, MessageTypeName};

impl Message for Float64MultiArray {}
impl Message for JointState {}
impl Message for JointTrajectory {}
impl Message for PoseStamped {}
impl Message for Path {}

impl PoseStamped {
    /// The ROS type name, `geometry_msgs/msg/PoseStamped`, as ros2-client's topics take it.
    pub fn type_name() -> MessageTypeName {
        MessageTypeName::new("geometry_msgs", "PoseStamped")
    }
}

impl Path {
    /// The ROS type name, `nav_msgs/msg/Path`, as ros2-client's topics take it.
    pub fn type_name() -> MessageTypeName {
        MessageTypeName::new("nav_msgs", "Path")
    }
}

impl Float64MultiArray {
    /// The ROS type name, `std_msgs/msg/Float64MultiArray`, as ros2-client's topics take it.
    pub fn type_name() -> MessageTypeName {
        MessageTypeName::new("std_msgs", "Float64MultiArray")
    }
}

impl JointState {
    /// The ROS type name, `sensor_msgs/msg/JointState`, as ros2-client's topics take it.
    pub fn type_name() -> MessageTypeName {
        MessageTypeName::new("sensor_msgs", "JointState")
    }
}

impl JointTrajectory {
    /// The ROS type name, `trajectory_msgs/msg/JointTrajectory`, as ros2-client's topics take
    /// it.
    pub fn type_name() -> MessageTypeName {
        MessageTypeName::new("trajectory_msgs", "JointTrajectory")
    }
}

impl Message for crate::JointTrajectoryControllerState {}
impl Message for crate::FollowJointTrajectoryGoal {}
impl Message for crate::FollowJointTrajectoryResult {}
impl Message for crate::FollowJointTrajectoryFeedback {}

impl crate::JointTrajectoryControllerState {
    /// The ROS type name, `control_msgs/msg/JointTrajectoryControllerState`, as ros2-client's
    /// topics take it.
    pub fn type_name() -> MessageTypeName {
        MessageTypeName::new("control_msgs", "JointTrajectoryControllerState")
    }
}

impl crate::FollowJointTrajectoryGoal {
    /// The action's type name, `control_msgs/action/FollowJointTrajectory`, as ros2-client's
    /// action servers and clients take it (it derives the wrappers' DDS type names).
    pub fn action_type_name() -> ros2_client::ActionTypeName {
        ros2_client::ActionTypeName::new("control_msgs", "FollowJointTrajectory")
    }
}
