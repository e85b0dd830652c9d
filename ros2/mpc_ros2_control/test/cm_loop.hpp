// Copyright 2026 The mpc-rs authors. Licensed under the Apache License, Version 2.0.
//
// What the controller_manager tests share: a robot description with the simulated arm
// (mpc_ros2_control/RrbotSystem) as its hardware, and a controller_manager running
// read -> update -> write in simulated time (each cycle one period, as fast as the machine
// goes), its executor on a thread of its own as in ros2_control_node.

#ifndef MPC_ROS2_CONTROL__TEST__CM_LOOP_HPP_
#define MPC_ROS2_CONTROL__TEST__CM_LOOP_HPP_

#include <gmock/gmock.h>

#include <chrono>
#include <future>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "controller_manager/controller_manager.hpp"
#include "controller_manager_msgs/srv/switch_controller.hpp"
#include "rcl/time.h"
#include "hardware_interface/loaned_state_interface.hpp"
#include "rclcpp/rclcpp.hpp"
#include "test_support.hpp"

namespace cm_loop
{

using mpc_test::read_file;
using mpc_test::wait_for;

inline void replace_all(std::string & text, const std::string & from, const std::string & to)
{
  for (auto at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size())) {
    text.replace(at, from.size(), to);
  }
}

/// Where the simulated RRBot starts (rad, at rest): off the upright equilibrium.
constexpr double kInitialQ1 = 0.02;
constexpr double kInitialQ2 = -0.01;

/// The RRBot's URDF with the simulated RRBot as its hardware, started at rest at
/// q = (`q1`, `q2`), by default (kInitialQ1, kInitialQ2); with `urdf_plant`, the hardware
/// simulates the URDF file itself (`urdf_path`).
inline std::string rrbot_simulated(
  bool urdf_plant, double q1 = kInitialQ1, double q2 = kInitialQ2)
{
  std::string urdf = read_file(MPC_RRBOT_URDF);
  std::string plugin = "<plugin>mpc_ros2_control/RrbotSystem</plugin>";
  if (urdf_plant) {
    plugin += std::string("<param name=\"urdf_path\">") + MPC_RRBOT_URDF + "</param>";
  }
  replace_all(urdf, "<plugin>rrbot/SimulatedRRBot</plugin>", plugin);
  const std::string initial = "<param name=\"initial_value\">0.0</param>";
  const auto first = urdf.find(initial);
  const auto second = urdf.find(initial, first + 1);
  EXPECT_NE(second, std::string::npos) << "the URDF's initial positions";
  const auto value = [](double q) {
      return "<param name=\"initial_value\">" + std::to_string(q) + "</param>";
    };
  urdf.replace(second, initial.size(), value(q2));
  urdf.replace(first, initial.size(), value(q1));
  return urdf;
}

/// A controller_manager that also lends its hardware's state interfaces to the test (what a
/// broadcaster would read), so that the test sees the state each cycle without a topic.
class Manager : public controller_manager::ControllerManager
{
public:
  using controller_manager::ControllerManager::ControllerManager;

  /// The state interface `name` (e.g. "joint1/position"); shared with the controllers that
  /// read it, released when the returned handle is destroyed (before the manager).
  hardware_interface::LoanedStateInterface claim_state(const std::string & name)
  {
    return resource_manager_->claim_state_interface(name);
  }
};

/// A controller_manager over `description` with `params_file` (update_rate, the controllers'
/// types and parameters), stepped by the test from `start_s` (s). controller_manager hands
/// its controllers its own clock's time: with `use_sim_time: true` in the file that clock is
/// set to the loop's time each cycle (a start after 0 then: it refuses a zero time), otherwise
/// it is the wall clock.
class Loop
{
public:
  Loop(
    const std::string & description, const std::string & params_file, double period_s,
    double start_s = 0.0)
  : now_(rclcpp::Time(0, 0, RCL_ROS_TIME) + rclcpp::Duration::from_seconds(start_s)),
    period_(rclcpp::Duration::from_seconds(period_s))
  {
    rclcpp::NodeOptions options = controller_manager::get_cm_node_options();
    options.arguments({"--ros-args", "--params-file", params_file});
    cm_ = std::make_shared<Manager>(
      spinner_.executor(), description, true, "controller_manager", "", options);
  }

