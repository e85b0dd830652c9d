// Copyright 2026 The mpc-rs authors. Licensed under the Apache License, Version 2.0.
//
// The plugin's ~/follow_joint_trajectory action and ~/joint_trajectory topic, served while a
// controller_manager runs read -> update -> write at 1 kHz on the simulated RRBot
// (test/cm_loop.hpp): an rclcpp_action client, as MoveIt's, sends goals and reads feedback and
// results; what the controller does with them is the library's (through the C ABI's
// trajectory writer), what the client sees is joint_trajectory_controller's protocol.

#include <gmock/gmock.h>

#include <chrono>
#include <cmath>
#include <future>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "cm_loop.hpp"
#include "control_msgs/action/follow_joint_trajectory.hpp"
#include "rclcpp/rclcpp.hpp"
#include "rclcpp_action/rclcpp_action.hpp"
#include "trajectory_msgs/msg/joint_trajectory.hpp"

namespace
{

using FollowJointTrajectory = control_msgs::action::FollowJointTrajectory;
using GoalHandle = rclcpp_action::ClientGoalHandle<FollowJointTrajectory>;
using Result = FollowJointTrajectory::Result;
using rclcpp_action::ResultCode;

constexpr char kName[] = "mpc_controller";
constexpr double kPeriod = 0.001;
// Simulated cycles a step may take (each is one period; the wall time is the machine's).
constexpr int kMaxCycles = 20000;

control_msgs::msg::JointTolerance tolerance(const std::string & joint, double position)
{
  control_msgs::msg::JointTolerance t;
  t.name = joint;
  t.position = position;
  return t;
}

/// A goal for `joints` through `points` (positions, time from start in s), at rest at the end.
FollowJointTrajectory::Goal goal_of(
  const std::vector<std::string> & joints,
  const std::vector<std::pair<std::vector<double>, double>> & points)
{
  FollowJointTrajectory::Goal goal;
  goal.trajectory.joint_names = joints;
  for (const auto & [q, t] : points) {
    trajectory_msgs::msg::JointTrajectoryPoint p;
    p.positions = q;
    p.time_from_start = rclcpp::Duration::from_seconds(t);
    goal.trajectory.points.push_back(p);
  }
  goal.trajectory.points.back().velocities.assign(joints.size(), 0.0);
  return goal;
}

class TrajectoryActionTest : public ::testing::Test
{
protected:
  void SetUp() override
  {
    client_node_ = std::make_shared<rclcpp::Node>("trajectory_action_client");
    client_ = rclcpp_action::create_client<FollowJointTrajectory>(
      client_node_, "/mpc_controller/follow_joint_trajectory");
    topic_ = client_node_->create_publisher<trajectory_msgs::msg::JointTrajectory>(
      "/mpc_controller/joint_trajectory", rclcpp::QoS(rclcpp::KeepLast(10)).reliable());
    loop_ = std::make_unique<cm_loop::Loop>(
      cm_loop::rrbot_simulated(false), MPC_RRBOT_CONTROLLERS_YAML, kPeriod);
    loop_->add_node(client_node_);
    loop_->start(kName);
    ASSERT_TRUE(cm_loop::wait_for([&] {return client_->action_server_is_ready();}))
      << "the action server is not discovered";
  }

  // The loop stops spinning before the client's state goes.
  void TearDown() override {loop_.reset();}

