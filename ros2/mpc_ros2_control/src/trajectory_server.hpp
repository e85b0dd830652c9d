// Copyright 2026 The mpc-rs authors. Licensed under the Apache License, Version 2.0.
//
// The controller's planned-trajectory entry points, as joint_trajectory_controller serves them:
// the ~/joint_trajectory topic (trajectory_msgs/JointTrajectory) and the
// ~/follow_joint_trajectory action (control_msgs/action/FollowJointTrajectory). Trajectories and
// tolerances go to the library through its trajectory writer (mpc_trajectory_set_with_tolerances),
// which validates them and hands them to the real-time update() wait-free; goal outcomes and
// feedback are read back (mpc_trajectory_feedback_copy) on a timer of the executor. Nothing
// here runs on the real-time thread.

#ifndef MPC_ROS2_CONTROL__TRAJECTORY_SERVER_HPP_
#define MPC_ROS2_CONTROL__TRAJECTORY_SERVER_HPP_

#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "control_msgs/action/follow_joint_trajectory.hpp"
#include "rclcpp/rclcpp.hpp"
#include "rclcpp_action/rclcpp_action.hpp"
#include "rclcpp_lifecycle/lifecycle_node.hpp"
#include "trajectory_msgs/msg/joint_trajectory.hpp"

#include "mpc_capi.h"

namespace mpc_ros2_control
{

/// The topic, the action server and the goal monitor of one configured controller.
///
/// Goals: refused (`REJECT`) while the controller is not active, as joint_trajectory_controller
/// does; otherwise accepted and handed to the library, which checks them — a refusal aborts the
/// goal at once with the library's `error_code` (`INVALID_JOINTS`, `INVALID_GOAL`,
/// `OLD_HEADER_TIMESTAMP`) and message as `error_string`, so that a client learns why (where
/// joint_trajectory_controller rejects without a reason). An accepted goal replaces the one
/// in force (aborted `INVALID_GOAL`, "preempted"); a refused one leaves it running. The monitor,
/// at `monitor_rate_hz`, publishes feedback (desired, actual, error in the controller's joint
/// order) and ends the goal: `SUCCESSFUL`, `PATH_TOLERANCE_VIOLATED`, `GOAL_TOLERANCE_VIOLATED`
/// (naming the joint), or `INVALID_GOAL` when a ~/joint_trajectory message or a ~/reference
/// took over. A cancel makes the controller hold the measured position and ends the goal
/// canceled.
class TrajectoryServer
{
public:
  using FollowJointTrajectory = control_msgs::action::FollowJointTrajectory;
  using GoalHandle = rclcpp_action::ServerGoalHandle<FollowJointTrajectory>;

  /// Creates the topic, the action server and the monitor timer on `node`, and a trajectory
  /// writer on `handle` (configured; it must outlive this object). `joints` are the
  /// controller's, in the library's order; `is_active` says whether the controller runs.
  TrajectoryServer(
    const std::shared_ptr<rclcpp_lifecycle::LifecycleNode> & node, MpcHandle * handle,
    std::vector<std::string> joints, double monitor_rate_hz, std::function<bool()> is_active);
  ~TrajectoryServer();

  TrajectoryServer(const TrajectoryServer &) = delete;
  TrajectoryServer & operator=(const TrajectoryServer &) = delete;

  /// Ends the goal in force, if any, aborted with `INVALID_GOAL` and `why` (deactivation).
  void abort_active_goal(const std::string & why);

private:
  rclcpp_action::GoalResponse on_goal(
    const rclcpp_action::GoalUUID & uuid, std::shared_ptr<const FollowJointTrajectory::Goal> goal);
  rclcpp_action::CancelResponse on_cancel(std::shared_ptr<GoalHandle> goal_handle);
  void on_accepted(std::shared_ptr<GoalHandle> goal_handle);
  void on_topic(const trajectory_msgs::msg::JointTrajectory & msg);
  void monitor();

  /// What the library said of one trajectory.
  struct Sent
  {
    bool ok = false;
    std::uint64_t id = 0;
    std::int32_t code = 0;
    std::string error;
  };
  /// Checks what the C ABI does not carry (efforts, multi-DOF parts, component tolerances),
  /// then hands the trajectory and `goal`'s tolerances (null: none) to the library.
  Sent send(
    const trajectory_msgs::msg::JointTrajectory & trajectory,
    const FollowJointTrajectory::Goal * goal);
  /// Ends the active goal from the library's outcome of it.
  void finish(const MpcTrajectoryStatus & status);
  void publish_feedback(const MpcTrajectoryStatus & status);
  std::string joint_name(std::int32_t index) const;

  std::shared_ptr<rclcpp_lifecycle::LifecycleNode> node_;
  MpcTrajectoryWriter * writer_ = nullptr;
  std::vector<std::string> joints_;
  std::function<bool()> is_active_;

  // The executor may run the callbacks on several threads (ros2_control_node's is
  // multi-threaded); deactivation runs on controller_manager's service thread.
  std::mutex mutex_;
  std::shared_ptr<GoalHandle> active_goal_;
  std::uint64_t active_id_ = 0;
  std::shared_ptr<FollowJointTrajectory::Feedback> feedback_;
  std::vector<double> desired_q_, desired_v_, desired_a_, actual_q_, actual_v_, error_q_, error_v_;

  rclcpp::Subscription<trajectory_msgs::msg::JointTrajectory>::SharedPtr subscription_;
  rclcpp_action::Server<FollowJointTrajectory>::SharedPtr action_server_;
  rclcpp::TimerBase::SharedPtr timer_;
};

}  // namespace mpc_ros2_control

#endif  // MPC_ROS2_CONTROL__TRAJECTORY_SERVER_HPP_