  ~Loop()
  {
    spinner_.stop();
    for (const auto & node : nodes_) {
      spinner_.executor()->remove_node(node);
    }
  }

  Loop(const Loop &) = delete;
  Loop & operator=(const Loop &) = delete;

  Manager & cm() {return *cm_;}
  const rclcpp::Time & now() const {return now_;}

  /// One read -> update -> write at the current time, then the time advances one period.
  void cycle()
  {
    cycle_with([](auto update) {update();});
  }

  /// cycle() with the update run by `around_update(update)` after the read, so that a test can
  /// look at the state the update sees and measure the update itself.
  template<typename Around>
  void cycle_with(Around around_update)
  {
    sync_clock();
    cm_->read(now_, period_);
    around_update([this] {
      EXPECT_EQ(cm_->update(now_, period_), controller_interface::return_type::OK);
    });
    cm_->write(now_, period_);
    now_ += period_;
  }

  /// Runs `cycles` cycles, yielding to the executor's thread now and then (its callbacks,
  /// the controller's topics and timers, run meanwhile).
  void run(int cycles)
  {
    for (int k = 0; k < cycles; ++k) {
      cycle();
      if (k % 20 == 19) {
        std::this_thread::sleep_for(std::chrono::microseconds(200));
      }
    }
  }

  /// Cycles until `done()` or `max_cycles`; true when done.
  template<typename Done>
  bool run_until(Done done, int max_cycles)
  {
    for (int k = 0; k < max_cycles; ++k) {
      if (done()) {
        return true;
      }
      run(1);
      if (k % 20 == 19) {
        std::this_thread::sleep_for(std::chrono::microseconds(200));
      }
    }
    return done();
  }

  /// Calls `request` on another thread, cycling until it returns (a switch waits for update).
  template<typename Request>
  auto while_running(Request request)
  {
    auto result = std::async(std::launch::async, request);
    while (result.wait_for(std::chrono::milliseconds(1)) != std::future_status::ready) {
      cycle();
    }
    return result.get();
  }

  /// Loads and configures `name`, starts spinning, and activates it by a switch.
  void start(const std::string & name)
  {
    ASSERT_NE(cm_->load_controller(name), nullptr);
    configure_and_activate(name);
  }

  /// As start(name), for a controller the test made (added as `type`, not through pluginlib).
  template<typename Controller>
  void start(
    const std::shared_ptr<Controller> & controller, const std::string & name,
    const std::string & type)
  {
    ASSERT_NE(cm_->add_controller(controller, name, type), nullptr);
    configure_and_activate(name);
  }

  /// Configures the loaded `name`, starts spinning, and activates it by a switch.
  void configure_and_activate(const std::string & name)
  {
    ASSERT_EQ(cm_->configure_controller(name), controller_interface::return_type::OK);
    spinner_.start();
    switch_to({name}, {});
  }

  /// Activates `on` and deactivates `off` (STRICT).
  void switch_to(const std::vector<std::string> & on, const std::vector<std::string> & off)
  {
    ASSERT_EQ(
      while_running([&] {
        return cm_->switch_controller(
          on, off, controller_manager_msgs::srv::SwitchController::Request::STRICT, true,
          rclcpp::Duration::from_seconds(5.0));
      }),
      controller_interface::return_type::OK);
  }

  /// Spins `node` on the loop's executor (removed again at the end).
  void add_node(const rclcpp::Node::SharedPtr & node)
  {
    spinner_.executor()->add_node(node);
    nodes_.push_back(node);
  }

private:
  /// With `use_sim_time`, controller_manager's clock (its controllers' time) is the loop's.
  void sync_clock()
  {
    rcl_clock_t * clock = cm_->get_clock()->get_clock_handle();
    bool simulated = false;
    if (rcl_is_enabled_ros_time_override(clock, &simulated) == RCL_RET_OK && simulated) {
      EXPECT_EQ(rcl_set_ros_time_override(clock, now_.nanoseconds()), RCL_RET_OK);
    }
  }

  // Declared first, destroyed last: the manager goes before its executor.
  mpc_test::Spinner spinner_;
  std::shared_ptr<Manager> cm_;
  rclcpp::Time now_;
  rclcpp::Duration period_;
  std::vector<rclcpp::Node::SharedPtr> nodes_;
};

}  // namespace cm_loop

#endif  // MPC_ROS2_CONTROL__TEST__CM_LOOP_HPP_
