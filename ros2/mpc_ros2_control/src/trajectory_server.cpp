// Copyright 2026 The mpc-rs authors. Licensed under the Apache License, Version 2.0.

#include "trajectory_server.hpp"

#include <array>
#include <chrono>
#include <utility>

namespace mpc_ros2_control
{
namespace
{

using FollowJointTrajectory = control_msgs::action::FollowJointTrajectory;
using Result = FollowJointTrajectory::Result;

constexpr std::size_t kErrLen = 1024;
// A trajectory streamed faster than the executor runs arrives whole (as ~/reference).
constexpr std::size_t kTopicQueueDepth = 100;

double seconds(const builtin_interfaces::msg::Duration & d)
{
  return static_cast<double>(d.sec) + 1e-9 * static_cast<double>(d.nanosec);
}

double seconds(const builtin_interfaces::msg::Time & t)
{
  return static_cast<double>(t.sec) + 1e-9 * static_cast<double>(t.nanosec);
}

std::shared_ptr<Result> result(std::int32_t code, const std::string & text)
{
  auto r = std::make_shared<Result>();
  r->error_code = code;
  r->error_string = text;
  return r;
}

/// The goal's tolerances as the C ABI takes them; they point into `goal`, which must outlive
/// the returned value's use.
struct Tolerances
{
  std::vector<MpcJointTolerance> path, goal;
  MpcTrajectoryTolerances c{};