  /// Cycles until `future` is ready, pausing the simulated time now and then (a millisecond
  /// of wall time every 10 cycles) so that the executor's timers (the goal monitor, at
  /// action_monitor_rate on the wall clock) run meanwhile.
  template<typename Future>
  bool cycle_until(const Future & future)
  {
    for (int k = 0; k < kMaxCycles; ++k) {
      if (future.wait_for(std::chrono::seconds(0)) == std::future_status::ready) {
        return true;
      }
      loop_->cycle();
      if (k % 10 == 9) {
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
    }
    return false;
  }

  /// Sends `goal` and cycles until the server answered; the handle (null: rejected).
  std::shared_ptr<GoalHandle> send(const FollowJointTrajectory::Goal & goal)
  {
    rclcpp_action::Client<FollowJointTrajectory>::SendGoalOptions options;
    options.feedback_callback =
      [this](std::shared_ptr<GoalHandle>, std::shared_ptr<const FollowJointTrajectory::Feedback> f) {
        std::lock_guard<std::mutex> lock(mutex_);
        last_feedback_ = *f;
        ++feedback_count_;
      };
    auto future = client_->async_send_goal(goal, options);
    EXPECT_TRUE(cycle_until(future)) << "no goal response";
    return future.get();
  }

  /// Cycles until the goal ended; its result.
  GoalHandle::WrappedResult result_of(const std::shared_ptr<GoalHandle> & handle)
  {
    auto future = client_->async_get_result(handle);
    EXPECT_TRUE(cycle_until(future)) << "no result";
    return future.get();
  }

  /// Cycles until feedback arrived for the goal in force.
  bool cycle_until_feedback()
  {
    const int seen = feedback_count();
    for (int k = 0; k < kMaxCycles; ++k) {
      if (feedback_count() > seen) {
        return true;
      }
      loop_->cycle();
      if (k % 10 == 9) {
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
    }
    return false;
  }

  int feedback_count()
  {
    std::lock_guard<std::mutex> lock(mutex_);
    return feedback_count_;
  }

  FollowJointTrajectory::Feedback last_feedback()
  {
    std::lock_guard<std::mutex> lock(mutex_);
    return last_feedback_;
  }

  rclcpp::Node::SharedPtr client_node_;
  rclcpp_action::Client<FollowJointTrajectory>::SharedPtr client_;
  rclcpp::Publisher<trajectory_msgs::msg::JointTrajectory>::SharedPtr topic_;
  std::mutex mutex_;
  FollowJointTrajectory::Feedback last_feedback_;
  int feedback_count_ = 0;
  std::unique_ptr<cm_loop::Loop> loop_;
};

const std::vector<std::string> kJoints = {"joint1", "joint2"};

TEST_F(TrajectoryActionTest, a_goal_gets_feedback_and_succeeds_within_its_goal_tolerance)
{
  // From (0.02, -0.01) to (0.05, -0.05) in 1.5 s, joints named in the reverse of the
  // controller's order.
  auto goal = goal_of({"joint2", "joint1"}, {{{-0.03, 0.035}, 0.75}, {{-0.05, 0.05}, 1.5}});
  goal.goal_tolerance = {tolerance("joint1", 0.01), tolerance("joint2", 0.01)};
  goal.path_tolerance = {tolerance("joint1", 0.05), tolerance("joint2", 0.05)};
  goal.goal_time_tolerance = rclcpp::Duration::from_seconds(1.0);
  const auto handle = send(goal);
  ASSERT_NE(handle, nullptr) << "the goal was rejected";

  ASSERT_TRUE(cycle_until_feedback()) << "no feedback while the trajectory runs";
  const auto f = last_feedback();
  EXPECT_EQ(f.joint_names, kJoints) << "feedback in the controller's joint order";
  ASSERT_EQ(f.desired.positions.size(), 2u);
  ASSERT_EQ(f.actual.positions.size(), 2u);
  ASSERT_EQ(f.error.positions.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_TRUE(std::isfinite(f.desired.positions[i]));
    EXPECT_DOUBLE_EQ(f.error.positions[i], f.desired.positions[i] - f.actual.positions[i]);
    EXPECT_LT(std::fabs(f.error.positions[i]), 0.05) << "within the path tolerance";
  }
  EXPECT_GE(rclcpp::Duration(f.desired.time_from_start).seconds(), 0.0);

  const auto result = result_of(handle);
  EXPECT_EQ(result.code, ResultCode::SUCCEEDED);
  ASSERT_NE(result.result, nullptr);
  // The goal tolerance (1 cm per joint) held: the arm is there.
  EXPECT_EQ(result.result->error_code, Result::SUCCESSFUL) << result.result->error_string;
}

TEST_F(TrajectoryActionTest, a_goal_naming_an_unknown_joint_ends_with_invalid_joints)
{
  const auto handle = send(goal_of({"joint1", "elbow"}, {{{0.05, 0.0}, 1.0}}));
  ASSERT_NE(handle, nullptr);
  const auto result = result_of(handle);
  EXPECT_EQ(result.code, ResultCode::ABORTED);
  ASSERT_NE(result.result, nullptr);
  EXPECT_EQ(result.result->error_code, Result::INVALID_JOINTS);
  EXPECT_THAT(result.result->error_string, ::testing::HasSubstr("elbow"));
}

TEST_F(TrajectoryActionTest, multi_dof_parts_of_a_goal_end_with_invalid_joints_naming_the_field)
{
  auto multi = goal_of({"joint1", "joint2"}, {{{0.05, 0.0}, 1.0}});
  multi.multi_dof_trajectory.joint_names = {"base"};
  multi.multi_dof_trajectory.points.resize(1);
  auto component = goal_of({"joint1", "joint2"}, {{{0.05, 0.0}, 1.0}});
  component.component_goal_tolerance.resize(1);
  component.component_goal_tolerance[0].joint_name = "base";
  for (const auto & [goal, field] : {
      std::pair{multi, "multi_dof_trajectory"},
      std::pair{component, "component_goal_tolerance[0]"}})
  {
    const auto handle = send(goal);
    ASSERT_NE(handle, nullptr);
    const auto result = result_of(handle);
    EXPECT_EQ(result.code, ResultCode::ABORTED);
    ASSERT_NE(result.result, nullptr);
    EXPECT_EQ(result.result->error_code, Result::INVALID_JOINTS);
    EXPECT_THAT(result.result->error_string, ::testing::HasSubstr(field));
  }
}

TEST_F(TrajectoryActionTest, a_path_tolerance_the_arm_cannot_keep_ends_path_tolerance_violated)
{
  // Half a radian in 50 ms, beyond the torque limits, with a 1 mrad path tolerance on joint1.
  auto goal = goal_of(kJoints, {{{0.5, -0.01}, 0.05}, {{0.5, -0.01}, 1.0}});
  goal.path_tolerance = {tolerance("joint1", 1e-3)};
  const auto result = result_of(send(goal));
  EXPECT_EQ(result.code, ResultCode::ABORTED);
  ASSERT_NE(result.result, nullptr);
  EXPECT_EQ(result.result->error_code, Result::PATH_TOLERANCE_VIOLATED);
  EXPECT_THAT(result.result->error_string, ::testing::HasSubstr("joint1"));
}

TEST_F(TrajectoryActionTest, a_new_goal_preempts_the_one_in_force_and_a_cancel_ends_it_canceled)
{
  const auto first = send(goal_of(kJoints, {{{0.1, -0.1}, 3.0}}));
  ASSERT_NE(first, nullptr);
  ASSERT_TRUE(cycle_until_feedback());
  const auto second = send(goal_of(kJoints, {{{0.08, -0.08}, 3.0}}));
  ASSERT_NE(second, nullptr);
  const auto preempted = result_of(first);
  EXPECT_EQ(preempted.code, ResultCode::ABORTED);
  ASSERT_NE(preempted.result, nullptr);
  EXPECT_EQ(preempted.result->error_code, Result::INVALID_GOAL);

  ASSERT_TRUE(cycle_until_feedback()) << "the second goal runs";
  auto cancel = client_->async_cancel_goal(second);
  ASSERT_TRUE(cycle_until(cancel));
  const auto canceled = result_of(second);
  EXPECT_EQ(canceled.code, ResultCode::CANCELED);

  // The arm holds where it was when the goal ended (as joint_trajectory_controller does): 1 s
  // later it is within 5 mrad of there, at rest.
  std::vector<hardware_interface::LoanedStateInterface> state;
  for (const char * name :
    {"joint1/position", "joint1/velocity", "joint2/position", "joint2/velocity"})
  {
    state.push_back(loop_->cm().claim_state(name));
  }
  const auto value = [&](std::size_t i) {return state[i].get_optional().value_or(NAN);};
  const double q1 = value(0), q2 = value(2);
  EXPECT_GT(std::fabs(q1 - 0.02), 1e-3) << "the goal had moved the arm before the cancel";
  loop_->run(1000);
  EXPECT_NEAR(value(0), q1, 5e-3) << "joint1 holds after CANCELED";
  EXPECT_NEAR(value(2), q2, 5e-3) << "joint2 holds after CANCELED";
  EXPECT_NEAR(value(1), 0.0, 1e-2) << "joint1 at rest";
  EXPECT_NEAR(value(3), 0.0, 1e-2) << "joint2 at rest";
}

TEST_F(TrajectoryActionTest, a_trajectory_on_the_topic_replaces_the_goal_in_force)
{
  const auto handle = send(goal_of(kJoints, {{{0.1, -0.1}, 3.0}}));
  ASSERT_NE(handle, nullptr);
  ASSERT_TRUE(cycle_until_feedback());
  ASSERT_TRUE(cm_loop::wait_for([&] {return topic_->get_subscription_count() > 0;}));
  topic_->publish(goal_of(kJoints, {{{0.03, -0.02}, 1.0}}).trajectory);
  const auto result = result_of(handle);
  EXPECT_EQ(result.code, ResultCode::ABORTED);
  ASSERT_NE(result.result, nullptr);
  EXPECT_EQ(result.result->error_code, Result::INVALID_GOAL);
  EXPECT_THAT(result.result->error_string, ::testing::HasSubstr("preempted"));
}

}  // namespace

int main(int argc, char ** argv)
{
  ::testing::InitGoogleMock(&argc, argv);
  rclcpp::init(argc, argv);
  const int result = RUN_ALL_TESTS();
  rclcpp::shutdown();
  return result;
}