  explicit Tolerances(const FollowJointTrajectory::Goal & g)
  {
    for (const auto & t : g.path_tolerance) {
      path.push_back(MpcJointTolerance{t.name.c_str(), t.position, t.velocity, t.acceleration});
    }
    for (const auto & t : g.goal_tolerance) {
      goal.push_back(MpcJointTolerance{t.name.c_str(), t.position, t.velocity, t.acceleration});
    }
    c = MpcTrajectoryTolerances{
      path.data(), path.size(), goal.data(), goal.size(), seconds(g.goal_time_tolerance)};
  }
  // `c` points into this object's vectors.
  Tolerances(const Tolerances &) = delete;
  Tolerances & operator=(const Tolerances &) = delete;
};

void resize_point(trajectory_msgs::msg::JointTrajectoryPoint & p, std::size_t n)
{
  p.positions.assign(n, 0.0);
  p.velocities.assign(n, 0.0);
  p.accelerations.assign(n, 0.0);
}

}  // namespace

TrajectoryServer::TrajectoryServer(
  const std::shared_ptr<rclcpp_lifecycle::LifecycleNode> & node, MpcHandle * handle,
  std::vector<std::string> joints, double monitor_rate_hz, std::function<bool()> is_active)
: node_(node),
  writer_(mpc_trajectory_writer_new(handle)),
  joints_(std::move(joints)),
  is_active_(std::move(is_active)),
  feedback_(std::make_shared<FollowJointTrajectory::Feedback>())
{
  const std::size_t n = joints_.size();
  for (auto * v : {&desired_q_, &desired_v_, &desired_a_, &actual_q_, &actual_v_, &error_q_,
      &error_v_})
  {
    v->assign(n, 0.0);
  }
  feedback_->joint_names = joints_;
  resize_point(feedback_->desired, n);
  resize_point(feedback_->actual, n);
  resize_point(feedback_->error, n);

  subscription_ = node_->create_subscription<trajectory_msgs::msg::JointTrajectory>(
    "~/joint_trajectory", rclcpp::QoS(rclcpp::KeepLast(kTopicQueueDepth)).reliable(),
    [this](const std::shared_ptr<const trajectory_msgs::msg::JointTrajectory> msg) {
      on_topic(*msg);
    });
  action_server_ = rclcpp_action::create_server<FollowJointTrajectory>(
    node_->get_node_base_interface(), node_->get_node_clock_interface(),
    node_->get_node_logging_interface(), node_->get_node_waitables_interface(),
    std::string(node_->get_name()) + "/follow_joint_trajectory",
    [this](const rclcpp_action::GoalUUID & uuid,
    std::shared_ptr<const FollowJointTrajectory::Goal> goal) {return on_goal(uuid, goal);},
    [this](std::shared_ptr<GoalHandle> gh) {return on_cancel(gh);},
    [this](std::shared_ptr<GoalHandle> gh) {on_accepted(gh);});
  const auto period = std::chrono::duration<double>(1.0 / monitor_rate_hz);
  timer_ = node_->create_wall_timer(
    std::chrono::duration_cast<std::chrono::nanoseconds>(period), [this] {monitor();});
}

TrajectoryServer::~TrajectoryServer()
{
  timer_.reset();
  action_server_.reset();
  subscription_.reset();
  mpc_trajectory_writer_free(writer_);
}

// ------------------------------------------------------------------------------ goals

rclcpp_action::GoalResponse TrajectoryServer::on_goal(
  const rclcpp_action::GoalUUID &, std::shared_ptr<const FollowJointTrajectory::Goal>)
{
  if (!is_active_()) {
    RCLCPP_ERROR(node_->get_logger(), "goal rejected: the controller is not active");
    return rclcpp_action::GoalResponse::REJECT;
  }
  return rclcpp_action::GoalResponse::ACCEPT_AND_EXECUTE;
}

void TrajectoryServer::on_accepted(std::shared_ptr<GoalHandle> goal_handle)
{
  std::lock_guard<std::mutex> lock(mutex_);
  const auto goal = goal_handle->get_goal();
  const Sent sent = send(goal->trajectory, goal.get());
  if (!sent.ok) {
    RCLCPP_WARN(
      node_->get_logger(), "goal aborted (error_code %d): %s", sent.code, sent.error.c_str());
    goal_handle->abort(result(sent.code, sent.error));
    return;  // the goal in force, if any, continues
  }
  if (active_goal_ != nullptr && active_goal_->is_active()) {
    active_goal_->abort(
      result(Result::INVALID_GOAL, "Current goal preempted by new incoming action."));
  }
  active_goal_ = goal_handle;
  active_id_ = sent.id;
}

rclcpp_action::CancelResponse TrajectoryServer::on_cancel(std::shared_ptr<GoalHandle> goal_handle)
{
  std::lock_guard<std::mutex> lock(mutex_);
  if (goal_handle == active_goal_) {
    std::array<char, kErrLen> err{};
    // Hold where the arm is; the monitor then reports the goal canceled.
    const MpcStatus s = mpc_trajectory_cancel(writer_, err.data(), err.size());
    if (s != MPC_STATUS_OK) {
      RCLCPP_ERROR(node_->get_logger(), "cancel failed: %s", err.data());
      return rclcpp_action::CancelResponse::REJECT;
    }
  }
  return rclcpp_action::CancelResponse::ACCEPT;
}

void TrajectoryServer::abort_active_goal(const std::string & why)
{
  std::lock_guard<std::mutex> lock(mutex_);
  if (active_goal_ != nullptr && active_goal_->is_active()) {
    active_goal_->abort(result(Result::INVALID_GOAL, why));
  }
  active_goal_.reset();
}

// ------------------------------------------------------------------------------ the topic

void TrajectoryServer::on_topic(const trajectory_msgs::msg::JointTrajectory & msg)
{
  std::lock_guard<std::mutex> lock(mutex_);
  const Sent sent = send(msg, nullptr);
  if (!sent.ok) {
    RCLCPP_WARN(
      node_->get_logger(), "~/joint_trajectory: refused (error_code %d): %s", sent.code,
      sent.error.c_str());
  }
}

// ------------------------------------------------------------------------------ to the library

TrajectoryServer::Sent TrajectoryServer::send(
  const trajectory_msgs::msg::JointTrajectory & trajectory,
  const FollowJointTrajectory::Goal * goal)
{
  Sent sent;
  sent.code = Result::INVALID_GOAL;
  for (std::size_t i = 0; i < trajectory.points.size(); ++i) {
    if (!trajectory.points[i].effort.empty()) {
      sent.error = "trajectory rejected: points[" + std::to_string(i) +
        "].effort is given; the MPC computes the efforts (leave it empty)";
      return sent;
    }
  }
  if (goal != nullptr) {
    // As the DDS node refuses them: the controller moves single-DOF joints only.
    const auto & multi = goal->multi_dof_trajectory;
    if (!multi.joint_names.empty() || !multi.points.empty()) {
      sent.code = Result::INVALID_JOINTS;
      sent.error = "goal rejected: multi_dof_trajectory has " +
        std::to_string(multi.joint_names.size()) + " joints and " +
        std::to_string(multi.points.size()) +
        " points; this controller moves single-DOF joints only, leave it empty";
      return sent;
    }
    for (const auto & [field, list] : {
        std::pair{"component_path_tolerance", &goal->component_path_tolerance},
        std::pair{"component_goal_tolerance", &goal->component_goal_tolerance}})
    {
      if (!list->empty()) {
        sent.code = Result::INVALID_JOINTS;
        sent.error = std::string("goal rejected: ") + field + "[0] names multi-DOF joint `" +
          list->front().joint_name + "`; this controller has single-DOF joints only, leave " +
          field + " empty";
        return sent;
      }
    }
  }
  std::vector<const char *> names;
  for (const auto & name : trajectory.joint_names) {
    names.push_back(name.c_str());
  }
  std::vector<MpcTrajectoryPoint> points;
  for (const auto & p : trajectory.points) {
    points.push_back(MpcTrajectoryPoint{
        p.positions.data(), p.positions.size(), p.velocities.data(), p.velocities.size(),
        p.accelerations.data(), p.accelerations.size(), seconds(p.time_from_start)});
  }
  std::unique_ptr<Tolerances> tolerances;
  if (goal != nullptr) {
    tolerances = std::make_unique<Tolerances>(*goal);
  }
  std::array<char, kErrLen> err{};
  const MpcStatus s = mpc_trajectory_set_with_tolerances(
    writer_, names.data(), names.size(), points.data(), points.size(),
    seconds(trajectory.header.stamp), tolerances ? &tolerances->c : nullptr, &sent.id, &sent.code,
    err.data(), err.size());
  sent.ok = s == MPC_STATUS_OK;
  sent.error = err.data();
  return sent;
}

// ------------------------------------------------------------------------------ the monitor

void TrajectoryServer::monitor()
{
  std::lock_guard<std::mutex> lock(mutex_);
  if (active_goal_ == nullptr) {
    return;
  }
  if (!active_goal_->is_active()) {  // ended elsewhere (preempted)
    active_goal_.reset();
    return;
  }
  if (active_goal_->is_canceling()) {
    active_goal_->canceled(result(Result::SUCCESSFUL, "Goal canceled; holding position."));
    active_goal_.reset();
    return;
  }
  MpcTrajectoryStatus status{};
  MpcTrajectoryFeedbackBuffers buffers{
    desired_q_.data(), desired_v_.data(), desired_a_.data(), actual_q_.data(), actual_v_.data(),
    error_q_.data(), error_v_.data(), joints_.size()};
  if (mpc_trajectory_feedback_copy(writer_, &status, &buffers) != MPC_STATUS_OK) {
    return;
  }
  if (status.last_id == active_id_) {
    finish(status);
  } else if (status.active_id == active_id_) {
    publish_feedback(status);
  }  // else: update() has not taken it yet
}

void TrajectoryServer::finish(const MpcTrajectoryStatus & status)
{
  const std::string joint = joint_name(status.last_joint);
  switch (status.last_outcome) {
    case MPC_TRAJECTORY_OUTCOME_SUCCEEDED:
      active_goal_->succeed(result(Result::SUCCESSFUL, "Goal successfully reached!"));
      break;
    case MPC_TRAJECTORY_OUTCOME_PATH_TOLERANCE_VIOLATED:
      active_goal_->abort(result(
          Result::PATH_TOLERANCE_VIOLATED,
          "Aborted due to path tolerance violation (joint " + joint + ")"));
      break;
    case MPC_TRAJECTORY_OUTCOME_GOAL_TOLERANCE_VIOLATED:
      active_goal_->abort(result(
          Result::GOAL_TOLERANCE_VIOLATED,
          "Aborted due to goal_time_tolerance exceeded (joint " + joint + ")"));
      break;
    case MPC_TRAJECTORY_OUTCOME_CANCELLED:  // a cancel the action server did not see
    case MPC_TRAJECTORY_OUTCOME_REPLACED:
    case MPC_TRAJECTORY_OUTCOME_NONE:
      active_goal_->abort(result(
          Result::INVALID_GOAL,
          "Current goal preempted by a newer trajectory or reference."));
      break;
  }
  RCLCPP_INFO(
    node_->get_logger(), "goal ended: error_code %d", static_cast<int>(status.last_error_code));
  active_goal_.reset();
}

void TrajectoryServer::publish_feedback(const MpcTrajectoryStatus & status)
{
  FollowJointTrajectory::Feedback & f = *feedback_;
  f.header.stamp = node_->now();
  const auto from_start = rclcpp::Duration::from_seconds(status.time_from_start_s);
  f.desired.positions = desired_q_;
  f.desired.velocities = desired_v_;
  f.desired.accelerations = desired_a_;
  f.desired.time_from_start = from_start;
  f.actual.positions = actual_q_;
  f.actual.velocities = actual_v_;
  f.actual.time_from_start = from_start;
  f.error.positions = error_q_;
  f.error.velocities = error_v_;
  f.error.time_from_start = from_start;
  active_goal_->publish_feedback(feedback_);
}

std::string TrajectoryServer::joint_name(std::int32_t index) const
{
  if (index < 0 || static_cast<std::size_t>(index) >= joints_.size()) {
    return "?";
  }
  return joints_[static_cast<std::size_t>(index)];
}

}  // namespace mpc_ros2_control
